"""Where compiled code is cached: one folder per version of the package's sources.

numba's disk cache keys a compiled function on its own source file only, so a
kernel that inlines functions from other modules (every fused kernel does)
would be served stale after an edit of those modules. Pointing numba's cache
at a folder named after a digest of all of dffsm's sources makes any edit a
fresh compile (about 35 s once), never a wrong one. A ``NUMBA_CACHE_DIR`` set
by the user is left alone. Importing this module (dffsm's ``__init__`` does,
before any kernel is defined) makes the setting.
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from functools import cache
from pathlib import Path

__all__ = ["cache_root", "configure_numba", "package_digest"]


@cache
def package_digest() -> str:
    """A digest of every Python source of the dffsm package (computed once a process).

    Returns:
        Hex digest.
    """
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def cache_root() -> Path:
    """Dffsm's cache folder (created if need be), writable.

    ``$DFFSM_CACHE_DIR``, else ``$XDG_CACHE_HOME/dffsm``, else ``~/.cache/dffsm``,
    else a folder in the temporary directory.

    Returns:
        The folder.

    Raises:
        OSError: If none of them can be written.
    """
    env, xdg = os.environ.get("DFFSM_CACHE_DIR"), os.environ.get("XDG_CACHE_HOME")
    candidates = [Path(env)] if env else []
    candidates.append((Path(xdg) if xdg else Path.home() / ".cache") / "dffsm")
    candidates.append(Path(tempfile.gettempdir()) / f"dffsm-{os.getuid()}")
    for root in candidates:
        try:
            root.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(root, os.W_OK):
            return root
    raise OSError(f"no writable cache folder among {[str(c) for c in candidates]}")


def configure_numba() -> None:
    """Send numba's disk cache to ``cache_root()/numba/<digest>`` unless the user chose one.

    The setting goes through the environment, which numba reads when it is imported
    (and worker processes inherit), so this does not import numba itself (a third of a
    second): a command that never compiles never pays for it.
    """
    if os.environ.get("NUMBA_CACHE_DIR") and not os.environ.get("DFFSM_NUMBA_CACHE_SET"):
        return
    try:
        folder = cache_root() / "numba" / package_digest()[:16]
    except OSError:
        return  # numba falls back to its own places (__pycache__, then a user folder)
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    os.environ["DFFSM_NUMBA_CACHE_SET"] = "1"  # ours, not the user's: a child may redo it
    numba = sys.modules.get("numba")
    if numba is not None:  # imported before dffsm: its config is already read
        numba.config.CACHE_DIR = str(folder)

configure_numba()
