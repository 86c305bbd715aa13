"""``--html`` of ``show``, ``rom``, ``cable``, ``tensions`` and ``certify``: the page is written from the run's own
numbers, and bad input is one line, exit status 2, no file written (the browser tests are in
``tests/plotting/test_views_in_browser.py``)."""

from __future__ import annotations

import csv
import html
import json
import math
import re
import sys

import pytest

from tests.cli.helpers import run, write

pytest.importorskip("plotly", reason="the HTML views need plotly: pip install 'exoopt[html]'")

PAPER = "71.5,32.3,63.8,71.1,-25.7"
RINGS = ["--layout", "3-3", "--r1", "398", "--r2", "103", "--d1", "148", "--d2", "96"]


def embedded(path) -> dict:
    m = re.search(r'<script type="application/json" id="exoopt-data">(.*?)</script>', path.read_text(), re.S)
    assert m
    return json.loads(m.group(1))


def test_show_html_writes_one_frame_per_sweep_step(tmp_path, capsys):
    out = tmp_path / "s.html"
    rc, so, se = run(["show", f"--design={PAPER}", "--html", str(out), "--frames", "7"], capsys)
    assert rc == 0, se
    data = embedded(out)
    assert len(data["labels"]) == 7 and data["labels"][0] == "elevation -80°" and data["labels"][-1] == "elevation 80°"
    assert f"7 frames, reachable at {sum(data['reachable'])} in mode 2; wrote {out}" in so
    assert data["design_deg"] == {"a0x": 71.5, "a0y": 32.3, "a1": 63.8, "a2": 71.1, "a3": -25.7}


def test_show_writes_the_png_and_the_page_together(tmp_path, capsys):
    png, page = tmp_path / "a.png", tmp_path / "a.html"
    rc, _so, se = run(["show", f"--design={PAPER}", "--out", str(png), "--html", str(page)], capsys)
    assert rc == 0, se
    assert png.read_bytes().startswith(b"\x89PNG") and page.stat().st_size > 1_000_000


def test_rom_html_embeds_the_json_result(tmp_path, capsys):
    q = tmp_path / "q.csv"
    write(q, "w,x,y,z\n" + "\n".join(f"{c},{s},0.1,0" for c, s in ((1, 0), (0.8, 0.6), (0.6, 0.8), (0, 1))) + "\n")
    out = tmp_path / "r.html"
    rc, so, se = run(["rom", f"--design={PAPER}", "--samples", str(q), "--json", "--html", str(out)], capsys)
    assert rc == 0, se
    assert embedded(out)["result"] == json.loads(so)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["show", f"--design={PAPER}", "--html", "{dir}/x.txt"], "must name a .html file"),
        (["show", f"--design={PAPER}", "--html", "{dir}"], "is a directory"),
        (["show", f"--design={PAPER}", "--html", "{dir}/no/x.html"], "does not exist"),
        (["show", *RINGS, "--html", "{dir}/x.html"], "exoopt cable --html"),
        (["show", f"--design={PAPER}"], "give --out"),
        (["show", f"--design={PAPER}", "--out", "{dir}/x.png", "--frames", "4"], "--frames is ignored without --html"),
        (["show", f"--design={PAPER}", "--html", "{dir}/x.html", "--sweep", "0,10,-10,0"], "lowest elevation 10"),
        (["show", f"--design={PAPER}", "--html", "{dir}/x.html", "--sweep", "0,-95,10,0"], "elevation -95"),
        (["show", f"--design={PAPER}", "--html", "{dir}/x.html", "--sweep", "0,1,2"], "--sweep needs 4"),
        (["show", f"--design={PAPER}", "--html", "{dir}/x.html", "--frames", "1"], "--frames 1 must be at least 2"),
        (["show", f"--design={PAPER}", "--html", "{dir}/x.html", "--path", "{dir}/none.csv"], "none.csv"),
        (["show", f"--design={PAPER}", "--html", "{dir}/x.html", "--pose", "0,0,0"], "--pose is ignored"),
        (["show", f"--design={PAPER}", "--out", "-", "--html", "-"], "cannot both be standard output"),
        (["rom", "--designs", "{dir}/d.csv", "--html", "{dir}/x.html"], "take one --design"),
        (["rom", "--html", "{dir}/x.png"], "must name a .html file"),
        (["rom", "--html", "-", "--plot", "-"], "standard output"),
        (["cable", *RINGS, "--html", "{dir}/x.htm.png"], "must name a .html file"),
        (["tensions", *RINGS, "--poses", "{dir}/p.csv", "--arm-mass", "2", "--html", "{dir}"], "is a directory"),
        (["certify", "--time", "1", "--html", "{dir}/x.png"], "must name a .html file"),
        (["certify", "--time", "1", "--html", "{dir}"], "is a directory"),
        (["certify", "--time", "1", "--html", "{dir}/no/x.html"], "does not exist"),
        (["certify", "--time", "1", "--html", "-", "--cells", "-"], "standard output"),
        (["certify", "--time", "1", "--html", "{dir}/d.csv"], "must name a .html file"),
    ],
)
def test_bad_html_options_are_one_line_and_write_nothing(tmp_path, capsys, args, needle):
    write(tmp_path / "d.csv", "a0x,a0y,a1,a2,a3\n71.5,32.3,63.8,71.1,-25.7\n")
    write(tmp_path / "p.csv", "phi,theta,sigma\n0,30,0\n")
    before = sorted(p.name for p in tmp_path.iterdir())
    rc, _so, se = run([a.replace("{dir}", str(tmp_path)) for a in args], capsys)
    assert rc == 2
    assert se.count("\n") == 1 and se.startswith("exoopt: error: ") and needle in se, se
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_an_input_is_never_overwritten_by_the_page(tmp_path, capsys):
    f = write(tmp_path / "path.html", "w,x,y,z\n1,0,0,0\n")
    rc, _so, se = run(["show", f"--design={PAPER}", "--path", f, "--html", f], capsys)
    assert rc == 2 and "would destroy an input" in se
    assert (tmp_path / "path.html").read_text() == "w,x,y,z\n1,0,0,0\n"


