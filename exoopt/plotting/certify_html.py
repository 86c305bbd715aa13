"""The certified ROM of a 3R exoskeleton design (Carmichael & Liu) in the browser: the cells of the
paving of SO(3) drawn on the sphere of elbow directions, as the ROM view draws its samples.

Each cell is drawn at the elbow direction ``-R_H[:, 2]`` of its centre (the chart's rotation at the
centre of the box), coloured by its class (``reached``, ``unreached``, ``undecided``; the
``not_human`` cells are not drawn), the marker's size growing with the cell's Haar measure;
hovering a cell shows its bounds in the chart's coordinates (degrees), its class, its share of
SO(3) and its row of ``--cells``. Cells that differ in humeral rotation only land on one spot.

Everything drawn comes from the paving's own arrays (those of ``--cells`` and ``--json``); the
legend and the header give ``--json``'s figures, never decimated. For a big paving the drawn cells
are a seeded random choice of at most `MAX_DRAWN` cells of each class.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import Design
from exoopt.plotting.exo_html import design_text, scene_layout, sphere_trace, torso_axes_traces
from exoopt.plotting.html import page, require_plotly, rounded

Array = NDArray[np.float64]

#: Class code (`exoopt.exo.certify.STATUS_NAMES`' index) -> (colour, label, radius drawn at) of the
#: classes drawn, as the PNG picture colours them; the certain classes just above the undecided ones.
CLASSES = {0: ("#4daf4a", "reached", 1.01), 1: ("#404040", "unreached", 1.02), 3: ("#ff7f00", "undecided", 1.0)}

#: Cells of each class drawn at most (a seeded random choice; the counts and volumes are never cut).
MAX_DRAWN = 10_000

#: Marker diameters (px) of the smallest and the largest drawn cell.
MIN_SIZE, MAX_SIZE = 1.5, 9.0


def drawn_cells(status: NDArray[Any], code: int, cap: int, rng: np.random.Generator) -> NDArray[np.intp]:
    """Indices of the cells of class ``code``: all of them, or ``cap`` chosen by ``rng``, in increasing order."""
    idx = np.flatnonzero(np.asarray(status) == code)
    if idx.size <= cap:
        return idx.astype(np.intp)
    return np.sort(rng.choice(idx, cap, replace=False)).astype(np.intp)


def marker_sizes(volume: Array, vmax: float) -> Array:
    """Marker diameters (px) of cells of Haar measure ``volume``: the cube root of the share of the
    largest drawn cell ``vmax`` (a cell's width), from `MIN_SIZE` to `MAX_SIZE`."""
    share = np.cbrt(np.clip(np.asarray(volume, float) / vmax, 0.0, 1.0)) if vmax > 0 else np.zeros(len(volume))
    return np.asarray(MIN_SIZE + (MAX_SIZE - MIN_SIZE) * share, float)


def certify_page(
    certified: Any,
    chart: Any,
    result: dict[str, Any],
    design: Design,
    collision: CollisionModel,
    options_text: str,
    seed: int = 0,
) -> tuple[str, dict[str, Any]]:
    """The paving of a certified ROM on the sphere of elbow directions.

    Parameters
    ----------
    certified : exoopt.exo.certify.CertifiedRom
        The bounds and the paving (the arrays of ``--cells``) drawn.
    chart : exoopt.exo.certify.HumerusAngleChart or RotationVectorChart
        The chart the paving is in: its coordinates name the hover's bounds, and its
        ``matrices()`` give the rotation at each cell's centre.
    result : dict
        ``exoopt certify --json``'s figures, embedded and shown in the legend and the header.
    design : Design
        The design certified.
    collision : CollisionModel
        The collision model (the torso region tinted on the sphere).
    options_text : str
        One line of the model options beyond mode, eps and task.
    seed : int
        Seed of the choice of drawn cells when a class has more than `MAX_DRAWN`.

    Returns
    -------
    (str, dict)
        The page and its embedded data: ``result`` (the JSON's figures), and per class drawn
        its ``count`` and ``volume`` (all its cells), ``drawn`` and ``cells`` (the rows of
        ``--cells`` drawn, from 0).
    """
    from exoopt.exo.certify import STATUS_NAMES

    go = require_plotly().graph_objects
    pv = certified.paving
    status = np.asarray(pv.status)
    volume = np.asarray(pv.volume, float)
    vols = certified.class_volumes()
    counts = {s: int(np.count_nonzero(status == k)) for k, s in enumerate(STATUS_NAMES)}
    rng = np.random.default_rng(seed)
    chosen = {k: drawn_cells(status, k, MAX_DRAWN, rng) for k in CLASSES}
    drawn_vol = np.concatenate([volume[i] for i in chosen.values()])
    vmax = float(drawn_vol.max()) if drawn_vol.size else 1.0
    names = tuple(chart.coordinates)

    fig = go.Figure()
    fig.add_trace(sphere_trace(collision, "scene"))  # a globe: the cells behind it are hidden
    for t in torso_axes_traces(go, "scene"):
        fig.add_trace(t)
    classes: dict[str, dict[str, Any]] = {}
    for k, (colour, label, radius) in CLASSES.items():
        idx = chosen[k]
        classes[label] = {"count": counts[label], "volume": vols[label], "drawn": int(idx.size), "cells": idx.tolist()}
        if idx.size == 0:
            continue
        lo, hi = np.asarray(pv.lo, float)[idx], np.asarray(pv.hi, float)[idx]
        R = chart.matrices((lo + hi) / 2.0)
        e = -radius * R[:, :, 2]
        bounds = np.degrees(np.stack([lo, hi], 2).reshape(len(idx), 6))  # lo0, hi0, lo1, hi1, lo2, hi2
        custom = np.column_stack([idx, bounds, 100.0 * volume[idx]])
        shown = f"{counts[label]:,} cells, {100.0 * vols[label]:.3f} % of SO(3)"
        if idx.size < counts[label]:
            shown += f"; {idx.size:,} drawn"
        coords = "<br>".join(
            f"{n} [%{{customdata[{1 + 2 * j}]:.3f}}°, %{{customdata[{2 + 2 * j}]:.3f}}°]" for j, n in enumerate(names)
        )
        fig.add_trace(
            go.Scatter3d(
                x=rounded(e[:, 0], 4),
                y=rounded(e[:, 1], 4),
                z=rounded(e[:, 2], 4),
                mode="markers",
                marker={
                    "size": rounded(marker_sizes(volume[idx], vmax), 2),
                    "color": colour,
                    "opacity": 1.0,  # opaque: drawn with the depth test, the certain classes over the undecided
                    "line": {"width": 0},
                },
                name=f"{label} ({shown})",
                customdata=[[int(c[0]), *rounded(c[1:7], 4), float(f"{c[7]:.4g}")] for c in custom],
                scene="scene",
                hovertemplate=(
                    f"<b>{label}</b> cell %{{customdata[0]}} (row of --cells, from 0)<br>{coords}<br>"
                    "%{customdata[7]:.3g} % of SO(3)<extra></extra>"
                ),
            )
        )
    scene = scene_layout((1.2, 0.9, -0.35))  # the lateral, anterior and lower side, where the human range is
    for axis in ("xaxis", "yaxis", "zaxis"):
        scene[axis] = {"range": [-1.3, 1.3], "visible": False}
    fig.update_layout(
        scene=scene,
        margin={"l": 0, "r": 0, "t": 30, "b": 0},
        legend={"x": 0.0, "y": 1.0, "itemsizing": "constant"},
        title={"text": "elbow direction at each cell's centre (class; size: the cell's share of SO(3))"},
        uirevision="keep",
    )
    data = {
        "view": "certify",
        "result": result,
        "chart": {"name": chart.name, "coordinates": list(names)},
        "classes": classes,
        "not_drawn": {"not_human": {"count": counts["not_human"], "volume": vols["not_human"]}},
        "seed": seed,
    }
    script = """
    const status = document.getElementById("exoopt-status");
    gd.on("plotly_hover", function (ev) {
      const p = ev.points[0];
      if (!p || !p.customdata || p.customdata.length < 8) { return; }
      const c = p.customdata;
      const names = DATA.chart.coordinates;
      status.textContent = p.data.name.split(" (")[0] + " cell " + c[0] + ": " + names.map(function (n, j) {
        return n + " [" + c[1 + 2 * j].toFixed(3) + "°, " + c[2 + 2 * j].toFixed(3) + "°]";
      }).join(", ") + "; " + c[7] + " % of SO(3)";
    });
"""
    tol = result.get("tolerance_deg") or 0.0
    pct = {s: 100.0 * vols[s] for s in STATUS_NAMES}
    about = [
        f"{design_text(design)}"
        + (f" (every design within ±{tol:g}°)" if tol else "")
        + f"; mode {result['mode']}, ε {result['eps']:g}, clearance {result['clearance_deg']:g}°, "
        f"task {result['task']}; chart {chart.name}, {result['form']} interval form",
        options_text,
        f"certified ROM in [{result['rom_lower']:.2f}, {result['rom_upper']:.2f}] % "
        f"(samples: {result['rom_samples']:.2f} % of {result['n_human_samples']:,} human-feasible); "
        f"{result['n_cells']:,} cells in {result['seconds']:.1f} s, {result['rounds']} rounds, "
        f"stopped: {result['stopped']}",
        "shares of SO(3): "
        + ", ".join(f"{s} {pct[s]:.3f} % ({counts[s]:,} cells)" for s in STATUS_NAMES)
        + " (not_human cells not drawn)"
        + (
            "; drawn: " + ", ".join(f"{v['drawn']:,} {s}" for s, v in classes.items())
            if any(v["drawn"] < v["count"] for v in classes.values())
            else ""
        ),
    ]
    return page("Certified ROM of a 3R shoulder exoskeleton", about, fig, data, script), data
