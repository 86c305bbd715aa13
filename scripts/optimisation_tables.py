"""Render the tables and figures of docs/optimisation.md from the results store (nothing is run).

Reads ``docs/optimisation-results.json`` (``scripts/optimisation_store.py``; measured by
``scripts/optimisation_measure.py`` and ``scripts/fidelity_study.py``) and prints the markdown
of every section it holds, each titled by its marker name:

    python scripts/optimisation_tables.py [--results FILE]

docs/optimisation.md does not hold copies of these tables: its markers ``<!-- generated: NAME -->``
(``rom-tables``, ``rom-verdict``, ``grid-table``, ``pareto-table``, ``cable-table``, ``cable-front-table``,
``hard-tables``, ``seconds``, and those of ``scripts/fidelity_tables.py``) and the figures its prose
quotes, ``{{ opt.NAME }}`` (see ``rom_facts``), are filled in from the results file by the site's
build (``fill``, called by ``scripts/mkdocs_hooks.py``). Updating the JSON updates the page; write
new prose figures as ``{{ opt.NAME }}``, adding the figure to ``rom_facts`` if it is not there yet.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections import Counter
from pathlib import Path
from typing import Any

if str(Path(__file__).resolve().parent) not in sys.path:  # the store module beside this script
    sys.path.insert(0, str(Path(__file__).resolve().parent))

import optimisation_store as store
from fidelity_tables import (
    _f,
    fidelity_table,
    fidelity_verdict,
    fronts_table,
    refinement_table,
    refinement_verdict,
    seeds_table,
    seeds_verdict,
    timing_table,
)
from optimisation_store import EPS_TARGETS, RESULTS, _label


def rom_table(rows: list[dict[str, Any]]) -> str:
    """Two tables (so that no column is hidden at the site's width): exoopt against the paper,
    then the generic optimisers on the same model and budget."""
    out = [
        "| problem | paper (published) | paper's design, this model (validation) | exoopt best | exoopt validation "
        "| exoopt with Carmichael & Liu's GA 500 × 100 (validation) |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        e, eg = r["exoopt"], r.get("exoopt_ga", {})
        out.append(
            f"| {_label(r['problem'])} | {_f(r['published_rom'])} | {_f(r['reference_rom'])} "
            f"({_f(r['reference_validation'])}) | {_f(e['best'])} | {_f(e['validation'])} "
            f"| {_f(eg.get('best'))} ({_f(eg.get('validation'))}) |"
        )
    out += [
        "",
        "| problem | exoopt best | DE best (validation) | pymoo GA best (validation) | evaluations exoopt / DE / GA "
        "| seconds exoopt / DE / GA |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        e, de, ga = r["exoopt"], r["de"], r["pymoo_ga"]
        out.append(
            f"| {_label(r['problem'])} | {_f(e['best'])} | {_f(de['best'])} ({_f(de['validation'])}) "
            f"| {_f(ga['best'])} ({_f(ga['validation'])}) "
            f"| {e['n_evaluations']:,} / {de['n_evaluations']:,} / {ga['n_evaluations']:,} "
            f"| {e['seconds']:.1f} / {de['seconds']:.1f} / {ga['seconds']:.1f} |"
        )
    return "\n".join(out)


def _points(values: list[float]) -> str:
    """``0.04–0.27`` (or one value) for a list of differences in points."""
    lo, hi = min(values), max(values)
    return f"{lo:.2f}" if abs(hi - lo) < 0.005 else f"{lo:.2f}–{hi:.2f}"


def _rows(names: list[str]) -> str:
    return "; ".join(names) if names else "none"


def rom_facts(rows: list[dict[str, Any]]) -> dict[str, str]:
    """The figures the prose of docs/optimisation.md quotes, computed from the same rows as its tables."""
    tol = 1e-9
    f: dict[str, str] = {"n_rows": str(len(rows))}
    for r in rows:  # each row's figures, e.g. best_table3_mode2_eps0
        stem = Path(r["problem"]).stem.replace("seed000_", "")
        f[f"best_{stem}"] = _f(r["exoopt"]["best"])
        f[f"validation_{stem}"] = _f(r["exoopt"]["validation"])
        f[f"paper_design_{stem}"] = _f(r["reference_rom"])
        f[f"de_{stem}"] = _f(r["de"]["best"])
    with_ga = [r for r in rows if r.get("exoopt_ga", {}).get("best") is not None]
    ga_lower = [
        (_label(r["problem"]), r["exoopt"]["best"] - r["exoopt_ga"]["best"])
        for r in with_ga
        if r["exoopt_ga"]["best"] < r["exoopt"]["best"] - tol
    ]
    ga_higher = [
        r
        for r in rows
        if r.get("exoopt_ga", {}).get("best") is not None and r["exoopt_ga"]["best"] > r["exoopt"]["best"] + tol
    ]
    f["ga_lower_rows"] = str(len(ga_lower))
    f["ga_lower_by"] = _points([d for _, d in ga_lower]) if ga_lower else "0"
    f["ga_higher_rows"] = str(len(ga_higher))
    f["ga_lower_list"] = _rows([n for n, _ in ga_lower])
    generic = [max(r["de"]["best"], r["pymoo_ga"]["best"]) for r in rows]
    strict = [
        (_label(r["problem"]), r["exoopt"]["best"] - g)
        for r, g in zip(rows, generic, strict=True)
        if r["exoopt"]["best"] > g + tol
    ]
    f["strictly_highest_rows"] = str(len(strict))
    f["strictly_highest_by"] = _points([d for _, d in strict]) if strict else "0"
    f["strictly_highest_list"] = _rows([n for n, _ in strict])
    f["tied_rows"] = str(sum(abs(r["exoopt"]["best"] - g) <= tol for r, g in zip(rows, generic, strict=True)))
    above_ref = [r["exoopt"]["best"] - r["reference_rom"] for r in rows]
    f["above_paper_design_by"] = _points(above_ref)
    above_pub = [_label(r["problem"]) for r in rows if r["exoopt"]["best"] > r["published_rom"] + tol]
    f["above_published_list"] = _rows(above_pub)
    drop = [r["exoopt"]["best"] - r["exoopt"]["validation"] for r in rows]
    f["validation_drop_max"] = f"{max(drop):.2f}"
    f["validation_rise_rows"] = str(sum(d < -tol for d in drop))
    short = [
        f"{_label(r['problem'])} after {r['de']['n_evaluations']:,}"
        for r in rows
        if r["de"]["n_evaluations"] < r["exoopt"]["n_evaluations"] - 100
    ]
    f["de_stopped_rows"] = str(len(short))
    f["de_stopped_list"] = _rows(short)
    return f


def rom_verdict(rows: list[dict[str, Any]]) -> str:
    lost = []
    for r in rows:
        e = r["exoopt"]["best"]
        for k, name in (("de", "DE"), ("pymoo_ga", "pymoo GA")):
            if r[k]["best"] > e + 1e-9:
                lost.append(f"{_label(r['problem'])}: {name} {r[k]['best'] - e:+.2f} points")
        if r["reference_rom"] > e + 1e-9:
            lost.append(f"{_label(r['problem'])}: paper's design {r['reference_rom'] - e:+.2f} points")
    val = []
    for r in rows:
        e = r["exoopt"]["validation"]
        for v, name in (
            (r["de"]["validation"], "DE"),
            (r["pymoo_ga"]["validation"], "pymoo GA"),
            (r["reference_validation"], "paper's design"),
        ):
            if v is not None and v > e + 1e-9:
                val.append(f"{_label(r['problem'])}: {name} {v - e:+.2f}")
    out = (
        "On the optimisation sample set exoopt's best is at least as high as DE's, pymoo's GA's and the "
        "paper's design's on every row."
        if not lost
        else "On the optimisation sample set exoopt's best is lower on: " + "; ".join(lost) + "."
    )
    if val:
        out += " On the validation set exoopt's design is below another design on: " + "; ".join(val) + "."
    return out


def grid_table(grid: list[dict[str, Any]], table3: list[dict[str, Any]] | None) -> str:
    best = {r["problem"]: r["exoopt"]["best"] for r in table3 or []}
    out = [
        "| problem | designs on the 10° grid | grid best ROM % | grid best design (a0x, a0y, a1, a2, a3) "
        "| exoopt best ROM % | seconds (grid) |",
        "|---|---:|---:|---|---:|---:|",
    ]
    for g in grid:
        d = g["best_design"]
        des = ", ".join(f"{d[k]:g}" for k in ("a0x", "a0y", "a1", "a2", "a3"))
        out.append(
            f"| {_label(g['problem'])} | {g['n_evaluated']:,} | {_f(g['best_rom'])} | {des} "
            f"| {_f(best.get(g['problem']))} | {g['seconds']:.1f} |"
        )
    return "\n".join(out)


def pareto_table(pareto: dict[str, Any], table3: list[dict[str, Any]] | None) -> str:
    t3 = {}
    for r in table3 or []:
        stem = Path(r["problem"]).stem
        m, e = stem.split("_")[2:]
        t3[(m[-1], float(e[3:]))] = r
    out = [
        "| mode | eps | front: largest eps ≤ eps (ROM %) | front: smallest eps ≥ eps (ROM %) "
        "| Table 3 paper's design, this model | Table 3 exoopt best |",
        "|---|---:|---|---|---:|---:|",
    ]
    for mode, p in sorted(pareto.items()):
        for t in EPS_TARGETS:
            a = p["at"][f"{t:g}"]
            lo = f"{a['below']['eps']:.4f} ({a['below']['rom_percent']:.2f})" if a["below"] else "–"
            hi = f"{a['above']['eps']:.4f} ({a['above']['rom_percent']:.2f})" if a["above"] else "–"
            r = t3.get((mode, t))
            out.append(
                f"| {mode} | {t:g} | {lo} | {hi} | {_f(r['reference_rom'] if r else None)} "
                f"| {_f(r['exoopt']['best'] if r else None)} |"
            )
    foot = "; ".join(
        f"mode {m}: {p['n_points']} front points, {p['n_evaluations']:,} evaluations, {p['seconds']:.1f} s"
        for m, p in sorted(pareto.items())
    )
    return "\n".join(out) + f"\n\n{foot}."


def cable_table(rows: list[dict[str, Any]]) -> str:
    out = [
        "| problem | design | r1, r2, d1, d2 (mm) | WMI | GSCI | WFI | status | evaluations | seconds |",
        "|---|---|---|---:|---:|---:|---|---:|---:|",
    ]

    def des(d: dict[str, float]) -> str:
        return ", ".join(f"{d[k]:.1f}" for k in ("r1", "r2", "d1", "d2"))

    for r in rows:
        m, rm, pub = r["metrics"], r["reference_metrics"], r["published"]
        lab = _label(r["problem"])
        out.append(
            f"| {lab} | exoopt ({r['objective']}) | {des(r['design'])} | {_f(m.get('wmi'), 3)} "
            f"| {_f(m.get('gsci'), 3)} | {_f(m.get('wfi'), 3)} | {r['status']} | {r['n_evaluations']:,} "
            f"| {r['seconds']:.1f} |"
        )
        out.append(
            f"| {lab} | Mustafa et al.'s design, this model | {des(r['reference_design'])} | {_f(rm.get('wmi'), 3)} "
            f"| {_f(rm.get('gsci'), 3)} | {_f(rm.get('wfi'), 3)} | | | |"
        )
        if pub:
            out.append(
                f"| {lab} | Mustafa et al.'s design, published | 398, 103, 148, 96 | {_f(pub.get('wmi'), 3)} "
                f"| {_f(pub.get('gsci'), 3)} | – | | | |"
            )
    return "\n".join(out)


def cable_front_table(cf: dict[str, Any]) -> str:
    out = [
        "| seed | GSCI ≥ g | NSGA-II alone: best WMI | polished at g: WMI (GSCI) | front: best WMI "
        "| single-objective run: WMI (GSCI) | front − single run |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for run in cf["runs"]:
        for r in run["rows"]:
            p, s = r["polished"], r["single"]
            out.append(
                f"| {run['seed']} | {r['gsci']:.3f} | {_f(r['nsga2'], 4)} | {p['wmi']:.4f} ({p['gsci']:.3f}) "
                f"| {_f(r['front'], 4)} | {s['wmi']:.4f} ({s['gsci']:.3f}) | {r['front'] - s['wmi']:+.4f} |"
            )
    foot = "; ".join(
        f"seed {run['seed']}: {run['n_points']} front points ({run['n_nsga2_points']} from NSGA-II alone), "
        + ", ".join(f"{s['method']} {s['evaluations']:,} designs {s['seconds']:.0f} s" for s in run["stages"])
        + f", {run['seconds']:.0f} s in all (load average {run['load']:.1f})"
        for run in cf["runs"]
    )
    end = [(run["rows"][0]["front"] - run["rows"][0]["single"]["wmi"], run["seed"]) for run in cf["runs"]]
    worst = min((r["front"] - r["single"]["wmi"], run["seed"], r["gsci"]) for run in cf["runs"] for r in run["rows"])
    rows = [(run["seed"], r) for run in cf["runs"] for r in run["rows"] if r["nsga2"] is not None]
    lift = max((r["front"] - r["nsga2"], seed, r["gsci"]) for seed, r in rows)
    return (
        "\n".join(out) + f"\n\nMeasured {cf['date']}; {foot}. The front's best WMI (any GSCI) against the default "
        "single-objective run: "
        + ", ".join(f"{d:+.4f} (seed {s})" for d, s in end)
        + f"; smallest margin of the front over the single run at any target: {worst[0]:+.4f} (seed {worst[1]}, "
        f"g = {worst[2]:.3f}); largest gain of the polish over NSGA-II alone: {lift[0]:+.4f} (seed {lift[1]}, "
        f"g = {lift[2]:.3f})."
    )


def hard_table(h: dict[str, Any]) -> str:
    d = h["design"]
    des = ", ".join(f"{d[k]:.2f}" for k in ("a0x", "a0y", "a1", "a2", "a3"))
    lines = [
        "| | design (a0x, a0y, a1, a2, a3) ° | a1 + a2 (°) | reached % | status |",
        "|---|---|---:|---:|---|",
        f"| exoopt | {des} | {h['objective']:.2f} | {h['rom_percent']:.2f} | {h['status']} |",
        f"| Carmichael & Liu's design (71.5, 32.3, 63.8, 71.1, -25.7) | same model | {h['reference_objective']:.2f} "
        f"| {h['reference_rom_percent']:.2f} | "
        f"{'meets' if h['reference_meets_requirements'] else 'misses'} the requirement |",
        "",
        "| stage | evaluations | best a1 + a2 | violation | status | seconds |",
        "|---|---:|---:|---:|---|---:|",
    ]
    for s in h["stages"]:
        lines.append(
            f"| {s['method']} | {s['evaluations']:,} | {s['best']:.3f} | {s['best_violation']:.3g} "
            f"| {s['status']} | {s['seconds']:.1f} |"
        )
    for s in h["stages"]:
        if "ipopt_statuses" in s:
            c = Counter(s["ipopt_statuses"])
            lines.append("")
            lines.append(
                f"IPOPT exchange solves ({len(s['ipopt_statuses'])}): "
                + ", ".join(f"{k} × {v}" for k, v in c.most_common())
                + "."
            )
    lines.append("")
    lines.append("| min margin (after clearance / eps) | value |")
    lines.append("|---|---:|")
    for k, v in h["min_margins"].items():
        unit = h["margin_units"].get(k, "")
        lines.append(f"| {k} | {v:.4g}{' °' if unit == 'deg' else ' (σ_min − ε, unitless)'} |")
    return "\n".join(lines)


def _ga_sentence(rows: list[dict[str, Any]]) -> str:
    """How Carmichael & Liu's GA (same pipeline, previous version) compares with DE on the training set."""
    lower = [r for r in rows if "exoopt_ga" in r and r["exoopt_ga"]["best"] < r["exoopt"]["best"] - 1e-9]
    higher = [r for r in rows if "exoopt_ga" in r and r["exoopt_ga"]["best"] > r["exoopt"]["best"] + 1e-9]
    d = [r["exoopt"]["best"] - r["exoopt_ga"]["best"] for r in lower]
    return (
        f"With Carmichael & Liu's GA (population 500 × 100) as the global stage instead of DE, the pipeline "
        f"ended lower on {len(lower)} of {len(rows)} rows"
        + (f" (by {min(d):.2f}–{max(d):.2f} points)" if d else "")
        + f" and higher on {len(higher)} (training set; measured with the pipeline before the selection stage)."
    )


def generated(res: dict[str, Any]) -> tuple[dict[str, str], dict[str, str]]:
    """``(sections, facts)`` of docs/optimisation.md: the tables by name and the figures its prose
    quotes, from one results file. The site's build writes them into the page (the markers
    ``<!-- generated: NAME -->`` and ``{{ opt.NAME }}``), so prose and tables cannot disagree."""
    sections: dict[str, str] = {}
    facts: dict[str, str] = {}
    rows = (res.get("table3") or []) + (res.get("tasks") or [])
    if rows:
        sections["rom-tables"] = rom_table(rows)
        sections["rom-verdict"] = rom_verdict(rows)
        facts.update(rom_facts(rows))
    t3 = res.get("table3")
    if "grid" in res:
        sections["grid-table"] = grid_table(res["grid"], t3)
    if "pareto" in res:
        sections["pareto-table"] = pareto_table(res["pareto"], t3)
    if "cable" in res:
        sections["cable-table"] = cable_table(res["cable"])
    if res.get("cable-front"):
        sections["cable-front-table"] = cable_front_table(res["cable-front"])
    if "hard" in res:
        sections["hard-tables"] = hard_table(res["hard"])
    fid = res.get("fidelity")
    if fid:
        sections["fidelity-table"] = fidelity_table(fid)
        sections["fidelity-verdict"] = fidelity_verdict(fid)
        sections["refinement-table"] = refinement_table(fid)
        sections["refinement-verdict"] = refinement_verdict(fid)
        if fid.get("seeds"):
            sections["seeds-table"] = seeds_table(fid)
            sections["seeds-verdict"] = seeds_verdict(fid)
    if rows:
        sections["ga-sentence"] = _ga_sentence(rows)
    if res.get("fronts"):
        sections["fronts-table"] = fronts_table(res["fronts"])
    if res.get("timing"):
        sections["timing-table"] = timing_table(res["timing"])
    if "seconds" in res:
        sections["seconds"] = ", ".join(f"{k} {v:,.0f} s" for k, v in sorted(res["seconds"].items()))
    if "machine" in res:
        m = res["machine"]
        facts.update({f"machine_{k}": str(v) for k, v in m.items() if not isinstance(v, dict | list)})
    return sections, facts


def fill(page: str, res: dict[str, Any]) -> str:
    """``page`` with its generated sections and figures filled in from ``res``; an unknown name is an error."""
    sections, facts = generated(res)

    def section(m: re.Match[str]) -> str:
        if m.group(1) not in sections:
            raise KeyError(f"<!-- generated: {m.group(1)} -->: no such section in the results ({', '.join(sections)})")
        return sections[m.group(1)]

    def fact(m: re.Match[str]) -> str:
        if m.group(1) not in facts:
            raise KeyError(f"{{{{ opt.{m.group(1)} }}}}: no such figure in the results ({', '.join(facts)})")
        return facts[m.group(1)]

    page = re.sub(r"<!-- generated: ([\w-]+) -->", section, page)
    return re.sub(r"\{\{ opt\.(\w+) \}\}", fact, page)


def markdown(res: dict[str, Any]) -> str:
    """Every generated section of the results file, titled by its marker name."""
    sections, _ = generated(res)
    return "\n\n".join(f"<!-- {name} -->\n{text}" for name, text in sections.items())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default=str(RESULTS), help="the results store to read")
    ap.add_argument("--print-only", action="store_true", help="accepted and ignored: this script only prints")
    a = ap.parse_args(argv)
    print(markdown(store.read(Path(a.results))))
    print(
        "(docs/optimisation.md takes these tables from the results file when the site is built: nothing to paste)",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
