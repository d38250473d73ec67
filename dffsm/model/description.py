"""Robot descriptions: URDF and xacro files read into URDF text, arms composed on a base.

Nothing here knows about dynamics; it turns files into checked URDF text that
:mod:`dffsm.model.robot` hands to Pinocchio.
"""

from __future__ import annotations

import math
import re
import sys
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import numpy as np

from .._stderr import capture_stderr
from ..exceptions import RobotDescriptionError, XacroArgumentError
from .validation import check_description, parse_xml

__all__ = [
    "ArmMount",
    "compose_robot",
    "example_robot_data_dir",
    "package_dirs",
    "read_description",
    "resolve_package_uri",
    "robots_dir",
]

_XACRO_NS = "http://www.ros.org/wiki/xacro"
URDF_SUFFIXES = (".urdf", ".xacro", ".urdf.xacro")


def robots_dir() -> Path:
    """Folder holding the robot descriptions shipped with dffsm.

    Returns:
        ``dffsm/_robots`` in an installed wheel, else the repository's ``robots/``.
    """
    here = Path(__file__).resolve().parent.parent  # the dffsm package
    for candidate in (here / "_robots", here.parent / "robots"):
        if candidate.is_dir():
            return candidate
    raise RobotDescriptionError(
        "the shipped robot descriptions are missing; reinstall dffsm", str(here / "_robots")
    )


def example_robot_data_dir() -> Path:
    """Share folder of the ``example-robot-data`` package (it holds ``robots/``).

    Returns:
        The folder that ``package://example-robot-data/...`` URIs resolve against.

    Raises:
        RobotDescriptionError: If the package is not installed.
    """
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError as exc:
        raise RobotDescriptionError(
            "example-robot-data is not installed: pip install example-robot-data",
            "example-robot-data",
        ) from exc
    for sub in ("cmeel.prefix/share/example-robot-data", "share/example-robot-data"):
        path = Path(str(dist.locate_file(sub)))
        if (path / "robots").is_dir():
            return path
    raise RobotDescriptionError(
        "example-robot-data is installed but its robots/ folder was not found",
        str(dist.locate_file("")),
    )


