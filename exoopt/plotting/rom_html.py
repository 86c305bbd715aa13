"""The ROM map of a 3R exoskeleton design (Carmichael & Liu) in the browser: every drawn sample's
elbow direction on the unit sphere, by outcome (reached, unreachable, colliding, singular, another
constraint), its margins and humerus angles on hover, beside the mechanism at the hovered sample.

The counts shown are the [`RomResult`][exoopt.exo.RomResult]'s (``exoopt rom --json``); for a big
sample set the drawn points are a seeded random choice of at most `MAX_DRAWN_REACHED` reached
samples and `MAX_DRAWN_FAILING` failing ones (shared among the failing outcomes in proportion to
their counts), never the counts. Angles in degrees on the page.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import Design
from exoopt.exo.kinematics import base_rotation
from exoopt.human.rom import humerus_angles, joint_limit_margins
from exoopt.plotting.exo import OUTCOMES
from exoopt.plotting.exo_html import (
    DRAW_MECHANISM_JS,
    MECHANISM_TRACES,
    camera_towards,
    design_text,
    frames_data,
    line_trace,
    mechanism_traces,
    path_geometry,
    scene_layout,
    sphere_trace,
    torso_axes_traces,
)
from exoopt.plotting.html import page, require_plotly, rounded

Array = NDArray[np.float64]

#: Drawn samples of a ROM view at most: reached ones, and each failing outcome's (the counts are never cut).
MAX_DRAWN_REACHED = 6000
MAX_DRAWN_FAILING = 10000


def drawn_caps(counts: dict[int, int]) -> dict[int, int]:
    """How many samples of each outcome code a view draws at most: `MAX_DRAWN_REACHED` reached
    ones (code 0), and `MAX_DRAWN_FAILING` failing ones shared in proportion to their counts
    (each failing outcome that occurs keeps at least one)."""
    fail = {c: n for c, n in counts.items() if c != 0 and n > 0}
    total = sum(fail.values())
    caps = {0: min(counts.get(0, 0), MAX_DRAWN_REACHED)}
    for c, n in fail.items():
        caps[c] = n if total <= MAX_DRAWN_FAILING else max(1, int(MAX_DRAWN_FAILING * n / total))
    return caps


def _chosen(mask: NDArray[np.bool_], cap: int, rng: np.random.Generator) -> NDArray[np.intp]:
    """Indices of ``mask`` (all of them, or ``cap`` chosen at random in increasing order)."""
    idx = np.flatnonzero(mask)
    if idx.size <= cap:
        return idx
    return np.sort(rng.choice(idx, cap, replace=False)).astype(np.intp)


def rom_page(
    samples: Any,
    ps: Any,
    result: Any,
    design: Design,
    collision: CollisionModel,
    options_text: str,
    constraints: Any = None,
    seed: int = 0,
) -> tuple[str, dict[str, Any]]:
    """The ROM map of ``design`` on the sphere of elbow directions, beside the mechanism at the
    hovered sample.

    Parameters
    ----------
    samples : exoopt.exo.samples.SampleSet
        The samples evaluated (the human-feasible ones inside the task are drawn).
    ps : exoopt.exo.PerSample
        Their outcomes (``--per-sample``'s arrays).
    result : exoopt.exo.RomResult
        The counts (``--json``'s), shown in the legend and the header, never decimated.
    constraints : ConstraintSet, optional
        The model's constraint set (hover margins); default the built-in set.
    seed : int
        Seed of the choice of drawn points when an outcome has more than
        `MAX_DRAWN_REACHED` / `MAX_DRAWN_FAILING` samples (`drawn_caps()`).

    Returns
    -------
    (str, dict)
        The page and its embedded data (``result``: the counts; ``drawn``: samples drawn per outcome).
    """
    go = require_plotly().graph_objects
    from plotly.subplots import make_subplots

    act = np.asarray(samples.active)
    code = np.asarray(ps.code)
    rng = np.random.default_rng(seed)
    fig = make_subplots(
        rows=1,
        cols=2,
        specs=[[{"type": "scene"}, {"type": "scene"}]],
        column_widths=[0.55, 0.45],
        subplot_titles=("elbow direction of each sample (outcome)", "the mechanism at the hovered sample"),
    )
    fig.add_trace(sphere_trace(collision, "scene"))  # a globe: the samples behind it are hidden
    rows: dict[str, list[Any]] = {}
    n_rows = 0
    drawn: dict[str, int] = {}
    counts = {0: result.n_reached, 1: result.n_unreachable, 2: result.n_collision, 3: result.n_singular}
    counts[4] = result.n_other
    # the browser's 3-D markers are glyphs: only these three draw without a symbol font
    marker_symbol = {"o": "circle", "x": "square", "^": "diamond", "s": "square", "D": "diamond"}
    caps = drawn_caps({c: int(np.count_nonzero(act & (code == c))) for c in OUTCOMES})
    for c, (col, marker, _size, label) in OUTCOMES.items():
        mask = act & (code == c)
        if not np.any(mask):
            continue
        idx = _chosen(mask, caps[c], rng)
        drawn[label] = int(idx.size)
        R = samples.R[idx]
        g = path_geometry(design, R, result.mode, result.eps, collision, result.clearance_deg, constraints)
        ang1, ang2 = humerus_angles(R)
        inside = np.all(np.stack(joint_limit_margins(ang1[0], ang1[1], ang1[2])) >= 0.0, axis=0)
        ang = np.degrees(np.where(inside, ang1, ang2)).T
        m = g["margins"]

        def group_min(prefix: str, m: dict[str, Array] = m, n: int = len(idx)) -> Array:
            v = [np.degrees(a) for k, a in m.items() if k.startswith(prefix)]
            return np.min(v, axis=0) if v else np.full(n, np.nan)

        cols = [ang[:, 0], ang[:, 1], ang[:, 2], np.degrees(m["reach"]) if "reach" in m else np.full(len(idx), np.nan)]
        # sigma_min is the run's own per-sample array (``--per-sample``'s column), not recomputed
        cols += [group_min("arm_clearance_"), group_min("torso_clearance_"), np.asarray(ps.sigma_min, float)[idx]]
        custom = np.column_stack([idx, *cols, np.arange(n_rows, n_rows + len(idx))])
        n_rows += len(idx)
        for key, v in frames_data(g).items():
            rows.setdefault(key, []).extend(v)
        r = 1.0 if c == 0 else 1.02  # failures just above the reached samples, as the PNG map draws them on top
        e = r * g["elbow"]
        shown = f"{counts[c]:,}" + ("" if idx.size == counts[c] else f"; {idx.size:,} drawn")
        fig.add_trace(
            go.Scatter3d(
                x=rounded(e[:, 0], 4),
                y=rounded(e[:, 1], 4),
                z=rounded(e[:, 2], 4),
                mode="markers",
                marker={
                    "size": 2.2 if c == 0 else 3.2,
                    "color": col,
                    "symbol": marker_symbol.get(marker, "circle"),
                    "opacity": 0.75 if c == 0 else 0.95,
                },
                name=f"{label} ({shown})",
                customdata=rounded(custom, 3),
                scene="scene",
                hovertemplate=(
                    f"<b>{label}</b> sample %{{customdata[0]:.0f}}<br>humerus φA %{{customdata[1]:.1f}}°, "
                    "φF %{customdata[2]:.1f}°, φR %{customdata[3]:.1f}°<br>reach margin %{customdata[4]:.2f}°<br>"
                    "arm clearance %{customdata[5]:.2f}°, torso clearance %{customdata[6]:.2f}°<br>"
                    "σ_min(J) %{customdata[7]:.3f}<extra></extra>"
                ),
            )
        )
    fig.add_trace(sphere_trace(collision, "scene2"))
    fig.data[-1].showlegend = False
    for t in torso_axes_traces(go, "scene2"):
        fig.add_trace(t)
    z0 = base_rotation(design)[:, 2]
    base = line_trace(go, np.stack([z0, 1.35 * z0]), "base mount (on the torso)", "#7a6546", 12, "scene2")
    fig.add_trace(base)
    first = len(fig.data)
    for t in mechanism_traces(go, "scene2", show_legend=False):
        fig.add_trace(t)
    fig.update_layout(
        scene=scene_layout(),
        scene2=scene_layout(camera_towards(z0)),
        margin={"l": 0, "r": 0, "t": 30, "b": 0},
        legend={"x": 0.0, "y": 1.0, "itemsizing": "constant"},
        uirevision="keep",
    )
    res = result.to_dict()
    data = {
        "view": "rom",
        "result": res,
        "drawn": drawn,
        "arm_radius_rad": collision.arm_radius,
        "frames": rows,
        "traces": dict(zip(MECHANISM_TRACES, range(first, first + len(MECHANISM_TRACES)), strict=True)),
    }
    script = (
        DRAW_MECHANISM_JS
        + """
    const idx = Object.values(DATA.traces);
    const status = document.getElementById("exoopt-status");
    function showRow(r, text) {
      status.textContent = text || "";
      window.exoopt.row = r;
      window.exoopt.drawn = drawMechanism(DATA.frames, r, idx);
      return window.exoopt.drawn;
    }
    gd.on("plotly_hover", function (ev) {
      const p = ev.points[0];
      if (!p || !p.customdata || p.customdata.length < 9) { return; }
      const c = p.customdata;
      showRow(c[8], p.data.name.split(" (")[0] + " sample " + c[0] + ": humerus φA " + c[1].toFixed(1) +
        "°, φF " + c[2].toFixed(1) + "°, φR " + c[3].toFixed(1) + "°; σ_min(J) " + c[7].toFixed(3));
    });
    window.exoopt.showRow = showRow;
    if (DATA.frames.axes && DATA.frames.axes.length) { showRow(0, "hover a sample to draw the mechanism there"); }
"""
    )
    about = [
        f"{design_text(design)}; mode {result.mode}, ε {result.eps:g}, clearance {result.clearance_deg:g}°, "
        f"task {result.task}",
        options_text,
        f"ROM {result.rom_percent:.2f} % of the human range ({result.n_reached:,} of {result.n_human:,} samples); "
        f"unreachable {result.n_unreachable:,}, colliding {result.n_collision:,}, singular {result.n_singular:,}"
        + (f", other constraints {result.n_other:,}" if result.n_other else "")
        + (
            "; drawn: " + ", ".join(f"{v:,} {k}" for k, v in drawn.items())
            if any(drawn[OUTCOMES[c][3]] < counts[c] for c in counts if OUTCOMES[c][3] in drawn)
            else ""
        ),
    ]
    return page("ROM map of a 3R shoulder exoskeleton", about, fig, data, script), data
