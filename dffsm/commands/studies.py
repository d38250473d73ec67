"""The ``bench``, ``sweep`` and ``tune`` commands: studies over many runs."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

__all__ = ["bench", "sweep", "tune"]


def bench(args: argparse.Namespace) -> int:
    """``dffsm bench``: the cost per control step of the loops.

    Args:
        args: The parsed command line.

    Returns:
        Exit status: 0.
    """
    from ..files import write_atomic
    from ..studies.bench import format_report, run_benchmark

    report = run_benchmark(
        args.scenario,
        steps=args.steps,
        repeat=args.repeat,
        scaling=not args.no_scaling,
        plugin=args.plugin,
    )
    print(format_report(report))
    if args.json:
        text = json.dumps(report, indent=2) + "\n"
        write_atomic(Path(args.json), lambda fh: fh.write(text))
        print(f"wrote {args.json}")
    return 0


def sweep(args: argparse.Namespace) -> int:
    """``dffsm sweep``: a Monte Carlo robustness study, or one run's replay file.

    Args:
        args: The parsed command line.

    Returns:
        Exit status of the sweep (0 for a replay file).
    """
    from ..studies.sweep import export_run, run_sweep_command

    if args.replay:
        # beside the sweep's own files by default, not in whatever folder the shell is in
        target = Path(args.replay_to or Path(args.out) / "replays" / f"{args.replay}.toml")
        path = export_run(args.out, args.replay, target, make_parent=args.replay_to is None)
        print(f"wrote {path}; replay it with: dffsm run {path} --out out/{args.replay}")
        return 0
    return run_sweep_command(
        args.sweep,
        args.out,
        samples=args.samples,
        duration=args.duration,
        seed=args.seed,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        quiet=args.quiet,
    )


def tune(args: argparse.Namespace) -> int:
    """``dffsm tune``: tune gains with an optimiser over sampled plants.

    Args:
        args: The parsed command line.

    Returns:
        Exit status of the tuning.
    """
    from ..studies.tune import tune_command

    return tune_command(
        args.scenario,
        args.params,
        args.budget,
        args.out,
        plants=args.plants,
        spread=args.spread,
        duration=args.duration,
        seed=args.seed,
        workers=args.workers,
        scheduler=args.scheduler,
        controller=args.controller,
        quiet=args.quiet,
        metric=args.metric,
        max_torque=args.max_torque,
        torque_weight=args.torque_weight,
        span=args.span,
    )
