"""The implementations of the ``dffsm`` subcommands, grouped by what they work on.

:mod:`dffsm.cli` builds the parser and imports the module of a subcommand only when that
subcommand runs; each function in turn imports the heavy parts (numba, Pinocchio,
matplotlib) it needs only then.
"""

import time

__all__ = ["CLOCK"]

#: perf_counter() when the command line was imported and when main() began (for --timings).
CLOCK = {"imported": time.perf_counter(), "main": time.perf_counter()}
