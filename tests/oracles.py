"""Plain NumPy textbook versions of the compiled algorithms: the tests' oracles.

Written as the equations read (docs/math.md sections 4 and 5), independent of
the compiled functions in the package, which must give the same numbers.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from dffsm.control.laws import CompositeLaw


class AdscOracle:
    """The ADSC tick with the paper's sigma-modification law (or the composite law), in NumPy."""

    def __init__(self, ctrl):
        self.robot, self.gains, self.h = ctrl.robot, ctrl.gains, ctrl.h
        self.law, self.theta0 = ctrl.law, ctrl.theta0.copy()
        self.x0 = self.Phi0 = None
        self.Gamma = np.zeros((ctrl.theta0.size, ctrl.theta0.size))
        self.gsum = np.zeros(ctrl.theta0.size)
        self.reference = ctrl.reference
        self.theta = ctrl.theta0.copy()
        self.alpha_bar = None
        self.observer = None if ctrl.observer is None else SmdoOracle(ctrl.observer.gains)

    def step(self, t, meas):
        g, robot = self.gains, self.robot
        nb = robot.nb
        q, v = meas.q, meas.v
        dq = v[nb:]
        red = robot.reduced_dynamics(q, dq)
        kin = robot.kinematics
        xd, xd_dot, _ = self.reference.evaluate(t)
        z1 = meas.x - xd
        J = kin.jacobian(q, red.T, self.theta)
        _, y, info = dposv(g.dls * np.eye(robot.m) + J @ J.T, xd_dot - g.c_1 * z1)
        assert info == 0
        alpha = J.T @ y
        if self.alpha_bar is None:
            self.alpha_bar = alpha.copy()
        alpha_bar_dot = (alpha - self.alpha_bar) / g.gamma_alpha
        z2 = dq - self.alpha_bar
        delta_hat = np.zeros(robot.n) if self.observer is None else self.observer.delta_hat
        tau = red.M @ alpha_bar_dot + red.C @ self.alpha_bar - J.T @ z1 - g.c_2 * z2 - delta_hat
        tau = tau - g.c_2_scaled * (red.M @ z2)
        if isinstance(self.law, CompositeLaw):
            self._composite(kin, q, v, z1, meas.x)
        elif g.gamma_k > 0:
            Ytz = kin.regressor(q, v).T @ z1
            self.theta = self.theta + self.h * g.gamma_k * (Ytz - g.mu_k * self.theta)
        self.alpha_bar = self.alpha_bar + self.h * alpha_bar_dot
        self._last = (dq, red.M, red.C)
        return tau

    def _phi(self, kin, q):
        """``Phi(q)``: ``x_e - p_G = Phi(q) theta`` (docs/math.md section 6 (d))."""
        R = kin.rotations_from_q(q)
        slots = np.argwhere(kin.mask)
        pe = len(self.robot.pos_rows)
        Phi = np.zeros((self.robot.m, len(slots)))
        for i, (e, b, ax) in enumerate(slots):
            Phi[e * pe : (e + 1) * pe, i] = R[b][:pe, ax]
        return Phi

    def _composite(self, kin, q, v, z1, x):
        """The composite law: toward the regularised least-squares fit of the displacements."""
        g, law = self.gains, self.law
        Phi = self._phi(kin, q)
        if self.x0 is None:
            self.x0, self.Phi0 = x.copy(), Phi
        dPhi = Phi - self.Phi0
        self.Gamma += self.h * dPhi.T @ dPhi
        self.gsum += self.h * dPhi.T @ (x - self.x0)
        n = self.theta.size
        target = np.linalg.solve(
            law.prior * np.eye(n) + self.Gamma, law.prior * self.theta0 + self.gsum
        )
        Ytz = kin.regressor(q, v).T @ z1
        self.theta = self.theta + self.h * (g.gamma_k * Ytz + law.gamma_p * (target - self.theta))

    @property
    def theta_hat(self):
        return self.theta

    def applied(self, tau):
        if self.observer is not None:
            self.observer.advance(*self._last, tau, self.h)


