"""Add a constraint of your own: keep joint 2's axis at least 30 deg away from straight up."""

import numpy as np

from exoopt.constraints import Constraint, default_constraints
from exoopt.evaluate import RomModel, SampleSet
from exoopt.exo import Design


def joint2_below_cap(g, ops):
    """Angle (rad) between z1 and the superior direction, less 30 deg."""
    return ops.acos(ops.comp(g.z1, 2)) - np.radians(30.0)


constraints = default_constraints().with_constraint(Constraint("z1_below_cap", "user", joint2_below_cap))
design = Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7])
samples = SampleSet.default()
base = RomModel(samples, mode=2, eps=0.0)
model = base.replace(constraints=constraints)

# every path counts the same constraint set the same way
r = model.evaluate(design)
(many,) = model.evaluate_many([design])
counts = model.counts(design.as_array())[0]
codes = np.bincount(model.per_sample(design).code + 1, minlength=6)[1:]  # drop -1, not human-feasible
rom = model.rom_of_designs(design.as_array())[0]
assert r.n_reached == many.n_reached == counts[0] == codes[0] == round(rom * samples.n_human / 100)
print(f"reached {base.evaluate(design).n_reached} -> {r.n_reached} of {model.n_human} with the extra constraint")
print(
    f"exclusive counts [reached, unreachable, colliding, singular, other]: {counts.tolist()}; "
    f"per sample {codes.tolist()}; ROM {rom:.2f} %"
)

# the same definition, symbolic: a CasADi function for gradients and IPOPT
f = model.margins_function()
print(f"symbolic margins: {f.size1_out(0)} outputs, last is {model.constraint_set.names[-1]}")
