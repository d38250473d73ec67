"""The ``run``, ``compare``, ``plot``, ``view`` and ``export`` commands: runs and their results."""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..exceptions import DffsmError
from ..files import folder_lock
from . import CLOCK

if TYPE_CHECKING:
    from ..results import Result as _Result

__all__ = ["COMPILE_NOTICE_S", "compare", "export", "plot", "run", "view"]

#: Kernel warm-up beyond this [s] was a compile (loading them from numba's cache takes <1 s).
COMPILE_NOTICE_S = 3.0


def run(args: argparse.Namespace) -> int:
    """``dffsm run``: simulate a scenario and write its results and figures.

    Args:
        args: The parsed command line.

    Returns:
        Exit status: 0.
    """
    fmt, options = _figure_options(args)
    # the figure process first, before numba and Pinocchio are imported: it forks cheaply
    # and imports matplotlib on the other core while this one builds the model and runs
    worker = None if args.no_plots else _figure_worker()
    try:
        return _run_with(args, worker, fmt, options)
    finally:
        if worker is not None:
            worker.close()


def _figure_worker() -> Any:
    from ..playback.worker import FigureWorkers

    return FigureWorkers()


def _figure_options(args: argparse.Namespace) -> tuple[str, Any]:
    """The file format and the :class:`~dffsm.playback.options.FigureOptions` of the options.

    ``--window`` is ``dffsm plot``'s only (``run`` and ``compare`` draw the whole run).
    """
    from ..playback.figkit import check_format
    from ..playback.options import FigureOptions

    return check_format(args.format), FigureOptions(
        style=args.style,
        size=_pair(args.size, "--size", "W,H", ","),
        dpi=args.dpi,
        plane=getattr(args, "plane", "auto"),
        window=_pair(getattr(args, "window", None), "--window", "START:END", ":"),
        spec_in_titles=getattr(args, "spec_in_titles", False),
    )


def _pair(text: str | None, option: str, form: str, sep: str) -> tuple[float, float] | None:
    """Two numbers of an option (``3.5,2.6``, ``20:60``); an empty side of a window is open."""
    if text is None:
        return None
    from ..exceptions import InvalidParameterError

    parts = text.split(sep)
    try:
        if len(parts) != 2:
            raise ValueError
        low = float(parts[0]) if parts[0].strip() or sep != ":" else -1e300
        high = float(parts[1]) if parts[1].strip() or sep != ":" else 1e300
    except ValueError:
        raise InvalidParameterError(option, text, f"give two numbers as {form}") from None
    return (low, high)


def _run_with(args: argparse.Namespace, worker: Any, fmt: str, options: Any) -> int:
    scenario = _overridden(args)
    _check_plane(scenario, options.plane)
    out = _output_folder(args.out)
    with folder_lock(out, "dffsm run"):
        return _run_into(args, scenario, out, worker, fmt, options)


def _run_into(
    args: argparse.Namespace, scenario: Any, out: Path, worker: Any, fmt: str, options: Any
) -> int:
    """:func:`_run_with` once the output folder is held."""
    from ..simulation.runner import SimulationDiverged, simulate

    if worker is not None:
        worker.prepare(scenario.to_dict())
    clock = {"start": time.perf_counter()}
    try:
        result = simulate(
            scenario,
            controller=args.controller,
            progress=not args.quiet and sys.stderr.isatty(),
        )
    except SimulationDiverged as exc:
        # keep what there is: the arrays up to the blow-up and their plots
        if len(exc.result.t):
            try:
                written = _write_run(exc.result, out, worker, fmt, options, clock)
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
    summary = result.summary()
    written = _write_run(result, out, worker, fmt, options, clock, summary)
    if args.html:
        written.append(_write_html(result, args.html))
    _print_summary(summary)
    print(f"wrote {', '.join(p.name for p in written)} to {out}")
    if args.timings:
        print(_timings(summary, clock, worker))
    return 0


def _write_run(
    result: _Result,
    out: Path,
    worker: Any,
    fmt: str,
    options: Any,
    clock: dict[str, float],
    summary: dict[str, Any] | None = None,
) -> list[Path]:
    """Hand the result to the figure processes, write it while they draw, and wait for them.

    The figures of an earlier run in ``out`` are removed first: stopped anywhere after
    that, the folder holds no figure of another result beside this one's.
    """
    from .. import registry

    _remove_earlier_outputs(out, _figure_files(registry.FIGURES))

    def save() -> list[Path]:
        return result.save(out, summary)

    if worker is None:
        written = save()
    else:
        try:
            written = worker.submit(result, out, fmt, options, save)
        except BaseException:  # no figures beside a result.npz that was not written
            worker.cancel()
            raise
    clock["saved"] = time.perf_counter()
    if worker is not None:
        written += worker.wait()
    clock["figures"] = time.perf_counter()
    return written


def _figure_files(names: Iterable[str]) -> list[str]:
    """The names figures of these stems can have, in every format."""
    from ..playback import FORMATS

    return [f"{name}.{fmt}" for name in names for fmt in FORMATS]


