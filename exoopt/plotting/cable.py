"""Pictures of the cable rehabilitator: its workspace (force closure and SCI) and per-pose results."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from exoopt.plotting.base import pyplot, save_figure


def layout_dimensions(layout: Any) -> str:
    """``r1 …, r2 …, d1 …, d2 … mm`` of a ring layout, or the cable count of a user layout."""
    b, p = np.asarray(layout.base), np.asarray(layout.platform)
    rb, rp = np.hypot(b[:, 0], b[:, 1]), np.hypot(p[:, 0], p[:, 1])
    if np.ptp(rb) < 1e-9 and np.ptp(rp) < 1e-9 and np.ptp(b[:, 2]) < 1e-9 and np.ptp(p[:, 2]) < 1e-9:
        return (
            f"{layout.name} layout, r1 {rb[0]:.1f}, r2 {rp[0]:.1f}, d1 {-b[0, 2]:.1f}, d2 {p[0, 2]:.1f} mm, "
            f"{layout.m} cables"
        )
    return f"{layout.name} layout, {layout.m} cables"


def _profile_text(limits: Any) -> str:
    lo, hi = limits.sigma_deg
    if limits.theta_max_profile is None:
        return f"workspace θ ≤ {limits.theta_max_deg:g}°, σ in [{lo:g}°, {hi:g}°]"
    t = np.asarray(limits.theta_max_profile[1], float)
    return (
        f"workspace θ ≤ θmax(φ) from a {t.size}-knot profile ({t.min():.0f}°–{t.max():.0f}°), σ in [{lo:g}°, {hi:g}°]"
    )


def plot_cable_workspace(
    result: Any,
    path: str | os.PathLike[str],
    title: str = "",
    layout: Any = None,
    limits: Any = None,
    n_slices: int = 5,
) -> None:
    """Write [`cable_workspace_figure()`][exoopt.plotting.cable_workspace_figure] to the PNG ``path`` (atomically)."""
    save_figure(cable_workspace_figure(result, title, layout, limits, n_slices), path)


def cable_workspace_figure(
    result: Any,
    title: str = "",
    layout: Any = None,
    limits: Any = None,
    n_slices: int = 5,
) -> Any:
    """Workspace picture of a cable layout: slices of the tilt-and-torsion cylinder at several σ.

    Each slice is the disc of the equi-volumetric partition (Mustafa et al. eq. (5)) nearest to its
    σ, drawn in the polar coordinates ``(θ cos φ, θ sin φ)`` (degrees; φ from anterior x
    towards superior y): every element a ring sector coloured by its SCI on the fixed scale
    0-1 (so two layouts' pictures compare), hatched where it lies in the workspace but is not
    force-closed, light grey outside the workspace, and (with interference) orange and hatched
    where it is force-closed but a cable crosses the arm or another cable; the workspace
    boundary θ_max(φ) is drawn.
    The last panel gives, per σ disc, the force-closed share of the workspace and the mean
    SCI there.

    Parameters
    ----------
    result : exoopt.cable.workspace.WorkspaceResult
    title : str
        First title line; by default the layout's dimensions when ``layout`` is given.
    layout : CableLayout, optional
        Its dimensions go into the title.
    limits : WorkspaceLimits, optional
        The workspace evaluated (boundary drawn and named in the title); the paper's box by default.
    n_slices : int
        Number of σ slices.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.collections import PatchCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Wedge

    from exoopt.cable.workspace import WorkspaceLimits

    plt = pyplot()
    if limits is None:
        limits = WorkspaceLimits()
    part = result.partition
    n = part.n
    ws, fc = np.asarray(result.in_workspace), np.asarray(result.force_closure)
    free_m = getattr(result, "interference_free", None)
    free = np.ones(fc.shape, bool) if free_m is None else np.asarray(free_m, bool)
    ok = fc & ws & free
    sg = np.degrees(part.sigma)
    levels = np.unique(sg)
    want = np.linspace(limits.sigma_deg[0], limits.sigma_deg[1], n_slices + 2)[1:-1]
    chosen = sorted({float(levels[np.argmin(np.abs(levels - w))]) for w in want})
    ncol = 3
    nrow = int(np.ceil((len(chosen) + 1) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(15.5, 5.0 * nrow + 0.6), dpi=100, squeeze=False)
    flat = list(axes.ravel())
    dth = 180.0 / n  # ring width (deg)
    phi_b = np.linspace(-np.pi, np.pi, 361)
    tb = np.degrees(limits.theta_max(phi_b))
    cmap = plt.get_cmap("viridis")
    stiff = getattr(result, "stiffness_feasible", None)
    shown_fail = shown_out = shown_stiff = shown_interf = False
    for ax, lev in zip(flat, chosen, strict=False):
        disc = np.flatnonzero(sg == lev)
        th = np.degrees(part.theta[disc])
        ph = np.degrees(part.phi[disc])
        ring = np.rint((2.0 * th / dth + 1.0) / 2.0).astype(int)  # theta = (2j - 1) dth / 2, j = 1..n
        width_phi = 360.0 / (4 * (2 * ring - 1))
        wedges = [
            Wedge((0.0, 0.0), j * dth, p - w / 2, p + w / 2, width=dth)
            for j, p, w in zip(ring, ph, width_phi, strict=True)
        ]
        sel_ok = ok[disc]
        sel_fail = ws[disc] & ~fc[disc]
        sel_out = ~ws[disc]
        sel_interf = ws[disc] & fc[disc] & ~free[disc]
        shown_interf |= bool(sel_interf.any())
        shown_fail |= bool(sel_fail.any())
        shown_out |= bool(sel_out.any())
        face = np.empty((disc.size, 4))
        face[sel_ok] = cmap(np.clip(result.sci[disc][sel_ok], 0.0, 1.0))
        face[sel_fail] = (1.0, 1.0, 1.0, 1.0)
        face[sel_out] = (0.88, 0.88, 0.88, 1.0)
        face[sel_interf] = (1.0, 0.87, 0.65, 1.0)
        pc = PatchCollection(wedges, facecolors=face, edgecolors="none", zorder=1)
        ax.add_collection(pc)
        fails = [w for w, f in zip(wedges, sel_fail, strict=True) if f]
        if fails:
            ax.add_collection(
                PatchCollection(fails, facecolors="white", edgecolors="#b2182b", hatch="xxxx", linewidths=0.0, zorder=2)
            )
        interf = [w for w, f in zip(wedges, sel_interf, strict=True) if f]
        if interf:  # force-closed, but a cable crosses the arm or another cable: orange, hatched
            ax.add_collection(
                PatchCollection(
                    interf,
                    facecolors=(1.0, 0.87, 0.65, 1.0),
                    edgecolors="#e66101",
                    hatch="////",
                    linewidths=0.0,
                    zorder=2,
                )
            )
        if stiff is not None:  # force-closed but not stiff enough under the load: dotted
            soft = sel_ok & ~np.asarray(stiff)[disc]
            st = [w for w, f in zip(wedges, soft, strict=True) if f]
            shown_stiff |= bool(st)
            if st:
                ax.add_collection(
                    PatchCollection(st, facecolors="none", edgecolors="white", hatch="...", linewidths=0.0, zorder=2.5)
                )
        ax.plot(tb * np.cos(phi_b), tb * np.sin(phi_b), color="black", lw=1.2, zorder=3)
        ax.set_aspect("equal")
        lim = 182
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_xticks([-180, -90, 0, 90, 180])
        ax.set_yticks([-180, -90, 0, 90, 180])
        ax.tick_params(labelsize=8)
        ax.set_xlabel("θ cos φ (°)   (+: anterior)", fontsize=8)
        ax.set_ylabel("θ sin φ (°)   (+: superior)", fontsize=8)
        share = sel_ok.sum() / max(1, (~sel_out).sum())
        what = "force-closed" if free_m is None else "force-closed, interference-free"
        ax.set_title(f"σ = {lev:.1f}°: {what} {100 * share:.0f} % of the workspace", fontsize=9)
        sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0.0, 1.0))
        cb = fig.colorbar(sm, ax=ax, shrink=0.8, pad=0.03)
        cb.set_label("SCI", fontsize=8)
        cb.ax.tick_params(labelsize=7)
    prof = flat[len(chosen)]
    fc_share, mean_sci = [], []
    for lev in levels:
        d = (sg == lev) & ws
        fc_share.append(100.0 * ok[d].sum() / max(1, d.sum()))
        mean_sci.append(float(result.sci[d & ok].mean()) if np.any(d & ok) else np.nan)
    prof.plot(levels, fc_share, color="black", marker="o", ms=3, lw=1.2, label="force-closed share (%)")
    prof.set_ylim(0, 105)
    prof.set_xlabel("σ (°)", fontsize=8)
    prof.set_ylabel("force-closed share of the workspace disc (%)", fontsize=8)
    prof.tick_params(labelsize=8)
    ax_r = prof.twinx()
    ax_r.plot(levels, mean_sci, color="#1f78b4", marker="s", ms=3, lw=1.0, ls="--", label="mean SCI")
    ax_r.set_ylim(0, 1)
    ax_r.set_ylabel("mean SCI of the force-closed elements", fontsize=8, color="#1f78b4")
    ax_r.tick_params(labelsize=8, colors="#1f78b4")
    for lev in chosen:
        prof.axvline(lev, color="0.85", lw=0.8, zorder=0)
    prof.set_title("per σ disc (vertical lines: the slices drawn)", fontsize=9)
    h1, _ = prof.get_legend_handles_labels()
    h2, _ = ax_r.get_legend_handles_labels()
    handles = h1 + h2
    handles.append(Line2D([], [], color="black", lw=1.2, label="workspace boundary θmax(φ)"))
    if shown_fail:
        handles.append(
            Patch(facecolor="white", edgecolor="#b2182b", hatch="xxxx", label="in the workspace, not force-closed")
        )
    if shown_interf:
        handles.append(
            Patch(
                facecolor=(1.0, 0.87, 0.65),
                edgecolor="#e66101",
                hatch="////",
                label="force-closed, but a cable crosses the arm or another cable",
            )
        )
    if shown_out:
        handles.append(Patch(facecolor="0.88", label="outside the workspace"))
    if shown_stiff:
        handles.append(
            Patch(
                facecolor="0.5",
                edgecolor="white",
                hatch="...",
                label=f"force-closed, but the load not held with λ_min ≥ {result.min_stiffness:g} N·m/rad",
            )
        )
    prof.legend(handles=handles, fontsize=7, loc="center", bbox_to_anchor=(0.5, 0.62), frameon=True, framealpha=0.9)
    for ax in flat[len(chosen) + 1 :]:
        ax.set_visible(False)
    head = title or (layout_dimensions(layout) if layout is not None else "cable layout")
    wfi = f", wfi {result.wfi:.3f}" if result.wfi is not None else ""
    if getattr(result, "sfi", None) is not None:
        wfi += f", sfi {result.sfi:.3f}"
    if getattr(result, "interference_free_share", None) is not None:
        wfi += f", interference-free {100 * result.interference_free_share:.1f} %"
    fig.suptitle(f"{head}\n{_profile_text(limits)};  WMI {result.wmi:.3f}, GSCI {result.gsci:.3f}{wfi}", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return fig


def plot_cable_poses(
    poses_deg, force_closure, sci, path: str | os.PathLike[str], title: str = "", free: Any = None
) -> None:
    """The given poses of ``exoopt cable --poses``: force closure and SCI at each.

    Left: ``(theta cos phi, theta sin phi)`` (degrees) of every pose; right: sigma against
    theta. Force-closed poses are coloured by SCI on a fixed 0-1 scale, the others drawn as
    grey crosses; with ``free`` (interference-free per pose), force-closed poses where a cable
    crosses the arm or another cable are orange diamonds.

    Parameters
    ----------
    poses_deg : ndarray, shape (n, 3)
        ``phi, theta, sigma`` in degrees.
    force_closure : ndarray of bool, shape (n,)
    sci : ndarray, shape (n,)
    path : path-like
        The PNG written (atomically).
    title : str
    free : ndarray of bool, shape (n,), optional
    """
    plt = pyplot()
    P = np.asarray(poses_deg, float)
    fc0 = np.asarray(force_closure, bool)
    interf = np.zeros(fc0.shape, bool) if free is None else fc0 & ~np.asarray(free, bool)
    fc = fc0 & ~interf
    s = np.asarray(sci, float)
    ph, th, sg = np.radians(P[:, 0]), P[:, 1], P[:, 2]
    x, y = th * np.cos(ph), th * np.sin(ph)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 5), dpi=100)
    sc = None
    for ax, (u, v) in ((ax1, (x, y)), (ax2, (th, sg))):
        if np.any(~fc0):
            ax.scatter(u[~fc0], v[~fc0], marker="x", s=24, c="0.45", label="not force-closed")
        if np.any(fc):
            sc = ax.scatter(u[fc], v[fc], s=22, c=s[fc], cmap="viridis", vmin=0.0, vmax=1.0, label="force-closed")
        if np.any(interf):
            ax.scatter(u[interf], v[interf], marker="D", s=22, c="#e66101", label="force-closed, cables interfere")
        if np.any(~fc):
            ax.legend(loc="lower left", fontsize=8, frameon=False)  # some pose not counted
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
    save_figure(fig, path)


