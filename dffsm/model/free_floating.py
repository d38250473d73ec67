"""A free-floating robot: a URDF tree on a floating root joint, loaded in Pinocchio.

:func:`~dffsm.model.robot.load_robot` reads a URDF or xacro file (or a shipped
robot by name) and adds the root joint; :class:`FreeFloatingRobot` sets gravity
to zero, checks the frames and inertias, and gives the reduced dynamics, the
zero-momentum velocity, the kinematic parameters and perturbed copies.

Conventions:
    * Full configuration ``q`` is Pinocchio's (planar root: x, y, cos, sin;
      free-flyer: x, y, z, quaternion x, y, z, w), then the arm joints.
    * Full velocity ``nu``: base rates in the base frame (as Pinocchio's root
      joint defines them), then the arm joint rates ``dq``.
    * Arm joints come in Pinocchio's order, a depth-first walk of the URDF tree
      in file order: for the shipped robots, arm a's joints then arm b's
      (see :attr:`FreeFloatingRobot.joint_names`).
    * Task rows: end effectors in the order given; per end effector ``x, y``
      (planar) or ``x, y, z`` (spatial) positions in the world frame, then for a
      pose task the orientation (yaw on a planar robot, three rows spatially).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidOptionError, InvalidParameterError, ShapeError, UnknownNameError
from .kinematics import VirtualManipulator
from .reduced import ReducedDynamics, ReducedModel
from .validation import check_inertia, check_mass_matrix, merged_links

if TYPE_CHECKING:
    from .locking import LockedJoint
    from .repair import InertiaRepair

__all__ = ["ROOTS", "TASKS", "Body", "FreeFloatingRobot"]

ROOTS = ("planar", "free-flyer")
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")
TASKS = ("position", "pose")


@dataclass(frozen=True)
class Body:
    """A moving body of the tree (the links a joint carries, fixed children merged).

    Attributes:
        name: The URDF link that the joint moves.
        joint: The joint that moves it (``root_joint`` for the base).
        mass: Mass [kg], fixed children included.
        com: Centre of mass in the joint frame [m].
        inertia: Rotational inertia about the CoM (3x3) [kg m^2].
    """

    name: str
    joint: str
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]


class FreeFloatingRobot:
    """A free-floating tree with named end effectors, at zero momentum.

    Build it with :func:`load_robot` or :func:`robot_from_urdf`.

    Attributes:
        model: Pinocchio model of the whole robot (root joint first, zero gravity).
        data: A Pinocchio data for it (scratch space for the helper methods).
        root: ``"planar"`` or ``"free-flyer"``.
        task: ``"position"`` or ``"pose"``.
        end_effectors: End-effector frame names, in task order.
        urdf: The URDF text the model came from.
        source: The file it came from (``"<string>"`` for text).
        locked: The joints frozen at load, with where and why
            (:class:`~dffsm.model.locking.LockedJoint`).
        repairs: The bodies whose inertia the load replaced
            (:class:`~dffsm.model.repair.InertiaRepair`; empty unless ``repair_inertia``).
        nb: Base velocity dimension (3 or 6).
        n: Number of arm joints (``dq`` size).
        m: Task dimension.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        root: str,
        task: str,
        end_effectors: Sequence[str],
        urdf: str,
        source: str,
        locked: Sequence[LockedJoint] = (),
        repairs: Sequence[InertiaRepair] = (),
    ) -> None:
        """Wrap a Pinocchio model whose joint 1 is the floating root."""
        if root not in ROOTS:
            raise InvalidOptionError("root", root, ROOTS)
        if task not in TASKS:
            raise InvalidOptionError("task", task, TASKS)
        end_effectors = tuple(end_effectors)
        if len(end_effectors) < 2:
            raise InvalidParameterError(
                "end_effectors",
                end_effectors,
                "a dual-arm robot needs at least two end-effector frames",
            )
        if len(set(end_effectors)) != len(end_effectors):
            raise InvalidParameterError("end_effectors", end_effectors, "names repeat")
        frame_names = [f.name for f in model.frames]
        for ee in end_effectors:
            if not model.existFrame(ee):
                raise UnknownNameError("frame", ee, frame_names)
        model.gravity.setZero()
        self.model = model
        self.data = model.createData()
        self.root = root
        self.task = task
        self.end_effectors = end_effectors
        self.urdf = urdf
        self.source = source
        self.locked = tuple(locked)
        self.repairs = tuple(repairs)
        self.nb = 3 if root == "planar" else 6
        self.n = model.nv - self.nb
        self.frame_ids = tuple(model.getFrameId(ee) for ee in end_effectors)
        per_ee: tuple[int, ...]
        if root == "planar":
            per_ee = (0, 1) if task == "position" else (0, 1, 5)
            orientation = "none" if task == "position" else "yaw"
        else:
            per_ee = (0, 1, 2) if task == "position" else (0, 1, 2, 3, 4, 5)
            orientation = "none" if task == "position" else "log3"
        self.task_rows = per_ee
        self.pos_rows = tuple(r for r in per_ee if r < 3)
        self.m = len(per_ee) * len(end_effectors)
        self._reduced = ReducedModel(model, self.nb, self.frame_ids, per_ee, orientation)
        self._kin: VirtualManipulator | None = None
        self.bodies = tuple(self._bodies())
        links = merged_links(model)
        for k, body in enumerate(self.bodies, start=1):
            check_inertia(source, body.name, body.mass, np.array(body.inertia), links.get(k, ()))
        check_mass_matrix(model, source)

    # ------------------------------------------------------------------ description
    def _bodies(self) -> list[Body]:
        model = self.model
        links = merged_links(model)
        out = []
        for k in range(1, model.njoints):
            Y = model.inertias[k]
            out.append(
                Body(
                    name=links.get(k, (model.names[k],))[0],
                    joint=model.names[k],
                    mass=float(Y.mass),
                    com=tuple(float(c) for c in Y.lever),  # type: ignore[arg-type]
                    inertia=tuple(tuple(float(c) for c in row) for row in Y.inertia),  # type: ignore[misc]
                )
            )
        return out

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Arm joint names, in ``dq`` order."""
        return tuple(self.model.names[k] for k in range(2, self.model.njoints))

    @property
    def velocity_names(self) -> tuple[str, ...]:
        """What each entry of the full velocity ``nu`` is, for messages.

        The base twist's components (in the base frame), then each arm joint's rate.
        """
        return tuple(name for name, _ in self._velocity_entries())

    @property
    def velocity_units(self) -> tuple[str, ...]:
        """The unit of each entry of ``nu``: ``"m/s"`` or ``"rad/s"``."""
        return tuple(unit for _, unit in self._velocity_entries())

    def _velocity_entries(self) -> list[tuple[str, str]]:
        axes = ("v_x", "v_y", "omega_z") if self.root == "planar" else (
            "v_x", "v_y", "v_z", "omega_x", "omega_y", "omega_z")  # fmt: skip
        out = [(f"the base's {a}", "rad/s" if a.startswith("omega") else "m/s") for a in axes]
        model = self.model
        for k in range(2, model.njoints):
            prismatic = model.joints[k].shortname() in _PRISMATIC
            out.append((f"joint {model.names[k]}'s rate", "m/s" if prismatic else "rad/s"))
        return out

    @property
    def body_names(self) -> tuple[str, ...]:
        """Moving body (link) names, base first."""
        return tuple(b.name for b in self.bodies)

    @property
    def total_mass(self) -> float:
        """The moving bodies' masses summed [kg], fixed children included."""
        return float(sum(b.mass for b in self.bodies))

    @property
    def nq(self) -> int:
        """Length of ``q``: the root's 4 (planar) or 7 (free-flyer) entries, then the arm's."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Full velocity size (``nb + n``)."""
        return int(self.model.nv)

    def __repr__(self) -> str:
        """Source file, root, task, joint count and end effectors: enough to tell robots apart."""
        return (
            f"FreeFloatingRobot({Path(self.source).name!r}, root={self.root!r}, "
            f"task={self.task!r}, n={self.n}, end_effectors={self.end_effectors})"
        )

    # ------------------------------------------------------------------ checks
    def _check_q(self, q: np.ndarray) -> np.ndarray:
        return self._check_vec("q", q, self.model.nq)

    @staticmethod
    def _check_vec(name: str, v: np.ndarray, size: int) -> np.ndarray:
        # the common case (a float64 vector of the right size) costs one comparison
        if v.__class__ is np.ndarray and v.shape == (size,) and v.dtype == np.float64:
            return v
        arr = np.asarray(v, dtype=float)
        if arr.shape != (size,):
            raise ShapeError(name, (size,), arr.shape)
        return arr

    # ------------------------------------------------------------------ dynamics
    def reduced_dynamics(
        self, q: np.ndarray, dq: np.ndarray, momentum: np.ndarray | None = None
    ) -> ReducedDynamics:
        """Reduced inertia, Coriolis matrix, generalized Jacobian and task, at a momentum.

        Args:
            q: Full configuration (nq).
            dq: Arm joint rates (n) [rad/s].
            momentum: World-frame centroidal momentum ``h`` (Pinocchio's
                ``computeCentroidalMomentum``: about the system CoM, world axes,
                linear first): planar ``[p_x, p_y, L_z]``, free-flyer
                ``[p_x, p_y, p_z, L_x, L_y, L_z]`` [kg m/s, kg m^2/s]. None or
                zeros: zero momentum (the result is then the zero-momentum one,
                bit for bit). ``M``, ``C``, ``J`` do not depend on it.

        Returns:
            The :class:`~dffsm.model.ReducedDynamics`, with ``nu``, ``drift`` and
            ``momentum_bias`` at that momentum.

        Raises:
            ShapeError: If ``q``, ``dq`` or ``momentum`` has the wrong shape.
            InvalidParameterError: If ``momentum`` is not finite.
        """
        q, dq = self._check_q(q), self._check_vec("dq", dq, self.n)
        if momentum is not None:
            momentum = self._check_vec(f"momentum {self.momentum_layout}", momentum, self.nb)
            if not np.isfinite(momentum).all():
                raise InvalidParameterError("momentum", momentum.tolist(), "must be finite")
        return self._reduced.compute(q, dq, momentum)

    @property
    def momentum_layout(self) -> str:
        """The centroidal momentum's entries for this root, with units."""
        if self.nb == 3:
            return "[p_x, p_y, L_z] (kg m/s, kg m^2/s; world axes, about the CoM)"
        return "[p_x, p_y, p_z, L_x, L_y, L_z] (kg m/s, kg m^2/s; world axes, about the CoM)"

    def centroidal_momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """World-frame momentum about the system CoM of a full state (nb; :attr:`momentum_layout`).

        Args:
            q: Full configuration (nq).
            v: Full velocity (nv).

        Returns:
            Linear [kg m/s] then angular [kg m^2/s] momentum, the root's rows.
        """
        v = self._check_vec("v", v, self.nv)
        return self._reduced.centroidal_momentum(self._check_q(q), v)

    def velocity_map(self, q: np.ndarray) -> np.ndarray:
        """``T(q)`` (nv x n): full velocity ``nu = T dq`` at zero momentum.

        Args:
            q: Full configuration (nq).

        Returns:
            The velocity map.
        """
        return self._reduced.velocity_map(self._check_q(q))

    def zero_momentum_velocity(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Full velocity with the base moving so that the momentum is zero.

        Args:
            q: Full configuration (nq).
            dq: Arm joint rates (n) [rad/s].

        Returns:
            ``nu`` (nv): base rates (base frame) [m/s, rad/s], then ``dq``.
        """
        dq = self._check_vec("dq", dq, self.n)
        return self.velocity_map(q) @ dq

    def base_momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Momentum conjugate to the base velocity, ``H_b: v`` (base frame).

        Args:
            q: Full configuration (nq).
            v: Full velocity (nv).

        Returns:
            (nb): planar ``(p_x, p_y)`` [kg m/s] and ``L_z`` [kg m^2/s];
            free-flyer linear [kg m/s] then angular [kg m^2/s].
        """
        q = self._check_q(q)
        v = self._check_vec("v", v, self.nv)
        H = pin.crba(self.model, self.data, q)
        return np.asarray(H[: self.nb] @ v)

    def task_position(self, q: np.ndarray) -> np.ndarray:
        """Task coordinates ``x`` (m) at ``q`` (see :class:`~dffsm.model.ReducedDynamics`).

        Args:
            q: Full configuration (nq).

        Returns:
            The task coordinates [m, rad].
        """
        red = self._reduced
        pin.forwardKinematics(self.model, red.data, self._check_q(q))
        return red.task_coordinates()

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Full accelerations by ``aba``, the arm joints driven by ``tau`` (base unactuated).

        Args:
            q: Full configuration (nq).
            v: Full velocity (nv).
            tau: Arm joint torques (n) [N m].

        Returns:
            ``nu_dot`` (nv).
        """
        q = self._check_q(q)
        v = self._check_vec("v", v, self.nv)
        tau = self._check_vec("tau", tau, self.n)
        return np.asarray(
            pin.aba(self.model, self.data, q, v, np.concatenate([np.zeros(self.nb), tau]))
        )

    # ------------------------------------------------------------------ kinematics
    @property
    def kinematics(self) -> VirtualManipulator:
        """The virtual-manipulator model (built on first use).

        Raises:
            UnsupportedJointError: If an arm joint is not revolute.
        """
        if self._kin is None:
            self._kin = VirtualManipulator(self.model, self.frame_ids, self.pos_rows)
        return self._kin

    def kinematic_parameters(self) -> np.ndarray:
        """``theta_k``: identifiable components of the virtual-manipulator vectors [m].

        Returns:
            Ordered by end effector, body (base first) and axis.
        """
        return self.kinematics.parameters()

    def kinematic_regressor(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``Y_k(q, omega)``: ``Y_k @ theta_k`` is the end-effector velocity.

        Exact at any zero-momentum state (the CoM is then fixed).

        Args:
            q: Full configuration (nq).
            v: Full velocity (nv); only the body angular rates enter.

        Returns:
            ``Y_k`` (position rows of the task, ``len(theta_k)``) [m/s per m].
        """
        return self.kinematics.regressor(self._check_q(q), self._check_vec("v", v, self.nv))

    def J_hat(self, q: np.ndarray, theta_hat: np.ndarray) -> np.ndarray:
        """Estimated generalized Jacobian (m x n), linear in ``theta_hat``.

        Position rows come from the virtual manipulator with the body rates
        predicted through this robot's ``T``; orientation rows (pose task) are
        the nominal ones. Equals ``reduced_dynamics(q, dq).J`` at
        ``theta_hat = kinematic_parameters()``.

        Args:
            q: Full configuration (nq).
            theta_hat: Parameter estimate (``len(theta_k)``) [m].

        Returns:
            ``J_hat``.
        """
        q = self._check_q(q)
        kin = self.kinematics
        T = self.velocity_map(q)
        Jp = kin.jacobian(q, T, theta_hat)
        if self.task == "position":
            return Jp
        J = self._reduced.compute(q, np.zeros(self.n)).J
        p, r = len(self.pos_rows), len(self.task_rows)
        for e in range(len(self.end_effectors)):
            J[e * r : e * r + p] = Jp[e * p : (e + 1) * p]
        return J

    # ------------------------------------------------------------------ states
    def neutral(self) -> np.ndarray:
        """Neutral configuration: base at the origin, every joint at zero."""
        return np.asarray(pin.neutral(self.model))

    def with_joint_angles(self, q: np.ndarray, angles: Sequence[float]) -> np.ndarray:
        """``q`` with its arm joints at ``angles``.

        An arm joint takes one coordinate of ``q``, except a continuous joint,
        which Pinocchio stores as (cos, sin) of its angle; so ``q[-n:] = angles``
        is right only when no joint is continuous.

        Args:
            q: Full configuration (nq).
            angles: One angle [rad] or length [m] per arm joint (n).

        Returns:
            A new configuration (nq); the base pose is ``q``'s.

        Raises:
            ShapeError: If ``angles`` does not have n entries.
        """
        out = self._check_q(q).copy()
        values = self._check_vec("angles", np.asarray(angles, dtype=float), self.n)
        for k, a in zip(range(2, self.model.njoints), values, strict=True):
            i = self.model.joints[k].idx_q
            if self.model.joints[k].nq == 2:
                out[i : i + 2] = (np.cos(a), np.sin(a))
            else:
                out[i] = a
        return out

    def joint_angles(self, q: np.ndarray) -> np.ndarray:
        """The arm joints' angles [rad] or lengths [m] in ``q`` (n)."""
        q = self._check_q(q)
        out = np.empty(self.n)
        for j, k in enumerate(range(2, self.model.njoints)):
            i = self.model.joints[k].idx_q
            nq = self.model.joints[k].nq
            out[j] = np.arctan2(q[i + 1], q[i]) if nq == 2 else q[i]
        return out

    def random_configuration(self, rng: np.random.Generator, base_scale: float = 1.0) -> np.ndarray:
        """A random configuration: base pose ~ N(0, base_scale), joints uniform in (-pi, pi).

        Args:
            rng: Random generator.
            base_scale: Spread of the base pose [m, rad].

        Returns:
            ``q`` (nq).
        """
        v = np.concatenate(
            [base_scale * rng.standard_normal(self.nb), rng.uniform(-np.pi, np.pi, self.n)]
        )
        return np.asarray(pin.integrate(self.model, self.neutral(), v))

    # ------------------------------------------------------------------ copies
    def with_payload(self, payload: Any, grasps: Sequence[tuple[np.ndarray, np.ndarray]]) -> Any:
        """This robot holding a rigid payload with its first two end effectors: a closed chain.

        Args:
            payload: A :class:`~dffsm.model.closed_chain.Payload` (mass, inertia).
            grasps: Tool a's and tool b's frame in the payload's frame: (point [m], rotation).

        Returns:
            The :class:`~dffsm.model.closed_chain.ClosedChain` (docs/math.md section 12).
        """
        from .closed_chain import ClosedChain

        return ClosedChain(self, payload, grasps)

    def perturbed(
        self,
        *,
        mass_scale: float | Mapping[str, float] = 1.0,
        inertia_scale: float | Mapping[str, float] = 1.0,
        length_scale: float | Mapping[str, float] = 1.0,
    ) -> FreeFloatingRobot:
        """A copy with scaled masses, inertias and lengths.

        Each argument is a scalar for every body, or a mapping from body (link)
        names to factors (missing bodies keep 1). ``mass_scale`` scales the mass
        only, ``inertia_scale`` the rotational inertia about the CoM, and
        ``length_scale`` a body's geometry: the offsets of the joints and frames
        it carries and its CoM. Visual geometry in :attr:`urdf` is unchanged.

        Args:
            mass_scale: Mass factors.
            inertia_scale: Rotational inertia factors.
            length_scale: Length factors.

        Returns:
            A new robot with the same root, task and end effectors.

        Raises:
            UnknownNameError: If a mapping names a body the robot does not have.
            InvalidParameterError: If a factor is not a positive finite number.
        """
        names = self.body_names
        scales = {
            "mass_scale": self._scales("mass_scale", mass_scale),
            "inertia_scale": self._scales("inertia_scale", inertia_scale),
            "length_scale": self._scales("length_scale", length_scale),
        }
        model = self.model.copy()
        for idx, k in enumerate(range(1, model.njoints)):
            name = names[idx]
            sm = scales["mass_scale"].get(name, 1.0)
            si = scales["inertia_scale"].get(name, 1.0)
            sl = scales["length_scale"].get(name, 1.0)
            Y = model.inertias[k]
            model.inertias[k] = pin.Inertia(Y.mass * sm, Y.lever * sl, Y.inertia * si)
            for c in range(k + 1, model.njoints):
                if model.parents[c] == k:
                    M = model.jointPlacements[c]
                    model.jointPlacements[c] = pin.SE3(M.rotation, M.translation * sl)
            for fi in range(model.nframes):
                f = model.frames[fi]
                if f.parentJoint == k and f.type != pin.FrameType.JOINT:
                    f.placement = pin.SE3(f.placement.rotation, f.placement.translation * sl)
                    model.frames[fi] = f
        return FreeFloatingRobot(
            model,
            root=self.root,
            task=self.task,
            end_effectors=self.end_effectors,
            urdf=self.urdf,
            source=self.source,
            locked=self.locked,
            repairs=self.repairs,
        )

    def _scales(self, arg: str, value: float | Mapping[str, float]) -> dict[str, float]:
        names = self.body_names
        if isinstance(value, Mapping):
            out = {}
            for key, factor in value.items():
                if key not in names:
                    raise UnknownNameError("body", key, names)
                out[key] = self._factor(f"{arg}[{key!r}]", factor)
            return out
        factor = self._factor(arg, value)
        return {name: factor for name in names}

    @staticmethod
    def _factor(name: str, value: object) -> float:
        try:
            f = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise InvalidParameterError(name, value, "a scale factor must be a number") from None
        if not (np.isfinite(f) and f > 0):
            raise InvalidParameterError(name, value, "a scale factor must be positive and finite")
        return f
