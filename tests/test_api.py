"""The front door: ``import exoopt`` gives the problems, Constraint, optimize, RomModel, SampleSet,
Design and minimal_tensions, each the object of its own module."""

import subprocess
import sys

import numpy as np
import pytest

import exoopt


def test_the_front_door_names_are_the_modules_objects():
    import exoopt.cable
    import exoopt.constraints
    import exoopt.exo
    import exoopt.optimize as opt

    assert exoopt.ExoProblem is opt.ExoProblem and exoopt.CableTaskProblem is opt.CableTaskProblem
    assert exoopt.CableProblem is opt.CableProblem and exoopt.ProblemError is opt.ProblemError
    assert exoopt.Constraint is exoopt.constraints.Constraint
    assert exoopt.RomModel is exoopt.exo.RomModel and exoopt.SampleSet is exoopt.exo.SampleSet
    assert exoopt.Design is exoopt.exo.Design and exoopt.minimal_tensions is exoopt.cable.minimal_tensions
    assert set(exoopt.__all__) <= set(dir(exoopt))
    with pytest.raises(AttributeError, match="no attribute 'Optimise'"):
        exoopt.Optimise  # noqa: B018


def test_optimize_is_the_package_and_the_function():
    """``exoopt.optimize(problem)`` calls the function whether the name resolves to the package
    (imported as a submodule) or not; the package's own names stay reachable."""
    import exoopt.optimize

    assert callable(exoopt.optimize) and exoopt.optimize.optimize.__name__ == "optimize"
    p = exoopt.CableProblem(layout="3-3", n=4, optimizer={"population": 8, "generations": 2, "starts": 1})
    a = exoopt.optimize(p, seed=1, polish=False)
    b = exoopt.optimize.optimize(p, seed=1, polish=False)
    assert a.design == b.design and a.objective == b.objective


def test_import_exoopt_is_light():
    """``import exoopt`` imports none of the heavy modules until a front-door name is used."""
    code = "import sys, exoopt; print(sorted(m for m in sys.modules if m.startswith('exoopt')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['exoopt']"


def test_rom_percent_takes_degrees_at_the_surface(default_samples):
    """One way to evaluate a ROM: degrees in, as Design.from_degrees; the radian fast path agrees."""
    model = exoopt.RomModel(default_samples, mode=2, eps=0.0)
    rng = np.random.default_rng(3)
    deg = rng.uniform([-45, 0, 20, 20, -60], [90, 45, 160, 160, 0], size=(6, 5))
    many = model.rom_percent(deg)
    assert many.shape == (6,) and np.array_equal(many, model.rom_of_designs(np.radians(deg)))
    one = model.rom_percent(deg[2])
    assert isinstance(one, float) and one == many[2]
    d = exoopt.Design.from_degrees(deg[4])
    assert model.rom_percent(d) == many[4] == model.evaluate(d).rom_percent
    assert np.array_equal(model.rom_percent([exoopt.Design.from_degrees(x) for x in deg]), many)
    # Carmichael & Liu's design: the reached share counted independently from its failure counts
    best = model.evaluate(exoopt.Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7]))
    assert model.rom_percent([71.5, 32.3, 63.8, 71.1, -25.7]) == pytest.approx(100.0 * best.n_reached / best.n_human)
    with pytest.raises(ValueError, match=r"designs_deg has shape \(2, 4\)"):
        model.rom_percent(np.zeros((2, 4)))
