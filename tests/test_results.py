"""The result folder's files: history.csv keeps what the run recorded."""

import csv
import math
from types import SimpleNamespace

from exoopt.results import HISTORY_COLUMNS, write_history


def test_history_keeps_infinities_and_nan(tmp_path):
    rows = [
        {
            "stage": "de",
            "generation": 1,
            "n_evaluations": 8,
            "best": math.inf,
            "mean": -math.inf,
            "n_feasible": 0,
            "best_violation": math.inf,
        },
        {
            "stage": "de",
            "generation": 2,
            "n_evaluations": 16,
            "best": 12.5,
            "mean": math.nan,
            "n_feasible": 1,
            "best_violation": 0.0,
        },
    ]
    write_history(SimpleNamespace(history=rows), tmp_path / "history.csv")
    back = list(csv.DictReader((tmp_path / "history.csv").open()))
    assert list(back[0]) == list(HISTORY_COLUMNS)
    assert (back[0]["best"], back[0]["mean"], back[0]["best_violation"]) == ("inf", "-inf", "inf")
    assert float(back[0]["best"]) == math.inf and float(back[0]["mean"]) == -math.inf
    assert back[1]["best"] == "12.5" and math.isnan(float(back[1]["mean"]))
