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
- ``tau = M_0 alpha_bar_dot + C_0 alpha_bar - J' z_1 - c_2 z_2 - delta_hat``, and with
  ``c_2_scaled`` also ``- c_2_scaled M_0 z_2`` (the same Lyapunov argument holds, ``M_0``
  being positive definite; docs/math.md section 5).

A pose task (docs/math.md section 11) takes ``z_1 = x (-) x_d``, the log map on
the orientation rows, and ``J`` with ``J_hat``'s position rows over the
nominal angular rows (which are not linear in ``theta``); the adaptive law
sees the position rows.

States advance by forward Euler at the control rate. The tick is one compiled
step, :func:`adsc_step`, that both loops run; the adaptive law's own compiled
step is one of its tables, called from it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..._jit import njit
from ...exceptions import InvalidParameterError, UnsupportedRunError
from ...measurement import Measurement
from ...model.elimination import momentum_drift_into
from ...model.jhat import jhat_into, regressor_transpose_into, velocity_bodies
from ...numerics.linalg import cholesky_into, cholesky_solve_into, dls_gram_into
from ...numerics.views import flat
from ...params import Params, member, param
from ...scenario import expand_scales
from ..compiled import CompiledController
from ..forms import CompiledForm, Scratch
from ..laws.base import AdaptiveLaw, LawForm, LawSizes, LawTick, hold_step
from ..observers.base import Observer
from ..stability import StabilityFigure, StabilitySample
from ..tick import Tick

if TYPE_CHECKING:
    from ...model.robot import FreeFloatingRobot
    from ...paths import TaskReference
    from ...scenario import Scenario

__all__ = ["AdscController", "AdscGains", "Gains", "State", "Tables", "Work", "adsc_step"]

#: Status of :func:`adsc_step`.
OK, DLS_FAILED, LS_FAILED = 0, 1, 2


@dataclass(frozen=True)
class AdscGains(Params):
    """Gains of the ADSC (``[adsc]``).

    Attributes:
        c_1: Task error gain [1/s].
        c_2: Joint velocity error gain [N m s/rad].
        c_2_scaled: Joint velocity error gain scaled by the nominal inertia [1/s]: adds
            ``c_2_scaled M0 z_2`` to ``c_2 z_2``, so every joint direction's velocity
            error decays at about ``c_2_scaled`` whatever its inertia (light wrists
            and heavy shoulders alike); 0, the default, is the paper's law.
        gamma_k: Adaptation rate of ``theta_hat`` [1/s per (m/s)].
        mu_k: Leakage of the adaptive law [-].
        gamma_alpha: Time constant of the first-order filter [s].
        dls: Damping ``lambda`` of the least-squares inverse [m^2].
        adaptive_law: The law of ``theta_hat``: a name of
            :data:`dffsm.registry.ADAPTIVE_LAWS` (``"sigma"``, the paper's,
            ``"e-modification"``, ``"projection"``, ``"composite"``) or a plug-in
            ``"file.py:Class"`` / ``"module:Class"``; its parameters are in
            ``[adaptive_law_params]``.
        momentum_feedforward: Feed the task drift of a nonzero momentum forward in
            ``alpha`` (docs/math.md 10.5); false: the paper's momentum-unaware form.
    """

    table = "adsc"
    what = "ADSC gains"

    c_1: float = param(5.0, unit="1/s", low=0.0)
    c_2: float = param(1.0, unit="N m s/rad", low=0.0)
    c_2_scaled: float = param(0.0, unit="1/s", low=0.0)
    gamma_k: float = param(0.01, unit="1/s per (m/s)", low=0.0)
    mu_k: float = param(0.01, unit="-", low=0.0)
    gamma_alpha: float = param(0.1, unit="s", low=0.0, above=True,
                               rule="the filter time constant must be positive (it divides "
                                    "alpha - alpha_bar) [s]")  # fmt: skip
    dls: float = param(1e-3, unit="m^2", low=0.0)
    adaptive_law: str = member("adaptive law", "sigma")
    momentum_feedforward: bool = False


