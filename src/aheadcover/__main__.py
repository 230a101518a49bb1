import sys

from aheadcover.cli import main

sys.exit(main())
