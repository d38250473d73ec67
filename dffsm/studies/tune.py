"""Gain tuning: the gains that minimise tracking error plus a torque penalty over sampled plants.

The cost of gains ``g`` is, over ``K`` plants drawn once (the same plants for
every candidate, so the cost is a deterministic function of the gains)::

    J(g) = 1/K sum_k [ mean over arms of RMS ||z_1|| after the transient   [m]
                       + w * RMS ||tau|| after the transient               [N m] ]

with ``w = torque_weight`` [m per N m] (default :data:`TORQUE_WEIGHT`: 1 mm per
N m). A run that diverges or fails costs :data:`FAILED_COST` instead.

The optimiser is :func:`scipy.optimize.differential_evolution` in log10 space of
the gains (bounds ``[g0 / span, g0 * span]`` around the scenario's gains unless
given as ``NAME=LOW:HIGH``), with the scenario's own gains in the first
population, deferred updating, no gradient polish, and at most ``budget`` cost
evaluations (each one ``K`` simulations). A whole generation is evaluated at
once on the sweep's :class:`~dffsm.studies.sweep.Executor` (local processes or a Dask
cluster), so ``K x population`` runs go on in parallel.

The plants come from a sweep file's distributions when the scenario file has a
``[sweep]`` table, or else every body's mass and inertia ``x U(1 - spread, 1 + spread)``
on the scenario's plant. The tuned controller is ``controller``, else the sweep's
only controller, else the scenario's.
"""

from __future__ import annotations

import csv
import io
import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import DffsmError
from ..results import write_atomic
from ..scenario import CONTROLLERS, load_scenario
from ..toml_files import TomlError, read_toml
from .sweep import (
    Executor,
    RunTask,
    SweepSpec,
    load_sweep,
    sweep_from_dict,
    write_scenario,
)

__all__ = [
    "FAILED_COST",
    "TORQUE_WEIGHT",
    "TuneError",
    "TuneResult",
    "TunedParameter",
    "plant_spec",
    "resolve_parameters",
    "run_cost",
    "tune",
    "tune_command",
]

#: Default weight of the RMS torque in the cost [m per N m].
TORQUE_WEIGHT = 1e-3
#: Cost of a run that diverges or fails [m].
FAILED_COST = 10.0
#: Gain tables, and which of them each controller uses.
GAIN_TABLES = ("adsc", "observer", "ct_pd")
CONTROLLER_TABLES = {
    "adsc-smdo": ("adsc", "observer"),
    "adsc": ("adsc",),
    "adsc-smdo-fixed": ("adsc", "observer"),
    "ct-pd": ("ct_pd",),
}


class TuneError(DffsmError):
    """A tuning request that is not valid.

    Attributes:
        where: The option or parameter at fault.
        value: The offending value.
        valid: The valid choices, when there is a set of them.
    """

    def __init__(
        self, where: str, message: str, *, value: Any = None, valid: Sequence[Any] = ()
    ) -> None:
        """Prefix the message with the place and keep the offending value."""
        super().__init__(f"{where}: {message}")
        self.where = where
        self.value = value
        self.valid = tuple(valid)


@dataclass(frozen=True)
class TunedParameter:
    """A gain being tuned.

    Attributes:
        table: Its scenario table (``"observer"``).
        key: Its field (``"lambda_1"``).
        initial: Its value in the scenario.
        low: Lower bound (> 0).
        high: Upper bound.
    """

    table: str
    key: str
    initial: float
    low: float
    high: float

    @property
    def name(self) -> str:
        """``table.key``."""
        return f"{self.table}.{self.key}"


