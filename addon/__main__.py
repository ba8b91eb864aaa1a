"""``python -m dial``: the Dial command line (see cli.py)."""

import sys

from .cli import main

sys.exit(main())
