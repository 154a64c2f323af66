"""``python -m lagbang``: the ``lagbang`` command (:func:`lagbang.cli.main`)."""

import sys

from .cli import main

sys.exit(main())
