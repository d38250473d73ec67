"""What every plant engine shares: the true robot, its disturbance, saturation and sensors.

An engine is one module and one line of :data:`dffsm.registry.ENGINES`: a
subclass of :class:`PlantBase` that implements ``_setup``, ``reset``, ``accel``,
``step``, ``task_positions`` and ``momentum``. The controller only ever sees
:meth:`PlantBase.measure`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np
import pinocchio as pin

from ...disturbances import Disturbance
from ...exceptions import InvalidParameterError
from ...measurement import Measurement
from ...model.robot import FreeFloatingRobot

__all__ = ["MAX_SPEED", "PlantBase", "speed_problem"]

#: A plant velocity beyond this is a blow-up, not a motion [rad/s, m/s]; both
#: loops stop the run there.
MAX_SPEED = 1e3


def speed_problem(
    v: np.ndarray, names: Sequence[str] = (), units: Sequence[str] = ()
) -> str | None:
    """Why a plant velocity counts as a blow-up, or None if it does not.

    Args:
        v: Velocity (nv) [m/s, rad/s].
        names: What each entry is (:attr:`FreeFloatingRobot.velocity_names`), to
            name the worst.
        units: Their units (:attr:`FreeFloatingRobot.velocity_units`).

    Returns:
        ``"is not finite ..."``, ``"exceeds ..."`` (naming the largest entry) or None.
    """
    if float(np.dot(v, v)) <= MAX_SPEED**2:  # also False for NaN
        return None
    size = np.abs(v)
    bad = np.flatnonzero(~np.isfinite(size))
    i = int(bad[0]) if bad.size else int(np.argmax(size))
    which = names[i] if i < len(names) else f"entry {i}"
    if bad.size:
        return f"is not finite (first: {which})"
    unit = f" {units[i]}" if i < len(units) else ""
    return f"exceeds {MAX_SPEED:g} in norm (largest: {which}, {v[i]:.4g}{unit})"


class PlantBase:
    """What every plant shares: the true robot, its disturbance, saturation and sensors.

    A plant offers ``q``, ``v`` and ``t`` (Pinocchio conventions: base rates in
    the base frame), ``reset``, ``step(tau, h)``, ``task_positions``,
    ``momentum`` and ``tabulate_disturbance``; the controller only ever sees
    :meth:`measure`.

    Args:
        robot: The *true* robot (typically a perturbed copy of the nominal one).
        disturbance: Joint torque disturbance ``d(t)``, or None.
        substeps: RK4 steps per control period.
        torque_limit: Symmetric saturation of the commanded torques [N m]: one number, one
            per joint (``inf``: that joint unlimited), or None.
        noise_q: Std of the joint-angle measurement noise [rad].
        noise_v: Std of the joint-rate and base-twist measurement noise [rad/s, m/s].
        noise_x: Std of the end-effector position noise [m].
        seed: Seed of the measurement noise.
    """

    #: The scenario table of the engine's own parameters (``""``: it has none); its keys
    #: are passed to the constructor as keywords, after the plant's settings.
    params_table: ClassVar[str] = ""
    #: The dataclass of those parameters (None: none).
    Params: ClassVar[type | None] = None

    q: np.ndarray
    v: np.ndarray
    t: float

    def __init__(
        self,
        robot: FreeFloatingRobot,
        disturbance: Disturbance | None = None,
        *,
        substeps: int = 1,
        torque_limit: float | np.ndarray | None = None,
        noise_q: float = 0.0,
        noise_v: float = 0.0,
        noise_x: float = 0.0,
        seed: int = 0,
    ) -> None:
        """Refuse ``substeps < 1``, seed the noise generator, then run the engine's ``_setup``."""
        if substeps < 1:
            raise InvalidParameterError("substeps", substeps, "must be at least 1")
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.disturbance = disturbance
        self.substeps = int(substeps)
        self.torque_limit = torque_limit
        self.noise = (float(noise_q), float(noise_v), float(noise_x))
        self.rng = np.random.default_rng(seed)
        self.nb, self.n = robot.nb, robot.n
        self._table: np.ndarray | None = None
        self._table_dt = 0.0
        self._setup()

    def _setup(self) -> None:
        """Engine-specific set-up, once the settings are kept (the state, at rest)."""
        raise NotImplementedError

    def saturate(self, tau: np.ndarray) -> np.ndarray:
        """Clip each torque to ``+-torque_limit``; without a limit, ``tau`` itself, not a copy.

        Args:
            tau: Commanded torques (n) [N m].

        Returns:
            Applied torques [N m].
        """
        if self.torque_limit is None:
            return tau
        return np.clip(tau, -self.torque_limit, self.torque_limit)

    def reset(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> None:
        """Set the state (Pinocchio conventions) and the time [s]."""
        raise NotImplementedError

    def step(self, tau: np.ndarray, h: float) -> np.ndarray:
        """Advance one control period; return the acceleration at its start (nv)."""
        raise NotImplementedError

    def tabulate_disturbance(self, h: float, steps: int) -> None:
        """Evaluate the disturbance at every RK4 stage time of a run in advance.

        The stage times of substep ``j`` are ``(2j + {0, 1, 2}) dt / 2``; a run
        knows them all, and one vectorised evaluation replaces four per substep.
        Row ``i`` of the table is ``d(i dt / 2)`` (n) [N m].

        Args:
            h: Control period [s].
            steps: Number of control periods.
        """
        self._table = self.disturbance_rows(h, 0, steps)
        self._table_dt = h / self.substeps

    def disturbance_rows(self, h: float, first: int, steps: int) -> np.ndarray | None:
        """The disturbance at the RK4 stage times of ``steps`` periods from period ``first``.

        Row ``i`` is ``d((2 first substeps + i) dt / 2)``: the rows of
        :meth:`tabulate_disturbance`'s table from ``2 first substeps`` on, the
        same numbers (a long run's fused loop tabulates it a chunk at a time).

        Args:
            h: Control period [s].
            first: First period.
            steps: Number of periods.

        Returns:
            The rows (2 steps substeps + 1, n) [N m], or None without a disturbance.
        """
        if self.disturbance is None:
            return None
        sub = self.substeps
        # 0.5 * dt as tabulate_disturbance always had it: the same numbers, bit for bit
        dt = h / sub
        times = np.arange(2 * first * sub, 2 * (first + steps) * sub + 1) * (0.5 * dt)
        return np.asarray(self.disturbance.evaluate_many(times))

    @property
    def disturbance_table(self) -> tuple[np.ndarray, float] | None:
        """The table of :meth:`tabulate_disturbance` and its time step [N m, s], or None."""
        return None if self._table is None else (self._table, self._table_dt)

    def table_covers(self, dt: float, j: int, substeps: int) -> bool:
        """Whether the disturbance table holds every stage time of ``substeps`` steps from ``j``.

        Args:
            dt: RK4 step [s].
            j: First step, counted from t = 0.
            substeps: Number of steps.

        Returns:
            True if the table was made for ``dt`` and is long enough.
        """
        table = self._table
        return (
            table is not None
            and abs(self._table_dt - dt) <= 1e-12 * dt
            and 2 * (j + substeps) < len(table)
        )

    def _table_start(self, dt: float) -> int | None:
        """The table step the clock is on, if the table covers this period from there.

        The clock counts as on the grid within 1e-6 of a step, and each plant
        sets it back to ``j dt`` after a tabulated period, so a long run never
        drifts off the table (as ``t += dt`` summed up would).

        Args:
            dt: RK4 step [s].

        Returns:
            ``j`` with ``t = j dt``, or None (the disturbance is then evaluated).
        """
        if self._table is None:
            return None
        j = int(round(self.t / dt))
        if self.table_covers(dt, j, self.substeps) and abs(j * dt - self.t) <= 1e-6 * dt:
            return j
        return None

    def task_positions(self) -> np.ndarray:
        """True task coordinates at the current state (m) [m, rad]."""
        raise NotImplementedError

    def momentum(self) -> np.ndarray:
        """World-frame centroidal momentum at the current state (nb), constant over a run.

        Returns:
            Linear [kg m/s] then angular momentum about the system CoM
            [kg m^2/s], world axes; planar ``(p_x, p_y, L_z)`` (docs/math.md 10.1).
        """
        raise NotImplementedError

    def measure(self) -> Measurement:
        """Sensor readings at the current state, with the configured noise.

        Returns:
            The measurement.
        """
        q, v, x = self.q, self.v, self.task_positions()
        sq, sv, sx = self.noise
        if sq > 0:
            q = pin.integrate(self.model, q, sq * self.rng.standard_normal(self.robot.nv))
        else:
            q = q.copy()
        if sv > 0:
            v = v + sv * self.rng.standard_normal(v.shape)
        else:
            v = v.copy()
        if sx > 0:
            x = x + sx * self.rng.standard_normal(x.shape)
        return Measurement(t=self.t, q=q, v=v, x=x)
