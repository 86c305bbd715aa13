"""The HTML views in a real browser (headless Chromium, Playwright): each page loads with no console
error and no request to another host, its slider or hover moves the mechanism to the kinematics of
that pose (computed here with exoopt's kinematics functions, not the page's geometry), a link is
drawn red exactly where a collision margin on it fails, the cables are coloured by ``--json``'s
tensions, the ROM view's counts are ``rom --json``'s, the certified ROM's legend is ``certify --json``'s, and a
screenshot is not blank.

Skipped, with the reason, where Playwright or Chromium is missing (``apt-get install chromium``;
``pip install playwright``); CI installs both (``.ci/run``).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from exoopt.cable.layout import layout_3_3
from exoopt.cable.pose import tilt_torsion_matrix
from exoopt.cli import main
from exoopt.exo.design import Design
from exoopt.exo.kinematics import inverse_kinematics, joint_axes
from exoopt.render import humerus_from_angles
from exoopt.rotations import matrix_from_quaternion
from tests.plotting.browser import HANG_SECONDS, distinct_colours, open_view, require_browser

ROOT = Path(__file__).resolve().parents[2]
PAPER = "71.5,32.3,63.8,71.1,-25.7"
RINGS = ["--layout", "3-3", "--r1", "398", "--r2", "103", "--d1", "148", "--d2", "96"]
#: A page that takes longer than this has hung (software WebGL on a busy CI machine is slow).
LOAD_LIMIT = HANG_SECONDS
#: A screenshot with fewer distinct colours is blank (a white page with text has a few dozen).
MIN_COLOURS = 200

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


@pytest.fixture(autouse=True)
def _browser() -> None:
    require_browser()


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    rc = main(args)
    out, err = capsys.readouterr()
    assert rc == 0, err
    return out


def assert_clean(visit) -> None:
    assert not visit.console_errors, visit.console_errors
    assert not visit.foreign_requests, visit.foreign_requests
    assert visit.load_seconds < LOAD_LIMIT


def step_slider(page) -> None:
    """One step of the slider by the keyboard, as a user does it; waits until it is drawn."""
    page.focus("#exoopt-slider")
    page.keyboard.press("ArrowRight")
    page.wait_for_function("window.exoopt.frame === 1")
    page.evaluate("async () => { await window.exoopt.drawn; }")


def trace(page, index: int) -> np.ndarray:
    """The points ``(k, 3)`` of trace ``index`` as drawn (null as NaN)."""
    xyz = page.evaluate(f"() => {{ const t = window.exoopt.gd.data[{index}]; return [t.x, t.y, t.z]; }}")
    return np.array([[np.nan if v is None else v for v in c] for c in xyz], float).T


def assert_not_blank(page, path: Path) -> None:
    png = page.screenshot(path=str(path))
    assert distinct_colours(png) >= MIN_COLOURS


def assert_links_at(page, traces: dict[str, int], design: Design, R: np.ndarray, mode: int) -> None:
    """The drawn link ends are the joint axes of the IK solution at ``R`` and the cuff ``R[:, 0]``."""
    theta, ok = inverse_kinematics(design, R, mode)
    assert bool(ok)
    z0, z1, z2 = (np.asarray(v, float) for v in joint_axes(design, theta))
    ends = {"link-1": (z0, z1), "link-2": (z1, z2), "link-3": (z2, R[:, 0])}
    for name, (a, b) in ends.items():
        pts = trace(page, traces[name])
        np.testing.assert_allclose(pts[0], a, atol=2e-5, err_msg=name)
        np.testing.assert_allclose(pts[-1], b, atol=2e-5, err_msg=name)
        np.testing.assert_allclose(np.linalg.norm(pts, axis=1), 1.0, atol=1e-4, err_msg=name)  # arcs on the sphere
    hum = trace(page, traces["humerus"])
    np.testing.assert_allclose(hum[-1] / np.linalg.norm(hum[-1]), -R[:, 2], atol=2e-5)


def test_show_html_slider_moves_the_mechanism(tmp_path, capsys):
    out = tmp_path / "show.html"
    run_cli(["show", f"--design={PAPER}", "--html", str(out), "--sweep", "0,-60,40,20", "--frames", "6"], capsys)
    design = Design.from_degrees([float(v) for v in PAPER.split(",")])
    with open_view(out) as v:
        assert_clean(v)
        data = v.page.evaluate("window.exoopt.data")
        assert data["traces"].keys() >= {"link-1", "link-2", "link-3", "humerus"}
        assert_links_at(v.page, data["traces"], design, humerus_from_angles(0, -60, 20), 2)
        step_slider(v.page)
        R1 = humerus_from_angles(0, -60 + 100 / 5, 20)  # the second of 6 frames from -60 to 40 deg
        assert_links_at(v.page, data["traces"], design, R1, 2)
        theta, _ = inverse_kinematics(design, R1, 2)
        status = v.page.inner_text("#exoopt-status")
        shown = [float(x) for x in re.findall(r"θ\d (-?\d+\.\d+)°", status)]
        np.testing.assert_allclose(shown, np.degrees(theta), atol=0.006)
        assert "frame 2 of 6" in status
        assert_not_blank(v.page, tmp_path / "show.png")


def test_show_html_draws_a_link_red_where_its_collision_margin_fails(tmp_path, capsys):
    """Along a frontal-plane sweep the links come into the torso region: at each frame the drawn
    colours are red exactly where the embedded per-link failure says so, and the status names the margin."""
    from exoopt.plotting.exo_html import FAIL_COLOUR, LINK_COLOURS

    out = tmp_path / "show.html"
    run_cli(["show", f"--design={PAPER}", "--html", str(out), "--sweep", "0,20,72,0", "--frames", "3"], capsys)
    with open_view(out) as v:
        assert_clean(v)
        data = v.page.evaluate("window.exoopt.data")
        fails = data["frames"]["link_fail"]
        assert any(any(f) for f in fails) and not all(any(f) for f in fails), fails  # red at some frames only
        for k, fail in enumerate(fails):
            v.page.evaluate(f"async () => {{ await window.exoopt.show({k}); }}")
            for j, bad in enumerate(fail):
                colour = v.page.evaluate(f"window.exoopt.gd.data[{data['traces'][f'link-{j + 1}']}].line.color")
                assert colour == (FAIL_COLOUR if bad else LINK_COLOURS[j]), (k, j, colour)
            status = v.page.inner_text("#exoopt-status")
            assert ("clearance_" in status) == any(fail), status


def test_a_page_opened_from_disk_plays(tmp_path, capsys):
    """Opened as a file (no server), the page works offline; the play button steps the frames."""
    out = tmp_path / "show.html"
    run_cli(["show", f"--design={PAPER}", "--html", str(out), "--frames", "4"], capsys)
    with open_view(out, from_disk=True) as v:
        assert_clean(v)
        assert v.url.startswith("file://")
        v.page.click("#exoopt-play")
        v.page.wait_for_function("window.exoopt.frame >= 2", timeout=10_000)
        v.page.click("#exoopt-play")
        assert "play" in v.page.inner_text("#exoopt-play")


def test_show_html_of_a_recorded_task_steps_through_its_rows(tmp_path, capsys):
    rows = (ROOT / "problems" / "recorded_reaching.csv").read_text().splitlines()
    f = tmp_path / "path.csv"
    f.write_text("\n".join([rows[0], rows[1], rows[40], rows[80]]) + "\n")
    q = np.array([[float(c) for c in r.split(",")] for r in (rows[1], rows[40], rows[80])])
    out = tmp_path / "path.html"
    run_cli(["show", f"--design={PAPER}", "--mode", "2", "--html", str(out), "--path", str(f)], capsys)
    design = Design.from_degrees([float(v) for v in PAPER.split(",")])
    with open_view(out) as v:
        assert_clean(v)
        step_slider(v.page)
        R = matrix_from_quaternion(q[1] / np.linalg.norm(q[1]))
        assert_links_at(v.page, v.page.evaluate("window.exoopt.data.traces"), design, R, 2)


def _samples_file(path: Path, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    path.write_text("w,x,y,z\n" + "".join(",".join(f"{c:.15f}" for c in row) + "\n" for row in q))
    return q


def test_rom_html_counts_are_the_json_counts_and_hover_draws_the_sample(tmp_path, capsys):
    q = _samples_file(tmp_path / "q.csv", 4000, 3)
    common = ["rom", f"--design={PAPER}", "--samples", str(tmp_path / "q.csv"), "--eps", "0.2"]
    expected = json.loads(run_cli([*common, "--json"], capsys))
    out = tmp_path / "rom.html"
    run_cli([*common, "--html", str(out)], capsys)
    design = Design.from_degrees([float(v) for v in PAPER.split(",")])
    with open_view(out) as v:
        assert_clean(v)
        names = v.page.evaluate("window.exoopt.gd.data.map(function (t) { return t.name; })")
        shown = {}
        for name in names:
            m = re.fullmatch(r"(reached|unreachable|colliding|singular|other constraint) \(([\d,]+)\)", name or "")
            if m:
                shown[m.group(1)] = int(m.group(2).replace(",", ""))
        key = {"reached": "n_reached", "unreachable": "n_unreachable", "colliding": "n_collision"}
        key["singular"] = "n_singular"
        assert shown, names
        for label, k in key.items():
            assert shown.get(label, 0) == expected[k], (label, shown, expected[k])
        assert sum(shown.values()) == expected["n_human"]
        header = v.page.inner_text("#exoopt-about")
        assert f"{expected['rom_percent']:.2f} %" in header
        assert f"{expected['n_reached']:,} of {expected['n_human']:,}" in header
        # hovering a sample draws the mechanism at that sample's orientation
        reached = next(i for i, n in enumerate(names) if n and n.startswith("reached"))
        custom = v.page.evaluate(f"window.exoopt.gd.data[{reached}].customdata[3]")
        v.page.evaluate(f"async () => {{ await window.exoopt.showRow({int(custom[8])}, ''); }}")
        R = matrix_from_quaternion(q[int(custom[0])])
        assert_links_at(v.page, v.page.evaluate("window.exoopt.data.traces"), design, R, 2)
        assert_not_blank(v.page, tmp_path / "rom.png")


def _baseline_page(path: Path) -> None:
    """plotly.js and two empty 3-D scenes, timed as a view times itself: any view's cost before its own data."""
    from exoopt.plotting.html import plotlyjs_text

    path.write_text(
        f"<!DOCTYPE html><html><head><meta charset='utf-8'></head><body><div id='p' style='height:600px'></div>"
        f"<script>{plotlyjs_text()}</script><script>const timing = {{script: performance.now()}};"
        "window.exoopt = {ready: false, timing: timing};"
        "Plotly.newPlot('p', [{type: 'scatter3d', x: [0], y: [0], z: [0], scene: 'scene'},"
        "{type: 'scatter3d', x: [0], y: [0], z: [0], scene: 'scene2'}],"
        "{scene: {domain: {x: [0, 0.5]}}, scene2: {domain: {x: [0.5, 1]}}}).then(function () {"
        "timing.ready = performance.now(); window.exoopt.ready = true; });</script></body></html>",
        encoding="utf-8",
    )


