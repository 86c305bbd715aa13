"""The results store of docs/optimisation.md: ``docs/optimisation-results.json``, shared by the
scripts that measure it and the one that renders it.

The store is one JSON object (written with ``indent=1``, sorted keys, a final newline), one key
per section:

- written by ``scripts/optimisation_measure.py``: ``table3``, ``tasks``, ``grid``, ``pareto``,
  ``cable``, ``cable-front``, ``hard`` (``SECTIONS``), with ``machine`` (the versions and the
  machine of the last measurement) and ``seconds`` (wall time per section);
- written by ``scripts/fidelity_study.py``: ``fidelity`` (with its ``refinement`` and ``seeds``),
  ``fronts``, ``timing`` (and their ``seconds``).

``scripts/optimisation_tables.py`` reads it and writes the tables and the figures of the docs.
This module holds what they share: the paths, the problems of each section, the ε targets of the
fronts, the problems' labels, and ``read`` / ``write`` / ``update`` of the file. It runs nothing
by itself (``import optimisation_store`` with ``scripts/`` on the path).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
RESULTS = ROOT / "docs" / "optimisation-results.json"
IMG = ROOT / "docs" / "img"

TABLE3 = [f"seed000_table3_mode{m}_eps{e}.toml" for m in (1, 2) for e in ("0", "0.1", "0.2", "0.3")]
TASKS = ["seed000_task_A.toml", "seed000_task_B.toml"]
GRIDS = ["seed000_table3_mode1_eps0.toml", "seed000_table3_mode2_eps0.toml"]
PARETO = {1: "seed000_pareto_mode1.toml", 2: "seed000_pareto_mode2.toml"}
CABLE = ["seed001_3_3.toml", "seed001_3_3_arm_weight.toml"]
CABLE_FRONT = "seed001_3_3_pareto.toml"
CABLE_FRONT_SEEDS = (0, 1)
HARD = "seed000_hard_margin_reaching.toml"
SECTIONS = ("table3", "tasks", "grid", "pareto", "cable", "cable-front", "hard")
EPS_TARGETS = (0.0, 0.1, 0.2, 0.3)


def _label(problem: str) -> str:
    stem = Path(problem).stem.replace("seed000_", "").replace("seed001_", "")
    if stem.startswith("table3_"):
        m, e = stem.split("_")[1:]
        return f"Table 3, mode {m[-1]}, eps {e[3:]}"
    if stem.startswith("task_"):
        return f"Table 4, task {stem[-1]}"
    if stem == "3_3":
        return "3-3, WMI"
    if stem == "3_3_arm_weight":
        return "3-3 under a 2 kg arm, WFI"
    return stem


def read(path: Path = RESULTS) -> dict[str, Any]:
    """The store at ``path`` (empty when there is none yet)."""
    return json.loads(path.read_text(encoding="utf-8")) if path.exists() else {}


def write(path: Path, res: dict[str, Any]) -> None:
    """Write the store ``res`` to ``path`` in its one format."""
    path.write_text(json.dumps(res, indent=1, sort_keys=True) + "\n", encoding="utf-8")


def update(path: Path, section: str, value: Any, seconds: float, machine: dict[str, Any]) -> dict[str, Any]:
    """Set one section (its value, its ``seconds``, the ``machine``) in the store at ``path`` and
    return the whole store; the file is read again first, so that invocations measuring other
    sections at the same time keep theirs."""
    cur = read(path)
    cur.update({section: value, "machine": machine})
    cur.setdefault("seconds", {})[section] = seconds
    write(path, cur)
    return cur
