"""Generated modules: compiled code written out for one run's steps, then cached by numba.

numba compiles a call to another jitted function into its caller, but it
cannot cache a function that takes one as an argument or closes over one. So
code that must call a run's own steps (the fused loop's control kernel, the
object loop's step wrapper) is written out as a small module whose globals are
those steps and the named tuples they take, and compiled from that file:
numba's disk cache then serves it to the next run and to other processes.

A module's name is a digest of its text, of the dffsm modules it imports (the
kernels compiled into it) and of the sources of everything it is given (the
modules that define the steps and the tuples, and what those import), so an
edit gives a new file and a stale compiled kernel is never reused. Files
go to ``generated/`` in dffsm's cache folder (:func:`dffsm._cache.cache_root`)
and are written once, never touched again.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

from . import _cache
from .exceptions import DffsmError

__all__ = ["generated_dir", "load_generated", "source_key"]

_LOADED: dict[str, ModuleType] = {}


def generated_dir() -> Path:
    """The folder of the generated modules (created if need be).

    Returns:
        A writable folder.

    Raises:
        DffsmError: If there is none.
    """
    try:
        folder = _cache.cache_root() / "generated"
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DffsmError(f"no writable folder for the compiled kernels: {exc}") from exc
    return folder


def source_key(obj: Any) -> bytes:
    """What compiled code built from ``obj`` depends on: its identity and its sources.

    For a numba function or a class: its module and qualified name, and the
    digest of its module's source with what that module imports
    (:func:`dffsm._cache.closure_digest`). Something defined where there is no
    file (a notebook) counts by its own source.

    Args:
        obj: A numba dispatcher, a class, or another object.

    Returns:
        Bytes to hash.
    """
    func = getattr(obj, "py_func", obj)
    name = f"{getattr(func, '__module__', '')}.{getattr(func, '__qualname__', repr(func))}"
    out = name.encode()
    try:
        path = inspect.getfile(func)
    except (TypeError, OSError):
        path = ""
    if path:
        out += _file_digest(path).encode()
    else:
        try:
            out += inspect.getsource(func).encode()
        except (OSError, TypeError):
            pass
    return out


def _file_digest(path: str) -> str:
    try:
        return _cache.closure_digest(path)
    except (OSError, ModuleNotFoundError, SyntaxError):  # an unreadable file: its name stands in
        return hashlib.sha256(path.encode()).hexdigest()


def load_generated(prefix: str, text: str, injected: Mapping[str, Any]) -> ModuleType:
    """Write a module's text once (named by a digest), then load it with globals injected.

    Args:
        prefix: The start of the module's name (``"dffsm_control"``).
        text: Its source.
        injected: Globals it is given before its code runs (steps, tuple classes).

    Returns:
        The module.

    Raises:
        DffsmError: If the file cannot be written or loaded.
    """
    h = hashlib.sha256(text.encode())
    # the dffsm kernels it imports are compiled into it: an edit of one is a new module too
    h.update(_cache.text_digest(text).encode())
    for key in sorted(injected):
        h.update(key.encode())
        h.update(source_key(injected[key]))
    name = f"{prefix}_{h.hexdigest()[:20]}"
    loaded = _LOADED.get(name)
    if loaded is not None:
        return loaded
    path = generated_dir() / f"{name}.py"
    if not path.exists():
        # written once and never touched again: numba's cache keys on the file's stamp;
        # a second process that races here finds the file made and leaves it alone
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        try:
            tmp.write_text(text, encoding="utf-8")
            try:
                os.link(tmp, path)
            except FileExistsError:
                pass
        except OSError as exc:
            raise DffsmError(f"cannot write the generated kernel {path}: {exc}") from exc
        finally:
            tmp.unlink(missing_ok=True)
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise DffsmError(f"cannot load the generated kernel {path}")
    module = importlib.util.module_from_spec(spec)
    module.__dict__.update(injected)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _LOADED[name] = module
    return module
