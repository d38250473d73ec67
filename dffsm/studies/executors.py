"""Where the runs go: local worker processes (spawned) or a Dask cluster.

Local runs use :class:`concurrent.futures.ProcessPoolExecutor` with the spawn
start method; a Dask cluster (``tcp://HOST:PORT``) needs ``dask.distributed``
(``pip install 'dffsm[sweep]'``), imported only when asked for.
"""

from __future__ import annotations

import concurrent.futures as cf
import importlib
import multiprocessing
import os
from collections.abc import Iterator, Sequence
from typing import Any

from .errors import SweepError
from .runs import RunTask, execute, execute_isolated

__all__ = ["MAX_WORKERS_PER_CORE", "Executor"]

#: Local worker processes allowed per core: past a few per core they only compete.
MAX_WORKERS_PER_CORE = 4


class Executor:
    """Runs tasks on local processes or on a Dask cluster.

    Args:
        workers: Local worker processes (None: every core; 0: in this process).
        scheduler: A Dask scheduler address (``tcp://HOST:PORT``); then ``workers``
            is ignored and the cluster's threads are the slots.

    Raises:
        SweepError: If ``workers`` is negative or dask.distributed is missing.
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None) -> None:
        """Remember the choice; the pool or client starts on ``__enter__``."""
        if workers is not None and (
            not isinstance(workers, int) or isinstance(workers, bool) or workers < 0
        ):
            raise SweepError("--workers", f"{workers!r} must be an integer >= 0", value=workers)
        most = MAX_WORKERS_PER_CORE * _cores()
        if workers is not None and workers > most:
            raise SweepError(
                "--workers",
                f"{workers} processes on {_cores()} cores is more than {most} (each worker "
                f"holds its own interpreter and compiled kernels, ~250 MB)",
                value=workers,
            )
        self.workers = _cores() if workers is None else workers
        self.scheduler = scheduler
        self._pool: cf.ProcessPoolExecutor | None = None
        self._client: Any = None
        self._distributed: Any = None
        #: Set to stop without waiting for the runs under way (after an interruption).
        self.abort = False

    def __enter__(self) -> Executor:
        """Start the process pool or connect to the scheduler."""
        if self.scheduler is not None:
            try:
                self._distributed = importlib.import_module("distributed")
            except ImportError as exc:
                raise SweepError(
                    "--scheduler",
                    "a Dask cluster needs dask.distributed: pip install 'dffsm[sweep]'",
                ) from exc
            try:
                self._client = self._distributed.Client(self.scheduler, timeout="30s")
            except (OSError, TimeoutError) as exc:
                raise SweepError(
                    "--scheduler", f"cannot reach {self.scheduler}: {exc}", value=self.scheduler
                ) from exc
        elif self.workers > 0:
            self._pool = cf.ProcessPoolExecutor(
                max_workers=self.workers, mp_context=multiprocessing.get_context("spawn")
            )
        return self

    def __exit__(self, *exc: object) -> None:
        """Stop the pool (cancelling what has not started) or close the client."""
        if self._pool is not None:
            self._pool.shutdown(wait=exc[0] is None and not self.abort, cancel_futures=True)
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None

    @property
    def slots(self) -> int:
        """Runs that can go on at once."""
        if self._client is not None:
            return max(sum(self._client.nthreads().values()), 1)
        return max(self.workers, 1)

    @property
    def description(self) -> str:
        """Where the runs go, for messages."""
        if self.scheduler is not None:
            return f"Dask cluster {self.scheduler} ({self.slots} threads)"
        if self.workers == 0:
            return "this process"
        return f"{self.workers} local worker process{'es' if self.workers > 1 else ''}"

    def run(self, tasks: Sequence[RunTask]) -> Iterator[tuple[RunTask, dict[str, Any] | Exception]]:
        """Run tasks, yielding each as it finishes (in any order).

        Args:
            tasks: The runs.

        Yields:
            ``(task, record)``, or ``(task, exception)`` when the run was lost
            (a worker died, the cluster went away): such a run has no record.
        """
        if not tasks:
            return
        if self._client is not None:
            yield from self._run_dask(tasks)
        elif self._pool is not None:
            yield from self._run_pool(tasks)
        else:
            for task in tasks:
                yield task, execute_isolated(task)

    def _run_pool(
        self, tasks: Sequence[RunTask]
    ) -> Iterator[tuple[RunTask, dict[str, Any] | Exception]]:
        assert self._pool is not None
        futures = {self._pool.submit(execute_isolated, t): t for t in tasks}
        try:
            for fut in cf.as_completed(futures):
                task = futures[fut]
                try:
                    yield task, fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost run, not a failed one
                    yield task, exc
        finally:
            for fut in futures:
                fut.cancel()

    def _run_dask(
        self, tasks: Sequence[RunTask]
    ) -> Iterator[tuple[RunTask, dict[str, Any] | Exception]]:
        client, distributed = self._client, self._distributed
        futures = client.map(execute, list(tasks), pure=False)
        by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        try:
            for fut in distributed.as_completed(futures):
                task = by_key[fut.key]
                try:
                    yield task, fut.result()
                except Exception as exc:  # noqa: BLE001
                    yield task, exc
        finally:
            client.cancel([f for f in futures if not f.done()])


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1
