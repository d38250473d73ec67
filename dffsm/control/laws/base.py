"""What every adaptive law of the ADSC's kinematic estimate is (docs/math.md section 6).

Every law moves ``theta_hat`` by the regressor term ``Y_k' z_1`` and differs
in what keeps the estimate bounded when the task does not excite every
direction of ``theta_k``. A law is made as ``Class(gamma_k, mu_k, theta0,
**params)``: the ADSC's rate and leakage gains (``[adsc]``), the prior
``theta_hat(0)``, and the scenario's ``[adaptive_law_params]`` as keywords
(declared by the law's ``Params`` dataclass, if it has one).

A law in NumPy implements :meth:`AdaptiveLaw.update`; the ADSC then runs on
the object loop. A compiled law (:class:`CompiledLaw`) gives a numba step
``step(law, gains, state, work) -> bool`` over a :class:`LawTick`, which the
ADSC's own compiled step calls on both loops; its ``update`` runs that step.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np

from ... import registry
from ..._jit import njit
from ...params import Params

__all__ = [
    "AdaptiveLaw",
    "CompiledLaw",
    "LawForm",
    "LawSizes",
    "LawTick",
    "NoParams",
    "Nothing",
    "hold_step",
]


@dataclass(frozen=True)
class NoParams(Params):
    """The parameters of a law that takes none: its ``[adaptive_law_params]`` must be empty."""

    table = "adaptive_law_params"


class Nothing(NamedTuple):
    """The data of a law that has none (a named tuple with no fields)."""


class LawSizes(NamedTuple):
    """The sizes a law's data depend on."""

    #: Parameters ``theta_k``.
    npar: int
    #: Task rows.
    m: int
    #: Task rows per end effector.
    pe: int
    #: Bodies.
    nbod: int


class LawTick(NamedTuple):
    """What the ADSC hands its law at a tick (read only, but ``theta``)."""

    #: The estimate ``theta_hat`` (np) [m], updated in place.
    theta: np.ndarray
    #: The prior ``theta_hat(0)`` (np) [m].
    theta0: np.ndarray
    #: The regressor term ``Y_k' z_1`` (np) [m/s].
    ytz: np.ndarray
    #: The task error ``z_1`` (m) [m].
    z1: np.ndarray
    #: Measured task positions (m) [m].
    x: np.ndarray
    #: Nominal body rotations at the tick, flat (nbod x 9).
    R: np.ndarray
    #: End effector, body and axis of each parameter, flat (np x 3).
    slots: np.ndarray
    #: False on the first tick.
    started: bool
    #: Control period [s].
    h: float
    #: Adaptation rate ``gamma_k`` [1/s per (m/s)].
    gamma_k: float
    #: Leakage gain ``mu_k`` [-].
    mu_k: float
    #: The sizes.
    sizes: LawSizes


@dataclass(frozen=True)
class LawForm:
    """A compiled law's step and its data, which the ADSC's form holds as its ``law`` fields.

    Attributes:
        step: ``@numba.njit(inline="always")`` ``step(law: LawTick, gains, state, work)
            -> bool`` (False: the step failed, e.g. a singular fit).
        gains: A named tuple of the law's numbers.
        state: A named tuple of its persistent float arrays.
        work: A named tuple of its scratch shapes.
    """

    step: Any
    gains: Any = Nothing()
    state: Any = Nothing()
    work: Any = Nothing()


