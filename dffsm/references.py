"""Desired paths and joint disturbances, as functions of time.

A path gives one end effector's desired position, velocity and acceleration;
a disturbance gives the joint torque disturbance ``d(t)`` added in the plant.
All are frozen dataclasses, evaluated in closed form at any time (the plant
evaluates disturbances at RK4 stage times, not only at control ticks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .exceptions import InvalidParameterError

__all__ = [
    "MAX_COMPONENTS",
    "MAX_LENGTH",
    "MAX_RATE",
    "MAX_TIME",
    "MAX_TORQUE",
    "MIN_DURATION",
    "BandLimitedDisturbance",
    "CirclePath",
    "ConstantDisturbance",
    "ConstantPath",
    "Disturbance",
    "LinePath",
    "MinimumJerkPath",
    "Path",
    "SinusoidPath",
    "SinusoidalDisturbance",
    "TaskReference",
]


class Path:
    """A desired end-effector path ``x_d(t)``."""

    dim: int

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position [m], velocity [m/s] and acceleration [m/s^2] at time ``t`` [s].

        Args:
            t: Time [s].

        Returns:
            ``(x, x_dot, x_ddot)``, each of length :attr:`dim`.
        """
        raise NotImplementedError

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`evaluate` at many times at once.

        Args:
            t: Times (N) [s].

        Returns:
            ``(x, x_dot, x_ddot)``, each (N, :attr:`dim`).
        """
        rows = [self.evaluate(float(tk)) for tk in t]
        return tuple(np.array([r[i] for r in rows]).reshape(len(t), self.dim) for i in range(3))  # type: ignore[return-value]


def _vec(values: tuple[float, ...]) -> np.ndarray:
    return np.asarray(values, dtype=float)


# Bounds on what a path or a disturbance may hold. Past them nothing is physical, and the
# closed forms overflow: a minimum-jerk duration of 1e300 squares to inf, a band-limited
# disturbance of 1e9 components does not fit in memory.
#: Positions, radii, amplitudes [m] and velocities [m/s]: a kilometre is no workspace.
MAX_LENGTH = 1e3
#: Angular rates [rad/s] and phases [rad]: the finest RK4 step (1e-6 s) resolves nothing faster.
MAX_RATE = 1e6
#: Times [s]: eleven days of simulated time.
MAX_TIME = 1e6
#: The shortest minimum-jerk motion [s]: shorter ones are steps whose acceleration overflows.
MIN_DURATION = 1e-3
#: Joint torque disturbances [N m].
MAX_TORQUE = 1e6
#: Sinusoids per joint of a band-limited disturbance (more only costs memory and time).
MAX_COMPONENTS = 10_000
#: Joints of a band-limited disturbance.
MAX_JOINTS = 1_000


def _bounded(name: str, values: object, bound: float, unit: str) -> None:
    """Refuse a value (or any value of a list) that is not finite or beyond ``bound``."""
    try:
        arr = np.asarray(values, dtype=float)
        ok = bool(np.all(np.isfinite(arr)) and np.all(np.abs(arr) <= bound))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InvalidParameterError(
            name, values, f"give finite numbers with |value| <= {bound:g} {unit}"
        )


def _same_dim(names: tuple[str, ...], *values: tuple[float, ...]) -> None:
    """Points and vectors of one path: 2 (planar) or 3 (spatial) coordinates, all alike."""
    d = len(values[0])
    if d not in (2, 3):
        raise ValueError(f"{names[0]} has {d} coordinates; give 2 (planar) or 3 (spatial) [m]")
    for name, v in zip(names[1:], values[1:], strict=True):
        if len(v) != d:
            raise ValueError(f"{name} has {len(v)} coordinates, {names[0]} {d}; give {d}")


@dataclass(frozen=True)
class ConstantPath(Path):
    """Hold a point.

    Attributes:
        point: The point [m].
    """

    point: tuple[float, ...]

    def __post_init__(self) -> None:
        """Check the point."""
        _same_dim(("point",), self.point)
        _bounded("point", self.point, MAX_LENGTH, "m")

    @property
    def dim(self) -> int:  # type: ignore[override]
        """Dimension of the point."""
        return len(self.point)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate`."""
        z = np.zeros(self.dim)
        return _vec(self.point), z, z.copy()

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate_many`."""
        z = np.zeros((len(t), self.dim))
        return np.repeat(_vec(self.point)[None], len(t), 0), z, z.copy()


@dataclass(frozen=True)
class CirclePath(Path):
    """``x = center + radius (sin(w t + phase) u + cos(w t + phase) v)``.

    With the default axes this is the paper's form
    ``x = r sin(w t) + c_x, y = r cos(w t) + c_y``.

    Attributes:
        center: Circle centre [m].
        radius: Radius [m].
        omega: Angular rate w [rad/s].
        phase: Phase [rad].
        u: First in-plane unit axis (multiplies the sine).
        v: Second in-plane unit axis (multiplies the cosine).
    """

    center: tuple[float, ...]
    radius: float
    omega: float
    phase: float = 0.0
    u: tuple[float, ...] | None = None
    v: tuple[float, ...] | None = None

    @property
    def dim(self) -> int:  # type: ignore[override]
        """Dimension of the centre."""
        return len(self.center)

    def __post_init__(self) -> None:
        """Check the sizes, cache the centre and axes as arrays (evaluated every tick)."""
        d = self.dim
        if d not in (2, 3):
            raise ValueError(f"center has {d} coordinates; give 2 (planar) or 3 (spatial) [m]")
        u = _vec(self.u) if self.u is not None else np.eye(d)[0]
        v = _vec(self.v) if self.v is not None else np.eye(d)[1]
        if u.shape != (d,) or v.shape != (d,):
            raise ValueError(f"circle axes u, v must have {d} components like the centre")
        for name, unit in (("center", "m"), ("radius", "m"), ("u", ""), ("v", "")):
            _bounded(name, getattr(self, name) or 0.0, MAX_LENGTH, unit)
        _bounded("omega", self.omega, MAX_RATE, "rad/s")
        _bounded("phase", self.phase, MAX_RATE, "rad")
        object.__setattr__(self, "_arrays", (_vec(self.center), u, v))

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate`."""
        center, u, v = self._arrays  # type: ignore[attr-defined]
        a = self.omega * t + self.phase
        s, c = math.sin(a), math.cos(a)
        r, w = self.radius, self.omega
        x = center + r * (s * u + c * v)
        xd = r * w * (c * u - s * v)
        xdd = -r * w * w * (s * u + c * v)
        return x, xd, xdd

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate_many`."""
        center, u, v = self._arrays  # type: ignore[attr-defined]
        a = self.omega * np.asarray(t, dtype=float) + self.phase
        s, c = np.sin(a)[:, None], np.cos(a)[:, None]
        r, w = self.radius, self.omega
        return (
            center + r * (s * u + c * v),
            r * w * (c * u - s * v),
            -r * w * w * (s * u + c * v),
        )


