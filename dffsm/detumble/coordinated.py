"""Coordinated detumbling: both arms as one closed chain, computed torque on the held target.

From the closure on, the robot and the target are one closed chain
(:class:`~dffsm.model.closed_chain.ClosedChain`). At each tick the controller

1. reads the whole system's momentum ``h`` off the measured state (with its own
   model of robot and target), and the chain's ``M*, n*, J_c*, J_o*`` there;
2. takes the target's desired motion from the detumbling ramp (its free motion
   from the closure, slowed to rest: :func:`~dffsm.target.motion.detumble_time`)
   and commands the object acceleration
   ``A = A_d - K_d (V_o - V_d) - K_p e``, ``e`` the pose error (position, and the
   rotation's log, world axes);
3. solves ``J_o* ddq = A - gamma_o`` and ``J_c* ddq = -gamma_c - k_loop J_c* dq``
   together (least squares, with null-space damping where the arms have joints
   to spare);
4. picks the grip wrench that splits the target's Newton-Euler wrench evenly
   between the tools, plus a squeeze along the line between the grasps if asked
   (the internal wrench, :attr:`ChainState.internal`), and applies
   ``tau = M* ddq + n* - J_c*' lambda``.

The goal is the free motion of the target from where the chain's own kinematics
put it at the first tick after the closure (the joint readings, not the noisy
target measurement), brought to rest in inertial space. The base's attitude is
not a task: the whole system's angular momentum stays, and what the target gives
up goes to the base and arms as conservation says (docs/detumble.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..measurement import Measurement
from ..model.closed_chain import ChainState, ClosedChain, Payload
from ..numerics.so3 import rotation_vectors
from ..params import Params, param
from ..target.motion import TargetState, detumble_time, handle_motion, predict
from .base import PostCaptureController

__all__ = ["CoordinatedDetumbling", "CoordinatedGains"]


@dataclass(frozen=True)
class CoordinatedGains(Params):
    """Gains of the coordinated post-capture controller (``[coordinated]``).

    Attributes:
        kp: Object pose stiffness [1/s^2].
        kd: Object twist damping [1/s].
        k_loop: Feedback on the loop's relative twist (it is zero on the closed loop) [1/s].
        k_null: Joint damping in the chain's null space (arms with joints to spare) [1/s].
        singular_value: Below this smallest singular value of the target's Jacobian
            in the loop's null space the object rows are damped (damped least
            squares, the damping rising to ``damping`` at zero) [m/rad].
        damping: The damped least squares' largest damping [m/rad].
        squeeze: Internal force wanted between the grasps [N], compressive positive
            (0: none), along the line from one grasp point to the other.
        payload_mass: The controller's estimate of the target's mass [kg] (0: the
            scenario's ``target.mass``); its inertia estimate is the target's scaled
            by the same ratio (same shape and density distribution).
    """

    table = "coordinated"
    what = "coordinated detumbling gains"

    kp: float = param(4.0, unit="1/s^2", low=0.0, high=1e6)
    kd: float = param(4.0, unit="1/s", low=0.0, high=1e6)
    k_loop: float = param(20.0, unit="1/s", low=0.0, high=1e6)
    k_null: float = param(2.0, unit="1/s", low=0.0, high=1e6)
    singular_value: float = param(0.01, unit="m/rad", low=0.0, high=1e3)
    damping: float = param(0.02, unit="m/rad", low=0.0, high=1e3)
    squeeze: float = param(0.0, unit="N", low=-1e6, high=1e6)
    payload_mass: float = param(0.0, unit="kg", low=0.0, high=1e6)


class CoordinatedDetumbling(PostCaptureController):
    """Object-level computed torque on the closed chain with zero internal wrench.

    Args:
        chain: The closed chain (nominal robot, estimated target).
        closed: The target's measured state after the closure.
        period: Control period [s].
        detumble_time: The ramp's length [s] (0: hold the target on its free motion).
        **params: The keys of :class:`CoordinatedGains`.
    """

    name = "coordinated"
    params_table: ClassVar[str] = "coordinated"
    Params: ClassVar[type | None] = CoordinatedGains

    def __init__(
        self, chain: ClosedChain, closed: TargetState, period: float, detumble_time: float,
        **params: Any,
    ) -> None:  # fmt: skip
        """Keep the gains; the ramp starts at the closure measurement's time."""
        super().__init__(chain, closed, period, detumble_time)
        self.gains = CoordinatedGains(**params)
        self.peak_base_rate = 0.0
        self.peak_damping = 0.0
        self._start: TargetState | None = None  # the goal's start, from the chain's kinematics
        self._last: TargetState | None = None  # the last predicted state (the next starts there)

    @classmethod
    def payload_estimate(cls, params: Any, mass: float, inertia: np.ndarray) -> Payload:
        """The scenario's target, or ``payload_mass`` of it (its inertia scaled alike)."""
        estimate = float(getattr(params, "payload_mass", 0.0) or 0.0)
        if estimate <= 0:
            return Payload(mass, np.asarray(inertia, dtype=float))
        return Payload(estimate, np.asarray(inertia, dtype=float) * (estimate / mass))

    # ------------------------------------------------------------------ the ramp
    def _clock(self, t: float, start: float) -> tuple[float, float, float]:
        """The ramp's ``(tau, tau_dot, tau_ddot)`` on the free motion at ``t``."""
        if self.detumble_time <= 0:
            return t - start, 1.0, 0.0
        return detumble_time(t - start, self.detumble_time)

    def _desired(self, sigma: float, sd: float, sdd: float) -> tuple[np.ndarray, ...]:
        """The target CoM's desired position, rotation, twist and acceleration (world)."""
        c, start, last = self.chain, self._start, self._last
        assert start is not None and last is not None
        # on from the last prediction: the cost of a tick does not grow with the hold
        state = predict(last, start.t + sigma, c.payload.inertia, c.planar)
        self._last = state
        m = handle_motion(state, c.payload.inertia, np.zeros(3), np.eye(3), c.planar)
        V = np.concatenate([m.v, m.w])
        A = np.concatenate([sdd * m.v + sd * sd * m.a, sdd * m.w + sd * sd * m.alpha])
        return m.p, m.R, sd * V, A

    def _held(self, t: float, s: ChainState) -> TargetState:
        """The target's state as the chain's kinematics give it (world, at its CoM)."""
        twist = np.zeros(6)
        twist[self.chain.rows] = s.twist
        return TargetState(t, s.position.copy(), s.R.copy(), twist[:3], twist[3:])

    def _squeeze(self, s: ChainState) -> np.ndarray:
        """The internal wrench wanted at the CoM: ``squeeze`` along the line between the grasps."""
        f = self.gains.squeeze
        line = s.lever_a - s.lever_b
        if f == 0 or not np.any(line):
            return np.zeros(self.chain.c)
        force = f * line / np.linalg.norm(line)  # tool b pushes towards tool a
        moment = np.cross(0.5 * (s.lever_a + s.lever_b), force)
        wrench = np.concatenate([force, moment])
        return wrench[[0, 1, 5]] if self.chain.planar else wrench

    # ------------------------------------------------------------------ the tick
    def step(self, t: float, measurement: Measurement) -> np.ndarray:
        """The torque at ``t`` (:meth:`PostCaptureController.step`), steps 1-4 of the module's."""
        c, g = self.chain, self.gains
        q, v = measurement.q, measurement.v
        nb = c.nb
        dq = v[nb:]
        base_rate = abs(float(v[2])) if c.planar else float(np.linalg.norm(v[3:6]))
        self.peak_base_rate = max(self.peak_base_rate, base_rate)
        s = c.dynamics(q, dq, c.momentum(q, v))
        if self._start is None:
            self._start = self._last = self._held(t, s)
        p_d, R_d, V_d, A_d = self._desired(*self._clock(t, self._start.t))
        turn = np.ascontiguousarray(s.R @ R_d.T).reshape(1, 9)
        e = np.concatenate([s.position - p_d, rotation_vectors(turn)[0]])
        rows = c.rows
        accel = A_d[rows] - g.kd * (s.twist - V_d[rows]) - g.kp * e[rows]
        ddq = self._solve(s, accel - s.gamma_o, -s.gamma_c - g.k_loop * (s.Jc @ dq), dq)
        # tool b's share, at the CoM, of what the target's achieved acceleration needs
        wrench = 0.5 * c.object_wrench(s, s.Jo @ ddq + s.gamma_o) + self._squeeze(s)
        lam = -_at_point(wrench, s.lever_b, c.planar)
        return np.asarray(s.M @ ddq + s.bias - s.Jc.T @ lam)

    def _solve(self, s: ChainState, bo: np.ndarray, bc: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``J_c ddq = b_c`` exactly, then ``J_o ddq = b_o`` in the loop's null space.

        The object rows are solved by damped least squares near a singularity of
        ``J_o N`` (``N`` the loop's null space): the damping is zero while its
        smallest singular value is above ``singular_value`` and rises smoothly to
        ``damping`` at a singularity, so the chain then moves the target less
        exactly, never faster, and the loop (so the internal wrench) stays as
        commanded. Joints to spare beyond both are damped (``k_null``).
        """
        g, Jo = self.gains, s.Jo
        Uc, sc, Vct = np.linalg.svd(s.Jc)
        rank = int((sc > 1e-10 * sc[0]).sum())
        ddq = Vct[:rank].T @ ((Uc[:, :rank].T @ bc) / sc[:rank])
        N = Vct[rank:].T  # the loop's null space (n x n - rank)
        U, sv, Vt = np.linalg.svd(Jo @ N)
        k = min(len(sv), N.shape[1])
        low = sv[k - 1] if k else 0.0
        mu2 = 0.0
        if g.singular_value > 0 and low < g.singular_value:
            mu2 = (1.0 - (low / g.singular_value) ** 2) * g.damping**2
        self.peak_damping = max(self.peak_damping, float(np.sqrt(mu2)))
        sv = sv[:k]
        gain = np.where(sv > 1e-12 * max(sv[0] if k else 0.0, 1e-300), sv / (sv * sv + mu2), 0.0)
        ddq = ddq + N @ (Vt[:k].T @ (gain * (U[:, :k].T @ (bo - Jo @ ddq))))
        free = N @ Vt[k:].T  # neither the loop's nor the target's (orthonormal columns)
        return np.asarray(ddq - g.k_null * (free @ (free.T @ dq)))

    def events(self) -> dict[str, Any]:
        """The peak base rate the controller saw, and its solve's largest damping."""
        return {"peak_base_rate_radps": self.peak_base_rate, "peak_damping": self.peak_damping}


def _at_point(wrench: np.ndarray, lever: np.ndarray, planar: bool) -> np.ndarray:
    """A wrench at the CoM moved to the point ``lever`` from it (world axes, planar rows)."""
    if planar:
        f = wrench
        return np.array([f[0], f[1], f[2] - (lever[0] * f[1] - lever[1] * f[0])])
    return np.concatenate([wrench[:3], wrench[3:] - np.cross(lever, wrench[:3])])
