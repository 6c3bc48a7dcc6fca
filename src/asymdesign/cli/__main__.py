"""``python -m asymdesign.cli``: the ``asymdesign`` command line."""

import sys

from . import main

sys.exit(main())
