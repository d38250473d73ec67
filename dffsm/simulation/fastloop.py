"""The closed loop as one hot loop: six Pinocchio calls and six compiled-kernel calls a tick.

The object loop of :func:`dffsm.simulation.simulate` (plant, controller and
observer objects talking through arrays) costs ~70 us a tick, most of it the
Python glue around ~40 calls. This module runs the same equations with the
least glue Pinocchio's public API allows:

``crba`` -> :func:`model_kernel` -> ``computeCoriolisMatrix`` ->
:func:`control_kernel` (or :func:`ct_pd_kernel`) -> 3 x (``aba`` ->
:func:`stage_kernel`) -> ``aba`` -> :func:`finish_kernel` (which also takes
the next reading, :func:`measure_kernel`).

All state lives in one buffer ``F`` (named, flat regions, see
:class:`_Buffers`) whose head, read as int64, is the int part ``I``: sizes,
flags, region offsets, the tick and substep counters the kernels advance. So a
kernel call unboxes ``F`` and what Pinocchio returned, plus one literal int,
and the kernels allocate nothing. The object loop stays the
reference: the tests run both on the same scenarios and hold them to 1e-12
(1e-11 for the computed torque, whose object step sums through NumPy).

Covered: the Pinocchio plant with a planar or free-flyer root and 1-DoF revolute
arm joints, the ADSC with or without the SMDO and the computed-torque baseline,
position tasks, any substeps, torque limit, disturbance and sensor noise.
Anything else runs the object loop (:func:`unsupported` says why).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
import pinocchio as pin
from numba import njit

from ..control.controllers import AdscController, ComputedTorquePD
from ..control.controllers.adsc import AdscTables, AdscWork, adsc_tick
from ..control.controllers.base import Controller
from ..control.controllers.ct_pd import CtPdWork, ct_pd_tick
from ..control.observers import SlidingModeObserver
from ..control.observers.smdo import smdo_step
from ..exceptions import DffsmError, InvalidParameterError, ShapeError, UnsupportedRunError
from ..kernels import (
    FREE_FLYER_ROOT,
    rotations_into,
    se2_chart_rate,
    se2_integrate,
    se3_chart_rate,
    se3_integrate,
    task_positions_into,
)
from ..measurement import Measurement
from ..model.elimination import base_elimination_into, reduced_coriolis_into
from ..model.jhat import frame_jacobian_into, velocity_bodies
from ..model.kinematics import REVOLUTE_JOINTS, fk_tables
from ..references import TaskReference
from .plant import MAX_SPEED, Plant, PlantBase, speed_problem

__all__ = ["FastLoop", "fused_loop", "unsupported"]

# ---- the int part I (the head of F, as int64): scalars first ----------------------
(
    _SUB,
    _STARTED,
    _ADAPT,
    _OBSERVER,
    _SATURATE,
    _EXACT_QV,
    _NOISE_W,
    _HAS_DIST,
    _STEPS,
    _SHARED_R,
    _LAW,
    # log columns
    _LQ,
    _LV,
    _LTAU,
    _LX,
    _LXD,
    _LDELTA,
    _LDHAT,
    _LTHETA,
    _LASTART,
    _LMOM,
    # counters the kernels advance: the tick and the substep (over the run)
    _TICK,
    _SUBSTEP,
    _NSCALARS,
) = range(24)

# ---- float regions of F (offset, length at I[_NSCALARS + 2 r]) ------------------
_FLOAT_REGIONS = (
    "q",  # plant configuration (nq)
    "v",  # plant velocity (nv)
    "qm",  # measured configuration (nq)
    "vm",  # measured velocity (nv)
    "xm",  # measured task positions (m)
    "qs",  # aba input: stage configuration (nq)
    "vs",  # aba input: stage velocity (nv)
    "fs",  # aba input: generalised force (nv)
    "nu",  # controller: zero-momentum velocity T dq (nv)
    "T",  # velocity map (nv x n)
    "Mr",  # reduced inertia (n x n)
    "Cr",  # reduced Coriolis matrix (n x n)
    "tau",  # applied torque (n)
    "theta",  # kinematic estimate (np)
    "theta0",  # its prior theta_hat(0) (np)
    "ab",  # filter state alpha_bar (n)
    "xi_dot",  # observer state (n)
    "s_hat",  # observer state (n)
    "d_hat",  # observer estimate (n)
    "acc",  # RK4 stage accelerations (4 x nv)
    "chart",  # RK4 chart velocities (4 x nv)
    "xi",  # RK4 stage offset / step (nv)
    "loop",  # the loop's rates and limits, ordered as _LOOP: h [s], dt [s], torque limit [N m]
    "gains",  # the ADSC's, ordered as controllers.adsc.ADSC_GAINS
    "ct_gains",  # the computed torque's, ordered as controllers.ct_pd.CT_PD_GAINS
    "ogains",  # the SMDO's, ordered as observers.smdo.SMDO_GAINS
    "sigma",  # noise std: q [rad], v [rad/s, m/s], x [m]
    "place_nom",  # nominal joint placement rotations (nbod x 9)
    "axis_nom",  # nominal joint axes (nbod x 3)
    "offset_nom",  # nominal joint placement translations (nbod x 3) [m]
    "ee_offset_nom",  # nominal end-effector frame positions in their bodies (nee x 3) [m]
    "j_prev",  # computed torque: the last tick's Jacobian (m x n)
    "place_true",  # true joint placement rotations (nbod x 9)
    "axis_true",  # true joint axes (nbod x 3)
    "offset_true",  # true joint placement translations (nbod x 3)
    "ee_offset",  # true end-effector frame positions in their bodies (nee x 3)
    "mass_true",  # true body masses (nbod) [kg]
    "com_true",  # true body CoMs in their frames (nbod x 3) [m]
    "inertia_true",  # true rotational inertias about the CoMs, body frames (nbod x 9)
    "mom",  # momentum conjugate to the base at the plant state (nb)
    "om_t",  # scratch: true body angular velocities, world (nbod x 3)
    "vo_t",  # scratch: true body-origin velocities, world (nbod x 3)
    "R",  # scratch: body rotations (nbod x 9)
    "P",  # scratch: body positions (nbod x 3)
    "xt",  # true task positions at the plant state, from the reading (m) [m]
    "CT",  # scratch: C T (nv x n)
    "W",  # scratch: virtual-manipulator vectors (nee x nbod x 3)
    "Jf",  # scratch: J_hat on all velocities (m x nv)
    "Jh",  # scratch: J_hat (m x n)
    "G",  # scratch: J J' + dls I (m x m)
    "L",  # scratch: Cholesky factor (k x k, k = max(nb, m, n))
    "A",  # scratch: H_bb (nb x nb)
    "y",  # scratch (max(m, n))
    "z1",  # scratch: task error (m)
    "alpha",  # scratch (n)
    "abdot",  # scratch (n)
    "omega",  # scratch: body angular velocities (nbod x 3)
    "ytz",  # scratch: Y_k' z_1 (np)
    "rr",  # scratch: the observer's two right-hand sides (n x 2)
    "sol",  # scratch: computed torque's right-hand sides, then solutions (m x (1 + n))
    "ddq",  # scratch: computed torque's joint accelerations (n)
    "S",  # scratch: subtree sums (nbod x 3)
    "pf",  # scratch: nominal end-effector frame positions (nee x 3) [m]
    "ref",  # x_d, x_d_dot, x_d_ddot at every tick (steps x 3m) [m, m/s, m/s^2]
    "dist",  # disturbance at every RK4 stage time (rows x n) [N m]
    "noise",  # standard normal draws of every tick (steps x width)
    "log",  # the log, field-major: a (steps x width) block per field, in column order
)
# ---- int regions of I ------------------------------------------------------------
_INT_REGIONS = (
    "kind_nom",
    "parent_nom",
    "iq_nom",
    "kind_true",
    "parent_true",
    "iq_true",
    "ee_body",
    "index",  # (np x 3): end effector, body, axis of each parameter
    "vbody",  # (nv): the body each velocity moves first (its joint's child)
    "support",  # (nee x nv): 1 where the velocity moves the end effector's body
)
(
    _Q,
    _V,
    _QM,
    _VM,
    _XM,
    _QS,
    _VS,
    _FS,
    _NU,
    _T,
    _MR,
    _CR,
    _TAU,
    _THETA,
    _THETA0,
    _AB,
    _XIDOT,
    _SHAT,
    _DHAT,
    _ACC,
    _CHART,
    _XI,
    _LOOP,
    _GAINS,
    _CT_GAINS,
    _OGAINS,
    _SIGMA,
    _PLACE_NOM,
    _AXIS_NOM,
    _OFFSET_NOM,
    _EE_OFFSET_NOM,
    _J_PREV,
    _PLACE_TRUE,
    _AXIS_TRUE,
    _OFFSET_TRUE,
    _EE_OFFSET,
    _MASS_TRUE,
    _COM_TRUE,
    _INERTIA_TRUE,
    _MOM,
    _OM_T,
    _VO_T,
    _R,
    _P,
    _XT,
    _CT,
    _W,
    _JF,
    _JH,
    _G,
    _L,
    _A,
    _Y,
    _Z1,
    _ALPHA,
    _ABDOT,
    _OMEGA,
    _YTZ,
    _RR,
    _SOL,
    _DDQ,
    _S,
    _PF,
    _REF,
    _DIST,
    _NOISE,
    _LOG,
) = range(len(_FLOAT_REGIONS))
(
    _KIND_NOM,
    _PARENT_NOM,
    _IQ_NOM,
    _KIND_TRUE,
    _PARENT_TRUE,
    _IQ_TRUE,
    _EE_BODY,
    _INDEX,
    _VBODY,
    _SUPPORT,
) = range(len(_INT_REGIONS))
_INT_BASE = _NSCALARS + 2 * len(_FLOAT_REGIONS)

#: The forward-kinematics tables (kind, parent, iq, placement rotation, axis, placement
#: translation, end-effector offset) of the true and the nominal robot.
_TRUE_FK = (_KIND_TRUE, _PARENT_TRUE, _IQ_TRUE, _PLACE_TRUE, _AXIS_TRUE, _OFFSET_TRUE, _EE_OFFSET)
_NOMINAL_FK = (_KIND_NOM, _PARENT_NOM, _IQ_NOM, _PLACE_NOM, _AXIS_NOM, _OFFSET_NOM, _EE_OFFSET_NOM)

#: The "loop" region by name.
_H, _DT, _TORQUE_LIMIT = range(3)

#: Status codes of the kernels (0: go on).
OK, BASE_NOT_PD, DLS_FAILED, TAU_NOT_FINITE, OBSERVER_NOT_PD, V_BAD, PAST_END = range(7)

# ---- the shape code --------------------------------------------------------------
#: The sizes the robot's structure fixes, packed into one int (field, bits): the
#: kernels take it as a compile-time constant (``numba.literally``), so their loops
#: have known trip counts and LLVM unrolls them: 0.4-0.9 us a tick (3-5 %), for
#: one compile of the kernels per robot shape (~15 s, cached on disk like the rest).
_SHAPE_FIELDS = (
    ("nq", 8),
    ("nv", 8),
    ("n", 8),
    ("m", 8),
    ("nb", 3),
    ("np", 10),
    ("pe", 2),
    ("nbod", 8),
    ("nee", 4),
    ("root", 1),
)
#: Where a stage kernel's code carries its RK4 stage (0, 1, 2), above the sizes.
_STAGE_SHIFT = 60


def shape_code(sizes: dict[str, int]) -> int:
    """Pack the sizes of :data:`_SHAPE_FIELDS` into one int.

    Args:
        sizes: One non-negative int per field.

    Returns:
        The code :func:`_sizes` unpacks.

    Raises:
        UnsupportedRunError: If a size does not fit its field.
    """
    code, shift = 0, 0
    for name, bits in _SHAPE_FIELDS:
        value = int(sizes[name])
        if not 0 <= value < 1 << bits:
            raise UnsupportedRunError(f"{name} = {value} does not fit the {bits}-bit shape field")
        code |= value << shift
        shift += bits
    return code


def stage_code(shape: int, stage: int) -> int:
    """The literal a stage kernel takes: the shape code and the RK4 stage (0, 1, 2).

    Args:
        shape: A :func:`shape_code`.
        stage: The stage.

    Returns:
        The code.
    """
    return shape | stage << _STAGE_SHIFT


@njit(inline="always")
def _sizes(shape: int) -> tuple[int, int, int, int, int, int, int, int, int, int]:
    """``(nq, nv, n, m, nb, np, pe, nbod, nee, root)`` from a :func:`shape_code`."""
    nq = shape & 255
    nv = (shape >> 8) & 255
    n = (shape >> 16) & 255
    m = (shape >> 24) & 255
    nb = (shape >> 32) & 7
    npar = (shape >> 35) & 1023
    pe = (shape >> 45) & 3
    nbod = (shape >> 47) & 255
    nee = (shape >> 55) & 15
    root = (shape >> 59) & 1
    return nq, nv, n, m, nb, npar, pe, nbod, nee, root


@njit(inline="always")
def _f(F: np.ndarray, I: np.ndarray, r: int) -> np.ndarray:  # noqa: E741
    o = I[_NSCALARS + 2 * r]
    return F[o : o + I[_NSCALARS + 2 * r + 1]]


@njit(inline="always")
def _i(I: np.ndarray, r: int) -> np.ndarray:  # noqa: E741
    o = I[_INT_BASE + 2 * r]
    return I[o : o + I[_INT_BASE + 2 * r + 1]]


@njit(inline="always")
def _logged(F: np.ndarray, I: np.ndarray, col: int, width: int, k: int) -> np.ndarray:  # noqa: E741
    """Tick ``k``'s entries of the log field at column ``col`` (``width`` wide).

    The log is field-major (each field a steps x width block), so the result's
    arrays are views of it rather than strided copies (~50 ms of a 60 s run).
    """
    o = I[_NSCALARS + 2 * _LOG] + I[_STEPS] * col + k * width
    return F[o : o + width]


@njit(inline="always")
def _log(F: np.ndarray, I: np.ndarray, col: int, k: int, src: np.ndarray, width: int) -> None:  # noqa: E741
    """Log the first ``width`` entries of ``src`` at tick ``k`` in the field at ``col``."""
    out = _logged(F, I, col, width, k)
    for i in range(width):
        out[i] = src[i]


@njit(inline="always")
def _counters_ok(I: np.ndarray, k: int, j: int) -> bool:  # noqa: E741
    """Tick ``k`` is a tick of the run and substep ``j`` one of its substeps."""
    sub = I[_SUB]
    return 0 <= k < I[_STEPS] and k * sub <= j < (k + 1) * sub


@njit(inline="always")
def _ints(F: np.ndarray) -> np.ndarray:
    # the int buffer is the head of F's memory: one array to unbox per call, not two
    return F.view(np.int64)


@njit(inline="always")
def _row(F: np.ndarray, I: np.ndarray, r: int, width: int, i: int) -> np.ndarray:  # noqa: E741
    # row i of a region read as rows of `width`: a 1-D slice, which numba makes for free
    # (a reshape to 2-D costs ~20 ns of reference counting and checks, a dozen a kernel)
    o = I[_NSCALARS + 2 * r] + i * width
    return F[o : o + width]


# ---- small allocation-free linear algebra ----------------------------------------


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
    fk = _NOMINAL_FK if nominal else _TRUE_FK
    task_positions_into(
        q,
        _i(I, fk[0]),
        _i(I, fk[1]),
        _i(I, fk[2]),
        _f(F, I, fk[3]),
        _f(F, I, fk[4]),
        _f(F, I, fk[5]),
        _i(I, _EE_BODY),
        _f(F, I, fk[6]),
        pe,
        _f(F, I, _R),
        _f(F, I, _P),
        out,
    )


@njit(cache=True, error_model="numpy")
def _momentum(F: np.ndarray, I: np.ndarray, v: np.ndarray, nbod: int, nb: int) -> None:  # noqa: E741
    """Momentum conjugate to the base (``H_b: v``) from the rotations and origins in R, P.

    The bodies' spatial momenta summed in the world frame, moved to the base
    origin and expressed in the base frame (where Pinocchio's root velocity
    lives), then projected on the root's motion: ``(p_x, p_y, L_z)`` planar.
    Called right after :func:`_task_positions` at the same configuration.
    """
    parent = _i(I, _PARENT_TRUE)
    R = _f(F, I, _R)
    P = _f(F, I, _P)
    axis = _f(F, I, _AXIS_TRUE)
    mass = _f(F, I, _MASS_TRUE)
    com = _f(F, I, _COM_TRUE)
    inertia = _f(F, I, _INERTIA_TRUE)
    om = _f(F, I, _OM_T)
    vo = _f(F, I, _VO_T)
    out = _f(F, I, _MOM)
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
        K0 += R[9 * b] * i0 + R[9 * b + 1] * i1 + R[9 * b + 2] * i2 + mb * (x1 * u2 - x2 * u1)
        K1 += R[9 * b + 3] * i0 + R[9 * b + 4] * i1 + R[9 * b + 5] * i2 + mb * (x2 * u0 - x0 * u2)
        K2 += R[9 * b + 6] * i0 + R[9 * b + 7] * i1 + R[9 * b + 8] * i2 + mb * (x0 * u1 - x1 * u0)
    # angular momentum about the base origin, then both parts in the base frame
    p0, p1, p2 = P[3 * 0], P[3 * 0 + 1], P[3 * 0 + 2]
    K0 -= p1 * L2 - p2 * L1
    K1 -= p2 * L0 - p0 * L2
    K2 -= p0 * L1 - p1 * L0
    Lb0 = R[9 * 0] * L0 + R[9 * 0 + 3] * L1 + R[9 * 0 + 6] * L2
    Lb1 = R[9 * 0 + 1] * L0 + R[9 * 0 + 4] * L1 + R[9 * 0 + 7] * L2
    Lb2 = R[9 * 0 + 2] * L0 + R[9 * 0 + 5] * L1 + R[9 * 0 + 8] * L2
    Kb0 = R[9 * 0] * K0 + R[9 * 0 + 3] * K1 + R[9 * 0 + 6] * K2
    Kb1 = R[9 * 0 + 1] * K0 + R[9 * 0 + 4] * K1 + R[9 * 0 + 7] * K2
    Kb2 = R[9 * 0 + 2] * K0 + R[9 * 0 + 5] * K1 + R[9 * 0 + 8] * K2
    if nb == 3:
        out[0], out[1], out[2] = Lb0, Lb1, Kb2
    else:
        out[0], out[1], out[2], out[3], out[4], out[5] = Lb0, Lb1, Lb2, Kb0, Kb1, Kb2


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


# ---- the kernels of one tick -----------------------------------------------------


@njit(cache=True, error_model="numpy")
def measure_kernel(F: np.ndarray, I: np.ndarray, k: int, shape: int) -> None:  # noqa: E741
    """Sensor readings ``qm, vm, xm`` at the plant state, with the noise row ``k``.

    Mirrors :meth:`dffsm.simulation.plant.PlantBase.measure`: the draws of a tick come in
    the order q, v, x, each only when its std is positive. Also leaves the
    true task positions in ``xt`` (what the log records), the true body
    rotations and origins in ``R``, ``P`` and the momentum in ``mom``.

    Args:
        F: Float buffer.
        I: Int buffer.
        k: Tick whose noise row is used.
        shape: The :func:`shape_code`, a compile-time constant.
    """
    numba.literally(shape)
    nq, nv, _, m, nb, _, pe, nbod, _, root = _sizes(shape)
    if not 0 <= k < I[_STEPS]:  # no such noise row
        return
    q, v = _f(F, I, _Q), _f(F, I, _V)
    qm, vm, xm, xt = _f(F, I, _QM), _f(F, I, _VM), _f(F, I, _XM), _f(F, I, _XT)
    sig = _f(F, I, _SIGMA)
    noise = _row(F, I, _NOISE, max(I[_NOISE_W], 1), k)
    _task_positions(F, I, q, pe, xt, False)
    _momentum(F, I, v, nbod, nb)
    c = 0
    if sig[0] > 0.0:
        xi = _f(F, I, _XI)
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
    I = _ints(F)  # noqa: E741
    _, _, n, _, nb, _, _, _, _, _ = _sizes(shape)
    T, Mr, L, A = _f(F, I, _T), _f(F, I, _MR), _f(F, I, _L), _f(F, I, _A)
    nu, vm = _f(F, I, _NU), _f(F, I, _VM)
    if not base_elimination_into(H, vm[nb:], nb, n, T, Mr, nu, A, L):
        return BASE_NOT_PD
    return OK


@njit(inline="always")
def _saturate(F: np.ndarray, I: np.ndarray, tau: np.ndarray, n: int) -> bool:  # noqa: E741
    """Clip ``tau`` to the torque limit if there is one; whether the torque is finite.

    The finiteness test is on the sum: a NaN or inf anywhere shows in it.
    """
    if I[_SATURATE] != 0:
        lim = _f(F, I, _LOOP)[_TORQUE_LIMIT]
        for i in range(n):
            tau[i] = min(max(tau[i], -lim), lim)
    total = 0.0
    for i in range(n):
        total += tau[i]
    return math.isfinite(total)


@njit(inline="always")
def _log_tick(
    F: np.ndarray,
    I: np.ndarray,  # noqa: E741
    ref: np.ndarray,
    k: int,
    nq: int,
    nv: int,
    n: int,
    m: int,
    nb: int,
    npar: int,
) -> None:
    """The tick's log entries: state, torque, task position, target, estimate and momentum."""
    _log(F, I, I[_LQ], k, _f(F, I, _Q), nq)
    _log(F, I, I[_LV], k, _f(F, I, _V), nv)
    _log(F, I, I[_LTAU], k, _f(F, I, _TAU), n)
    _log(F, I, I[_LX], k, _f(F, I, _XT), m)
    _log(F, I, I[_LXD], k, ref, m)
    _log(F, I, I[_LTHETA], k, _f(F, I, _THETA), npar)
    _log(F, I, I[_LMOM], k, _f(F, I, _MOM), nb)


