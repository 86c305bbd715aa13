"""Shared by the examples: where they write their files, and how long they may search.

``EXOOPT_EXAMPLE_OUT`` (default: the current directory) is the folder the pictures and result
files go to; ``EXOOPT_EXAMPLE_QUICK=1`` shrinks the optimisation budgets (the test suite sets
both).
"""

import os
from pathlib import Path

OUT = Path(os.environ.get("EXOOPT_EXAMPLE_OUT", "."))
QUICK = os.environ.get("EXOOPT_EXAMPLE_QUICK", "") not in ("", "0")
OUT.mkdir(parents=True, exist_ok=True)
