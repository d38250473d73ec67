"""Command-line interface of dffsm.

Subcommands: ``info``, ``check``, ``list``, ``run``, ``compare``, ``plot``, ``view``, ``export``,
``export-mjcf``, ``bench``, ``sweep`` and ``tune``. Each imports only what it uses.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import traceback
import warnings
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .control import registry
from .exceptions import DffsmError

if TYPE_CHECKING:
    from .model.robot import FreeFloatingRobot
    from .results import Result as _Result

__all__ = ["main"]

#: perf_counter() when this module was imported and when main() began (for --timings).
_CLOCK = {"imported": time.perf_counter(), "main": time.perf_counter()}

#: Kernel warm-up beyond this [s] was a compile (loading them from numba's cache takes <1 s).
COMPILE_NOTICE_S = 3.0


def _xacro_pairs(items: Sequence[str]) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise DffsmError(f"--arg takes NAME=VALUE, got {item!r}")
        out[key] = value
    return out


def _locks(items: Sequence[str]) -> dict[str, float] | list[str]:
    """``--lock NAME`` (at 0) or ``--lock NAME=VALUE`` [rad or m], repeatable."""
    pairs = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            pairs[name] = float(value) if sep else 0.0
        except ValueError:
            raise DffsmError(f"--lock takes NAME or NAME=VALUE, got {item!r}") from None
    return pairs


def _load(args: argparse.Namespace) -> tuple[FreeFloatingRobot, str]:
    """The robot of ``info``/``export-mjcf``, and how its end effectors were chosen."""
    from .exceptions import EndEffectorError
    from .model.robot import load_robot

    given = tuple(s for s in args.end_effectors.split(",") if s) or None
    kwargs = {
        "root": args.root,
        "task": getattr(args, "task", "position"),
        "xacro_args": _xacro_pairs(args.arg) or None,
        "locked_joints": _locks(args.lock),
    }
    try:
        return load_robot(args.robot, end_effectors=given, **kwargs), ""
    except EndEffectorError as exc:
        if exc.given or exc.suggestion is None:
            raise
        # no names and no a_ee/b_ee, but one leaf per arm: those are the tools
        robot = load_robot(args.robot, end_effectors=exc.suggestion, **kwargs)
        return robot, " (not given: the leaf frame of each arm; --end-effectors to choose)"


def _info(args: argparse.Namespace) -> int:
    from .model.checks import self_check
    from .model.onboard import root_note, tool_frame_candidates

    robot, ee_note = _load(args)
    check = self_check(robot, samples=args.samples, seed=args.seed)
    theta_note = _theta_note(robot)
    if args.json:
        report = {
            "source": robot.source,
            "root": robot.root,
            "root_chosen": root_note(args.root, str(args.robot)),
            "task": robot.task,
            "dof": {"base": robot.nb, "arms": robot.n, "task": robot.m},
            "joints": list(robot.joint_names),
            "bodies": [{"name": b.name, "joint": b.joint, "mass_kg": b.mass} for b in robot.bodies],
            "end_effectors": list(robot.end_effectors),
            "tool_frames": tool_frame_candidates(robot.model),
            "total_mass_kg": robot.total_mass,
            "self_check": asdict(check),
        }
        print(json.dumps(report, indent=2))
        return 0
    print(f"robot        {robot.source}")
    chosen = root_note(args.root, str(args.robot))
    print(f"root joint   {robot.root} ({robot.nb} base DoF; {chosen})")
    print(f"task         {robot.task} ({robot.m} rows)")
    print(f"arm joints   {robot.n}: {', '.join(robot.joint_names)}")
    if args.lock:
        print(f"locked       {', '.join(args.lock)}")
    print(f"end effectors {', '.join(robot.end_effectors)}{ee_note}")
    print("bodies")
    for b in robot.bodies:
        print(f"  {b.name:<28s} {b.mass:10.4f} kg   (joint {b.joint})")
    print(f"total mass   {robot.total_mass:.4f} kg")
    print(f"kinematic parameters theta_k: {theta_note}")
    print(f"self-checks on {check.samples} random states (seed {args.seed}), worst residual:")
    rows = [
        ("M symmetry (relative)", check.symmetry, ""),
        ("M smallest eigenvalue", check.min_eigenvalue, "kg m^2"),
        ("dM/dt - 2C skew (relative, FD)", check.skew, ""),
        ("M ddq + C dq - tau vs aba", check.aba, "N m"),
        ("J dq - dx/dt (FD)", check.jacobian, "m/s"),
        ("base momentum of T dq", check.momentum, "kg m/s | kg m^2/s"),
        ("Y_k theta_k - x_dot", check.regressor, "m/s"),
        ("J_hat(theta_k) - J", check.j_hat, ""),
    ]
    for label, value, unit in rows:
        shown = f"{value:10.3e} {unit}" if value == value else "       n/a (no theta_k, above)"
        print(f"  {label:<34s} {shown}")
    return 0


def _theta_note(robot: FreeFloatingRobot) -> str:
    """The size of ``theta_k``, or why there is none."""
    from .exceptions import UnsupportedJointError

    try:
        return str(robot.kinematic_parameters().size)
    except UnsupportedJointError as exc:
        return f"n/a: {exc}"


def _run(args: argparse.Namespace) -> int:
    fmt, dpi = _figure_options(args)
    # the figure process first, before numba and Pinocchio are imported: it forks cheaply
    # and imports matplotlib on the other core while this one builds the model and runs
    worker = None if args.no_plots else _figure_worker()
    try:
        return _run_with(args, worker, fmt, dpi)
    finally:
        if worker is not None:
            worker.close()


def _figure_worker() -> Any:
    from .playback.worker import FigureWorkers

    return FigureWorkers()


def _figure_options(args: argparse.Namespace) -> tuple[str, float]:
    from .playback.figkit import check_dpi, check_format

    return check_format(args.format), check_dpi(args.dpi)


def _run_with(args: argparse.Namespace, worker: Any, fmt: str, dpi: float) -> int:
    from .scenario import load_scenario
    from .simulation.runner import SimulationDiverged, simulate

    scenario = _with_log_every(load_scenario(args.scenario), args.log_every)
    out = _output_folder(args.out)
    if worker is not None:
        worker.prepare(scenario.to_dict())
    clock = {"start": time.perf_counter()}
    try:
        result = simulate(
            scenario,
            controller=args.controller,
            duration=args.duration,
            seed=args.seed,
            progress=not args.quiet and sys.stderr.isatty(),
        )
    except SimulationDiverged as exc:
        # keep what there is: the arrays up to the blow-up and their plots
        if len(exc.result.t):
            try:
                written = _write_run(exc.result, out, worker, fmt, dpi, clock)
            except DffsmError as fig_exc:  # the divergence is the news, not the figures
                written = [out / "result.npz", out / "summary.json"]
                print(f"no figures of the partial result: {fig_exc}", file=sys.stderr)
            if args.html:
                try:
                    written.append(_write_html(exc.result, args.html))
                except DffsmError as html_exc:
                    print(f"no HTML animation of the partial result: {html_exc}", file=sys.stderr)
            print(f"partial result written to {out}: {', '.join(p.name for p in written)}")
        raise
    clock["simulated"] = time.perf_counter()
    written = _write_run(result, out, worker, fmt, dpi, clock)
    if args.html:
        written.append(_write_html(result, args.html))
    summary = result.summary()
    _print_summary(summary)
    print(f"wrote {', '.join(p.name for p in written)} to {out}")
    if args.timings:
        print(_timings(summary, clock, worker))
    return 0


def _write_run(
    result: _Result, out: Path, worker: Any, fmt: str, dpi: float, clock: dict[str, float]
) -> list[Path]:
    """Write the result, then have the figure processes draw it, and wait for them."""
    written = result.save(out)
    clock["saved"] = time.perf_counter()
    if worker is not None:
        worker.submit(result, out, fmt, dpi)
        written += worker.wait()
    clock["figures"] = time.perf_counter()
    return written


def _print_summary(summary: dict[str, Any]) -> None:
    from .simulation.checks import describe as describe_event

    for event in summary.get("events", []):
        print(f"notice: {describe_event(event)}")
    if summary.get("events_not_listed"):
        print(f"notice: {summary['events_not_listed']} more events (not listed in summary.json)")
    short = summary["simulated_time_s"] <= summary["transient_s"]
    for ee, err in summary["tracking_error_m"].items():
        after = (
            " (the run is shorter than the transient)"
            if short
            else f", after {summary['transient_s']:g} s {1e3 * err['rms_after_transient']:.3f} mm "
            f"(max {1e3 * err['max_after_transient']:.3f} mm)"
        )
        print(f"{ee}: RMS error {1e3 * err['rms']:.3f} mm{after}")
    print(
        f"max |tau| {summary['max_abs_tau_Nm']:.4g} N m, max |momentum| "
        f"{summary['max_abs_momentum']:.3g}, real-time factor {summary['real_time_factor']:.2f}x "
        f"({'fused' if summary.get('loop') == 'fast' else 'object'} loop)"
    )
    if summary["kernels_s"] > COMPILE_NOTICE_S:
        print(
            f"compiled the kernels in {summary['kernels_s']:.1f} s (the first run of this "
            "robot shape, or of a new install; cached on disk for the next runs)"
        )


def _process_age() -> float:
    """Seconds since this process started (from /proc on Linux; else since dffsm.cli loaded)."""
    try:
        ticks = os.sysconf("SC_CLK_TCK")
        with open("/proc/self/stat") as fh:
            started = int(fh.read().rsplit(")", 1)[1].split()[19]) / ticks
        with open("/proc/uptime") as fh:
            return float(fh.read().split()[0]) - started
    except (OSError, ValueError, IndexError):
        return time.perf_counter() - _CLOCK["imported"]


def _timings(summary: dict[str, Any], clock: dict[str, float], worker: Any) -> str:
    """Where the run's wall time went [s], as ``dffsm run --timings`` prints it."""
    total, now = _process_age(), time.perf_counter()
    loop, startup = summary["loop_s"], summary["startup_s"]
    simulate_s = clock["simulated"] - clock["start"]
    rows = [
        ("interpreter and imports", total - (now - _CLOCK["main"])),
        ("scenario, figure process", clock["start"] - _CLOCK["main"]),
        ("model and kernels", startup),
        ("control loop (loop_s)", loop),
        ("rest of simulate", simulate_s - startup - loop),
        ("result.npz and summary.json", clock["saved"] - clock["simulated"]),
        ("waiting for the figures", clock["figures"] - clock["saved"]),
        ("printing", now - clock["figures"]),
    ]
    lines = ["timings [s]:"]
    lines += [f"  {label:<30s} {value:7.3f}" for label, value in rows]
    if worker is not None:
        lines.append(f"  {'(figures, drawn in parallel)':<30s} {worker.draw_s:7.3f}")
    lines.append(f"  {'total, before exit':<30s} {total:7.3f}  ({total / loop:.2f}x loop_s)")
    return "\n".join(lines)


