"""A capture scenario's tables: the target body, its handles and the grasp settings.

``[target]``, ``[[target.handles]]`` and ``[capture]``.

The target is one free rigid body: its frame sits at its centre of mass, its box
(the contact shape) is centred there, its inertia is about the CoM in its own
axes. A planar robot gets a planar target (x, y and the yaw about z). The values
are checked as the robot's are (issue 15's bounds): a mass or inertia that no
body can have is refused with the rule it breaks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ..exceptions import InvalidParameterError, ScenarioError
from ..numerics.rotations import rotation
from ..params import MAX_LENGTH, Params, build_table, member, param

__all__ = [
    "MAX_TARGET_MASS",
    "MIN_TARGET_MASS",
    "MIN_TARGET_MOMENT",
    "MIN_TARGET_SIZE",
    "CaptureConfig",
    "HandleConfig",
    "TargetConfig",
    "target_from_tables",
]

#: The heaviest target a scenario may name [kg] (a large spacecraft; beyond is a typo).
MAX_TARGET_MASS = 1e6
#: The lightest [kg], the smallest box edge [m] and the smallest principal moment [kg m^2]:
#: below them the body is a point, and MuJoCo refuses its inertia.
MIN_TARGET_MASS, MIN_TARGET_SIZE, MIN_TARGET_MOMENT = 1e-6, 1e-4, 1e-12


@dataclass(frozen=True)
class HandleConfig(Params):
    """Where one end effector grasps the target (``[[target.handles]]``), in the target's frame.

    Attributes:
        point: The tool point at the grasp [m], target frame (2 entries planar, 3 spatial).
            Put it a pad radius (``capture.pad_radius``) out of the face it holds.
        rpy: The tool's orientation at the grasp [rad], target frame (pose tasks).
        quaternion: The same as a unit quaternion ``(w, x, y, z)`` [-].
        yaw: The same for a planar robot [rad].
    """

    table = "target.handles"

    point: tuple[float, ...] = param((), unit="m", bound=MAX_LENGTH)
    rpy: tuple[float, ...] | None = param(None, unit="rad", bound=2 * math.pi)
    quaternion: tuple[float, ...] | None = param(None, unit="-", bound=2.0)
    yaw: float | None = param(None, unit="rad", bound=2 * math.pi)

    def rotation(self, planar: bool, where: str = "target.handles") -> np.ndarray:
        """The handle's rotation in the target frame (identity when none is given).

        Args:
            planar: The robot's root is planar (a yaw about z).
            where: The table, for messages.

        Returns:
            3 x 3 rotation.
        """
        if self.rpy is None and self.quaternion is None and self.yaw is None:
            return np.eye(3)
        names = (f"{where}.rpy", f"{where}.quaternion", f"{where}.yaw")
        r = rotation(names, self.rpy, self.quaternion, self.yaw)
        if isinstance(r, float):
            c, s = math.cos(r), math.sin(r)
            return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        if planar:
            raise InvalidParameterError(
                f"{where}.rpy", self.rpy or self.quaternion, "a planar robot takes a yaw"
            )
        return r


@dataclass(frozen=True)
class TargetConfig(Params):
    """The free-floating target (``[target]``): body, contact shape, initial motion, handles.

    Attributes:
        mass: Mass [kg].
        inertia: Rotational inertia about the CoM, target axes [kg m^2]: the three
            principal moments, or the nine entries of the matrix row by row; empty
            for the solid box's of ``size`` and ``mass``.
        size: The box's edge lengths [m] (3); its contact shape, centred on the CoM.
        urdf: A URDF file whose first link gives ``mass``, ``inertia`` and ``size``
            (its inertial and its first box collision), instead of the keys.
        position: CoM at t = 0 [m], world (2 entries planar, 3 spatial).
        rpy: Orientation at t = 0 [rad], roll, pitch, yaw, world.
        quaternion: The same as ``(w, x, y, z)`` [-].
        yaw: The same for a planar robot [rad].
        velocity: CoM velocity at t = 0 [m/s], world (the drift).
        angular_velocity: Angular velocity at t = 0 [rad/s], world (1 entry planar: about z).
        handles: One grasp handle per end effector, in end-effector order.
    """

    table = "target"

    mass: float = param(0.0, unit="kg", low=MIN_TARGET_MASS, high=MAX_TARGET_MASS)
    inertia: tuple[float, ...] = param((), unit="kg m^2", low=0.0, high=1e9)
    size: tuple[float, ...] = param((), unit="m", low=MIN_TARGET_SIZE, high=MAX_LENGTH)
    urdf: str = ""
    position: tuple[float, ...] = param((), unit="m", bound=MAX_LENGTH)
    rpy: tuple[float, ...] | None = param(None, unit="rad", bound=2 * math.pi)
    quaternion: tuple[float, ...] | None = param(None, unit="-", bound=2.0)
    yaw: float | None = param(None, unit="rad", bound=2 * math.pi)
    velocity: tuple[float, ...] = param((), unit="m/s", bound=1e2)
    angular_velocity: tuple[float, ...] = param((), unit="rad/s", bound=1e2)
    handles: tuple[HandleConfig, ...] = field(default=())

    def __post_init__(self) -> None:
        """Check the bounds, then the box and the inertia: what a body must have on its own."""
        super().__post_init__()
        if len(self.size) != 3:
            raise InvalidParameterError("target.size", self.size, "give 3 edge lengths [m]")
        if self.inertia and len(self.inertia) not in (3, 9):
            raise InvalidParameterError(
                "target.inertia", self.inertia,
                "give 3 principal moments or 9 entries (row by row) [kg m^2]",
            )  # fmt: skip
        _check_inertia(self.inertia, self.inertia_matrix)

    @property
    def inertia_matrix(self) -> np.ndarray:
        """The inertia about the CoM, target axes (3 x 3) [kg m^2]."""
        if not self.inertia:
            a, b, c = (s * s for s in self.size)
            return np.diag([b + c, a + c, a + b]) * self.mass / 12.0
        values = np.asarray(self.inertia, dtype=float)
        return np.diag(values) if values.size == 3 else values.reshape(3, 3)

    def rotation(self) -> np.ndarray:
        """The orientation at t = 0 (3 x 3; the identity when none is given)."""
        return HandleConfig(rpy=self.rpy, quaternion=self.quaternion, yaw=self.yaw).rotation(
            planar=self.yaw is not None, where="target"
        )

    def start(self, planar: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The state at t = 0, world frame (z and the tilt zero for a planar target).

        Args:
            planar: The robot's root is planar (``angular_velocity`` is the yaw rate).

        Returns:
            CoM position (3) [m], rotation (3 x 3), CoM velocity (3) [m/s] and
            angular velocity (3) [rad/s].
        """
        p, v, w = np.zeros(3), np.zeros(3), np.zeros(3)
        p[: len(self.position)] = self.position
        v[: len(self.velocity)] = self.velocity
        if planar:
            w[2] = self.angular_velocity[0] if self.angular_velocity else 0.0
        elif self.angular_velocity:
            w[:] = self.angular_velocity
        return p, self.rotation(), v, w

    def check(self, planar: bool, n_ee: int) -> None:
        """Refuse values that do not fit the robot, or no body could have.

        Args:
            planar: The robot's root is planar.
            n_ee: Its end-effector count (one handle each).

        Raises:
            InvalidParameterError: Naming the key, its value and the rule.
        """
        dim = 2 if planar else 3
        lengths = {"position": dim, "velocity": dim, "angular_velocity": 1 if planar else 3}
        for key, want in lengths.items():
            value = getattr(self, key)
            if (value or key == "position") and len(value) != want:
                root = "planar" if planar else "free-flyer"
                raise InvalidParameterError(
                    f"target.{key}", value, f"a {root} robot's target takes {want} entries"
                )
        if planar and (self.rpy is not None or self.quaternion is not None):
            raise InvalidParameterError(
                "target.rpy", self.rpy or self.quaternion, "a planar robot's target takes a yaw"
            )
        if not planar and self.yaw is not None:
            raise InvalidParameterError(
                "target.yaw", self.yaw, "a spatial robot's target takes rpy or quaternion"
            )
        self.rotation()  # one well-formed rotation at most
        if len(self.handles) != n_ee:
            raise InvalidParameterError(
                "target.handles", len(self.handles),
                f"give one [[target.handles]] per end effector ({n_ee})",
            )  # fmt: skip
        for i, handle in enumerate(self.handles):
            if len(handle.point) != dim:
                raise InvalidParameterError(
                    f"target.handles[{i}].point", handle.point,
                    f"give {dim} coordinates [m] in the target frame",
                )  # fmt: skip
            if planar and (handle.rpy is not None or handle.quaternion is not None):
                raise InvalidParameterError(
                    f"target.handles[{i}].rpy", handle.rpy or handle.quaternion,
                    "a planar robot's handle takes a yaw",
                )  # fmt: skip
            if not planar and handle.yaw is not None:
                raise InvalidParameterError(
                    f"target.handles[{i}].yaw", handle.yaw,
                    "a spatial robot's handle takes rpy or quaternion",
                )  # fmt: skip
            handle.rotation(planar, f"target.handles[{i}]")


