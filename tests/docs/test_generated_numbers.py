"""The figures of docs/optimisation.md (tables and prose) come from docs/optimisation-results.json."""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def tables():
    spec = importlib.util.spec_from_file_location("optimisation_tables", ROOT / "scripts" / "optimisation_tables.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["optimisation_tables"] = module
    spec.loader.exec_module(module)
    return module


def _row(stem, best, validation, ga, de, pymoo_ga, reference, published, de_evals=50_100):
    run = {"best": best, "validation": validation, "n_evaluations": 50_070, "seconds": 1.0}
    return {
        "problem": f"problems/seed000_{stem}.toml",
        "exoopt": run,
        "exoopt_ga": {"best": ga, "validation": ga},
        "de": {"best": de, "validation": de, "n_evaluations": de_evals, "seconds": 1.0},
        "pymoo_ga": {"best": pymoo_ga, "validation": pymoo_ga, "n_evaluations": 50_000, "seconds": 1.0},
        "reference_rom": reference,
        "reference_validation": reference,
        "published_rom": published,
    }


def test_facts_by_hand(tables):
    rows = [
        _row("table3_mode1_eps0", 83.5, 83.0, 83.4, 81.0, 80.0, 82.0, 83.0),  # GA 0.1 lower, exoopt strictly best
        _row("table3_mode2_eps0", 86.7, 86.9, 86.7, 86.7, 86.0, 85.2, 86.4, de_evals=12_400),  # ties, rises
        _row("task_A", 94.0, 93.5, 93.7, 93.9, 93.0, 92.6, 93.6),
    ]  # GA 0.3 lower, strictly by 0.1
    f = tables.rom_facts(rows)
    assert f["ga_lower_rows"] == "2" and f["ga_lower_by"] == "0.10–0.30" and f["ga_higher_rows"] == "0"
    assert f["strictly_highest_rows"] == "2" and f["strictly_highest_by"] == "0.10–2.50" and f["tied_rows"] == "1"
    assert f["above_paper_design_by"] == "1.40–1.50"
    assert f["above_published_list"] == "Table 3, mode 1, eps 0; Table 3, mode 2, eps 0; Table 4, task A"
    assert f["validation_drop_max"] == "0.50" and f["validation_rise_rows"] == "1"
    assert f["de_stopped_list"] == "Table 3, mode 2, eps 0 after 12,400"
    assert f["best_table3_mode2_eps0"] == "86.70" and f["paper_design_table3_mode2_eps0"] == "85.20"


def test_fill_replaces_markers_and_refuses_unknown_names(tables):
    res = {"table3": [_row("table3_mode1_eps0", 83.5, 83.0, 83.4, 81.0, 80.0, 82.0, 83.0)]}
    page = tables.fill("A {{ opt.ga_lower_rows }} B\n<!-- generated: rom-verdict -->\n", res)
    assert page.startswith("A 1 B\nOn the optimisation sample set")
    with pytest.raises(KeyError, match="no_such_figure"):
        tables.fill("{{ opt.no_such_figure }}", res)
    with pytest.raises(KeyError, match="no-such-table"):
        tables.fill("<!-- generated: no-such-table -->", res)


def test_the_pages_quote_the_results_file(tables):
    res = json.loads((ROOT / "docs" / "optimisation-results.json").read_text(encoding="utf-8"))
    for name in ("optimisation.md", "index.md"):
        page = tables.fill((ROOT / "docs" / name).read_text(encoding="utf-8"), res)
        assert "<!-- generated:" not in page and "{{ opt." not in page
    page = tables.fill((ROOT / "docs" / "optimisation.md").read_text(encoding="utf-8"), res)
    for row in res["table3"] + res["tasks"]:  # every row's figures as the tables print them
        lines = [x for x in page.split("\n") if x.startswith(f"| {tables._label(row['problem'])} |")]
        assert any(f"| {row['exoopt']['best']:.2f} |" in x for x in lines)
    for row in res["fidelity"]["rows"]:  # the three sample sets' table: training, selection, validation ± SE
        e = row["exoopt"]
        cells = f"| {e['training']:.2f} ± {e['training_se']:.2f} | {e['selection']:.2f} ± {e['selection_se']:.2f} |"
        assert any(x.startswith(f"| {row['label']} |") and cells in x for x in page.split("\n"))
    # a figure in the prose is one of the file's, not typed by hand
    assert not re.search(r"on (five|seven) rows", page)


def test_readme_quotes_the_results_file(tables):
    """The README is read on its own (no build fills it in): its figures of the main problem are checked."""
    res = json.loads((ROOT / "docs" / "optimisation-results.json").read_text(encoding="utf-8"))
    f = tables.rom_facts(res["table3"] + res["tasks"])
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert f"reaches {f['paper_design_table3_mode2_eps0']} % here" in readme
    e = next(r["exoopt"] for r in res["fidelity"]["rows"] if r["problem"].endswith("table3_mode2_eps0.toml"))
    assert f"exoopt's design {e['training']:.2f} %" in readme
    assert f"{e['validation']:.2f} ± {e['validation_se']:.2f} % on the independent validation" in readme


def test_cable_front_table_by_hand(tables):
    def row(g, nsga2, front, single):
        return {
            "gsci": g,
            "nsga2": nsga2,
            "front": front,
            "polished": {"wmi": front, "gsci": g + 0.01},
            "single": {"wmi": single, "gsci": g + 0.02},
        }

    run = {
        "seed": 0,
        "n_points": 12,
        "n_nsga2_points": 10,
        "seconds": 80.0,
        "load": 1.5,
        "stages": [{"method": "nsga2", "evaluations": 2400, "seconds": 30.0}],
        "rows": [row(0.0, 0.80, 0.83, 0.829), row(0.2, 0.70, 0.75, 0.76), row(0.4, None, 0.5, 0.5)],
    }
    text = tables.cable_front_table({"date": "2026-12-15", "runs": [run]})
    assert "| 0 | 0.200 | 0.7000 | 0.7500 (0.210) | 0.7500 | 0.7600 (0.220) | -0.0100 |" in text
    assert "| 0 | 0.400 | – |" in text  # no NSGA-II point reaches the target
    assert "single-objective run: +0.0010 (seed 0)" in text
    assert "at any target: -0.0100 (seed 0, g = 0.200)" in text
    assert "over NSGA-II alone: +0.0500 (seed 0, g = 0.200)" in text
    assert text.count("Measured 2026-12-15") == 1


def test_measuring_updates_its_sections_and_prints_the_rendered_tables(tables, tmp_path, monkeypatch, capsys):
    """``optimisation_measure.py`` writes the store that ``optimisation_tables.py`` renders (no experiment run)."""
    spec = importlib.util.spec_from_file_location("optimisation_measure", ROOT / "scripts" / "optimisation_measure.py")
    assert spec is not None and spec.loader is not None
    measure = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(measure)
    res = json.loads((ROOT / "docs" / "optimisation-results.json").read_text(encoding="utf-8"))
    path = tmp_path / "results.json"
    path.write_text(json.dumps({k: v for k, v in res.items() if k != "grid"}), encoding="utf-8")
    grid = [{**res["grid"][0], "n_evaluated": 7}]
    monkeypatch.setattr(measure, "run_section", lambda name: grid)
    monkeypatch.setattr(measure, "_machine", lambda: {"exoopt": "test"})
    assert measure.main(["--rows", "grid", "--results", str(path)]) == 0
    out = capsys.readouterr().out
    stored = json.loads(path.read_text(encoding="utf-8"))
    assert stored["grid"] == grid and stored["machine"] == {"exoopt": "test"} and "grid" in stored["seconds"]
    assert stored["table3"] == res["table3"] and stored["fidelity"] == res["fidelity"]  # the other sections kept
    assert out == tables.markdown(stored) + "\n" and "| 7 |" in tables.markdown(stored)
    with pytest.raises(SystemExit):
        measure.main(["--rows", "no-such-section", "--results", str(path)])