def test_without_plotly_html_is_one_line_and_the_rest_works(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "plotly", None)
    out = tmp_path / "r.html"
    rc, _so, se = run(["show", f"--design={PAPER}", "--html", str(out)], capsys)
    assert rc == 2 and se.count("\n") == 1 and "pip install 'exoopt[html]'" in se, se
    assert not out.exists()
    rc, _so, se = run(["show", f"--design={PAPER}", "--out", str(tmp_path / "a.png")], capsys)
    assert rc == 0, se


def figure(path) -> dict:
    """The plotly figure the page draws (data and layout, as embedded)."""
    m = re.search(r"const FIG = (\{.*?\});\n  const gd", path.read_text(), re.S)
    assert m
    return json.loads(m.group(1))


def about(path) -> str:
    """The page's header lines, one a line."""
    m = re.search(r'<div id="exoopt-about">(.*?)</div>', path.read_text(), re.S)
    assert m
    return html.unescape(re.sub(r"</p><p>", "\n", m.group(1)).replace("<p>", "").replace("</p>", ""))


def test_cable_html_cloud_is_the_per_pose_file(tmp_path, capsys):
    """The cloud's classes, hover poses and SCI are the ``--per-pose`` rows; its counts ``--json``'s."""
    poses = write(tmp_path / "p.csv", "phi,theta,sigma\n" + "".join(f"{p},{t},{s}\n" for p, t, s in
                  ((0, 0, 0), (0, 30, 0), (45, 60, 10), (90, 90, -20), (180, 120, 0), (-90, 150, 30))))  # fmt: skip
    common = ["cable", *RINGS, "--poses", poses, "--n", "4"]
    rc, so, se = run(
        [*common, "--json", "--per-pose", str(tmp_path / "pp.csv"), "--html", str(tmp_path / "c.html")], capsys
    )
    assert rc == 0, se
    expected = json.loads(so)
    rows = list(csv.DictReader((tmp_path / "pp.csv").open()))
    counts = embedded(tmp_path / "c.html")["counts"]
    assert counts.get("force-closed", 0) == expected["n_force_closure"] == sum(int(r["force_closure"]) for r in rows)
    assert counts.get("not force-closed", 0) == len(rows) - expected["n_force_closure"]
    seen = set()
    for t in figure(tmp_path / "c.html")["data"]:
        if "customdata" not in t or not t.get("name", "").startswith(("force-closed", "not force-closed")):
            continue
        closed = t["name"].startswith("force-closed")
        for pose, phi, theta, sigma, sci, _k in t["customdata"]:
            r = rows[int(pose) - 1]
            assert int(r["force_closure"]) == closed
            assert [phi, theta, sigma] == pytest.approx(
                [float(r["phi"]), float(r["theta"]), float(r["sigma"])], abs=1e-4
            )
            assert sci == pytest.approx(float(r["sci"]), abs=6e-5)
            seen.add(int(pose))
    assert seen == set(range(1, len(rows) + 1))