def _check_inertia(given: tuple[float, ...], inertia: np.ndarray) -> None:
    """Symmetric, positive definite and within the triangle inequality, as a body's must be."""
    if not np.allclose(inertia, inertia.T, rtol=1e-9, atol=0.0):
        raise InvalidParameterError("target.inertia", given, "must be symmetric")
    moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    if not moments[0] >= MIN_TARGET_MOMENT:
        where = "target.inertia" if given else "target.size"  # the box's own, from its size
        raise InvalidParameterError(
            where, given or None,
            f"gives principal moments {moments.tolist()} kg m^2: each must be at least "
            f"{MIN_TARGET_MOMENT:g} kg m^2 (positive definite; below it the body is a point)",
        )  # fmt: skip
    a, b, c = moments
    if c > a + b + 1e-9 * c:
        raise InvalidParameterError(
            "target.inertia", given,
            f"principal moments {moments.tolist()} break the triangle inequality (the largest "
            "must not exceed the sum of the other two): no body has them",
        )  # fmt: skip


@dataclass(frozen=True)
class CaptureConfig(Params):
    """The approach, the grasp and the contact (``[capture]``).

    The grasp closes at the first control tick at which every tool is within
    ``position_tolerance`` and ``velocity_tolerance`` of its handle (and, for a
    pose task, within the two angular tolerances): docs/capture.md.

    Attributes:
        approach_time: The desired paths blend from the start paths to the
            handles' predicted motion over this time, with a minimum-jerk weight [s].
        position_tolerance: Largest tool-to-handle distance at closure [m].
        velocity_tolerance: Largest tool-to-handle relative speed at closure [m/s].
        orientation_tolerance: Largest tool-to-handle angle at closure [rad] (pose tasks).
        angular_velocity_tolerance: Largest relative angular speed at closure [rad/s]
            (pose tasks).
        hold: The run ends this long after the grasp closes [s] (0: at the end of
            ``control.duration``).
        delay: Age of the target measurement the controller gets [s] (rounded to
            control periods); the predictor carries it forward.
        noise_position: Std of the measured target position [m].
        noise_angle: Std of the measured target orientation, per axis [rad].
        noise_velocity: Std of the measured target velocity [m/s].
        noise_angular_velocity: Std of the measured target angular velocity [rad/s].
        stiffness: Normal contact stiffness between a pad and the target [N/m]: MuJoCo's
            per-unit-mass spring is set from it with the pair's effective mass at the
            start pose (docs/capture.md).
        damping: Normal contact damping [N s/m], likewise.
        friction: Coulomb friction coefficient of that contact [-].
        pad_radius: Radius of the sphere pad at each tool point (its contact shape) [m].
        detumble_time: After the closure, bring the held target to rest over this
            time [s]: the desired motion is its free motion slowed with a
            minimum-jerk weight (docs/detumble.md); 0: the tools keep following
            its free motion.
        post_capture: What controls the robot from the closure on: ``"approach"``
            (the approach's controller, on the held points' desired motion: the
            payload is a disturbance to it) or a post-capture controller of the
            registry (``"coordinated"``: both arms as one closed chain).
    """

    table = "capture"

    approach_time: float = param(5.0, unit="s", low=0.0, above=True, high=1e6)
    position_tolerance: float = param(0.005, unit="m", low=0.0, above=True, high=MAX_LENGTH)
    velocity_tolerance: float = param(0.02, unit="m/s", low=0.0, above=True, high=1e2)
    orientation_tolerance: float = param(0.05, unit="rad", low=0.0, above=True, high=math.pi)
    angular_velocity_tolerance: float = param(0.1, unit="rad/s", low=0.0, above=True, high=1e2)
    hold: float = param(1.0, unit="s", low=0.0, high=1e6)
    delay: float = param(0.0, unit="s", low=0.0, high=10.0)
    noise_position: float = param(0.0, unit="m", low=0.0, high=1.0)
    noise_angle: float = param(0.0, unit="rad", low=0.0, high=1.0)
    noise_velocity: float = param(0.0, unit="m/s", low=0.0, high=1.0)
    noise_angular_velocity: float = param(0.0, unit="rad/s", low=0.0, high=1.0)
    stiffness: float = param(1000.0, unit="N/m", low=0.0, above=True, high=1e9)
    damping: float = param(20.0, unit="N s/m", low=0.0, high=1e9)
    friction: float = param(0.3, unit="-", low=0.0, high=10.0)
    pad_radius: float = param(0.02, unit="m", low=0.0, above=True, high=1.0)
    detumble_time: float = param(0.0, unit="s", low=0.0, high=1e6)
    post_capture: str = member("post-capture controller", "approach")