@njit(cache=True, error_model="numpy")
def control_kernel(F: np.ndarray, Cf: np.ndarray, Jw: np.ndarray, shape: int) -> int:
    """ADSC torque, saturation, the SMDO step and the tick's log row (see the controllers).

    Args:
        F: The buffer.
        Cf: Nominal Coriolis matrix at ``(qm, nu)`` (``computeCoriolisMatrix``), nv x nv.
        Jw: The world joint Jacobians ``data.J`` that call leaves (6 x nv).
        shape: The :func:`shape_code`, a compile-time constant.

    Returns:
        :data:`OK`, :data:`DLS_FAILED`, :data:`TAU_NOT_FINITE`,
        :data:`OBSERVER_NOT_PD`, or :data:`PAST_END` (the tick counter is past
        the last tick; nothing is written).
    """
    numba.literally(shape)
    I = _ints(F)  # noqa: E741
    nq, nv, n, m, nb, npar, pe, nbod, nee, _ = _sizes(shape)
    k = I[_TICK]
    if not 0 <= k < I[_STEPS]:
        return PAST_END
    h = _f(F, I, _LOOP)[_H]
    T, Mr, Cr = _f(F, I, _T), _f(F, I, _MR), _f(F, I, _CR)
    vm, qm, tau = _f(F, I, _VM), _f(F, I, _QM), _f(F, I, _TAU)
    d_hat, R = _f(F, I, _DHAT), _f(F, I, _R)
    ref = _row(F, I, _REF, 3 * m, k)
    reduced_coriolis_into(Cf, T, _f(F, I, _CT), Cr, nv, n, nb)
    if I[_SHARED_R] == 0:  # else the reading left the same rotations in R
        rotations_into(
            qm,
            _i(I, _KIND_NOM),
            _i(I, _PARENT_NOM),
            _i(I, _IQ_NOM),
            _f(F, I, _PLACE_NOM),
            _f(F, I, _AXIS_NOM),
            R,
        )
    work = AdscWork(
        _f(F, I, _W), _f(F, I, _S), _f(F, I, _JF), _f(F, I, _JH), _f(F, I, _G), _f(F, I, _L),
        _f(F, I, _Y), _f(F, I, _Z1), _f(F, I, _ALPHA), _f(F, I, _ABDOT), _f(F, I, _OMEGA),
        _f(F, I, _YTZ),
    )  # fmt: skip
    tables = AdscTables(_i(I, _INDEX), _i(I, _PARENT_NOM), _i(I, _VBODY))
    state = (_f(F, I, _THETA), _f(F, I, _THETA0), _f(F, I, _AB))
    status = adsc_tick(
        _f(F, I, _GAINS), I[_LAW], h, I[_ADAPT] != 0, I[_STARTED] != 0, _f(F, I, _XM), ref, vm,
        (T, Mr, Cr, R, Jw), tables, state, d_hat, tau, (nv, n, nb, pe, nbod, nee, npar), work,
    )  # fmt: skip
    if status != 0:
        return DLS_FAILED
    I[_STARTED] = 1
    if not _saturate(F, I, tau, n):
        return TAU_NOT_FINITE
    # the log row holds the estimate used for this torque, before the observer moves it
    _log(F, I, I[_LDHAT], k, d_hat, n)
    if I[_OBSERVER] != 0:
        obs = (_f(F, I, _XIDOT), _f(F, I, _SHAT), d_hat)
        og, L, rr = _f(F, I, _OGAINS), _f(F, I, _L), _f(F, I, _RR)
        if not smdo_step(vm[nb:], Mr, Cr, tau, h, og, obs, L, rr, n):
            return OBSERVER_NOT_PD
    _log_tick(F, I, ref, k, nq, nv, n, m, nb, npar)
    _force(F, I, 2 * k * I[_SUB], nb, n)
    return OK


