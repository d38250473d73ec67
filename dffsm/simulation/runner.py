"""The closed loop: scenario -> nominal model, true plant, controller -> :class:`Result`.

The controller gets the nominal robot and measurements only; the plant gets
the perturbed robot and torques only.
"""

from __future__ import annotations

import os
import sys
import time
from importlib import metadata
from typing import Any

import numpy as np

from ..control.controllers import Controller
from ..detumble.base import HandOver, hand_over_controller
from ..exceptions import (
    DffsmError,
    InvalidOptionError,
    InvalidParameterError,
    ShapeError,
    UnsupportedRunError,
)
from ..model.kinematics import arm_joints
from ..model.robot import FreeFloatingRobot, robot_file_record
from ..paths import TaskReference
from ..results import Result
from ..scenario import Scenario, check_control, check_rk4_step
from . import fused, interrupts, monitor
from .build import Setup, build
from .engines.base import PlantBase
from .fused.chunked import chunk_ticks, run_chunked
from .monitor import SelfCheckFailed, SimulationDiverged
from .object_loop import object_loop, warm_up
from .reach import reach_problem
from .start import initial_state
from .truth import true_disturbance_log

__all__ = [
    "LOOPS",
    "SelfCheckFailed",
    "Setup",
    "SimulationDiverged",
    "build",
    "initial_state",
    "simulate",
]

