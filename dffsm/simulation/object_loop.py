"""The object loop: plant, controller and observer objects talking through arrays.

It runs any plant with any controller, one Python call per part a tick, and is
the reference the fused loop (:mod:`~dffsm.simulation.fused`) is held against.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..control.controllers import Controller
from ..exceptions import ShapeError
from ..model.forward_kinematics import (
    PLANAR_ROOT,
    REVOLUTE,
    REVOLUTE_UNBOUNDED,
    body_rotations,
)
from ..model.robot import FreeFloatingRobot
from ..numerics.lie import se2_chart_rate, se2_integrate
from ..paths import TaskReference
from .engines.base import PlantBase, speed_problem
from .monitor import stopped_by
from .truth import TrueDisturbance

__all__ = ["object_loop", "warm_up"]


def warm_up() -> None:
    """Load the object loop's kernels (from numba's on-disk cache, or compile them) before a run.

    Loading a cached kernel takes ~0.1 s on its first call in a process; without
    this, that cost lands inside the first control ticks of a run.
    """
    nbod = 3
    q = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0])
    tables = (
        np.array([PLANAR_ROOT, REVOLUTE, REVOLUTE_UNBOUNDED], dtype=np.int64),
        np.array([-1, 0, 1], dtype=np.int64),
        np.array([0, 4, 5], dtype=np.int64),
        np.tile(np.eye(3), (nbod, 1, 1)),
        np.tile(np.array([0.0, 0.0, 1.0]), (nbod, 1)),
    )
    body_rotations(q, *tables)
    v, out = np.zeros(5), np.zeros(5)
    se2_integrate(np.array([0.0, 0.0, 1.0, 0.0]), v[:3], out[:4])
    se2_chart_rate(v[:3], v[:3], out[:3])


def object_loop(
    plant: PlantBase,
    ctrl: Controller,
    reference: TaskReference,
    robot: FreeFloatingRobot,
    log: dict[str, np.ndarray],
    times: np.ndarray,
    h: float,
    bar: Any,
    every: int = 1,
    episode: Any = None,
) -> tuple[int, tuple[str, str] | None]:
    """The loop over plant, controller and observer objects (any plant, any controller).

    Args:
        plant: The plant, reset to the initial state, its disturbance tabulated.
        ctrl: The controller (reset here on the first reading).
        reference: The desired paths, tabulated at ``times``.
        robot: The nominal robot (for the true lumped disturbance).
        log: Preallocated log arrays, filled row by row.
        times: Tick times [s].
        h: Control period [s].
        bar: Progress bar.
        every: Log ticks 0, ``every``, ``2 every``, ... (row ``k / every``).
        episode: A capture's :class:`~dffsm.simulation.capture.CaptureEpisode`, or None:
            called before each tick's measurement, after its logged plant step, and
            asked whether the run is over.

    Returns:
        Ticks completed and the problem that stopped the run, if any.
    """
    nb = robot.nb
    first = plant.measure()
    name = type(ctrl).__name__
    try:
        ctrl.reset(first)
    except BaseException as exc:  # noqa: BLE001 - exits too: reported as the run's end
        return 0, stopped_by(f"{name}.reset", exc)
    done = 0
    problem: tuple[str, str] | None = None
    p = log["theta_hat"].shape[1]
    # the loop body is the hot path: arrays bound to locals, no dict lookups per tick
    log_t, log_q, log_v, log_tau = log["t"], log["q"], log["v"], log["tau"]
    log_x, log_xd, log_delta, log_dhat = log["x"], log["x_des"], log["delta"], log["delta_hat"]
    log_theta, log_mom = log["theta_hat"], log["momentum"]
    oracle = TrueDisturbance(robot)
    exact_x = plant.noise[2] == 0
    # what a tick calls, for the message when one of them raises (a plug-in's bug)
    step, applied = f"{name}.step", f"{name}.applied"
    plant_step = f"{type(plant).__name__}.step"
    part = step
    for k in range(len(times)):
        try:
            t = float(times[k])
            if episode is not None:
                part = "capture"
                if episode.tick(k, t) and k == 0:  # the grasp changed the state measured
                    first = plant.measure()
            meas = first if k == 0 else plant.measure()
            meas.t = t
            row, logged = divmod(k, every)
            logged = logged == 0
            delta_hat = ctrl.delta_hat
            if logged:
                if delta_hat is not None:
                    log_dhat[row] = delta_hat
                # before the step: what a controller writes into its measurement, or into
                # the reference's arrays (the path's table, shared), is not logged
                log_x[row] = meas.x if exact_x else plant.task_positions()
                log_xd[row] = reference.evaluate(t)[0]
            part = step
            raw = np.asarray(ctrl.step(t, meas), dtype=float)
            if raw.shape != (robot.n,):
                raise ShapeError(f"{name}.step(t={t:g} s) torque", (robot.n,), raw.shape)
            tau = plant.saturate(raw)
            if not math.isfinite(float(tau.sum())):
                problem = ("tau", "is not finite")
                break
            part = applied
            ctrl.applied(tau)
            q, v = plant.q, plant.v
            if logged:
                log_t[row] = t
                log_q[row] = q
                log_v[row] = v
                log_tau[row] = tau
                if p:
                    log_theta[row] = ctrl.theta_hat
                log_mom[row] = plant.momentum()
            part = plant_step
            a = plant.step(tau, h)
            if logged:
                log_delta[row] = oracle(q, v, a[nb:], tau)
                if episode is not None:
                    episode.logged(row)
        except BaseException as exc:  # noqa: BLE001 - exits too: reported as the run's end
            problem = stopped_by(part, exc)
            break
        done = k + 1
        detail = speed_problem(plant.v, robot.velocity_names, robot.velocity_units)
        if detail is not None:
            problem = ("v", detail)
            break
        bar.update(k, t)
        if episode is not None and episode.done(k):
            break
    return done, problem
