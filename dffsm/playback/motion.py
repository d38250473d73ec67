"""Figures of the robot's motion: base pose, momentum, joint angles, and ``||J_hat - J||``.

Each function draws one figure of a :class:`~dffsm.results.Result` and writes
it at the path given (``.png``, ``.pdf`` or ``.svg``). The base's pose and
the joint angles come from the logged configuration ``q`` (Pinocchio's
layout: a planar root is ``x, y, cos yaw, sin yaw``, a free-flyer
``x, y, z`` and a unit quaternion ``qx, qy, qz, qw``). The kinematic
estimate's error is not logged: :func:`jhat_error` recomputes it at
:data:`JHAT_SAMPLES` ticks from the logged ``q`` and ``theta_hat`` with the
model's own :meth:`~dffsm.FreeFloatingRobot.J_hat` (the controller's nominal
robot) and the plant's Jacobian.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import ShapeError
from ..results import Result
from .figkit import (
    envelope,
    group_label,
    joint_groups,
    joint_names,
    legend,
    mark_transient,
    new_figure,
    panel_title,
    save_figure,
)
from .options import FigureOptions, Run, figure, joint_color, run_color, steady_limits

if TYPE_CHECKING:
    from ..model.robot import FreeFloatingRobot

__all__ = [
    "JHAT_SAMPLES",
    "MOMENTUM_ROUNDOFF",
    "MOMENTUM_SPEED",
    "UNKNOWN_MASS",
    "base_pose",
    "has_jhat_error",
    "has_joint_angles",
    "jhat_error",
    "jhat_error_series",
    "joint_angles",
    "momentum",
    "momentum_tolerance",
    "per_arm",
    "prepare",
    "robot_mass",
]

#: Ticks at which ``||J_hat - J||`` is evaluated (evenly spaced; a model call each).
JHAT_SAMPLES = 500
# the nominal robot :func:`prepare` built, by :func:`_robot_key`
_NOMINAL: dict[str, FreeFloatingRobot] = {}


def _base_dims(result: Result) -> tuple[int, int]:
    """``(nb, nq_base)``: the root's velocity and configuration sizes (3, 4 or 6, 7)."""
    nb = result.v.shape[1] - result.tau.shape[1]
    return nb, (4 if nb == 3 else 7)


def _series(result: Result, field: str) -> np.ndarray:
    """A joint-space series of a result: ``"tau"``, or ``"q"`` (the arm joints' angles)."""
    if field == "q":
        return result.q[:, _base_dims(result)[1] :]
    return np.asarray(getattr(result, field))


def _settled(result: Result) -> float:
    """Where the steady part begins [s]: a tenth of the span (2 digits), at most 2 s in."""
    t = result.t
    if not len(t):
        return 0.0
    return float(t[0] + float(f"{min(2.0, 0.1 * (t[-1] - t[0])):.2g}"))


def _start_reaches_beyond(runs: Sequence[Run], field: str, members: list[int]) -> bool:
    """Whether a panel's start reaches beyond its steady range (it would set the scale)."""
    for run in runs:
        res, start = run.result, _settled(run.result)
        series = _series(res, field)
        for j in members:
            found = steady_limits(res.t, series[:, j], start)
            early = series[res.t < start, j]
            if found is None or not early.size:
                continue
            middle, span = (found[0] + found[1]) / 2, found[1] - found[0]
            if np.nanmax(np.abs(early - middle)) > span:
                return True
    return False


