"""Pictures (top floor: nothing in the numerics imports this module)."""

from __future__ import annotations

import os

import numpy as np

from exoopt.fileio import atomic_write

#: Outcome colours of the ROM map.
COLOURS = {
    0: ("#1a9850", "reached"),
    1: ("#9e9e9e", "unreachable"),
    2: ("#e66101", "colliding"),
    3: ("#5e3c99", "singular"),
}


def lambert_lateral(e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lambert azimuthal equal-area projection centred on the lateral direction (+x).

    ``e`` is ``(n, 3)`` unit elbow directions in the torso frame; returns plot
    coordinates with anterior (+y) to the right and superior (+z) up. The disc
    has radius 2; its rim is the medial direction (-x).
    """
    k = np.sqrt(2.0 / np.maximum(1.0 + e[:, 0], 1e-12))
    return k * e[:, 1], k * e[:, 2]


def plot_rom_map(samples, ps, result, path: str | os.PathLike[str]) -> None:
    """Draw the elbow directions of the human-feasible task samples coloured by outcome."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    act = samples.active
    e = -samples.R[act][:, :, 2]
    x, y = lambert_lateral(e)
    code = ps.code[act]
    fig, ax = plt.subplots(figsize=(7.2, 7.2), dpi=110)
    for c, (col, label) in COLOURS.items():
        m = code == c
        big = c != 0  # failures drawn larger, on top of the reached samples
        ax.scatter(
            x[m],
            y[m],
            s=10 if big else 4,
            c=col,
            alpha=0.9 if big else 0.5,
            linewidths=0,
            label=f"{label} ({int(m.sum())})",
            zorder=2 if big else 1,
        )
    t = np.linspace(0, 2 * np.pi, 361)
    for ang in (30, 60, 90, 120, 150):
        r = 2.0 * np.sin(np.radians(ang) / 2.0)
        ax.plot(r * np.cos(t), r * np.sin(t), color="0.85", lw=0.6, zorder=0)
        ax.text(r * np.cos(np.radians(-45)), r * np.sin(np.radians(-45)), f"{ang}°", color="0.55", fontsize=7)
    ax.plot(2 * np.cos(t), 2 * np.sin(t), color="0.5", lw=0.8)
    for lab, (px, py) in {
        "anterior": (1.45, 0),
        "posterior": (-1.45, 0),
        "superior": (0, 1.45),
        "inferior": (0, -1.45),
    }.items():
        ax.annotate(lab, (px, py), color="0.4", fontsize=8, ha="center", va="center")
    ax.set_aspect("equal")
    ax.set_xlim(-2.1, 2.1)
    ax.set_ylim(-2.1, 2.1)
    ax.set_xticks([])
    ax.set_yticks([])
    d = result.design_deg
    ax.set_title(
        f"ROM {result.rom_percent:.2f} %  (mode {result.mode}, ε {result.eps:g}, task {result.task})\n"
        f"design a0x {d['a0x']:g}°, a0y {d['a0y']:g}°, a1 {d['a1']:g}°, a2 {d['a2']:g}°, a3 {d['a3']:g}°\n"
        "elbow direction, equal-area projection centred laterally (rings: angle from lateral)",
        fontsize=9,
    )
    ax.legend(loc="lower left", fontsize=8, markerscale=3, frameon=False)
    fig.tight_layout()
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png")
    plt.close(fig)


def plot_cable_workspace(result, path: str | os.PathLike[str], title: str = "") -> None:
    """Cylindrical workspace plot (seed 001 Figs. 10 and 12).

    Feature points ``(theta cos phi, theta sin phi, sigma)`` (degrees) of the
    force-closed elements inside the shoulder workspace, coloured by SCI; right: the
    cross-section of the disc nearest sigma = 0, with the workspace boundary.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    part = result.partition
    ok = result.force_closure & result.in_workspace
    th, ph, sg = np.degrees(part.theta), part.phi, np.degrees(part.sigma)
    x, y = th * np.cos(ph), th * np.sin(ph)
    fig = plt.figure(figsize=(12, 5.6), dpi=100)
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    sc = ax.scatter(
        x[ok],
        y[ok],
        sg[ok],
        c=result.sci[ok],
        cmap="viridis",
        vmin=0,
        vmax=max(0.05, result.sci[ok].max(initial=0)),
        s=2,
        alpha=0.5,
    )
    ax.set_xlabel("θ cos φ (°)")
    ax.set_ylabel("θ sin φ (°)")
    ax.set_zlabel("σ (°)")
    ax.set_title(f"{title}\nWMI {result.wmi:.3f}, GSCI {result.gsci:.3f}", fontsize=10)
    fig.colorbar(sc, ax=ax, shrink=0.6, label="SCI")
    ax2 = fig.add_subplot(1, 2, 2)
    levels = np.unique(sg)
    mid = levels[np.argmin(np.abs(levels))]
    disc = sg == mid
    ax2.scatter(x[disc & ~result.in_workspace], y[disc & ~result.in_workspace], s=6, c="0.9")
    ax2.scatter(
        x[disc & result.in_workspace & ~ok],
        y[disc & result.in_workspace & ~ok],
        s=6,
        c="#d7301f",
        label="not force-closed",
    )
    sc2 = ax2.scatter(
        x[disc & ok],
        y[disc & ok],
        s=6,
        c=result.sci[disc & ok],
        cmap="viridis",
        vmin=sc.get_clim()[0],
        vmax=sc.get_clim()[1],
    )
    ax2.set_aspect("equal")
    ax2.set_xlabel("θ cos φ (°)  (φ from anterior x towards superior y)")
    ax2.set_ylabel("θ sin φ (°)")
    ax2.set_title(f"disc σ = {mid:.1f}°; grey: outside the shoulder workspace", fontsize=10)
    ax2.legend(loc="lower left", fontsize=8, frameon=False)
    del sc2
    fig.tight_layout()
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png")
    plt.close(fig)


def plot_convergence(history, path: str | os.PathLike[str], objective: str = "objective", title: str = "") -> None:
    """Best and mean objective per generation of each stage (like seed 000's Fig. 6).

    ``history`` is a list of dicts with ``stage, generation, n_evaluations, best, mean``
    (the rows of ``history.csv``); the x axis counts evaluations so that stages line up.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.5), dpi=110)
    stages: list[str] = []
    for h in history:
        if h["stage"] not in stages:
            stages.append(h["stage"])
    offset = 0
    colours = plt.get_cmap("tab10")
    for k, st in enumerate(stages):
        rows = [h for h in history if h["stage"] == st]
        n = np.array([h["n_evaluations"] for h in rows], float) + offset
        best = np.array([h["best"] for h in rows], float)
        mean = np.array([h["mean"] for h in rows], float)
        ax.plot(n, best, color=colours(k), lw=1.8, label=f"{st}: best")
        if np.any(np.isfinite(mean)) and st not in ("pattern",):
            ax.plot(n, mean, color=colours(k), lw=1.0, ls="--", label=f"{st}: mean")
        offset = int(n[-1]) if n.size else offset
    ax.set_xlabel("designs evaluated")
    ax.set_ylabel(objective)
    ax.grid(True, color="0.9")
    ax.legend(fontsize=8, frameon=False, loc="lower right")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png")
    plt.close(fig)


