"""Self-checks of a loaded robot: residuals of the model's identities at random states.

``dffsm info`` prints these so a user who swaps in another URDF sees at once
whether the reduced model holds for it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..params import check_count
from .robot import FreeFloatingRobot

__all__ = ["SelfCheck", "self_check"]


@dataclass
class SelfCheck:
    """Worst residuals over the sampled states (all should be near round-off).

    Attributes:
        samples: Number of random states.
        symmetry: max |M - M'| / max |M|.
        min_eigenvalue: Smallest eigenvalue of M over the samples [kg m^2].
        skew: max |S + S'| / max |C| with S = dM/dt - 2C (finite differences, ~1e-8).
        aba: max |M ddq + C dq - tau| with ddq from ``pin.aba`` [N m].
        jacobian: max |J dq - dx/dt| (finite differences, ~1e-8) [m/s].
        momentum: max |H_b: T dq| [kg m/s, kg m^2/s].
        regressor: max |Y_k theta_k - x_dot| [m/s] (NaN if the joints are not revolute).
        j_hat: max |J_hat(theta_k) - J| (NaN if the joints are not revolute).
    """

    samples: int
    symmetry: float
    min_eigenvalue: float
    skew: float
    aba: float
    jacobian: float
    momentum: float
    regressor: float
    j_hat: float


#: The most random states of a self-check (one costs a few milliseconds on the paper robot).
MAX_CHECK_SAMPLES = 100_000


def self_check(robot: FreeFloatingRobot, samples: int = 20, seed: int = 0) -> SelfCheck:
    """Residuals of the reduced model's identities at seeded random states.

    Args:
        robot: The robot.
        samples: Number of random states.
        seed: Seed of the states.

    Returns:
        The worst residuals.

    Raises:
        InvalidParameterError: If ``samples`` is not in 1..100000 or ``seed`` not in
            0..2^63 - 1.
    """
    from ..exceptions import UnsupportedJointError

    check_count("samples", samples, 1, MAX_CHECK_SAMPLES, "each takes milliseconds")
    check_count("seed", seed, 0, 2**63 - 1)
    rng = np.random.default_rng(seed)
    worst = dict.fromkeys(("symmetry", "skew", "aba", "jacobian", "momentum"), 0.0)
    worst_kin = {"regressor": 0.0, "j_hat": 0.0}
    min_eig = np.inf
    h = 1e-6
    try:
        theta: np.ndarray | None = robot.kinematic_parameters()
    except UnsupportedJointError:
        theta = None
    p, r = len(robot.pos_rows), len(robot.task_rows)
    n_ee = len(robot.end_effectors)
    for _ in range(samples):
        q = robot.random_configuration(rng)
        dq = rng.standard_normal(robot.n)
        tau = rng.standard_normal(robot.n)
        red = robot.reduced_dynamics(q, dq)
        worst["symmetry"] = max(worst["symmetry"], _rel(red.M - red.M.T, red.M))
        min_eig = min(min_eig, float(np.linalg.eigvalsh(0.5 * (red.M + red.M.T)).min()))
        qp = pin.integrate(robot.model, q, h * red.nu)
        qm = pin.integrate(robot.model, q, -h * red.nu)
        Mdot = (robot.reduced_dynamics(qp, dq).M - robot.reduced_dynamics(qm, dq).M) / (2 * h)
        S = Mdot - 2 * red.C
        worst["skew"] = max(worst["skew"], _rel(S + S.T, red.C))
        a = robot.forward_dynamics(q, red.nu, tau)
        worst["aba"] = max(worst["aba"], _abs(red.M @ a[robot.nb :] + red.C @ dq - tau))
        xdot = (robot.task_position(qp) - robot.task_position(qm)) / (2 * h)
        pos = [e * r + i for e in range(n_ee) for i in range(p)]
        worst["jacobian"] = max(worst["jacobian"], _abs((red.J @ dq - xdot)[pos]))
        worst["momentum"] = max(worst["momentum"], _abs(robot.base_momentum(q, red.nu)))
        if theta is not None:
            Y = robot.kinematic_regressor(q, red.nu)
            worst_kin["regressor"] = max(
                worst_kin["regressor"], _abs(Y @ theta - (red.J @ dq)[pos])
            )
            worst_kin["j_hat"] = max(worst_kin["j_hat"], _abs(robot.J_hat(q, theta) - red.J))
    if theta is None:
        worst_kin = {"regressor": float("nan"), "j_hat": float("nan")}
    return SelfCheck(samples=samples, min_eigenvalue=min_eig, **worst, **worst_kin)


def _abs(a: np.ndarray) -> float:
    return float(np.abs(a).max())


def _rel(a: np.ndarray, ref: np.ndarray) -> float:
    return float(np.abs(a).max() / max(np.abs(ref).max(), 1e-300))
