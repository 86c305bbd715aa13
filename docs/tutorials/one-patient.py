# %% [markdown]
# # Design a shoulder exoskeleton for one patient
#
# A patient after a shoulder injury lifts the arm sideways (abduction) and forwards (flexion) to
# 90° at most, and needs help with one task: reaching forwards, recorded as 150 humerus
# orientations (`problems/recorded_reaching.csv`). This tutorial takes these two, evaluates the
# published design of Carmichael & Liu for this patient and task, optimises a design for them
# and compares the two with pictures.
#
# Every output on this page is real: the script
# [`one-patient.py`](one-patient.py) runs when the site is built, with a small optimisation
# budget so that the build stays short. Run it yourself from the repository's top folder with
# `python docs/tutorials/one-patient.py`.

# %%
import numpy as np

from exoopt.csvfiles import read_quaternions
from exoopt.exo import Design, RomModel
from exoopt.exo.samples import SampleSet
from exoopt.exo.tasks import RecordedRegion
from exoopt.human import ShoulderLimits
from exoopt.plotting import plot_rom_map, plot_rom_maps

# %% [markdown]
# ## 1. The patient's range of motion
# The healthy limits of Carmichael & Liu's eq. (1) (Table 1) allow abduction and flexion to
# 170°; this patient reaches 90°. [`ShoulderLimits`][exoopt.human.ShoulderLimits] holds the six
# constants, in degrees.

# %%
patient = ShoulderLimits(phi_AM_deg=90.0, phi_FM_deg=90.0)
print(patient)

# %% [markdown]
# ## 2. The recorded task
# The task region is every rotation of the built-in set within 40° (rotation angle) of a
# recorded orientation ([optimise for my task](../howto/recorded-task.md)). The sample set
# applies the patient's limits, so the ROM counts only what this patient can do.

# %%
recorded = read_quaternions("problems/recorded_reaching.csv")
task = RecordedRegion("reaching", recorded, radius_deg=40.0)
samples = SampleSet.default(task=task, limits=patient)
healthy = SampleSet.default(task=task)
print(f"{len(recorded)} recorded orientations; {healthy.n_human} rotations of the task for a healthy "
      f"shoulder, {samples.n_human} for this patient")

# %% [markdown]
# ## 3. The published design
# Carmichael & Liu's best design for the full healthy range (Table 3, IK mode 2, ε = 0), with a
# singularity margin ε = 0.5 so that the exoskeleton stays well away from singular poses:

# %%
published = Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7])
model = RomModel(samples, mode=2, eps=0.5)
before = model.evaluate(published)
print(f"published design: ROM {before.rom_percent:.2f} % of the patient's task "
      f"({before.n_reached} of {before.n_human}; unreachable {before.n_unreachable}, "
      f"colliding {before.n_collision}, singular {before.n_singular})")
plot_rom_map(samples, model.per_sample(published), before, "published-design.png")

# %% [markdown]
# ![ROM map of the published design for this patient's task](published-design.png)
#
# Left: each rotation of the task by outcome; right: the share of the humeral rotations reached
# per elbow direction ([how to read a ROM map](../gallery.md#rom-map)).

# %% [markdown]
# ## 4. Optimise for this patient
# A problem file describes the same patient, task and margin, and asks for the largest ROM
# over Table 2's bounds ([the optimisers](../optimisation.md)). Here differential evolution
# runs with a small budget (population 24, 12 generations) before the IPOPT refinement and
# the compass search; the shipped problem files use 100 × 500.

# %%
from pathlib import Path

from exoopt.optimize import Problem, optimize

Path("patient.toml").write_text('''
description = "A patient with abduction and flexion limited to 90 deg, reaching forwards"
design = [71.5, 32.3, 63.8, 71.1, -25.7]        # the published design, reported beside the result
mode = 2
eps = 0.5
limits = [-10.0, 90.0, -60.0, 90.0, -90.0, 60.0]
task_file = "problems/recorded_reaching.csv"
task_radius = 40.0

[bounds]
a0x = [-45.0, 90.0]
a0y = [0.0, 45.0]
a1 = [20.0, 160.0]
a2 = [20.0, 160.0]
a3 = [-60.0, 0.0]

[objective]
maximize = "rom"

[optimizer]
method = "de"
population = 24
generations = 12
seed = 0
''')
result = optimize(Problem.from_toml("patient.toml"))
print(result.status, {k: round(v, 1) for k, v in result.design.items()})
print(f"ROM {result.objective:.2f} % (independent sample set: {result.validation_rom_percent:.2f} %)")

# %% [markdown]
# ## 5. Compare
# Both designs on one colour scale, and their difference (optimised minus published,
# percentage points):

# %%
optimised = Design.from_degrees([result.design[k] for k in ("a0x", "a0y", "a1", "a2", "a3")])
after = model.evaluate(optimised)
plot_rom_maps([("published", model.per_sample(published), before),
               ("optimised", model.per_sample(optimised), after)], samples, "comparison.png")
for name, r in (("published", before), ("optimised", after)):
    print(f"{name:9s}: ROM {r.rom_percent:6.2f} %  unreachable {r.n_unreachable:4d}  "
          f"colliding {r.n_collision:4d}  singular {r.n_singular:4d}")
links = np.degrees([published.a1 + published.a2, optimised.a1 + optimised.a2])
print(f"link arcs a1 + a2: {links[0]:.1f} deg published, {links[1]:.1f} deg optimised")

# %% [markdown]
# ![The two designs compared](comparison.png)
#
# The optimised design is chosen for this patient and this task only: outside the task, or
# for a healthy shoulder, the published design may well be better. With the full budget of
# the shipped problem files (`exoopt optimize patient.toml --population 100 --generations 500`)
# the optimiser searches longer and may find a better design still.
