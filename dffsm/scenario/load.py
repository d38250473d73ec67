"""Scenario files: TOML into a validated :class:`~dffsm.scenario.Scenario`.

A scenario names the robot, the true plant's deviation from it, the start,
the paths, the disturbance, the controller and its observer, and the run
length. The core tables are read here (:mod:`dffsm.scenario.tables`); the
members' tables through the registry (:mod:`dffsm.scenario.members`). Every
table accepts only its own keys; an unknown key is reported with the valid
ones, a bad value with the rule it breaks. See ``sims/paper.toml``.
"""

from __future__ import annotations

import fnmatch
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .. import registry
from ..exceptions import ScenarioError
from ..params import MAX_LENGTH, MAX_TIME, build_table, is_finite_number
from ..toml_files import TomlError, read_toml
from .members import check_members, read_disturbance, read_paths, read_tables
from .tables import (
    CORE_TABLES,
    ControlConfig,
    InitialConfig,
    PlantConfig,
    RobotConfig,
    Scale,
    Scenario,
)

__all__ = [
    "JOINT_GUESS_BOUND",
    "MOTION_LAYOUTS",
    "RK4_STEP_RANGE",
    "SCALE_RANGE",
    "check_control",
    "check_initial_motion",
    "check_rk4_step",
    "check_scale",
    "expand_scales",
    "load_scenario",
    "scenario_from_dict",
]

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
        if not isinstance(value, (list, tuple)) or not all(is_finite_number(x) for x in value):
            raise ScenarioError(
                f"initial.{key}", f"{value!r} must be a list of finite numbers, {expected}"
            )
        if root in MOTION_LAYOUTS[key] and len(value) != (3 if root == "planar" else 6):
            raise ScenarioError(
                f"initial.{key}",
                f"{list(value)} has {len(value)} entries; a {root} root takes {expected}",
            )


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
    if not isinstance(data, Mapping):
        raise ScenarioError(source, f"a scenario is a set of tables, not {type(data).__name__}")
    robot = build_table(RobotConfig, data.get("robot", {}), "robot")
    plant = build_table(PlantConfig, data.get("plant", {}), "plant")
    check_initial_motion(data.get("initial", {}), robot.root)
    initial = build_table(InitialConfig, data.get("initial", {}), "initial")
    control = build_table(ControlConfig, data.get("control", {}), "control")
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
    for name in ("noise_q", "noise_v", "noise_x"):
        if getattr(plant, name) < 0:
            raise ScenarioError(f"plant.{name}", f"{getattr(plant, name)!r} must be >= 0")
    base = Path(source).parent if source and source[0] != "<" else Path()
    selected = _selected(control, plant, data.get("capture"))
    tables = read_tables(data, selected, base, CORE_TABLES)
    paths, path_types, orientations, orientation_types = read_paths(data.get("paths"), base)
    if len(paths) != len(robot.end_effectors):
        raise ScenarioError(
            "paths", f"{len(paths)} paths for {len(robot.end_effectors)} end effectors"
        )
    _check_orientations(robot, orientations)
    disturbance = read_disturbance(data.get("disturbance", {"type": "none"}), base, control.seed)
    target, capture = _read_target(data, plant, base)
    scenario = Scenario(
        name=str(data.get("name", Path(source).stem)),
        robot=robot,
        plant=plant,
        initial=initial,
        paths=paths,
        path_types=path_types,
        orientations=orientations,
        orientation_types=orientation_types,
        disturbance=disturbance,
        control=control,
        tables=tables,
        source=source,
        target=target,
        capture=capture,
    )
    check_members(scenario, selected)
    return scenario


def _read_target(data: Mapping[str, Any], plant: PlantConfig, base: Path) -> tuple[Any, Any]:
    """The ``[target]`` and ``[capture]`` tables, or ``(None, None)`` for a run without a target."""
    if "target" not in data:
        if "capture" in data:
            raise ScenarioError("capture", "given without a [target] to capture; add one")
        return None, None
    from ..scenario.target import CaptureConfig, target_from_tables

    if plant.engine != "mujoco":
        raise ScenarioError(
            "target",
            f'needs [plant] engine = "mujoco" (contact and the grasp are MuJoCo\'s); the '
            f"{plant.engine!r} plant models no contact",
        )
    target = target_from_tables(data["target"], base)
    capture = build_table(CaptureConfig, data.get("capture", {}), "capture")
    return target, capture