def package_dirs() -> list[Path]:
    """The folders a ``package://NAME/...`` URI is looked up in, in order.

    ``ROS_PACKAGE_PATH``'s entries (each holds package folders), then
    example-robot-data's share folder, whose ``example-robot-data/robots/...``
    is what that package's own URDFs refer to.

    Returns:
        The folders that exist.
    """
    import os

    dirs = [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    try:
        dirs.append(example_robot_data_dir().parent)
    except RobotDescriptionError:
        pass
    return [d for d in dirs if d.is_dir()]


def resolve_package_uri(uri: str) -> Path:
    """The file a ``package://NAME/path`` URI names, as ROS resolves it.

    Args:
        uri: The URI, e.g. ``package://example-robot-data/robots/baxter_description/urdf/baxter.urdf``.

    Returns:
        The file.

    Raises:
        RobotDescriptionError: If the URI is not ``package://NAME/path`` with a
            relative path that stays in the package, or no package folder holds
            it (the message lists where it looked).
    """
    # Path("package://x") collapses to "package:/x": take either
    scheme, sep, rest = uri.partition(":/")
    rest = rest.lstrip("/")
    name, _, inner = rest.partition("/")
    parts = Path(inner).parts
    if scheme != "package" or not sep or not name or not inner or ".." in parts:
        raise RobotDescriptionError(
            f"{uri}: write package://NAME/path/in/package, with no '..' in the path", uri
        )
    tried = []
    for folder in package_dirs():
        candidate = folder / name / inner
        tried.append(str(folder))
        if candidate.is_file():
            return candidate
    where = ", ".join(tried) or "nowhere: set ROS_PACKAGE_PATH or install example-robot-data"
    raise RobotDescriptionError(f"{uri} was not found; looked in {where}", uri)


def declared_xacro_args(path: Path) -> list[str]:
    """Names of the ``<xacro:arg>`` elements declared in a xacro file.

    Args:
        path: The xacro file.

    Returns:
        The declared argument names, in file order.
    """
    root = parse_xml(_read_text(path), str(path))
    return [el.get("name", "") for el in root.iter(f"{{{_XACRO_NS}}}arg")]


def read_description(path: str | Path, xacro_args: Mapping[str, object] | None = None) -> str:
    """Read a URDF or xacro file into URDF text, checked for physical inertias.

    Args:
        path: A ``.urdf``, ``.xacro`` or ``.urdf.xacro`` file, or a ``package://``
            URI (:func:`resolve_package_uri`).
        xacro_args: Values for the xacro arguments (xacro files only); values are
            turned into strings, lists and tuples into space-separated ones.

    Returns:
        The URDF XML text.

    Raises:
        RobotDescriptionError: If the file is missing, has another suffix, is not
            a ``<robot>`` document, or xacro fails.
        XacroArgumentError: If an argument is not declared in the file.
        InertiaError: If a link has a negative mass or a mass or inertia beyond the bounds.
    """
    if str(path).startswith("package:/"):
        path = resolve_package_uri(str(path))
    path = Path(path)
    name = path.name.lower()
    try:
        exists = path.is_file()
    except OSError as exc:  # a name too long for the file system, ...
        raise RobotDescriptionError(
            f"robot description {path}: {exc.strerror or exc}", str(path)
        ) from exc
    if not exists:
        raise RobotDescriptionError(f"robot description {path} does not exist", str(path))
    if name.endswith(".xacro"):
        text = _expand_xacro(path, xacro_args or {})
    elif name.endswith(".urdf"):
        if xacro_args:
            raise RobotDescriptionError(
                f"{path} is plain URDF: xacro arguments {sorted(xacro_args)} cannot apply; "
                "pass a .xacro file or drop xacro_args",
                str(path),
            )
        text = _read_text(path)
    else:
        raise RobotDescriptionError(
            f"{path} is not a robot description: expected a file ending in "
            + ", ".join(URDF_SUFFIXES),
            str(path),
        )
    check_description(text, str(path))
    return text


def _expand_xacro(path: Path, args: Mapping[str, object]) -> str:
    valid = declared_xacro_args(path)
    for key in args:
        if key not in valid:
            raise XacroArgumentError(str(path), key, valid)
    subargs = {k: _xacro_value(path, k, v) for k, v in args.items()}
    try:
        from xacrodoc import XacroDoc
    except ImportError as exc:  # pragma: no cover - a declared dependency
        raise RobotDescriptionError(
            "xacro needs xacrodoc: pip install xacrodoc", str(path)
        ) from exc
    with capture_stderr() as printed:
        try:
            doc = XacroDoc.from_file(str(path), subargs=subargs, resolve_packages=False)
            text = str(doc.to_urdf_string())
        except Exception as exc:  # xacro raises many unrelated types
            failure: Exception | None = exc
        else:
            failure = None
    if failure is None:
        if printed.text:  # xacro's warnings on a file that did expand: pass them on
            sys.stderr.write(printed.text)
        return text
    # xacro's message goes on with the chain of expressions it was evaluating, a line each
    first = (str(failure).strip().splitlines() or [type(failure).__name__])[0].strip()
    error = RobotDescriptionError(f"xacro failed on {path}: {first}", str(path))
    error.detail = f"{printed.text}{failure}"
    raise error from failure


#: What a xacro argument may hold: numbers, lists of them, plain words and paths. xacro
#: pastes arguments into Python expressions (the shipped robot does, inside quotes), so
#: quotes, brackets, parentheses, ``$`` and the like would let a scenario run code.
_SAFE_XACRO_VALUE = re.compile(r"[A-Za-z0-9_.+\-/: \t]*")


def _xacro_value(path: Path, key: str, value: object) -> str:
    """The string xacro gets for one argument, refused unless it is plain data."""
    if isinstance(value, (list, tuple, np.ndarray)):
        items = list(value)
        if not all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
                   for v in items):  # fmt: skip
            raise RobotDescriptionError(
                f"xacro argument {key}={value!r}: a list must hold numbers only", str(path)
            )
        text = " ".join(repr(float(v)) for v in items)
    elif isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, (int, float)):
        text = repr(float(value)) if isinstance(value, float) else str(value)
    elif isinstance(value, str):
        text = value
    else:
        raise RobotDescriptionError(
            f"xacro argument {key}={value!r}: give a number, a list of numbers or a string",
            str(path),
        )
    if not _SAFE_XACRO_VALUE.fullmatch(text) or "__" in text:
        raise RobotDescriptionError(
            f"xacro argument {key}={text!r}: only numbers, lists of numbers, plain words and "
            "paths are accepted (no quotes, brackets, parentheses or $): xacro evaluates its "
            "arguments as Python",
            str(path),
        )
    bad = [t for t in text.split() if _is_float(t) and not math.isfinite(float(t))]
    if bad:
        raise RobotDescriptionError(
            f"xacro argument {key}={text!r}: {bad[0]} is not a finite number", str(path)
        )
    return text


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _read_text(path: Path) -> str:
    """A description file's text, refused with the offending byte unless it is UTF-8."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise RobotDescriptionError(
            f"cannot read {path}: {exc.strerror or exc}", str(path)
        ) from exc
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise RobotDescriptionError(
            f"{path} is not UTF-8 (byte 0x{raw[exc.start]:02x} at offset {exc.start}); "
            "re-save it as UTF-8",
            str(path),
        ) from None


@dataclass(frozen=True)
class ArmMount:
    """One arm to mount on a composed robot's base.

    Attributes:
        urdf: The arm's URDF or xacro file.
        prefix: Prepended to every link and joint name of the arm (e.g. ``"a_"``).
        tip: Link of the arm (unprefixed name) that carries the end effector.
        ee: Name of the end-effector link added at the tip (e.g. ``"a_ee"``).
        xyz: Mount position of the arm's root link in the base frame [m].
        rpy: Mount orientation (roll, pitch, yaw) in the base frame [rad].
        tip_offset: Position of the end effector in the tip link's frame [m].
        xacro_args: Arguments when ``urdf`` is a xacro file.
    """

    urdf: str | Path
    prefix: str
    tip: str
    ee: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tip_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    xacro_args: Mapping[str, object] = field(default_factory=dict)


def compose_robot(
    arms: Sequence[ArmMount],
    *,
    name: str = "dual_arm",
    base_size: tuple[float, float, float] = (1.0, 1.0, 1.0),
    base_mass: float = 100.0,
    base_inertia: tuple[float, float, float] | None = None,
) -> str:
    """Mount arms from their own URDF files on a box-shaped base.

    Every link and joint of an arm is renamed with its prefix, so the same arm
    can be mounted twice; the arm's root link is fixed to the base at the mount.
    Links without an ``<inertial>`` stay massless frames. ``package://`` mesh
    URIs are kept as they are.

    Args:
        arms: The arms, in the order their joints should appear.
        name: The composed robot's name.
        base_size: Box edge lengths [m] (visual geometry and default inertia).
        base_mass: Base mass [kg].
        base_inertia: Principal inertias (ixx, iyy, izz) about the base CoM
            [kg m^2]; by default those of a uniform box.

    Returns:
        URDF text of the composed robot; its root link is ``base``.

    Raises:
        RobotDescriptionError: If an arm file cannot be read, a tip link does
            not exist, or two arms produce the same names.
    """
    sx, sy, sz = base_size
    if base_inertia is None:
        base_inertia = (
            base_mass * (sy**2 + sz**2) / 12,
            base_mass * (sx**2 + sz**2) / 12,
            base_mass * (sx**2 + sy**2) / 12,
        )
    robot = ET.Element("robot", name=name)
    ET.SubElement(robot, "material", name="base_grey").append(
        ET.Element("color", rgba="0.75 0.75 0.78 1.0")
    )
    base = ET.SubElement(robot, "link", name="base")
    inertial = ET.SubElement(base, "inertial")
    ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(float(base_mass)))
    ixx, iyy, izz = (repr(float(v)) for v in base_inertia)
    ET.SubElement(inertial, "inertia", ixx=ixx, ixy="0", ixz="0", iyy=iyy, iyz="0", izz=izz)
    visual = ET.SubElement(base, "visual")
    ET.SubElement(visual, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(ET.SubElement(visual, "geometry"), "box", size=f"{sx} {sy} {sz}")
    ET.SubElement(visual, "material", name="base_grey")

    # URDF keeps link and joint names apart: z1 has a link and a joint named gripperStator
    names: dict[str, set[str]] = {"link": {"base"}, "joint": set()}
    materials: set[str] = {"base_grey"}
    for arm in arms:
        source = str(arm.urdf)
        arm_root = parse_xml(read_description(arm.urdf, arm.xacro_args or None), source)
        link_names = [el.get("name", "") for el in arm_root.findall("link")]
        if arm.tip not in link_names:
            raise RobotDescriptionError(
                f"tip link {arm.tip!r} is not in {source}; its links are: " + ", ".join(link_names),
                source,
            )
        children = {j.find("child").get("link") for j in arm_root.findall("joint")}  # type: ignore[union-attr]
        roots = [n for n in link_names if n not in children]
        if len(roots) != 1:
            raise RobotDescriptionError(
                f"{source} must be one tree with one root link, found roots {roots}", source
            )
        for el in arm_root:
            if el.tag in ("link", "joint"):
                el.set("name", arm.prefix + el.get("name", ""))
                for ref in ("parent", "child"):
                    sub = el.find(ref)
                    if sub is not None:
                        sub.set("link", arm.prefix + sub.get("link", ""))
                _claim(names[el.tag], el.tag, el.get("name", ""), source)
                robot.append(el)
            elif el.tag == "material" and el.get("name") not in materials:
                # the same arm mounted twice brings the same materials: keep one
                materials.add(el.get("name", ""))
                robot.append(el)
        _claim(names["joint"], "joint", f"{arm.prefix}mount", source)
        _claim(names["joint"], "joint", f"{arm.ee}_joint", source)
        _claim(names["link"], "link", arm.ee, source)
        mount = ET.SubElement(robot, "joint", name=f"{arm.prefix}mount", type="fixed")
        ET.SubElement(mount, "parent", link="base")
        ET.SubElement(mount, "child", link=arm.prefix + roots[0])
        ET.SubElement(mount, "origin", xyz=_vec(arm.xyz), rpy=_vec(arm.rpy))
        tip = ET.SubElement(robot, "joint", name=f"{arm.ee}_joint", type="fixed")
        ET.SubElement(tip, "parent", link=arm.prefix + arm.tip)
        ET.SubElement(tip, "child", link=arm.ee)
        ET.SubElement(tip, "origin", xyz=_vec(arm.tip_offset), rpy="0 0 0")
        ET.SubElement(robot, "link", name=arm.ee)
    ET.indent(robot)
    return ET.tostring(robot, encoding="unicode")


def _claim(taken: set[str], kind: str, name: str, source: str) -> None:
    """Add a link or joint name to those of the composed robot, refusing a second use."""
    if name in taken:
        raise RobotDescriptionError(
            f"{kind} name {name!r} occurs twice in the composed robot (from {source}); give "
            "each arm its own prefix, and end effectors names of their own",
            source,
        )
    taken.add(name)


def _vec(v: Sequence[float]) -> str:
    return " ".join(repr(float(x)) for x in v)
