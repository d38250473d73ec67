"""A run's checks of itself: divergence, momentum drift, and notices of singularities and limits.

The momentum of a free-floating robot is conserved (no external force acts
on it), so its drift from the start measures the integration error; a drift
beyond ``control.momentum_tolerance`` stops the run. The singularity and
joint-limit notices are read from the logged configurations after the loop
(one Jacobian per :data:`NOTICE_PERIOD_S` of simulated time), so the fused
loop's kernels do not pay for them.
"""

from __future__ import annotations

import traceback
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import DffsmError
from ..model.limits import position_limits
from ..model.robot import FreeFloatingRobot
from ..results import Result
from ..scenario.tables import ControlConfig
from .interrupts import by_signal
from .reach import reach_distances

__all__ = [
    "INTERRUPTED",
    "MAX_EVENTS",
    "NOTICE_PERIOD_S",
    "RAISED",
    "RunStopped",
    "SelfCheckFailed",
    "SimulationDiverged",
    "arm_events",
    "reach_events",
    "definiteness",
    "divergence_onset",
    "momentum_drift",
    "record_events",
    "positive_definite",
    "stopped_by",
    "tracking_events",
    "TRACKING_GAP_S",
]

#: Time between the configurations the singularity notice looks at [s].
NOTICE_PERIOD_S = 0.01

#: Events listed in a run's summary (the first ones; a count says how many more).
MAX_EVENTS = 50

#: A blow-up is traced back to the first logged velocity entry beyond this fraction of
#: the bound (:data:`~dffsm.simulation.engines.base.MAX_SPEED`): the joint that started it.
ONSET_FRACTION = 0.01


class SimulationDiverged(DffsmError):
    """The run blew up; the result up to that point is kept.

    Attributes:
        time: Simulated time of the blow-up [s].
        quantity: What went bad (``"v"``, ``"tau"``, ...).
        result: The result up to the last good tick.
    """

    def __init__(self, time: float, quantity: str, detail: str, result: Result) -> None:
        """The message gives the time [s], ``quantity`` and ``detail``; ``result`` rides along."""
        super().__init__(f"simulation diverged at t = {time:.4f} s: {quantity} {detail}")
        self.time = time
        self.quantity = quantity
        self.result = result


#: dffsm's own folder: a frame there is not the plug-in's line.
_PACKAGE = Path(__file__).resolve().parents[1]

#: The ``quantity`` of a run that a part of it ended by raising (a plug-in's step, say).
RAISED = "raised"
#: The ``quantity`` of a run ended by an interrupt (Ctrl-C, SIGINT).
INTERRUPTED = "interrupted"


class RunStopped(SimulationDiverged):
    """A part of the run raised, or the run was interrupted; the result up to then is kept.

    The state did not blow up: a controller's, observer's or plant's method
    raised (a plug-in's bug, say), or the user pressed Ctrl-C. The result holds
    every tick completed before it; ``quantity`` is :data:`RAISED` or
    :data:`INTERRUPTED`.
    """

    def __init__(self, time: float, quantity: str, detail: str, result: Result) -> None:
        """The message: ``interrupted at t = ...`` or ``the run stopped at t = ...: detail``."""
        super().__init__(time, quantity, detail, result)
        if quantity == INTERRUPTED:
            self.args = (f"interrupted at t = {time:.4f} s; {detail}",)
        else:
            self.args = (f"the run stopped at t = {time:.4f} s: {detail}",)


def stopped_by(part: str, exc: BaseException) -> tuple[str, str]:
    """The ``(quantity, detail)`` a loop reports when ``part`` (``"Mine.step"``) raised ``exc``.

    A ``KeyboardInterrupt`` is an interrupt of the run only when a signal raised it
    (:func:`~dffsm.simulation.interrupts.by_signal`); one the plug-in raised itself
    is the plug-in's failure, named like any other exception.
    """
    if by_signal(exc):
        return INTERRUPTED, "the result up to then is kept"
    lines = str(exc).strip().splitlines()
    text = f": {lines[0]}" if lines else ""
    frames = traceback.extract_tb(exc.__traceback__)
    where = ""
    # the innermost frame: the plug-in's own line, even when called through ours
    if frames and not Path(frames[-1].filename).resolve().is_relative_to(_PACKAGE):
        last = frames[-1]
        where = f" (in {last.name}, {Path(last.filename).name}:{last.lineno})"
    return RAISED, f"{part} raised {type(exc).__name__}{text}{where}"


class SelfCheckFailed(SimulationDiverged):
    """A run's own check of the physics failed; the result up to that point is kept.

    Attributes:
        value: The quantity's value at ``time``.
        limit: The bound it broke.
    """

    def __init__(
        self, time: float, quantity: str, detail: str, value: float, limit: float, result: Result
    ) -> None:
        """``value`` and ``limit`` kept apart: the message has the time [s], quantity and detail."""
        super().__init__(time, quantity, detail, result)
        self.args = (f"self-check failed at t = {time:.4f} s: {quantity} {detail}",)
        self.value, self.limit = value, limit


