"""MJCF (MuJoCo XML) export of a free-floating robot, built from its Pinocchio model.

:func:`to_mjcf` writes the same kinematic tree as the Pinocchio model: one
MuJoCo body per Pinocchio joint, nested as ``model.parents``, each placed at
``model.jointPlacements`` in its parent, carrying ``model.inertias`` (mass, CoM
and the full rotational inertia about the CoM, as ``fullinertia``; fixed
children are already merged into it by Pinocchio). Nothing is read from the
URDF again, so any robot :func:`dffsm.load_robot` builds (the paper robot, its
xacro variants, dual-ur5, perturbed copies) exports the same way.

Joint mapping (``JointSpec``):
    * planar root: ``slide`` along x, ``slide`` along y, ``hinge`` about z
      (MuJoCo ``qpos = (x, y, yaw)``, ``qvel`` = world-frame ``(x_dot, y_dot)``
      then the yaw rate);
    * free-flyer root: a ``free`` joint (``qpos`` = position then quaternion
      ``w, x, y, z``; ``qvel`` = world-frame linear velocity then body-frame
      angular velocity);
    * revolute (bounded or unbounded, aligned or not): ``hinge`` about the
      Pinocchio joint axis; prismatic: ``slide``.

The physics matches the assumptions of :mod:`dffsm.simulation.engines.pinocchio`: zero gravity, no
contacts (every geom has ``contype = conaffinity = 0`` and contacts are
disabled), no joint damping, armature, friction, stiffness or limits, and
``inertiafromgeom="false"`` so that visual geoms carry no mass. Each end
effector frame becomes a ``site`` of the same name. Arm joints get ``motor``
actuators with unit gear (``ctrl`` = joint torque [N m]) for standalone use.

Units: lengths [m], masses [kg], inertias [kg m^2], angles [rad].
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import DffsmError, InvalidParameterError, UnsupportedJointError
from ..files import write_atomic
from .robot import FreeFloatingRobot, load_robot

__all__ = [
    "JointSpec",
    "MjcfError",
    "export_mjcf_command",
    "joint_specs",
    "to_mjcf",
]

Axis = tuple[float, float, float]
_X, _Y, _Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
#: Pinocchio joint type -> (MJCF kind, axis) for the axis-aligned 1-DoF joints.
_ALIGNED: dict[str, tuple[str, Axis]] = {
    "JointModelRX": ("hinge", _X),
    "JointModelRY": ("hinge", _Y),
    "JointModelRZ": ("hinge", _Z),
    "JointModelRUBX": ("hinge-unbounded", _X),
    "JointModelRUBY": ("hinge-unbounded", _Y),
    "JointModelRUBZ": ("hinge-unbounded", _Z),
    "JointModelPX": ("slide", _X),
    "JointModelPY": ("slide", _Y),
    "JointModelPZ": ("slide", _Z),
}
_UNALIGNED = {
    "JointModelRevoluteUnaligned": "hinge",
    "JointModelRevoluteUnboundedUnaligned": "hinge-unbounded",
    "JointModelPrismaticUnaligned": "slide",
}
_LINK_RADIUS = 0.025  # [m], visual capsules


class MjcfError(DffsmError):
    """A robot that cannot be written as MJCF, or an MJCF that MuJoCo rejects."""


@dataclass(frozen=True)
class JointSpec:
    """How one Pinocchio joint is written in MJCF.

    Attributes:
        index: Pinocchio joint index (1 is the root).
        kind: ``"planar"``, ``"free"``, ``"hinge"`` (bounded revolute, ``q`` an
            angle), ``"hinge-unbounded"`` (``q = (cos, sin)``) or ``"slide"``.
        names: The MJCF joint names (three for a planar root, else one).
        axis: Joint axis in the joint frame (unit vector; unused for roots).
    """

    index: int
    kind: str
    names: tuple[str, ...]
    axis: Axis = _Z


def joint_specs(model: pin.Model) -> tuple[JointSpec, ...]:
    """MJCF joint mapping of every joint of a free-floating Pinocchio model.

    Args:
        model: Pinocchio model whose joint 1 is the planar or free-flyer root.

    Returns:
        One :class:`JointSpec` per joint, root first, in Pinocchio's order.

    Raises:
        UnsupportedJointError: If the root is not planar/free-flyer with an
            identity placement, or an arm joint is not a 1-DoF revolute or
            prismatic joint.
    """
    if model.njoints < 2:
        raise UnsupportedJointError(["(none)"], "the model has no root joint")
    root = model.joints[1].shortname()
    root_name = model.names[1]
    if not model.jointPlacements[1].isIdentity():
        raise UnsupportedJointError(
            [root_name], "the root joint must sit at the world origin (identity placement)"
        )
    specs: list[JointSpec] = []
    if root == "JointModelPlanar":
        names = (f"{root_name}_x", f"{root_name}_y", f"{root_name}_yaw")
        specs.append(JointSpec(1, "planar", names))
    elif root == "JointModelFreeFlyer":
        specs.append(JointSpec(1, "free", (root_name,)))
    else:
        raise UnsupportedJointError(
            [root_name], f"root {root} is neither JointModelPlanar nor JointModelFreeFlyer"
        )
    bad: list[str] = []
    for k in range(2, model.njoints):
        short = model.joints[k].shortname()
        name = model.names[k]
        if short in _ALIGNED:
            kind, axis = _ALIGNED[short]
            specs.append(JointSpec(k, kind, (name,), axis))
        elif short in _UNALIGNED:
            u = np.asarray(model.joints[k].extract().axis, dtype=float)
            u = u / np.linalg.norm(u)
            specs.append(JointSpec(k, _UNALIGNED[short], (name,), (u[0], u[1], u[2])))
        else:
            bad.append(f"{name} ({short})")
    if bad:
        raise UnsupportedJointError(
            bad, "MJCF export supports 1-DoF revolute and prismatic arm joints only"
        )
    return tuple(specs)


def _num(x: float) -> str:
    """Shortest text that reads back as the same double (``1`` for 1.0, no ``-0``)."""
    value = float(x) + 0.0
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def _vec(values: Sequence[float] | np.ndarray) -> str:
    return " ".join(_num(v) for v in values)


def _short(values: Sequence[float] | np.ndarray) -> str:
    """Visual-only numbers: six significant digits are plenty."""
    return " ".join(f"{float(v) + 0.0:.6g}" for v in values)


def _quat_wxyz(R: np.ndarray) -> np.ndarray | None:
    """MuJoCo quaternion ``(w, x, y, z)`` of a rotation, or None for the identity."""
    if np.array_equal(R, np.eye(3)):
        return None
    x, y, z, w = pin.Quaternion(np.asarray(R)).normalized().coeffs()
    quat = np.array([w, x, y, z])
    return -quat if w < 0 else quat


def _place(elem: ET.Element, M: pin.SE3) -> None:
    t = np.asarray(M.translation)
    if np.any(t != 0):
        elem.set("pos", _vec(t))
    quat = _quat_wxyz(np.asarray(M.rotation))
    if quat is not None:
        elem.set("quat", _vec(quat))


def _unique(names: Sequence[str]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for name in names:
        count = seen.get(name, 0)
        seen[name] = count + 1
        out.append(name if count == 0 else f"{name}_{count}")
    return out


def to_mjcf(
    robot: FreeFloatingRobot,
    *,
    name: str | None = None,
    timestep: float = 1e-3,
    visual: bool = True,
    actuators: bool = True,
) -> str:
    """Write a robot as an MJCF model (see the module docstring for the mapping).

    The MJCF bodies are named after the robot's bodies (:attr:`~dffsm.model.robot.
    FreeFloatingRobot.body_names`), the joints after the Pinocchio joints (the
    planar root becomes ``<root>_x``, ``<root>_y``, ``<root>_yaw``), and the end
    effectors are sites named after their frames.

    Args:
        robot: The robot (nominal or perturbed).
        name: Model name (default: the robot's URDF name or its source file).
        timestep: ``option/timestep`` [s] (only for users who step the model
            with ``mj_step``; the RK4 integrator is selected).
        visual: Add visual-only geoms (capsules along the links, spheres at the
            CoMs, scaled to the body's inertia for the base).
        actuators: Add a unit-gear ``motor`` per arm joint.

    Returns:
        The MJCF text (UTF-8 XML).

    Raises:
        UnsupportedJointError: See :func:`joint_specs`.
        InvalidParameterError: If ``timestep`` is not positive.
    """
    if not (np.isfinite(timestep) and timestep > 0):
        raise InvalidParameterError("timestep", timestep, "must be a positive time step [s]")
    model = robot.model
    specs = joint_specs(model)
    body_names = _unique(robot.body_names)
    if name is None:
        name = _urdf_name(robot.urdf) or Path(robot.source).name.split(".")[0] or "dffsm"

    root = _mjcf_header(robot, name, timestep)
    worldbody = ET.SubElement(root, "worldbody")

    children: dict[int, list[int]] = {k: [] for k in range(model.njoints)}
    for k in range(1, model.njoints):
        children[model.parents[k]].append(k)
    sites: dict[int, list[tuple[str, pin.SE3]]] = {k: [] for k in range(model.njoints)}
    for ee, fid in zip(robot.end_effectors, robot.frame_ids, strict=True):
        frame = model.frames[fid]
        sites[frame.parentJoint].append((ee, frame.placement))
    spec_of = {s.index: s for s in specs}
    palette = ("0.75 0.75 0.78 1", "0.20 0.55 0.95 1", "0.95 0.45 0.20 1", "0.4 0.8 0.4 1")

    def add_body(parent: ET.Element, k: int, colour: str) -> None:
        body = ET.SubElement(parent, "body", name=body_names[k - 1])
        _place(body, model.jointPlacements[k])
        spec = spec_of[k]
        if spec.kind == "planar":
            x, y, yaw = spec.names
            ET.SubElement(body, "joint", name=x, type="slide", axis="1 0 0")
            ET.SubElement(body, "joint", name=y, type="slide", axis="0 1 0")
            ET.SubElement(body, "joint", name=yaw, type="hinge", axis="0 0 1")
        elif spec.kind == "free":
            ET.SubElement(body, "freejoint", name=spec.names[0])
        else:
            kind = "slide" if spec.kind == "slide" else "hinge"
            ET.SubElement(body, "joint", name=spec.names[0], type=kind, axis=_vec(spec.axis))
        Y = model.inertias[k]
        inertia = np.asarray(Y.inertia)
        # fullinertia = "ixx iyy izz ixy ixz iyz", about the CoM, body axes
        full = [inertia[i, j] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]
        ET.SubElement(
            body,
            "inertial",
            pos=_vec(np.asarray(Y.lever)),  # required by MJCF, even at the origin
            mass=_num(Y.mass),
            fullinertia=_vec(full),
        )
        if visual:
            _visual_geoms(body, model, k, children[k], sites[k], colour)
        for site_name, placement in sites[k]:
            site = ET.SubElement(body, "site", name=site_name)
            _place(site, placement)
        for c, child in enumerate(children[k]):
            add_body(body, child, palette[1 + c % 3] if k == 1 else colour)

    for k in children[0]:
        add_body(worldbody, k, palette[0])
    if actuators:
        act = ET.SubElement(root, "actuator")
        for spec in specs[1:]:
            ET.SubElement(act, "motor", name=spec.names[0], joint=spec.names[0])
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def _mjcf_header(robot: FreeFloatingRobot, name: str, timestep: float) -> ET.Element:
    """The ``<mujoco>`` root: compiler, option and defaults as dffsm's physics needs them."""
    root = ET.Element("mujoco", model=name)
    root.append(
        ET.Comment(
            f" generated by dffsm from {robot.source} ({robot.root} root, {robot.n} arm joints):"
            " bodies = Pinocchio joints, frames = joint placements, inertias = model.inertias;"
            " zero gravity, no contacts, damping, armature or limits "
        )
    )
    ET.SubElement(
        root,
        "compiler",
        angle="radian",
        autolimits="true",
        inertiafromgeom="false",
        balanceinertia="false",
        boundmass="0",
        boundinertia="0",
    )
    option = ET.SubElement(
        root, "option", timestep=_num(timestep), gravity="0 0 0", integrator="RK4"
    )
    ET.SubElement(option, "flag", contact="disable")
    default = ET.SubElement(root, "default")
    ET.SubElement(
        default,
        "joint",
        damping="0",
        armature="0",
        frictionloss="0",
        stiffness="0",
        limited="false",
    )
    ET.SubElement(default, "geom", contype="0", conaffinity="0", group="1", density="0")
    ET.SubElement(default, "site", group="2", size="0.01")
    ET.SubElement(default, "motor", ctrllimited="false", gear="1")
    return root


def _visual_geoms(
    body: ET.Element,
    model: pin.Model,
    k: int,
    children: Sequence[int],
    sites: Sequence[tuple[str, pin.SE3]],
    colour: str,
) -> None:
    Y = model.inertias[k]
    com = _short(np.asarray(Y.lever))
    if k == 1:
        # the base: a translucent sphere with its mean inertia, I = 2/5 m r^2
        mean = float(np.trace(np.asarray(Y.inertia))) / 3.0
        radius = float(np.sqrt(2.5 * mean / max(float(Y.mass), 1e-12)))
        rgba = "0.75 0.75 0.78 0.5"
        ET.SubElement(body, "geom", type="sphere", size=_short([radius]), pos=com, rgba=rgba)
        return
    size = _short([1.4 * _LINK_RADIUS])
    ET.SubElement(body, "geom", type="sphere", size=size, pos=com, rgba=colour)
    ends = [np.asarray(model.jointPlacements[c].translation) for c in children]
    ends += [np.asarray(p.translation) for _, p in sites]
    for end in ends:
        if float(np.linalg.norm(end)) > 1e-6:
            ET.SubElement(
                body,
                "geom",
                type="capsule",
                fromto=_short(np.concatenate([np.zeros(3), end])),
                size=_short([_LINK_RADIUS]),
                rgba=colour,
            )


def _urdf_name(urdf: str) -> str | None:
    try:
        return ET.fromstring(urdf).get("name")
    except ET.ParseError:
        return None


def export_mjcf_command(
    robot: str | FreeFloatingRobot,
    output: str,
    root: str | None = None,
    xacro_args: Mapping[str, object] | None = None,
    *,
    end_effectors: Sequence[str] | None = None,
) -> int:
    """``dffsm export-mjcf ROBOT -o FILE [--root ROOT]``: write a robot's MJCF.

    Loads the robot like ``dffsm info`` does, writes :func:`to_mjcf` atomically
    (a temporary file renamed into place) and, when MuJoCo is installed,
    compiles the file to check it, printing its ``nq``/``nv``.

    Args:
        robot: A URDF/xacro file or a shipped robot name (``paper``, ``dual-ur5``),
            or a loaded robot (the next three arguments are then unused).
        output: The ``.xml`` file to write (parent folders are created).
        root: ``"planar"`` or ``"free-flyer"``, or None for the robot's default.
        xacro_args: xacro argument values (empty or None for none).
        end_effectors: End-effector frame names (become sites).

    Returns:
        0 on success.

    Raises:
        DffsmError: A subclass naming what is wrong (robot loading, an
            unsupported joint, or :class:`MjcfError` if MuJoCo rejects the model
            or the file cannot be written).
    """
    loaded = (
        robot
        if isinstance(robot, FreeFloatingRobot)
        else load_robot(
            robot,
            root=root,
            end_effectors=end_effectors,
            xacro_args=dict(xacro_args or {}) or None,
        )
    )
    text = to_mjcf(loaded)
    check = ""
    try:
        import mujoco
    except ImportError:
        check = " (not compiled: mujoco is not installed)"
    else:
        try:
            mj = mujoco.MjModel.from_xml_string(text)
        except ValueError as exc:
            raise MjcfError(f"MuJoCo rejects the MJCF of {loaded.source}: {exc}") from exc
        check = f" (MuJoCo {mujoco.__version__}: nq {mj.nq}, nv {mj.nv}, {mj.nbody - 1} bodies)"
    path = Path(output)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, lambda fh: fh.write(text))
    except OSError as exc:
        raise MjcfError(f"cannot write {path}: {exc}") from exc
    print(f"wrote {path}: {loaded.source}, {loaded.root} root, {loaded.n} arm joints{check}")
    return 0
