"""The tuner's search: differential evolution in log-gain space, and the ``dffsm tune`` command.

The optimiser is :func:`scipy.optimize.differential_evolution` in log10 space of
the gains (bounds ``[g0 / span, g0 * span]`` around the scenario's gains unless
given as ``NAME=LOW:HIGH``), with the scenario's own gains in the first
population, deferred updating, no gradient polish, and at most ``budget`` cost
evaluations (each one ``K`` simulations). A whole generation is evaluated at
once on an :class:`~dffsm.studies.executors.Executor` (local processes or a Dask
cluster), so ``K x population`` runs go on in parallel.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .controllers import controller_names
from .errors import TuneError
from .executors import Executor
from .gains import TunedParameter, resolve_parameters
from .objective import METRICS, TORQUE_WEIGHT, Objective, plant_spec
from .scenario_files import write_scenario
from .spec import SweepSpec

__all__ = ["TuneResult", "tune", "tune_command"]


@dataclass(frozen=True)
class TuneResult:
    """What :func:`tune` found, and every evaluation on the way.

    Attributes:
        parameters: The tuned gains.
        best: Gain name -> best value.
        best_cost: Its cost.
        initial_cost: The scenario's gains' cost (the first evaluation).
        evaluations: Cost evaluations made.
        log: One dict per evaluation (``eval``, ``generation``, the gains, ``cost``,
            ``rms_m``, ``rms_tau_Nm``, ``failed``, ``error``).
        wall_s: Wall time [s].
    """

    parameters: tuple[TunedParameter, ...]
    best: Mapping[str, float]
    best_cost: float
    initial_cost: float
    evaluations: int
    log: tuple[Mapping[str, Any], ...]
    wall_s: float


def _controller(spec: SweepSpec, controller: str | None) -> str:
    """The controller to tune: the one asked for, the sweep's only one, or the scenario's."""
    if controller is None:
        if len(spec.controllers) > 1:
            raise TuneError(
                "--controller",
                f"the sweep file lists {', '.join(spec.controllers)}: choose one to tune",
                valid=spec.controllers,
            )
        controller = spec.controllers[0] if spec.controllers else spec.base.control.controller
    valid = controller_names()
    if controller not in valid:
        raise TuneError(
            "--controller",
            f"{controller!r}; choose one of: {', '.join(valid)}",
            value=controller,
            valid=valid,
        )
    return controller


def _initial_population(
    params: Sequence[TunedParameter], budget: int, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bounds in log10 space, and a first population: the scenario's gains, then a Latin square."""
    from scipy.stats import qmc

    d = len(params)
    lo = np.log10([p.low for p in params])
    hi = np.log10([p.high for p in params])
    size = min(budget, max(5, 3 * d))
    start = np.clip(
        np.log10([p.initial if p.initial > 0 else math.sqrt(p.low * p.high) for p in params]),
        lo,
        hi,
    )
    rest = qmc.scale(qmc.LatinHypercube(d=d, seed=seed).random(size - 1), lo, hi)
    return lo, hi, np.vstack([start, rest])


