"""A long run of the fused loop in chunks: its tables for a chunk at a time, its log decimated.

The buffer's per-tick tables (the reference, the disturbance at every RK4
stage, the noise draws, the log) would grow with the run, ~1 MB a simulated
second at 1 kHz. A run longer than :data:`CHUNK_TICKS` ticks is laid out for
one chunk and :meth:`~dffsm.simulation.fused.loop.FusedLoop.rewind`-ed to the
next: the state goes on, and the numbers are the ones a single chunk gives,
bit for bit (the tables hold the same values; the noise comes from the same
generator in the same order). Only the kept log rows (every ``log_every``-th
tick) accumulate, so memory is bounded by the chunk plus ``steps / log_every``
rows.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ...paths import TaskReference
from .loop import FusedLoop

__all__ = ["CHUNK_TICKS", "chunk_ticks", "run_chunked"]

#: Ticks a chunk holds (~4.4 min at 1 kHz: a 60 s run is one chunk, as it always was).
CHUNK_TICKS = 1 << 18


def chunk_ticks(steps: int, log_every: int, limit: int = CHUNK_TICKS) -> int:
    """The ticks the fused loop's tables hold for a run: all, or a chunk of them.

    Args:
        steps: The run's ticks.
        log_every: Ticks per log row (a chunk is a multiple of it, so that
            every chunk's first tick is a logged one).
        limit: Most ticks of a chunk (rounded up to a multiple of ``log_every``).

    Returns:
        ``steps`` if the run fits in one chunk, else the chunk's ticks.
    """
    if steps <= limit:
        return steps
    return -(-limit // log_every) * log_every


def run_chunked(
    loop: FusedLoop,
    reference: TaskReference,
    steps: int,
    progress: Callable[[int], None] | None = None,
    stop: Callable[[np.ndarray, np.ndarray], bool] | None = None,
) -> tuple[dict[str, np.ndarray], int, int]:
    """Run ``steps`` ticks, one chunk of ``loop.steps`` ticks at a time.

    Args:
        loop: The loop, laid out for the first chunk (:func:`fused_loop`).
        reference: The desired paths (tabulated here for each later chunk).
        steps: The run's ticks.
        progress: Called with the run's tick now and then, or None.
        stop: Called after each chunk but the last with the momentum rows it
            logged and the first one of the run; True stops the run there (a
            failed self-check).

    Returns:
        ``(log, done, status)``: the kept log rows (views of the buffer for a
        one-chunk run, else arrays of their own), the ticks completed and the
        status code of the last chunk.
    """
    if steps <= loop.steps:
        done, status = loop.run(progress)
        return loop.columns(done), done, status
    every, chunk, h = loop.log_every, loop.steps, loop.h
    rows = (steps - 1) // every + 1
    out = {name: np.empty((rows, width)) for name, width in loop.cols_width.items()}
    tick0 = row0 = 0
    while True:
        ticks = min(chunk, steps - tick0)
        done, status = loop.run(_shifted(progress, tick0), ticks)
        cols = loop.columns(done)
        kept = len(cols["q"])
        for name, block in cols.items():
            out[name][row0 : row0 + kept] = block
        mom = out["momentum"]
        failed = stop is not None and stop(mom[row0 : row0 + kept], mom[0])
        row0, tick0 = row0 + kept, tick0 + done
        if status or tick0 >= steps or failed:
            break
        ticks = min(chunk, steps - tick0)
        ref = np.hstack(reference.evaluate_many(np.arange(tick0, tick0 + ticks) * h))
        loop.rewind(ref, loop.plant.disturbance_rows(h, tick0, ticks), tick0)
    return {name: block[:row0] for name, block in out.items()}, tick0, status


def _shifted(progress: Callable[[int], None] | None, tick0: int) -> Callable[[int], None] | None:
    """``progress`` told the run's tick for the chunk's."""
    if progress is None:
        return None
    return lambda k: progress(tick0 + k)
