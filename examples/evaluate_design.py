"""Evaluate seed 000's best design over the whole range of motion and over the two tasks."""

from exoopt.evaluate import SampleSet, evaluate
from exoopt.exo import Design
from exoopt.tasks import TASK_A, TASK_B

design = Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7])
full = SampleSet.default()
for samples in (
    full,
    SampleSet.from_quaternions(full.quaternions, TASK_A),
    SampleSet.from_quaternions(full.quaternions, TASK_B),
):
    r = evaluate(design, samples, mode=2, eps=0.3)
    print(
        f"task {r.task:4s}: ROM {r.rom_percent:6.2f} % of {r.n_human} samples "
        f"(unreachable {r.n_unreachable}, colliding {r.n_collision}, singular {r.n_singular})"
    )