def _own_seconds(path: Path) -> tuple[float, float]:
    """``(load, own)``: seconds from navigation to the view drawn, and from its script's start (plotly.js
    parsed) to drawn, each the least of two loads."""
    loads, owns = [], []
    for _ in range(2):
        with open_view(path) as v:
            assert_clean(v)
            t = v.page.evaluate("window.exoopt.timing")
            loads.append(v.load_seconds)
            owns.append((t["ready"] - t["script"]) / 1000.0)
    return min(loads), min(owns)


def test_rom_view_of_30000_samples_is_small_and_draws(tmp_path, capsys):
    """At most 10 MB, and it draws cleanly. Its time is printed, not asserted (a timed assertion fails
    on a busy machine); the target, at most 2 s beyond plotly.js and its 3-D scenes, is reported in
    benchmarks/README.md."""
    out = tmp_path / "rom30k.html"
    run_cli(["rom", f"--design={PAPER}", "--n-samples", "30000", "--html", str(out)], capsys)
    size = out.stat().st_size
    assert size <= 10_000_000, size
    _baseline_page(tmp_path / "baseline.html")
    base_load, base_own = _own_seconds(tmp_path / "baseline.html")
    load, own = _own_seconds(out)
    print(
        f"30,000-sample ROM view: {size / 1e6:.2f} MB, load {load:.2f} s, drawing {own:.2f} s "
        f"(plotly.js and two empty scenes: load {base_load:.2f} s, drawing {base_own:.2f} s)"
    )
    assert own > 0 and base_own > 0