def momentum_drift(
    momentum: np.ndarray, start: np.ndarray, tolerance: float
) -> tuple[int, float] | None:
    """The first logged tick whose momentum is further than ``tolerance`` from ``start``.

    Args:
        momentum: Logged momenta (rows x nb) [kg m/s, kg m^2/s].
        start: The momentum at the start (nb).
        tolerance: Largest drift allowed in any component.

    Returns:
        ``(row, drift)``, or None if every row is within the tolerance.
    """
    if not len(momentum):
        return None
    drift = np.abs(momentum - start).max(axis=1)
    # not "> tolerance": a NaN momentum fails too
    bad = np.flatnonzero(~(drift <= tolerance))
    return (int(bad[0]), float(drift[bad[0]])) if bad.size else None


def check_momentum(result: Result, tolerance: float) -> None:
    """Stop a run whose momentum drifted: cut the result at the first tick beyond.

    Args:
        result: The run's result (cut in place).
        tolerance: ``control.momentum_tolerance``.

    Raises:
        SelfCheckFailed: If the momentum drifted beyond the tolerance.
    """
    if not len(result.t):
        return
    drift = momentum_drift(result.momentum, result.momentum[0], tolerance)
    if drift is None:
        return
    row, value = drift
    for name, a in result.arrays().items():  # every logged array, whatever the result holds
        setattr(result, name, a[: row + 1])
    t_bad = float(result.t[row])
    detail = (
        f"drifted by {value:.3g} [kg m/s | kg m^2/s] from its start, beyond "
        f"control.momentum_tolerance = {tolerance:g}"
    )
    result.info["diverged"] = f"at t = {t_bad:.4f} s: momentum {detail}"
    raise SelfCheckFailed(t_bad, "momentum", detail, value, tolerance, result)


def positive_definite(matrix: np.ndarray) -> bool:
    """Whether a (symmetric) matrix is finite and positive definite (its Cholesky exists)."""
    if not np.isfinite(matrix).all():
        return False
    try:
        np.linalg.cholesky(matrix)
    except np.linalg.LinAlgError:
        return False
    return True


def definiteness(matrix: np.ndarray, name: str, unit: str) -> tuple[str, str]:
    """The divergence report of a matrix that lost positive definiteness.

    Args:
        matrix: The (square) matrix at the failing tick.
        name: Its name (``"M*"``).
        unit: Its unit.

    Returns:
        ``(quantity, detail)`` with its smallest eigenvalue and the limit.
    """
    sym = 0.5 * (matrix + matrix.T)
    low = float(np.linalg.eigvalsh(sym).min()) if np.isfinite(sym).all() else float("nan")
    return name, (f"is not positive definite: smallest eigenvalue {low:.4g} [{unit}] (must be > 0)")


def divergence_onset(robot: FreeFloatingRobot, t: np.ndarray, v: np.ndarray) -> str:
    """Where a velocity blow-up began: the first logged entry past :data:`ONSET_FRACTION`.

    By the tick a run stops, every joint coupled to the unstable one has
    followed it; the first to leave a small bound is where to look.

    Args:
        robot: The robot (for the entries' names).
        t: Logged times [s].
        v: Logged velocities (rows x nv) [m/s, rad/s].

    Returns:
        ``"; it began with ..."``, or ``""`` when no logged entry got that far.
    """
    from .engines.base import MAX_SPEED

    bound = ONSET_FRACTION * MAX_SPEED
    past = ~(np.abs(v) <= bound)
    rows = np.flatnonzero(past.any(axis=1))
    if not rows.size:
        return ""
    row = int(rows[0])
    entry = int(np.flatnonzero(past[row])[np.argmax(np.abs(np.nan_to_num(v[row, past[row]])))])
    unit = robot.velocity_units[entry]
    return (
        f"; it began with {robot.velocity_names[entry]}, the first to pass {bound:g} {unit}, "
        f"at t = {float(t[row]):.4f} s"
    )


