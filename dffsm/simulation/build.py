"""What a run is made of, from a scenario: the nominal robot, the true plant, the controller.

The controller gets the nominal robot and measurements only; the plant gets
the perturbed robot and torques only (:func:`build`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import registry
from ..control.controllers import Controller
from ..control.factory import make_controller, member_params
from ..model.limits import torque_limits, warn_start_limits
from ..model.robot import FreeFloatingRobot
from ..paths import TaskReference
from ..scenario import Scenario, expand_scales
from .engines.base import PlantBase
from .start import initial_state, initial_velocity, scenario_reference, scenario_robot

__all__ = ["Setup", "approach_reference", "build"]


class Setup(NamedTuple):
    """The parts of a run, as :func:`build` makes them from a scenario."""

    #: The controller's (nominal) robot.
    robot: FreeFloatingRobot
    #: The true plant, with the perturbed robot.
    plant: PlantBase
    #: The controller, not yet reset.
    controller: Controller
    #: The desired paths.
    reference: TaskReference
    #: The start configuration (nq).
    q0: np.ndarray
    #: The plant's start velocity (nv) [m/s, rad/s].
    v0: np.ndarray


def build(
    scenario: Scenario,
) -> Setup:
    """Everything a run needs, from a scenario.

    Returns:
        The :class:`Setup`; the plant is made by the engine ``plant.engine`` names
        (:data:`dffsm.registry.ENGINES`).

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
    engine, options = registry.resolve("engine", pc.engine, scenario.folder)
    # the engine's own parameters (its table, if it declares one), then the plant's settings
    params = {**member_params("engine", pc.engine, engine, scenario), **options}
    if scenario.target is not None:  # a capture: the MuJoCo plant with the target in it
        from .engines.capture import CapturePlant

        scenario.target.check(robot.root == "planar", len(robot.end_effectors))
        engine = CapturePlant
        params = {**params, "target": scenario.target, "capture": scenario.capture}
    plant: PlantBase = engine(
        true_robot,
        scenario.disturbance_model(robot.n),
        substeps=pc.substeps,
        torque_limit=torque_limits(pc.torque_limit, robot, "plant.torque_limit"),
        noise_q=pc.noise_q,
        noise_v=pc.noise_v,
        noise_x=pc.noise_x,
        seed=control.seed,
        **params,
    )
    reference = scenario_reference(scenario, robot)
    if scenario.target is not None:
        reference = approach_reference(scenario, robot, reference)
    controller = make_controller(scenario, robot, reference, 1.0 / control.rate)
    q0, _ = initial_state(robot, scenario, reference)
    warn_start_limits(robot, q0)
    v0 = initial_velocity(true_robot, scenario, q0)
    return Setup(robot, plant, controller, reference, q0, v0)


def approach_reference(
    scenario: Scenario, robot: FreeFloatingRobot, start: TaskReference
) -> TaskReference:
    """A capture's reference: the scenario's paths blended into the target's handles.

    Args:
        scenario: A scenario with a target.
        robot: The nominal robot.
        start: The scenario's own paths (the start).

    Returns:
        The :class:`~dffsm.target.reference.ApproachReference`.
    """
    from ..target.motion import start_state
    from ..target.reference import ApproachReference

    target, capture = scenario.target, scenario.capture
    assert target is not None and capture is not None
    return ApproachReference(
        start.paths, start.orientations, target=target, approach_time=capture.approach_time,
        position_rows=len(robot.pos_rows), start=start_state(target, robot.root == "planar"),
        detumble_time=capture.detumble_time,
    )  # fmt: skip