def test_cable_html_slider_moves_the_platform(tmp_path, capsys):
    rng = np.random.default_rng(11)
    poses = np.column_stack([rng.uniform(-90, 90, 5), rng.uniform(10, 100, 5), rng.uniform(-20, 20, 5)])
    f = tmp_path / "poses.csv"
    f.write_text("phi,theta,sigma\n" + "".join(",".join(f"{c:.6f}" for c in p) + "\n" for p in poses))
    out = tmp_path / "cable.html"
    expected = json.loads(run_cli(["cable", *RINGS, "--poses", str(f), "--n", "4", "--json"], capsys))
    run_cli(["cable", *RINGS, "--poses", str(f), "--n", "4", "--html", str(out)], capsys)
    layout = layout_3_3(398, 103, 148, 96)
    with open_view(out) as v:
        assert_clean(v)
        step_slider(v.page)
        data = v.page.evaluate("window.exoopt.data")
        assert data["counts"].get("force-closed", 0) == expected["n_force_closure"]
        R = tilt_torsion_matrix(*np.radians(poses[1]))
        P, B = layout.cable_platform_points(), layout.cable_base_points()
        for i in range(layout.m):
            pts = trace(v.page, data["first"] + 3 + i)
            np.testing.assert_allclose(pts[0], B[i], atol=1e-3)
            np.testing.assert_allclose(pts[-1], R @ P[i], atol=2e-3)  # mm
        arm = trace(v.page, data["first"] + 2)[-1]
        np.testing.assert_allclose(arm / np.linalg.norm(arm), R[:, 2], atol=1e-5)
        assert_not_blank(v.page, tmp_path / "cable.png")


