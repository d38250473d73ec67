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
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import ShapeError
from ..results import Result
from .figkit import (
    DPI,
    envelope,
    group_label,
    joint_groups,
    joint_names,
    mark_transient,
    new_figure,
    panel_title,
    save_figure,
    title,
)

if TYPE_CHECKING:
    from ..model.robot import FreeFloatingRobot

__all__ = [
    "JHAT_SAMPLES",
    "base_pose",
    "has_jhat_error",
    "has_joint_angles",
    "jhat_error",
    "jhat_error_series",
    "joint_angles",
    "momentum",
    "per_arm",
    "prepare",
]

#: Ticks at which ``||J_hat - J||`` is evaluated (evenly spaced; a model call each).
JHAT_SAMPLES = 500
# the nominal robot :func:`prepare` built, by :func:`_robot_key`
_NOMINAL: dict[str, FreeFloatingRobot] = {}


def _base_dims(result: Result) -> tuple[int, int]:
    """``(nb, nq_base)``: the root's velocity and configuration sizes (3, 4 or 6, 7)."""
    nb = result.v.shape[1] - result.tau.shape[1]
    return nb, (4 if nb == 3 else 7)


def per_arm(
    result: Result, series: np.ndarray, ylabel: str, what: str, path: str | Path, dpi: float = DPI
) -> Path:
    """Plot joint-space series (N, n) over time, one subplot per arm (from the kinematic tree).

    Args:
        result: The run (for the times, the joint names and the arms).
        series: One column per arm joint.
        ylabel: The axis label, with the unit.
        what: The figure's title.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        dpi: Resolution of a PNG [dots per inch].

    Returns:
        The path written.
    """
    joints = joint_names(result)
    groups = joint_groups(result)
    fig = new_figure(figsize=(9, 2.8 * len(groups) + 0.4))
    axes = fig.subplots(len(groups), 1, sharex=True)
    axes = np.atleast_1d(axes)
    for i, (ax, group) in enumerate(zip(axes, groups, strict=True)):
        for j in group:
            ax.plot(*envelope(result.t, series[:, j]), label=joints[j])
        ax.set_ylabel(ylabel)
        panel_title(ax, group_label(result, i))
        ax.grid(True, alpha=0.4)
        if len(group):
            ax.legend(fontsize="small", loc="upper right")
    axes[-1].set_xlabel("t [s]")
    return save_figure(fig, path, title(result, what), dpi)


def has_joint_angles(result: Result) -> bool:
    """Whether every arm joint has one angle column in ``q`` (none is a continuous joint)."""
    return result.q.shape[1] - _base_dims(result)[1] == result.tau.shape[1]


def joint_angles(result: Result, path: str | Path, dpi: float = DPI) -> Path:
    """Plot the arm joint angles over time, one subplot per arm.

    Args:
        result: The run.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        dpi: Resolution of a PNG [dots per inch].

    Returns:
        The path written.

    Raises:
        ShapeError: If an arm joint has more configuration than velocity
            coordinates (a continuous joint's cos/sin pair): there is no one angle column.
    """
    angles = result.q[:, _base_dims(result)[1] :]
    if not has_joint_angles(result):
        raise ShapeError("q's arm columns", (result.tau.shape[1],), angles.shape[1:])
    return per_arm(result, angles, "q [rad]", "joint angles", path, dpi)