class Gains(NamedTuple):
    """The numbers of :class:`AdscGains` (``momentum_feedforward`` as 0 or 1), then the law's."""

    c_1: float
    c_2: float
    c_2_scaled: float
    gamma_k: float
    mu_k: float
    gamma_alpha: float
    dls: float
    #: 1 with the momentum feedforward.
    feedforward: float
    #: The adaptive law's gains.
    law: Any


class LawTables(NamedTuple):
    """The adaptive law's compiled step, which the ADSC's step calls."""

    step: Any


class Tables(NamedTuple):
    """The nominal robot's tables the ADSC reads (see :mod:`dffsm.model.jhat`), and its law."""

    #: 1 to move ``theta_hat`` (adaptation on, and a law that moves it).
    adapt: int
    #: (np x 3, flat): end effector, body, axis of each parameter.
    slots: np.ndarray
    #: Parent body of each body (-1 for the root).
    parent: np.ndarray
    #: The body each velocity moves first (nv).
    vbody: np.ndarray
    #: The adaptive law.
    law: LawTables


class State(NamedTuple):
    """What persists from tick to tick."""

    #: ``theta_hat`` (np) [m].
    theta: np.ndarray
    #: ``theta_hat(0)`` (np) [m].
    theta0: np.ndarray
    #: The filtered virtual control ``alpha_bar`` (n) [rad/s].
    alpha_bar: np.ndarray
    #: 1 after the first tick (1).
    started: np.ndarray
    #: The adaptive law's state.
    law: Any


class Work(NamedTuple):
    """Scratch of one tick."""

    W: Scratch
    S: Scratch
    Jf: Scratch
    #: ``J_hat`` of the positions (nee pe x n) [m/rad].
    Jh: Scratch
    #: A pose task's ``J_hat``: the positions' rows of ``Jh``, the nominal angular rows
    #: (m x n); (0 x n) for a position task.
    Jpose: Scratch
    #: A pose task's position rows of ``z_1`` and ``x`` (nee pe) [m].
    zp: Scratch
    xp: Scratch
    #: ``dls I + J J'`` (m x m, flat) and its factor.
    G: Scratch
    L: Scratch
    y: Scratch
    z1: Scratch
    alpha: Scratch
    abdot: Scratch
    omega: Scratch
    ytz: Scratch
    s: Scratch
    drift: Scratch
    #: The adaptive law's scratch.
    law: Any


