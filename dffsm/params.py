"""Parameters: frozen dataclasses whose fields declare their units and bounds.

Every member of a family (a controller, an observer, an adaptive law, a path,
a disturbance, a plant engine) owns its parameters as one such dataclass in its
own module. A field made with :func:`param` carries its unit and the interval
its values must lie in; :class:`Params` checks them whenever an instance is
made, from a scenario file or from Python, so a bad value is refused with the
field, the value, the rule and the unit. :func:`build_table` reads a scenario
table into a dataclass: unknown keys are listed with the valid ones, values of
the wrong type are named with the type wanted.

This module is the base layer of the package: it imports nothing of dffsm
beyond its errors, so reading a scenario costs no numba, Pinocchio or SciPy.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, ClassVar

from .exceptions import InvalidParameterError, ScenarioError

__all__ = [
    "MAX_COMPONENTS",
    "MAX_JOINTS",
    "MAX_LENGTH",
    "MAX_RATE",
    "MAX_TIME",
    "MAX_TORQUE",
    "MIN_DURATION",
    "Params",
    "build_table",
    "check_count",
    "check_fields",
    "field_unit",
    "freeze",
    "is_finite_number",
    "member",
    "member_fields",
    "param",
]

# Bounds on what a scenario may hold. Past them nothing is physical, and the closed
# forms overflow: a minimum-jerk duration of 1e300 squares to inf, a band-limited
# disturbance of 1e9 components does not fit in memory.
#: Positions, radii, amplitudes [m] and velocities [m/s]: a kilometre is no workspace.
MAX_LENGTH = 1e3
#: Angular rates [rad/s] and phases [rad]: the finest RK4 step (1e-6 s) resolves nothing faster.
MAX_RATE = 1e6
#: Times [s]: eleven days of simulated time.
MAX_TIME = 1e6
#: The shortest minimum-jerk motion [s]: shorter ones are steps whose acceleration overflows.
MIN_DURATION = 1e-3
#: Joint torques [N m].
MAX_TORQUE = 1e6
#: Sinusoids per joint of a band-limited disturbance (more only costs memory and time).
MAX_COMPONENTS = 10_000
#: Joints of a band-limited disturbance.
MAX_JOINTS = 1_000

_MISSING: Any = dataclasses.MISSING


def param(
    default: Any = _MISSING,
    *,
    unit: str = "",
    low: float | None = None,
    high: float | None = None,
    above: bool = False,
    bound: float | None = None,
    rule: str = "",
) -> Any:
    """A dataclass field with its unit and the interval its values must lie in.

    Args:
        default: The default value (none: the field is required).
        unit: The unit, as messages and the docs print it (``"N m s/rad"``; ``""``
            for a pure number).
        low: Smallest value allowed (None: no bound below).
        high: Largest value allowed (None: no bound above).
        above: The value must be strictly above ``low``.
        bound: Shorthand for ``low = -bound, high = bound`` (a magnitude bound).
        rule: The reason given when the value is out of its interval, instead of
            the interval itself (``"it divides alpha - alpha_bar"``).

    Returns:
        The field, for a dataclass body.
    """
    if bound is not None:
        low, high = -bound, bound
    meta = {"unit": unit, "low": low, "high": high, "above": above, "rule": rule}
    if isinstance(default, (list, dict, set)):
        raise TypeError("give a tuple or a frozen mapping as a parameter's default")
    return dataclasses.field(default=default, metadata={"dffsm": meta})


def member(family: str, default: str) -> Any:
    """A field that names a member of a registry family (a name or a plug-in spec).

    Reading a scenario resolves it through :mod:`dffsm.registry` and reads the
    member's own table, so a table knows the members it selects without the
    scenario knowing any of them.

    Args:
        family: The family's key in :data:`dffsm.registry.FAMILIES` (``"adaptive law"``).
        default: The default member.

    Returns:
        The field, for a dataclass body.
    """
    return dataclasses.field(default=default, metadata={"dffsm_member": family})


def member_fields(cls: type) -> dict[str, str]:
    """The fields of a dataclass made with :func:`member`, with their families.

    Returns:
        Field name -> family.
    """
    return {
        f.name: f.metadata["dffsm_member"]
        for f in dataclasses.fields(cls)
        if "dffsm_member" in f.metadata
    }


def field_unit(cls: type, name: str) -> str:
    """The unit a :func:`param` field declares (``""`` if none).

    Args:
        cls: The dataclass.
        name: The field.

    Returns:
        The unit.
    """
    for f in dataclasses.fields(cls):
        if f.name == name:
            return str(f.metadata.get("dffsm", {}).get("unit", ""))
    return ""


def is_finite_number(value: object) -> bool:
    """Whether ``value`` is a finite int or float (a bool is not a number here).

    Args:
        value: The value as read.

    Returns:
        True for a finite number.
    """
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_count(name: str, value: object, low: int, high: int, why: str = "") -> int:
    """An integer in ``low..high`` (a count, a seed), checked before anything is allocated.

    Args:
        name: The argument or option, for the message.
        value: The value given.
        low: The smallest value allowed.
        high: The largest value allowed.
        why: What the upper bound protects (memory, time), for the message.

    Returns:
        The value.

    Raises:
        InvalidParameterError: If it is not an integer (a bool is not) in the range.
    """
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        limit = f"{high:_}".replace("_", " ") if high < 2**62 else "2^63 - 1"
        raise InvalidParameterError(
            name, value, f"must be an integer from {low} to {limit}" + (f" ({why})" if why else "")
        )
    return value


def _numbers(value: Any) -> list[Any] | None:
    """The numbers of a value (itself, a list's, a table's values), or None for another kind."""
    if value is None or isinstance(value, (str, bool)):
        return None
    if hasattr(value, "tolist"):  # a NumPy array or scalar, without importing NumPy here
        value = value.tolist()
    if isinstance(value, (int, float)):
        return [value]
    if isinstance(value, Mapping):
        value = list(value.values())
    if isinstance(value, (list, tuple)):
        out: list[Any] = []
        for v in value:
            inner = _numbers(v)
            if inner is None:
                return None
            out += inner
        return out
    return None


def _interval(meta: Mapping[str, Any]) -> str:
    low, high, unit = meta["low"], meta["high"], meta["unit"]
    unit = f" {unit}" if unit else ""
    if low is not None and high is not None and low == -high:
        return f"give finite numbers with |value| <= {high:g}{unit}"
    if low is not None and high is not None:
        return f"must lie in [{low:g}, {high:g}]{unit}"
    if low is not None:
        if low == 0 and not meta["above"]:
            return f"must be finite and non-negative [{meta['unit'] or '-'}]"
        return f"must be {'>' if meta['above'] else '>='} {low:g}{unit}"
    if high is not None:
        return f"must be <= {high:g}{unit}"
    return "must be finite"


def check_fields(obj: Any, where: str = "", what: str = "") -> None:
    """Refuse a dataclass instance whose :func:`param` fields leave their intervals.

    Args:
        obj: The instance.
        where: The scenario table, for the message (``"observer"``; empty: the bare name).
        what: What the fields are, for the message (``"observer gains"``).

    Raises:
        InvalidParameterError: Naming the field, its value and the interval [unit].
    """
    for f in dataclasses.fields(obj):
        meta = f.metadata.get("dffsm")
        if meta is None:
            continue
        value = getattr(obj, f.name)
        if value is None:
            continue  # not given
        numbers = _numbers(value)
        low, high = meta["low"], meta["high"]
        ok = numbers is not None and all(
            is_finite_number(x)
            and (low is None or (x > low if meta["above"] else x >= low))
            and (high is None or x <= high)
            for x in numbers
        )
        if not ok:
            name = f"{where}.{f.name}" if where else f.name
            # a field's own rule says it all; an interval reads after what the fields are
            why = meta["rule"] or f"{what} {_interval(meta)}".strip()
            raise InvalidParameterError(name, value, why)


class Params:
    """A mixin for frozen parameter dataclasses: their declared bounds are checked on creation.

    A subclass may set :attr:`table` (its scenario table, for messages) and
    :attr:`what` (what its fields are, for messages); a ``__post_init__`` of its
    own calls ``super().__post_init__()`` first.
    """

    #: The scenario table these parameters are read from (for messages).
    table: ClassVar[str] = ""
    #: What the fields are, for messages (``"ADSC gains"``).
    what: ClassVar[str] = ""

    def __post_init__(self) -> None:
        """Refuse a field outside its :func:`param` interval, the message naming :attr:`table`."""
        check_fields(self, self.table, self.what)


def freeze(value: Any) -> Any:
    """A TOML value with its lists (nested too) made tuples, fit for a frozen dataclass.

    Args:
        value: The value as read.

    Returns:
        The value, lists replaced by tuples.
    """
    if isinstance(value, list):
        return tuple(freeze(v) for v in value)
    return value


def _type_problem(annotation: str, value: Any) -> str | None:
    """What is wrong with ``value`` for a field annotated ``annotation`` (None if fine)."""
    if value is None and "None" in annotation:
        return None
    if "Mapping[str, Any]" in annotation:
        return None if isinstance(value, Mapping) else "must be a table"
    if annotation.startswith("Scale"):
        if is_finite_number(value):
            return None
        if isinstance(value, Mapping) and all(is_finite_number(v) for v in value.values()):
            return None
        return "must be a number or a table of body names (or patterns) to numbers"
    if annotation.startswith("LockedJoints"):
        if isinstance(value, (list, tuple)) and all(isinstance(x, str) for x in value):
            return None
        if isinstance(value, Mapping) and all(is_finite_number(v) for v in value.values()):
            return None
        return "must be a list of joint names or a table of joint names to values"
    if annotation.startswith("TorqueLimit"):
        if value == "urdf" or (is_finite_number(value) and value >= 0):
            return None
        if isinstance(value, (list, tuple)) and all(is_finite_number(x) and x >= 0 for x in value):
            return None
        return 'must be a number >= 0 [N m], a list of them (one per arm joint) or "urdf"'
    if annotation.startswith("tuple[tuple"):
        ok = isinstance(value, (list, tuple)) and all(
            isinstance(row, (list, tuple)) and all(is_finite_number(x) for x in row)
            for row in value
        )
        return None if ok else "must be a list of lists of numbers"
    if annotation.startswith("tuple[str"):
        ok = isinstance(value, (list, tuple)) and all(isinstance(x, str) for x in value)
        return None if ok else "must be a list of strings"
    if annotation.startswith("tuple"):
        ok = isinstance(value, (list, tuple)) and all(is_finite_number(x) for x in value)
        return None if ok else "must be a list of numbers"
    if annotation.startswith("bool"):
        return None if isinstance(value, bool) else "must be true or false"
    if annotation.startswith("int"):
        ok = isinstance(value, int) and not isinstance(value, bool)
        return None if ok else "must be an integer"
    if annotation.startswith("float"):
        return None if is_finite_number(value) else "must be a finite number"
    if annotation.startswith("str"):
        return None if isinstance(value, str) else "must be a string"
    return None


def build_table(cls: type, table: Mapping[str, Any], where: str) -> Any:
    """Instantiate a dataclass from a table, rejecting unknown keys and wrong types.

    Args:
        cls: The dataclass.
        table: The table as read.
        where: The table's name, for messages.

    Returns:
        The instance.

    Raises:
        ScenarioError: On a non-table, an unknown key, a wrongly typed value or
            one the dataclass refuses.
    """
    if not isinstance(table, Mapping):
        raise ScenarioError(where, f"expected a table, got {table!r}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    names = list(fields)
    for key, value in table.items():
        if key not in fields:
            valid = ", ".join(names) if names else "none (this table takes no keys)"
            raise ScenarioError(f"{where}.{key}", f"unknown key; valid keys: {valid}")
        problem = _type_problem(str(fields[key].type), value)
        if problem:
            raise ScenarioError(f"{where}.{key}", f"{value!r} {problem}")
    try:
        return cls(**{k: freeze(v) for k, v in table.items()})
    except InvalidParameterError as exc:
        raise ScenarioError(where, str(exc)) from exc
    except (TypeError, ValueError) as exc:
        raise ScenarioError(where, str(exc)) from exc
