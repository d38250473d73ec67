"""Controllers, observers and adaptive laws made from a scenario, through the registry.

A registered name gives a built-in with its registry options; a plug-in spec
(``"file.py:Class"``, ``"module:Class"``) gives a user's class, made with
the keys of its scenario table (``[controller_params]``, ``[observer_params]``,
``[adaptive_law_params]``) as keyword arguments. Every failure is a
:class:`~dffsm.registry.PluginError` that names the spec and what to fix,
raised before the run starts.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import registry
from ..exceptions import DffsmError
from ..plugins import PluginError
from .controllers.base import Controller
from .laws import AdaptiveLaw
from .observers.base import Observer

if TYPE_CHECKING:
    from ..model.robot import FreeFloatingRobot
    from ..paths import TaskReference
    from ..scenario import Scenario

__all__ = ["make_controller", "make_law", "make_observer", "scenario_folder"]

#: Each family's interface, for the checks below.
_INTERFACES: dict[str, type] = {
    "controller": Controller,
    "observer": Observer,
    "adaptive law": AdaptiveLaw,
}


def scenario_folder(scenario: Scenario) -> Path:
    """The folder a scenario's relative paths (robot, plug-ins) are taken from.

    Args:
        scenario: The scenario.

    Returns:
        The scenario file's folder, or the working folder for a scenario not from a file.
    """
    return Path(scenario.source).parent if scenario.source and scenario.source[0] != "<" else Path()


def _load(kind: str, spec: str, base: Path) -> tuple[type, Mapping[str, Any]]:
    """The class and registry options of ``spec``, checked against its family's interface."""
    cls, options = registry.resolve(kind, spec, base)
    interface = _INTERFACES[kind]
    if not issubclass(cls, interface):
        raise PluginError(
            kind,
            spec,
            f"{cls.__name__} does not implement the interface: subclass "
            f"{interface.__module__.split('.')[0]}.{interface.__name__} (see docs/architecture.md)",
        )
    missing = sorted(getattr(cls, "__abstractmethods__", ()))
    if missing:
        raise PluginError(kind, spec, f"{cls.__name__} does not define {', '.join(missing)}")
    return cls, options


def _instantiate(kind: str, spec: str, cls: type, args: tuple[Any, ...], params: Any) -> Any:
    """``cls(*args, **params)``, with a clear message for a parameter it does not take."""
    params = dict(params)
    table = getattr(cls, "params_table", "")
    try:
        signature = inspect.signature(cls)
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
                f"{cls.__name__} takes: {', '.join(accepted) or 'no parameters'}",
            ) from exc
    try:
        return cls(*args, **params)
    except DffsmError:
        raise
    except Exception as exc:  # the user's constructor: say whose and with what
        raise PluginError(
            kind, spec, f"{cls.__name__}(..., **[{table}]) failed: {type(exc).__name__}: {exc}"
        ) from exc


def _refuse_plugin_table(kind: str, spec: str, cls: type, params: Mapping[str, Any]) -> None:
    """A built-in reads its own gains table: a plug-in's parameters given to it are a mistake."""
    if params:
        table = getattr(cls, "params_table", "?")
        raise PluginError(
            kind,
            spec,
            f"is a built-in, whose gains are in [{table}]; [{kind}_params] holds a plug-in's "
            "keyword parameters",
        )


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
    cls, _ = _load("observer", spec, scenario_folder(scenario))
    make = getattr(cls, "from_scenario", None)
    if make is not None and spec in registry.OBSERVERS:
        _refuse_plugin_table("observer", spec, cls, scenario.observer_params)
        return make(scenario, robot)
    obs = _instantiate("observer", spec, cls, (robot, reference, period), scenario.observer_params)
    return obs


def make_law(scenario: Scenario, theta0: np.ndarray) -> AdaptiveLaw:
    """The adaptive law a scenario selects (``[adsc] adaptive_law``).

    Args:
        scenario: The scenario.
        theta0: The prior ``theta_hat(0)`` [m].

    Returns:
        The law.

    Raises:
        PluginError: If it cannot be made.
    """
    spec = scenario.adsc.adaptive_law
    cls, _ = _load("adaptive law", spec, scenario_folder(scenario))
    g = scenario.adsc
    args = (g.gamma_k, g.mu_k, np.array(theta0, dtype=float))
    return _instantiate("adaptive law", spec, cls, args, scenario.adaptive_law_params)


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
    cls, options = _load("controller", spec, scenario_folder(scenario))
    if spec in registry.CONTROLLERS:
        _refuse_plugin_table("controller", spec, cls, scenario.controller_params)
        ctrl = cls.from_scenario(scenario, robot, reference, period, name=spec, **options)  # type: ignore[attr-defined]
    else:
        params = dict(scenario.controller_params)
        if cls.uses_observer:  # type: ignore[attr-defined]
            params["observer"] = make_observer(scenario, robot, reference, period, "none")
        elif scenario.control.observer:
            raise PluginError("controller", spec, "takes no observer; remove [control] observer")
        args = (robot, reference, period)
        ctrl = _instantiate("controller", spec, cls, args, params)
    if not ctrl.name:
        ctrl.name = spec
    return ctrl