def resolve_parameters(
    params: str | Sequence[str], base: Mapping[str, Any], controller: str, span: float = 10.0
) -> list[TunedParameter]:
    """Turn ``"lambda_1,adsc.c_1=1:20,..."`` into tuned parameters.

    A bare name is looked up in the gain tables the controller uses; ``TABLE.KEY``
    names one directly; ``=LOW:HIGH`` gives the bounds (default ``[g0 / span, g0 * span]``).

    Args:
        params: Comma-separated names, or a sequence of them.
        base: The scenario as plain tables.
        controller: The controller being tuned.
        span: Default bound factor around the scenario's value (> 1).

    Returns:
        The parameters, in the order given.

    Raises:
        TuneError: On an unknown, ambiguous, unused or non-positive gain, or bad bounds.
    """
    if not span > 1:
        raise TuneError("span", f"{span!r} must be > 1", value=span)
    items = [s.strip() for s in params.split(",")] if isinstance(params, str) else list(params)
    items = [s for s in items if s]
    if not items:
        raise TuneError("--params", "name at least one gain (e.g. lambda_1,c_1)")
    used = CONTROLLER_TABLES[controller]
    out: list[TunedParameter] = []
    for item in items:
        name, _, bounds = item.partition("=")
        name = name.strip()
        if "." in name:
            table, key = name.split(".", 1)
            if table not in GAIN_TABLES or key not in base.get(table, {}):
                raise TuneError(
                    item,
                    f"not a gain; gains: {', '.join(_all_gains(base))}",
                    value=name,
                    valid=_all_gains(base),
                )
            if table not in used:
                raise TuneError(
                    item,
                    f"has no effect on {controller!r}, which uses the {'/'.join(used)} table(s)",
                    value=name,
                )
        else:
            hits = [t for t in used if name in base.get(t, {})]
            if not hits:
                others = [t for t in GAIN_TABLES if name in base.get(t, {})]
                if others:
                    raise TuneError(
                        item,
                        f"{others[0]}.{name} has no effect on {controller!r}, which uses "
                        f"the {'/'.join(used)} table(s)",
                        value=name,
                    )
                valid = [k for t in used for k in base.get(t, {})]
                raise TuneError(
                    item,
                    f"no such gain for {controller!r}; its gains: {', '.join(valid)}",
                    value=name,
                    valid=valid,
                )
            if len(hits) > 1:
                raise TuneError(
                    item, "ambiguous: " + " or ".join(f"{t}.{name}" for t in hits), value=name
                )
            table, key = hits[0], name
        initial = base[table][key]
        if not (isinstance(initial, (int, float)) and math.isfinite(initial)):
            raise TuneError(item, f"is {initial!r}, not a number", value=initial)
        if bounds:
            low_s, sep, high_s = bounds.partition(":")
            try:
                low, high = float(low_s), float(high_s)
            except ValueError:
                low = high = float("nan")
            if not sep or not (0 < low < high < math.inf):
                raise TuneError(
                    item,
                    f"bounds {bounds!r} must be LOW:HIGH with 0 < LOW < HIGH (log space)",
                    value=bounds,
                )
        else:
            if not initial > 0:
                raise TuneError(
                    item,
                    f"is {initial!r} in the scenario; the search is in log space: "
                    f"give bounds ({name}=LOW:HIGH)",
                    value=initial,
                )
            low, high = initial / span, initial * span
        if any(p.name == f"{table}.{key}" for p in out):
            raise TuneError(item, "is given twice", value=name)
        out.append(TunedParameter(table, key, float(initial), low, high))
    return out


def _all_gains(base: Mapping[str, Any]) -> list[str]:
    return [f"{t}.{k}" for t in GAIN_TABLES for k in base.get(t, {})]


def plant_spec(path: str | Path, plants: int = 3, spread: float = 0.2, seed: int = 0) -> SweepSpec:
    """The plants the cost averages over, as a sweep of ``plants`` samples.

    Args:
        path: A scenario file, or a sweep file (a ``[sweep]`` table) whose
            distributions give the plants.
        plants: Number of plants.
        spread: Without a sweep file, every body's mass and inertia ``x U(1 - spread,
            1 + spread)`` on the scenario's plant.
        seed: Seed of the plants.

    Returns:
        The sweep (its base is the scenario).

    Raises:
        TuneError: If ``plants`` or ``spread`` is out of range.
        ScenarioError: If the file is not a valid scenario or sweep.
    """
    if not isinstance(plants, int) or isinstance(plants, bool) or plants < 1:
        raise TuneError("plants", f"{plants!r} must be a positive integer", value=plants)
    if not 0 <= spread < 1:
        raise TuneError("spread", f"{spread!r} must be in [0, 1)", value=spread)
    path = Path(path)
    try:
        is_sweep = "sweep" in read_toml(path)
    except (OSError, TomlError):
        is_sweep = False  # load_scenario says what is wrong
    if is_sweep:
        return load_sweep(path).with_overrides(samples=plants, seed=seed)
    scenario = load_scenario(path)
    factor = {"dist": "uniform", "low": 1 - spread, "high": 1 + spread}
    table: dict[str, Any] = {}
    if spread > 0:
        table = {
            "plant": {
                "mass_scale": {"*": {**factor, "each": True, "relative": True}},
                "inertia_scale": {"*": {**factor, "each": True, "relative": True}},
            }
        }
    return sweep_from_dict(
        {"sweep": {"samples": plants, "seed": seed, "worst": 0}, "parameters": table},
        str(path),
        base=scenario,
    )


