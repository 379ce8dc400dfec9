"""The Python module against the command line and brute force (docs/python.md).

Run by ctest (label `python`) with PYTHONPATH at the build's python/ folder and CASCADE_BINARY
naming the `cascade` binary of the same build.
"""

import os
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest

import cascade

BINARY = os.environ.get("CASCADE_BINARY", "cascade")

# A small pile, written once as TOML and once as Python objects: the same scene.
PILE_TOML = """
[simulation]
dt = 1e-5
steps = 300
gravity = [0, 0, -9.81]
contact_law = "hertz-mindlin"

[domain]
min = [0, 0, 0]
max = [0.03, 0.03, 0.06]

[[materials]]
name = "beads"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.3
restitution = 0.4
friction = 0.5
rolling_friction = 0.02

[[generate]]
kind = "random"
material = "beads"
radius_min = 1.5e-3
radius_max = 2.5e-3
region_min = [0, 0, 0]
region_max = [0.03, 0.03, 0.03]
count = 120
seed = 11

[[walls]]
type = "box"
name = "box"
min = [0, 0, 0]
max = [0.03, 0.03, 0.06]

[output]
every = 100
"""

PILE = dict(
    simulation=dict(dt=1e-5, steps=300, gravity=[0, 0, -9.81], contact_law="hertz-mindlin"),
    domain={"min": [0, 0, 0], "max": [0.03, 0.03, 0.06]},
    materials=[dict(name="beads", density=2500, youngs_modulus=5e7, poisson_ratio=0.3, restitution=0.4,
                    friction=0.5, rolling_friction=0.02)],
    generate=[dict(kind="random", material="beads", radius_min=1.5e-3, radius_max=2.5e-3, region_min=[0, 0, 0],
                   region_max=[0.03, 0.03, 0.03], count=120, seed=11)],
    walls=[dict(type="box", name="box", min=[0, 0, 0], max=[0.03, 0.03, 0.06])],
    output=dict(every=100),
)


def by_id(world):
    """Every sphere array in id order (copies)."""
    s = world.spheres
    order = np.argsort(s.ids)
    return {k: np.array(getattr(s, k))[order] for k in
            ("ids", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "fx", "fy", "fz", "radius")}


def assert_same_bits(a, b):
    for k in a:
        assert a[k].tobytes() == b[k].tobytes(), k


def test_a_scene_built_in_python_is_the_toml_scene_run_by_the_command_line_byte_for_byte(tmp_path):
    scene = tmp_path / "pile.toml"
    scene.write_text(PILE_TOML)
    subprocess.run([BINARY, "run", str(scene), "--out", str(tmp_path / "cli"), "--threads", "2"], check=True,
                   capture_output=True)
    world = cascade.World(out=tmp_path / "py", **PILE)
    world.step(300)
    path = world.checkpoint()
    assert Path(path).name == "checkpoint_000300.bin"
    assert Path(path).read_bytes() == (tmp_path / "cli" / "checkpoint_000300.bin").read_bytes()
    # The same frames and stats.csv rows as the command line's.
    assert (tmp_path / "py" / "stats.csv").read_text() == (tmp_path / "cli" / "stats.csv").read_text()
    assert sorted(p.name for p in (tmp_path / "py").glob("particles_*.vtp")) == \
        sorted(p.name for p in (tmp_path / "cli").glob("particles_*.vtp"))
    # And loads() of the text, step by step, the same bits.
    again = cascade.loads(PILE_TOML, out=str(tmp_path / "text"))
    for _ in range(3):
        again.step(100)
    assert_same_bits(by_id(again), by_id(world))


