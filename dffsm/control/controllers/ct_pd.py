"""Task-space computed torque with PD on the nominal reduced model (a classical baseline).

``x_ddot_cmd = x_d_ddot - K_d (J dq - x_d_dot) - K_p (x - x_d)``,
``ddq_cmd = J#(x_ddot_cmd - J_dot dq) - k_n (I - J# J) dq`` (null-space damping
of the redundant joints), ``tau = M0 ddq_cmd + C0 dq``. ``J`` is the nominal
generalized Jacobian; ``J_dot dq`` is the backward difference of ``J`` over the
last period. No observer, no adaptation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dposv

from ...exceptions import DffsmError, check_non_negative
from ...measurement import Measurement
from ...model.robot import FreeFloatingRobot
from ...references import TaskReference
from .base import Controller

__all__ = ["ComputedTorqueGains", "ComputedTorquePD"]


@dataclass(frozen=True)
class ComputedTorqueGains:
    """Gains of the computed-torque baseline.

    Attributes:
        kp: Task stiffness [1/s^2].
        kd: Task damping [1/s].
        k_null: Null-space joint damping [1/s].
        dls: Damping of the least-squares inverse [m^2].
    """

    kp: float = 25.0
    kd: float = 10.0
    k_null: float = 2.0
    dls: float = 1e-3

    def __post_init__(self) -> None:
        """Reject negative gains."""
        check_non_negative(self, "ct_pd", ("kp", "kd", "k_null", "dls"), "computed-torque gains")


class ComputedTorquePD(Controller):
    """Task-space computed torque + PD.

    Args:
        robot: Nominal robot (position task).
        reference: Desired paths.
        gains: Gains.
        period: Control period [s].
    """

    name = "ct-pd"

    def __init__(
        self,
        robot: FreeFloatingRobot,
        reference: TaskReference,
        gains: ComputedTorqueGains,
        period: float,
    ) -> None:
        """Set up; call :meth:`reset` before the first step."""
        self.robot = robot
        self.reference = reference
        self.gains = gains
        self.h = float(period)
        self._reduced = robot._reduced
        self._J_prev: np.ndarray | None = None
        self._eye_m = np.eye(robot.m)
        self._eye_n = np.eye(robot.n)

    def reset(self, measurement: Measurement) -> None:
        """Forget the previous Jacobian."""
        self._J_prev = None

    def step(self, t: float, measurement: Measurement) -> np.ndarray:
        """Torques for the next period (see the module docstring)."""
        g, nb = self.gains, self.robot.nb
        dq = measurement.v[nb:]
        red = self._reduced.compute(measurement.q, dq)
        J = red.J
        xd, xd_dot, xd_ddot = self.reference.evaluate(t)
        Jdot_dq = (
            np.zeros(self.robot.m) if self._J_prev is None else (J - self._J_prev) @ dq / self.h
        )
        self._J_prev = J
        acc = xd_ddot - g.kd * (J @ dq - xd_dot) - g.kp * (measurement.x - xd) - Jdot_dq
        A = g.dls * self._eye_m + J @ J.T
        _, sol, info = dposv(A, np.column_stack([acc, J]))
        if info != 0:
            raise DffsmError(f"damped least squares failed at t={t:g} s (dposv info={info})")
        ddq = J.T @ sol[:, 0]
        null = self._eye_n - J.T @ sol[:, 1:]
        ddq = ddq - g.k_null * (null @ dq)
        return np.asarray(red.M @ ddq + red.C @ dq)
