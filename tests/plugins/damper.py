"""A compiled plug-in for the tests: damps the joints and returns the status it is given.

A file of its own, under tests/, so its compiled code is cached between runs.
``Damper(..., result=7)`` makes its step return 7 (a failure code);
``NoCode`` is the same step returning no int at all, which does not compile.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from dffsm.control.compiled import CompiledController, CompiledForm


class Gains(NamedTuple):
    gain: float


class Tables(NamedTuple):
    result: int


class State(NamedTuple):
    theta: np.ndarray


@njit(cache=True, inline="always")
def step(tick, gains, tables, state, work, tau):
    for i in range(tau.shape[0]):
        tau[i] = -gains.gain * tick.dq[i]
    state.theta[0] += tick.h * tick.sizes.npar
    return tables.result


@njit(cache=True, inline="always")
def no_code(tick, gains, tables, state, work, tau):
    for i in range(tau.shape[0]):
        tau[i] = -gains.gain * tick.dq[i]
    return None


class Damper(CompiledController):
    """``tau = -gain dq``; the step returns ``result``."""

    def __init__(self, robot, reference, period, gain=1.0, result=0):
        super().__init__(robot, reference, period)
        self.gain, self.result = gain, result

    def compiled(self):
        return CompiledForm(step=step, gains=Gains(self.gain), tables=Tables(self.result),
                            state=State(np.zeros(2)), outputs={"theta_hat": "theta"},
                            failures={7: "seven"})


class NoCode(Damper):
    """The same, with a step that returns no status."""

    def compiled(self):
        form = super().compiled()
        return CompiledForm(step=no_code, gains=form.gains, tables=form.tables,
                            state=form.state, outputs=form.outputs)