@njit(cache=True, error_model="numpy")
def ct_pd_kernel(F: np.ndarray, Cf: np.ndarray, Jw: np.ndarray, shape: int) -> int:
    """Computed torque + PD (:mod:`~dffsm.control.controllers.ct_pd`), saturation, the log row.

    The nominal end-effector Jacobian is built as Pinocchio's
    ``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` builds it: the world joint
    columns ``data.J`` of the joints that move the frame, each moved to the
    frame's origin (``v - p x w``), at the nominal frame position.

    Args:
        F: The buffer.
        Cf: Nominal Coriolis matrix at ``(qm, nu)`` (``computeCoriolisMatrix``), nv x nv.
        Jw: The world joint Jacobians ``data.J`` that call leaves (6 x nv).
        shape: The :func:`shape_code`, a compile-time constant.

    Returns:
        :data:`OK`, :data:`DLS_FAILED`, :data:`TAU_NOT_FINITE` or :data:`PAST_END`.
    """
    numba.literally(shape)
    I = _ints(F)  # noqa: E741
    nq, nv, n, m, nb, npar, pe, nbod, nee, _ = _sizes(shape)
    k = I[_TICK]
    if not 0 <= k < I[_STEPS]:
        return PAST_END
    T, Mr, Cr = _f(F, I, _T), _f(F, I, _MR), _f(F, I, _CR)
    vm, qm, tau = _f(F, I, _VM), _f(F, I, _QM), _f(F, I, _TAU)
    ref = _row(F, I, _REF, 3 * m, k)
    reduced_coriolis_into(Cf, T, _f(F, I, _CT), Cr, nv, n, nb)
    # the frames' full positions (all three rows), as the lever arms of the shift
    pf = _f(F, I, _PF)
    _task_positions(F, I, qm, 3, pf, True)
    Jh = _f(F, I, _JH)
    frame_jacobian_into(pf, _i(I, _SUPPORT), Jw, T, (nv, n, nb, pe, nee), _f(F, I, _JF), Jh)
    work = CtPdWork(_f(F, I, _Z1), _f(F, I, _G), _f(F, I, _L), _f(F, I, _SOL), _f(F, I, _DDQ))
    status = ct_pd_tick(
        _f(F, I, _CT_GAINS), _f(F, I, _LOOP)[_H], I[_STARTED] != 0, _f(F, I, _XM), ref, vm[nb:],
        (Jh, Mr, Cr), _f(F, I, _J_PREV), tau, work, (m, n),
    )  # fmt: skip
    I[_STARTED] = 1
    if status != 0:
        return DLS_FAILED
    if not _saturate(F, I, tau, n):
        return TAU_NOT_FINITE
    _log_tick(F, I, ref, k, nq, nv, n, m, nb, npar)
    _force(F, I, 2 * k * I[_SUB], nb, n)
    return OK


