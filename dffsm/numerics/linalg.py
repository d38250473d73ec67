"""Small dense linear algebra for the compiled algorithms: flat, allocation-free.

Every matrix is a flat, row-major 1-D array: numba makes a 1-D slice for free
but a 2-D view for ~20 ns of reference counting and checks, a dozen times a
tick on the fused loop's hot path.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

__all__ = ["cholesky_into", "cholesky_solve_into", "dls_gram_into"]


@njit(cache=True)
def cholesky_into(A: np.ndarray, L: np.ndarray, n: int) -> bool:
    """Lower Cholesky factor of ``A`` into ``L`` (no allocation).

    Both are flat, row-major n x n: the hot kernels keep every matrix flat,
    since numba's 2-D views cost ~20 ns each to make.

    Args:
        A: Symmetric matrix (n * n; only its lower triangle is read).
        L: Output (n * n); its lower triangle is written.
        n: Size.

    Returns:
        False if ``A`` is not positive definite (or not finite).
    """
    for i in range(n):
        for j in range(i + 1):
            s = A[i * n + j]
            for k in range(j):
                s -= L[i * n + k] * L[j * n + k]
            if i == j:
                if not s > 0.0:
                    return False
                L[i * n + i] = math.sqrt(s)
            else:
                L[i * n + j] = s / L[j * n + j]
    return True


@njit(cache=True)
def cholesky_solve_into(L: np.ndarray, B: np.ndarray, n: int, nc: int) -> None:
    """Solve ``L L' X = B`` in place for every column of ``B`` (columns interleaved).

    Each entry sees the same operations in the same order as a column-by-column
    solve, so the result is the same to the bit.

    Args:
        L: Lower factor from :func:`cholesky_into` (n * n, flat).
        B: Right-hand sides, flat row-major n x nc, overwritten by the solution.
        n: Size.
        nc: Number of right-hand sides.
    """
    for i in range(n):
        for k in range(i):
            f = L[i * n + k]
            for c in range(nc):
                B[i * nc + c] -= f * B[k * nc + c]
        d = L[i * n + i]
        for c in range(nc):
            B[i * nc + c] = B[i * nc + c] / d
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, n):
            f = L[k * n + i]
            for c in range(nc):
                B[i * nc + c] -= f * B[k * nc + c]
        d = L[i * n + i]
        for c in range(nc):
            B[i * nc + c] = B[i * nc + c] / d


@njit(cache=True, inline="always")
def dls_gram_into(J: np.ndarray, G: np.ndarray, m: int, n: int, dls: float) -> None:
    """``G = J J' + dls I`` for the flat m x n ``J``: the lower triangle, all Cholesky reads.

    Args:
        J: Flat m x n matrix.
        G: Output, flat m x m (only the lower triangle is written).
        m: Rows of ``J``.
        n: Columns of ``J``.
        dls: Damping added to the diagonal.
    """
    for i in range(m):
        for j in range(i + 1):
            s = 0.0
            for c in range(n):
                s += J[i * n + c] * J[j * n + c]
            G[i * m + j] = s
        G[i * m + i] += dls