def target_from_tables(table: Any, base: Any) -> TargetConfig:
    """The ``[target]`` table as read, its handles and an optional URDF resolved.

    Args:
        table: The table.
        base: The scenario's folder (a relative ``urdf`` is taken from there).

    Returns:
        The target; not yet checked against the robot (:meth:`TargetConfig.check`).

    Raises:
        ScenarioError: On a bad key, value or URDF.
    """
    if not isinstance(table, dict):
        raise ScenarioError("target", f"expected a table, got {table!r}")
    handles = table.get("handles", [])
    if not isinstance(handles, list) or not all(isinstance(h, dict) for h in handles):
        raise ScenarioError(
            "target.handles", "give one [[target.handles]] table per end effector (point = [...])"
        )
    body = {k: v for k, v in table.items() if k != "handles"}
    if "urdf" in body and not (isinstance(body["urdf"], str) and body["urdf"]):
        raise ScenarioError("target.urdf", f"{body['urdf']!r} must be the path of a URDF file")
    if body.get("urdf"):
        from .target_urdf import body_from_urdf

        for key in ("mass", "inertia", "size"):
            if key in table:
                raise ScenarioError(f"target.{key}", "given beside target.urdf, which gives it")
        body = {**body, **body_from_urdf(str(body["urdf"]), base)}
    if "mass" not in body:
        raise ScenarioError("target.mass", "required: the target's mass [kg] (or target.urdf)")
    if "size" not in body:
        raise ScenarioError("target.size", "required: the box's edge lengths [m] (or target.urdf)")
    built = [build_table(HandleConfig, h, f"target.handles[{i}]") for i, h in enumerate(handles)]
    target: TargetConfig = build_table(TargetConfig, body, "target")
    return TargetConfig(**{**_own(target), "handles": tuple(built)})


def _own(cfg: TargetConfig) -> dict[str, Any]:
    return {f.name: getattr(cfg, f.name) for f in fields(cfg) if f.init}
