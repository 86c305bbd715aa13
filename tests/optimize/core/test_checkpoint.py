"""Checkpoint and resume: the same final result as an uninterrupted run; refusals; real signals."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import exoopt
from exoopt.optimize import Problem, optimize
from exoopt.optimize.core.checkpoint import Checkpoint
from exoopt.optimize.core.codec import CheckpointError
from exoopt.optimize.core.settings import settings_for
from exoopt.optimize.core.signals import Interrupted, request_stop, stop_on_signals
from exoopt.optimize.search.sampling import grid_points, run_sample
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
    assert e.value.exit_status == 130 and (folder / "checkpoint.json").is_file()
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
    text = (Path(__file__).parents[3] / "problems" / "seed000_pareto_mode2.toml").read_text()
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
    assert rc == 0 and (out / "checkpoint.json").is_file()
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
    assert rc == 2 and "no checkpoint.json" in err
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "checkpoint.json").write_bytes(b"\x80 not json")
    with pytest.raises(CheckpointError, match="cannot be read"):
        Checkpoint.open(tmp_path / "bad", f, {}, resume=True)
    rc, o, _ = run(["optimize", str(f), "--resume", str(out), "--json", *small], capsys)  # a finished run resumes
    assert rc == 0 and json.loads(o)["design"] == json.loads((out / "result.json").read_text())["design"]


def _exoopt(*args):
    env = {**os.environ, "PYTHONPATH": str(os.getcwd())}
    return subprocess.Popen(
        [sys.executable, "-m", "exoopt", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env
    )


def _wait_for(condition, timeout: float) -> bool:
    """Whether ``condition()`` became true within ``timeout`` seconds (checked every 20 ms)."""
    t0 = time.monotonic()
    while not condition():
        if time.monotonic() - t0 > timeout:
            return False
        time.sleep(0.02)
    return True


def _stop_when_checkpointed(proc, ck, sig):
    """Send ``sig`` to ``proc`` once its first checkpoint exists; its ``(stdout, stderr)``."""
    try:
        _wait_for(lambda: ck.exists() or proc.poll() is not None, 120)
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
            out, err = _stop_when_checkpointed(proc, d / "checkpoint.json", sig)
            assert proc.returncode == 128 + sig, err
            # one line when the signal arrives, one when the run has stopped at its checkpoint
            lines = err.decode().splitlines()
            assert out == b"" and len(lines) == 2, err
            assert (
                lines[0]
                == f"exoopt: {sig.name} received: stopping at the next checkpoint (send it again to stop at once)"
            )
            assert lines[1].startswith(f"exoopt: stopped by {sig.name}; checkpoint in ")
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

    f = Path(__file__).parents[3] / "problems" / "seed001_3_3.toml"
    p = Problem.from_toml(f)
    kw = {"seed": 1, "population": 8, "generations": 4, "starts": 2, "refine": False}
    ref = optimize(p, **kw)
    got = _interrupted_then_resumed(p, f, tmp_path / "ck", kw, lambda stage, gen: stage == "complex" and gen == 2)
    assert np.array_equal(got.x, ref.x) and got.history == ref.history and got.n_evaluations == ref.n_evaluations
    with ProcessExecutor(2, explicit=True) as ex:
        par = optimize(p, **kw, executor=ex)
    assert np.array_equal(par.x, ref.x) and par.history == ref.history


# --- a checkpoint is data: the codec, damaged folders and crafted ones ------------------------
def test_the_codec_round_trips_every_kind_of_value_it_holds():
    from exoopt.optimize.core.codec import decode, encode
    from exoopt.optimize.core.problem import Evaluation
    from exoopt.optimize.core.stage_result import StageResult
    from exoopt.optimize.search.complex import ComplexIteration, ComplexResult

    rng = np.random.default_rng(5)
    ev = Evaluation(
        rng.random((3, 2)), np.array([np.inf, 1.5, np.inf]), np.array([np.nan, 2.0, -3.0]), {"wmi": rng.random(3)}
    )
    cres = ComplexResult(rng.random(4), rng.random(2), 7, 3, [ComplexIteration(0, 1.0, 2.0, 5)], "converged-x")
    st = StageResult(
        "ga",
        rng.random(4),
        ev,
        10,
        0.5,
        "done",
        [{"generation": 1, "best": float("-inf")}],
        rng.random((2, 4)),
        {"solver": {"statuses": ["a"], "feasible": True}},
    )
    value = {
        "done": {0: st, 3: (cres, 12, [{"n": 1}])},
        "t": (1, "x", None, False, np.int64(2**40), np.float32(0.25)),
        "big": 2**127 + 1,  # the PCG64 state's 128-bit integers
        "u32": np.arange(5, dtype=np.uint32),
        "nested": [[np.zeros((0, 3))], {"k": np.array(["a", "bc"])}],
    }
    arrays = {}
    tree = encode(value, arrays)
    text = json.dumps(tree, allow_nan=False)  # plain JSON: no NaN literals, no objects
    got = decode(json.loads(text), arrays)
    assert list(got["done"]) == [0, 3] and got["t"] == (1, "x", None, False, 2**40, 0.25)
    assert got["big"] == 2**127 + 1 and got["u32"].dtype == np.uint32 and got["nested"][1]["k"].tolist() == ["a", "bc"]
    g = got["done"][0]
    assert isinstance(g, StageResult) and g.extra == st.extra and g.history[0]["best"] == float("-inf")
    for a, b in (
        (g.x, st.x),
        (g.elite, st.elite),
        (g.evaluation.keys, ev.keys),
        (g.evaluation.metrics["wmi"], ev.metrics["wmi"]),
    ):
        assert np.array_equal(a, b)
    assert np.array_equal(g.evaluation.objective, ev.objective, equal_nan=True) and g.evaluation.violation[2] == np.inf
    c, n, rows = got["done"][3]
    assert isinstance(c, ComplexResult) and c.history == cres.history and n == 12 and rows == [{"n": 1}]


def test_the_codec_refuses_objects():
    from exoopt.optimize.core.codec import encode

    for bad in (object(), {1, 2}, np.array([object()]), lambda: 0, Path(".")):
        with pytest.raises(TypeError, match="a checkpoint cannot hold"):
            encode({"x": [bad]}, {})


def _finished_grid_checkpoint(tmp_path):
    """A problem file and a grid checkpoint with saved blocks, as ``exoopt grid ... --checkpoint`` leaves it."""
    f = small_problem(tmp_path)
    args = ["grid", str(f), "--step", "30", "--json", "--checkpoint", str(tmp_path / "ck"), "--scheduler", "serial"]
    return f, args


def test_a_damaged_checkpoint_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    import exoopt.cli.grid as grid_cli

    monkeypatch.setattr(grid_cli, "GRID_BLOCK", 100)  # 750 designs: 8 blocks
    f, args = _finished_grid_checkpoint(tmp_path)
    out_csv = str(tmp_path / "all.csv")
    rc, first, _ = run([*args, "--out", out_csv], capsys)
    ck = tmp_path / "ck"
    assert rc == 0 and len(list((ck / "blocks").glob("*.npz"))) == 8 and not list(ck.rglob("*.pkl"))
    resume = ["grid", str(f), "--step", "30", "--json", "--resume", str(ck), "--scheduler", "serial", "--out", out_csv]
    rc, again, _ = run(resume, capsys)
    a, b = json.loads(again), json.loads(first)
    assert rc == 0 and a.pop("seconds") >= 0 and b.pop("seconds") >= 0 and a == b
    manifest = json.loads((ck / "checkpoint.json").read_text())
    saved = {p: p.read_bytes() for p in ck.rglob("*") if p.is_file()}

    def refused(needle):
        before = Path(out_csv).read_bytes()
        rc, o, err = run(resume, capsys)
        assert rc == 2 and o == "" and err.count("\n") == 1 and needle in err and "Traceback" not in err, err
        assert Path(out_csv).read_bytes() == before  # no output written
        for p, b in saved.items():  # put the folder back
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(b)

    block = ck / "blocks" / "000003.npz"
    block.write_bytes(np.random.default_rng(0).bytes(500))
    refused("block blocks/000003.npz has been changed or damaged")
    block.unlink()
    refused("block blocks/000003.npz is missing")
    for field in ("stages", "identity", "current", "arrays", "blocks", "numpy_random"):
        (ck / "checkpoint.json").write_text(json.dumps({k: v for k, v in manifest.items() if k != field}))
        refused(f"no field {field!r}")
    (ck / "checkpoint.json").write_text(json.dumps({**manifest, "current": {"index": 0, "kind": "sample"}}))
    refused("the running sample stage's state has no 'done'")
    arrays = ck / manifest["arrays"]["file"]
    arrays.write_bytes(arrays.read_bytes()[:-10])
    refused("has been changed or damaged")
    (ck / "checkpoint.json").write_text(json.dumps({**manifest, "format": 1}))
    refused("is not an exoopt checkpoint of this format")


def test_a_stage_record_with_a_missing_or_mistyped_field_is_refused(tmp_path):
    f = small_problem(tmp_path)
    p = Problem.from_toml(f)
    kw = {**KW, "method": "multistart", "starts": 2}
    s = settings_for(p, kw)
    optimize(p, **kw, checkpoint=Checkpoint.open(tmp_path / "ck", f, s, resume=False))
    path = tmp_path / "ck" / "checkpoint.json"
    good = json.loads(path.read_text())
    assert good["stages"][0]["$type"] == "StageResult"
    m = json.loads(path.read_text())
    del m["stages"][0]["fields"]["evaluation"]
    path.write_text(json.dumps(m))
    with pytest.raises(CheckpointError, match="a StageResult with missing field 'evaluation'"):
        Checkpoint.open(tmp_path / "ck", f, s, resume=True)
    m = json.loads(json.dumps(good))
    m["stages"][0]["fields"]["method"] = 3
    path.write_text(json.dumps(m))
    with pytest.raises(CheckpointError, match="field 'method' of a StageResult is a int, not str"):
        Checkpoint.open(tmp_path / "ck", f, s, resume=True)
    m = json.loads(json.dumps(good))
    m["stages"][0]["$type"] = "Problem"
    path.write_text(json.dumps(m))
    with pytest.raises(CheckpointError, match="unknown type 'Problem'"):
        Checkpoint.open(tmp_path / "ck", f, s, resume=True)


class _Payload:
    """Unpickling this runs ``touch MARK`` (what a crafted checkpoint would do)."""

    def __init__(self, mark):
        self.mark = str(mark)

    def __reduce__(self):
        return (os.system, (f"touch {self.mark}",))


def test_a_crafted_checkpoint_never_runs_its_code(tmp_path, capsys):
    """A folder with pickles in every place exoopt ever read one from, and a manifest whose arrays
    file holds a pickled object array: resuming refuses it and the payload never runs."""
    import pickle

    f = small_problem(tmp_path)
    small = ["--population", "8", "--generations", "2", "--no-refine", "--no-plots", "--scheduler", "serial"]
    mark = tmp_path / "pwned"
    evil = tmp_path / "evil"
    (evil / "blocks").mkdir(parents=True)
    blob = pickle.dumps(_Payload(mark))
    pickle.loads(pickle.dumps(_Payload(tmp_path / "canary")))  # the payload does run when unpickled
    assert (tmp_path / "canary").exists()
    (evil / "checkpoint.pkl").write_bytes(blob)
    (evil / "blocks" / "000000.pkl").write_bytes(blob)
    rc, _, err = run(["optimize", str(f), "--resume", str(evil), *small], capsys)
    assert rc == 2 and err.count("\n") == 1 and "checkpoint.pkl is of an earlier exoopt; it is not read" in err
    rc, _, err = run(["grid", str(f), "--step", "30", "--resume", str(evil)], capsys)
    assert rc == 2 and err.count("\n") == 1 and "not read" in err
    # a manifest of this format naming an .npz whose array is a pickle (numpy's object arrays)
    out = tmp_path / "r"
    rc, _, _ = run(["optimize", str(f), "--out", str(out), "--json", *small], capsys)
    manifest = json.loads((out / "checkpoint.json").read_text())
    npz = out / manifest["arrays"]["file"]
    import io

    buf = io.BytesIO()
    np.savez(buf, a0=np.array([_Payload(mark)], dtype=object), allow_pickle=True)
    npz.write_bytes(buf.getvalue())
    import hashlib

    manifest["arrays"]["sha256"] = hashlib.sha256(buf.getvalue()).hexdigest()
    (out / "checkpoint.json").write_text(json.dumps(manifest))
    rc, _, err = run(["optimize", str(f), "--resume", str(out), *small], capsys)
    assert rc == 2 and err.count("\n") == 1 and "cannot be read" in err, err
    # a manifest naming a file outside the folder, or a type that is not one of exoopt's records
    manifest["arrays"]["file"] = "../r/" + npz.name
    (out / "checkpoint.json").write_text(json.dumps(manifest))
    rc, _, err = run(["optimize", str(f), "--resume", str(out), *small], capsys)
    assert rc == 2 and "is not a checkpoint-*.npz of this folder" in err
    assert not mark.exists()


@pytest.mark.parametrize("scheduler", ["serial", "processes"])
def test_a_second_sigint_stops_at_once_without_a_traceback(tmp_path, scheduler):
    """During a slow user constraint: the first SIGINT says it is stopping, the second exits 130."""
    mark = tmp_path / "evaluating"
    (tmp_path / "slow.py").write_text(
        "import time\n"
        "def f(g, ops):\n"
        f"    open({str(mark)!r}, 'a').close()\n"
        "    time.sleep(0.5)\n"
        "    return ops.comp(g.z1, 2) + 2.0\n"
    )
    f = small_problem(tmp_path, 300)
    f.write_text('constraints = ["slow:f"]\n' + f.read_text())
    args = ["--population", "8", "--generations", "50", "--no-refine", "--no-plots", "--scheduler", scheduler]
    proc = _exoopt("optimize", str(f), "--out", str(tmp_path / "o"), *args)
    lines: list[str] = []
    first_seen = threading.Event()

    def read_stderr():  # the run's stderr as it comes, so the test waits on what the run says
        for raw in proc.stderr:
            lines.append(raw.decode())
            if "SIGINT received" in lines[-1]:
                first_seen.set()

    reader = threading.Thread(target=read_stderr, daemon=True)
    try:
        reader.start()
        ck = tmp_path / "o" / "checkpoint.json"
        assert _wait_for(lambda: ck.exists() or proc.poll() is not None, 120) and proc.poll() is None
        mark.unlink(missing_ok=True)  # the next evaluation after the checkpoint makes it again:
        assert _wait_for(lambda: mark.exists() or proc.poll() is not None, 120)  # inside an evaluation
        proc.send_signal(signal.SIGINT)
        assert first_seen.wait(60), "".join(lines)  # the first signal was taken and announced
        proc.send_signal(signal.SIGINT)
        t1 = time.monotonic()
        out = proc.stdout.read()
        proc.wait(60)
        reader.join(10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err = "".join(lines).encode()
    text = err.decode()
    assert proc.returncode == 130, text
    # at once, not at the end of the stage (50 generations of 8 evaluations of at least 0.5 s each)
    assert time.monotonic() - t1 < 60
    assert "SIGINT received: stopping at the next checkpoint" in text and "stopped at once by SIGINT" in text
    assert "Traceback" not in text and "KeyboardInterrupt" not in text and out == b"", text
    assert mark.exists() and not (tmp_path / "o" / "result.json").exists()


@pytest.mark.parametrize(
    ("done", "message"),
    [
        ({True: 1.0}, "the grid stage's 'done' has key True"),
        ({-1: 1.0}, "the grid stage's 'done' has key -1"),
        ({"0": 1.0}, "the grid stage's 'done' has key '0'"),
        ({0: "x"}, "the grid stage's entry 0 is not a number"),
        ([1.0], "the grid stage's 'done' is not a mapping"),
    ],
)
def test_done_maps_are_checked_key_by_key(done, message):
    from exoopt.optimize.core.checkpoint import check_done

    with pytest.raises(CheckpointError) as err:
        check_done("grid", done, lambda v: isinstance(v, float), "a number")
    assert str(err.value) == message
    check_done("grid", {0: 1.0, 7: 2.0}, lambda v: isinstance(v, float), "a number")  # a good one passes


@pytest.mark.parametrize(
    ("current", "message"),
    [
        ({"index": True, "kind": "x"}, "the running stage's 'index' is a bool"),
        ({"index": -2, "kind": "x"}, "the running stage's 'index' is -2"),
        ({"index": 0, "kind": 3}, "the running stage's 'kind' is a int"),
        ({"kind": "x"}, "the running stage's state has no 'index'"),
    ],
)
def test_a_running_stages_state_is_checked(current, message):
    from exoopt.optimize.core.checkpoint import check_current

    with pytest.raises(CheckpointError) as err:
        check_current(current)
    assert str(err.value) == message


def test_an_arrays_file_reached_through_a_subfolder_is_refused(tmp_path, capsys):
    """A manifest naming ``checkpoint-x/../../other/checkpoint-….npz`` (prefix and suffix right, a
    valid file with the right checksum at the end of the path) is refused: only a file of the folder."""
    import shutil

    f = small_problem(tmp_path)
    small = ["--population", "8", "--generations", "2", "--no-refine", "--no-plots", "--scheduler", "serial"]
    out, other = tmp_path / "r", tmp_path / "other"
    rc, _, _ = run(["optimize", str(f), "--out", str(out), "--json", *small], capsys)
    assert rc == 0
    manifest = json.loads((out / "checkpoint.json").read_text())
    name = manifest["arrays"]["file"]
    other.mkdir()
    shutil.copy(out / name, other / name)  # the same bytes: the checksum holds
    (out / "checkpoint-x").mkdir()
    manifest["arrays"]["file"] = f"checkpoint-x/../../other/{name}"
    assert (out / manifest["arrays"]["file"]).is_file()
    (out / name).unlink()
    (out / "checkpoint.json").write_text(json.dumps(manifest))
    rc, _, err = run(["optimize", str(f), "--resume", str(out), *small], capsys)
    assert rc == 2 and err.count("\n") == 1, err
    assert f"arrays file 'checkpoint-x/../../other/{name}' is not a checkpoint-*.npz of this folder" in err


def test_done_of_checks_the_done_map_of_a_state():
    from exoopt.optimize.core.checkpoint import done_of

    check = done_of("a number", lambda v: isinstance(v, float))
    check("grid", {"index": 0, "kind": "grid", "done": {0: 1.0, 4: 2.0}})  # a good one passes
    with pytest.raises(CheckpointError) as err:
        check("grid", {"index": 0, "kind": "grid", "done": {0: 1.0, 3: "x"}})
    assert str(err.value) == "the grid stage's entry 3 is not a number"
    with pytest.raises(CheckpointError) as err:
        check("sample", {"done": [1.0]})
    assert str(err.value) == "the sample stage's 'done' is not a mapping"


def test_a_registered_state_check_is_applied_to_a_running_state_of_its_kind(monkeypatch):
    from exoopt.optimize.core import state_checks as ckm  # the registry's own module

    monkeypatch.setattr(ckm, "STATE_CHECKS", dict(ckm.STATE_CHECKS))
    seen = []
    ckm.state_check("probe", ("done", "n"), lambda kind, current: seen.append((kind, current["n"])))
    assert ckm.STATE_CHECKS["probe"][0] == ("done", "n")
    ckm.check_current({"index": 2, "kind": "probe", "done": {}, "n": 7})
    assert seen == [("probe", 7)]
    with pytest.raises(CheckpointError) as err:
        ckm.check_current({"index": 2, "kind": "probe", "done": {}})
    assert str(err.value) == "the running probe stage's state has no 'n'"


def test_load_block_refuses_a_block_not_recorded_missing_changed_or_unreadable(tmp_path):
    import hashlib

    ck = Checkpoint(tmp_path / "ck", {"settings": {}})
    ck.save_block(2, {"x": np.arange(3.0)})
    assert np.array_equal(ck.load_block(2)["x"], np.arange(3.0))
    where = f"--resume {str(tmp_path / 'ck')!r}"

    def refused(b):
        with pytest.raises(CheckpointError) as err:
            ck.load_block(b)
        return str(err.value)

    assert refused(5) == f"{where}: block blocks/000005.npz is not in the checkpoint"
    path = tmp_path / "ck" / "blocks" / "000002.npz"
    good = path.read_bytes()
    path.write_bytes(good[:-1] + bytes([good[-1] ^ 1]))
    assert refused(2) == f"{where}: block blocks/000002.npz has been changed or damaged"
    path.unlink()
    assert refused(2) == f"{where}: block blocks/000002.npz is missing"
    junk = b"not an npz file"  # recorded with its own checksum, but not a data file
    path.write_bytes(junk)
    ck.blocks[2] = hashlib.sha256(junk).hexdigest()
    assert refused(2) == f"{where}: block blocks/000002.npz: not an exoopt data file (ValueError)"


# --- Checkpoint.open and _read, message by message, on small checkpoints written here ---------
LABEL = "samples file 'q.csv'"


@pytest.fixture(autouse=True)
def _probe_kind(monkeypatch):
    """The small checkpoints' running stage is of kind ``probe``, registered here (a kind without
    a registered check is refused)."""
    from exoopt.optimize.core import checkpoint as ckm

    monkeypatch.setitem(ckm.STATE_CHECKS, "probe", ((), None))


def _small_checkpoint(folder, **over):
    """A saved checkpoint of a problem built in code: one finished stage, a running state, a block."""
    from exoopt.optimize.core.problem import Evaluation
    from exoopt.optimize.core.stage_result import StageResult

    kw = {"problem_sha256": "p0", "inputs": {LABEL: "s0"}, **over}
    ck = Checkpoint.open(folder, None, {"b": 2, "a": 1}, resume=False, **kw)
    ev = Evaluation(np.array([[1.5]]), np.array([0.0]), np.array([1.5]))
    ck.stages.append(StageResult("de", np.array([1.0, 2.0]), ev, 10, 0.5))
    ck.save_block(1, {"x": np.arange(4.0)})
    ck.current = {"index": 1, "kind": "probe", "n": 3}
    ck.save()
    return ck


def _reopen(folder, settings=None, problem_file=None, **kw):
    kw = {"problem_sha256": "p0", "inputs": {LABEL: "s0"}, **kw}
    return Checkpoint.open(folder, problem_file, {"a": 1, "b": 2} if settings is None else settings, True, **kw)


def _refusal(folder, **kw):
    with pytest.raises(CheckpointError) as err:
        _reopen(folder, **kw)
    return str(err.value)


def test_a_small_checkpoint_resumes_with_what_it_saved(tmp_path):
    folder = tmp_path / "ck"
    np.random.seed(11)
    _small_checkpoint(folder)
    state = np.random.get_state()
    manifest = json.loads((folder / "checkpoint.json").read_text())
    assert manifest["format"] == 2 and manifest["blocks"] == {"000001": manifest["blocks"]["000001"]}
    assert [p.name for p in folder.glob("checkpoint-*.npz")] == [manifest["arrays"]["file"]]
    np.random.seed(0)
    ck = _reopen(folder)
    assert ck.resumed and ck.identity["settings"] == {"a": 1, "b": 2} and list(ck.identity["settings"]) == ["a", "b"]
    assert ck.current == {"index": 1, "kind": "probe", "n": 3} and ck.running(1, "probe") is ck.current
    assert ck.running(0, "probe") is None and ck.running(1, "other") is None
    assert len(ck.stages) == 1 and ck.stages[0].method == "de" and list(ck.blocks) == [1]
    assert np.array_equal(ck.load_block(1)["x"], np.arange(4.0))
    ck.restore_random()  # numpy's global generator is where the checkpoint left it
    assert np.array_equal(np.random.get_state()[1], state[1]) and np.random.get_state()[2] == state[2]
    ck._numpy_random = ("MT19937", state[1], "x", 0, 0.0)
    with pytest.raises(CheckpointError) as err:
        ck.restore_random()
    assert str(err.value) == f"--resume {str(folder)!r}: numpy's saved random state cannot be used (TypeError)"


def test_each_save_leaves_one_arrays_file_and_a_finished_stage_ends_the_running_state(tmp_path):
    folder = tmp_path / "ck"
    ck = _small_checkpoint(folder)
    first = {p.name for p in folder.glob("checkpoint-*.npz")}
    ck.step({"index": 1, "kind": "probe", "n": 4, "x": np.ones(2)})  # other arrays: another file, the old one gone
    second = {p.name for p in folder.glob("checkpoint-*.npz")}
    assert len(first) == len(second) == 1 and first != second
    assert _reopen(folder).current["n"] == 4 and (folder / "checkpoint.json").read_text().startswith('{\n "format": 2')
    ck.stage_done(ck.stages[0])
    again = _reopen(folder)
    assert again.current is None and len(again.stages) == 2


def test_a_stop_requested_is_raised_at_the_next_save(tmp_path):
    from exoopt.optimize.core.signals import stop_on_signals

    ck = _small_checkpoint(tmp_path / "ck")
    with stop_on_signals(announce=False):
        ck.step({"index": 1, "kind": "probe", "n": 5})  # no stop asked: it returns
        request_stop(signal.SIGTERM)
        with pytest.raises(Interrupted) as e:
            ck.step({"index": 1, "kind": "probe", "n": 6})
    assert e.value.signum == signal.SIGTERM and e.value.folder == tmp_path / "ck"
    assert _reopen(tmp_path / "ck").current["n"] == 6  # written before the stop


def test_open_names_what_differs_from_this_run(tmp_path, monkeypatch):
    folder = tmp_path / "ck"
    where = f"--resume {str(folder)!r}"
    _small_checkpoint(folder)
    assert _refusal(folder, problem_sha256="p1") == (
        f"{where}: the checkpoint is of another problem (its keys or its constraints' code differ)"
    )
    assert _refusal(folder, inputs={}) == f"{where}: the checkpoint's run read the {LABEL}, this one does not"
    assert _refusal(folder, inputs={LABEL: "s0", "tasks file 't.csv'": "t0"}) == (
        f"{where}: this run reads the tasks file 't.csv', the checkpoint's run did not"
    )
    assert _refusal(folder, inputs={LABEL: "s1"}) == (
        f"{where}: the {LABEL} has changed since the checkpoint was written; restore it, "
        "or start again without --resume"
    )
    assert _refusal(folder, settings={"a": 1, "b": 3}) == f"{where}: b is 2 in the checkpoint, 3 here"
    assert (
        _refusal(folder, settings={"a": 1, "b": 2, "c": None, "d": 0})
        == f"{where}: d is None in the checkpoint, 0 here"
    )
    monkeypatch.setattr(exoopt, "__version__", "99.0")
    old = json.loads((folder / "checkpoint.json").read_text())["identity"]["exoopt"]
    assert _refusal(folder) == f"{where}: the checkpoint was written by exoopt {old}, this is 99.0"


def test_open_names_the_problem_file_that_differs(tmp_path):
    folder = tmp_path / "ck"
    _small_checkpoint(folder, problem_sha256="p0")
    manifest = json.loads((folder / "checkpoint.json").read_text())
    manifest["identity"]["problem"] = "a.toml"
    (folder / "checkpoint.json").write_text(json.dumps(manifest))
    where = f"--resume {str(folder)!r}"
    assert _refusal(folder, problem_file="a.toml", problem_sha256="p1") == (
        f"{where}: the problem file 'a.toml' has changed since the checkpoint was written (its text differs); "
        "restore it, or start again without --resume"
    )
    assert _refusal(folder, problem_file="b.toml", problem_sha256="p1") == (
        f"{where}: the checkpoint is of another problem file ('a.toml', not 'b.toml' as it is now)"
    )
    assert _refusal(folder, problem_sha256="p1") == (
        f"{where}: the checkpoint is of another problem file ('a.toml', not None as it is now)"
    )
    assert _reopen(folder, problem_file="b.toml").resumed  # the same text under another name resumes


def test_open_refuses_a_folder_without_a_readable_manifest_of_this_format(tmp_path):
    folder = tmp_path / "ck"
    where = f"--resume {str(folder)!r}"
    folder.mkdir()
    assert _refusal(folder) == f"{where}: no checkpoint.json in that folder"
    (folder / "checkpoint.pkl").write_bytes(b"")
    assert _refusal(folder) == (
        f"{where}: checkpoint.pkl is of an earlier exoopt; it is not read (a pickle can run code): start again"
    )
    (folder / "checkpoint.json").write_bytes(b"\x80 not text")
    assert _refusal(folder) == f"{where}: checkpoint.json cannot be read (UnicodeDecodeError)"
    for manifest in ([2], {"format": 1}, {}):
        (folder / "checkpoint.json").write_text(json.dumps(manifest))
        assert _refusal(folder) == f"{where}: checkpoint.json is not an exoopt checkpoint of this format"


def _damage(manifest, path, value):
    """``manifest`` with the entry at ``path`` (keys) set to ``value`` (deleted when ``value`` is ``...``)."""
    out = json.loads(json.dumps(manifest))
    node = out
    for k in path[:-1]:
        node = node[k]
    if value is ...:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return out


_RNG = {"$tuple": ["MT19937", {"$array": "a0"}, 624, 0, 0.0]}


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (("identity",), ..., "no field 'identity'"),
        (("arrays",), ["x"], "field 'arrays' is not {file, sha256}"),
        (("arrays", "file"), 3, "field 'arrays' is not {file, sha256}"),
        (("arrays", "sha256"), None, "field 'arrays' is not {file, sha256}"),
        (("arrays", "file"), "x-1.npz", "arrays file 'x-1.npz' is not a checkpoint-*.npz of this folder"),
        (
            ("arrays", "file"),
            "checkpoint-1.npy",
            "arrays file 'checkpoint-1.npy' is not a checkpoint-*.npz of this folder",
        ),
        (
            ("arrays", "file"),
            "checkpoint-/1.npz",
            "arrays file 'checkpoint-/1.npz' is not a checkpoint-*.npz of this folder",
        ),
        (("arrays", "file"), "checkpoint-1.npz", "its arrays file checkpoint-1.npz is missing"),
        (("arrays", "sha256"), "0" * 64, "its arrays file NAME has been changed or damaged"),
        (("identity",), [1], "field 'identity' is not a mapping"),
        (("identity", "inputs"), ..., "the identity has no 'inputs'"),
        (("identity", "settings"), [], "the identity's settings are not a mapping"),
        (("identity", "inputs"), [], "the identity's inputs are not a mapping of file to SHA-256"),
        (("identity", "inputs"), {LABEL: 3}, "the identity's inputs are not a mapping of file to SHA-256"),
        (("identity", "inputs"), {"$dict": [[1, "s0"]]}, "the identity's inputs are not a mapping of file to SHA-256"),
        (("identity", "problem_sha256"), 3, "the identity's problem_sha256 or exoopt is not text"),
        (("identity", "exoopt"), None, "the identity's problem_sha256 or exoopt is not text"),
        (("stages",), {}, "field 'stages' is not a list of stages"),
        (("stages",), [1], "field 'stages' is not a list of stages"),
        (("current",), [1], "the running stage's state is not a mapping"),
        (("blocks",), [], "field 'blocks' is not a mapping"),
        (("blocks",), {"00001": "d"}, "block entry '00001'"),
        (("blocks",), {"00000x": "d"}, "block entry '00000x'"),
        (("blocks",), {"000001": 3}, "block entry '000001'"),
        (("blocks",), {"000002": "d"}, "block blocks/000002.npz is missing"),
        (("blocks", "000001"), "d", "block blocks/000001.npz has been changed or damaged"),
        (("numpy_random",), [1], "field 'numpy_random' is not numpy's random state"),
        (
            ("numpy_random",),
            {"$tuple": ["MT19937", {"$array": "a0"}, 624, 0]},
            "field 'numpy_random' is not numpy's random state",
        ),
        (
            ("numpy_random",),
            {"$tuple": ["PCG64", {"$array": "a0"}, 624, 0, 0.0]},
            "field 'numpy_random' is not numpy's random state",
        ),
        (
            ("numpy_random",),
            {"$tuple": ["MT19937", [1], 624, 0, 0.0]},
            "field 'numpy_random' is not numpy's random state",
        ),
    ],
)
def test_a_damaged_manifest_is_refused_naming_what_is_wrong(tmp_path, path, value, message):
    folder = tmp_path / "ck"
    _small_checkpoint(folder)
    manifest = json.loads((folder / "checkpoint.json").read_text())
    if path[0] == "identity" and len(path) > 1:  # the identity is an encoded tree: a plain mapping here
        assert manifest["identity"]["inputs"] == {LABEL: "s0"}
    (folder / "checkpoint.json").write_text(json.dumps(_damage(manifest, path, value)))
    message = message.replace("NAME", manifest["arrays"]["file"])
    assert _refusal(folder) == f"--resume {str(folder)!r}: checkpoint.json is damaged: {message}"


def test_an_arrays_file_or_random_state_that_cannot_be_used_is_refused(tmp_path):
    import hashlib
    import io

    folder = tmp_path / "ck"
    _small_checkpoint(folder)
    manifest = json.loads((folder / "checkpoint.json").read_text())
    name = manifest["arrays"]["file"]
    arrays = dict(np.load(folder / name))
    start = f"--resume {str(folder)!r}: checkpoint.json is damaged: "
    # the random state's key array: 624 numbers, of an integer type
    for key in (np.zeros(623, np.uint32), np.zeros(624, float)):
        ref = manifest["numpy_random"]["$tuple"][1]["$array"]
        buf = io.BytesIO()
        np.savez(buf, **{**arrays, ref: key})
        (folder / name).write_bytes(buf.getvalue())
        bad = {**manifest, "arrays": {"file": name, "sha256": hashlib.sha256(buf.getvalue()).hexdigest()}}
        (folder / "checkpoint.json").write_text(json.dumps(bad))
        assert _refusal(folder) == start + "field 'numpy_random' is not numpy's random state"
    junk = b"not an npz file"
    (folder / name).write_bytes(junk)
    bad = {**manifest, "arrays": {"file": name, "sha256": hashlib.sha256(junk).hexdigest()}}
    (folder / "checkpoint.json").write_text(json.dumps(bad))
    assert _refusal(folder) == start + f"its arrays file {name} cannot be read (ValueError)"


def test_problem_digest_is_the_sha256_of_the_file_and_empty_without_one(tmp_path):
    import hashlib

    from exoopt.optimize.core.checkpoint import problem_digest

    f = tmp_path / "p.toml"
    f.write_bytes(b"seed = 1\n")
    assert problem_digest(f) == hashlib.sha256(b"seed = 1\n").hexdigest()
    assert problem_digest(None) == ""
    with pytest.raises(CheckpointError) as err:
        problem_digest(tmp_path / "missing.toml")
    assert str(err.value) == f"cannot read problem file {str(tmp_path / 'missing.toml')!r}: No such file or directory"


def test_a_checkpoint_file_over_1_gib_is_refused_and_a_large_one_is_read(tmp_path):
    folder = tmp_path / "ck"
    ck = _small_checkpoint(folder)
    ck.step({"index": 1, "kind": "probe", "n": 3, "x": np.zeros(200_000)})  # arrays of 1.6 MB: read
    assert _reopen(folder).current["x"].shape == (200_000,)
    where = f"--resume {str(folder)!r}"
    manifest = json.loads((folder / "checkpoint.json").read_text())

    def too_large(path):  # a sparse file of 1.5 GiB: its size is known without writing it
        with open(path, "r+b") as fh:
            fh.truncate(3 << 29)
        return f"checkpoint file {str(path)!r} is 1536 MiB, more than 1024 MiB, the most exoopt reads"

    name = manifest["arrays"]["file"]
    saved = (folder / name).read_bytes()
    msg = too_large(folder / name)
    assert _refusal(folder) == f"{where}: checkpoint.json is damaged: its arrays file {name}: {msg}"
    (folder / name).write_bytes(saved)
    block = folder / "blocks" / "000001.npz"
    msg = too_large(block)
    assert _refusal(folder) == f"{where}: checkpoint.json is damaged: block blocks/000001.npz: {msg}"
    with pytest.raises(CheckpointError) as err:
        ck.load_block(1)
    assert str(err.value) == f"{where}: block blocks/000001.npz is missing"  # load_block: any it cannot read
    msg = too_large(folder / "checkpoint.json")
    assert _refusal(folder) == f"{where}: {msg}"


def test_the_identity_is_sorted_and_the_arrays_file_named_by_its_sha256(tmp_path):
    import hashlib

    folder = tmp_path / "a" / "b"  # a folder whose parent does not exist yet
    ck = Checkpoint.open(folder, None, {"z": 1, "a": 2}, False, problem_sha256="p0", inputs={"y": "1", "b": "2"})
    assert list(ck.identity["settings"]) == ["a", "z"] and list(ck.identity["inputs"]) == ["b", "y"]
    ck.save()
    manifest = json.loads((folder / "checkpoint.json").read_text())
    raw = (folder / manifest["arrays"]["file"]).read_bytes()
    digest = hashlib.sha256(raw).hexdigest()
    assert manifest["arrays"] == {"file": f"checkpoint-{digest[:16]}.npz", "sha256": digest}
    # of several inputs that differ, the first in sorted order is named
    with pytest.raises(CheckpointError) as err:
        Checkpoint.open(folder, None, {"z": 1, "a": 2}, True, problem_sha256="p0", inputs={"a": "1"})
    assert str(err.value) == f"--resume {str(folder)!r}: this run reads the a, the checkpoint's run did not"


def test_a_new_checkpoint_is_not_resumed_and_an_old_arrays_file_that_will_not_go_is_left(tmp_path, monkeypatch):
    folder = tmp_path / "ck"
    ck = Checkpoint.open(folder, None, {}, False, problem_sha256="p0")
    assert ck.resumed is False and ck.current is None and ck.stages == [] and ck.blocks == {}
    np.random.seed(3)
    state = np.random.get_state()
    ck.restore_random()  # nothing saved yet: numpy's generator is left as it is
    assert np.array_equal(np.random.get_state()[1], state[1])
    ck.save()

    def refuse(self, missing_ok=False):
        raise PermissionError(str(self))

    monkeypatch.setattr(Path, "unlink", refuse)
    ck.step({"index": 0, "kind": "probe", "x": np.ones(3)})  # the old arrays file cannot be removed
    assert len(list(folder.glob("checkpoint-*.npz"))) == 2
    assert np.array_equal(_reopen(folder, settings={}, inputs={}).current["x"], np.ones(3))


def test_an_identity_naming_arrays_is_refused_in_one_line(tmp_path):
    """The identity is written without arrays; one that names some (a crafted or damaged manifest)
    is refused as damaged, never compared (an array compared with a file name has no truth value)."""
    folder = tmp_path / "ck"
    _small_checkpoint(folder)  # its arrays file holds the stage's arrays: a0 is the stage's x, (2,)
    manifest = json.loads((folder / "checkpoint.json").read_text())
    start = f"--resume {str(folder)!r}: checkpoint.json is damaged: "
    (folder / "checkpoint.json").write_text(json.dumps(_damage(manifest, ("identity",), {"$array": "a0"})))
    assert _refusal(folder) == start + "field 'identity' is not a mapping"
    (folder / "checkpoint.json").write_text(json.dumps(_damage(manifest, ("identity", "problem"), {"$array": "a0"})))
    assert _refusal(folder, problem_file="a.toml", problem_sha256="p1") == (
        start + "the identity's problem is not a file name"
    )


def test_a_problem_file_is_identified_by_its_name_and_the_sha256_of_its_bytes(tmp_path):
    import hashlib

    f = tmp_path / "p.toml"
    f.write_bytes(b"seed = 2\n")
    ck = Checkpoint.open(tmp_path / "ck", f, {}, False)
    assert (
        ck.identity["problem"] == str(f) and ck.identity["problem_sha256"] == hashlib.sha256(f.read_bytes()).hexdigest()
    )
    assert Checkpoint.open(tmp_path / "ck", None, {}, False, problem_sha256="p").identity["problem"] is None
