"""The closed loop: scenario -> nominal model, true plant, controller -> :class:`Result`.

The controller gets the nominal robot and measurements only; the plant gets
the perturbed robot and torques only.
"""

from __future__ import annotations

import math
import os
import sys
import time
from importlib import metadata
from typing import Any

import numpy as np

from .. import kernels
from ..control.controllers import Controller
from ..control.factory import make_controller
from ..exceptions import (
    DffsmError,
    InvalidOptionError,
    InvalidParameterError,
    ShapeError,
    UnsupportedRunError,
)
from ..model.kinematics import arm_joints
from ..model.onboard import robot_file_record, torque_limits, warn_start_limits
from ..model.robot import FreeFloatingRobot
from ..references import TaskReference
from ..results import Result
from ..scenario import Scenario, check_control, check_rk4_step, expand_scales
from . import checks, fused
from .checks import SelfCheckFailed, SimulationDiverged
from .fused.chunked import chunk_ticks, run_chunked
from .mujoco_plant import MujocoPlant
from .plant import Plant, PlantBase, speed_problem
from .reach import reach_problem
from .start import initial_state, initial_velocity, scenario_reference, scenario_robot
from .truth import TrueDisturbance, true_disturbance_log

__all__ = ["LOOPS", "SelfCheckFailed", "SimulationDiverged", "build", "initial_state", "simulate"]

#: The loops :func:`simulate` can run.
LOOPS = ("auto", "fused", "objects")


def build(
    scenario: Scenario,
) -> tuple[FreeFloatingRobot, PlantBase, Controller, TaskReference, np.ndarray, np.ndarray]:
    """Everything a run needs, from a scenario.

    Args:
        scenario: The scenario.

    Returns:
        ``(nominal robot, plant, controller, reference, q0, v0)``; the plant is a
        :class:`~dffsm.simulation.mujoco_plant.MujocoPlant` when ``plant.engine`` is
        ``"mujoco"``, else a :class:`~dffsm.simulation.plant.Plant`.

    Raises:
        DffsmError: A subclass naming what is wrong.
    """
    robot = scenario_robot(scenario)
    bodies = robot.body_names
    pc = scenario.plant
    true_robot = robot.perturbed(
        mass_scale=expand_scales(pc.mass_scale, bodies, "plant.mass_scale"),
        inertia_scale=expand_scales(pc.inertia_scale, bodies, "plant.inertia_scale"),
        length_scale=expand_scales(pc.length_scale, bodies, "plant.length_scale"),
    )
    control = scenario.control
    engine: type[PlantBase] = MujocoPlant if pc.engine == "mujoco" else Plant
    plant = engine(
        true_robot,
        scenario.disturbance_model(robot.n),
        substeps=pc.substeps,
        torque_limit=torque_limits(pc.torque_limit, robot, "plant.torque_limit"),
        noise_q=pc.noise_q,
        noise_v=pc.noise_v,
        noise_x=pc.noise_x,
        seed=control.seed,
    )
    reference = scenario_reference(scenario, robot)
    controller = make_controller(scenario, robot, reference, 1.0 / control.rate)
    q0, _ = initial_state(robot, scenario, reference)
    warn_start_limits(robot, q0)
    v0 = initial_velocity(true_robot, scenario, q0)
    return robot, plant, controller, reference, q0, v0