def record_events(result: Result, robot: FreeFloatingRobot, control: ControlConfig) -> None:
    """Put the run's notices into ``result.info``, the first ones listed.

    The notices are those of :func:`arm_events`, :func:`reach_events` and
    :func:`tracking_events`. A diverged run's result gets them too, up to its last
    good tick: what the arms ran into on the way is often why.

    Args:
        result: The run's result.
        robot: The nominal robot.
        control: The scenario's ``[control]`` (its limits and transient).
    """
    good = np.isfinite(result.q).all(axis=1) if len(result.t) else np.zeros(0, dtype=bool)
    last = int(np.argmin(good)) if not good.all() else len(good)
    t, q = result.t[:last], result.q[:last]
    events = arm_events(robot, t, q, control.singular_value_limit)
    events += reach_events(robot, t, q, result.x_des[:last])
    events += tracking_events(
        robot, t, result.x[:last], result.x_des[:last], control.transient, control.error_limit
    )
    events.sort(key=lambda e: (e["t_s"], e["arm"], e["kind"]))
    result.info["events"] = events[:MAX_EVENTS]
    if len(events) > MAX_EVENTS:
        result.info["events_not_listed"] = len(events) - MAX_EVENTS


def _arms(robot: FreeFloatingRobot) -> list[tuple[str, int, list[int], set[str]]]:
    """Each end effector's frame, its arm's velocity indices, and its joints' names."""
    model = robot.model
    arms = []
    for name, fid in zip(robot.end_effectors, robot.frame_ids, strict=True):
        # the support path from the universe: 0, the root joint (1), then the arm's own
        joints = [j for j in model.supports[model.frames[fid].parentJoint] if j > 1]
        iv = [model.joints[j].idx_v + d for j in joints for d in range(model.joints[j].nv)]
        arms.append((name, fid, iv, {model.names[j] for j in joints}))
    return arms