def test_the_arrays_are_views_on_the_engines_storage(tmp_path):
    world = cascade.World(out=tmp_path, **PILE)
    s = world.spheres
    x = s.x
    assert len(s) == 120 and x.shape == (120,) and x.dtype == np.float64
    assert np.shares_memory(x, world.spheres.x)
    assert x.__array_interface__["data"][0] == world.spheres.x.__array_interface__["data"][0]
    assert not x.flags.writeable
    with pytest.raises(ValueError):
        x[0] = 1.0
    z = s.z
    before = z.copy()
    stamp = s.stamp
    world.step(1)  # the spheres fall: a step without a rebuild moves them in place
    assert world.spheres.stamp == stamp
    assert np.all(z < before)
    assert z.tobytes() == world.spheres.z.tobytes()
    # index_of maps ids to the slots of this storage order.
    ids = np.array([5, 0, 119])
    slots = s.index_of(ids)
    assert np.array_equal(s.ids[slots], ids)
    with pytest.raises(KeyError):
        s.index_of([120])
    assert world.spheres.positions.shape == (120, 3)
    assert np.array_equal(world.spheres.positions[:, 2], world.spheres.z)


def test_single_steps_reading_positions_are_the_same_bits_and_views_see_whole_steps(tmp_path):
    # Steps one at a time with only positions read between them (each call's last half kick
    # left open, fused into the next call) give the one call's checkpoint byte for byte.
    one = cascade.World(out=tmp_path / "one", **PILE)
    one.step(250)
    each = cascade.World(out=tmp_path / "each", **PILE)
    lowest = []
    for _ in range(250):
        each.step(1)
        lowest.append(float(each.spheres.z.min()))
    assert lowest[-1] < lowest[0]
    assert Path(each.checkpoint()).read_bytes() == Path(one.checkpoint()).read_bytes()
    # A velocity view kept across a step shows the whole step before anything else is read.
    vz = each.spheres.vz
    each.step(1)
    seen = vz.copy()
    one.step(1)
    one.checkpoint()  # (closes its step)
    assert seen.tobytes() == one.spheres.vz.tobytes() == each.spheres.velocities[:, 2].tobytes()
    del vz
    each.step(3), one.step(3)
    assert Path(each.checkpoint()).read_bytes() == Path(one.checkpoint()).read_bytes()


def test_a_callback_that_changes_gravity_is_the_gravity_event_of_a_staged_run(tmp_path):
    staged = PILE | {"events": [dict(step=120, action="gravity", gravity=[2.0, 0, -9.6])]}
    a = cascade.World(out=tmp_path / "a", **staged)
    a.run()
    b = cascade.World(out=tmp_path / "b", **PILE)
    seen = []

    def tilt(w):
        seen.append(w.step_count)
        if w.step_count == 120:
            w.gravity = (2.0, 0, -9.6)

    b.run(callback=tilt, every=40)
    assert seen == [40, 80, 120, 160, 200, 240, 280, 300]
    assert b.gravity == (2.0, 0.0, -9.6)
    assert_same_bits(by_id(a), by_id(b))
    # run(until=t) stops at the first step at or past t.
    c = cascade.World(out=tmp_path / "c", **PILE)
    c.run(until=1.2e-3)
    assert c.step_count == 120


def test_contacts_and_coarse_grained_fields_as_arrays(tmp_path):
    world = cascade.World(out=tmp_path, **(PILE | {"output": {"every": 100000}}))
    world.step(3000)  # the lowest beads on the floor, the first on each other
    c = world.contacts()
    n = len(c["id"])
    assert n > 0 and c["point"].shape == (n, 3) and c["normal_force"].shape == (n, 3)
    assert set(np.unique(c["kind"])) <= {0, 1}
    walls = c["kind"] == 1
    # Every contact of a sphere with the box is counted once, its normal force pushing the sphere in.
    assert np.all(np.einsum("ij,ij->i", c["normal_force"][walls], c["normal"][walls]) <= 0)
    # A box reaching the kernels' cut (3 w) past the domain: no sphere's weight falls outside it.
    f = world.fields(cell=3e-3, box=(-0.009, -0.009, -0.009, 0.039, 0.039, 0.069))
    s = world.spheres
    assert f["density"].ndim == 3 and f["velocity"].shape == f["density"].shape + (3,)
    assert f["contact_stress"].shape == f["density"].shape + (3, 3)
    # Each sphere's weights sum to one over the grid's lattice: the fields hold the mass.
    assert np.isclose(f["density"].sum() * f["spacing"] ** 3, np.sum(1.0 / s.inv_mass), rtol=1e-9)
    with pytest.raises(ValueError, match="cell"):
        world.fields(cell=0)