def _with_log_every(scenario: Any, log_every: int | None) -> Any:
    """The scenario with ``--log-every`` applied (checked with the rest of ``[control]``)."""
    return scenario if log_every is None else scenario.with_control(log_every=log_every)


def _output_folder(path: str) -> Path:
    """Create the output folder up front, so a bad path fails before a long run."""
    from .results import make_folder

    return make_folder(path)


def _write_html(result: _Result, path: str) -> Path:
    from .playback.viz import to_html

    return to_html(result, path)


def _view(args: argparse.Namespace) -> int:
    from .playback.viz import show
    from .results import load_result

    result = load_result(args.dir)
    show(result, speed=args.speed, loop=args.loop, fps=args.fps, port=args.port, block=True)
    return 0


def _plot(args: argparse.Namespace) -> int:
    from .playback.plots import figure_names, save_all
    from .results import load_result

    fmt, dpi = _figure_options(args)
    result = load_result(args.dir)
    only = [s for s in args.only.split(",") if s] or None
    if only is not None:
        from .exceptions import InvalidOptionError

        has = figure_names(result)
        for name in only:
            if name not in has:
                raise InvalidOptionError("figure", name, has)
    out = _output_folder(args.out or args.dir)
    written = save_all(result, out, fmt=fmt, dpi=dpi, only=only)
    print(f"wrote {', '.join(p.name for p in written)} to {out}")
    return 0


