"""The fused loop's kernels: the reading, the base elimination, the RK4 stages.

A tick is ``crba`` -> :func:`model_kernel` -> ``computeCoriolisMatrix`` ->
the control kernel (composed for the run's controller and observer, see
:mod:`~dffsm.simulation.fused.compose`, from :func:`tick_inputs`,
:func:`after_control` and :func:`end_of_control`) -> 3 x (``aba`` ->
:func:`stage_kernel`) -> ``aba`` -> :func:`finish_kernel` (which also takes
the next reading, :func:`measure_kernel`). Every kernel reads and writes the
one buffer ``F`` (:mod:`~dffsm.simulation.fused.layout`) and allocates nothing.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..._jit import njit
from ...control.tick import Tick, TickSizes
from ...model.elimination import base_elimination_into, reduced_coriolis_into
from ...model.forward_kinematics import (
    FREE_FLYER_ROOT,
    pose_rows_into,
    rotations_into,
    task_positions_into,
)
from ...model.jhat import frame_jacobian_into
from ...numerics.lie import se2_chart_rate, se2_integrate, se3_chart_rate, se3_integrate
from ...numerics.rk4 import rk4_combine_into, rk4_stage_into
from ...numerics.so3 import task_error_into
from ...numerics.views import view
from ..engines.base import MAX_SPEED
from .layout import (
    DHAT_OFF,
    DT,
    EXACT_QV,
    F_A,
    F_ACC,
    F_AXIS_NOM,
    F_AXIS_TRUE,
    F_C_STATE,
    F_CHART,
    F_COM_TRUE,
    F_CR,
    F_CT,
    F_D_ZERO,
    F_DIST,
    F_E,
    F_EE_ROT_TRUE,
    F_FS,
    F_INERTIA_TRUE,
    F_J,
    F_JF,
    F_LB,
    F_LOOP,
    F_MASS_TRUE,
    F_MOM,
    F_MR,
    F_NOISE,
    F_NU,
    F_O_STATE,
    F_OM_T,
    F_P,
    F_PF,
    F_PFT,
    F_PLACE_NOM,
    F_Q,
    F_QM,
    F_QS,
    F_R,
    F_REF,
    F_SIGMA,
    F_SO3,
    F_T,
    F_TAU,
    F_V,
    F_VM,
    F_VO_T,
    F_VS,
    F_XD,
    F_XI,
    F_XM,
    F_XT,
    HAS_DIST,
    I_EE_BODY,
    I_IQ_NOM,
    I_KIND_NOM,
    I_PARENT_NOM,
    I_PARENT_TRUE,
    I_SUPPORT,
    LASTART,
    LDELTA,
    LDHAT,
    LMOM,
    LQ,
    LTAU,
    LTHETA,
    LV,
    LX,
    LXD,
    NOISE_W,
    NOMINAL_FK,
    OBSERVER,
    SATURATE,
    SHARED_R,
    STAGE_SHIFT,
    STEPS,
    SUB,
    SUBSTEP,
    THETA_OFF,
    TICK,
    TICK0,
    TORQUE_LIMIT,
    TRUE_FK,
    H,
    counters_ok,
    ints,
    iregion,
    log,
    logged,
    region,
    row,
    sizes_of,
)

__all__ = [
    "after_control",
    "end_of_control",
    "finish_kernel",
    "reading_kernel",
    "measure_kernel",
    "model_kernel",
    "stage_kernel",
    "tick_inputs",
]

#: Status codes of the kernels (0: go on). A compiled step's own code c comes back as
#: CONTROLLER_FAILED + c (the controller's) or OBSERVER_FAILED + c (the observer's).
OK, BASE_NOT_PD, TAU_NOT_FINITE, V_BAD, PAST_END = range(5)
CONTROLLER_FAILED, OBSERVER_FAILED = 1000, 2000


@njit(inline="always")
def _task_positions(
    F: np.ndarray,
    I: np.ndarray,  # noqa: E741
    q: np.ndarray,
    pe: int,
    out: np.ndarray,
    nominal: bool,
) -> None:
    """End-effector positions at ``q`` from the true (or nominal) tables.

    Leaves the body rotations in R and the joint origins in P.
    """
    fk = NOMINAL_FK if nominal else TRUE_FK
    task_positions_into(
        q,
        iregion(I, fk[0]),
        iregion(I, fk[1]),
        iregion(I, fk[2]),
        region(F, I, fk[3]),
        region(F, I, fk[4]),
        region(F, I, fk[5]),
        iregion(I, I_EE_BODY),
        region(F, I, fk[6]),
        pe,
        region(F, I, F_R),
        region(F, I, F_P),
        out,
    )


@njit(cache=True, error_model="numpy")
def _momentum(F: np.ndarray, I: np.ndarray, v: np.ndarray, nbod: int, nb: int) -> None:  # noqa: E741
    """World-frame centroidal momentum from the rotations and origins in R, P.

    The bodies' spatial momenta summed in the world frame, the angular part
    moved to the system CoM (docs/math.md 10.1), then the root's rows:
    ``(p_x, p_y, L_z)`` planar. Called right after :func:`_task_positions` at
    the same configuration.
    """
    parent = iregion(I, I_PARENT_TRUE)
    R = region(F, I, F_R)
    P = region(F, I, F_P)
    axis = region(F, I, F_AXIS_TRUE)
    mass = region(F, I, F_MASS_TRUE)
    com = region(F, I, F_COM_TRUE)
    inertia = region(F, I, F_INERTIA_TRUE)
    om = region(F, I, F_OM_T)
    vo = region(F, I, F_VO_T)
    out = region(F, I, F_MOM)
    lin = (v[0], v[1], 0.0) if nb == 3 else (v[0], v[1], v[2])
    ang = (0.0, 0.0, v[2]) if nb == 3 else (v[3], v[4], v[5])
    for r in range(3):
        vo[3 * 0 + r] = (
            R[9 * 0 + 3 * r] * lin[0]
            + R[9 * 0 + 3 * r + 1] * lin[1]
            + R[9 * 0 + 3 * r + 2] * lin[2]
        )
        om[3 * 0 + r] = (
            R[9 * 0 + 3 * r] * ang[0]
            + R[9 * 0 + 3 * r + 1] * ang[1]
            + R[9 * 0 + 3 * r + 2] * ang[2]
        )
    for b in range(1, nbod):
        p = parent[b]
        qd = v[nb + b - 1]
        d0, d1, d2 = P[3 * b] - P[3 * p], P[3 * b + 1] - P[3 * p + 1], P[3 * b + 2] - P[3 * p + 2]
        w0, w1, w2 = om[3 * p], om[3 * p + 1], om[3 * p + 2]
        vo[3 * b] = vo[3 * p] + w1 * d2 - w2 * d1
        vo[3 * b + 1] = vo[3 * p + 1] + w2 * d0 - w0 * d2
        vo[3 * b + 2] = vo[3 * p + 2] + w0 * d1 - w1 * d0
        for r in range(3):
            a = (
                R[9 * b + 3 * r] * axis[3 * b]
                + R[9 * b + 3 * r + 1] * axis[3 * b + 1]
                + R[9 * b + 3 * r + 2] * axis[3 * b + 2]
            )
            om[3 * b + r] = om[3 * p + r] + a * qd
    L0 = L1 = L2 = K0 = K1 = K2 = 0.0
    mtot = g0 = g1 = g2 = 0.0
    for b in range(nbod):
        # lever c = R_b com_b; CoM velocity v_o + omega x c
        c0 = R[9 * b] * com[3 * b] + R[9 * b + 1] * com[3 * b + 1] + R[9 * b + 2] * com[3 * b + 2]
        c1 = (
            R[9 * b + 3] * com[3 * b]
            + R[9 * b + 4] * com[3 * b + 1]
            + R[9 * b + 5] * com[3 * b + 2]
        )
        c2 = (
            R[9 * b + 6] * com[3 * b]
            + R[9 * b + 7] * com[3 * b + 1]
            + R[9 * b + 8] * com[3 * b + 2]
        )
        w0, w1, w2 = om[3 * b], om[3 * b + 1], om[3 * b + 2]
        u0 = vo[3 * b] + w1 * c2 - w2 * c1
        u1 = vo[3 * b + 1] + w2 * c0 - w0 * c2
        u2 = vo[3 * b + 2] + w0 * c1 - w1 * c0
        mb = mass[b]
        L0 += mb * u0
        L1 += mb * u1
        L2 += mb * u2
        # R I R' omega: body-frame rates, inertia, back to the world
        b0 = R[9 * b] * w0 + R[9 * b + 3] * w1 + R[9 * b + 6] * w2
        b1 = R[9 * b + 1] * w0 + R[9 * b + 4] * w1 + R[9 * b + 7] * w2
        b2 = R[9 * b + 2] * w0 + R[9 * b + 5] * w1 + R[9 * b + 8] * w2
        i0 = inertia[9 * b] * b0 + inertia[9 * b + 1] * b1 + inertia[9 * b + 2] * b2
        i1 = inertia[9 * b + 3] * b0 + inertia[9 * b + 4] * b1 + inertia[9 * b + 5] * b2
        i2 = inertia[9 * b + 6] * b0 + inertia[9 * b + 7] * b1 + inertia[9 * b + 8] * b2
        x0, x1, x2 = P[3 * b] + c0, P[3 * b + 1] + c1, P[3 * b + 2] + c2
        mtot += mb
        g0 += mb * x0
        g1 += mb * x1
        g2 += mb * x2
        K0 += R[9 * b] * i0 + R[9 * b + 1] * i1 + R[9 * b + 2] * i2 + mb * (x1 * u2 - x2 * u1)
        K1 += R[9 * b + 3] * i0 + R[9 * b + 4] * i1 + R[9 * b + 5] * i2 + mb * (x2 * u0 - x0 * u2)
        K2 += R[9 * b + 6] * i0 + R[9 * b + 7] * i1 + R[9 * b + 8] * i2 + mb * (x0 * u1 - x1 * u0)
    # angular momentum about the system CoM: K_G = K_O - p_G x L
    g0, g1, g2 = g0 / mtot, g1 / mtot, g2 / mtot
    K0 -= g1 * L2 - g2 * L1
    K1 -= g2 * L0 - g0 * L2
    K2 -= g0 * L1 - g1 * L0
    if nb == 3:
        out[0], out[1], out[2] = L0, L1, K2
    else:
        out[0], out[1], out[2], out[3], out[4], out[5] = L0, L1, L2, K0, K1, K2


@njit(inline="always")
def _integrate(root: int, q: np.ndarray, xi: np.ndarray, out: np.ndarray) -> None:
    if root == FREE_FLYER_ROOT:
        se3_integrate(q, xi, out)
    else:
        se2_integrate(q, xi, out)


@njit(inline="always")
def _chart(root: int, xi: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    if root == FREE_FLYER_ROOT:
        se3_chart_rate(xi, v, out)
    else:
        se2_chart_rate(xi, v, out)


@njit(cache=True, error_model="numpy")
def measure_kernel(F: np.ndarray, I: np.ndarray, k: int, shape: int) -> None:  # noqa: E741
    """Sensor readings ``qm, vm, xm`` at the plant state, with the noise row ``k``.

    Mirrors :meth:`dffsm.simulation.engines.base.PlantBase.measure`: the draws of a tick come in
    the order q, v, x, each only when its std is positive. Also leaves the
    true task coordinates in ``xt`` (what the log records; a pose task's
    orientation rows after each end effector's position), the true body
    rotations and origins in ``R``, ``P`` and the momentum in ``mom``.

    Args:
        F: Float buffer.
        I: Int buffer.
        k: Tick whose noise row is used.
        shape: The :func:`shape_code`, a compile-time constant.
    """
    numba.literally(shape)
    nq, nv, _, m, nb, _, pe, nbod, nee, root = sizes_of(shape)
    po = m // nee - pe
    if not 0 <= k < I[STEPS]:  # no such noise row
        return
    q, v = region(F, I, F_Q), region(F, I, F_V)
    qm, vm, xm, xt = region(F, I, F_QM), region(F, I, F_VM), region(F, I, F_XM), region(F, I, F_XT)
    sig = region(F, I, F_SIGMA)
    noise = row(F, I, F_NOISE, max(I[NOISE_W], 1), k)
    if po == 0:
        _task_positions(F, I, q, pe, xt, False)
    else:
        pft = region(F, I, F_PFT)
        _task_positions(F, I, q, 3, pft, False)
        pose_rows_into(region(F, I, F_R), pft, iregion(I, I_EE_BODY),
                       region(F, I, F_EE_ROT_TRUE), pe, po, region(F, I, F_SO3), xt)  # fmt: skip
    _momentum(F, I, v, nbod, nb)
    c = 0
    if sig[0] > 0.0:
        xi = region(F, I, F_XI)
        for i in range(nv):
            xi[i] = sig[0] * noise[c + i]
        c += nv
        _integrate(root, q, xi, qm)
    else:
        for i in range(nq):
            qm[i] = q[i]
    if sig[1] > 0.0:
        for i in range(nv):
            vm[i] = v[i] + sig[1] * noise[c + i]
        c += nv
    else:
        for i in range(nv):
            vm[i] = v[i]
    if sig[2] > 0.0:
        for i in range(m):
            xm[i] = xt[i] + sig[2] * noise[c + i]
    else:
        for i in range(m):
            xm[i] = xt[i]


@njit(cache=True, error_model="numpy")
def model_kernel(F: np.ndarray, H: np.ndarray, shape: int) -> int:
    """Base elimination at the measured state: ``T``, ``M* = H_m: T`` and ``nu = T dq``.

    Args:
        F: The buffer.
        H: Nominal joint-space inertia at ``qm`` (``crba``), nv x nv.
        shape: The :func:`shape_code`, a compile-time constant.

    Returns:
        :data:`OK`, or :data:`BASE_NOT_PD`.
    """
    numba.literally(shape)
    I = ints(F)  # noqa: E741
    _, _, n, _, nb, _, _, _, _, _ = sizes_of(shape)
    T, Mr, L, A = region(F, I, F_T), region(F, I, F_MR), region(F, I, F_LB), region(F, I, F_A)
    nu, vm = region(F, I, F_NU), region(F, I, F_VM)
    if not base_elimination_into(H, vm[nb:], nb, n, T, Mr, nu, A, L):
        return BASE_NOT_PD
    return OK


@njit(inline="always")
def _saturate(F: np.ndarray, I: np.ndarray, tau: np.ndarray, n: int) -> bool:  # noqa: E741
    """Clip ``tau`` to the joints' torque limits if there are; whether the torque is finite.

    The finiteness test is on the sum: a NaN or inf anywhere shows in it.
    """
    if I[SATURATE] != 0:
        lim = region(F, I, F_LOOP)
        for i in range(n):
            tau[i] = min(max(tau[i], -lim[TORQUE_LIMIT + i]), lim[TORQUE_LIMIT + i])
    total = 0.0
    for i in range(n):
        total += tau[i]
    return math.isfinite(total)


@njit(inline="always")
def _force(F: np.ndarray, I: np.ndarray, stage_row: int, nb: int, n: int) -> None:  # noqa: E741
    """``fs = [0; tau + d(t_stage)]`` from the disturbance table."""
    fs, tau = region(F, I, F_FS), region(F, I, F_TAU)
    dist = row(F, I, F_DIST, n, stage_row if I[HAS_DIST] != 0 else 0)
    for i in range(nb):
        fs[i] = 0.0
    for i in range(n):
        fs[nb + i] = tau[i] + dist[i]


@njit(cache=True, error_model="numpy")
def stage_kernel(F: np.ndarray, a: np.ndarray, code: int) -> None:
    """After ``aba`` of RK4 stage ``i`` (0, 1, 2) of substep ``j``: the next stage's input.

    Stage ``i + 1`` is at ``q (+) c x_i`` with velocity ``v + c a_i`` (``c`` half
    a step, then a step), and ``x_{i+1}`` solves the chart correction.

    Args:
        F: The buffer (its counters give the tick and the substep).
        a: ``aba``'s acceleration at stage ``i`` (nv).
        code: The :func:`stage_code` of the shape and the stage ``i``, a
            compile-time constant.
    """
    numba.literally(code)
    I = ints(F)  # noqa: E741
    _, nv, n, _, nb, _, _, _, _, root = sizes_of(code)
    i = (code >> STAGE_SHIFT) & 3
    k, j = I[TICK], I[SUBSTEP]
    if not counters_ok(I, k, j):  # past the log or the disturbance table: touch nothing
        return
    dt = region(F, I, F_LOOP)[DT]
    q, v = region(F, I, F_Q), region(F, I, F_V)
    qs, vs, xi = region(F, I, F_QS), region(F, I, F_VS), region(F, I, F_XI)
    acc = row(F, I, F_ACC, nv, i)
    prev = row(F, I, F_CHART, nv, i)  # x_i (unused at i = 0: x_1 = v)
    c = 0.5 * dt if i < 2 else dt
    for r in range(nv):
        acc[r] = a[r]
    rk4_stage_into(c, v if i == 0 else prev, v, a, xi, vs, nv)
    if i == 0 and j == k * I[SUB]:
        log(F, I, I[LASTART], k, a, nv)
    _chart(root, xi, vs, row(F, I, F_CHART, nv, i + 1))
    _integrate(root, q, xi, qs)
    if i != 1:  # stage 1 runs at stage 0's half-step time: fs already holds its force
        _force(F, I, 2 * j + (1 if i == 0 else 2), nb, n)


@njit(cache=True, error_model="numpy")
def finish_kernel(F: np.ndarray, a: np.ndarray, shape: int) -> int:
    """After the fourth ``aba``: the RK4 step; at a tick's end the check and the next reading.

    Advances the substep counter, and at the tick's last substep the tick counter.

    Args:
        F: The buffer.
        a: ``aba``'s acceleration at the fourth stage (nv).
        shape: The :func:`shape_code`, a compile-time constant.

    Returns:
        :data:`OK`, :data:`V_BAD` when the new velocity is not finite or
        beyond :data:`~dffsm.simulation.engines.pinocchio.MAX_SPEED`, or :data:`PAST_END`.
    """
    numba.literally(shape)
    I = ints(F)  # noqa: E741
    nq, nv, n, _, nb, _, _, _, _, root = sizes_of(shape)
    k, j = I[TICK], I[SUBSTEP]
    if not counters_ok(I, k, j):
        return PAST_END
    I[SUBSTEP] = j + 1
    dt = region(F, I, F_LOOP)[DT]
    q, v, qs, xi = region(F, I, F_Q), region(F, I, F_V), region(F, I, F_QS), region(F, I, F_XI)
    a1, a2, a3 = row(F, I, F_ACC, nv, 0), row(F, I, F_ACC, nv, 1), row(F, I, F_ACC, nv, 2)
    x2, x3, x4 = row(F, I, F_CHART, nv, 1), row(F, I, F_CHART, nv, 2), row(F, I, F_CHART, nv, 3)
    rk4_combine_into(dt, (x2, x3, x4), v, (a1, a2, a3, a), xi, nv)
    _integrate(root, q, xi, qs)
    for r in range(nq):
        q[r] = qs[r]
    if (j + 1) % I[SUB] != 0:
        # not the tick's last substep: fs holds the next one's first force already
        # (its start is stage 2's time)
        return OK
    return _tick_end(F, I, k, shape)


@njit(cache=True, error_model="numpy")
def reading_kernel(F: np.ndarray, a: np.ndarray, shape: int) -> int:
    """After a plant outside the buffer has stepped (MuJoCo's): the tick's end.

    The caller has written the plant's new ``q`` and ``v`` into the buffer;
    this logs ``a``, the acceleration at the period's start, and does what
    :func:`finish_kernel` does at a tick's end: the true lumped disturbance,
    the speed check and the next reading.

    Args:
        F: The buffer.
        a: The plant's acceleration at the start of the period (nv), Pinocchio's convention.
        shape: The :func:`shape_code`, a compile-time constant.

    Returns:
        :data:`OK`, :data:`V_BAD` or :data:`PAST_END`.
    """
    numba.literally(shape)
    I = ints(F)  # noqa: E741
    _, nv, _, _, _, _, _, _, _, _ = sizes_of(shape)
    k = I[TICK]
    if not counters_ok(I, k, I[SUBSTEP]):
        return PAST_END
    log(F, I, I[LASTART], k, a, nv)
    I[SUBSTEP] = (k + 1) * I[SUB]
    return _tick_end(F, I, k, shape)


@njit(inline="always")
def _tick_end(F: np.ndarray, I: np.ndarray, k: int, shape: int) -> int:  # noqa: E741
    """A tick's end: the true lumped disturbance (exact readings), the speed check, the reading."""
    _, nv, n, _, nb, _, _, _, _, _ = sizes_of(shape)
    v = region(F, I, F_V)
    if I[EXACT_QV] != 0:
        # delta = M0* ddq + C0* dq - tau at the true (= measured) state
        Mr, Cr = region(F, I, F_MR), region(F, I, F_CR)
        vm, tau = region(F, I, F_VM), region(F, I, F_TAU)
        a_start = logged(F, I, I[LASTART], nv, k)
        delta = logged(F, I, I[LDELTA], n, k)
        for i in range(n):
            s = 0.0
            for c in range(n):
                s += Mr[i * n + c] * a_start[nb + c] + Cr[i * n + c] * vm[nb + c]
            delta[i] = s - tau[i]
    ss = 0.0
    for r in range(nv):
        ss += v[r] * v[r]
    if not ss <= MAX_SPEED * MAX_SPEED:
        return V_BAD
    if k + 1 < I[STEPS]:
        measure_kernel(F, I, k + 1, shape)
    I[TICK] = k + 1
    return OK


@njit(inline="always")
def tick_inputs(
    F: np.ndarray,
    I: np.ndarray,  # noqa: E741
    Cf: np.ndarray,
    Jw: np.ndarray,
    shape: int,
    needs_r: bool,
    needs_j: bool,
) -> Tick:
    """The tick's :class:`~dffsm.control.compiled.Tick`: ``C*``, and what the step needs.

    Args:
        F: The buffer.
        I: Its int part.
        Cf: Nominal Coriolis matrix at ``(qm, nu)`` (``computeCoriolisMatrix``), nv x nv.
        Jw: The world joint Jacobians ``data.J`` that call leaves (6 x nv).
        shape: The shape code (a compile-time constant in the caller).
        needs_r: Compute the nominal body rotations.
        needs_j: Compute the nominal generalized Jacobian (and the rotations with it).

    Returns:
        The tick.
    """
    nq, nv, n, m, nb, npar, pe, nbod, nee, _ = sizes_of(shape)
    po = m // nee - pe
    k = I[TICK]
    T, Mr, Cr, R = region(F, I, F_T), region(F, I, F_MR), region(F, I, F_CR), region(F, I, F_R)
    qm = region(F, I, F_QM)
    reduced_coriolis_into(Cf, T, region(F, I, F_CT), Cr, nv, n, nb)
    J = region(F, I, F_J)
    if needs_j:
        # the frames' full positions (all three rows), as the lever arms of the shift
        pf = region(F, I, F_PF)
        _task_positions(F, I, qm, 3, pf, True)
        frame_jacobian_into(pf, iregion(I, I_SUPPORT), Jw, T, (nv, n, nb, pe, po, nee),
                            region(F, I, F_JF), J)  # fmt: skip
    elif needs_r and I[SHARED_R] == 0:  # else the reading left the same rotations in R
        rotations_into(qm, iregion(I, I_KIND_NOM), iregion(I, I_PARENT_NOM),
                       iregion(I, I_IQ_NOM), region(F, I, F_PLACE_NOM),
                       region(F, I, F_AXIS_NOM), R)  # fmt: skip
    d_hat = _estimate(F, I, n)
    h = region(F, I, F_LOOP)[H]
    kr = k + I[TICK0]  # the run's tick: the tables may hold a later chunk of it
    ref = row(F, I, F_REF, 3 * m, k)
    # the log's copy, taken before the steps: what one writes into tick.x_d (a view of the
    # table) is not what end_of_control logs
    xd = region(F, I, F_XD)
    for i in range(m):
        xd[i] = ref[i]
    vm, xm, e = region(F, I, F_VM), region(F, I, F_XM), region(F, I, F_E)
    task_error_into(xm, ref[:m], pe, po, nee, region(F, I, F_SO3), e)
    return Tick(
        kr, kr * h, h, qm, vm, vm[nb:], xm, ref[:m], ref[m : 2 * m],
        ref[2 * m :], view(T, (nv, n)), view(Mr, (n, n)), view(Cr, (n, n)),
        view(R, (nbod, 3, 3)), Jw, view(J, (m, n)), d_hat,
        TickSizes(nq, nv, n, m, nb, nbod, nee, pe, npar, po), e,
    )  # fmt: skip


@njit(inline="always")
def _estimate(F: np.ndarray, I: np.ndarray, n: int) -> np.ndarray:  # noqa: E741
    """The observer's estimate in its state (zeros without an observer)."""
    if I[OBSERVER] == 0:
        return region(F, I, F_D_ZERO)
    o = I[DHAT_OFF]
    return region(F, I, F_O_STATE)[o : o + n]


@njit(inline="always")
def after_control(F: np.ndarray, I: np.ndarray, shape: int) -> int:  # noqa: E741
    """Saturate the controller's torque and log the estimate it used.

    Returns:
        :data:`OK` or :data:`TAU_NOT_FINITE`.
    """
    _, _, n, _, _, _, _, _, _, _ = sizes_of(shape)
    tau = region(F, I, F_TAU)
    if not _saturate(F, I, tau, n):
        return TAU_NOT_FINITE
    # the log row holds the estimate used for this torque, before the observer moves it
    log(F, I, I[LDHAT], I[TICK], _estimate(F, I, n), n)
    return OK


@njit(inline="always")
def end_of_control(F: np.ndarray, I: np.ndarray, shape: int) -> None:  # noqa: E741
    """The tick's log row, and the force of the first RK4 stage."""
    nq, nv, n, m, nb, npar, _, _, _, _ = sizes_of(shape)
    k = I[TICK]
    log(F, I, I[LQ], k, region(F, I, F_Q), nq)
    log(F, I, I[LV], k, region(F, I, F_V), nv)
    log(F, I, I[LTAU], k, region(F, I, F_TAU), n)
    log(F, I, I[LX], k, region(F, I, F_XT), m)
    log(F, I, I[LXD], k, region(F, I, F_XD), m)
    theta = region(F, I, F_C_STATE)
    o = I[THETA_OFF]
    log(F, I, I[LTHETA], k, theta[o : o + npar], npar)
    log(F, I, I[LMOM], k, region(F, I, F_MOM), nb)
    _force(F, I, 2 * k * I[SUB], nb, n)