def test_the_steps_release_the_gil(tmp_path):
    import threading
    world = cascade.World(out=tmp_path, **(PILE | {"output": {"every": 100000}}))
    runner = threading.Thread(target=world.step, args=(3000,))
    count = 0
    runner.start()
    refused = False
    while runner.is_alive():
        count += 1  # runs only while the steps do not hold the GIL
        if not refused and runner.is_alive():
            # The run cannot be touched meanwhile (it would race the steps), its clock can be read.
            try:
                world.spheres.x
            except RuntimeError as e:
                refused = "stepping in another thread" in str(e)
            assert 0 <= world.step_count <= 3000
    runner.join()
    assert world.step_count == 3000
    assert count > 1000 and refused
    assert len(world.spheres.x) == 120  # and again once the steps are done


def test_a_checkpoint_resumes_bit_for_bit(tmp_path):
    scene = tmp_path / "pile.toml"
    scene.write_text(PILE_TOML)
    through = cascade.load(scene, out=tmp_path / "through")
    through.step(150)
    saved = through.checkpoint(tmp_path / "halfway.bin")
    assert saved == str(tmp_path / "halfway.bin") and Path(saved).exists()
    through.step(150)
    resumed = cascade.resume(saved, scene, out=tmp_path / "resumed")
    assert resumed.step_count == 150
    resumed.step(150)
    assert_same_bits(by_id(resumed), by_id(through))
    # Without the scene: the one the run recorded beside its output (a World from Python
    # objects too), continuing into the checkpoint's folder.
    built = cascade.World(out=tmp_path / "built", **PILE)
    built.step(150)
    alone = cascade.resume(built.checkpoint())
    assert alone.output_dir == str(tmp_path / "built") and alone.step_count == 150
    alone.step(150)
    assert_same_bits(by_id(alone), by_id(through))
    with pytest.raises(cascade.Error, match="no scene given and none recorded"):
        cascade.resume(saved)  # halfway.bin lies in tmp_path, where no run wrote


def test_ctrl_c_saves_the_state_then_raises_keyboard_interrupt(tmp_path):
    world = cascade.World(out=tmp_path, **PILE)

    def interrupt(w):
        if w.step_count == 60:
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt, match="the state is saved in .*checkpoint_000060.bin"):
        world.run(callback=interrupt, every=20)
    assert world.step_count == 60
    assert (tmp_path / "checkpoint_000060.bin").exists()


def test_set_velocities_is_checked_and_takes_effect(tmp_path):
    world = cascade.World(out=tmp_path, **PILE)
    slot = world.spheres.index_of([7])[0]
    world.set_velocities([7], [[0.1, -0.2, 0.3]])
    s = world.spheres
    assert (s.vx[slot], s.vy[slot], s.vz[slot]) == (0.1, -0.2, 0.3)
    with pytest.raises(cascade.Error, match="no particle has id 500"):
        world.set_velocities([7, 500], [[0, 0, 0], [0, 0, 0]])
    with pytest.raises(cascade.Error, match="particle 3: the velocity is not a finite number"):
        world.set_velocities([3], [[np.nan, 0, 0]])
    assert (s.vx[slot], s.vy[slot], s.vz[slot]) == (0.1, -0.2, 0.3)  # nothing changed by a refusal


