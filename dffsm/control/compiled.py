"""The compiled form of a controller or an observer: what runs it on the fused loop.

A controller (or observer) class whose :meth:`~dffsm.control.Controller.compiled`
returns a :class:`CompiledForm` -- a numba step of the signature below and its
data -- runs on the fused loop, at the speed of the built-ins: the loop
compiles that step into its control kernel, between Pinocchio's calls, with
no Python in between. The built-in ADSC, computed torque and SMDO are written
this way; :class:`CompiledController` runs the same step on the object loop,
and ``examples/`` has a user's controller in both forms. A class without a
compiled form runs on the object loop (``summary.json``: ``loop = "objects: ..."``).

The step, ``@numba.njit`` (``inline="always"`` lets the loop's sizes reach
it as constants)::

    def step(tick, gains, tables, state, work, tau) -> int

- ``tick``: a :class:`Tick` of views into the loop's buffer (read only);
- ``gains``: float64, the form's :attr:`CompiledForm.gains`;
- ``tables``: int64, the form's :attr:`CompiledForm.tables`;
- ``state``: float64, starts as :attr:`CompiledForm.state` and persists
  from tick to tick; given back to the object by ``set_compiled_state``;
- ``work``: float64 scratch of :attr:`CompiledForm.work` entries, zero at the
  start of a run and kept from tick to tick (not reset);
- ``tau``: float64 (n), the controller's output torque [N m]: write every entry
  (on entry it holds the last tick's torque); for an observer, the torque
  applied over the period, after saturation;
- returns 0, or a code from 1 to 999 that stops the run with
  :attr:`CompiledForm.failures` ``[code]`` as the message.

An observer's state starts with its estimate: ``state[:n]`` is ``delta_hat``
[N m], which the controller reads at the next tick as ``tick.delta_hat``.
The step must stay within its ``work`` and ``state``: numba does not check
bounds, and writing past them overwrites other parts of the loop's buffer.
"""

from __future__ import annotations

import inspect
from abc import abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numba.core.errors import NumbaError

from ..exceptions import DffsmError
from .controllers.base import Controller

__all__ = [
    "NEEDS",
    "CompiledController",
    "CompiledForm",
    "Tick",
    "TickBuilder",
    "TickSizes",
    "check_step",
    "compile_error_summary",
    "theta_width",
]

#: What a step may ask the loop to compute before it runs (:attr:`CompiledForm.needs`).
NEEDS = ("R", "J")


class TickSizes(NamedTuple):
    """The robot's sizes, compile-time constants of the loop's kernel."""

    #: Configuration dimension.
    nq: int
    #: Velocity dimension.
    nv: int
    #: Arm joints.
    n: int
    #: Task rows.
    m: int
    #: Base velocity dimension (3 planar, 6 free-flyer).
    nb: int
    #: Bodies (the base and every arm link).
    nbod: int
    #: End effectors.
    nee: int
    #: Task rows per end effector.
    pe: int
    #: Entries of the controller's logged ``theta_hat`` (0 if none).
    npar: int


class Tick(NamedTuple):
    """One tick's readings and nominal model, flat row-major float64 views."""

    #: Tick index (from 0).
    k: int
    #: Time [s].
    t: float
    #: Control period [s].
    h: float
    #: Measured configuration (nq).
    q: np.ndarray
    #: Measured velocity (nv) [m/s, rad/s]: base twist in the base frame, then ``dq``.
    v: np.ndarray
    #: Measured task positions (m) [m].
    x: np.ndarray
    #: ``x_d``, ``x_d_dot``, ``x_d_ddot`` (3m) [m, m/s, m/s^2].
    ref: np.ndarray
    #: Zero-momentum velocity map ``T`` (nv x n).
    T: np.ndarray
    #: Reduced inertia ``M*`` (n x n) [kg m^2].
    M: np.ndarray
    #: Reduced Coriolis matrix ``C*`` (n x n) [kg m^2/s].
    C: np.ndarray
    #: Nominal body rotations (nbod x 9), if the form needs ``"R"`` (or ``"J"``).
    R: np.ndarray
    #: Pinocchio's world joint Jacobians ``data.J`` (6 x nv, 2-D).
    Jw: np.ndarray
    #: Nominal generalized Jacobian ``J_g`` (m x n) [m/rad], if the form needs ``"J"``.
    J: np.ndarray
    #: The observer's estimate (n) [N m]; zeros without an observer.
    delta_hat: np.ndarray
    #: The sizes.
    sizes: TickSizes