def run_cost(record: Mapping[str, Any], torque_weight: float) -> tuple[float, bool]:
    """One run's share of the cost.

    Args:
        record: The run's record (:func:`dffsm.studies.sweep.execute`).
        torque_weight: ``w`` [m per N m].

    Returns:
        ``(cost, failed)``.
    """
    m = record["metrics"]
    if record["status"] != "ok" or not m:
        return FAILED_COST, True
    arms = [v for k, v in m.items() if k.startswith("rms_") and k.endswith("_m") and k != "rms_m"]
    value = float(np.mean(arms)) + torque_weight * float(m["rms_tau_Nm"])
    if not math.isfinite(value):
        return FAILED_COST, True
    return value, False


@dataclass(frozen=True)
class TuneResult:
    """The outcome of a tuning.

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


class _Objective:
    """Evaluates generations of candidates on an executor and logs them."""

    def __init__(
        self,
        spec: SweepSpec,
        params: Sequence[TunedParameter],
        controller: str,
        executor: Executor,
        torque_weight: float,
        log_path: Path | None,
        quiet: bool,
        budget: int,
    ) -> None:
        self.params = list(params)
        self.budget = budget
        self.executor = executor
        self.torque_weight = torque_weight
        self.log_path = log_path
        self.quiet = quiet
        base = spec.base_data()
        # the plants' scenarios, drawn once
        self.plants = [spec.scenario_data(i, controller, base=base) for i in range(spec.samples)]
        self.source = spec.base.source
        self.log: list[dict[str, Any]] = []
        self.generation = 0

    def gains(self, x: np.ndarray) -> dict[str, float]:
        out = {}
        for p, xi in zip(self.params, x, strict=True):
            # the scenario's own value exactly, not 10 ** log10(value)
            exact = p.initial > 0 and abs(xi - math.log10(p.initial)) < 1e-12
            out[p.name] = p.initial if exact else float(10.0**xi)
        return out

    def tasks(self, n: int, gains: Mapping[str, float]) -> list[RunTask]:
        out = []
        for k, plant in enumerate(self.plants):
            data = {key: (dict(v) if isinstance(v, dict) else v) for key, v in plant.items()}
            for p in self.params:
                data[p.table] = {**data[p.table], p.key: gains[p.name]}
            ctrl = data["control"]
            out.append(
                RunTask(
                    run_id=f"e{n:05d}-p{k}",
                    sample=k,
                    controller=str(ctrl["controller"]),
                    seed=int(ctrl["seed"]),
                    values=dict(gains),
                    scenario=data,
                    source=self.source,
                )
            )
        return out

    def __call__(self, func: Any, population: Any) -> list[float]:
        """The map-like callable of ``differential_evolution`` (``func`` is not used).

        Past the budget, candidates are not evaluated and cost infinity (never accepted).
        """
        xs = [np.asarray(x, dtype=float) for x in population]
        left = max(self.budget - len(self.log), 0)
        skipped = len(xs) - min(len(xs), left)
        xs = xs[: len(xs) - skipped]
        first = len(self.log)
        candidates = [self.gains(x) for x in xs]
        tasks = [t for i, g in enumerate(candidates) for t in self.tasks(first + i, g)]
        records: dict[str, dict[str, Any]] = {}
        for task, rec in self.executor.run(tasks):
            if isinstance(rec, Exception):
                raise DffsmError(f"tuning run {task.run_id} was lost: {rec!r}") from rec
            records[task.run_id] = rec
        costs = []
        for i, gains in enumerate(candidates):
            n = first + i
            runs = [records[t.run_id] for t in self.tasks(n, gains)]
            shares = [run_cost(r, self.torque_weight) for r in runs]
            cost = float(np.mean([c for c, _ in shares]))
            ok = [r for r, (_, bad) in zip(runs, shares, strict=True) if not bad]
            arms = [
                float(
                    np.mean(
                        [
                            v
                            for k, v in r["metrics"].items()
                            if k.startswith("rms_") and k.endswith("_m") and k != "rms_m"
                        ]
                    )
                )
                for r in ok
            ]
            errors = [r["error"] for r in runs if r["error"]]
            self.log.append(
                {
                    "eval": n,
                    "generation": self.generation,
                    **gains,
                    "cost": cost,
                    "rms_m": float(np.mean(arms)) if ok else float("nan"),
                    "rms_tau_Nm": (
                        float(np.mean([r["metrics"]["rms_tau_Nm"] for r in ok]))
                        if ok
                        else float("nan")
                    ),
                    "failed": len(runs) - len(ok),
                    "run_time_s": float(sum(r["run_time_s"] for r in runs)),
                    "error": errors[0] if errors else "",
                }
            )
            costs.append(cost)
        costs += [math.inf] * skipped
        self.write_log()
        if not self.quiet and xs:
            best = min(self.log, key=lambda row: row["cost"])
            print(
                f"generation {self.generation}: {len(xs)} evaluations ({len(tasks)} runs), "
                f"best cost {best['cost']:.6g} (eval {best['eval']})",
                file=sys.stderr,
                flush=True,
            )
        self.generation += 1
        return costs

    def write_log(self) -> None:
        if self.log_path is None:
            return
        columns = list(self.log[0])
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(columns)
        for row in self.log:
            writer.writerow([repr(v) if isinstance(v, float) else v for v in row.values()])
        text = buf.getvalue()
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(self.log_path, lambda fh: fh.write(text))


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
    if controller not in CONTROLLERS:
        raise TuneError(
            "--controller",
            f"{controller!r}; choose one of: {', '.join(CONTROLLERS)}",
            value=controller,
            valid=tuple(CONTROLLERS),
        )
    return controller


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
) -> TuneResult:
    """Minimise the cost (see the module's docstring) with differential evolution.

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

    Returns:
        The result.

    Raises:
        TuneError: On a bad budget or weight.
    """
    from scipy.optimize import differential_evolution
    from scipy.stats import qmc

    if not isinstance(budget, int) or isinstance(budget, bool) or budget < 5:
        raise TuneError(
            "--budget",
            f"{budget!r} must be an integer >= 5 (the smallest population)",
            value=budget,
        )
    if not (math.isfinite(torque_weight) and torque_weight >= 0):
        raise TuneError("torque_weight", f"{torque_weight!r} must be >= 0", value=torque_weight)
    controller = _controller(spec, controller)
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
    init = np.vstack([start, rest])
    objective = _Objective(
        spec,
        params,
        controller,
        executor,
        torque_weight,
        None if log_path is None else Path(log_path),
        quiet,
        budget,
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

    Returns:
        0.

    Raises:
        TuneError: On a bad request.
        SweepError: On a bad sweep file or executor option.
    """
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
        )
    best = dict(base)
    best["control"] = {**base["control"], "controller": controller}
    for p in tuned:
        best[p.table] = {**best[p.table], p.key: result.best[p.name]}
    best["name"] = f"{base.get('name', 'scenario')}_tuned"
    header = (
        f"Tuned by dffsm tune ({spec.base.source}): {', '.join(p.name for p in tuned)} of "
        f"{controller}.\n"
        f"Cost J = mean over {spec.samples} plants (seed {seed}) of mean-arm RMS error after "
        f"the transient [m] + {torque_weight:g} x RMS ||tau|| [N m]"
        + (f", {duration:g} s runs" if duration is not None else "")
        + f".\nJ = {result.best_cost:.6g} (scenario's gains: {result.initial_cost:.6g}) after "
        f"{result.evaluations} evaluations; log: {log_path.name}"
    )
    write_scenario(best, out, header, spec.base.source)
    print(f"{'gain':<20s} {'scenario':>12s} {'tuned':>12s}   bounds")
    for p in tuned:
        print(
            f"{p.name:<20s} {p.initial:12.5g} {result.best[p.name]:12.5g}   "
            f"[{p.low:.3g}, {p.high:.3g}]"
        )
    print(
        f"cost {result.initial_cost:.6g} -> {result.best_cost:.6g} in {result.evaluations} "
        f"evaluations ({result.wall_s:.1f} s); wrote {out} and {log_path}"
    )
    return 0
