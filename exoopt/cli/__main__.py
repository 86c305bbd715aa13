"""``python -m exoopt.cli``: the ``exoopt`` command."""

import sys

from exoopt.cli import main

sys.exit(main())
