"""Cascade from Python: build and run any scene, read its particles as NumPy arrays without
copies, drive runs with callbacks, and run the grid's neighbour search on NumPy points.

Units are SI throughout (m, s, kg, N, Pa, J). docs/python.md describes the API.
"""

import math
import os
import shutil
from typing import Any, Callable, Optional

import numpy as np

from . import _cascade
from ._cascade import Error, __version__, neighbors, set_threads, simd_target, threads
from ._toml import dumps as _dumps

__all__ = ["World", "Error", "__version__", "simd_target", "load", "loads", "resume", "to_toml", "neighbors", "set_threads",
           "threads"]

_PYTHON_SCENE = "<python scene>"


def to_toml(**tables: Any) -> str:
    """The TOML text of a scene given as Python objects (what World(**tables) runs; an error's
    line number refers to this text)."""
    return _dumps(tables)


class World(_cascade._World):
    """A run of one scene: spheres, mesh bodies, both, or a particle model (SPH, spring-mass,
    fire, vortons), with the outputs its [output] table asks for.

    World(simulation={...}, domain={...}, materials=[{...}], generate=[{...}], walls=[{...}],
    output={...}, ...) takes the scene's tables under their TOML names (docs/scene-format.md),
    with the same checks and error messages (cascade.Error, a ValueError). Options:
    out (output folder instead of [output] dir), steps (the run's length), resume (a checkpoint
    of this scene to continue from), quiet (no banner and progress line; default True),
    base_dir (where relative file names in the tables are looked up).
    """

    def __init__(self, *, out: Optional[str] = None, steps: Optional[int] = None, resume: Optional[str] = None,
                 quiet: bool = True, base_dir: str = ".", **tables: Any) -> None:
        text = _dumps(tables)
        super().__init__(text, _PYTHON_SCENE, base_dir, _path(out), steps, _path(resume), quiet)
        self.scene_text = text

    @classmethod
    def _from_text(cls, text, name: str, base_dir: str, out, steps, resume, quiet) -> "World":
        world = cls.__new__(cls)
        _cascade._World.__init__(world, text, name, base_dir, _path(out), steps, _path(resume), quiet)
        world.scene_text = text
        return world

    def run(self, until: Optional[float] = None, callback: Optional[Callable[["World"], Any]] = None,
            every: int = 1) -> None:
        """Steps to simulated time `until` [s] (default: the scene's end, [simulation] steps),
        calling callback(world) every `every` steps and at the end. Ctrl-C saves a checkpoint,
        then raises KeyboardInterrupt (its message names the file)."""
        if every < 1:
            raise ValueError("every must be at least 1")
        if until is None:
            last = self.steps
        else:
            if not math.isfinite(until):
                raise ValueError("until must be a finite time [s]")
            # The first step at or past `until` (a relative tolerance for the time's rounding).
            last = self.step_count + max(0, math.ceil((until - self.time) / self.dt - 1e-9))
        try:
            while self.step_count < last:
                self.step(min(every, last - self.step_count))
                if callback is not None:
                    callback(self)
        except KeyboardInterrupt as e:
            if str(e).startswith("the state is saved in "):
                raise  # (the steps saved it)
            raise KeyboardInterrupt("the state is saved in " + self.checkpoint()) from None

    def checkpoint(self, path=None) -> str:
        """Writes a checkpoint of the current state — checkpoint_NNNNNN.bin in the output
        folder, or moved to `path` — and returns its path. Resume it with
        cascade.resume(path, scene) or World(resume=path, ...)."""
        written = self._checkpoint()
        if path is None:
            return written
        path = os.fspath(path)
        shutil.move(written, path)  # a rename where both are on one file system
        return path

    @property
    def spheres(self) -> "_cascade.Spheres":
        """The spheres as read-only NumPy views on the engine's arrays (storage order)."""
        return _cascade.Spheres(self)

    @property
    def bodies(self) -> "_cascade.Bodies":
        """The mesh bodies and mesh walls as read-only NumPy views."""
        return _cascade.Bodies(self)

    @property
    def particles(self) -> "_cascade.ModelParticles":
        """A particle model's particles (SPH, spring-mass, fire, vortons) as read-only NumPy copies
        (the models re-sort their arrays by swapping buffers: a view would soon show another)."""
        return _cascade.ModelParticles(self)

    def set_velocities(self, ids, velocities) -> None:
        """Between steps: the velocities [m/s] of the spheres with these ids ((n, 3) array).
        cascade.Error naming an unknown id, a value that is not finite or a speed above
        max_speed; nothing changes then."""
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        v = np.asarray(velocities, dtype=np.float64).reshape(-1, 3) if np.size(velocities) else np.zeros((0, 3))
        self._set_velocities(ids, v)

    def set_positions(self, ids, positions) -> None:
        """Between steps: places the spheres with these ids at `positions` [m] ((n, 3) array), as
        if taken out and inserted there: each keeps its id, size, velocity and spin and loses its
        contact history; a periodic axis wraps. cascade.Error naming an unknown id, a value that
        is not finite or a position outside the domain; nothing changes then. The storage order
        (stamp) changes: take views again."""
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        x = np.asarray(positions, dtype=np.float64).reshape(-1, 3) if np.size(positions) else np.zeros((0, 3))
        self._set_positions(ids, x)

    def contacts(self) -> dict:
        """Every contact of the spheres now, each pair once: arrays id, partner, kind (0 a
        sphere, 1 a plane wall, 2 a mesh body), point, normal, normal_force,
        tangential_force ((n, 3), the force on the sphere `id` [N]) and overlap [m]."""
        return self._contacts()

    def fields(self, cell: float, width: float = 0.0, box=None) -> dict:
        """The coarse-grained fields of the spheres now (docs/output.md, as MercuryCG): a
        Gaussian kernel of standard deviation `width` [m] (0: the cell) on a grid of points
        every `cell` [m] over `box` (xmin, ymin, zmin, xmax, ymax, zmax; default the domain).
        Arrays indexed [z, y, x]: density [kg/m^3], velocity (.., 3) [m/s], kinetic_stress and
        contact_stress (.., 3, 3) [Pa, tension positive]; origin and spacing of the grid."""
        return self._fields(float(cell), float(width), None if box is None else tuple(float(v) for v in box))

    def __repr__(self) -> str:
        return (f"<cascade.World {self.kind}: step {self.step_count} of {self.steps}, t = {self.time:.6g} s, "
                f"dt = {self.dt:.3g} s, output in {self.output_dir!r}>")


