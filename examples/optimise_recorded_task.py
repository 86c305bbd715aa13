"""Optimise a 3R design for a task given by recorded arm orientations.

``problems/recorded_reaching.csv`` holds 150 recorded humerus orientations (w,x,y,z quaternions
of R_H in the torso frame) of a reaching motion. The task region is every orientation of the
built-in sample set within 20° of one of them. Carmichael & Liu's best design already reaches all of it,
so the problem file below asks for more: the smallest links (a1 + a2, a proxy for size and
mass) that still reach every sample of the task with the singularity margin σ_min(J) > 0.3. Writes the problem file
and the result folder (``result.json``, ``history.csv``, ``convergence.png``, ``rom-map.png``)
into ``recorded-task/``.
"""

from pathlib import Path

from _common import OUT, QUICK

from exoopt.optimize import Problem, optimize
from exoopt.results import write_result_dir

recorded = Path(__file__).resolve().parent.parent / "problems" / "recorded_reaching.csv"
folder = OUT / "recorded-task"
folder.mkdir(exist_ok=True)
toml = folder / "problem.toml"
toml.write_text(
    f"""description = "Smallest links reaching all of a recorded reaching task (150 orientations, 20 deg around each)"
design = [71.5, 32.3, 63.8, 71.1, -25.7]   # the reference: Carmichael & Liu's best design
mode = 2
eps = 0.3
task_file = "{recorded.as_posix()}"
task_radius = 20.0

[bounds]
a0x = [-45.0, 90.0]
a0y = [0.0, 45.0]
a1 = [20.0, 160.0]
a2 = [20.0, 160.0]
a3 = [-60.0, 0.0]

[objective]
minimize = "a1 + a2"

[require]
reached_percent = 100

[optimizer]
method = "ga"
population = 100
generations = 30
refine = false
seed = 0
""",
    encoding="utf-8",
)
problem = Problem.from_toml(toml)
budget = {"population": 30, "generations": 4} if QUICK else {}
result = optimize(problem, **budget)
write_result_dir(result, folder)
out = result.to_dict()
d, ref = out["design"], out["reference"]
print(f"task: {problem.model.n_human} human-feasible samples near the recorded orientations")
print(
    f"{out['status']}: a1 + a2 = {result.objective:.1f} deg with "
    + ", ".join(f"{k} {d[k]:.1f}" for k in ("a0x", "a0y", "a1", "a2", "a3"))
    + f" deg, reaching {out['rom_percent']:.2f} % of the task "
    f"({out['validation_rom_percent']:.2f} % on an independent sample set)"
)
print(f"Carmichael & Liu's best design: a1 + a2 = {ref['objective']:.1f} deg, reaching {ref['rom_percent']:.2f} %")
print(f"{result.n_evaluations} designs evaluated in {result.seconds:.1f} s; files in {folder}")
