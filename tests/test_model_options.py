"""``exoopt.model_options``: one builder for the command line and problem files."""

import numpy as np
import pytest

from exoopt.cli import build_parser
from exoopt.cli.exo_options import model_options_from_args
from exoopt.model_options import ModelOptions, flag_name
from exoopt.optimize.core.schema import ProblemError, validate
from exoopt.optimize.exo.model import build_rom_model

DESIGN_DEG = [90.0, 31.2, 59.6, 63.4, -39.8]


def test_command_line_and_problem_file_give_the_same_options():
    args = build_parser().parse_args(
        ["rom", "--task", "A", "--eps", "0.3", "--mode", "1", "--arm-radius", "20", "--torso-a", "0,1,0"]
        + ["--limits", "-10,160,-60,170,-90,60", "--n-samples", "2000", "--seed", "3", "--no-human-torso"]
    )
    cli = model_options_from_args(args)
    raw = {
        "task": "A",
        "eps": 0.3,
        "mode": 1,
        "arm_radius": 20.0,
        "torso_a": [0.0, 1.0, 0.0],
        "limits": [-10.0, 160.0, -60.0, 170.0, -90.0, 60.0],
        "n_samples": 2000,
        "seed": 3,
        "no_human_torso": True,
    }
    assert cli == ModelOptions.from_mapping(raw)
    spec = validate(dict(raw))
    model = build_rom_model(spec)
    from exoopt.exo import Design

    d = Design.from_degrees(DESIGN_DEG)
    assert model.evaluate(d).n_reached == cli.build().evaluate(d).n_reached
    assert model.mode == 1 and model.eps == 0.3 and model.collision.arm_radius_deg == 20.0
    assert not model.samples.human.n_torso_collision


def test_messages_name_the_option_as_the_caller_spells_it():
    with pytest.raises(ValueError, match=r"^--task-radius 0 must be in \(0, 180\]"):
        ModelOptions(task_file="t.csv", task_radius=0.0, name=flag_name).task_region()
    with pytest.raises(ValueError, match=r"^task_radius 0 must be in"):
        ModelOptions(task_file="t.csv", task_radius=0.0).task_region()
    with pytest.raises(ValueError, match="sampler 'sobol' must be one of"):
        ModelOptions(sampler="sobol").quaternions()
    with pytest.raises(ValueError, match="task 'C' must be one of full, A, B"):
        ModelOptions(task="C").task_region()


def test_radian_limits_refused_from_a_problem_file_too():
    spec = validate({"limits": [-0.17, 2.97, -1.05, 2.97, -1.57, 1.05], "n_samples": 100})
    with pytest.raises(ProblemError, match="look like radians"):
        build_rom_model(spec)


def test_validation_set_is_independent():
    o = ModelOptions(sampler="random", n_samples=500, seed=4)
    q, v = o.quaternions(), o.quaternions(validation=True)
    assert q.shape == v.shape == (500, 4) and not np.allclose(q, v)
    assert ModelOptions(samples="x.csv").quaternions(validation=True) is None
    sf = ModelOptions(sampler="super-fibonacci", n_samples=300)
    assert not np.allclose(sf.quaternions(), sf.quaternions(validation=True))


def test_collision_defaults_are_the_fitted_model():
    from exoopt.exo import CollisionModel

    assert ModelOptions().collision_model() == CollisionModel()
    assert not ModelOptions(no_collision=True).collision_model().enabled
