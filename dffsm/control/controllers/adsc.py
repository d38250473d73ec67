"""Adaptive dynamic surface control with the SMDO (paper (15)-(25), docs/math.md section 5).

- ``z_1 = x_e - x_d``;
- virtual control ``alpha = J#(-c_1 z_1 + x_d_dot)`` with damped least squares
  ``J# = (lambda I + J'J)^-1 J' = J'(lambda I + J J')^-1``, ``J = J_g_hat(q, theta_hat)``;
  with ``momentum_feedforward``, ``alpha = J#(-c_1 z_1 + x_d_dot - drift_hat)``, the
  drift of the momentum measured from the readings (docs/math.md 10.5);
- adaptive law for ``theta_hat``, by default the paper's
  ``theta_hat_dot = gamma_k (Y_k' z_1 - mu_k theta_hat)`` (:mod:`dffsm.control.laws`);
- filter ``gamma_alpha alpha_bar_dot + alpha_bar = alpha``, ``alpha_bar(0) = alpha(0)``;
- ``z_2 = dq - alpha_bar``;
- ``tau = M_0 alpha_bar_dot + C_0 alpha_bar - J' z_1 - c_2 z_2 - delta_hat``.

States advance by forward Euler at the control rate. The tick is one compiled
function, :func:`adsc_tick`, that the fused loop and :meth:`AdscController.step`
both call.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ..._jit import njit
from ...exceptions import DffsmError, InvalidParameterError, UnsupportedRunError
from ...measurement import Measurement
from ...model.elimination import momentum_drift_into
from ...model.jhat import jhat_into, regressor_transpose_into, velocity_bodies
from ...model.robot import FreeFloatingRobot
from ...numerics.linalg import cholesky_into, cholesky_solve_into, dls_gram_into
from ...params import check_non_negative
from ...paths import TaskReference
from ..compiled import CompiledForm, Tick, TickBuilder
from ..laws import (
    COMPOSITE,
    AdaptiveLaw,
    SigmaModification,
    adaptive_law_into,
    composite_memo_size,
    least_squares_target_into,
)
from ..observers.base import Observer
from .base import Controller

__all__ = [
    "ADSC_GAINS",
    "AdscController",
    "AdscGains",
    "AdscTables",
    "AdscWork",
    "adsc_tick",
]

#: The ADSC's gain vector, in order; :data:`C_1` ... :data:`DLS` index it.
ADSC_GAINS = ("c_1", "c_2", "gamma_k", "mu_k", "gamma_alpha", "dls", "bound", "gamma_p", "prior",
              "momentum_feedforward")  # fmt: skip
C_1, C_2, GAMMA_K, MU_K, GAMMA_ALPHA, DLS, BOUND, GAMMA_P, PRIOR, FEEDFORWARD = range(
    len(ADSC_GAINS)
)
#: Status of :func:`adsc_tick`.
OK, DLS_FAILED, LS_FAILED = 0, 1, 2


@dataclass(frozen=True)
class AdscGains:
    """Gains of the ADSC.

    Attributes:
        c_1: Task error gain [1/s].
        c_2: Joint velocity error gain [N m s/rad].
        gamma_k: Adaptation rate of ``theta_hat`` [1/s per (m/s)].
        mu_k: Leakage of the adaptive law [-].
        gamma_alpha: Time constant of the first-order filter [s].
        dls: Damping ``lambda`` of the least-squares inverse [m^2].
        adaptive_law: The law of ``theta_hat``: a name of
            :data:`dffsm.registry.ADAPTIVE_LAWS` (``"sigma"``, the paper's,
            ``"e-modification"``, ``"projection"``) or a plug-in
            ``"file.py:Class"`` / ``"module:Class"``.
        momentum_feedforward: Feed the task drift of a nonzero momentum forward in
            ``alpha`` (docs/math.md 10.5); false: the paper's momentum-unaware form.
    """

    c_1: float = 5.0
    c_2: float = 1.0
    gamma_k: float = 0.01
    mu_k: float = 0.01
    gamma_alpha: float = 0.1
    dls: float = 1e-3
    adaptive_law: str = "sigma"
    momentum_feedforward: bool = False

    def __post_init__(self) -> None:
        """Reject negative gains and a non-positive filter constant."""
        check_non_negative(self, "adsc", ("c_1", "c_2", "gamma_k", "mu_k", "dls"), "ADSC gains")
        if not (np.isfinite(self.gamma_alpha) and self.gamma_alpha > 0):
            raise InvalidParameterError(
                "adsc.gamma_alpha",
                self.gamma_alpha,
                "the filter time constant must be positive (it divides alpha - alpha_bar)",
            )


class AdscTables(NamedTuple):
    """The nominal robot's tables the ADSC reads (int64, flat; see :mod:`dffsm.model.jhat`)."""

    #: (np x 3): end effector, body, axis of each parameter.
    slots: np.ndarray
    #: Parent body of each body (-1 for the root).
    parent: np.ndarray
    #: The body each velocity moves first (nv).
    vbody: np.ndarray


