"""Integration on the root's Lie group: SE(2) and SE(3) exponentials and chart rates.

The base of a free-floating robot moves on SE(2) (planar) or SE(3) (free-flyer);
fixed-step RK4 is run in the chart ``q = q_n (+) xi`` around a step's start, whose
velocity is ``xi_dot = dexp_xi^-1 v``. These numba functions allocate nothing;
the tests hold them against Pinocchio's ``integrate`` and ``dIntegrate``.
"""

from __future__ import annotations

import numpy as np

from .._jit import njit

__all__ = [
    "chart_rate",
    "quaternion_matrix",
    "se2_chart_rate",
    "se2_integrate",
    "se3_chart_rate",
    "se3_integrate",
]


def _bernoulli_over_factorial(count: int) -> np.ndarray:
    """``B_k / k!`` for ``k < count`` with ``B_1 = +1/2``: the series of ``x / (1 - exp(-x))``."""
    from fractions import Fraction
    from math import comb

    b = [Fraction(1)]
    for m in range(1, count):
        b.append(-sum(comb(m + 1, j) * b[j] for j in range(m)) / Fraction(m + 1))
    b[1] = -b[1]
    out = np.zeros(count)
    fact = Fraction(1)
    for k in range(count):
        if k:
            fact *= k
        out[k] = float(b[k] / fact)
    return out


#: ``B_k / k!`` (``B_1 = +1/2``), a compile-time constant of :func:`se3_chart_rate`.
_BERNOULLI_OVER_FACTORIAL = _bernoulli_over_factorial(41)


@njit(cache=True)
def chart_rate(D: np.ndarray, v: np.ndarray, nb: int) -> np.ndarray:
    """``D^-1 v`` where ``D`` is the identity outside its leading ``nb x nb`` block.

    The chart correction of the Lie-group RK4 (``dIntegrate`` is the identity on
    1-DoF arm joints); Gaussian elimination with partial pivoting on the block.

    Args:
        D: ``dIntegrate`` Jacobian (nv x nv).
        v: Velocity (nv).
        nb: Size of the base block.

    Returns:
        The chart velocity (nv).
    """
    A = D[:nb, :nb].copy()
    out = v.copy()
    b = out[:nb]
    for c in range(nb):
        p = c
        for r in range(c + 1, nb):
            if abs(A[r, c]) > abs(A[p, c]):
                p = r
        if p != c:
            for k in range(nb):
                A[c, k], A[p, k] = A[p, k], A[c, k]
            b[c], b[p] = b[p], b[c]
        for r in range(c + 1, nb):
            f = A[r, c] / A[c, c]
            for k in range(c, nb):
                A[r, k] -= f * A[c, k]
            b[r] -= f * b[c]
    for c in range(nb - 1, -1, -1):
        s = b[c]
        for k in range(c + 1, nb):
            s -= A[c, k] * b[k]
        b[c] = s / A[c, c]
    return out


@njit(cache=True)
def se2_integrate(q: np.ndarray, xi: np.ndarray, out: np.ndarray) -> None:
    """``out = q (+) xi`` on a planar root then 1-DoF joints (Pinocchio's planar integrate).

    The root block is ``exp`` on SE(2) with ``(x, y, cos, sin)`` coordinates
    and the twist in the base frame, written as Pinocchio writes it (no
    renormalisation); the remaining coordinates add ``xi``.

    Args:
        q: Configuration (nq = nv + 1).
        xi: Tangent step (nv): base ``(v_x, v_y, omega)`` [m, rad], then joints [rad].
        out: Result (nq), written in place; may not alias ``q``.
    """
    vx, vy, w = xi[0], xi[1], xi[2]
    sv, cv = np.sin(w), np.cos(w)
    if abs(w) > 1e-14:
        tx = (-vy + vy * cv + vx * sv) / w
        ty = (vx + vy * sv - vx * cv) / w
    else:
        tx, ty = vx, vy
    c0, s0 = q[2], q[3]
    out[0] = c0 * tx - s0 * ty + q[0]
    out[1] = s0 * tx + c0 * ty + q[1]
    out[2] = c0 * cv - s0 * sv
    out[3] = s0 * cv + c0 * sv
    for i in range(4, q.shape[0]):
        out[i] = q[i] + xi[i - 1]


