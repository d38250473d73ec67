"""The distributions a sweep file draws parameters from, read and validated."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import SweepError
from .values import check_seed, is_number

__all__ = [
    "COMMON_KEYS",
    "DISTRIBUTIONS",
    "DISTRIBUTION_KEYS",
    "Distribution",
    "check_numbers",
    "parse_distribution",
]

#: Distribution names and their keys (besides ``dist``, ``relative``, ``each``, ``seed``).
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "uniform": ("low", "high"),
    "loguniform": ("low", "high"),
    "normal": ("mean", "std", "low", "high"),
    "choice": ("values", "weights"),
    "grid": ("values",),
}
#: Keys every distribution takes.
COMMON_KEYS = ("dist", "relative", "each", "seed")
#: Every key some distribution takes (a table of only these is a distribution).
DISTRIBUTION_KEYS = frozenset(COMMON_KEYS).union(*DISTRIBUTIONS.values())


@dataclass(frozen=True)
class Distribution:
    """How a swept parameter is drawn: its ``{ dist = ... }`` table, checked.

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


def check_numbers(values: Sequence[Any], where: str) -> None:
    """Fail unless every value of a choice or a grid is a number.

    Args:
        values: The values.
        where: The parameter (``parameters.adsc.c_1``).

    Raises:
        SweepError: On the first value that is not a number.
    """
    for v in values:
        if not is_number(v):
            raise SweepError(f"{where}.values", f"{v!r} must be a number", value=v)


def parse_distribution(spec: Mapping[str, Any], where: str) -> Distribution:
    """Validate a distribution table (``{dist = "uniform", low = 1, high = 2}``).

    Args:
        spec: The table; it has a ``dist`` key.
        where: The parameter it belongs to, for messages.

    Returns:
        The distribution.

    Raises:
        SweepError: On an unknown distribution or key, or a bad value.
    """
    kind = spec["dist"]
    _check_keys(spec, kind, where)
    for flag in ("relative", "each"):
        if flag in spec and not isinstance(spec[flag], bool):
            raise SweepError(f"{where}.{flag}", f"{spec[flag]!r} must be true or false")
    seed = spec.get("seed")
    if seed is not None:
        check_seed(seed, f"{where}.seed")
    relative = bool(spec.get("relative", False))
    if kind in ("uniform", "loguniform"):
        return _interval(spec, kind, where, relative, seed)
    if kind == "normal":
        return _normal(spec, where, relative, seed)
    return _discrete(spec, kind, where, relative, seed)


def _check_keys(spec: Mapping[str, Any], kind: Any, where: str) -> None:
    if kind not in DISTRIBUTIONS:
        raise SweepError(
            f"{where}.dist",
            f"unknown distribution {kind!r}; choose one of: {', '.join(DISTRIBUTIONS)}",
            value=kind,
            valid=tuple(DISTRIBUTIONS),
        )
    valid = COMMON_KEYS + DISTRIBUTIONS[kind]
    for key in spec:
        if key not in valid:
            raise SweepError(
                f"{where}.{key}",
                f"unknown key for a {kind} distribution; valid keys: {', '.join(valid)}",
                value=key,
                valid=valid,
            )


def _number(spec: Mapping[str, Any], key: str, where: str) -> float | None:
    """A finite number under ``key``, or None when it is absent."""
    if key not in spec:
        return None
    v = spec[key]
    if not (is_number(v) and math.isfinite(v)):
        raise SweepError(f"{where}.{key}", f"{v!r} must be a finite number", value=v)
    return float(v)


def _required(spec: Mapping[str, Any], key: str, kind: str, where: str) -> float:
    value = _number(spec, key, where)
    if value is None:
        raise SweepError(f"{where}.{key}", f"a {kind} distribution needs {key}")
    return value


def _check_order(low: float | None, high: float | None, where: str) -> None:
    if low is not None and high is not None and low > high:
        raise SweepError(where, f"low = {low:g} is above high = {high:g}", value=(low, high))


def _interval(
    spec: Mapping[str, Any], kind: str, where: str, relative: bool, seed: int | None
) -> Distribution:
    low, high = _required(spec, "low", kind, where), _required(spec, "high", kind, where)
    _check_order(low, high, where)
    if kind == "loguniform" and low <= 0:
        raise SweepError(f"{where}.low", f"{low:g} must be > 0 for a loguniform", value=low)
    return Distribution(kind, low=low, high=high, relative=relative, seed=seed)


def _normal(spec: Mapping[str, Any], where: str, relative: bool, seed: int | None) -> Distribution:
    std = _required(spec, "std", "normal", where)
    if std < 0:
        raise SweepError(f"{where}.std", f"{std:g} must be >= 0", value=std)
    low, high = _number(spec, "low", where), _number(spec, "high", where)
    _check_order(low, high, where)
    return Distribution(
        "normal",
        low=low,
        high=high,
        mean=_number(spec, "mean", where),
        std=std,
        relative=relative,
        seed=seed,
    )


def _discrete(
    spec: Mapping[str, Any], kind: str, where: str, relative: bool, seed: int | None
) -> Distribution:
    values = spec.get("values")
    if not isinstance(values, list) or not values:
        raise SweepError(f"{where}.values", f"a {kind} needs a non-empty list of values")
    weights: tuple[float, ...] = ()
    if "weights" in spec:
        w = spec["weights"]
        if (
            not isinstance(w, list)
            or len(w) != len(values)
            or not all(is_number(x) and x >= 0 for x in w)
            or not sum(w) > 0
        ):
            raise SweepError(
                f"{where}.weights",
                f"{w!r} must be {len(values)} non-negative numbers, not all zero",
                value=w,
            )
        weights = tuple(float(x) for x in w)
    return Distribution(kind, values=tuple(values), weights=weights, relative=relative, seed=seed)
