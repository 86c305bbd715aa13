"""Write docs/reproduction.md: exoopt's numbers beside the papers' published ones.

Run: ``python scripts/reproduction_table.py [--out docs/reproduction.md]``. Uses the
default collision model (fitted by scripts/fit_collision.py, see FITTED in
exoopt/exo/collision.py) and the built-in sample set.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from exoopt.cable.layout import layout_3_3
from exoopt.cable.workspace import WorkspaceLimits, evaluate_workspace, human_theta_max_profile
from exoopt.exo.collision import CollisionModel
from exoopt.published import published, seed000_cases
from exoopt.reproduction import case_roms, grid_best, published_grid_best, task_samples
from exoopt.sampling.so3 import covering_radius, mean_nearest_neighbour_angle

ROOT = Path(__file__).resolve().parent.parent


def seed000_section(fit: dict | None) -> list[str]:
    pub = published()["seed000"]
    full = task_samples("full")
    q = full.quaternions
    psi = q[full.human.feasible]
    lines = ["## Carmichael & Liu", "", "### Sample set and ψ_H", ""]
    lines += [
        "| quantity | paper | exoopt |",
        "|---|---|---|",
        f"| rotations in the set | {pub['sampling']['n_rotations']:,} | {full.n_samples:,} (repulsion, seed 0) |",
        f"| human-feasible ψ_H | {pub['sampling']['n_human_feasible']:,} (17.42 %) | {full.n_human:,} "
        f"({100 * full.n_human / full.n_samples:.2f} %) |",
        f"| of which removed by the humerus-torso check | — | {full.human.n_torso_collision} |",
        f"| mean nearest-neighbour angle in ψ_H | {pub['sampling']['mean_neighbour_angle_deg']}° | "
        f"{np.degrees(mean_nearest_neighbour_angle(psi)):.2f}° |",
        f"| mean nearest-neighbour angle, whole set | — | {np.degrees(mean_nearest_neighbour_angle(q)):.2f}° |",
        f"| covering radius (estimated), whole set | — | {np.degrees(covering_radius(q)):.2f}° |",
        "",
    ]
    cm = CollisionModel()
    off = CollisionModel(enabled=False)
    model = case_roms(cm)
    free = case_roms(off)
    cases = seed000_cases()
    lines += [
        "### Table 3 and Table 4 under the default collision model",
        "",
        "| case | design (α0x, α0y, α1, α2, α3) ° | paper ROM % | exoopt ROM % | residual | without collisions % |",
        "|---|---|---|---|---|---|",
    ]
    for c, r, f in zip(cases, model, free, strict=True):
        d = ", ".join(f"{v:g}" for v in c["design"])
        lines.append(f"| {c['label']} | {d} | {c['rom']:.2f} | {r:.2f} | {r - c['rom']:+.2f} | {f:.2f} |")
    res = model - np.array([c["rom"] for c in cases])
    lines += [
        "",
        f"Mean absolute residual {np.mean(np.abs(res)):.2f} points, largest {np.max(np.abs(res)):.2f} points.",
        "",
    ]
    t = time.time()
    gb, gd = grid_best(cm, 2, 0.0)
    gt = time.time() - t
    gb0, gd0 = grid_best(off, 2, 0.0)
    lines += [
        "### Exhaustive 10° grid (§4.1, mode 2, ε = 0)",
        "",
        "| | paper | exoopt, default collision model | exoopt, no collisions |",
        "|---|---|---|---|",
        f"| best ROM % | {published_grid_best():.1f} | {gb:.2f} | {gb0:.2f} |",
        f"| best design ° | — | {', '.join(f'{v:g}' for v in gd)} | {', '.join(f'{v:g}' for v in gd0)} |",
        f"| time | 15.5 h on 8 cores | {gt:.0f} s on 2 cores | |",
        "",
        "Grid: each parameter from its lower bound in 10° steps up to its upper bound "
        "(14 × 5 × 15 × 15 × 7 = 110,250 designs).",
        "",
    ]
    lines += ["### Fitted collision parameters", "", "| parameter | value |", "|---|---|"]
    lines += [
        f"| arm_radius_deg | {cm.arm_radius_deg:.2f} |",
        f"| torso_a | ({', '.join(f'{v:.4f}' for v in cm.torso_a)}) |",
        f"| torso_b | ({', '.join(f'{v:.4f}' for v in cm.torso_b)}) |",
        f"| torso_radius_deg | {cm.torso_radius_deg:.2f} |",
        "",
    ]
    if fit is not None:
        lines += [
            "Second kind of evidence (published optima): the best rival found by the fit for each Table 3 "
            "setting, minus the published GA optimum (rivals: the 10° grid plus 20,000 seeded random designs; "
            "negative means the published design stays best):",
            "",
            "| setting | best rival − published (points) |",
            "|---|---|",
        ]
        lines += [f"| {k} | {v:+.2f} |" for k, v in fit["rival_excess"].items()]
        lines += ["", f"Fit: {fit['seconds'] / 60:.0f} min, final loss {fit['loss']:.3f}.", ""]
    return lines


def seed001_section() -> list[str]:
    pub = published()["seed001"]
    prof = human_theta_max_profile()
    lines = [
        "## Mustafa et al.",
        "",
        "3-3 layout, n = 25 (62,500 elements), force closure by the strict induced-vector test.",
        "",
        "| design (r1, r2, d1, d2) mm | workspace | paper WMI | exoopt WMI | paper GSCI | exoopt GSCI |",
        "|---|---|---|---|---|---|",
    ]
    for key in ("initial_3_3", "optimised_3_3"):
        d = pub[key]
        lay = layout_3_3(d["r1"], d["r2"], d["d1"], d["d2"])
        dims = f"{d['r1']:g}, {d['r2']:g}, {d['d1']:g}, {d['d2']:g}"
        for name, lim in (
            ("box θ ≤ 140°", WorkspaceLimits()),
            ("human θ_max(φ)", WorkspaceLimits(theta_max_profile=prof)),
        ):
            r = evaluate_workspace(lay, 25, lim)
            lines.append(f"| {dims} | {name} | {d['wmi']:.3f} | {r.wmi:.3f} | {d['gsci']:.3f} | {r.gsci:.3f} |")
    lines += [
        "",
        "Human θ_max(φ): the largest tilt reached by Carmichael & Liu's healthy shoulder model (eq. 1 and the "
        "humerus-torso check, 200,000 uniform rotations, elbow directions converted to Mustafa et al.'s base frame), "
        "per 10° bin of φ (`exoopt.cable.workspace.human_theta_max_profile`):",
        "",
        "| φ ° | " + " | ".join(f"{v:g}" for v in prof[0][::3]) + " |",
        "|---|" + "---|" * len(prof[0][::3]),
        "| θ_max ° | " + " | ".join(f"{v:.0f}" for v in prof[1][::3]) + " |",
        "",
    ]
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "reproduction.md"))
    ap.add_argument("--fit", default=str(ROOT / "docs" / "collision-fit.json"))
    a = ap.parse_args()
    fit = json.loads(Path(a.fit).read_text()) if Path(a.fit).exists() else None
    intro = (ROOT / "docs" / "reproduction-notes.md").read_text()
    text = "\n".join([intro.rstrip(), "", *seed000_section(fit), *seed001_section()]) + "\n"
    Path(a.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
