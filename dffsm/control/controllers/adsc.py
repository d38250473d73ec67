"""Adaptive dynamic surface control with the SMDO (paper (15)-(25), corrected).

- ``z_1 = x_e - x_d``;
- virtual control ``alpha = J#(-c_1 z_1 + x_d_dot)`` with damped least squares
  ``J# = (lambda I + J'J)^-1 J' = J'(lambda I + J J')^-1``, ``J = J_g_hat(q, theta_hat)``;
- adaptive law ``theta_hat_dot = gamma_k (Y_k' z_1 - mu_k theta_hat)``;
- filter ``gamma_alpha alpha_bar_dot + alpha_bar = alpha``, ``alpha_bar(0) = alpha(0)``;
- ``z_2 = dq - alpha_bar``;
- ``tau = M_0 alpha_bar_dot + C_0 alpha_bar - J' z_1 - c_2 z_2 - delta_hat``.

States advance by forward Euler at the control rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from ...exceptions import DffsmError, InvalidParameterError, check_non_negative
from ...kernels import adsc_step, base_elimination
from ...measurement import Measurement
from ...model.robot import FreeFloatingRobot
from ...references import TaskReference
from ..observers.base import Observer
from .base import Controller

__all__ = ["AdscController", "AdscGains"]


@dataclass(frozen=True)
class AdscGains:
    """Gains of the ADSC.

    Attributes:
        c_1: Task error gain [1/s].
        c_2: Joint velocity error gain [N m s/rad].
        gamma_k: Adaptation rate of ``theta_hat`` [1/s per (m/s)].
        mu_k: Leakage (sigma-modification) of the adaptive law [-].
        gamma_alpha: Time constant of the first-order filter [s].
        dls: Damping ``lambda`` of the least-squares inverse [m^2].
    """

    c_1: float = 5.0
    c_2: float = 1.0
    gamma_k: float = 0.01
    mu_k: float = 0.01
    gamma_alpha: float = 0.1
    dls: float = 1e-3

    def __post_init__(self) -> None:
        """Reject negative gains and a non-positive filter constant."""
        check_non_negative(self, "adsc", ("c_1", "c_2", "gamma_k", "mu_k", "dls"), "ADSC gains")
        if not (np.isfinite(self.gamma_alpha) and self.gamma_alpha > 0):
            raise InvalidParameterError(
                "adsc.gamma_alpha",
                self.gamma_alpha,
                "the filter time constant must be positive (it divides alpha - alpha_bar)",
            )


class AdscController(Controller):
    """ADSC on the nominal reduced model, with or without an observer and adaptation.

    Args:
        robot: The controller's (nominal) robot model, position task.
        reference: Desired paths.
        gains: ADSC gains.
        theta0: Initial kinematic estimate ``theta_hat(0)`` [m].
        period: Control period [s].
        observer: Disturbance observer, or None to run without one.
        adapt: Adapt ``theta_hat`` online (False holds it at ``theta0``).
        name: Registry name.
    """

    def __init__(
        self,
        robot: FreeFloatingRobot,
        reference: TaskReference,
        gains: AdscGains,
        theta0: np.ndarray,
        period: float,
        *,
        observer: Observer | None = None,
        adapt: bool = True,
        name: str = "adsc-smdo",
    ) -> None:
        """Set up; call :meth:`reset` before the first step."""
        if robot.task != "position":
            raise InvalidParameterError(
                "robot.task", robot.task, "the ADSC tracks positions: use task = 'position'"
            )
        self.robot = robot
        self.kin = robot.kinematics
        self.reference = reference
        self.gains = gains
        self.theta0 = np.array(theta0, dtype=float)
        self.h = float(period)
        self.observer = observer
        self.adapt = adapt
        self.name = name
        self.theta = self.theta0.copy()
        self.alpha_bar = np.zeros(robot.n)
        self._reduced = robot._reduced
        self._eye_m = np.eye(robot.m)
        self._zeros = np.zeros(robot.n)
        self._started = False
        self._last: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._T = np.zeros((robot.nv, robot.n))
        self._T[robot.nb :] = np.eye(robot.n)
        self._index = np.ascontiguousarray(np.argwhere(self.kin.mask), dtype=np.int64)
        self._gains = np.array(
            [gains.c_1, gains.c_2, gains.gamma_k, gains.mu_k, gains.gamma_alpha, gains.dls]
        )
        if self.robot.pos_rows != tuple(range(len(self.robot.pos_rows))):
            raise InvalidParameterError(
                "robot.pos_rows", self.robot.pos_rows, "the task rows must be x, y[, z]"
            )

    def reset(self, measurement: Measurement) -> None:
        """Start: ``theta_hat = theta0``, the filter at ``alpha(0)`` on the first step."""
        self.theta = self.theta0.copy()
        self._started = False
        self._last = None
        if self.observer is not None:
            self.observer.reset(measurement.v[self.robot.nb :])

    @property
    def delta_hat(self) -> np.ndarray | None:
        """The observer's estimate used in the last step [N m]."""
        return None if self.observer is None else self.observer.estimate

    @property
    def theta_hat(self) -> np.ndarray:
        """Current ``theta_hat`` [m]."""
        return self.theta

    def step(self, t: float, measurement: Measurement) -> np.ndarray:
        """Torques for the next period (see the module docstring).

        The fast path: Pinocchio for ``H``, ``C`` and the joint placements, the
        dense algebra in :func:`dffsm.kernels.adsc_step`. Equal to
        :meth:`step_reference` to round-off.
        """
        nb = self.robot.nb
        q, v = measurement.q, measurement.v
        dq = v[nb:]
        model, data = self._reduced.model, self._reduced.data
        H = pin.crba(model, data, q)
        M, nu, ok = base_elimination(H, nb, dq, self._T)
        if not ok:
            raise DffsmError(f"the base inertia is not positive definite at t={t:g} s")
        Cfull = pin.computeCoriolisMatrix(model, data, q, nu)
        R = self.kin.rotations_from_q(q)
        xd, xd_dot, _ = self.reference.evaluate(t)
        delta_hat = self._zeros if self.observer is None else self.observer.estimate
        tau, theta, alpha_bar, C, ok = adsc_step(
            Cfull,
            self._T,
            M,
            measurement.x,
            xd,
            xd_dot,
            R,
            data.J,
            self.kin.support,
            self._index,
            self.theta,
            self.alpha_bar,
            self._started,
            v,
            len(self.robot.pos_rows),
            self._gains,
            self.h,
            self.adapt,
            delta_hat,
        )
        if not ok:
            raise DffsmError(f"damped least squares failed at t={t:g} s")
        self._started = True
        self.theta, self.alpha_bar = theta, alpha_bar
        self._last = (dq, M, C)
        return tau

    def step_reference(self, t: float, measurement: Measurement) -> np.ndarray:
        """The same tick in plain NumPy, written as the equations read (for tests)."""
        g, nb = self.gains, self.robot.nb
        q, v = measurement.q, measurement.v
        dq = v[nb:]
        red = self._reduced.compute(q, dq)
        data = self._reduced.data  # joint placements and Jacobians at q
        xd, xd_dot, _ = self.reference.evaluate(t)
        z1 = measurement.x - xd
        R = self.kin.rotations(data)
        J = self.kin.jacobian_from_data(data, red.T, self.theta, R)
        _, y, info = dposv(g.dls * self._eye_m + J @ J.T, xd_dot - g.c_1 * z1)
        if info != 0:
            raise DffsmError(f"damped least squares failed at t={t:g} s (dposv info={info})")
        alpha = J.T @ y
        if not self._started:
            self.alpha_bar = alpha.copy()
            self._started = True
        alpha_bar_dot = (alpha - self.alpha_bar) / g.gamma_alpha
        z2 = dq - self.alpha_bar
        delta_hat = self._zeros if self.observer is None else self.observer.estimate
        tau = red.M @ alpha_bar_dot + red.C @ self.alpha_bar - J.T @ z1 - g.c_2 * z2 - delta_hat
        if self.adapt and g.gamma_k > 0:
            Ytz = self.kin.regressor_transpose_from_data(data, v, z1, R)
            self.theta = self.theta + self.h * g.gamma_k * (Ytz - g.mu_k * self.theta)
        self.alpha_bar = self.alpha_bar + self.h * alpha_bar_dot
        self._last = (dq, red.M, red.C)
        return np.asarray(tau)

    def applied(self, tau: np.ndarray) -> None:
        """Advance the observer with the torque actually applied."""
        if self.observer is not None and self._last is not None:
            dq, M, C = self._last
            self.observer.advance(dq, M, C, tau, self.h)
