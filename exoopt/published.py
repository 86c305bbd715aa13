"""The two seeds' published numbers (``exoopt/data/published.toml``)."""

from __future__ import annotations

import tomllib
from functools import cache
from importlib.resources import files
from typing import Any


@cache
def published() -> dict[str, Any]:
    """The parsed table of published numbers (degrees, mm, percent)."""
    return tomllib.loads(files("exoopt").joinpath("data/published.toml").read_text())


def seed001_design(which: str) -> tuple[float, float, float, float]:
    """Mustafa et al.'s 3-3 design ``(r1, r2, d1, d2)`` in mm: ``"initial_3_3"`` or ``"optimised_3_3"``."""
    row = published()["seed001"][which]
    return float(row["r1"]), float(row["r2"]), float(row["d1"]), float(row["d2"])


def seed000_cases() -> list[dict[str, Any]]:
    """The ten published (design, ROM) pairs: Table 3's eight rows, then Table 4's two.

    Each case: ``label, mode, eps, task, design (deg), rom (percent)``.
    """
    p = published()["seed000"]
    out = []
    for row in p["table3"]:
        out.append(
            {
                "label": f"T3 mode {row['mode']} eps {row['eps']:.1f}",
                "mode": row["mode"],
                "eps": row["eps"],
                "task": "full",
                "design": row["design"],
                "rom": row["rom"],
            }
        )
    for row in p["table4"]:
        out.append(
            {
                "label": f"T4 task {row['task']}",
                "mode": 2,
                "eps": 0.3,
                "task": row["task"],
                "design": row["design"],
                "rom": row["rom"],
            }
        )
    return out
