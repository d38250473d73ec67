"""``dffsm check SCENARIO``: whether a scenario's paths suit its robot, before a run.

The start comes from the same IK a run uses; then the arms follow each whole
path kinematically, at zero momentum, as a perfect tracking controller would:
at every sample, Newton steps on the generalized Jacobian move the joints,
and the base follows through the velocity map ``T(q)``. Along the way it
records how far each end effector is from its arm's reach (the sum of the
arm's link lengths from its first joint), the Jacobian's conditioning and the
joints' distance to the URDF's limits, and the reduced inertias and joint speeds
that decide whether the controller's gains can be stable at the control rate
(:mod:`dffsm.control.stability`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..control.stability import StabilityFigure, StabilitySample
from ..model.kinematics import arm_reach
from ..model.limits import position_limits
from ..model.locking import load_notes
from ..model.robot import FreeFloatingRobot
from ..model.root import root_note
from ..numerics.so3 import task_errors
from ..params import check_count
from ..scenario import Scenario
from .build import build

__all__ = ["ArmCheck", "CheckReport", "JointMargin", "check_scenario", "format_check"]

#: Below this distance to the arm's reach [m] a path counts as grazing the boundary.
REACH_WARNING_M = 0.01
#: Above this condition number of an end effector's Jacobian rows, near a singularity.
CONDITION_WARNING = 1e3
#: A path point counts as followed when the end effectors are this close [m].
FOLLOW_TOL_M = 1e-6


@dataclass
class ArmCheck:
    """One end effector along its path.

    Attributes:
        end_effector: The frame.
        start: Its start point [m].
        path_start: Its path's start point [m].
        reach: The arm's reach from its first joint (sum of link lengths) [m].
        min_margin: Smallest ``reach - |p_ee - p_first joint|`` along the path [m].
        min_margin_t: When [s].
        max_condition: Largest condition number of its Jacobian rows.
        min_sigma: Smallest singular value of its Jacobian rows [m/rad].
        max_condition_t: When the condition number peaks [s].
    """

    end_effector: str
    start: list[float]
    path_start: list[float]
    reach: float
    min_margin: float = np.inf
    min_margin_t: float = 0.0
    max_condition: float = 0.0
    min_sigma: float = np.inf
    max_condition_t: float = 0.0


@dataclass
class JointMargin:
    """One arm joint with URDF limits, along the paths.

    Attributes:
        joint: The joint.
        lower: Its lower limit [rad or m].
        upper: Its upper limit [rad or m].
        start: Its start value [rad or m].
        min_margin: Smallest distance to a limit (negative: outside) [rad or m].
        min_margin_t: When [s].
    """

    joint: str
    lower: float
    upper: float
    start: float
    min_margin: float = np.inf
    min_margin_t: float = 0.0


@dataclass
class CheckReport:
    """What ``dffsm check`` found.

    Attributes:
        robot: The robot.
        q0: The start configuration.
        samples: Path samples followed.
        duration: The run length checked [s].
        arms: One check per end effector.
        joints: The joints with URDF limits.
        ik_branch: How the start's IK branch was chosen.
        root_note: How the root was chosen.
        unreachable_t: The first time the paths could not be followed [s] (None: all).
        unreachable_err: The end effectors' distance from the paths then [m] (a pose
            task's: the norm of the position [m] and orientation [rad] errors).
        gains: The per-tick figures of the controller's and observer's loops.
        problems: One line per problem (empty: the scenario looks runnable).
    """

    robot: FreeFloatingRobot
    q0: np.ndarray
    samples: int
    duration: float
    arms: list[ArmCheck]
    joints: list[JointMargin]
    ik_branch: str
    root_note: str = ""
    unreachable_t: float | None = None
    unreachable_err: float = 0.0
    gains: list[StabilityFigure] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)


def _branch_note(robot: FreeFloatingRobot, scenario: Scenario, q0: np.ndarray) -> str:
    if scenario.initial.joint_guess:
        return "from initial.joint_guess"
    model = robot.model
    groups: dict[int, str] = {}
    values = robot.joint_angles(q0)
    for k, a in zip(range(2, model.njoints), values, strict=True):
        first = k
        while model.parents[first] > 1:
            first = model.parents[first]
        groups[first] = groups.get(first, "") + ("+" if a >= 0 else "-")
    angles = ", ".join(f"{a:.3f}" for a in values)
    return (
        "no initial.joint_guess: the IK started from every joint at 0 and picked the branch "
        f"[{angles}] rad (signs per arm: {' '.join(groups.values())}); give "
        "initial.joint_guess (e.g. with the elbows' signs flipped) to choose another"
    )


def check_scenario(scenario: Scenario, samples: int = 0) -> CheckReport:
    """Follow a scenario's paths kinematically and measure the margins.

    Args:
        scenario: The scenario.
        samples: Path samples over ``control.duration`` (0: 20 per second, 200 to 4000;
            at most 10^6).

    Returns:
        The report.

    Raises:
        InvalidParameterError: If ``samples`` is negative or above 10^6.
        DffsmError: What a run would raise before its loop (robot, paths, start).
    """
    check_count("samples", samples, 0, 1_000_000, "0 is the default; each sample is an IK solve")
    robot, plant, controller, reference, q, _ = build(scenario)
    duration = scenario.control.duration
    samples = samples or int(np.clip(20 * duration, 200, 4000))
    # each end effector's rows: its p positions, then (a pose task) its po orientation rows
    p, r = len(robot.pos_rows), len(robot.task_rows)
    po = r - p
    x0, xd0 = robot.task_position(q), reference.evaluate(0.0)[0]
    chains = arm_reach(robot.model, robot.frame_ids)
    arms = [
        ArmCheck(ee, x0[e * r : e * r + p].tolist(), xd0[e * r : e * r + p].tolist(), reach)
        for e, (ee, (_, reach)) in enumerate(zip(robot.end_effectors, chains, strict=True))
    ]
    limits = position_limits(robot)
    joints = [JointMargin(name, lo, hi, float(q[i])) for name, i, lo, hi in limits]
    report = CheckReport(
        robot,
        q.copy(),
        samples,
        duration,
        arms,
        joints,
        _branch_note(robot, scenario, q),
        root_note(scenario.robot.root, scenario.robot.path),
    )
    data = robot.model.createData()
    zero = np.zeros(robot.n)
    inertia = _Inertia(robot, plant.robot)
    inertia.add(q, robot.reduced_dynamics(q, zero).M, 0.0)  # the start, if no sample follows
    for t in np.linspace(0.0, duration, samples):
        target = reference.evaluate(float(t))[0]
        closest = np.inf
        for _ in range(50):
            red = robot.reduced_dynamics(q, zero)  # J, the task position and T at q, at once
            J = red.J
            # target (-) x: the log map on orientation rows (target - x on positions)
            err = -task_errors(red.x[None], target[None], p, po)[0]
            closest = min(closest, float(np.linalg.norm(err)))
            if closest < FOLLOW_TOL_M:
                break
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-9 * np.eye(robot.m), err)
            dq *= min(1.0, 0.2 / max(float(np.linalg.norm(dq)), 1e-300))  # as the start's IK
            q = pin.integrate(robot.model, q, red.T @ dq)
        else:
            report.unreachable_t = float(t)
            report.unreachable_err = closest
            break
        _measure(report, chains, limits, data, q, J, float(t))
        inertia.add(q, red.M, float(t))
    sample = inertia.sample(1.0 / scenario.control.rate)
    observer = getattr(controller, "observer", None)
    report.gains = controller.stability(sample) + (
        observer.stability(sample) if observer is not None else []
    )
    _problems(report, scenario.control.rate)
    return report


class _Inertia:
    """The reduced inertias and joint speeds along the followed paths."""

    def __init__(self, robot: FreeFloatingRobot, plant: FreeFloatingRobot) -> None:
        self.robot, self.plant = robot, plant
        self.low, self.low_t = np.inf, 0.0
        self.plant_low, self.plant_low_t = np.inf, 0.0
        self.ratio = [np.inf, 0.0]
        self.speed = 0.0
        self.last: tuple[np.ndarray, float] | None = None

    def add(self, q: np.ndarray, M0: np.ndarray, t: float) -> None:
        """Take the sample at ``q`` (time ``t`` [s]), ``M0`` the nominal model's M* there."""
        low = float(np.linalg.eigvalsh(M0)[0])
        if low < self.low:
            self.low, self.low_t = low, t
        Mp = self.plant.reduced_dynamics(q, np.zeros(self.robot.n)).M
        plant_low = float(np.linalg.eigvalsh(Mp)[0])
        if plant_low < self.plant_low:
            self.plant_low, self.plant_low_t = plant_low, t
        L = np.linalg.cholesky(Mp)  # M*^-1 M0 ~ L^-1 M0 L^-T, symmetric
        S = np.linalg.solve(L, np.linalg.solve(L, M0).T)
        r = np.linalg.eigvalsh(0.5 * (S + S.T))
        self.ratio = [min(self.ratio[0], float(r[0])), max(self.ratio[1], float(r[-1]))]
        if self.last is not None and t > self.last[1]:
            step = pin.difference(self.robot.model, self.last[0], q)[self.robot.nb :]
            self.speed = max(self.speed, float(np.linalg.norm(step)) / (t - self.last[1]))
        self.last = (q.copy(), t)

    def sample(self, h: float) -> StabilitySample:
        """What was seen, for a control period ``h`` [s]."""
        return StabilitySample(h, self.low, self.low_t, self.plant_low, self.plant_low_t,
                               self.ratio[0], self.ratio[1], self.speed)  # fmt: skip


