"""The certified ROM's paving drawn on the disc of elbow directions, like the ROM map."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from exoopt.plotting.base import disc_decorations, lambert_lateral, pyplot, save_figure

#: Class -> (colour, label) of the cells drawn (``not_human`` cells are not drawn).
CLASSES = {0: ("#4daf4a", "reached"), 1: ("#404040", "unreached"), 3: ("#ff7f00", "undecided")}

#: At most this many cells are drawn per class (a random choice, seeded); the figures' shares count all.
MAX_DRAWN = 60_000


def plot_certified_rom(certified: Any, chart: Any, title: str, path: str | os.PathLike[str]) -> None:
    """Write the paving of a [`CertifiedRom`][exoopt.exo.certify.CertifiedRom] to the PNG ``path``.

    Each cell is drawn at the elbow direction ``-R_H[:, 2]`` of its centre (Lambert equal-area
    disc centred on the lateral direction, as the ROM map), coloured by its class; its Haar
    measure sets the marker's area. Cells that differ in humeral rotation only land on one
    spot; the undecided ones are drawn underneath.
    """
    pv = certified.paving
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.6, 7.4), dpi=100)
    rng = np.random.default_rng(0)
    vmax = float(np.max(pv.volume)) if pv.n_cells else 1.0
    vols = certified.class_volumes()
    for k in (3, 1, 0):  # undecided underneath, the certain classes on top
        idx = np.flatnonzero(pv.status == k)
        if len(idx) == 0:
            continue
        if len(idx) > MAX_DRAWN:
            idx = rng.choice(idx, MAX_DRAWN, replace=False)
        mid = (pv.lo[idx] + pv.hi[idx]) / 2.0
        R = chart.matrices(mid)
        x, y = lambert_lateral(-R[:, :, 2])
        size = 2.0 + 30.0 * np.sqrt(pv.volume[idx] / vmax)
        colour, label = CLASSES[k]
        share = 100.0 * vols[label]
        ax.scatter(x, y, s=size, c=colour, alpha=0.5, linewidths=0, label=f"{label} ({share:.2f} % of SO(3))")
    disc_decorations(ax)
    ax.set_title(title, fontsize=10)
    ax.legend(loc="lower left", fontsize=8, markerscale=2)
    save_figure(fig, path)
