"""Parameter sweeps: one base scenario, sampled plants, gains and controllers, many runs.

A sweep file names a base scenario and distributions over its fields::

    [sweep]
    base = "paper.toml"            # scenario file, relative to this file
    samples = 200                  # default: the size of the grid (see below)
    seed = 0                       # sample i depends only on (seed, i)
    controllers = ["adsc-smdo", "adsc", "ct-pd"]   # every sample under each one
    duration = 60.0                # optional override of control.duration [s]
    worst = 5                      # worst runs per controller written as scenarios

    [parameters.plant.mass_scale]  # scale tables: body names or shell patterns
    "*" = { dist = "uniform", low = 0.8, high = 1.2, each = true }

    [parameters.disturbance]
    scale = { dist = "uniform", low = 0.5, high = 2.0 }   # x the amplitudes

    [parameters.adsc]
    c_1 = { dist = "loguniform", low = 1.0, high = 20.0 }

    [parameters.initial]
    "offsets.0.1" = { dist = "normal", std = 0.01 }       # list entries by index

A parameter is a path into the scenario's tables (``adsc.c_1``, ``paths.0.radius``,
``control.controller``, ...) that must exist in the base scenario; nested TOML
tables and dotted keys both spell it. Its value is a distribution (:data:`DISTRIBUTIONS`)
or a plain constant. Keys of a distribution:

- ``dist``: ``uniform`` (``low``, ``high``), ``loguniform`` (``low``, ``high`` > 0),
  ``normal`` (``std``, ``mean`` = the base value, optional ``low``/``high`` clip),
  ``choice`` (``values``, optional ``weights``) or ``grid`` (``values``: the sweep
  crosses every grid parameter; sample ``i`` takes grid point ``i`` modulo the grid size);
- ``relative``: the draw multiplies the base value (the column then holds the factor);
- ``each``: in a scale table, one independent draw per body the pattern matches;
- ``seed``: this parameter's own seed instead of the sweep's.

Scale tables (``plant.mass_scale``, ``plant.inertia_scale``, ``plant.length_scale``,
``control.estimate_length_scale``) take body names or patterns as keys; a sampled
factor replaces the base scenario's factor for the bodies it names (factors are
against the nominal robot, as in a scenario), or multiplies it with ``relative``.
``disturbance.scale`` multiplies the disturbance amplitudes (``value``,
``amplitude`` or ``rms``, by disturbance type).

Every run is the ordinary :func:`~dffsm.simulation.simulate` of a fully resolved
scenario, with the seed ``sample_seed(seed, i)``. The output folder holds:

- ``runs/<run id>.json``: one record per finished run, written atomically as it
  completes (values, metrics, status and error, the resolved scenario);
- ``sweep.csv``: one row per run (CSV: a few hundred rows need no columnar format,
  and every tool reads it); floats are written with ``repr``, so they read back exactly;
- ``summary.md``: statistics per controller and the worst runs;
- ``errors_box.png`` and ``errors_cdf.png``: the error distribution per controller;
- ``worst/<run id>.toml``: the worst runs as scenario files, for ``dffsm run``;
- ``sweep.json``: the sweep's fingerprint and the timing of each invocation.

Runs go to local processes (:class:`concurrent.futures.ProcessPoolExecutor`,
spawn) or to a Dask cluster (``scheduler="tcp://HOST:PORT"``, needs
``dask.distributed``: ``pip install 'dffsm[sweep]'``). With ``resume`` the runs
that have a record are skipped; since the values of sample ``i`` depend only on
``(seed, i)``, the resumed sweep is the same as an uninterrupted one. A run that
fails (an invalid sampled value, a divergence, any exception) is recorded with
its error; the others go on.
"""

from __future__ import annotations

import concurrent.futures as cf
import copy
import csv
import fnmatch
import hashlib
import importlib
import io
import json
import math
import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
import zlib
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import DffsmError
from ..results import write_atomic
from ..scenario import (
    CONTROLLERS,
    TOP_LEVEL,
    Scenario,
    ScenarioError,
    expand_scales,
    load_scenario,
    scenario_from_dict,
)
from ..toml_files import TomlError, read_toml

__all__ = [
    "DISTRIBUTIONS",
    "Distribution",
    "Executor",
    "Parameter",
    "RunTask",
    "SweepError",
    "SweepReport",
    "SweepSpec",
    "execute",
    "export_run",
    "load_sweep",
    "load_table",
    "run_metrics",
    "run_sweep",
    "run_sweep_command",
    "sample_seed",
    "sweep_from_dict",
    "write_scenario",
]

#: Distribution names and their keys (besides ``dist``, ``relative``, ``each``, ``seed``).
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "uniform": ("low", "high"),
    "loguniform": ("low", "high"),
    "normal": ("mean", "std", "low", "high"),
    "choice": ("values", "weights"),
    "grid": ("values",),
}
_COMMON_KEYS = ("dist", "relative", "each", "seed")
_ALL_DIST_KEYS = frozenset(_COMMON_KEYS).union(*DISTRIBUTIONS.values())
#: Keys of the ``[sweep]`` table.
SWEEP_KEYS = ("base", "samples", "seed", "controllers", "duration", "worst")
#: Tables of a scenario that parameters may address.
SCENARIO_TABLES = tuple(key for key in TOP_LEVEL if key != "name")
#: Scale tables: keys are body names or patterns.
SCALE_TABLES = (
    ("plant", "mass_scale"),
    ("plant", "inertia_scale"),
    ("plant", "length_scale"),
    ("control", "estimate_length_scale"),
)
#: Disturbance type -> the field ``disturbance.scale`` multiplies.
AMPLITUDE_FIELDS = {"constant": "value", "sinusoid": "amplitude", "band-limited": "rms"}
#: Columns that differ between otherwise identical runs (wall-clock times, where it ran).
TIMING_COLUMNS = ("wall_time_s", "run_time_s")
#: The metric the worst runs are ranked by.
RANK_METRIC = "rms_m"


class SweepError(ScenarioError):
    """A sweep file, a parameter or an output folder that is not valid.

    Attributes:
        where: The table, key or folder at fault (``"parameters.adsc.c_9"``).
        value: The offending value (or None).
        valid: The valid choices, when there is a set of them.
    """

    def __init__(
        self, where: str, message: str, *, value: Any = None, valid: Sequence[Any] = ()
    ) -> None:
        """Prefix the message with the place and keep the offending value."""
        super().__init__(where, message)
        self.value = value
        self.valid = tuple(valid)


# ---------------------------------------------------------------------------------------------
# the sweep specification


