"""Options ignored in combination, hidden defaults and unit mistakes (``exoopt.cli.options``)."""

import json

import numpy as np
import pytest

from tests.cli.helpers import run, write

SMALL = ["--n-samples", "1500"]
RING = ["--r1", "398", "--r2", "103", "--d1", "148", "--d2", "96"]


@pytest.fixture
def quats(tmp_path):
    rng = np.random.default_rng(1)
    q = rng.standard_normal((50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return write(tmp_path / "q.csv", "w,x,y,z\n" + "\n".join(",".join(f"{v:.8f}" for v in r) for r in q) + "\n")


@pytest.fixture
def designs_csv(tmp_path):
    return write(tmp_path / "d.csv", "a0x,a0y,a1,a2,a3\n71.5,32.3,63.8,71.1,-25.7\n")


@pytest.fixture
def layout_json(tmp_path):
    spec = {
        "base": [[200, 0, -100], [-100, 173.2, -100], [-100, -173.2, -100], [0, 0, -150]],
        "platform": [[100, 0, 200], [-50, 86.6, 200], [-50, -86.6, 200], [0, 0, 250]],
        "cables": [[0, 0], [1, 1], [2, 2], [3, 3]],
    }
    return write(tmp_path / "l.json", json.dumps(spec))


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["rom", "--design", "90,30,60,60,-30", "--designs", "D"], "--design is ignored with --designs"),
        (["rom", "--task", "B", "--azimuth", "0,90"], "--task is ignored with --azimuth/--elevation"),
        (["rom", "--task", "A", "--elevation", "0,90"], "--task is ignored with --azimuth/--elevation"),
        (["rom", "--task-radius", "5"], "--task-radius is ignored without --task-file"),
        (["rom", "--samples", "Q", "--n-samples", "100"], "--n-samples is ignored with --samples"),
        (["rom", "--samples", "Q", "--seed", "3"], "--seed is ignored with --samples"),
        (["rom", "--samples", "Q", "--sampler", "random"], "--sampler is ignored with --samples"),
        (["cable", *RING, "--twist", "10"], "--twist is ignored by the 3-3 layout"),
        (["cable", *RING, "--k-prime", "5000"], "--k-prime is ignored without --tension-stiffness"),
        (["cable", *RING, "--tmin", "1"], "--tmin is ignored without --arm-mass or --tension-stiffness"),
        (["cable", *RING, "--tmax", "100"], "--tmax is ignored without --arm-mass or --tension-stiffness"),
        (["cable", *RING, "--arm-com", "120"], "--arm-com is ignored without --arm-mass"),
        (["cable", "--layout", "L", "--r1", "300"], "--r1 is ignored with a JSON layout"),
        (["cable", "--layout", "L", "--twist", "30"], "--twist is ignored with a JSON layout"),
        (["tensions", *RING, "--poses", "P", "--moment", "1,0,0", "--arm-com", "100"], "--arm-com is ignored with"),
    ],
)
def test_ignored_combination_refused(args, needle, quats, designs_csv, layout_json, poses_csv, capsys):
    args = [{"Q": quats, "D": designs_csv, "L": layout_json, "P": poses_csv}.get(a, a) for a in args]
    rc, out, err = run(args, capsys)
    assert rc == 2 and out == "" and err.count("\n") == 1 and needle in err, err


def test_tmin_with_tension_stiffness_is_used(capsys):
    rc, _, err = run(["cable", *RING, "--n", "4", "--tension-stiffness", "--tmin", "1", "--tmax", "200"], capsys)
    assert rc == 0 and "ignored" not in err


def test_collision_parameters_with_no_collision_warn(capsys):
    rc, out, err = run(["rom", *SMALL, "--no-collision", "--arm-radius", "20", "--json"], capsys)
    assert rc == 0 and json.loads(out)["n_collision"] == 0
    assert "exoopt: warning: --arm-radius is ignored with --no-collision" in err


def test_problem_file_value_ignored_is_a_warning(tmp_path, capsys):
    f = write(tmp_path / "p.toml", 'task = "A"\nn-samples = 1500\n')
    rc, out, err = run(["rom", "--problem", f, "--azimuth", "0,90", "--json"], capsys)
    assert rc == 0 and json.loads(out)["task"] == "custom"
    assert "--task (from the problem file) is ignored with --azimuth/--elevation" in err


