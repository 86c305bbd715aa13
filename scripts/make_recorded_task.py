"""Write problems/recorded_reaching.csv: 150 humerus orientations of three everyday reaching motions.

A stand-in for orientations recorded by motion capture (w,x,y,z quaternions of R_H in the torso
frame): a forward reach (flexion 10-95 deg with a little abduction), a reach to the side
(abduction 10-90 deg) and a hand-to-mouth motion (flexion 20-80 deg with internal rotation),
50 orientations each, smooth in time. Deterministic: running it again writes the same file.
Every orientation satisfies the healthy shoulder model (checked here).
"""

from pathlib import Path

import numpy as np

from exoopt.human.rom import human_feasibility, humerus_matrix
from exoopt.rotations import quaternion_from_matrix

t = np.linspace(0.0, 1.0, 50)
s = 0.5 - 0.5 * np.cos(np.pi * t)  # smooth start and stop
motions = [
    (np.radians(5 + 10 * s), np.radians(10 + 85 * s), np.radians(0 * s)),  # forward reach
    (np.radians(10 + 80 * s), np.radians(5 + 15 * s), np.radians(10 * s)),  # reach to the side
    (np.radians(10 + 15 * s), np.radians(20 + 60 * s), np.radians(-40 * s)),  # hand to mouth
]
R = np.concatenate([humerus_matrix(a, f, r) for a, f, r in motions])
assert human_feasibility(R).feasible.all(), "a recorded orientation is outside the healthy range"
q = quaternion_from_matrix(R)
q = np.where(q[:, :1] < 0, -q, q)
out = Path(__file__).resolve().parent.parent / "problems" / "recorded_reaching.csv"
lines = ["w,x,y,z"] + [",".join(f"{v:.12f}" for v in row) for row in q]
out.write_text("\n".join(lines) + "\n")
print(f"wrote {len(q)} orientations to {out}")
