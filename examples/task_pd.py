"""A controller of one's own, in plain NumPy: task-space PD with nominal feedforward.

``x_ddot_cmd = x_d_ddot - k_d (J dq - x_d_dot) - k_p (x - x_d)``,
``ddq = J# x_ddot_cmd - k_null (I - J# J) dq`` (damped least squares
``J# = J' (dls I + J J')^-1``; the null-space term damps the joints the task
leaves free), ``tau = M* ddq + C* dq`` on the controller's nominal model.

Run it from a scenario (``controller = "task_pd.py:TaskPD"``, gains in
``[controller_params]``; see ``task_pd.toml``) or from Python::

    import dffsm
    from task_pd import TaskPD
    scenario = dffsm.load_scenario("examples/task_pd.toml")
    robot, _, _, reference, _, _ = dffsm.simulation.build(scenario)
    result = dffsm.simulate(scenario, controller=TaskPD(robot, reference, 1e-3, kp=36.0))

It runs on the object loop (``summary.json``: ``loop = "objects: ..."``);
``task_pd_compiled.py`` is the same law in the compiled form the fused loop runs.
"""

from __future__ import annotations

import numpy as np

import dffsm


class TaskPD(dffsm.Controller):
    """Task-space PD + nominal feedforward + null-space damping.

    Args:
        robot: The controller's nominal robot (``dffsm.FreeFloatingRobot``).
        reference: The desired paths (``dffsm.paths.TaskReference``).
        period: Control period [s].
        kp: Task stiffness [1/s^2].
        kd: Task damping [1/s].
        k_null: Null-space joint damping [1/s].
        dls: Damping of the least-squares inverse [m^2].
    """

    def __init__(self, robot, reference, period, kp=25.0, kd=10.0, k_null=2.0, dls=1e-3):
        """Keep the model and the gains."""
        self.robot, self.reference, self.h = robot, reference, float(period)
        self.kp, self.kd, self.k_null, self.dls = float(kp), float(kd), float(k_null), float(dls)

    def reset(self, measurement):
        """Nothing to remember from tick to tick."""

    def step(self, t, measurement):
        """Torques for the next period [N m]."""
        dq = measurement.v[self.robot.nb :]
        red = self.robot.reduced_dynamics(measurement.q, dq)  # M*, C*, J_g, x
        J = red.J
        xd, xd_dot, xd_ddot = self.reference.evaluate(t)
        acc = xd_ddot - self.kd * (J @ dq - xd_dot) - self.kp * (measurement.x - xd)
        G = J @ J.T + self.dls * np.eye(len(acc))
        pinv = J.T @ np.linalg.inv(G)
        ddq = pinv @ acc - self.k_null * (np.eye(len(dq)) - pinv @ J) @ dq
        return red.M @ ddq + red.C @ dq