def test_tensions_html_embeds_the_json_tensions(tmp_path, capsys):
    poses = write(tmp_path / "p.csv", "phi,theta,sigma\n0,0,0\n0,30,0\n0,60,0\n0,90,0\n")
    common = ["tensions", *RINGS, "--poses", poses, "--arm-mass", "2", "--tmin", "5", "--tmax", "300"]
    rc, so, se = run([*common, "--json", "--html", str(tmp_path / "t.html")], capsys)
    assert rc == 0, se
    expected = json.loads(so)
    data = embedded(tmp_path / "t.html")
    assert data["counts"].get("feasible", 0) == expected["n_feasible"]
    assert len(data["tensions"]) == len(expected["poses"]) == 4
    for shown, pose in zip(data["tensions"], expected["poses"], strict=True):
        if pose["tensions"] is None:
            assert shown == [None] * len(shown)
        else:
            assert shown == pytest.approx(pose["tensions"], abs=1e-6)


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["show", "--design=60,30,70,80,-20", "--frames", "3"], ["a0x 60°, a0y 30°, a1 70°, a2 80°, a3 -20°; mode 2",
                                                               "upper-arm cap", "torso band", "(3 frames)"]),
        (["rom", "--design=60,30,70,80,-20", "--n-samples", "500", "--eps", "0.05", "--arm-radius", "40"],
         ["a0x 60°, a0y 30°, a1 70°, a2 80°, a3 -20°; mode 2, ε 0.05", "500 rotations", "arm radius 40"]),
        (["cable", *RINGS, "--n", "4"], ["r1 398.0, r2 103.0, d1 148.0, d2 96.0 mm", "(n = 4"]),
        (["tensions", *RINGS, "--poses", "{dir}/p.csv", "--arm-mass", "2", "--tmin", "5", "--tmax", "300"],
         ["r1 398.0, r2 103.0, d1 148.0, d2 96.0 mm", "within 5-300 N", "arm 2 kg"]),
        (["certify", "--design=60,30,70,80,-20", "--time", "1", "--n-samples", "500", "--eps", "0.05",
          "--tolerance", "0.5", "--arm-radius", "40"],
         ["a0x 60°, a0y 30°, a1 70°, a2 80°, a3 -20° (every design within ±0.5°); mode 2, ε 0.05",
          "chart humerus-angles, natural interval form", "500 rotations", "arm radius 40"]),
    ],
)  # fmt: skip
def test_each_page_states_its_design_options_and_version(tmp_path, capsys, args, needles):
    from exoopt import __version__

    write(tmp_path / "p.csv", "phi,theta,sigma\n0,30,0\n")
    out = tmp_path / "v.html"
    rc, _so, se = run([a.replace("{dir}", str(tmp_path)) for a in args] + ["--html", str(out)], capsys)
    assert rc == 0, se
    text = about(out)
    for needle in [*needles, f"drawn by exoopt {__version__}"]:
        assert needle in text, (needle, text)


def test_certify_html_embeds_the_json_figures_and_the_cells_file(tmp_path, capsys):
    """The page's figures are ``--json``'s, and every drawn cell is a row of ``--cells``: its class, its
    bounds (degrees on the page, radians in the file)."""
    out, cells = tmp_path / "c.html", tmp_path / "cells.csv"
    args = ["certify", "--time", "2", "--n-samples", "3000", "--html", str(out), "--cells", str(cells), "--json"]
    rc, so, se = run(args, capsys)
    assert rc == 0, se
    expected = json.loads(so)
    data = embedded(out)
    assert data["view"] == "certify" and data["result"] == expected
    rows = list(csv.DictReader(cells.open()))
    assert len(rows) == expected["n_cells"]
    names = ("phi_a", "phi_f", "phi_r")
    assert data["chart"] == {"name": "humerus-angles", "coordinates": list(names)}
    for label, c in data["classes"].items():
        assert c["count"] == expected["n_cells_by_class"][label] > 0
        assert c["volume"] == expected["volumes"][label]
        assert 0 < c["drawn"] <= min(c["count"], 10_000)
        assert {rows[i]["status"] for i in c["cells"]} == {label}
    assert data["not_drawn"]["not_human"]["count"] == expected["n_cells_by_class"]["not_human"]
    seen = 0
    for t in figure(out)["data"]:
        if "customdata" not in t:
            continue
        label, n = t["name"].split(" (")[0], expected["n_cells_by_class"][t["name"].split(" (")[0]]
        assert t["name"].startswith(f"{label} ({n:,} cells, {100 * expected['volumes'][label]:.3f} % of SO(3)")
        for row in t["customdata"]:
            r = rows[int(row[0])]
            assert r["status"] == label
            bounds = [math.degrees(float(r[f"{n}_{e}"])) for n in names for e in ("lo", "hi")]
            assert row[1:7] == pytest.approx(bounds, abs=6e-5)
            seen += 1
    assert seen == sum(c["drawn"] for c in data["classes"].values())
    text = about(out)
    assert f"certified ROM in [{expected['rom_lower']:.2f}, {expected['rom_upper']:.2f}] %" in text
    assert f"samples: {expected['rom_samples']:.2f} %" in text
    for s, v in expected["volumes"].items():
        assert f"{s} {100 * v:.3f} % ({expected['n_cells_by_class'][s]:,} cells)" in text
