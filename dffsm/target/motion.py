"""The target's free motion: its state, the predictor, and the handles' motion from it.

A free target moves torque-free: its CoM drifts at constant velocity and its
world angular momentum ``L = R I R' omega`` is constant, so ``omega`` obeys
Euler's equations ``I_w omega_dot = -omega x I_w omega`` (docs/capture.md). The
predictor carries a measured state forward along that motion: exactly for a
planar target (a constant yaw rate), by RK4 on the quaternion and the body rate
(steps of at most :data:`PREDICT_STEP`) for a spatial one.

The kernels are compiled: the approach reference calls them every control tick.
A state travels as 13 numbers, ``(p, quaternion w x y z, v, omega)``, world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._jit import njit
from ..numerics.rotations import matrix_quaternion_into, quaternion_matrix_into
from ..numerics.so3 import exp3_into, log3_into, wrap_angle

__all__ = [
    "PREDICT_STEP",
    "PREDICT_TURN",
    "HandleMotion",
    "TargetState",
    "approach_into",
    "blend_weight",
    "detumble_into",
    "detumble_time",
    "handle_motion",
    "predict",
    "quaternion_matrix",
    "quaternion_of",
    "reference_into",
    "start_state",
    "warped_time",
]

#: The predictor's largest RK4 step [s].
PREDICT_STEP = 5e-3
#: The predictor's largest turn in one RK4 step [rad] (its step shrinks with the spin).
PREDICT_TURN = 0.015


def quaternion_of(R: np.ndarray) -> np.ndarray:
    """A rotation matrix as the unit quaternion ``(w, x, y, z)`` with ``w >= 0``."""
    q = np.zeros(4)
    matrix_quaternion_into(np.ascontiguousarray(R, dtype=float), q, 0)
    return q


def quaternion_matrix(q: np.ndarray) -> np.ndarray:
    """The rotation of a quaternion ``(w, x, y, z)`` (normalised first)."""
    R = np.zeros((3, 3))
    quaternion_matrix_into(np.ascontiguousarray(q, dtype=float), 0, R)
    return R


@njit(cache=True)
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])  # fmt: skip


@njit(cache=True)
def _rates_into(y: np.ndarray, inertia: np.ndarray, inverse: np.ndarray, out: np.ndarray) -> None:
    """``out`` = the rate of ``y = (quaternion, body rate)`` (7): the quaternion's, Euler's."""
    w0, x, y1, z = y[0], y[1], y[2], y[3]
    a, b, c = y[4], y[5], y[6]
    out[0] = 0.5 * (-x * a - y1 * b - z * c)
    out[1] = 0.5 * (w0 * a + y1 * c - z * b)
    out[2] = 0.5 * (w0 * b - x * c + z * a)
    out[3] = 0.5 * (w0 * c + x * b - y1 * a)
    la = inertia[0, 0] * a + inertia[0, 1] * b + inertia[0, 2] * c
    lb = inertia[1, 0] * a + inertia[1, 1] * b + inertia[1, 2] * c
    lc = inertia[2, 0] * a + inertia[2, 1] * b + inertia[2, 2] * c
    t0, t1, t2 = b * lc - c * lb, c * la - a * lc, a * lb - b * la  # omega x I omega
    for r in range(3):
        out[4 + r] = -(inverse[r, 0] * t0 + inverse[r, 1] * t1 + inverse[r, 2] * t2)


@njit(cache=True)
def predict_into(s: np.ndarray, span: float, inertia: np.ndarray, inverse: np.ndarray,
                 planar: bool, out: np.ndarray) -> None:  # fmt: skip
    """The free motion of state ``s`` (13) over ``span`` [s], into ``out`` (13).

    A steady rotation (``omega x I_w omega = 0``: a planar target, a principal-axis
    spin, any spin of a body with equal moments) keeps ``omega``, and the turn is
    exact: ``q' = q(span omega) q``. Otherwise RK4 on the quaternion and the body
    rate, in steps of at most :data:`PREDICT_STEP` that turn the body at most
    :data:`PREDICT_TURN`.

    Args:
        s: ``(p, quaternion, v, omega)``, world.
        span: Time to carry it [s] (negative: back).
        inertia: Inertia about the CoM, target axes [kg m^2].
        inverse: Its inverse.
        planar: The yaw rate is constant (the planar target's joints keep it so).
        out: The state at the end.
    """
    for i in range(3):
        out[i] = s[i] + span * s[7 + i]
        out[7 + i] = s[7 + i]
        out[10 + i] = s[10 + i]
    R = np.zeros((3, 3))
    quaternion_matrix_into(s, 3, R)
    y = np.zeros(7)
    y[:4] = s[3:7]
    y[4:] = R.T @ s[10:13]
    Lb = inertia @ y[4:]
    gyro = _cross(y[4:].copy(), Lb)
    size = math.sqrt(y[4] ** 2 + y[5] ** 2 + y[6] ** 2) * math.sqrt(Lb @ Lb)
    if planar or math.sqrt(gyro @ gyro) <= 1e-14 * size:
        w = s[10:13]
        if planar:
            w = np.array([0.0, 0.0, s[12]])
        turn = span * math.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2)
        c, d = math.cos(0.5 * turn), math.sin(0.5 * turn)
        k = d * span / turn if turn != 0.0 else 0.0
        e0, e1, e2, e3 = c, k * w[0], k * w[1], k * w[2]  # q(span omega), world axis
        w0, x, y1, z = s[3], s[4], s[5], s[6]
        out[3] = e0 * w0 - e1 * x - e2 * y1 - e3 * z
        out[4] = e0 * x + e1 * w0 + e2 * z - e3 * y1
        out[5] = e0 * y1 - e1 * z + e2 * w0 + e3 * x
        out[6] = e0 * z + e1 * y1 - e2 * x + e3 * w0
        return
    # a step turns the body by at most PREDICT_TURN: RK4's error stays ~1e-9 at any spin
    rate = math.sqrt(y[4] ** 2 + y[5] ** 2 + y[6] ** 2)
    step = min(PREDICT_STEP, PREDICT_TURN / rate) if rate > 0.0 else PREDICT_STEP
    steps = max(1, int(math.ceil(abs(span) / step)))
    dt = span / steps
    k1, k2, k3, k4, tmp = np.zeros(7), np.zeros(7), np.zeros(7), np.zeros(7), np.zeros(7)
    for _ in range(steps):
        _rates_into(y, inertia, inverse, k1)
        for r in range(7):
            tmp[r] = y[r] + 0.5 * dt * k1[r]
        _rates_into(tmp, inertia, inverse, k2)
        for r in range(7):
            tmp[r] = y[r] + 0.5 * dt * k2[r]
        _rates_into(tmp, inertia, inverse, k3)
        for r in range(7):
            tmp[r] = y[r] + dt * k3[r]
        _rates_into(tmp, inertia, inverse, k4)
        for r in range(7):
            y[r] += (dt / 6.0) * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r])
        n = math.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2 + y[3] ** 2)
        for r in range(4):
            y[r] /= n
    out[3:7] = y[:4]
    quaternion_matrix_into(out, 3, R)
    out[10:13] = R @ y[4:]


@njit(cache=True)
def handle_into(s: np.ndarray, inertia: np.ndarray, inverse: np.ndarray, point: np.ndarray,
                Rh: np.ndarray, planar: bool, out: np.ndarray, R: np.ndarray) -> None:  # fmt: skip
    """A handle's motion on the target moving free: ``out`` = (p, v, a, omega, alpha) (15), ``R``.

    ``p_h = p + R r``, ``v_h = v + w x (R r)``, ``a_h = alpha x (R r) + w x (w x R r)``,
    ``alpha`` Euler's (zero for a planar target); ``R_h = R R_handle``.
    """
    Rt = np.zeros((3, 3))
    quaternion_matrix_into(s, 3, Rt)
    r = Rt @ point
    w = s[10:13].copy()
    if planar:
        alpha = np.zeros(3)
    else:
        Iw = Rt @ inertia @ Rt.T
        alpha = -((Rt @ inverse @ Rt.T) @ _cross(w, Iw @ w))
    wr = _cross(w, r)
    a = _cross(alpha, r) + _cross(w, wr)
    for i in range(3):
        out[i] = s[i] + r[i]
        out[3 + i] = s[7 + i] + wr[i]
        out[6 + i] = a[i]
        out[9 + i] = w[i]
        out[12 + i] = alpha[i]
    R[:, :] = Rt @ Rh


@njit(cache=True)
def approach_into(  # noqa: PLR0913 - the kernel's inputs, spelt out for numba
    s: np.ndarray, inertia: np.ndarray, inverse: np.ndarray, points: np.ndarray,
    Rhs: np.ndarray, psi0: np.ndarray, weight: np.ndarray, warp: np.ndarray, pe: int,
    po: int, planar: bool, x: np.ndarray, xd: np.ndarray, xdd: np.ndarray,
) -> None:  # fmt: skip
    """The start paths' rows ``(x, xd, xdd)`` blended, in place, into the handles' motion.

    The handles move on the target's predicted motion at the warped time ``sigma``:
    a handle's velocity is its own times ``sigma'``, its acceleration
    ``sigma'' v_h + sigma'^2 a_h`` (the same for the angular rates).
    Positions: ``x = (1 - s) x_p + s x_h`` and its exact derivatives. Orientations
    (``po`` rows): ``R_d = R_h exp((1 - s) psi_0)``, ``omega_d = omega_h - s' R_h psi_0``,
    ``alpha_d = alpha_h - s' omega_h x R_h psi_0 - s'' R_h psi_0`` (the planar
    yaw likewise). docs/capture.md derives them.

    Args:
        s: The target's predicted state at the warped time (13).
        inertia: Its inertia, target axes [kg m^2].
        inverse: Its inverse.
        points: Handle points, target frame (E, 3) [m].
        Rhs: Handle rotations in the target frame (E, 3, 3).
        psi0: The start offsets (E, 3) [rad] (planar: the yaw offset in entry 2).
        weight: ``(s, s_dot, s_ddot)`` of the blend.
        warp: ``(sigma_dot, sigma_ddot)`` of the warped time.
        pe: Position rows per end effector.
        po: Orientation rows per end effector (0, 1 or 3).
        planar: A planar target.
        x: The start paths' rows at the time; the blended rows on return (m).
        xd: Their rates.
        xdd: Their second rates.
    """
    b, bd, bdd = weight[0], weight[1], weight[2]
    hm = np.zeros(15)
    R = np.zeros((3, 3))
    E = np.zeros(9)
    Rd = np.zeros(9)
    width = pe + po
    for i in range(points.shape[0]):
        handle_into(s, inertia, inverse, points[i], Rhs[i], planar, hm, R)
        for r in range(3):  # onto the warped time: v' = sigma' v, a' = sigma'' v + sigma'^2 a
            hm[6 + r] = warp[1] * hm[3 + r] + warp[0] * warp[0] * hm[6 + r]
            hm[3 + r] = warp[0] * hm[3 + r]
            hm[12 + r] = warp[1] * hm[9 + r] + warp[0] * warp[0] * hm[12 + r]
            hm[9 + r] = warp[0] * hm[9 + r]
        o = i * width
        for r in range(pe):
            gap, gap_rate = hm[r] - x[o + r], hm[3 + r] - xd[o + r]
            xdd[o + r] = (1 - b) * xdd[o + r] + b * hm[6 + r] + 2 * bd * gap_rate + bdd * gap
            xd[o + r] = (1 - b) * xd[o + r] + b * hm[3 + r] + bd * gap
            x[o + r] = (1 - b) * x[o + r] + b * hm[r]
        o += pe
        if po == 1:
            yaw = math.atan2(R[1, 0], R[0, 0]) + (1 - b) * psi0[i, 2]
            x[o] = wrap_angle(yaw)
            xd[o] = hm[11] - bd * psi0[i, 2]
            xdd[o] = hm[14] - bdd * psi0[i, 2]
        elif po == 3:
            exp3_into((1 - b) * psi0[i, 0], (1 - b) * psi0[i, 1], (1 - b) * psi0[i, 2], E)
            for r in range(3):
                for c in range(3):
                    Rd[3 * r + c] = R[r, 0] * E[c] + R[r, 1] * E[3 + c] + R[r, 2] * E[6 + c]
            log3_into(Rd, x, o)
            turn = R @ psi0[i]
            wt = _cross(hm[9:12].copy(), turn)
            for r in range(3):
                xd[o + r] = hm[9 + r] - bd * turn[r]
                xdd[o + r] = hm[12 + r] - bd * wt[r] - bdd * turn[r]


@njit(cache=True)
def blend_weight(t: float, duration: float) -> tuple[float, float, float]:
    """The minimum-jerk weight ``s`` from 0 to 1 over ``duration``, and its two rates.

    Args:
        t: Time [s].
        duration: The blend's length [s].

    Returns:
        ``(s, s_dot, s_ddot)`` [-, 1/s, 1/s^2].
    """
    if t >= duration:
        return 1.0, 0.0, 0.0
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    u = t / duration
    s = u**3 * (10.0 - 15.0 * u + 6.0 * u * u)
    sd = 30.0 * u * u * (1.0 - u) ** 2 / duration
    sdd = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / duration**2
    return s, sd, sdd



@njit(cache=True)
def warped_time(t: float, duration: float) -> tuple[float, float, float]:
    """The approach's time ``sigma = s(t) t`` on the target's motion, and its two rates.

    It starts at rest (``sigma' = s + s' t`` is 0 at t = 0) and equals ``t`` from
    ``duration`` on, so the desired tool motion starts at rest however fast the
    target spins, and ends on the handle's own motion.

    Args:
        t: Time [s].
        duration: The blend's length [s].

    Returns:
        ``(sigma, sigma_dot, sigma_ddot)`` [s, -, 1/s].
    """
    s, sd, sdd = blend_weight(t, duration)
    if t >= duration:
        return t, 1.0, 0.0
    return s * t, sd * t + s, sdd * t + 2.0 * sd


@njit(cache=True)
def reference_into(  # noqa: PLR0913 - the kernel's inputs, spelt out for numba
    measured: np.ndarray, t_measured: float, t: float, duration: float, held: bool,
    inertia: np.ndarray, inverse: np.ndarray, points: np.ndarray, Rhs: np.ndarray,
    psi0: np.ndarray, pe: int, po: int, planar: bool, x: np.ndarray, xd: np.ndarray,
    xdd: np.ndarray,
) -> None:  # fmt: skip
    """The approach's rows at ``t``, in place over the start paths' (``x``, ``xd``, ``xdd``).

    The measured state is carried to the warped time (:func:`warped_time`; ``t``
    itself once ``held``) and the handles blended in with :func:`blend_weight`'s
    weight (1 once held) by :func:`approach_into`.

    Args:
        measured: The measured state (13).
        t_measured: The time it is of [s].
        t: The time [s].
        duration: The approach's length [s].
        held: The grasp has closed.
        inertia: The target's inertia [kg m^2].
        inverse: Its inverse.
        points: Handle (or held) points (E, 3) [m].
        Rhs: Their rotations (E, 3, 3).
        psi0: The start offsets (E, 3) [rad].
        pe: Position rows per end effector.
        po: Orientation rows per end effector.
        planar: A planar target.
        x: Start-path rows in, the reference out.
        xd: Their rates.
        xdd: Their second rates.
    """
    weight, warp = np.empty(3), np.empty(2)
    if held:
        sigma = t
        weight[0], weight[1], weight[2], warp[0], warp[1] = 1.0, 0.0, 0.0, 1.0, 0.0
    else:
        weight[0], weight[1], weight[2] = blend_weight(t, duration)
        sigma, warp[0], warp[1] = warped_time(t, duration)
    state = np.empty(13)
    predict_into(measured, sigma - t_measured, inertia, inverse, planar, state)
    approach_into(state, inertia, inverse, points, Rhs, psi0, weight, warp, pe, po, planar,
                  x, xd, xdd)  # fmt: skip


@njit(cache=True)
def detumble_time(elapsed: float, duration: float) -> tuple[float, float, float]:
    """The detumbling ramp's clock on the held target's free motion, and its two rates.

    The desired motion is the free motion from the closure state read at
    ``tau(t)``, whose rate falls from 1 to 0 with a minimum-jerk weight ``s``:
    ``tau' = 1 - s``, ``tau'' = -s'``, ``tau = D (u - 5/2 u^4 + 3 u^5 - u^6)``
    (``u = elapsed / D``), so every velocity of the target (its spin and its
    drift) ends at zero, ``D / 2`` into its free motion, with its acceleration and
    jerk starting and ending at zero (docs/detumble.md).

    Args:
        elapsed: Time since the grasp closed [s].
        duration: The ramp's length ``D`` [s].

    Returns:
        ``(tau, tau_dot, tau_ddot)`` [s, -, 1/s], ``tau`` counted from the closure.
    """
    s, sd, _ = blend_weight(elapsed, duration)
    if elapsed >= duration:
        return 0.5 * duration, 0.0, 0.0
    if elapsed <= 0.0:
        return 0.0, 1.0, 0.0
    u = elapsed / duration
    return duration * (u - u**4 * (2.5 - 3.0 * u + u * u)), 1.0 - s, -sd


@njit(cache=True)
def detumble_into(  # noqa: PLR0913 - the kernel's inputs, spelt out for numba
    closed: np.ndarray, elapsed: float, duration: float, inertia: np.ndarray,
    inverse: np.ndarray, points: np.ndarray, Rhs: np.ndarray, pe: int, po: int, planar: bool,
    x: np.ndarray, xd: np.ndarray, xdd: np.ndarray,
) -> None:  # fmt: skip
    """The held points' rows on the detumbling ramp (:func:`detumble_time`), in place.

    Args:
        closed: The target's state at closure (13).
        elapsed: Time since then [s].
        duration: The ramp's length [s].
        inertia: The target's inertia, target axes [kg m^2].
        inverse: Its inverse.
        points: The held points, target frame (E, 3) [m].
        Rhs: The tools' rotations in the target frame (E, 3, 3).
        pe: Position rows per end effector.
        po: Orientation rows per end effector.
        planar: A planar target.
        x: Overwritten with the rows (m).
        xd: Their rates.
        xdd: Their second rates.
    """
    tau, td, tdd = detumble_time(elapsed, duration)
    state = np.empty(13)
    predict_into(closed, tau, inertia, inverse, planar, state)
    weight = np.array([1.0, 0.0, 0.0])
    warp = np.array([td, tdd])
    approach_into(state, inertia, inverse, points, Rhs, np.zeros((points.shape[0], 3)), weight,
                  warp, pe, po, planar, x, xd, xdd)  # fmt: skip


@dataclass(frozen=True)
class TargetState:
    """The target's pose and twist at one time.

    Attributes:
        t: Time [s].
        p: CoM position (3) [m], world.
        R: Rotation, target frame to world (3 x 3).
        v: CoM velocity (3) [m/s], world.
        w: Angular velocity (3) [rad/s], world.
    """

    t: float
    p: np.ndarray
    R: np.ndarray
    v: np.ndarray
    w: np.ndarray

    @property
    def quaternion(self) -> np.ndarray:
        """The rotation as a unit quaternion ``(w, x, y, z)``, ``w >= 0``."""
        return self.packed()[3:7].copy()

    def packed(self) -> np.ndarray:
        """The 13 numbers the kernels take: ``(p, quaternion, v, omega)`` (made once, kept)."""
        kept = self.__dict__.get("_packed")
        if kept is None:
            kept = np.concatenate([self.p, quaternion_of(self.R), self.v, self.w])
            object.__setattr__(self, "_packed", kept)
        out: np.ndarray = kept
        return out

    @classmethod
    def unpacked(cls, t: float, s: np.ndarray) -> TargetState:
        """The state of 13 packed numbers at time ``t`` (its quaternion sign made ``w >= 0``)."""
        return cls(t, s[:3].copy(), quaternion_matrix(s[3:7]), s[7:10].copy(), s[10:13].copy())


@dataclass(frozen=True)
class HandleMotion:
    """A handle's pose and its first two derivatives (world).

    Attributes:
        p: Position (3) [m].
        R: Rotation (3 x 3).
        v: Velocity (3) [m/s].
        w: Angular velocity (3) [rad/s].
        a: Acceleration (3) [m/s^2].
        alpha: Angular acceleration (3) [rad/s^2].
    """

    p: np.ndarray
    R: np.ndarray
    v: np.ndarray
    w: np.ndarray
    a: np.ndarray
    alpha: np.ndarray


def start_state(target: Any, planar: bool) -> TargetState:
    """The target's state at t = 0 from its ``[target]`` table.

    Args:
        target: The :class:`~dffsm.scenario.target.TargetConfig`.
        planar: The robot's root is planar.

    Returns:
        The state (time 0).
    """
    return TargetState(0.0, *target.start(planar))


def predict(state: TargetState, t: float, inertia: np.ndarray, planar: bool) -> TargetState:
    """The target's state at time ``t`` if it moves free from ``state`` (the predictor).

    Args:
        state: A (measured) state.
        t: The time to predict at [s] (at or after ``state.t``; before works too).
        inertia: Inertia about the CoM, target axes [kg m^2].
        planar: A planar target: the yaw rate is constant, the motion exact.

    Returns:
        The predicted state.
    """
    out = np.zeros(13)
    inertia = np.ascontiguousarray(inertia, dtype=float)
    predict_into(state.packed(), t - state.t, inertia, np.linalg.inv(inertia), planar, out)
    return TargetState.unpacked(t, out)


def handle_motion(
    state: TargetState,
    inertia: np.ndarray,
    point: np.ndarray,
    rotation: np.ndarray,
    planar: bool = False,
) -> HandleMotion:
    """A handle's world pose, twist and their rates, on the target moving free.

    Args:
        state: The target's state.
        inertia: Inertia about the CoM, target axes [kg m^2].
        point: The handle point, target frame (3) [m].
        rotation: The handle's rotation in the target frame (3 x 3).
        planar: A planar target, whose joints hold the yaw rate constant.

    Returns:
        The handle's motion.
    """
    out, R = np.zeros(15), np.zeros((3, 3))
    inertia = np.ascontiguousarray(inertia, dtype=float)
    handle_into(state.packed(), inertia, np.linalg.inv(inertia),
                np.ascontiguousarray(point, dtype=float),
                np.ascontiguousarray(rotation, dtype=float), planar, out, R)  # fmt: skip
    return HandleMotion(p=out[:3], R=R, v=out[3:6], a=out[6:9], w=out[9:12], alpha=out[12:15])
