"""The errors of the studies: an invalid sweep and an invalid tuning request."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..exceptions import DffsmError
from ..scenario import ScenarioError

__all__ = ["SweepError", "TuneError"]


class SweepError(ScenarioError):
    """A sweep file, a parameter or an output folder that is not valid.

    Attributes:
        where: The table, key or folder at fault (``"parameters.adsc.c_9"``).
        value: The offending value (or None).
        valid: The valid choices, when there is a set of them.
    """

    def __init__(
        self, where: str, message: str, *, value: Any = None, valid: Sequence[Any] = ()
    ) -> None:
        """Prefix the message with the place and keep the offending value."""
        super().__init__(where, message)
        self.value = value
        self.valid = tuple(valid)


class TuneError(DffsmError):
    """A tuning request that is not valid.

    Attributes:
        where: The option or parameter at fault.
        value: The offending value.
        valid: The valid choices, when there is a set of them.
    """

    def __init__(
        self, where: str, message: str, *, value: Any = None, valid: Sequence[Any] = ()
    ) -> None:
        """Prefix the message with the place and keep the offending value."""
        super().__init__(f"{where}: {message}")
        self.where = where
        self.value = value
        self.valid = tuple(valid)
