"""Certified ROM of Carmichael & Liu's designs: bounds, cells and time (writes ``benchmarks/certify.md``).

Target: bounds of width <= 1 point in <= 60 s on two cores for the paper's design over the full
human range. Each row paves for ``--time`` seconds (default 60) and reports the bounds, the
sample estimate on the built-in 30,000 rotations, the share of SO(3) left undecided and the cells.

    python benchmarks/bench_certify.py              # write benchmarks/certify.md
    python benchmarks/bench_certify.py --time 20 --check   # print only
"""

from __future__ import annotations

import argparse
import platform
import sys
from datetime import date
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from exoopt.exo import RomModel, SampleSet  # noqa: E402
from exoopt.exo.certify import CHARTS, RomCertifier, certify_rom  # noqa: E402
from exoopt.exo.design import REFERENCE_DESIGN_DEG, Design  # noqa: E402
from exoopt.fileio import atomic_write  # noqa: E402

OUT = ROOT / "benchmarks" / "certify.md"

#: (label, design in degrees, mode, eps, chart, form, tolerance in degrees)
ROWS = [
    ("paper's design, mode 2, ε 0", REFERENCE_DESIGN_DEG, 2, 0.0, "humerus-angles", "natural", 0.0),
    ("paper's design, mode 2, ε 0", REFERENCE_DESIGN_DEG, 2, 0.0, "humerus-angles", "mean-value", 0.0),
    ("paper's design, mode 2, ε 0", REFERENCE_DESIGN_DEG, 2, 0.0, "rotation-vector", "natural", 0.0),
    ("paper's design, mode 2, ε 0.1", REFERENCE_DESIGN_DEG, 2, 0.1, "humerus-angles", "natural", 0.0),
    ("paper's design ±0.5°, mode 2, ε 0", REFERENCE_DESIGN_DEG, 2, 0.0, "humerus-angles", "natural", 0.5),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--time", type=float, default=60.0, help="seconds of paving per row")
    ap.add_argument("--check", action="store_true", help="print the table, do not write it")
    a = ap.parse_args()
    lines = [
        "| design | chart | form | bounds (%) | width (pt) | samples (%) | undecided (% of SO(3)) | cells | s |",
        "|---|---|---|---|---:|---:|---:|---:|---:|",
    ]
    for label, deg, mode, eps, chart, form, tol in ROWS:
        model = RomModel(SampleSet.default(), mode=mode, eps=eps)
        cert = RomCertifier(model, chart=CHARTS[chart], form=form)
        res = certify_rom(cert, np.radians(deg), width_points=0.0, time_limit=a.time, tolerance_deg=tol)
        est = model.evaluate(Design.from_degrees(list(deg))).rom_percent
        v = res.class_volumes()
        lines.append(
            f"| {label} | {chart} | {form} | [{res.rom_lower:.2f}, {res.rom_upper:.2f}] | "
            f"{res.rom_upper - res.rom_lower:.2f} | {est:.2f} | {100 * v['undecided']:.2f} | "
            f"{res.paving.n_cells:,} | {res.paving.seconds:.0f} |"
        )
        print(lines[-1], flush=True)
    note = (
        f"Measured {date.today().isoformat()} on {platform.machine()} with two shared cores, "
        f"{a.time:g} s of paving per row (`python benchmarks/bench_certify.py`)."
    )
    text = "\n".join(
        [
            "# Certified ROM: bounds and time",
            "",
            "Written by `benchmarks/bench_certify.py`; read by docs/certify.md.",
            "",
            "<!-- --8<-- [start:table] -->",
            *lines,
            "",
            note,
            "<!-- --8<-- [end:table] -->",
            "",
        ]
    )
    if a.check:
        print(text)
        return
    with atomic_write(OUT, "w") as fh:
        fh.write(text)


if __name__ == "__main__":
    main()
