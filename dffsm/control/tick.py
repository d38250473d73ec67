"""A control tick as a compiled step sees it: the readings, the reference and the nominal model.

Both loops hand a compiled step the same :class:`Tick`, whose arrays are
views with the shapes of the mathematics (``tick.M[i, j]``, ``tick.J``
m x n): the fused loop builds it inside its control kernel, the object loop
with :class:`TickBuilder`, from the same compiled model functions, so a step
sees the same numbers on either loop.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from ..exceptions import DffsmError

__all__ = ["NEEDS", "Tick", "TickBuilder", "TickSizes"]

#: What a step may ask the loop to compute before it runs (``CompiledForm.needs``).
NEEDS = ("R", "J")


class TickSizes(NamedTuple):
    """The robot's sizes, compile-time constants of the loop's kernels."""

    #: Configuration dimension.
    nq: int
    #: Velocity dimension.
    nv: int
    #: Arm joints.
    n: int
    #: Task rows.
    m: int
    #: Base velocity dimension (3 planar, 6 free-flyer).
    nb: int
    #: Bodies (the base and every arm link).
    nbod: int
    #: End effectors.
    nee: int
    #: Position rows per end effector (2 planar, 3 spatial).
    pe: int
    #: Entries of the controller's logged ``theta_hat`` (0 if none).
    npar: int
    #: Orientation rows per end effector, after its positions: 0 (a position
    #: task), 1 (planar yaw) or 3 (spatial rotation vector); ``m = (pe + po) nee``.
    po: int = 0


class Tick(NamedTuple):
    """One tick's readings, reference and nominal model (read-only views)."""

    #: Tick index (from 0).
    k: int
    #: Time [s].
    t: float
    #: Control period [s].
    h: float
    #: Measured configuration (nq).
    q: np.ndarray
    #: Measured velocity (nv) [m/s, rad/s]: base twist in the base frame, then ``dq``.
    v: np.ndarray
    #: Measured joint rates (n) [rad/s] (the arm part of ``v``).
    dq: np.ndarray
    #: Measured task coordinates (m) [m]: per end effector its position, then for a
    #: pose task its orientation (rotation vector or yaw [rad]).
    x: np.ndarray
    #: Desired task coordinates (m) [m, rad].
    x_d: np.ndarray
    #: Desired task velocities (m) [m/s; world angular velocity, rad/s].
    xd_d: np.ndarray
    #: Desired task accelerations (m) [m/s^2; rad/s^2].
    xdd_d: np.ndarray
    #: Zero-momentum velocity map ``T`` (nv x n).
    T: np.ndarray
    #: Reduced inertia ``M*`` (n x n) [kg m^2].
    M: np.ndarray
    #: Reduced Coriolis matrix ``C*`` (n x n) [kg m^2/s].
    C: np.ndarray
    #: Nominal body rotations (nbod x 3 x 3), if the form needs ``"R"`` (or ``"J"``).
    R: np.ndarray
    #: Pinocchio's world joint Jacobians ``data.J`` (6 x nv).
    Jw: np.ndarray
    #: Nominal generalized Jacobian ``J_g`` (m x n) [m/rad], if the form needs ``"J"``.
    J: np.ndarray
    #: The observer's estimate (n) [N m]; zeros without an observer.
    delta_hat: np.ndarray
    #: The sizes.
    sizes: TickSizes
    #: The task error ``x (-) x_d`` (m): ``x - x_d`` on positions [m], ``log(R R_d')``
    #: or the wrapped yaw difference on orientations [rad] (docs/math.md 11.2).
    e: np.ndarray