@njit(inline="always")
def _force(F: np.ndarray, I: np.ndarray, stage_row: int, nb: int, n: int) -> None:  # noqa: E741
    """``fs = [0; tau + d(t_stage)]`` from the disturbance table."""
    fs, tau = _f(F, I, _FS), _f(F, I, _TAU)
    dist = _row(F, I, _DIST, n, stage_row if I[_HAS_DIST] != 0 else 0)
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
    I = _ints(F)  # noqa: E741
    _, nv, n, _, nb, _, _, _, _, root = _sizes(code)
    i = (code >> _STAGE_SHIFT) & 3
    k, j = I[_TICK], I[_SUBSTEP]
    if not _counters_ok(I, k, j):  # past the log or the disturbance table: touch nothing
        return
    dt = _f(F, I, _LOOP)[_DT]
    q, v = _f(F, I, _Q), _f(F, I, _V)
    qs, vs, xi = _f(F, I, _QS), _f(F, I, _VS), _f(F, I, _XI)
    acc = _row(F, I, _ACC, nv, i)
    prev = _row(F, I, _CHART, nv, i)  # x_i (unused at i = 0: x_1 = v)
    c = 0.5 * dt if i < 2 else dt
    for r in range(nv):
        acc[r] = a[r]
        xi[r] = c * (v[r] if i == 0 else prev[r])
        vs[r] = v[r] + c * a[r]
    if i == 0 and j == k * I[_SUB]:
        _log(F, I, I[_LASTART], k, a, nv)
    _chart(root, xi, vs, _row(F, I, _CHART, nv, i + 1))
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
        beyond :data:`~dffsm.simulation.plant.MAX_SPEED`, or :data:`PAST_END`.
    """
    numba.literally(shape)
    I = _ints(F)  # noqa: E741
    nq, nv, n, _, nb, _, _, _, _, root = _sizes(shape)
    k, j = I[_TICK], I[_SUBSTEP]
    if not _counters_ok(I, k, j):
        return PAST_END
    I[_SUBSTEP] = j + 1
    dt = _f(F, I, _LOOP)[_DT]
    q, v, qs, xi = _f(F, I, _Q), _f(F, I, _V), _f(F, I, _QS), _f(F, I, _XI)
    a1, a2, a3 = _row(F, I, _ACC, nv, 0), _row(F, I, _ACC, nv, 1), _row(F, I, _ACC, nv, 2)
    x2, x3, x4 = _row(F, I, _CHART, nv, 1), _row(F, I, _CHART, nv, 2), _row(F, I, _CHART, nv, 3)
    w = dt / 6.0
    for r in range(nv):
        xi[r] = w * (v[r] + 2.0 * x2[r] + 2.0 * x3[r] + x4[r])
        v[r] = v[r] + w * (a1[r] + 2.0 * a2[r] + 2.0 * a3[r] + a[r])
    _integrate(root, q, xi, qs)
    for r in range(nq):
        q[r] = qs[r]
    if (j + 1) % I[_SUB] != 0:
        # not the tick's last substep: fs holds the next one's first force already
        # (its start is stage 2's time)
        return OK
    if I[_EXACT_QV] != 0:
        # delta = M0* ddq + C0* dq - tau at the true (= measured) state
        Mr, Cr = _f(F, I, _MR), _f(F, I, _CR)
        vm, tau = _f(F, I, _VM), _f(F, I, _TAU)
        a_start = _logged(F, I, I[_LASTART], nv, k)
        delta = _logged(F, I, I[_LDELTA], n, k)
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
    if k + 1 < I[_STEPS]:
        measure_kernel(F, I, k + 1, shape)
    I[_TICK] = k + 1
    return OK


# ---- the Python side -------------------------------------------------------------


#: The controllers the kernels cover (exactly these types).
_COVERED = (AdscController, ComputedTorquePD)


def unsupported(plant: PlantBase, controller: Controller) -> str | None:
    """Why the fast loop cannot run this pair, or None if it can.

    Args:
        plant: The plant.
        controller: The controller.

    Returns:
        A reason, or None.
    """
    if type(plant) is not Plant:
        return f"the plant is {type(plant).__name__}, not the Pinocchio plant"
    # exact types: a subclass may override what the kernels would silently skip (the
    # isinstance is the same test, spelled so the type checker narrows)
    if type(controller) not in _COVERED or not isinstance(controller, _COVERED):
        return (
            f"the controller is {controller.name!r} ({type(controller).__name__}), "
            "not an ADSC or the computed-torque baseline"
        )
    obs = getattr(controller, "observer", None)
    if obs is not None and type(obs) is not SlidingModeObserver:
        return f"the observer is {type(obs).__name__}, which has no compiled form"
    if isinstance(controller, AdscController) and controller.law.code is None:
        return f"the adaptive law {type(controller.law).__name__} has no compiled form"
    for robot in (plant.robot, controller.robot):
        model = robot.model
        if model.joints[1].shortname() not in ("JointModelPlanar", "JointModelFreeFlyer"):
            return f"the root joint is {model.joints[1].shortname()}, not planar or free-flyer"
        arm = [model.joints[j] for j in range(2, model.njoints)]
        # one angle per joint: the kernels add the step to q, and read cos, sin of it
        if not all(j.shortname() in REVOLUTE_JOINTS and j.nq == j.nv == 1 for j in arm):
            return "an arm joint is not a revolute joint with one angle"
        if not np.array_equal(model.jointPlacements[1].rotation, np.eye(3)):
            return "the root joint's placement is rotated"
    true, nominal = plant.robot, controller.robot
    if (
        true.model.nq != nominal.model.nq
        or list(true.model.parents) != list(nominal.model.parents)
        or len(true.frame_ids) != len(nominal.frame_ids)
        or true.pos_rows != nominal.pos_rows
        or [true.model.frames[f].parentJoint for f in true.frame_ids]
        != [nominal.model.frames[f].parentJoint for f in nominal.frame_ids]
    ):
        return "the true and nominal robots differ in structure (tree, end effectors or task)"
    if plant._ee_tables is None:
        return "the plant's task is not an end-effector position task on revolute joints"
    sizes = _shape_sizes(plant, controller)
    for name, bits in _SHAPE_FIELDS:
        if sizes[name] >= 1 << bits:
            return f"{name} = {sizes[name]} is beyond the fused loop's {bits}-bit shape field"
    return None


def _shape_sizes(plant: Plant, controller: AdscController | ComputedTorquePD) -> dict[str, int]:
    """The sizes of :data:`_SHAPE_FIELDS` for a pair the fused loop covers otherwise."""
    robot = controller.robot
    pe = len(robot.pos_rows)
    return {
        "nq": robot.nq,
        "nv": robot.nv,
        "n": robot.n,
        "m": robot.m,
        "nb": robot.nb,
        "np": _theta(controller).size,
        "pe": pe,
        "nbod": robot.model.njoints - 1,
        "nee": robot.m // pe,
        "root": int(robot.model.joints[1].shortname() == "JointModelFreeFlyer"),
    }


def _check_table(plant: Plant, steps: int, period: float) -> None:
    """The disturbance table must hold every RK4 stage time of the run, from t = 0.

    Raises:
        UnsupportedRunError: If it does not (the object plant would fall back to
            evaluating the disturbance; the kernels only read the table).
    """
    if plant.t != 0.0:
        raise UnsupportedRunError(f"the plant's clock starts at {plant.t:g} s, not 0")
    if plant.disturbance is None:
        return
    table, dt = plant._table, period / plant.substeps
    rows = 2 * steps * plant.substeps + 1
    if table is None:
        raise UnsupportedRunError("the disturbance is not tabulated (Plant.tabulate_disturbance)")
    if not plant.table_covers(dt, 0, steps * plant.substeps):
        raise UnsupportedRunError(
            f"the disturbance table has {len(table)} rows at {plant._table_dt:g} s; "
            f"the run needs {rows} at {dt:g} s"
        )


def _entry_point(kernel: Any, args: tuple[Any, ...]) -> Callable[..., Any]:
    """The compiled entry point of ``kernel`` for the types of ``args``, compiled if new.

    The last argument is the shape code, which the kernels take as a literal.
    """
    key = (*(numba.typeof(a) for a in args[:-1]), numba.types.literal(args[-1]))
    if key not in kernel.overloads:
        kernel.compile(key)
    return kernel.overloads[key].entry_point


def _array_kind(a: np.ndarray) -> tuple[Any, ...]:
    """What numba's type of an array depends on: dtype, dimensions, layout, flags."""
    f = a.flags
    return (a.dtype.str, a.ndim, f.c_contiguous, f.f_contiguous, f.writeable, f.aligned)


