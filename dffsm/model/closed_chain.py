"""Robot and held payload as one closed chain on a free-floating base (docs/math.md section 12).

Once both arms hold a rigid payload, the tree of :mod:`dffsm.model.reduced`
no longer describes the robot: the payload is a body fixed to tool a, and
tool b's grip closes a loop. :class:`ClosedChain` models it so:

* the combined tree is the robot's Pinocchio model with the payload's inertia
  appended to tool a's joint (at the pose tool a holds it in), and a frame at the
  payload's centre of mass;
* the loop is the relative twist of tool b to the payload's handle b, in world
  axes at tool b's point (rows ``x, y, yaw`` on a planar root, all six otherwise):
  ``J_c nu = 0``, and ``J_c nu_dot + gamma_c = 0`` with ``gamma_c`` the relative
  acceleration at ``nu_dot = 0``, which is Pinocchio's own ``CONTACT_6D`` drift;
* the grip wrench ``lambda`` (world axes at tool b's point) acts on tool b, its
  opposite on the payload. Being internal, it has no base rows (``J_c``'s base
  columns vanish), so the whole system keeps its momentum ``h`` and the base
  elimination of the tree applies unchanged: ``nu = T dq + s(h)``;
* reduced: ``M* ddq + n* = tau + J_c*' lambda``, ``J_c* ddq + gamma_c = 0``, with
  ``M* = T' H T``, ``n* = T' b(q, nu)``, ``J_c* = J_c T`` (the arm columns of
  ``J_c``). The KKT system of the two gives ``ddq`` and ``lambda``
  (:meth:`ClosedChain.forward`);
* the payload's twist is ``V_o = J_o nu`` (world axes, at its centre of mass), so
  ``V_o = J_o* dq + J_o s`` and ``V_o_dot = J_o* ddq + gamma_o`` with
  ``gamma_o = J_o a_b0 + J_o_dot nu`` and ``a_b0 = [-H_bb^-1 b_b; 0]`` the base
  acceleration at ``ddq = 0``.

The internal wrench is the part of the two grip wrenches that the payload's
motion does not need: at the centre of mass, ``w_int = (w_b - w_a) / 2`` with
``w_i`` the wrench of tool i on the payload (:attr:`ChainState.internal`); its
directions are the null space of the grasp map (:meth:`ClosedChain.internal_directions`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidParameterError, ShapeError
from .reduced import ReducedModel

if TYPE_CHECKING:
    from .free_floating import FreeFloatingRobot

__all__ = ["ChainState", "ClosedChain", "Payload", "PAYLOAD_FRAME"]

#: Name of the payload's centre-of-mass frame in the combined model.
PAYLOAD_FRAME = "dffsm_payload"


@dataclass(frozen=True)
class Payload:
    """A rigid payload's inertia.

    Attributes:
        mass: Mass [kg].
        inertia: Inertia about its centre of mass in its own axes (3 x 3) [kg m^2].
    """

    mass: float
    inertia: np.ndarray


@dataclass
class ChainState:
    """The closed chain's reduced dynamics at one state, and its solution once solved.

    :meth:`ClosedChain.dynamics` fills the model; :meth:`ClosedChain.forward` adds
    the accelerations and wrenches.

    Attributes:
        M: Reduced inertia ``M*`` (n x n) [kg m^2].
        C: Reduced Coriolis matrix ``C* = T' C(q, T dq) T`` (n x n), ``M*_dot - 2 C*``
            skew-symmetric [kg m^2/s].
        bias: ``n* = T' b(q, nu) = C* dq + momentum_bias`` (n) [N m].
        momentum_bias: The momentum's part of ``n*`` (n) [N m] (zeros at zero momentum).
        Jc: Loop Jacobian ``J_c*`` (c x n), world axes at tool b [m/rad, rad/rad].
        gamma_c: Loop drift acceleration (c) [m/s^2, rad/s^2].
        Jo: Payload twist Jacobian ``J_o*`` (o x n), world axes at its centre of mass.
        gamma_o: Payload acceleration at ``ddq = 0`` (o) [m/s^2, rad/s^2].
        twist: Payload twist ``V_o`` (o) [m/s, rad/s]: linear then angular (planar ``vx, vy, wz``).
        T: Velocity map (nv x n); ``nu = T dq + s``.
        nu: Full velocity (nv) [m/s, rad/s].
        base_drift: Full acceleration at ``ddq = 0``, ``[-H_bb^-1 b_b; 0]`` (nv).
        lever_b: Tool b's point less the payload's centre of mass (3) [m], world.
        lever_a: Tool a's point less the payload's centre of mass (3) [m], world.
        position: The payload's centre of mass (3) [m], world.
        R: The payload's rotation, its frame to world (3 x 3).
        ddq: Arm accelerations (n) [rad/s^2] (after :meth:`ClosedChain.forward`).
        grip: ``lambda``, tool b's grip wrench on tool b (c) [N, N m], world axes at tool b.
        internal: Internal wrench ``(w_b - w_a) / 2`` at the centre of mass (c) [N, N m].
    """

    M: np.ndarray
    C: np.ndarray
    bias: np.ndarray
    momentum_bias: np.ndarray
    Jc: np.ndarray
    gamma_c: np.ndarray
    Jo: np.ndarray
    gamma_o: np.ndarray
    twist: np.ndarray
    T: np.ndarray
    nu: np.ndarray
    base_drift: np.ndarray
    lever_b: np.ndarray
    lever_a: np.ndarray
    position: np.ndarray
    R: np.ndarray
    ddq: np.ndarray | None = None
    grip: np.ndarray | None = None
    internal: np.ndarray | None = None


def _se3(point: np.ndarray, rotation: np.ndarray) -> pin.SE3:
    return pin.SE3(np.asarray(rotation, dtype=float), np.asarray(point, dtype=float))


class ClosedChain:
    """A robot holding a payload with its first two end effectors (``robot.with_payload``).

    Args:
        robot: The robot.
        payload: The payload's inertia.
        grasps: For tools a and b, where each holds the payload: its tool frame's
            point (3) [m] and rotation (3 x 3), both in the payload's frame
            (the frame at its centre of mass).

    Raises:
        InvalidParameterError: If there are not two grasps, or the mass or inertia is not physical.
        ShapeError: If a point or rotation has the wrong shape.
    """

    def __init__(
        self,
        robot: FreeFloatingRobot,
        payload: Payload,
        grasps: Sequence[tuple[np.ndarray, np.ndarray]],
    ) -> None:
        """Build the combined tree (payload on tool a's joint) and the loop at tool b."""
        if len(grasps) != 2:
            raise InvalidParameterError(
                "grasps", len(grasps), "give one (point, rotation) per arm: two"
            )
        inertia = np.asarray(payload.inertia, dtype=float)
        if inertia.shape != (3, 3):
            raise ShapeError("payload.inertia", (3, 3), inertia.shape)
        if not (payload.mass > 0 and np.isfinite(payload.mass)):
            raise InvalidParameterError(
                "payload.mass", payload.mass, "must be a positive mass [kg]"
            )
        moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
        if (not np.allclose(inertia, inertia.T) or moments.min() <= 0
                or moments[2] > moments[0] + moments[1] * (1 + 1e-9)):  # fmt: skip
            raise InvalidParameterError(
                "payload.inertia", inertia.tolist(),
                "must be symmetric positive definite, its principal moments meeting the "
                "triangle inequality (a rigid body's) [kg m^2]",
            )  # fmt: skip
        held = []
        for i, (point, rotation) in enumerate(grasps):
            point, rotation = np.asarray(point, dtype=float), np.asarray(rotation, dtype=float)
            if point.shape != (3,):
                raise ShapeError(f"grasps[{i}] point", (3,), point.shape)
            if rotation.shape != (3, 3):
                raise ShapeError(f"grasps[{i}] rotation", (3, 3), rotation.shape)
            held.append(_se3(point, rotation))
        self.robot, self.payload = robot, payload
        self._held_a = held[0]
        self.planar = robot.root == "planar"
        self.nb, self.n = robot.nb, robot.n
        model = pin.Model(robot.model)
        fa, fb = robot.frame_ids[:2]
        # copies: model.frames[i] is a view that adding a frame leaves dangling
        place_a, place_b = pin.SE3(model.frames[fa].placement), pin.SE3(model.frames[fb].placement)
        self.joint_a, self.joint_b = (
            int(model.frames[fa].parentJoint),
            int(model.frames[fb].parentJoint),
        )
        # tool a's joint -> payload CoM, and tool b's joint -> tool b: the two ends of the loop
        self.joint_a_payload = place_a * held[0].inverse()
        self.joint_b_tool = place_b
        self.joint_a_handle = self.joint_a_payload * held[1]
        body = pin.Inertia(float(payload.mass), np.zeros(3), inertia)
        model.appendBodyToJoint(self.joint_a, body, self.joint_a_payload)
        self.payload_frame = model.addFrame(
            pin.Frame(PAYLOAD_FRAME, self.joint_a, fa, self.joint_a_payload, pin.FrameType.OP_FRAME)
        )
        # the loop's two ends as frames (Pinocchio's Jacobian at a joint and a placement
        # returns zeros in pin 4.1's bindings; at a frame it is right)
        self.tool_b_frame = int(fb)
        self.handle_frame = model.addFrame(
            pin.Frame(f"{PAYLOAD_FRAME}_handle_b", self.joint_a, fa, self.joint_a_handle,
                      pin.FrameType.OP_FRAME)
        )  # fmt: skip
        self.model = model
        self.data = model.createData()
        self.rows = [0, 1, 5] if self.planar else [0, 1, 2, 3, 4, 5]
        self.c = self.o = len(self.rows)
        self._reduced = ReducedModel(model, self.nb, (self.payload_frame,), self.rows, "none")
        self._zero = np.zeros(model.nv)

    # ------------------------------------------------------------------ building blocks
    def constraint_model(self) -> pin.RigidConstraintModel:
        """The loop as Pinocchio's own ``CONTACT_6D`` constraint (for checks against it)."""
        return pin.RigidConstraintModel(
            pin.ContactType.CONTACT_6D, self.model, self.joint_b, self.joint_b_tool,
            self.joint_a, self.joint_a_handle, pin.ReferenceFrame.LOCAL,
        )  # fmt: skip

    def loop_error(self, q: np.ndarray) -> np.ndarray:
        """How far the loop is from closed at ``q``: tool b against handle b (6) [m, rad], world.

        Returns:
            Position of tool b less the handle's, then the rotation vector from the
            handle's to tool b's orientation.
        """
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q)
        tool = data.oMi[self.joint_b] * self.joint_b_tool
        handle = data.oMi[self.joint_a] * self.joint_a_handle
        turn = pin.log3(tool.rotation @ handle.rotation.T)
        return np.concatenate([tool.translation - handle.translation, turn])

    def momentum(self, q: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """The whole system's centroidal momentum (nb): linear [kg m/s], angular [kg m^2/s]."""
        return self._reduced.centroidal_momentum(q, nu)

    def velocity(self, q: np.ndarray, dq: np.ndarray, momentum: np.ndarray | None) -> np.ndarray:
        """Full velocity ``nu = T dq + s(h)`` of arm rates carrying the momentum ``h`` (nv)."""
        nu = self._reduced.velocity_map(q) @ dq
        if momentum is not None and np.any(momentum):
            nu = nu + self._reduced.momentum_offset(q, momentum)
        return nu

    def dynamics(
        self, q: np.ndarray, dq: np.ndarray, momentum: np.ndarray | None = None
    ) -> ChainState:
        """The reduced closed-chain model at ``(q, dq)`` and the whole system's momentum.

        Args:
            q: Full configuration (nq).
            dq: Arm rates (n) [rad/s].
            momentum: Whole-system centroidal momentum (nb; the rows of
                :data:`~dffsm.model.reduced.CENTROIDAL_ROWS`), or None for zero.

        Returns:
            The model (its ``ddq``, ``grip`` and ``internal`` not yet filled).
        """
        model, data, nb = self.model, self.data, self.nb
        H = pin.crba(model, data, q)
        H = np.triu(H) + np.triu(H, 1).T
        T = np.zeros((model.nv, self.n))
        T[nb:] = np.eye(self.n)
        T[:nb] = -self._reduced.base_map(H)
        nu0 = T @ dq
        C = T.T @ pin.computeCoriolisMatrix(model, data, q, nu0) @ T
        nu = nu0
        if momentum is not None and np.any(momentum):
            nu = nu0 + self._reduced.momentum_offset(q, momentum)
        b = pin.rnea(model, data, q, nu, self._zero)
        # the momentum's part of n*: zero at zero momentum (then T' b = C* dq exactly)
        extra = T.T @ (b - pin.rnea(model, data, q, nu0, self._zero)) if nu is not nu0 else None
        from scipy.linalg import cho_factor, cho_solve

        base_drift = np.zeros(model.nv)
        base_drift[:nb] = -cho_solve(cho_factor(H[:nb, :nb]), b[:nb])
        pin.forwardKinematics(model, data, q, nu, self._zero)
        pin.computeJointJacobians(model, data, q)
        Jc, gamma_c, lever = self._loop(data)
        Jo, gamma_o = self._payload(data)
        rows = self.rows
        pose = data.oMf[self.payload_frame]
        tool_a = data.oMi[self.joint_a] * self.joint_a_payload * self._held_a
        return ChainState(
            M=H[nb:] @ T, C=C, bias=T.T @ b,
            momentum_bias=np.zeros(self.n) if extra is None else extra,
            Jc=(Jc @ T)[rows], gamma_c=gamma_c[rows] + 0.0,
            Jo=(Jo @ T)[rows], gamma_o=(Jo @ base_drift + gamma_o)[rows], twist=(Jo @ nu)[rows],
            T=T, nu=nu, base_drift=base_drift, lever_b=lever,
            lever_a=np.asarray(tool_a.translation - pose.translation),
            position=np.array(pose.translation), R=np.array(pose.rotation),
        )  # fmt: skip

    def _loop(self, data: pin.Data) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``J_c`` (6 x nv) and ``gamma_c`` (6) in world axes at tool b; tool b less the CoM."""
        model, f1, f2 = self.model, self.tool_b_frame, self.handle_frame
        pin.updateFramePlacement(model, data, f1)
        pin.updateFramePlacement(model, data, f2)
        oMc1, oMc2 = data.oMf[f1], data.oMf[f2]
        c1Mc2 = oMc1.inverse() * oMc2
        local = pin.LOCAL
        J1 = pin.getFrameJacobian(model, data, f1, local)
        J2 = pin.getFrameJacobian(model, data, f2, local)
        v1, v2 = (
            pin.getFrameVelocity(model, data, f1, local),
            pin.getFrameVelocity(model, data, f2, local),
        )
        a1 = pin.getFrameAcceleration(model, data, f1, local)
        a2 = pin.getFrameAcceleration(model, data, f2, local)
        # d/dt (v1 - X v2) = a1 - X a2 + v1 x (X v2), X = c1Mc2 (zero last term on the loop)
        gamma = (a1 - c1Mc2.act(a2) + v1.cross(c1Mc2.act(v2))).vector
        W = np.zeros((6, 6))
        W[:3, :3] = W[3:, 3:] = oMc1.rotation
        com = (data.oMi[self.joint_a] * self.joint_a_payload).translation
        return W @ (J1 - c1Mc2.action @ J2), W @ gamma, oMc1.translation - com

    def _payload(self, data: pin.Data) -> tuple[np.ndarray, np.ndarray]:
        """``J_o`` (6 x nv) and ``J_o_dot nu`` (6), world axes at the payload's CoM."""
        model, f = self.model, self.payload_frame
        pin.updateFramePlacement(model, data, f)
        J = pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)
        acc = pin.getFrameClassicalAcceleration(model, data, f, pin.LOCAL_WORLD_ALIGNED)
        return J, acc.vector

    # ------------------------------------------------------------------ solutions
    def forward(
        self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray, momentum: np.ndarray | None = None
    ) -> ChainState:
        """Forward dynamics of the closed chain: ``ddq``, the grip and the internal wrench.

        Solves ``[M* -J_c*'; J_c* 0] [ddq; lambda] = [tau - n*; -gamma_c]``.

        Args:
            q: Full configuration (nq).
            dq: Arm rates (n) [rad/s].
            tau: Arm torques (n) [N m].
            momentum: Whole-system momentum (nb), or None for zero.

        Returns:
            The model with ``ddq``, ``grip`` and ``internal`` filled.
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self.n,):
            raise ShapeError("tau", (self.n,), tau.shape)
        s = self.dynamics(q, dq, momentum)
        n, c = self.n, self.c
        K = np.zeros((n + c, n + c))
        K[:n, :n], K[:n, n:], K[n:, :n] = s.M, -s.Jc.T, s.Jc
        rhs = np.concatenate([tau - s.bias, -s.gamma_c])
        try:
            sol = np.linalg.solve(K, rhs)
        except np.linalg.LinAlgError:  # a loop that lost rank: ddq is still unique, lambda is not
            sol = np.linalg.lstsq(K, rhs, rcond=1e-12)[0]
        s.ddq, s.grip = sol[:n], sol[n:]
        s.internal = self.internal_wrench(s, s.grip)
        return s

    def rk4_step(
        self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray, h: float,
        momentum: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """One RK4 step of the closed chain under a held torque (the configuration on its manifold).

        The state is ``(q, dq)``; ``q`` moves with ``nu = T dq + s(h)`` through
        Pinocchio's ``integrate``, the stages' velocities taken at the start's
        tangent space (the scheme of docs/math.md 8.2).

        Args:
            q: Full configuration (nq).
            dq: Arm rates (n) [rad/s].
            tau: Arm torques, held over the step (n) [N m].
            h: Step [s].
            momentum: Whole-system momentum (nb), or None for zero.

        Returns:
            ``(q, dq)`` after the step.
        """
        model = self.model
        ks: list[tuple[np.ndarray, np.ndarray]] = []
        qs, dqs = q, dq
        for c in (0.5, 0.5, 1.0, None):
            st = self.forward(qs, dqs, tau, momentum)
            assert st.ddq is not None
            ks.append((st.nu, st.ddq))
            if c is None:
                break
            qs = pin.integrate(model, q, ks[-1][0] * c * h)
            dqs = dq + ks[-1][1] * c * h
        nu = (ks[0][0] + 2 * ks[1][0] + 2 * ks[2][0] + ks[3][0]) / 6
        acc = (ks[0][1] + 2 * ks[1][1] + 2 * ks[2][1] + ks[3][1]) / 6
        return pin.integrate(model, q, nu * h), dq + acc * h

    def object_wrench(self, s: ChainState, accel: np.ndarray) -> np.ndarray:
        """The wrench at its CoM that gives the payload the acceleration ``accel`` (c) [N, N m].

        Newton-Euler: ``m a``, ``I alpha + omega x I omega`` (world axes; planar rows).
        """
        I_w = s.R @ self.payload.inertia @ s.R.T
        if self.planar:
            return np.array([self.payload.mass * accel[0], self.payload.mass * accel[1],
                             I_w[2, 2] * accel[2]])  # fmt: skip
        w = s.twist[3:]
        return np.concatenate(
            [self.payload.mass * accel[:3], I_w @ accel[3:] + np.cross(w, I_w @ w)]
        )

    def at_com(self, wrench_at_b: np.ndarray, lever: np.ndarray) -> np.ndarray:
        """A wrench at tool b's point (world axes, planar rows) moved to the payload's CoM."""
        if self.planar:
            f = wrench_at_b
            return np.array([f[0], f[1], f[2] + lever[0] * f[1] - lever[1] * f[0]])
        return np.concatenate([wrench_at_b[:3], wrench_at_b[3:] + np.cross(lever, wrench_at_b[:3])])

    def internal_wrench(self, s: ChainState, grip: np.ndarray) -> np.ndarray:
        """``(w_b - w_a) / 2`` at the CoM, for tool b's grip wrench ``grip`` (c) [N, N m].

        Tool b pushes the payload with ``-grip``; tool a with what the payload's
        acceleration needs besides, so the internal part is ``w_b - F_o / 2``.
        """
        assert s.ddq is not None
        accel = s.Jo @ s.ddq + s.gamma_o
        w_b = self.at_com(-np.asarray(grip), s.lever_b)
        return w_b - 0.5 * self.object_wrench(s, accel)

    def internal_directions(self, s: ChainState) -> np.ndarray:
        """A basis of the internal wrenches: the null space of the grasp map (2c x c).

        The grasp map sends the wrenches of tools a and b (each world axes at its
        tool point, stacked) to their sum at the payload's CoM; the columns returned
        are the stacked pairs that sum to nothing (``[X; -I]``-shaped, orthonormal).
        """
        G = np.hstack([self._shift(s.lever_a), self._shift(s.lever_b)])
        _, _, vt = np.linalg.svd(G)
        return np.asarray(vt[self.c :].T)

    def _shift(self, lever: np.ndarray) -> np.ndarray:
        """The map of a wrench at a point ``lever`` from the CoM to the same wrench at the CoM."""
        if self.planar:
            return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-lever[1], lever[0], 1.0]])
        G = np.eye(6)
        G[3:, :3] = pin.skew(lever)
        return G
