"""Capture what C libraries write to the process's standard error.

urdfdom (inside Pinocchio's URDF parser) prints its complaints straight to
file descriptor 2, around the exception that Pinocchio then raises. A clean
one-line error needs that text out of the terminal and into the error's
``detail``, where ``dffsm --verbose`` shows it.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass

__all__ = ["Captured", "capture_stderr"]


@dataclass
class Captured:
    """What was written to file descriptor 2 inside :func:`capture_stderr`.

    Attributes:
        text: The captured text (complete once the ``with`` block has left).
    """

    text: str = ""

    def first_error(self) -> str:
        """The first line that reads like an error (``Error: ...``), stripped; else ``""``."""
        for line in self.text.splitlines():
            line = line.strip()
            if line.lower().startswith("error:"):
                return line[len("error:") :].strip()
        return ""


@contextlib.contextmanager
def capture_stderr() -> Iterator[Captured]:
    """Redirect file descriptor 2 to a temporary file for the ``with`` block.

    Yields:
        A :class:`Captured`, filled when the block leaves. Where descriptor 2
        cannot be redirected (no such descriptor), nothing is captured.
    """
    out = Captured()
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no fd 2 (a detached process): nothing to keep quiet
        yield out
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.text = tmp.read().decode("utf-8", errors="replace")
