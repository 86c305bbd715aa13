"""The HTML views' pages and data, without a browser: self-contained pages, the data they embed
checked against independent derivations (SVD of the Jacobian, joint axes of the inverse kinematics,
angles to the collision regions), decimation that never touches the counts, a missing plotly named."""

from __future__ import annotations

import json
import math
import re
import sys

import numpy as np
import pytest

from exoopt.cable.layout import layout_3_3
from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import Design
from exoopt.exo.kinematics import inverse_kinematics, joint_axes
from exoopt.render import humerus_from_angles
from exoopt.rotations import matrix_from_quaternion

pytest.importorskip("plotly", reason="the HTML views need plotly: pip install 'exoopt[html]'")

from exoopt.plotting import html as pages
from exoopt.plotting.cable_html import cable_page
from exoopt.plotting.exo_html import exo_path_page, frames_data, path_geometry

PAPER = Design.from_degrees([71.5, 32.3, 63.8, 71.1, -25.7])
#: A script or stylesheet loaded from another host (as the docs' self-contained check reads pages).
REMOTE = re.compile(r"<(?:script[^>]+src|link[^>]+href|img[^>]+src|iframe[^>]+src)=\"(?:https?:)?//[^\"]+\"")


def embedded(text: str) -> dict:
    m = re.search(r'<script type="application/json" id="exoopt-data">(.*?)</script>', text, re.S)
    assert m
    return json.loads(m.group(1))


def random_orientations(n: int, seed: int) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return matrix_from_quaternion(q / np.linalg.norm(q, axis=1, keepdims=True))


def small_page(data: dict) -> str:
    go = pages.require_plotly().graph_objects
    return pages.page("t", ["a </script> line"], go.Figure([go.Scatter3d(x=[0], y=[0], z=[0])]), data, "")


def test_page_is_self_contained_and_embeds_its_data():
    data = {"text": "</script><script>alert(1)</script>", "v": [1.5, None]}
    text = small_page(data)
    assert not REMOTE.findall(text)
    assert text.count(f'<script id="{pages.PLOTLYJS_ID}">') == 1
    assert len(text) > 1_000_000  # plotly.js inline
    assert embedded(text) == data  # "</" escaped: the data cannot end its script
    assert "a &lt;/script&gt; line" in text
    from exoopt import __version__

    assert f"drawn by exoopt {__version__}" in text


def test_plotlyjs_can_be_served_once_for_a_site():
    text = pages.externalise_plotlyjs(small_page({}), "plotly.min.js")
    assert f'<script id="{pages.PLOTLYJS_ID}" src="plotly.min.js"></script>' in text
    assert len(text) < 50_000
    assert embedded(text) == {}


def test_rounded_gives_json_null_for_nan():
    assert pages.rounded([[1.234567, math.nan], [math.inf, -2.0]], 2) == [[1.23, None], [None, -2.0]]
    assert pages.rounded(np.array([0.1234567]), 3) == [0.123]


def test_path_geometry_is_the_inverse_kinematics():
    R = random_orientations(300, 5)
    g = path_geometry(PAPER, R, 2, 0.1, CollisionModel())
    theta, ok = inverse_kinematics(PAPER, R, 2)
    assert np.array_equal(g["reachable"], ok)
    assert 0 < ok.sum() < len(R)
    z0, z1, z2 = (np.asarray(v, float) for v in joint_axes(PAPER, theta))
    np.testing.assert_allclose(g["z1"][ok], z1[ok], atol=1e-9)
    np.testing.assert_allclose(g["z2"][ok], z2[ok], atol=1e-9)
    np.testing.assert_allclose(g["z0"], np.broadcast_to(z0, g["z0"].shape), atol=1e-12)
    assert np.all(np.isnan(g["z1"][~ok])) and np.all(np.isnan(g["theta_deg"][~ok]))
    np.testing.assert_allclose(g["theta_deg"][ok], np.degrees(theta[ok]), atol=1e-9)
    J = np.stack([z0[ok], z1[ok], z2[ok]], -1)
    np.testing.assert_allclose(g["sigma_min"][ok], np.linalg.svd(J, compute_uv=False)[:, -1], atol=1e-9)


