"""Studies over many runs: robustness sweeps, gain tuning and the benchmark.

:mod:`~dffsm.studies.sweep`, :mod:`~dffsm.studies.tune`, :mod:`~dffsm.studies.bench`
(imported on use: they pull in the plotting and scheduling libraries).
"""

__all__: list[str] = []