def per_arm(
    runs: Sequence[Run],
    field: str,
    ylabel: str,
    what: str,
    path: str | Path,
    options: FigureOptions,
    steady: bool = False,
) -> Path:
    """Plot a joint-space series over time, a panel per arm (from the kinematic tree).

    One run: a panel per arm, a colour per joint. An overlay: a panel per joint
    (a column per arm), a colour per run. With ``steady``, a start that reaches
    beyond the steady range (a 5 cm offset's first push can be a hundred times the
    steady torque) gets a narrow panel of its own at full scale, left of a main
    panel that shows the rest (:func:`_settled` on) at its own scale.

    Args:
        runs: The runs.
        field: ``"tau"`` or ``"q"`` (:func:`_series`).
        ylabel: The axis label, with the unit.
        what: The figure's title.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.
        steady: Split off the start where it sets the scale.

    Returns:
        The path written.
    """
    first = runs[0].result
    joints, groups = joint_names(first), joint_groups(first)
    overlay = len(runs) > 1
    panels = [[[j] for j in g] for g in groups] if overlay else [[list(g)] for g in groups]
    split = steady and any(_start_reaches_beyond(runs, field, m) for g in panels for m in g)
    rows = max(len(g) for g in panels)
    cols = len(groups) if overlay else 1
    size = (4.5 * cols, 1.3 * rows + 0.9) if overlay else (9, 2.8 * len(groups) + 0.4)
    fig = new_figure(figsize=options.figsize(*size))
    ratios = (1, 4) * cols if split else (1,) * cols
    gs = fig.add_gridspec(rows if overlay else len(groups), len(ratios), width_ratios=ratios)
    start = _settled(first)
    for g, arm in enumerate(panels):
        for p, members in enumerate(arm):
            r, c = (p, g) if overlay else (g, 0)
            main = fig.add_subplot(gs[r, 2 * c + 1 if split else c])
            shown = [main]
            if split:
                early = fig.add_subplot(gs[r, 2 * c])
                _draw_joints(early, runs, field, members, joints, (None, start))
                panel_title(early, f"start, to {start - first.t[0]:g} s", fontsize="small")
                early.set_ylabel(ylabel)
                shown.append(early)
            _draw_joints(main, runs, field, members, joints, (start if split else None, None))
            main.set_ylabel("" if split else ylabel)
            if overlay:
                panel_title(main, joints[members[0]], fontsize="small")
            else:
                panel_title(main, group_label(first, g))
            if not overlay or (g == 0 and p == 0):
                legend(main, fontsize="small", loc="upper right", ncol=1 + len(members) // 5)
            last = p == len(arm) - 1 if overlay else g == len(panels) - 1
            for ax in shown:
                ax.grid(True, alpha=0.4)
                ax.tick_params(labelbottom=last)
                if last:
                    ax.set_xlabel("t [s]")
    return save_figure(fig, path, options.title(first, what), options.dpi)


def _draw_joints(
    ax: Any,
    runs: Sequence[Run],
    field: str,
    members: list[int],
    joints: list[str],
    span: tuple[float | None, float | None],
) -> None:
    """One panel's curves, over ``span`` [s] (None: the run's own start or end)."""
    for k, run in enumerate(runs):
        res = run.result
        keep = np.ones(len(res.t), dtype=bool)
        if span[0] is not None:
            keep &= res.t >= span[0]
        if span[1] is not None:
            keep &= res.t <= span[1]
        t, series = res.t[keep], _series(res, field)[keep]
        for c, j in enumerate(members):
            color = joint_color(c) if len(runs) == 1 else run_color(k)
            label = joints[j] if len(runs) == 1 else run.label
            ax.plot(*envelope(t, series[:, j]), color=color, label=label)
    t = runs[0].result.t
    if len(t):
        ax.set_xlim(t[0] if span[0] is None else span[0], t[-1] if span[1] is None else span[1])


def has_joint_angles(result: Result) -> bool:
    """Whether every arm joint has one angle column in ``q`` (none is a continuous joint)."""
    return result.q.shape[1] - _base_dims(result)[1] == result.tau.shape[1]


@figure
def joint_angles(runs: Sequence[Run], path: str | Path, options: FigureOptions) -> Path:
    """Plot the arm joint angles over time, one panel per arm (an overlay: per joint).

    Args:
        runs: The runs.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.

    Returns:
        The path written.

    Raises:
        ShapeError: If an arm joint has more configuration than velocity
            coordinates (a continuous joint's cos/sin pair): there is no one angle column.
    """
    first = runs[0].result
    if not has_joint_angles(first):
        angles = first.q[:, _base_dims(first)[1] :]
        raise ShapeError("q's arm columns", (first.tau.shape[1],), angles.shape[1:])
    return per_arm(runs, "q", "q [rad]", "joint angles", path, options)


def _rpy(quat: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (N, 3) [rad] of unit quaternions ``qx, qy, qz, qw`` (N, 4)."""
    from scipy.spatial.transform import Rotation

    # intrinsic Z-Y-X: R = Rz(yaw) Ry(pitch) Rx(roll), Pinocchio's rpy
    return np.asarray(Rotation.from_quat(quat).as_euler("ZYX"))[:, ::-1]


def _pose(result: Result) -> tuple[np.ndarray, tuple[str, ...], np.ndarray, tuple[str, ...]]:
    """The base's position and (unwrapped) angles, and their names."""
    nb, _ = _base_dims(result)
    q = result.q
    names_p: tuple[str, ...]
    names_a: tuple[str, ...]
    if nb == 3:
        position, angles = q[:, :2], np.arctan2(q[:, 3], q[:, 2])[:, None]
        names_p, names_a = ("x", "y"), ("yaw",)
    else:
        position, angles = q[:, :3], _rpy(q[:, 3:7])
        names_p, names_a = ("x", "y", "z"), ("roll", "pitch", "yaw")
    return position, names_p, np.unwrap(angles, axis=0), names_a


#: Line styles of a vector's components in an overlay, where colour is the run's.
_COMPONENT_STYLES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (1, 3)))


