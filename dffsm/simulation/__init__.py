"""Simulation: the true plants and the closed loop that runs a scenario.

- :mod:`~dffsm.simulation.engines.pinocchio`: the Pinocchio plant (``aba``, Lie-group RK4);
- :mod:`~dffsm.simulation.engines.mujoco`: the same plant in MuJoCo, for validation;
- :mod:`~dffsm.simulation.runner`: :func:`simulate`, the object loop;
- :mod:`~dffsm.simulation.fused`: the fused loop (compiled kernels between Pinocchio calls);
- :mod:`~dffsm.simulation.monitor`: divergence, the self-checks and the arm notices;
- :mod:`~dffsm.simulation.truth`: the true lumped disturbance, for the log.
"""

from .runner import SelfCheckFailed, SimulationDiverged, build, initial_state, simulate

__all__ = ["SelfCheckFailed", "SimulationDiverged", "build", "initial_state", "simulate"]
