"""``python -m aheadcover``: the ``aheadcover`` command line; exits with its status."""

import sys

from aheadcover.cli import main

sys.exit(main())