@njit(cache=True, inline="always")
def adsc_step(
    tick: Tick, gains: Gains, tables: Tables, state: State, work: Work, tau: np.ndarray
) -> int:
    """One ADSC tick: ``J_hat``, the torque, the adaptive law and the filter.

    Returns:
        :data:`OK`, :data:`DLS_FAILED` or :data:`LS_FAILED` (the law's step failed).
    """
    s = tick.sizes
    nv, n, nb, pe, po, nbod, nee, npar = s.nv, s.n, s.nb, s.pe, s.po, s.nbod, s.nee, s.npar
    m, mp = s.m, pe * nee
    T, R, Jw = flat(tick.T), flat(tick.R), tick.Jw
    theta, ab = state.theta, state.alpha_bar
    started = state.started[0] != 0.0
    jhat_into(R, theta, tables.slots, tables.parent, tables.vbody, Jw, T,
              (nv, n, nb, pe, nbod, nee, npar), work.W, work.S, work.Jf, flat(work.Jh))  # fmt: skip
    x, z1, y = tick.x, work.z1, work.y
    for i in range(m):
        z1[i] = tick.e[i]
        y[i] = tick.xd_d[i] - gains.c_1 * z1[i]
    J, zp, xp = work.Jh, z1, x
    if po != 0:
        # a pose task: J_hat's position rows, the nominal angular rows (docs/math.md 11.3);
        # the adaptation sees the position rows only
        J, zp, xp = work.Jpose, work.zp, work.xp
        pt = pe + po
        for k in range(nee):
            for r in range(pt):
                for j in range(n):
                    J[k * pt + r, j] = (work.Jh[k * pe + r, j] if r < pe
                                        else tick.J[k * pt + r, j])  # fmt: skip
            for r in range(pe):
                zp[k * pe + r] = z1[k * pt + r]
                xp[k * pe + r] = x[k * pt + r]
    # damped least squares: alpha = J' (dls I + J J')^-1 (xd_dot - c_1 z_1)
    if gains.feedforward != 0.0:
        momentum_drift_into(tick.v, T, Jw, x, (nb, n, pe, po, nee), work.s, work.drift)
        for i in range(m):
            y[i] -= work.drift[i]
    dls_gram_into(flat(J), work.G, m, n, gains.dls)
    if not cholesky_into(work.G, work.L, m):
        return DLS_FAILED
    cholesky_solve_into(work.L, y, m, 1)
    alpha, abdot = work.alpha, work.abdot
    for j in range(n):
        acc = 0.0
        for i in range(m):
            acc += J[i, j] * y[i]
        alpha[j] = acc
    if not started:
        for j in range(n):
            ab[j] = alpha[j]
    for j in range(n):
        abdot[j] = (alpha[j] - ab[j]) / gains.gamma_alpha
    M, C, dq, d_hat = tick.M, tick.C, tick.dq, tick.delta_hat
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += M[i, j] * abdot[j] + C[i, j] * ab[j]
        jz = 0.0
        for r in range(m):
            jz += J[r, i] * z1[r]
        tau[i] = acc - jz - gains.c_2 * (dq[i] - ab[i]) - d_hat[i]
    if gains.c_2_scaled != 0.0:
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += M[i, j] * (dq[j] - ab[j])
            tau[i] -= gains.c_2_scaled * acc
    if tables.adapt != 0:
        regressor_transpose_into(R, zp, tick.v, tables.slots, tables.parent, tables.vbody, Jw,
                                 (nv, pe, nbod, npar), work.omega, work.ytz)  # fmt: skip
        law = LawTick(theta, state.theta0, work.ytz, zp, xp, R, tables.slots, started, tick.h,
                      gains.gamma_k, gains.mu_k, LawSizes(npar, mp, pe, nbod))  # fmt: skip
        if not tables.law.step(law, gains.law, state.law, work.law):
            return LS_FAILED
    for j in range(n):
        ab[j] = ab[j] + tick.h * abdot[j]
    state.started[0] = 1.0
    return OK