def _smdo(controller: AdscController | ComputedTorquePD) -> SlidingModeObserver | None:
    """The controller's observer (an SMDO, as :func:`unsupported` has checked), or None."""
    obs = getattr(controller, "observer", None)
    return obs if isinstance(obs, SlidingModeObserver) else None


def _theta(controller: AdscController | ComputedTorquePD) -> np.ndarray:
    """The kinematic estimate (empty for the computed-torque baseline, which has none)."""
    return controller.theta if isinstance(controller, AdscController) else np.zeros(0)


def _support(model: pin.Model, ee_body: np.ndarray) -> np.ndarray:
    """``(nee, nv)``: 1 where a velocity moves the end effector's body (its joint supports it)."""
    out = np.zeros((len(ee_body), model.nv), dtype=np.int64)
    for e, b in enumerate(ee_body):
        for k in model.supports[int(b) + 1]:
            if k > 0:
                joint = model.joints[k]
                out[e, joint.idx_v : joint.idx_v + joint.nv] = 1
    return out


def fused_loop(
    plant: PlantBase, controller: Controller, reference: TaskReference, steps: int, period: float
) -> FastLoop:
    """The fused loop of a run from t = 0, ready to :meth:`~FastLoop.run`.

    Builds the buffers (the reference tabulated at the ticks), loads the
    kernels, takes the first reading and resets the controller on it, as
    :func:`dffsm.simulation.simulate` runs it.

    Args:
        plant: The plant at its initial state, its disturbance tabulated for the run.
        controller: The controller.
        reference: The desired paths.
        steps: Number of control ticks.
        period: Control period [s].

    Returns:
        The loop.

    Raises:
        UnsupportedRunError: If the fused loop does not cover the run
            (``err.reason`` says why).
    """
    ref = np.hstack(reference.evaluate_many(np.arange(steps) * period))
    loop = FastLoop(plant, controller, ref, steps, period)
    loop.warm_up()
    controller.reset(loop.measure_first())
    loop.load_controller()
    return loop


