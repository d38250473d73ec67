"""Parameter sweeps: one base scenario, sampled plants, gains and controllers, many runs.

The names of the sweep in one place, for the CLI and for scripts. Each lives in
the module of its concept:

- :mod:`~dffsm.studies.spec`: the sweep file, its validation and its runs
  (:mod:`~dffsm.studies.distributions`, :mod:`~dffsm.studies.parameters`);
- :mod:`~dffsm.studies.runs`: one run and its record; :mod:`~dffsm.studies.metrics`
  its metrics;
- :mod:`~dffsm.studies.executors`: local processes or a Dask cluster;
- :mod:`~dffsm.studies.driver`: a sweep into a folder, and ``dffsm sweep``;
- :mod:`~dffsm.studies.records`, :mod:`~dffsm.studies.table`,
  :mod:`~dffsm.studies.report`, :mod:`~dffsm.studies.figures`,
  :mod:`~dffsm.studies.scenario_files`: what the folder holds.
"""

from __future__ import annotations

from .distributions import DISTRIBUTIONS, Distribution
from .driver import SweepReport, run_sweep, run_sweep_command
from .errors import SweepError
from .executors import Executor
from .metrics import RANK_METRIC, TIMING_COLUMNS, run_metrics
from .parameters import SCALE_TABLES, Parameter, amplitude_field, robot_bodies, scenario_tables
from .records import export_run
from .runs import RunTask, execute
from .scenario_files import write_scenario
from .spec import SWEEP_KEYS, SweepSpec, load_sweep, sample_seed, sweep_from_dict
from .table import load_table

__all__ = [
    "DISTRIBUTIONS",
    "RANK_METRIC",
    "SCALE_TABLES",
    "SWEEP_KEYS",
    "TIMING_COLUMNS",
    "Distribution",
    "Executor",
    "Parameter",
    "RunTask",
    "SweepError",
    "SweepReport",
    "SweepSpec",
    "execute",
    "export_run",
    "load_sweep",
    "amplitude_field",
    "load_table",
    "robot_bodies",
    "run_metrics",
    "run_sweep",
    "run_sweep_command",
    "sample_seed",
    "scenario_tables",
    "sweep_from_dict",
    "write_scenario",
]
