"""``python -m fuzzyship``: the same as the ``fuzzyship`` console script."""

import sys

from .cli import main

sys.exit(main())
