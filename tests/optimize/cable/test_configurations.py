"""The configuration study's optimisation (one configuration, a tiny budget)."""

import numpy as np
import pytest

from exoopt.cable.configurations import configuration
from exoopt.cable.workspace import evaluate_workspace
from exoopt.optimize.cable.configurations import optimise_configuration


def test_tiny_optimisation_never_worse_than_start():
    opt = optimise_configuration("4-2", n=5, seed=7, restarts=2, max_iter=6)
    assert (opt.wmi, opt.gsci) >= (opt.start_wmi, opt.start_gsci)
    lo, hi = np.array([200, 100, 0, 50]), np.array([400, 150, 200, 300])
    assert np.all(np.array(opt.design_mm) >= lo) and np.all(np.array(opt.design_mm) <= hi)
    r = evaluate_workspace(configuration("4-2").build(*opt.design_mm), 5)
    assert r.wmi == pytest.approx(opt.wmi, abs=1e-12) and r.gsci == pytest.approx(opt.gsci, abs=1e-12)
    again = optimise_configuration("4-2", n=5, seed=7, restarts=2, max_iter=6)
    assert again.design_mm == opt.design_mm and again.n_evaluations == opt.n_evaluations
    assert opt.n_evaluations > 0 and len(opt.statuses) == 2