class _Buffers:
    """Builds ``F`` and ``I``: named float and int regions with their offsets."""

    def __init__(self, scalars: dict[int, int]) -> None:
        self.scalars = scalars
        self.floats: dict[str, np.ndarray] = {}
        self.ints: dict[str, np.ndarray] = {}

    def build(self) -> tuple[np.ndarray, np.ndarray, dict[str, slice]]:
        """Lay the regions out in one buffer: the int part first, then the floats.

        Returns:
            ``(F, I, where)``: the buffer, its head viewed as int64 (scalars,
            the offset and length of every region, then the int regions), and
            each float region's slice of ``F``.
        """
        ints = [self.ints[name].ravel().astype(np.int64) for name in _INT_REGIONS]
        n_int = _INT_BASE + 2 * len(_INT_REGIONS) + sum(arr.size for arr in ints)
        sizes = [self.floats[name].size for name in _FLOAT_REGIONS]
        # filled, not calloc'ed: the page faults of the log land here, not in the loop
        F = np.empty(n_int + sum(sizes))
        F.fill(0.0)
        I = F[:n_int].view(np.int64)  # noqa: E741
        for key, val in self.scalars.items():
            I[key] = val
        off = _INT_BASE + 2 * len(_INT_REGIONS)
        for r, arr in enumerate(ints):
            I[_INT_BASE + 2 * r], I[_INT_BASE + 2 * r + 1] = off, arr.size
            I[off : off + arr.size] = arr
            off += arr.size
        where: dict[str, slice] = {}
        for r, name in enumerate(_FLOAT_REGIONS):
            arr = self.floats[name].ravel()
            F[off : off + arr.size] = arr
            I[_NSCALARS + 2 * r], I[_NSCALARS + 2 * r + 1] = off, arr.size
            where[name] = slice(off, off + arr.size)
            off += arr.size
        return F, I, where