def _components(
    ax: Any, runs: Sequence[Run], k: int, t: np.ndarray, series: np.ndarray, names: Sequence[str]
) -> None:
    """A vector's components over time: a colour each, or in an overlay the run's colour."""
    for c, name in enumerate(names):
        if len(runs) == 1:
            ax.plot(*envelope(t, series[:, c]), color=f"C{c}", label=name)
        else:
            label = f"{runs[k].label}: {name}"
            ax.plot(*envelope(t, series[:, c]), _COMPONENT_STYLES[c % 6], color=run_color(k),
                    label=label)  # fmt: skip


@figure
def base_pose(runs: Sequence[Run], path: str | Path, options: FigureOptions) -> Path:
    """Plot the base's position and orientation over time.

    A planar root shows ``x, y`` and the yaw; a free-flyer ``x, y, z`` and
    roll, pitch, yaw (intrinsic Z-Y-X, unwrapped).

    Args:
        runs: The runs.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.

    Returns:
        The path written.
    """
    fig = new_figure(figsize=options.figsize(9, 6))
    (ax_p, ax_a) = fig.subplots(2, 1, sharex=True)
    for k, run in enumerate(runs):
        position, names_p, angles, names_a = _pose(run.result)
        _components(ax_p, runs, k, run.result.t, position, names_p)
        _components(ax_a, runs, k, run.result.t, angles, names_a)
    ax_p.set_ylabel("base position [m]")
    ax_a.set_ylabel("base orientation [rad]")
    ax_a.set_xlabel("t [s]")
    for ax in (ax_p, ax_a):
        ax.grid(True, alpha=0.4)
        legend(ax, fontsize="small", loc="upper right", ncol=1 + (len(runs) > 1))
    return save_figure(fig, path, options.title(runs[0].result, "base pose"), options.dpi)


#: A momentum change below this share of the momentum's size is round-off [-]: a
#: conserved momentum's integration drifts by 1e-16 of it per step (Baxter's 3 s: 8e-11
#: kg m/s of a 151 kg robot at rest), far below any change a controller makes.
MOMENTUM_ROUNDOFF = 1e-9
#: The speed that sets a momentum's size when it is near zero [m/s]: the whole robot at
#: a millimetre a second (the angular part: at its reach), the least motion worth drawing.
MOMENTUM_SPEED = 1e-3
#: The mass taken for a result whose robot cannot be rebuilt (it names none) [kg].
UNKNOWN_MASS = 1.0
# the robots' masses robot_mass found, by _robot_key
_MASSES: dict[str, float] = {}


def robot_mass(result: Result) -> float:
    """The plant's total mass [kg]: its robot rebuilt (once a process), or :data:`UNKNOWN_MASS`.

    Args:
        result: The run.

    Returns:
        The mass, with the plant's mass scales.
    """
    from ..exceptions import DffsmError
    from .robot import nominal_robot, plant_of

    scenario = result.info.get("scenario")
    key = _robot_key(scenario)
    if not key:
        return UNKNOWN_MASS
    if key not in _MASSES:
        try:
            with warnings.catch_warnings():  # a changed robot file: jhat_error says it
                warnings.simplefilter("ignore")
                nominal = _NOMINAL.get(key) or nominal_robot(scenario, result)
                _MASSES[key] = plant_of(scenario, nominal).total_mass
        except DffsmError:
            _MASSES[key] = UNKNOWN_MASS
    return _MASSES[key]


def _reach(result: Result) -> float:
    """The end effectors' furthest distance from the base [m] (at least 0.1 m)."""
    nb, _ = _base_dims(result)
    k = min(2 if nb == 3 else 3, result.ee_dim)
    base = result.q[:, :k]
    far = [np.linalg.norm(result.x[:, i * result.ee_dim : i * result.ee_dim + k] - base, axis=1)
           for i in range(result.n_ee)]  # fmt: skip
    found = float(np.nanmax(far)) if far and np.isfinite(far).any() else 1.0
    return max(found, 0.1)