def _remove_earlier_outputs(out: Path, names: list[str]) -> None:
    """Remove the files an earlier run or comparison left in ``out``: they show another result.

    Raises:
        OutputError: If one cannot be removed (it would sit beside the new result).
    """
    from ..files import OutputError

    for name in names:
        path = out / name
        try:
            path.unlink(missing_ok=True)
        except IsADirectoryError:
            continue  # a folder of the user's that happens to have the name
        except OSError as exc:
            raise OutputError(path, exc) from exc


def _print_summary(summary: dict[str, Any]) -> None:
    from ..simulation.monitor import describe as describe_event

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
        turn = summary.get("orientation_error_rad", {}).get(ee)
        if turn is not None:
            after += f"; orientation RMS {1e3 * turn['rms']:.3f} mrad" + (
                "" if short else f", after {1e3 * turn['rms_after_transient']:.3f} mrad"
            )
        print(f"{ee}: RMS error {1e3 * err['rms']:.3f} mm{after}")
    print(
        f"max |tau| {summary['max_abs_tau_Nm']:.4g} N m, max |momentum| "
        f"{summary['max_abs_momentum']:.3g}, real-time factor {summary['real_time_factor']:.2f}x "
        f"({'fused' if summary.get('loop') == 'fused' else 'object'} loop)"
    )
    capture = summary.get("capture")
    if capture is not None:
        print(_capture_line(capture))
        if capture.get("detumble"):
            print(_detumble_line(capture))
    if summary["kernels_s"] > COMPILE_NOTICE_S:
        print(
            f"compiled the kernels in {summary['kernels_s']:.1f} s (the first run of this "
            "robot shape, or of a new install; cached on disk for the next runs)"
        )


def _capture_line(capture: dict[str, Any]) -> str:
    """One line on a capture: when the grasp closed and how hard, or why it did not."""
    if not capture.get("closed"):
        return f"capture: {capture.get('reason', 'the grasp never closed')}"
    listed = ", ".join(f"{1e3 * d:.2f}" for d in capture["distance_m"])
    speeds = ", ".join(f"{1e3 * v:.1f}" for v in capture["relative_speed_mps"])
    return (
        f"capture: grasp closed at t = {capture['time_s']:.3f} s (tools {listed} mm from their "
        f"handles at {speeds} mm/s), impulse {capture['impulse_Ns']:.3g} N s, peak contact force "
        f"{capture['peak_contact_force_N']:.3g} N before, peak grasp force "
        f"{capture['peak_grasp_force_N']:.3g} N after"
    )