@njit(cache=True)
def se2_chart_rate(xi: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """Chart velocity of the Lie-group RK4 on a planar root: solve ``Jr(xi) out = v``.

    ``Jr`` is the right Jacobian of SE(2)'s exponential (Pinocchio's
    ``dIntegrate`` with respect to the tangent), the identity on 1-DoF joints:
    ``Jr = [[a, b, r_0], [-b, a, r_1], [0, 0, 1]]`` with ``a = sin w / w``,
    ``b = (1 - cos w) / w`` and ``r = (A rho_0 - B rho_1, B rho_0 + A rho_1)``,
    ``A = (w - sin w) / w^2``, ``B = (1 - cos w) / w^2``; series below 1e-2 rad.

    Args:
        xi: Tangent step (nv).
        v: Velocity (nv).
        out: Result (nv), written in place; may alias ``v``.
    """
    w = xi[2]
    if abs(w) < 1e-2:
        w2 = w * w
        A = w * (1.0 / 6.0 - w2 * (1.0 / 120.0 - w2 * (1.0 / 5040.0 - w2 / 362880.0)))
        B = 0.5 - w2 * (1.0 / 24.0 - w2 * (1.0 / 720.0 - w2 / 40320.0))
    else:
        sh = np.sin(0.5 * w)
        A = (w - np.sin(w)) / (w * w)
        B = 2.0 * sh * sh / (w * w)
    a, b = 1.0 - w * A, w * B
    wz = v[2]
    r0 = v[0] - (A * xi[0] - B * xi[1]) * wz
    r1 = v[1] - (B * xi[0] + A * xi[1]) * wz
    det = a * a + b * b
    out[0] = (a * r0 - b * r1) / det
    out[1] = (b * r0 + a * r1) / det
    out[2] = wz
    for i in range(3, v.shape[0]):
        out[i] = v[i]


@njit(inline="always")
def quaternion_matrix(
    x: float, y: float, z: float, w: float
) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The rotation matrix of a unit quaternion ``(x, y, z, w)``, row by row."""
    return (
        1 - 2 * (y * y + z * z),
        2 * (x * y - z * w),
        2 * (x * z + y * w),
        2 * (x * y + z * w),
        1 - 2 * (x * x + z * z),
        2 * (y * z - x * w),
        2 * (x * z - y * w),
        2 * (y * z + x * w),
        1 - 2 * (x * x + y * y),
    )


@njit(cache=True)
def se3_integrate(q: np.ndarray, xi: np.ndarray, out: np.ndarray) -> None:
    """``out = q (+) xi`` on a free-flyer root then 1-DoF joints (Pinocchio's integrate).

    The root is ``(p, quaternion x y z w)`` with the twist ``(v, omega)`` in the
    base frame: ``p' = p + R(quat) V(omega) v``, ``quat' = quat exp(omega)``,
    sign kept in ``quat``'s hemisphere and first-order renormalised, as
    Pinocchio does it; the remaining coordinates add ``xi``.

    Args:
        q: Configuration (nq = nv + 1).
        xi: Tangent step (nv): base ``(v, omega)`` [m, rad], then joints [rad].
        out: Result (nq), written in place; may not alias ``q``.
    """
    v0, v1, v2, w0, w1, w2 = xi[0], xi[1], xi[2], xi[3], xi[4], xi[5]
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    th = np.sqrt(t2)
    if th < 1e-3:
        # sin(th/2)/th, (1 - cos th)/th^2, (th - sin th)/th^3 by their series
        sh = 0.5 - t2 * (1.0 / 48.0 - t2 / 3840.0)
        ch = 1.0 - t2 * (1.0 / 8.0 - t2 / 384.0)
        B = 0.5 - t2 * (1.0 / 24.0 - t2 / 720.0)
        C = 1.0 / 6.0 - t2 * (1.0 / 120.0 - t2 / 5040.0)
    else:
        s2 = np.sin(0.5 * th)
        sh = s2 / th
        ch = np.cos(0.5 * th)
        B = 2.0 * s2 * s2 / t2
        C = (th - np.sin(th)) / (t2 * th)
    # t = V v with V = I + B [w]x + C [w]x^2
    c0, c1, c2 = w1 * v2 - w2 * v1, w2 * v0 - w0 * v2, w0 * v1 - w1 * v0
    d0, d1, d2 = w1 * c2 - w2 * c1, w2 * c0 - w0 * c2, w0 * c1 - w1 * c0
    t0, t1, tz = v0 + B * c0 + C * d0, v1 + B * c1 + C * d1, v2 + B * c2 + C * d2
    x, y, z, w = q[3], q[4], q[5], q[6]
    j00, j01, j02, j10, j11, j12, j20, j21, j22 = quaternion_matrix(x, y, z, w)
    r0 = j00 * t0 + j01 * t1 + j02 * tz
    r1 = j10 * t0 + j11 * t1 + j12 * tz
    r2 = j20 * t0 + j21 * t1 + j22 * tz
    out[0], out[1], out[2] = q[0] + r0, q[1] + r1, q[2] + r2
    ex, ey, ez, ew = sh * w0, sh * w1, sh * w2, ch
    nx = w * ex + x * ew + y * ez - z * ey
    ny = w * ey - x * ez + y * ew + z * ex
    nz = w * ez + x * ey - y * ex + z * ew
    nw = w * ew - x * ex - y * ey - z * ez
    if nx * x + ny * y + nz * z + nw * w < 0.0:
        nx, ny, nz, nw = -nx, -ny, -nz, -nw
    alpha = (3.0 - (nx * nx + ny * ny + nz * nz + nw * nw)) / 2.0
    out[3], out[4], out[5], out[6] = alpha * nx, alpha * ny, alpha * nz, alpha * nw
    for i in range(7, q.shape[0]):
        out[i] = q[i] + xi[i - 1]


@njit(cache=True)
def _se3_chart_rate_large(xi: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """:func:`se3_chart_rate` for ``|omega| > 1``: ``Jr = sum (-ad)^k / (k+1)!`` built, then solved.

    The Bernoulli series of ``Jr^-1`` only converges below ``2 pi``; ``Jr``'s
    own series converges everywhere (slowly for large steps, which an RK4
    stage of a sane run never takes).
    """
    l0, l1, l2, w0, w1, w2 = xi[0], xi[1], xi[2], xi[3], xi[4], xi[5]
    D = np.zeros((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        term = e.copy()
        acc = e.copy()
        for k in range(1, 200):
            u0, u1, u2, r0, r1, r2 = term[0], term[1], term[2], term[3], term[4], term[5]
            # term <- -ad term / (k + 1)
            f = -1.0 / (k + 1)
            term[0] = f * (w1 * u2 - w2 * u1 + l1 * r2 - l2 * r1)
            term[1] = f * (w2 * u0 - w0 * u2 + l2 * r0 - l0 * r2)
            term[2] = f * (w0 * u1 - w1 * u0 + l0 * r1 - l1 * r0)
            term[3] = f * (w1 * r2 - w2 * r1)
            term[4] = f * (w2 * r0 - w0 * r2)
            term[5] = f * (w0 * r1 - w1 * r0)
            acc += term
            if np.abs(term).max() <= 1e-17 * np.abs(acc).max():
                break
        D[:, j] = acc
    head = np.empty(6)
    head[:] = v[:6]
    res = chart_rate(D, head, 6)
    for i in range(6):
        out[i] = res[i]
    for i in range(6, v.shape[0]):
        out[i] = v[i]


@njit(cache=True)
def se3_chart_rate(xi: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """Chart velocity on a free-flyer root: solve ``Jr(xi) out = v``, ``Jr`` SE(3)'s right Jacobian.

    ``Jr^-1 = ad / (1 - exp(-ad))`` summed as its Bernoulli series
    ``I + ad/2 + ad^2/12 - ad^4/720 + ...`` applied to ``v``, with
    ``ad_xi (u, r) = (omega x u + v_xi x r, omega x r)``; the terms fall like
    ``(|omega| / 2 pi)^(2k)`` and the sum stops when they are below round-off
    (two or three terms at an RK4 stage); above |omega| = 1 rad, ``Jr`` itself is
    summed and solved. Identity on 1-DoF joints.

    Args:
        xi: Tangent step (nv).
        v: Velocity (nv).
        out: Result (nv), written in place; may alias ``v``.
    """
    l0, l1, l2, w0, w1, w2 = xi[0], xi[1], xi[2], xi[3], xi[4], xi[5]
    if w0 * w0 + w1 * w1 + w2 * w2 > 1.0:
        _se3_chart_rate_large(xi, v, out)
        return
    # ad^k v, starting at k = 0
    u0, u1, u2, r0, r1, r2 = v[0], v[1], v[2], v[3], v[4], v[5]
    s0, s1, s2, s3, s4, s5 = u0, u1, u2, r0, r1, r2
    scale = abs(u0) + abs(u1) + abs(u2) + abs(r0) + abs(r1) + abs(r2)
    for k in range(1, 41):
        a0 = w1 * u2 - w2 * u1 + l1 * r2 - l2 * r1
        a1 = w2 * u0 - w0 * u2 + l2 * r0 - l0 * r2
        a2 = w0 * u1 - w1 * u0 + l0 * r1 - l1 * r0
        b0 = w1 * r2 - w2 * r1
        b1 = w2 * r0 - w0 * r2
        b2 = w0 * r1 - w1 * r0
        u0, u1, u2, r0, r1, r2 = a0, a1, a2, b0, b1, b2
        c = _BERNOULLI_OVER_FACTORIAL[k]
        if c != 0.0:
            s0 += c * u0
            s1 += c * u1
            s2 += c * u2
            s3 += c * r0
            s4 += c * r1
            s5 += c * r2
            size = abs(c) * (abs(u0) + abs(u1) + abs(u2) + abs(r0) + abs(r1) + abs(r2))
            if size <= 1e-18 * scale:
                break
    out[0], out[1], out[2], out[3], out[4], out[5] = s0, s1, s2, s3, s4, s5
    for i in range(6, v.shape[0]):
        out[i] = v[i]