def _export(args: argparse.Namespace) -> int:
    from .playback.viz import frame_indices, to_html
    from .results import load_result

    result = load_result(args.dir)
    path = to_html(result, args.html, fps=args.fps, speed=args.speed, loop=args.loop)
    frames = len(frame_indices(result.t, args.fps, args.speed))
    print(
        f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, {frames} frames at {args.fps:g} fps, "
        f"speed x{args.speed:g}); open it in any browser, offline"
    )
    return 0


def _compare(args: argparse.Namespace) -> int:
    from .control import registry
    from .playback.plots import compare_errors, comparison_table
    from .results import Result, write_atomic
    from .scenario import load_scenario
    from .simulation.runner import SimulationDiverged, simulate

    scenario = _with_log_every(load_scenario(args.scenario), args.log_every)
    names = [c for c in args.controllers.split(",") if c]
    for name in names:
        if name not in registry.CONTROLLERS and not registry.is_plugin_spec(name):
            from .exceptions import InvalidOptionError

            valid = [*registry.names("controller"), "path/to/file.py:Class"]
            raise InvalidOptionError("controller", name, valid)
    out = _output_folder(args.out)
    results: dict[str, Result] = {}
    for name in names:
        print(f"running {name} ...", flush=True)
        try:
            result = simulate(
                scenario,
                controller=name,
                duration=args.duration,
                seed=args.seed,
                progress=not args.quiet and sys.stderr.isatty(),
            )
        except SimulationDiverged as exc:
            # the others still run; this one's table row covers the time before the blow-up
            print(f"{name}: {exc}", file=sys.stderr)
            result = exc.result
            if not len(result.t):
                continue
        result.save(out / name)
        diverged = result.info.get("diverged")
        results[f"{name} (diverged {diverged})" if diverged else name] = result
    if not results:
        raise DffsmError("every controller diverged at the first tick; nothing to compare")
    markdown, csv_text = comparison_table(results)
    write_atomic(out / "comparison.md", lambda fh: fh.write(markdown))
    write_atomic(out / "comparison.csv", lambda fh: fh.write(csv_text))
    fmt, dpi = _figure_options(args)
    figure = compare_errors(results, out / f"errors.{fmt}", dpi)
    print(markdown)
    print(
        f"wrote comparison.md, comparison.csv, {figure.name} and one folder per controller to {out}"
    )
    return 0