def test_tensions_html_shows_the_json_tensions(tmp_path, capsys):
    poses = np.array([[0.0, 30.0, 0.0], [20.0, 60.0, 5.0], [-40.0, 90.0, 0.0], [10.0, 120.0, -10.0]])
    f = tmp_path / "poses.csv"
    f.write_text("phi,theta,sigma\n" + "".join(",".join(f"{c:g}" for c in p) + "\n" for p in poses))
    common = ["tensions", *RINGS, "--poses", str(f), "--arm-mass", "2", "--tmin", "5", "--tmax", "300"]
    expected = json.loads(run_cli([*common, "--json"], capsys))["poses"]
    out = tmp_path / "tensions.html"
    run_cli([*common, "--html", str(out)], capsys)
    with open_view(out) as v:
        assert_clean(v)
        step_slider(v.page)
        status = v.page.inner_text("#exoopt-status")
        assert status.startswith("pose 2:")
        if expected[1]["tensions"] is None:
            assert "no tensions" in status
        else:
            shown = [float(x) for x in re.findall(r"t\d+ (\d+\.\d) N", status)]
            np.testing.assert_allclose(shown, expected[1]["tensions"], atol=0.051)
            slack = [math.isclose(t, 5.0, abs_tol=1e-5) for t in expected[1]["tensions"]]
            dashes = v.page.evaluate(
                "window.exoopt.gd.data.slice(window.exoopt.data.first + 3,"
                " window.exoopt.data.first + 3 + window.exoopt.data.m).map(function (t) { return t.line.dash; })"
            )
            assert dashes == ["dash" if s else "solid" for s in slack]
            # coloured by tension: the run's lower bound at the scale's foot, the largest tension drawn at its top
            from plotly.colors import sample_colorscale

            top = max(max(p["tensions"]) for p in expected if p["tensions"] is not None)
            colours = v.page.evaluate(
                "window.exoopt.gd.data.slice(window.exoopt.data.first + 3,"
                " window.exoopt.data.first + 3 + window.exoopt.data.m).map(function (t) { return t.line.color; })"
            )
            assert colours == sample_colorscale("Plasma", [(t - 5.0) / (top - 5.0) for t in expected[1]["tensions"]])
            assert len(set(colours)) > 1
        assert_not_blank(v.page, tmp_path / "tensions.png")


