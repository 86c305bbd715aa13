"""Pictures of an optimisation: convergence per stage and Pareto fronts."""

from __future__ import annotations

import os

import numpy as np

from exoopt.plotting.base import pyplot, save_figure


def plot_convergence(history, path: str | os.PathLike[str], objective: str = "objective", title: str = "") -> None:
    """Best and mean objective per generation of each stage (like Carmichael & Liu's Fig. 6).

    ``history`` is a list of dicts with ``stage, generation, n_evaluations, best, mean``
    (the rows of ``history.csv``); the x axis counts evaluations so that stages line up.
    The left panel shows the whole run; the right one zooms on the best value over the
    last 90 % of the evaluations, where the stages' gains are otherwise too small to see.
    Stages differ in line style and marker as well as colour (readable in greyscale).
    """
    plt = pyplot()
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
    save_figure(fig, path)


#: Axis names of the Pareto picture's columns.
_AXIS = {
    "eps": "singularity margin ε (smallest singular value of J required)",
    "rom_percent": "ROM (% of the human range)",
    "wmi": "WMI (force-closed share of the workspace)",
    "gsci": "GSCI (mean stiffness conditioning)",
}


def plot_pareto(
    rows,
    x: str,
    y: str,
    path: str | os.PathLike[str],
    points=None,
    title: str = "",
    optima=None,
    optima_label: str | None = None,
    optimum=None,
) -> None:
    """A Pareto front: ``y`` against ``x`` from ``rows`` (dicts), with optional reference
    ``points`` (``[(x, y, label), ...]``, e.g. Carmichael & Liu's Table 3 designs under the same model),
    single-objective ``optima`` (``[(x, y), ...]``, e.g. the ROM maximised at fixed ε; legend
    ``optima_label``) and one single-objective ``optimum`` ``(x, y, label)`` (e.g. WMI maximised).

    The front is drawn as circles joined by its staircase, the reference points as squares
    with boxed labels, the optima as open diamonds, the optimum as a star (legend entries only
    for what is drawn)."""
    plt = pyplot()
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
            label=f"{optima_label or f'single-objective optimum at fixed {x}'} ({len(opt)})",
        )
    if optimum is not None:
        ax.plot(
            [optimum[0]], [optimum[1]], "*", color="#fdae61", mec="black", mew=0.6, ms=13, zorder=4, label=optimum[2]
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
    save_figure(fig, path)
