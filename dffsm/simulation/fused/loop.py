"""The fused loop's Python side: the buffer from the objects, the kernels' entry points, the run.

:class:`FusedLoop` lays the buffer out from the objects' state (their
compiled forms), runs the ticks and gives the state back.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
import pinocchio as pin

from ...control.controllers.base import Controller
from ...control.forms import FormLayout, check_step, compile_error_summary
from ...control.observers.base import Observer
from ...exceptions import DffsmError, InvalidParameterError, ShapeError, UnsupportedRunError
from ...measurement import Measurement
from ...model.jhat import support_table
from ...model.kinematics import fk_tables
from ...paths import TaskReference
from ..engines.base import PlantBase, speed_problem
from ..engines.pinocchio import Plant
from ..monitor import definiteness, positive_definite, stopped_by
from . import compose
from . import kernels as k
from . import layout as f
from .coverage import (
    array_kind,
    check_table,
    entry_point,
    shape_sizes,
    unsupported,
)

__all__ = ["FusedLoop", "fused_loop"]

#: The status :meth:`FusedLoop.run` returns when a step raised or the run was interrupted
#: (not a kernel's code: those are >= 0).
RAISED = -1

#: The log's fields, in column order.
_LOG_FIELDS = ("q", "v", "tau", "x", "x_des", "delta", "delta_hat", "theta_hat", "a_start",
               "momentum")  # fmt: skip


def fused_loop(
    plant: PlantBase,
    controller: Controller,
    reference: TaskReference,
    steps: int,
    period: float,
    log_every: int = 1,
    episode: Any = None,
) -> FusedLoop:
    """The fused loop of a run from t = 0, ready to :meth:`~FusedLoop.run`.

    Builds the buffers (the reference tabulated at the ticks), loads the
    kernels, takes the first reading and resets the controller on it, as
    :func:`dffsm.simulation.simulate` runs it.

    Args:
        plant: The plant at its initial state, its disturbance tabulated for the run.
        controller: The controller.
        reference: The desired paths.
        steps: Number of control ticks (of the first chunk: see :meth:`FusedLoop.rewind`).
        period: Control period [s].
        log_every: Log every this many ticks.
        episode: A capture's :class:`~dffsm.simulation.capture.CaptureEpisode`: the
            loop is then :class:`~dffsm.simulation.fused.capture_loop.CaptureFusedLoop`.

    Returns:
        The loop.

    Raises:
        UnsupportedRunError: If the fused loop does not cover the run
            (``err.reason`` says why).
    """
    reason = unsupported(plant, controller)  # before tabulating the reference: that costs
    if reason is not None:
        raise UnsupportedRunError(reason)
    if getattr(plant, "fused_capture", False) != (episode is not None):
        raise UnsupportedRunError("a capture plant runs with its episode, and only it")
    if episode is not None:
        from .capture_loop import CaptureFusedLoop  # the reference's rows are written per tick

        ref = np.zeros((steps, 3 * controller.robot.m))
        loop: FusedLoop = CaptureFusedLoop(plant, controller, ref, steps, period,
                                           log_every=log_every, episode=episode)  # fmt: skip
    else:
        ref = np.hstack(reference.evaluate_many(np.arange(steps) * period))
        loop = FusedLoop(plant, controller, ref, steps, period, log_every=log_every)
    loop.warm_up()
    controller.reset(loop.measure_first())
    loop.load_controller()
    return loop


def _log_columns(sizes: dict[str, int]) -> tuple[dict[str, int], dict[str, int]]:
    """Each log field's first column and width."""
    nq, nv, n, m, nb, npar = (sizes[key] for key in ("nq", "nv", "n", "m", "nb", "np"))
    widths = dict(zip(_LOG_FIELDS, (nq, nv, n, m, m, n, n, npar, nv, nb), strict=True))
    cols, off = {}, 0
    for name in _LOG_FIELDS:
        cols[name] = off
        off += widths[name]
    return cols, widths


