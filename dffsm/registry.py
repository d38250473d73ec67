"""The one registry of names: every family's members, and how a name finds its member.

Scenario validation, the command line's help and ``dffsm list``, sweeps, the
tuner, the benchmark, the figures a run draws and the smoke tests read the
names from here and nowhere else. A member is an :class:`Entry`: its name,
where its class (or function) lives as ``"module:Name"`` (imported on use, so
reading this module costs nothing), a one-line summary, and the keyword
arguments the name adds. A new member is one module and one line here.

Where a family takes them, a scenario may name a user's class instead of a
member: ``"path/to/file.py:Class"`` (relative to the scenario file) or
``"package.module:Class"`` (:mod:`dffsm.plugins`). :meth:`Family.add` registers
a member at run time (a package of one's own, a test).
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .exceptions import DffsmError, UnknownNameError
from .plugins import PluginError, is_plugin_spec, load_plugin

__all__ = [
    "ADAPTIVE_LAWS",
    "CONTROLLERS",
    "DISTURBANCES",
    "ENGINES",
    "FAMILIES",
    "FIGURES",
    "OBSERVERS",
    "ORIENTATIONS",
    "PATHS",
    "POST_CAPTURE",
    "Entry",
    "Family",
    "FigureEntry",
    "declared_tables",
    "PluginError",
    "added",
    "is_plugin_spec",
    "names",
    "resolve",
    "restore",
    "table_owner",
]


#: Scenario table -> (family, member name), filled on first use (see :func:`table_owner`).
_OWNERS: dict[str, tuple[str, str]] = {}


def load_target(target: str) -> Any:
    """The object ``"module:Name"`` names, imported now.

    Args:
        target: ``"package.module:Name"``.

    Returns:
        The object.
    """
    module, _, name = target.partition(":")
    return getattr(importlib.import_module(module), name)


@dataclass(frozen=True)
class Entry:
    """A member of a family.

    Attributes:
        name: The registry name (what a scenario or the command line writes).
        target: ``"module:Name"`` of the implementing class or function, imported on use.
        summary: One line for the command line's help and the docs.
        options: Keyword arguments the class is made with for this name (the
            ADSC's ``observer`` and ``adapt``, say), on top of the scenario's.
    """

    name: str
    target: str
    summary: str
    options: Mapping[str, Any] = field(default_factory=dict)

    def load(self) -> Any:
        """The class or function :attr:`target` names, its module imported now if not yet."""
        return load_target(self.target)


@dataclass(frozen=True)
class FigureEntry(Entry):
    """A figure a run can draw.

    Attributes:
        applies: ``"module:function"`` of the test ``applies(result) -> bool`` of
            whether the result has what the figure shows (empty: every result).
        cost: About how long it takes to draw [s], to share figures between
            processes and to draw the costly ones first.
    """

    applies: str = ""
    cost: float = 0.5

    def applies_to(self, result: Any) -> bool:
        """Whether the figure has something to show for ``result``.

        Args:
            result: A :class:`~dffsm.results.Result`.

        Returns:
            The test's answer (True when the entry has none).
        """
        return True if not self.applies else bool(load_target(self.applies)(result))


class Family(Mapping[str, Entry]):
    """The members of one family, by name, in registry order.

    Args:
        key: The family's name, as messages say it (``"adaptive law"``).
        interface: ``"module:Class"`` of the class every member subclasses (None
            for a family of functions).
        entries: The built-in members.
        plugins: Whether a scenario may name a user's class instead.
        extra: Names that select no member (``"none"``: no observer).
        plugin_table: The scenario table of a plug-in's keyword parameters
            (``"controller_params"``), read by members that declare no table of their own.
    """

    def __init__(
        self,
        key: str,
        interface: str | None,
        entries: Iterable[Entry],
        *,
        plugins: bool = True,
        extra: tuple[str, ...] = (),
        plugin_table: str = "",
    ) -> None:
        """Register the built-ins through :meth:`add` (their names checked as a later one's)."""
        self.key, self.interface, self.plugins, self.extra = key, interface, plugins, extra
        self.plugin_table = plugin_table
        self._entries: dict[str, Entry] = {}
        for entry in entries:
            self.add(entry)
        self._builtin = frozenset(self._entries)

    def __getitem__(self, name: str) -> Entry:
        """A registered name's entry, else KeyError (:meth:`resolve` says what names there are)."""
        return self._entries[name]

    def __iter__(self) -> Iterator[str]:
        """The names, in registry order."""
        return iter(self._entries)

    def __len__(self) -> int:
        """Built-in and run-time members alike; the ``extra`` names select none, so do not count."""
        return len(self._entries)

    def __repr__(self) -> str:
        """The family and its names."""
        return f"Family({self.key!r}: {', '.join(self._entries)})"

    def add(self, entry: Entry) -> Entry:
        """Register a member at run time: a scenario may name it from then on.

        Args:
            entry: The member.

        Returns:
            The entry.

        Raises:
            DffsmError: If the name is taken, or looks like a plug-in spec.
        """
        if not entry.name or is_plugin_spec(entry.name) or entry.name in self.extra:
            raise DffsmError(f"{entry.name!r} cannot name a {self.key}: give a plain name")
        if entry.name in self._entries:
            raise DffsmError(f"a {self.key} named {entry.name!r} is registered already")
        self._entries[entry.name] = entry
        _OWNERS.clear()
        return entry

    def remove(self, name: str) -> Entry:
        """Unregister a member, a built-in one too; KeyError for a name not registered.

        Returns:
            The entry removed.
        """
        _OWNERS.clear()
        return self._entries.pop(name)

    def added(self) -> tuple[Entry, ...]:
        """The members registered at run time (not built in), in the order they were added.

        Returns:
            The entries.
        """
        return tuple(e for name, e in self._entries.items() if name not in self._builtin)

    def choices(self) -> list[str]:
        """What a scenario may write for this family, for messages.

        Returns:
            The extra names, the registered names and the plug-in forms.
        """
        plug = ["path/to/file.py:Class", "package.module:Class"] if self.plugins else []
        return [*self.extra, *self._entries, *plug]

    def resolve(self, spec: str, base: Path | None = None) -> tuple[Any, Mapping[str, Any]]:
        """The class (or function) a name or plug-in spec selects, and the options it adds.

        Args:
            spec: A registered name, ``"path/to/file.py:Class"`` or ``"package.module:Class"``.
            base: The folder a relative file path is taken from (the scenario's).

        Returns:
            ``(member, options)``; a plug-in's options are empty.

        Raises:
            UnknownNameError: If ``spec`` is neither registered nor a plug-in spec.
            PluginError: If the plug-in cannot be loaded or does not implement the
                family's interface.
        """
        if isinstance(spec, str) and spec in self._entries:
            entry = self._entries[spec]
            return entry.load(), entry.options
        if not (self.plugins and is_plugin_spec(spec)):
            raise UnknownNameError(self.key, repr(spec) if not isinstance(spec, str) else spec,
                                   self.choices())  # fmt: skip
        member = load_plugin(self.key, spec, base)
        self._check_interface(spec, member)
        return member, {}

    def _check_interface(self, spec: str, member: Any) -> None:
        if self.interface is None:
            if not callable(member):
                raise PluginError(self.key, spec, f"{member!r} is not a function")
            return
        interface = load_target(self.interface)
        if not (isinstance(member, type) and issubclass(member, interface)):
            what = member.__name__ if isinstance(member, type) else repr(member)
            raise PluginError(
                self.key,
                spec,
                f"{what} does not implement the interface: subclass "
                f"{interface.__module__.split('.')[0]}.{interface.__name__} "
                "(see docs/extending.md)",
            )
        missing = sorted(getattr(member, "__abstractmethods__", ()))
        if missing:
            what = f"{member.__name__} does not define {', '.join(missing)}"
            raise PluginError(self.key, spec, what)


_BASE = "dffsm.control.controllers"
_ADSC = f"{_BASE}.adsc:AdscController"
_CT_PD = f"{_BASE}.ct_pd:ComputedTorquePD"

#: Controllers.
CONTROLLERS = Family(
    "controller",
    f"{_BASE}.base:Controller",
    [
        Entry("adsc-smdo", _ADSC,
              "ADSC with the sliding-mode observer and kinematic adaptation (the paper)",
              {"observer": "smdo", "adapt": True}),
        Entry("adsc", _ADSC, "ADSC with kinematic adaptation, no observer", {"observer": "none"}),
        Entry("adsc-smdo-fixed", _ADSC, "ADSC with the observer, kinematic adaptation off",
              {"observer": "smdo", "adapt": False}),
        Entry("ct-pd", _CT_PD, "task-space computed torque + PD on the nominal model"),
        Entry("adsc-smdo-momentum", _ADSC,
              "the paper's ADSC + SMDO feeding the momentum's task drift forward "
              "(docs/math.md 10.5)",
              {"observer": "smdo", "adapt": True, "momentum_feedforward": True}),
        Entry("ct-pd-momentum", _CT_PD,
              "computed torque + PD with the momentum's task drift in its velocity estimate",
              {"momentum_feedforward": True}),
    ],
    plugin_table="controller_params",
)  # fmt: skip

#: Disturbance observers (``"none"``: run without one).
OBSERVERS = Family(
    "observer",
    "dffsm.control.observers.base:Observer",
    [
        Entry("smdo", "dffsm.control.observers.smdo:SlidingModeObserver",
              "sliding-mode disturbance observer on the nominal reduced model (the paper)"),
    ],
    extra=("none",),
    plugin_table="observer_params",
)  # fmt: skip

_LAWS = "dffsm.control.laws"
#: Adaptive laws of the ADSC's kinematic estimate.
ADAPTIVE_LAWS = Family(
    "adaptive law",
    f"{_LAWS}:AdaptiveLaw",
    [
        Entry("sigma", f"{_LAWS}:SigmaModification",
              "gamma_k (Y_k' z_1 - mu_k theta_hat): leakage toward zero (the paper)"),
        Entry("e-modification", f"{_LAWS}:EModification",
              "gamma_k (Y_k' z_1 - mu_k ||z_1|| (theta_hat - theta_hat(0))): leakage toward "
              "the prior, scaled by the error"),
        Entry("projection", f"{_LAWS}:BoxProjection",
              "gamma_k Y_k' z_1, projected onto a box of half-width `bound` [m] around "
              "theta_hat(0)"),
        Entry("composite", f"{_LAWS}:CompositeLaw",
              "gamma_k Y_k' z_1 + gamma_p (theta_ls - theta_hat): pulled toward the "
              "regularised least-squares fit of the end-effector displacements so far, "
              "leaking toward the prior"),
    ],
    plugin_table="adaptive_law_params",
)  # fmt: skip

#: Desired end-effector paths (``[[paths]] type``).
PATHS = Family(
    "path",
    "dffsm.paths.base:Path",
    [
        Entry("circle", "dffsm.paths.circle:CirclePath",
              "a circle at a constant rate (the paper's)"),
        Entry("constant", "dffsm.paths.constant:ConstantPath", "hold a point"),
        Entry("sinusoid", "dffsm.paths.sinusoid:SinusoidPath", "a sinusoid per axis"),
        Entry("line", "dffsm.paths.line:LinePath", "a straight line at a constant velocity"),
        Entry("minimum-jerk", "dffsm.paths.minimum_jerk:MinimumJerkPath",
              "minimum-jerk point-to-point motion"),
    ],
)  # fmt: skip

#: Desired end-effector orientations of a pose task (``[paths.orientation] type``).
ORIENTATIONS = Family(
    "orientation",
    "dffsm.orientations.base:Orientation",
    [
        Entry("fixed", "dffsm.orientations.fixed:FixedOrientation", "hold one orientation"),
        Entry("spin", "dffsm.orientations.spin:SpinOrientation",
              "a constant angular velocity about a world axis"),
        Entry("waypoints", "dffsm.orientations.waypoints:WaypointOrientation",
              "slerp through waypoints with minimum-jerk timing"),
    ],
)  # fmt: skip

#: Joint torque disturbances of the plant (``[disturbance] type``; ``"none"``: none).
DISTURBANCES = Family(
    "disturbance",
    "dffsm.disturbances.base:Disturbance",
    [
        Entry("constant", "dffsm.disturbances.constant:ConstantDisturbance",
              "a constant torque per joint"),
        Entry("sinusoid", "dffsm.disturbances.sinusoid:SinusoidalDisturbance",
              "a sinusoid per joint (the paper's)"),
        Entry("band-limited", "dffsm.disturbances.band_limited:BandLimitedDisturbance",
              "seeded random torque: a sum of sinusoids below a cutoff"),
    ],
    extra=("none",),
)  # fmt: skip

_ENGINES = "dffsm.simulation.engines"
#: Simulation engines of the true plant (``[plant] engine``).
ENGINES = Family(
    "engine",
    f"{_ENGINES}.base:PlantBase",
    [
        Entry("pinocchio", f"{_ENGINES}.pinocchio:Plant",
              "Pinocchio's aba with Lie-group RK4 (the fused loop's plant)"),
        Entry("mujoco", f"{_ENGINES}.mujoco:MujocoPlant",
              "MuJoCo on the exported MJCF, for independent validation "
              "(pip install 'dffsm[mujoco]')"),
    ],
)  # fmt: skip

_PLOTS, _MOTION = "dffsm.playback.plots", "dffsm.playback.motion"
#: Figures of a run (``dffsm run``, ``dffsm plot``), in drawing order. A cost is
#: the seconds the paper run's figure takes in a process that has drawn one
#: already; ``jhat_error``'s is mostly building the robot, which the figure
#: process that takes the costliest figure does during the loop.
FIGURES = Family(
    "figure",
    None,
    [
        FigureEntry("tracking", f"{_PLOTS}:tracking",
                    "desired and actual end-effector paths, and each coordinate over time",
                    cost=0.23),
        FigureEntry("torques", f"{_PLOTS}:torques", "the joint torques", cost=0.15),
        FigureEntry("errors", f"{_PLOTS}:errors", "the tracking error of each end effector",
                    cost=0.13),
        FigureEntry("orientation", f"{_PLOTS}:orientation",
                    "a pose task's orientation error: the angle of R_d' R per end effector",
                    applies=f"{_PLOTS}:has_orientation", cost=0.13),
        FigureEntry("observer", f"{_PLOTS}:observer",
                    "the observer's estimate against the true lumped disturbance",
                    applies=f"{_PLOTS}:has_observer", cost=0.22),
        FigureEntry("base", f"{_MOTION}:base_pose", "the base's position and attitude",
                    cost=0.13),
        FigureEntry("momentum", f"{_MOTION}:momentum", "the system's momentum, world frame",
                    cost=0.14),
        FigureEntry("joints", f"{_MOTION}:joint_angles", "the joint angles",
                    applies=f"{_MOTION}:has_joint_angles", cost=0.15),
        FigureEntry("jhat_error", f"{_MOTION}:jhat_error",
                    "||J_hat - J|| of the kinematic estimate over time",
                    applies=f"{_MOTION}:has_jhat_error", cost=0.85),
        FigureEntry("capture", "dffsm.playback.capture:capture",
                    "a capture's target spin, tool-to-handle distances and contact forces",
                    applies="dffsm.playback.capture:has_capture", cost=0.2),
        FigureEntry("detumble", "dffsm.playback.detumble:detumble",
                    "after a capture's closure: the target's spin, the internal force, the "
                    "base's attitude and the torques",
                    applies="dffsm.playback.detumble:has_hold", cost=0.2),
    ],
    plugins=False,
)  # fmt: skip

#: What controls the robot once a capture's grasp has closed (``"approach"``: the
#: approach's own controller goes on, on the held points' desired motion).
POST_CAPTURE = Family(
    "post-capture controller",
    "dffsm.detumble.base:PostCaptureController",
    [
        Entry("coordinated", "dffsm.detumble.coordinated:CoordinatedDetumbling",
              "both arms as one closed chain: object-level computed torque on the held "
              "target, the load split evenly between the arms (docs/detumble.md)"),
    ],
    extra=("approach",),
    plugin_table="post_capture_params",
)  # fmt: skip

#: Every family by its key.
FAMILIES: Mapping[str, Family] = {
    f.key: f
    for f in (
        CONTROLLERS,
        OBSERVERS,
        ADAPTIVE_LAWS,
        PATHS,
        ORIENTATIONS,
        DISTURBANCES,
        ENGINES,
        FIGURES,
        POST_CAPTURE,
    )
}


def names(kind: str) -> tuple[str, ...]:
    """The registered names of a family.

    Args:
        kind: A key of :data:`FAMILIES`.

    Returns:
        The names, in registry order.
    """
    return tuple(FAMILIES[kind])


def added() -> tuple[tuple[str, Entry], ...]:
    """Every member registered at run time, with its family: what other processes need too.

    A sweep's worker processes are spawned: they start from the built-ins, and
    :func:`restore` registers these in them.

    Returns:
        ``(family, entry)`` pairs.
    """
    return tuple((f.key, e) for f in FAMILIES.values() for e in f.added())


def restore(members: Iterable[tuple[str, Entry]]) -> None:
    """Register members another process registered at run time (see :func:`added`).

    Args:
        members: ``(family, entry)`` pairs; those registered already are left alone.
    """
    for kind, entry in members:
        family = FAMILIES[kind]
        if entry.name not in family:
            family.add(entry)


def resolve(kind: str, spec: str, base: Path | None = None) -> tuple[Any, Mapping[str, Any]]:
    """The member a name or plug-in spec selects (see :meth:`Family.resolve`).

    Args:
        kind: A key of :data:`FAMILIES`.
        spec: A registered name or a plug-in spec.
        base: The folder a relative file path is taken from.

    Returns:
        ``(member, options)``.
    """
    return FAMILIES[kind].resolve(spec, base)


def table_owner(table: str) -> tuple[str, str] | None:
    """The registered member whose parameters a scenario table holds.

    The tables are what the members' classes declare (``params_table``), so
    this imports every registered class once; a table no member declares has
    no owner.

    Args:
        table: The table's name (``"adsc"``).

    Returns:
        ``(family, name)`` of the first member that declares it, or None.
    """
    if not _OWNERS:
        for family in FAMILIES.values():
            if family.interface is None:  # a family of functions (figures) has no tables
                continue
            for name, entry in family.items():
                member = entry.load()
                own = getattr(member, "params_table", "") if inspect.isclass(member) else ""
                if own and own not in _OWNERS:
                    _OWNERS[own] = (family.key, name)
    return _OWNERS.get(table)


def declared_tables() -> tuple[str, ...]:
    """Every scenario table a registered member declares, in registry order.

    Returns:
        The table names.
    """
    table_owner("")
    return tuple(_OWNERS)
