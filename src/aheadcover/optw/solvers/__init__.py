"""OPTW solver backends (plug-ins, one module each) and the registry that finds them."""

from aheadcover.optw.solvers.registry import (
    BACKENDS,
    available_backends,
    backend_info,
    load_backend,
)

__all__ = ["BACKENDS", "available_backends", "backend_info", "load_backend"]
