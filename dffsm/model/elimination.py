"""Base elimination at zero momentum, compiled (docs/math.md section 2).

``v_b = G dq`` with ``G = -H_bb^-1 H_bm``, ``nu = T dq`` with ``T = [G; I]``,
``M* = T' H T = H_m: T`` (the base rows of ``H T`` vanish) and
``C* = T' C(q, T dq) T``. Written once, allocation-free over flat arrays:
the fused loop calls these on regions of its buffer, the object loop's
controllers and :class:`~dffsm.model.reduced.ReducedModel` on arrays of their own.

:func:`momentum_drift_into` is the momentum-aware controllers' estimate of the
task drift ``J_e s`` (docs/math.md section 10.5).
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from ..numerics.linalg import cholesky_into, cholesky_solve_into

__all__ = [
    "base_elimination_into",
    "momentum_drift_into",
    "reduced_coriolis_into",
    "times_T_into",
]


@njit(cache=True, inline="always")
def times_T_into(
    A: np.ndarray, r0: int, rows: int, T: np.ndarray, nb: int, n: int, out: np.ndarray
) -> None:
    """``out = A[r0 : r0 + rows] T`` for ``T = [G; I]``: ``A_:m + A_:b G``, row by row.

    The reduction index runs outside the output index: independent sums in the
    same order as a plain dot product.

    Args:
        A: A 2-D array (Pinocchio's) with ``nb + n`` columns.
        r0: First row of ``A`` used.
        rows: Number of rows.
        T: Velocity map, flat (nv x n).
        nb: Base velocity dimension.
        n: Arm joints.
        out: Output, flat (rows x n).
    """
    for i in range(rows):
        for j in range(n):
            out[i * n + j] = A[r0 + i, nb + j]
        for c in range(nb):
            f = A[r0 + i, c]
            for j in range(n):
                out[i * n + j] += f * T[c * n + j]


@njit(cache=True, inline="always")
def times_T_flat_into(
    A: np.ndarray, rows: int, T: np.ndarray, nb: int, nv: int, n: int, out: np.ndarray
) -> None:
    """:func:`times_T_into` for a flat ``A`` (``rows`` rows of ``nv``).

    Args:
        A: Flat (rows x nv).
        rows: Rows of ``A``.
        T: Velocity map, flat (nv x n).
        nb: Base velocity dimension.
        nv: Columns of ``A``.
        n: Arm joints.
        out: Output, flat (rows x n).
    """
    for i in range(rows):
        for j in range(n):
            out[i * n + j] = A[i * nv + nb + j]
        for c in range(nb):
            f = A[i * nv + c]
            for j in range(n):
                out[i * n + j] += f * T[c * n + j]


@njit(cache=True, inline="always")
def base_elimination_into(
    H: np.ndarray,
    dq: np.ndarray,
    nb: int,
    n: int,
    T: np.ndarray,
    M: np.ndarray,
    nu: np.ndarray,
    A: np.ndarray,
    L: np.ndarray,
) -> bool:
    """``T``, ``M* = H_m: T`` and ``nu = T dq`` from the joint-space inertia.

    Args:
        H: Joint-space inertia (``crba``), 2-D (nv x nv).
        dq: Arm joint rates (n) [rad/s].
        nb: Base velocity dimension.
        n: Arm joints.
        T: Velocity map, flat (nv x n); its lower block must hold the identity.
        M: Output ``M*``, flat (n x n).
        nu: Output zero-momentum velocity (nv).
        A: Scratch (nb * nb).
        L: Scratch (>= nb * nb).

    Returns:
        False if ``H_bb`` is not positive definite (nothing else is then valid).
    """
    for i in range(nb):
        for j in range(nb):
            A[i * nb + j] = H[i, j]
    if not cholesky_into(A, L, nb):
        return False
    # the first nb rows of T are G = -H_bb^-1 H_bm
    for i in range(nb):
        for j in range(n):
            T[i * n + j] = H[i, nb + j]
    cholesky_solve_into(L, T, nb, n)
    for i in range(nb * n):
        T[i] = -T[i]
    times_T_into(H, nb, n, T, nb, n, M)
    for i in range(nb):
        s = 0.0
        for j in range(n):
            s += T[i * n + j] * dq[j]
        nu[i] = s
    for j in range(n):
        nu[nb + j] = dq[j]
    return True


@njit(cache=True, inline="always")
def reduced_coriolis_into(
    Cf: np.ndarray, T: np.ndarray, CT: np.ndarray, C: np.ndarray, nv: int, n: int, nb: int
) -> None:
    """``C* = T' C T`` with ``T = [G; I]``.

    Args:
        Cf: Full Coriolis matrix at ``(q, T dq)`` (``computeCoriolisMatrix``), 2-D.
        T: Velocity map, flat (nv x n).
        CT: Scratch, flat (nv x n).
        C: Output ``C*``, flat (n x n).
        nv: Velocity dimension.
        n: Arm joints.
        nb: Base velocity dimension.
    """
    times_T_into(Cf, 0, nv, T, nb, n, CT)
    for i in range(n):
        for j in range(n):
            C[i * n + j] = CT[(nb + i) * n + j]
        for c in range(nb):
            f = T[c * n + i]
            for j in range(n):
                C[i * n + j] += f * CT[c * n + j]


@njit(cache=True, inline="always")
def momentum_drift_into(
    v: np.ndarray,
    T: np.ndarray,
    Jw: np.ndarray,
    x: np.ndarray,
    sizes: tuple[int, int, int, int, int],
    s: np.ndarray,
    drift: np.ndarray,
) -> None:
    """The task drift of a measured velocity off the zero-momentum map (docs/math.md 10.5).

    A pose task's orientation rows drift by the base's angular velocity offset.

    ``s_b = v_b - G dq`` is the base twist the momentum adds (the readings'
    measure of it), and ``drift = J_e s``: only the base columns of the frame
    Jacobian enter, each the world joint Jacobian's ``v_O + omega x p`` at the
    end effector's position ``p``. A planar base turns about ``z`` only, so the
    missing ``z`` of a planar task position does not enter.

    Args:
        v: Measured full velocity (nv) [m/s, rad/s].
        T: Velocity map, flat (nv x n).
        Jw: World joint Jacobians ``data.J`` at the measured configuration, 2-D (6 x nv).
        x: Measured task coordinates (m) [m, rad].
        sizes: ``(nb, n, pe, po, nee)``: position and orientation rows per end effector.
        s: Output base offset ``s_b`` (nb) [m/s, rad/s].
        drift: Output drift (m) [m/s, rad/s].
    """
    nb, n, pe, po, nee = sizes
    pt = pe + po
    for c in range(nb):
        acc = 0.0
        for j in range(n):
            acc += T[c * n + j] * v[nb + j]
        s[c] = v[c] - acc
    for e in range(nee):
        p0, p1 = x[e * pt], x[e * pt + 1]
        p2 = x[e * pt + 2] if pe == 3 else 0.0
        for r in range(pe):
            acc = 0.0
            for c in range(nb):
                w0, w1, w2 = Jw[3, c], Jw[4, c], Jw[5, c]
                if r == 0:
                    cross = w1 * p2 - w2 * p1
                elif r == 1:
                    cross = w2 * p0 - w0 * p2
                else:
                    cross = w0 * p1 - w1 * p0
                acc += (Jw[r, c] + cross) * s[c]
            drift[e * pt + r] = acc
        for r in range(po):
            acc = 0.0
            for c in range(nb):
                acc += Jw[5 if po == 1 else 3 + r, c] * s[c]
            drift[e * pt + pe + r] = acc
