"""The gains a tuning varies: ``lambda_1,adsc.c_1=1:20,...`` resolved against a scenario."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .controllers import all_gain_tables, gain_tables
from .errors import TuneError
from .values import is_number

__all__ = ["TunedParameter", "resolve_parameters"]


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
    if not (is_number(span) and 1 < span <= 1e6):
        raise TuneError("span", f"{span!r} must be > 1 and at most 1e6", value=span)
    items = [s.strip() for s in params.split(",")] if isinstance(params, str) else list(params)
    items = [s for s in items if s]
    if not items:
        raise TuneError("--params", "name at least one gain (e.g. lambda_1,c_1)")
    used = gain_tables(controller)
    out: list[TunedParameter] = []
    for item in items:
        name, _, bounds = item.partition("=")
        name = name.strip()
        table, key = _locate(item, name, base, controller, used)
        initial = base[table][key]
        if not (isinstance(initial, (int, float)) and math.isfinite(initial)):
            raise TuneError(item, f"is {initial!r}, not a number", value=initial)
        low, high = _bounds(item, name, bounds, initial, span)
        if any(p.name == f"{table}.{key}" for p in out):
            raise TuneError(item, "is given twice", value=name)
        out.append(TunedParameter(table, key, float(initial), low, high))
    return out


def _locate(
    item: str, name: str, base: Mapping[str, Any], controller: str, used: tuple[str, ...]
) -> tuple[str, str]:
    """The ``(table, key)`` a name stands for among the controller's gain tables."""
    if "." in name:
        table, key = name.split(".", 1)
        if table not in all_gain_tables() or key not in base.get(table, {}):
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
        return table, key
    hits = [t for t in used if name in base.get(t, {})]
    if not hits:
        others = [t for t in all_gain_tables() if name in base.get(t, {})]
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
        raise TuneError(item, "ambiguous: " + " or ".join(f"{t}.{name}" for t in hits), value=name)
    return hits[0], name


def _bounds(item: str, name: str, bounds: str, initial: float, span: float) -> tuple[float, float]:
    """``LOW:HIGH`` as given, or ``[initial / span, initial * span]``."""
    if not bounds:
        if not initial > 0:
            raise TuneError(
                item,
                f"is {initial!r} in the scenario; the search is in log space: "
                f"give bounds ({name}=LOW:HIGH)",
                value=initial,
            )
        return initial / span, initial * span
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
    return low, high


def _all_gains(base: Mapping[str, Any]) -> list[str]:
    return [f"{t}.{k}" for t in all_gain_tables() for k in base.get(t, {})]