class AdscController(CompiledController):
    """ADSC on the nominal reduced model, with or without an observer and adaptation.

    Made as ``AdscController(robot, reference, period, **gains)`` with the keys of
    :class:`AdscGains`, like every controller.

    Args:
        robot: The controller's (nominal) robot model, position or pose task.
        reference: Desired paths.
        period: Control period [s].
        observer: Disturbance observer, or None to run without one.
        law: The adaptive law (default: the one ``adaptive_law`` names, made with
            its default parameters).
        theta0: Initial kinematic estimate ``theta_hat(0)`` [m] (default: the
            nominal robot's).
        adapt: Adapt ``theta_hat`` online (False holds it at ``theta0``).
        **gains: Keys of :class:`AdscGains`.
    """

    uses_observer = True
    params_table = "adsc"
    tracks_orientation = True
    Params = AdscGains
    name = "adsc-smdo"

    def __init__(
        self,
        robot: FreeFloatingRobot,
        reference: TaskReference,
        period: float,
        *,
        observer: Observer | None = None,
        law: AdaptiveLaw | None = None,
        theta0: np.ndarray | None = None,
        adapt: bool = True,
        **gains: Any,
    ) -> None:
        """Refuse task rows other than ``x, y[, z]`` (and an orientation); make the law if none."""
        if robot.pos_rows != tuple(range(len(robot.pos_rows))):
            raise InvalidParameterError(
                "robot.pos_rows", robot.pos_rows, "the task rows must be x, y[, z]"
            )
        super().__init__(robot, reference, period)
        self.gains = AdscGains(**gains)
        self.kin = robot.kinematics
        prior = robot.kinematic_parameters() if theta0 is None else theta0
        self.theta0 = np.array(prior, dtype=float)
        self.observer = observer
        self.adapt = bool(adapt)
        if law is None:
            from ... import registry

            cls, _ = registry.resolve("adaptive law", self.gains.adaptive_law)
            law = cls(self.gains.gamma_k, self.gains.mu_k, self.theta0)
        self.law: AdaptiveLaw = law
        pe = len(robot.pos_rows)
        nbod = robot.model.njoints - 1
        # the law sees the position rows only (a pose task's too)
        self._sizes = LawSizes(self.theta0.size, pe * len(robot.frame_ids), pe, nbod)
        compiled = law.compiled(self._sizes)
        #: The law's compiled form, or a step that holds ``theta_hat`` while the
        #: object loop runs the law's own update.
        self._law_form = compiled if compiled is not None else LawForm(hold_step)
        self._numpy_law = compiled is None
        self._tables = Tables(
            int(self.adapt and law.moves()),
            np.ascontiguousarray(np.argwhere(self.kin.mask), dtype=np.int64).ravel(),
            np.asarray(self.kin.fk[1], dtype=np.int64),
            velocity_bodies(robot.model),
            LawTables(self._law_form.step),
        )
        self._state = self._start_state()

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        robot: FreeFloatingRobot,
        reference: TaskReference,
        period: float,
        **params: Any,
    ) -> AdscController:
        """The ADSC a scenario describes, with its kinematic uncertainty and its adaptive law.

        ``theta_hat(0)`` comes from the nominal robot with the geometry of
        ``control.estimate_length_scale``; the law is the one ``adaptive_law``
        names, made with ``[adaptive_law_params]``.

        Args:
            scenario: The scenario.
            robot: The nominal robot.
            reference: The desired paths.
            period: Control period [s].
            **params: The ``[adsc]`` keys, the registry entry's options, the observer.

        Returns:
            The controller.
        """
        from ..factory import make_law

        scales = expand_scales(
            scenario.control.estimate_length_scale,
            robot.body_names,
            "control.estimate_length_scale",
        )
        theta0 = robot.perturbed(length_scale=scales).kinematic_parameters()
        gains = AdscGains(**{k: v for k, v in params.items() if k in _GAIN_KEYS})
        law = make_law(scenario, gains.adaptive_law, gains.gamma_k, gains.mu_k, theta0)
        return cls(robot, reference, period, theta0=theta0, law=law, **params)

    @classmethod
    def gain_tables(cls, options: Mapping[str, Any]) -> tuple[str, ...]:
        """See :meth:`Controller.gain_tables`; without adaptation the law's table is unused."""
        tables = super().gain_tables(options)
        return tables if options.get("adapt", True) else tables[:1]

    def _start_state(self) -> State:
        law = self._law_form.state
        return State(self.theta0.copy(), self.theta0.copy(), np.zeros(self.robot.n),
                     np.zeros(1), _copy(law))  # fmt: skip

    def reset(self, measurement: Measurement) -> None:
        """Start: ``theta_hat = theta0``, the filter at ``alpha(0)`` on the first step."""
        self._state = self._start_state()
        super().reset(measurement)

    def form(self) -> CompiledForm:
        """:func:`adsc_step` on the state as it is, with the law's step or a holding one.

        Returns:
            The form.
        """
        robot = self.robot
        g, pe, nee = self.gains, len(robot.pos_rows), len(robot.frame_ids)
        nv, n, m, nb = robot.nv, robot.n, robot.m, robot.nb
        npar, nbod = self.theta0.size, self._sizes.nbod
        k = max(nb, m, n)
        law = self._law_form
        mp = pe * nee
        pose = m != mp
        return CompiledForm(
            step=adsc_step,
            gains=Gains(g.c_1, g.c_2, g.c_2_scaled, g.gamma_k, g.mu_k, g.gamma_alpha, g.dls,
                        float(g.momentum_feedforward), law.gains),  # fmt: skip
            tables=self._tables,
            state=self._current_state(),
            work=Work((nee * nbod * 3,), (nbod * 3,), (mp * nv,), (mp, n),
                      (m if pose else 0, n), (mp if pose else 0,), (mp if pose else 0,),
                      (m * m,), (k * k,), (k,), (m,), (n,), (n,), (nbod * 3,), (npar,), (nb,),
                      (m,), law.work),  # fmt: skip
            needs=("R", "J") if pose else ("R",),
            outputs={"theta_hat": "theta"},
            failures={
                DLS_FAILED: "damped least squares failed",
                LS_FAILED: "the adaptive law's step failed (its least squares)",
            },
        )

    def stability(self, sample: StabilitySample) -> list[StabilityFigure]:
        """The task loop, the filter and the joint velocity loop, per tick.

        The velocity loop is the one light arms break: the plant answers
        ``-c_2 z_2`` with ``M*^-1 c_2 z_2``, so in the lightest direction one tick
        removes ``c_2 h / min eig M*`` of the error; beyond 2 it grows. With
        ``c_2_scaled`` the factor adds ``c_2_scaled h`` times the largest inertia
        ratio: exact for either gain alone, an upper bound for both.

        Args:
            sample: Along the paths.

        Returns:
            The figures.
        """
        g, h, who = self.gains, sample.h, self.name or "adsc"
        velocity = h * (g.c_2 / sample.plant_inertia_min + g.c_2_scaled * sample.ratio_max)
        return [
            StabilityFigure(who, "c_1 h", g.c_1 * h, 2.0, "task error loop", "lower c_1"),
            StabilityFigure(who, "h / gamma_alpha", h / g.gamma_alpha, 2.0, "first-order filter",
                            "raise gamma_alpha"),  # fmt: skip
            StabilityFigure(
                who,
                "h (c_2 / min eig M* + c_2_scaled r_max)",
                velocity,
                2.0,
                f"joint velocity loop in the lightest direction (min eig M* = "
                f"{sample.plant_inertia_min:.3g} kg m^2 near t = "
                f"{sample.plant_inertia_min_t:.2f} s)",
                "lower c_2, or set c_2 = 0 and c_2_scaled [1/s], which the inertia scales",
            ),
        ]

    def compiled(self) -> CompiledForm:
        """:meth:`form`, unless the adaptive law has no compiled form.

        Raises:
            UnsupportedRunError: If the adaptive law runs in NumPy only.
        """
        if self._numpy_law:
            raise UnsupportedRunError(
                f"the adaptive law {type(self.law).__name__} has no compiled form"
            )
        return self.form()

    def step(self, t: float, measurement: Measurement) -> np.ndarray:
        """Torques for the next period (see the module docstring): :func:`adsc_step`.

        A law in NumPy moves ``theta_hat`` here, after the compiled step, from
        the same ``Y_k' z_1``.
        """
        tau = super().step(t, measurement)
        runner = self._runner
        if self._numpy_law and self._tables.adapt and runner is not None:
            _, _, state, work = runner.layout.views(runner.buffers)
            z = work.zp if work.zp.size else work.z1  # a pose task's position rows
            state.theta[:] = self.law.update(state.theta.copy(), work.ytz, z, self.h)
        return tau

    def _current_state(self) -> State:
        if self._runner is not None:
            return _copy(self._runner.state())
        return self._state

    @property
    def theta_hat(self) -> np.ndarray:
        """A copy of the current ``theta_hat`` (np) [m], the runner's once :meth:`reset` ran."""
        return np.array(self._current_state().theta)

    def set_compiled_state(self, state: Any) -> None:
        """Keep a copy as well: :attr:`theta_hat` reads it when no object-loop runner exists."""
        self._state = _copy(state)
        super().set_compiled_state(state)


_GAIN_KEYS = frozenset(AdscGains.__dataclass_fields__)


def _copy(value: Any) -> Any:
    if isinstance(value, tuple) and hasattr(type(value), "_fields"):
        return type(value)(*(_copy(v) for v in value))
    return np.array(value, dtype=float)