def _check(args: argparse.Namespace) -> int:
    from .scenario import load_scenario
    from .simulation.check import check_scenario, format_check

    scenario = load_scenario(args.scenario)
    if args.duration is not None:
        scenario = scenario.with_control(duration=args.duration)
    report = check_scenario(scenario, samples=args.samples)
    print(format_check(report))
    return 1 if report.problems else 0


def _export_mjcf(args: argparse.Namespace) -> int:
    from .model.mjcf import export_mjcf_command

    robot, ee_note = _load(args)
    if ee_note:
        print(f"end effectors {', '.join(robot.end_effectors)}{ee_note}")
    return export_mjcf_command(robot, args.output)


def _list(args: argparse.Namespace) -> int:
    families = {
        kind: {name: entry.summary for name, entry in family.items()}
        for kind, family in registry.FAMILIES.items()
    }
    if args.json:
        print(json.dumps(families, indent=2))
        return 0
    for kind, family in families.items():
        print(f"{kind}s:")
        for name, summary in family.items():
            print(f"  {name:<16s} {summary}")
    print('or a plug-in of one\'s own: "path/to/file.py:Class" (relative to the scenario) or')
    print('"package.module:Class"; see docs/architecture.md')
    return 0


def _bench(args: argparse.Namespace) -> int:
    from .results import write_atomic
    from .studies.bench import format_report, run_benchmark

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


def _sweep(args: argparse.Namespace) -> int:
    from .studies.sweep import export_run, run_sweep_command

    if args.replay:
        # beside the sweep's own files by default, not in whatever folder the shell is in
        target = Path(args.replay_to or Path(args.out) / "replays" / f"{args.replay}.toml")
        if args.replay_to is None and Path(args.out).is_dir():
            target.parent.mkdir(exist_ok=True)
        path = export_run(args.out, args.replay, target)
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


