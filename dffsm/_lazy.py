"""Package attributes imported on first use (PEP 562), for the packages that defer numba."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any

__all__ = ["lazy_getattr"]


def lazy_getattr(
    package: str,
    names: Mapping[str, str],
    namespace: dict[str, Any],
    modules: Mapping[str, str] | None = None,
) -> Callable[[str], Any]:
    """A module ``__getattr__`` that imports a public name's module when it is first used.

    Args:
        package: The package's ``__name__`` (the relative modules resolve against it).
        names: Attribute -> relative module that defines it.
        namespace: The package's ``globals()``: a loaded name is stored there, so
            ``__getattr__`` is not asked again.
        modules: Attribute -> relative module, for modules reachable as attributes.

    Returns:
        The ``__getattr__`` function.
    """
    submodules = dict(modules or {})

    def __getattr__(name: str) -> Any:
        """Import a public name's module on first use (PEP 562)."""
        if name in names:
            value = getattr(import_module(names[name], package), name)
        elif name in submodules:
            value = import_module(submodules[name], package)
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        namespace[name] = value
        return value

    return __getattr__