class TickBuilder:
    """Builds the :class:`Tick` of a measurement in Python, as the fused loop builds it.

    Args:
        robot: The nominal :class:`~dffsm.model.robot.FreeFloatingRobot`.
        reference: The desired paths (:class:`~dffsm.paths.TaskReference`).
        period: Control period [s].
        needs: What the step needs (:data:`NEEDS`).
        npar: Entries of the controller's logged ``theta_hat`` (``tick.sizes.npar``).
    """

    def __init__(
        self, robot: Any, reference: Any, period: float, needs: tuple[str, ...], npar: int = 0
    ) -> None:
        """Allocate one tick's arrays once, for every :meth:`build` to refill."""
        from ..model.jhat import support_table
        from ..model.kinematics import fk_tables

        self.robot, self.reference, self.h, self.needs = robot, reference, float(period), needs
        model = robot.model
        nq, nv, n, m, nb = robot.nq, robot.nv, robot.n, robot.m, robot.nb
        pe, nbod, nee = len(robot.pos_rows), model.njoints - 1, len(robot.frame_ids)
        po = len(robot.task_rows) - pe
        self.sizes = TickSizes(nq, nv, n, m, nb, nbod, nee, pe, int(npar), po)
        self.data = model.createData()
        self.fk = tuple(np.ascontiguousarray(a).ravel() for a in fk_tables(model))
        frames = [model.frames[i] for i in robot.frame_ids]
        self.ee_body = np.array([fr.parentJoint - 1 for fr in frames], dtype=np.int64)
        self.ee_offset = np.array([fr.placement.translation for fr in frames]).ravel()
        self.support = support_table(model, self.ee_body).ravel()
        T = np.zeros((nv, n))
        T[nb:] = np.eye(n)
        self.T, self.M, self.C, self.nu = T.ravel(), np.zeros(n * n), np.zeros(n * n), np.zeros(nv)
        self.A, self.L, self.CT = np.zeros(nb * nb), np.zeros(nb * nb), np.zeros(nv * n)
        self.R, self.P, self.pf = np.zeros(nbod * 9), np.zeros(nbod * 3), np.zeros(nee * 3)
        self.Jf, self.J, self.ref = np.zeros(m * nv), np.zeros(m * n), np.zeros(3 * m)
        self.e, self.so3 = np.zeros(m), np.zeros(27)

    def build(self, k: int, t: float, measurement: Any, delta_hat: np.ndarray) -> Tick:
        """A measurement's tick, with the nominal model at its configuration.

        Args:
            k: Tick index.
            t: Time [s].
            measurement: The :class:`~dffsm.measurement.Measurement`.
            delta_hat: The observer's estimate (n) [N m].

        Returns:
            The tick; its model arrays are this builder's, valid until the next call.

        Raises:
            DffsmError: If the nominal base inertia is not positive definite.
        """
        import pinocchio as pin

        from ..model.elimination import base_elimination_into, reduced_coriolis_into
        from ..model.forward_kinematics import rotations_into, task_positions_into
        from ..model.jhat import frame_jacobian_into
        from ..numerics.so3 import task_error_into

        s, model, data, fk = self.sizes, self.robot.model, self.data, self.fk
        q = np.ascontiguousarray(measurement.q, dtype=float)
        v = np.ascontiguousarray(measurement.v, dtype=float)
        H = pin.crba(model, data, q)
        if not base_elimination_into(H, v[s.nb :], s.nb, s.n, self.T, self.M, self.nu, self.A,
                                     self.L):  # fmt: skip
            raise DffsmError(f"the base inertia is not positive definite at t={t:g} s")
        Cf = pin.computeCoriolisMatrix(model, data, q, self.nu)
        reduced_coriolis_into(Cf, self.T, self.CT, self.C, s.nv, s.n, s.nb)
        if "J" in self.needs:
            task_positions_into(q, fk[0], fk[1], fk[2], fk[3], fk[4], fk[5], self.ee_body,
                                self.ee_offset, 3, self.R, self.P, self.pf)  # fmt: skip
            frame_jacobian_into(self.pf, self.support, data.J, self.T,
                                (s.nv, s.n, s.nb, s.pe, s.po, s.nee), self.Jf, self.J)  # fmt: skip
        elif "R" in self.needs:
            rotations_into(q, fk[0], fk[1], fk[2], fk[3], fk[4], self.R)
        x_d, xd_d, xdd_d = self.reference.evaluate(t)
        m, n = s.m, s.n
        ref = self.ref
        ref[:m], ref[m : 2 * m], ref[2 * m :] = x_d, xd_d, xdd_d
        x = np.ascontiguousarray(measurement.x, dtype=float)
        d_hat = np.ascontiguousarray(delta_hat, dtype=float)
        task_error_into(x, ref[:m], s.pe, s.po, s.nee, self.so3, self.e)
        return Tick(
            k, float(t), self.h, q, v, v[s.nb :], x, ref[:m], ref[m : 2 * m], ref[2 * m :],
            self.T.reshape(s.nv, n), self.M.reshape(n, n), self.C.reshape(n, n),
            self.R.reshape(s.nbod, 3, 3), np.asarray(data.J), self.J.reshape(m, n), d_hat, s,
            self.e,
        )  # fmt: skip
