"""Mustafa et al.'s optimised 3-3 rehabilitator: workspace indices, and minimal tensions holding a 2 kg arm."""

import numpy as np

from exoopt.cable.kernels.min_tensions import min_tensions_batch, tension_faces
from exoopt.cable.layout import layout_3_3
from exoopt.cable.pose import tilt_torsion_matrix
from exoopt.cable.statics import arm_moment, structure_matrix
from exoopt.cable.workspace import evaluate_workspace

layout = layout_3_3(r1=398.0, r2=103.0, d1=148.0, d2=96.0)  # mm
ws = evaluate_workspace(layout, n=25)
print(f"WMI {ws.wmi:.3f}, GSCI {ws.gsci:.3f} over {ws.in_workspace.sum()} poses of the shoulder workspace")

# arm at shoulder height, 60 deg from sideways towards the front (phi = 0, theta = 60 deg), and sideways (theta = 1 deg)
phi, theta, sigma = np.radians([0.0, 0.0]), np.radians([60.0, 1.0]), np.radians([0.0, 0.0])
R = tilt_torsion_matrix(phi, theta, sigma)
A, _ = structure_matrix(R, layout)
w = arm_moment(R, mass_kg=2.0, com_mm=150.0)  # N m
feasible, T = min_tensions_batch(A, w, 5.0, 300.0, tension_faces(layout.m, 1), 1)
for ok, t in zip(feasible, T, strict=True):
    print("infeasible" if not ok else f"tensions {np.round(t, 1)} N, total {t.sum():.1f} N")