@dataclass(frozen=True)
class SinusoidPath(Path):
    """Per axis ``x_i = center_i + amplitude_i sin(omega_i t + phase_i)``.

    Attributes:
        center: Mean position [m].
        amplitude: Amplitudes [m].
        omega: Angular rates [rad/s].
        phase: Phases [rad].
    """

    center: tuple[float, ...]
    amplitude: tuple[float, ...]
    omega: tuple[float, ...]
    phase: tuple[float, ...] = ()

    @property
    def dim(self) -> int:  # type: ignore[override]
        """Dimension of the centre."""
        return len(self.center)

    def __post_init__(self) -> None:
        """Every axis needs its amplitude and rate (and phase, if phases are given)."""
        d = self.dim
        if d not in (2, 3):
            raise ValueError(f"center has {d} coordinates; give 2 (planar) or 3 (spatial) [m]")
        for name in ("amplitude", "omega") + (("phase",) if self.phase else ()):
            if len(getattr(self, name)) != d:
                raise ValueError(
                    f"{name} has {len(getattr(self, name))} values; give one per axis of the "
                    f"center ({d})"
                )
        _bounded("center", self.center, MAX_LENGTH, "m")
        _bounded("amplitude", self.amplitude, MAX_LENGTH, "m")
        _bounded("omega", self.omega, MAX_RATE, "rad/s")
        _bounded("phase", self.phase, MAX_RATE, "rad")

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate`."""
        A, w = _vec(self.amplitude), _vec(self.omega)
        ph = _vec(self.phase) if self.phase else np.zeros(self.dim)
        a = w * t + ph
        return _vec(self.center) + A * np.sin(a), A * w * np.cos(a), -A * w * w * np.sin(a)

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate_many`."""
        A, w = _vec(self.amplitude), _vec(self.omega)
        ph = _vec(self.phase) if self.phase else np.zeros(self.dim)
        a = np.asarray(t, dtype=float)[:, None] * w + ph
        return _vec(self.center) + A * np.sin(a), A * w * np.cos(a), -A * w * w * np.sin(a)


@dataclass(frozen=True)
class LinePath(Path):
    """Constant velocity from a start point: ``x = start + velocity t``.

    Attributes:
        start: Start point [m].
        velocity: Velocity [m/s].
    """

    start: tuple[float, ...]
    velocity: tuple[float, ...]

    def __post_init__(self) -> None:
        """Check the start point and the velocity."""
        _same_dim(("start", "velocity"), self.start, self.velocity)
        _bounded("start", self.start, MAX_LENGTH, "m")
        _bounded("velocity", self.velocity, MAX_LENGTH, "m/s")

    @property
    def dim(self) -> int:  # type: ignore[override]
        """Dimension of the start point."""
        return len(self.start)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate`."""
        vel = _vec(self.velocity)
        return _vec(self.start) + vel * t, vel, np.zeros(self.dim)

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate_many`."""
        t = np.asarray(t, dtype=float)[:, None]
        vel = _vec(self.velocity)
        return (
            _vec(self.start) + vel * t,
            np.repeat(vel[None], len(t), 0),
            np.zeros((len(t), self.dim)),
        )


@dataclass(frozen=True)
class MinimumJerkPath(Path):
    """Minimum-jerk point-to-point motion, at rest at both ends.

    Attributes:
        start: Start point [m].
        goal: Goal point [m].
        duration: Motion time [s]; the goal is held afterwards.
        t0: Start time [s].
    """

    start: tuple[float, ...]
    goal: tuple[float, ...]
    duration: float
    t0: float = 0.0

    def __post_init__(self) -> None:
        """Check the points and the times (the closed form divides by the duration squared)."""
        _same_dim(("start", "goal"), self.start, self.goal)
        _bounded("start", self.start, MAX_LENGTH, "m")
        _bounded("goal", self.goal, MAX_LENGTH, "m")
        _bounded("t0", self.t0, MAX_TIME, "s")
        _bounded("duration", self.duration, MAX_TIME, "s")
        if not self.duration >= MIN_DURATION:
            raise InvalidParameterError(
                "duration",
                self.duration,
                f"give a motion time in [{MIN_DURATION:g}, {MAX_TIME:g}] s",
            )

    @property
    def dim(self) -> int:  # type: ignore[override]
        """Dimension of the start point."""
        return len(self.start)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate`."""
        T = self.duration
        s = min(max((t - self.t0) / T, 0.0), 1.0)
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / T if 0.0 < s < 1.0 else 0.0
        ddp = (60 * s - 180 * s**2 + 120 * s**3) / T**2 if 0.0 < s < 1.0 else 0.0
        a, b = _vec(self.start), _vec(self.goal)
        return a + p * (b - a), dp * (b - a), ddp * (b - a)


class Disturbance:
    """A joint torque disturbance ``d(t)`` [N m]."""

    def evaluate(self, t: float) -> np.ndarray:
        """Disturbance at time ``t``.

        Args:
            t: Time [s].

        Returns:
            ``d(t)`` (n) [N m].
        """
        raise NotImplementedError

    def evaluate_many(self, t: np.ndarray) -> np.ndarray:
        """:meth:`evaluate` at many times at once.

        Args:
            t: Times (N) [s].

        Returns:
            ``d`` (N, n) [N m].
        """
        return np.array([self.evaluate(float(tk)) for tk in t])


@dataclass(frozen=True)
class ConstantDisturbance(Disturbance):
    """A constant torque.

    Attributes:
        value: Torque per joint [N m].
    """

    value: tuple[float, ...]

    def __post_init__(self) -> None:
        """Check the torques."""
        _bounded("value", self.value, MAX_TORQUE, "N m")

    def evaluate(self, t: float) -> np.ndarray:
        """See :meth:`Disturbance.evaluate`."""
        return _vec(self.value)


@dataclass(frozen=True)
class SinusoidalDisturbance(Disturbance):
    """Per joint ``d_i = amplitude_i sin(omega_i t + phase_i)``.

    The paper's disturbance is ``amplitude = (0.05, 0.06, 0.04)`` per arm,
    ``omega = 0.05 rad/s``, ``phase = (0, pi/2, 0)`` (the cosine row).

    Attributes:
        amplitude: Amplitudes [N m].
        omega: Angular rates [rad/s] (one value, or one per joint).
        phase: Phases [rad] (empty: all zero).
    """

    amplitude: tuple[float, ...]
    omega: tuple[float, ...]
    phase: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        """Check the values, cache the arrays (evaluated at every RK4 stage)."""
        _bounded("amplitude", self.amplitude, MAX_TORQUE, "N m")
        _bounded("omega", self.omega, MAX_RATE, "rad/s")
        _bounded("phase", self.phase, MAX_RATE, "rad")
        A = _vec(self.amplitude)
        ph = _vec(self.phase) if self.phase else np.zeros_like(A)
        w = np.broadcast_to(_vec(self.omega), A.shape).copy()
        if ph.shape != A.shape:
            raise ValueError("sinusoid phase must have one entry per amplitude")
        object.__setattr__(self, "_arrays", (A, w, ph))

    def evaluate(self, t: float) -> np.ndarray:
        """See :meth:`Disturbance.evaluate`."""
        A, w, ph = self._arrays  # type: ignore[attr-defined]
        return np.asarray(A * np.sin(w * t + ph))

    def evaluate_many(self, t: np.ndarray) -> np.ndarray:
        """See :meth:`Disturbance.evaluate_many`."""
        A, w, ph = self._arrays  # type: ignore[attr-defined]
        return np.asarray(A * np.sin(np.asarray(t)[:, None] * w + ph))


@dataclass(frozen=True)
class BandLimitedDisturbance(Disturbance):
    """Seeded band-limited random torque: a sum of sinusoids below a cutoff.

    Each joint gets ``components`` sinusoids with frequencies uniform in
    ``(0, cutoff]``, random phases, and amplitudes scaled so the RMS is ``rms``.
    Smooth and defined at every time, so it can be evaluated at RK4 stages.

    Attributes:
        rms: RMS torque per joint [N m].
        cutoff: Highest frequency [Hz].
        n: Number of joints, 1 to 1000 (MAX_JOINTS).
        seed: Random seed.
        components: Sinusoids per joint, 1 to 10000 (MAX_COMPONENTS).
    """

    rms: tuple[float, ...]
    cutoff: float
    n: int
    seed: int = 0
    components: int = 16
    _table: tuple[np.ndarray, np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Check the sizes (before allocating them), draw the frequencies, phases and amplitudes."""
        for name, high in (("components", MAX_COMPONENTS), ("n", MAX_JOINTS)):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= high):
                raise InvalidParameterError(name, value, f"give an integer in [1, {high}]")
        _bounded("rms", self.rms, MAX_TORQUE, "N m")
        if np.any(_vec(self.rms) < 0):
            raise InvalidParameterError("rms", self.rms, "an RMS torque is >= 0 [N m]")
        _bounded("cutoff", self.cutoff, MAX_RATE / (2 * np.pi), "Hz")
        if not self.cutoff > 0:
            raise InvalidParameterError("cutoff", self.cutoff, "give a cutoff > 0 [Hz]")
        rng = np.random.default_rng(self.seed)
        k = self.components
        w = 2 * np.pi * self.cutoff * rng.uniform(0.0, 1.0, (self.n, k))
        ph = rng.uniform(0.0, 2 * np.pi, (self.n, k))
        rms = np.broadcast_to(_vec(self.rms), (self.n,))
        amp = np.repeat((rms * np.sqrt(2.0 / k))[:, None], k, axis=1)
        object.__setattr__(self, "_table", (w, ph, amp))

    def evaluate(self, t: float) -> np.ndarray:
        """See :meth:`Disturbance.evaluate`."""
        w, ph, amp = self._table
        return np.asarray((amp * np.sin(w * t + ph)).sum(axis=1))

    def evaluate_many(self, t: np.ndarray) -> np.ndarray:
        """See :meth:`Disturbance.evaluate_many`."""
        w, ph, amp = self._table
        tt = np.asarray(t, dtype=float)
        out = np.zeros((len(tt), self.n))
        for k in range(w.shape[1]):  # a loop over components keeps the memory at N x n
            out += amp[:, k] * np.sin(np.outer(tt, w[:, k]) + ph[:, k])
        return out


