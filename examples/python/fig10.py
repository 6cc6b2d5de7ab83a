"""The paper's Fig. 10: a line through a wrist singularity at 0.4 m/s, with and without the SAS, and the joint
velocities plotted with matplotlib.

    python examples/python/fig10.py [--out fig10.png]

matplotlib is optional (`pip install matplotlib`; scripts/test-all.sh does not install it): without it the
example prints the numbers and says so instead of plotting.
"""

import argparse

import numpy as np

import wristpass as wp

parser = argparse.ArgumentParser()
parser.add_argument("--out", default="fig10.png", help="PNG to write (with matplotlib)")
args = parser.parse_args()

text = wp.example("fig10")  # the same file as examples/fig10.toml
with_sas = wp.run(text)
without = wp.run(text, sas=False)
bound = with_sas.summary["joint_velocity_bound"][0]
for name, r in (("with the SAS", with_sas), ("without (plain IK)", without)):
    peak = np.abs(r.qd).max(axis=0)
    print(f"{name:>20}: feasible {r.feasible}, peak |qd| per joint {peak.round(2)} rad/s (bound {bound})")
print(f"largest orientation deviation with the SAS: {with_sas.deviation.max():.4f} rad")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed (pip install matplotlib): no plot written")
else:
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for ax, (title, r) in zip(axes, (("with the SAS", with_sas), ("without the SAS", without))):
        for j in (3, 4, 5):
            ax.plot(r.t, r.qd[:, j], label=f"q{j + 1}'")
        ax.axhline(bound, color="k", ls="--", lw=0.8)
        ax.axhline(-bound, color="k", ls="--", lw=0.8)
        ax.set_title(f"Fig. 10, {title}")
        ax.set_ylabel("rad/s")
        ax.legend()
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print("wrote", args.out)