def _tune(args: argparse.Namespace) -> int:
    from .studies.tune import tune_command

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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``dffsm`` command.

    Returns:
        The parser.
    """
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="dffsm", description="Dual-arm free-floating space manipulators."
    )
    parser.add_argument("--version", action="version", version=f"dffsm {__version__}")
    parser.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="on an error, print its traceback and the detail (library output, warnings) "
        "behind the one-line message",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    _add_model_commands(sub)
    _add_run_commands(sub)
    _add_study_commands(sub)
    return parser


def _add_model_commands(sub: Any) -> None:
    """``info``, ``export-mjcf`` and ``list``: robots and the registry."""
    names = sub.add_parser(
        "list", help="the registered controllers, observers and adaptive laws, with a line each"
    )
    names.add_argument("--json", action="store_true", help="print them as JSON")
    names.set_defaults(func=_list)
    info = sub.add_parser("info", help="describe a robot and check its reduced model")
    _robot_arguments(info)
    info.add_argument("--task", choices=("position", "pose"), default="position")
    info.add_argument("--samples", type=int, default=20, help="random states for the checks")
    info.add_argument("--seed", type=int, default=0)
    info.add_argument("--json", action="store_true", help="print a JSON report")
    info.set_defaults(func=_info)

    mj = sub.add_parser("export-mjcf", help="write a robot as MJCF (for MuJoCo)")
    _robot_arguments(mj)
    mj.add_argument("-o", "--output", required=True, help="the MJCF file to write")
    mj.set_defaults(func=_export_mjcf)


def _robot_arguments(parser: Any) -> None:
    """The robot and how to load it, as ``info`` and ``export-mjcf`` take them."""
    parser.add_argument("robot", help="URDF/xacro file, or a shipped robot: paper, dual-ur5")
    parser.add_argument("--root", choices=("planar", "free-flyer"), default=None)
    parser.add_argument(
        "--end-effectors",
        default="",
        help="comma-separated frames (default a_ee,b_ee, else the leaf frame of each arm)",
    )
    repeat: dict[str, Any] = {"action": "append", "default": []}
    parser.add_argument(
        "--lock",
        metavar="JOINT[=VALUE]",
        help="freeze an arm joint at 0 or VALUE [rad or m] (repeatable), e.g. gripper fingers",
        **repeat,
    )
    parser.add_argument("--arg", metavar="NAME=VALUE", help="xacro argument (repeatable)", **repeat)
def _add_figure_options(parser: argparse.ArgumentParser) -> None:
    """``--format`` and ``--dpi``, for the commands that draw figures."""
    from .playback.figkit import DPI, FORMATS

    parser.add_argument(
        "--format", default="png", choices=FORMATS, help="figure file format (default png)"
    )
    parser.add_argument(
        "--dpi", type=float, default=DPI, help=f"PNG resolution [dots per inch] (default {DPI})"
    )


def _add_run_commands(sub: Any) -> None:
    """``run``, ``compare``, ``plot``, ``view`` and ``export``: runs and their results."""
    run = sub.add_parser("run", help="simulate a scenario in closed loop and write the results")
    run.add_argument("scenario", help="scenario TOML file (see sims/)")
    run.add_argument("--out", required=True, help="output folder")
    run.add_argument("--duration", type=float, default=None, help="override [s]")
    run.add_argument(
        "--controller",
        default=None,
        help="override control.controller: "
        + ", ".join(registry.names("controller"))
        + ", or a plug-in path/to/file.py:Class (relative to the scenario) or module:Class",
    )
    run.add_argument("--seed", type=int, default=None)
    run.add_argument("--no-plots", action="store_true", help="skip the figures")
    _add_figure_options(run)
    run.add_argument(
        "--log-every",
        type=int,
        default=None,
        metavar="N",
        help="override control.log_every: keep every N-th control tick (long runs)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument(
        "--timings", action="store_true", help="print where the wall time went (import to exit)"
    )
    run.add_argument(
        "--html", metavar="FILE", default=None, help="also write a self-contained HTML animation"
    )
    run.set_defaults(func=_run)

    check = sub.add_parser(
        "check",
        help="before a run: start points, reach, conditioning and joint limits along the paths "
        "(exit 1 if a problem is found)",
    )
    check.add_argument("scenario", help="scenario TOML file (see sims/)")
    check.add_argument("--duration", type=float, default=None, help="override [s]")
    check.add_argument(
        "--samples", type=int, default=0, help="path samples (default 20 per second, 200-4000)"
    )
    check.set_defaults(func=_check)

    cmp = sub.add_parser("compare", help="run a scenario under several controllers")
    cmp.add_argument("scenario")
    cmp.add_argument(
        "--controllers",
        default="adsc-smdo,adsc,ct-pd",
        help="comma-separated: " + ", ".join(registry.names("controller")) + ", or plug-in specs",
    )
    cmp.add_argument("--out", required=True)
    cmp.add_argument("--duration", type=float, default=None)
    cmp.add_argument("--seed", type=int, default=None)
    cmp.add_argument("--log-every", type=int, default=None, metavar="N", help="log every N-th tick")
    cmp.add_argument("--quiet", action="store_true")
    _add_figure_options(cmp)
    cmp.set_defaults(func=_compare)

    plot = sub.add_parser("plot", help="redraw every figure of a saved result (no rerun)")
    plot.add_argument("dir", help="results folder (from dffsm run)")
    plot.add_argument("--out", default=None, help="where the figures go (default: the folder)")
    plot.add_argument(
        "--only", default="", help="comma-separated figures to draw (default: all it has)"
    )
    _add_figure_options(plot)
    plot.set_defaults(func=_plot)

    view = sub.add_parser("view", help="play a result in meshcat (a local server; Ctrl-C stops)")
    view.add_argument("dir", help="results folder (from dffsm run)")
    view.add_argument("--speed", type=float, default=1.0, help="playback speed (1 = real time)")
    view.add_argument("--loop", action="store_true", help="repeat forever")
    view.add_argument("--port", type=int, default=None, help="web port on 127.0.0.1")
    view.add_argument("--fps", type=float, default=60.0, help="display rate [frames/s]")
    view.set_defaults(func=_view)

    export = sub.add_parser("export", help="write a result as one self-contained HTML file")
    export.add_argument("dir", help="results folder (from dffsm run)")
    export.add_argument("--html", metavar="FILE", required=True, help="the HTML file to write")
    export.add_argument("--fps", type=float, default=30.0, help="display rate [frames/s]")
    export.add_argument("--speed", type=float, default=1.0, help="playback speed (1 = real time)")
    export.add_argument("--loop", action="store_true", help="repeat forever")
    export.set_defaults(func=_export)


def _add_study_commands(sub: Any) -> None:
    """``bench``, ``sweep`` and ``tune``: studies over many runs."""
    bench = sub.add_parser("bench", help="cost per control step: fused and object loops, floor")
    bench.add_argument("--scenario", default="sims/paper.toml")
    bench.add_argument("--steps", type=int, default=2000, help="control ticks per measurement")
    bench.add_argument("--repeat", type=int, default=5, help="repeats (medians are reported)")
    bench.add_argument("--no-scaling", action="store_true", help="skip the 3/6/9-link robots")
    bench.add_argument("--json", metavar="FILE", default=None, help="also write the figures")
    bench.add_argument(
        "--plugin",
        metavar="SCENARIO",
        default=None,
        help="also time this scenario's compiled plug-in controller against the built-in ct-pd "
        "(e.g. examples/task_pd_compiled.toml)",
    )
    bench.set_defaults(func=_bench)

    sweep = sub.add_parser("sweep", help="Monte Carlo robustness study (local or Dask)")
    sweep.add_argument("sweep", help="sweep TOML file (see sims/sweep_paper.toml)")
    sweep.add_argument("--out", required=True, help="output folder")
    sweep.add_argument("--samples", type=int, default=None, help="override the sample count")
    sweep.add_argument("--duration", type=float, default=None, help="override [s]")
    sweep.add_argument("--seed", type=int, default=None, help="override the sweep seed")
    sweep.add_argument("--workers", type=int, default=None, help="local processes (all cores)")
    sweep.add_argument(
        "--scheduler", default=None, metavar="tcp://HOST:PORT", help="run on a Dask cluster"
    )
    sweep.add_argument("--resume", action="store_true", help="finish an interrupted sweep")
    sweep.add_argument(
        "--replay",
        metavar="RUN_ID",
        default=None,
        help="write one run's scenario file (for dffsm run) instead of sweeping",
    )
    sweep.add_argument(
        "--replay-to", metavar="FILE", default=None, help="default: OUT/replays/RUN_ID.toml"
    )
    sweep.add_argument("--quiet", action="store_true")
    sweep.set_defaults(func=_sweep)

    tune = sub.add_parser("tune", help="tune gains with an optimiser over sampled plants")
    tune.add_argument("scenario")
    tune.add_argument(
        "--params", required=True, help="comma-separated: NAME, TABLE.NAME or NAME=LOW:HIGH"
    )
    tune.add_argument("--budget", type=int, required=True, help="cost evaluations")
    tune.add_argument("--out", required=True, help="the tuned scenario file to write")
    tune.add_argument("--plants", type=int, default=3, help="sampled plants per evaluation")
    tune.add_argument("--spread", type=float, default=0.2, help="plant scale spread (+-)")
    tune.add_argument("--duration", type=float, default=None, help="override [s]")
    tune.add_argument("--seed", type=int, default=0)
    tune.add_argument("--workers", type=int, default=None)
    tune.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT")
    tune.add_argument("--controller", default=None)
    tune.add_argument(
        "--metric", default="rms", help="error in the cost: rms (mean arm) or max (worse arm)"
    )
    tune.add_argument(
        "--max-torque", type=float, default=math.inf, help="a run above this |tau| fails [N m]"
    )
    tune.add_argument(
        "--torque-weight", type=float, default=1e-3, help="weight of RMS |tau| [m per N m]"
    )
    tune.add_argument("--span", type=float, default=10.0, help="default bounds g0/span..g0*span")
    tune.add_argument("--quiet", action="store_true")
    tune.set_defaults(func=_tune)


def _one_line_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    """Print dffsm's own warnings as one line on stderr (others as Python prints them)."""
    from .exceptions import DffsmWarning

    if issubclass(category, DffsmWarning):
        print(f"dffsm: warning: {message}", file=sys.stderr)
    else:
        _show_warning(message, category, filename, lineno, file, line)


