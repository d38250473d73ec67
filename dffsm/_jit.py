"""numba's ``njit``, for every module of dffsm that compiles.

Importing numba through here (``from .._jit import njit``) lets dffsm set up
numba's on-disk cache before the first compiled function is defined.
"""

from __future__ import annotations

from numba import njit

__all__ = ["njit"]
