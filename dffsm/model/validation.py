"""Physical checks of a robot description, before and after Pinocchio reads it.

:func:`check_description` reads every number the dynamics depend on (inertial
origins, masses, inertias, joint origins and axes) itself, so a bad one is
named with its link or joint and attribute instead of surfacing as urdfdom's
C++ text or as a silently wrong model. Whether a body is physical is asked of
the bodies the dynamics use, after Pinocchio has merged each fixed-joint link
into its parent (:func:`check_inertia`); :func:`check_mass_matrix` then asks
whether the robot's inertia matrix is positive definite.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

from ..exceptions import InertiaError, RobotDescriptionError

__all__ = [
    "MAX_INERTIA",
    "MAX_MASS",
    "MAX_OFFSET",
    "check_description",
    "check_inertia",
    "check_mass_matrix",
    "inertia_problem",
    "merged_links",
    "parse_xml",
]

#: Largest body mass accepted [kg]. The heaviest spacecraft ever flown, the ISS, is
#: 4.2e5 kg; a manipulator body beyond 1e6 kg is a typo or a unit error, and masses
#: like 1e300 overflow the inertia matrix (it loses definiteness in round-off).
MAX_MASS = 1e6

#: Largest principal inertia accepted [kg m^2]. The ISS's are about 1e8 kg m^2.
MAX_INERTIA = 1e9

#: Largest offset accepted in an ``<origin xyz>`` [m]: no joint or CoM of one robot
#: lies a kilometre from its parent frame.
MAX_OFFSET = 1e3

#: An axis shorter than this is taken as no axis (urdfdom would normalise noise).
MIN_AXIS_NORM = 1e-6

#: Relative slack of the triangle inequality: a thin rod or plate meets it with equality,
#: which round-off must not turn into a refusal.
TRIANGLE_TOL = 1e-9

#: The problems :func:`~dffsm.model.repair.nearest_physical_inertia` can mend: the
#: rotational inertia alone is off, the mass is sound.
MASSLESS_WITH_INERTIA = "zero mass with a non-zero inertia"
NOT_POSITIVE_DEFINITE = "the inertia is not positive definite"
BREAKS_TRIANGLE = "the inertia breaks the triangle inequality"

#: Condition number of the inertia matrix beyond which it counts as singular:
#: double precision then leaves no correct digit in a solve with it.
MAX_CONDITION = 1e14


def _numbers(
    el: ET.Element, attr: str, count: int, where: str, source: str, default: str, unit: str
) -> np.ndarray:
    """The ``count`` finite numbers of one attribute, or an error naming it."""
    raw = el.get(attr, default)
    tokens = raw.split()
    if len(tokens) != count:
        raise RobotDescriptionError(
            f"{source}: {where} <{el.tag} {attr}={raw!r}> has {len(tokens)} values; "
            f"give {count} [{unit}]",
            source,
        )
    out = np.empty(count)
    for i, token in enumerate(tokens):
        try:
            out[i] = float(token)
        except ValueError:
            raise RobotDescriptionError(
                f"{source}: {where} <{el.tag} {attr}={raw!r}>: {token!r} is not a number [{unit}]",
                source,
            ) from None
        if not math.isfinite(out[i]):
            raise RobotDescriptionError(
                f"{source}: {where} <{el.tag} {attr}={raw!r}>: {token} is not a finite number "
                f"[{unit}]",
                source,
            )
    return out


def _check_origin(parent: ET.Element, where: str, source: str) -> None:
    origin = parent.find("origin")
    if origin is None:
        return
    xyz = _numbers(origin, "xyz", 3, where, source, "0 0 0", "m")
    _numbers(origin, "rpy", 3, where, source, "0 0 0", "rad")
    if np.abs(xyz).max() > MAX_OFFSET:
        raise RobotDescriptionError(
            f"{source}: {where} <origin xyz={origin.get('xyz')!r}> lies beyond "
            f"{MAX_OFFSET:g} m of its parent frame; give lengths in metres",
            source,
        )


def parse_xml(text: str, source: str) -> ET.Element:
    """The XML root of a description, with ElementTree's syntax error turned into dffsm's.

    Args:
        text: The text.
        source: Where it comes from (for the message).

    Returns:
        The root element.

    Raises:
        RobotDescriptionError: If the text is not well-formed XML.
    """
    try:
        return ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotDescriptionError(f"{source} is not well-formed XML: {exc}", source) from exc


def check_description(text: str, source: str = "<string>") -> ET.Element:
    """Check URDF text: a ``<robot>`` root, links with physical inertial data, sound joints.

    Args:
        text: URDF XML.
        source: Where it came from, for messages.

    Returns:
        The parsed root element.

    Raises:
        RobotDescriptionError: If the XML is malformed, the root element is not
            ``<robot>``, it has no links, or a number the dynamics need is not a
            finite number (naming the link or joint and the attribute), an origin is
            beyond :data:`MAX_OFFSET` or a joint axis has (near) zero length.
        InertiaError: If a link has a negative mass, a mass beyond :data:`MAX_MASS`
            or a principal inertia beyond :data:`MAX_INERTIA` (whether an inertia is
            physical is checked on the merged bodies, :func:`check_inertia`).
    """
    root = parse_xml(text, source)
    if root.tag != "robot":
        raise RobotDescriptionError(
            f"{source} is not URDF: its root element is <{root.tag}>, expected <robot>", source
        )
    links = root.findall("link")
    if not links:
        raise RobotDescriptionError(f"{source} has no <link> elements", source)
    for link in links:
        inertial = link.find("inertial")
        if inertial is not None:
            _check_inertial(inertial, link.get("name", "?"), source)
    for joint in root.findall("joint"):
        where = f"joint {joint.get('name', '?')!r}"
        _check_origin(joint, where, source)
        axis_el = joint.find("axis")
        if axis_el is not None and joint.get("type") not in ("fixed", "floating"):
            axis = _numbers(axis_el, "xyz", 3, where, source, "1 0 0", "unit vector")
            if not float(np.linalg.norm(axis)) >= MIN_AXIS_NORM:
                raise RobotDescriptionError(
                    f"{source}: {where} <axis xyz={axis_el.get('xyz')!r}> has zero length: "
                    "give the direction the joint turns or slides about",
                    source,
                )
    return root


def _check_inertial(inertial: ET.Element, body: str, source: str) -> None:
    """One link's numbers: finite, a mass that is not negative, within the bounds.

    Whether the inertia is physical is asked of the merged bodies instead
    (:func:`check_inertia` on the model): a sensor or a near-massless frame on a
    fixed joint is added to its parent before the dynamics see it, and it is the
    sum that must be physical.
    """
    where = f"link {body!r}"
    _check_origin(inertial, where, source)
    mass_el = inertial.find("mass")
    mass = 0.0
    if mass_el is not None:
        mass = float(_numbers(mass_el, "value", 1, where, source, "0", "kg")[0])
    inertia_el = inertial.find("inertia")
    inertia = np.zeros((3, 3))
    if inertia_el is not None:
        g = {
            k: float(_numbers(inertia_el, k, 1, where, source, "0", "kg m^2")[0])
            for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        }
        inertia = np.array(
            [
                [g["ixx"], g["ixy"], g["ixz"]],
                [g["ixy"], g["iyy"], g["iyz"]],
                [g["ixz"], g["iyz"], g["izz"]],
            ]
        )
    eig = np.linalg.eigvalsh(inertia)
    if mass < 0:
        raise InertiaError(source, body, mass, eig, "the mass is negative")
    if mass > MAX_MASS:
        raise InertiaError(
            source, body, mass, eig, f"the mass exceeds {MAX_MASS:g} kg (the ISS has 4.2e5 kg)"
        )
    if np.abs(eig).max() > MAX_INERTIA:
        raise InertiaError(
            source, body, mass, eig, f"a principal inertia exceeds {MAX_INERTIA:g} kg m^2"
        )


def inertia_problem(mass: float, inertia: np.ndarray) -> str | None:
    """What makes one body's mass and rotational inertia unphysical, if anything.

    A massless body (zero mass and zero inertia) is physical: URDFs build
    two- and three-axis joints from revolute joints with massless links between
    them. Whether the robot as a whole can move is :func:`check_mass_matrix`'s
    question.

    Args:
        mass: Mass [kg].
        inertia: 3x3 rotational inertia about the CoM [kg m^2].

    Returns:
        The reason in a few words, or None for a physical body.
    """
    if not (math.isfinite(mass) and np.all(np.isfinite(inertia))):
        return "the mass or inertia is not a finite number"
    eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    if mass < 0:
        return "the mass is negative"
    if mass > MAX_MASS:
        return f"the mass exceeds {MAX_MASS:g} kg (the ISS has 4.2e5 kg)"
    if mass == 0:
        return None if not np.any(inertia) else MASSLESS_WITH_INERTIA
    if not np.all(eig > 0):
        return NOT_POSITIVE_DEFINITE
    if eig.max() > MAX_INERTIA:
        return f"a principal inertia exceeds {MAX_INERTIA:g} kg m^2"
    if eig[0] + eig[1] < eig[2] - TRIANGLE_TOL * float(eig.max()):
        return BREAKS_TRIANGLE
    return None


def check_inertia(
    source: str, body: str, mass: float, inertia: np.ndarray, links: tuple[str, ...] = ()
) -> None:
    """Check one body's mass and rotational inertia about its CoM (:func:`inertia_problem`).

    Args:
        source: Where the body comes from, for the message.
        body: Body name.
        mass: Mass [kg].
        inertia: 3x3 rotational inertia about the CoM [kg m^2].
        links: The URDF links merged into the body (fixed or locked joints), for the
            message when there are several.

    Raises:
        InertiaError: If :func:`inertia_problem` finds a problem.
    """
    why = inertia_problem(mass, inertia)
    if why is None:
        return
    eig = (
        np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
        if np.all(np.isfinite(inertia))
        else np.full(3, np.nan)
    )
    repairable = why in (MASSLESS_WITH_INERTIA, NOT_POSITIVE_DEFINITE, BREAKS_TRIANGLE)
    hint = "repair_inertia=True ([robot] repair_inertia = true) replaces it by the nearest"
    hint += " physical inertia"
    raise InertiaError(source, body, mass, eig, why, links=links, hint=hint if repairable else "")


def merged_links(model: pin.Model) -> dict[int, tuple[str, ...]]:
    """The URDF links each moving body is made of, the one its joint moves first.

    Pinocchio adds a link on a fixed joint (and :func:`~dffsm.model.locking.lock_joints`
    a locked joint's links) to the body of the joint above it; the links stay as
    frames of that joint.

    Args:
        model: The model.

    Returns:
        Joint index -> its links, in frame order with the joint's own link first.
    """
    out: dict[int, list[str]] = {}
    for f in model.frames:
        if f.type != pin.FrameType.BODY:
            continue
        links = out.setdefault(f.parentJoint, [])
        if model.frames[f.parentFrame].type == pin.FrameType.JOINT and f.parentJoint > 0:
            links.insert(0, f.name)  # the link the joint itself moves
        else:
            links.append(f.name)
    return {k: tuple(v) for k, v in out.items()}


def check_mass_matrix(model: pin.Model, source: str) -> None:
    """The built model's joint-space inertia matrix must be positive definite.

    Checked at the neutral configuration (a joint that moves no mass, or moves
    it along no direction, makes it singular everywhere).

    Args:
        model: The Pinocchio model, root joint included.
        source: Where it came from, for the message.

    Raises:
        RobotDescriptionError: Naming the joint that contributes most to the
            smallest eigenvalue's direction, and the eigenvalues.
    """
    H = pin.crba(model, model.createData(), pin.neutral(model))
    H = 0.5 * (H + H.T)
    if not np.all(np.isfinite(H)):
        raise RobotDescriptionError(
            f"{source}: the inertia matrix M is not finite at the neutral configuration", source
        )
    eig, vec = np.linalg.eigh(H)
    if eig[0] > eig[-1] / MAX_CONDITION:
        return
    worst = int(np.argmax(np.abs(vec[:, 0])))
    joint = next(
        model.names[k]
        for k in range(1, model.njoints)
        if model.idx_vs[k] <= worst < model.idx_vs[k] + model.nvs[k]
    )
    raise RobotDescriptionError(
        f"{source}: the inertia matrix M is not positive definite at the neutral configuration "
        f"(eigenvalues {eig[0]:.3g} to {eig[-1]:.3g}); joint {joint!r} moves no mass along its "
        "axis: give its child link a mass and inertia, or fix the joint",
        source,
    )
