"""Compiled: the estimated Jacobian ``J_hat``, ``Y_k' z`` and the nominal frame Jacobian.

All three read the world joint Jacobians ``data.J`` that Pinocchio's
``computeCoriolisMatrix`` (or ``computeJointJacobians``) leaves: column ``j``
holds the linear and angular velocity of joint ``j``'s motion, rows 3-5 its
world axis ``a_j`` (docs/math.md section 3):

- ``J_hat``: column ``j`` of end effector ``e`` is ``a_j x U_j`` with
  ``U_j = sum over the bodies velocity j moves of R_b w_b^e`` (subtree sums),
  then ``J_hat = J_f T``;
- ``Y_k' z``: block ``(e, b)`` is ``R_b' (z_e x omega_b)``;
- the nominal frame Jacobian as ``getFrameJacobian(LOCAL_WORLD_ALIGNED)``
  builds it: each supporting joint column moved to the frame (``v - p x w``).

Tables (flat, int64): ``index`` (np x 3) the end effector, body and axis of
each parameter; ``parent`` each body's parent; ``vbody`` the body each
velocity moves first; ``support`` (nee x nv) 1 where a velocity moves an end
effector's body.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._jit import njit
from .elimination import times_T_flat_into

__all__ = [
    "frame_jacobian_into",
    "jhat_into",
    "regressor_transpose_into",
    "support_table",
    "velocity_bodies",
]


@njit(cache=True, inline="always")
def jhat_into(
    R: np.ndarray,
    theta: np.ndarray,
    index: np.ndarray,
    parent: np.ndarray,
    vbody: np.ndarray,
    Jw: np.ndarray,
    T: np.ndarray,
    sizes: tuple[int, int, int, int, int, int, int],
    W: np.ndarray,
    S: np.ndarray,
    Jf: np.ndarray,
    Jh: np.ndarray,
) -> None:
    """``J_hat(q, theta)`` from the body rotations and the world joint Jacobians.

    Args:
        R: Body rotations, flat (nbod x 9).
        theta: Parameter estimate (np) [m].
        index: (np x 3) flat: end effector, body, axis of each parameter.
        parent: Parent body of each body (-1 for the root).
        vbody: The body each velocity moves first (nv).
        Jw: World joint Jacobians ``data.J`` (6 x nv).
        T: Velocity map, flat (nv x n).
        sizes: ``(nv, n, nb, pe, nbod, nee, np)``.
        W: Scratch (nee x nbod x 3), zero outside the parameters' slots.
        S: Scratch (nbod x 3).
        Jf: Output ``J_hat`` on all velocities, flat (m x nv).
        Jh: Output ``J_hat``, flat (m x n) [m/rad].
    """
    nv, n, nb, pe, nbod, nee, npar = sizes
    for i in range(npar):
        W[3 * (index[3 * i] * nbod + index[3 * i + 1]) + index[3 * i + 2]] = theta[i]
    for e in range(nee):
        # S_b = sum over b's subtree of R_c w_c; U_j = S of the body velocity j moves
        for b in range(nbod):
            wo = 3 * (e * nbod + b)
            w0, w1, w2 = W[wo], W[wo + 1], W[wo + 2]
            S[3 * b] = R[9 * b] * w0 + R[9 * b + 1] * w1 + R[9 * b + 2] * w2
            S[3 * b + 1] = R[9 * b + 3] * w0 + R[9 * b + 4] * w1 + R[9 * b + 5] * w2
            S[3 * b + 2] = R[9 * b + 6] * w0 + R[9 * b + 7] * w1 + R[9 * b + 8] * w2
        for b in range(nbod - 1, 0, -1):
            p = parent[b]
            S[3 * p] += S[3 * b]
            S[3 * p + 1] += S[3 * b + 1]
            S[3 * p + 2] += S[3 * b + 2]
        for j in range(nv):
            b = vbody[j]
            u0, u1, u2 = S[3 * b], S[3 * b + 1], S[3 * b + 2]
            a0, a1, a2 = Jw[3, j], Jw[4, j], Jw[5, j]
            Jf[(e * pe) * nv + j] = a1 * u2 - a2 * u1
            if pe > 1:
                Jf[(e * pe + 1) * nv + j] = a2 * u0 - a0 * u2
            if pe > 2:
                Jf[(e * pe + 2) * nv + j] = a0 * u1 - a1 * u0
    times_T_flat_into(Jf, nee * pe, T, nb, nv, n, Jh)


@njit(cache=True, inline="always")
def regressor_transpose_into(
    R: np.ndarray,
    z: np.ndarray,
    v: np.ndarray,
    index: np.ndarray,
    parent: np.ndarray,
    vbody: np.ndarray,
    Jw: np.ndarray,
    sizes: tuple[int, int, int, int],
    omega: np.ndarray,
    out: np.ndarray,
) -> None:
    """``Y_k(q, omega)' z`` without forming ``Y_k``.

    Args:
        R: Body rotations, flat (nbod x 9).
        z: A task-position vector (m) [m].
        v: Full velocity (nv); the body rates ``omega_b`` come from it.
        index: As :func:`jhat_into`.
        parent: As :func:`jhat_into`.
        vbody: As :func:`jhat_into`.
        Jw: As :func:`jhat_into`.
        sizes: ``(nv, pe, nbod, np)``.
        omega: Scratch: the world body angular velocities (nbod x 3) [rad/s].
        out: Output (np).
    """
    nv, pe, nbod, npar = sizes
    # omega_b = omega_parent + the axes of b's own velocities times their rates
    omega[:] = 0.0
    for j in range(nv):
        b = vbody[j]
        omega[3 * b] += Jw[3, j] * v[j]
        omega[3 * b + 1] += Jw[4, j] * v[j]
        omega[3 * b + 2] += Jw[5, j] * v[j]
    for b in range(1, nbod):
        p = parent[b]
        omega[3 * b] += omega[3 * p]
        omega[3 * b + 1] += omega[3 * p + 1]
        omega[3 * b + 2] += omega[3 * p + 2]
    last_e, last_b = -1, -1
    cr0 = cr1 = cr2 = 0.0
    for i in range(npar):
        e, b, ax = index[3 * i], index[3 * i + 1], index[3 * i + 2]
        if e != last_e or b != last_b:
            ze0 = z[e * pe]
            ze1 = z[e * pe + 1] if pe > 1 else 0.0
            ze2 = z[e * pe + 2] if pe > 2 else 0.0
            w0, w1, w2 = omega[3 * b], omega[3 * b + 1], omega[3 * b + 2]
            cr0 = ze1 * w2 - ze2 * w1
            cr1 = ze2 * w0 - ze0 * w2
            cr2 = ze0 * w1 - ze1 * w0
            last_e, last_b = e, b
        out[i] = R[9 * b + ax] * cr0 + R[9 * b + 3 + ax] * cr1 + R[9 * b + 6 + ax] * cr2


@njit(cache=True, inline="always")
def frame_jacobian_into(
    pf: np.ndarray,
    support: np.ndarray,
    Jw: np.ndarray,
    T: np.ndarray,
    sizes: tuple[int, int, int, int, int, int],
    Jf: np.ndarray,
    Jh: np.ndarray,
) -> None:
    """The generalized Jacobian ``J_g = J_e T`` of the end-effector positions (and orientations).

    A pose task's orientation rows (``po`` per end effector, after its
    positions) are the world angular velocity's: the supporting joints' axes,
    all three (``po = 3``) or z (``po = 1``, planar yaw).

    Args:
        pf: The end-effector frames' world positions (nee x 3) [m].
        support: (nee x nv) flat: 1 where a velocity moves the end effector's body.
        Jw: World joint Jacobians ``data.J`` (6 x nv).
        T: Velocity map, flat (nv x n).
        sizes: ``(nv, n, nb, pe, po, nee)``.
        Jf: Output ``J_e``, flat (m x nv).
        Jh: Output ``J_g``, flat (m x n) [m/rad; rad/rad].
    """
    nv, n, nb, pe, po, nee = sizes
    pt = pe + po
    for e in range(nee):
        p0, p1, p2 = pf[3 * e], pf[3 * e + 1], pf[3 * e + 2]
        for j in range(nv):
            on = support[e * nv + j] != 0
            w0, w1, w2 = Jw[3, j], Jw[4, j], Jw[5, j]
            for r in range(pe):
                if not on:
                    val = 0.0
                elif r == 0:
                    val = Jw[0, j] - (p1 * w2 - p2 * w1)
                elif r == 1:
                    val = Jw[1, j] - (p2 * w0 - p0 * w2)
                else:
                    val = Jw[2, j] - (p0 * w1 - p1 * w0)
                Jf[(e * pt + r) * nv + j] = val
            for r in range(po):
                Jf[(e * pt + pe + r) * nv + j] = Jw[5 if po == 1 else 3 + r, j] if on else 0.0
    times_T_flat_into(Jf, nee * pt, T, nb, nv, n, Jh)


def velocity_bodies(model: pin.Model) -> np.ndarray:
    """The ``vbody`` table: for each velocity index, the body (joint order, root 0) it moves.

    Returns:
        int64 (nv).
    """
    out = np.zeros(model.nv, dtype=np.int64)
    for k in range(1, model.njoints):
        joint = model.joints[k]
        out[joint.idx_v : joint.idx_v + joint.nv] = k - 1
    return out


def support_table(model: pin.Model, ee_body: np.ndarray) -> np.ndarray:
    """The ``support`` table: 1 where a velocity moves an end effector's body.

    Args:
        model: The Pinocchio model.
        ee_body: The body (joint order, root 0) that carries each end effector.

    Returns:
        int64 (nee x nv).
    """
    out = np.zeros((len(ee_body), model.nv), dtype=np.int64)
    for e, b in enumerate(ee_body):
        for j in model.supports[int(b) + 1]:
            if j > 0:
                joint = model.joints[j]
                out[e, joint.idx_v : joint.idx_v + joint.nv] = 1
    return out
