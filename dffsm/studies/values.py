"""Plain values: checks of numbers read from files or the command line, and JSON-ready copies."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from .errors import SweepError

__all__ = [
    "MAX_SAMPLES",
    "check_duration",
    "check_int",
    "check_samples",
    "check_seed",
    "is_number",
    "plain",
]


def is_number(value: Any) -> bool:
    """Whether ``value`` is an int or a float (a bool is not a number here).

    Args:
        value: Anything.

    Returns:
        True for a number.
    """
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def plain(obj: Any) -> Any:
    """A copy made of dicts, lists and Python scalars (NumPy scalars unwrapped).

    Args:
        obj: Mappings, sequences and scalars, nested.

    Returns:
        The copy, ready for JSON and TOML.
    """
    if isinstance(obj, Mapping):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def check_int(value: Any, where: str) -> int:
    """An integer, or an error that names ``where``.

    Args:
        value: The value.
        where: The key or option it came from.

    Returns:
        The value.

    Raises:
        SweepError: If it is not an integer.
    """
    if not isinstance(value, int) or isinstance(value, bool):
        raise SweepError(where, f"{value!r} must be an integer", value=value)
    return value


#: The most samples a sweep takes: each run writes a record of ~10 kB and a row; a
#: million of them is ~10 GB of records and days on a workstation.
MAX_SAMPLES = 1_000_000


def check_seed(value: Any, where: str) -> int:
    """A seed: an integer in [0, 2^63) (NumPy's generators take no negative seed).

    Raises:
        SweepError: If it is not such an integer.
    """
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value < 2**63:
        raise SweepError(where, f"{value!r} must be an integer from 0 to 2^63 - 1", value=value)
    return value


def check_samples(value: Any, where: str) -> int:
    """A number of samples (a positive integer).

    Args:
        value: The value.
        where: The key or option it came from.

    Returns:
        The value.

    Raises:
        SweepError: If it is not a positive integer.
    """
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        raise SweepError(where, f"{value!r} must be a positive integer (samples)", value=value)
    if value > MAX_SAMPLES:
        raise SweepError(
            where, f"{value} samples is more than {MAX_SAMPLES} (each run writes a record)",
            value=value,
        )  # fmt: skip
    return value


def check_duration(value: Any, where: str) -> float:
    """A run length [s] (a positive finite number).

    Args:
        value: The value.
        where: The key or option it came from.

    Returns:
        The value as a float.

    Raises:
        SweepError: If it is not a positive finite number.
    """
    if not (is_number(value) and math.isfinite(value) and value > 0):
        raise SweepError(where, f"{value!r} must be a positive number of seconds", value=value)
    return float(value)
