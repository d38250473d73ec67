"""The fused loop's buffer: one float64 array of named regions whose head is the int part.

A kernel call unboxes that one buffer ``F``; its head, read as int64, is the
int part ``I``: scalars (sizes, flags, log columns, the tick and substep
counters), then the offset and length of every region, then the int regions.
The robot's sizes reach the kernels as one compile-time constant, the shape
code, so their small loops have known trip counts.
"""

from __future__ import annotations

import numpy as np

from ..._jit import njit
from ...exceptions import UnsupportedRunError

__all__ = ["Buffers", "shape_code", "stage_code"]

# ---- the int part I (the head of F, as int64): scalars first ----------------------
(
    SUB,  # RK4 substeps per tick
    OBSERVER,  # 1 with an observer
    SATURATE,  # 1 with a torque limit
    EXACT_QV,  # 1 when q and v are read without noise
    NOISE_W,  # noise draws per tick
    HAS_DIST,  # 1 with a disturbance table
    STEPS,  # ticks of the run
    SHARED_R,  # 1 when the reading's body rotations are the controller's too
    THETA_OFF,  # where the controller's logged theta_hat starts in its state
    DHAT_OFF,  # where the observer's estimate starts in its state
    LOG_EVERY,  # the log keeps every LOG_EVERY-th tick
    LOG_ROWS,  # rows of each log field's block
    TICK0,  # the run's tick at counter 0 (the tables hold a chunk of a long run)
    # log columns
    LQ,
    LV,
    LTAU,
    LX,
    LXD,
    LDELTA,
    LDHAT,
    LTHETA,
    LASTART,
    LMOM,
    # counters the kernels advance: the tick and the substep (over the run)
    TICK,
    SUBSTEP,
    NSCALARS,
) = range(26)

# ---- float regions of F (offset, length at I[NSCALARS + 2 r]) ------------------
FLOAT_REGIONS = (
    "q",  # plant configuration (nq)
    "v",  # plant velocity (nv)
    "qm",  # measured configuration (nq)
    "vm",  # measured velocity (nv)
    "xm",  # measured task positions (m)
    "qs",  # aba input: stage configuration (nq)
    "vs",  # aba input: stage velocity (nv)
    "fs",  # aba input: generalised force (nv)
    "nu",  # zero-momentum velocity T dq (nv)
    "T",  # velocity map (nv x n)
    "Mr",  # reduced inertia (n x n)
    "Cr",  # reduced Coriolis matrix (n x n)
    "tau",  # applied torque (n)
    "d_zero",  # the estimate the controller reads without an observer: zeros (n)
    "acc",  # RK4 stage accelerations (4 x nv)
    "chart",  # RK4 chart velocities (4 x nv)
    "xi",  # RK4 stage offset / step (nv)
    "loop",  # ordered as LOOP_FIELDS
    "sigma",  # noise std: q [rad], v [rad/s, m/s], x [m]
    "place_nom",  # nominal joint placement rotations (nbod x 9)
    "axis_nom",  # nominal joint axes (nbod x 3)
    "offset_nom",  # nominal joint placement translations (nbod x 3) [m]
    "ee_offset_nom",  # nominal end-effector frame positions in their bodies (nee x 3) [m]
    "place_true",  # true joint placement rotations (nbod x 9)
    "axis_true",  # true joint axes (nbod x 3)
    "offset_true",  # true joint placement translations (nbod x 3)
    "ee_offset",  # true end-effector frame positions in their bodies (nee x 3)
    "mass_true",  # true body masses (nbod) [kg]
    "com_true",  # true body CoMs in their frames (nbod x 3) [m]
    "inertia_true",  # true rotational inertias about the CoMs, body frames (nbod x 9)
    "mom",  # world-frame centroidal momentum at the plant state (nb)
    "om_t",  # scratch: true body angular velocities, world (nbod x 3)
    "vo_t",  # scratch: true body-origin velocities, world (nbod x 3)
    "R",  # body rotations (nbod x 9): the reading's, then the nominal ones if asked
    "P",  # scratch: body positions (nbod x 3)
    "xt",  # true task positions at the plant state, from the reading (m) [m]
    "CT",  # scratch: C T (nv x n)
    "A",  # scratch: H_bb (nb x nb)
    "Lb",  # scratch: its Cholesky factor (nb x nb)
    "Jf",  # the nominal end-effector Jacobian on all velocities, if asked (m x nv)
    "J",  # the nominal generalized Jacobian, if asked (m x n)
    "pf",  # nominal end-effector frame positions (nee x 3) [m]
    "c_gains",  # the controller's compiled form: gains
    "c_state",  # ... its state
    "c_work",  # ... its scratch
    "o_gains",  # the observer's compiled form: gains
    "o_state",  # ... its state (the estimate first)
    "o_work",  # ... its scratch
    "ref",  # x_d, x_d_dot, x_d_ddot at every tick (steps x 3m) [m, m/s, m/s^2]
    "dist",  # disturbance at every RK4 stage time (rows x n) [N m]
    "noise",  # standard normal draws of every tick (steps x width)
    "log",  # the log, field-major: a (rows x width) block per field, in column order
    "ee_rot_true",  # true end-effector frame rotations in their bodies (nee x 9)
    "pft",  # scratch: true end-effector frame positions (nee x 3) [m], pose tasks
    "e",  # the task error x (-) x_d (m) [m, rad]
    "so3",  # scratch of the orientation rows (27)
    "xd",  # the tick's x_d, copied before the steps: what is logged, whatever they write (m)
)
#: The "loop" region: control period, RK4 step, then the torque limit of each joint.
LOOP_FIELDS = ("h", "dt", "torque_limit")
H, DT, TORQUE_LIMIT = range(len(LOOP_FIELDS))

