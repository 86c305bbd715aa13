"""Mutation testing of exoopt's core modules with mutmut; writes ``benchmarks/mutation.json`` and ``.md``.

Each group below is run in its own copy of the repository (``.mutation/<group>``, ignored by git):
mutmut 3 rewrites every function of the group's modules into mutants (an operator swapped, a
constant changed, an argument dropped, ...), runs the group's tests once to learn which tests reach
which function, then runs those tests against each mutant. A mutant the tests do not fail on
*survived*: either a test is missing or the mutant is equivalent (behaves as the original, e.g.
``np.asarray(x, float)`` -> ``np.asarray(x, None)`` on an input that is already float). Survivors
judged equivalent are listed with their reason in ``benchmarks/mutation-equivalent.toml``; the
report counts them apart.

mutmut does not mutate decorated functions, so the numba kernels (``@numba.njit``) are not
mutated here; they are held to their numpy definitions by the kernel-against-definition
property tests (``tests/cable/test_kernels.py``, ``tests/exo/test_evaluate.py``).

    python scripts/mutation.py                       # every group (hours on two cores)
    python scripts/mutation.py --groups complex,schema --jobs 2
    python scripts/mutation.py --report              # rewrite the report from the last runs
    python scripts/mutation.py --groups human --report --set-before   # keep its scores as "before"

Not run in CI: a group takes from a few minutes to an hour. Runs resume: a group's folder keeps
mutmut's results, and mutmut re-tests only the functions that changed since (``--fresh`` starts over).

``--set-before`` stores a group's current score as its *before* value (in the group's record,
``"before"``, kept by later runs), so the report shows the score before the tests that a run's
survivors asked for were written beside the score after.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

from exoopt.fileio import atomic_write

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / ".mutation"
OUT_JSON = ROOT / "benchmarks" / "mutation.json"
OUT_MD = ROOT / "benchmarks" / "mutation.md"
EQUIVALENT = ROOT / "benchmarks" / "mutation-equivalent.toml"

#: group -> (modules to mutate, tests to run). The tests are the modules' own (mirrored) tests
#: and the ones that exercise them through another path.
GROUPS: dict[str, tuple[list[str], list[str]]] = {
    "evaluate": (["exoopt/exo/evaluate.py", "exoopt/exo/rom_result.py"], ["tests/exo/test_evaluate.py"]),
    "exo-margins": (
        ["exoopt/exo/margins.py", "exoopt/exo/kinematics.py", "exoopt/exo/collision.py", "exoopt/constraints/core.py"],
        ["tests/exo", "tests/constraints"],
    ),
    "exo-tasks": (["exoopt/exo/tasks.py", "exoopt/exo/samples.py", "exoopt/exo/design.py"], ["tests/exo"]),
    "human": (["exoopt/human/rom.py"], ["tests/human"]),
    "cable-statics": (
        ["exoopt/cable/statics.py", "exoopt/cable/stiffness.py", "exoopt/cable/tensions.py"],
        [
            "tests/cable/test_statics.py",
            "tests/cable/test_stiffness.py",
            "tests/cable/test_tensions.py",
            # the induced-vector test against clarabel's LP on 10,000 poses (about 46 s on two busy
            # cores, per surviving mutant) is left to the ordinary suite: here the degenerate cases
            # check induced_vector_closure and ForceClosureLP by hand, and the kernel-against-numpy
            # test on 10,000 poses of random layouts the induced-vector test itself
            "-k",
            "not induced_vectors_agree_with_lp_on_10000_poses",
        ],
    ),
    "cable-workspace": (
        ["exoopt/cable/workspace.py", "exoopt/cable/interference.py"],
        ["tests/cable/test_workspace.py", "tests/cable/test_interference.py"],
    ),
    "complex": (["exoopt/optimize/search/complex.py"], ["tests/optimize/search/test_complex.py"]),
    "cable-exchange": (
        ["exoopt/optimize/cable/task_stages.py", "exoopt/optimize/cable/nlp.py"],
        ["tests/optimize/cable/test_nlp.py"],
    ),
    "checkpoint": (
        ["exoopt/optimize/core/checkpoint.py", "exoopt/optimize/core/codec.py", "exoopt/optimize/core/resumable.py"],
        [
            "tests/optimize/core/test_codec.py",
            "tests/optimize/core/test_checkpoint.py",
            "tests/optimize/core/test_resumable.py",
            # the real-signal tests run whole optimisations in subprocesses (minutes per mutant), the
            # resume-to-the-same-result ones whole optimisations in-process, the command-line refusals
            # an optimisation each (over a minute, and 20 s, per surviving mutant): they are left to
            # the ordinary suite; the unit tests here hold the same checks message by message
            "-k",
            "not signal and not sigint and not resume_reaches and not nsga2 and not refinement"
            " and not cable_complex and not another_problem and not stage_record and not crafted"
            " and not subfolder",
        ],
    ),
    "schema": (
        ["exoopt/optimize/core/schema.py", "exoopt/optimize/core/expression.py"],
        [
            "tests/optimize/core/test_schema.py",
            "tests/optimize/core/test_expression.py",
            "tests/optimize/core/test_problem.py",
            "tests/optimize/core/test_keywords.py",
            "tests/cli/test_bad_inputs.py",
            # the keywords-against-file test evaluates four shipped problems' designs, three keyword
            # tests run whole optimisations (together over a minute per surviving mutant): they are
            # left to the ordinary suite; the schema's own tests, the other keyword tests and the
            # command-line refusals hold their checks of the validation here
            "-k",
            "not keywords_give_the_problem_of_the_same_file and not a_constraint_object_counts"
            " and not optimize_takes_any_setting and not optimize_result_equals",
        ],
    ),
}

_STATUS_KEYS = ("killed", "survived", "timeout", "suspicious", "no_tests", "skipped", "segfault")


def _copy_repo(dest: Path) -> None:
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    for name in files.decode().split("\0"):
        if not name or not (ROOT / name).is_file():
            continue
        target = dest / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, target)


def _configure(dest: Path, modules: list[str], tests: list[str]) -> None:
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    conf = [
        "",
        "[tool.mutmut]",
        'source_paths = ["exoopt"]',
        f"only_mutate = {json.dumps(modules)}",
        f"pytest_add_cli_args_test_selection = {json.dumps(tests)}",
        'pytest_add_cli_args = ["-p", "no:cacheprovider", "-q", "-x"]',
        # the data the tests read (problem files, examples, docs pages) beside the mutated package
        'also_copy = ["problems", "examples", "docs", "scripts", "benchmarks", "README.md", "mkdocs.yml", ".ci"]',
        "",
    ]
    (dest / "pyproject.toml").write_text(text + "\n".join(conf), encoding="utf-8")


def _mutmut(dest: Path, *args: str, log: Path | None = None) -> str:
    # mutmut forks each mutant's tests from the process that ran them all once; numba's GNU OpenMP
    # layer kills (SIGTERM: "suspicious") a forked process that runs a parallel kernel after its
    # parent did, so the kernels use numba's fork-safe workqueue layer here
    env = {**os.environ, "HYPOTHESIS_PROFILE": "ci", "PYTHONPATH": str(dest), "NUMBA_THREADING_LAYER": "workqueue"}
    out = subprocess.run(
        [sys.executable, "-m", "mutmut", *args], cwd=dest, env=env, capture_output=True, text=True, check=False
    )
    if log is not None:
        log.write_text(out.stdout + out.stderr, encoding="utf-8")
    return out.stdout


_DIFFS = """
import json, sys
from mutmut.mutation.diff_apply import find_mutant, get_diff_for_mutant
out = {}
for name in json.loads(sys.stdin.read()):
    text = get_diff_for_mutant(name, path=find_mutant(name).path)
    out[name] = [ln for ln in text.splitlines() if ln[:1] in "+-" and ln[:3] not in ("+++", "---")]
