"""Scenario files: TOML into a validated :class:`Scenario`.

- :mod:`~dffsm.scenario.tables`: the core tables' dataclasses and :class:`Scenario`;
- :mod:`~dffsm.scenario.members`: the selected members' tables, paths and
  disturbance, read through :mod:`dffsm.registry`;
- :mod:`~dffsm.scenario.load`: :func:`load_scenario`, :func:`scenario_from_dict`
  and the checks that span tables.

Reading a scenario imports no numba, Pinocchio or SciPy of its own: only the
registered members it selects are imported, to read their tables.
"""

from ..exceptions import ScenarioError
from .load import (
    JOINT_GUESS_BOUND,
    MOTION_LAYOUTS,
    RK4_STEP_RANGE,
    SCALE_RANGE,
    check_control,
    check_initial_motion,
    check_rk4_step,
    check_scale,
    expand_scales,
    load_scenario,
    scenario_from_dict,
)
from .tables import (
    CORE_TABLES,
    ControlConfig,
    InitialConfig,
    LockedJoints,
    PlantConfig,
    RobotConfig,
    Scale,
    Scenario,
    TorqueLimit,
    plain,
)

__all__ = [
    "CORE_TABLES",
    "JOINT_GUESS_BOUND",
    "MOTION_LAYOUTS",
    "RK4_STEP_RANGE",
    "SCALE_RANGE",
    "ControlConfig",
    "InitialConfig",
    "LockedJoints",
    "PlantConfig",
    "RobotConfig",
    "Scale",
    "Scenario",
    "ScenarioError",
    "TorqueLimit",
    "check_control",
    "check_initial_motion",
    "check_rk4_step",
    "check_scale",
    "expand_scales",
    "load_scenario",
    "plain",
    "scenario_from_dict",
]
