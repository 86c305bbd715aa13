"""Checkpoint and resume: the same final result as an uninterrupted run; refusals; real signals."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import exoopt
from exoopt.optimize import Problem, optimize
from exoopt.optimize.checkpoint import Checkpoint, CheckpointError, Interrupted, request_stop, stop_on_signals
from exoopt.optimize.run import settings_for
from exoopt.optimize.stages import grid_points, run_sample
from exoopt.parallel import SerialExecutor
from tests.cli.helpers import run
from tests.test_parallel import small_problem

KW = {"seed": 4, "population": 16, "generations": 5, "starts": 4, "refine": False}


def _interrupted_then_resumed(problem, path, folder, kw, stop_when):
    """Run until ``stop_when(stage, generation)`` asks to stop, then resume from the checkpoint."""
    s = settings_for(problem, kw)
    ck = Checkpoint.open(folder, path, s, resume=False)

    def progress(stage, gen, best, rate):
        if stop_when(stage, gen):
            request_stop(signal.SIGINT)

    with stop_on_signals(), pytest.raises(Interrupted) as e:
        optimize(problem, **kw, checkpoint=ck, progress=progress)
    assert e.value.exit_status == 130 and (folder / "checkpoint.pkl").is_file()
    again = Checkpoint.open(folder, path, s, resume=True)
    assert again.resumed
    return optimize(problem, **kw, checkpoint=again)


@pytest.mark.parametrize("method", ["de", "ga", "multistart", "grid"])
def test_resume_reaches_the_uninterrupted_result(method, tmp_path):
    f = small_problem(tmp_path)
    p = Problem.from_toml(f)
    kw = {**KW, "method": method}
    if method == "grid":
        p.spec.optimizer["step"] = 45.0
    ref = optimize(p, **kw)
    stop_at = 1 if method == "grid" else 2  # the grid: one block at this step
    got = _interrupted_then_resumed(p, f, tmp_path / "ck", kw, lambda stage, gen: gen == stop_at)
    assert np.array_equal(got.x, ref.x) and got.history == ref.history and got.n_evaluations == ref.n_evaluations
    assert [s.method for s in got.stages] == [s.method for s in ref.stages]


def test_nsga2_resumes_by_generation(tmp_path):
    text = (Path(__file__).parents[2] / "problems" / "seed000_pareto_mode2.toml").read_text()
    f = tmp_path / "front.toml"
    f.write_text('n_samples = 1500\nsampler = "random"\n' + text)  # top-level keys come before the tables
    p = Problem.from_toml(f)
    assert p.is_pareto
    kw = {"seed": 3, "population": 12, "generations": 4}
    ref = optimize(p, **kw)
    s = settings_for(p, kw)
    ck = Checkpoint.open(tmp_path / "ck", f, s, resume=False)

    def progress(stage, gen, best, rate):
        if gen == 2:
            request_stop(signal.SIGTERM)

    with stop_on_signals(), pytest.raises(Interrupted) as e:
        optimize(p, **kw, checkpoint=ck, progress=progress)
    again = Checkpoint.open(tmp_path / "ck", f, s, resume=True)
    # stopped inside the stage, after its second generation, not at the stage's end
    assert e.value.exit_status == 143 and again.current["kind"] == "nsga2" and len(again.current["history"]) == 2
    got = optimize(p, **kw, checkpoint=again)
    assert got.history == ref.history and got.pareto == ref.pareto and np.array_equal(got.x, ref.x)


def test_resume_after_a_refinement_start(tmp_path):
    f = small_problem(tmp_path, 800)
    p = Problem.from_toml(f)
    kw = {**KW, "population": 8, "generations": 2, "refine": True}
    ref = optimize(p, **kw)
    s = settings_for(p, kw)

    class StopAfterFirstStart(Checkpoint):
        def step(self, current):
            if current["kind"] == "refine" and len(current["done"]) == 1:
                request_stop(signal.SIGTERM)
            super().step(current)

    ck = StopAfterFirstStart(tmp_path / "ck", Checkpoint.open(tmp_path / "ck", f, s, resume=False).identity)
    with stop_on_signals(), pytest.raises(Interrupted) as e:
        optimize(p, **kw, checkpoint=ck)
    assert e.value.exit_status == 143
    again = Checkpoint.open(tmp_path / "ck", f, s, resume=True)
    assert again.current["kind"] == "refine" and len(again.current["done"]) == 1 and len(again.stages) == 1
    got = optimize(p, **kw, checkpoint=again)
    assert np.array_equal(got.x, ref.x) and got.history == ref.history and got.n_evaluations == ref.n_evaluations
    assert got.stages[1].extra == ref.stages[1].extra


class Counting(SerialExecutor):
    def __init__(self):
        self.items = 0

    def imap(self, fn, payload, items):
        self.items += len(items)
        yield from super().imap(fn, payload, items)


def test_grid_resumes_by_block(tmp_path):
    f = small_problem(tmp_path)
    p = Problem.from_toml(f)
    G = grid_points(p, 30.0)  # 750 designs: 8 blocks of 100
    ref = run_sample(p, G, "grid", n_elite=3, chunk=100, keep=True)
    s = {"command": "grid", "step": 30.0}
    ck = Checkpoint.open(tmp_path / "g", f, s, resume=False)
    with stop_on_signals(), pytest.raises(Interrupted):
        stop = lambda *a: a[1] == 3 and request_stop()  # noqa: E731
        run_sample(p, G, "grid", n_elite=3, chunk=100, checkpoint=ck, keep=True, progress=stop)
    ex = Counting()
    again = Checkpoint.open(tmp_path / "g", f, s, True)
    got = run_sample(p, G, "grid", n_elite=3, chunk=100, checkpoint=again, keep=True, executor=ex)
    assert ex.items == 5  # only the blocks not done
    assert got.history == ref.history and np.array_equal(got.x, ref.x) and got.n_evaluations == len(G)
    assert np.array_equal(got.extra["evaluation"].objective, ref.extra["evaluation"].objective)


def test_a_checkpoint_of_another_problem_version_or_settings_is_refused(tmp_path, capsys, monkeypatch):
    f = small_problem(tmp_path)
    out = tmp_path / "r"
    small = ["--population", "8", "--generations", "2", "--no-refine", "--no-plots", "--scheduler", "serial"]
    rc, _, _ = run(["optimize", str(f), "--out", str(out), "--json", *small], capsys)
    assert rc == 0 and (out / "checkpoint.pkl").is_file()
    other = tmp_path / "other.toml"
    other.write_text(f.read_text().replace("seed = 0", "seed = 1"))
    rc, o, err = run(["optimize", str(other), "--resume", str(out), *small], capsys)
    assert rc == 2 and o == "" and err.count("\n") == 1 and "the checkpoint is of another problem file" in err
    rc, _, err = run(["optimize", str(f), "--resume", str(out), *small[:3], "9", *small[4:]], capsys)
    assert rc == 2 and "generations is 2 in the checkpoint, 9 here" in err and err.count("\n") == 1
    monkeypatch.setattr(exoopt, "__version__", "99.0")
    rc, _, err = run(["optimize", str(f), "--resume", str(out), *small], capsys)
    assert rc == 2 and "written by exoopt" in err and "this is 99.0" in err and err.count("\n") == 1
    monkeypatch.undo()
    rc, _, err = run(["optimize", str(f), "--resume", str(tmp_path), *small], capsys)
    assert rc == 2 and "no checkpoint.pkl" in err
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "checkpoint.pkl").write_bytes(b"not a pickle")
    with pytest.raises(CheckpointError, match="cannot be read"):
        Checkpoint.open(tmp_path / "bad", f, {}, resume=True)
    rc, o, _ = run(["optimize", str(f), "--resume", str(out), "--json", *small], capsys)  # a finished run resumes
    assert rc == 0 and json.loads(o)["design"] == json.loads((out / "result.json").read_text())["design"]


def _exoopt(*args):
    env = {**os.environ, "PYTHONPATH": str(os.getcwd())}
    return subprocess.Popen(
        [sys.executable, "-m", "exoopt", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env
    )


def _stop_when_checkpointed(proc, ck, sig):
    """Send ``sig`` to ``proc`` once its first checkpoint exists; its ``(stdout, stderr)``."""
    try:
        t0 = time.monotonic()
        while not ck.exists() and time.monotonic() - t0 < 120 and proc.poll() is None:
            time.sleep(0.05)
        proc.send_signal(sig)
        return proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_real_signals_then_resume(tmp_path):
    f = small_problem(tmp_path, 1500)
    args = ["--population", "24", "--generations", "30", "--no-refine", "--no-plots", "--seed", "3", "--json"]
    ref = _exoopt("optimize", str(f), "--out", str(tmp_path / "ref"), "--scheduler", "serial", *args)
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            d = tmp_path / sig.name
            proc = _exoopt("optimize", str(f), "--out", str(d), "--scheduler", "serial", *args)
            out, err = _stop_when_checkpointed(proc, d / "checkpoint.pkl", sig)
            assert proc.returncode == 128 + sig, err
            assert out == b"" and f"stopped by {sig.name}".encode() in err and err.decode().count("\n") == 1
            assert b"continue with --resume" in err and not (d / "result.json").exists()
            res = _exoopt("optimize", str(f), "--resume", str(d), *args)
            out, err = res.communicate(timeout=300)
            assert res.returncode == 0, err
            if sig == signal.SIGINT:
                rout, _ = ref.communicate(timeout=300)
                assert ref.returncode == 0
                b = json.loads(rout)
            a = json.loads(out)
            assert a["design"] == b["design"] and a["n_evaluations"] == b["n_evaluations"]
            assert (d / "history.csv").read_text() == (tmp_path / "ref" / "history.csv").read_text()
    finally:
        if ref.poll() is None:
            ref.kill()
            ref.wait()


def test_cable_complex_restarts_resume_and_run_in_processes(tmp_path):
    from exoopt.parallel import ProcessExecutor

    f = Path(__file__).parent.parent.parent / "problems" / "seed001_3_3.toml"
    p = Problem.from_toml(f)
    kw = {"seed": 1, "population": 8, "generations": 4, "starts": 2, "refine": False}
    ref = optimize(p, **kw)
    got = _interrupted_then_resumed(p, f, tmp_path / "ck", kw, lambda stage, gen: stage == "complex" and gen == 2)
    assert np.array_equal(got.x, ref.x) and got.history == ref.history and got.n_evaluations == ref.n_evaluations
    with ProcessExecutor(2, explicit=True) as ex:
        par = optimize(p, **kw, executor=ex)
    assert np.array_equal(par.x, ref.x) and par.history == ref.history
