"""Compiled forward kinematics of a floating tree: body rotations and task positions.

A tick is dozens of operations on 3x3 arrays, where NumPy's per-call overhead
(~1 us) dominates; these numba functions read the tables of
:func:`~dffsm.model.kinematics.fk_tables` and allocate nothing. Both loops call
them; the tests hold them against Pinocchio's forward kinematics.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ..numerics.lie import quaternion_matrix
from ..numerics.so3 import log3_into

__all__ = [
    "FREE_FLYER_ROOT",
    "PLANAR_ROOT",
    "REVOLUTE",
    "REVOLUTE_UNBOUNDED",
    "body_rotations",
    "end_effector_positions",
    "pose_rows_into",
    "rotations_into",
    "task_positions_into",
]


#: Joint kinds understood by :func:`rotations_into`.
PLANAR_ROOT, FREE_FLYER_ROOT, REVOLUTE, REVOLUTE_UNBOUNDED = 0, 1, 2, 3


@njit(cache=True)
def rotations_into(
    q: np.ndarray,
    kind: np.ndarray,
    parent: np.ndarray,
    iq: np.ndarray,
    place: np.ndarray,
    axis: np.ndarray,
    R: np.ndarray,
) -> None:
    """World rotations ``R_b = R_parent P_b Rot(a_b, q_b)`` of a floating tree, no allocation.

    The root's rotation comes from its yaw (planar, ``cos, sin`` in
    ``q[2:4]``) or its quaternion (free-flyer, ``x, y, z, w`` in ``q[3:7]``).
    Tables are flat: a row-major 3x3 per body in ``place`` and ``R`` (nbod * 9),
    a 3-vector per body in ``axis`` (numba's 2-D views cost ~20 ns each on the
    fused loop's hot path). Reading the same from Pinocchio's ``oMi`` costs
    about 1 us per body in Python.

    Args:
        q: Configuration (nq).
        kind: Per body (joint order), one of the kinds above.
        parent: Parent body index (-1 for the root).
        iq: First configuration index of each joint.
        place: Rotation of each joint placement (nbod * 9).
        axis: Unit rotation axis of each revolute joint (nbod * 3).
        R: Output (nbod * 9).
    """
    for b in range(kind.shape[0]):
        i = iq[b]
        if kind[b] == PLANAR_ROOT:
            c, s = q[i + 2], q[i + 3]
            j00, j01, j02, j10, j11, j12, j20, j21, j22 = c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0
        elif kind[b] == FREE_FLYER_ROOT:
            j00, j01, j02, j10, j11, j12, j20, j21, j22 = quaternion_matrix(
                q[i + 3], q[i + 4], q[i + 5], q[i + 6]
            )
        else:
            if kind[b] == REVOLUTE:
                c, s = math.cos(q[i]), math.sin(q[i])
            else:
                c, s = q[i], q[i + 1]
            a0, a1, a2 = axis[3 * b], axis[3 * b + 1], axis[3 * b + 2]
            t = 1.0 - c
            j00, j01, j02 = c + t * a0 * a0, t * a0 * a1 - s * a2, t * a0 * a2 + s * a1
            j10, j11, j12 = t * a0 * a1 + s * a2, c + t * a1 * a1, t * a1 * a2 - s * a0
            j20, j21, j22 = t * a0 * a2 - s * a1, t * a1 * a2 + s * a0, c + t * a2 * a2
        for r in range(3):
            p0, p1, p2 = place[9 * b + 3 * r], place[9 * b + 3 * r + 1], place[9 * b + 3 * r + 2]
            R[9 * b + 3 * r] = p0 * j00 + p1 * j10 + p2 * j20
            R[9 * b + 3 * r + 1] = p0 * j01 + p1 * j11 + p2 * j21
            R[9 * b + 3 * r + 2] = p0 * j02 + p1 * j12 + p2 * j22
        p = parent[b]
        if p >= 0:
            for col in range(3):
                l0, l1, l2 = R[9 * b + col], R[9 * b + 3 + col], R[9 * b + 6 + col]
                for r in range(3):
                    R[9 * b + 3 * r + col] = (
                        R[9 * p + 3 * r] * l0
                        + R[9 * p + 3 * r + 1] * l1
                        + R[9 * p + 3 * r + 2] * l2
                    )


@njit(cache=True)
def task_positions_into(
    q: np.ndarray,
    kind: np.ndarray,
    parent: np.ndarray,
    iq: np.ndarray,
    place: np.ndarray,
    axis: np.ndarray,
    offset: np.ndarray,
    ee_body: np.ndarray,
    ee_offset: np.ndarray,
    p_e: int,
    R: np.ndarray,
    P: np.ndarray,
    out: np.ndarray,
) -> None:
    """World positions of end-effector frames (the leading ``p_e`` axes of each), no allocation.

    ``p_k = p_parent + R_parent t_k`` along the tree, with the rotations of
    :func:`rotations_into`; the root's translation is in its placement's frame.
    Leaves the body rotations in ``R`` and the joint origins in ``P``.

    Args:
        q: Configuration (nq).
        kind: As in :func:`rotations_into`.
        parent: As in :func:`rotations_into`.
        iq: As in :func:`rotations_into`.
        place: As in :func:`rotations_into` (nbod * 9).
        axis: As in :func:`rotations_into` (nbod * 3).
        offset: Translation of each joint placement in its parent's frame (nbod * 3).
        ee_body: Body carrying each end-effector frame.
        ee_offset: Position of each frame in its body's frame (n_ee * 3).
        p_e: Task rows per end effector.
        R: Output rotations (nbod * 9).
        P: Output joint origins (nbod * 3) [m].
        out: Output ``x`` (n_ee * p_e) [m].
    """
    rotations_into(q, kind, parent, iq, place, axis, R)
    for b in range(kind.shape[0]):
        p = parent[b]
        if p < 0:
            i = iq[b]
            lz = q[i + 2] if kind[b] == FREE_FLYER_ROOT else 0.0
            for r in range(3):
                P[3 * b + r] = offset[3 * b + r] + (
                    place[9 * b + 3 * r] * q[i]
                    + place[9 * b + 3 * r + 1] * q[i + 1]
                    + place[9 * b + 3 * r + 2] * lz
                )
        else:
            for r in range(3):
                P[3 * b + r] = P[3 * p + r] + (
                    R[9 * p + 3 * r] * offset[3 * b]
                    + R[9 * p + 3 * r + 1] * offset[3 * b + 1]
                    + R[9 * p + 3 * r + 2] * offset[3 * b + 2]
                )
    for e in range(ee_body.shape[0]):
        b = ee_body[e]
        for r in range(p_e):
            out[e * p_e + r] = P[3 * b + r] + (
                R[9 * b + 3 * r] * ee_offset[3 * e]
                + R[9 * b + 3 * r + 1] * ee_offset[3 * e + 1]
                + R[9 * b + 3 * r + 2] * ee_offset[3 * e + 2]
            )


@njit(cache=True)  # called, not inlined: compiled once, not typed again in every kernel
def pose_rows_into(
    R: np.ndarray,
    pf: np.ndarray,
    ee_body: np.ndarray,
    ee_rot: np.ndarray,
    pe: int,
    po: int,
    S: np.ndarray,
    out: np.ndarray,
) -> None:
    """Pose-task coordinates: each end effector's ``pe`` position rows, then its orientation.

    The frame's rotation is its body's times its placement in the body,
    ``R_b R_f``; its orientation rows are ``log(R_b R_f)`` (``po = 3``) or
    its yaw ``atan2(r_10, r_00)`` (``po = 1``), as
    :meth:`~dffsm.model.reduced.ReducedModel.task_coordinates` forms them.

    Args:
        R: Body rotations (nbod * 9), from :func:`task_positions_into`.
        pf: The frames' world positions, all three axes (n_ee * 3) [m].
        ee_body: Body carrying each end-effector frame.
        ee_rot: Rotation of each frame in its body (n_ee * 9).
        pe: Position rows per end effector.
        po: Orientation rows per end effector (1 or 3).
        S: Scratch (9).
        out: Output ``x`` (n_ee * (pe + po)) [m, rad].
    """
    pt = pe + po
    for e in range(ee_body.shape[0]):
        b = ee_body[e]
        for r in range(pe):
            out[e * pt + r] = pf[3 * e + r]
        for i in range(3):
            for j in range(3):
                S[3 * i + j] = (R[9 * b + 3 * i] * ee_rot[9 * e + j]
                                + R[9 * b + 3 * i + 1] * ee_rot[9 * e + 3 + j]
                                + R[9 * b + 3 * i + 2] * ee_rot[9 * e + 6 + j])  # fmt: skip
        if po == 1:
            out[e * pt + pe] = math.atan2(S[3], S[0])
        else:
            log3_into(S, out, e * pt + pe)


@njit(cache=True)
def body_rotations(
    q: np.ndarray,
    kind: np.ndarray,
    parent: np.ndarray,
    idx_q: np.ndarray,
    placement: np.ndarray,
    axis: np.ndarray,
) -> np.ndarray:
    """:func:`rotations_into` with the tables of :func:`dffsm.model.kinematics.fk_tables`.

    Args:
        q: Configuration (nq).
        kind: Per body (joint order), one of the kinds above.
        parent: Parent body index (-1 for the root).
        idx_q: First configuration index of each joint.
        placement: Rotation of each joint placement (n_bodies x 3 x 3).
        axis: Unit rotation axis of each revolute joint (n_bodies x 3).

    Returns:
        ``R_b`` (n_bodies x 3 x 3).
    """
    nbod = kind.shape[0]
    R = np.empty(nbod * 9)
    rotations_into(
        q,
        kind,
        parent,
        idx_q,
        np.ascontiguousarray(placement).reshape(nbod * 9),
        np.ascontiguousarray(axis).reshape(nbod * 3),
        R,
    )
    return R.reshape((nbod, 3, 3))


@njit(cache=True)
def end_effector_positions(
    q: np.ndarray,
    kind: np.ndarray,
    parent: np.ndarray,
    idx_q: np.ndarray,
    placement: np.ndarray,
    axis: np.ndarray,
    offset: np.ndarray,
    ee_body: np.ndarray,
    ee_offset: np.ndarray,
    p_e: int,
    ee_rot: np.ndarray,
    p_o: int,
) -> np.ndarray:
    """:func:`task_positions_into` with the tables of :func:`dffsm.model.kinematics.fk_tables`.

    With orientation rows (``p_o`` > 0), each end effector's coordinates are
    its position, then its orientation (:func:`pose_rows_into`).

    Args:
        q: Configuration (nq).
        kind: As in :func:`body_rotations`.
        parent: As in :func:`body_rotations`.
        idx_q: As in :func:`body_rotations`.
        placement: As in :func:`body_rotations`.
        axis: As in :func:`body_rotations`.
        offset: Translation of each joint placement in its parent's frame (n_bodies x 3).
        ee_body: Body carrying each end-effector frame.
        ee_offset: Position of each frame in its body's frame (n_ee x 3).
        p_e: Position rows per end effector.
        ee_rot: Rotation of each frame in its body (n_ee x 3 x 3).
        p_o: Orientation rows per end effector (0, 1 or 3).

    Returns:
        ``x`` (n_ee * (p_e + p_o)) [m, rad].
    """
    nbod, n_ee = kind.shape[0], ee_body.shape[0]
    x = np.empty(n_ee * (p_e + p_o))
    R = np.empty(nbod * 9)
    pf = np.empty(n_ee * 3) if p_o > 0 else x
    task_positions_into(
        q,
        kind,
        parent,
        idx_q,
        np.ascontiguousarray(placement).reshape(nbod * 9),
        np.ascontiguousarray(axis).reshape(nbod * 3),
        np.ascontiguousarray(offset).reshape(nbod * 3),
        ee_body,
        np.ascontiguousarray(ee_offset).reshape(n_ee * 3),
        3 if p_o > 0 else p_e,
        R,
        np.empty(nbod * 3),
        pf,
    )
    if p_o > 0:
        pose_rows_into(R, pf, ee_body, np.ascontiguousarray(ee_rot).reshape(n_ee * 9), p_e, p_o,
                       np.empty(9), x)  # fmt: skip
    return x
