"""Scenario files: TOML into frozen, validated dataclasses.

A scenario names the robot, the true plant's deviation from it, the start,
the paths, the disturbance, the controller and observer gains and the run
length. Every table accepts only its own keys; an unknown key is reported with
the valid ones, a bad value with the rule it breaks. See ``sims/paper.toml``.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

from . import references as refs
from .control import registry
from .control.controllers.adsc import AdscGains
from .control.controllers.ct_pd import ComputedTorqueGains
from .control.observers.smdo import SmdoGains
from .exceptions import DffsmError, InvalidOptionError, InvalidParameterError
from .toml_files import TomlError, read_toml

__all__ = [
    "CONTROLLERS",
    "ENGINES",
    "ControlConfig",
    "InitialConfig",
    "PlantConfig",
    "RobotConfig",
    "Scenario",
    "MOTION_LAYOUTS",
    "ScenarioError",
    "check_control",
    "check_initial_motion",
    "check_scale",
    "load_scenario",
    "scenario_from_dict",
]

#: Controller names and what they switch on (read from :mod:`dffsm.control.registry`).
CONTROLLERS = {name: entry.summary for name, entry in registry.CONTROLLERS.items()}

#: Simulation engines of the true plant (``[plant] engine``).
ENGINES = ("pinocchio", "mujoco")

PATHS: dict[str, type] = {
    "circle": refs.CirclePath,
    "constant": refs.ConstantPath,
    "sinusoid": refs.SinusoidPath,
    "line": refs.LinePath,
    "minimum-jerk": refs.MinimumJerkPath,
}
DISTURBANCES: dict[str, type | None] = {
    "none": None,
    "constant": refs.ConstantDisturbance,
    "sinusoid": refs.SinusoidalDisturbance,
    "band-limited": refs.BandLimitedDisturbance,
}


class ScenarioError(DffsmError):
    """A scenario file or table that is not valid.

    Attributes:
        where: The table or key at fault (e.g. ``"observer.lambda_9"``).
    """

    def __init__(self, where: str, message: str) -> None:
        """Prefix the message with the place."""
        super().__init__(f"{where}: {message}")
        self.where = where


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
            (``aba``, :class:`~dffsm.simulation.plant.Plant`) or ``"mujoco"`` (MuJoCo on the
            exported MJCF, :class:`~dffsm.simulation.mujoco_plant.MujocoPlant`, for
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


#: ``[initial]`` motion key -> root -> its layout, for messages.
MOTION_LAYOUTS = {
    "momentum": {
        "planar": "3 entries [p_x, p_y, L_z] (kg m/s, kg m^2/s; world axes, about the system CoM)",
        "free-flyer": "6 entries [p_x, p_y, p_z, L_x, L_y, L_z] (kg m/s, kg m^2/s; world axes, "
        "about the system CoM)",
    },
    "base_velocity": {
        "planar": "3 entries [v_x, v_y, omega_z] (m/s, rad/s; base frame)",
        "free-flyer": "6 entries [v_x, v_y, v_z, omega_x, omega_y, omega_z] (m/s, rad/s; "
        "base frame)",
    },
}


def check_initial_motion(table: Any, root: str | None) -> None:
    """Refuse an ``[initial]`` momentum or base velocity of the wrong layout.

    Args:
        table: The ``[initial]`` table as given (or an :class:`InitialConfig`).
        root: ``"planar"``, ``"free-flyer"``, or None (the robot's own, not known
            yet: the length is then checked when the robot is loaded).

    Raises:
        ScenarioError: For both keys at once, a value that is not a list of
            finite numbers, or one of the wrong length for the root; the message
            names the key and the layout expected.
    """
    if isinstance(table, InitialConfig):
        table = {k: getattr(table, k) for k in MOTION_LAYOUTS if getattr(table, k)}
    if not isinstance(table, Mapping):
        return
    given = [k for k in MOTION_LAYOUTS if k in table and table[k] not in ((), [])]

    def layout(key: str) -> str:
        layouts = MOTION_LAYOUTS[key]
        if root in layouts:
            return layouts[root]
        return " or ".join(f"{r}: {text}" for r, text in layouts.items())

    if len(given) == 2:
        raise ScenarioError(
            "initial",
            "momentum and base_velocity are both given; give one (the other follows from it): "
            f"momentum, {layout('momentum')}; or base_velocity, {layout('base_velocity')}",
        )
    for key in given:
        value, expected = table[key], layout(key)
        if not isinstance(value, (list, tuple)) or not all(_is_number(x) for x in value):
            raise ScenarioError(
                f"initial.{key}", f"{value!r} must be a list of finite numbers, {expected}"
            )
        if root in MOTION_LAYOUTS[key] and len(value) != (3 if root == "planar" else 6):
            raise ScenarioError(
                f"initial.{key}",
                f"{list(value)} has {len(value)} entries; a {root} root takes {expected}",
            )


@dataclass(frozen=True)
class ControlConfig:
    """Controller choice, rate and the initial kinematic estimate.

    Attributes:
        controller: A name of :data:`dffsm.control.registry.CONTROLLERS`, or a
            plug-in ``"path/to/file.py:Class"`` (relative to the scenario file) or
            ``"package.module:Class"``, made with ``[controller_params]``.
        observer: The disturbance observer: ``""`` for the controller's own
            choice, ``"none"``, a name of :data:`dffsm.control.registry.OBSERVERS`,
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
    paths: tuple[refs.Path, ...]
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
        """A copy with control fields changed (``controller``, ``duration``, ``seed``...)."""
        return dataclasses.replace(self, control=dataclasses.replace(self.control, **changes))

    def to_dict(self) -> dict[str, Any]:
        """The fully resolved scenario as plain data (for ``summary.json``)."""
        out: dict[str, Any] = {"name": self.name, "source": self.source}
        for key in ("robot", "plant", "initial", "control", "adsc", "observer", "ct_pd"):
            out[key] = _plain(dataclasses.asdict(getattr(self, key)))
        for key in _PARAM_TABLES:
            if getattr(self, key):
                out[key] = _plain(dict(getattr(self, key)))
        out["paths"] = [
            {"type": _path_type(p), **_plain(dataclasses.asdict(cast(Any, p)))} for p in self.paths
        ]
        out["disturbance"] = _plain(dict(self.disturbance))
        return out

    def disturbance_model(self, n: int) -> refs.Disturbance | None:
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
        if cls is refs.BandLimitedDisturbance:
            table.setdefault("n", n)
            table.setdefault("seed", self.control.seed)
        dist = _build(cls, table, "disturbance")
        size = len(dist.evaluate(0.0))
        if size != n:
            raise ScenarioError(
                "disturbance", f"gives {size} joint torques but the robot has {n} joints"
            )
        return dist


