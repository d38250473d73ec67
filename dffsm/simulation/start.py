"""The start of a run: a scenario's nominal robot, its checked paths and the initial state.

The arms start at rest relative to the base; the base at rest (zero momentum)
or moving as ``[initial] momentum`` or ``base_velocity`` says (docs/math.md
section 10), :func:`initial_velocity`.

Shared by :func:`~dffsm.simulation.runner.build` and ``dffsm check``
(:mod:`dffsm.simulation.preflight`), so both see the same robot and the same start.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from ..model.reduced import ReducedModel
from ..model.robot import FreeFloatingRobot, load_robot
from ..numerics.so3 import task_errors
from ..paths import TaskReference
from ..scenario import Scenario, ScenarioError, check_initial_motion

__all__ = ["initial_state", "initial_velocity", "scenario_reference", "scenario_robot"]


def _resolve(base: Path, path: str) -> str:
    candidate = base / path
    try:
        return str(candidate) if candidate.exists() else path
    except OSError:  # a name too long, ...: load_robot says so about the path as given
        return path


#: The base position of a planar start that gives none [m]: the paper's, whose paths are
#: out of the arms' reach with the base at the origin.
PLANAR_BASE_POSITION = (0.0, 0.5)


def initial_state(
    robot: FreeFloatingRobot, scenario: Scenario, reference: TaskReference
) -> tuple[np.ndarray, np.ndarray]:
    """Configuration at rest with each end effector at its offset path start (IK).

    The base pose is the scenario's; the arm joints come from damped Newton
    steps from ``initial.joint_guess`` on the nominal model.

    Args:
        robot: Nominal robot.
        scenario: The scenario.
        reference: The paths.

    Returns:
        ``(q0, v0)`` with ``v0 = 0`` (zero momentum).

    Raises:
        ScenarioError: If the start is not reachable.
    """
    init = scenario.initial
    nb, n = robot.nb, robot.n
    q = robot.neutral()
    default = PLANAR_BASE_POSITION if robot.root == "planar" else (0.0, 0.0, 0.0)
    pos = np.asarray(init.base_position or default, dtype=float)
    if robot.root == "planar":
        if pos.shape != (2,):
            raise ScenarioError("initial.base_position", "a planar base takes [x, y] [m]")
        q[:2] = pos
        q[2], q[3] = np.cos(init.base_yaw), np.sin(init.base_yaw)
    else:
        if pos.shape != (3,):
            raise ScenarioError("initial.base_position", "a free-flyer base takes [x, y, z] [m]")
        q[:3] = pos
        quat = pin.Quaternion(pin.rpy.rpyToMatrix(*init.base_rpy))
        q[3:7] = quat.coeffs()
    if init.joint_guess:
        if len(init.joint_guess) != n:
            raise ScenarioError(
                "initial.joint_guess", f"has {len(init.joint_guess)} angles, the robot {n} joints"
            )
        q = robot.with_joint_angles(q, init.joint_guess)
    x0 = reference.evaluate(0.0)[0]
    target = x0.copy()
    p = len(robot.pos_rows)
    if init.offsets:
        if len(init.offsets) != len(robot.end_effectors) or any(len(o) != p for o in init.offsets):
            raise ScenarioError(
                "initial.offsets", f"give {len(robot.end_effectors)} offsets of {p} coordinates"
            )
        pt = len(robot.task_rows)  # a pose task's orientation rows take no offset
        for e, o in enumerate(init.offsets):
            target[e * pt : e * pt + p] += np.asarray(o, dtype=float)
    if target.shape != (robot.m,):
        raise ScenarioError(
            "paths", f"the paths give {target.size} coordinates, the task {robot.m}"
        )
    po = len(robot.task_rows) - p
    orientation = {0: "none", 1: "yaw", 3: "log3"}[po]
    red = ReducedModel(robot.model, nb, robot.frame_ids, robot.task_rows, orientation)
    err = np.inf
    for _ in range(500):
        pin.computeJointJacobians(robot.model, red.data, q)
        pin.framesForwardKinematics(robot.model, red.data, q)
        x = red.task_coordinates()
        # target (-) x: the log map on orientation rows; -(x - target) is target - x exactly
        err_vec = -task_errors(x[None], target[None], p, po)[0]
        err = float(np.linalg.norm(err_vec))
        if err < 1e-12:
            break
        Je = np.concatenate(
            [
                pin.getFrameJacobian(robot.model, red.data, f, pin.LOCAL_WORLD_ALIGNED)[
                    list(robot.task_rows)
                ]
                for f in robot.frame_ids
            ]
        )[:, nb:]
        step = Je.T @ np.linalg.solve(Je @ Je.T + 1e-6 * np.eye(robot.m), err_vec)
        norm = np.linalg.norm(step)
        if norm > 0.2:
            step *= 0.2 / norm
        v = np.concatenate([np.zeros(nb), step])
        q = pin.integrate(robot.model, q, v)
    if err > 1e-8:
        raise ScenarioError(
            "initial",
            f"unreachable start: the IK from initial.joint_guess ends {err:.3g} "
            f"{'m' if po == 0 else '(m, rad)'} from the "
            f"targets {np.round(target, 4).tolist()} m (path starts plus offsets) with the base "
            f"at {pos.tolist()} m; move the paths or the base, or change joint_guess",
        )
    return q, np.zeros(robot.nv)


def initial_velocity(
    plant_robot: FreeFloatingRobot, scenario: Scenario, q0: np.ndarray
) -> np.ndarray:
    """The plant's start velocity: arms at rest, the base as ``[initial]`` sets it.

    ``initial.momentum`` is the true plant's world-frame centroidal momentum
    (docs/math.md section 10.1), so the base twist carrying it comes from the
    plant's own (perturbed) model; ``initial.base_velocity`` is the base twist itself.

    Args:
        plant_robot: The true (plant) robot.
        scenario: The scenario.
        q0: The start configuration.

    Returns:
        ``v0`` (nv) [m/s, rad/s]; zeros when neither key is given.

    Raises:
        ScenarioError: If either key has the wrong length for the robot's root.
    """
    init = scenario.initial
    check_initial_motion(init, plant_robot.root)
    v0 = np.zeros(plant_robot.nv)
    if init.momentum:
        h = np.asarray(init.momentum, dtype=float)
        v0 = plant_robot.reduced_dynamics(q0, np.zeros(plant_robot.n), momentum=h).nu
    elif init.base_velocity:
        v0[: plant_robot.nb] = init.base_velocity
    return v0


def scenario_robot(scenario: Scenario) -> FreeFloatingRobot:
    """The nominal robot of a scenario (its path relative to the scenario's folder).

    Raises:
        DffsmError: A subclass naming what is wrong with the robot.
    """
    base = Path(scenario.source).parent if scenario.source else Path(".")
    rc = scenario.robot
    return load_robot(
        _resolve(base, rc.path),
        root=rc.root,
        end_effectors=rc.end_effectors,
        task=rc.task,
        xacro_args=dict(rc.xacro_args) or None,
        locked_joints=rc.locked_joints,
        keep_joints=rc.keep_joints,
        repair_inertia=rc.repair_inertia,
    )


def scenario_reference(scenario: Scenario, robot: FreeFloatingRobot) -> TaskReference:
    """The scenario's paths, checked against the robot's task.

    Args:
        scenario: The scenario.
        robot: Its nominal robot.

    Returns:
        The reference.

    Raises:
        ScenarioError: A path of the wrong dimension (with the root to choose).
    """
    for i, path in enumerate(scenario.paths):
        if path.dim != len(robot.pos_rows):
            raise ScenarioError(
                f"paths[{i}]",
                f"is {path.dim}-D but the task has {len(robot.pos_rows)} coordinates per end "
                f"effector (root {robot.root!r})",
            )
    po = len(robot.task_rows) - len(robot.pos_rows)
    for i, o in enumerate(scenario.orientations):
        if o is not None and o.rows != po:
            want = "a yaw (yaw = ..., start_yaw = ...)" if po == 1 else "rpy or a quaternion"
            raise ScenarioError(
                f"paths[{i}].orientation",
                f"has {o.rows} rows but a {robot.root} root's orientation has {po}: give {want}",
            )
    return TaskReference(scenario.paths, scenario.orientations)