print(json.dumps(out))
"""


def _diffs(dest: Path, names: list[str]) -> dict[str, list[str]]:
    """The changed lines of each mutant (``-`` original, ``+`` mutant, stripped), in one process."""
    if not names:
        return {}
    env = {**os.environ, "PYTHONPATH": str(dest)}
    out = subprocess.run(
        [sys.executable, "-c", _DIFFS], cwd=dest, env=env, input=json.dumps(names), capture_output=True, text=True
    )
    if out.returncode != 0:
        return {n: [] for n in names}
    return {k: [ln[0] + " " + ln[1:].strip() for ln in v] for k, v in json.loads(out.stdout).items()}


def run_group(name: str, jobs: int, fresh: bool) -> dict:
    modules, tests = GROUPS[name]
    dest = WORK / name
    if fresh and dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True, exist_ok=True)
    _copy_repo(dest)
    _configure(dest, modules, tests)
    t0 = time.monotonic()
    print(f"{name}: mutating {', '.join(modules)} (tests: {' '.join(tests)})", flush=True)
    _mutmut(dest, "run", "--max-children", str(jobs), log=dest / "mutmut-run.log")
    seconds = time.monotonic() - t0
    log = (dest / "mutmut-run.log").read_text(encoding="utf-8", errors="replace")
    if "failed to collect stats" in log or "clean tests failed" in log.lower():
        raise SystemExit(f"{name}: the tests fail on the unmutated code under mutmut (see {dest / 'mutmut-run.log'})")
    _mutmut(dest, "export-cicd-stats")
    stats_file = dest / "mutants" / "mutmut-cicd-stats.json"
    if not stats_file.is_file():
        raise SystemExit(f"{name}: mutmut gave no statistics (see {dest / 'mutmut-run.log'})")
    stats = json.loads(stats_file.read_text())
    pattern = re.compile(r"\s*(\S+): (survived|timeout|suspicious|no tests)")
    found = [pattern.match(ln) for ln in _mutmut(dest, "results").splitlines()]
    pairs = [(m.group(1), m.group(2)) for m in found if m]
    diffs = _diffs(dest, [n for n, _ in pairs])
    survivors = [{"mutant": n, "status": st, "diff": diffs.get(n, [])} for n, st in pairs]
    record = {
        "modules": modules,
        "tests": tests,
        "seconds": round(seconds, 1),
        "date": time.strftime("%Y-%m-%d"),
        **{k: int(stats.get(k, 0)) for k in ("total", *_STATUS_KEYS)},
        "not_killed": survivors,
    }
    print(f"{name}: {record['killed']} of {record['total']} killed in {seconds:.0f} s", flush=True)
    return record


def _equivalent() -> dict[str, str]:
    if not EQUIVALENT.is_file():
        return {}
    return {str(k): str(v) for k, v in tomllib.loads(EQUIVALENT.read_text(encoding="utf-8")).get("mutant", {}).items()}


def score(r: dict, eq: dict[str, str]) -> dict:
    """A group record's score: killed (timeouts included), equivalent, and percent of the rest."""
    n_eq = sum(1 for s in r["not_killed"] if s["mutant"] in eq)
    killed = r["killed"] + r["timeout"]
    denom = max(1, r["total"] - n_eq - r["skipped"])
    return {"total": r["total"], "killed": killed, "equivalent": n_eq, "score": round(100.0 * killed / denom, 1)}


