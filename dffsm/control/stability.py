"""Whether a set of gains can be stable at the control rate on a given robot.

A continuous-time design says nothing about the sampled loop: a gain that
damps a 10 kg shoulder in a few ticks makes a 1 g m^2 wrist overshoot by more
than it corrects, every tick, and the run blows up within milliseconds. The
figures here are the per-tick factors of the loops each member closes, worked
out for the robot at hand from what ``dffsm check`` measures along the paths
(:class:`StabilitySample`). Each controller and observer reports its own
(:meth:`~dffsm.control.controllers.base.Controller.stability`); a plug-in
overrides that method to report its own, or reports nothing.

The figures are the textbook ones for the dominant part of each loop, linear
and decoupled, evaluated at the worst sample. Where a figure adds two terms
whose worst cases need not fall on the same direction or configuration (the
ADSC's c_2 and c_2_scaled together) it is an upper bound, and the ct-pd
figure reads the task loop through the joint-space inertia ratio: so a figure
past its bound means the loop, as linearised, grows in the worst direction,
not a proof; and a set within every bound can still fail elsewhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["StabilityFigure", "StabilitySample", "zoh_pd_radius"]


@dataclass(frozen=True)
class StabilitySample:
    """What the loops' figures depend on, measured along a scenario's paths.

    Attributes:
        h: The control period [s].
        inertia_min: Smallest eigenvalue of the nominal reduced inertia ``M0`` along
            the paths [kg m^2] (what the controller's own model holds).
        inertia_min_t: When it occurs [s].
        plant_inertia_min: Smallest eigenvalue of the plant's reduced inertia ``M*``
            along the paths [kg m^2] (what the torques actually move).
        plant_inertia_min_t: When it occurs [s].
        ratio_min: Smallest eigenvalue of ``M*^-1 M0`` along the paths [-]: how much
            the plant's inertia exceeds the model's (1 when they agree).
        ratio_max: Largest eigenvalue of ``M*^-1 M0`` along the paths [-].
        speed_max: Largest joint speed ``||dq||`` of a perfect tracker along the paths
            [rad/s].
    """

    h: float
    inertia_min: float
    inertia_min_t: float
    plant_inertia_min: float
    plant_inertia_min_t: float
    ratio_min: float
    ratio_max: float
    speed_max: float


@dataclass(frozen=True)
class StabilityFigure:
    """One loop's factor per tick, and the bound beyond which it grows.

    Attributes:
        owner: The member whose loop it is (``"adsc-smdo"``, ``"smdo"``, ...).
        name: The figure as a formula (``"c_2 h / min eig M*"``).
        value: Its value [-] (or the unit in ``unit``).
        limit: The bound: at or beyond it the loop grows (NaN: no hard bound, the
            figure is for information).
        loop: Which loop, in a few words.
        remedy: What to change when it is beyond its bound.
        unit: The figure's unit (``"-"`` for a pure number).
    """

    owner: str
    name: str
    value: float
    limit: float
    loop: str
    remedy: str = ""
    unit: str = "-"

    @property
    def unstable(self) -> bool:
        """Whether the figure is at or beyond its bound (never for a figure without one)."""
        return not math.isnan(self.limit) and not self.value < self.limit


def zoh_pd_radius(kp: float, kd: float, h: float) -> float:
    """Spectral radius of a double integrator under PD feedback held over each period.

    With ``e_ddot = u`` held at ``u_k = -kp e_k - kd e_dot_k``, one period maps
    ``(e, e_dot)`` by ``[[1 - kp h^2/2, h - kd h^2/2], [-kp h, 1 - kd h]]``;
    the loop is stable when both eigenvalues lie inside the unit circle.

    Args:
        kp: Stiffness [1/s^2].
        kd: Damping [1/s].
        h: Period [s].

    Returns:
        The largest eigenvalue magnitude [-].
    """
    step = np.array([[1.0 - kp * h * h / 2, h - kd * h * h / 2], [-kp * h, 1.0 - kd * h]])
    return float(np.abs(np.linalg.eigvals(step)).max())
