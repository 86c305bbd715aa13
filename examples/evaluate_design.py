"""Evaluate one 3R exoskeleton design: its ROM, why the other samples fail, and its ROM map.

The design is Carmichael & Liu's best (Table 3, IK mode 2, singularity margin ε = 0). The same design
is then evaluated with the stricter margin ε = 0.3 and on the paper's two tasks: that is the
same design under other requirements, not the paper's best design for them (Table 3 lists
another design for ε = 0.3). Writes ``rom-map.png``.
"""

from _common import OUT

from exoopt.exo import Design, RomModel
from exoopt.exo.samples import SampleSet
from exoopt.exo.tasks import TASK_A, TASK_B
from exoopt.plotting import plot_rom_map

design = Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7])  # a0x, a0y, a1, a2, a3 (deg)
samples = SampleSet.default()  # 30,000 evenly spread rotations, human feasibility applied
model = RomModel(samples, mode=2, eps=0.0)
r = model.evaluate(design)
print(f"Carmichael & Liu's best design, mode 2, eps 0: ROM {r.rom_percent:.2f} % "
      f"({r.n_reached} of {r.n_human} samples)")
print(f"  failures: unreachable {r.n_unreachable}, colliding {r.n_collision}, singular {r.n_singular}")
print(f"  by constraint (a sample may fail several): {r.failures_by_constraint}")
plot_rom_map(samples, model.per_sample(design), r, OUT / "rom-map.png")
print(f"  ROM map: {OUT / 'rom-map.png'}")

print("the same design under other requirements:")
for task in (None, TASK_A, TASK_B):
    s = samples if task is None else SampleSet.from_quaternions(samples.quaternions, task)
    for eps in (0.0, 0.3):
        q = RomModel(s, mode=2, eps=eps).evaluate(design)
        print(f"  task {q.task:4s} eps {eps:.1f}: ROM {q.rom_percent:6.2f} % of {q.n_human} samples")