class AdaptiveLaw(ABC):
    """How ``theta_hat`` moves, given the regressor term ``Y_k' z_1`` of each tick.

    Args:
        gamma_k: Adaptation rate [1/s per (m/s)].
        mu_k: Leakage gain [-].
        theta0: The prior ``theta_hat(0)`` [m].
    """

    #: The scenario table of the law's keyword parameters.
    params_table: ClassVar[str] = registry.ADAPTIVE_LAWS.plugin_table
    #: The dataclass of those parameters (None: any keywords the constructor takes).
    Params: ClassVar[type | None] = None

    def __init__(self, gamma_k: float, mu_k: float, theta0: np.ndarray) -> None:
        """``theta0`` is copied: a caller's later edit of its array does not move the prior."""
        self.gamma_k = float(gamma_k)
        self.mu_k = float(mu_k)
        self.theta0 = np.array(theta0, dtype=float)

    @abstractmethod
    def update(self, theta: np.ndarray, ytz: np.ndarray, z1: np.ndarray, h: float) -> np.ndarray:
        """``theta_hat`` after one control period.

        Args:
            theta: The estimate now (np) [m]; may be updated in place.
            ytz: ``Y_k' z_1`` (np) [m/s].
            z1: The task error (m) [m].
            h: Control period [s].

        Returns:
            The next estimate (np) [m].
        """

    def compiled(self, sizes: LawSizes) -> LawForm | None:
        """The law's compiled step for the ADSC's, or None (the object loop runs :meth:`update`).

        Args:
            sizes: The sizes its data depend on.

        Returns:
            The form, or None.
        """
        return None

    def moves(self) -> bool:
        """Whether the law changes ``theta_hat`` at all (false: the ADSC skips the regressor).

        Returns:
            True when the adaptation rate is positive.
        """
        return self.gamma_k > 0

    def describe(self) -> dict[str, Any]:
        """The law's settings for ``summary.json``.

        Returns:
            Plain data.
        """
        return {"law": type(self).__name__, "gamma_k": self.gamma_k, "mu_k": self.mu_k}


def _defined_in(cls: type, name: str) -> type:
    return next(c for c in cls.__mro__ if name in vars(c))


class CompiledLaw(AdaptiveLaw):
    """A law written once, as its compiled step: :meth:`update` runs the same step.

    A subclass defines :meth:`compiled`. A subclass of a compiled law that
    overrides :meth:`update` only has no compiled form (the loops run its update).
    """

    def compiled(self, sizes: LawSizes) -> LawForm | None:
        """See :meth:`AdaptiveLaw.compiled`; None when a subclass overrode only the update."""
        cls = type(self)
        if not issubclass(_defined_in(cls, "form"), _defined_in(cls, "update")):
            return None  # a subclass changed the update but not the compiled step
        return self.form(sizes)

    @abstractmethod
    def form(self, sizes: LawSizes) -> LawForm:
        """The law's compiled step and data.

        Args:
            sizes: The sizes its data depend on.

        Returns:
            The form.
        """

    def update(self, theta: np.ndarray, ytz: np.ndarray, z1: np.ndarray, h: float) -> np.ndarray:
        """One step of the compiled law, without a tick's positions (:meth:`AdaptiveLaw.update`).

        Returns:
            The next estimate (np) [m].
        """
        out = np.array(theta, dtype=float)
        z1 = np.ascontiguousarray(z1, dtype=float)
        sizes = LawSizes(out.size, z1.size, 1, 1)
        form = self.form(sizes)
        law = LawTick(out, self.theta0, np.ascontiguousarray(ytz, dtype=float), z1,
                      np.zeros(z1.size), np.zeros(9), np.zeros(3 * out.size, dtype=np.int64),
                      False, float(h), self.gamma_k, self.mu_k, sizes)  # fmt: skip
        state = _zeros_like(form.state)
        work = _zeros_like(form.work, shapes=True)
        form.step(law, form.gains, state, work)
        return out


def _zeros_like(value: Any, shapes: bool = False) -> Any:
    """Fresh arrays for a law's state (copies) or work (from shapes), as the same named tuple."""
    if isinstance(value, tuple) and hasattr(type(value), "_fields"):
        return type(value)(*(_zeros_like(v, shapes) for v in value))
    if shapes:
        return np.zeros(value)
    return np.array(value, dtype=float)


@njit(cache=True, inline="always")
def hold_step(law: LawTick, gains: Nothing, state: Nothing, work: Nothing) -> bool:
    """The compiled step of a law in NumPy: nothing (the object loop runs its update after)."""
    return True


def finite_positive(value: Any, top: float = math.inf) -> bool:
    """Whether ``value`` is a number in ``(0, top]`` (a bool is not a number here)."""
    return (
        isinstance(value, (int, float))
        and not isinstance(value, bool)
        and math.isfinite(value)
        and 0 < value <= top
    )
