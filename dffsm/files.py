"""Files and folders the user asked for: written whole or not at all.

Every file dffsm writes goes through :func:`write_atomic` (a temporary file in
the same folder, renamed into place, removed on any failure) and every output
folder through :func:`make_folder`, so a read-only folder, a full disk or a
file in the way is one :class:`OutputError`, never a truncated file.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

from .exceptions import DffsmError

__all__ = ["OutputError", "make_folder", "write_atomic"]


class OutputError(DffsmError):
    """A file or folder that cannot be written (read-only, full disk, a file in the way...).

    Attributes:
        path: The file or folder.
        cause: The operating system's error.
    """

    def __init__(self, path: str | Path, cause: OSError, folder: bool = False) -> None:
        """The message says why ``path`` cannot be written, or (``folder``) be the output folder."""
        reason = cause.strerror or str(cause)
        what = f"use {path} as the output folder" if folder else f"write {path}"
        super().__init__(f"cannot {what}: {reason}")
        self.path = str(path)
        self.cause = cause


def make_folder(path: str | Path) -> Path:
    """Create an output folder (and its parents) if missing.

    Args:
        path: The folder.

    Returns:
        The folder.

    Raises:
        OutputError: If it cannot be made (a file in the way, no permission...).
    """
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a file in the way ("File exists", "Not a directory"), ...
        raise OutputError(folder, exc, folder=True) from exc
    return folder


def write_atomic(path: Path, write: Any, binary: bool = False) -> None:
    """Write a file through a temporary file in the same folder, then rename it.

    Args:
        path: Destination.
        write: Callable receiving the open file.
        binary: Open in binary mode.

    Raises:
        OutputError: If the file cannot be written (a read-only folder, a full
            disk, a folder in the way); the temporary file is removed.
    """
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise OutputError(path, exc) from exc
    try:
        with os.fdopen(fd, "wb" if binary else "w") as fh:
            write(fh)
        # mkstemp makes the file owner-only; give it the permissions open() would
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise OutputError(path, exc) from exc
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
