"""Task-space computed torque with PD on the nominal reduced model (a classical baseline).

``x_ddot_cmd = x_d_ddot - K_d (J dq - x_d_dot) - K_p (x - x_d)``,
``ddq_cmd = J#(x_ddot_cmd - J_dot dq) - k_n (I - J# J) dq`` (null-space damping
of the redundant joints), ``tau = M0 ddq_cmd + C0 dq``. ``J`` is the nominal
generalized Jacobian; ``J_dot dq`` is the backward difference of ``J`` over the
last period; with ``momentum_feedforward`` the task velocity is
``J dq + drift_hat``, the drift of the momentum measured from the readings
(docs/math.md 10.5). On a pose task's orientation rows ``x - x_d`` is the log
map ``x (-) x_d`` and ``J dq`` the angular velocity (docs/math.md 11.4). No
observer, no adaptation (docs/math.md section 7). The tick is
one compiled step, :func:`ct_pd_step`, that both loops run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..._jit import njit
from ...model.elimination import momentum_drift_into
from ...numerics.linalg import cholesky_into, cholesky_solve_into, dls_gram_into
from ...numerics.views import flat
from ...params import Params, param
from ..compiled import CompiledController
from ..forms import CompiledForm, Scratch
from ..stability import StabilityFigure, StabilitySample, zoh_pd_radius
from ..tick import Tick

if TYPE_CHECKING:
    from ...model.robot import FreeFloatingRobot
    from ...paths import TaskReference

__all__ = ["ComputedTorqueGains", "ComputedTorquePD", "Gains", "State", "Work", "ct_pd_step"]

#: Status of :func:`ct_pd_step`.
OK, DLS_FAILED = 0, 1


@dataclass(frozen=True)
class ComputedTorqueGains(Params):
    """Gains of the computed-torque baseline (``[ct_pd]``).

    Attributes:
        kp: Task stiffness [1/s^2].
        kd: Task damping [1/s].
        k_null: Null-space joint damping [1/s].
        dls: Damping of the least-squares inverse [m^2].
        momentum_feedforward: Add the task drift of a nonzero momentum to the
            task velocity estimate (docs/math.md 10.5); false: momentum-unaware.
    """

    table = "ct_pd"
    what = "computed-torque gains"

    kp: float = param(25.0, unit="1/s^2", low=0.0)
    kd: float = param(10.0, unit="1/s", low=0.0)
    k_null: float = param(2.0, unit="1/s", low=0.0)
    dls: float = param(1e-3, unit="m^2", low=0.0)
    momentum_feedforward: bool = False


class Gains(NamedTuple):
    """The numbers of :class:`ComputedTorqueGains`, ``momentum_feedforward`` as 0 or 1."""

    kp: float
    kd: float
    k_null: float
    dls: float
    #: 1 with the momentum feedforward.
    feedforward: float


class State(NamedTuple):
    """What persists from tick to tick."""

    #: The last tick's ``J`` (m x n) [m/rad], for ``J_dot dq``.
    j_prev: np.ndarray
    #: 1 after the first tick (1).
    started: np.ndarray


class Work(NamedTuple):
    """Scratch of one tick."""

    #: The commanded task acceleration (m) [m/s^2].
    acc: Scratch
    #: ``dls I + J J'`` (m x m, flat) and its factor.
    G: Scratch
    L: Scratch
    #: ``[a | B]`` of ``(dls I + J J') [a | B] = [acc | J]`` (m x (n + 1)).
    sol: Scratch
    #: The commanded joint acceleration (n) [rad/s^2].
    ddq: Scratch
    s: Scratch
    drift: Scratch


@njit(cache=True, inline="always")
def ct_pd_step(
    tick: Tick, gains: Gains, tables: tuple[()], state: State, work: Work, tau: np.ndarray
) -> int:
    """One computed-torque tick (the module docstring's equations).

    Returns:
        :data:`OK` or :data:`DLS_FAILED`.
    """
    s = tick.sizes
    m, n, nb, pe, po = s.m, s.n, s.nb, s.pe, s.po
    J, j_prev, dq = tick.J, state.j_prev, tick.dq
    started = state.started[0] != 0.0
    acc, sol, ddq = work.acc, work.sol, work.ddq
    feedforward = gains.feedforward != 0.0
    if feedforward:
        momentum_drift_into(tick.v, flat(tick.T), tick.Jw, tick.x, (nb, n, pe, po, s.nee),
                            work.s, work.drift)  # fmt: skip
    for i in range(m):
        jdq = 0.0
        for c in range(n):
            jdq += J[i, c] * dq[c]
        if feedforward:
            jdq += work.drift[i]
        jdot_dq = 0.0
        if started:
            for c in range(n):
                jdot_dq += (J[i, c] - j_prev[i, c]) * dq[c]
            jdot_dq = jdot_dq / tick.h
        acc[i] = (tick.xdd_d[i] - gains.kd * (jdq - tick.xd_d[i])
                  - gains.kp * tick.e[i] - jdot_dq)  # fmt: skip
    # J is kept before the solve can fail, and the start flag with it
    for i in range(m):
        for c in range(n):
            j_prev[i, c] = J[i, c]
    state.started[0] = 1.0
    # (dls I + J J') [a | B] = [acc | J]
    dls_gram_into(flat(J), work.G, m, n, gains.dls)
    for i in range(m):
        sol[i, 0] = acc[i]
        for c in range(n):
            sol[i, 1 + c] = J[i, c]
    if not cholesky_into(work.G, work.L, m):
        return DLS_FAILED
    cholesky_solve_into(work.L, flat(sol), m, n + 1)
    # ddq = J' a - k_null (I - J' B) dq; tau = M0* ddq + C0* dq
    for a in range(n):
        acc_a = 0.0
        for i in range(m):
            acc_a += J[i, a] * sol[i, 0]
        ddq[a] = acc_a
    for a in range(n):
        null = 0.0
        for b in range(n):
            jb = 0.0
            for i in range(m):
                jb += J[i, a] * sol[i, 1 + b]
            null += ((1.0 if a == b else 0.0) - jb) * dq[b]
        ddq[a] = ddq[a] - gains.k_null * null
    M, C = tick.M, tick.C
    for i in range(n):
        s1 = 0.0
        s2 = 0.0
        for c in range(n):
            s1 += M[i, c] * ddq[c]
            s2 += C[i, c] * dq[c]
        tau[i] = s1 + s2
    return OK


class ComputedTorquePD(CompiledController):
    """Task-space computed torque + PD.

    Args:
        robot: Nominal robot (position or pose task).
        reference: Desired paths.
        period: Control period [s].
        **gains: Keys of :class:`ComputedTorqueGains`.
    """

    name = "ct-pd"
    params_table = "ct_pd"
    tracks_orientation = True
    Params = ComputedTorqueGains

    def __init__(
        self, robot: FreeFloatingRobot, reference: TaskReference, period: float, **gains: Any
    ) -> None:
        """Check the gains; no ``J_prev`` yet, so the first tick takes ``J_dot dq = 0``."""
        super().__init__(robot, reference, period)
        self.gains = ComputedTorqueGains(**gains)
        m, n = robot.m, robot.n
        self._state = State(np.zeros((m, n)), np.zeros(1))

    def reset(self, measurement: Any) -> None:
        """Forget the previous Jacobian."""
        self._state = State(np.zeros((self.robot.m, self.robot.n)), np.zeros(1))
        super().reset(measurement)

    def _current(self) -> State:
        return self._state if self._runner is None else self._runner.state()

    @property
    def j_prev(self) -> np.ndarray | None:
        """The last tick's ``J`` (m x n) [m/rad], or None before the first tick."""
        state = self._current()
        return np.array(state.j_prev) if state.started[0] != 0.0 else None

    @j_prev.setter
    def j_prev(self, value: np.ndarray | None) -> None:
        m, n = self.robot.m, self.robot.n
        state = State(np.zeros((m, n)) if value is None else np.array(value).reshape(m, n),
                      np.array([0.0 if value is None else 1.0]))  # fmt: skip
        self._state = state
        if self._runner is not None:
            self._runner.load_state(state)

    def stability(self, sample: StabilitySample) -> list[StabilityFigure]:
        """The task PD loop and the null-space damping, per tick.

        Computed torque makes each task direction a double integrator whose
        gains the plant scales by ``M*^-1 M0`` (the inertia ratio, ``r``); the
        worse end of its range decides.

        Args:
            sample: Along the paths.

        Returns:
            The figures.
        """
        g, h, who = self.gains, sample.h, self.name or "ct-pd"
        radius = max(
            zoh_pd_radius(g.kp * r, g.kd * r, h) for r in (sample.ratio_min, sample.ratio_max)
        )
        return [
            StabilityFigure(who, "spectral radius of the task PD over one tick", radius, 1.0,
                            "task PD loop, kp and kd scaled by the inertia ratio",
                            "lower kp or kd"),
            StabilityFigure(who, "k_null h r_max", g.k_null * h * sample.ratio_max, 2.0,
                            "null-space damping", "lower k_null"),
        ]  # fmt: skip

    def compiled(self) -> CompiledForm:
        """:func:`ct_pd_step` on the nominal ``J`` the loop computes.

        Returns:
            The form.
        """
        g = self.gains
        m, n, nb = self.robot.m, self.robot.n, self.robot.nb
        k = max(nb, m, n)
        state = self._current()
        return CompiledForm(
            step=ct_pd_step,
            gains=Gains(g.kp, g.kd, g.k_null, g.dls, float(g.momentum_feedforward)),
            state=State(np.array(state.j_prev), np.array(state.started)),
            work=Work((m,), (m * m,), (k * k,), (m, n + 1), (n,), (nb,), (m,)),
            needs=("J",),
            failures={DLS_FAILED: "damped least squares failed"},
        )

    def set_compiled_state(self, state: Any) -> None:
        """Take back ``J_prev`` after a fused run."""
        self._state = State(np.array(state.j_prev), np.array(state.started))
        super().set_compiled_state(state)