#: The loops :func:`simulate` can run.
LOOPS = ("auto", "fused", "objects")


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
        ctrl = _check_instance(instance, robot, scenario)
    ctrl = hand_over_controller(scenario, robot, ctrl, 1.0 / control.rate)
    h = 1.0 / control.rate
    steps = int(round(control.duration * control.rate))
    every = control.log_every
    # a long run's fused loop holds its tables a chunk at a time (the object loop, all)
    # a capture's reference reacts to the target: its loop cannot tabulate it a chunk ahead
    whole = loop == "objects" or scenario.target is not None
    chunk = steps if whole else chunk_ticks(steps, every)
    _check_memory(robot, plant, steps, every, chunk)
    plant.reset(q0, v0, 0.0)
    log = _empty_log(robot, ctrl, (steps - 1) // every + 1)
    info = _run_info(robot, ctrl, scenario, h, log["theta_hat"].shape[1])
    plant.tabulate_disturbance(h, chunk)
    t_kernels = time.perf_counter()
    warm_up()
    kernels_s = time.perf_counter() - t_kernels
    episode = _capture_episode(scenario, plant, reference, robot, len(log["t"]), h, ctrl)
    fused_loop: fused.FusedLoop | None = None
    why_not = "asked for (loop='objects')"
    try:
        if loop != "objects":
            fused_loop = fused.fused_loop(plant, ctrl, reference, chunk, h, log_every=every,
                                          episode=episode)  # fmt: skip
            kernels_s += fused_loop.kernels_s
    except UnsupportedRunError as err:
        if loop == "fused":
            raise
        why_not = err.reason
    if fused_loop is not None and episode is not None:  # its start paths, read tick by tick
        reference.tabulate(np.arange(steps) * h)
    times = np.arange(steps) * h if fused_loop is None else None
    if times is not None:
        if chunk < steps:  # the object loop holds every tick's tables
            _check_memory(robot, plant, steps, every)
            plant.tabulate_disturbance(h, steps)
        reference.tabulate(times)  # the object loop reads it tick by tick
    # loading them from numba's disk cache takes well under a second; more is a compile
    info["kernels_s"] = kernels_s
    info["loop"] = "fused" if fused_loop is not None else f"objects: {why_not}"
    info["startup_s"] = time.perf_counter() - t_build
    bar = _Progress(steps, progress)
    tolerance = control.momentum_tolerance
    start = time.perf_counter()
    with interrupts.watching():  # Ctrl-C stops the run; a plug-in's own KeyboardInterrupt fails it
        if fused_loop is not None:
            done, problem = _run_fused(fused_loop, reference, steps, log, bar, tolerance)
            info["loop_s"] = time.perf_counter() - start
        else:
            assert times is not None
            done, problem = object_loop(plant, ctrl, reference, robot, log, times, h, bar,
                                        every, episode)  # fmt: skip
            info["loop_s"] = time.perf_counter() - start
    if fused_loop is not None:
        if plant.noise[0] > 0 or plant.noise[1] > 0:
            true_disturbance_log(robot, log, log.pop("a_start"), len(log["t"]))
        log.pop("a_start", None)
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
    if episode is not None:
        arrays.update(episode.arrays(arrays, rows))
        info["capture"] = episode.events(rows, arrays["t"], arrays)
    result = Result(**_pose_arrays(arrays, robot), info=info)
    if problem is not None:
        t_bad = done * h
        quantity, detail = problem
        if quantity == "v":
            detail += monitor.divergence_onset(robot, result.t, result.v)
        monitor.record_events(result, robot, control)
        if quantity in (monitor.RAISED, monitor.INTERRUPTED):
            stopped = monitor.RunStopped(t_bad, quantity, detail, result)
            info["stopped"] = str(stopped)
            raise stopped
        info["diverged"] = f"at t = {t_bad:.4f} s: {quantity} {detail}"
        raise SimulationDiverged(t_bad, quantity, detail, result)
    try:
        monitor.check_momentum(result, control.momentum_tolerance)
    finally:  # notices, not failures: read off the log after the loop (dffsm.simulation.monitor)
        if episode is not None:  # the self-check may have cut the result: its events too
            info["capture"] = episode.events(len(result.t), result.t, vars(result))
        monitor.record_events(result, robot, control)
    return result


def _run_fused(
    fused_loop: fused.FusedLoop,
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
    h = fused_loop.h
    cols, done, status = run_chunked(
        fused_loop,
        reference,
        steps,
        lambda k: bar.update(k, k * h),
        lambda mom, p0: monitor.momentum_drift(mom, p0, tolerance) is not None,
    )
    log.update({key: cols[key] for key in log if key != "t"})
    log["a_start"] = cols["a_start"]
    log["t"] = np.arange(0, done, fused_loop.log_every) * h
    return done, fused_loop.problem(status, done)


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


def _pose_arrays(arrays: dict[str, Any], robot: FreeFloatingRobot) -> dict[str, Any]:
    """A pose task's logged coordinates as the result keeps them: positions, and rotations.

    The loops log each end effector's position and orientation rows together;
    ``x`` and ``x_des`` keep the positions, ``R`` and ``R_des`` the rotations.
    """
    pe = len(robot.pos_rows)
    po = len(robot.task_rows) - pe
    if po == 0:
        return arrays
    from ..numerics.so3 import rotations_of

    nee = len(robot.frame_ids)
    out = dict(arrays)
    for name, rot in (("x", "R"), ("x_des", "R_des")):
        full = arrays[name]
        out[rot] = rotations_of(full, pe, po)
        out[name] = np.ascontiguousarray(full.reshape(len(full), nee, pe + po)[:, :, :pe]
                                         .reshape(len(full), nee * pe))  # fmt: skip
    return out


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


def _capture_episode(
    scenario: Scenario, plant: PlantBase, reference: TaskReference, robot: FreeFloatingRobot,
    rows: int, h: float, ctrl: Controller,
) -> Any:  # fmt: skip
    """A capture's :class:`~dffsm.simulation.capture.CaptureEpisode`, or None without a target."""
    if scenario.target is None:
        return None
    from .capture import CaptureEpisode

    return CaptureEpisode(plant, reference, scenario.capture,  # type: ignore[arg-type]
                          robot.task == "pose", rows, h, scenario.control.seed,
                          ctrl if isinstance(ctrl, HandOver) else None)  # fmt: skip


def _check_instance(ctrl: Any, robot: FreeFloatingRobot, scenario: Scenario) -> Controller:
    """A controller instance passed to :func:`simulate`, checked against the scenario's robot."""
    if scenario.target is not None:
        raise DffsmError(
            "a controller instance cannot run a capture: its reference is not the run's "
            "approach, which follows the target's measurements; name the controller (or its "
            "plug-in file) in the scenario or pass controller='name'"
        )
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
