"""Minimal cable tensions along a motion: Mustafa et al.'s optimised 3-3 layout lifting a 2 kg arm.

The arm, held at shoulder height, swings from pointing sideways (tilt θ = 0°: the humerus along
the lateral axis z of Mustafa et al.'s base frame) towards the front (θ = 90°: anterior, x) and on to
θ = 120° (tilt azimuth φ = 0°, no torsion); the cables hold its weight with tensions between
5 N and 300 N. At every pose the smallest total tension that balances the arm is printed. Writes
``tensions-along-motion.png``.
"""

import matplotlib
import numpy as np
from _common import OUT

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from exoopt.cable.layout import layout_3_3
from exoopt.cable.pose import tilt_torsion_matrix
from exoopt.cable.statics import arm_moment, structure_matrix
from exoopt.cable.tensions import minimal_tensions

layout = layout_3_3(r1=398.0, r2=103.0, d1=148.0, d2=96.0)  # mm, Mustafa et al.'s optimum
theta = np.radians(np.arange(0.0, 121.0, 10.0))
R = tilt_torsion_matrix(np.zeros_like(theta), theta, np.zeros_like(theta))
A, _ = structure_matrix(R, layout)
w = arm_moment(R, mass_kg=2.0, com_mm=150.0)  # N m
res = minimal_tensions(A, w, t_min=5.0, t_max=300.0, norm=1)
feasible, T = res.feasible, res.tensions  # (n,) bool; (n, m) N, NaN where infeasible
print(" theta  " + "  ".join(f"   t{k + 1}" for k in range(layout.m)) + "   total (N)")
for th, ok, t in zip(np.degrees(theta), feasible, T, strict=True):
    row = "  ".join(f"{v:5.1f}" for v in t) + f"   {t.sum():6.1f}" if ok else "no tensions within 5-300 N"
    print(f"{th:5.0f}°  {row}")

fig, ax = plt.subplots(figsize=(7, 4.2), dpi=100)
styles = ["-", "--", "-.", ":", "-", "--"]
for k in range(layout.m):
    ax.plot(np.degrees(theta), T[:, k], ls=styles[k % 6], marker="osD^v<"[k % 6], ms=4, label=f"t{k + 1}")
ax.set_xlabel("tilt θ (°): 0° arm sideways, 90° arm forward, at shoulder height (φ = 0°, σ = 0°)")
ax.set_ylabel("minimal tension (N)")
ax.set_title("3-3 layout r1 398, r2 103, d1 148, d2 96 mm; 2 kg arm, centre of mass 150 mm; 5-300 N", fontsize=9)
ax.grid(True, color="0.9")
ax.legend(ncol=3, fontsize=8, frameon=False)
fig.tight_layout()
fig.savefig(OUT / "tensions-along-motion.png")
print(f"picture: {OUT / 'tensions-along-motion.png'}")