def test_set_positions_is_checked_and_the_placed_sphere_falls_freely(tmp_path):
    world = cascade.World(out=tmp_path, **PILE)
    world.step(20)
    before = by_id(world)
    z0 = 0.052  # above the pile: nothing to touch for the next 100 steps
    world.set_velocities([7], [[0, 0, 0]])
    world.set_positions([7], [[0.015, 0.016, z0]])
    after = by_id(world)
    others = after["ids"] != 7
    for k in ("x", "y", "z", "vx", "vz"):  # the others stay where they were
        assert after[k][others].tobytes() == before[k][others].tobytes(), k
    slot = world.spheres.index_of([7])[0]
    s = world.spheres
    assert (s.x[slot], s.y[slot], s.z[slot]) == (0.015, 0.016, z0)
    assert s.fz[slot] == 0.0  # (placed: no force until the next step's evaluation)
    world.step(100)
    t = 100 * world.dt
    s = world.spheres
    slot = s.index_of([7])[0]
    assert s.z[slot] == pytest.approx(z0 - 0.5 * 9.81 * t * t, rel=0, abs=1e-13)  # velocity Verlet, exact for g
    assert s.vz[slot] == pytest.approx(-9.81 * t, rel=1e-12)
    assert (s.x[slot], s.y[slot]) == (0.015, 0.016)
    keep = by_id(world)
    with pytest.raises(cascade.Error, match="no particle has id 500"):
        world.set_positions([7, 500], [[0.01, 0.01, 0.05], [0.01, 0.01, 0.05]])
    with pytest.raises(cascade.Error, match="particle 3: .* is outside the domain"):
        world.set_positions([3], [[0.01, 0.01, 0.07]])
    with pytest.raises(cascade.Error, match="particle 3: the position is not a finite number"):
        world.set_positions([3], [[np.inf, 0.01, 0.01]])
    assert_same_bits(by_id(world), keep)  # nothing changed by a refusal


def test_bad_input_raises_the_command_lines_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(PILE_TOML.replace("youngs_modulus = 5e7", "youngs_modulus = -5e7"))
    cli = subprocess.run([BINARY, "run", str(bad), "--out", str(tmp_path / "cli")], capture_output=True, text=True)
    assert cli.returncode == 1
    with pytest.raises(cascade.Error) as e:
        cascade.load(bad, out=tmp_path / "py")
    assert cli.stderr.strip() == "cascade: error: " + str(e.value)
    assert isinstance(e.value, ValueError)
    # Python objects: the same checks, the message naming the table and key.
    tables = PILE | {"materials": [PILE["materials"][0] | {"youngs_modulus": -5e7}]}
    with pytest.raises(cascade.Error, match="youngs_modulus"):
        cascade.World(out=tmp_path / "py2", **tables)
    with pytest.raises(cascade.Error, match="unknown key 'colour'"):
        cascade.World(out=tmp_path / "py3", **(PILE | {"output": {"every": 100, "colour": "red"}}))
    with pytest.raises(TypeError, match="materials"):
        cascade.World(out=tmp_path / "py4", **(PILE | {"materials": [{"name": object()}]}))
    with pytest.raises(cascade.Error, match="cannot open the scene file"):
        cascade.load(tmp_path / "missing.toml")


def brute_force(points, cutoff, periodic=None):
    d = points[:, None, :] - points[None, :, :]
    if periodic is not None:
        d -= periodic * np.round(d / periodic)
    dist = np.sqrt((d * d).sum(axis=2))
    i, j = np.nonzero(np.triu(dist <= cutoff, k=1))
    return np.stack([i, j], axis=1)


