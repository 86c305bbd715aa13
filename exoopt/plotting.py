"""Pictures (top floor: nothing in the numerics imports this module)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from exoopt.fileio import atomic_write

__all__ = [
    "OUTCOMES",
    "cable_workspace_figure",
    "lambert_lateral",
    "plot_cable_poses",
    "plot_cable_workspace",
    "plot_convergence",
    "plot_pareto",
    "plot_rom_map",
    "plot_rom_maps",
    "rom_map_figure",
]

#: Outcome styles of the ROM map: code -> (colour, marker, size, label). The markers differ in
#: shape as well as colour, so a greyscale print still tells the outcomes apart.
OUTCOMES = {
    0: ("#7fbf7b", "o", 5, "reached"),
    1: ("#404040", "x", 14, "unreachable"),
    2: ("#e66101", "^", 16, "colliding"),
    3: ("#5e3c99", "s", 14, "singular"),
    4: ("#1f78b4", "D", 12, "other constraint"),
}

#: Radius of the projected sphere (Lambert projection of the whole sphere is a disc of radius 2).
_RIM = 2.0


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: str | os.PathLike[str]) -> None:
    plt = _pyplot()
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png")
    plt.close(fig)


def lambert_lateral(e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lambert azimuthal equal-area projection centred on the lateral direction (+x).

    ``e`` is ``(n, 3)`` unit elbow directions in the torso frame; returns plot
    coordinates with anterior (+y) to the right and superior (+z) up. The disc
    has radius 2; its rim is the medial direction (-x).
    """
    k = np.sqrt(2.0 / np.maximum(1.0 + e[:, 0], 1e-12))
    return k * e[:, 1], k * e[:, 2]


def _region_outline(ax: Any, x: np.ndarray, y: np.ndarray, bins: int, **style: Any) -> bool:
    """Draw the outline of the region covered by the points ``(x, y)`` of the projection.

    The points are binned on a ``bins x bins`` grid over the disc, the occupancy is smoothed
    over one cell and contoured at one half, so the outline follows the sampled region to
    about one cell (``4 / bins`` in projection units). Returns False when there is nothing
    to draw.
    """
    if x.size == 0:
        return False
    from scipy.ndimage import gaussian_filter

    edges = np.linspace(-_RIM, _RIM, bins + 1)
    h, _, _ = np.histogram2d(x, y, bins=[edges, edges])
    occ = gaussian_filter((h > 0).astype(float), 1.0)
    if occ.max() < 0.5:
        return False
    mid = 0.5 * (edges[1:] + edges[:-1])
    ax.contour(mid, mid, occ.T, levels=[0.5], **style)
    return True


