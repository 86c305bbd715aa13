"""Add a constraint of your own (examples/my_constraints.py), count with it, and optimise with it."""

from pathlib import Path

import numpy as np

from exoopt.exo import Design
from exoopt.optimize import Problem, optimize

problem = Problem.from_toml(Path(__file__).with_name("custom_constraint.toml"))
model = problem.model  # the RomModel with the user's constraint appended to Carmichael & Liu's checks
base = model.replace(constraints=None)
design = Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7])

# every path counts the same constraint set the same way
r = model.evaluate(design)
(many,) = model.evaluate_many([design])
counts = model.counts(design.as_array())[0]
codes = np.bincount(model.per_sample(design).code + 1, minlength=6)[1:]  # drop -1, not human-feasible
rom = model.rom_of_designs(design.as_array())[0]
assert r.n_reached == many.n_reached == counts[0] == codes[0] == round(rom * model.n_human / 100)
print(f"reached {base.evaluate(design).n_reached} -> {r.n_reached} of {model.n_human} with the extra constraint")
print(
    f"exclusive counts [reached, unreachable, colliding, singular, other]: {counts.tolist()}; "
    f"per sample {codes.tolist()}; ROM {rom:.2f} %"
)

# the same definition, symbolic: a CasADi function for gradients and IPOPT
f = model.margins_function()
print(f"symbolic margins: {f.size1_out(0)} outputs, last is {model.constraint_set.names[-1]}")

# optimise with it: the GA counts it through its numpy definition, IPOPT sees it symbolically
result = optimize(problem, seed=0)
print(
    f"optimised with the constraint: ROM {result.objective:.2f} % "
    f"(paper's design {result.reference['rom_percent']:.2f} %), "
    f"smallest margin of joint2_below_cap over reached samples {result.min_margins['joint2_below_cap']:.2f} deg"
)
