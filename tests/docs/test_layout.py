"""The package's layout as the architecture page describes it: no module over 500 lines, the
settings table of the documentation equal to the settings' declarations, and the import
contracts of optimize/ in the configuration that CI checks."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MAX_LINES = 500


def test_no_module_of_the_package_is_over_500_lines():
    long = {
        str(p.relative_to(ROOT)): n
        for p in (ROOT / "exoopt").rglob("*.py")
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert long == {}


def test_the_documented_settings_table_is_the_declarations():
    from exoopt.optimize.core.settings import settings_table

    page = (ROOT / "docs" / "optimisation.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- settings-table:[^>]*-->\n(.*?)<!-- /settings-table -->", page, flags=re.S)
    assert m is not None and m.group(1) == settings_table()


def test_the_wings_contracts_are_configured():
    """The contracts that keep optimize/ in wings are in pyproject (lint-imports runs them in CI)."""
    contracts = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["importlinter"]
    by_id = {c["id"]: c for c in contracts["contracts"]}
    wings = by_id["optimize-wings"]
    assert wings["containers"] == ["exoopt.optimize"]
    assert wings["layers"] == ["run : registry", "exo | cable", "search", "core"]
    front = by_id["mechanism-wings-behind-the-front-door"]
    assert {"exoopt.optimize.exo", "exoopt.optimize.cable"} <= set(front["forbidden_modules"])
    assert contracts["exclude_type_checking_imports"] is False
    assert "lint-imports" in (ROOT / ".ci" / "run").read_text(encoding="utf-8")
