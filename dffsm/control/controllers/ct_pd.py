"""Task-space computed torque with PD on the nominal reduced model (a classical baseline).

``x_ddot_cmd = x_d_ddot - K_d (J dq - x_d_dot) - K_p (x - x_d)``,
``ddq_cmd = J#(x_ddot_cmd - J_dot dq) - k_n (I - J# J) dq`` (null-space damping
of the redundant joints), ``tau = M0 ddq_cmd + C0 dq``. ``J`` is the nominal
generalized Jacobian; ``J_dot dq`` is the backward difference of ``J`` over the
last period; with ``momentum_feedforward`` the task velocity is
``J dq + drift_hat``, the drift of the momentum measured from the readings
(docs/math.md 10.5). No observer, no adaptation (docs/math.md section 7). The tick is
one compiled function, :func:`ct_pd_tick`, that the fused loop and
:meth:`ComputedTorquePD.step` both call.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ..._jit import njit
from ...exceptions import DffsmError
from ...measurement import Measurement
from ...model.elimination import momentum_drift_into
from ...model.robot import FreeFloatingRobot
from ...numerics.linalg import cholesky_into, cholesky_solve_into, dls_gram_into
from ...params import check_non_negative
from ...paths import TaskReference
from ..compiled import CompiledForm, Tick, TickBuilder
from .base import Controller

__all__ = ["CT_PD_GAINS", "ComputedTorqueGains", "ComputedTorquePD", "CtPdWork", "ct_pd_tick"]

#: The gain vector, in order; :data:`KP` ... :data:`DLS` index it.
CT_PD_GAINS = ("kp", "kd", "k_null", "dls", "momentum_feedforward")
KP, KD, K_NULL, DLS, FEEDFORWARD = range(len(CT_PD_GAINS))
#: Status of :func:`ct_pd_tick`.
OK, DLS_FAILED = 0, 1


@dataclass(frozen=True)
class ComputedTorqueGains:
    """Gains of the computed-torque baseline.

    Attributes:
        kp: Task stiffness [1/s^2].
        kd: Task damping [1/s].
        k_null: Null-space joint damping [1/s].
        dls: Damping of the least-squares inverse [m^2].
        momentum_feedforward: Add the task drift of a nonzero momentum to the
            task velocity estimate (docs/math.md 10.5); false: momentum-unaware.
    """

    kp: float = 25.0
    kd: float = 10.0
    k_null: float = 2.0
    dls: float = 1e-3
    momentum_feedforward: bool = False

    def __post_init__(self) -> None:
        """Reject negative gains."""
        check_non_negative(self, "ct_pd", ("kp", "kd", "k_null", "dls"), "computed-torque gains")


class CtPdWork(NamedTuple):
    """Scratch of one tick, flat float64."""

    acc: np.ndarray
    G: np.ndarray
    L: np.ndarray
    sol: np.ndarray
    ddq: np.ndarray
    s: np.ndarray
    drift: np.ndarray


@njit(cache=True, inline="always")
def ct_pd_tick(
    g: np.ndarray,
    h: float,
    started: bool,
    x: np.ndarray,
    ref: np.ndarray,
    v: np.ndarray,
    model: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    j_prev: np.ndarray,
    tau: np.ndarray,
    work: CtPdWork,
    sizes: tuple[int, int, int, int],
) -> int:
    """One computed-torque tick (the module docstring's equations).

    Args:
        g: Gains, ordered as :data:`CT_PD_GAINS`.
        h: Control period [s].
        started: False on the first tick (no ``J_dot dq`` yet).
        x: Measured task positions (m) [m].
        ref: ``x_d``, ``x_d_dot``, ``x_d_ddot`` at the tick (3m) [m, m/s, m/s^2].
        v: Measured full velocity (nv) [m/s, rad/s]: base twist, then ``dq``.
        model: ``(J, M*, C*, T, Jw)``: the nominal generalized Jacobian (m x n),
            the reduced inertia and Coriolis matrices (n x n), the velocity map
            (nv x n), all flat, and the world joint Jacobians ``data.J`` (6 x nv).
        j_prev: The last tick's ``J`` (m x n), replaced by this tick's.
        tau: Output torque (n) [N m], before saturation.
        work: Scratch.
        sizes: ``(m, n, nb, pe)``: task rows, joints, base velocity size, rows
            per end effector.

    Returns:
        :data:`OK` or :data:`DLS_FAILED`.
    """
    Jh, Mr, Cr, T, Jw = model
    m, n, nb, pe = sizes
    dq = v[nb:]
    acc = work.acc
    feedforward = g[FEEDFORWARD] != 0.0
    if feedforward:
        momentum_drift_into(v, T, Jw, x, (nb, n, pe, m // pe), work.s, work.drift)
    for i in range(m):
        jdq = 0.0
        for c in range(n):
            jdq += Jh[i * n + c] * dq[c]
        if feedforward:
            jdq += work.drift[i]
        jdot_dq = 0.0
        if started:
            for c in range(n):
                jdot_dq += (Jh[i * n + c] - j_prev[i * n + c]) * dq[c]
            jdot_dq = jdot_dq / h
        acc[i] = ref[2 * m + i] - g[KD] * (jdq - ref[m + i]) - g[KP] * (x[i] - ref[i]) - jdot_dq
    # J is kept before the solve can fail
    for i in range(m * n):
        j_prev[i] = Jh[i]
    # (dls I + J J') [a | B] = [acc | J]
    Gm, L, sol = work.G, work.L, work.sol
    dls_gram_into(Jh, Gm, m, n, g[DLS])
    for i in range(m):
        sol[i * (n + 1)] = acc[i]
        for c in range(n):
            sol[i * (n + 1) + 1 + c] = Jh[i * n + c]
    if not cholesky_into(Gm, L, m):
        return DLS_FAILED
    cholesky_solve_into(L, sol, m, n + 1)
    # ddq = J' a - k_null (I - J' B) dq; tau = M0* ddq + C0* dq
    ddq = work.ddq
    for a in range(n):
        s = 0.0
        for i in range(m):
            s += Jh[i * n + a] * sol[i * (n + 1)]
        ddq[a] = s
    for a in range(n):
        s = 0.0
        for b in range(n):
            jb = 0.0
            for i in range(m):
                jb += Jh[i * n + a] * sol[i * (n + 1) + 1 + b]
            s += ((1.0 if a == b else 0.0) - jb) * dq[b]
        ddq[a] = ddq[a] - g[K_NULL] * s
    for i in range(n):
        s1 = 0.0
        s2 = 0.0
        for c in range(n):
            s1 += Mr[i * n + c] * ddq[c]
            s2 += Cr[i * n + c] * dq[c]
        tau[i] = s1 + s2
    return OK


@njit(cache=True, inline="always")
def ct_pd_compiled_step(
    tick: Tick,
    gains: np.ndarray,
    tables: np.ndarray,
    state: np.ndarray,
    work: np.ndarray,
    tau: np.ndarray,
) -> int:
    """The baseline's compiled step (:mod:`dffsm.control.compiled`): :func:`ct_pd_tick`.

    ``state`` is ``[J_prev (m x n), started]``, ``work`` the fields of
    :class:`CtPdWork` end to end; the step needs the nominal ``J``.

    Returns:
        0, or :data:`DLS_FAILED`.
    """
    _, _, n, m, nb, _, _, pe, _ = tick.sizes
    k = max(nb, m, n)
    a, b, c, d = m, m + m * m, m + m * m + k * k, m + m * m + k * k + m * (n + 1)
    e = d + n
    w = CtPdWork(work[:a], work[a:b], work[b:c], work[c:d], work[d:e], work[e : e + nb],
                 work[e + nb : e + nb + m])  # fmt: skip
    started = state[m * n] != 0.0
    status = ct_pd_tick(gains, tick.h, started, tick.x, tick.ref, tick.v,
                        (tick.J, tick.M, tick.C, tick.T, tick.Jw), state[: m * n], tau, w,
                        (m, n, nb, pe))  # fmt: skip
    # J_prev is kept before the solve can fail: the start flag goes with it
    state[m * n] = 1.0
    return status


class ComputedTorquePD(Controller):
    """Task-space computed torque + PD.

    Args:
        robot: Nominal robot (position task).
        reference: Desired paths.
        gains: Gains.
        period: Control period [s].
    """

    name = "ct-pd"
    params_table = "ct_pd"

    def __init__(
        self,
        robot: FreeFloatingRobot,
        reference: TaskReference,
        gains: ComputedTorqueGains,
        period: float,
    ) -> None:
        """Set up; call :meth:`reset` before the first step."""
        self.robot = robot
        self.reference = reference
        self.gains = gains
        self.h = float(period)
        self.j_prev: np.ndarray | None = None
        nb, m, n = robot.nb, robot.m, robot.n
        #: Builds each tick's readings and nominal model (with ``J``), as the fused loop does.
        self.ticks = TickBuilder(robot, reference, period, ("J",))
        k = max(nb, m, n)
        self.work = CtPdWork(np.zeros(m), np.zeros(m * m), np.zeros(k * k),
                             np.zeros(m * (n + 1)), np.zeros(n), np.zeros(nb),
                             np.zeros(m))  # fmt: skip
        self._jp, self._tau = np.zeros(m * n), np.zeros(n)
        self._g = self.gains_vector()

    @classmethod
    def from_scenario(
        cls,
        scenario: Any,
        robot: FreeFloatingRobot,
        reference: TaskReference,
        period: float,
        *,
        name: str = "ct-pd",
        momentum_feedforward: bool | None = None,
    ) -> ComputedTorquePD:
        """The baseline a scenario describes (``[ct_pd]``).

        Args:
            scenario: The :class:`~dffsm.scenario.Scenario`.
            robot: The nominal robot.
            reference: The desired paths.
            period: Control period [s].
            name: The registry name.
            momentum_feedforward: Override ``[ct_pd] momentum_feedforward`` (the
                registry's momentum-aware name sets it).

        Returns:
            The controller.
        """
        import dataclasses

        gains = scenario.ct_pd
        if momentum_feedforward is not None:
            gains = dataclasses.replace(gains, momentum_feedforward=momentum_feedforward)
        ctrl = cls(robot, reference, gains, period)
        ctrl.name = name
        return ctrl

    def gains_vector(self) -> np.ndarray:
        """The gains :func:`ct_pd_tick` reads, ordered as :data:`CT_PD_GAINS`.

        Returns:
            The vector.
        """
        return np.array([float(getattr(self.gains, name)) for name in CT_PD_GAINS])

    def reset(self, measurement: Measurement) -> None:
        """Forget the previous Jacobian."""
        self.j_prev = None
        self._g = self.gains_vector()  # once a run, not a vector a tick

    def step(self, t: float, measurement: Measurement) -> np.ndarray:
        """Torques for the next period (see the module docstring): :func:`ct_pd_tick`."""
        m, n, nb = self.robot.m, self.robot.n, self.robot.nb
        tick = self.ticks.build(0, t, measurement, np.zeros(n))
        started = self.j_prev is not None
        if started:
            self._jp[:] = self.j_prev
        status = ct_pd_tick(self._g, self.h, started, tick.x, tick.ref, tick.v,
                            (tick.J, tick.M, tick.C, tick.T, tick.Jw), self._jp, self._tau,
                            self.work, (m, n, nb, len(self.robot.pos_rows)))  # fmt: skip
        self.j_prev = self._jp.copy()
        if status != OK:
            raise DffsmError(f"damped least squares failed at t={t:g} s")
        return self._tau.copy()

    def compiled(self) -> CompiledForm:
        """:func:`ct_pd_compiled_step` on the nominal ``J`` the loop computes.

        Returns:
            The form.
        """
        m, n = self.robot.m, self.robot.n
        k = max(self.robot.nb, m, n)
        started = self.j_prev is not None
        j_prev = self.j_prev if self.j_prev is not None else np.zeros(m * n)
        return CompiledForm(
            step=ct_pd_compiled_step,
            gains=self.gains_vector(),
            state=np.concatenate([np.ravel(j_prev), [float(started)]]),
            work=m + m * m + k * k + m * (n + 1) + n + self.robot.nb + m,
            needs=("J",),
            failures={DLS_FAILED: "damped least squares failed"},
        )

    def set_compiled_state(self, state: np.ndarray) -> None:
        """Take back ``J_prev`` (see :meth:`compiled`)."""
        mn = self.robot.m * self.robot.n
        self.j_prev = np.array(state[:mn]) if state[mn] != 0.0 else None
