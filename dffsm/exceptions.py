"""Exception types of dffsm.

Every error the package raises on bad input derives from :class:`DffsmError`,
so a caller can catch one type. Each subclass keeps the offending values as
attributes, so a program can react to them without parsing the message.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

__all__ = [
    "DffsmError",
    "DffsmWarning",
    "EndEffectorError",
    "InertiaError",
    "InvalidOptionError",
    "InvalidParameterError",
    "RobotDescriptionError",
    "ScenarioError",
    "ShapeError",
    "UnknownNameError",
    "UnsupportedJointError",
    "UnsupportedRunError",
    "XacroArgumentError",
]


class DffsmError(Exception):
    """Root of every error raised by dffsm on bad input or a failed run.

    Attributes:
        detail: Longer text behind the one-line message (a library's own output, the
            full text of the error it wraps); ``dffsm --verbose`` prints it.
    """

    detail: str = ""


class RobotDescriptionError(DffsmError):
    """A robot description file cannot be read as URDF or xacro.

    Attributes:
        path: The file (or ``"<string>"`` for in-memory text).
    """

    def __init__(self, message: str, path: str) -> None:
        """Keep the path beside the message."""
        super().__init__(message)
        self.path = path


class XacroArgumentError(RobotDescriptionError):
    """A xacro argument was given that the file does not declare.

    Attributes:
        name: The unknown argument.
        valid: The arguments the file declares.
    """

    def __init__(self, path: str, name: str, valid: Sequence[str]) -> None:
        """Build the message from the unknown name and the declared ones."""
        super().__init__(
            f"xacro argument {name!r} is not declared in {path}; "
            f"declared arguments: {', '.join(sorted(valid)) or '(none)'}",
            path,
        )
        self.name = name
        self.valid = tuple(valid)


class InertiaError(RobotDescriptionError):
    """A body whose mass or rotational inertia is not physical.

    Attributes:
        body: The body: its link name (the first URDF link of a merged body).
        mass: Its mass [kg].
        eigenvalues: Eigenvalues of its rotational inertia about the CoM [kg m^2].
        links: The URDF links merged into the body by fixed or locked joints
            (empty for one link as it is in the file).
    """

    def __init__(
        self,
        path: str,
        body: str,
        mass: float,
        eigenvalues: Iterable[float],
        why: str,
        links: Iterable[str] = (),
        hint: str = "",
    ) -> None:
        """Build the message from the body and what is wrong with it."""
        eig = tuple(float(e) for e in eigenvalues)
        merged = tuple(links)
        where = f"body {body!r}"
        if len(merged) > 1:
            more = f", ... ({len(merged)} in all)" if len(merged) > 6 else ""
            shown = ", ".join(merged[:6]) + more
            where += f" (links {shown} merged)"
        super().__init__(
            f"{where} in {path}: {why} (mass {mass:g} kg, inertia eigenvalues "
            f"{', '.join(f'{e:g}' for e in eig)} kg m^2); a body needs a positive mass and "
            "a positive-definite inertia satisfying the triangle inequality, or neither mass "
            "nor inertia" + (f"; {hint}" if hint else ""),
            path,
        )
        self.body = body
        self.mass = mass
        self.eigenvalues = eig
        self.links = merged


class UnknownNameError(DffsmError, LookupError):
    """A frame, link or joint name that the robot does not have.

    Attributes:
        kind: What was looked up (``"frame"``, ``"link"``, ...).
        name: The name asked for.
        available: The names there are.
    """

    def __init__(self, kind: str, name: str, available: Sequence[str], where: str = "") -> None:
        """Build the message listing the names there are (``where``: the key that gave the name)."""
        given = f" (in {where})" if where else ""
        super().__init__(
            f"no {kind} named {name!r}{given}; the {kind}s are: {', '.join(available) or '(none)'}"
        )
        self.kind = kind
        self.name = name
        self.available = tuple(available)

    def __str__(self) -> str:
        """Plain message (LookupError would quote it)."""
        return str(self.args[0])


class EndEffectorError(UnknownNameError):
    """An end-effector frame the robot does not have; offers each arm's tool frames.

    Attributes:
        source: The robot file.
        candidates: First joint of each arm -> its leaf frames (the likely tools).
        given: Whether the names were given (else ``a_ee, b_ee`` were assumed).
        suggestion: The one leaf per arm, when every arm has exactly one, else None.
    """

    def __init__(
        self,
        source: str,
        name: str,
        candidates: Mapping[str, Sequence[str]],
        available: Sequence[str],
        *,
        given: bool,
    ) -> None:
        """Build the message from the candidates rather than from every frame."""
        super().__init__("frame", name, available)
        self.source = source
        self.candidates = {arm: tuple(frames) for arm, frames in candidates.items()}
        self.given = given
        unique = [frames[0] for frames in self.candidates.values() if len(frames) == 1]
        ok = len(unique) == len(self.candidates) >= 2
        self.suggestion: tuple[str, ...] | None = tuple(unique) if ok else None
        arms = "; ".join(
            f"arm from {arm}: {', '.join(frames)}" for arm, frames in self.candidates.items()
        )
        what = f"no frame named {name!r}" if given else f"no end effectors given and no {name!r}"
        hint = f" (e.g. {','.join(self.suggestion)})" if self.suggestion else ""
        self.args = (
            f"{what} in {source}; candidate tool frames (the leaf frames of each arm): "
            f"{arms or '(none)'}; name them with [robot] end_effectors = [...] or "
            f"--end-effectors A,B{hint}",
        )


class DffsmWarning(UserWarning):
    """Something a run can go on with but a user should know (e.g. a joint past its limit)."""


class InvalidOptionError(DffsmError, ValueError):
    """An option has a value outside its valid set.

    Attributes:
        option: The option's name.
        value: The value given.
        valid: The values allowed.
    """

    def __init__(self, option: str, value: object, valid: Sequence[object]) -> None:
        """Build the message listing the valid values."""
        super().__init__(
            f"{option}={value!r} is not supported; choose one of: "
            + ", ".join(repr(v) for v in valid)
        )
        self.option = option
        self.value = value
        self.valid = tuple(valid)


class InvalidParameterError(DffsmError, ValueError):
    """A parameter's value breaks its rule: out of its range, mostly, or of the wrong kind.

    Attributes:
        name: The parameter.
        value: The value given.
    """

    def __init__(self, name: str, value: object, why: str) -> None:
        """Build the message from the parameter, its value and the rule it breaks."""
        super().__init__(f"{name}={value!r}: {why}")
        self.name = name
        self.value = value


class ShapeError(DffsmError, ValueError):
    """An array does not have the shape the call needs.

    Attributes:
        name: The argument.
        expected: The shape needed.
        actual: The shape given.
    """

    def __init__(self, name: str, expected: tuple[int, ...], actual: tuple[int, ...]) -> None:
        """The message names the argument, then the shape given and the one expected."""
        super().__init__(f"{name} has shape {actual}, expected {expected}")
        self.name = name
        self.expected = expected
        self.actual = actual


class UnsupportedJointError(DffsmError):
    """A joint type that an algorithm cannot handle.

    Attributes:
        joints: The offending joint names.
    """

    def __init__(self, joints: Sequence[str], why: str) -> None:
        """The message lists the joints, then ``why``: what the algorithm cannot do with them."""
        super().__init__(f"joints {', '.join(joints)}: {why}")
        self.joints = tuple(joints)


class UnsupportedRunError(DffsmError):
    """A specialised path (the fused loop) was asked to run what it does not cover.

    Attributes:
        reason: What it does not cover, e.g. ``"the controller is 'ct-pd', not an ADSC"``.
    """

    def __init__(self, reason: str) -> None:
        """Say it is the fused loop that refuses, so ``reason`` need only say what it lacks."""
        super().__init__(f"the fused loop does not cover this run: {reason}")
        self.reason = reason


class ScenarioError(DffsmError):
    """A scenario file or table that is not valid.

    Attributes:
        where: The table or key at fault (e.g. ``"observer.lambda_9"``).
    """

    def __init__(self, where: str, message: str) -> None:
        """Prefix the message with the place."""
        super().__init__(f"{where}: {message}")
        self.where = where
