"""What every picture shares: the pyplot backend, atomic PNG writing and the Lambert disc of elbow directions."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from exoopt.fileio import atomic_write

#: Radius of the projected sphere (Lambert projection of the whole sphere is a disc of radius 2).
RIM = 2.0


def pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: str | os.PathLike[str]) -> None:
    plt = pyplot()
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


def region_outline(ax: Any, x: np.ndarray, y: np.ndarray, bins: int, **style: Any) -> bool:
    """Draw the outline of the region covered by the points ``(x, y)`` of the projection.

    The points are binned on a ``bins x bins`` grid over the disc, the occupancy is smoothed
    over one cell and contoured at one half, so the outline follows the sampled region to
    about one cell (``4 / bins`` in projection units). Returns False when there is nothing
    to draw.
    """
    if x.size == 0:
        return False
    from scipy.ndimage import gaussian_filter

    edges = np.linspace(-RIM, RIM, bins + 1)
    h, _, _ = np.histogram2d(x, y, bins=[edges, edges])
    occ = gaussian_filter((h > 0).astype(float), 1.0)
    if occ.max() < 0.5:
        return False
    mid = 0.5 * (edges[1:] + edges[:-1])
    ax.contour(mid, mid, occ.T, levels=[0.5], **style)
    return True


def disc_decorations(ax: Any) -> None:
    """Rings of equal angle from lateral, the rim and the six anatomical directions; labels on top."""
    t = np.linspace(0, 2 * np.pi, 361)
    box = {"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85}
    for ang in (30, 60, 90, 120, 150):
        r = RIM * np.sin(np.radians(ang) / 2.0)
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
    ax.plot(RIM * np.cos(t), RIM * np.sin(t), color="0.3", lw=1.0, zorder=0.5)
    lab = {"fontsize": 9, "color": "0.15", "zorder": 6}
    ax.text(RIM + 0.08, 0, "anterior\n(+y)", ha="left", va="center", **lab)
    ax.text(-RIM - 0.08, 0, "posterior\n(−y)", ha="right", va="center", **lab)
    ax.text(0, RIM + 0.08, "superior (+z)", ha="center", va="bottom", **lab)
    ax.text(0, -RIM - 0.08, "inferior (−z)", ha="center", va="top", **lab)
    ax.text(0, 0, "lateral\n(+x)", ha="center", va="center", bbox=box, **{**lab, "fontsize": 8})
    a = np.radians(135)
    ax.annotate(
        "rim: medial (−x)",
        (RIM * np.cos(a), RIM * np.sin(a)),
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