@dataclass(frozen=True)
class Distribution:
    """One parameter's distribution.

    Attributes:
        kind: One of :data:`DISTRIBUTIONS`.
        low: Lower bound (uniform, loguniform) or clip (normal).
        high: Upper bound (uniform, loguniform) or clip (normal).
        mean: Mean of a normal (None: the base value, or 1 when relative).
        std: Standard deviation of a normal.
        values: Values of a choice or a grid.
        weights: Weights of a choice (empty: equal).
        relative: The draw multiplies the base value.
        seed: This parameter's seed (None: the sweep's).
    """

    kind: str
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    values: tuple[Any, ...] = ()
    weights: tuple[float, ...] = ()
    relative: bool = False
    seed: int | None = None

    def draw(self, rng: np.random.Generator, mean: float | None) -> Any:
        """One value (not for grids, whose value comes from the sample's grid point).

        Args:
            rng: The parameter's generator for this sample.
            mean: Default mean of a normal.

        Returns:
            The value, as a plain Python object.
        """
        if self.kind in ("uniform", "loguniform"):
            low, high = float(self.low or 0.0), float(self.high or 0.0)
            if self.kind == "uniform":
                return float(rng.uniform(low, high))
            return float(math.exp(rng.uniform(math.log(low), math.log(high))))
        if self.kind == "normal":
            centre = self.mean if self.mean is not None else mean
            assert centre is not None and self.std is not None
            value = float(rng.normal(centre, self.std))
            if self.low is not None:
                value = max(value, self.low)
            if self.high is not None:
                value = min(value, self.high)
            return value
        if self.kind == "choice":
            p = None
            if self.weights:
                w = np.asarray(self.weights, dtype=float)
                p = w / w.sum()
            return self.values[int(rng.choice(len(self.values), p=p))]
        raise AssertionError(f"no draw for {self.kind}")  # pragma: no cover


