import re

import numpy as np
import pytest

from exoopt.cable.layout import CableLayout, build_layout, layout_3_3, layout_n_n


def test_3_3_by_hand():
    lay = layout_3_3(200, 100, 100, 200)
    np.testing.assert_allclose(lay.base[1], [200 * np.cos(np.radians(120)), 200 * np.sin(np.radians(120)), -100])
    np.testing.assert_allclose(lay.platform[0], [50, 100 * np.sin(np.radians(60)), 200])
    assert lay.m == 6
    # each base point joins its two neighbouring platform points (60 deg either side)
    for b, p in lay.cables:
        ab = np.degrees(np.arctan2(lay.base[b, 1], lay.base[b, 0]))
        ap = np.degrees(np.arctan2(lay.platform[p, 1], lay.platform[p, 0]))
        assert abs((ap - ab + 180) % 360 - 180) == pytest.approx(60)
    js = lay.to_json()
    assert len(js) == 6 and js[0]["base"] == [200.0, 0.0, -100.0]


def test_n_n_twist():
    lay = layout_n_n(5, 300, 120, 50, 150, twist_deg=10)
    assert lay.m == 5
    a = np.degrees(np.arctan2(lay.platform[:, 1], lay.platform[:, 0]))
    np.testing.assert_allclose((a - 10 + 360) % 360, 72 * np.arange(5), atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(lay.platform[:, :2], axis=1), 120)


def test_bad_layouts():
    with pytest.raises(ValueError, match="at least four"):
        layout_n_n(3, 300, 120, 50, 150)
    with pytest.raises(ValueError, match="r2=0"):
        layout_3_3(300, 0, 50, 150)
    with pytest.raises(ValueError, match="unknown layout '7-3'"):
        build_layout("7-3", 300, 120, 50, 150)
    with pytest.raises(ValueError, match="3 cables cannot force-close"):
        CableLayout(np.zeros((3, 3)), np.ones((3, 3)), [(0, 0), (1, 1), (2, 2)])


def test_n_n_names_are_parsed_in_one_place():
    from exoopt.cable.layout import n_n_count

    assert [n_n_count(x) for x in ("3-3", "4-4", "12-12", "2-2")] == [3, 4, 12, 2]
    assert [n_n_count(x) for x in ("2-4", "4-2", "a-a", "4", "4-4-4", "-", "+4-+4", "4-04")] == [None] * 8


def test_layout_json_round_trip_and_refusals(tmp_path):
    import json

    from exoopt.cable.layout import LayoutFileError, layout_3_3, read_layout_json

    lay = layout_3_3(398.0, 103.0, 148.0, 96.0)
    f = tmp_path / "l.json"
    f.write_text(json.dumps({"base": lay.base.tolist(), "platform": lay.platform.tolist(), "cables": lay.cables}))
    back = read_layout_json(str(f))
    assert np.array_equal(back.base, lay.base) and np.array_equal(back.platform, lay.platform)
    assert tuple(back.cables) == tuple(lay.cables) and back.to_json() == lay.to_json()
    bad = {
        "[1, 2]": "must be a JSON object",
        "{": "is not valid JSON",
        '{"base": [[0, 0]], "platform": [[1, 0, 0]], "cables": [[0, 0]]}': "'base' must be a list of [x, y, z]",
        '{"base": [[1, 0, 0]], "platform": [[1, 0, 0]], "cables": [[0, true]]}': "'cables' must be a list",
        '{"base": [[1, 0, 0]], "platform": [[0, 0, 0]], "cables": [[0, 0]]}': "shoulder centre",
        '{"base": [[3000, 0, 0]], "platform": [[1, 0, 0]], "cables": [[0, 0]]}': "beyond 2000 mm",
    }
    for text, message in bad.items():
        f.write_text(text)
        with pytest.raises(LayoutFileError, match=re.escape(message)):
            read_layout_json(str(f))
    with pytest.raises(LayoutFileError, match="is a folder"):
        read_layout_json(str(tmp_path))