def plot_pareto(rows, x: str, y: str, path: str | os.PathLike[str], points=None, title: str = "") -> None:
    """A Pareto front: ``y`` against ``x`` from ``rows`` (dicts), with optional reference
    ``points`` (``[(x, y, label), ...]``, e.g. seed 000's Table 3 designs under the same model)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5), dpi=110)
    xs = np.array([r[x] for r in rows], float)
    ys = np.array([r[y] for r in rows], float)
    o = np.argsort(xs)
    ax.step(xs[o], ys[o], where="post", color="#1a9850", lw=1.2)
    ax.plot(xs[o], ys[o], "o", color="#1a9850", ms=3, label=f"front ({len(rows)} designs)")
    for px, py, lab in points or []:
        ax.plot([px], [py], "s", color="#5e3c99", ms=6)
        ax.annotate(lab, (px, py), textcoords="offset points", xytext=(5, -10), fontsize=7, color="#5e3c99")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.grid(True, color="0.9")
    ax.legend(fontsize=8, frameon=False)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png")
    plt.close(fig)


def plot_cable_poses(poses_deg, force_closure, sci, path: str | os.PathLike[str], title: str = "") -> None:
    """The given poses of ``exoopt cable --poses``: force closure and SCI at each.

    Left: ``(theta cos phi, theta sin phi)`` (degrees) of every pose; right: sigma against
    theta. Force-closed poses are coloured by SCI on a fixed 0-1 scale, the others drawn as
    grey crosses.

    Parameters
    ----------
    poses_deg : ndarray, shape (n, 3)
        ``phi, theta, sigma`` in degrees.
    force_closure : ndarray of bool, shape (n,)
    sci : ndarray, shape (n,)
    path : path-like
        The PNG written (atomically).
    title : str
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    P = np.asarray(poses_deg, float)
    fc = np.asarray(force_closure, bool)
    s = np.asarray(sci, float)
    ph, th, sg = np.radians(P[:, 0]), P[:, 1], P[:, 2]
    x, y = th * np.cos(ph), th * np.sin(ph)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 5), dpi=100)
    sc = None
    for ax, (u, v) in ((ax1, (x, y)), (ax2, (th, sg))):
        if np.any(~fc):
            ax.scatter(u[~fc], v[~fc], marker="x", s=24, c="0.45", label="not force-closed")
        if np.any(fc):
            sc = ax.scatter(u[fc], v[fc], s=22, c=s[fc], cmap="viridis", vmin=0.0, vmax=1.0, label="force-closed")
        if np.any(~fc):
            ax.legend(loc="lower left", fontsize=8, frameon=False)
    ring = np.linspace(0.0, 2.0 * np.pi, 181)
    for r in (90.0, 180.0):
        ax1.plot(r * np.cos(ring), r * np.sin(ring), lw=0.6, c="0.75", zorder=0)
        ax1.annotate(f"θ = {r:g}°", (r * 0.7071, r * 0.7071), fontsize=7, color="0.5")
    ax1.set_xlim(-185, 185)
    ax1.set_ylim(-185, 185)
    ax1.set_aspect("equal")
    ax1.set_xlabel("θ cos φ (°)")
    ax1.set_ylabel("θ sin φ (°)")
    ax2.set_xlim(0, 180)
    ax2.set_ylim(-180, 180)
    ax2.set_xlabel("tilt θ (°)")
    ax2.set_ylabel("torsion σ (°)")
    if sc is not None:
        fig.colorbar(sc, ax=ax2, label="SCI")
    fig.suptitle(f"{title}\nforce closure at {int(fc.sum())} of {len(fc)} poses", fontsize=10)
    fig.tight_layout()
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png")
    plt.close(fig)