_show_warning = warnings.showwarning


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``dffsm`` command.

    Args:
        argv: Arguments (default ``sys.argv[1:]``).

    Returns:
        Exit status: 0 on success, 2 on bad input. Called as the program
        (``argv`` None), ``run`` and ``plot`` end the process at once instead
        of returning (:func:`_end_process`).
    """
    _CLOCK["main"] = time.perf_counter()
    args = build_parser().parse_args(argv)
    # warnings wait for the outcome: a run that ends in a clean error prints one line.
    # They are shown once the recorder is gone (inside it, showing one records it again).
    with warnings.catch_warnings():  # restores the hook for a caller of main()
        warnings.showwarning = _one_line_warning
        try:
            with warnings.catch_warnings(record=True) as caught:
                status = int(args.func(args))
        except DffsmError as exc:
            _report(exc, caught, verbose=args.verbose)
            return 2
        except BaseException:
            _replay(caught)
            raise
        _replay(caught)
    if argv is None and args.command in _ENDS_AT_ONCE:
        _end_process(status)
    return status


def _replay(caught: Sequence[warnings.WarningMessage]) -> None:
    for w in caught:
        warnings.showwarning(w.message, w.category, w.filename, w.lineno, w.file, w.line)


def _report(exc: DffsmError, caught: Sequence[warnings.WarningMessage], *, verbose: bool) -> None:
    """One line for the error; with ``--verbose`` also its traceback and what it kept quiet.

    dffsm's own warnings (one line each, meant for the user) are shown either way;
    other libraries' warnings only with ``--verbose``.
    """
    from .exceptions import DffsmWarning

    own = [w for w in caught if issubclass(w.category, DffsmWarning)]
    others = [w for w in caught if not issubclass(w.category, DffsmWarning)]
    _replay(own)
    first, *rest = str(exc).splitlines() or [type(exc).__name__]
    if not verbose:
        hint = " (dffsm --verbose shows more)" if rest or exc.detail or others else ""
        print(f"dffsm: error: {first}{hint}", file=sys.stderr)
        return
    print(f"dffsm: error: {first}", file=sys.stderr)
    sys.stderr.write("".join(traceback.format_exception(exc)))  # ends with the whole message
    if exc.detail:
        print(f"detail:\n{exc.detail.rstrip()}", file=sys.stderr)
    _replay(others)


#: Commands whose process ends as soon as they have written and printed everything.
_ENDS_AT_ONCE = ("run", "plot")


def _end_process(status: int) -> None:
    """End the process now: its files are closed, its output is flushed.

    The interpreter's teardown of numba, LLVM and Pinocchio takes a quarter to
    half a second, and does nothing a finished ``run`` or ``plot`` needs.
    """
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except OSError:
        return  # a closed pipe: let the interpreter report it as usual
    os._exit(status)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