def _detumble_line(capture: dict[str, Any]) -> str:
    """One line on what followed the closure: how fast the target came to rest, and at what cost."""
    d = capture["detumble"]
    who = capture.get("post_capture", {}).get("controller", "the approach's controller")
    took = d.get("detumble_time_s")
    rest = (f"spin under 1 % of the start's after {took:.2f} s" if took is not None else
            f"spin at {100 * d.get('final_spin_fraction', float('nan')):.3g} % of the start's at "
            "the end (never under 1 %)")  # fmt: skip
    nan = float("nan")
    return (
        f"after the grasp ({who}): {rest}, peak internal force "
        f"{d.get('peak_internal_force_N', nan):.3g} N, peak torque "
        f"{d.get('peak_torque_after_Nm', nan):.3g} N m, base turned "
        f"{d.get('peak_base_angle_rad', nan):.3g} rad at most and left turning at "
        f"{d.get('final_base_rate_radps', nan):.3g} rad/s, momentum change "
        f"{d.get('run_momentum_change', nan):.2g}"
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
        return time.perf_counter() - CLOCK["imported"]


def _timings(summary: dict[str, Any], clock: dict[str, float], worker: Any) -> str:
    """Where the run's wall time went [s], as ``dffsm run --timings`` prints it."""
    total, now = _process_age(), time.perf_counter()
    loop, startup = summary["loop_s"], summary["startup_s"]
    simulate_s = clock["simulated"] - clock["start"]
    rows = [
        ("interpreter and imports", total - (now - CLOCK["main"])),
        ("scenario, figure process", clock["start"] - CLOCK["main"]),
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


def _check_plane(scenario: Any, plane: str) -> None:
    """Refuse a ``--plane`` a planar run's figure cannot take, before the run, not after it."""
    from ..model.shipped import BUILTIN_ROBOTS

    root = scenario.robot.root or BUILTIN_ROBOTS.get(scenario.robot.path, "planar")
    if root == "planar" and plane not in ("auto", "xy"):
        from ..exceptions import InvalidOptionError

        raise InvalidOptionError("plane (a planar task's)", plane, ("auto", "xy"))


def _overridden(args: argparse.Namespace) -> Any:
    """The scenario with ``--duration``, ``--seed``, ``--log-every``, ``--post-capture`` applied.

    Applied together and before anything runs, so they are checked against each other
    (a ``--log-every`` against the overridden duration's ticks) with the rest of
    ``[control]``, and a bad one fails before the first run of a comparison.
    """
    from ..scenario import load_scenario

    names = ("duration", "seed", "log_every")
    changes = {n: getattr(args, n) for n in names if getattr(args, n) is not None}
    scenario = load_scenario(args.scenario)
    scenario = scenario.with_control(**changes) if changes else scenario
    post = getattr(args, "post_capture", None)
    if post is not None:
        if scenario.capture is None:
            raise DffsmError(f"--post-capture {post!r}: {args.scenario} has no [target] to capture")
        scenario = scenario.with_table("capture", post_capture=post)
    return scenario


def _output_folder(path: str) -> Path:
    """Create the output folder up front, so a bad path fails before a long run."""
    from ..files import make_folder

    return make_folder(path)


def _write_html(result: _Result, path: str) -> Path:
    from ..playback.viz import to_html

    return to_html(result, path)


def view(args: argparse.Namespace) -> int:
    """``dffsm view``: play a saved result in meshcat.

    Args:
        args: The parsed command line.

    Returns:
        Exit status: 0.
    """
    from ..playback.frames import check_rates
    from ..playback.viz import show
    from ..results import load_result

    check_rates(args.fps, args.speed)  # before the result is read
    result = load_result(args.dir)
    show(result, speed=args.speed, loop=args.loop, fps=args.fps, port=args.port, block=True)
    return 0


def plot(args: argparse.Namespace) -> int:
    """``dffsm plot``: redraw the figures of saved results, one or several overlaid.

    Args:
        args: The parsed command line.

    Returns:
        Exit status: 0.
    """
    from ..playback.options import make_runs
    from ..playback.plots import draw, figure_names
    from ..results import load_result

    fmt, options = _figure_options(args)
    labels = [s.strip() for s in args.labels.split(",")] if args.labels is not None else None
    results = [load_result(d) for d in args.dir]
    runs = make_runs(results, labels, options.window)
    only = [s for s in args.only.split(",") if s] or None
    has = figure_names(runs)
    if only is not None:
        from ..exceptions import InvalidOptionError

        for name in only:
            if name not in has:
                raise InvalidOptionError("figure", name, has)
    if args.out is None and len(results) > 1:
        from ..exceptions import InvalidParameterError

        raise InvalidParameterError("--out", None, "an overlay of several results needs --out DIR")
    out = _output_folder(args.out or args.dir[0])
    written = [draw(name, runs, out, fmt, options) for name in has if only is None or name in only]
    print(f"wrote {', '.join(p.name for p in written)} to {out}")
    return 0


def export(args: argparse.Namespace) -> int:
    """``dffsm export``: write a saved result as one HTML file.

    Args:
        args: The parsed command line.

    Returns:
        Exit status: 0.
    """
    from ..playback.frames import check_rates
    from ..playback.viz import frame_indices, to_html
    from ..results import load_result

    check_rates(args.fps, args.speed)  # before the result is read
    result = load_result(args.dir)
    path = to_html(result, args.html, fps=args.fps, speed=args.speed, loop=args.loop)
    frames = len(frame_indices(result.t, args.fps, args.speed))
    print(
        f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, {frames} frames at {args.fps:g} fps, "
        f"speed x{args.speed:g}); open it in any browser, offline"
    )
    return 0


def compare(args: argparse.Namespace) -> int:
    """``dffsm compare``: run a scenario under several controllers.

    Args:
        args: The parsed command line.

    Returns:
        Exit status: 0.
    """
    from .. import registry

    scenario = _overridden(args)
    names = [c.strip() for c in args.controllers.split(",") if c.strip()]
    if not names:
        raise DffsmError(
            f"--controllers {args.controllers!r} names no controller; give a comma-separated "
            f"list, e.g. adsc-smdo,ct-pd (dffsm list shows them all)"
        )
    for name in names:
        if name not in registry.CONTROLLERS and not registry.is_plugin_spec(name):
            from ..exceptions import InvalidOptionError

            valid = [*registry.names("controller"), "path/to/file.py:Class"]
            raise InvalidOptionError("controller", name, valid)
    _figure_options(args)  # a bad --size or --dpi fails now, not after every run
    out = _output_folder(args.out)
    with folder_lock(out, "dffsm compare"):
        return _compare_into(args, scenario, names, out)


def _compare_into(args: argparse.Namespace, scenario: Any, names: list[str], out: Path) -> int:
    """:func:`compare` once the output folder is held."""
    from ..files import write_atomic
    from ..playback.options import make_runs
    from ..playback.plots import comparison_table, draw
    from ..results import Result
    from ..simulation.runner import SimulationDiverged, simulate

    # the tables and figure of an earlier comparison go first: they compare other runs
    _remove_earlier_outputs(out, ["comparison.md", "comparison.csv", *_figure_files(["errors"])])
    results: dict[str, Result] = {}
    for name in names:
        print(f"running {name} ...", flush=True)
        try:
            result = simulate(
                scenario,
                controller=name,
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
    fmt, options = _figure_options(args)
    figure = draw("errors", make_runs(list(results.values()), list(results)), out, fmt, options)
    print(markdown)
    print(
        f"wrote comparison.md, comparison.csv, {figure.name} and one folder per controller to {out}"
    )
    return 0