class AdscWork(NamedTuple):
    """Scratch of one tick, flat float64 (sizes in :meth:`AdscController.workspace`)."""

    W: np.ndarray
    S: np.ndarray
    Jf: np.ndarray
    Jh: np.ndarray
    G: np.ndarray
    L: np.ndarray
    y: np.ndarray
    z1: np.ndarray
    alpha: np.ndarray
    abdot: np.ndarray
    omega: np.ndarray
    ytz: np.ndarray
    s: np.ndarray
    drift: np.ndarray
    Lp: np.ndarray
    pg: np.ndarray


@njit(cache=True, inline="always")
def adsc_tick(
    g: np.ndarray,
    law: int,
    h: float,
    adapt: bool,
    started: bool,
    x: np.ndarray,
    ref: np.ndarray,
    v: np.ndarray,
    model: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    tables: AdscTables,
    state: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    d_hat: np.ndarray,
    tau: np.ndarray,
    sizes: tuple[int, int, int, int, int, int, int],
    work: AdscWork,
) -> int:
    """One ADSC tick: ``J_hat``, the torque, the adaptive law and the filter.

    Args:
        g: Gains, ordered as :data:`ADSC_GAINS`.
        law: Code of the built-in adaptive law (:mod:`dffsm.control.laws`).
        h: Control period [s].
        adapt: Move ``theta_hat``.
        started: False on the first tick (the filter then starts at ``alpha``).
        x: Measured task positions (m) [m].
        ref: ``x_d``, ``x_d_dot`` (and ``x_d_ddot``) at the tick (>= 2m) [m, m/s].
        v: Measured full velocity (nv) [m/s, rad/s].
        model: ``(T, M*, C*, R, Jw)``: velocity map (nv x n), reduced inertia and
            Coriolis matrices (n x n), body rotations (nbod x 9), all flat, and
            the world joint Jacobians ``data.J`` (6 x nv).
        tables: The nominal robot's tables.
        state: ``(theta_hat, theta_hat(0), alpha_bar, memo)``, updated in place;
            ``memo`` is the composite law's (:func:`~dffsm.control.laws.composite_memo_size`).
        d_hat: Disturbance estimate (n) [N m].
        tau: Output torque (n) [N m], before saturation.
        sizes: ``(nv, n, nb, pe, nbod, nee, np)``.
        work: Scratch.

    Returns:
        :data:`OK`, :data:`DLS_FAILED` or :data:`LS_FAILED`.
    """
    nv, n, nb, pe, nbod, nee, npar = sizes
    m = pe * nee
    T, Mr, Cr, R, Jw = model
    theta, theta0, ab, memo = state
    jhat_into(R, theta, tables.slots, tables.parent, tables.vbody, Jw, T, sizes, work.W, work.S,
              work.Jf, work.Jh)  # fmt: skip
    Jh, z1, y, L = work.Jh, work.z1, work.y, work.L
    # damped least squares: alpha = J' (dls I + J J')^-1 (xd_dot - c_1 z_1)
    for i in range(m):
        z1[i] = x[i] - ref[i]
        y[i] = ref[m + i] - g[C_1] * z1[i]
    if g[FEEDFORWARD] != 0.0:
        momentum_drift_into(v, T, Jw, x, (nb, n, pe, nee), work.s, work.drift)
        for i in range(m):
            y[i] -= work.drift[i]
    dls_gram_into(Jh, work.G, m, n, g[DLS])
    if not cholesky_into(work.G, L, m):
        return DLS_FAILED
    cholesky_solve_into(L, y, m, 1)
    alpha, abdot = work.alpha, work.abdot
    for j in range(n):
        s = 0.0
        for i in range(m):
            s += Jh[i * n + j] * y[i]
        alpha[j] = s
    if not started:
        for j in range(n):
            ab[j] = alpha[j]
    for j in range(n):
        abdot[j] = (alpha[j] - ab[j]) / g[GAMMA_ALPHA]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += Mr[i * n + j] * abdot[j] + Cr[i * n + j] * ab[j]
        jz = 0.0
        for r in range(m):
            jz += Jh[r * n + i] * z1[r]
        tau[i] = s - jz - g[C_2] * (v[nb + i] - ab[i]) - d_hat[i]
    if adapt and (g[GAMMA_K] > 0.0 or g[GAMMA_P] > 0.0):
        regressor_transpose_into(R, z1, v, tables.slots, tables.parent, tables.vbody, Jw,
                                 (nv, pe, nbod, npar), work.omega, work.ytz)  # fmt: skip
        if law == COMPOSITE and not least_squares_target_into(
            x, R, theta0, tables.slots, started, memo, g[PRIOR], h, (npar, m, pe, nbod),
            work.Lp, work.pg,
        ):  # fmt: skip
            return LS_FAILED
        adaptive_law_into(law, theta, theta0, work.ytz, work.pg, z1,
                          (g[GAMMA_K], g[MU_K], g[BOUND], g[GAMMA_P]), h, (npar, m))  # fmt: skip
    for j in range(n):
        ab[j] = ab[j] + h * abdot[j]
    return OK


