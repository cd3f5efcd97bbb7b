"""Re-exports that import their module on first use (PEP 562), so that importing a
package, or running one command, loads only what is used: numba, xarray, scipy and
their kin are imported by the modules that need them, when they are needed."""

from __future__ import annotations

import importlib
from typing import Any, Callable


def lazy_exports(namespace: dict[str, Any], exports: dict[str, tuple[str, ...]]) -> tuple[Callable, Callable]:
    """``(__getattr__, __dir__)`` for the package whose globals are ``namespace``:
    ``exports`` maps a submodule (relative, ``".simulation"``) to the names it gives the
    package, as ``from .simulation import simulate`` would, but on first access."""
    package = namespace["__name__"]
    origin = {name: module for module, names in exports.items() for name in names}

    def __getattr__(name: str) -> Any:
        try:
            module = origin[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(module, package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(origin))

    return __getattr__, __dir__
