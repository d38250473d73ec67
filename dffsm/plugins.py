"""Plug-ins: a user's class (or function) named in a scenario instead of a built-in.

A plug-in is written ``"path/to/file.py:Name"`` (relative to the scenario
file) or ``"package.module:Name"``. :func:`load_plugin` imports the file as a
module of its own, named after its path and contents, so an edited file is
read anew and two files of the same name do not collide; while it loads, its
folder is on ``sys.path``, so it can import the modules beside it.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from pathlib import Path
from typing import Any

from .exceptions import DffsmError

__all__ = ["PluginError", "is_plugin_spec", "load_plugin", "plugin_files"]


class PluginError(DffsmError):
    """A plug-in that cannot be loaded or does not implement its interface.

    Attributes:
        spec: The plug-in as the scenario names it (``"file.py:Class"``, ...).
        kind: The family (``"controller"``, ``"observer"``, ``"adaptive law"``, ...).
    """

    def __init__(self, kind: str, spec: str, problem: str) -> None:
        """Name the family, the spec and the problem."""
        super().__init__(f"{kind} {spec!r}: {problem}")
        self.kind = kind
        self.spec = spec


def is_plugin_spec(spec: object) -> bool:
    """Whether ``spec`` names a user's class (``"file.py:Class"``, ``"module:Class"``).

    Args:
        spec: A registry name or a plug-in spec.

    Returns:
        True for a plug-in spec.
    """
    return isinstance(spec, str) and ":" in spec


#: Module name -> the file it was loaded from, for every plug-in file loaded in this process.
_FILES: dict[str, Path] = {}


def plugin_files() -> dict[str, Path]:
    """The plug-in files loaded in this process, by the module name they were given.

    Returns:
        Module name -> file.
    """
    return dict(_FILES)


def load_plugin(kind: str, spec: str, base: Path | None = None) -> Any:
    """The object a plug-in spec names.

    Args:
        kind: The family, for messages.
        spec: ``"path/to/file.py:Name"`` or ``"package.module:Name"``.
        base: The folder a relative file path is taken from (the scenario's).

    Returns:
        The named attribute of the module.

    Raises:
        PluginError: If the spec is malformed, or the file, module or name cannot be loaded.
    """
    where, _, name = spec.rpartition(":")
    if not where or not name.isidentifier():
        raise PluginError(kind, spec, "write 'path/to/file.py:Class' or 'package.module:Class'")
    if where.endswith(".py") or "/" in where or "\\" in where:
        module = _load_file(kind, spec, Path(where) if base is None else base / where)
    else:
        try:
            module = importlib.import_module(where)
        except ImportError as exc:
            raise PluginError(kind, spec, f"cannot import module {where!r}: {exc}") from exc
        except Exception as exc:  # the module's own code failed on import
            why = f"{type(exc).__name__}: {exc}"
            raise PluginError(kind, spec, f"importing module {where!r} failed: {why}") from exc
    if not hasattr(module, name):
        found = sorted(k for k, v in vars(module).items() if isinstance(v, type) and k[0] != "_")
        raise PluginError(
            kind, spec, f"no class {name!r} in {where}; classes there: {', '.join(found) or 'none'}"
        )
    return getattr(module, name)


def _load_file(kind: str, spec: str, path: Path) -> Any:
    """Import a plug-in's Python file as a module of its own (named after its path)."""
    try:
        path = path.resolve()
        if not path.exists():
            raise PluginError(kind, spec, f"file {path} does not exist")
        if not path.is_file():
            raise PluginError(kind, spec, f"{path} is not a file")
        text = path.read_bytes()
    except OSError as exc:  # a name too long, no permission, ...
        raise PluginError(kind, spec, f"cannot read {path}: {exc.strerror or exc}") from exc
    # the content in the key: a file edited between two runs in one session is read anew
    digest = hashlib.sha1(str(path).encode() + b"\0" + text).hexdigest()[:12]
    stem = "".join(c if c.isalnum() or c == "_" else "_" for c in path.stem)
    key = f"dffsm_plugin_{digest}_{stem}"
    if key in sys.modules:
        return sys.modules[key]
    module_spec = importlib.util.spec_from_file_location(key, path)
    if module_spec is None or module_spec.loader is None:
        raise PluginError(kind, spec, f"{path} is not a Python file")
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[key] = module
    # the plug-in's folder is importable while it loads, so it can import a module beside it
    sys.path.insert(0, str(path.parent))
    try:
        module_spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[key]
        raise PluginError(
            kind, spec, f"importing {path} failed: {type(exc).__name__}: {exc}"
        ) from exc
    finally:
        sys.path.remove(str(path.parent))
    _FILES[key] = path
    return module