@njit(cache=True, inline="always")
def adsc_compiled_step(
    tick: Tick,
    gains: np.ndarray,
    tables: np.ndarray,
    state: np.ndarray,
    work: np.ndarray,
    tau: np.ndarray,
) -> int:
    """The ADSC's compiled step (:mod:`dffsm.control.compiled`): :func:`adsc_tick` on flat data.

    ``tables`` is ``[law, adapt, slots (3 np), parent (nbod), vbody (nv)]``,
    ``state`` ``[theta_hat (np), theta_hat(0) (np), alpha_bar (n), started, memo]``,
    ``work`` the fields of :class:`AdscWork` end to end.

    Returns:
        0, or :data:`DLS_FAILED`.
    """
    _, nv, n, m, nb, nbod, nee, pe, npar = tick.sizes
    k = max(nb, m, n)
    o = 2 + 3 * npar
    t = AdscTables(tables[2:o], tables[o : o + nbod], tables[o + nbod : o + nbod + nv])
    # AdscWork's fields end to end: W, S, Jf, Jh, G, L, y, z1, alpha, abdot, omega, ytz, s, drift,
    # Lp, pg
    o1 = nee * nbod * 3
    o2 = o1 + nbod * 3
    o3 = o2 + m * nv
    o4 = o3 + m * n
    o5 = o4 + m * m
    o6 = o5 + k * k
    o7 = o6 + k
    o8 = o7 + m
    o9 = o8 + n
    o10 = o9 + n
    o11 = o10 + nbod * 3
    o12 = o11 + npar
    o13 = o12 + nb
    o14 = o13 + m
    o15 = o14 + npar * npar
    w = AdscWork(work[:o1], work[o1:o2], work[o2:o3], work[o3:o4], work[o4:o5], work[o5:o6],
                 work[o6:o7], work[o7:o8], work[o8:o9], work[o9:o10], work[o10:o11],
                 work[o11:o12], work[o12:o13], work[o13:o14], work[o14:o15],
                 work[o15 : o15 + npar])  # fmt: skip
    s0 = 2 * npar + n + 1
    st = (state[:npar], state[npar : 2 * npar], state[2 * npar : s0 - 1],
          state[s0 : s0 + composite_memo_size(npar, m, nbod)])  # fmt: skip
    status = adsc_tick(
        gains, tables[0], tick.h, tables[1] != 0, state[2 * npar + n] != 0.0, tick.x, tick.ref,
        tick.v, (tick.T, tick.M, tick.C, tick.R, tick.Jw), t, st, tick.delta_hat, tau,
        (nv, n, nb, pe, nbod, nee, npar), w,
    )  # fmt: skip
    if status == OK:
        state[2 * npar + n] = 1.0
    return status


