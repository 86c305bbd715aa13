"""Add a constraint of your own: keep joint 2's axis at least 30 deg away from straight up."""

import numpy as np

from exoopt.constraints import Constraint, default_constraints, margins_function
from exoopt.evaluate import SampleSet, per_sample
from exoopt.exo import Design


def joint2_below_cap(g, ops):
    """Angle (rad) between z1 and the superior direction, less 30 deg."""
    return ops.acos(ops.comp(g.z1, 2)) - np.radians(30.0)


constraints = default_constraints().with_constraint(Constraint("z1_below_cap", "user", joint2_below_cap))
design = Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7])
samples = SampleSet.default()
base = per_sample(design, samples, mode=2, eps=0.0)
extra = per_sample(design, samples, mode=2, eps=0.0, constraints=constraints)
print(f"reached {base.reached.sum()} -> {extra.reached.sum()} of {samples.n_human} with the extra constraint")

# the same definition, symbolic: a CasADi function for gradients and IPOPT
f = margins_function(mode=2, eps=0.0, constraints=constraints)
print(f"symbolic margins: {f.size1_out(0)} outputs, last is {constraints.names[-1]}")
