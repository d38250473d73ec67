"""What the studies know about controllers, in one place.

The names come from :mod:`dffsm.control.registry`. Two facts the registry does
not (yet) state are kept here, next to each other, until it does: which gain
tables of a scenario a controller reads (:func:`gain_tables`, for the tuner)
and whether it runs a disturbance observer (:func:`has_observer`, for the
observer-error metric).
"""

from __future__ import annotations

from collections.abc import Sequence

from ..control import registry
from .errors import SweepError

__all__ = ["GAIN_TABLES", "check_controllers", "controller_names", "gain_tables", "has_observer"]

#: Controller name -> the scenario tables of gains it reads.
_TABLES_OF = {
    "adsc-smdo": ("adsc", "observer"),
    "adsc": ("adsc",),
    "adsc-smdo-fixed": ("adsc", "observer"),
    "ct-pd": ("ct_pd",),
}
#: Every gain table, in the order the messages list them.
GAIN_TABLES = tuple(dict.fromkeys(t for tables in _TABLES_OF.values() for t in tables))


def controller_names() -> tuple[str, ...]:
    """The registered controllers, in registry order.

    Returns:
        The names.
    """
    return registry.names("controller")


def check_controllers(names: Sequence[object], where: str) -> None:
    """Fail on the first name that is not a registered controller.

    Args:
        names: The names to check.
        where: The key they came from (``"sweep.controllers"``).

    Raises:
        SweepError: For an unknown name.
    """
    valid = controller_names()
    for name in names:
        if name not in valid:
            raise SweepError(
                where,
                f"{name!r} is not a controller; choose among: {', '.join(valid)}",
                value=name,
                valid=valid,
            )


def gain_tables(controller: str) -> tuple[str, ...]:
    """The scenario tables of gains a controller reads.

    Args:
        controller: A registered controller name.

    Returns:
        Table names (``("adsc", "observer")``).
    """
    return _TABLES_OF[controller]


def has_observer(controller: str) -> bool:
    """Whether a controller runs a disturbance observer (so ``delta_hat`` is an estimate).

    Decided from the registry entry's ``observer`` option, not from the result:
    a run without an observer has an all-zero ``delta_hat``, and so may a run with
    one. The registry's owner may replace this with a field of the entry.

    Args:
        controller: A controller name (an unregistered one has no observer).

    Returns:
        True when the observer error is a meaningful metric.
    """
    entry = registry.CONTROLLERS.get(controller)
    return entry is not None and entry.options.get("observer", "none") != "none"
