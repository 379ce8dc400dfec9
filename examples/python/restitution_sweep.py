"""A parameter sweep from Python: the rebound of a bead dropped on a plane for several
coefficients of restitution, measured from the bead's velocity and plotted against the value
asked for (Hertz–Mindlin with exact restitution: the points lie on the diagonal).

    python3 examples/python/restitution_sweep.py [--out DIR]

Writes DIR/restitution.png (matplotlib) and prints the table.
"""

import argparse
import os

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt
import numpy as np

import cascade


def measured_restitution(e, out):
    drop = cascade.World(
        out=out,
        simulation=dict(dt=5e-7, steps=3000, gravity=[0, 0, 0], contact_law="hertz-mindlin"),
        domain={"min": [-0.01, -0.01, 0], "max": [0.01, 0.01, 0.02]},
        materials=[dict(name="glass", density=2500, youngs_modulus=6e9, poisson_ratio=0.25, restitution=e,
                        friction=0.0)],
        particles=[dict(material="glass", radius=1e-3, position=[0, 0, 1.2e-3], velocity=[0, 0, -0.5])],
        walls=[dict(type="plane", point=[0, 0, 0], normal=[0, 0, 1], material="glass")],
        output=dict(every=3000),
    )
    drop.run()  # the bead has left the plane long before the end
    return drop.spheres.vz[0] / 0.5


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out-restitution")
    args = parser.parse_args()
    asked = np.array([0.1, 0.3, 0.5, 0.7, 0.9])
    got = np.array([measured_restitution(e, os.path.join(args.out, f"e{e:.1f}")) for e in asked])
    for e, m in zip(asked, got):
        print(f"restitution asked {e:.2f}, measured {m:.5f}")
    fig, ax = plt.subplots(figsize=(4, 4))
    ax.plot([0, 1], [0, 1], color="0.7", lw=1)
    ax.plot(asked, got, "o")
    ax.set_xlabel("restitution asked")
    ax.set_ylabel("rebound / impact speed")
    ax.set_title("Hertz–Mindlin, bead on a plane")
    fig.tight_layout()
    path = os.path.join(args.out, "restitution.png")
    fig.savefig(path, dpi=120)
    print("plot:", path)


if __name__ == "__main__":
    main()
