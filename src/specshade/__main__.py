"""``python -m specshade``: the ``specshade`` command (:mod:`specshade.cli`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