# ---- int regions of I ------------------------------------------------------------
INT_REGIONS = (
    "kind_nom",
    "parent_nom",
    "iq_nom",
    "kind_true",
    "parent_true",
    "iq_true",
    "ee_body",
    "support",  # (nee x nv): 1 where the velocity moves the end effector's body
    "c_tables",  # the controller's compiled form: tables
    "o_tables",  # the observer's
)
# each region's index, by name
(F_Q, F_V, F_QM, F_VM, F_XM, F_QS, F_VS, F_FS, F_NU, F_T, F_MR, F_CR, F_TAU, F_D_ZERO, F_ACC,
 F_CHART, F_XI, F_LOOP, F_SIGMA, F_PLACE_NOM, F_AXIS_NOM, F_OFFSET_NOM, F_EE_OFFSET_NOM,
 F_PLACE_TRUE, F_AXIS_TRUE, F_OFFSET_TRUE, F_EE_OFFSET, F_MASS_TRUE, F_COM_TRUE,
 F_INERTIA_TRUE, F_MOM, F_OM_T, F_VO_T, F_R, F_P, F_XT, F_CT, F_A, F_LB, F_JF, F_J, F_PF,
 F_C_GAINS, F_C_STATE, F_C_WORK, F_O_GAINS, F_O_STATE, F_O_WORK, F_REF, F_DIST, F_NOISE,
 F_LOG, F_EE_ROT_TRUE, F_PFT, F_E, F_SO3, F_XD) = range(len(FLOAT_REGIONS))  # fmt: skip
(I_KIND_NOM, I_PARENT_NOM, I_IQ_NOM, I_KIND_TRUE, I_PARENT_TRUE, I_IQ_TRUE, I_EE_BODY,
 I_SUPPORT, I_C_TABLES, I_O_TABLES) = range(len(INT_REGIONS))  # fmt: skip
INT_BASE = NSCALARS + 2 * len(FLOAT_REGIONS)

#: The forward-kinematics tables (kind, parent, iq, placement rotation, axis, placement
#: translation, end-effector offset) of the true and the nominal robot.
TRUE_FK = (I_KIND_TRUE, I_PARENT_TRUE, I_IQ_TRUE, F_PLACE_TRUE, F_AXIS_TRUE, F_OFFSET_TRUE,
           F_EE_OFFSET)  # fmt: skip
NOMINAL_FK = (I_KIND_NOM, I_PARENT_NOM, I_IQ_NOM, F_PLACE_NOM, F_AXIS_NOM, F_OFFSET_NOM,
              F_EE_OFFSET_NOM)  # fmt: skip

