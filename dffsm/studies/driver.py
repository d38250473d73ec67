"""Running a sweep into a folder, and the ``dffsm sweep`` command.

Every run is the ordinary :func:`~dffsm.simulation.simulate` of a fully resolved
scenario, with the seed ``sample_seed(seed, i)``. The output folder holds:

- ``runs/<run id>.json``: one record per finished run, written atomically as it
  completes (values, metrics, status and error, the resolved scenario);
- ``sweep.csv``: one row per run (CSV: a few hundred rows need no columnar format,
  and every tool reads it); floats are written with ``repr``, so they read back exactly;
- ``summary.md``: statistics per controller and the worst runs;
- ``errors_box.png`` and ``errors_cdf.png``: the error distribution per controller;
- ``worst/<run id>.toml``: the worst runs as scenario files, for ``dffsm run``;
- ``sweep.json``: the sweep's fingerprint and the timing of each invocation.

Runs go to local processes (:class:`concurrent.futures.ProcessPoolExecutor`,
spawn) or to a Dask cluster (``scheduler="tcp://HOST:PORT"``, needs
``dask.distributed``: ``pip install 'dffsm[sweep]'``). With ``resume`` the runs
that have a record are skipped; since the values of sample ``i`` depend only on
``(seed, i)``, the resumed sweep is the same as an uninterrupted one. A run that
fails (an invalid sampled value, a divergence, any exception) is recorded with
its error; the others go on.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from collections.abc import Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..files import folder_lock, make_folder, write_atomic
from .executors import Executor
from .figures import error_plots
from .metrics import RANK_METRIC
from .records import done_runs, folder_state, load_records, write_json, write_record
from .report import summary_markdown, worst_runs
from .runs import RunTask
from .scenario_files import write_worst
from .spec import SweepSpec, load_sweep
from .table import write_table

__all__ = ["SweepReport", "run_sweep", "run_sweep_command"]


@dataclass(frozen=True)
class SweepReport:
    """What one invocation of a sweep did.

    Attributes:
        out: The output folder.
        total: Runs in the sweep.
        finished: Runs with a record (now).
        new: Runs done by this invocation.
        skipped: Runs skipped because they had a record (``resume``).
        lost: Runs lost to a dead worker or an interruption (no record; resume reruns them).
        status: Status -> number of runs with a record.
        wall_s: Wall time of this invocation's runs [s].
        slots: Runs that could go on at once.
        run_time_s: Sum of this invocation's run times (build + simulate) [s].
        interrupted: Whether it was interrupted.
    """

    out: Path
    total: int
    finished: int
    new: int
    skipped: int
    lost: int
    status: Mapping[str, int]
    wall_s: float
    slots: int
    run_time_s: float
    interrupted: bool = False

    @property
    def runs_per_minute(self) -> float:
        """Runs this invocation finished per minute of its wall time (NaN if none passed)."""
        return 60.0 * self.new / self.wall_s if self.wall_s > 0 else float("nan")

    @property
    def overhead(self) -> float:
        """Share of the busy slots' time not spent in runs: ``1 - sum(run) / (wall x slots)``.

        Only slots that had a run count (``min(slots, new)``).
        """
        busy = min(self.slots, self.new)
        if busy == 0 or self.wall_s <= 0:
            return float("nan")
        return 1.0 - self.run_time_s / (self.wall_s * busy)

    @property
    def complete(self) -> bool:
        """Whether every run has a record."""
        return self.finished == self.total


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    quiet: bool = False,
    plots: bool = True,
) -> SweepReport:
    """Run a sweep into a folder (see the module's docstring for what it holds).

    Args:
        spec: The sweep.
        out: Output folder.
        workers: Local processes (None: every core; 0: in this process).
        scheduler: Dask scheduler address, instead of local processes.
        resume: Skip the runs that have a record (the folder must hold the same sweep).
        quiet: No line per run on stderr.
        plots: Draw the PNG figures.

    Returns:
        What was done.

    Raises:
        SweepError: If the folder holds another sweep (or runs, without ``resume``).
        OutputError: If the folder or a file in it cannot be written.
    """
    executor = Executor(workers, scheduler)  # checks the options before the folder is made
    out = make_folder(out)
    with folder_lock(out, "dffsm sweep"):
        return _sweep_into(spec, out, executor, resume, quiet, plots)


def _sweep_into(
    spec: SweepSpec,
    out: Path,
    executor: Executor,
    resume: bool,
    quiet: bool,
    plots: bool,
) -> SweepReport:
    """:func:`run_sweep` once the output folder is held."""
    state = folder_state(spec, out, resume)
    tasks = spec.tasks()
    # empty unless resuming: folder_state refuses records otherwise
    done, bad = done_runs(out, state["fingerprint"]["hash"])
    pending = [t for t in tasks if t.run_id not in done]
    if bad and not quiet:
        for path in bad:
            print(
                f"sweep: {path.relative_to(out)} is not a whole record of this sweep "
                "(cut short, or edited); that run is done again",
                file=sys.stderr,
            )
    skipped = len(tasks) - len(pending)
    write_json(out / "sweep.json", state)
    start = time.perf_counter()
    with executor as ex:
        slots = ex.slots
        if not quiet:
            print(
                f"sweep: {len(tasks)} runs ({skipped} already done) on {ex.description}",
                file=sys.stderr,
                flush=True,
            )
        progress = _Progress(out, state["fingerprint"]["hash"], skipped, len(tasks), quiet)
        try:
            for task, rec in ex.run(pending):
                progress.record(task, rec)
        except KeyboardInterrupt:
            progress.interrupted = ex.abort = True
    wall = time.perf_counter() - start
    records = load_records(out, tasks)
    report = SweepReport(
        out=out,
        total=len(tasks),
        finished=len(records),
        new=progress.new,
        skipped=skipped,
        lost=len(tasks) - len(records) if progress.interrupted else progress.lost,
        status=_status_counts(records),
        wall_s=wall,
        slots=slots,
        run_time_s=progress.run_time,
        interrupted=progress.interrupted,
    )
    state["invocations"].append(_invocation(report, executor.scheduler))
    write_json(out / "sweep.json", state)
    _write_outputs(spec, out, records, plots=plots and not report.interrupted)
    return report


class _Progress:
    """Writes each finished run's record and counts what this invocation did."""

    def __init__(self, out: Path, fingerprint: str, skipped: int, total: int, quiet: bool) -> None:
        self.out, self.fingerprint, self.quiet = out, fingerprint, quiet
        self.skipped, self.total = skipped, total
        self.new, self.lost, self.run_time, self.interrupted = 0, 0, 0.0, False

    def record(self, task: RunTask, rec: dict[str, Any] | Exception) -> None:
        if isinstance(rec, Exception):
            self.lost += 1
            if not self.quiet:
                print(
                    f"  {task.run_id}: lost ({rec!r}); rerun with --resume{self._hint(rec)}",
                    file=sys.stderr,
                )
            return
        rec["fingerprint"] = self.fingerprint
        write_record(self.out, rec)
        self.new += 1
        self.run_time += float(rec["run_time_s"])
        if not self.quiet:
            _progress_line(rec, self.skipped + self.new, self.total)

    def _hint(self, exc: Exception) -> str:
        if isinstance(exc, BrokenProcessPool) and self.lost == 1:
            return (
                " (a worker process died; a script that runs a sweep must "
                'guard it with `if __name__ == "__main__":`, as the '
                "workers are spawned)"
            )
        return ""


def _progress_line(rec: Mapping[str, Any], k: int, n: int) -> None:
    metric = rec["metrics"].get(RANK_METRIC)
    err = f"rms {1e3 * metric:9.3f} mm" if metric is not None else " " * 16
    tail = f"  {rec['error']}" if rec["error"] else ""
    print(
        f"[{k:>{len(str(n))}d}/{n}] {rec['run_id']:<20s} {rec['status']:<8s} {err} "
        f"{rec['run_time_s']:7.2f} s{tail}",
        file=sys.stderr,
        flush=True,
    )


def _status_counts(records: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    status: dict[str, int] = {}
    for rec in records:
        status[rec["status"]] = status.get(rec["status"], 0) + 1
    return status


def _invocation(report: SweepReport, scheduler: str | None) -> dict[str, Any]:
    """The entry of ``sweep.json``'s ``invocations`` for this run of the sweep."""
    return {
        "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "executor": "dask" if scheduler else "local",
        "slots": report.slots,
        "new": report.new,
        "skipped": report.skipped,
        "lost": report.lost,
        "wall_s": report.wall_s,
        "run_time_s": report.run_time_s,
        "runs_per_minute": report.runs_per_minute,
        "overhead": report.overhead,
    }


def _write_outputs(
    spec: SweepSpec, out: Path, records: Sequence[Mapping[str, Any]], *, plots: bool
) -> None:
    write_table(spec, out, records)
    worst = worst_runs(records, spec.worst)
    write_worst(out, spec.source, worst)
    summary = summary_markdown(spec, records, worst)
    write_atomic(out / "summary.md", lambda fh: fh.write(summary))
    if plots and records:
        error_plots(out, records)


def run_sweep_command(
    path: str | Path,
    out: str | Path,
    samples: int | None = None,
    duration: float | None = None,
    seed: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    *,
    quiet: bool = False,
) -> int:
    """``dffsm sweep SWEEP.toml --out DIR [--samples N] [--duration S] [--seed K] ...``.

    Args:
        path: The sweep file.
        out: Output folder.
        samples: Override ``sweep.samples``.
        duration: Override the run length [s].
        seed: Override ``sweep.seed``.
        workers: Local worker processes (None: every core; 0: in this process).
        scheduler: Dask scheduler address (``tcp://HOST:PORT``) instead of local processes.
        resume: Finish an interrupted sweep in ``out``, skipping the runs it has.
        quiet: No line per run.

    Returns:
        0 when every run has a record (failed runs included), 1 when some runs were
        lost (resume them), 130 when interrupted.

    Raises:
        SweepError: On an invalid sweep file, override or output folder.
    """
    spec = load_sweep(path).with_overrides(samples=samples, duration=duration, seed=seed)
    # SIGTERM (a batch system's stop, `kill`) stops like Ctrl-C: the finished runs are kept
    # and the workers are shut down, so that --resume goes on from there
    from ..simulation.interrupts import on_signal  # marked as a signal: see runs.execute

    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, on_signal) if main else None
    try:
        report = run_sweep(
            spec, out, workers=workers, scheduler=scheduler, resume=resume, quiet=quiet
        )
    finally:
        if main:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
    _print_report(report)
    if report.interrupted:
        print(f"interrupted: finish with --resume (--out {report.out})", file=sys.stderr)
        return 130
    return 0 if report.complete else 1


def _print_report(report: SweepReport) -> None:
    counts = ", ".join(f"{n} {s}" for s, n in sorted(report.status.items()))
    print(
        f"{report.finished}/{report.total} runs recorded ({counts or 'none'}); "
        f"{report.new} new, {report.skipped} resumed, {report.lost} lost"
    )
    if report.new:
        print(
            f"{report.new} runs in {report.wall_s:.1f} s on {report.slots} slots: "
            f"{report.runs_per_minute:.1f} runs/min; run time {report.run_time_s:.1f} s, "
            f"sweep overhead {100 * report.overhead:.1f} % of wall x slots"
        )
    if report.interrupted:
        print(f"wrote sweep.csv and summary.md of the finished runs to {report.out}")
    else:
        print(f"wrote sweep.csv, summary.md, errors_*.png and worst/*.toml to {report.out}")
