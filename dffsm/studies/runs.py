"""One run of a study: the task (a resolved scenario) and its record.

A run that fails is data, not a crash: :func:`execute` always returns a record,
whose ``status`` says whether it finished, diverged or raised.
"""

from __future__ import annotations

import os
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

__all__ = ["RunTask", "execute"]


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
    from ..simulation.runner import SimulationDiverged, simulate

    status, error, diverged_at, result = "ok", None, None, None
    start = time.perf_counter()
    try:
        registry.restore(task.members)
        scenario = scenario_from_dict(task.scenario, task.source)
        result = simulate(scenario)
    except SimulationDiverged as exc:
        status, error, diverged_at, result = "diverged", str(exc), exc.time, exc.result
    except Exception as exc:  # noqa: BLE001 - any failure of one run is data, not a crash
        status, error = "error", f"{type(exc).__name__}: {exc}"
    run_time = time.perf_counter() - start
    metrics: dict[str, float] = {}
    if result is not None and len(result.t):
        try:
            metrics = run_metrics(result)
        except Exception as exc:  # noqa: BLE001
            status, error = "error", f"metrics: {type(exc).__name__}: {exc}"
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
