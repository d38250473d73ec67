"""The members a scenario selects, read through the registry: their tables, paths, disturbance.

A scenario names members of the registry's families (``[control] controller``,
``[control] observer``, ``[plant] engine``, a ``[[paths]] type``...). Each
registered member declares its own table (``params_table``) and the dataclass
its keys are read into (``Params``); a field of that dataclass may name a member
in turn (the ADSC's ``adaptive_law``), whose table is read too. So the scenario
reads every table without knowing any member. A plug-in's file is not imported
here: its table is kept as keyword parameters, checked when the run is built.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import registry
from ..exceptions import InvalidOptionError, ScenarioError, UnknownNameError
from ..params import build_table, freeze, member_fields
from ..plugins import PluginError, is_plugin_spec

if TYPE_CHECKING:
    from ..disturbances import Disturbance
    from ..paths import Path as TaskPath
    from .tables import Scenario

__all__ = [
    "check_members",
    "spec_keys",
    "disturbance_for",
    "member_tables",
    "plugin_tables",
    "read_disturbance",
    "read_paths",
    "read_tables",
    "resolve_member",
]


def plugin_tables() -> dict[str, str]:
    """The tables of plug-ins' keyword parameters, by family (``"controller_params"``).

    Returns:
        Table -> family.
    """
    return {f.plugin_table: f.key for f in registry.FAMILIES.values() if f.plugin_table}


def member_tables() -> list[str]:
    """Every table a registered member declares, then the plug-ins' tables (for messages).

    Returns:
        The table names.
    """
    registry.table_owner("")  # fills the registry's index of tables
    declared = [t for t in registry.declared_tables() if t not in plugin_tables()]
    return [*declared, *plugin_tables()]


def resolve_member(family: str, spec: Any, where: str, base: Path | None = None) -> Any:
    """The class a registered name selects (None for a plug-in spec, loaded when built).

    Args:
        family: The registry family.
        spec: The name or plug-in spec as written.
        where: The key, for messages (``"control.controller"``).
        base: The scenario's folder.

    Returns:
        The class, or None for a plug-in spec or one of the family's extra names.

    Raises:
        ScenarioError: For a name that is neither registered nor a plug-in spec
            (listing the valid ones), or a registered member that fails to load.
    """
    fam = registry.FAMILIES[family]
    if isinstance(spec, str) and (spec in fam.extra or (fam.plugins and is_plugin_spec(spec))):
        return None
    if not isinstance(spec, str) or spec not in fam:
        option = family.replace(" ", "_")
        raise ScenarioError(where, str(InvalidOptionError(option, spec, fam.choices())))
    try:
        cls, _ = fam.resolve(spec, base)
    except (UnknownNameError, PluginError) as exc:  # a broken registration
        raise ScenarioError(where, str(exc)) from exc
    return cls


def _read_table(cls: Any, data: Mapping[str, Any], tables: dict[str, Any], base: Path) -> None:
    """Read the table a member class declares into ``tables``, and its members' in turn."""
    name = getattr(cls, "params_table", "")
    if not name or name in tables:
        return
    raw = data.get(name, {})
    params = getattr(cls, "Params", None)
    if params is None:
        tables[name] = _keywords(name, raw)
        return
    tables[name] = value = build_table(params, raw, name)
    for field, family in member_fields(params).items():
        sub = resolve_member(family, getattr(value, field), f"{name}.{field}", base)
        if sub is not None:
            _read_table(sub, data, tables, base)


def _keywords(name: str, raw: Any) -> Mapping[str, Any]:
    if not isinstance(raw, Mapping):
        raise ScenarioError(name, f"expected a table of keyword parameters, got {raw!r}")
    return {str(k): freeze(v) for k, v in raw.items()}


