"""The stages of fixed-step RK4 in the chart of the configuration manifold (RKMK).

Both plants share them: the object loop's :class:`~dffsm.simulation.engines.pinocchio.Plant`
and the fused loop's stage kernels.
"""

from __future__ import annotations

import numpy as np

from .._jit import njit

__all__ = ["rk4_combine_into", "rk4_stage_into"]


@njit(cache=True, inline="always")
def rk4_stage_into(
    c: float, x: np.ndarray, v: np.ndarray, a: np.ndarray, xi: np.ndarray, vs: np.ndarray, nv: int
) -> None:
    """The next RK4 stage's chart offset ``xi = c x`` and velocity ``vs = v + c a``.

    Args:
        c: Half a step, then a step [s].
        x: The last stage's chart velocity (``v`` at the first stage).
        v: The velocity at the step's start.
        a: The last stage's acceleration.
        xi: Output chart offset.
        vs: Output stage velocity.
        nv: Velocity dimension.
    """
    for r in range(nv):
        xi[r] = c * x[r]
        vs[r] = v[r] + c * a[r]


@njit(cache=True, inline="always")
def rk4_combine_into(
    dt: float,
    x: tuple[np.ndarray, np.ndarray, np.ndarray],
    v: np.ndarray,
    acc: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    xi: np.ndarray,
    nv: int,
) -> None:
    """RK4's weights: the chart step ``xi = dt/6 (v + 2 x2 + 2 x3 + x4)``, ``v`` moved in place.

    Args:
        dt: Step [s].
        x: The chart velocities of stages 2, 3, 4 (stage 1's is ``v``).
        v: The velocity at the step's start, replaced by the new one.
        acc: The four stages' accelerations.
        xi: Output chart step.
        nv: Velocity dimension.
    """
    x2, x3, x4 = x
    a1, a2, a3, a4 = acc
    w = dt / 6.0
    for r in range(nv):
        xi[r] = w * (v[r] + 2.0 * x2[r] + 2.0 * x3[r] + x4[r])
        v[r] = v[r] + w * (a1[r] + 2.0 * a2[r] + 2.0 * a3[r] + a4[r])