def plot_task_tensions(
    tensions,
    held,
    t_min: float,
    t_max: float,
    path: str | os.PathLike[str],
    title: str = "",
    reference_peak=None,
    reference_label: str = "reference design",
) -> None:
    """Cable tensions along a task of poses (``exoopt optimize`` of a cable task: ``tensions.png``).

    One line per cable against the pose's number in the task, the bounds ``t_min`` and
    ``t_max`` dashed, poses that do not hold the load crossed out at the bottom, and (when
    given) another design's peak tension per pose in grey.

    Parameters
    ----------
    tensions : ndarray, shape (n, m)
        Tensions (N) per pose and cable; NaN where no tensions hold the pose.
    held : ndarray of bool, shape (n,)
    t_min, t_max : float
        Tension bounds (N).
    path : path-like
        The PNG written (atomically).
    title : str
    reference_peak : ndarray, shape (n,), optional
        Peak tension (N) of another design per pose (inf where it cannot hold the pose).
    reference_label : str
    """
    plt = pyplot()
    T = np.asarray(tensions, float)
    ok = np.asarray(held, bool)
    n, m = T.shape
    k = np.arange(1, n + 1)
    fig, ax = plt.subplots(figsize=(9, 4.4), dpi=100)
    styles = ["-", "--", "-.", ":"]
    for c in range(m):
        ax.plot(k, T[:, c], ls=styles[c % 4], lw=1.2, marker="osD^v<>p"[c % 8], ms=3, label=f"t{c + 1}")
    top = float(np.nanmax(T)) if np.isfinite(T).any() else t_max
    if reference_peak is not None:
        rp = np.asarray(reference_peak, float)
        shown = np.where(np.isfinite(rp), rp, np.nan)
        ax.plot(k, shown, c="0.55", lw=2.0, alpha=0.6, label=f"peak, {reference_label}", zorder=0)
        if np.isfinite(shown).any():
            top = max(top, float(np.nanmax(shown)))
    ax.axhline(t_min, c="0.3", ls="--", lw=0.8)
    if t_max <= 2.0 * top:
        ax.axhline(t_max, c="#b2182b", ls="--", lw=0.8, label=f"t_max {t_max:g} N")
        top = max(top, t_max)
    if np.any(~ok):
        ax.scatter(k[~ok], np.full(int((~ok).sum()), t_min), marker="x", c="#b2182b", s=30, label="not held", zorder=5)
    ax.set_ylim(0.0, 1.08 * top)
    ax.set_xlim(0.5, n + 0.5)
    ax.set_xlabel("pose of the task")
    ax.set_ylabel("cable tension (N)")
    ax.grid(True, color="0.92")
    ax.legend(ncol=4, fontsize=8, frameon=False, loc="upper left")
    ax.set_title(f"{title}\n{int(ok.sum())} of {n} poses hold the load", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