def test_neighbors_are_exactly_the_brute_force_pairs():
    rng = np.random.default_rng(3)
    points = rng.uniform(0, 1, (1500, 3))
    for method in ("uniform", "multilevel"):
        pairs = cascade.neighbors(points, radius=0.05, method=method)
        assert pairs.dtype == np.int64 and pairs.shape[1] == 2
        assert np.array_equal(pairs, brute_force(points, 0.05))
    assert np.array_equal(cascade.neighbors(points, radius=0.05, periodic=1.0), brute_force(points, 0.05, 1.0))
    unsorted = cascade.neighbors(points, radius=0.05, sorted=False)  # the same pairs in the grid's order
    assert np.all(unsorted[:, 0] < unsorted[:, 1])
    assert np.array_equal(unsorted[np.lexsort((unsorted[:, 1], unsorted[:, 0]))], brute_force(points, 0.05))
    radii = rng.uniform(0.005, 0.03, 1500)
    pairs = cascade.neighbors(points, radii=radii, margin=0.001)
    d = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1)
    assert np.all(d <= radii[pairs[:, 0]] + radii[pairs[:, 1]] + 0.001)
    full = brute_force(points, 0.061)  # every pair the radii allow is within the largest cutoff
    dist = np.linalg.norm(points[full[:, 0]] - points[full[:, 1]], axis=1)
    expected = full[dist <= radii[full[:, 0]] + radii[full[:, 1]] + 0.001]
    assert np.array_equal(pairs, expected)
    assert cascade.neighbors(np.zeros((0, 3)), radius=0.1).shape == (0, 2)
    with pytest.raises(ValueError, match=r"\(n, 3\)"):
        cascade.neighbors(np.zeros((4, 2)), radius=0.1)
    with pytest.raises(ValueError, match="radius or radii"):
        cascade.neighbors(points, radius=0.1, radii=radii)
    bad = points.copy()
    bad[7, 1] = np.nan
    with pytest.raises(cascade.Error, match="point 7 is not three finite numbers"):
        cascade.neighbors(bad, radius=0.1)
    with pytest.raises(cascade.Error, match="the radius of point 3"):
        cascade.neighbors(points, radii=np.where(np.arange(1500) == 3, -1.0, radii))


def test_neighbors_equal_the_command_line(tmp_path):
    rng = np.random.default_rng(5)
    points = rng.uniform(0, 1, (400, 3))
    csv = tmp_path / "points.csv"
    csv.write_text("x,y,z\n" + "\n".join(f"{a!r},{b!r},{c!r}" for a, b, c in points) + "\n")
    out = subprocess.run([BINARY, "neighbors", str(csv), "--radius", "0.1"], check=True, capture_output=True,
                         text=True).stdout.split()
    cli = np.array([[int(v) for v in line.split(",")] for line in out[1:]], dtype=np.int64).reshape(-1, 2)
    assert np.array_equal(cascade.neighbors(points, radius=0.1), cli)


def test_every_kind_of_scene_runs_from_python(tmp_path):
    scenes = Path(os.environ.get("CASCADE_SCENES", "scenes"))
    sph = cascade.load(scenes / "sph-dam-break.toml", out=tmp_path / "sph", steps=20)
    sph.step(20)
    assert sph.kind == "sph" and len(sph.particles) > 0 and np.all(np.isfinite(sph.particles.z))
    with pytest.raises(AttributeError, match="no spheres"):
        sph.spheres.x
    cubes = cascade.load(scenes / "spheres-on-cubes.toml", out=tmp_path / "world", steps=10)
    cubes.step(10)
    assert cubes.kind == "world" and len(cubes.bodies) > 0 and len(cubes.spheres) > 0
    c = cubes.contacts()
    assert set(c) >= {"id", "partner", "kind", "point", "normal_force"} and c["point"].shape[1] == 3
    assert "cascade.World world: step 10 of 10" in repr(cubes)
    water = cascade.load(scenes / "stones-in-water.toml", out=tmp_path / "water", steps=10)
    z0 = water.spheres.positions[:, 2].copy()
    water.step(10)
    assert water.kind == "world" and len(water.spheres) == 6 and len(water.particles) > 1000
    assert np.all(water.spheres.positions[:, 2] < z0)  # at first all fall: the pressure builds up from 0


def test_the_version_is_the_command_lines():
    lines = subprocess.run([BINARY, "--version"], check=True, capture_output=True, text=True).stdout.splitlines()
    assert lines[0].split() == ["cascade", cascade.__version__]
    assert lines[1].split()[0] == "simd_target" and lines[1].split()[1] == cascade.simd_target


def test_to_toml_writes_numbers_that_read_back_exactly():
    text = cascade.to_toml(simulation={"dt": 0.1 + 0.2, "steps": 3, "flag": True, "name": 'a"b\\c'},
                           output={"dir": Path("o")}, skipped=None)
    assert "dt = 0.30000000000000004" in text and "steps = 3" in text and "flag = true" in text
    assert 'name = "a\\"b\\\\c"' in text and 'dir = "o"' in text and "skipped" not in text
