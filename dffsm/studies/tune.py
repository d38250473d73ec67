"""Gain tuning: the gains that minimise tracking error plus a torque penalty over sampled plants.

The names of the tuner in one place, for the CLI and for scripts:
:mod:`~dffsm.studies.gains` (which gains, their bounds),
:mod:`~dffsm.studies.objective` (the cost and the plants it averages over) and
:mod:`~dffsm.studies.search` (the optimiser and ``dffsm tune``).

The plants come from a sweep file's distributions when the scenario file has a
``[sweep]`` table, or else every body's mass and inertia ``x U(1 - spread, 1 + spread)``
on the scenario's plant. The tuned controller is ``controller``, else the sweep's
only controller, else the scenario's.
"""

from __future__ import annotations

from .controllers import all_gain_tables
from .errors import TuneError
from .gains import TunedParameter, resolve_parameters
from .objective import FAILED_COST, TORQUE_WEIGHT, plant_spec, run_cost
from .search import TuneResult, tune, tune_command

__all__ = [
    "FAILED_COST",
    "all_gain_tables",
    "TORQUE_WEIGHT",
    "TuneError",
    "TuneResult",
    "TunedParameter",
    "plant_spec",
    "resolve_parameters",
    "run_cost",
    "tune",
    "tune_command",
]