class FastLoop:
    """The fused closed loop for one plant and controller (see the module docstring).

    Args:
        plant: The Pinocchio plant, already reset to the initial state and
            with its disturbance tabulated for the run.
        controller: The ADSC or computed-torque controller, already reset on the first
            measurement.
        ref: ``[x_d, x_d_dot, x_d_ddot]`` at every tick (steps x 3m) [m, m/s, m/s^2].
        steps: Number of control ticks.
        period: Control period [s].

    Raises:
        UnsupportedRunError: If :func:`unsupported` names a reason, or the
            disturbance table does not cover the run from t = 0.
        ShapeError: If ``ref`` is not (steps x 3m).
        InvalidParameterError: If ``steps`` < 1.

    The sensor noise of every tick is drawn from the plant's generator here,
    in the order the object loop draws it (so a seed gives the same readings);
    after a run that stops early the generator is further along than there.
    """

    def __init__(
        self,
        plant: PlantBase,
        controller: Controller,
        ref: np.ndarray,
        steps: int,
        period: float,
    ) -> None:
        """Lay out the buffers from the objects' current state."""
        reason = unsupported(plant, controller)
        if reason is not None:
            raise UnsupportedRunError(reason)
        # what unsupported() has checked, spelled so the type checker narrows
        if not isinstance(plant, Plant) or not isinstance(controller, _COVERED):
            raise UnsupportedRunError("the plant or controller is not of a covered type")
        if steps < 1:
            raise InvalidParameterError("steps", steps, "a run needs at least one tick")
        _check_table(plant, steps, period)
        robot = controller.robot
        nq, nv, n, m, nb = robot.nq, robot.nv, robot.n, robot.m, robot.nb
        adsc = controller if isinstance(controller, AdscController) else None
        nbod = robot.model.njoints - 1
        theta = _theta(controller)
        npar = theta.size
        pe = len(robot.pos_rows)
        nee = m // pe
        self.plant, self.controller = plant, controller
        #: The nominal model and the loop's own Pinocchio data for it.
        self.nominal = (robot.model, robot.model.createData())
        self.steps, self.h = steps, float(period)
        #: The :func:`shape_code` every kernel call passes.
        self.shape = shape_code(_shape_sizes(plant, controller))
        #: The controller's kernel (the ADSC with its observer, or the computed torque).
        self._control_kernel = ct_pd_kernel if adsc is None else control_kernel
        if ref.shape != (steps, 3 * m):
            raise ShapeError("ref", (steps, 3 * m), ref.shape)
        dist = plant._table if plant._table is not None else np.zeros((1, n))
        sq, sv, sx = plant.noise
        width = (nv if sq > 0 else 0) + (nv if sv > 0 else 0) + (m if sx > 0 else 0)
        cols: dict[str, int] = {}
        #: Each log field's width (its columns run from ``cols[name]``).
        self.cols_width: dict[str, int] = {}
        off = 0
        for name, size in (
            ("q", nq),
            ("v", nv),
            ("tau", n),
            ("x", m),
            ("x_des", m),
            ("delta", n),
            ("delta_hat", n),
            ("theta_hat", npar),
            ("a_start", nv),
            ("momentum", nb),
        ):
            cols[name] = off
            self.cols_width[name] = size
            off += size
        self.cols = cols
        true_tables = plant._ee_tables
        if true_tables is None:  # unsupported() has said so already; this narrows the type
            raise UnsupportedRunError("the plant has no compiled end-effector tables")
        kind_t, parent_t, iq_t, place_t, axis_t, offset_t, ee_body, ee_offset, _ = true_tables
        kind_n, parent_n, iq_n, place_n, axis_n, offset_n = fk_tables(robot.model)
        if adsc is not None:  # the tables the ADSC's own kinematics use
            kind_n, parent_n, iq_n, place_n, axis_n = adsc.kin.fk
        obs = _smdo(controller)
        scalars = {
            _SUB: plant.substeps,
            _STARTED: 0,  # load_controller sets it
            _ADAPT: int(adsc is not None and adsc.adapt),
            _OBSERVER: int(obs is not None),
            _SATURATE: int(plant.torque_limit is not None),
            _EXACT_QV: int(sq == 0 and sv == 0),
            _NOISE_W: width,
            _HAS_DIST: int(plant._table is not None),
            _STEPS: steps,
            # exact joint readings and the same joint frames: the controller's body
            # rotations are the ones the reading of x has just computed
            _LAW: adsc.law.code or 0 if adsc is not None else 0,
            _SHARED_R: int(
                sq == 0
                and all(
                    np.array_equal(a, b)
                    for a, b in zip(
                        (kind_n, parent_n, iq_n, place_n, axis_n),
                        (kind_t, parent_t, iq_t, place_t, axis_t),
                        strict=True,
                    )
                )
            ),
            _LQ: cols["q"],
            _LV: cols["v"],
            _LTAU: cols["tau"],
            _LX: cols["x"],
            _LXD: cols["x_des"],
            _LDELTA: cols["delta"],
            _LDHAT: cols["delta_hat"],
            _LTHETA: cols["theta_hat"],
            _LASTART: cols["a_start"],
            _LMOM: cols["momentum"],
        }
        ct = controller if isinstance(controller, ComputedTorquePD) else None
        T0 = np.zeros((nv, n))
        T0[nb:] = np.eye(n)
        kk = max(nb, m, n)
        b = _Buffers(scalars)
        b.floats = {
            "q": plant.q,
            "v": plant.v,
            "qm": np.zeros(nq),
            "vm": np.zeros(nv),
            "xm": np.zeros(m),
            "qs": np.zeros(nq),
            "vs": np.zeros(nv),
            "fs": np.zeros(nv),
            "nu": np.zeros(nv),
            "T": T0,
            "Mr": np.zeros((n, n)),
            "Cr": np.zeros((n, n)),
            "tau": np.zeros(n),
            "theta": theta,
            "theta0": adsc.theta0 if adsc is not None else np.zeros(0),
            "ab": adsc.alpha_bar if adsc is not None else np.zeros(n),
            "xi_dot": obs.xi_dot if obs is not None else np.zeros(n),
            "s_hat": obs.s_hat if obs is not None else np.zeros(n),
            "d_hat": obs.delta_hat if obs is not None else np.zeros(n),
            "acc": np.zeros((4, nv)),
            "chart": np.zeros((4, nv)),
            "xi": np.zeros(nv),
            "loop": np.array([controller.h, self.h / plant.substeps, plant.torque_limit or 0.0]),
            "gains": adsc.gains_vector() if adsc is not None else np.zeros(0),
            "ct_gains": ct.gains_vector() if ct is not None else np.zeros(0),
            "ogains": obs.gains_vector() if obs is not None else np.zeros(0),
            "sigma": np.array([sq, sv, sx]),
            "place_nom": place_n,
            "axis_nom": axis_n,
            "offset_nom": offset_n,
            "ee_offset_nom": np.array(
                [robot.model.frames[f].placement.translation for f in robot.frame_ids]
            ),
            "j_prev": np.zeros((m, n)),
            "place_true": place_t,
            "axis_true": axis_t,
            "offset_true": offset_t,
            "ee_offset": ee_offset,
            "mass_true": np.array([plant.model.inertias[k].mass for k in range(1, nbod + 1)]),
            "com_true": np.array([plant.model.inertias[k].lever for k in range(1, nbod + 1)]),
            "inertia_true": np.array([plant.model.inertias[k].inertia for k in range(1, nbod + 1)]),
            "mom": np.zeros(nb),
            "om_t": np.zeros((nbod, 3)),
            "vo_t": np.zeros((nbod, 3)),
            "R": np.zeros((nbod, 9)),
            "P": np.zeros((nbod, 3)),
            "xt": np.zeros(m),
            "CT": np.zeros((nv, n)),
            "W": np.zeros((nee, nbod, 3)),
            "Jf": np.zeros((m, nv)),
            "Jh": np.zeros((m, n)),
            "G": np.zeros((m, m)),
            "L": np.zeros((kk, kk)),
            "A": np.zeros((nb, nb)),
            "y": np.zeros(kk),
            "z1": np.zeros(m),
            "alpha": np.zeros(n),
            "abdot": np.zeros(n),
            "omega": np.zeros((nbod, 3)),
            "ytz": np.zeros(npar),
            "rr": np.zeros((n, 2)),
            "sol": np.zeros((m, n + 1)),
            "ddq": np.zeros(n),
            "S": np.zeros((nbod, 3)),
            "pf": np.zeros((nee, 3)),
            "ref": ref,
            "dist": dist,
            # the draws of every tick, in the order PlantBase.measure makes them
            "noise": plant.rng.standard_normal((steps, width)) if width else np.zeros(steps),
            "log": np.zeros((steps, off)),
        }
        b.ints = {
            "kind_nom": kind_n,
            "parent_nom": parent_n,
            "iq_nom": iq_n,
            "kind_true": kind_t,
            "parent_true": parent_t,
            "iq_true": iq_t,
            "ee_body": ee_body,
            "index": adsc.tables.slots if adsc is not None else np.zeros(0, dtype=np.int64),
            "vbody": velocity_bodies(robot.model),
            "support": _support(robot.model, ee_body),
        }
        self.F, self.I, self._where = b.build()
        self._entries: dict[str, Callable[..., Any]] = {}
        #: How long the last kernel lookup took [s] (a compile, the first time a shape runs).
        self.kernels_s = 0.0
        self._kinds: tuple[Any, ...] = ()

    def measure_first(self) -> Measurement:
        """The reading at the first tick (from the first noise row), as the object loop takes it.

        Returns:
            A copy of the measurement.
        """
        if not self._entries:
            self.warm_up()
        self._entries["measure_kernel"](self.F, self.I, 0, self.shape)
        return Measurement(
            t=self.plant.t,
            q=self.view("qm").copy(),
            v=self.view("vm").copy(),
            x=self.view("xm").copy(),
        )

    def load_controller(self) -> None:
        """Copy the controller's and observer's state (after their ``reset``) into the buffer."""
        ctrl = self.controller
        state = ctrl.state()
        if isinstance(ctrl, ComputedTorquePD):
            j_prev = state["j_prev"]
            self.I[_STARTED] = int(j_prev is not None)
            if j_prev is not None:
                self.view("j_prev")[:] = np.ravel(j_prev)
            return
        self.view("theta")[:] = state["theta"]
        self.view("ab")[:] = state["alpha_bar"]
        self.I[_STARTED] = int(state["started"])
        obs = _smdo(ctrl)
        if obs is not None:
            for name, region in (("xi_dot", "xi_dot"), ("s_hat", "s_hat"), ("delta_hat", "d_hat")):
                self.view(region)[:] = obs.state()[name]

    def warm_up(self) -> None:
        """Compile or load (numba's disk cache) each kernel for the arrays this run passes.

        The loop calls each kernel's compiled entry point for exactly those
        argument types. That skips numba's per-call dispatch (~0.1 us a call, a
        tenth of the glue) and the retyping a dispatcher call of a kernel with
        a literal argument pays (~0.1 s a call). An entry point checks nothing
        (a C-order array read as F-order would be read wrong, not refused); it
        is looked up here, at every run, for the very arrays the loop passes:
        the buffers and what the run's own Pinocchio data return. (Numba's
        own typing of them costs ~150 us, so the lookup is redone only when
        the kinds of Pinocchio's arrays differ from the last one's.)
        """
        start = time.perf_counter()
        F, I, shape = self.F, self.I, self.shape  # noqa: E741
        plant = self.plant
        nom, nd = self.nominal
        qm, nu = self.view("qm"), self.view("nu")
        a = pin.aba(plant.model, plant.data, self.view("q"), self.view("v"), self.view("fs"))
        H = pin.crba(nom, nd, qm)
        C = pin.computeCoriolisMatrix(nom, nd, qm, nu)
        kinds = tuple(_array_kind(x) for x in (H, C, nd.J, a))
        if self._entries and kinds == self._kinds:
            return
        calls: list[tuple[Any, tuple[Any, ...]]] = [
            (measure_kernel, (F, I, 0, shape)),
            (model_kernel, (F, H, shape)),
            (self._control_kernel, (F, C, nd.J, shape)),
            *((stage_kernel, (F, a, stage_code(shape, i))) for i in range(3)),
            (finish_kernel, (F, a, shape)),
        ]
        self._entries = {}
        for kernel, args in calls:
            name = kernel.__name__
            if kernel is stage_kernel:  # one compiled kernel a stage
                name += f"_{args[-1] >> _STAGE_SHIFT}"
            elif kernel is self._control_kernel:
                name = "control"
            self._entries[name] = _entry_point(kernel, args)
        self._kinds = kinds
        self.kernels_s = time.perf_counter() - start

    def problem(self, status: int, done: int) -> tuple[str, str] | None:
        """The status of :meth:`run` as the object loop reports it.

        Args:
            status: Status code.
            done: Ticks completed.

        Returns:
            ``(quantity, detail)`` for a blow-up, or None.

        Raises:
            DffsmError: For a model failure (the object loop raises the same).
        """
        t = done * self.h
        if status == OK:
            return None
        if status == TAU_NOT_FINITE:
            return ("tau", "is not finite")
        if status == V_BAD:
            return ("v", speed_problem(self.view("v")) or "is not finite")
        if status == BASE_NOT_PD:
            raise DffsmError(f"the base inertia is not positive definite at t={t:g} s")
        if status == DLS_FAILED:
            raise DffsmError(f"damped least squares failed at t={t:g} s")
        if status == OBSERVER_NOT_PD:
            raise DffsmError("M0 is not positive definite in the observer")
        if status == PAST_END:
            raise DffsmError(f"the fused loop's tick counter ran past its {self.steps} ticks")
        raise DffsmError(f"the fast loop stopped with unknown status {status} at t={t:g} s")

    def int_part(self, F: np.ndarray) -> np.ndarray:
        """The int part (the head of a buffer laid out like ``self.F``), as an int64 view.

        Args:
            F: ``self.F`` or a copy of it.

        Returns:
            The view.
        """
        return F[: self.I.size].view(np.int64)

    @property
    def entries(self) -> dict[str, Callable[..., Any]]:
        """The compiled entry points the loop calls, by kernel (after :meth:`warm_up`)."""
        return dict(self._entries)

    def region(self, F: np.ndarray, name: str) -> np.ndarray:
        """A float region of a buffer laid out like ``self.F`` (e.g. a copy), as a view.

        Args:
            F: ``self.F`` or a copy of it.
            name: Region name (see ``_FLOAT_REGIONS``).

        Returns:
            The 1-D view.
        """
        return F[self._where[name]]

    def set_counters(self, F: np.ndarray, tick: int, substep: int) -> None:
        """Set the tick and substep counters of a buffer laid out like ``self.F``.

        Args:
            F: ``self.F`` or a copy of it.
            tick: Tick counter.
            substep: Substep counter (over the run).
        """
        ints = self.int_part(F)
        ints[_TICK], ints[_SUBSTEP] = tick, substep

    def without_observer(self, F: np.ndarray) -> None:
        """Switch the observer off in a buffer laid out like ``self.F`` (for timing its share).

        Args:
            F: A copy of ``self.F``.
        """
        self.int_part(F)[_OBSERVER] = 0

    def view(self, name: str) -> np.ndarray:
        """A float region of the buffer (a view), e.g. ``"q"``, ``"theta"``.

        Args:
            name: Region name (see ``_FLOAT_REGIONS``).

        Returns:
            The 1-D view.
        """
        return self.F[self._where[name]]

    def run(self, progress: Callable[[int], None] | None = None) -> tuple[int, int]:
        """Run the ticks.

        Args:
            progress: Called with the tick index now and then, or None.

        Returns:
            ``(done, status)``: ticks completed and the status code (:data:`OK`
            when the run went through).
        """
        plant = self.plant
        F, I = self.F, self.I  # noqa: E741
        if I[_TICK] != 0 or I[_SUBSTEP] != 0:
            # the tables start at t = 0 (see _check_table): a second run would replay them
            raise DffsmError(
                f"this fused loop has run (to tick {I[_TICK]} of {self.steps}); "
                "build a new one for another run"
            )
        nom, nd = self.nominal
        tm, td = plant.model, plant.data
        q, v, qm = self.view("q"), self.view("v"), self.view("qm")
        qs, vs, fs, nu = self.view("qs"), self.view("vs"), self.view("fs"), self.view("nu")
        crba, coriolis, aba = pin.crba, pin.computeCoriolisMatrix, pin.aba
        self.warm_up()
        e = self._entries
        model_k, control_k, finish_k = e["model_kernel"], e["control"], e["finish_kernel"]
        stage_0, stage_1, stage_2 = e["stage_kernel_0"], e["stage_kernel_1"], e["stage_kernel_2"]
        code_0, code_1, code_2 = (stage_code(self.shape, i) for i in range(3))
        sub, shape = int(I[_SUB]), self.shape
        # the joint Jacobians computeCoriolisMatrix leaves in data, as a view
        Jw = nd.J
        every = max(self.steps // 100, 1)
        status = OK
        done = 0
        for k in range(self.steps):
            status = model_k(F, crba(nom, nd, qm), shape)
            if status:
                break
            status = control_k(F, coriolis(nom, nd, qm, nu), Jw, shape)
            if status:
                break
            if sub > 1:  # the test, not an empty range, in the common one-substep case
                for _ in range(sub - 1):
                    stage_0(F, aba(tm, td, q, v, fs), code_0)
                    stage_1(F, aba(tm, td, qs, vs, fs), code_1)
                    stage_2(F, aba(tm, td, qs, vs, fs), code_2)
                    finish_k(F, aba(tm, td, qs, vs, fs), shape)
            stage_0(F, aba(tm, td, q, v, fs), code_0)
            stage_1(F, aba(tm, td, qs, vs, fs), code_1)
            stage_2(F, aba(tm, td, qs, vs, fs), code_2)
            status = finish_k(F, aba(tm, td, qs, vs, fs), shape)
            done = k + 1
            if status:
                break
            if progress is not None and k % every == 0:
                progress(k)
        self._write_back(done)
        return done, status

    def _write_back(self, done: int) -> None:
        """Leave the objects in the state the run ended in."""
        plant, ctrl = self.plant, self.controller
        plant.t = plant.t + done * self.h
        plant.q = self.view("q").copy()
        plant.v = self.view("v").copy()
        started = bool(self.I[_STARTED])
        if isinstance(ctrl, ComputedTorquePD):
            ctrl.set_state({"j_prev": self.view("j_prev").copy() if started else None})
            return
        ctrl.set_state(
            {
                "theta": self.view("theta").copy(),
                "alpha_bar": self.view("ab").copy(),
                "started": started,
            }
        )
        obs = _smdo(ctrl)
        if obs is not None:
            obs.set_state(
                {
                    "xi_dot": self.view("xi_dot").copy(),
                    "s_hat": self.view("s_hat").copy(),
                    "delta_hat": self.view("d_hat").copy(),
                }
            )

    def columns(self, done: int) -> dict[str, Any]:
        """The log's fields up to ``done`` ticks, as views of the buffer (no copies).

        Args:
            done: Ticks completed.

        Returns:
            Arrays keyed like :class:`dffsm.results.Result`'s fields (and ``a_start``).
        """
        log = self.view("log")
        out: dict[str, Any] = {}
        for name, start in self.cols.items():
            width = self.cols_width[name]
            block = log[self.steps * start : self.steps * (start + width)]
            out[name] = block.reshape(self.steps, width)[:done]
        return out