class FusedLoop:
    """The fused closed loop for one plant and controller (see :mod:`dffsm.simulation.fused`).

    Args:
        plant: The Pinocchio plant, already reset to the initial state and
            with its disturbance tabulated for the run.
        controller: A controller with a compiled form, already reset on the first
            measurement.
        ref: ``[x_d, x_d_dot, x_d_ddot]`` at every tick (steps x 3m) [m, m/s, m/s^2].
        steps: Number of control ticks (its tables hold; :meth:`rewind` refills
            them for the next chunk of a longer run).
        period: Control period [s].
        log_every: The log keeps ticks 0, ``log_every``, ``2 log_every``, ...

    Raises:
        UnsupportedRunError: If :func:`unsupported` names a reason, or the
            disturbance table does not cover the run from t = 0.
        ShapeError: If ``ref`` is not (steps x 3m).
        InvalidParameterError: If ``steps`` or ``log_every`` < 1.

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
        *,
        log_every: int = 1,
    ) -> None:
        """Lay out the buffers from the objects' current state."""
        reason = unsupported(plant, controller)
        if reason is not None:
            raise UnsupportedRunError(reason)
        if not isinstance(plant, Plant) and not getattr(plant, "fused_capture", False):
            raise UnsupportedRunError("the plant is not the Pinocchio plant")
        if steps < 1:
            raise InvalidParameterError("steps", steps, "a run needs at least one tick")
        if log_every < 1:
            raise InvalidParameterError("log_every", log_every, "must be at least 1")
        #: Ticks per log row, and the rows each log field's block holds.
        self.log_every = int(log_every)
        self.log_rows = -(-(steps - 1) // self.log_every) + 1
        check_table(plant, steps, period)
        self.plant, self.controller = plant, controller
        robot = controller.robot
        obs = getattr(controller, "observer", None)
        #: The controller's observer, if it has one.
        self.observer: Observer | None = obs if isinstance(obs, Observer) else None
        form = controller.compiled()
        oform = self.observer.compiled() if self.observer is not None else None
        if form is None or (self.observer is not None and oform is None):
            raise UnsupportedRunError("a compiled form went missing")  # unsupported() said yes
        #: The controller's and the observer's forms, laid out.
        self.layouts = (
            _laid_out(type(controller).__name__, form),
            None if oform is None else _laid_out(type(self.observer).__name__, oform),
        )
        #: The nominal model and the loop's own Pinocchio data for it.
        self.nominal = (robot.model, robot.model.createData())
        self.steps, self.h = steps, float(period)
        #: What stopped the run when a step raised (``(quantity, detail)``), else None.
        self.stopped: tuple[str, str] | None = None
        theta = self.layouts[0].leaf("state", form.outputs.get("theta_hat", ""))
        sizes = shape_sizes(plant, robot, 0 if theta is None else theta.size)
        #: The shape code every kernel call passes.
        self.shape = f.shape_code(sizes)
        #: The control kernel composed for the controller's and the observer's forms.
        self._control_kernel = compose.control_kernel(*self.layouts)
        if ref.shape != (steps, 3 * robot.m):
            raise ShapeError("ref", (steps, 3 * robot.m), ref.shape)
        self.cols, self.cols_width = _log_columns(sizes)
        self.F, self.I, self._where = self._buffers(plant, robot, ref, sizes).build()
        self._entries: dict[str, Callable[..., Any]] = {}
        #: How long the last kernel lookup took [s] (a compile, the first time a shape runs).
        self.kernels_s = 0.0
        self._kinds: tuple[Any, ...] = ()

    def _buffers(
        self,
        plant: Any,
        robot: Any,
        ref: np.ndarray,
        sizes: dict[str, int],
    ) -> f.Buffers:
        """The regions of the buffer, filled from the plant, the robot and the forms."""
        nq, nv, n, m, nb, nbod, nee = (sizes[key] for key in ("nq", "nv", "n", "m", "nb",
                                                                "nbod", "nee"))  # fmt: skip
        steps = self.steps
        sq, sv, sx = plant.noise
        width = (nv if sq > 0 else 0) + (nv if sv > 0 else 0) + (m if sx > 0 else 0)
        true_tables = plant.ee_tables
        if true_tables is None:  # unsupported() has said so already; this narrows the type
            raise UnsupportedRunError("the plant has no compiled end-effector tables")
        kind_t, parent_t, iq_t, place_t, axis_t, offset_t, ee_body, ee_offset, _, ee_rot, _ = (
            true_tables
        )
        kind_n, parent_n, iq_n, place_n, axis_n, offset_n = fk_tables(robot.model)
        same_joints = all(
            np.array_equal(a, b)
            for a, b in zip((kind_n, parent_n, iq_n, place_n, axis_n),
                            (kind_t, parent_t, iq_t, place_t, axis_t), strict=True)
        )  # fmt: skip
        c, o = self.layouts
        theta = c.leaf("state", c.form.outputs.get("theta_hat", ""))
        dhat = None if o is None else o.leaf("state", o.form.outputs.get("delta_hat", ""))
        scalars = {
            f.SUB: plant.substeps,
            f.OBSERVER: int(o is not None),
            f.SATURATE: int(plant.torque_limit is not None),
            f.EXACT_QV: int(sq == 0 and sv == 0),
            f.NOISE_W: width,
            f.HAS_DIST: int(plant.disturbance_table is not None),
            f.STEPS: steps,
            # exact joint readings and the same joint frames: the controller's body
            # rotations are the ones the reading of x has just computed
            f.SHARED_R: int(sq == 0 and same_joints),
            f.THETA_OFF: 0 if theta is None else theta.offset,
            f.DHAT_OFF: 0 if dhat is None else dhat.offset,
            f.LOG_EVERY: self.log_every,
            f.LOG_ROWS: self.log_rows,
            f.TICK0: 0,
            **{getattr(f, "L" + key): col for key, col in self._log_scalars().items()},
        }
        limit = 0.0 if plant.torque_limit is None else plant.torque_limit
        b = f.Buffers(scalars)
        tabulated = plant.disturbance_table
        dist = tabulated[0] if tabulated is not None else np.zeros((1, n))
        b.floats = {
            "q": plant.q, "v": plant.v, "qm": np.zeros(nq), "vm": np.zeros(nv), "xm": np.zeros(m),
            "qs": np.zeros(nq), "vs": np.zeros(nv), "fs": np.zeros(nv), "nu": np.zeros(nv),
            "T": np.vstack([np.zeros((nb, n)), np.eye(n)]), "Mr": np.zeros(n * n),
            "Cr": np.zeros(n * n), "tau": np.zeros(n), "d_zero": np.zeros(n),
            "acc": np.zeros(4 * nv), "chart": np.zeros(4 * nv), "xi": np.zeros(nv),
            # the torque limit is per joint: loop = [h, dt, limit_1 .. limit_n]
            "loop": np.concatenate([[self.h, self.h / plant.substeps],
                                    np.broadcast_to(limit, n)]),
            "sigma": np.array([sq, sv, sx]),
            "place_nom": place_n, "axis_nom": axis_n, "offset_nom": offset_n,
            "ee_offset_nom": np.array(
                [robot.model.frames[i].placement.translation for i in robot.frame_ids]
            ),
            "place_true": place_t, "axis_true": axis_t, "offset_true": offset_t,
            "ee_offset": ee_offset,
            "mass_true": np.array([plant.model.inertias[i].mass for i in range(1, nbod + 1)]),
            "com_true": np.array([plant.model.inertias[i].lever for i in range(1, nbod + 1)]),
            "inertia_true": np.array(
                [plant.model.inertias[i].inertia for i in range(1, nbod + 1)]
            ),
            "mom": np.zeros(nb), "om_t": np.zeros(nbod * 3), "vo_t": np.zeros(nbod * 3),
            "R": np.zeros(nbod * 9), "P": np.zeros(nbod * 3), "xt": np.zeros(m),
            "CT": np.zeros(nv * n), "A": np.zeros(nb * nb), "Lb": np.zeros(nb * nb),
            "Jf": np.zeros(m * nv), "J": np.zeros(m * n), "pf": np.zeros(nee * 3),
            **_form_regions("c", c), **_form_regions("o", o),
            "ref": ref, "dist": dist,
            # the draws of every tick, in the order PlantBase.measure makes them
            "noise": plant.rng.standard_normal((steps, width)) if width else np.zeros(steps),
            "log": np.zeros(self.log_rows * sum(self.cols_width.values())),
            "ee_rot_true": ee_rot, "pft": np.zeros(nee * 3), "e": np.zeros(m),
            "so3": np.zeros(27), "xd": np.zeros(m),
        }  # fmt: skip
        b.ints = {
            "kind_nom": kind_n, "parent_nom": parent_n, "iq_nom": iq_n,
            "kind_true": kind_t, "parent_true": parent_t, "iq_true": iq_t,
            "ee_body": ee_body, "support": support_table(robot.model, ee_body),
            "c_tables": _tables(c), "o_tables": _tables(o),
        }  # fmt: skip
        return b

    def _log_scalars(self) -> dict[str, int]:
        """The log columns by the int part's scalar names (``Q`` for ``LQ``, ...)."""
        c = self.cols
        return {"Q": c["q"], "V": c["v"], "TAU": c["tau"], "X": c["x"], "XD": c["x_des"],
                "DELTA": c["delta"], "DHAT": c["delta_hat"], "THETA": c["theta_hat"],
                "ASTART": c["a_start"], "MOM": c["momentum"]}  # fmt: skip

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
        """Copy the controller's and observer's forms (after their ``reset``) into the buffer.

        Raises:
            DffsmError: If a form's step or layout changed since the loop was laid out.
        """
        owners = (self.controller, self.observer)
        for owner, old, prefix in zip(owners, self.layouts, ("c", "o"), strict=True):
            if owner is None or old is None:
                continue
            new_form = owner.compiled()
            new = None if new_form is None else _laid_out(type(owner).__name__, new_form)
            if new is None or new.form.step is not old.form.step or not new.same_as(old):
                raise DffsmError(
                    f"{type(owner).__name__}.compiled() changed its step or layout after "
                    "reset(); a run needs the same layout throughout"
                )
            for part, region in (("gains", "gains"), ("state", "state")):
                buf = new.buffer(part)
                self.view(f"{prefix}_{region}")[: buf.size] = buf
            tables = new.buffer("tables")
            self.region_int(f"{prefix}_tables")[: tables.size] = tables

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
        kinds = tuple(array_kind(x) for x in (H, C, nd.J, a))
        if self._entries and kinds == self._kinds:
            return
        calls: list[tuple[str, Any, tuple[Any, ...]]] = [
            ("measure_kernel", k.measure_kernel, (F, I, 0, shape)),
            ("model_kernel", k.model_kernel, (F, H, shape)),
            ("control", self._control_kernel, (F, C, nd.J, shape)),
            *(
                (f"stage_kernel_{i}", k.stage_kernel, (F, a, f.stage_code(shape, i)))
                for i in range(3)
            ),
            ("finish_kernel", k.finish_kernel, (F, a, shape)),
        ]
        try:
            self._entries = {name: entry_point(kernel, args) for name, kernel, args in calls}
        except numba.core.errors.NumbaError as exc:
            # the built-in kernels compile; what does not is a compiled step of one's own
            names = [type(o).__name__ for o in (self.controller, self.observer) if o is not None]
            raise DffsmError(
                f"the compiled step of {' or '.join(names)} does not compile: "
                f"{compile_error_summary(exc)}"
            ) from exc
        self._kinds = kinds
        self.kernels_s = time.perf_counter() - start

    def problem(self, status: int, done: int) -> tuple[str, str] | None:
        """The status of :meth:`run` as the object loop reports it.

        Args:
            status: Status code.
            done: Ticks completed.

        Returns:
            ``(quantity, detail)`` for a blow-up or a lost positive definiteness
            (of ``H_bb``, or of ``M*`` where a compiled step failed on it), or None.

        Raises:
            DffsmError: For another failure of a compiled step (the object loop
                raises the same).
        """
        t = done * self.h
        form, oform = (None if lay is None else lay.form for lay in self.layouts)
        if status == k.OK:
            return None
        if status == RAISED and self.stopped is not None:
            return self.stopped
        if status == k.TAU_NOT_FINITE:
            return ("tau", "is not finite")
        if status == k.V_BAD:
            robot = self.controller.robot
            detail = speed_problem(self.view("v"), robot.velocity_names, robot.velocity_units)
            return ("v", detail or "is not finite")
        nb, n = self.controller.robot.nb, self.controller.robot.n
        if status == k.BASE_NOT_PD:
            base_block = self.view("A").reshape(nb, nb)
            return definiteness(base_block, "the base inertia H_bb", "kg, kg m^2")
        if status == k.PAST_END:
            raise DffsmError(f"the fused loop's tick counter ran past its {self.steps} ticks")
        for base, owner, which in (
            (k.OBSERVER_FAILED, oform, self.observer),
            (k.CONTROLLER_FAILED, form, self.controller),
        ):
            if owner is not None and base < status < base + 1000:
                reduced = self.view("Mr").reshape(n, n)
                if not positive_definite(reduced):  # what the step's Cholesky failed on
                    return definiteness(reduced, "M*", "kg m^2")
                code = status - base
                beyond = " (or a code beyond 1..999)" if code == 999 else ""
                why = owner.failures.get(code, f"its compiled step returned {code}{beyond}")
                raise DffsmError(f"{type(which).__name__}: {why} at t={t:g} s")
        raise DffsmError(f"the fused loop stopped with unknown status {status} at t={t:g} s")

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

    @property
    def counters(self) -> tuple[int, int]:
        """The tick and substep counters the kernels advance."""
        return int(self.I[f.TICK]), int(self.I[f.SUBSTEP])

    def region(self, F: np.ndarray, name: str) -> np.ndarray:
        """A float region of a buffer laid out like ``self.F`` (e.g. a copy), as a view.

        Args:
            F: ``self.F`` or a copy of it.
            name: Region name (see :data:`~dffsm.simulation.fused.layout.FLOAT_REGIONS`).

        Returns:
            The 1-D view.
        """
        return F[self._where[name]]

    def region_int(self, name: str) -> np.ndarray:
        """An int region of the buffer (a view), e.g. ``"c_tables"``.

        Args:
            name: Region name (see :data:`~dffsm.simulation.fused.layout.INT_REGIONS`).

        Returns:
            The 1-D int64 view.
        """
        r = f.INT_REGIONS.index(name)
        o, size = self.I[f.INT_BASE + 2 * r], self.I[f.INT_BASE + 2 * r + 1]
        return self.I[o : o + size]

    def set_counters(self, F: np.ndarray, tick: int, substep: int) -> None:
        """Set the tick and substep counters of a buffer laid out like ``self.F``.

        Args:
            F: ``self.F`` or a copy of it.
            tick: Tick counter.
            substep: Substep counter (over the run).
        """
        ints = self.int_part(F)
        ints[f.TICK], ints[f.SUBSTEP] = tick, substep

    def without_observer(self, F: np.ndarray) -> None:
        """Switch the observer's estimate off in a copy of the buffer (to time its share).

        The composed kernel still runs the observer's step; its estimate is no
        longer what the controller reads.

        Args:
            F: A copy of ``self.F``.
        """
        self.int_part(F)[f.OBSERVER] = 0

    def view(self, name: str) -> np.ndarray:
        """A float region of the buffer (a view), e.g. ``"q"``, ``"c_state"``.

        Args:
            name: Region name (see :data:`~dffsm.simulation.fused.layout.FLOAT_REGIONS`).

        Returns:
            The 1-D view.
        """
        return self.F[self._where[name]]

    def run(
        self, progress: Callable[[int], None] | None = None, ticks: int | None = None
    ) -> tuple[int, int]:
        """Run from tick 0 to the end, a failure or ``ticks``, then write the state back.

        A loop runs once: its tables start at t = 0, until :meth:`rewind` refills them.

        Args:
            progress: Called with the tick index now and then, or None.
            ticks: Run this many ticks (at most ``steps``; default all).

        Returns:
            ``(done, status)``: ticks completed and the status code (``OK``
            when the run went through).

        Raises:
            DffsmError: If this loop has run already.
        """
        plant = self.plant
        F, I = self.F, self.I  # noqa: E741
        if I[f.TICK] != 0 or I[f.SUBSTEP] != 0:
            # the tables start at t = 0 (see check_table): a second run would replay them
            raise DffsmError(
                f"this fused loop has run (to tick {I[f.TICK]} of {self.steps}); "
                "build a new one for another run (or rewind() it to the next chunk)"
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
        code_0, code_1, code_2 = (f.stage_code(self.shape, i) for i in range(3))
        sub, shape = int(I[f.SUB]), self.shape
        # the joint Jacobians computeCoriolisMatrix leaves in data, as a view
        Jw = nd.J
        every = max(self.steps // 100, 1)
        status = k.OK
        done = 0
        try:
            for tick in range(self.steps if ticks is None else min(ticks, self.steps)):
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
                done = tick + 1
                if status:
                    break
                if progress is not None and tick % every == 0:
                    progress(tick)
        except IndexError as exc:  # only with DFFSM_BOUNDSCHECK=1: a step ran past a field
            self._write_back(done)
            names = " or ".join(type(o).__name__ for o in (self.controller, self.observer) if o)
            raise DffsmError(
                f"the compiled step of {names} indexed past an array at t={done * self.h:g} s: "
                f"{exc} (a field of its form declared too small?)"
            ) from exc
        except BaseException as exc:  # noqa: BLE001 - exits too: reported as the run's end
            # a compiled step that raised (a plug-in's), or Ctrl-C between two kernel calls:
            # the ticks before this one are whole
            return self._raised(done, exc, "the compiled step")
        self._write_back(done)
        return done, status

    def _raised(self, done: int, exc: BaseException, where: str) -> tuple[int, int]:
        """The objects left as the last whole tick left them, and what stopped the run kept.

        Args:
            done: Ticks completed.
            exc: What was raised.
            where: What raised it, before the forms' names (``"the compiled step"``).

        Returns:
            ``(done, RAISED)``.
        """
        self._write_back(done)
        names = " or ".join(type(o).__name__ for o in (self.controller, self.observer) if o)
        self.stopped = stopped_by(f"{where} of {names}", exc)
        return done, RAISED

    def _write_back(self, done: int) -> None:
        """Leave the objects in the state the run ended in."""
        plant = self.plant
        plant.t = plant.t + done * self.h
        plant.q = self.view("q").copy()
        plant.v = self.view("v").copy()
        c, o = self.layouts
        self.controller.set_compiled_state(_state_of(c, self.view("c_state")))
        if self.observer is not None and o is not None:
            self.observer.set_compiled_state(_state_of(o, self.view("o_state")))

    def columns(self, done: int) -> dict[str, Any]:
        """The log's rows of the first ``done`` ticks, as views of the buffer (no copies).

        Args:
            done: Ticks completed (since the last :meth:`rewind`).

        Returns:
            Arrays keyed like :class:`dffsm.results.Result`'s fields (and
            ``a_start``): ticks ``0, log_every, ...`` below ``done``.
        """
        log, rows = self.view("log"), self.log_rows
        kept = (done - 1) // self.log_every + 1 if done > 0 else 0
        out: dict[str, Any] = {}
        for name, start in self.cols.items():
            width = self.cols_width[name]
            block = log[rows * start : rows * (start + width)]
            out[name] = block.reshape(rows, width)[:kept]
        return out

    def rewind(self, ref: np.ndarray, dist: np.ndarray | None, tick0: int) -> None:
        """Refill the tables for the next chunk of a long run, from the run's tick ``tick0``.

        The state goes on from where :meth:`run` left it; the counters start
        again at 0 (the controller sees the run's own tick and time), and the
        first reading uses the chunk's first noise row (drawn here, in order).

        Args:
            ref: ``[x_d, x_d_dot, x_d_ddot]`` of the chunk's ticks (at most ``steps`` rows).
            dist: The disturbance at the chunk's RK4 stage times, or None.
            tick0: The run's tick at the chunk's start (a multiple of ``log_every``).

        Raises:
            ShapeError: If ``ref`` or ``dist`` do not fit the tables.
        """
        if tick0 % self.log_every:
            raise InvalidParameterError("tick0", tick0, f"must be a multiple of {self.log_every}")
        rows = len(ref)
        table = self.view("ref")
        if ref.shape[1:] != (table.size // self.steps,) or rows > self.steps:
            raise ShapeError("ref", (self.steps, table.size // self.steps), ref.shape)
        table[: ref.size] = ref.ravel()
        if dist is not None:
            self.view("dist")[: dist.size] = dist.ravel()
        width = int(self.I[f.NOISE_W])
        if width:
            draws = self.plant.rng.standard_normal((rows, width))
            self.view("noise")[: rows * width] = draws.ravel()
        self.set_counters(self.F, 0, 0)
        self.I[f.TICK0] = tick0
        self._entries["measure_kernel"](self.F, self.I, 0, self.shape)


def _laid_out(owner: str, form: Any) -> FormLayout:
    """A form, checked and laid out (a bad declaration refused before the first tick)."""
    check_step(owner, form.step, form)
    return FormLayout(owner, form)


def _form_regions(prefix: str, layout: FormLayout | None) -> dict[str, np.ndarray]:
    """A form's float regions: its gains, its state and its scratch."""
    if layout is None:
        return {f"{prefix}_{part}": np.zeros(1) for part in ("gains", "state", "work")}
    return {f"{prefix}_{part}": layout.buffer(part) for part in ("gains", "state", "work")}


def _tables(layout: FormLayout | None) -> np.ndarray:
    return np.zeros(1, dtype=np.int64) if layout is None else layout.buffer("tables")


def _state_of(layout: FormLayout, region: np.ndarray) -> Any:
    """A copy of a form's state, as its named tuple, from the loop's buffer."""
    return layout.part_views("state", np.array(region))