def _episodes(flag: np.ndarray) -> list[tuple[int, int]]:
    """``(first, last)`` rows of each run of True in ``flag``."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], flag.astype(np.int8), [0]])))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def arm_events(
    robot: FreeFloatingRobot, t: np.ndarray, q: np.ndarray, singular_value_limit: float
) -> list[dict[str, Any]]:
    """When each arm came near a singularity or reached a joint limit (once per episode).

    An arm is near a singularity when the smallest singular value of its
    task Jacobian (its own joints; a pose task's position and orientation rows,
    which its controller inverts) drops below ``singular_value_limit``
    [m/rad]; it reaches a joint limit when a joint is at or beyond the
    description's bound (finite bounds only).

    Args:
        robot: The nominal robot (the description's limits and frames).
        t: Logged times (rows) [s].
        q: Logged configurations (rows x nq).
        singular_value_limit: The singularity threshold [m/rad] (0: no notice).

    Returns:
        Events in time order: ``t_s`` (entry) [s], ``until_s`` [s], ``arm``,
        ``kind`` (``"singularity"`` or ``"joint_limit"``), ``value`` (the
        smallest singular value [m/rad], or the joint angle furthest out
        [rad]), ``limit`` and, for a joint limit, ``joint``.
    """
    if not len(t):
        return []
    model = robot.model
    data = model.createData()
    events: list[dict[str, Any]] = []
    limits = position_limits(robot)  # the same "has limits" as dffsm check's
    period = float(t[1] - t[0]) if len(t) > 1 else NOTICE_PERIOD_S
    stride = max(1, int(round(NOTICE_PERIOD_S / period)))
    rows = np.arange(0, len(t), stride)
    rows_task = list(robot.task_rows)
    for name, fid, iv, joints in _arms(robot):
        for joint, i, lower, upper in limits:
            if joint not in joints:
                continue
            for side, bound in (("lower", lower), ("upper", upper)):
                out = q[:, i] <= bound if side == "lower" else q[:, i] >= bound
                for a, b in _episodes(out):
                    seg = q[a : b + 1, i]
                    worst = float(seg.min() if side == "lower" else seg.max())
                    events.append(_event(t, a, b, name, "joint_limit", worst, float(bound), joint))
        if singular_value_limit <= 0 or not iv:
            continue
        jac = np.empty((len(rows), len(rows_task), len(iv)))
        for r, k in enumerate(rows):
            full = pin.computeFrameJacobian(model, data, q[k], fid, pin.LOCAL_WORLD_ALIGNED)
            jac[r] = full[rows_task][:, iv]
        sigma = np.linalg.svd(jac, compute_uv=False).min(axis=1)
        for a, b in _episodes(sigma < singular_value_limit):
            value = float(sigma[a : b + 1].min())
            events.append(
                _event(t, rows[a], rows[b], name, "singularity", value, singular_value_limit)
            )
    events.sort(key=lambda e: (e["t_s"], e["arm"], e["kind"]))
    return events


def reach_events(
    robot: FreeFloatingRobot, t: np.ndarray, q: np.ndarray, x_des: np.ndarray
) -> list[dict[str, Any]]:
    """When a desired position lay beyond its arm's reach (once per episode).

    No controller tracks such a path; at zero momentum the run goes on (with a
    drifting base it stops there: :func:`~dffsm.simulation.reach.reach_problem`),
    so this notice is what says why its error is large.

    Args:
        robot: The robot (its geometry).
        t: Logged times (rows) [s].
        q: Logged configurations (rows x nq).
        x_des: Logged desired task positions (rows x m) [m].

    Returns:
        Events of kind ``"out_of_reach"``: ``value`` the largest distance from the
        arm's first joint [m], ``limit`` the arm's reach [m].
    """
    if not len(t):
        return []
    events = []
    for name, dist, reach in reach_distances(robot, q, x_des):
        for a, b in _episodes(dist > reach):
            worst = float(dist[a : b + 1].max())
            events.append(_event(t, a, b, name, "out_of_reach", worst, reach))
    return events


def tracking_events(
    robot: FreeFloatingRobot,
    t: np.ndarray,
    x: np.ndarray,
    x_des: np.ndarray,
    transient: float,
    limit: float,
) -> list[dict[str, Any]]:
    """When an end effector's position error exceeded ``limit`` after the transient.

    A run whose error grows without bound diverges and says so; one whose error
    settles at a large value (an arm that stopped tracking) stays finite, and this
    notice is what says so. Before the transient a large error is the start.

    Args:
        robot: The robot (its task layout).
        t: Logged times (rows) [s].
        x: Logged task positions (rows x m) [m].
        x_des: Logged desired task positions (rows x m) [m].
        transient: ``control.transient`` [s]: earlier rows are not looked at.
        limit: ``control.error_limit`` [m] (0: no notice).

    Returns:
        Events of kind ``"tracking_error"``: ``value`` the largest position error of
        the episode [m], ``limit`` the bound [m], ``grew`` whether the error at the
        episode's end is more than twice that at its start.
    """
    after = np.flatnonzero(t >= transient)
    if limit <= 0 or not len(after):
        return []
    first = int(after[0])
    pe = len(robot.pos_rows)  # a result's x holds the positions, a pose task's too
    events = []
    for e, name in enumerate(robot.end_effectors):
        cols = list(range(e * pe, (e + 1) * pe))
        err = np.linalg.norm(x[first:, cols] - x_des[first:, cols], axis=1)
        # a NaN error is past any bound; crossings less than TRACKING_GAP_S apart are one
        for a, b in _merged(_episodes(~(err <= limit)), t[first:], TRACKING_GAP_S):
            seg = err[a : b + 1]
            worst = float(np.nanmax(seg)) if np.isfinite(seg).any() else float("nan")
            event = _event(t, first + a, first + b, name, "tracking_error", worst, limit)
            event["grew"] = bool(seg[-1] > 2.0 * seg[0])
            events.append(event)
    return events


#: Episodes of a tracking error past its bound closer than this are one [s]: an error
#: hovering at the bound is one notice, not one per crossing.
TRACKING_GAP_S = 1.0


def _merged(episodes: list[tuple[int, int]], t: np.ndarray, gap: float) -> list[tuple[int, int]]:
    """Episodes joined where the time between one's end and the next one's start is < ``gap``."""
    out: list[tuple[int, int]] = []
    for a, b in episodes:
        if out and t[a] - t[out[-1][1]] < gap:
            out[-1] = (out[-1][0], b)
        else:
            out.append((a, b))
    return out


def _event(
    t: np.ndarray,
    first: int,
    last: int,
    arm: str,
    kind: str,
    value: float,
    limit: float,
    joint: str | None = None,
) -> dict[str, Any]:
    out: dict[str, Any] = {
        "t_s": float(t[first]),
        "until_s": float(t[last]),
        "arm": arm,
        "kind": kind,
        "value": value,
        "limit": limit,
    }
    if joint is not None:
        out["joint"] = joint
    return out


def describe(event: dict[str, Any]) -> str:
    """One console line for an event of :func:`arm_events`."""
    span = f"t = {event['t_s']:.3f} s to {event['until_s']:.3f} s"
    if event["kind"] == "out_of_reach":
        return (
            f"{event['arm']}'s path out of its arm's reach, {span}: up to {event['value']:.3f} m "
            f"from the arm's first joint (reach {event['limit']:.3f} m); move the path or the base"
        )
    if event["kind"] == "tracking_error":
        trend = ", growing" if event.get("grew") else ""
        return (
            f"{event['arm']}'s position error above {event['limit']:g} m after the transient, "
            f"{span}: up to {event['value']:.3f} m{trend}; check the gains (dffsm check) and "
            "the path's reach"
        )
    if event["kind"] == "singularity":
        return (
            f"{event['arm']} near a singularity, {span}: smallest singular value "
            f"{event['value']:.3g} m/rad (limit {event['limit']:g})"
        )
    return (
        f"{event['arm']} at the joint limit of {event['joint']}, {span}: "
        f"{event['value']:.4g} rad (limit {event['limit']:.4g} rad)"
    )