def _measure(
    report: CheckReport,
    chains: list[tuple[int, float]],
    limits: list[tuple[str, int, float, float]],
    data: pin.Data,
    q: np.ndarray,
    J: np.ndarray,
    t: float,
) -> None:
    robot = report.robot
    pin.framesForwardKinematics(robot.model, data, q)
    r = len(robot.task_rows)  # a pose task's arm: its position and orientation rows
    for e, (arm, (first, _)) in enumerate(zip(report.arms, chains, strict=True)):
        dist = np.linalg.norm(
            data.oMf[robot.frame_ids[e]].translation - data.oMi[first].translation
        )
        margin = arm.reach - float(dist)
        if margin < arm.min_margin:
            arm.min_margin, arm.min_margin_t = margin, t
        sigma = np.linalg.svd(J[e * r : (e + 1) * r], compute_uv=False)
        cond = float(sigma[0] / sigma[-1]) if sigma[-1] > 0 else np.inf
        arm.min_sigma = min(arm.min_sigma, float(sigma[-1]))
        if cond > arm.max_condition:
            arm.max_condition, arm.max_condition_t = cond, t
    for joint, (_, i, lo, hi) in zip(report.joints, limits, strict=True):
        margin = float(min(q[i] - lo, hi - q[i]))
        if margin < joint.min_margin:
            joint.min_margin, joint.min_margin_t = margin, t


