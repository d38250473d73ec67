"""The tuner's cost: the plants it averages over, one run's share, and whole generations.

The cost of gains ``g`` is, over ``K`` plants drawn once (the same plants for
every candidate, so the cost is a deterministic function of the gains)::

    J(g) = 1/K sum_k [ e_k                                                 [m]
                       + w * RMS ||tau|| after the transient               [N m] ]

with ``w = torque_weight`` [m per N m] (default :data:`TORQUE_WEIGHT`: 1 mm per
N m) and the error ``e_k`` of the ``metric`` (:data:`METRICS`): ``"rms"`` the
mean over arms of the RMS ``||z_1||`` after the transient, ``"max"`` the worse
arm's max ``||z_1||`` after the transient. A run that diverges or fails, or
whose max ``|tau|`` exceeds ``max_torque`` [N m], costs :data:`FAILED_COST`
instead (a torque bound as a constraint; a scenario's ``torque_limit``
saturates the torque, and so meets a bound at or above it by construction).
"""

from __future__ import annotations

import csv
import io
import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import DffsmError
from ..files import make_folder, write_atomic
from ..scenario import load_scenario
from ..toml_files import TomlError, read_toml
from .errors import TuneError
from .executors import Executor
from .gains import TunedParameter
from .metrics import mean_arm_rms, worse_arm_max
from .runs import RunTask
from .spec import SweepSpec, load_sweep, sweep_from_dict

__all__ = ["FAILED_COST", "METRICS", "TORQUE_WEIGHT", "Objective", "plant_spec", "run_cost"]

#: Default weight of the RMS torque in the cost [m per N m].
TORQUE_WEIGHT = 1e-3
#: Cost of a run that diverges or fails [m].
FAILED_COST = 10.0
#: The error measures a cost can use, with what they measure (see the module docstring).
METRICS = {
    "rms": "mean-arm RMS error after the transient",
    "max": "worse arm's max error after the transient",
}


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


def run_error(metrics: Mapping[str, Any], metric: str = "rms") -> float:
    """A run's tracking error as the cost's ``metric`` measures it [m].

    Args:
        metrics: The run's metrics (:func:`~dffsm.studies.metrics.run_metrics`).
        metric: ``"rms"`` (mean over arms of the RMS after the transient) or
            ``"max"`` (the worse arm's max after the transient).

    Returns:
        The error [m].
    """
    if metric == "max":
        return worse_arm_max(metrics)
    return mean_arm_rms(metrics)


def run_cost(
    record: Mapping[str, Any],
    torque_weight: float,
    metric: str = "rms",
    max_torque: float = math.inf,
) -> tuple[float, bool]:
    """One run's share of the cost.

    Args:
        record: The run's record (:func:`dffsm.studies.runs.execute`).
        torque_weight: ``w`` [m per N m].
        metric: The error measure (:data:`METRICS`).
        max_torque: Bound on the run's max ``|tau|`` [N m]; a run above it fails.

    Returns:
        ``(cost, failed)``.
    """
    m = record["metrics"]
    if record["status"] != "ok" or not m or not float(m["max_tau_Nm"]) <= max_torque:
        return FAILED_COST, True
    value = run_error(m, metric) + torque_weight * float(m["rms_tau_Nm"])
    if not math.isfinite(value):
        return FAILED_COST, True
    return value, False


class Objective:
    """Evaluates generations of candidates on an executor and logs them.

    An instance is the map-like ``workers`` of ``differential_evolution``: a whole
    generation goes to the executor at once.

    Args:
        spec: The plants (its samples) and the base scenario.
        params: The gains being tuned.
        controller: The controller.
        executor: Where the runs go (entered).
        torque_weight: ``w`` [m per N m].
        log_path: CSV file of the evaluations, rewritten after each generation.
        quiet: No line per generation.
        budget: Most cost evaluations.
        metric: The error measure (:data:`METRICS`).
        max_torque: Bound on each run's max ``|tau|`` [N m].
    """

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
        metric: str = "rms",
        max_torque: float = math.inf,
    ) -> None:
        """Draw the plants' scenarios, once for every candidate."""
        self.params = list(params)
        self.metric = metric
        self.max_torque = max_torque
        self.budget = budget
        self.executor = executor
        self.torque_weight = torque_weight
        self.log_path = log_path
        self.quiet = quiet
        base = spec.base_data()
        self.plants = [spec.scenario_data(i, controller, base=base) for i in range(spec.samples)]
        self.source = spec.base.source
        #: One row per evaluation (``eval``, ``generation``, the gains, ``cost``, ...).
        self.log: list[dict[str, Any]] = []
        self.generation = 0

    def gains(self, x: np.ndarray) -> dict[str, float]:
        """The gains of a point of the search (log10 of each gain).

        Args:
            x: The point.

        Returns:
            Gain name -> value.
        """
        out = {}
        for p, xi in zip(self.params, x, strict=True):
            # the scenario's own value exactly, not 10 ** log10(value)
            exact = p.initial > 0 and abs(xi - math.log10(p.initial)) < 1e-12
            out[p.name] = p.initial if exact else float(10.0**xi)
        return out

    def tasks(self, n: int, gains: Mapping[str, float]) -> list[RunTask]:
        """The runs of evaluation ``n``: every plant with these gains.

        Args:
            n: The evaluation's number (in the run ids).
            gains: Gain name -> value.

        Returns:
            The tasks.
        """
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

        Args:
            func: The scalar cost (not called: the generation is evaluated here).
            population: The candidates (points in log10 space).

        Returns:
            Their costs.

        Raises:
            DffsmError: If a run is lost (a worker died, the cluster went away).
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
            runs = [records[t.run_id] for t in self.tasks(first + i, gains)]
            row = self._log_row(first + i, gains, runs)
            self.log.append(row)
            costs.append(row["cost"])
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

    def _log_row(
        self, n: int, gains: Mapping[str, float], runs: Sequence[Mapping[str, Any]]
    ) -> dict[str, Any]:
        """The log's row of one evaluation, its cost included."""
        shares = [run_cost(r, self.torque_weight, self.metric, self.max_torque) for r in runs]
        ok = [r for r, (_, bad) in zip(runs, shares, strict=True) if not bad]
        errors = [r["error"] for r in runs if r["error"]]
        nan = float("nan")
        return {
            "eval": n,
            "generation": self.generation,
            **gains,
            "cost": float(np.mean([c for c, _ in shares])),
            "rms_m": float(np.mean([mean_arm_rms(r["metrics"]) for r in ok])) if ok else nan,
            "max_m": (float(np.mean([run_error(r["metrics"], "max") for r in ok])) if ok else nan),
            "max_tau_Nm": (float(max(r["metrics"]["max_tau_Nm"] for r in ok)) if ok else nan),
            "rms_tau_Nm": (float(np.mean([r["metrics"]["rms_tau_Nm"] for r in ok])) if ok else nan),
            "failed": len(runs) - len(ok),
            "run_time_s": float(sum(r["run_time_s"] for r in runs)),
            "error": errors[0] if errors else "",
        }

    def write_log(self) -> None:
        """Rewrite the log's CSV file (atomically), if there is one."""
        if self.log_path is None:
            return
        columns = list(self.log[0])
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(columns)
        for row in self.log:
            writer.writerow([repr(v) if isinstance(v, float) else v for v in row.values()])
        text = buf.getvalue()
        make_folder(self.log_path.parent)
        write_atomic(self.log_path, lambda fh: fh.write(text))