def _check_orientations(robot: RobotConfig, orientations: tuple[Any, ...]) -> None:
    """A pose task needs an orientation on every path; a position task none."""
    if robot.task not in ("position", "pose"):
        raise ScenarioError(
            "robot.task", f"{robot.task!r} is not a task; choose one of: position, pose"
        )
    if robot.task != "pose":
        for i, o in enumerate(orientations):
            if o is not None:
                raise ScenarioError(
                    f"paths[{i}].orientation",
                    f'given, but robot.task is {robot.task!r}: set [robot] task = "pose" to '
                    "track it, or remove the table",
                )
        return
    for i in range(len(orientations) or 1):
        if not orientations or orientations[i] is None:
            raise ScenarioError(
                f"paths[{i}].orientation",
                "a pose task needs the desired orientation of every path: add [paths.orientation] "
                'type = "fixed" (rpy = [...] or quaternion = [...], or yaw = ... when planar), '
                '"spin" or "waypoints"',
            )


def _selected(
    control: ControlConfig, plant: PlantConfig, capture: Any = None
) -> dict[str, tuple[str, str]]:
    """The members the core tables select, by the key that selects each."""
    observer = control.observer
    if not observer:  # the controller's own choice, as its registry entry says
        entry = registry.CONTROLLERS.get(control.controller)
        observer = str(entry.options.get("observer", "none")) if entry is not None else "none"
    out = {"control.controller": ("controller", control.controller)}
    if observer != "none":
        out["control.observer"] = ("observer", observer)
    out["plant.engine"] = ("engine", plant.engine)
    if isinstance(capture, dict) and "post_capture" in capture:
        out["capture.post_capture"] = ("post-capture controller", capture["post_capture"])
    return out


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
        if any(abs(x) > MAX_LENGTH for x in values):
            raise ScenarioError(
                f"initial.{key}", f"{values!r}: give positions within {MAX_LENGTH:g} m"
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
        if not (is_finite_number(value) and value > 0):
            raise ScenarioError(f"control.{name}", f"{value!r} must be a positive number")
    if control.duration > MAX_TIME:  # with the rate's bound, keeps duration x rate finite
        raise ScenarioError(
            "control.duration", f"{control.duration!r} s is beyond {MAX_TIME:g} s (11 days)"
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
    if not (is_finite_number(control.transient) and control.transient >= 0):
        raise ScenarioError("control.transient", f"{control.transient!r} must be >= 0")
    for name in ("seed", "log_every"):
        value = getattr(control, name)
        low = 0 if name == "seed" else 1
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= low):
            raise ScenarioError(f"control.{name}", f"{value!r} must be an integer >= {low}")
    steps = int(round(control.duration * control.rate))
    if 1 < control.log_every >= steps:
        raise ScenarioError(
            "control.log_every",
            f"{control.log_every} keeps only the first of the run's {steps} ticks; use at most "
            f"{max(1, steps - 1)}",
        )
    last = (steps - 1) // control.log_every * control.log_every / control.rate  # last logged [s]
    if control.log_every > 1 and control.transient < control.duration and last < control.transient:
        # the metrics after the transient would be read off no sample at all; any L ticks in
        # a row hold a multiple of L, so L up to the ticks after the transient logs one
        most = max(1, steps - int(math.ceil(control.transient * control.rate - 1e-9)))
        raise ScenarioError(
            "control.log_every",
            f"{control.log_every} logs no tick after the transient ({control.transient:g} s of a "
            f"{control.duration:g} s run, the last logged tick at {last:g} s); use at most "
            f"{most}, or shorten control.transient",
        )
    if not (is_finite_number(control.momentum_tolerance) and control.momentum_tolerance > 0):
        raise ScenarioError(
            "control.momentum_tolerance",
            f"{control.momentum_tolerance!r} must be a positive number [kg m/s, kg m^2/s]",
        )
    if not (is_finite_number(control.singular_value_limit) and control.singular_value_limit >= 0):
        raise ScenarioError(
            "control.singular_value_limit",
            f"{control.singular_value_limit!r} must be a number >= 0 [m/rad]",
        )
    if not (is_finite_number(control.error_limit) and 0 <= control.error_limit <= MAX_LENGTH):
        raise ScenarioError(
            "control.error_limit",
            f"{control.error_limit!r} must be a number from 0 (no notice) to {MAX_LENGTH:g} [m]",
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
