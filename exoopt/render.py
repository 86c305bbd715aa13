"""Pictures of the mechanisms themselves (top floor, like `exoopt.plotting`).

- [`exo_scene()`][exoopt.render.exo_scene] / [`exo_figure()`][exoopt.render.exo_figure]: a 3R exoskeleton design on the
  shoulder sphere at
  one humerus orientation -- the torso frame, the humerus (and the forearm direction, which
  shows the humeral rotation), the three joint axes and the three arc links -- from
  `exoopt.exo.kinematics` (inverse kinematics, joint axes);
- [`cable_scene()`][exoopt.render.cable_scene] / [`cable_figure()`][exoopt.render.cable_figure]: a cable layout at one
  tilt-and-torsion pose --
  both rings, the attachment points and the cables -- from `exoopt.cable.layout` and
  `exoopt.cable.pose`;
- [`humerus_from_angles()`][exoopt.render.humerus_from_angles]: a humerus orientation from the elbow's azimuth and
  elevation and
  the humeral rotation (degrees), through Carmichael & Liu's humerus angles
  ([`exoopt.human.rom.humerus_matrix()`][exoopt.human.humerus_matrix]).

Frames: Carmichael & Liu's torso frame G (x lateral, y anterior, z superior) for the exoskeleton, seed
001's base frame B (x anterior, y superior, z lateral) for the cable mechanism; see
``docs/conventions.md``. Degrees at the surface, radians inside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exoopt.cable.interference import Interference
from exoopt.cable.layout import CableLayout
from exoopt.cable.pose import tilt_torsion_matrix
from exoopt.exo.collision import direction_from_angles
from exoopt.exo.design import Design
from exoopt.exo.kinematics import inverse_kinematics, joint_axes
from exoopt.exo.margins import sigma_min_from_gram
from exoopt.human.rom import human_feasibility, humerus_angles, humerus_matrix

__all__ = [
    "CableScene",
    "ExoScene",
    "cable_figure",
    "cable_scene",
    "exo_figure",
    "exo_scene",
    "humerus_from_angles",
]

Array = NDArray[np.float64]

#: Camera (elevation, azimuth) in degrees of the exoskeleton picture: from anterior-lateral, slightly above.
VIEW = (18.0, 35.0)
#: Camera of the cable picture (vertical axis: y superior).
CABLE_VIEW = (25.0, 160.0)


def humerus_from_angles(azimuth_deg: float, elevation_deg: float, rotation_deg: float) -> Array:
    """Humerus orientation ``R_H`` (3, 3) from the elbow direction and the humeral rotation.

    Parameters
    ----------
    azimuth_deg : float
        Elbow direction's azimuth in the horizontal plane, from lateral (+x) towards anterior
        (+y), degrees (the convention of ``--azimuth`` and the task regions).
    elevation_deg : float
        Its elevation above the horizontal plane, degrees in ``[-90, 90]`` (-90: arm hanging).
    rotation_deg : float
        Humeral rotation ``phi_R`` of Carmichael & Liu's humerus angles (eq. (1)), degrees: the twist
        about the humerus, 0 where ``R_H = Ry(-phi_A) Rx(phi_F)``.

    Returns
    -------
    ndarray, shape (3, 3)
        ``R_H = Ry(-phi_A) Rx(phi_F) Rz(-phi_R)`` whose elbow direction ``-R_H[:, 2]`` is the
        one given.
    """
    if not -90.0 <= elevation_deg <= 90.0:
        raise ValueError(f"elevation {elevation_deg:g} deg must be in [-90, 90]")
    for name, v in (("azimuth", azimuth_deg), ("rotation", rotation_deg)):
        if not math.isfinite(v):
            raise ValueError(f"{name} {v} is not finite")
    e = np.asarray(direction_from_angles(azimuth_deg, elevation_deg))
    z = -e
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    frame = np.stack([x, np.cross(z, x), z], 1)  # any orientation with this elbow direction
    phi_a, phi_f, _ = humerus_angles(frame)[0]
    return humerus_matrix(phi_a, phi_f, math.radians(rotation_deg))


def _arc(a: Array, b: Array, n: int = 40) -> Array:
    """Points ``(n, 3)`` along the minor great-circle arc from unit vector ``a`` to ``b``."""
    ang = math.acos(float(np.clip(a @ b, -1.0, 1.0)))
    if ang < 1e-9:
        return np.repeat(a[None, :], n, 0)
    t = np.linspace(0.0, 1.0, n)[:, None]
    return (np.sin((1.0 - t) * ang) * a + np.sin(t * ang) * b) / math.sin(ang)


@dataclass(frozen=True)
class ExoScene:
    """What [`exo_figure()`][exoopt.render.exo_figure] draws (torso frame, unit vectors from the shoulder centre).

    Attributes
    ----------
    R_H : ndarray, shape (3, 3)
        Humerus orientation.
    theta : ndarray, shape (3,)
        Joint angles (rad) of the IK solution; meaningless where not ``reachable``.
    reachable : bool
        Eq. (5) holds in the mode drawn.
    axes : ndarray, shape (3, 3)
        Rows ``z0, z1, z2``: the joint axes (only ``z0`` is meaningful when not reachable).
    elbow : ndarray, shape (3,)
        Elbow direction ``-R_H[:, 2]`` (the humerus, shoulder to elbow).
    forearm : ndarray, shape (3,)
        ``R_H[:, 1]``, elbow towards wrist: shows the humeral rotation.
    cuff : ndarray, shape (3,)
        ``R_H[:, 0]``, where link 3 meets the humerus (``z2`` is ``|a3|`` from it, eq. (4)).
    sigma_min : float
        Smallest singular value of ``J = [z0 z1 z2]`` (eq. 8); 0 when not reachable.
    human_feasible : bool
        The orientation is inside the healthy human range (eq. (1) and the humerus-torso check).
    """

    R_H: Array
    theta: Array
    reachable: bool
    axes: Array
    elbow: Array
    forearm: Array
    cuff: Array
    sigma_min: float
    human_feasible: bool


def exo_scene(design: Design, R_H: ArrayLike, mode: int) -> ExoScene:
    """The exoskeleton ``design`` at humerus orientation ``R_H`` ((3, 3), torso frame) in IK ``mode``."""
    R = np.asarray(R_H, float)
    if R.shape != (3, 3):
        raise ValueError(f"R_H must be a (3, 3) rotation, got shape {R.shape}")
    theta, ok = inverse_kinematics(design, R, mode)
    reachable = bool(ok)
    if reachable:
        z0, z1, z2 = (np.asarray(v, float) for v in joint_axes(design, theta))
        s = float(sigma_min_from_gram(z0 @ z1, z1 @ z2, z0 @ z2))
    else:
        z0 = np.asarray(joint_axes(design, np.zeros(3))[0], float)
        z1 = z2 = np.full(3, np.nan)
        s = 0.0
    return ExoScene(
        R_H=R,
        theta=np.asarray(theta, float),
        reachable=reachable,
        axes=np.stack([z0, z1, z2]),
        elbow=-R[:, 2],
        forearm=R[:, 1],
        cuff=R[:, 0],
        sigma_min=s,
        human_feasible=bool(human_feasibility(R[None]).feasible[0]),
    )


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _sphere(ax: Any, radius: float = 1.0) -> None:
    u = np.linspace(0, 2 * np.pi, 25)
    v = np.linspace(0, np.pi, 13)
    ax.plot_wireframe(
        radius * np.outer(np.cos(u), np.sin(v)),
        radius * np.outer(np.sin(u), np.sin(v)),
        radius * np.outer(np.ones_like(u), np.cos(v)),
        color="0.85",
        lw=0.4,
    )


def _line(ax: Any, a: ArrayLike, b: ArrayLike, gid: str | None = None, **kw: Any) -> Any:
    a, b = np.asarray(a, float), np.asarray(b, float)
    (ln,) = ax.plot([a[0], b[0]], [a[1], b[1]], [a[2], b[2]], **kw)
    if gid is not None:
        ln.set_gid(gid)
    return ln


def exo_figure(design: Design, R_H: ArrayLike, mode: int, pose_text: str = "") -> Any:
    """3-D picture of [`exo_scene()`][exoopt.render.exo_scene] (a matplotlib Figure; lines carry gids ``humerus``,
    ``forearm``, ``axis-z0`` …, ``link-1`` …, for tests and re-use)."""
    sc = exo_scene(design, R_H, mode)
    plt = _pyplot()
    fig = plt.figure(figsize=(8.4, 8.0), dpi=100)
    ax = fig.add_subplot(projection="3d")
    _sphere(ax)
    for vec, name, col in (
        ((1.45, 0, 0), "lateral +x", "#d62728"),
        ((0, 1.45, 0), "anterior +y", "#2ca02c"),
        ((0, 0, 1.45), "superior +z", "#1f77b4"),
    ):
        _line(ax, (0, 0, 0), vec, color=col, lw=1.2)
        ax.text(*(1.08 * np.asarray(vec)), name, color=col, fontsize=9)
    _line(ax, (0, 0, 0), (-1.45, 0, 0), color="#d62728", lw=1.0, ls=":")
    ax.text(-1.55, 0, 0, "medial −x (torso)", color="#d62728", fontsize=8)
    hum = 1.7 * sc.elbow
    _line(ax, (0, 0, 0), hum, gid="humerus", color="black", lw=5, solid_capstyle="round", label="humerus")
    _line(ax, hum, hum + 0.6 * sc.forearm, gid="forearm", color="0.45", lw=3.5, label="forearm (humeral rotation)")
    ax.text(*(hum * 1.05), "elbow", fontsize=9)
    z0, z1, z2 = sc.axes
    _line(ax, 1.0 * z0, 1.35 * z0, gid="base", color="#7a6546", lw=4, label="base mount (fixed to the torso)")
    colours = ("#e66101", "#5e3c99", "#1b9e77")
    if sc.reachable:
        for k, (z, col) in enumerate(zip(sc.axes, colours, strict=True)):
            _line(ax, (0, 0, 0), 1.2 * z, gid=f"axis-z{k}", color=col, lw=1.2, ls="--")
            ax.scatter(*z, color=col, s=40, depthshade=False)
            ax.text(*(1.28 * z), f"z{k}: joint {k + 1}", color=col, fontsize=9, ha="center")
        for k, (a, b) in enumerate(((z0, z1), (z1, z2), (z2, sc.cuff))):
            p = _arc(a, b)
            (ln,) = ax.plot(p[:, 0], p[:, 1], p[:, 2], color=colours[k], lw=4.5, label=f"link {k + 1}")
            ln.set_gid(f"link-{k + 1}")
        ax.scatter(*sc.cuff, color="black", s=30, marker="s", depthshade=False)
        ax.text(*(1.15 * sc.cuff), "cuff", fontsize=8, ha="center")
        th = np.degrees(sc.theta)
        state = f"joint angles θ1 {th[0]:.1f}°, θ2 {th[1]:.1f}°, θ3 {th[2]:.1f}°;  σ_min(J) {sc.sigma_min:.3f}"
    else:
        _line(ax, (0, 0, 0), 1.2 * z0, gid="axis-z0", color=colours[0], lw=1.2, ls="--")
        ax.text(*(1.25 * z0), "joint 1 (z0)", color=colours[0], fontsize=9)
        state = f"NOT REACHABLE in mode {mode} (eq. (5)): no links drawn"
    human = "inside" if sc.human_feasible else "OUTSIDE"
    d = design.as_dict_deg()
    ax.set_title(
        f"3R exoskeleton a0x {d['a0x']:g}°, a0y {d['a0y']:g}°, a1 {d['a1']:g}°, a2 {d['a2']:g}°, a3 {d['a3']:g}°, "
        f"mode {mode}\n{pose_text + ';  ' if pose_text else ''}{human} the healthy human range\n{state}",
        fontsize=9,
    )
    fig.legend(loc="lower center", ncol=3, fontsize=8, frameon=False)
    lim = 1.3
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_box_aspect((1, 1, 1), zoom=1.25)
    ax.set_axis_off()  # the torso frame's three arrows, labelled, replace the box
    ax.view_init(elev=VIEW[0], azim=VIEW[1])
    fig.subplots_adjust(left=0, right=1, bottom=0.08, top=0.9)
    return fig


#: Colour of a cable that interferes with the arm or another cable.
CABLE_INTERFERING_COLOUR = "#d7191c"


@dataclass(frozen=True)
class CableScene:
    """What [`cable_figure()`][exoopt.render.cable_figure] draws (base frame, mm).

    Attributes
    ----------
    R : ndarray, shape (3, 3)
        Pose ``Rz(phi) Ry(theta) Rz(-phi) Rz(sigma)``.
    base : ndarray, shape (m, 3)
        Base attachment point of each cable.
    platform : ndarray, shape (m, 3)
        Platform attachment point of each cable at the pose, ``R P``.
    force_closed : bool
        The cables force-close the pose (`exoopt.cable.kernels.closure.fc_sci_batch()`).
    sci : float
        Its stiffness conditioning index, eq. (3) (0 when not force-closed).
    arm_margin : ndarray, shape (m,)
        Cable-arm margin of each cable (mm,
        [`pose_margins`][exoopt.cable.interference.pose_margins]).
    cable_margin : ndarray, shape (k,)
        Cable-cable margin of each pair of cables that share no attachment point (mm).
    interfering : ndarray of bool, shape (m,)
        The cable crosses the arm's capsule or comes too close to another cable.
    """

    R: Array
    base: Array
    platform: Array
    force_closed: bool
    sci: float
    arm_margin: Array
    cable_margin: Array
    interfering: NDArray[np.bool_]


def interference_text(sc: CableScene) -> str:
    """``"cables t1, t4 interfere"`` (or ``"no interference"``) for a scene."""
    bad = [f"t{k + 1}" for k in np.flatnonzero(sc.interfering)]
    if not bad:
        return "no interference"
    return f"cable{'s' if len(bad) > 1 else ''} {', '.join(bad)} interfere{'' if len(bad) > 1 else 's'}"


def cable_scene(
    layout: CableLayout, phi: float, theta: float, sigma: float, interference: Interference | None = None
) -> CableScene:
    """The cable ``layout`` at the pose ``(phi, theta, sigma)`` (rad); interference is checked
    against ``interference`` (default geometry when None)."""
    from exoopt.cable.interference import disjoint_pairs, pose_margins
    from exoopt.cable.kernels.closure import fc_sci_batch

    geo = Interference() if interference is None else interference
    R = np.asarray(tilt_torsion_matrix(phi, theta, sigma), float)
    P, B = layout.cable_platform_points(), layout.cable_base_points()
    fc, sci = fc_sci_batch(np.array([phi], float), np.array([theta], float), np.array([sigma], float), P, B)
    arm, cab = (v[0] for v in pose_margins(R[None], layout, geo))
    bad = arm < 0.0
    for (i, j), mg in zip(disjoint_pairs(layout.cables), cab, strict=True):
        if mg < 0.0:
            bad[i] = bad[j] = True
    return CableScene(R, B, P @ R.T, bool(fc[0]), float(sci[0]), arm, cab, bad)


def cable_figure(
    layout: CableLayout,
    phi: float,
    theta: float,
    sigma: float,
    title: str = "",
    interference: Interference | None = None,
) -> Any:
    """3-D picture of [`cable_scene()`][exoopt.render.cable_scene] with the rings, attachment points and cables
    (cable lines carry gids ``cable-1`` …; a cable that crosses the arm's capsule or comes too close
    to another cable is drawn red); the title gives the pose's force closure, SCI and interference."""
    from matplotlib.ticker import MaxNLocator

    sc = cable_scene(layout, phi, theta, sigma, interference)
    plt = _pyplot()
    fig = plt.figure(figsize=(8.4, 8.0), dpi=100)
    ax = fig.add_subplot(projection="3d")
    t = np.linspace(0, 2 * np.pi, 121)

    def ring(points: Array, R: Array, colour: str, label: str) -> None:
        r = float(np.mean(np.hypot(points[:, 0], points[:, 1])))
        z = float(np.mean(points[:, 2]))
        if np.ptp(np.hypot(points[:, 0], points[:, 1])) < 1e-9 and np.ptp(points[:, 2]) < 1e-9:
            c = np.stack([r * np.cos(t), r * np.sin(t), np.full_like(t, z)], 1) @ R.T
            ax.plot(c[:, 0], c[:, 1], c[:, 2], color=colour, lw=2.0, label=label)

    ring(layout.base, np.eye(3), "#7a6546", "base ring (on the torso)")
    ring(layout.platform, sc.R, "#1f78b4", "platform ring (on the upper arm)")
    bp, pp = layout.base, layout.platform @ sc.R.T
    ax.scatter(bp[:, 0], bp[:, 1], bp[:, 2], color="#7a6546", s=40, marker="s", depthshade=False)
    ax.scatter(pp[:, 0], pp[:, 1], pp[:, 2], color="#1f78b4", s=40, marker="o", depthshade=False)
    first_ok = first_bad = True
    for k, (b, p) in enumerate(zip(sc.base, sc.platform, strict=True)):
        bad = bool(sc.interfering[k])
        label = None
        if bad and first_bad:
            label, first_bad = "cables that interfere (arm or another cable)", False
        elif not bad and first_ok:
            label, first_ok = "cables", False
        colour = CABLE_INTERFERING_COLOUR if bad else "#e66101"
        _line(ax, b, p, gid=f"cable-{k + 1}", color=colour, lw=2.2 if bad else 1.4, label=label)
        mid = 0.5 * (b + p)
        ax.text(*mid, f"t{k + 1}", fontsize=8, color=colour if bad else "#a04000")
    size = float(max(np.abs(bp).max(), np.abs(pp).max(), 100.0))
    arm = sc.R[:, 2] * 1.4 * max(float(np.max(np.abs(layout.platform[:, 2]))), 0.5 * size)
    _line(ax, (0, 0, 0), arm, gid="humerus", color="black", lw=5, solid_capstyle="round", label="humerus (z′)")
    ax.scatter([0], [0], [0], color="black", s=30, depthshade=False)
    ax.text(0, 0, 0, "  shoulder centre", fontsize=8)
    state = f"force-closed, SCI {sc.sci:.3f}" if sc.force_closed else "NOT force-closed at this pose"
    if np.any(sc.interfering):
        state += "; " + interference_text(sc) + " (red)"
    pose = f"pose φ {math.degrees(phi):g}°, θ {math.degrees(theta):g}°, σ {math.degrees(sigma):g}°"
    ax.set_title(f"{title}\n{pose}: {state}", fontsize=9)
    lim = 1.1 * size
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x anterior (mm)")
    ax.set_ylabel("y superior (mm)")
    ax.set_zlabel("z lateral (mm)")
    ax.view_init(elev=CABLE_VIEW[0], azim=CABLE_VIEW[1], vertical_axis="y")
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))
    ax.tick_params(labelsize=7)
    fig.legend(loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.subplots_adjust(left=0.02, right=0.95, bottom=0.07, top=0.9)
    return fig
