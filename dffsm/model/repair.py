"""Repairing an unphysical body: the nearest rotational inertia that is physical.

Real URDFs carry inertias written with a few digits, exported from CAD with a
sign lost, or left at zero on a link someone meant to fill in later. dffsm
refuses them by default (:func:`~dffsm.model.validation.check_inertia`); with
``repair_inertia`` it replaces each such body's rotational inertia by the
nearest physical one and reports every change (:class:`InertiaRepair`).

"Nearest" is in the Frobenius norm, keeping the body's mass, its centre of mass
and its principal axes. Only the principal moments move: to the closest point
of the set where each is at least that of a small ball of the body's mass
(:data:`MIN_RADIUS`) and each pair sums to at least the third (the triangle
inequality every rigid body meets). That set is a polyhedral cone shifted by
the floor, so the nearest point is the solution of a three-variable
quadratic programme, solved exactly here by its active constraints.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .validation import check_inertia, inertia_problem, merged_links

__all__ = ["MIN_RADIUS", "InertiaRepair", "nearest_physical_inertia", "repair_inertias"]

#: The smallest body a repair makes [m]: each principal moment at least that of a solid
#: ball of the body's mass with this radius (2/5 m r^2). A point mass (all moments 0)
#: becomes that ball; a moment that was slightly negative in the file becomes at least it.
MIN_RADIUS = 0.01

# The six constraints A x >= b on the principal moments x: three floors and three
# triangle inequalities x_i + x_j - x_k >= 0.
_A = np.array(
    [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, -1.0],
        [1.0, -1.0, 1.0],
        [-1.0, 1.0, 1.0],
    ]
)


@dataclass(frozen=True)
class InertiaRepair:
    """One body whose rotational inertia a load replaced.

    Attributes:
        body: The body (its link name, as :attr:`FreeFloatingRobot.body_names`).
        joint: The joint that moves it.
        links: The URDF links merged into it.
        mass: Its mass, unchanged [kg].
        why: What was unphysical.
        before: Principal moments as loaded [kg m^2].
        after: Principal moments after the repair [kg m^2].
    """

    body: str
    joint: str
    links: tuple[str, ...]
    mass: float
    why: str
    before: tuple[float, float, float]
    after: tuple[float, float, float]

    def describe(self) -> str:
        """One line: the body, what was wrong, the moments before and after [kg m^2]."""

        def moments(values: tuple[float, ...]) -> str:
            return ", ".join(f"{v:.4g}" for v in values)

        return (
            f"{self.body} ({self.mass:g} kg): {self.why}; principal inertias "
            f"{moments(self.before)} -> {moments(self.after)} kg m^2"
        )


def _project(moments: np.ndarray, floor: float) -> np.ndarray:
    """The point of {x : A x >= b} nearest ``moments``, b = (floor, floor, floor, 0, 0, 0).

    A convex programme's optimum is the one point where some set of constraints
    holds with equality, the multipliers are non-negative and every other
    constraint holds; with three variables at most three are active, so the
    candidates are few enough to try them all.
    """
    b = np.array([floor] * 3 + [0.0] * 3)
    if np.all(_A @ moments >= b):
        return moments.copy()
    tol = 1e-12 * max(float(np.abs(moments).max()), floor)  # the input's round-off
    best, best_dist = None, np.inf
    for size in (1, 2, 3):
        for active in itertools.combinations(range(6), size):
            A = _A[list(active)]
            gram = A @ A.T
            if abs(np.linalg.det(gram)) < 1e-12:
                continue
            mu = np.linalg.solve(gram, b[list(active)] - A @ moments)
            if np.any(mu < -tol):
                continue
            x = moments + A.T @ mu
            if np.all(_A @ x >= b - tol):
                dist = float(np.sum((x - moments) ** 2))
                if dist < best_dist:
                    best, best_dist = x, dist
    if best is None:  # the set is closed, convex and not empty: some candidate is its optimum
        raise ArithmeticError(f"no projection found for principal moments {moments}")
    # the result can be far smaller than the input (a -500 moment repaired to 1e-7), so the
    # input's round-off is not small against it: put it on the set exactly, floor first
    x = np.maximum(best, floor)
    order = np.argsort(x)
    if x[order[0]] + x[order[1]] < x[order[2]]:
        x[order[2]] = x[order[0]] + x[order[1]]
    return x


def nearest_physical_inertia(mass: float, inertia: np.ndarray) -> np.ndarray:
    """The physical rotational inertia nearest ``inertia`` for a body of ``mass``.

    Args:
        mass: The body's mass, kept [kg]; zero gives zero inertia (a massless link).
        inertia: Its 3x3 rotational inertia about the CoM as loaded [kg m^2].

    Returns:
        The repaired 3x3 inertia [kg m^2]: the same principal axes, principal moments
        moved the least to be positive (at least a :data:`MIN_RADIUS` ball's) and meet
        the triangle inequality.
    """
    if mass == 0:
        return np.zeros((3, 3))
    sym = 0.5 * (inertia + inertia.T)
    moments, axes = np.linalg.eigh(sym)
    floor = 0.4 * mass * MIN_RADIUS**2
    fixed = _project(moments, floor)
    if np.array_equal(fixed, moments):
        return sym  # physical already: not rebuilt from its eigenvectors (round-off)
    out = axes @ np.diag(fixed) @ axes.T
    return 0.5 * (out + out.T)


def repair_inertias(model: pin.Model, source: str) -> tuple[InertiaRepair, ...]:
    """Replace every unphysical body inertia of ``model`` in place by the nearest physical one.

    A negative, huge or non-finite mass is no rounding error and is left for the
    checks to refuse.

    Args:
        model: The model, after fixed and locked joints were merged.
        source: Where it came from, for messages.

    Returns:
        What was changed, in joint order (empty: every body was physical).

    Raises:
        InertiaError: A body no change of its rotational inertia makes physical.
    """
    links = merged_links(model)
    out = []
    for k in range(1, model.njoints):
        Y = model.inertias[k]
        mass, inertia = float(Y.mass), np.array(Y.inertia)
        why = inertia_problem(mass, inertia)
        names = links.get(k, (model.names[k],))
        if why is None or not (0 <= mass and np.all(np.isfinite(inertia))):
            continue
        fixed = nearest_physical_inertia(mass, inertia)
        check_inertia(source, names[0], mass, fixed, names)  # a mass the repair cannot mend
        model.inertias[k] = pin.Inertia(mass, Y.lever.copy(), fixed)
        before = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
        out.append(
            InertiaRepair(
                body=names[0],
                joint=model.names[k],
                links=names,
                mass=mass,
                why=why,
                before=tuple(float(v) for v in before),  # type: ignore[arg-type]
                after=tuple(float(v) for v in np.linalg.eigvalsh(fixed)),  # type: ignore[arg-type]
            )
        )
    return tuple(out)
