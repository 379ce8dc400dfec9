"""A hopper discharge rate analysed with NumPy: scenes/hopper-discharge.toml run from Python
(glass beads, d = 5 mm, poured into a square hopper whose gate is taken away at t = 0.5 s), the
mass still in the domain sampled every 2 ms by a callback, and the mass flow rate fitted to the
steady part of the discharge. Beverloo's correlation, W = C rho_b sqrt(g) (D - k d)^(5/2) with
C = 0.58, k = 1.5 and a bulk density 0.6 rho, is printed beside it, scaled by 4/pi for the
square outlet of side D (its area over the circle's: an estimate, not a validation).

    python3 examples/python/hopper_discharge.py [--out DIR] [--until SECONDS]
"""

import argparse
import math
import os

import numpy as np

import cascade

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(HERE, "..", "..", "scenes", "hopper-discharge.toml")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out-hopper")
    parser.add_argument("--until", type=float, default=1.2, help="simulated time [s] (the scene's 1.2 s)")
    args = parser.parse_args()
    world = cascade.load(SCENE, out=args.out, quiet=False)
    times, mass = [], []

    def sample(w):
        s = w.spheres
        times.append(w.time)
        mass.append(float(np.sum(1.0 / s.inv_mass)) if len(s) else 0.0)

    world.run(until=args.until, callback=sample, every=200)  # dt = 1e-5 s: every 2 ms
    t, m = np.array(times), np.array(mass)
    flowing = (t > 0.6) & (m > 0.2 * m.max())  # after the gate opened, before the hopper runs dry
    if flowing.sum() < 5:
        print("not enough of the discharge to fit a rate (run longer: --until)")
        return
    slope, _ = np.polyfit(t[flowing], m[flowing], 1)
    rho, d, outlet, g = 2500.0, 5e-3, 0.05, 9.81
    beverloo = 4 / math.pi * 0.58 * 0.6 * rho * math.sqrt(g) * (outlet - 1.5 * d) ** 2.5
    print(f"beads in the hopper at the gate's opening: {m[np.searchsorted(t, 0.5)]:.4f} kg")
    print(f"mass flow rate {-slope:.4f} kg/s over t = {t[flowing][0]:.3f}..{t[flowing][-1]:.3f} s "
          f"(Beverloo's estimate {beverloo:.4f} kg/s)")


if __name__ == "__main__":
    main()