def test_links_are_red_where_a_collision_margin_on_them_fails():
    R = np.stack([humerus_from_angles(az, el, 0.0) for az in (0, 60, 120, 200) for el in (-60, -20, 20)])
    col = CollisionModel(arm_radius_deg=70.0)
    g = path_geometry(PAPER, R, 2, 0.0, col)
    f = frames_data(g)

    def bad(p: np.ndarray) -> np.ndarray:  # inside the arm cap or the torso band, by plain angles
        arm = np.degrees(np.arccos(np.clip(np.sum(p * g["elbow"], 1), -1, 1))) < col.arm_radius_deg
        a, b = np.array(col.torso_a), np.array(col.torso_b)
        t = np.linspace(0, 1, 20001)[:, None]
        ang = math.acos(float(a @ b))
        arc = (np.sin((1 - t) * ang) * a + np.sin(t * ang) * b) / math.sin(ang)
        d = np.degrees(np.arccos(np.clip(p @ arc.T, -1, 1))).min(axis=1)
        return arm | (d < col.torso_radius_deg)

    ok = g["reachable"]
    z0, z1, z2 = g["z0"], g["z1"], g["z2"]
    mid = lambda u, v: (u + v) / np.linalg.norm(u + v, axis=1, keepdims=True)  # noqa: E731
    expected = np.stack([bad(z0) | bad(mid(z0, z1)) | bad(z1), bad(z1) | bad(mid(z1, z2)) | bad(z2), bad(z2)], 1)
    got = np.array(f["link_fail"])
    assert np.any(got[ok]) and not np.all(got[ok])
    assert np.array_equal(got[ok], expected[ok])
    assert not np.any(got[~ok])  # no links at an unreachable pose


def test_path_page_states_design_options_and_frames():
    R = np.stack([humerus_from_angles(90, el, 0) for el in (-40, 0, 40)])
    text, data = exo_path_page(PAPER, R, 2, 0.0, CollisionModel(), "three poses", ["a", "b", "c"], "model: x")
    assert "design a0x 71.5°, a0y 32.3°, a1 63.8°, a2 71.1°, a3 -25.7°; mode 2" in text
    assert "model: x" in text and "three poses (3 frames)" in text
    assert embedded(text)["status"] == data["status"] and len(data["status"]) == 3
    assert len(data["frames"]["axes"]) == 3


def test_rom_page_decimates_the_drawn_points_never_the_counts(monkeypatch):
    from exoopt.exo.evaluate import RomModel
    from exoopt.exo.samples import SampleSet
    from exoopt.plotting import rom_html

    q = np.random.default_rng(2).normal(size=(6000, 4))
    samples = SampleSet.from_quaternions(q)
    model = RomModel(samples, 2, 0.0)
    res, ps = model.evaluate(PAPER), model.per_sample(PAPER)
    monkeypatch.setattr(rom_html, "MAX_DRAWN_REACHED", 50)
    monkeypatch.setattr(rom_html, "MAX_DRAWN_FAILING", 20)
    text, data = rom_html.rom_page(samples, ps, res, PAPER, model.collision, "opts", model.constraint_set)
    n_fail = res.n_unreachable + res.n_collision
    assert res.n_unreachable > 0 and res.n_collision > 20
    assert data["drawn"]["reached"] == 50
    # the 20 failing ones shared by the counts, each outcome at least one
    assert data["drawn"]["colliding"] == max(1, int(20 * res.n_collision / n_fail))
    assert data["drawn"]["unreachable"] == max(1, int(20 * res.n_unreachable / n_fail))
    assert data["result"]["n_reached"] == res.n_reached > 50
    assert f"reached ({res.n_reached:,}; 50 drawn)" in text
    assert len(data["frames"]["axes"]) == sum(data["drawn"].values())
    # the same seed draws the same points
    again = rom_html.rom_page(samples, ps, res, PAPER, model.collision, "opts", model.constraint_set)[1]
    assert again["frames"] == data["frames"]


def figure(text: str) -> dict:
    """The plotly figure a page draws (its data and layout, as embedded)."""
    m = re.search(r"const FIG = (\{.*?\});\n  const gd", text, re.S)
    assert m
    return json.loads(m.group(1))


