"""Write problems/rehab_exercise.csv: a 60-pose shoulder exercise for the cable rehabilitator.

Three movements of the right arm, 20 poses each, with humeral rotation along the way, in the
rehabilitator's tilt-and-torsion angles (degrees; base frame x anterior, y superior, z lateral;
the humerus axis z' points from the shoulder to the elbow):

1. flexion in the sagittal plane from 20 deg to 130 deg, the humerus rotating from 0 to 30 deg
   outwards;
2. abduction in the frontal plane from 20 deg to 120 deg, rotating from 10 deg to -30 deg;
3. a circular reach: the elbow circles a cone of half-angle 25 deg about a direction forward,
   up and out, the humerus rotating +-20 deg about its mean.

Run: ``python scripts/make_rehab_exercise.py [OUT.csv]``.
"""

from __future__ import annotations

import sys

import numpy as np


def tilt_angles(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tilt azimuth phi and tilt theta (deg) of unit humerus axes ``z`` ``(n, 3)``."""
    theta = np.degrees(np.arccos(np.clip(z[:, 2], -1.0, 1.0)))
    phi = np.degrees(np.arctan2(z[:, 1], z[:, 0]))
    return phi, theta


def exercise(n_each: int = 20) -> np.ndarray:
    """``(3 n_each, 3)`` poses ``phi, theta, sigma`` in degrees."""
    s = np.linspace(0.0, 1.0, n_each)
    # 1. flexion: z' = (sin a, -cos a, 0) with a the flexion angle
    a = np.radians(20.0 + 110.0 * s)
    flex = np.stack([np.sin(a), -np.cos(a), np.zeros_like(a)], 1)
    sig1 = 30.0 * s
    # 2. abduction: z' = (0, -cos b, sin b) with b the abduction angle (kept off the tilt's pole)
    b = np.radians(20.0 + 100.0 * s)
    abd = np.stack([np.full_like(b, 0.02), -np.cos(b), np.sin(b)], 1)
    abd /= np.linalg.norm(abd, axis=1, keepdims=True)
    sig2 = 10.0 - 40.0 * s
    # 3. circular reach about d0, half-angle 25 deg
    d0 = np.array([1.0, 0.25, 0.45])
    d0 /= np.linalg.norm(d0)
    u = np.cross(d0, [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(d0, u)
    c = 2.0 * np.pi * s
    h = np.radians(25.0)
    reach = np.cos(h) * d0 + np.sin(h) * (np.cos(c)[:, None] * u + np.sin(c)[:, None] * v)
    sig3 = -10.0 + 20.0 * np.sin(c)
    z = np.vstack([flex, abd, reach])
    phi, theta = tilt_angles(z)
    return np.stack([phi, theta, np.concatenate([sig1, sig2, sig3])], 1)


def main(out: str = "problems/rehab_exercise.csv") -> None:
    poses = exercise()
    with open(out, "w", encoding="utf-8") as fh:
        fh.write("phi,theta,sigma\n")
        for p in poses:
            fh.write(",".join(f"{v:.4f}" for v in p) + "\n")


if __name__ == "__main__":
    main(*sys.argv[1:])