def momentum_tolerance(result: Result) -> tuple[float, float]:
    """The round-off of a run's linear and angular momentum [kg m/s, kg m^2/s].

    :data:`MOMENTUM_ROUNDOFF` of each part's size: the largest of its start value's
    norm and the robot's mass at :data:`MOMENTUM_SPEED` (for the angular part, at the
    end effectors' reach from the base).

    Args:
        result: The run.

    Returns:
        ``(linear, angular)`` tolerances.
    """
    mom = result.momentum
    n_lin = 2 if mom.shape[1] == 3 else 3
    start = mom[0] if len(mom) else np.zeros(mom.shape[1])
    least = robot_mass(result) * MOMENTUM_SPEED
    linear = max(float(np.linalg.norm(start[:n_lin])), least)
    angular = max(float(np.linalg.norm(start[n_lin:])), least * _reach(result))
    return MOMENTUM_ROUNDOFF * linear, MOMENTUM_ROUNDOFF * angular


@figure
def momentum(runs: Sequence[Run], path: str | Path, options: FigureOptions) -> Path:
    """Plot the centroidal momentum's change from its start (world axes, about the CoM).

    It is conserved, so what moves is the integration's drift (docs/math.md 10.1); the
    start value of each component is in the legend. A part (linear, angular) whose
    change stays within its round-off (:func:`momentum_tolerance`) in every run is
    drawn as the flat line it is, the largest change and the tolerance written in its
    panel: autoscaled, round-off would fill the panel and read as a step at the start.
    A larger change is drawn to scale, on an axis no smaller than the tolerance.

    Args:
        runs: The runs.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.

    Returns:
        The path written.
    """
    fig = new_figure(figsize=options.figsize(9, 6))
    (ax_l, ax_a) = fig.subplots(2, 1, sharex=True)
    changes: list[list[np.ndarray]] = [[], []]
    tolerances: list[list[float]] = [[], []]
    for run in runs:
        mom = run.result.momentum
        n_lin = 2 if mom.shape[1] == 3 else 3  # planar: (p_x, p_y, L_z); else 3 + 3
        change = mom - mom[0] if len(mom) else mom
        for side, part in enumerate((change[:, :n_lin], change[:, n_lin:])):
            changes[side].append(part)
            tolerances[side].append(momentum_tolerance(run.result)[side])
    units = ("kg m/s", "kg m^2/s")
    for side, ax in enumerate((ax_l, ax_a)):
        sizes = [_largest(part) for part in changes[side]]
        # every run within its own round-off: flat, and said so; else all to scale
        flat = all(size <= tol for size, tol in zip(sizes, tolerances[side], strict=True))
        for k, run in enumerate(runs):
            mom, part = run.result.momentum, changes[side][k]
            if not len(run.result.t):
                continue
            n_lin = 2 if mom.shape[1] == 3 else 3
            names = [f"p_{a}" for a in "xyz"[:n_lin]] if side == 0 else (
                ["L_z"] if n_lin == 2 else [f"L_{a}" for a in "xyz"])  # fmt: skip
            first = mom[0, :n_lin] if side == 0 else mom[0, n_lin:]
            # a start within round-off of zero is zero (not -2.776e-17)
            tol = tolerances[side][k]
            labels = [f"{n} (start {v if abs(v) > tol else 0.0:.4g})"
                      for n, v in zip(names, first, strict=True)]  # fmt: skip
            _components(ax, runs, k, run.result.t, np.zeros_like(part) if flat else part, labels)
        band = max(tolerances[side], default=0.0)
        largest = max(sizes, default=0.0)
        half = band if flat else max(1.1 * largest, band)
        ax.set_ylim(-half, half)
        ax.ticklabel_format(axis="y", useOffset=False)
        if flat:
            ax.text(0.01, 0.04, f"constant to round-off:\nlargest change {largest:.2g} "
                    f"{units[side]}, tolerance {band:.2g}", transform=ax.transAxes,
                    fontsize="small", color="0.3")  # fmt: skip
        ax.grid(True, alpha=0.4)
        legend(ax, fontsize="small", loc="upper right", ncol=1 + (len(runs) > 1))
    ax_l.set_ylabel("p - p(0) [kg m/s]")
    ax_a.set_ylabel("L - L(0) [kg m^2/s]")
    ax_a.set_xlabel("t [s]")
    name = "centroidal momentum, change from the start (world axes, about the CoM)"
    return save_figure(fig, path, options.title(runs[0].result, name), options.dpi)


def _largest(part: np.ndarray) -> float:
    """The largest finite magnitude of a series (0 for none)."""
    finite = np.abs(part[np.isfinite(part)])
    return float(finite.max()) if finite.size else 0.0


