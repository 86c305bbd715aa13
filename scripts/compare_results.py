"""Run every shipped problem file and compare its ``result.json`` and ``history.csv`` with a saved run.

A refactoring of the optimiser must not change what it finds. This script runs
``exoopt optimize`` on every ``problems/*.toml`` (plus a few method variants, so that every
global stage and the parallel path are exercised) and either saves the outputs::

    python scripts/compare_results.py save BASELINE_DIR

or runs again and compares them with a saved set::

    python scripts/compare_results.py compare BASELINE_DIR [--keep NEW_DIR]

or compares two saved sets (``diff BASELINE_DIR --keep NEW_DIR``).

``result.json`` is compared after dropping what a run may not reproduce (wall-clock
``seconds`` and the package ``versions``); ``history.csv`` is compared byte for byte.

Budgets: a shipped problem runs at its file's settings when that takes about a minute or
less; the exoskeleton ROM problems (differential evolution, 100 x 500 designs) and the
other long searches run with the budget options below (``--population``, ``--generations``,
``--starts``), which change only how long the stages run, not which stages run.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

#: Options that cut a shipped problem's budget, by file stem prefix (first match wins).
REDUCED: list[tuple[str, list[str]]] = [
    ("seed000_pareto", ["--population", "16", "--generations", "6"]),
    ("seed000_hard_margin", ["--population", "24", "--generations", "6", "--starts", "2"]),
    ("seed000_impaired", ["--population", "24", "--generations", "6", "--starts", "2"]),
    ("seed000_", ["--population", "16", "--generations", "8"]),
    ("seed001_3_3_stiff", ["--population", "8", "--generations", "4", "--starts", "2"]),
    ("seed001_3_3_arm", ["--population", "8", "--generations", "4", "--starts", "2"]),
    ("seed001_", ["--population", "8", "--generations", "4", "--starts", "2"]),
]

#: Extra runs: (name, problem file, options) -- every global method and the parallel path.
VARIANTS: list[tuple[str, str, list[str]]] = [
    ("exo_multistart", "seed000_table3_mode2_eps0.toml", ["--method", "multistart", "--starts", "3"]),
    ("exo_grid", "seed000_table3_mode2_eps0.toml", ["--method", "grid", "--no-refine"]),
    ("exo_ga", "seed000_table3_mode1_eps0.toml", ["--method", "ga", "--population", "12", "--generations", "4"]),
    (
        "exo_de_workers2",
        "seed000_table3_mode2_eps0.toml",
        ["--population", "16", "--generations", "8", "--scheduler", "processes", "--workers", "2"],
    ),
    ("cable_ga", "seed001_3_3.toml", ["--method", "ga", "--population", "8", "--generations", "3"]),
    (
        "cable_complex_workers2",
        "seed001_3_3.toml",
        ["--population", "8", "--generations", "4", "--starts", "2", "--scheduler", "processes", "--workers", "2"],
    ),
]


def _runs() -> list[tuple[str, Path, list[str]]]:
    runs = []
    for f in sorted((ROOT / "problems").glob("*.toml")):
        opts = next((o for prefix, o in REDUCED if f.stem.startswith(prefix)), [])
        runs.append((f.stem, f, opts))
    for name, file, opts in VARIANTS:
        runs.append((name, ROOT / "problems" / file, opts))
    return runs


def run_all(out: Path, only: str | None = None, again: bool = True) -> None:
    out.mkdir(parents=True, exist_ok=True)
    exe = [sys.executable, "-m", "exoopt"]
    for name, file, opts in _runs():
        if only and only not in name:
            continue
        d = out / name
        if not again and (d / "cmd.txt").is_file():
            continue
        d.mkdir(parents=True, exist_ok=True)
        cmd = [*exe, "optimize", str(file.relative_to(ROOT)), "--out", str(d), "--no-plots", "--json", *opts]
        if "--scheduler" not in opts:
            cmd += ["--scheduler", "serial"]
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        # a problem file without [bounds] is refused (exit 2): its one-line message is compared
        err = r.stderr.strip().splitlines()[-1] if r.returncode == 2 and r.stderr.strip() else ""
        (d / "cmd.txt").write_text(" ".join(cmd[2:]) + f"\nexit {r.returncode}\n{err}\n", encoding="utf-8")
        print(f"{name}: exit {r.returncode}", flush=True)
        if r.returncode not in (0, 1):
            print(r.stderr, file=sys.stderr)


def _clean(d: Any) -> Any:
    if isinstance(d, dict):
        return {k: _clean(v) for k, v in d.items() if k not in ("seconds", "versions")}
    if isinstance(d, list):
        return [_clean(v) for v in d]
    return d


def compare(base: Path, new: Path, only: str | None = None) -> int:
    bad = 0
    n = 0
    for name, _, _ in _runs():
        if only and only not in name:
            continue
        n += 1
        for f in ("result.json", "history.csv", "cmd.txt"):
            a, b = base / name / f, new / name / f
            if not a.exists():
                continue
            if not b.exists():
                print(f"{name}/{f}: missing in the new run")
                bad += 1
                continue
            if f == "result.json":
                same = _clean(json.loads(a.read_text())) == _clean(json.loads(b.read_text()))
            elif f == "cmd.txt":  # the command, its exit status and a refusal's message
                same = a.read_text().replace(str(base), "OUT").split() == b.read_text().replace(str(new), "OUT").split()
            else:
                same = a.read_bytes() == b.read_bytes()
            if not same:
                print(f"{name}/{f}: DIFFERS")
                bad += 1
    print(f"{n} runs compared: {'all identical' if bad == 0 else f'{bad} files differ'}")
    return 1 if bad else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("action", choices=["save", "compare", "diff"])
    ap.add_argument("baseline", type=Path)
    ap.add_argument("--keep", type=Path, help="folder for the new run (compare; default: a temporary folder)")
    ap.add_argument("--only", help="run only the runs whose name contains this text")
    a = ap.parse_args()
    if a.action == "save":  # runs already saved there are kept (delete the folder to start afresh)
        run_all(a.baseline, a.only, again=False)
        return 0
    if a.action == "diff":
        if a.keep is None:
            ap.error("diff needs --keep NEW_DIR (the second saved set)")
        return compare(a.baseline, a.keep, a.only)
    if a.keep is not None:
        run_all(a.keep, a.only)
        return compare(a.baseline, a.keep, a.only)
    with tempfile.TemporaryDirectory() as tmp:
        run_all(Path(tmp), a.only)
        return compare(a.baseline, Path(tmp), a.only)


if __name__ == "__main__":
    sys.exit(main())
