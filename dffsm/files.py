"""Files and folders the user asked for: written whole or not at all.

Every file dffsm writes goes through :func:`write_atomic` (a temporary file in
the same folder, renamed into place, removed on any failure) and every output
folder through :func:`make_folder`, so a read-only folder, a full disk or a
file in the way is one :class:`OutputError`, never a truncated file. A command
that writes a folder of results holds it with :func:`folder_lock`, so two
writers never mix their files.
"""

from __future__ import annotations

import contextlib
import os
import socket
import tempfile
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .exceptions import DffsmError, DffsmWarning

__all__ = [
    "LOCK_NAME",
    "FolderBusyError",
    "OutputError",
    "folder_lock",
    "make_folder",
    "write_atomic",
]

#: The lock file a writer holds in its output folder (:func:`folder_lock`).
LOCK_NAME = ".dffsm.lock"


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


class FolderBusyError(DffsmError):
    """An output folder another dffsm process is writing into.

    Attributes:
        folder: The folder.
        pid: The process that holds it.
        host: Where that process runs.
        command: What it runs (``"dffsm run"``, ...).
    """

    def __init__(self, folder: Path, pid: int, host: str, command: str) -> None:
        """The message names the holder and what to do."""
        where = "" if host == socket.gethostname() else f" on {host}"
        super().__init__(
            f"{folder} is being written by process {pid}{where} ({command}); wait for it, "
            f"use another --out, or delete {folder / LOCK_NAME} if that process is gone"
        )
        self.folder, self.pid, self.host, self.command = str(folder), pid, host, command


def _holder(path: Path) -> tuple[int, str, str] | None:
    """The lock's ``(pid, host, command)``, or None when it is unreadable (half written)."""
    try:
        pid, host, command = path.read_text(encoding="utf-8").split(" ", 2)
        return int(pid), host, command.strip()
    except (OSError, ValueError, UnicodeDecodeError):
        return None


def _alive(pid: int, host: str) -> bool:
    """Whether the lock's holder still runs (on another host: assumed so)."""
    if host != socket.gethostname():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


@contextlib.contextmanager
def folder_lock(folder: Path, command: str) -> Iterator[None]:
    """Hold an output folder for one writer: a second is refused, naming the first.

    The lock is a file (:data:`LOCK_NAME`) created exclusively, holding the
    process id, host and command; it is removed on the way out. A lock left by
    a process that no longer runs (killed) is taken over, with a warning.

    Args:
        folder: The output folder (it exists).
        command: What holds it, for the message of a second writer.

    Raises:
        FolderBusyError: If a running process holds the folder.
        OutputError: If the lock file cannot be made.
    """
    path = folder / LOCK_NAME
    mine = f"{os.getpid()} {socket.gethostname()} {command}\n"
    for _ in range(3):  # a stale lock removed; a rival may have taken it in between
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            holder = _holder(path)
            if holder is not None and _alive(holder[0], holder[1]):
                raise FolderBusyError(folder, *holder) from None
            shown = "an unreadable lock" if holder is None else f"process {holder[0]}'s lock"
            warnings.warn(
                f"{folder}: took over {shown} ({holder[2] if holder else '?'}; it no longer "
                "runs): its outputs there may be half written",
                DffsmWarning,
                stacklevel=3,
            )
            path.unlink(missing_ok=True)
            continue
        except OSError as exc:
            raise OutputError(path, exc) from exc
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(mine)
        break
    else:
        holder = _holder(path) or (0, "?", "?")
        raise FolderBusyError(folder, *holder)
    try:
        yield
    finally:
        try:
            if path.read_text(encoding="utf-8") == mine:  # not a lock taken over from us
                path.unlink()
        except OSError:
            pass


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


def write_atomic(
    path: Path, write: Any, binary: bool = False, stale: tuple[Path, ...] = ()
) -> None:
    """Write a file through a temporary file in the same folder, then rename it.

    Args:
        path: Destination.
        write: Callable receiving the open file.
        binary: Open in binary mode.
        stale: Files that describe the old ``path`` (a summary of the old arrays):
            removed once the new file is whole, just before it takes its name, so
            that neither a failed write nor a kill leaves one beside the other's file.

    Raises:
        OutputError: If the file cannot be written (a read-only folder, a full
            disk, a folder in the way); the temporary file is removed. A failure
            while writing it leaves the old files as they were, ``stale`` included;
            one in the rename itself (a folder in the way) comes after ``stale``
            is gone.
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
        for other in stale:
            Path(other).unlink(missing_ok=True)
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