def _rpy(quat: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (N, 3) [rad] of unit quaternions ``qx, qy, qz, qw`` (N, 4)."""
    from scipy.spatial.transform import Rotation

    # intrinsic Z-Y-X: R = Rz(yaw) Ry(pitch) Rx(roll), Pinocchio's rpy
    return np.asarray(Rotation.from_quat(quat).as_euler("ZYX"))[:, ::-1]


def base_pose(result: Result, path: str | Path, dpi: float = DPI) -> Path:
    """Plot the base's position and orientation over time.

    A planar root shows ``x, y`` and the yaw; a free-flyer ``x, y, z`` and
    roll, pitch, yaw (intrinsic Z-Y-X, unwrapped).

    Args:
        result: The run.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        dpi: Resolution of a PNG [dots per inch].

    Returns:
        The path written.
    """
    nb, _ = _base_dims(result)
    q, t = result.q, result.t
    axes_p: tuple[str, ...]
    axes_a: tuple[str, ...]
    if nb == 3:
        position, axes_p = q[:, :2], ("x", "y")
        angles, axes_a = np.arctan2(q[:, 3], q[:, 2])[:, None], ("yaw",)
    else:
        position, axes_p = q[:, :3], ("x", "y", "z")
        angles, axes_a = _rpy(q[:, 3:7]), ("roll", "pitch", "yaw")
    angles = np.unwrap(angles, axis=0)
    fig = new_figure(figsize=(9, 6))
    (ax_p, ax_a) = fig.subplots(2, 1, sharex=True)
    for k, name in enumerate(axes_p):
        ax_p.plot(*envelope(t, position[:, k]), color=f"C{k}", label=name)
    for k, name in enumerate(axes_a):
        ax_a.plot(*envelope(t, angles[:, k]), color=f"C{k}", label=name)
    ax_p.set_ylabel("base position [m]")
    ax_a.set_ylabel("base orientation [rad]")
    ax_a.set_xlabel("t [s]")
    for ax in (ax_p, ax_a):
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize="small", loc="upper right")
    return save_figure(fig, path, title(result, "base pose"), dpi)


def momentum(result: Result, path: str | Path, dpi: float = DPI) -> Path:
    """Plot the centroidal momentum over time (world axes, about the CoM): linear and angular.

    It is conserved, so what moves is the integration's drift (docs/math.md 10.1).

    Args:
        result: The run.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        dpi: Resolution of a PNG [dots per inch].

    Returns:
        The path written.
    """
    nb = result.momentum.shape[1]
    t, mom = result.t, result.momentum
    # planar: (p_x, p_y, L_z); free-flyer: (p_x, p_y, p_z, L_x, L_y, L_z)
    n_lin = 2 if nb == 3 else 3
    labels = ("x", "y", "z")
    angular = ("z",) if nb == 3 else labels
    fig = new_figure(figsize=(9, 6))
    (ax_l, ax_a) = fig.subplots(2, 1, sharex=True)
    for k in range(n_lin):
        ax_l.plot(*envelope(t, mom[:, k]), color=f"C{k}", label=f"p_{labels[k]}")
    for k, name in enumerate(angular):
        ax_a.plot(*envelope(t, mom[:, n_lin + k]), color=f"C{k}", label=f"L_{name}")
    ax_l.set_ylabel("linear [kg m/s]")
    ax_a.set_ylabel("angular [kg m^2/s]")
    ax_a.set_xlabel("t [s]")
    for ax in (ax_l, ax_a):
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize="small", loc="upper right")
    name = "centroidal momentum (world axes, about the CoM)"
    return save_figure(fig, path, title(result, name), dpi)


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


def jhat_error(result: Result, path: str | Path, dpi: float = DPI, **robots: Any) -> Path:
    """Plot the kinematic estimate's error ``||J_hat - J||_F`` over time.

    Args:
        result: The run (with ``theta_hat`` and its robot named, see :func:`has_jhat_error`).
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        dpi: Resolution of a PNG [dots per inch].
        **robots: ``nominal`` and ``plant``, passed to :func:`jhat_error_series`.

    Returns:
        The path written.

    Raises:
        ResultError: If the result does not say which robot it is from.
    """
    t, err = jhat_error_series(result, **robots)
    fig = new_figure(figsize=(9, 4))
    ax = fig.subplots()
    ax.plot(t, err, color="k")
    mark_transient(ax, result)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("||J_hat - J||_F [m]")
    ax.grid(True, alpha=0.4)
    panel_title(ax, title(result, "kinematic estimate's error"))
    return save_figure(fig, path, dpi=dpi)
