"""The true plant's engines, one module each (:data:`dffsm.registry.ENGINES`).

- :mod:`~dffsm.simulation.engines.base`: what every engine shares (:class:`PlantBase`);
- :mod:`~dffsm.simulation.engines.pinocchio`: ``aba`` and Lie-group RK4, the fused loop's;
- :mod:`~dffsm.simulation.engines.mujoco`: MuJoCo on the exported MJCF, for validation.
"""
