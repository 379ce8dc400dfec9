#!/usr/bin/env python3
"""What driving Cascade from Python costs (issue 20's targets), one JSON object on stdout.

1. A sphere run (`cascade bench dem`'s scene, 10^5 spheres by default) stepped from Python with
   a per-step callback that reads the positions (views, no copies), against the same steps run
   by `cascade run` and by one Python step() call without a callback: the time of steps S..2S
   (S = --steps; the command line's "time in the steps" of a run to 2S less that of a run to
   S; Python's whole call, perf_counter around it), rounds interleaved, medians and ratios.
2. cascade.neighbors on 10^6 uniform points (1.43 per cutoff^3, as `cascade bench grid`),
   against `cascade bench grid`'s build + all pairs plus the copy of the result.

    PYTHONPATH=build/release/python python3 bench/python_overhead.py --binary build/release/cascade
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import tempfile
import time

import numpy as np

import cascade


def cli_stepping_seconds(binary, scene, steps, threads, out):
    """Steps `steps` to 2 `steps`: the command line's "time in the steps" (its summary line: the
    steps alone, without the frames at the end, whose writing takes longer than the steps for
    10^5 spheres) of a run to 2 steps less that of a run to `steps`."""
    wall = []
    for last in (steps, 2 * steps):
        run = subprocess.run([binary, "run", scene, "--steps", str(last), "--threads", str(threads), "--out", out],
                             check=True, capture_output=True, text=True)
        wall.append(float(re.search(r"time in the steps ([0-9.]+) s", run.stdout).group(1)))
    return wall[1] - wall[0]


def python_stepping_seconds(scene, steps, threads, out, callback):
    """Steps `steps` to 2 `steps` from Python (the scene runs longer: no frame on the way)."""
    cascade.set_threads(threads)
    world = cascade.load(scene, out=out, steps=100 * steps)
    world.step(steps)
    sums = []

    def read_positions(w):
        s = w.spheres
        sums.append(float(s.z[0]) + float(s.x[-1]))  # touches the views

    in_steps = world._in_steps
    start = time.perf_counter()
    if callback:
        world.run(until=world.time + steps * world.dt, callback=read_positions, every=1)
    else:
        world.step(steps)  # one call, no callback: what Python adds to the steps is only this call
    seconds = time.perf_counter() - start
    assert world.step_count == 2 * steps and len(sums) == (steps if callback else 0)
    return seconds, world._in_steps - in_steps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", default="build/release/cascade")
    parser.add_argument("--n", type=int, default=100000, help="spheres")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--points", type=int, default=1000000)
    args = parser.parse_args()
    tmp = tempfile.mkdtemp(prefix="cascade-python-overhead-")
    scene = os.path.join(tmp, "dem.toml")
    with open(scene, "w") as f:
        f.write(subprocess.run([args.binary, "bench", "dem", "--n", str(args.n), "--print-scene"], check=True,
                               capture_output=True, text=True).stdout)
        f.write(f"\n[output]\nevery = {1000 * args.steps}\n")  # frames at the start and the end only
    cli, py, plain, py_in_steps = [], [], [], []
    for r in range(args.rounds):  # interleaved, the order alternating
        order = (cli, py, plain) if r % 2 == 0 else (plain, py, cli)
        for k, which in enumerate(order):
            out = os.path.join(tmp, f"run{r}-{k}")
            if which is cli:
                which.append(cli_stepping_seconds(args.binary, scene, args.steps, args.threads, out))
            else:
                seconds, in_steps = python_stepping_seconds(scene, args.steps, args.threads, out, which is py)
                which.append(seconds)
                if which is py:
                    py_in_steps.append(in_steps)

    rng = np.random.default_rng(1)
    points = rng.uniform(0, 1, (args.points, 3))
    cutoff = (1.43 / args.points) ** (1 / 3)
    cascade.set_threads(args.threads)
    grid, nb, nb_unsorted = [], [], []
    for r in range(args.rounds):
        bench = json.loads(subprocess.run([args.binary, "bench", "grid", "--n", str(args.points), "--no-peers",
                                           "--threads", str(args.threads), "--repeat", "1", "--json"],
                                          check=True, capture_output=True, text=True).stdout)
        grid.append(bench["total_s"])
        for which in ((nb_unsorted, nb) if r % 2 == 0 else (nb, nb_unsorted)):  # the order alternating
            start = time.perf_counter()
            pairs = cascade.neighbors(points, radius=cutoff, sorted=which is nb)
            which.append(time.perf_counter() - start)
    start = time.perf_counter()
    np.array(pairs, copy=True)
    copy_s = time.perf_counter() - start

    cli_s, py_s = statistics.median(cli), statistics.median(py)
    grid_s, nb_s = statistics.median(grid), statistics.median(nb)
    print(json.dumps({
        "cpu": next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), ""),
        "threads": args.threads,
        "run": {"spheres": args.n, "steps": args.steps, "rounds": args.rounds, "cli_s": cli, "python_s": py,
                "python_no_callback_s": plain, "cli_median_s": cli_s, "python_median_s": py_s,
                "python_no_callback_median_s": statistics.median(plain), "python_over_cli": py_s / cli_s,
                # The median of each round's ratio: on a machine whose speed drifts between
                # rounds (a shared host) the fairer figure of the two.
                "python_over_cli_paired": statistics.median(p / c for p, c in zip(py, cli)),
                "callback_over_no_callback": py_s / statistics.median(plain),
                # The same call's time in the engine's steps: what Python and its callback add,
                # without the noise of comparing two processes.
                "python_in_steps_s": py_in_steps,
                "python_over_its_steps": statistics.median(p / q for p, q in zip(py, py_in_steps))},
        "neighbors": {"points": args.points, "pairs": int(len(pairs)), "bench_grid_median_s": grid_s,
                      "result_copy_s": copy_s, "neighbors_median_s": nb_s,
                      "neighbors_over_grid_plus_copy": nb_s / (grid_s + copy_s),
                      # sorted=False: the same pairs in the grid's order, without the sort by (i, j)
                      "unsorted_median_s": statistics.median(nb_unsorted),
                      "unsorted_over_grid_plus_copy": statistics.median(nb_unsorted) / (grid_s + copy_s)},
    }, indent=1))


if __name__ == "__main__":
    main()
