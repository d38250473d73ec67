"""The controller of ``task_pd.py``, written once in the compiled form: both loops run it.

The step is a numba function of the documented signature
(``dffsm.control.compiled``): ``step(tick, gains, tables, state, work, tau)``.
``tick`` carries the readings, the reference and the nominal model the loop
has computed (``M*``, ``C*``, and ``J`` because the form asks for it); the
step writes ``tau`` and allocates nothing (``work`` is its scratch). The fused
loop compiles it into its control kernel (``summary.json``: ``loop = "fused"``);
on the object loop (another plant engine, say) ``CompiledController`` runs the
very same function.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from dffsm.control.compiled import CompiledController, CompiledForm
from dffsm.numerics.linalg import cholesky_into, cholesky_solve_into, dls_gram_into

# the gain vector, by name
KP, KD, K_NULL, DLS = range(4)


@njit(cache=True, inline="always")
def task_pd_step(tick, gains, tables, state, work, tau):
    """Task-space PD + nominal feedforward + null-space damping; 0, or 1 if the solve fails."""
    n, m, nb = tick.sizes.n, tick.sizes.m, tick.sizes.nb
    J, M, C, x, ref = tick.J, tick.M, tick.C, tick.x, tick.ref
    dq = tick.v[nb:]
    # scratch: the commanded task acceleration, J J' + dls I, its factor, [a | B], ddq
    acc, G = work[:m], work[m : m + m * m]
    L = work[m + m * m : m + 2 * m * m]
    sol = work[m + 2 * m * m : m + 2 * m * m + m * (n + 1)]
    ddq = work[m + 2 * m * m + m * (n + 1) : m + 2 * m * m + m * (n + 1) + n]
    for i in range(m):
        jdq = 0.0
        for c in range(n):
            jdq += J[i * n + c] * dq[c]
        acc[i] = ref[2 * m + i] - gains[KD] * (jdq - ref[m + i]) - gains[KP] * (x[i] - ref[i])
    # (dls I + J J') [a | B] = [acc | J]: a = (J J')^-1 acc, J# = J' a, J# J = J' B
    dls_gram_into(J, G, m, n, gains[DLS])
    for i in range(m):
        sol[i * (n + 1)] = acc[i]
        for c in range(n):
            sol[i * (n + 1) + 1 + c] = J[i * n + c]
    if not cholesky_into(G, L, m):
        return 1
    cholesky_solve_into(L, sol, m, n + 1)
    for a in range(n):
        s = 0.0
        for i in range(m):
            s += J[i * n + a] * sol[i * (n + 1)]
        null = 0.0
        for b in range(n):
            jb = 0.0
            for i in range(m):
                jb += J[i * n + a] * sol[i * (n + 1) + 1 + b]
            null += ((1.0 if a == b else 0.0) - jb) * dq[b]
        ddq[a] = s - gains[K_NULL] * null
    for i in range(n):
        s = 0.0
        for c in range(n):
            s += M[i * n + c] * ddq[c] + C[i * n + c] * dq[c]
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

    def __init__(self, robot, reference, period, kp=25.0, kd=10.0, k_null=2.0, dls=1e-3):
        """Keep the model and the gains."""
        super().__init__(robot, reference, period)
        self.gains = np.array([kp, kd, k_null, dls], dtype=float)

    def compiled(self):
        """The step, its gains and the size of its scratch; it needs the nominal J."""
        m, n = self.robot.m, self.robot.n
        return CompiledForm(
            step=task_pd_step,
            gains=self.gains,
            work=m + 2 * m * m + m * (n + 1) + n,
            needs=("J",),
            failures={1: "J J' + dls I is not positive definite"},
        )