def _path(p) -> Optional[str]:
    return None if p is None else os.fspath(p)


def loads(text: str, *, name: str = "<string>", base_dir: str = ".", out: Optional[str] = None,
          steps: Optional[int] = None, resume: Optional[str] = None, quiet: bool = True) -> World:
    """A World from a scene's TOML text (`name` prefixes its error messages)."""
    return World._from_text(text, name, base_dir, out, steps, resume, quiet)


def load(path, *, out: Optional[str] = None, steps: Optional[int] = None, resume: Optional[str] = None,
         quiet: bool = True) -> World:
    """A World from a scene file, as `cascade run PATH` builds it."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as f:
            text = f.read()  # bytes: read as the command line reads them
    except OSError:
        raise Error(f"{path}: cannot open the scene file") from None
    return World._from_text(text, path, os.path.dirname(path), out, steps, resume, quiet)


def resume(checkpoint, scene=None, *, out: Optional[str] = None, steps: Optional[int] = None,
           quiet: bool = True) -> World:
    """The run continued from `checkpoint`, as `cascade run [SCENE] --resume CHECKPOINT`: of the
    scene file `scene`, or without it of the scene the run recorded beside its output
    (cascade_scene.toml), into the checkpoint's folder unless `out` says otherwise."""
    checkpoint = os.fspath(checkpoint)
    if scene is not None:
        return load(scene, out=out, steps=steps, resume=checkpoint, quiet=quiet)
    folder = os.path.dirname(os.path.abspath(checkpoint))
    recorded = _cascade._recorded_scene(folder)
    if recorded is None:
        raise Error(f"{checkpoint}: no scene given and none recorded beside it (cascade_scene.toml): "
                    "give the scene, resume(checkpoint, scene)")
    path, text, base_dir = recorded
    return World._from_text(text, path, base_dir, folder if out is None else out, steps, checkpoint, quiet)