class AdscController(Controller):
    """ADSC on the nominal reduced model, with or without an observer and adaptation.

    Args:
        robot: The controller's (nominal) robot model, position task.
        reference: Desired paths.
        gains: ADSC gains.
        theta0: Initial kinematic estimate ``theta_hat(0)`` [m].
        period: Control period [s].
        observer: Disturbance observer, or None to run without one.
        adapt: Adapt ``theta_hat`` online (False holds it at ``theta0``).
        name: Registry name.
        law: The adaptive law (default: the paper's sigma-modification).
    """

    uses_observer = True
    params_table = "adsc"

    def __init__(
        self,
        robot: FreeFloatingRobot,
        reference: TaskReference,
        gains: AdscGains,
        theta0: np.ndarray,
        period: float,
        *,
        observer: Observer | None = None,
        adapt: bool = True,
        name: str = "adsc-smdo",
        law: AdaptiveLaw | None = None,
    ) -> None:
        """Set up; call :meth:`reset` before the first step."""
        if robot.task != "position":
            raise InvalidParameterError(
                "robot.task", robot.task, "the ADSC tracks positions: use task = 'position'"
            )
        if robot.pos_rows != tuple(range(len(robot.pos_rows))):
            raise InvalidParameterError(
                "robot.pos_rows", robot.pos_rows, "the task rows must be x, y[, z]"
            )
        self.robot = robot
        self.kin = robot.kinematics
        self.reference = reference
        self.gains = gains
        self.theta0 = np.array(theta0, dtype=float)
        self.h = float(period)
        self.observer = observer
        self.adapt = adapt
        self.name = name
        self.law = law if law is not None else SigmaModification(gains.gamma_k, gains.mu_k, theta0)
        self.theta = self.theta0.copy()
        self.alpha_bar = np.zeros(robot.n)
        self.started = False
        nbod = robot.model.njoints - 1
        m, n, nv, nb = robot.m, robot.n, robot.nv, robot.nb
        self.memo = np.zeros(composite_memo_size(self.theta0.size, m, nbod))
        pe = len(robot.pos_rows)
        #: ``(nv, n, nb, pe, nbod, nee, np)``, the sizes the compiled tick takes.
        self.sizes = (nv, n, nb, pe, nbod, m // pe, self.theta0.size)
        self.tables = AdscTables(
            np.ascontiguousarray(np.argwhere(self.kin.mask), dtype=np.int64).ravel(),
            np.asarray(self.kin.fk[1], dtype=np.int64),
            velocity_bodies(robot.model),
        )
        self.work = AdscWork(**{k: np.zeros(s) for k, s in self.workspace().items()})
        #: Builds each tick's readings and nominal model, as the fused loop does.
        self.ticks = TickBuilder(robot, reference, period, ("R",), self.theta0.size)
        self._g = self.gains_vector()
        self._tau = np.zeros(n)
        self._last: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @classmethod
    def from_scenario(
        cls,
        scenario: Any,
        robot: FreeFloatingRobot,
        reference: TaskReference,
        period: float,
        *,
        name: str = "adsc-smdo",
        observer: str = "smdo",
        adapt: bool = True,
        momentum_feedforward: bool | None = None,
    ) -> AdscController:
        """The ADSC a scenario describes: ``[adsc]``, the observer and the adaptive law.

        ``theta_hat(0)`` comes from the nominal robot with the geometry of
        ``control.estimate_length_scale`` (the kinematic uncertainty).

        Args:
            scenario: The :class:`~dffsm.scenario.Scenario`.
            robot: The nominal robot.
            reference: The desired paths.
            period: Control period [s].
            name: The registry name.
            observer: The registry's observer for this name (``"none"``: none).
            adapt: Move ``theta_hat``.
            momentum_feedforward: Override ``[adsc] momentum_feedforward`` (the
                registry's momentum-aware name sets it).

        Returns:
            The controller.
        """
        import dataclasses

        from ...scenario import expand_scales
        from ..factory import make_law, make_observer

        scales = expand_scales(
            scenario.control.estimate_length_scale,
            robot.body_names,
            "control.estimate_length_scale",
        )
        theta0 = robot.perturbed(length_scale=scales).kinematic_parameters()
        obs = make_observer(scenario, robot, reference, period, observer)
        law = make_law(scenario, theta0)
        gains = scenario.adsc
        if momentum_feedforward is not None:
            gains = dataclasses.replace(gains, momentum_feedforward=momentum_feedforward)
        return cls(robot, reference, gains, theta0, period, observer=obs, adapt=adapt,
                   name=name, law=law)  # fmt: skip

    def workspace(self) -> dict[str, int]:
        """The size of each scratch array of :class:`AdscWork`.

        Returns:
            Field name -> length.
        """
        nv, n, nb, pe, nbod, nee, npar = self.sizes
        m, k = pe * nee, max(nb, pe * nee, n)
        return {"W": nee * nbod * 3, "S": nbod * 3, "Jf": m * nv, "Jh": m * n, "G": m * m,
                "L": k * k, "y": k, "z1": m, "alpha": n, "abdot": n, "omega": nbod * 3,
                "ytz": npar, "s": nb, "drift": m, "Lp": npar * npar, "pg": npar}  # fmt: skip

    def gains_vector(self) -> np.ndarray:
        """The gains the compiled tick reads, ordered as :data:`ADSC_GAINS`.

        Returns:
            The vector.
        """
        g, law = self.gains, self.law
        adsc = [g.c_1, g.c_2, g.gamma_k, g.mu_k, g.gamma_alpha, g.dls]
        return np.array([*adsc, law.bound, law.gamma_p, law.prior, float(g.momentum_feedforward)])

    def reset(self, measurement: Measurement) -> None:
        """Start: ``theta_hat = theta0``, the filter at ``alpha(0)`` on the first step."""
        self.theta = self.theta0.copy()
        self.started = False
        self.memo[:] = 0.0  # the composite law's sums start from nothing
        self._last = None
        self._g = self.gains_vector()  # once a run, not a vector a tick
        if self.observer is not None:
            self.observer.reset(measurement.v[self.robot.nb :])

    @property
    def delta_hat(self) -> np.ndarray | None:
        """The observer's estimate used in the last step [N m]."""
        return None if self.observer is None else self.observer.estimate

    @property
    def theta_hat(self) -> np.ndarray:
        """Current ``theta_hat`` [m]."""
        return self.theta

    def step(self, t: float, measurement: Measurement) -> np.ndarray:
        """Torques for the next period (see the module docstring): :func:`adsc_tick`.

        The tick's model comes from :class:`~dffsm.control.compiled.TickBuilder`, as
        the fused loop builds it; a law with no compiled form is run here in
        NumPy on the same ``Y_k' z_1``.
        """
        sizes = self.sizes
        nv, n, nb = sizes[:3]
        d_hat = np.zeros(n) if self.observer is None else self.observer.estimate
        tick = self.ticks.build(0, t, measurement, d_hat)
        code = self.law.compiled_code
        compiled = code is not None
        before = self.theta.copy()
        status = adsc_tick(
            self._g, code if code is not None else 0, self.h, self.adapt and compiled,
            self.started, tick.x, tick.ref, tick.v, (tick.T, tick.M, tick.C, tick.R, tick.Jw),
            self.tables, (self.theta, self.theta0, self.alpha_bar, self.memo), tick.delta_hat,
            self._tau,
            sizes, self.work,
        )  # fmt: skip
        if status != OK:
            what = "damped least squares" if status == DLS_FAILED else "the law's least squares"
            raise DffsmError(f"{what} failed at t={t:g} s")
        if self.adapt and not compiled and self.gains.gamma_k > 0:
            regressor_transpose_into(
                tick.R, self.work.z1, tick.v, self.tables.slots, self.tables.parent,
                self.tables.vbody, tick.Jw, (nv, sizes[3], sizes[4], sizes[6]),
                self.work.omega, self.work.ytz,
            )  # fmt: skip
            self.theta = np.asarray(self.law.update(before, self.work.ytz, self.work.z1, self.h))
        self.started = True
        self._last = (tick.v[nb:].copy(), tick.M.reshape(n, n).copy(), tick.C.reshape(n, n).copy())
        return self._tau.copy()

    def applied(self, tau: np.ndarray) -> None:
        """Advance the observer with the torque actually applied."""
        if self.observer is not None and self._last is not None:
            dq, M, C = self._last
            self.observer.advance(dq, M, C, tau, self.h)

    def compiled(self) -> CompiledForm | None:
        """:func:`adsc_compiled_step`, unless the adaptive law has no compiled form.

        Returns:
            The form.

        Raises:
            UnsupportedRunError: If the adaptive law has no compiled form.
        """
        if self.law.compiled_code is None:
            raise UnsupportedRunError(
                f"the adaptive law {type(self.law).__name__} has no compiled form"
            )
        t = self.tables
        law = np.array([self.law.compiled_code, int(self.adapt)], dtype=np.int64)
        npar = self.theta0.size
        return CompiledForm(
            step=adsc_compiled_step,
            gains=self.gains_vector(),
            tables=np.concatenate([law, t.slots, t.parent, t.vbody]),
            state=np.concatenate(
                [self.theta, self.theta0, self.alpha_bar, [float(self.started)], self.memo]
            ),
            work=sum(self.workspace().values()),
            needs=("R",),
            outputs={"theta_hat": slice(0, npar)},
            failures={
                DLS_FAILED: "damped least squares failed",
                LS_FAILED: "the composite law's least squares failed",
            },
        )

    def set_compiled_state(self, state: np.ndarray) -> None:
        """Take back ``theta_hat``, ``alpha_bar`` and the start flag (see :meth:`compiled`)."""
        npar, n = self.theta0.size, self.robot.n
        self.theta = np.array(state[:npar])
        self.alpha_bar = np.array(state[2 * npar : 2 * npar + n])
        self.started = bool(state[2 * npar + n] != 0.0)
        self.memo = np.array(state[2 * npar + n + 1 : 2 * npar + n + 1 + self.memo.size])