def read_tables(
    data: Mapping[str, Any], selected: Mapping[str, Any], base: Path, core: tuple[str, ...]
) -> dict[str, Any]:
    """Every member table of a scenario: the selected members' first, then the others given.

    Args:
        data: The scenario's tables as read.
        selected: Key -> ``(family, spec)`` of each member the core tables select
            (``{"control.controller": ("controller", "adsc-smdo"), ...}``).
        base: The scenario's folder.
        core: The core tables (not members').

    Returns:
        Table name -> its dataclass (or a plug-in's keyword parameters).

    Raises:
        ScenarioError: An unknown member or table, a bad key or value.
    """
    tables: dict[str, Any] = {}
    for where, (family, spec) in selected.items():
        cls = resolve_member(family, spec, where, base)
        if cls is not None:
            _read_table(cls, data, tables, base)
    free = plugin_tables()
    for key in data:
        if key in core or key in tables:
            continue
        if key in free:
            tables[key] = _keywords(key, data[key])
            continue
        owner = registry.table_owner(key)
        if owner is None:
            valid = [t for t in core if t != "name"] + member_tables()
            raise ScenarioError(key, f"unknown table; valid tables: {', '.join(valid)}")
        cls = resolve_member(owner[0], owner[1], key, base)
        _read_table(cls, data, tables, base)
    return tables


def check_members(scenario: Scenario, selected: Mapping[str, Any]) -> None:
    """Let every selected member check what spans tables (``check_scenario``).

    A member class may define ``check_scenario(scenario, where)`` (a classmethod)
    to refuse a scenario it cannot run: the composite adaptive law refuses a
    moving start, say.

    Args:
        scenario: The scenario, built.
        selected: Key -> ``(family, spec)`` of the members (as :func:`read_tables`),
            and those the members' own tables name.

    Raises:
        ScenarioError: From a member's check.
    """
    seen: list[tuple[str, Any]] = list(selected.items())
    while seen:
        where, (family, spec) = seen.pop(0)
        cls = resolve_member(family, spec, where, scenario.folder)
        if cls is None:
            continue
        check = getattr(cls, "check_scenario", None)
        if check is not None:
            check(scenario, where)
        params = getattr(cls, "Params", None)
        table = scenario.tables.get(getattr(cls, "params_table", ""))
        if params is not None and table is not None:
            for field, fam in member_fields(params).items():
                seen.append((f"{cls.params_table}.{field}", (fam, getattr(table, field))))


def read_paths(
    raw: Any, base: Path
) -> tuple[tuple[TaskPath, ...], tuple[str, ...], tuple[Any, ...], tuple[str, ...]]:
    """The ``[[paths]]`` tables as path objects, with the type each names, and their orientations.

    Args:
        raw: The ``paths`` value as read.
        base: The scenario's folder (for a plug-in path type).

    Returns:
        ``(paths, types, orientations, orientation types)``; the orientations are
        empty when no path has an ``orientation`` table, else one per path (None
        where a path has none).

    Raises:
        ScenarioError: No paths, a table that is not one, an unknown type, a bad field.
    """
    if not raw or not isinstance(raw, list):
        raise ScenarioError("paths", f"{raw!r}: give one [[paths]] table per end effector")
    paths: list[Any] = []
    orientations: list[Any] = []
    types: list[str] = []
    orientation_types: list[str] = []
    for i, table in enumerate(raw):
        if not isinstance(table, Mapping):
            raise ScenarioError(f"paths[{i}]", f"{table!r} is not a table: write [[paths]] ...")
        table = dict(table)
        orientation = table.pop("orientation", None)
        path, kind = _family_member(registry.PATHS, table, f"paths[{i}]", base)
        paths.append(path)
        types.append(kind)
        if orientation is None:
            orientations.append(None)
            orientation_types.append("")
            continue
        where = f"paths[{i}].orientation"
        if not isinstance(orientation, Mapping):
            raise ScenarioError(
                where, f"{orientation!r} is not a table: write [paths.orientation] type = ..."
            )
        value, kind = _family_member(registry.ORIENTATIONS, dict(orientation), where, base)
        orientations.append(value)
        orientation_types.append(kind)
    if all(o is None for o in orientations):
        return tuple(paths), tuple(types), (), ()
    return tuple(paths), tuple(types), tuple(orientations), tuple(orientation_types)