def _versions() -> dict[str, str]:
    out = {"python": sys.version.split()[0]}
    for dist in ("dffsm", "pin", "numpy", "scipy", "numba", "mujoco"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "unknown"
    return out


class _Progress:
    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.enabled = total, enabled
        self.next = 0
        self.start = time.perf_counter()

    def update(self, k: int, t: float) -> None:
        if not self.enabled or k < self.next:
            return
        self.next = k + max(self.total // 100, 1)
        frac = k / self.total
        bar = "#" * int(30 * frac)
        elapsed = time.perf_counter() - self.start
        rate = f"{t / elapsed:5.1f}x real time" if elapsed > 0 else ""
        sys.stderr.write(f"\r[{bar:<30s}] {100 * frac:5.1f}%  t = {t:7.2f} s  {rate}")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def _overridden(
    scenario: Scenario,
    controller: str | Controller | None,
    duration: float | None,
    seed: int | None,
) -> tuple[Scenario, Controller | None]:
    """The scenario with :func:`simulate`'s overrides applied, and the instance to run, if any."""
    if controller is not None and not isinstance(controller, (str, Controller)):
        raise DffsmError(
            f"controller={type(controller).__name__!r} is not a dffsm.Controller; pass an "
            "instance of a subclass, a registered name or 'path/to/file.py:Class'"
        )
    instance = controller if isinstance(controller, Controller) else None
    given = {"controller": None if instance is not None else controller,
             "duration": duration, "seed": seed}  # fmt: skip
    changes: dict[str, Any] = {k: v for k, v in given.items() if v is not None}
    return (scenario.with_control(**changes) if changes else scenario), instance


def simulate(
    scenario: Scenario,
    *,
    controller: str | Controller | None = None,
    duration: float | None = None,
    seed: int | None = None,
    progress: bool = False,
    loop: str = "auto",
) -> Result:
    """Run a scenario in closed loop.

    Args:
        scenario: The scenario.
        controller: Override ``control.controller``: a registered name, a plug-in
            spec (``"file.py:Class"``, ``"module:Class"``), or a :class:`Controller`
            instance made for the scenario's robot (run as it is, reset on the
            first reading).
        duration: Override ``control.duration`` [s].
        seed: Override ``control.seed``.
        progress: Draw a progress bar on stderr.
        loop: ``"auto"`` (the fused loop where it covers the run, else the object
            loop), ``"fused"`` (refuse a run it does not cover) or ``"objects"``
            (the object loop, the reference, e.g. to compare the two).

    Returns:
        The result, sampled at every control tick.

    Raises:
        SimulationDiverged: If the state or torque stops being finite or bounded;
            it carries the result so far.
        InvalidOptionError: If ``loop`` is not one of the three.
        UnsupportedRunError: With ``loop="fused"``, if the fused loop does not cover the run.
    """
    if loop not in LOOPS:
        raise InvalidOptionError("loop", loop, LOOPS)
    scenario, instance = _overridden(scenario, controller, duration, seed)
    check_control(scenario.control)
    check_rk4_step(scenario.control, scenario.plant)
    control = scenario.control
    t_build = time.perf_counter()
    robot, plant, ctrl, reference, q0, v0 = build(scenario)
    if instance is not None:
        ctrl = _check_instance(instance, robot)
    h = 1.0 / control.rate
    steps = int(round(control.duration * control.rate))
    every = control.log_every
    # a long run's fused loop holds its tables a chunk at a time (the object loop, all)
    chunk = steps if loop == "objects" else chunk_ticks(steps, every)
    _check_memory(robot, plant, steps, every, chunk)
    plant.reset(q0, v0, 0.0)
    log = _empty_log(robot, ctrl, (steps - 1) // every + 1)
    info = _run_info(robot, ctrl, scenario, h, log["theta_hat"].shape[1])
    plant.tabulate_disturbance(h, chunk)
    t_kernels = time.perf_counter()
    kernels.warm_up()
    kernels_s = time.perf_counter() - t_kernels
    fast: fused.FastLoop | None = None
    why_not = "asked for (loop='objects')"
    try:
        if loop != "objects":
            fast = fused.fused_loop(plant, ctrl, reference, chunk, h, log_every=every)
            kernels_s += fast.kernels_s
    except UnsupportedRunError as err:
        if loop == "fused":
            raise
        why_not = err.reason
    times = np.arange(steps) * h if fast is None else None
    if times is not None:
        if chunk < steps:  # the object loop holds every tick's tables
            _check_memory(robot, plant, steps, every)
            plant.tabulate_disturbance(h, steps)
        reference.tabulate(times)  # the object loop reads it tick by tick
    # loading them from numba's disk cache takes well under a second; more is a compile
    info["kernels_s"] = kernels_s
    info["loop"] = "fast" if fast is not None else f"objects: {why_not}"
    info["startup_s"] = time.perf_counter() - t_build
    bar = _Progress(steps, progress)
    tolerance = control.momentum_tolerance
    start = time.perf_counter()
    if fast is not None:
        done, problem = _fused_run(fast, reference, steps, log, bar, tolerance)
        info["loop_s"] = time.perf_counter() - start
        if plant.noise[0] > 0 or plant.noise[1] > 0:
            true_disturbance_log(robot, log, log.pop("a_start"), len(log["t"]))
        log.pop("a_start", None)
    else:
        assert times is not None
        done, problem = _object_loop(plant, ctrl, reference, robot, log, times, h, bar, every)
        info["loop_s"] = time.perf_counter() - start
    bar.close()
    info["wall_time"] = time.perf_counter() - start
    rows = (done - 1) // every + 1 if done else 0
    if problem is None and (scenario.initial.momentum or scenario.initial.base_velocity):
        # a drifting base can carry the paths out of reach: the run cannot track past that
        found = reach_problem(plant.robot, log["q"][:rows], log["x_des"][:rows])
        if found is not None:
            rows, problem = found[0], ("x_des", found[1])
            done = rows * every
    info["simulated_time"] = done * h
    arrays: dict[str, Any] = {key: val[:rows] for key, val in log.items()}
    result = Result(**arrays, info=info)
    if problem is not None:
        t_bad = done * h
        info["diverged"] = f"at t = {t_bad:.4f} s: {problem[0]} {problem[1]}"
        raise SimulationDiverged(t_bad, problem[0], problem[1], result)
    checks.check_momentum(result, control.momentum_tolerance)
    # notices, not failures: read off the log after the loop (see dffsm.simulation.checks)
    events = checks.arm_events(robot, result.t, result.q, control.singular_value_limit)
    info["events"] = events[: checks.MAX_EVENTS]
    if len(events) > checks.MAX_EVENTS:
        info["events_not_listed"] = len(events) - checks.MAX_EVENTS
    return result


def _fused_run(
    fast: fused.FastLoop,
    reference: TaskReference,
    steps: int,
    log: dict[str, np.ndarray],
    bar: _Progress,
    tolerance: float,
) -> tuple[int, tuple[str, str] | None]:
    """Run the fused loop (in chunks if long) into ``log`` (its ``a_start`` added).

    Returns:
        Ticks completed and the problem that stopped the run, if any.
    """
    h = fast.h
    cols, done, status = run_chunked(
        fast,
        reference,
        steps,
        lambda k: bar.update(k, k * h),
        lambda mom, p0: checks.momentum_drift(mom, p0, tolerance) is not None,
    )
    log.update({key: cols[key] for key in log if key != "t"})
    log["a_start"] = cols["a_start"]
    log["t"] = np.arange(0, done, fast.log_every) * h
    return done, fast.problem(status, done)


def _check_memory(
    robot: FreeFloatingRobot, plant: PlantBase, steps: int, every: int = 1, chunk: int | None = None
) -> None:
    """Refuse a run whose arrays would not fit in the memory there is, before allocating them.

    The log holds every ``every``-th of ``steps`` ticks; the tables, ``chunk`` ticks.

    Raises:
        InvalidParameterError: With the figure and the limit.
    """
    nq, nv, n, m, nb = robot.nq, robot.nv, robot.n, robot.m, robot.nb
    # the log (and the fused loop's copy of it), the disturbance table, the noise draws
    per_row = 2 * (nq + 2 * nv + 3 * n + 2 * m + nb + 64)
    per_tick = 2 * plant.substeps * n + 2 * nv + m
    rows = (steps - 1) // every + 1
    need = 8.0 * (per_row * rows + per_tick * (steps if chunk is None else chunk))
    try:
        free = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # no sysconf: no check
        return
    if need > 0.8 * free:
        raise InvalidParameterError(
            "control.duration",
            steps,
            f"{steps} ticks need about {need / 1e9:.1f} GB in memory, more than the "
            f"{0.8 * free / 1e9:.1f} GB there is to spare; shorten the run, lower the rate "
            "or log fewer ticks (control.log_every)",
        )


def _empty_log(robot: FreeFloatingRobot, ctrl: Controller, steps: int) -> dict[str, np.ndarray]:
    """The run's arrays, one row a tick, named as :class:`Result`'s fields."""
    nb, n, m = robot.nb, robot.n, robot.m
    theta0 = ctrl.theta_hat
    p = 0 if theta0 is None else theta0.size
    return {
        "t": np.zeros(steps),
        "q": np.zeros((steps, robot.nq)),
        "v": np.zeros((steps, robot.nv)),
        "tau": np.zeros((steps, n)),
        "x": np.zeros((steps, m)),
        "x_des": np.zeros((steps, m)),
        "delta": np.zeros((steps, n)),
        "delta_hat": np.zeros((steps, n)),
        "theta_hat": np.zeros((steps, p)),
        "momentum": np.zeros((steps, nb)),
    }


def _run_info(
    robot: FreeFloatingRobot, ctrl: Controller, scenario: Scenario, h: float, p: int
) -> dict[str, Any]:
    """What ``summary.json`` says of the run's set-up."""
    control = scenario.control
    return {
        "robot": robot.source,
        "end_effectors": list(robot.end_effectors),
        "ee_dim": len(robot.pos_rows),
        "joint_names": list(robot.joint_names),
        # the figures group the joints per arm from the tree, not by splitting them evenly
        "arm_joints": arm_joints(robot.model, robot.frame_ids, robot.nb),
        "controller": ctrl.name,
        # what the controller estimates, so results, sweeps and plots show only those
        "outputs": [
            name
            for name, present in (("delta_hat", ctrl.delta_hat is not None), ("theta_hat", p > 0))
            if present
        ],
        "seed": control.seed,
        "transient": control.transient,
        "control_period": h,
        "log_every": control.log_every,
        "versions": _versions(),
        "robot_file": robot_file_record(robot),
        "scenario": scenario.to_dict(),
    }


def _check_instance(ctrl: Any, robot: FreeFloatingRobot) -> Controller:
    """A controller instance passed to :func:`simulate`, checked against the scenario's robot."""
    if not isinstance(ctrl, Controller):
        raise DffsmError(
            f"controller={type(ctrl).__name__!r} is not a dffsm.Controller; subclass it "
            "(or pass a registered name or 'file.py:Class')"
        )
    own = getattr(ctrl, "robot", None)
    if own is not None and (own.n, own.m) != (robot.n, robot.m):
        raise ShapeError(
            "controller.robot (n joints, m task rows)", (robot.n, robot.m), (own.n, own.m)
        )
    if not ctrl.name:
        ctrl.name = type(ctrl).__name__
    return ctrl


def _object_loop(
    plant: PlantBase,
    ctrl: Controller,
    reference: TaskReference,
    robot: FreeFloatingRobot,
    log: dict[str, np.ndarray],
    times: np.ndarray,
    h: float,
    bar: _Progress,
    every: int = 1,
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

    Returns:
        Ticks completed and the problem that stopped the run, if any.
    """
    nb = robot.nb
    first = plant.measure()
    ctrl.reset(first)
    done = 0
    problem: tuple[str, str] | None = None
    p = log["theta_hat"].shape[1]
    # the loop body is the hot path: arrays bound to locals, no dict lookups per tick
    log_t, log_q, log_v, log_tau = log["t"], log["q"], log["v"], log["tau"]
    log_x, log_xd, log_delta, log_dhat = log["x"], log["x_des"], log["delta"], log["delta_hat"]
    log_theta, log_mom = log["theta_hat"], log["momentum"]
    oracle = TrueDisturbance(robot)
    exact_x = plant.noise[2] == 0
    for k in range(len(times)):
        t = float(times[k])
        meas = first if k == 0 else plant.measure()
        meas.t = t
        row, logged = divmod(k, every)
        logged = logged == 0
        delta_hat = ctrl.delta_hat
        if delta_hat is not None and logged:
            log_dhat[row] = delta_hat
        raw = np.asarray(ctrl.step(t, meas), dtype=float)
        if raw.shape != (robot.n,):
            raise ShapeError(f"{type(ctrl).__name__}.step(t={t:g} s) torque", (robot.n,), raw.shape)
        tau = plant.saturate(raw)
        if not math.isfinite(float(tau.sum())):
            problem = ("tau", "is not finite")
            break
        ctrl.applied(tau)
        q, v = plant.q, plant.v
        if logged:
            log_t[row] = t
            log_q[row] = q
            log_v[row] = v
            log_tau[row] = tau
            log_x[row] = meas.x if exact_x else plant.task_positions()
            log_xd[row] = reference.evaluate(t)[0]
            if p:
                log_theta[row] = ctrl.theta_hat
            log_mom[row] = plant.momentum()
        a = plant.step(tau, h)
        if logged:
            log_delta[row] = oracle(q, v, a[nb:], tau)
        done = k + 1
        detail = speed_problem(plant.v)
        if detail is not None:
            problem = ("v", detail)
            break
        bar.update(k, t)
    return done, problem
