"""``exoopt samples``."""

import csv
import json

import numpy as np

from exoopt.sampling import random_rotations
from tests.cli.helpers import run


def test_samples_command(capsys):
    rc, out, _ = run(["samples", "--method", "super-fibonacci", "--n", "3000", "--json"], capsys)
    d = json.loads(out)
    assert rc == 0 and d["n"] == 3000 and 0 < d["mean_nearest_neighbour_deg"] < d["covering_radius_deg"]


def test_samples_out(tmp_path, capsys):
    out = tmp_path / "set.csv"
    rc, _, _ = run(["samples", "--method", "random", "--n", "50", "--seed", "3", "--out", str(out)], capsys)
    rows = list(csv.DictReader(out.open()))
    assert rc == 0 and len(rows) == 50 and list(rows[0]) == ["w", "x", "y", "z"]
    q = np.array([[float(r[k]) for k in "wxyz"] for r in rows])
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)
    np.testing.assert_allclose(q, random_rotations(50, seed=3), atol=1e-15)


def test_building_a_set_shows_progress_on_a_terminal(tmp_path, capsys, monkeypatch):
    import sys

    from exoopt.sampling.so3 import rotation_set

    monkeypatch.setenv("EXOOPT_CACHE_DIR", str(tmp_path))
    ticks = []
    rotation_set("repulsion", 200, 5, tick=lambda done, total: ticks.append((done, total)))
    assert ticks == [(i, 60) for i in range(1, 61)]
    ticks.clear()
    rotation_set("repulsion", 200, 5, tick=lambda done, total: ticks.append(done))  # cached now
    assert ticks == []

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    rc, _, err = run(["samples", "--n", "300", "--seed", "6"], capsys)
    assert rc == 0 and "exoopt: repulsion" in err and "iteration" in err
    rc, _, err = run(["samples", "--n", "300", "--seed", "7", "--json"], capsys)
    assert rc == 0 and "exoopt: repulsion" not in err  # quiet under --json
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)
    rc, _, err = run(["samples", "--n", "300", "--seed", "8"], capsys)
    assert rc == 0 and "iteration" not in err  # quiet when stderr is not a terminal


def test_out_dev_full_is_refused_before_the_set_is_built(monkeypatch, capsys):
    import exoopt.sampling.so3 as so3

    def built(*args, **kwargs):
        raise AssertionError("the set was built before --out was checked")

    monkeypatch.setattr(so3, "rotation_set", built)
    rc, out, err = run(["samples", "--n", "10", "--method", "random", "--out", "/dev/full"], capsys)
    assert rc == 2 and out == ""
    assert err.strip().splitlines() == ["exoopt: error: --out '/dev/full' cannot be written: No space left on device"]


def test_out_dev_null_is_written(capsys):
    rc, _, err = run(["samples", "--n", "10", "--method", "random", "--out", "/dev/null"], capsys)
    assert rc == 0 and "error" not in err
