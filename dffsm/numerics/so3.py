"""Rotations for orientation tasks: the exponential and logarithm of SO(3) and the task error.

A pose task's coordinates hold each end effector's orientation as a rotation
vector (spatial, ``log(R)``) or its yaw (planar), after its position
(docs/math.md section 11). The error of a rotation ``R`` against a desired
``R_d`` is the world-frame rotation vector ``e = log(R R_d')``: it pairs with
the world angular velocity of the angular Jacobian rows, and
``d/dt |e|^2 / 2 = e . (omega - omega_d)`` holds exactly, at any size of the
error (docs/math.md 11.2), which is what keeps the controllers' Lyapunov
arguments on those rows. The planar error is the yaw difference wrapped to
``(-pi, pi]``, the spatial error's z component for rotations about z.

These numba functions allocate nothing on the hot path; the tests hold them
against Pinocchio's ``exp3``/``log3`` and finite differences.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

__all__ = [
    "exp3_into",
    "log3_into",
    "rotation_matrices",
    "rotation_vectors",
    "rotations_of",
    "task_error_into",
    "task_errors",
    "wrap_angle",
]

#: Below this rotation angle [rad] the closed forms' ratios take their Taylor series.
_SMALL = 1e-4
#: Below this cosine of the angle (about 172 deg) the logarithm reads the axis from
#: the symmetric part: the skew part's ``2 sin`` vanishes at pi.
_NEAR_PI_COS = -0.99


@njit(cache=True, inline="always")
def exp3_into(w0: float, w1: float, w2: float, R: np.ndarray) -> None:
    """``R = exp(w^)`` by Rodrigues' formula, row-major into ``R`` (9).

    Args:
        w0: Rotation vector, x [rad].
        w1: Rotation vector, y [rad].
        w2: Rotation vector, z [rad].
        R: Output (9).
    """
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    if t2 < _SMALL * _SMALL:
        a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
        b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
    else:
        t = math.sqrt(t2)
        a = math.sin(t) / t
        b = (1.0 - math.cos(t)) / t2
    R[0] = 1.0 - b * (w1 * w1 + w2 * w2)
    R[1] = b * w0 * w1 - a * w2
    R[2] = b * w0 * w2 + a * w1
    R[3] = b * w0 * w1 + a * w2
    R[4] = 1.0 - b * (w0 * w0 + w2 * w2)
    R[5] = b * w1 * w2 - a * w0
    R[6] = b * w0 * w2 - a * w1
    R[7] = b * w1 * w2 + a * w0
    R[8] = 1.0 - b * (w0 * w0 + w1 * w1)


@njit(cache=True, inline="always")
def log3_into(R: np.ndarray, out: np.ndarray, o: int) -> None:
    """``log(R)^v`` of a row-major rotation (9) into ``out[o:o + 3]``, angle in [0, pi].

    The angle is ``atan2(sin, cos)`` of the skew and trace parts, accurate at
    every angle (``acos`` loses half the digits near 0 and pi); near pi the
    axis comes from ``(R + R')/2 - cos I = (1 - cos) a a'``, signed by the
    skew part.

    Args:
        R: Rotation (9).
        out: Output.
        o: Where the three entries go.
    """
    v0, v1, v2 = R[7] - R[5], R[2] - R[6], R[3] - R[1]
    s = 0.5 * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    c = min(max(0.5 * (R[0] + R[4] + R[8] - 1.0), -1.0), 1.0)
    t = math.atan2(s, c)
    if c > _NEAR_PI_COS:
        # theta / (2 sin theta), its series where sin theta ~ theta
        k = 0.5 + t * t / 12.0 + 7.0 * t**4 / 720.0 if t < _SMALL else 0.5 * t / s
        out[o], out[o + 1], out[o + 2] = k * v0, k * v1, k * v2
        return
    d = 1.0 - c
    b00, b11, b22 = (R[0] - c) / d, (R[4] - c) / d, (R[8] - c) / d
    b01, b02, b12 = 0.5 * (R[1] + R[3]) / d, 0.5 * (R[2] + R[6]) / d, 0.5 * (R[5] + R[7]) / d
    if b00 >= b11 and b00 >= b22:
        a0 = math.sqrt(max(b00, 0.0))
        a1, a2 = b01 / a0, b02 / a0
    elif b11 >= b22:
        a1 = math.sqrt(max(b11, 0.0))
        a0, a2 = b01 / a1, b12 / a1
    else:
        a2 = math.sqrt(max(b22, 0.0))
        a0, a1 = b02 / a2, b12 / a2
    n = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    if a0 * v0 + a1 * v1 + a2 * v2 < 0.0:
        n = -n
    out[o], out[o + 1], out[o + 2] = t * a0 / n, t * a1 / n, t * a2 / n


@njit(cache=True, inline="always")
def wrap_angle(d: float) -> float:
    """``d`` wrapped to ``(-pi, pi]`` [rad]."""
    w = (d + math.pi) % (2.0 * math.pi) - math.pi  # Python's %: in [0, 2 pi)
    return math.pi if w == -math.pi else w


# not inlined: a kernel calls it (compiled once for all shapes) rather than typing its
# rotations again in each kernel, which made every kernel's compile a quarter slower
@njit(cache=True)
def task_error_into(
    x: np.ndarray, x_d: np.ndarray, pe: int, po: int, nee: int, S: np.ndarray, e: np.ndarray
) -> None:
    """The task error ``e = x (-) x_d`` (m), end effector by end effector.

    Position rows ``x - x_d`` [m]; orientation rows (``po`` per end effector
    after its ``pe`` positions) ``log(exp(x) exp(x_d)')`` [rad] (spatial, the
    rows rotation vectors) or the wrapped yaw difference (planar). Without
    orientation rows this is ``x - x_d`` itself, bit for bit.

    Args:
        x: Measured task coordinates (m).
        x_d: Desired task coordinates (m).
        pe: Position rows per end effector.
        po: Orientation rows per end effector: 0, 1 (yaw) or 3.
        nee: End effectors.
        S: Scratch (27).
        e: Output (m).
    """
    pt = pe + po
    for k in range(nee):
        o = k * pt
        for i in range(pe):
            e[o + i] = x[o + i] - x_d[o + i]
        if po == 1:
            e[o + pe] = wrap_angle(x[o + pe] - x_d[o + pe])
        elif po == 3:
            r = o + pe
            exp3_into(x[r], x[r + 1], x[r + 2], S[0:9])
            exp3_into(x_d[r], x_d[r + 1], x_d[r + 2], S[9:18])
            # E = R R_d'
            for a in range(3):
                for b in range(3):
                    S[18 + 3 * a + b] = (S[3 * a] * S[9 + 3 * b] + S[3 * a + 1] * S[10 + 3 * b]
                                         + S[3 * a + 2] * S[11 + 3 * b])  # fmt: skip
            log3_into(S[18:27], e, r)


@njit(cache=True)
def task_errors(x: np.ndarray, x_d: np.ndarray, pe: int, po: int) -> np.ndarray:
    """:func:`task_error_into` on every row of a log.

    Args:
        x: Measured task coordinates (N, m).
        x_d: Desired task coordinates (N, m).
        pe: Position rows per end effector.
        po: Orientation rows per end effector.

    Returns:
        The errors (N, m).
    """
    N, m = x.shape
    out = np.empty((N, m))
    S = np.empty(27)
    for k in range(N):
        task_error_into(x[k], x_d[k], pe, po, m // (pe + po), S, out[k])
    return out


def rotations_of(x: np.ndarray, pe: int, po: int) -> np.ndarray:
    """Each end effector's rotation matrix from a log's task coordinates.

    Args:
        x: Task coordinates (N, m).
        pe: Position rows per end effector.
        po: Orientation rows per end effector: 1 (yaw: 2 x 2 matrices) or 3.

    Returns:
        (N, end effectors, 3, 3), or (N, end effectors, 2, 2) planar.
    """
    x = np.asarray(x, dtype=float)
    pt = pe + po
    nee = x.shape[1] // pt
    o = x.reshape(len(x), nee, pt)[:, :, pe:]
    if po == 1:
        c, s = np.cos(o[..., 0]), np.sin(o[..., 0])
        return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    return rotation_matrices(np.ascontiguousarray(o.reshape(-1, 3))).reshape(len(x), nee, 3, 3)


@njit(cache=True)
def rotation_matrices(w: np.ndarray) -> np.ndarray:
    """``exp(w^)`` of each row of ``w`` (N, 3) [rad]: (N, 9), row-major."""
    out = np.empty((w.shape[0], 9))
    for k in range(w.shape[0]):
        exp3_into(w[k, 0], w[k, 1], w[k, 2], out[k])
    return out


@njit(cache=True)
def rotation_vectors(R: np.ndarray) -> np.ndarray:
    """``log(R)^v`` of each row-major rotation of ``R`` (N, 9): (N, 3) [rad]."""
    out = np.empty((R.shape[0], 3))
    for k in range(R.shape[0]):
        log3_into(R[k], out[k], 0)
    return out
