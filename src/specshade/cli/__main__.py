"""``python -m specshade.cli``: the command line, as the ``specshade`` script runs it."""

import sys

from . import main

sys.exit(main())
