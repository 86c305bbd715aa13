import sys

from exoopt.cli import main

sys.exit(main())