def test_certify_html_legend_is_the_json_and_hover_names_the_cell(tmp_path, capsys):
    """The certified ROM's page: no console error, no request elsewhere, the legend's cell counts and
    shares of SO(3) are ``certify --json``'s, hovering a cell states its class and bounds, and it draws."""
    out = tmp_path / "certify.html"
    expected = json.loads(
        run_cli(["certify", "--time", "2", "--n-samples", "3000", "--html", str(out), "--json"], capsys)
    )
    with open_view(out) as v:
        assert_clean(v)
        names = v.page.evaluate("window.exoopt.gd.data.map(function (t) { return t.name; })")
        shown = {}
        for name in names:
            m = re.fullmatch(
                r"(reached|unreached|undecided) \(([\d,]+) cells, ([\d.]+) % of SO\(3\)(; [\d,]+ drawn)?\)", name or ""
            )
            if m:
                shown[m.group(1)] = (int(m.group(2).replace(",", "")), float(m.group(3)))
        assert set(shown) == {"reached", "unreached", "undecided"}, names
        for label, (n, share) in shown.items():
            assert n == expected["n_cells_by_class"][label]
            assert share == pytest.approx(100 * expected["volumes"][label], abs=6e-4)
        assert not any(n and n.startswith("not_human") for n in names)
        header = v.page.inner_text("#exoopt-about")
        assert f"[{expected['rom_lower']:.2f}, {expected['rom_upper']:.2f}] %" in header
        assert f"not_human {100 * expected['volumes']['not_human']:.3f} %" in header
        # hovering a reached cell states its class and bounds in the status line
        k = next(i for i, n in enumerate(names) if n and n.startswith("reached"))
        n_points = v.page.evaluate(f"window.exoopt.gd.data[{k}].x.length")
        v.page.evaluate(f"() => window.exoopt.gd.emit('plotly_hover', {{points: [{{data: window.exoopt.gd.data[{k}],"
                        f" customdata: window.exoopt.gd.data[{k}].customdata[{n_points // 2}]}}]}})")  # fmt: skip
        c = v.page.evaluate(f"window.exoopt.gd.data[{k}].customdata[{n_points // 2}]")
        status = v.page.inner_text("#exoopt-status")
        assert status.startswith(f"reached cell {int(c[0])}: phi_a ["), status
        shown = [float(x) for x in re.findall(r"\[(-?[\d.]+)°, (-?[\d.]+)°\]", status)[0]]
        np.testing.assert_allclose(shown, [c[1], c[2]], atol=6e-4)  # the bounds to 3 decimals (JavaScript rounds)
        assert_not_blank(v.page, tmp_path / "certify.png")