def _path_type(p: refs.Path) -> str:
    return next(k for k, v in PATHS.items() if isinstance(p, v))


def _plain(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def _freeze(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    return value


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _check_type(annotation: str, value: Any) -> str | None:
    """What is wrong with ``value`` for a field annotated ``annotation`` (None if fine)."""
    if value is None and "None" in annotation:
        return None
    if "Mapping[str, Any]" in annotation:
        return None if isinstance(value, Mapping) else "must be a table"
    if annotation.startswith("Scale"):
        if _is_number(value):
            return None
        if isinstance(value, Mapping) and all(_is_number(v) for v in value.values()):
            return None
        return "must be a number or a table of body names (or patterns) to numbers"
    if annotation.startswith("LockedJoints"):
        if isinstance(value, (list, tuple)) and all(isinstance(x, str) for x in value):
            return None
        if isinstance(value, Mapping) and all(_is_number(v) for v in value.values()):
            return None
        return "must be a list of joint names or a table of joint names to values"
    if annotation.startswith("TorqueLimit"):
        if value == "urdf" or (_is_number(value) and value >= 0):
            return None
        if isinstance(value, (list, tuple)) and all(_is_number(x) and x >= 0 for x in value):
            return None
        return 'must be a number >= 0 [N m], a list of them (one per arm joint) or "urdf"'
    if annotation.startswith("tuple[tuple"):
        ok = isinstance(value, (list, tuple)) and all(
            isinstance(row, (list, tuple)) and all(_is_number(x) for x in row) for row in value
        )
        return None if ok else "must be a list of lists of numbers"
    if annotation.startswith("tuple[str"):
        ok = isinstance(value, (list, tuple)) and all(isinstance(x, str) for x in value)
        return None if ok else "must be a list of strings"
    if annotation.startswith("tuple"):
        ok = isinstance(value, (list, tuple)) and all(_is_number(x) for x in value)
        return None if ok else "must be a list of numbers"
    if annotation.startswith("bool"):
        return None if isinstance(value, bool) else "must be true or false"
    if annotation.startswith("int"):
        ok = isinstance(value, int) and not isinstance(value, bool)
        return None if ok else "must be an integer"
    if annotation.startswith("float"):
        return None if _is_number(value) else "must be a finite number"
    if annotation.startswith("str"):
        return None if isinstance(value, str) else "must be a string"
    return None


def _build(cls: type, table: Mapping[str, Any], where: str) -> Any:
    """Instantiate a dataclass from a table, rejecting unknown keys and wrong types."""
    if not isinstance(table, Mapping):
        raise ScenarioError(where, f"expected a table, got {table!r}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    names = list(fields)
    for key, value in table.items():
        if key not in fields:
            raise ScenarioError(f"{where}.{key}", f"unknown key; valid keys: {', '.join(names)}")
        problem = _check_type(str(fields[key].type), value)
        if problem:
            raise ScenarioError(f"{where}.{key}", f"{value!r} {problem}")
    try:
        return cls(**{k: _freeze(v) for k, v in table.items()})
    except InvalidParameterError as exc:
        raise ScenarioError(where, str(exc)) from exc
    except (TypeError, ValueError) as exc:
        raise ScenarioError(where, str(exc)) from exc


#: The free-form tables of plug-in parameters.
_PARAM_TABLES = ("controller_params", "observer_params", "adaptive_law_params")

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
    *_PARAM_TABLES,
)


def _check_spec(where: str, kind: str, spec: str, extra: tuple[str, ...] = ()) -> None:
    """A registered name (or one of ``extra``) or a plug-in spec; else the valid choices."""
    if spec in extra or spec in registry.FAMILIES[kind] or registry.is_plugin_spec(spec):
        return
    valid = [*extra, *registry.names(kind), "path/to/file.py:Class", "package.module:Class"]
    raise ScenarioError(where, str(InvalidOptionError(kind.replace(" ", "_"), spec, valid)))


def scenario_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Scenario:
    """Validate a scenario given as nested tables.

    Args:
        data: The tables (as read from TOML).
        source: Where it came from.

    Returns:
        The scenario.

    Raises:
        ScenarioError: On an unknown key, a bad value or a missing table.
    """
    for key in data:
        if key not in TOP_LEVEL:
            raise ScenarioError(key, f"unknown table; valid tables: {', '.join(TOP_LEVEL)}")
    robot = _build(RobotConfig, data.get("robot", {}), "robot")
    plant = _build(PlantConfig, data.get("plant", {}), "plant")
    check_initial_motion(data.get("initial", {}), robot.root)
    initial = _build(InitialConfig, data.get("initial", {}), "initial")
    control = _build(ControlConfig, data.get("control", {}), "control")
    adsc = _build(AdscGains, data.get("adsc", {}), "adsc")
    observer = _build(SmdoGains, data.get("observer", {}), "observer")
    ct_pd = _build(ComputedTorqueGains, data.get("ct_pd", {}), "ct_pd")
    _check_spec("control.controller", "controller", control.controller)
    _check_spec("control.observer", "observer", control.observer, ("", "none"))
    _check_spec("adsc.adaptive_law", "adaptive law", adsc.adaptive_law)
    moving = any(float(x) != 0.0 for x in (*initial.momentum, *initial.base_velocity))
    if adsc.adaptive_law == "composite" and moving:
        # its prediction error assumes a fixed centre of mass (docs/math.md 6 (d))
        raise ScenarioError(
            "adsc.adaptive_law",
            "the composite law assumes zero momentum, but [initial] sets a momentum or base "
            "velocity; use sigma, e-modification or projection, or start at rest",
        )
    params = {}
    for key in _PARAM_TABLES:
        table = data.get(key, {})
        if not isinstance(table, Mapping):
            raise ScenarioError(key, f"expected a table of keyword parameters, got {table!r}")
        params[key] = {str(k): _freeze(v) for k, v in table.items()}
    check_control(control)
    if not isinstance(plant.substeps, int) or plant.substeps < 1:
        raise ScenarioError(
            "plant.substeps", f"{plant.substeps!r} must be an integer >= 1 (RK4 steps per period)"
        )
    check_rk4_step(control, plant)
    for key in ("mass_scale", "inertia_scale", "length_scale"):
        check_scale(f"plant.{key}", getattr(plant, key))
    check_scale("control.estimate_length_scale", control.estimate_length_scale)
    _check_start(initial)
    if robot.task != "position":
        raise ScenarioError(
            "robot.task",
            f"{robot.task!r}: scenarios track position paths only; the pose task is model-only "
            '(load_robot(..., task="pose") for its reduced model and Jacobians): use "position"',
        )
    for name in ("noise_q", "noise_v", "noise_x"):
        if getattr(plant, name) < 0:
            raise ScenarioError(f"plant.{name}", f"{getattr(plant, name)!r} must be >= 0")
    if plant.engine not in ENGINES:
        raise ScenarioError(
            "plant.engine",
            f"{plant.engine!r} is not a simulation engine; choose one of: " + ", ".join(ENGINES),
        )
    raw_paths = data.get("paths")
    if not raw_paths or not isinstance(raw_paths, list):
        raise ScenarioError("paths", f"{raw_paths!r}: give one [[paths]] table per end effector")
    paths = []
    for i, table in enumerate(raw_paths):
        if not isinstance(table, Mapping):
            raise ScenarioError(f"paths[{i}]", f"{table!r} is not a table: write [[paths]] ...")
        table = dict(table)
        kind = table.pop("type", None)
        if not isinstance(kind, str) or kind not in PATHS:
            raise ScenarioError(
                f"paths[{i}].type",
                f"{kind!r} is not a path type; choose one of: " + ", ".join(PATHS),
            )
        paths.append(_build(PATHS[kind], table, f"paths[{i}]"))
    if len(paths) != len(robot.end_effectors):
        raise ScenarioError(
            "paths", f"{len(paths)} paths for {len(robot.end_effectors)} end effectors"
        )
    raw_disturbance = data.get("disturbance", {"type": "none"})
    if not isinstance(raw_disturbance, Mapping):
        raise ScenarioError(
            "disturbance", f"{raw_disturbance!r} is not a table: write [disturbance] type = ..."
        )
    disturbance = dict(raw_disturbance)
    kind = disturbance.get("type", "none")
    if not isinstance(kind, str) or kind not in DISTURBANCES:
        raise ScenarioError(
            "disturbance.type",
            f"{kind!r} is not a disturbance; choose one of: " + ", ".join(DISTURBANCES),
        )
    cls = DISTURBANCES[kind]
    if cls is not None:  # its values are checked now, its size against the robot's later
        table = {k: v for k, v in disturbance.items() if k != "type"}
        if cls is refs.BandLimitedDisturbance:
            table.setdefault("n", 1)
        _build(cls, table, "disturbance")
    return Scenario(
        name=str(data.get("name", Path(source).stem)),
        robot=robot,
        plant=plant,
        initial=initial,
        paths=tuple(paths),
        disturbance=disturbance,
        control=control,
        adsc=adsc,
        observer=observer,
        ct_pd=ct_pd,
        **params,
        source=source,
    )


def _check_start(initial: InitialConfig) -> None:
    bad = [q for q in initial.joint_guess if abs(q) > JOINT_GUESS_BOUND]
    if bad:
        raise ScenarioError(
            "initial.joint_guess",
            f"{bad[0]!r} rad is beyond +-2 pi = {JOINT_GUESS_BOUND:.4g} rad: the guess only "
            "starts the IK and every angle has an equivalent within +-2 pi (degrees given as "
            "radians?)",
        )
    if len(initial.base_rpy) != 3:
        raise ScenarioError(
            "initial.base_rpy", f"{list(initial.base_rpy)} must be 3 angles: roll, pitch, yaw [rad]"
        )
    angles = {"base_yaw": [initial.base_yaw], "base_rpy": initial.base_rpy}
    for key, values in angles.items():
        if any(abs(a) > JOINT_GUESS_BOUND for a in values):
            raise ScenarioError(
                f"initial.{key}", f"{values!r}: give angles within +-2 pi [rad] (degrees?)"
            )
    points = {"base_position": initial.base_position, "offsets": sum(initial.offsets, ())}
    for key, values in points.items():
        if any(abs(x) > refs.MAX_LENGTH for x in values):
            raise ScenarioError(
                f"initial.{key}", f"{values!r}: give positions within {refs.MAX_LENGTH:g} m"
            )


def check_control(control: ControlConfig) -> None:
    """Validate the run settings (also after command-line overrides).

    Args:
        control: The settings.

    Raises:
        ScenarioError: Naming the bad setting.
    """
    for name in ("rate", "duration"):
        value = getattr(control, name)
        if not (_is_number(value) and value > 0):
            raise ScenarioError(f"control.{name}", f"{value!r} must be a positive number")
    if control.duration > refs.MAX_TIME:  # with the rate's bound, keeps duration x rate finite
        raise ScenarioError(
            "control.duration", f"{control.duration!r} s is beyond {refs.MAX_TIME:g} s (11 days)"
        )
    if control.rate > 1.0 / RK4_STEP_RANGE[0]:
        raise ScenarioError(
            "control.rate",
            f"{control.rate!r} Hz is beyond {1.0 / RK4_STEP_RANGE[0]:g} Hz: the plant's RK4 step "
            f"cannot be shorter than {RK4_STEP_RANGE[0]:g} s",
        )
    if int(round(control.duration * control.rate)) < 1:
        raise ScenarioError(
            "control.duration",
            f"{control.duration!r} s is shorter than one control period (rate {control.rate} Hz)",
        )
    if not (_is_number(control.transient) and control.transient >= 0):
        raise ScenarioError("control.transient", f"{control.transient!r} must be >= 0")
    for name in ("seed", "log_every"):
        value = getattr(control, name)
        low = 0 if name == "seed" else 1
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= low):
            raise ScenarioError(f"control.{name}", f"{value!r} must be an integer >= {low}")
    if not (_is_number(control.momentum_tolerance) and control.momentum_tolerance > 0):
        raise ScenarioError(
            "control.momentum_tolerance",
            f"{control.momentum_tolerance!r} must be a positive number [kg m/s, kg m^2/s]",
        )
    if not (_is_number(control.singular_value_limit) and control.singular_value_limit >= 0):
        raise ScenarioError(
            "control.singular_value_limit",
            f"{control.singular_value_limit!r} must be a number >= 0 [m/rad]",
        )


#: Scale factors (plant and estimate) must lie within these: a body a thousand times
#: heavier, larger or longer than its model is another robot, not an uncertain one.
SCALE_RANGE = (1e-3, 1e3)

#: Largest magnitude of an ``initial.joint_guess`` angle and of the base's angles [rad].
#: The guess only starts the IK, so nothing is lost by refusing rather than wrapping: a
#: wrapped 1e300 means nothing, and a guess of 90 is much more likely degrees than 14 turns.
JOINT_GUESS_BOUND = 2 * math.pi


def check_scale(where: str, value: Scale) -> None:
    """A scale factor, or each factor of a table, must lie within :data:`SCALE_RANGE`.

    Args:
        where: The key, for the message (``"plant.mass_scale"``).
        value: A number or a table of body names (or patterns) to numbers.

    Raises:
        ScenarioError: Naming the key (and body) and the range.
    """
    items = value.items() if isinstance(value, Mapping) else [("", value)]
    low, high = SCALE_RANGE
    for name, factor in items:
        if not low <= factor <= high:
            key = f"{where}.{name}" if name else where
            raise ScenarioError(key, f"{factor!r}: a scale factor must lie in [{low:g}, {high:g}]")


#: The plant's RK4 step, 1 / (control.rate x plant.substeps), must lie within these [s]: a
#: coarser step does not resolve the arms' dynamics, a finer one is only round-off and time.
RK4_STEP_RANGE = (1e-6, 1e-2)


def check_rk4_step(control: ControlConfig, plant: PlantConfig) -> None:
    """The plant's integration step must be one that means something.

    Args:
        control: The run settings.
        plant: The plant settings.

    Raises:
        ScenarioError: Naming the step and the range.
    """
    dt = 1.0 / (control.rate * plant.substeps)
    low, high = RK4_STEP_RANGE
    if not low <= dt <= high:
        raise ScenarioError(
            "plant.substeps",
            f"the RK4 step 1 / (control.rate x plant.substeps) = {dt:.3g} s is outside "
            f"[{low:g}, {high:g}] s: {'raise' if dt > high else 'lower'} the rate or the substeps",
        )


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file.

    Args:
        path: The file.

    Returns:
        The scenario.

    Raises:
        ScenarioError: If it is missing, not TOML, or not valid.
    """
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(str(path), "scenario file does not exist")
    try:
        data = read_toml(path)
    except TomlError as exc:
        raise ScenarioError(str(path), f"not valid TOML: {exc}") from exc
    return scenario_from_dict(data, str(path))


def expand_scales(value: Scale, bodies: tuple[str, ...], where: str) -> Scale:
    """Resolve shell-style body patterns in a scale table.

    Args:
        value: A number or a table of patterns to factors.
        bodies: The robot's body names.
        where: The key, for messages.

    Returns:
        A number or a table of body names to factors.

    Raises:
        ScenarioError: If a pattern matches no body.
    """
    if not isinstance(value, Mapping):
        return value
    out: dict[str, float] = {}
    for pattern, factor in value.items():
        hits = fnmatch.filter(bodies, pattern)
        if not hits:
            raise ScenarioError(
                f"{where}.{pattern}", f"matches no body; bodies: {', '.join(bodies)}"
            )
        for name in hits:
            out[name] = factor
    return out