def test_missing_ring_dimensions_named(capsys):
    rc, out, err = run(["cable", "--r1", "398", "--r2", "103", "--d1", "148", "--n", "4", "--json"], capsys)
    assert rc == 0 and "ring dimensions not given, using the defaults --d2 200 mm" in err
    assert json.loads(out)["cables"][0]["platform"][2] == pytest.approx(200.0)
    rc, _, err = run(["cable", *RING, "--n", "4"], capsys)
    assert rc == 0 and "ring dimensions" not in err
    rc, _, err = run(["tensions", "--r1", "398", "--poses", "/dev/null", "--moment", "0,0,0"], capsys)
    assert rc == 2 and "warning" not in err  # a refused command prints its error line only


def test_arm_com_same_on_cable_and_tensions(poses_csv, capsys):
    from exoopt.cli import cable, tensions
    from tests.cli.test_main import command_parser

    for mod in (cable, tensions):
        assert command_parser(mod).option_defaults["arm_com"] == "150"
    base = ["tensions", *RING, "--poses", poses_csv, "--arm-mass", "2", "--tmin", "5", "--tmax", "300", "--json"]
    _, out1, _ = run(base, capsys)
    _, out2, _ = run([*base, "--arm-com", "150"], capsys)
    _, out3, _ = run([*base, "--arm-com", "250"], capsys)
    assert json.loads(out1)["poses"] == json.loads(out2)["poses"] != json.loads(out3)["poses"]
    rc, _, err = run(["tensions", *RING, "--poses", poses_csv], capsys)
    assert rc == 2 and "--arm-mass KG (with --arm-com MM, default 150)" in err


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["rom", "--design", "1.25,0.56,1.11,1.24,-0.45"], "look like radians"),
        (["rom", "--limits", "-0.17,2.97,-1.05,2.97,-1.57,1.05"], "look like radians"),
        (["rom", "--eps", "5"], "--eps 5 is above 1"),
        (["grid", "--eps", "1.5"], "--eps 1.5 is above 1"),
        (["cable", *RING, "--arm-mass", "2", "--arm-com", "0.15"], "--arm-com 0.15 mm is below 1 mm"),
        (["tensions", *RING, "--poses", "P", "--arm-mass", "2", "--arm-com", "0.2"], "below 1 mm"),
        (
            ["cable", "--r1", "0.398", "--r2", "103", "--d1", "148", "--d2", "96"],
            "--r1 0.398 mm is outside [1, 2000] mm: it looks like metres; give millimetres (398)",
        ),
        (["cable", *RING, "--theta-max", "2.44"], "--theta-max 2.44 deg: it looks like radians"),
    ],
)
def test_unit_mistakes_refused(args, needle, poses_csv, capsys):
    args = [poses_csv if a == "P" else a for a in args]
    rc, out, err = run(args, capsys)
    assert rc == 2 and out == "" and err.count("\n") == 1 and needle in err, err


def test_designs_file_in_radians_refused(tmp_path, capsys):
    f = write(tmp_path / "d.csv", "a0x,a0y,a1,a2,a3\n1.25,0.56,1.11,1.24,-0.45\n")
    rc, _, err = run(["rom", "--designs", f], capsys)
    assert rc == 2 and "line 2" in err and "look like radians" in err


@pytest.mark.parametrize(
    ("row", "needle"),
    [("10,190,0", "theta 190 deg is outside [0, 180]"), ("10,-5,0", "theta -5"), ("10,50,200", "sigma 200")],
)
def test_poses_out_of_range_refused(tmp_path, row, needle, capsys):
    f = write(tmp_path / "p.csv", f"phi,theta,sigma\n0,30,0\n{row}\n")
    rc, _, err = run(["tensions", *RING, "--poses", f, "--moment", "0,0,0"], capsys)
    assert rc == 2 and "line 3" in err and needle in err


def test_poses_in_radians_warned(tmp_path, capsys):
    f = write(tmp_path / "p.csv", "phi,theta,sigma\n0.5,1.2,0.3\n-1.0,0.8,-0.2\n")
    rc, _, err = run(["cable", *RING, "--n", "4", "--poses", f], capsys)
    assert rc == 0 and "looks like radians" in err


