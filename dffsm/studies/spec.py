"""The sweep file: its format, its validation, and the runs it stands for.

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
tables and dotted keys both spell it. Its value is a distribution
(:data:`~dffsm.studies.distributions.DISTRIBUTIONS`) or a plain constant. Keys of a
distribution:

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

A sample's values depend only on ``(seed, i)``; :meth:`SweepSpec.tasks` lists
every run as a :class:`~dffsm.studies.runs.RunTask`.
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..scenario import Scenario, ScenarioError, load_scenario, scenario_from_dict
from ..toml_files import TomlError, read_toml
from .controllers import check_controllers, run_label
from .errors import SweepError
from .parameters import Parameter, parse_parameters
from .runs import RunTask
from .values import check_duration, check_samples, check_seed, plain

__all__ = ["SWEEP_KEYS", "SweepSpec", "load_sweep", "sample_seed", "sweep_from_dict"]

#: Keys of the ``[sweep]`` table.
SWEEP_KEYS = ("base", "samples", "seed", "controllers", "duration", "worst")


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep.

    Attributes:
        base: The scenario every sample varies (in the file: its path, relative to
            the sweep file).
        parameters: The swept parameters, in file order.
        samples: Samples drawn; optional with grid parameters (then the grid's size).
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
        """The parameters with a ``grid`` distribution, in file order: the sweep crosses them."""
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
            changes["samples"] = check_samples(samples, "--samples")
        if duration is not None:
            changes["duration"] = check_duration(duration, "--duration")
        if seed is not None:
            changes["seed"] = check_seed(seed, "--seed")
        return replace(self, **changes) if changes else self

    def base_data(self) -> dict[str, Any]:
        """The base scenario as plain tables, without ``source``."""
        data = self.base.to_dict()
        data.pop("source", None)
        return data

    def fingerprint(self) -> dict[str, Any]:
        """What the runs depend on (everything but the sample count and the outputs).

        Besides the tables: the robot's URDF text (xacro expanded), the source of
        every plug-in file the sweep names (with the Python files beside it, which
        it may import) and dffsm's version, so a resumed sweep never mixes the
        runs of two robots or two versions of a plug-in.

        Returns:
            A JSON-ready dict with a ``hash`` over the rest.
        """
        from .. import __version__
        from ..simulation.start import scenario_robot

        urdf = scenario_robot(self.base).urdf
        parts: dict[str, Any] = {
            "base": self.base_data(),
            "parameters": plain(self.table),
            "seed": self.seed,
            "controllers": list(self.controllers),
            "duration": self.duration,
            "robot": hashlib.sha256(urdf.encode()).hexdigest()[:16],
            "plugins": self._plugin_sources(),
            "dffsm": __version__,
        }
        text = json.dumps(parts, sort_keys=True, default=str)
        parts["hash"] = hashlib.sha256(text.encode()).hexdigest()[:16]
        return parts

    def _plugin_sources(self) -> dict[str, str]:
        """Plug-in file named anywhere in the sweep -> a hash of it and its folder's .py files."""
        folder = Path(self.base.source).parent if self.base.source else Path(".")
        specs = {*self.controllers, *_strings(self.base_data())}
        out = {}
        for spec in sorted(s for s in specs if ":" in s and s.rpartition(":")[0].endswith(".py")):
            path = Path(spec.rpartition(":")[0])
            path = path if path.is_absolute() else folder / path
            digest = hashlib.sha256()
            files = sorted(path.parent.glob("*.py")) if path.is_file() else []
            for file in files:
                digest.update(file.name.encode() + b"\0")
                with contextlib.suppress(OSError):
                    digest.update(file.read_bytes())
            out[spec] = digest.hexdigest()[:16] if files else "missing"
        return out

    def values(self, sample: int) -> dict[str, Any]:
        """Every parameter's value in sample ``sample``: a function of ``(seed, sample)`` alone.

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
                        run_id=f"{i:05d}-{run_label(name)}",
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
    table = _sweep_table(data)
    base = _base_scenario(table, source, base)
    controllers = table.get("controllers", [])
    if not isinstance(controllers, list):
        raise SweepError("sweep.controllers", f"{controllers!r} must be a list of controllers")
    check_controllers(controllers, "sweep.controllers")
    if len(set(controllers)) != len(controllers):
        raise SweepError("sweep.controllers", f"{controllers!r} names a controller twice")
    duration = table.get("duration")
    if duration is not None:
        duration = check_duration(duration, "sweep.duration")
    seed = check_seed(table.get("seed", 0), "sweep.seed")
    worst = table.get("worst", 5)
    if not isinstance(worst, int) or isinstance(worst, bool) or worst < 0:
        raise SweepError("sweep.worst", f"{worst!r} must be an integer >= 0", value=worst)
    ptable = data.get("parameters", {})
    if not isinstance(ptable, Mapping):
        raise SweepError("parameters", f"expected a table, got {ptable!r}")
    params = _parameters(ptable, base, controllers_listed=bool(controllers))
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
    spec = replace(spec, samples=_samples(table, spec))
    _check_constants(spec)
    return spec


def _sweep_table(data: Mapping[str, Any]) -> Mapping[str, Any]:
    """The ``[sweep]`` table, after checking the file's tables and the table's keys."""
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
    return table


def _base_scenario(table: Mapping[str, Any], source: str, base: Scenario | None) -> Scenario:
    """The base scenario given, or the one ``sweep.base`` names (relative to ``source``)."""
    if base is not None:
        if "base" in table:
            raise SweepError("sweep.base", "the base scenario is given twice")
        return base
    name = table.get("base")
    if not isinstance(name, str) or not name:
        raise SweepError("sweep.base", 'give the base scenario file (base = "paper.toml")')
    folder = Path(source).parent if source and not source.startswith("<") else Path(".")
    try:
        return load_scenario(folder / name)
    except ScenarioError as exc:
        raise SweepError("sweep.base", f"the base scenario is not valid: {exc}") from exc


def _parameters(
    ptable: Mapping[str, Any], base: Scenario, *, controllers_listed: bool
) -> list[Parameter]:
    params = parse_parameters(ptable, base)
    names = [p.name for p in params]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise SweepError(f"parameters.{dupes[0]}", "is given twice", value=dupes[0])
    if controllers_listed and any(p.path == ("control", "controller") for p in params):
        raise SweepError(
            "parameters.control.controller",
            "sample the controller or list sweep.controllers, not both",
        )
    return params


def _samples(table: Mapping[str, Any], spec: SweepSpec) -> int:
    if "samples" in table:
        return check_samples(table["samples"], "sweep.samples")
    if spec.grid:
        return spec.grid_size
    raise SweepError("sweep.samples", "give the number of samples (or grid parameters)")


def _check_constants(spec: SweepSpec) -> None:
    """The constants alone must give a valid scenario."""
    consts = copy.deepcopy(spec.base_data())
    for p in spec.parameters:
        if p.dist is None:
            p.apply(consts, p.constant)
    try:
        scenario_from_dict(consts, spec.base.source)
    except ScenarioError as exc:
        raise SweepError("parameters", f"the constants give an invalid scenario: {exc}") from exc


def _strings(value: Any) -> list[str]:
    """Every string in nested tables and lists (where plug-in specs hide)."""
    if isinstance(value, str):
        return [value]
    if isinstance(value, Mapping):
        return [s for v in value.values() for s in _strings(v)]
    if isinstance(value, (list, tuple)):
        return [s for v in value for s in _strings(v)]
    return []
