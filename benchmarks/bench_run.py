"""Where the wall time of ``dffsm run`` goes, over several runs, with and without figures.

    python benchmarks/bench_run.py [--runs 5] [--scenario sims/paper.toml]

Runs ``dffsm run SCENARIO --timings`` (and the same with ``--no-plots``) in
fresh processes, alternating the two, after one run that fills the kernel
cache, and prints each phase's median and range [s], and the whole process
against the loop's own time (``total / loop_s``, the figure issue 13 sets
targets for: 2.8x with figures, 2.2x without). The machine should be quiet:
the figures are drawn on the second core.
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROW = re.compile(r"^  (\S.*?)\s{2,}(-?[0-9.]+)")


def _timings(scenario: str, out: Path, plots: bool, extra: list[str]) -> dict[str, float]:
    """One ``dffsm run --timings``: its phases [s] by label, and ``ratio``."""
    cmd = [sys.executable, "-m", "dffsm.cli", "run", scenario, "--out", str(out), "--timings"]
    cmd += extra
    if not plots:
        cmd.append("--no-plots")
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stderr}")
    rows: dict[str, float] = {}
    for line in done.stdout.split("timings [s]:", 1)[-1].splitlines():
        match = ROW.match(line)
        if match:
            rows[match.group(1)] = float(match.group(2))
    rows["ratio"] = rows["total, before exit"] / rows["control loop (loop_s)"]
    return rows


def _spread(values: list[float]) -> str:
    return f"{statistics.median(values):6.3f} ({min(values):.3f}-{max(values):.3f})"


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table.

    Args:
        argv: Command-line arguments (default: ``sys.argv[1:]``).

    Returns:
        Exit status.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="runs of each kind (default 5)")
    parser.add_argument("--scenario", default="sims/paper.toml")
    parser.add_argument("--duration", type=float, help="override the scenario's [s]")
    args = parser.parse_args(argv)
    extra = [] if args.duration is None else ["--duration", str(args.duration)]
    with tempfile.TemporaryDirectory() as tmp:
        _timings(args.scenario, Path(tmp) / "warm", False, extra)  # the kernel cache
        runs: dict[bool, list[dict[str, float]]] = {True: [], False: []}
        for k in range(args.runs):
            for plots in (True, False):
                runs[plots].append(_timings(args.scenario, Path(tmp) / f"{plots}{k}", plots, extra))
    labels = list(runs[True][0])
    print(f"{args.scenario}, {args.runs} runs each: median (min-max) [s]")
    print(f"  {'phase':<32s} {'with figures':<24s} --no-plots")
    for label in labels:
        values = [[r[label] for r in runs[p] if label in r] for p in (True, False)]
        cells = [_spread(v) if v else "" for v in values]
        shown = "total / loop_s" if label == "ratio" else label
        print(f"  {shown:<32s} {cells[0]:<24s} {cells[1]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
