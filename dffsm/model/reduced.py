"""Reduced (base-eliminated) dynamics of a free-floating tree at zero momentum.

With the momentum conjugate to the base at zero, ``H_bb v_b + H_bm dq = 0``, so
the full velocity is ``nu = T dq`` with ``T = [G; I]``, ``G = -H_bb^-1 H_bm``.
The reduced model (docs/math.md section 2) is

- ``M* = T' H T = H_mm - H_bm' H_bb^-1 H_bm``,
- ``C* = T' C(q, T dq) T``,
- ``J_g = J_e T``,

and ``M* ddq + C* dq = tau`` holds exactly along the full dynamics.

With a nonzero centroidal momentum ``h`` (world axes, about the system CoM,
linear part first; planar ``(p_x, p_y, L_z)``) the full velocity gains a base
offset ``s``, ``nu = T dq + s`` with ``A_b s_b = h`` (``A`` the centroidal
map), the task velocity a drift ``J_e s`` and the reduced equation the term
``T' (b(q, nu) - b(q, T dq))`` (docs/math.md section 10); ``T``, ``M*``,
``C*`` and ``J_g`` do not change.

:meth:`ReducedModel.compute` is the hot path; it makes the fewest Pinocchio
calls that give every quantity (``crba``; ``computeCoriolisMatrix``, which also
leaves the joint placements and Jacobians in ``data``) and does the small dense
algebra with LAPACK's Cholesky solve instead of a general solver.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import DffsmError
from ..numerics.so3 import rotation_vectors

__all__ = ["CENTROIDAL_ROWS", "ReducedDynamics", "ReducedModel"]

#: Rows of Pinocchio's 6-row centroidal momentum (linear, then angular) that a
#: root's base velocity moves: planar ``(p_x, p_y, L_z)``, free-flyer all six.
CENTROIDAL_ROWS = {3: (0, 1, 5), 6: (0, 1, 2, 3, 4, 5)}


@dataclass
class ReducedDynamics:
    """The reduced model at one state.

    Attributes:
        M: Reduced inertia ``M*`` (n x n) [kg m^2 for revolute joints].
        C: Reduced Coriolis matrix ``C*`` (n x n), ``M*_dot - 2 C*`` skew-symmetric
            [kg m^2/s].
        J: Generalized Jacobian of the task (m x n): position rows [m/rad],
            orientation rows [rad/rad] (world angular velocity).
        x: Task coordinates (m): positions [m]; orientation rows (pose task) hold
            the yaw [rad] (planar) or the rotation vector ``log3(R)`` [rad] (spatial).
        T: Velocity map (nv x n): full velocity ``nu = T dq`` at zero momentum.
        nu: The full velocity with arm rates ``dq`` whose centroidal momentum is
            the one asked for: ``T dq`` at zero momentum, ``T dq + s`` otherwise
            (base rates in the base frame, as Pinocchio's root joint defines
            them) [m/s, rad/s].
        drift: Task velocity at ``dq = 0`` (m), ``J_e s``: the task velocity is
            ``J @ dq + drift`` [m/s, rad/s]; zeros at zero momentum.
        momentum_bias: The momentum's terms of the reduced equation (n),
            ``T' (b(q, nu) - b(q, T dq))`` with ``b = rnea(q, nu, 0)``, so that
            ``M ddq + C dq + momentum_bias = tau`` along the full dynamics [N m];
            zeros at zero momentum.
    """

    M: np.ndarray
    C: np.ndarray
    J: np.ndarray
    x: np.ndarray
    T: np.ndarray
    nu: np.ndarray
    drift: np.ndarray
    momentum_bias: np.ndarray


class ReducedModel:
    """Workspace for the reduced dynamics of one Pinocchio model.

    Args:
        model: Full model; joint 1 is the floating root with ``nb`` velocity rows.
        nb: Base velocity dimension (3 planar, 6 free-flyer).
        frame_ids: End-effector frame ids, in task order.
        rows: Rows of each frame's 6-row ``LOCAL_WORLD_ALIGNED`` Jacobian
            (linear 0-2, angular 3-5) that make up the task, per end effector.
        orientation: ``"none"``, ``"yaw"`` or ``"log3"``: how orientation rows of
            ``x`` are formed.
    """

    def __init__(
        self,
        model: pin.Model,
        nb: int,
        frame_ids: Sequence[int],
        rows: Sequence[int],
        orientation: str,
    ) -> None:
        """Allocate Pinocchio's data and the scratch that every :meth:`compute` reuses."""
        self.model = model
        self.data = model.createData()
        self.nb = nb
        self.n = model.nv - nb
        self.frame_ids = tuple(int(f) for f in frame_ids)
        self.rows = np.asarray(rows, dtype=int)
        self.pos_rows = self.rows[self.rows < 3]
        self.orientation = orientation
        # a basic slice avoids the copy that fancy indexing makes on the hot path
        k = len(self.rows)
        contiguous = np.array_equal(self.rows, np.arange(k))
        self._row_index: slice | np.ndarray = slice(0, k) if contiguous else self.rows
        self._pos_index: slice | np.ndarray = (
            slice(0, len(self.pos_rows))
            if np.array_equal(self.pos_rows, np.arange(len(self.pos_rows)))
            else self.pos_rows
        )
        self._T0 = np.zeros((model.nv, self.n))
        self._T0[nb:] = np.eye(self.n)

    def base_map(self, H: np.ndarray) -> np.ndarray:
        """Solve ``H_bb X = H_bm`` by Cholesky; ``G = -X``.

        Args:
            H: Full joint-space inertia (nv x nv).

        Returns:
            X (nb x n).

        Raises:
            DffsmError: If ``H_bb`` is not positive definite.
        """
        # scipy.linalg costs 0.15 s to import: only the object loop and the model calls need it
        from scipy.linalg.lapack import dposv

        nb = self.nb
        _, X, info = dposv(H[:nb, :nb], H[:nb, nb:])
        if info != 0:
            raise DffsmError(
                f"the base inertia H_bb is not positive definite (LAPACK dposv info={info}); "
                "check the base link's mass and inertia"
            )
        return np.asarray(X)

    def velocity_map(self, q: np.ndarray) -> np.ndarray:
        """``T(q)`` alone (nv x n).

        Args:
            q: Full configuration (nq).

        Returns:
            The velocity map.
        """
        H = pin.crba(self.model, self.data, q)
        T = self._T0.copy()
        T[: self.nb] = -self.base_map(H)
        return T

    def compute(
        self, q: np.ndarray, dq: np.ndarray, momentum: np.ndarray | None = None
    ) -> ReducedDynamics:
        """Reduced dynamics at ``(q, dq)`` and centroidal momentum; inputs are not checked here.

        The model API's own path (LAPACK, NumPy products), which the tests hold
        the compiled base elimination of the loops against. It also samples the
        observer's ``c_0``: moving it onto the compiled functions changes
        ``c_0`` by one ulp, which the observer amplifies to 3e-12 N m over the
        60 s paper run, beyond what a refactoring may change.

        Args:
            q: Full configuration (nq).
            dq: Arm joint rates (n) [rad/s].
            momentum: World-frame centroidal momentum (nb; :data:`CENTROIDAL_ROWS`)
                [kg m/s, kg m^2/s]; None or zeros: zero momentum, and the
                zero-momentum result bit for bit.

        Returns:
            The reduced model.
        """
        model, data, nb = self.model, self.data, self.nb
        H = pin.crba(model, data, q)
        T = self._T0.copy()
        T[:nb] = -self.base_map(H)
        # T'HT = H_m: T, because the base rows H_b: T vanish at zero momentum
        M = H[nb:] @ T
        nu = T @ dq
        Cfull = pin.computeCoriolisMatrix(model, data, q, nu)
        C = T.T @ (Cfull @ T)
        rows = self._row_index
        Je = np.concatenate(
            [
                pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)[rows]
                for f in self.frame_ids
            ]
        )
        J = Je @ T
        x = self.task_coordinates()
        red = ReducedDynamics(
            M=M, C=C, J=J, x=x, T=T, nu=nu, drift=np.zeros(len(x)), momentum_bias=np.zeros(self.n)
        )
        if momentum is not None and np.any(momentum):
            # after the Jacobians and placements are read: these calls overwrite data
            s = self.momentum_offset(q, momentum)
            b1 = pin.rnea(model, data, q, nu + s, np.zeros(model.nv))
            b0 = pin.rnea(model, data, q, nu, np.zeros(model.nv))
            red.nu = nu + s
            red.drift = Je @ s
            red.momentum_bias = T.T @ (b1 - b0)
        return red

    def momentum_offset(self, q: np.ndarray, momentum: np.ndarray) -> np.ndarray:
        """The full velocity at rest arms carrying a centroidal momentum, ``s`` (nv).

        ``A_b s_b = h`` with ``A_b`` the base columns of the centroidal map at
        the root's rows (:data:`CENTROIDAL_ROWS`); arm rows zero. Because the
        zero-momentum map has ``A_b G + A_m = 0``, ``T dq + s`` carries ``h``.

        Args:
            q: Full configuration (nq).
            momentum: World-frame centroidal momentum (nb) [kg m/s, kg m^2/s].

        Returns:
            ``s``: base rates in the base frame [m/s, rad/s], then zeros.
        """
        nb = self.nb
        Ag = pin.computeCentroidalMap(self.model, self.data, q)
        rows = list(CENTROIDAL_ROWS[nb])
        s = np.zeros(self.model.nv)
        s[:nb] = np.linalg.solve(Ag[rows, :nb], np.asarray(momentum, dtype=float))
        return s

    def centroidal_momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """World-frame centroidal momentum of a full state, in the root's layout (nb).

        Args:
            q: Full configuration (nq).
            v: Full velocity (nv).

        Returns:
            Linear [kg m/s] then angular about the CoM [kg m^2/s], world axes;
            planar ``(p_x, p_y, L_z)``.
        """
        hg = pin.computeCentroidalMomentum(self.model, self.data, q, v).vector
        return np.asarray(hg[list(CENTROIDAL_ROWS[self.nb])])

    def task_coordinates(self) -> np.ndarray:
        """Task coordinates from the joint placements already in ``data``.

        Returns:
            ``x`` as described in :class:`ReducedDynamics`.
        """
        parts = []
        for f in self.frame_ids:
            oMf = pin.updateFramePlacement(self.model, self.data, f)
            parts.append(oMf.translation[self._pos_index])
            if self.orientation == "yaw":
                R = oMf.rotation
                parts.append(np.array([np.arctan2(R[1, 0], R[0, 0])]))
            elif self.orientation == "log3":
                # the loops' log (Pinocchio's log3 round-trips to ~1e-10 only, near pi)
                R = np.ascontiguousarray(oMf.rotation).reshape(1, 9)
                parts.append(rotation_vectors(R)[0])
        return np.concatenate(parts)
