"""Draw the pictures of the documentation (docs/img/) with the commands a user would type.

    python scripts/make_pictures.py            # every picture (about two minutes on two cores)
    python scripts/make_pictures.py --quick    # without the two optimisation runs

Each picture is the output of one ``exoopt`` command (``COMMANDS``, ``RUNS``) or of one of the
examples (``EXAMPLES``), as the gallery page (docs/gallery.md) lists them; the optimisation
runs are seeded, so the pictures are reproducible.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
IMG = ROOT / "docs" / "img"
PAPER = "--design=71.5,32.3,63.8,71.1,-25.7"
CABLE = ["--layout", "3-3", "--r1", "398", "--r2", "103", "--d1", "148", "--d2", "96"]

#: picture -> the exoopt arguments that draw it (``{out}``: the picture's path).
COMMANDS: dict[str, list[str]] = {
    "rom-map.png": ["rom", PAPER, "--plot", "{out}"],
    "rom-map-task-A.png": ["rom", PAPER, "--task", "A", "--eps", "0.3", "--plot", "{out}"],
    "workspace.png": ["cable", *CABLE, "--plot", "{out}"],
    "show-exo.png": ["show", PAPER, "--mode", "2", "--pose", "90,-20,0", "--out", "{out}"],
    "show-cable.png": ["show", *CABLE, "--pose", "30,40,10", "--out", "{out}"],
}
#: picture -> the example (examples/) that draws it.
EXAMPLES: dict[str, str] = {
    "compare-designs.png": "compare_designs.py",
    "tensions-along-motion.png": "minimal_tensions_motion.py",
}
#: picture -> (problem file, file of the result folder) of the optimisation runs.
RUNS: dict[str, tuple[str, str]] = {
    "pareto-mode2.png": ("problems/seed000_pareto_mode2.toml", "pareto.png"),
    "pareto-mode1.png": ("problems/seed000_pareto_mode1.toml", "pareto.png"),
    "convergence.png": ("problems/seed000_table3_mode2_eps0.toml", "convergence.png"),
    "exercise-tensions.png": ("problems/seed001_exercise_smallest.toml", "tensions.png"),
    "exercise-motors-tensions.png": ("problems/seed001_exercise_motors.toml", "tensions.png"),
}


def exoopt(args: list[str]) -> None:
    print("exoopt " + " ".join(args), flush=True)
    subprocess.run([sys.executable, "-m", "exoopt", *args], check=True, cwd=ROOT)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the optimisation runs")
    a = ap.parse_args()
    IMG.mkdir(parents=True, exist_ok=True)
    for name, args in COMMANDS.items():
        exoopt([s.replace("{out}", str(IMG / name)) for s in args])
    for name, script in EXAMPLES.items():
        with tempfile.TemporaryDirectory() as tmp:
            print(f"python examples/{script}", flush=True)
            env = {**os.environ, "EXOOPT_EXAMPLE_OUT": tmp}
            subprocess.run([sys.executable, str(ROOT / "examples" / script)], check=True, cwd=ROOT, env=env)
            shutil.copyfile(Path(tmp) / name, IMG / name)
    if not a.quick:
        for name, (problem, picture) in RUNS.items():
            with tempfile.TemporaryDirectory() as tmp:
                exoopt(["optimize", problem, "--out", tmp])
                shutil.copyfile(Path(tmp) / picture, IMG / name)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