def tune(
    spec: SweepSpec,
    params: Sequence[TunedParameter],
    budget: int,
    executor: Executor,
    *,
    controller: str | None = None,
    torque_weight: float = TORQUE_WEIGHT,
    seed: int = 0,
    log_path: str | Path | None = None,
    quiet: bool = False,
    metric: str = "rms",
    max_torque: float = math.inf,
) -> TuneResult:
    """Minimise the cost (see :mod:`~dffsm.studies.objective`) with differential evolution.

    Args:
        spec: The plants (its samples) and the base scenario.
        params: The gains to tune.
        budget: Most cost evaluations (>= 5; each is ``spec.samples`` runs).
        executor: Where the runs go (entered).
        controller: The controller (None: the scenario's).
        torque_weight: ``w`` [m per N m] (>= 0).
        seed: Seed of the optimiser.
        log_path: CSV file of the evaluations, rewritten after each generation.
        quiet: No line per generation.
        metric: The error measure of the cost (:data:`~dffsm.studies.objective.METRICS`).
        max_torque: Bound on each run's max ``|tau|`` [N m] (a run above it fails).

    Returns:
        The result.

    Raises:
        TuneError: On a bad budget, weight, metric or torque bound.
    """
    from scipy.optimize import differential_evolution

    if not isinstance(budget, int) or isinstance(budget, bool) or budget < 5:
        raise TuneError(
            "--budget",
            f"{budget!r} must be an integer >= 5 (the smallest population)",
            value=budget,
        )
    if not (math.isfinite(torque_weight) and torque_weight >= 0):
        raise TuneError("torque_weight", f"{torque_weight!r} must be >= 0", value=torque_weight)
    _check_objective(metric, max_torque)
    controller = _controller(spec, controller)
    lo, hi, init = _initial_population(params, budget, seed)
    size = len(init)
    objective = Objective(
        spec,
        params,
        controller,
        executor,
        torque_weight,
        None if log_path is None else Path(log_path),
        quiet,
        budget,
        metric,
        max_torque,
    )
    t0 = time.perf_counter()
    differential_evolution(
        lambda x: objective(None, [x])[0],
        bounds=list(zip(lo, hi, strict=True)),
        init=init,
        maxiter=math.ceil((budget - size) / size),
        polish=False,
        updating="deferred",
        workers=objective,
        seed=seed,
    )
    best = min(objective.log, key=lambda row: row["cost"])
    return TuneResult(
        parameters=tuple(params),
        best={p.name: best[p.name] for p in params},
        best_cost=float(best["cost"]),
        initial_cost=float(objective.log[0]["cost"]),
        evaluations=len(objective.log),
        log=tuple(objective.log),
        wall_s=time.perf_counter() - t0,
    )


def _check_objective(metric: str, max_torque: float) -> None:
    """Refuse an unknown metric or a torque bound that is not positive."""
    if metric not in METRICS:
        raise TuneError(
            "--metric", f"{metric!r}; choose one of: {', '.join(METRICS)}", value=metric,
            valid=tuple(METRICS),
        )  # fmt: skip
    if not (isinstance(max_torque, (int, float)) and max_torque > 0):
        raise TuneError("--max-torque", f"{max_torque!r} must be > 0 [N m]", value=max_torque)


def _command_line(
    scenario: str | Path, params: str | Sequence[str], options: Mapping[str, Any]
) -> str:
    """The ``dffsm tune`` command that repeats a tuning (options that are None left out)."""
    joined = params if isinstance(params, str) else ",".join(params)
    words = ["dffsm tune", str(scenario), f"--params {joined}"]
    for key, value in options.items():
        if value is not None:
            text = f"{value:g}" if isinstance(value, float) else str(value)
            words.append(f"--{key.replace('_', '-')} {text}")
    return " ".join(words)