def test_rom_hover_is_the_samples_angles_margins_and_per_sample_sigma():
    """Each drawn sample's hover: humerus angles that rebuild its orientation, the model's own margins
    (`RomModel.margins()`) and the per-sample sigma_min (``rom --per-sample``'s column)."""
    from exoopt.exo.evaluate import RomModel
    from exoopt.exo.samples import SampleSet
    from exoopt.human.rom import humerus_angles, humerus_matrix, joint_limit_margins
    from exoopt.plotting import rom_html

    samples = SampleSet.from_quaternions(np.random.default_rng(8).normal(size=(3000, 4)))
    model = RomModel(samples, 2, 0.0)
    res, ps = model.evaluate(PAPER), model.per_sample(PAPER)
    text, _ = rom_html.rom_page(samples, ps, res, PAPER, model.collision, "opts", model.constraint_set)
    margins = {k: np.degrees(v) for k, v in model.margins(PAPER.as_array()).items()}
    active = {int(i): k for k, i in enumerate(np.flatnonzero(samples.active))}
    labels = {label: c for c, (_col, _m, _s, label) in rom_html.OUTCOMES.items()}
    seen = 0
    for t in figure(text)["data"]:
        if "customdata" not in t:
            continue
        label = t["name"].split(" (")[0]
        c = np.array(t["customdata"], float)
        i = c[:, 0].astype(int)
        assert np.all(ps.code[i] == labels[label]), label  # drawn under its own outcome
        k = np.array([active[j] for j in i])
        R = humerus_matrix(*np.radians(c[:, 1:4]).T)
        np.testing.assert_allclose(R, samples.R[i], atol=1e-4, err_msg=label)
        # of the two angle sets of an orientation, the one within the joint limits of Table 1
        a1, a2 = humerus_angles(samples.R[i])
        within = [np.all(np.stack(joint_limit_margins(*a)) >= 0.0, axis=0) for a in (a1, a2)]
        shown = np.all(np.stack(joint_limit_margins(*np.radians(c[:, 1:4]).T)) >= -1e-4, axis=0)
        assert np.any(within[0] | within[1]) and np.all(shown[within[0] | within[1]]), label
        np.testing.assert_allclose(c[:, 4], margins["reach"][k], atol=6e-4, err_msg=label)
        if labels[label] != 1:  # beyond reach the clearances are undefined
            arm = np.min([v[k] for n, v in margins.items() if n.startswith("arm_clearance_")], axis=0)
            torso = np.min([v[k] for n, v in margins.items() if n.startswith("torso_clearance_")], axis=0)
            np.testing.assert_allclose(c[:, 5], arm, atol=6e-4, err_msg=label)
            np.testing.assert_allclose(c[:, 6], torso, atol=6e-4, err_msg=label)
        np.testing.assert_allclose(c[:, 7], ps.sigma_min[i], atol=6e-4, err_msg=label)
        seen += len(i)
    assert seen == res.n_human > 0


def test_cable_page_keeps_every_count():
    from exoopt.plotting import cable_html

    rng = np.random.default_rng(4)
    n = 2 * cable_html.MAX_DRAWN_POSES + 100
    poses = np.column_stack([rng.uniform(-180, 180, n), rng.uniform(0, 140, n), rng.uniform(-90, 90, n)])
    fc = rng.random(n) < 0.7
    text, data = cable_page(layout_3_3(398, 103, 148, 96), poses, fc, np.where(fc, 0.5, 0.0), "t", ["a"], False)
    assert data["counts"] == {"force-closed": int(fc.sum()), "not force-closed": int((~fc).sum())}
    assert len(data["R"]) == cable_html.MAX_DRAWN_POSES + min(int((~fc).sum()), cable_html.MAX_DRAWN_POSES)
    assert f"force-closed ({int(fc.sum()):,}; {cable_html.MAX_DRAWN_POSES:,} drawn)" in text


def test_missing_plotly_is_named(monkeypatch):
    monkeypatch.setitem(sys.modules, "plotly", None)
    with pytest.raises(pages.PlotlyMissingError, match=r"pip install 'exoopt\[html\]'"):
        pages.require_plotly()


def test_a_missing_browser_skips_locally_and_fails_under_ci(monkeypatch):
    from tests.plotting import browser

    monkeypatch.setattr(browser, "chromium_path", lambda: None)
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="apt-get install chromium"):
        browser.require_browser()
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI must run the browser tests: no Chromium"):
        browser.require_browser()
    monkeypatch.setitem(sys.modules, "playwright", None)
    with pytest.raises(pytest.fail.Exception, match="pip install playwright"):
        browser.require_browser()


@pytest.fixture(scope="module")
def certified():
    """A short paving of the paper's design (the humerus-angle chart) and the figures ``certify --json`` gives."""
    from exoopt.exo.certify import STATUS_NAMES, RomCertifier, certify_rom
    from exoopt.exo.evaluate import RomModel
    from exoopt.exo.samples import SampleSet

    model = RomModel(SampleSet.from_quaternions(np.random.default_rng(3).normal(size=(2000, 4))), 2, 0.0)
    cert = RomCertifier(model)
    res = certify_rom(cert, PAPER.as_array(), time_limit=60.0, max_cells=12_000, batch=1000)
    pv = res.paving
    est = model.evaluate(PAPER)
    out = {
        "mode": 2, "eps": 0.0, "clearance_deg": 0.0, "task": "full", "tolerance_deg": 0.0, "form": cert.form,
        "rom_lower": res.rom_lower, "rom_upper": res.rom_upper, "rom_samples": est.rom_percent,
        "n_human_samples": est.n_human, "volumes": res.class_volumes(), "n_cells": pv.n_cells,
        "n_cells_by_class": {s: int(np.count_nonzero(pv.status == k)) for k, s in enumerate(STATUS_NAMES)},
        "rounds": pv.rounds, "stopped": pv.stopped, "seconds": pv.seconds,
    }  # fmt: skip
    return res, cert.chart, out