def _problems(report: CheckReport, rate: float) -> None:
    out = report.problems
    if report.unreachable_t is not None:
        pose = len(report.robot.task_rows) > len(report.robot.pos_rows)
        closest = (f"{report.unreachable_err:.3g} in m and rad of their poses" if pose
                   else f"{1e3 * report.unreachable_err:.3g} mm")  # fmt: skip
        out.append(
            f"the paths cannot be followed from t = {report.unreachable_t:.3f} s (the end "
            f"effectors get no closer than {closest}): out of reach or a singularity"
        )
    for arm in report.arms:
        if arm.min_margin < REACH_WARNING_M:
            out.append(
                f"{arm.end_effector} comes within {1e3 * arm.min_margin:.1f} mm of its arm's "
                f"reach at t = {arm.min_margin_t:.2f} s"
            )
        if arm.max_condition > CONDITION_WARNING:
            out.append(
                f"{arm.end_effector}'s Jacobian is ill-conditioned (cond {arm.max_condition:.3g}) "
                f"at t = {arm.max_condition_t:.2f} s: near a singularity"
            )
    for fig in report.gains:
        if fig.unstable:
            out.append(
                f"{fig.owner}'s {fig.loop} is past its per-tick bound at {rate:g} Hz: "
                f"{fig.name} = {fig.value:.3g}, at or beyond {fig.limit:g}; {fig.remedy}"
            )
    for joint in report.joints:
        if joint.min_margin < 0:
            out.append(
                f"{joint.joint} leaves its URDF limits [{joint.lower:.4g}, {joint.upper:.4g}] "
                f"at t = {joint.min_margin_t:.2f} s (by {-joint.min_margin:.4g})"
            )


