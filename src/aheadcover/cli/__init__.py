"""The ``aheadcover`` command line (:mod:`.main`), one module per family of commands."""

from aheadcover.cli.main import build_parser, main
from aheadcover.cli.selective import OPTW_FORMATS

__all__ = ["OPTW_FORMATS", "build_parser", "main"]