class SmdoOracle:
    """The sliding-mode observer's forward-Euler step, in NumPy."""

    def __init__(self, gains):
        self.gains = gains
        self.xi_dot = self.s_hat = self.delta_hat = None

    def reset(self, dq):
        self.xi_dot = np.array(dq, dtype=float)
        self.s_hat = np.zeros(len(dq))
        self.delta_hat = np.zeros(len(dq))

    def advance(self, dq, M0, C0, tau, h):
        g = self.gains
        s = dq - self.xi_dot
        s_err = s - self.s_hat
        sgn = np.sign(s_err)
        lam0 = g.c_0 * float(np.sqrt(dq @ dq))
        rhs = np.column_stack(
            [tau + lam0 * s - C0 @ dq, -lam0 * self.s_hat + g.lambda_1 * sgn + self.delta_hat]
        )
        _, sol, info = dposv(M0, rhs)
        assert info == 0
        sigma = g.lambda_1 * sgn
        ddelta = g.lambda_2 * s_err + g.lambda_3 * sigma + (g.beta_d + g.lambda_4) * np.sign(sigma)
        self.xi_dot = self.xi_dot + h * sol[:, 0]
        self.s_hat = self.s_hat + h * sol[:, 1]
        self.delta_hat = self.delta_hat + h * ddelta


def frame_jacobians(robot, q):
    """The nominal generalized Jacobian from Pinocchio's frame Jacobians (LOCAL_WORLD_ALIGNED)."""
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, q)
    pin.framesForwardKinematics(robot.model, data, q)
    rows = [
        pin.getFrameJacobian(robot.model, data, f, pin.LOCAL_WORLD_ALIGNED)[list(robot.pos_rows)]
        for f in robot.frame_ids
    ]
    return np.concatenate(rows)


def chart_velocity(model, q0, xi, v):
    """``dexp_xi^-1 v`` through ``pin.dIntegrate`` (the oracle's own)."""
    D = pin.dIntegrate(model, q0, xi, pin.ArgumentPosition.ARG1)
    return np.linalg.solve(D, v)


def rk4_step(model, q, v, accel, h):
    """One Lie-group RK4 step of ``(q, v)`` under ``v_dot = accel(q, v)``.

    Args:
        model: The Pinocchio model (for ``integrate`` and ``dIntegrate``).
        q: Configuration (nq).
        v: Velocity (nv), in Pinocchio's joint-local convention.
        accel: Acceleration function (nv) of ``(q, v)``.
        h: Step [s].

    Returns:
        ``(q, v)`` after the step.
    """
    a1 = accel(q, v)
    x1 = v
    xi = 0.5 * h * x1
    v2 = v + 0.5 * h * a1
    q2 = pin.integrate(model, q, xi)
    x2 = chart_velocity(model, q, xi, v2)
    a2 = accel(q2, v2)
    xi = 0.5 * h * x2
    v3 = v + 0.5 * h * a2
    q3 = pin.integrate(model, q, xi)
    x3 = chart_velocity(model, q, xi, v3)
    a3 = accel(q3, v3)
    xi = h * x3
    v4 = v + h * a3
    q4 = pin.integrate(model, q, xi)
    x4 = chart_velocity(model, q, xi, v4)
    a4 = accel(q4, v4)
    q_next = pin.integrate(model, q, (h / 6.0) * (x1 + 2.0 * x2 + 2.0 * x3 + x4))
    v_next = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return np.asarray(q_next), v_next


def plant_step(plant, tau, h):
    """One control period of a plant through :func:`rk4_step`, the disturbance evaluated."""
    dt = h / plant.substeps
    for _ in range(plant.substeps):
        t = plant.t
        times = iter((t, t + 0.5 * dt, t + 0.5 * dt, t + dt))

        def accel(q, v, times=times):
            return plant.accel(q, v, tau, next(times))

        plant.q, plant.v = rk4_step(plant.model, plant.q, plant.v, accel, dt)
        plant.t = t + dt
