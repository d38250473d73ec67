"""One run of a study: the task (a resolved scenario) and its record.

A run that fails is data, not a crash: :func:`execute` always returns a record,
whose ``status`` says whether it finished, diverged or raised. A plug-in can do
worse than raise (segfault, ``os._exit``, ``SystemExit``), so a sweep runs each
task in a forked child of its worker (:func:`execute_isolated`): the child's
death becomes the run's ``error`` record, with its signal or exit status, and
the worker and the other runs go on. A ``KeyboardInterrupt`` a plug-in raises
is its run's failure too; only one a signal raised (Ctrl-C, the sweep's SIGTERM)
stops the sweep (:func:`dffsm.simulation.interrupts.by_signal`).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import socket
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from .. import registry
from ..registry import Entry
from ..scenario import scenario_from_dict
from .metrics import run_metrics
from .values import plain

__all__ = ["RunTask", "execute", "execute_isolated"]

#: The exit status of a run's child that an interrupt stopped (as a shell's 128 + SIGINT).
_INTERRUPTED = 130
#: What that child sends instead of a record: its exit status alone could be a plug-in's
#: ``os._exit(130)``, which is that run's failure, not the sweep's interrupt.
_INTERRUPT_MARK = b"dffsm: interrupted\n"


@dataclass(frozen=True)
class RunTask:
    """One run of a sweep: a fully resolved scenario and where it came from.

    Attributes:
        run_id: ``"<sample:05d>-<controller>"``; the run's file name.
        sample: Sample id.
        controller: Controller name.
        seed: The run's seed (``control.seed``).
        values: Column -> sampled value.
        scenario: The scenario as plain tables (without ``source``).
        source: The base scenario file (relative paths in it resolve from its folder).
        members: The registry's members added at run time where the task was made
            (:func:`dffsm.registry.added`), registered again where it runs.
    """

    run_id: str
    sample: int
    controller: str
    seed: int
    values: Mapping[str, Any]
    scenario: Mapping[str, Any]
    source: str = ""
    members: tuple[tuple[str, Entry], ...] = field(default_factory=registry.added)


def execute(task: RunTask) -> dict[str, Any]:
    """Run one task; never raises for a failed run (the record says what went wrong).

    Args:
        task: The run.

    Returns:
        The record: ``run_id``, ``sample``, ``controller``, ``seed``, ``values``,
        ``status`` (``"ok"``, ``"diverged"`` or ``"error"``), ``error``,
        ``diverged_at_s``, ``metrics``, ``run_time_s`` (building and simulating),
        ``host``, ``pid``, ``finished_at`` and ``scenario``.
    """
    from ..simulation.interrupts import by_signal, watching
    from ..simulation.monitor import INTERRUPTED, RunStopped
    from ..simulation.runner import SimulationDiverged, simulate

    status, error, diverged_at, result = "ok", None, None, None
    start = time.perf_counter()
    try:
        with watching():
            registry.restore(task.members)
            scenario = scenario_from_dict(task.scenario, task.source)
            result = simulate(scenario)
    except RunStopped as exc:
        if exc.quantity == INTERRUPTED:  # not the run's outcome: the sweep's own interrupt
            raise KeyboardInterrupt from exc
        status, error, result = "error", str(exc), exc.result
    except SimulationDiverged as exc:
        status, error, diverged_at, result = "diverged", str(exc), exc.time, exc.result
    except KeyboardInterrupt as exc:
        if by_signal(exc):  # Ctrl-C while the run was built: the sweep's, as above
            raise
        # a plug-in's own raise (in its __init__, say): this run's failure, the sweep goes on
        status, error = "error", "KeyboardInterrupt raised before the run's loop, not by a signal"
    except Exception as exc:  # noqa: BLE001 - any failure of one run is data, not a crash
        status, error = "error", f"{type(exc).__name__}: {exc}"
    run_time = time.perf_counter() - start
    metrics: dict[str, float] = {}
    if result is not None and len(result.t):
        try:
            metrics = run_metrics(result)
        except Exception as exc:  # noqa: BLE001
            status, error = "error", f"metrics: {type(exc).__name__}: {exc}"
    return _record(task, status, error, diverged_at, metrics, run_time)


def _record(
    task: RunTask,
    status: str,
    error: str | None,
    diverged_at: float | None,
    metrics: dict[str, float],
    run_time: float,
) -> dict[str, Any]:
    """A run's record (:func:`execute`'s layout), written here and where its process died."""
    return {
        "run_id": task.run_id,
        "sample": task.sample,
        "controller": task.controller,
        "seed": task.seed,
        "values": plain(task.values),
        "status": status,
        "error": error,
        "diverged_at_s": diverged_at,
        "metrics": metrics,
        "run_time_s": run_time,
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "finished_at": time.time(),
        "scenario": plain(task.scenario),
        "source": task.source,
    }


def execute_isolated(task: RunTask) -> dict[str, Any]:
    """:func:`execute` in a forked child: a run that kills its process is a record too.

    The child inherits the worker's imports (fork is copy-on-write: a few
    milliseconds), runs the task and sends its record back through a pipe. A
    child that dies without sending one (a signal, ``os._exit``, an exit from
    a plug-in) gives a record of status ``"error"`` with the cause. Where
    there is no fork (Windows), the task runs in this process.

    Args:
        task: The run.

    Returns:
        The record (:func:`execute`'s, or the crash's).
    """
    if not hasattr(os, "fork"):  # pragma: no cover - not on Linux or macOS
        return execute(task)
    read, write = os.pipe()
    start = time.perf_counter()
    pid = os.fork()
    if pid == 0:  # the child: whatever happens, it ends here
        os.close(read)
        status = 1
        try:
            try:
                payload, done = pickle.dumps(execute(task)), 0
            except KeyboardInterrupt:  # the sweep's Ctrl-C reached the child too: no record
                payload, done = _INTERRUPT_MARK, _INTERRUPTED
            with os.fdopen(write, "wb") as fh:
                fh.write(payload)
            status = done
        except BaseException:  # noqa: BLE001, S110 - an exit from a plug-in: the parent says
            pass
        finally:
            os._exit(status)
    os.close(write)
    try:
        with os.fdopen(read, "rb") as fh:
            payload = fh.read()  # until the child closes its end (or dies)
        _, wait_status = os.waitpid(pid, 0)
    except BaseException:  # interrupted while waiting: the child goes too
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        raise
    if payload == _INTERRUPT_MARK:
        raise KeyboardInterrupt  # lost, not failed: --resume runs it again
    if payload:
        try:
            record: dict[str, Any] = pickle.loads(payload)
            return record
        except Exception:  # noqa: BLE001, S110 - a cut payload: the child died writing it
            pass
    return _crash_record(task, wait_status, time.perf_counter() - start)


def _crash_record(task: RunTask, wait_status: int, run_time: float) -> dict[str, Any]:
    """The record of a run whose process died: the signal or exit status, as the cause."""
    if os.WIFSIGNALED(wait_status):
        number = os.WTERMSIG(wait_status)
        try:
            name = signal.Signals(number).name
        except ValueError:
            name = f"signal {number}"
        cause = f"the run's process was killed by {name} (signal {number})"
    else:
        code = os.WEXITSTATUS(wait_status) if os.WIFEXITED(wait_status) else wait_status
        cause = f"the run's process exited with status {code} before it finished"
    why = " (a plug-in calling os._exit or sys.exit, or a crash in compiled code)"
    return _record(task, "error", cause + why, None, {}, run_time)
