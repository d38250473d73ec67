"""Simulation: the true plants and the closed loop that runs a scenario.

- :mod:`~dffsm.simulation.plant`: the Pinocchio plant (``aba``, Lie-group RK4);
- :mod:`~dffsm.simulation.mujoco_plant`: the same plant in MuJoCo, for validation;
- :mod:`~dffsm.simulation.runner`: :func:`simulate`, the object loop;
- :mod:`~dffsm.simulation.fused`: the fused loop (compiled kernels between Pinocchio calls).
"""

from .runner import SimulationDiverged, build, initial_state, simulate

__all__ = ["SimulationDiverged", "build", "initial_state", "simulate"]