def has_jhat_error(result: Result) -> bool:
    """Whether :func:`jhat_error` can be drawn: an estimated ``theta_k`` and a named robot."""
    scenario = result.info.get("scenario")
    return (
        "theta_hat" in result.outputs
        and result.theta_hat.shape[1] > 0
        and isinstance(scenario, Mapping)
        and isinstance(scenario.get("robot"), Mapping)
    )


def _robot_key(scenario: object) -> str:
    """What fixes the nominal robot of a scenario, as text."""
    if not isinstance(scenario, Mapping):
        return ""
    return json.dumps([scenario.get("robot"), scenario.get("source")], sort_keys=True, default=str)


def prepare(scenario: object) -> FreeFloatingRobot:
    """Build (once a process) a scenario's nominal robot, and load its ``J_hat`` kernels.

    The figure process calls it while the loop runs, so that :func:`jhat_error`
    does not wait for it, nor for the first calls of the model.

    Args:
        scenario: A resolved scenario (``Scenario.to_dict()``, a result's
            ``info["scenario"]``).

    Returns:
        The nominal robot.

    Raises:
        ResultError: If the scenario does not name a loadable robot.
    """
    from .robot import nominal_robot, plant_of

    key = _robot_key(scenario)
    if key not in _NOMINAL:
        robot = nominal_robot(scenario)
        # the first calls import what J_hat and the plant's Jacobian need (LAPACK: 0.2 s)
        robot.J_hat(robot.neutral(), robot.kinematic_parameters())
        plant = plant_of(scenario, robot)
        plant.reduced_dynamics(plant.neutral(), np.zeros(plant.n))
        _NOMINAL.clear()  # one robot at a time is all a process draws
        _NOMINAL[key] = robot
    return _NOMINAL[key]


def jhat_error_series(
    result: Result,
    nominal: FreeFloatingRobot | None = None,
    plant: FreeFloatingRobot | None = None,
    samples: int = JHAT_SAMPLES,
    ticks: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``||J_hat(q, theta_hat) - J(q)||_F`` at evenly spaced ticks (or the ones given).

    Args:
        result: The run.
        nominal: The controller's robot, whose ``J_hat`` is evaluated (default:
            rebuilt from the result, by :func:`prepare`).
        plant: The plant, whose Jacobian is the truth (default: ``nominal``
            with the scenario's plant scales).
        samples: Ticks to evaluate at (all of them if there are fewer).
        ticks: The indices of the ticks instead, increasing.

    Returns:
        ``(t, error)``: the tick times [s] and the Frobenius norms [m] (the
        Jacobian maps rad/s to m/s).

    Raises:
        ResultError: If the result does not say which robot it is from.
        RobotMismatchError: If its arrays do not fit that robot.
    """
    from .robot import plant_robot

    nominal = nominal if nominal is not None else prepare(result.info.get("scenario"))
    plant = plant if plant is not None else plant_robot(result, nominal)
    idx = (
        np.unique(np.linspace(0, len(result.t) - 1, min(samples, len(result.t))).astype(int))
        if ticks is None
        else np.asarray(ticks, dtype=int)
    )
    zero = np.zeros(plant.n)
    err = np.empty(len(idx))
    for i, k in enumerate(idx):
        q = result.q[k]
        diff = nominal.J_hat(q, result.theta_hat[k]) - plant.reduced_dynamics(q, zero).J
        err[i] = np.linalg.norm(diff)
    return result.t[idx], err


@figure
def jhat_error(
    runs: Sequence[Run], path: str | Path, options: FigureOptions, **robots: Any
) -> Path:
    """Plot the kinematic estimate's error ``||J_hat - J||_F`` over time.

    Args:
        runs: The runs (each with ``theta_hat`` and its robot named, see
            :func:`has_jhat_error`).
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.
        **robots: ``nominal`` and ``plant``, passed to :func:`jhat_error_series`.

    Returns:
        The path written.

    Raises:
        ResultError: If a result does not say which robot it is from.
    """
    fig = new_figure(figsize=options.figsize(9, 4))
    ax = fig.subplots()
    for k, run in enumerate(runs):
        t, err = jhat_error_series(run.result, **robots)
        color = "k" if len(runs) == 1 else run_color(k)
        ax.plot(t, err, color=color, label=None if len(runs) == 1 else run.label)
    mark_transient(ax, runs[0].result)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("||J_hat - J||_F [m]")
    ax.grid(True, alpha=0.4)
    if len(runs) > 1:
        legend(ax, fontsize="small")
    title = options.title(runs[0].result, "kinematic estimate's error")
    return save_figure(fig, path, title, options.dpi)