def _family_member(family: Any, table: dict[str, Any], where: str, base: Path) -> tuple[Any, str]:
    """The member a table's ``type`` names, made from the table's other keys."""
    kind = table.pop("type", None)
    if not isinstance(kind, str) or not (kind in family or is_plugin_spec(kind)):
        raise ScenarioError(
            f"{where}.type",
            f"{kind!r} is not {_article(family.key)} {family.key} type; choose one of: "
            + ", ".join(family.choices()),
        )
    try:
        cls, _ = family.resolve(kind, base)
    except (UnknownNameError, PluginError) as exc:
        raise ScenarioError(f"{where}.type", str(exc)) from exc
    return build_table(cls, table, where), kind


def _article(word: str) -> str:
    return "an" if word[0] in "aeiou" else "a"


def read_disturbance(raw: Any, base: Path, seed: int) -> Mapping[str, Any]:
    """The ``[disturbance]`` table, checked (its size is checked against the robot later).

    Args:
        raw: The table as read (absent: no disturbance).
        base: The scenario's folder.
        seed: The run's seed.

    Returns:
        The table.

    Raises:
        ScenarioError: Not a table, an unknown type, a bad field.
    """
    if not isinstance(raw, Mapping):
        raise ScenarioError(
            "disturbance", f"{raw!r} is not a table: write [disturbance] type = ..."
        )
    table = dict(raw)
    kind = table.get("type", "none")
    cls = _disturbance_class(kind, base)
    if cls is not None:
        cls.from_table({k: v for k, v in table.items() if k != "type"}, "disturbance", None, seed)
    return table


def _disturbance_class(kind: Any, base: Path) -> Any:
    family = registry.DISTURBANCES
    if not isinstance(kind, str) or not (kind in family or kind in family.extra
                                         or is_plugin_spec(kind)):  # fmt: skip
        raise ScenarioError(
            "disturbance.type",
            f"{kind!r} is not a disturbance; choose one of: " + ", ".join(family.choices()),
        )
    if kind in family.extra:
        return None
    try:
        return family.resolve(kind, base)[0]
    except (UnknownNameError, PluginError) as exc:
        raise ScenarioError("disturbance.type", str(exc)) from exc


def disturbance_for(scenario: Scenario, n: int) -> Disturbance | None:
    """The scenario's disturbance, built for a robot of ``n`` joints.

    Args:
        scenario: The scenario.
        n: The robot's joints.

    Returns:
        The disturbance, or None.

    Raises:
        ScenarioError: If it does not give ``n`` torques.
    """
    table = dict(scenario.disturbance)
    cls = _disturbance_class(table.pop("type", "none"), scenario.folder)
    if cls is None:
        return None
    dist = cls.from_table(table, "disturbance", n, scenario.control.seed)
    size = len(dist.evaluate(0.0))
    if size != n:
        raise ScenarioError(
            "disturbance", f"gives {size} joint torques but the robot has {n} joints"
        )
    return dist


def spec_keys(data: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The keys of a scenario's tables that name a member (where a plug-in spec may stand).

    Args:
        data: The scenario as plain tables.

    Returns:
        ``(table, key)`` pairs: the core tables' member keys (``control.controller``...),
        and those of the member tables the data holds (``adsc.adaptive_law``...).
    """
    from .tables import ControlConfig, PlantConfig

    out = [("control", k) for k in member_fields(ControlConfig)]
    out += [("plant", k) for k in member_fields(PlantConfig)]
    for table in data:
        owner = registry.table_owner(table)
        params = None if owner is None else getattr(
            registry.FAMILIES[owner[0]][owner[1]].load(), "Params", None
        )  # fmt: skip
        if params is not None:
            out += [(table, k) for k in member_fields(params)]
    return out
