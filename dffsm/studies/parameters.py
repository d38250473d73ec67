"""Swept parameters: where each goes in a scenario, how it is drawn, and how it is written in.

:func:`parse_parameters` turns a sweep file's ``[parameters]`` table into
:class:`Parameter` objects checked against the base scenario.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import registry
from ..scenario import CORE_TABLES, Scenario, expand_scales, plain
from ..scenario.members import member_tables
from .controllers import check_controllers
from .distributions import (
    DISTRIBUTION_KEYS,
    DISTRIBUTIONS,
    Distribution,
    check_numbers,
    parse_distribution,
)
from .errors import SweepError
from .values import is_number

__all__ = [
    "SCALE_TABLES",
    "Parameter",
    "amplitude_field",
    "parse_parameters",
    "robot_bodies",
    "scenario_tables",
]



def scenario_tables() -> tuple[str, ...]:
    """The tables of a scenario that parameters may address: the core ones and every member's.

    Returns:
        The table names.
    """
    return (*(t for t in CORE_TABLES if t != "name"), *member_tables())

#: Scale tables: keys are body names or patterns.
SCALE_TABLES = (
    ("plant", "mass_scale"),
    ("plant", "inertia_scale"),
    ("plant", "length_scale"),
    ("control", "estimate_length_scale"),
)


def amplitude_field(kind: str) -> str | None:
    """The field of a disturbance type that ``disturbance.scale`` multiplies (its amplitude).

    Args:
        kind: The disturbance's type, as the scenario names it.

    Returns:
        The field (the class's ``amplitude_field``), or None when it has none.
    """
    if kind not in registry.DISTURBANCES:
        return None
    field = getattr(registry.DISTURBANCES[kind].load(), "amplitude_field", "")
    return str(field) or None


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
        mean = 1.0 if self.relative or self.kind == "disturbance" else self.base_number()
        return self.dist.draw(np.random.default_rng(ss), mean)

    def base_number(self) -> float | None:
        """The base value as one number (None: not a number, or bodies that differ)."""
        if self.kind == "scale":
            factors = set(self.base.values())
            return factors.pop() if len(factors) == 1 else None
        return self.base if is_number(self.base) else None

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
            self._apply_scale(data, value)
        else:
            self._apply_disturbance(data, value)

    def _apply_scale(self, data: dict[str, Any], value: Any) -> None:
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

    def _apply_disturbance(self, data: dict[str, Any], value: Any) -> None:
        table = data["disturbance"]
        name = amplitude_field(table.get("type", "none"))
        if name is None or name not in table:
            raise SweepError(self.name, f"disturbance {table.get('type')!r} has no amplitude")
        amp = table[name]
        table[name] = [a * value for a in amp] if isinstance(amp, (list, tuple)) else amp * value


def parse_parameters(table: Mapping[str, Any], base: Scenario) -> list[Parameter]:
    """The parameters of a ``[parameters]`` table, checked against the base scenario.

    Args:
        table: The table as read (nested tables and dotted keys both spell a path).
        base: The base scenario.

    Returns:
        The parameters, in file order.

    Raises:
        SweepError: On a path the scenario does not have, an unknown distribution
            or a value that does not fit the field.
    """
    return _ParameterBuilder(base).parse(table)


def robot_bodies(scenario: Scenario) -> tuple[str, ...]:
    """The body names of a scenario's robot (for scale-table patterns).

    Returns:
        Body names, base first.
    """
    from ..simulation.start import scenario_robot

    return scenario_robot(scenario).body_names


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
                elif value and set(value) <= DISTRIBUTION_KEYS:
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
        tables = scenario_tables()
        if root not in tables:
            raise SweepError(
                where,
                f"{root!r} is not a scenario table; valid tables: {', '.join(tables)}",
                value=root,
                valid=tables,
            )
        if root not in self.data:
            self.data[root] = _defaults(root)
        if parts == ("control", "seed"):
            raise SweepError(where, "each run's seed is set from (sweep.seed, sample id)")
        dist = None if spec is None else parse_distribution(spec, where)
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
            return [self._disturbance(parts, dist, constant, where)]
        return [self._field(parts, dist, constant, where)]

    def _disturbance(
        self, parts: tuple[str, ...], dist: Distribution | None, constant: Any, where: str
    ) -> Parameter:
        kind = self.data["disturbance"].get("type", "none")
        if amplitude_field(kind) is None:
            raise SweepError(
                where, f"the base scenario's disturbance is {kind!r}: no amplitude to scale"
            )
        if dist is not None and dist.kind in ("choice", "grid"):
            check_numbers(dist.values, where)
        elif dist is None and not is_number(constant):
            raise SweepError(where, f"{constant!r} must be a number (a factor)")
        return Parameter(".".join(parts), "disturbance", parts, dist, constant, 1.0)

    def _field(
        self, parts: tuple[str, ...], dist: Distribution | None, constant: Any, where: str
    ) -> Parameter:
        path, base_value = self._walk(parts, where)
        if dist is not None:
            numeric = dist.kind in ("uniform", "loguniform", "normal") or dist.relative
            if numeric and not is_number(base_value):
                raise SweepError(
                    where,
                    f"is {base_value!r} in the base scenario, not a number: "
                    'use dist = "choice" or "grid"',
                    value=base_value,
                )
            if dist.kind == "normal" and dist.mean is None and not is_number(base_value):
                raise SweepError(f"{where}.mean", "give the mean")
            if dist.relative and dist.kind in ("choice", "grid"):
                check_numbers(dist.values, where)
            if parts == ("control", "controller") and dist.kind in ("choice", "grid"):
                check_controllers(dist.values, where)
        return Parameter(".".join(parts), "field", path, dist, constant, base_value)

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
        resolved = expand_scales(self.data[table][key], bodies, f"{table}.{key}")
        factors = {
            b: float(resolved.get(b, 1.0) if isinstance(resolved, Mapping) else resolved)
            for b in bodies
        }
        if dist is not None and dist.kind in ("choice", "grid"):
            check_numbers(dist.values, where)
        elif dist is None and not is_number(constant):
            raise SweepError(where, f"{constant!r} must be a number (a scale factor)")
        prefix = f"{table}.{key}"
        groups = [(b,) for b in hits] if each else [hits]
        out = [
            Parameter(
                f"{prefix}.{group[0]}" if each else f"{prefix}.{pattern}",
                "scale",
                (table, key, group[0] if each else pattern),
                dist,
                constant,
                {b: factors[b] for b in group},
                group,
            )
            for group in groups
        ]
        if dist is not None and dist.kind == "normal" and dist.mean is None and not dist.relative:
            if any(p.base_number() is None for p in out):
                raise SweepError(
                    f"{where}.mean",
                    "the bodies it covers have different base factors: give the mean",
                )
        return out


def _defaults(table: str) -> dict[str, Any]:
    """A member table the base scenario leaves out, as its member's defaults (if any)."""
    owner = registry.table_owner(table)
    if owner is None:
        return {}
    params = getattr(registry.FAMILIES[owner[0]][owner[1]].load(), "Params", None)
    if params is None:
        return {}
    value = params()
    return {
        f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value) if f.init
    }
