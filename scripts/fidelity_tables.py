"""The tables and verdicts of the sections ``scripts/fidelity_study.py`` measures (``fidelity``
with its ``refinement`` and ``seeds``, ``fronts``, ``timing``), from the results store
``docs/optimisation-results.json``.

Part of the rendering of docs/optimisation.md: ``scripts/optimisation_tables.py`` calls these
functions for the markers ``fidelity-table``, ``fidelity-verdict``, ``refinement-table``,
``refinement-verdict``, ``seeds-table``, ``seeds-verdict``, ``fronts-table`` and
``timing-table``. Nothing to run here: ``python scripts/optimisation_tables.py`` prints them.
"""

from __future__ import annotations

from typing import Any


def _f(v: Any, nd: int = 2) -> str:
    """A number with ``nd`` decimals, ``–`` for a missing one."""
    return "–" if v is None else f"{v:.{nd}f}"


def _pm(d: dict[str, Any], role: str) -> str:
    return f"{d[role]:.2f} ± {d[role + '_se']:.2f}"


def fidelity_table(fid: dict[str, Any]) -> str:
    out = [
        "| problem | human-feasible samples: training / selection / validation "
        "| exoopt: training | selection | validation "
        "| scipy DE: training / selection / validation | pymoo GA: training / selection / validation "
        "| previous exoopt (validation) | paper's design (validation) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in fid["rows"]:
        s = r["sets"]
        e = r["exoopt"]

        def three(k: str, r: dict[str, Any] = r) -> str:
            d = r.get(k)
            return "–" if d is None else f"{d['training']:.2f} / {d['selection']:.2f} / {d['validation']:.2f}"

        prev = r.get("exoopt_previous")
        out.append(
            f"| {r['label']} | {s['training']['n_human']:,} / {s['selection']['n_human']:,} / "
            f"{s['validation']['n_human']:,} | {_pm(e, 'training')} | {_pm(e, 'selection')} | {_pm(e, 'validation')} "
            f"| {three('de')} | {three('pymoo_ga')} | {_f(prev['validation'] if prev else None)} "
            f"| {_f(r['paper']['validation'])} |"
        )
    return "\n".join(out)


def fidelity_verdict(fid: dict[str, Any]) -> str:
    rows = fid["rows"]
    lost, gaps = [], []
    for r in rows:
        e = r["exoopt"]
        for k, name in (("de", "scipy DE"), ("pymoo_ga", "pymoo GA")):
            if k in r and r[k]["validation"] > e["validation"] + 1e-9:
                pr = r.get("paired", {}).get(k)
                se = f" ± {pr['se']:.2f} paired standard error" if pr else ""
                lost.append(f"{r['label']} ({name} {r[k]['validation'] - e['validation']:+.2f}{se})")
        se = (e["selection_se"] ** 2 + e["validation_se"] ** 2) ** 0.5
        gaps.append((abs(e["selection"] - e["validation"]) / se, r["label"], e["selection"] - e["validation"]))
    worst = max(gaps)
    n_out = sum(g[0] > 2 for g in gaps)
    out = (
        f"On the validation set exoopt's design is at least as high as both generic optimisers' "
        f"on all {len(rows)} rows."
        if not lost
        else f"On the validation set exoopt's design is below a generic optimiser's on {len(lost)} of "
        f"{len(rows)} rows: " + "; ".join(lost) + " (the paired standard error counts the samples on which the "
        "two designs differ)."
    )
    drop = [r["exoopt"]["training"] - r["exoopt"]["validation"] for r in rows]
    out += (
        f" Training minus validation ROM of the returned design: {min(drop):+.2f} to {max(drop):+.2f} points "
        f"(the optimism of the training set); between the selection and the validation set the difference is "
        f"within two standard errors (of the difference of two independent counts) on {len(rows) - n_out} of "
        f"{len(rows)} rows "
        f"(largest: {worst[1]}, {worst[2]:+.2f} points, {worst[0]:.1f} standard errors)."
    )
    return out


#: The selection stage's parts as the refinement section measures them, each added to the one before.
REFINEMENT_STEPS = (
    ("rerank", "candidates re-ranked only"),
    ("default", "+ DE on the selection set (default)"),
    ("select_polish", "+ compass polish of the best 2 there"),
    ("compass", "+ training-set compass"),
    ("ipopt", "+ IPOPT surrogate"),
)


def refinement_table(fid: dict[str, Any]) -> str:
    out = [
        "| problem | "
        + " | ".join(f"{name} (selection / validation)" for _, name in REFINEMENT_STEPS)
        + " | seconds: IPOPT / training compass / selection stage |",
        "|---|" + "---:|" * (len(REFINEMENT_STEPS) + 1),
    ]
    for r in fid["refinement"]:

        def sv(k: str, r: dict[str, Any] = r) -> str:
            return f"{r[k]['selection']:.2f} / {r[k]['validation']:.2f}"

        out.append(
            f"| {r['label']} | "
            + " | ".join(sv(k) for k, _ in REFINEMENT_STEPS)
            + f" | {r['ipopt_seconds']:.1f} / {r['compass_seconds']:.1f} / {r['default']['select_seconds']:.1f} |"
        )
    return "\n".join(out)


def refinement_verdict(fid: dict[str, Any]) -> str:
    ref = fid["refinement"]
    parts = []
    for k, name in REFINEMENT_STEPS[1:]:
        base = "rerank" if k == "default" else "default"
        d = [r[k]["validation"] - r[base]["validation"] for r in ref]
        ds = [r[k]["selection"] - r[base]["selection"] for r in ref]
        se = [r[base]["validation_se"] for r in ref]
        up = [r["label"] for r, x, e in zip(ref, d, se, strict=True) if x > e]
        down = [r["label"] for r, x, e in zip(ref, d, se, strict=True) if x < -e]
        parts.append(
            f"{name.removeprefix('+ ')} (against {dict(REFINEMENT_STEPS)[base].removeprefix('+ ')}) changes the "
            f"selection-set ROM by {min(ds):+.2f} to {max(ds):+.2f} points and the validation ROM by {min(d):+.2f} to "
            f"{max(d):+.2f} points; by more than one validation standard error ({min(se):.2f}–{max(se):.2f} points) "
            f"up on {', '.join(up) if up else 'no row'} and down on {', '.join(down) if down else 'no row'}"
        )
    t = [r["ipopt_seconds"] for r in ref]
    return (
        "; ".join(parts)[0].upper()
        + "; ".join(parts)[1:]
        + f". The IPOPT surrogate took {min(t):.0f}–{max(t):.0f} s per row. So the DE on the selection set is in the "
        "default pipeline (`select_generations = 40`); the compass polish on the selection set, the training-set "
        "compass search and the IPOPT surrogate are not (`select_polish = 0`, `polish = false`, `refine = false`): "
        "each is one key away."
    )


def seeds_table(fid: dict[str, Any]) -> str:
    out = [
        "| problem | best design known: selection (training) | selection ROM of the returned design, per seed "
        "| largest shortfall (points) | global stage's training best, per seed | long run's training best |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in fid["seeds"]:
        b = r["best_known"]
        sel = [s["selection"] for s in r["seeds"]]
        gl = [s["global_training"] for s in r["seeds"]]
        seeds = " / ".join(str(s["seed"]) for s in r["seeds"])
        lg = max(x["long_training"] for x in r["long"])
        out.append(
            f"| {r['label']} | {b['selection']:.2f} ({r['best_known_training']:.2f}) "
            f"| {' / '.join(f'{x:.2f}' for x in sel)} (seeds {seeds}) | {b['selection'] - min(sel):.2f} "
            f"| {' / '.join(f'{x:.2f}' for x in gl)} | {lg:.2f} |"
        )
    return "\n".join(out)


def seeds_verdict(fid: dict[str, Any]) -> str:
    rows = fid["seeds"]
    short = [(r["best_known"]["selection"] - min(s["selection"] for s in r["seeds"]), r["label"]) for r in rows]
    over = [f"{lab} ({v:.2f})" for v, lab in short if v > 0.05 + 1e-9]
    gshort = [(r["best_known_training"] - min(s["global_training"] for s in r["seeds"]), r["label"]) for r in rows]
    gover = [f"{lab} ({v:.2f})" for v, lab in gshort if v > 0.05 + 1e-9]
    return (
        "On the selection set the returned design of every seed is within 0.05 points of the best design known on "
        + (
            f"all {len(rows)} rows."
            if not over
            else f"{len(rows) - len(over)} of {len(rows)} rows; further on " + "; ".join(over) + "."
        )
        + " On the training set the global stage's best of every seed is within 0.05 points of the best known on "
        + (
            f"all {len(rows)} rows."
            if not gover
            else f"{len(rows) - len(gover)} of {len(rows)} rows; further on " + "; ".join(gover) + "."
        )
    )


def fronts_table(fr: dict[str, Any]) -> str:
    out = [
        "| mode | ε | NSGA-II alone: best ROM at ε' ≥ ε | polished front: best ROM at ε' ≥ ε "
        "| single-objective run at ε | front − single run |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for mode, f in sorted(fr.items()):
        for r in f["rows"]:
            out.append(
                f"| {mode} | {r['eps']:g} | {_f(r['nsga2'])} | {_f(r['front'])} | {r['single']:.2f} "
                f"| {r['front'] - r['single']:+.2f} |"
            )
    foot = "; ".join(
        f"mode {m}: {f['n_points']} front points, "
        + ", ".join(f"{s['method']} {s['evaluations']:,} designs {s['seconds']:.0f} s" for s in f["stages"])
        + f", {f['seconds']:.0f} s in all (load average {f['load']:.1f})"
        for m, f in sorted(fr.items())
    )
    worst = min((r["front"] - r["single"], m, r["eps"]) for m, f in fr.items() for r in f["rows"])
    return (
        "\n".join(out)
        + f"\n\n{foot}. Smallest margin of the front over the single run: {worst[0]:+.2f} points (mode {worst[1]}, "
        f"ε = {worst[2]:g})."
    )


def timing_table(t: dict[str, Any]) -> str:
    out = ["| stage | designs evaluated | seconds |", "|---|---:|---:|"]
    for s in t["stages"]:
        out.append(f"| {s['method']} | {s['evaluations']:,} | {s['seconds']:.1f} |")
    out.append(f"| **whole run** (with building the sets and the report) | | **{t['seconds']:.1f}** |")
    return "\n".join(out) + (
        f"\n\n`{t['problem']}`, seed 0: ROM {t['rom_percent']:.2f} % (validation {t['validation_rom_percent']:.2f} %); "
        f"load average {t['load_1min']:.1f} (1 minute) and {t['load_5min']:.1f} (5 minutes) at the end of the run "
        "on the 2-core machine."
    )