def _before(r: dict) -> str:
    b = r.get("before")
    if b is None:
        return ""
    return f"{b['killed']} / {b['total']}, {b['equivalent']} eq.: {b['score']:.1f} % ({b['date']})"


def report(results: dict[str, dict]) -> str:
    eq = _equivalent()
    lines = [
        "# Mutation testing",
        "",
        "Written by `scripts/mutation.py` (mutmut 3) from `benchmarks/mutation.json`; equivalent mutants and",
        "their reasons are in `benchmarks/mutation-equivalent.toml`. The score counts a timed-out mutant as",
        "killed (the tests did not pass) and leaves equivalent mutants out of the total. *Before* is the",
        "score recorded (`--set-before`) before the tests its survivors asked for were written.",
        "",
        "| group | modules | mutants | killed | survived | equivalent | score | before | run (s) | date |",
        "|---|---|---:|---:|---:|---:|---:|---|---:|---|",
    ]
    for name, r in results.items():
        sc = score(r, eq)
        mods = ", ".join(f"`{m.removeprefix('exoopt/')}`" for m in r["modules"])
        lines.append(
            f"| {name} | {mods} | {r['total']} | {sc['killed']} | {r['survived']} | {sc['equivalent']} | "
            f"{sc['score']:.1f} % | {_before(r)} | {r['seconds']:.0f} | {r['date']} |"
        )
    missing = [g for g in GROUPS if g not in results]
    if missing:
        names = ", ".join(f"`{g}`" for g in missing)
        lines += ["", f"Not run yet: {names} (`python scripts/mutation.py --groups ...`)."]
    for name, r in results.items():
        left = [s for s in r["not_killed"] if s["status"] != "timeout"]
        if not left:
            continue
        lines += ["", f"## {name}: not killed", ""]
        for s in left:
            why = eq.get(s["mutant"])
            change = " / ".join(f"`{d}`" for d in s["diff"][:2]) or "(no diff)"
            lines.append(f"- `{s['mutant']}` ({s['status']}): {change}" + (f" — equivalent: {why}" if why else ""))
    return "\n".join(lines) + "\n"


def _write(path: Path, text: str) -> None:
    with atomic_write(path, "w") as fh:
        fh.write(text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--groups", default=",".join(GROUPS), help="comma-separated, of: " + ", ".join(GROUPS))
    ap.add_argument("--jobs", type=int, default=2, help="mutants tested at once")
    ap.add_argument("--fresh", action="store_true", help="discard earlier results of the groups run")
    ap.add_argument("--report", action="store_true", help="only rewrite the report from benchmarks/mutation.json")
    ap.add_argument("--set-before", action="store_true", help="store the groups' scores as their 'before' values")
    a = ap.parse_args(argv)
    results = json.loads(OUT_JSON.read_text()) if OUT_JSON.is_file() else {}
    names = a.groups.split(",")
    for name in names:
        if name not in GROUPS:
            ap.error(f"unknown group {name!r}; choose from {', '.join(GROUPS)}")
    if a.report and a.set_before and (absent := [n for n in names if n not in results]):
        ap.error(f"no run of {', '.join(absent)} to take a 'before' score from")
    for name in names:
        if not a.report:
            before = results.get(name, {}).get("before")
            results[name] = run_group(name, a.jobs, a.fresh)
            if before is not None:
                results[name]["before"] = before
        if a.set_before and name in results:
            results[name]["before"] = {**score(results[name], _equivalent()), "date": results[name]["date"]}
        if not a.report or a.set_before:
            _write(OUT_JSON, json.dumps(results, indent=1) + "\n")
            _write(OUT_MD, report(results))
    _write(OUT_MD, report(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
