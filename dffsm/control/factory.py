"""Controllers, observers and adaptive laws made from a scenario, through the registry.

Every member is made the same way, built-in or plug-in: its class comes from
the registry (or the plug-in's file), its keyword parameters from its own
scenario table (``params_table``; read into its ``Params`` dataclass when it
declares one), the registry entry's options on top, and ``Class.from_scenario``
(by default ``Class(robot, reference, period, **params)``) makes it. Every
failure is a :class:`~dffsm.plugins.PluginError` or a
:class:`~dffsm.exceptions.ScenarioError` that names the spec and what to fix,
raised before the run starts.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import registry
from ..exceptions import DffsmError, ScenarioError
from ..params import build_table
from ..plugins import PluginError
from .controllers.base import Controller
from .laws.base import AdaptiveLaw
from .observers.base import Observer

if TYPE_CHECKING:
    from ..model.robot import FreeFloatingRobot
    from ..paths import TaskReference
    from ..scenario import Scenario

__all__ = ["make_controller", "make_law", "make_observer", "member_params"]


def member_params(kind: str, spec: str, cls: type, scenario: Scenario) -> dict[str, Any]:
    """The keyword parameters a member class is made with: its table's keys.

    A plug-in that declares ``Params`` has its table read into it here (the
    scenario keeps a plug-in's table as keywords, since it does not import
    plug-ins). A built-in's table was read when the scenario was.

    Args:
        kind: The family, for messages.
        spec: The member as the scenario names it, for messages.
        cls: Its class.
        scenario: The scenario.

    Returns:
        The keywords.

    Raises:
        ScenarioError: For a key the plug-in's ``Params`` does not have, or a bad value.
        PluginError: For a built-in given a plug-in's parameter table.
    """
    family = registry.FAMILIES[kind]
    table = getattr(cls, "params_table", "")
    free = family.plugin_table
    if spec in family and table != free and scenario.table(free):
        raise PluginError(
            kind,
            spec,
            f"is a built-in, whose gains are in [{table}]; [{free}] holds a plug-in's "
            "keyword parameters",
        )
    params_cls = getattr(cls, "Params", None)
    given = scenario.table(table)
    if params_cls is not None and isinstance(given, Mapping):
        build_table(params_cls, given, table)  # a plug-in's declared parameters, checked
    return scenario.params_of(cls)


def _make(kind: str, spec: str, make: Callable[..., Any], args: tuple[Any, ...],
          params: Mapping[str, Any], table: str) -> Any:  # fmt: skip
    """``make(*args, **params)``, with a clear message for a parameter it does not take."""
    params = dict(params)
    target = getattr(make, "__self__", make)  # a classmethod's class
    name = getattr(target, "__name__", repr(target))
    try:
        signature = inspect.signature(make)
    except (TypeError, ValueError):
        signature = None
    if signature is not None:
        try:
            signature.bind(*args, **params)
        except TypeError as exc:
            accepted = [
                p.name
                for p in list(signature.parameters.values())[len(args) :]
                if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
            ]
            raise PluginError(
                kind,
                spec,
                f"{exc}; [{table}] gives {sorted(params) or 'nothing'}, "
                f"{name} takes: {', '.join(accepted) or 'no parameters'}",
            ) from exc
    try:
        return make(*args, **params)
    except DffsmError:
        raise
    except Exception as exc:  # the user's constructor: say whose and with what
        raise PluginError(
            kind, spec, f"{name}(..., **[{table}]) failed: {type(exc).__name__}: {exc}"
        ) from exc


def _resolve(kind: str, spec: str, scenario: Scenario) -> tuple[type, Mapping[str, Any]]:
    try:
        return registry.resolve(kind, spec, scenario.folder)
    except PluginError:
        raise
    except DffsmError as exc:  # an unknown name given from Python (a file is checked on load)
        raise ScenarioError(f"control.{kind}", str(exc)) from exc


def make_observer(
    scenario: Scenario,
    robot: FreeFloatingRobot,
    reference: TaskReference,
    period: float,
    default: str,
) -> Observer | None:
    """The observer a scenario selects (``[control] observer``, else the controller's default).

    Args:
        scenario: The scenario.
        robot: The nominal robot.
        reference: The desired paths.
        period: Control period [s].
        default: The controller's own choice (``"none"`` for none).

    Returns:
        The observer, or None.

    Raises:
        PluginError: If it cannot be made.
    """
    spec = scenario.control.observer or default
    if spec == "none":
        return None
    cls, options = _resolve("observer", spec, scenario)
    params = {**member_params("observer", spec, cls, scenario), **options}
    return _make("observer", spec, cls, (robot, reference, period), params,
                 cls.params_table)  # type: ignore[attr-defined]


def make_law(
    scenario: Scenario, spec: str, gamma_k: float, mu_k: float, theta0: np.ndarray
) -> AdaptiveLaw:
    """The adaptive law ``spec`` names, made with ``[adaptive_law_params]``.

    Args:
        scenario: The scenario.
        spec: A registered law or a plug-in spec (the ADSC's ``adaptive_law``).
        gamma_k: Adaptation rate [1/s per (m/s)].
        mu_k: Leakage gain [-].
        theta0: The prior ``theta_hat(0)`` [m].

    Returns:
        The law.

    Raises:
        PluginError: If it cannot be made.
    """
    cls, options = _resolve("adaptive law", spec, scenario)
    params = {**member_params("adaptive law", spec, cls, scenario), **options}
    args = (float(gamma_k), float(mu_k), np.array(theta0, dtype=float))
    return _make("adaptive law", spec, cls, args, params, cls.params_table)  # type: ignore[attr-defined]


def make_controller(
    scenario: Scenario, robot: FreeFloatingRobot, reference: TaskReference, period: float
) -> Controller:
    """The controller a scenario selects (``[control] controller``).

    Args:
        scenario: The scenario.
        robot: The nominal robot.
        reference: The desired paths.
        period: Control period [s].

    Returns:
        The controller, not yet reset.

    Raises:
        PluginError: If it cannot be made.
    """
    spec = scenario.control.controller
    cls, options = _resolve("controller", spec, scenario)
    if robot.task == "pose" and not getattr(cls, "tracks_orientation", False):
        raise PluginError(
            "controller",
            spec,
            "does not track orientations (its class does not set tracks_orientation = True): "
            'use task = "position", or a controller that does (adsc-smdo, ct-pd, ...); '
            "docs/pose.md says what a pose task's controller reads",
        )
    params = {**member_params("controller", spec, cls, scenario), **options}
    default_observer = str(params.pop("observer", "none"))
    if cls.uses_observer:  # type: ignore[attr-defined]
        params["observer"] = make_observer(scenario, robot, reference, period, default_observer)
    elif scenario.control.observer and scenario.control.observer != "none":
        raise PluginError("controller", spec, "takes no observer; remove [control] observer")
    make = getattr(cls, "from_scenario", None)
    args: tuple[Any, ...] = (robot, reference, period)
    if make is not None:
        ctrl = _make("controller", spec, make, (scenario, *args), params, cls.params_table)  # type: ignore[attr-defined]
    else:
        ctrl = _make("controller", spec, cls, args, params, cls.params_table)  # type: ignore[attr-defined]
    if spec in registry.CONTROLLERS or not ctrl.name:
        ctrl.name = spec
    return ctrl
