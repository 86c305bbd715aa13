"""Measure the table and draw the picture of docs/cable-stiffness.md.

For Mustafa et al.'s initial and optimised 3-3 designs (``problems/seed001_initial_3_3.toml``,
``problems/seed001_optimised_3_3.toml``) over the n = 25 partition of Mustafa et al.'s box workspace:

- GSCI (eq. 8) and the median SCI of eq. (3)'s ``k' A diag(1/L) A^T``, and of the full
  ``K(T)`` with the minimal-sum tensions holding the arm;
- ``lambda_min`` of ``sym K(T)`` at the minimal-sum tensions and at the stiffness-optimal
  (``max-stiffness``) tensions, over the wrench-feasible poses;
- the share of the workspace held with ``lambda_min >= KMIN`` by each choice of tensions.

The arm and cables are those of ``problems/seed001_3_3_arm_weight.toml`` and the CLI defaults:
2 kg at 150 mm along the humerus, tensions of 5-300 N, k' = 10,000 N (and 1,000 N). Prints
markdown and writes ``docs/img/cable-stiffness.png``.

    python scripts/cable_stiffness_table.py
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

from exoopt.cable.layout import layout_3_3
from exoopt.cable.pose import tilt_torsion_matrix
from exoopt.cable.statics import arm_moment
from exoopt.cable.stiffness import pose_tensions
from exoopt.cable.workspace import (
    WorkspaceLimits,
    arm_load,
    evaluate_workspace,
    partition,
    workspace_matching_index,
)

ROOT = Path(__file__).resolve().parent.parent
MASS, COM, T_MIN, T_MAX, KMIN, N = 2.0, 150.0, 5.0, 300.0, 150.0, 25
DESIGNS = {"initial": "seed001_initial_3_3.toml", "optimised": "seed001_optimised_3_3.toml"}


def design(name: str) -> tuple[float, float, float, float]:
    d = tomllib.loads((ROOT / "problems" / DESIGNS[name]).read_text())
    return d["r1"], d["r2"], d["d1"], d["d2"]


def measure(name: str, kp: float) -> dict:
    kmin = KMIN * kp / 1e4
    lay = layout_3_3(*design(name))
    load = arm_load(MASS, COM)
    eq3 = evaluate_workspace(lay, N)
    full = evaluate_workspace(lay, N, load=load, t_min=T_MIN, t_max=T_MAX, tension_stiffness=True, k_prime=kp)
    part = partition(N)
    ws = WorkspaceLimits().contains(part)
    R = tilt_torsion_matrix(part.phi[ws], part.theta[ws], part.sigma[ws])
    w = arm_moment(R, MASS, COM)
    f1, _, lam1, _ = pose_tensions(R, lay, w, T_MIN, T_MAX, "min-sum", kp)
    f3, _, lam3, _ = pose_tensions(R, lay, w, T_MIN, T_MAX, "max-stiffness", kp)
    assert np.array_equal(f1, f3)
    wt = part.weight[ws]
    ach = eq3.force_closure & eq3.in_workspace
    return {
        "design": name,
        "dims": design(name),
        "k_prime": kp,
        "gsci_eq3": eq3.gsci,
        "gsci_full_minsum": full.gsci,
        "median_sci_eq3": float(np.median(eq3.sci[ach])),
        "median_sci_full": float(np.median(full.sci[ach])),
        "n_fallback": full.n_sci_eq3_fallback,
        "wfi": workspace_matching_index(f1, np.ones(f1.size, bool), wt),
        "lam_minsum_median": float(np.median(lam1[f1])),
        "lam_maxstiff_median": float(np.median(lam3[f3])),
        "lam_minsum_p05": float(np.quantile(lam1[f1], 0.05)),
        "lam_maxstiff_p05": float(np.quantile(lam3[f3], 0.05)),
        "gain_median": float(np.median(lam3[f3] / lam1[f1])),
        "kmin": kmin,
        "share_kmin_minsum": workspace_matching_index(f1 & (np.nan_to_num(lam1) >= kmin), np.ones(f1.size, bool), wt),
        "sfi": workspace_matching_index(f3 & (np.nan_to_num(lam3) >= kmin), np.ones(f3.size, bool), wt),
        "lam1": lam1[f1],
        "lam3": lam3[f3],
    }


def picture(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), dpi=100)
    for ax, kp in zip(axes, (1e4, 1e3), strict=True):
        for r, colour in zip([r for r in rows if r["k_prime"] == kp], ("#1b9e77", "#7570b3"), strict=True):
            for key, style, label in (("lam1", "--", "min-sum tensions"), ("lam3", "-", "max-stiffness tensions")):
                v = np.sort(r[key])
                ax.plot(v, np.arange(1, v.size + 1) / v.size, style, c=colour, label=f"{r['design']}: {label}")
        ax.axvline(KMIN * kp / 1e4, c="0.6", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlim(left=KMIN * kp / 1e5)
        ax.set_xlabel("λ_min of sym K(T) (N·m/rad)")
        ax.set_ylabel("share of the wrench-feasible poses ≤ λ")
        ax.set_title(f"k′ = {kp:,.0f} N; 2 kg arm at 150 mm, tensions 5–300 N", fontsize=10)
        ax.legend(fontsize=7, frameon=False, loc="upper left")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main() -> None:
    rows = [measure(name, kp) for kp in (1e4, 1e3) for name in DESIGNS]
    print(
        "| design (r1, r2, d1, d2 mm) | k′ (N) | GSCI eq. (3) | GSCI full K(T) | median SCI eq. (3)"
        " | median SCI full K(T) |"
    )
    print("|---|---|---|---|---|---|")
    for r in rows:
        dims = ", ".join(f"{v:g}" for v in r["dims"])
        print(
            f"| {r['design']} ({dims}) | {r['k_prime']:,.0f} | {r['gsci_eq3']:.3f} | {r['gsci_full_minsum']:.3f}"
            f" | {r['median_sci_eq3']:.3f} | {r['median_sci_full']:.3f} |"
        )
    print()
    print(
        "| design | k′ (N) | wfi | median λ_min, min-sum → max-stiffness | 5 % quantile λ_min | median gain"
        " | KMIN (N·m/rad) | share with λ_min ≥ KMIN, min-sum → max-stiffness (sfi) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['design']} | {r['k_prime']:,.0f} | {r['wfi']:.3f}"
            f" | {r['lam_minsum_median']:.1f} → {r['lam_maxstiff_median']:.1f}"
            f" | {r['lam_minsum_p05']:.1f} → {r['lam_maxstiff_p05']:.1f} | ×{r['gain_median']:.2f}"
            f" | {r['kmin']:g} | {r['share_kmin_minsum']:.3f} → {r['sfi']:.3f} |"
        )
    for r in rows:
        print(f"{r['design']}, k' {r['k_prime']:g} N: eq. (3) kept at {r['n_fallback']} force-closed poses")
    picture(rows, ROOT / "docs" / "img" / "cable-stiffness.png")


if __name__ == "__main__":
    main()
