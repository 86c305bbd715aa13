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
