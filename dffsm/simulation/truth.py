"""The true lumped disturbance, for the log: what the observer should estimate.

``delta = M0* ddq + C0* dq - tau`` at the true state, from the *nominal*
reduced matrices (docs/math.md 8.4).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model.elimination import base_elimination_into
from ..model.robot import FreeFloatingRobot

__all__ = ["TrueDisturbance", "true_disturbance_log"]


class TrueDisturbance:
    """The true lumped disturbance ``delta = M0* ddq + C0* dq - tau`` at the true state.

    ``M0*``, ``C0*`` are the nominal reduced matrices: ``delta`` is what the
    observer should estimate. One ``rnea`` gives both products,
    ``T0' rnea0(q, T0 dq, T0 ddq)`` (zero gravity). Keeps its Pinocchio data
    and the velocity map for a whole run.

    Args:
        robot: The nominal robot.
    """

    def __init__(self, robot: FreeFloatingRobot) -> None:
        """Allocate the nominal data, the velocity map ``T0`` and the scratch once, for a run."""
        self.robot = robot
        self.data = robot.model.createData()
        nv, n, nb = robot.nv, robot.n, robot.nb
        T = np.zeros((nv, n))
        T[nb:] = np.eye(n)
        self.T, self._flat = T, T.reshape(-1)
        self._work = (np.zeros(n * n), np.zeros(nv), np.zeros(nb * nb), np.zeros(nb * nb))

    def __call__(
        self, q: np.ndarray, v: np.ndarray, ddq: np.ndarray, tau: np.ndarray
    ) -> np.ndarray:
        """``delta`` at one state.

        Args:
            q: True configuration (nq).
            v: True velocity (nv).
            ddq: True joint accelerations (n) [rad/s^2].
            tau: Applied torques (n) [N m].

        Returns:
            ``delta`` (n) [N m].
        """
        model, data, T, nb = self.robot.model, self.data, self.T, self.robot.nb
        H = pin.crba(model, data, q)
        M, nu0, A, L = self._work
        base_elimination_into(
            H, np.ascontiguousarray(v[nb:]), nb, self.robot.n, self._flat, M, nu0, A, L
        )
        rhs = pin.rnea(model, data, q, nu0, T @ ddq)
        return np.asarray(T.T @ rhs - tau)


def true_disturbance_log(
    robot: FreeFloatingRobot,
    log: dict[str, np.ndarray],
    a_start: np.ndarray,
    done: int,
) -> None:
    """Fill ``delta`` of the fused loop's log at the true states (under sensor noise).

    With exact readings the loop has it already, from the nominal reduced
    matrices it computed at the (true) measured state.

    Args:
        robot: The nominal robot.
        log: The run's log, filled up to ``done`` ticks.
        a_start: Plant accelerations at each tick (done x nv).
        done: Ticks completed.
    """
    nb = robot.nb
    oracle = TrueDisturbance(robot)
    q, v, tau = log["q"], log["v"], log["tau"]
    for k in range(done):
        log["delta"][k] = oracle(q[k], v[k], a_start[k, nb:], tau[k])