@dataclass
class CompiledForm:
    """A controller's or observer's compiled step with its data for one run.

    Attributes:
        step: The ``@numba.njit`` step (see the module docstring).
        gains: Its gain vector.
        tables: Its integer tables.
        state: Its initial state (copied into the loop's buffer).
        work: Scratch entries.
        needs: What the loop computes for it before the step: ``"R"`` (the
            nominal body rotations), ``"J"`` (the nominal generalized Jacobian).
        outputs: Results logged at every tick, as slices of the state:
            ``"theta_hat"`` for a controller (``"delta_hat"`` is an observer's
            ``state[:n]``).
        failures: Message of each nonzero status the step returns.
    """

    step: Any
    gains: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tables: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    state: np.ndarray = field(default_factory=lambda: np.zeros(0))
    work: int = 0
    needs: tuple[str, ...] = ()
    outputs: Mapping[str, slice] = field(default_factory=dict)
    failures: Mapping[int, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Normalise the arrays (contiguous float64 / int64, at least one entry), check the rest.

        Raises:
            DffsmError: For a work size that is not a count, ``needs`` that are not
                of :data:`NEEDS`, or an output that is not a slice of the state.
        """
        self.gains = _vector(self.gains, np.float64)
        self.tables = _vector(self.tables, np.int64)
        self.state = _vector(self.state, np.float64)
        work = self.work
        if not isinstance(work, (int, np.integer)) or isinstance(work, bool) or work < 0:
            raise DffsmError(f"CompiledForm.work={work!r}: give the scratch size, an int >= 0")
        self.work = int(work)
        if isinstance(self.needs, str) or not all(isinstance(n, str) for n in self.needs):
            raise DffsmError(f"CompiledForm.needs={self.needs!r}: give a tuple such as ('J',)")
        unknown = [n for n in self.needs if n not in NEEDS]
        if unknown:
            raise DffsmError(f"compiled needs {unknown} are unknown; choose among {list(NEEDS)}")
        outputs = {}
        for name, sl in self.outputs.items():
            size = self.state.size
            if not (
                isinstance(sl, slice)
                and sl.step in (None, 1)
                and 0 <= (sl.start or 0) <= (size if sl.stop is None else sl.stop) <= size
            ):
                raise DffsmError(
                    f"CompiledForm.outputs[{name!r}]={sl!r}: give slice(start, stop) within the "
                    f"state's {size} entries"
                )
            outputs[name] = slice(sl.start or 0, size if sl.stop is None else sl.stop)
        self.outputs = outputs


def _vector(a: Any, dtype: type) -> np.ndarray:
    # an empty region still gets one entry: numba types a zero-length slice fine, but
    # the buffer's layout is simpler without zero-sized regions
    out: np.ndarray = np.ascontiguousarray(np.asarray(a, dtype=dtype).ravel())
    return out if out.size else np.zeros(1, dtype=dtype)


def check_step(owner: str, step: Any) -> None:
    """Refuse a compiled step that is not a numba function of the documented signature.

    Args:
        owner: The class, for the message.
        step: The step.

    Raises:
        DffsmError: Naming what is wrong and the signature wanted.
    """
    wanted = "step(tick, gains, tables, state, work, tau) -> int"
    py_func = getattr(step, "py_func", None)
    if py_func is None:
        raise DffsmError(
            f"{owner}.compiled().step is {type(step).__name__}, not a numba function: "
            f"decorate it with @numba.njit; the signature is {wanted}"
        )
    params = [
        p
        for p in inspect.signature(py_func).parameters.values()
        if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
    ]
    if len(params) != 6:
        got = f"{py_func.__name__}({', '.join(p.name for p in params)})"
        raise DffsmError(f"{owner}.compiled().step is {got}; the signature is {wanted}")


class TickBuilder:
    """Builds the :class:`Tick` of a measurement in Python, as the fused loop builds it.

    The same compiled model functions fill it (base elimination, ``C*``, the
    nominal rotations and Jacobian), so a compiled step sees the same numbers
    on either loop.

    Args:
        robot: The nominal :class:`~dffsm.model.robot.FreeFloatingRobot`.
        reference: The desired paths (:class:`~dffsm.paths.TaskReference`).
        period: Control period [s].
        needs: What the step needs (:data:`NEEDS`).
        npar: Entries of the controller's logged ``theta_hat`` (``tick.sizes.npar``).
    """

    def __init__(
        self, robot: Any, reference: Any, period: float, needs: tuple[str, ...], npar: int = 0
    ) -> None:
        """Allocate the arrays of one tick."""
        from ..model.jhat import support_table
        from ..model.kinematics import fk_tables

        self.robot, self.reference, self.h, self.needs = robot, reference, float(period), needs
        model = robot.model
        nq, nv, n, m, nb = robot.nq, robot.nv, robot.n, robot.m, robot.nb
        pe, nbod = len(robot.pos_rows), model.njoints - 1
        self.sizes = TickSizes(nq, nv, n, m, nb, nbod, m // pe, pe, int(npar))
        self.data = model.createData()
        self.fk = tuple(np.ascontiguousarray(a).ravel() for a in fk_tables(model))
        frames = [model.frames[i] for i in robot.frame_ids]
        self.ee_body = np.array([fr.parentJoint - 1 for fr in frames], dtype=np.int64)
        self.ee_offset = np.array([fr.placement.translation for fr in frames]).ravel()
        self.support = support_table(model, self.ee_body).ravel()
        T = np.zeros((nv, n))
        T[nb:] = np.eye(n)
        self.T, self.M, self.C, self.nu = T.ravel(), np.zeros(n * n), np.zeros(n * n), np.zeros(nv)
        self.A, self.L, self.CT = np.zeros(nb * nb), np.zeros(nb * nb), np.zeros(nv * n)
        self.R, self.P, self.pf = np.zeros(nbod * 9), np.zeros(nbod * 3), np.zeros(m // pe * 3)
        self.Jf, self.J, self.ref = np.zeros(m * nv), np.zeros(m * n), np.zeros(3 * m)

    def build(self, k: int, t: float, measurement: Any, delta_hat: np.ndarray) -> Tick:
        """The tick of one measurement.

        Args:
            k: Tick index.
            t: Time [s].
            measurement: The :class:`~dffsm.measurement.Measurement`.
            delta_hat: The observer's estimate (n) [N m].

        Returns:
            The tick.

        Raises:
            DffsmError: If the nominal base inertia is not positive definite.
        """
        import pinocchio as pin

        from ..model.elimination import base_elimination_into, reduced_coriolis_into
        from ..model.forward_kinematics import rotations_into, task_positions_into
        from ..model.jhat import frame_jacobian_into

        s, model, data, fk = self.sizes, self.robot.model, self.data, self.fk
        q = np.ascontiguousarray(measurement.q, dtype=float)
        v = np.ascontiguousarray(measurement.v, dtype=float)
        H = pin.crba(model, data, q)
        if not base_elimination_into(H, v[s.nb :], s.nb, s.n, self.T, self.M, self.nu, self.A,
                                     self.L):  # fmt: skip
            raise DffsmError(f"the base inertia is not positive definite at t={t:g} s")
        Cf = pin.computeCoriolisMatrix(model, data, q, self.nu)
        reduced_coriolis_into(Cf, self.T, self.CT, self.C, s.nv, s.n, s.nb)
        if "J" in self.needs:
            task_positions_into(q, fk[0], fk[1], fk[2], fk[3], fk[4], fk[5], self.ee_body,
                                self.ee_offset, 3, self.R, self.P, self.pf)  # fmt: skip
            frame_jacobian_into(self.pf, self.support, data.J, self.T,
                                (s.nv, s.n, s.nb, s.pe, s.nee), self.Jf, self.J)  # fmt: skip
        elif "R" in self.needs:
            rotations_into(q, fk[0], fk[1], fk[2], fk[3], fk[4], self.R)
        xd, xd_dot, xd_ddot = self.reference.evaluate(t)
        m = s.m
        self.ref[:m], self.ref[m : 2 * m], self.ref[2 * m :] = xd, xd_dot, xd_ddot
        x = np.ascontiguousarray(measurement.x, dtype=float)
        d_hat = np.ascontiguousarray(delta_hat, dtype=float)
        return Tick(k, float(t), self.h, q, v, x, self.ref, self.T, self.M, self.C, self.R,
                    np.asarray(data.J), self.J, d_hat, s)  # fmt: skip


class CompiledController(Controller):
    """A controller written once, as its compiled step: both loops run that step.

    Subclass it, set :attr:`robot`, :attr:`reference` and :attr:`h` in the
    constructor (``Class(robot, reference, period, **params)``) and define
    :meth:`compiled`; :meth:`reset` and :meth:`step` run the same numba
    function on the object loop (e.g. against the MuJoCo plant) that the
    fused loop compiles in. ``examples/task_pd_compiled.py`` is one.

    Args:
        robot: The nominal robot.
        reference: The desired paths.
        period: Control period [s].
    """

    def __init__(self, robot: Any, reference: Any, period: float) -> None:
        """Keep the robot, the paths and the period."""
        self.robot, self.reference, self.h = robot, reference, float(period)
        self._run: tuple[CompiledForm, TickBuilder, np.ndarray, np.ndarray] | None = None
        self._k = 0

    @abstractmethod
    def compiled(self) -> CompiledForm:
        """The compiled form: the step, its gains, tables, initial state and scratch.

        Returns:
            The form.
        """

    def reset(self, measurement: Any) -> None:
        """Start from :meth:`compiled`'s initial state."""
        form = self.compiled()
        check_step(type(self).__name__, form.step)
        builder = TickBuilder(self.robot, self.reference, self.h, form.needs, theta_width(form))
        self._run = (form, builder, form.state.copy(), np.zeros(max(form.work, 1)))
        self._tau = np.zeros(self.robot.n)
        self._k = 0
        obs = getattr(self, "observer", None)
        if obs is not None:
            obs.reset(measurement.v[self.robot.nb :])

    def step(self, t: float, measurement: Any) -> np.ndarray:
        """The compiled step on this measurement (see :class:`CompiledController`).

        Raises:
            DffsmError: If the step returns a nonzero status (its message from
                :attr:`CompiledForm.failures`).
        """
        if self._run is None:
            self.reset(measurement)
        assert self._run is not None  # for the type checker: reset() set it
        form, builder, state, work = self._run
        obs = getattr(self, "observer", None)
        d_hat = obs.estimate if obs is not None else np.zeros(self.robot.n)
        tick = builder.build(self._k, t, measurement, d_hat)
        try:
            status = form.step(tick, form.gains, form.tables, state, work, self._tau)
        except NumbaError as exc:
            raise DffsmError(
                f"the compiled step of {type(self).__name__} does not compile: "
                f"{compile_error_summary(exc)}"
            ) from exc
        if not isinstance(status, (int, np.integer)) or isinstance(status, bool):
            raise DffsmError(
                f"{type(self).__name__}'s compiled step returned {status!r}; it must return an "
                "int: 0, or a code of CompiledForm.failures"
            )
        if status != 0:
            why = form.failures.get(int(status), f"its compiled step returned {status}")
            raise DffsmError(f"{type(self).__name__}: {why} at t={t:g} s")
        self._k += 1
        self._last = (tick.v[self.robot.nb :].copy(), tick.M.reshape(self.robot.n, -1).copy(),
                      tick.C.reshape(self.robot.n, -1).copy())  # fmt: skip
        return self._tau.copy()

    def applied(self, tau: np.ndarray) -> None:
        """Advance the observer, if the controller keeps one as ``self.observer``."""
        obs = getattr(self, "observer", None)
        if obs is not None and getattr(self, "_last", None) is not None:
            obs.advance(*self._last, tau, self.h)

    @property
    def theta_hat(self) -> np.ndarray | None:
        """The state's ``theta_hat`` slice, if the form logs one (``CompiledForm.outputs``)."""
        form, state = (self._run[0], self._run[2]) if self._run is not None else (None, None)
        if form is None or state is None:
            form = self.compiled()
            state = form.state
        if "theta_hat" not in form.outputs:
            return None
        return np.array(state[form.outputs["theta_hat"]])

    @property
    def delta_hat(self) -> np.ndarray | None:
        """The estimate of the observer the controller keeps as ``self.observer``, if any."""
        obs = getattr(self, "observer", None)
        return None if obs is None else obs.estimate

    def set_compiled_state(self, state: np.ndarray) -> None:
        """Take back the state after a fused run (see :meth:`Controller.set_compiled_state`)."""
        if self._run is not None:
            self._run[2][:] = state


def theta_width(form: CompiledForm | None) -> int:
    """Entries of a form's logged ``theta_hat`` (0 if it logs none).

    Args:
        form: The form.

    Returns:
        The width.
    """
    if form is None or "theta_hat" not in form.outputs:
        return 0
    return len(range(*form.outputs["theta_hat"].indices(form.state.size)))


def compile_error_summary(exc: BaseException) -> str:
    """The gist of a numba compile error: its first lines, without numba's help text.

    Args:
        exc: The error.

    Returns:
        One or a few lines.
    """
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    keep = [ln for ln in lines if not ln.startswith(("During:", "File ", "^", "<source"))]
    return " ".join(keep[:3])[:400]
