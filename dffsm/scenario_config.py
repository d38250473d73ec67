"""The scenario's tables as frozen dataclasses, and the reading of a table into one.

:mod:`dffsm.scenario` reads a scenario file into these and checks what spans
tables; here is each table's own shape (its keys, their types and defaults, the
meaning of each in its ``Attributes:``, which ``python -m dffsm.scenario_keys``
turns into docs/scenario-keys.md) and :class:`Scenario`, the validated whole.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, cast

from . import disturbances, registry
from . import paths as path_types
from .control.controllers.adsc import AdscGains
from .control.controllers.ct_pd import ComputedTorqueGains
from .control.observers.smdo import SmdoGains
from .exceptions import ScenarioError
from .params import build_table, freeze, is_finite_number

__all__ = [
    "CONTROLLERS",
    "DISTURBANCES",
    "ENGINES",
    "PATHS",
    "PARAM_TABLES",
    "TOP_LEVEL",
    "ControlConfig",
    "InitialConfig",
    "LockedJoints",
    "PlantConfig",
    "RobotConfig",
    "Scale",
    "Scenario",
    "ScenarioError",
    "TorqueLimit",
    "build_table",
    "freeze",
    "is_finite_number",
]

#: Controller names and what they switch on (read from :mod:`dffsm.registry`).
CONTROLLERS = {name: entry.summary for name, entry in registry.CONTROLLERS.items()}

#: Simulation engines of the true plant (``[plant] engine``).
ENGINES = ("pinocchio", "mujoco")

PATHS: dict[str, type] = {
    "circle": path_types.CirclePath,
    "constant": path_types.ConstantPath,
    "sinusoid": path_types.SinusoidPath,
    "line": path_types.LinePath,
    "minimum-jerk": path_types.MinimumJerkPath,
}
DISTURBANCES: dict[str, type | None] = {
    "none": None,
    "constant": disturbances.ConstantDisturbance,
    "sinusoid": disturbances.SinusoidalDisturbance,
    "band-limited": disturbances.BandLimitedDisturbance,
}


Scale = float | Mapping[str, float]
#: ``[robot] locked_joints``: joint names (locked at 0) or a table of names to values.
LockedJoints = tuple[str, ...] | Mapping[str, float]
#: ``[plant] torque_limit``: one number, one per arm joint, or ``"urdf"``.
TorqueLimit = float | tuple[float, ...] | str


@dataclass(frozen=True)
class RobotConfig:
    """Which robot the controller models.

    Attributes:
        path: URDF/xacro file (relative to the scenario file) or a shipped name.
        root: ``"planar"`` or ``"free-flyer"`` (default: the robot's own, planar for
            a file); planar is refused on a robot whose arm joints leave the base's plane.
        end_effectors: End-effector frames, in task order.
        xacro_args: xacro arguments.
        locked_joints: Arm joints to freeze (e.g. gripper fingers): a list of names,
            locked at 0, or a table of names to values [rad or m].
        task: ``"position"`` only: the pose task is model-only (``load_robot(task="pose")``),
            scenarios track position paths.
    """

    path: str = "paper"
    root: str | None = None
    end_effectors: tuple[str, ...] = ("a_ee", "b_ee")
    xacro_args: Mapping[str, Any] = field(default_factory=dict)
    locked_joints: LockedJoints = ()
    task: str = "position"


@dataclass(frozen=True)
class PlantConfig:
    """The true plant: scale factors against the nominal robot and the simulator.

    Scales are a number for every body or a table from body names (shell-style
    patterns allowed, e.g. ``"a_*"``) to factors.

    Attributes:
        mass_scale: Mass factors.
        inertia_scale: Rotational inertia factors.
        length_scale: Geometry factors.
        substeps: RK4 steps per control period.
        torque_limit: Saturation [N m]: one number for every joint, a list with one per
            arm joint (0: that joint unlimited), or ``"urdf"`` for the URDF's effort
            limits; 0 for none.
        noise_q: Joint-angle noise std [rad].
        noise_v: Rate noise std [rad/s].
        noise_x: End-effector position noise std [m].
        engine: Dynamics of the true plant, one of :data:`ENGINES`: ``"pinocchio"``
            (``aba``, :class:`~dffsm.simulation.engines.pinocchio.Plant`) or ``"mujoco"``
            (MuJoCo on the exported MJCF, :class:`~dffsm.simulation.engines.mujoco.MujocoPlant`, for
            independent validation; needs ``pip install 'dffsm[mujoco]'``).
    """

    mass_scale: Scale = 1.0
    inertia_scale: Scale = 1.0
    length_scale: Scale = 1.0
    substeps: int = 1
    torque_limit: TorqueLimit = 0.0
    noise_q: float = 0.0
    noise_v: float = 0.0
    noise_x: float = 0.0
    engine: str = "pinocchio"


@dataclass(frozen=True)
class InitialConfig:
    """The start: base pose, each end effector offset from its path's start, and the motion.

    The arms start at rest relative to the base. By default the base does too
    (zero momentum); ``momentum`` or ``base_velocity`` (not both) set the base
    moving (:data:`MOTION_LAYOUTS`).

    Attributes:
        base_position: Base position in the inertial frame [m] (2 planar, 3 spatial).
        base_yaw: Base yaw [rad] (planar).
        base_rpy: Base roll, pitch, yaw [rad] (free-flyer).
        joint_guess: Initial guess of the arm joint angles for the IK [rad]
            (selects the branch, e.g. elbow-out).
        offsets: Offset of each end effector from its path's start point [m].
        momentum: World-frame centroidal momentum of the start, about the system
            CoM, linear first: planar ``[p_x, p_y, L_z]``, free-flyer
            ``[p_x, p_y, p_z, L_x, L_y, L_z]`` [kg m/s, kg m^2/s]; empty: zero.
        base_velocity: Base twist of the start in the base frame (Pinocchio's root
            velocity): planar ``[v_x, v_y, omega_z]``, free-flyer
            ``[v_x, v_y, v_z, omega_x, omega_y, omega_z]`` [m/s, rad/s]; empty: at rest.
    """

    base_position: tuple[float, ...] = (0.0, 0.5)
    base_yaw: float = 0.0
    base_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    joint_guess: tuple[float, ...] = ()
    offsets: tuple[tuple[float, ...], ...] = ()
    momentum: tuple[float, ...] = ()
    base_velocity: tuple[float, ...] = ()


@dataclass(frozen=True)
class ControlConfig:
    """Controller choice, rate and the initial kinematic estimate.

    Attributes:
        controller: A name of :data:`dffsm.registry.CONTROLLERS`, or a
            plug-in ``"path/to/file.py:Class"`` (relative to the scenario file) or
            ``"package.module:Class"``, made with ``[controller_params]``.
        observer: The disturbance observer: ``""`` for the controller's own
            choice, ``"none"``, a name of :data:`dffsm.registry.OBSERVERS`,
            or a plug-in spec, made with ``[observer_params]``.
        rate: Control rate [Hz].
        duration: Run length [s].
        transient: Time after which "after transient" metrics count [s].
        seed: Seed (measurement noise, random disturbances).
        estimate_length_scale: Length factors of the model that gives
            ``theta_hat(0)`` (the kinematic uncertainty), as plant scales.
        log_every: Log every this many control ticks (1: every tick); a long
            run's memory and ``result.npz`` shrink by this factor.
        momentum_tolerance: Largest drift of the base-conjugate momentum from
            its start [kg m/s, kg m^2/s] (per component) before the run stops
            as failing its self-check.
        singular_value_limit: An arm whose position Jacobian's smallest singular
            value falls below this [m/rad] is reported near a singularity (0: no notice).
    """

    controller: str = "adsc-smdo"
    observer: str = ""
    rate: float = 1000.0
    duration: float = 60.0
    transient: float = 20.0
    seed: int = 0
    estimate_length_scale: Scale = 1.0
    log_every: int = 1
    momentum_tolerance: float = 1e-6
    singular_value_limit: float = 1e-3


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario.

    Attributes:
        name: Scenario name.
        robot: Robot model.
        plant: True plant.
        initial: Start.
        paths: One path per end effector.
        disturbance: Joint disturbance table (``type`` plus its fields), resolved later.
        control: Controller choice, rate, run length.
        adsc: ADSC gains.
        observer: SMDO gains (``c_0 = 0`` means: compute from the model).
        ct_pd: Computed-torque gains.
        controller_params: Keyword parameters of a plug-in controller.
        observer_params: Keyword parameters of a plug-in observer.
        adaptive_law_params: Keyword parameters of the adaptive law (e.g. ``bound``).
        source: The file it came from (paths in it are relative to its folder).
    """

    name: str
    robot: RobotConfig
    plant: PlantConfig
    initial: InitialConfig
    paths: tuple[path_types.Path, ...]
    disturbance: Mapping[str, Any]
    control: ControlConfig
    adsc: AdscGains
    observer: SmdoGains
    ct_pd: ComputedTorqueGains
    controller_params: Mapping[str, Any] = field(default_factory=dict)
    observer_params: Mapping[str, Any] = field(default_factory=dict)
    adaptive_law_params: Mapping[str, Any] = field(default_factory=dict)
    source: str = ""

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)

    def with_control(self, **changes: Any) -> Scenario:
        """A copy with control fields changed (``controller``, ``duration``, ``seed``...).

        Raises:
            ScenarioError: If a changed value is out of its range (as in a file).
        """
        from .scenario import check_control  # the checks live with the loading

        control = dataclasses.replace(self.control, **changes)
        check_control(control)
        return dataclasses.replace(self, control=control)

    def to_dict(self) -> dict[str, Any]:
        """The fully resolved scenario as plain data (for ``summary.json``)."""
        out: dict[str, Any] = {"name": self.name, "source": self.source}
        for key in ("robot", "plant", "initial", "control", "adsc", "observer", "ct_pd"):
            out[key] = _plain(dataclasses.asdict(getattr(self, key)))
        for key in PARAM_TABLES:
            if getattr(self, key):
                out[key] = _plain(dict(getattr(self, key)))
        out["paths"] = [
            {"type": _path_type(p), **_plain(dataclasses.asdict(cast(Any, p)))} for p in self.paths
        ]
        out["disturbance"] = _plain(dict(self.disturbance))
        return out

    def disturbance_model(self, n: int) -> disturbances.Disturbance | None:
        """Build the disturbance for ``n`` joints.

        Args:
            n: Number of joints.

        Returns:
            The disturbance, or None.

        Raises:
            ScenarioError: If its size does not match ``n``.
        """
        table = dict(self.disturbance)
        kind = table.pop("type", "none")
        cls = DISTURBANCES[kind]
        if cls is None:
            return None
        if cls is disturbances.BandLimitedDisturbance:
            table.setdefault("n", n)
            table.setdefault("seed", self.control.seed)
        dist = build_table(cls, table, "disturbance")
        size = len(dist.evaluate(0.0))
        if size != n:
            raise ScenarioError(
                "disturbance", f"gives {size} joint torques but the robot has {n} joints"
            )
        return dist


def _path_type(p: path_types.Path) -> str:
    return next(k for k, v in PATHS.items() if isinstance(p, v))


def _plain(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


#: The free-form tables of plug-in parameters.
PARAM_TABLES = ("controller_params", "observer_params", "adaptive_law_params")

TOP_LEVEL = (
    "name",
    "robot",
    "plant",
    "initial",
    "paths",
    "disturbance",
    "control",
    "adsc",
    "observer",
    "ct_pd",
    *PARAM_TABLES,
)