def test_few_samples_warn_with_sampling_error(capsys):
    from exoopt.cli.rom import sampling_error_percent

    rc, out, err = run(["rom", "--sampler", "random", "--n-samples", "3000", "--json"], capsys)
    n = json.loads(out)["n_human"]
    assert rc == 0 and n < 1000 and f"only {n} human-feasible samples" in err and "about --n-samples" in err
    assert f"+-{sampling_error_percent(50.0, n):.1f} percentage points" in err
    assert sampling_error_percent(50.0, 100) == pytest.approx(5.0)
    rc, _, err = run(["rom", "--sampler", "random", "--n-samples", "9000"], capsys)
    assert rc == 0 and "sampling error" not in err


def test_few_samples_from_a_file_warn_without_n_samples_advice(quats, capsys):
    rc, out, err = run(["rom", "--samples", quats, "--json"], capsys)
    n = json.loads(out)["n_human"]
    assert rc == 0 and f"only {n} human-feasible samples in {quats!r}: if they sample a range" in err
    assert "--n-samples" not in err


def test_radian_profile_refused(tmp_path, capsys):
    f = write(tmp_path / "prof.csv", "phi,theta_max\n-3.14,2.4\n0,2.0\n3.14,2.4\n")
    rc, _, err = run(["cable", *RING, "--profile", f], capsys)
    assert rc == 2 and "profile file" in err and "looks like radians" in err


def test_tiny_radii_warned(tmp_path, quats, capsys):
    rc, _, err = run(["rom", *SMALL, "--arm-radius", "0.3", "--torso-radius", "0.2"], capsys)
    assert rc == 0 and "--arm-radius 0.3 deg is a tiny radius" in err and "give degrees (17.19)" in err
    assert "--torso-radius 0.2 deg is a tiny radius" in err
    rc, _, err = run(["rom", "--samples", quats, "--task-file", quats, "--task-radius", "0.17"], capsys)
    assert rc == 0 and "--task-radius 0.17 deg is a tiny radius" in err
    rc, _, err = run(["rom", *SMALL, "--arm-radius", "20"], capsys)
    assert rc == 0 and "tiny" not in err


def test_output_through_a_link_to_an_input_is_refused(tmp_path, capsys):
    """A symbolic or a hard link to an input is that input: writing through it is refused, the input kept."""
    import os

    poses = write(tmp_path / "p.csv", "phi,theta,sigma\n0,30,0\n")
    os.symlink(poses, tmp_path / "sym.csv")
    os.link(poses, tmp_path / "hard.csv")
    for out in ("sym.csv", "hard.csv"):
        rc, _, err = run(
            ["tensions", "--poses", poses, "--per-pose", str(tmp_path / out), "--arm-mass", "2", *RING], capsys
        )
        assert rc == 2 and "is the --poses file of this run" in err
    assert (tmp_path / "p.csv").read_text() == "phi,theta,sigma\n0,30,0\n"
    # a different file is written as before
    rc, _, err = run(
        ["tensions", "--poses", poses, "--per-pose", str(tmp_path / "new.csv"), "--arm-mass", "2", *RING], capsys
    )
    assert rc == 0, err
    assert (tmp_path / "new.csv").read_text().startswith("phi,theta,sigma,feasible")


def test_workers_beyond_the_bound_are_refused_before_any_start(monkeypatch, capsys):
    """--workers far above the cores is refused at once (it used to hang starting 100,000 processes)."""
    import os

    from exoopt.cli.parser import MAX_WORKERS_PER_CORE

    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    bound = 2 * MAX_WORKERS_PER_CORE
    for args in (
        ["--workers", "100000"],
        ["--scheduler", "dask", "--workers", str(bound + 1)],
        ["--scheduler", "processes", "--workers", str(bound + 1)],
    ):
        rc, _, err = run(["grid", "--step", "90", *args], capsys)
        assert rc == 2 and f"at most {bound}" in err and "--workers" in err and err.count("\n") == 1, err


def test_more_workers_than_cores_is_one_warning(tmp_path, monkeypatch, capsys):
    import os

    monkeypatch.setattr(os, "cpu_count", lambda: 1)
    d = write(tmp_path / "d.csv", "a0x,a0y,a1,a2,a3\n71.5,32.3,63.8,71.1,-25.7\n90,31.2,59.6,63.4,-39.8\n")
    rc, out, err = run(["rom", "--designs", d, *SMALL, "--scheduler", "processes", "--workers", "2", "--json"], capsys)
    assert rc == 0 and len(json.loads(out)) == 2
    lines = [x for x in err.splitlines() if "--workers" in x]
    assert len(lines) == 1 and "more than this machine's 1 core" in lines[0], err