def _disc_decorations(ax: Any) -> None:
    """Rings of equal angle from lateral, the rim and the six anatomical directions; labels on top."""
    t = np.linspace(0, 2 * np.pi, 361)
    box = {"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85}
    for ang in (30, 60, 90, 120, 150):
        r = _RIM * np.sin(np.radians(ang) / 2.0)
        ax.plot(r * np.cos(t), r * np.sin(t), color="0.8", lw=0.6, zorder=0.5)
        a = np.radians(-60)
        ax.text(
            r * np.cos(a),
            r * np.sin(a),
            f"{ang}°",
            color="0.35",
            fontsize=7,
            ha="center",
            va="center",
            bbox=box,
            zorder=6,
        )
    ax.plot(_RIM * np.cos(t), _RIM * np.sin(t), color="0.3", lw=1.0, zorder=0.5)
    lab = {"fontsize": 9, "color": "0.15", "zorder": 6}
    ax.text(_RIM + 0.08, 0, "anterior\n(+y)", ha="left", va="center", **lab)
    ax.text(-_RIM - 0.08, 0, "posterior\n(−y)", ha="right", va="center", **lab)
    ax.text(0, _RIM + 0.08, "superior (+z)", ha="center", va="bottom", **lab)
    ax.text(0, -_RIM - 0.08, "inferior (−z)", ha="center", va="top", **lab)
    ax.text(0, 0, "lateral\n(+x)", ha="center", va="center", bbox=box, **{**lab, "fontsize": 8})
    a = np.radians(135)
    ax.annotate(
        "rim: medial (−x)",
        (_RIM * np.cos(a), _RIM * np.sin(a)),
        xytext=(-2.75, 2.45),
        fontsize=8,
        color="0.15",
        arrowprops={"arrowstyle": "-", "color": "0.4", "lw": 0.7},
        zorder=6,
    )
    ax.set_aspect("equal")
    ax.set_xlim(-2.8, 2.8)
    ax.set_ylim(-2.6, 2.6)
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_visible(False)


def plot_rom_map(samples: Any, ps: Any, result: Any, path: str | os.PathLike[str]) -> None:
    """Write [`rom_map_figure()`][exoopt.plotting.rom_map_figure] to the PNG ``path`` (atomically)."""
    _save(rom_map_figure(samples, ps, result), path)


def rom_map_figure(samples: Any, ps: Any, result: Any) -> Any:
    """A design's ROM map: outcome of every sample and the share reached per elbow direction.

    Parameters
    ----------
    samples : exoopt.evaluate.SampleSet
        The samples evaluated; those human-feasible and inside the task are drawn.
    ps : exoopt.evaluate.PerSample
        Their outcomes (``ps.code``: 0 reached, 1 unreachable, 2 colliding, 3 singular,
        4 another constraint).
    result : exoopt.evaluate.RomResult
        The design's result (title: ROM, design, mode, ε, task).

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Both panels show elbow directions ``-R_H[:, 2]`` in the torso frame on a Lambert
    equal-area projection centred on the lateral direction (rim: medial). Rotations that
    differ only in humeral rotation land on one spot of the left panel, which draws the
    failures over the reached samples; the right panel shows what the left one hides: per
    elbow direction (hexagonal cells), the share of the human-feasible humeral rotations that
    the design reaches, on a fixed 0-100 % scale. Both panels outline the human range (the
    elbow directions of the human-feasible samples) and, for a task, the task's part of it.

    Raises
    ------
    ValueError
        No human-feasible sample lies in the task (an empty human range has no ROM map).
    """
    act = np.asarray(samples.active)
    if not np.any(act):
        raise ValueError(
            "the human range is empty (no sample is human-feasible inside the task): there is no ROM map to draw; "
            "check the shoulder limits (degrees) and the task"
        )
    plt = _pyplot()
    e_all = -samples.R[:, :, 2]
    xa, ya = lambert_lateral(e_all)
    hum = np.asarray(samples.human.feasible)
    x, y = xa[act], ya[act]
    code = np.asarray(ps.code)[act]
    fig, (ax, ax2, cax) = plt.subplots(
        1, 3, figsize=(14.0, 7.4), dpi=100, gridspec_kw={"width_ratios": [1.0, 1.0, 0.035]}
    )
    handles = []
    for c, (col, marker, size, label) in OUTCOMES.items():
        m = code == c
        if not np.any(m):
            continue  # no legend entry for an outcome that does not occur
        reached = c == 0
        kw: dict[str, Any] = {"c": col} if marker == "x" else {"c": col, "edgecolors": "black", "linewidths": 0.3}
        if reached:
            kw = {"c": col, "linewidths": 0}
        h = ax.scatter(
            x[m],
            y[m],
            s=size,
            marker=marker,
            alpha=0.55 if reached else 0.9,
            zorder=1 if reached else 2,
            label=f"{label} ({int(m.sum()):,})",
            **kw,
        )
        handles.append(h)
    outline = {"colors": "black", "linewidths": 1.3, "zorder": 4}
    task_outline = {"colors": "#b2182b", "linewidths": 1.6, "linestyles": "dashed", "zorder": 4}
    from matplotlib.lines import Line2D

    in_task = samples.task_name != "full"
    for a in (ax, ax2):
        _disc_decorations(a)
        _region_outline(a, xa[hum], ya[hum], 60, **outline)
        if in_task:
            _region_outline(a, x, y, 60, **task_outline)
    handles.append(Line2D([], [], color="black", lw=1.3, label="human range (outline)"))
    if in_task:
        handles.append(Line2D([], [], color="#b2182b", lw=1.6, ls="--", label=f"task {samples.task_name} (outline)"))
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        ncol=3,
        fontsize=8,
        frameon=False,
        markerscale=1.6,
    )
    ax.set_title("outcome per sample (failures drawn on top)", fontsize=10)
    hb = ax2.hexbin(
        x,
        y,
        C=(code == 0).astype(float) * 100.0,
        reduce_C_function=np.mean,
        gridsize=24,
        extent=(-_RIM, _RIM, -_RIM, _RIM),
        cmap="viridis",
        vmin=0,
        vmax=100,
        mincnt=1,
        linewidths=0.2,
        edgecolors="face",
        zorder=1,
    )
    cb = fig.colorbar(hb, cax=cax)
    cb.set_label("humeral rotations reached (% of the human-feasible ones)", fontsize=8)
    cax.set_box_aspect(22)
    ax2.set_title("share reached per elbow direction (the humeral twist the left panel hides)", fontsize=10)
    d = result.design_deg
    fig.suptitle(
        f"ROM {result.rom_percent:.2f} % of the human range ({result.n_reached:,} of {result.n_human:,} samples) — "
        f"mode {result.mode}, ε {result.eps:g}, task {result.task}\n"
        f"design a0x {d['a0x']:g}°, a0y {d['a0y']:g}°, a1 {d['a1']:g}°, a2 {d['a2']:g}°, a3 {d['a3']:g}°;  "
        "elbow direction, equal-area projection centred laterally (rings: angle from lateral)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    return fig


def plot_rom_maps(items: list[tuple[str, Any, Any]], samples: Any, path: str | os.PathLike[str]) -> None:
    """Several designs' share-reached fields side by side, on one colour scale, for comparison.

    ``items`` is ``[(label, per_sample, result), ...]`` over the same ``samples``; each panel is
    the right panel of [`rom_map_figure()`][exoopt.plotting.rom_map_figure] for one design, titled with its label and
    ROM.
    For two designs a third panel shows the difference, second minus first, per elbow
    direction (percentage points; red where the second reaches more).
    """
    act = np.asarray(samples.active)
    if not np.any(act):
        raise ValueError("the human range is empty (no sample is human-feasible inside the task): nothing to compare")
    plt = _pyplot()
    xa, ya = lambert_lateral(-samples.R[:, :, 2])
    hum = np.asarray(samples.human.feasible)
    x, y = xa[act], ya[act]
    n_panels = len(items) + (1 if len(items) == 2 else 0)
    fig, axes = plt.subplots(1, n_panels, figsize=(6.4 * n_panels, 6.2), dpi=100, squeeze=False)
    hex_kw: dict[str, Any] = {
        "gridsize": 24,
        "extent": (-_RIM, _RIM, -_RIM, _RIM),
        "mincnt": 1,
        "linewidths": 0.2,
        "edgecolors": "face",
        "zorder": 1,
    }
    reached = []
    for ax, (label, ps, res) in zip(axes[0], items, strict=False):
        ok = (np.asarray(ps.code)[act] == 0).astype(float) * 100.0
        reached.append(ok)
        hb = ax.hexbin(x, y, C=ok, reduce_C_function=np.mean, cmap="viridis", vmin=0, vmax=100, **hex_kw)
        _disc_decorations(ax)
        _region_outline(ax, xa[hum], ya[hum], 60, colors="black", linewidths=1.3, zorder=4)
        d = res.design_deg
        ax.set_title(
            f"{label}: ROM {res.rom_percent:.2f} % (mode {res.mode}, ε {res.eps:g})\n"
            f"a0x {d['a0x']:g}°, a0y {d['a0y']:g}°, a1 {d['a1']:g}°, a2 {d['a2']:g}°, a3 {d['a3']:g}°",
            fontsize=10,
        )
        cb = fig.colorbar(hb, ax=ax, shrink=0.65, pad=0.02)
        cb.set_label("humeral rotations reached (%)")
    if len(items) == 2:
        ax = axes[0][2]
        hb = ax.hexbin(
            x, y, C=reached[1] - reached[0], reduce_C_function=np.mean, cmap="RdBu_r", vmin=-50, vmax=50, **hex_kw
        )
        _disc_decorations(ax)
        _region_outline(ax, xa[hum], ya[hum], 60, colors="black", linewidths=1.3, zorder=4)
        ax.set_title(f"{items[1][0]} minus {items[0][0]}\n(red: the second reaches more)", fontsize=10)
        cb = fig.colorbar(hb, ax=ax, shrink=0.65, pad=0.02, extend="both")
        cb.set_label("difference (percentage points)")
    fig.suptitle(
        f"share of the human-feasible humeral rotations reached per elbow direction (task {samples.task_name}; "
        "black: human range)",
        fontsize=10,
    )
    fig.tight_layout()
    _save(fig, path)


def _layout_dimensions(layout: Any) -> str:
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
    _save(cable_workspace_figure(result, title, layout, limits, n_slices), path)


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

    plt = _pyplot()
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
    head = title or (_layout_dimensions(layout) if layout is not None else "cable layout")
    wfi = f", wfi {result.wfi:.3f}" if result.wfi is not None else ""
    if getattr(result, "sfi", None) is not None:
        wfi += f", sfi {result.sfi:.3f}"
    if getattr(result, "interference_free_share", None) is not None:
        wfi += f", interference-free {100 * result.interference_free_share:.1f} %"
    fig.suptitle(f"{head}\n{_profile_text(limits)};  WMI {result.wmi:.3f}, GSCI {result.gsci:.3f}{wfi}", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return fig


def plot_convergence(history, path: str | os.PathLike[str], objective: str = "objective", title: str = "") -> None:
    """Best and mean objective per generation of each stage (like Carmichael & Liu's Fig. 6).

    ``history`` is a list of dicts with ``stage, generation, n_evaluations, best, mean``
    (the rows of ``history.csv``); the x axis counts evaluations so that stages line up.
    The left panel shows the whole run; the right one zooms on the best value over the
    last 90 % of the evaluations, where the stages' gains are otherwise too small to see.
    Stages differ in line style and marker as well as colour (readable in greyscale).
    """
    plt = _pyplot()
    fig, (ax, zoom) = plt.subplots(1, 2, figsize=(12.0, 4.6), dpi=100)
    stages: list[str] = []
    for h in history:
        if h["stage"] not in stages:
            stages.append(h["stage"])
    offset = 0
    colours = plt.get_cmap("tab10")
    styles = ["-", "-.", ":", (0, (5, 1))]
    markers = ["o", "s", "^", "D"]
    all_n: list[np.ndarray] = []
    all_best: list[np.ndarray] = []
    final = np.nan
    for k, st in enumerate(stages):
        rows = [h for h in history if h["stage"] == st]
        n = np.array([h["n_evaluations"] for h in rows], float) + offset
        best = np.array([h["best"] for h in rows], float)
        mean = np.array([h["mean"] for h in rows], float)
        style = {"color": colours(k), "ls": styles[k % 4], "marker": markers[k % 4], "markevery": max(1, n.size // 8)}
        for a in (ax, zoom):
            a.plot(n, best, lw=1.8, ms=4, label=f"{st}: best", **style)
        if np.any(np.isfinite(mean)) and st not in ("pattern",):
            ax.plot(n, mean, color=colours(k), lw=0.9, ls="--", label=f"{st}: population mean")
        if n.size:
            if k:
                for a in (ax, zoom):
                    a.axvline(offset, color="0.75", lw=0.8, zorder=0)
            all_n.append(n)
            all_best.append(best)
            final = best[np.isfinite(best)][-1] if np.any(np.isfinite(best)) else final
        offset = int(n[-1]) if n.size else offset
    ax.set_xlabel("designs evaluated")
    ax.set_ylabel(objective)
    ax.grid(True, color="0.9")
    ax.legend(fontsize=8, frameon=False, loc="lower right")
    ax.set_title("whole run (grey lines: a new stage starts)", fontsize=9)
    if all_n:
        n_cat, b_cat = np.concatenate(all_n), np.concatenate(all_best)
        late = np.isfinite(b_cat) & (n_cat >= n_cat.min() + 0.1 * (n_cat.max() - n_cat.min()))
        if np.any(late):
            lo, hi = float(b_cat[late].min()), float(b_cat[late].max())
            pad = max(0.05 * (hi - lo), 1e-3 * max(1.0, abs(hi)))
            zoom.set_ylim(lo - pad, hi + pad)
            zoom.set_xlim(float(n_cat[late].min()), float(n_cat.max()) * 1.01)
    zoom.set_xlabel("designs evaluated")
    zoom.set_ylabel(f"best {objective}")
    zoom.grid(True, color="0.9")
    zoom.legend(fontsize=8, frameon=False, loc="lower right")
    zoom.set_title(f"best value, last 90 % of the evaluations (final {final:.4g})", fontsize=9)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    _save(fig, path)


#: Axis names of the Pareto picture's columns.
_AXIS = {
    "eps": "singularity margin ε (smallest singular value of J required)",
    "rom_percent": "ROM (% of the human range)",
    "wmi": "WMI (force-closed share of the workspace)",
    "gsci": "GSCI (mean stiffness conditioning)",
}


def plot_pareto(rows, x: str, y: str, path: str | os.PathLike[str], points=None, title: str = "", optima=None) -> None:
    """A Pareto front: ``y`` against ``x`` from ``rows`` (dicts), with optional reference
    ``points`` (``[(x, y, label), ...]``, e.g. Carmichael & Liu's Table 3 designs under the same model)
    and single-objective ``optima`` (``[(x, y), ...]``, e.g. the ROM maximised at fixed ε).

    The front is drawn as circles joined by its staircase, the reference points as squares
    with boxed labels, the optima as open diamonds (legend entries only for what is drawn)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.0), dpi=100)
    xs = np.array([r[x] for r in rows], float)
    ys = np.array([r[y] for r in rows], float)
    o = np.argsort(xs)
    ax.step(xs[o], ys[o], where="pre", color="#1a9850", lw=1.0, zorder=1)
    ax.plot(
        xs[o], ys[o], "o", color="#1a9850", mec="black", mew=0.3, ms=4, label=f"front ({len(rows)} designs)", zorder=2
    )
    opt = list(optima or [])
    if opt:
        ox, oy = zip(*opt, strict=True)
        ax.plot(
            ox,
            oy,
            "D",
            mfc="none",
            mec="#d73027",
            mew=1.2,
            ms=8,
            zorder=3,
            label=f"single-objective optimum at fixed {x} ({len(opt)})",
        )
    pts = list(points or [])
    for i, (px, py, lab) in enumerate(pts):
        ax.plot(
            [px],
            [py],
            "s",
            color="#5e3c99",
            mec="black",
            mew=0.5,
            ms=7,
            zorder=3,
            label="reference designs, same model" if i == 0 else None,
        )
        ax.annotate(
            lab,
            (px, py),
            textcoords="offset points",
            xytext=(8, -14),
            fontsize=8,
            color="#3f2870",
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "#5e3c99", "lw": 0.5},
            zorder=4,
        )
    if rows:
        b = int(np.argmax(ys))
        ax.annotate(
            f"highest {y}: {ys[b]:.4g} at {x} {xs[b]:.3g}",
            (xs[b], ys[b]),
            textcoords="offset points",
            xytext=(10, 6),
            fontsize=8,
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.6"},
            zorder=4,
        )
    ax.set_xlabel(_AXIS.get(x, x))
    ax.set_ylabel(_AXIS.get(y, y))
    ax.grid(True, color="0.9")
    ax.legend(fontsize=8, frameon=True, framealpha=0.9, loc="lower left")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    _save(fig, path)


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
    plt = _pyplot()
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
    _save(fig, path)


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
    plt = _pyplot()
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
    _save(fig, path)