@dataclass(frozen=True)
class TaskReference:
    """The desired task: one path per end effector, stacked in task order.

    Attributes:
        paths: One path per end effector.
    """

    paths: tuple[Path, ...]

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Stacked ``(x_d, x_d_dot, x_d_ddot)`` at time ``t`` [m, m/s, m/s^2].

        Args:
            t: Time [s].

        Returns:
            Three arrays of length m (shared with the next call at the same ``t``:
            do not modify them).
        """
        table = self.__dict__.get("_table")
        if table is not None:
            k = table[0].get(t)
            if k is not None:
                return table[1][k], table[2][k], table[3][k]
        cached = self.__dict__.get("_cache")
        if cached is not None and cached[0] == t:
            return cached[1]
        parts = [p.evaluate(t) for p in self.paths]
        out = (
            np.concatenate([p[0] for p in parts]),
            np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]),
        )
        # the controller and the logger both ask for the same tick
        object.__setattr__(self, "_cache", (t, out))
        return out

    def evaluate_many(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Stacked ``(x_d, x_d_dot, x_d_ddot)`` at many times, one row per time.

        Args:
            times: Times [s].

        Returns:
            Three arrays of shape (len(times), m) [m, m/s, m/s^2].
        """
        parts = [p.evaluate_many(times) for p in self.paths]
        x, xd, xdd = (np.concatenate([p[i] for p in parts], axis=1) for i in range(3))
        return x, xd, xdd

    def tabulate(self, times: np.ndarray) -> None:
        """Evaluate at all ``times`` at once, for later :meth:`evaluate` calls.

        Calls at exactly those times read the table: a closed-loop run knows its
        ticks in advance.

        Args:
            times: Tick times [s].
        """
        x, xd, xdd = self.evaluate_many(times)
        index = {float(tk): k for k, tk in enumerate(times)}
        object.__setattr__(self, "_table", (index, x, xd, xdd))
