"""The controller of ``task_pd.py``, written once in the compiled form: both loops run it.

The step is a numba function of the documented signature
(``dffsm.control.compiled``): ``step(tick, gains, tables, state, work, tau)``.
``tick`` carries the readings, the reference and the nominal model the loop
has computed (``M*``, ``C*``, and ``J`` because the form asks for it), as
arrays of the shapes of the mathematics; ``gains`` and ``work`` are the named
tuples the form declares, carved out of the loop's buffers by name. The step
writes ``tau`` and allocates nothing. The fused loop compiles it into its
control kernel (``summary.json``: ``loop = "fused"``); on the object loop
(another plant engine, say) ``CompiledController`` runs the very same function.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from numba import njit

from dffsm.control.compiled import CompiledController, CompiledForm
from dffsm.numerics.linalg import cholesky_into, cholesky_solve_into, dls_gram_into


class Gains(NamedTuple):
    """The gains the step reads."""

    kp: float  # task stiffness [1/s^2]
    kd: float  # task damping [1/s]
    k_null: float  # null-space joint damping [1/s]
    dls: float  # damping of the least-squares inverse [m^2]


class Work(NamedTuple):
    """The step's scratch: each field's shape in the form, an array in the step."""

    acc: Any  # the commanded task acceleration (m)
    G: Any  # J J' + dls I (m x m)
    L: Any  # its Cholesky factor (m x m)
    sol: Any  # [a | B] of (J J' + dls I) [a | B] = [acc | J]  (m x (n + 1))
    ddq: Any  # the commanded joint acceleration (n)


@njit(cache=True, inline="always")
def task_pd_step(tick, gains: Gains, tables, state, work: Work, tau):
    """Task-space PD + nominal feedforward + null-space damping; 0, or 1 if the solve fails."""
    n, m = tick.sizes.n, tick.sizes.m
    J, M, C, dq = tick.J, tick.M, tick.C, tick.dq
    acc, sol, ddq = work.acc, work.sol, work.ddq
    for i in range(m):
        jdq = 0.0
        for c in range(n):
            jdq += J[i, c] * dq[c]
        # tick.e is x - x_d, and on a pose task's orientation rows the log map
        acc[i] = tick.xdd_d[i] - gains.kd * (jdq - tick.xd_d[i]) - gains.kp * tick.e[i]
    # (dls I + J J') [a | B] = [acc | J]: a = (J J')^-1 acc, J# = J' a, J# J = J' B
    dls_gram_into(J.ravel(), work.G.ravel(), m, n, gains.dls)
    for i in range(m):
        sol[i, 0] = acc[i]
        for c in range(n):
            sol[i, 1 + c] = J[i, c]
    if not cholesky_into(work.G.ravel(), work.L.ravel(), m):
        return 1
    cholesky_solve_into(work.L.ravel(), sol.ravel(), m, n + 1)
    for a in range(n):
        s = 0.0
        for i in range(m):
            s += J[i, a] * sol[i, 0]
        null = 0.0
        for b in range(n):
            jb = 0.0
            for i in range(m):
                jb += J[i, a] * sol[i, 1 + b]
            null += ((1.0 if a == b else 0.0) - jb) * dq[b]
        ddq[a] = s - gains.k_null * null
    for i in range(n):
        s = 0.0
        for c in range(n):
            s += M[i, c] * ddq[c] + C[i, c] * dq[c]
        tau[i] = s
    return 0


class TaskPDCompiled(CompiledController):
    """Task-space PD + nominal feedforward + null-space damping, compiled.

    Args:
        robot: The controller's nominal robot.
        reference: The desired paths.
        period: Control period [s].
        kp: Task stiffness [1/s^2].
        kd: Task damping [1/s].
        k_null: Null-space joint damping [1/s].
        dls: Damping of the least-squares inverse [m^2].
    """

    #: It reads the task error from ``tick.e``: a pose task's orientation rows work too.
    tracks_orientation = True

    def __init__(self, robot, reference, period, kp=25.0, kd=10.0, k_null=2.0, dls=1e-3):
        """Keep the model and the gains."""
        super().__init__(robot, reference, period)
        self.gains = Gains(float(kp), float(kd), float(k_null), float(dls))

    def compiled(self):
        """The step, its gains and the shapes of its scratch; it needs the nominal J."""
        m, n = self.robot.m, self.robot.n
        return CompiledForm(
            step=task_pd_step,
            gains=self.gains,
            work=Work(acc=(m,), G=(m, m), L=(m, m), sol=(m, n + 1), ddq=(n,)),
            needs=("J",),
            failures={1: "J J' + dls I is not positive definite"},
        )
