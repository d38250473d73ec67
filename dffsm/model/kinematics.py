"""Kinematic parameters in linear form: the virtual manipulator (Property 1).

At zero linear momentum the system CoM ``p_G`` is fixed, and each end
effector's position relative to it is a sum of body-fixed vectors,
``p_e - p_G = sum_b R_b(q) w_b^e`` (Vafa-Dubowsky), with constant ``w_b^e``
that depend on the geometry and the mass ratios. Hence

``x_e_dot = sum_b [omega_b]x R_b w_b^e = Y_k(q, omega) theta_k``,

linear in ``theta_k = (w_b^e)``. Components whose regressor column is
identically zero (the z components on a planar robot) are not identifiable
and are left out of ``theta_k``. See docs/math.md section 3.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..exceptions import ShapeError, UnsupportedJointError
from .forward_kinematics import (
    FREE_FLYER_ROOT,
    PLANAR_ROOT,
    REVOLUTE,
    REVOLUTE_UNBOUNDED,
    body_rotations,
)

__all__ = [
    "REVOLUTE_JOINTS",
    "VirtualManipulator",
    "arm_joints",
    "arm_reach",
    "fk_tables",
    "skew",
]

#: How to get rid of a joint the kinematic parameters cannot take.
LOCK_HINT = (
    "; lock the others with [robot] locked_joints = [...] (load_robot(..., locked_joints=[...]), "
    "--lock NAME), or drop them from keep_joints"
)

# Levi-Civita symbol, to build stacks of cross-product matrices in one einsum
_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0


# skew(a).ravel() == a @ _SKEW_MAP: one matrix product builds a whole stack
_SKEW_MAP = np.ascontiguousarray(_EPS.transpose(1, 0, 2).reshape(3, 9))


def _skews(a: np.ndarray) -> np.ndarray:
    """Stack of cross-product matrices of the rows of ``a`` (k x 3 -> k x 3 x 3)."""
    return (a @ _SKEW_MAP).reshape(-1, 3, 3)


#: Joints whose motion is a pure rotation about an axis through the joint origin.
REVOLUTE_JOINTS = {
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelRUBX",
    "JointModelRUBY",
    "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned",
}


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrix: ``skew(a) @ b == cross(a, b)``.

    Args:
        v: A 3-vector.

    Returns:
        The 3x3 skew-symmetric matrix.
    """
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class VirtualManipulator:
    """The virtual-manipulator vectors of a tree and the regressor built on them.

    Args:
        model: Full model (root joint 1, the arm joints revolute).
        frame_ids: End-effector frames, in task order.
        pos_rows: Which world axes of each end effector's position make up the
            task (``(0, 1)`` planar, ``(0, 1, 2)`` spatial).

    Raises:
        UnsupportedJointError: If an arm joint is not revolute: the vectors
            ``w_b`` are constant only when every joint is a pure rotation.
    """

    def __init__(self, model: pin.Model, frame_ids: Sequence[int], pos_rows: Sequence[int]) -> None:
        """Compute ``w_b^e`` from the model and find the identifiable components."""
        bad = [
            model.names[k]
            for k in range(2, model.njoints)
            if model.joints[k].shortname() not in REVOLUTE_JOINTS
        ]
        if bad:
            raise UnsupportedJointError(
                bad,
                "the virtual-manipulator parameters need revolute arm joints" + LOCK_HINT,
            )
        self.model = model
        self.data = model.createData()
        self.frame_ids = tuple(frame_ids)
        self.pos_rows = np.asarray(pos_rows, dtype=int)
        p = len(self.pos_rows)
        # a basic slice when the rows are leading axes (x, y[, z]): no fancy-index copy
        self._pos: slice | np.ndarray = (
            slice(0, p) if np.array_equal(self.pos_rows, np.arange(p)) else self.pos_rows
        )
        self.bodies = list(range(1, model.njoints))
        self.W = np.stack([self._vectors(f) for f in self.frame_ids])  # (n_ee, n_bodies, 3)
        #: The rotation tables of :func:`fk_tables` (kind, parent, iq, placement, axis).
        self.fk = fk_tables(model)[:5]
        self.mask = self._identifiable()
        # support[b, j]: velocity j moves body b (j belongs to a joint on b's chain)
        self.support = np.zeros((len(self.bodies), model.nv))
        for b_idx, b in enumerate(self.bodies):
            for k in model.supports[b]:
                if k > 0:
                    jm = model.joints[k]
                    self.support[b_idx, jm.idx_v : jm.idx_v + jm.nv] = 1.0

    def _vectors(self, frame_id: int) -> np.ndarray:
        """``w_b^e`` for one end effector: shape (n_bodies, 3), body-fixed [m]."""
        model = self.model
        nj = model.njoints
        total = sum(model.inertias[k].mass for k in range(1, nj))
        W = np.zeros((nj, 3))

        def add_chain(k: int, weight: float) -> None:
            # p_k - p_1 = sum over the chain of R_parent(j) t_j
            while k > 1:
                W[model.parents[k]] += weight * model.jointPlacements[k].translation
                k = model.parents[k]

        frame = model.frames[frame_id]
        add_chain(frame.parentJoint, 1.0)
        W[frame.parentJoint] += frame.placement.translation
        for i in range(1, nj):
            mu = model.inertias[i].mass / total
            add_chain(i, -mu)
            W[i] -= mu * model.inertias[i].lever
        return W[1:]

    def _identifiable(self) -> np.ndarray:
        """Mask of the components whose regressor column is not identically zero."""
        rng = np.random.default_rng(0)
        model, data = self.model, self.data
        scale = np.zeros(self.W.shape)
        for _ in range(6):
            q = pin.integrate(model, pin.neutral(model), rng.uniform(-np.pi, np.pi, model.nv))
            v = rng.standard_normal(model.nv)
            pin.forwardKinematics(model, data, q, v)
            for b_idx, b in enumerate(self.bodies):
                R = data.oMi[b].rotation
                A = skew(R @ data.v[b].angular) @ R
                scale[:, b_idx, :] += np.abs(A[self.pos_rows]).sum(axis=0)
        return np.asarray(scale > 1e-12 * scale.max())

    @property
    def n_params(self) -> int:
        """Number of identifiable parameters."""
        return int(self.mask.sum())

    def parameters(self) -> np.ndarray:
        """``theta_k``: the identifiable components of every ``w_b^e`` [m].

        Returns:
            Ordered by end effector, then body (joint order, base first), then
            component (x, y, z), identifiable ones only.
        """
        return self.W[self.mask].copy()

    def expand(self, theta: np.ndarray) -> np.ndarray:
        """Full ``(n_ee, n_bodies, 3)`` array from a parameter vector.

        Args:
            theta: Parameter vector (``n_params``) [m].

        Returns:
            ``w_b^e`` with the unidentifiable components zero.

        Raises:
            ShapeError: If ``theta`` has the wrong shape.
        """
        theta = np.asarray(theta, dtype=float)
        if theta.shape != (self.n_params,):
            raise ShapeError("theta", (self.n_params,), theta.shape)
        W = np.zeros(self.W.shape)
        W[self.mask] = theta
        return W

    def regressor_from_kinematics(self, data: pin.Data) -> np.ndarray:
        """``Y_k`` from body placements and velocities already in ``data``.

        Args:
            data: Data after ``forwardKinematics(model, data, q, v)``.

        Returns:
            ``Y_k`` (n_ee * len(pos_rows), n_params): ``Y_k @ theta_k`` is the
            end-effector velocity [m/s].
        """
        n_ee, nbod, _ = self.W.shape
        p = len(self.pos_rows)
        Y = np.zeros((n_ee * p, n_ee, nbod, 3))
        for b_idx, b in enumerate(self.bodies):
            R = data.oMi[b].rotation
            A = (skew(R @ data.v[b].angular) @ R)[self.pos_rows]
            for e in range(n_ee):
                Y[e * p : (e + 1) * p, e, b_idx, :] = A
        return Y[:, self.mask]

    def regressor(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``Y_k(q, omega)`` at a full state.

        Args:
            q: Full configuration (nq).
            v: Full velocity (nv), base rates as Pinocchio's root joint defines them.

        Returns:
            ``Y_k`` as in :meth:`regressor_from_kinematics`.
        """
        pin.forwardKinematics(self.model, self.data, q, v)
        return self.regressor_from_kinematics(self.data)

    def jacobian(self, q: np.ndarray, T: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Estimated position Jacobian, linear in ``theta``.

        ``J_hat dq = sum_b [omega_b]x R_b w_b`` with ``omega_b = J_omega,b T dq``,
        i.e. ``J_hat = -sum_b [R_b w_b]x J_omega,b T``.

        Args:
            q: Full configuration (nq).
            T: Velocity map (nv x n) used to predict the body rates.
            theta: Parameter estimate (``n_params``) [m].

        Returns:
            ``J_hat`` (n_ee * len(pos_rows), n) [m/rad].
        """
        W = self.expand(theta)
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        n_ee = W.shape[0]
        p = len(self.pos_rows)
        out = np.zeros((n_ee * p, model.nv))
        for b_idx, b in enumerate(self.bodies):
            R = data.oMi[b].rotation
            Jw = pin.getJointJacobian(model, data, b, pin.WORLD)[3:]
            for e in range(n_ee):
                out[e * p : (e + 1) * p] -= (skew(R @ W[e, b_idx]) @ Jw)[self.pos_rows]
        return out @ T

    def rotations(self, data: pin.Data) -> np.ndarray:
        """World rotations of the bodies, stacked (n_bodies, 3, 3).

        Args:
            data: Data with the joint placements filled.

        Returns:
            ``R_b`` for every body, base first.
        """
        oMi = data.oMi
        return np.array([oMi[b].rotation for b in self.bodies])

    def rotations_from_q(self, q: np.ndarray) -> np.ndarray:
        """:meth:`rotations` computed from ``q`` in one compiled call.

        Args:
            q: Configuration (nq).

        Returns:
            ``R_b`` for every body, base first (n_bodies x 3 x 3).
        """
        return body_rotations(q, *self.fk)

    def relative_positions(self, q: np.ndarray, theta: np.ndarray | None = None) -> np.ndarray:
        """``sum_b R_b w_b^e`` for each end effector: ``p_e - p_G`` [m].

        Args:
            q: Full configuration (nq).
            theta: Parameters; the model's own when omitted.

        Returns:
            Array (n_ee, 3).
        """
        W = self.W if theta is None else self.expand(theta)
        pin.forwardKinematics(self.model, self.data, q)
        out = np.zeros((W.shape[0], 3))
        for b_idx, b in enumerate(self.bodies):
            out += W[:, b_idx, :] @ self.data.oMi[b].rotation.T
        return out


def fk_tables(model: pin.Model) -> tuple[np.ndarray, ...]:
    """Tables for the compiled kinematics (:func:`~dffsm.model.forward_kinematics.body_rotations`).

    Args:
        model: A floating-base model whose other joints are revolute.

    Returns:
        ``(kind, parent, idx_q, placement, axis, offset)`` per body (joint order).

    Raises:
        UnsupportedJointError: If a non-root joint is not revolute.
    """
    bad = [
        model.names[k]
        for k in range(2, model.njoints)
        if model.joints[k].shortname() not in REVOLUTE_JOINTS
    ]
    if bad:
        raise UnsupportedJointError(
            bad, "the compiled kinematics need revolute arm joints" + LOCK_HINT
        )
    nbod = model.njoints - 1
    kind = np.zeros(nbod, dtype=np.int64)
    parent = np.zeros(nbod, dtype=np.int64)
    idx_q = np.zeros(nbod, dtype=np.int64)
    placement = np.zeros((nbod, 3, 3))
    axis = np.zeros((nbod, 3))
    offset = np.zeros((nbod, 3))
    for b_idx, k in enumerate(range(1, model.njoints)):
        joint = model.joints[k]
        name = joint.shortname()
        parent[b_idx] = model.parents[k] - 1  # body index; the root's parent is -1
        idx_q[b_idx] = joint.idx_q
        placement[b_idx] = model.jointPlacements[k].rotation
        offset[b_idx] = model.jointPlacements[k].translation
        if k == 1:
            kind[b_idx] = {"JointModelPlanar": PLANAR_ROOT}.get(name, FREE_FLYER_ROOT)
            continue
        kind[b_idx] = REVOLUTE_UNBOUNDED if joint.nq == 2 else REVOLUTE
        if name[-1] in "XYZ" and "Unaligned" not in name:
            axis[b_idx] = np.eye(3)["XYZ".index(name[-1])]
        else:
            axis[b_idx] = joint.extract().axis
    return kind, parent, idx_q, placement, axis, offset


def arm_joints(model: pin.Model, frame_ids: Sequence[int], nb: int) -> list[list[int]]:
    """The arm joints of each end effector, from the kinematic tree.

    A joint belongs to the first end effector whose chain (the joints from the
    root to the frame's parent joint) contains it; joints on no end effector's
    chain (a wrist camera's, say) make one last group, if there are any.

    Args:
        model: The Pinocchio model (joint 1 the floating root).
        frame_ids: The end-effector frames.
        nb: Base velocity dimension (the root joint's ``nv``).

    Returns:
        Lists of indices into ``dq`` (0 is the first arm velocity), in ``dq`` order.
    """
    seen: set[int] = set()
    groups: list[list[int]] = []

    def velocities(joints: Sequence[int]) -> list[int]:
        out: list[int] = []
        for k in sorted(joints):
            first = model.joints[k].idx_v - nb
            out += range(first, first + model.joints[k].nv)
        return out

    for frame in frame_ids:
        chain = [int(k) for k in model.supports[model.frames[frame].parentJoint] if k > 1]
        mine = [k for k in chain if k not in seen]
        seen.update(mine)
        groups.append(velocities(mine))
    rest = [k for k in range(2, model.njoints) if k not in seen]
    if rest:
        groups.append(velocities(rest))
    return groups


def arm_reach(model: pin.Model, frame_ids: Sequence[int]) -> list[tuple[int, float]]:
    """Per end effector: its arm's first joint (a child of the root) and the arm's reach [m].

    The reach is an upper bound: the sum of the distances between successive
    joint origins along the chain, and from the last to the frame (the rigid
    links' lengths). A frame on the root itself has the root as its "first
    joint" and its offset as its reach.

    Args:
        model: The Pinocchio model (joint 1 the floating root).
        frame_ids: The end-effector frames.

    Returns:
        ``(joint index, reach)`` per frame.
    """
    out = []
    for fid in frame_ids:
        frame = model.frames[fid]
        chain = [frame.parentJoint]
        while model.parents[chain[-1]] > 1:
            chain.append(model.parents[chain[-1]])
        reach = float(np.linalg.norm(frame.placement.translation))
        links = (np.linalg.norm(model.jointPlacements[j].translation) for j in chain[:-1])
        reach += float(sum(links))
        out.append((int(chain[-1]), reach))
    return out