def test_certify_page_embeds_the_pavings_own_cells(certified):
    """Each drawn cell is a row of the paving: its class, its bounds (degrees) and volume on hover, drawn at
    the elbow direction of its centre; the counts and volumes of every class are the paving's."""
    from exoopt.plotting import certify_html

    res, chart, out = certified
    pv = res.paving
    text, data = certify_html.certify_page(res, chart, out, PAPER, CollisionModel(), "opts")
    assert embedded(text) == data and data["result"] == out
    assert not REMOTE.findall(text)
    vols = res.class_volumes()
    codes = {label: k for k, (_c, label, _r) in certify_html.CLASSES.items()}
    assert set(data["classes"]) == {"reached", "unreached", "undecided"}
    for label, c in data["classes"].items():
        assert c["count"] == int(np.count_nonzero(pv.status == codes[label])) == out["n_cells_by_class"][label]
        assert c["volume"] == vols[label] == out["volumes"][label]
        assert c["drawn"] == len(c["cells"]) == c["count"]  # a short paving: every cell drawn
        assert np.all(pv.status[c["cells"]] == codes[label])
    assert data["not_drawn"]["not_human"] == {
        "count": out["n_cells_by_class"]["not_human"],
        "volume": vols["not_human"],
    }
    seen = 0
    for t in figure(text)["data"]:
        if "customdata" not in t:
            continue
        label = t["name"].split(" (")[0]
        assert label != "not_human"
        c = np.array(t["customdata"], float)
        i = c[:, 0].astype(int)
        assert i.tolist() == data["classes"][label]["cells"]
        assert np.all(pv.status[i] == codes[label])
        np.testing.assert_allclose(c[:, 1:7:2], np.degrees(pv.lo[i]), atol=6e-5)
        np.testing.assert_allclose(c[:, 2:7:2], np.degrees(pv.hi[i]), atol=6e-5)
        np.testing.assert_allclose(c[:, 7], 100 * pv.volume[i], rtol=6e-4)
        R = chart.matrices((pv.lo[i] + pv.hi[i]) / 2)
        e = np.array([t["x"], t["y"], t["z"]], float).T
        np.testing.assert_allclose(e / np.linalg.norm(e, axis=1, keepdims=True), -R[:, :, 2], atol=2e-4)
        n = out["n_cells_by_class"][label]
        assert t["name"] == f"{label} ({n:,} cells, {100 * vols[label]:.3f} % of SO(3))"
        seen += len(i)
    assert seen == sum(out["n_cells_by_class"][s] for s in ("reached", "unreached", "undecided")) > 0
    assert f"certified ROM in [{out['rom_lower']:.2f}, {out['rom_upper']:.2f}] %" in text
    assert f"samples: {out['rom_samples']:.2f} %" in text


def test_certify_page_decimates_the_drawn_cells_never_the_counts(certified, monkeypatch):
    from exoopt.plotting import certify_html

    res, chart, out = certified
    pv = res.paving
    monkeypatch.setattr(certify_html, "MAX_DRAWN", 40)
    text, data = certify_html.certify_page(res, chart, out, PAPER, CollisionModel(), "opts")
    codes = {label: k for k, (_c, label, _r) in certify_html.CLASSES.items()}
    for label, c in data["classes"].items():
        n = int(np.count_nonzero(pv.status == codes[label]))
        assert c["count"] == n and c["drawn"] == min(n, 40) == len(set(c["cells"]))
        assert c["volume"] == res.class_volumes()[label]
        assert np.all(pv.status[c["cells"]] == codes[label])
        if n > 40:
            assert f"{label} ({n:,} cells, {100 * c['volume']:.3f} % of SO(3); 40 drawn)" in text
    assert sum(c["count"] > 40 for c in data["classes"].values()) >= 2
    # the same seed draws the same cells; another seed others
    assert certify_html.certify_page(res, chart, out, PAPER, CollisionModel(), "opts")[1] == data
    other = certify_html.certify_page(res, chart, out, PAPER, CollisionModel(), "opts", seed=1)[1]
    assert other["classes"]["reached"]["cells"] != data["classes"]["reached"]["cells"]