def format_check(report: CheckReport) -> str:
    """The report as readable tables with units.

    Args:
        report: From :func:`check_scenario`.

    Returns:
        The text.
    """
    robot = report.robot
    followed = (
        f"all {report.samples} samples"
        if report.unreachable_t is None
        else f"up to t = {report.unreachable_t:.3f} s"
    )
    lines = [
        f"robot        {robot.source} ({robot.n} arm joints)",
        f"root joint   {robot.root} ({report.root_note})",
        *load_notes(robot.locked, robot.repairs),
        f"start IK     {report.ik_branch}",
        f"paths        followed kinematically over {report.duration:g} s: {followed}",
    ]
    w = max(len(_vec(v)) for a in report.arms for v in (a.start, a.path_start)) + 2
    e = max(14, *(len(a.end_effector) for a in report.arms))
    lines += [
        "",
        f"{'end effector':<{e}s} {'start [m]':>{w}s} {'path start [m]':>{w}s} {'offset [mm]':>11s}",
    ]
    for arm in report.arms:
        offset = 1e3 * float(np.linalg.norm(np.subtract(arm.start, arm.path_start)))
        lines.append(
            f"{arm.end_effector:<{e}s} {_vec(arm.start):>{w}s} {_vec(arm.path_start):>{w}s} "
            f"{offset:11.2f}"
        )
    lines += [
        "",
        f"{'end effector':<{e}s} {'reach [m]':>9s} {'min margin [m]':>14s} {'at [s]':>7s} "
        f"{'max cond':>9s} {'at [s]':>7s} {'min sigma [m/rad]':>17s}",
    ]
    for arm in report.arms:
        lines.append(
            f"{arm.end_effector:<{e}s} {arm.reach:9.4f} {arm.min_margin:14.4f} "
            f"{arm.min_margin_t:7.2f} {arm.max_condition:9.3g} {arm.max_condition_t:7.2f} "
            f"{arm.min_sigma:17.4g}"
        )
    lines.append("")
    if report.joints:
        j = max(24, *(len(x.joint) for x in report.joints))
        lines.append(
            f"{'joint':<{j}s} {'lower':>9s} {'upper':>9s} {'start':>9s} "
            f"{'min margin':>10s} {'at [s]':>7s}   [rad or m]"
        )
        for x in report.joints:
            lines.append(
                f"{x.joint:<{j}s} {x.lower:9.4f} {x.upper:9.4f} {x.start:9.4f} "
                f"{x.min_margin:10.4f} {x.min_margin_t:7.2f}"
            )
    else:
        lines.append("joint limits: the URDF gives none for the arm joints")
    lines += ["", *_gain_lines(report)]
    lines.append("")
    if report.problems:
        lines += ["problems:", *(f"  - {p}" for p in report.problems)]
    else:
        lines.append("no problems found")
    return "\n".join(lines)


def _gain_lines(report: CheckReport) -> list[str]:
    """The per-tick figures of the gains, one line each, with their bounds."""
    if not report.gains:
        return ["gains: the controller reports no per-tick figures (see dffsm.control.stability)"]
    w = max(len(f.name) for f in report.gains)
    o = max(len(f.owner) for f in report.gains)
    out = [f"{'gains at the control rate':<{w + o + 1}s} {'per tick':>10s} {'bound':>7s}   loop"]
    for fig in report.gains:
        bound = "-" if fig.limit != fig.limit else f"{fig.limit:g}"
        unit = "" if fig.unit == "-" else f" [{fig.unit}]"
        flag = "  UNSTABLE" if fig.unstable else ""
        out.append(
            f"{fig.owner:<{o}s} {fig.name:<{w}s} {fig.value:10.3g} {bound:>7s}   "
            f"{fig.loop}{unit}{flag}"
        )
    return out


def _vec(v: list[float]) -> str:
    return "(" + ", ".join(f"{x:.4f}" for x in v) + ")"
