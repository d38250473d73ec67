"""What the studies know about controllers: all of it read from the registry.

The names come from :mod:`dffsm.registry`; which scenario tables hold
a controller's gains (:func:`gain_tables`, for the tuner) comes from its class
(``Controller.gain_tables``) and its registry entry's observer. Whether a run has an
observer estimate is decided from the run itself (``Result.outputs``).
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

from .. import registry
from .errors import SweepError

__all__ = [
    "all_gain_tables",
    "check_controllers",
    "controller_names",
    "gain_tables",
    "run_label",
]

#: The tables a plug-in's parameters live in.
_PLUGIN_TABLES = (registry.CONTROLLERS.plugin_table, registry.OBSERVERS.plugin_table)


def controller_names() -> tuple[str, ...]:
    """The registered controllers, in registry order.

    Returns:
        The names.
    """
    return registry.names("controller")


def check_controllers(names: Sequence[object], where: str) -> None:
    """Fail on the first name that is neither registered nor a plug-in spec.

    Args:
        names: The names to check.
        where: The key they came from (``"sweep.controllers"``).

    Raises:
        SweepError: For an unknown name.
    """
    valid = controller_names()
    for name in names:
        if name not in valid and not (isinstance(name, str) and registry.is_plugin_spec(name)):
            raise SweepError(
                where,
                f"{name!r} is not a controller; choose among: {', '.join(valid)}, "
                "or a plug-in 'path/to/file.py:Class'",
                value=name,
                valid=valid,
            )


def run_label(controller: str) -> str:
    """A controller's name as it can stand in a file name (a run id, a folder).

    A registered name is itself; a plug-in spec (``"plugins/mine.py:Mine"``)
    becomes its class and a short digest of the spec (``"Mine-3f2a9c"``).

    Args:
        controller: A registered name or a plug-in spec.

    Returns:
        The label.
    """
    if not registry.is_plugin_spec(controller):
        return controller
    cls = controller.rpartition(":")[2]
    safe = "".join(c if c.isalnum() or c in "_-" else "_" for c in cls) or "plugin"
    return f"{safe}-{hashlib.sha1(controller.encode()).hexdigest()[:6]}"


def gain_tables(controller: str) -> tuple[str, ...]:
    """The scenario tables of gains a controller reads (its class says which).

    Args:
        controller: A registered controller name, or a plug-in spec.

    Returns:
        Table names (``("adsc", "observer", "adaptive_law_params")``).
    """
    if controller not in registry.CONTROLLERS:
        return _PLUGIN_TABLES
    cls, options = registry.resolve("controller", controller)
    tables = list(cls.gain_tables(options))
    observer = options.get("observer", "none")
    if observer != "none":
        obs = registry.resolve("observer", observer)[0]
        tables.insert(1, str(getattr(obs, "params_table", "observer_params")))
    return tuple(tables)


def all_gain_tables() -> tuple[str, ...]:
    """Every gain table of the registered controllers, in registry order.

    Returns:
        The table names.
    """
    return tuple(dict.fromkeys(t for name in controller_names() for t in gain_tables(name)))
