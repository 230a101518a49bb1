"""``python -m aheadcover.cli``: the same as ``aheadcover``."""

import sys

from aheadcover.cli.main import main

sys.exit(main())