# ---- the shape code --------------------------------------------------------------
#: The sizes the robot's structure fixes, packed into one int (field, bits): the
#: kernels take it as a compile-time constant (``numba.literally``), so their loops
#: have known trip counts and LLVM unrolls them: 0.4-0.9 us a tick (3-5 %), for
#: one compile of the kernels per robot shape (~15 s, cached on disk like the rest).
SHAPE_FIELDS = (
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
STAGE_SHIFT = 60


def shape_code(sizes: dict[str, int]) -> int:
    """Pack the sizes of :data:`SHAPE_FIELDS` into one int.

    Args:
        sizes: One non-negative int per field.

    Returns:
        The code :func:`sizes_of` unpacks.

    Raises:
        UnsupportedRunError: If a size does not fit its field.
    """
    code, shift = 0, 0
    for name, bits in SHAPE_FIELDS:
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
    return shape | stage << STAGE_SHIFT


@njit(inline="always")
def sizes_of(shape: int) -> tuple[int, int, int, int, int, int, int, int, int, int]:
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
def region(F: np.ndarray, I: np.ndarray, r: int) -> np.ndarray:  # noqa: E741
    """Float region ``r`` of ``F``, a 1-D view."""
    o = I[NSCALARS + 2 * r]
    return F[o : o + I[NSCALARS + 2 * r + 1]]


@njit(inline="always")
def iregion(I: np.ndarray, r: int) -> np.ndarray:  # noqa: E741
    """Int region ``r`` of ``I``, a 1-D view."""
    o = I[INT_BASE + 2 * r]
    return I[o : o + I[INT_BASE + 2 * r + 1]]


@njit(inline="always")
def row(F: np.ndarray, I: np.ndarray, r: int, width: int, i: int) -> np.ndarray:  # noqa: E741
    """Row ``i`` of region ``r`` read as rows of ``width``.

    A 1-D slice, which numba makes for free (a reshape to 2-D costs ~20 ns of
    reference counting and checks, a dozen a kernel).
    """
    o = I[NSCALARS + 2 * r] + i * width
    return F[o : o + width]


@njit(inline="always")
def ints(F: np.ndarray) -> np.ndarray:
    """The int part: the head of ``F``'s memory (one array to unbox per call, not two)."""
    return F.view(np.int64)


@njit(inline="always")
def logged(F: np.ndarray, I: np.ndarray, col: int, width: int, k: int) -> np.ndarray:  # noqa: E741
    """Tick ``k``'s entries of the log field at column ``col`` (``width`` wide).

    The log is field-major (each field a rows x width block), so the result's
    arrays are views of it rather than strided copies (~50 ms of a 60 s run).
    Tick ``k`` goes to row ``ceil(k / LOG_EVERY)``: the last tick to write a
    row is a multiple of ``LOG_EVERY``, so row ``r`` ends up holding tick
    ``r LOG_EVERY`` (the rows of one tick stay together: a field written and
    read back within a tick, as ``a_start``, reads its own).
    """
    every = I[LOG_EVERY]
    o = I[NSCALARS + 2 * F_LOG] + I[LOG_ROWS] * col + ((k + every - 1) // every) * width
    return F[o : o + width]


@njit(inline="always")
def log(F: np.ndarray, I: np.ndarray, col: int, k: int, src: np.ndarray, width: int) -> None:  # noqa: E741
    """Log the first ``width`` entries of ``src`` at tick ``k`` in the field at ``col``."""
    out = logged(F, I, col, width, k)
    for i in range(width):
        out[i] = src[i]


@njit(inline="always")
def counters_ok(I: np.ndarray, k: int, j: int) -> bool:  # noqa: E741
    """Tick ``k`` is a tick of the run and substep ``j`` one of its substeps."""
    sub = I[SUB]
    return 0 <= k < I[STEPS] and k * sub <= j < (k + 1) * sub


class Buffers:
    """Builds ``F``: named float and int regions with their offsets.

    Args:
        scalars: The int part's scalars by index.
    """

    def __init__(self, scalars: dict[int, int]) -> None:
        """Start empty; fill :attr:`floats` and :attr:`ints` by region name."""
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
        int_arrays = [np.asarray(self.ints[name]).ravel().astype(np.int64) for name in INT_REGIONS]
        n_int = INT_BASE + 2 * len(INT_REGIONS) + sum(arr.size for arr in int_arrays)
        sizes = [np.asarray(self.floats[name]).size for name in FLOAT_REGIONS]
        # filled, not calloc'ed: the page faults of the log land here, not in the loop
        F = np.empty(n_int + sum(sizes))
        F.fill(0.0)
        I = F[:n_int].view(np.int64)  # noqa: E741
        for key, val in self.scalars.items():
            I[key] = val
        off = INT_BASE + 2 * len(INT_REGIONS)
        for r, arr in enumerate(int_arrays):
            I[INT_BASE + 2 * r], I[INT_BASE + 2 * r + 1] = off, arr.size
            I[off : off + arr.size] = arr
            off += arr.size
        where: dict[str, slice] = {}
        for r, name in enumerate(FLOAT_REGIONS):
            arr = np.asarray(self.floats[name], dtype=float).ravel()
            F[off : off + arr.size] = arr
            I[NSCALARS + 2 * r], I[NSCALARS + 2 * r + 1] = off, arr.size
            where[name] = slice(off, off + arr.size)
            off += arr.size
        return F, I, where