def tune_command(
    scenario: str | Path,
    params: str | Sequence[str],
    budget: int,
    out: str | Path,
    *,
    plants: int = 3,
    spread: float = 0.2,
    duration: float | None = None,
    seed: int = 0,
    workers: int | None = None,
    scheduler: str | None = None,
    controller: str | None = None,
    torque_weight: float = TORQUE_WEIGHT,
    span: float = 10.0,
    log: str | Path | None = None,
    quiet: bool = False,
    metric: str = "rms",
    max_torque: float = math.inf,
) -> int:
    """``dffsm tune SCENARIO --params lambda_1,c_1,... --budget N --out FILE``.

    Writes the best scenario (the scenario with the best gains, its own duration
    and plant) to ``out`` and the evaluations to ``log`` (default: ``out`` with
    the suffix ``.evals.csv``).

    Args:
        scenario: Scenario file (or a sweep file, whose distributions give the plants).
        params: The gains, comma-separated (``NAME``, ``TABLE.NAME``, ``NAME=LOW:HIGH``).
        budget: Most cost evaluations.
        out: The best scenario's TOML file.
        plants: Plants the cost averages over.
        spread: Mass and inertia spread of the plants (without a sweep file).
        duration: Run length of the evaluations [s] (None: the scenario's).
        seed: Seed of the plants and of the optimiser.
        workers: Local worker processes (None: every core; 0: in this process).
        scheduler: Dask scheduler address instead of local processes.
        controller: The controller (None: the scenario's).
        torque_weight: ``w`` [m per N m].
        span: Default bounds ``[g0 / span, g0 * span]``.
        log: The evaluations' CSV file.
        quiet: No line per generation.
        metric: The error measure of the cost (``"rms"``, ``"max"``).
        max_torque: Bound on each run's max ``|tau|`` [N m].

    Returns:
        0.

    Raises:
        TuneError: On a bad request.
        SweepError: On a bad sweep file or executor option.
    """
    _check_objective(metric, max_torque)
    spec = plant_spec(scenario, plants, spread, seed)
    if duration is not None:
        spec = spec.with_overrides(duration=duration)
    controller = _controller(spec, controller)
    base = spec.base_data()
    tuned = resolve_parameters(params, base, controller, span)
    out = Path(out)
    log_path = Path(log) if log is not None else out.with_suffix(".evals.csv")
    with Executor(workers, scheduler) as ex:
        if not quiet:
            print(
                f"tune: {', '.join(p.name for p in tuned)} of {controller} over "
                f"{spec.samples} plants, budget {budget} evaluations, on {ex.description}",
                file=sys.stderr,
            )
        result = tune(
            spec,
            tuned,
            budget,
            ex,
            controller=controller,
            torque_weight=torque_weight,
            seed=seed,
            log_path=log_path,
            quiet=quiet,
            metric=metric,
            max_torque=max_torque,
        )
    best = _best_scenario(base, controller, tuned, result)
    error = METRICS[metric]
    command = _command_line(
        scenario,
        params,
        {"budget": budget, "out": out, "plants": plants, "spread": spread,
         "duration": duration, "seed": seed, "controller": controller,
         "torque_weight": torque_weight, "span": span, "metric": metric,
         "max_torque": None if max_torque == math.inf else float(max_torque)},
    )  # fmt: skip
    header = (
        f"Tuned by dffsm tune ({spec.base.source}): {', '.join(p.name for p in tuned)} of "
        f"{controller}.\n"
        f"Cost J = mean over {spec.samples} plants (seed {seed}) of {error} [m] + "
        f"{torque_weight:g} x RMS ||tau|| [N m]"
        + (f", {duration:g} s runs" if duration is not None else "")
        + ("" if max_torque == math.inf else f"; a run with max |tau| > {max_torque:g} N m fails")
        + f".\nJ = {result.best_cost:.6g} (scenario's gains: {result.initial_cost:.6g}) after "
        f"{result.evaluations} evaluations; log: {log_path.name}\n"
        f"Command: {command}"
    )
    write_scenario(best, out, header, spec.base.source)
    _print_result(result, out, log_path)
    return 0


def _best_scenario(
    base: Mapping[str, Any],
    controller: str,
    tuned: Sequence[TunedParameter],
    result: TuneResult,
) -> dict[str, Any]:
    """The base scenario's tables with the tuned controller and its best gains."""
    best = dict(base)
    best["control"] = {**base["control"], "controller": controller}
    for p in tuned:
        best[p.table] = {**best[p.table], p.key: result.best[p.name]}
    best["name"] = f"{base.get('name', 'scenario')}_tuned"
    return best


def _print_result(result: TuneResult, out: Path, log_path: Path) -> None:
    print(f"{'gain':<20s} {'scenario':>12s} {'tuned':>12s}   bounds")
    for p in result.parameters:
        print(
            f"{p.name:<20s} {p.initial:12.5g} {result.best[p.name]:12.5g}   "
            f"[{p.low:.3g}, {p.high:.3g}]"
        )
    print(
        f"cost {result.initial_cost:.6g} -> {result.best_cost:.6g} in {result.evaluations} "
        f"evaluations ({result.wall_s:.1f} s); wrote {out} and {log_path}"
    )
