"""Figures drawn in a second process, while the first runs the loop and writes the result.

``dffsm run`` starts :class:`FigureWorkers` before it builds the model: two
children import matplotlib (half a second) and build the robot for the
``jhat_error`` figure while the parent builds the model and runs the loop on
the other core; then, once the parent has written ``result.npz``, they read
it back, share the figures out and draw them, one per core. The children are forked before the
parent imports numba or Pinocchio (no threads to copy), and exit when the
parent closes their pipe or is gone.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..exceptions import DffsmError
from ..results import Result

__all__ = ["FigureWorkers", "share"]


#: Relative drawing cost of the figures (the ones not named cost 1), to share them out:
#: CPU seconds of the paper run's figures over 0.2 s (observer 0.7 s, tracking 0.33 s).
_COST = {"observer": 3.5, "tracking": 1.6}


def _work(conn: Any, inherited: Sequence[Any]) -> None:
    """A child: import pyplot, then serve ``prepare`` and ``draw`` jobs until the pipe closes.

    ``inherited`` are the parent's ends of the pipes, copied by the fork: closed
    here, or the child would hold its own pipe open and never see the parent close it.
    """
    for end in inherited:
        end.close()
    try:
        from matplotlib.backends import backend_agg  # noqa: F401 - imported ahead, for saving

        from ..results import load_result
        from . import motion
        from .plots import save_all

        while True:
            try:
                job = conn.recv()
            except EOFError:
                return
            if job[0] == "prepare":
                try:
                    motion.prepare(job[1])
                except Exception:  # any: drawing jhat_error meets it again and reports it
                    continue
                continue
            _, folder, fmt, dpi, stems = job
            start = time.perf_counter()
            try:
                written = save_all(load_result(folder), folder, fmt=fmt, dpi=dpi, only=stems)
            except Exception as exc:  # any: the parent reports it (a dead child says nothing)
                conn.send(("error", f"{type(exc).__name__}: {exc}", 0.0))
            else:
                conn.send(("ok", [str(p) for p in written], time.perf_counter() - start))
    except KeyboardInterrupt:
        return


def share(stems: Sequence[str], workers: int) -> list[list[str]]:
    """Share figures out between workers, the costliest first to the least loaded.

    ``jhat_error`` goes to the last worker, the one :meth:`FigureWorkers.prepare` readies.

    Args:
        stems: The figures (:func:`~dffsm.playback.plots.figure_names`).
        workers: How many.

    Returns:
        The figures of each worker.
    """
    shares: list[list[str]] = [[] for _ in range(workers)]
    load = [0.0] * workers
    for stem in sorted(stems, key=lambda s: -_COST.get(s, 1.0)):
        k = workers - 1 if stem == "jhat_error" else min(range(workers), key=load.__getitem__)
        shares[k].append(stem)
        load[k] += _COST.get(stem, 1.0)
    return shares


class FigureWorkers:
    """Child processes that draw a result's figures (:func:`~dffsm.playback.plots.save_all`).

    Use it as a context manager (or call :meth:`close`): the children are
    stopped and reaped, none is left behind.

    Attributes:
        draw_s: The longest of the children's times drawing the last job [s].
    """

    def __init__(self, workers: int = 2) -> None:
        """Start the children (forked on Linux, spawned elsewhere).

        Args:
            workers: How many (the figures are shared out between them).
        """
        method = "fork" if sys.platform.startswith("linux") else "spawn"
        ctx: Any = multiprocessing.get_context(method)
        self._conns: list[Any] = []
        self._processes: list[Any] = []
        for _ in range(max(1, workers)):
            conn, child = ctx.Pipe()
            inherited = [*self._conns, conn] if method == "fork" else []
            process = ctx.Process(target=_work, args=(child, inherited), daemon=True)
            process.start()
            child.close()
            self._conns.append(conn)
            self._processes.append(process)
        self._pending: list[int] = []
        self._order: list[str] = []
        self.draw_s = 0.0

    def prepare(self, scenario: Mapping[str, Any]) -> None:
        """Let the last child build the scenario's robot now (for ``jhat_error``).

        Args:
            scenario: The resolved scenario (``Scenario.to_dict()``).
        """
        self._conns[-1].send(("prepare", dict(scenario)))

    def submit(self, result: Result, folder: str | Path, fmt: str, dpi: float) -> None:
        """Hand the children a saved result to draw; :meth:`wait` collects the files.

        The children read it back from ``result.npz`` (stored, in the page
        cache: faster than pickling it down two pipes).

        Args:
            result: The run, already saved in ``folder`` (:meth:`~dffsm.results.Result.save`).
            folder: Where it is, and where the figures go.
            fmt: ``"png"``, ``"pdf"`` or ``"svg"``.
            dpi: Resolution of PNGs [dots per inch].
        """
        from .plots import figure_names

        self._order = figure_names(result)
        for k, stems in enumerate(share(self._order, len(self._conns))):
            if stems:
                self._conns[k].send(("draw", Path(folder), fmt, dpi, stems))
                self._pending.append(k)

    def wait(self) -> list[Path]:
        """The files the children wrote for the last :meth:`submit`.

        Returns:
            The figures, in :func:`~dffsm.playback.plots.figure_names` order.

        Raises:
            DffsmError: If a child failed or died.
        """
        written: list[Path] = []
        problems: list[str] = []
        self.draw_s = 0.0
        pending, self._pending = self._pending, []
        for k in pending:
            try:
                status, payload, draw_s = self._conns[k].recv()
            except EOFError:
                problems.append(
                    f"a figure process died (exit status {self._processes[k].exitcode})"
                )
                continue
            if status != "ok":
                problems.append(payload)
                continue
            written += [Path(p) for p in payload]
            self.draw_s = max(self.draw_s, draw_s)
        if problems:
            raise DffsmError(f"no figures: {'; '.join(problems)}")
        rank = {stem: i for i, stem in enumerate(self._order)}
        return sorted(written, key=lambda p: rank.get(p.stem, len(rank)))

    def close(self) -> None:
        """Stop the children and wait for them (idempotent)."""
        for conn in self._conns:
            conn.close()
        for process in self._processes:
            process.join(timeout=5)
            if process.is_alive():
                process.terminate()
                process.join()

    def __enter__(self) -> FigureWorkers:
        """Return self."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close."""
        self.close()
