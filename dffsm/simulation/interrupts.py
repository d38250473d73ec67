"""Which ``KeyboardInterrupt`` is the user's: a signal delivered to the process, or a raise.

Python turns SIGINT into a ``KeyboardInterrupt`` raised wherever the main
thread is, so a loop that catches one cannot tell Ctrl-C from a plug-in that
raised ``KeyboardInterrupt`` itself. The first stops a run (and a sweep: the
run is lost, ``--resume`` does it again); the second is that run's failure,
and a sweep goes on. While :func:`watching` is active the process's SIGINT
handler sets a flag before it raises; :func:`by_signal` reads it.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

__all__ = ["by_signal", "on_signal", "watching"]

#: Whether a signal raised the interrupt since the outermost :func:`watching` began, and
#: how many :func:`watching` blocks are open (their handler installed).
_STATE: dict[str, Any] = {"signalled": False, "depth": 0}


def on_signal(signum: int, frame: FrameType | None) -> None:
    """A signal handler that stops the process's work as Ctrl-C does, marked as a signal.

    Raises:
        KeyboardInterrupt: Always (that is its job).
    """
    _STATE["signalled"] = True
    raise KeyboardInterrupt


def _chained(previous: Callable[[int, FrameType | None], Any]) -> Callable[..., Any]:
    """A handler that marks the signal, then does what ``previous`` (a caller's own) did."""

    def handler(signum: int, frame: FrameType | None) -> Any:
        _STATE["signalled"] = True
        return previous(signum, frame)

    return handler


@contextlib.contextmanager
def watching() -> Iterator[None]:
    """Mark interrupts delivered by SIGINT while the block runs (nested blocks: the outermost).

    Only the main thread can install a handler; elsewhere nothing is installed
    (a signal never raises in another thread, so any interrupt there is a raise).
    An ignored SIGINT stays ignored; a caller's own handler still runs, after the mark.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _STATE["depth"]:  # inside another block: its handler and its flag
        _STATE["depth"] += 1
        try:
            yield
        finally:
            _STATE["depth"] -= 1
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous is signal.default_int_handler or previous is on_signal:
        handler: Any = on_signal
    elif callable(previous):
        handler = _chained(previous)
    else:  # SIG_IGN, SIG_DFL or one set outside Python: left as it is
        handler = previous
    _STATE["signalled"], _STATE["depth"] = False, 1
    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _STATE["depth"] = 0


def by_signal(exc: BaseException) -> bool:
    """Whether ``exc`` is an interrupt of the process, not one a plug-in raised.

    Outside :func:`watching` every ``KeyboardInterrupt`` of the main thread
    counts as the user's (there is no way to tell); in another thread none
    does (signals are handled in the main thread only).
    """
    if not isinstance(exc, KeyboardInterrupt):
        return False
    if threading.current_thread() is not threading.main_thread():
        return False
    return bool(_STATE["signalled"]) or not _STATE["depth"]
