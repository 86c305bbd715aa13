import json

import pytest

from exoopt.fileio import atomic_write, dumps_json


def test_atomic_write_complete_or_absent(tmp_path):
    target = tmp_path / "out.csv"
    with atomic_write(target) as fh:
        fh.write("a,b\n1,2\n")
    assert target.read_text() == "a,b\n1,2\n"
    with pytest.raises(RuntimeError), atomic_write(target) as fh:
        fh.write("half")
        raise RuntimeError("interrupted")
    assert target.read_text() == "a,b\n1,2\n"  # the old file is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]  # no temporary left


def test_dumps_json_nulls_undefined_numbers():
    text = dumps_json({"rom": float("nan"), "x": [1.0, float("inf")], "ok": 2})
    assert json.loads(text) == {"rom": None, "x": [1.0, None], "ok": 2}