@dataclass(frozen=True)
class Parameter:
    """A swept quantity: where it goes in the scenario and how it is drawn.

    Attributes:
        name: Column name (the dotted path; a scale table's body or pattern last).
        kind: ``"field"`` (a scenario value), ``"scale"`` (a scale-table entry) or
            ``"disturbance"`` (the disturbance amplitude factor).
        path: Keys and list indices into the scenario's tables.
        dist: The distribution, or None for a constant.
        constant: The constant (when ``dist`` is None).
        base: Base value (fields), or base factor per body (scales).
        bodies: The bodies a scale entry covers.
    """

    name: str
    kind: str
    path: tuple[str | int, ...]
    dist: Distribution | None = None
    constant: Any = None
    base: Any = None
    bodies: tuple[str, ...] = ()

    @property
    def relative(self) -> bool:
        """Whether the value multiplies the base value."""
        return self.dist is not None and self.dist.relative

    def value(self, seed: int, sample: int, grid_index: int) -> Any:
        """This parameter's value in one sample.

        Args:
            seed: The sweep's seed.
            sample: The sample id.
            grid_index: This parameter's grid index in the sample (grids only).

        Returns:
            The value (the factor, for relative parameters).
        """
        if self.dist is None:
            return self.constant
        if self.dist.kind == "grid":
            return self.dist.values[grid_index]
        own = self.dist.seed if self.dist.seed is not None else seed
        ss = np.random.SeedSequence(own, spawn_key=(sample, zlib.crc32(self.name.encode())))
        mean = 1.0 if self.relative or self.kind == "disturbance" else self._base_number()
        return self.dist.draw(np.random.default_rng(ss), mean)

    def _base_number(self) -> float | None:
        if self.kind == "scale":
            factors = set(self.base.values())
            return factors.pop() if len(factors) == 1 else None
        return self.base if _is_number(self.base) else None

    def apply(self, data: dict[str, Any], value: Any) -> None:
        """Write a value into a scenario's tables (in place).

        Args:
            data: The scenario as plain tables.
            value: The value from :meth:`value`.

        Raises:
            SweepError: If the disturbance has no amplitude to scale.
        """
        if self.kind == "field":
            node: Any = data
            for part in self.path[:-1]:
                node = node[part]
            node[self.path[-1]] = value * self.base if self.relative else value
        elif self.kind == "scale":
            table, key = str(self.path[0]), str(self.path[1])
            current = data[table][key]
            entries = dict(current) if isinstance(current, Mapping) else {"*": current}
            if self.relative:
                for body in self.bodies:
                    entries.pop(body, None)
                    entries[body] = self.base[body] * value
            else:
                pattern = str(self.path[2])
                entries.pop(pattern, None)
                entries[pattern] = value
            data[table][key] = entries
        else:
            table_d = data["disturbance"]
            name = AMPLITUDE_FIELDS.get(table_d.get("type", "none"))
            if name is None or name not in table_d:
                raise SweepError(self.name, f"disturbance {table_d.get('type')!r} has no amplitude")
            amp = table_d[name]
            table_d[name] = (
                [a * value for a in amp] if isinstance(amp, (list, tuple)) else amp * value
            )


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
    """

    run_id: str
    sample: int
    controller: str
    seed: int
    values: Mapping[str, Any]
    scenario: Mapping[str, Any]
    source: str = ""


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep.

    Attributes:
        base: The base scenario.
        parameters: The swept parameters, in file order.
        samples: Number of samples.
        seed: Seed of every draw: sample ``i`` depends only on ``(seed, i)``.
        controllers: Run every sample under each of these (empty: the scenario's).
        duration: Override of ``control.duration`` [s] (None: the scenario's).
        worst: Worst runs per controller written as scenario files.
        source: The sweep file.
        table: The ``[parameters]`` table as read (for the fingerprint).
    """

    base: Scenario
    parameters: tuple[Parameter, ...]
    samples: int
    seed: int = 0
    controllers: tuple[str, ...] = ()
    duration: float | None = None
    worst: int = 5
    source: str = ""
    table: Mapping[str, Any] = field(default_factory=dict)

    @property
    def grid(self) -> tuple[Parameter, ...]:
        """The grid parameters."""
        return tuple(p for p in self.parameters if p.dist is not None and p.dist.kind == "grid")

    @property
    def grid_size(self) -> int:
        """Number of grid points (1 without grid parameters)."""
        return math.prod(len(p.dist.values) for p in self.grid if p.dist is not None)

    def with_overrides(
        self, *, samples: int | None = None, duration: float | None = None, seed: int | None = None
    ) -> SweepSpec:
        """A copy with the command line's overrides.

        Args:
            samples: Number of samples.
            duration: Run length [s].
            seed: Sweep seed.

        Returns:
            The new spec.

        Raises:
            SweepError: If a value is out of range.
        """
        changes: dict[str, Any] = {}
        if samples is not None:
            changes["samples"] = _check_samples(samples, "--samples")
        if duration is not None:
            changes["duration"] = _check_duration(duration, "--duration")
        if seed is not None:
            changes["seed"] = _check_int(seed, "--seed")
        return replace(self, **changes) if changes else self

    def base_data(self) -> dict[str, Any]:
        """The base scenario as plain tables, without ``source``."""
        data = self.base.to_dict()
        data.pop("source", None)
        return data

    def fingerprint(self) -> dict[str, Any]:
        """What the runs depend on (everything but the sample count and the outputs).

        Returns:
            A JSON-ready dict with a ``hash`` over the rest.
        """
        parts: dict[str, Any] = {
            "base": self.base_data(),
            "parameters": _plain(self.table),
            "seed": self.seed,
            "controllers": list(self.controllers),
            "duration": self.duration,
        }
        text = json.dumps(parts, sort_keys=True, default=str)
        parts["hash"] = hashlib.sha256(text.encode()).hexdigest()[:16]
        return parts

    def values(self, sample: int) -> dict[str, Any]:
        """The sampled values of one sample.

        Args:
            sample: Sample id.

        Returns:
            Column -> value.
        """
        grid_index: dict[str, int] = {}
        rest = sample % self.grid_size
        for p in reversed(self.grid):
            assert p.dist is not None
            rest, grid_index[p.name] = divmod(rest, len(p.dist.values))
        return {
            p.name: p.value(self.seed, sample, grid_index.get(p.name, 0)) for p in self.parameters
        }

    def scenario_data(
        self,
        sample: int,
        controller: str | None = None,
        *,
        values: Mapping[str, Any] | None = None,
        base: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """The resolved scenario tables of one sample.

        Args:
            sample: Sample id.
            controller: Controller (None: the sampled or the base one).
            values: The sample's values, if already drawn (:meth:`values`).
            base: The base tables, if already made (:meth:`base_data`).

        Returns:
            Plain tables for :func:`~dffsm.scenario.scenario_from_dict`.
        """
        data = copy.deepcopy(dict(base) if base is not None else self.base_data())
        if values is None:
            values = self.values(sample)
        for p in self.parameters:
            p.apply(data, values[p.name])
        control = data["control"]
        if controller is not None:
            control["controller"] = controller
        if self.duration is not None:
            control["duration"] = self.duration
        control["seed"] = sample_seed(self.seed, sample)
        return data

    def tasks(self) -> list[RunTask]:
        """Every run of the sweep, sample by sample, controller by controller.

        Returns:
            The tasks.
        """
        out = []
        base = self.base_data()
        for i in range(self.samples):
            values = self.values(i)
            for c in self.controllers or (None,):
                data = self.scenario_data(i, c, values=values, base=base)
                name = str(data["control"]["controller"])
                out.append(
                    RunTask(
                        run_id=f"{i:05d}-{name}",
                        sample=i,
                        controller=name,
                        seed=int(data["control"]["seed"]),
                        values=values,
                        scenario=data,
                        source=self.base.source,
                    )
                )
        return out


def sample_seed(seed: int, sample: int) -> int:
    """The simulation seed of a sample (noise, random disturbances).

    Args:
        seed: The sweep's seed.
        sample: Sample id.

    Returns:
        A seed in ``[0, 2**31)`` that depends only on ``(seed, sample)``.
    """
    state = np.random.SeedSequence(seed, spawn_key=(sample,)).generate_state(1)[0]
    return int(state) >> 1


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _plain(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _check_int(value: Any, where: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool):
        raise SweepError(where, f"{value!r} must be an integer", value=value)
    return value


def _check_samples(value: Any, where: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        raise SweepError(where, f"{value!r} must be a positive integer (samples)", value=value)
    return value


def _check_duration(value: Any, where: str) -> float:
    if not (_is_number(value) and math.isfinite(value) and value > 0):
        raise SweepError(where, f"{value!r} must be a positive number of seconds", value=value)
    return float(value)


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file.

    Args:
        path: The TOML file.

    Returns:
        The sweep.

    Raises:
        SweepError: If it is missing, not TOML or not valid.
    """
    path = Path(path)
    if not path.is_file():
        raise SweepError(str(path), "sweep file does not exist")
    try:
        data = read_toml(path)
    except TomlError as exc:
        raise SweepError(str(path), f"not valid TOML: {exc}") from exc
    return sweep_from_dict(data, str(path))


def sweep_from_dict(
    data: Mapping[str, Any], source: str = "<dict>", base: Scenario | None = None
) -> SweepSpec:
    """Validate a sweep given as tables.

    Args:
        data: ``{"sweep": {...}, "parameters": {...}}`` as read from TOML.
        source: Where it came from (``sweep.base`` is relative to its folder).
        base: The base scenario, instead of ``sweep.base``.

    Returns:
        The sweep.

    Raises:
        SweepError: On an unknown key, an unknown distribution, a parameter the
            scenario does not have, a bad value or a bad base scenario.
    """
    for key in data:
        if key not in ("sweep", "parameters"):
            raise SweepError(
                key,
                "unknown table; valid tables: sweep, parameters",
                value=key,
                valid=("sweep", "parameters"),
            )
    table = data.get("sweep")
    if not isinstance(table, Mapping):
        raise SweepError("sweep", "give a [sweep] table (base = the scenario file, samples, ...)")
    for key in table:
        if key not in SWEEP_KEYS:
            raise SweepError(
                f"sweep.{key}",
                f"unknown key; valid keys: {', '.join(SWEEP_KEYS)}",
                value=key,
                valid=SWEEP_KEYS,
            )
    if base is None:
        name = table.get("base")
        if not isinstance(name, str) or not name:
            raise SweepError("sweep.base", 'give the base scenario file (base = "paper.toml")')
        folder = Path(source).parent if source and not source.startswith("<") else Path(".")
        try:
            base = load_scenario(folder / name)
        except ScenarioError as exc:
            raise SweepError("sweep.base", f"the base scenario is not valid: {exc}") from exc
    elif "base" in table:
        raise SweepError("sweep.base", "the base scenario is given twice")
    controllers = table.get("controllers", [])
    if not isinstance(controllers, list):
        raise SweepError("sweep.controllers", f"{controllers!r} must be a list of controllers")
    for c in controllers:
        if c not in CONTROLLERS:
            raise SweepError(
                "sweep.controllers",
                f"{c!r} is not a controller; choose among: {', '.join(CONTROLLERS)}",
                value=c,
                valid=tuple(CONTROLLERS),
            )
    if len(set(controllers)) != len(controllers):
        raise SweepError("sweep.controllers", f"{controllers!r} names a controller twice")
    duration = table.get("duration")
    if duration is not None:
        duration = _check_duration(duration, "sweep.duration")
    seed = _check_int(table.get("seed", 0), "sweep.seed")
    worst = table.get("worst", 5)
    if not isinstance(worst, int) or isinstance(worst, bool) or worst < 0:
        raise SweepError("sweep.worst", f"{worst!r} must be an integer >= 0", value=worst)
    ptable = data.get("parameters", {})
    if not isinstance(ptable, Mapping):
        raise SweepError("parameters", f"expected a table, got {ptable!r}")
    builder = _ParameterBuilder(base)
    params = builder.parse(ptable)
    names = [p.name for p in params]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise SweepError(f"parameters.{dupes[0]}", "is given twice", value=dupes[0])
    if controllers and any(p.path == ("control", "controller") for p in params):
        raise SweepError(
            "parameters.control.controller",
            "sample the controller or list sweep.controllers, not both",
        )
    spec = SweepSpec(
        base=base,
        parameters=tuple(params),
        samples=1,
        seed=seed,
        controllers=tuple(controllers),
        duration=duration,
        worst=worst,
        source=source,
        table=ptable,
    )
    if "samples" in table:
        samples = _check_samples(table["samples"], "sweep.samples")
    elif spec.grid:
        samples = spec.grid_size
    else:
        raise SweepError("sweep.samples", "give the number of samples (or grid parameters)")
    spec = replace(spec, samples=samples)
    # the constants alone must give a valid scenario
    consts = copy.deepcopy(spec.base_data())
    for p in params:
        if p.dist is None:
            p.apply(consts, p.constant)
    try:
        scenario_from_dict(consts, base.source)
    except ScenarioError as exc:
        raise SweepError("parameters", f"the constants give an invalid scenario: {exc}") from exc
    return spec


class _ParameterBuilder:
    """Turns the ``[parameters]`` table into :class:`Parameter` objects."""

    def __init__(self, base: Scenario) -> None:
        self.base = base
        data = base.to_dict()
        data.pop("source", None)
        self.data = data
        self._bodies: tuple[str, ...] | None = None

    @property
    def bodies(self) -> tuple[str, ...]:
        if self._bodies is None:
            self._bodies = robot_bodies(self.base)
        return self._bodies

    def parse(self, table: Mapping[str, Any], prefix: tuple[str, ...] = ()) -> list[Parameter]:
        out: list[Parameter] = []
        for key, value in table.items():
            parts = prefix + tuple(str(key).split("."))
            where = "parameters." + ".".join(parts)
            if isinstance(value, Mapping):
                if "dist" in value:
                    out.extend(self.make(parts, value))
                elif value and set(value) <= _ALL_DIST_KEYS:
                    raise SweepError(
                        where,
                        "a distribution needs dist = one of: " + ", ".join(DISTRIBUTIONS),
                        valid=tuple(DISTRIBUTIONS),
                    )
                else:
                    out.extend(self.parse(value, parts))
            else:
                out.extend(self.make(parts, None, value))
        return out

    def make(
        self, parts: tuple[str, ...], spec: Mapping[str, Any] | None, constant: Any = None
    ) -> list[Parameter]:
        where = "parameters." + ".".join(parts)
        root = parts[0]
        if root not in SCENARIO_TABLES:
            raise SweepError(
                where,
                f"{root!r} is not a scenario table; valid tables: {', '.join(SCENARIO_TABLES)}",
                value=root,
                valid=SCENARIO_TABLES,
            )
        if parts == ("control", "seed"):
            raise SweepError(where, "each run's seed is set from (sweep.seed, sample id)")
        dist = None if spec is None else _distribution(spec, where)
        each = bool(spec.get("each", False)) if spec is not None else False
        if tuple(parts[:2]) in SCALE_TABLES:
            return self._scale(parts, dist, constant, each, where)
        if each:
            raise SweepError(
                f"{where}.each",
                "each = true applies to scale tables only: "
                + ", ".join(".".join(s) for s in SCALE_TABLES),
            )
        if parts == ("disturbance", "scale"):
            kind = self.data["disturbance"].get("type", "none")
            if kind not in AMPLITUDE_FIELDS:
                raise SweepError(
                    where, f"the base scenario's disturbance is {kind!r}: no amplitude to scale"
                )
            if dist is not None and dist.kind in ("choice", "grid"):
                _numbers(dist.values, where)
            elif dist is None and not _is_number(constant):
                raise SweepError(where, f"{constant!r} must be a number (a factor)")
            return [Parameter(".".join(parts), "disturbance", parts, dist, constant, 1.0)]
        path, base_value = self._walk(parts, where)
        if dist is not None:
            numeric = dist.kind in ("uniform", "loguniform", "normal") or dist.relative
            if numeric and not _is_number(base_value):
                raise SweepError(
                    where,
                    f"is {base_value!r} in the base scenario, not a number: "
                    'use dist = "choice" or "grid"',
                    value=base_value,
                )
            if dist.kind == "normal" and dist.mean is None and not _is_number(base_value):
                raise SweepError(f"{where}.mean", "give the mean")
            if dist.relative and dist.kind in ("choice", "grid"):
                _numbers(dist.values, where)
            if parts == ("control", "controller") and dist.kind in ("choice", "grid"):
                for c in dist.values:
                    if c not in CONTROLLERS:
                        raise SweepError(
                            where,
                            f"{c!r} is not a controller; choose among: {', '.join(CONTROLLERS)}",
                            value=c,
                            valid=tuple(CONTROLLERS),
                        )
        return [Parameter(".".join(parts), "field", path, dist, constant, base_value)]

    def _walk(self, parts: tuple[str, ...], where: str) -> tuple[tuple[str | int, ...], Any]:
        node: Any = self.data
        path: list[str | int] = []
        for i, part in enumerate(parts):
            here = ".".join(parts[:i]) or "the scenario"
            if isinstance(node, Mapping):
                if part not in node:
                    raise SweepError(
                        where,
                        f"the scenario has no {'.'.join(parts[: i + 1])}; "
                        f"{here} has: {', '.join(map(str, node)) or '(nothing)'}",
                        value=part,
                        valid=tuple(node),
                    )
                path.append(part)
                node = node[part]
            elif isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise SweepError(
                        where,
                        f"{here} is a list of {len(node)} entries: index it with 0 to "
                        f"{len(node) - 1}, not {part!r}",
                        value=part,
                    )
                path.append(int(part))
                node = node[int(part)]
            else:
                raise SweepError(
                    where, f"{here} is a value ({node!r}); it has no {part!r}", value=part
                )
        return tuple(path), node

    def _scale(
        self,
        parts: tuple[str, ...],
        dist: Distribution | None,
        constant: Any,
        each: bool,
        where: str,
    ) -> list[Parameter]:
        if len(parts) > 3:
            raise SweepError(where, "a scale table entry is TABLE.KEY.BODY (or a pattern)")
        pattern = parts[2] if len(parts) == 3 else "*"
        bodies = self.bodies
        hits = tuple(fnmatch.filter(bodies, pattern))
        if not hits:
            raise SweepError(
                where,
                f"{pattern!r} matches no body; bodies: {', '.join(bodies)}",
                value=pattern,
                valid=bodies,
            )
        table, key = parts[0], parts[1]
        base_scale = self.data[table][key]
        resolved = expand_scales(base_scale, bodies, f"{table}.{key}")
        factors = {
            b: float(resolved.get(b, 1.0) if isinstance(resolved, Mapping) else resolved)
            for b in bodies
        }
        if dist is not None and dist.kind in ("choice", "grid"):
            _numbers(dist.values, where)
        elif dist is None and not _is_number(constant):
            raise SweepError(where, f"{constant!r} must be a number (a scale factor)")
        prefix = f"{table}.{key}"
        groups = [(b,) for b in hits] if each else [hits]
        out = []
        for group in groups:
            name = f"{prefix}.{group[0]}" if each else f"{prefix}.{pattern}"
            out.append(
                Parameter(
                    name,
                    "scale",
                    (table, key, group[0] if each else pattern),
                    dist,
                    constant,
                    {b: factors[b] for b in group},
                    group,
                )
            )
        if dist is not None and dist.kind == "normal" and dist.mean is None and not dist.relative:
            for p in out:
                if p._base_number() is None:
                    raise SweepError(
                        f"{where}.mean",
                        "the bodies it covers have different base factors: give the mean",
                    )
        return out


def _numbers(values: Sequence[Any], where: str) -> None:
    for v in values:
        if not _is_number(v):
            raise SweepError(f"{where}.values", f"{v!r} must be a number", value=v)


def _distribution(spec: Mapping[str, Any], where: str) -> Distribution:
    kind = spec["dist"]
    if kind not in DISTRIBUTIONS:
        raise SweepError(
            f"{where}.dist",
            f"unknown distribution {kind!r}; choose one of: {', '.join(DISTRIBUTIONS)}",
            value=kind,
            valid=tuple(DISTRIBUTIONS),
        )
    valid = _COMMON_KEYS + DISTRIBUTIONS[kind]
    for key in spec:
        if key not in valid:
            raise SweepError(
                f"{where}.{key}",
                f"unknown key for a {kind} distribution; valid keys: {', '.join(valid)}",
                value=key,
                valid=valid,
            )

    def number(key: str, required: bool) -> float | None:
        if key not in spec:
            if required:
                raise SweepError(f"{where}.{key}", f"a {kind} distribution needs {key}")
            return None
        v = spec[key]
        if not (_is_number(v) and math.isfinite(v)):
            raise SweepError(f"{where}.{key}", f"{v!r} must be a finite number", value=v)
        return float(v)

    for flag in ("relative", "each"):
        if flag in spec and not isinstance(spec[flag], bool):
            raise SweepError(f"{where}.{flag}", f"{spec[flag]!r} must be true or false")
    seed = spec.get("seed")
    if seed is not None:
        _check_int(seed, f"{where}.seed")
    relative = bool(spec.get("relative", False))
    if kind in ("uniform", "loguniform"):
        low, high = number("low", True), number("high", True)
        assert low is not None and high is not None
        if low > high:
            raise SweepError(where, f"low = {low:g} is above high = {high:g}", value=(low, high))
        if kind == "loguniform" and low <= 0:
            raise SweepError(f"{where}.low", f"{low:g} must be > 0 for a loguniform", value=low)
        return Distribution(kind, low=low, high=high, relative=relative, seed=seed)
    if kind == "normal":
        std = number("std", True)
        assert std is not None
        if std < 0:
            raise SweepError(f"{where}.std", f"{std:g} must be >= 0", value=std)
        low, high = number("low", False), number("high", False)
        if low is not None and high is not None and low > high:
            raise SweepError(where, f"low = {low:g} is above high = {high:g}", value=(low, high))
        return Distribution(
            kind,
            low=low,
            high=high,
            mean=number("mean", False),
            std=std,
            relative=relative,
            seed=seed,
        )
    values = spec.get("values")
    if not isinstance(values, list) or not values:
        raise SweepError(f"{where}.values", f"a {kind} needs a non-empty list of values")
    weights: tuple[float, ...] = ()
    if "weights" in spec:
        w = spec["weights"]
        if (
            not isinstance(w, list)
            or len(w) != len(values)
            or not all(_is_number(x) and x >= 0 for x in w)
            or not sum(w) > 0
        ):
            raise SweepError(
                f"{where}.weights",
                f"{w!r} must be {len(values)} non-negative numbers, not all zero",
                value=w,
            )
        weights = tuple(float(x) for x in w)
    return Distribution(kind, values=tuple(values), weights=weights, relative=relative, seed=seed)


def robot_bodies(scenario: Scenario) -> tuple[str, ...]:
    """The body names of a scenario's robot (for scale-table patterns).

    Args:
        scenario: The scenario.

    Returns:
        Body names, base first.
    """
    from ..model.robot import load_robot

    rc = scenario.robot
    return load_robot(
        _robot_path(scenario),
        root=rc.root,
        end_effectors=rc.end_effectors,
        task="position",
        xacro_args=dict(rc.xacro_args) or None,
    ).body_names


def _robot_path(scenario: Scenario | Mapping[str, Any], source: str = "") -> str:
    """The robot file as the simulation resolves it (relative to the scenario's folder)."""
    if isinstance(scenario, Scenario):
        path, source = scenario.robot.path, scenario.source
    else:
        path = str(scenario["robot"]["path"])
    folder = Path(source).parent if source and not source.startswith("<") else Path(".")
    candidate = folder / path
    return str(candidate.resolve()) if candidate.exists() else path


# ---------------------------------------------------------------------------------------------
# one run


def run_metrics(result: Any, controller: str) -> dict[str, float]:
    """The sweep's metrics of one run.

    Args:
        result: A :class:`~dffsm.results.Result` (possibly partial, after a divergence).
        controller: The controller's name (the observer error is NaN without an observer).

    Returns:
        ``rms_<ee>_m`` and ``max_<ee>_m`` (tracking error after the transient, per
        arm), ``rms_m`` (the worse arm's RMS), ``max_tau_Nm``, ``rms_tau_Nm``
        (RMS of ``||tau||`` after the transient), ``observer_error_Nm`` (mean
        ``||delta - delta_hat||`` after the transient), ``max_momentum``,
        ``wall_time_s`` (the control loop) and ``simulated_s``.
    """
    s = result.summary()
    out: dict[str, float] = {}
    for ee, e in s["tracking_error_m"].items():
        out[f"rms_{ee}_m"] = e["rms_after_transient"]
        out[f"max_{ee}_m"] = e["max_after_transient"]
    out[RANK_METRIC] = max(e["rms_after_transient"] for e in s["tracking_error_m"].values())
    transient = float(result.info.get("transient", 0.0))
    after = result.t >= transient
    if not after.any():
        after = np.ones_like(result.t, dtype=bool)
    out["max_tau_Nm"] = s["max_abs_tau_Nm"]
    out["rms_tau_Nm"] = float(np.sqrt(np.mean(np.sum(np.square(result.tau[after]), axis=1))))
    has_observer = controller in ("adsc-smdo", "adsc-smdo-fixed")
    out["observer_error_Nm"] = (
        s["observer_error_Nm"]["mean_after_transient"] if has_observer else float("nan")
    )
    out["max_momentum"] = s["max_abs_momentum"]
    out["wall_time_s"] = s["wall_time_s"]
    out["simulated_s"] = s["simulated_time_s"]
    return out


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
            metrics = run_metrics(result, task.controller)
        except Exception as exc:  # noqa: BLE001
            status, error = "error", f"metrics: {type(exc).__name__}: {exc}"
    return {
        "run_id": task.run_id,
        "sample": task.sample,
        "controller": task.controller,
        "seed": task.seed,
        "values": _plain(task.values),
        "status": status,
        "error": error,
        "diverged_at_s": diverged_at,
        "metrics": metrics,
        "run_time_s": run_time,
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "finished_at": time.time(),
        "scenario": _plain(task.scenario),
        "source": task.source,
    }


# ---------------------------------------------------------------------------------------------
# executors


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
                yield task, execute(task)

    def _run_pool(
        self, tasks: Sequence[RunTask]
    ) -> Iterator[tuple[RunTask, dict[str, Any] | Exception]]:
        assert self._pool is not None
        futures = {self._pool.submit(execute, t): t for t in tasks}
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


# ---------------------------------------------------------------------------------------------
# the sweep


@dataclass(frozen=True)
class SweepReport:
    """What one invocation of a sweep did.

    Attributes:
        out: The output folder.
        total: Runs in the sweep.
        finished: Runs with a record (now).
        new: Runs done by this invocation.
        skipped: Runs skipped because they had a record (``resume``).
        lost: Runs lost to a dead worker or an interruption (no record; resume reruns them).
        status: Status -> number of runs with a record.
        wall_s: Wall time of this invocation's runs [s].
        slots: Runs that could go on at once.
        run_time_s: Sum of this invocation's run times (build + simulate) [s].
        interrupted: Whether it was interrupted.
    """

    out: Path
    total: int
    finished: int
    new: int
    skipped: int
    lost: int
    status: Mapping[str, int]
    wall_s: float
    slots: int
    run_time_s: float
    interrupted: bool = False

    @property
    def runs_per_minute(self) -> float:
        """This invocation's throughput."""
        return 60.0 * self.new / self.wall_s if self.wall_s > 0 else float("nan")

    @property
    def overhead(self) -> float:
        """Share of the busy slots' time not spent in runs: ``1 - sum(run) / (wall x slots)``.

        Only slots that had a run count (``min(slots, new)``).
        """
        busy = min(self.slots, self.new)
        if busy == 0 or self.wall_s <= 0:
            return float("nan")
        return 1.0 - self.run_time_s / (self.wall_s * busy)

    @property
    def complete(self) -> bool:
        """Whether every run has a record."""
        return self.finished == self.total


def _runs_dir(out: Path) -> Path:
    return out / "runs"


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _write_json(path: Path, data: Any) -> None:
    text = json.dumps(data, indent=1, default=_json_default) + "\n"
    write_atomic(path, lambda fh: fh.write(text))


def _json_default(obj: object) -> object:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def _check_state(spec: SweepSpec, out: Path, resume: bool) -> dict[str, Any]:
    """Check the folder against the sweep; return the state to write."""
    finger = spec.fingerprint()
    state_path = out / "sweep.json"
    state = _read_json(state_path) if state_path.exists() else None
    runs = list(_runs_dir(out).glob("*.json")) if _runs_dir(out).is_dir() else []
    if state is not None and resume:
        old = state.get("fingerprint", {})
        if old.get("hash") != finger["hash"]:
            changed = [k for k in finger if k != "hash" and old.get(k) != finger[k]]
            raise SweepError(
                str(out),
                "holds another sweep; it differs in: "
                + (", ".join(changed) or "its fingerprint")
                + " (only samples may change on --resume)",
                value=changed,
            )
    elif runs and not resume:
        raise SweepError(
            str(out),
            f"already holds {len(runs)} run records; pass --resume to finish that sweep "
            "or choose another --out",
            value=len(runs),
        )
    elif runs and state is None:
        raise SweepError(str(out), "holds run records but no sweep.json: not a sweep folder")
    invocations = list(state.get("invocations", [])) if state and resume else []
    return {
        "format": 1,
        "source": spec.source,
        "samples": spec.samples,
        "worst": spec.worst,
        "fingerprint": finger,
        "invocations": invocations,
    }


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    quiet: bool = False,
    plots: bool = True,
) -> SweepReport:
    """Run a sweep into a folder (see the module's docstring for what it holds).

    Args:
        spec: The sweep.
        out: Output folder.
        workers: Local processes (None: every core; 0: in this process).
        scheduler: Dask scheduler address, instead of local processes.
        resume: Skip the runs that have a record (the folder must hold the same sweep).
        quiet: No line per run on stderr.
        plots: Draw the PNG figures.

    Returns:
        What was done.

    Raises:
        SweepError: If the folder holds another sweep (or runs, without ``resume``).
    """
    out = Path(out)
    state = _check_state(spec, out, resume)
    runs_dir = _runs_dir(out)
    runs_dir.mkdir(parents=True, exist_ok=True)
    tasks = spec.tasks()
    done = {p.stem for p in runs_dir.glob("*.json")} if resume else set()
    pending = [t for t in tasks if t.run_id not in done]
    skipped = len(tasks) - len(pending)
    _write_json(out / "sweep.json", state)
    new, lost, run_time, interrupted = 0, 0, 0.0, False
    start = time.perf_counter()
    slots = 1
    with Executor(workers, scheduler) as ex:
        slots = ex.slots
        if not quiet:
            print(
                f"sweep: {len(tasks)} runs ({skipped} already done) on {ex.description}",
                file=sys.stderr,
                flush=True,
            )
        try:
            for task, rec in ex.run(pending):
                if isinstance(rec, Exception):
                    lost += 1
                    if not quiet:
                        hint = ""
                        if isinstance(rec, BrokenProcessPool) and lost == 1:
                            hint = (
                                " (a worker process died; a script that runs a sweep must "
                                'guard it with `if __name__ == "__main__":`, as the '
                                "workers are spawned)"
                            )
                        print(
                            f"  {task.run_id}: lost ({rec!r}); rerun with --resume{hint}",
                            file=sys.stderr,
                        )
                    continue
                rec["fingerprint"] = state["fingerprint"]["hash"]
                _write_json(runs_dir / f"{task.run_id}.json", rec)
                new += 1
                run_time += float(rec["run_time_s"])
                if not quiet:
                    _progress(rec, skipped + new, len(tasks))
        except KeyboardInterrupt:
            interrupted = ex.abort = True
    wall = time.perf_counter() - start
    records = _records(out, tasks)
    lost = len(tasks) - len(records) if interrupted else lost
    status: dict[str, int] = {}
    for rec in records:
        status[rec["status"]] = status.get(rec["status"], 0) + 1
    report = SweepReport(
        out=out,
        total=len(tasks),
        finished=len(records),
        new=new,
        skipped=skipped,
        lost=lost,
        status=status,
        wall_s=wall,
        slots=slots,
        run_time_s=run_time,
        interrupted=interrupted,
    )
    state["invocations"].append(
        {
            "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "executor": "dask" if scheduler else "local",
            "slots": slots,
            "new": new,
            "skipped": skipped,
            "lost": lost,
            "wall_s": wall,
            "run_time_s": run_time,
            "runs_per_minute": report.runs_per_minute,
            "overhead": report.overhead,
        }
    )
    _write_json(out / "sweep.json", state)
    _write_outputs(spec, out, records, plots=plots and not interrupted)
    return report


def _progress(rec: Mapping[str, Any], k: int, n: int) -> None:
    metric = rec["metrics"].get(RANK_METRIC)
    err = f"rms {1e3 * metric:9.3f} mm" if metric is not None else " " * 16
    tail = f"  {rec['error']}" if rec["error"] else ""
    print(
        f"[{k:>{len(str(n))}d}/{n}] {rec['run_id']:<20s} {rec['status']:<8s} {err} "
        f"{rec['run_time_s']:7.2f} s{tail}",
        file=sys.stderr,
        flush=True,
    )


def _records(out: Path, tasks: Sequence[RunTask]) -> list[dict[str, Any]]:
    """The records of the sweep's tasks that exist, in task order."""
    runs_dir = _runs_dir(out)
    records = []
    for task in tasks:
        rec = _read_json(runs_dir / f"{task.run_id}.json")
        if rec is not None:
            records.append(rec)
    return records


def _columns(spec: SweepSpec, records: Sequence[Mapping[str, Any]]) -> list[str]:
    metrics: list[str] = []
    for rec in records:
        for key in rec["metrics"]:
            if key not in metrics:
                metrics.append(key)
    head = ["run_id", "sample", "controller", "seed", "status"]
    return (
        head
        + [p.name for p in spec.parameters]
        + metrics
        + ["run_time_s", "diverged_at_s", "error"]
    )


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return str(value)


def _parse_cell(text: str) -> Any:
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _table_text(spec: SweepSpec, records: Sequence[Mapping[str, Any]]) -> str:
    columns = _columns(spec, records)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for rec in records:
        flat = {**rec, **rec["values"], **rec["metrics"]}
        writer.writerow([_cell(flat.get(c)) for c in columns])
    return buf.getvalue()


def load_table(out: str | Path) -> list[dict[str, Any]]:
    """Read a sweep's ``sweep.csv``.

    Args:
        out: The sweep folder.

    Returns:
        One dict per run; numbers as int or float, empty cells as None.

    Raises:
        SweepError: If there is no table.
    """
    path = Path(out) / "sweep.csv"
    if not path.is_file():
        raise SweepError(str(out), "has no sweep.csv (run the sweep first)")
    with path.open(newline="") as fh:
        return [{k: _parse_cell(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def _ranked(records: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """Runs with a result, worst first: divergences (earliest first), then by RMS error."""

    def key(rec: Mapping[str, Any]) -> tuple[int, float]:
        if rec["status"] == "diverged":
            return (0, float(rec["diverged_at_s"] or 0.0))
        value = rec["metrics"].get(RANK_METRIC, float("nan"))
        return (1, -value if math.isfinite(value) else 0.0)

    return sorted((r for r in records if r["status"] != "error"), key=key)


def _write_outputs(
    spec: SweepSpec, out: Path, records: Sequence[Mapping[str, Any]], *, plots: bool
) -> None:
    text = _table_text(spec, records)
    write_atomic(out / "sweep.csv", lambda fh: fh.write(text))
    controllers = list(dict.fromkeys(r["controller"] for r in records))
    worst: dict[str, list[Mapping[str, Any]]] = {}
    worst_dir = out / "worst"
    keep = set()
    for c in controllers:
        worst[c] = _ranked([r for r in records if r["controller"] == c])[: spec.worst]
        for rec in worst[c]:
            worst_dir.mkdir(exist_ok=True)
            header = (
                f"Run {rec['run_id']} of the sweep {spec.source or '(in memory)'} "
                f"(sample {rec['sample']}, seed {rec['seed']}, {rec['status']}).\n"
                f"Replay with: dffsm run {worst_dir / (rec['run_id'] + '.toml')} --out OUT"
            )
            _export(rec, worst_dir / f"{rec['run_id']}.toml", header)
            keep.add(f"{rec['run_id']}.toml")
    if worst_dir.is_dir():  # a resumed sweep with other samples: drop the stale ones
        for stale in worst_dir.glob("*.toml"):
            if stale.name not in keep:
                stale.unlink()
    summary = _summary_markdown(spec, out, records, controllers, worst)
    write_atomic(out / "summary.md", lambda fh: fh.write(summary))
    if plots and records:
        from ..playback.plots import _pyplot, _save

        _error_plots(_pyplot(), _save, out, records, controllers, _error_label(records))


def _export(rec: Mapping[str, Any], path: Path, header: str) -> Path:
    data = dict(rec["scenario"])
    data["name"] = f"{data.get('name', 'sweep')}-{rec['run_id']}"
    return write_scenario(data, path, header, str(rec.get("source", "")))


def export_run(out: str | Path, run_id: str, path: str | Path) -> Path:
    """Write the resolved scenario of any run of a sweep, to replay it with ``dffsm run``.

    Args:
        out: The sweep folder.
        run_id: The run (``"00017-adsc"``, as in ``sweep.csv``).
        path: The TOML file to write.

    Returns:
        The path written.

    Raises:
        SweepError: If the folder has no such run.
    """
    out = Path(out)
    rec = _read_json(_runs_dir(out) / f"{run_id}.json")
    if rec is None:
        known = sorted(p.stem for p in _runs_dir(out).glob("*.json"))
        raise SweepError(
            str(out),
            f"has no run {run_id!r}; runs: "
            + (", ".join(known[:6]) + (", ..." if len(known) > 6 else "") or "(none)"),
            value=run_id,
        )
    header = (
        f"Run {rec['run_id']} of the sweep in {out} (sample {rec['sample']}, seed {rec['seed']}, "
        f"{rec['status']})."
    )
    return _export(rec, Path(path), header)


def _summary_markdown(
    spec: SweepSpec,
    out: Path,
    records: Sequence[Mapping[str, Any]],
    controllers: Sequence[str],
    worst: Mapping[str, Sequence[Mapping[str, Any]]],
) -> str:
    lines = [
        f"# Sweep {spec.source or ''}",
        "",
        f"{len(records)} runs of {spec.samples} samples (seed {spec.seed}) on "
        f"{spec.base.source or spec.base.name}; errors: {_error_label(records)}, the worse arm.",
        "",
        "| controller | runs | ok | diverged | failed | median [mm] | p90 [mm] | max [mm] "
        "| median max tau [N m] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for c in controllers:
        rs = [r for r in records if r["controller"] == c]
        ok = [r for r in rs if r["status"] == "ok"]
        err = np.array([r["metrics"][RANK_METRIC] for r in ok]) * 1e3
        tau = np.array([r["metrics"]["max_tau_Nm"] for r in ok])
        n_div = sum(r["status"] == "diverged" for r in rs)
        n_err = sum(r["status"] == "error" for r in rs)
        stats = (
            [
                f"{np.median(err):.4g}",
                f"{np.percentile(err, 90):.4g}",
                f"{err.max():.4g}",
                f"{np.median(tau):.4g}",
            ]
            if len(ok)
            else ["-"] * 4
        )
        lines.append(
            f"| {c} | {len(rs)} | {len(ok)} | {n_div} | {n_err} | " + " | ".join(stats) + " |"
        )
    lines += ["", "## Worst runs", "", "Replay one with `dffsm run worst/RUN.toml --out OUT`.", ""]
    lines += ["| run | sample | seed | status | rms [mm] | scenario |", "|---|---|---|---|---|---|"]
    for c in controllers:
        for rec in worst.get(c, ()):
            value = rec["metrics"].get(RANK_METRIC)
            rms = f"{1e3 * value:.4g}" if value is not None else "-"
            lines.append(
                f"| {rec['run_id']} | {rec['sample']} | {rec['seed']} | {rec['status']} | {rms} "
                f"| worst/{rec['run_id']}.toml |"
            )
    failed = [r for r in records if r["status"] == "error"]
    if failed:
        lines += ["", "## Failed runs", ""]
        lines += [f"- {r['run_id']} (seed {r['seed']}): {r['error']}" for r in failed]
    return "\n".join(lines) + "\n"


def _arms(metrics: Mapping[str, Any]) -> list[str]:
    """End-effector names in a run's metrics (``rms_<ee>_m``)."""
    return [
        k[4:-2] for k in metrics if k.startswith("rms_") and k.endswith("_m") and k != RANK_METRIC
    ]


def _error_label(records: Sequence[Mapping[str, Any]]) -> str:
    """What the error metric is: after the transient, or the whole run for short runs."""
    short = all(
        r["metrics"].get("simulated_s", 0.0) <= r["scenario"]["control"]["transient"]
        for r in records
        if r["metrics"]
    )
    return "RMS tracking error " + (
        "(runs within the transient: whole run)" if short else "after the transient"
    )


def _error_plots(
    plt: Any,
    save: Any,
    out: Path,
    records: Sequence[Mapping[str, Any]],
    controllers: list[str],
    label: str,
) -> None:
    arms = next((a for a in (_arms(r["metrics"]) for r in records) if a), [])
    if not arms:
        return
    labels = []
    data: dict[str, list[np.ndarray]] = {a: [] for a in arms}
    for c in controllers:
        rs = [r for r in records if r["controller"] == c]
        ok = [r for r in rs if r["status"] == "ok"]
        bad = len(rs) - len(ok)
        labels.append(f"{c}\n({len(ok)} ok" + (f", {bad} failed)" if bad else ")"))
        for a in arms:
            data[a].append(np.array([1e3 * r["metrics"][f"rms_{a}_m"] for r in ok]))
    fig, axes = plt.subplots(1, len(arms), figsize=(4.5 * len(arms) + 1, 4.2), squeeze=False)
    for ax, a in zip(axes[0], arms, strict=True):
        present = [i for i, d in enumerate(data[a]) if len(d)]
        spread = [i for i in present if len(data[a][i]) > 1 and np.ptp(data[a][i]) > 0]
        if spread:  # a kernel density needs two distinct values
            ax.violinplot([data[a][i] for i in spread], positions=spread, showextrema=False)
        if present:
            ax.boxplot([data[a][i] for i in present], positions=present, widths=0.25)
        ax.set_xticks(range(len(controllers)), labels, fontsize="small")
        ax.set_yscale("log")
        ax.set_ylabel(f"{label} [mm]", fontsize="small")
        ax.set_title(f"arm {a}")
        ax.grid(True, which="both", axis="y", alpha=0.4)
    fig.suptitle("tracking error over the sweep, by controller")
    fig.tight_layout()
    save(fig, out / "errors_box.png")
    fig, axes = plt.subplots(1, len(arms), figsize=(4.5 * len(arms) + 1, 4.2), squeeze=False)
    for ax, a in zip(axes[0], arms, strict=True):
        for k, c in enumerate(controllers):
            rs = [r for r in records if r["controller"] == c]
            values = np.sort(data[a][k])
            if not len(rs) or not len(values):
                continue
            # failed runs count as an infinite error: the curve tops out below 1
            frac = np.arange(1, len(values) + 1) / len(rs)
            ax.step(values, frac, where="post", color=f"C{k}", label=c)
        ax.set_xscale("log")
        ax.set_ylim(0, 1.02)
        ax.set_xlabel(f"{label} [mm]", fontsize="small")
        ax.set_ylabel("fraction of runs")
        ax.set_title(f"arm {a}")
        ax.grid(True, which="both", alpha=0.4)
        ax.legend(fontsize="small", loc="lower right")
    fig.suptitle("cumulative distribution of the tracking error")
    fig.tight_layout()
    save(fig, out / "errors_cdf.png")


def write_scenario(
    data: Mapping[str, Any], path: str | Path, header: str = "", source: str = ""
) -> Path:
    """Write scenario tables as a TOML file that :func:`~dffsm.scenario.load_scenario` reads.

    ``None`` values are left out (the scenario's default), ``source`` is dropped,
    and a robot file relative to ``source``'s folder is made absolute.

    Args:
        data: The scenario as plain tables (``Scenario.to_dict()``).
        path: The file to write (atomically).
        header: Comment lines at the top.
        source: The file the tables came from.

    Returns:
        The path written.

    Raises:
        DffsmError: If tomli-w is not installed.
    """
    try:
        tomli_w = importlib.import_module("tomli_w")
    except ImportError as exc:  # pragma: no cover - a dependency
        raise DffsmError("writing scenario files needs tomli-w: pip install tomli-w") from exc
    tables = _drop_none(_plain(dict(data)))
    tables.pop("source", None)
    robot = tables.get("robot")
    if isinstance(robot, dict) and "path" in robot:
        robot["path"] = _robot_path({"robot": robot}, source)
    comment = "".join(f"# {line}\n" for line in header.splitlines())
    text = comment + tomli_w.dumps(tables)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, lambda fh: fh.write(text))
    return path


def _drop_none(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _drop_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, list):
        return [_drop_none(v) for v in obj]
    return obj


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run_sweep_command(
    path: str | Path,
    out: str | Path,
    samples: int | None = None,
    duration: float | None = None,
    seed: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    *,
    quiet: bool = False,
) -> int:
    """``dffsm sweep SWEEP.toml --out DIR [--samples N] [--duration S] [--seed K] ...``.

    Args:
        path: The sweep file.
        out: Output folder.
        samples: Override ``sweep.samples``.
        duration: Override the run length [s].
        seed: Override ``sweep.seed``.
        workers: Local worker processes (None: every core; 0: in this process).
        scheduler: Dask scheduler address (``tcp://HOST:PORT``) instead of local processes.
        resume: Finish an interrupted sweep in ``out``, skipping the runs it has.
        quiet: No line per run.

    Returns:
        0 when every run has a record (failed runs included), 1 when some runs were
        lost (resume them), 130 when interrupted.

    Raises:
        SweepError: On an invalid sweep file, override or output folder.
    """
    spec = load_sweep(path).with_overrides(samples=samples, duration=duration, seed=seed)
    # SIGTERM (a batch system's stop, `kill`) stops like Ctrl-C: the finished runs are kept
    # and the workers are shut down, so that --resume goes on from there
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _interrupt) if main else None
    try:
        report = run_sweep(
            spec, out, workers=workers, scheduler=scheduler, resume=resume, quiet=quiet
        )
    finally:
        if main:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
    counts = ", ".join(f"{n} {s}" for s, n in sorted(report.status.items()))
    print(
        f"{report.finished}/{report.total} runs recorded ({counts or 'none'}); "
        f"{report.new} new, {report.skipped} resumed, {report.lost} lost"
    )
    if report.new:
        print(
            f"{report.new} runs in {report.wall_s:.1f} s on {report.slots} slots: "
            f"{report.runs_per_minute:.1f} runs/min; run time {report.run_time_s:.1f} s, "
            f"sweep overhead {100 * report.overhead:.1f} % of wall x slots"
        )
    if report.interrupted:
        print(f"wrote sweep.csv and summary.md of the finished runs to {report.out}")
    else:
        print(f"wrote sweep.csv, summary.md, errors_*.png and worst/*.toml to {report.out}")
    if report.interrupted:
        print(f"interrupted: finish with --resume (--out {report.out})", file=sys.stderr)
        return 130
    return 0 if report.complete else 1
