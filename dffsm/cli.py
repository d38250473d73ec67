"""Command-line interface of dffsm.

Subcommands: ``info``, ``check``, ``list``, ``run``, ``compare``, ``plot``, ``view``, ``export``,
``export-mjcf``, ``bench``, ``sweep`` and ``tune``. Each imports only what it uses; their
implementations are in :mod:`dffsm.commands`.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from . import registry
from .commands import CLOCK as _CLOCK
from .exceptions import DffsmError

__all__ = ["main"]


def _command(module: str, name: str) -> Callable[[argparse.Namespace], int]:
    """``name`` of ``dffsm.commands.<module>``, imported when the command runs, not before."""

    def call(args: argparse.Namespace) -> int:
        function = getattr(importlib.import_module(f"{__package__}.commands.{module}"), name)
        return int(function(args))

    call.__name__ = call.__qualname__ = name
    return call


_info = _command("model", "info")
_check = _command("model", "check")
_export_mjcf = _command("model", "export_mjcf")
_list = _command("model", "list_registry")
_run = _command("run", "run")
_compare = _command("run", "compare")
_plot = _command("run", "plot")
_view = _command("run", "view")
_export = _command("run", "export")
_bench = _command("studies", "bench")
_sweep = _command("studies", "sweep")
_tune = _command("studies", "tune")


def build_parser() -> argparse.ArgumentParser:
    """Every subcommand and option of ``dffsm``, no command's implementation imported yet.

    The docs build the option reference (``cli-options.md``) from it too.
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
        "list",
        help="every family's registered members (controllers, observers, adaptive laws, paths, "
        "disturbances, plant engines, figures), with a line each",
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
        help="also freeze these joints (name or pattern, e.g. '*_w2'), at 0 or VALUE "
        "[rad or m]; joints off the arms are locked anyway (repeatable)",
        **repeat,
    )
    parser.add_argument(
        "--keep",
        metavar="JOINT",
        help="keep moving a joint the default locks, e.g. a torso (name or pattern; repeatable)",
        **repeat,
    )
    parser.add_argument(
        "--repair-inertia",
        action="store_true",
        help="replace unphysical body inertias by the nearest physical ones (reported)",
    )
    parser.add_argument("--arg", metavar="NAME=VALUE", help="xacro argument (repeatable)", **repeat)


def _add_figure_options(parser: argparse.ArgumentParser) -> None:
    """``--format`` and ``--dpi``, for the commands that draw figures."""
    from .playback import DPI, FORMATS

    parser.add_argument(
        "--format", default="png", choices=FORMATS, help="figure file format (default png)"
    )
    parser.add_argument(
        "--dpi", type=float, default=DPI, help=f"PNG resolution [dots per inch] (default {DPI})"
    )
    parser.add_argument(
        "--style",
        default="screen",
        choices=("screen", "paper", "paper-wide"),
        help="screen (default); paper: 3.5 in single column, paper-wide: 7.16 in, no titles, "
        "fonts embedded",
    )
    parser.add_argument("--size", default=None, metavar="W,H", help="every figure's size [in]")
    parser.add_argument(
        "--plane",
        default="auto",
        choices=("auto", "xy", "xz", "yz", "path", "3d"),
        help="where tracking draws the paths (default: the plane each path spans)",
    )
    parser.add_argument(
        "--spec-in-titles", action="store_true", help="name the controller in the titles"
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
    run.add_argument(
        "--post-capture",
        default=None,
        metavar="NAME",
        help="override capture.post_capture (what controls the robot once the grasp closes): "
        + ", ".join((*registry.POST_CAPTURE.extra, *registry.names("post-capture controller"))),
    )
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

    plot = sub.add_parser(
        "plot", help="redraw the figures of saved results, several overlaid (no rerun)"
    )
    plot.add_argument("dir", nargs="+", help="results folders (from dffsm run): one, or several")
    plot.add_argument(
        "--out", default=None, help="where the figures go (default: the one folder given)"
    )
    plot.add_argument(
        "--labels", default=None, metavar="A,B,...", help="legend labels, one per result"
    )
    plot.add_argument(
        "--window", default=None, metavar="START:END", help="draw this span only [s] (20:60, 20:)"
    )
    plot.add_argument(
        "--only",
        default="",
        help="comma-separated figures to draw (default: all it has): "
        + ", ".join(registry.names("figure")),
    )
    _add_figure_options(plot)
    plot.set_defaults(func=_plot)

    view = sub.add_parser("view", help="play a result in meshcat (a local server; Ctrl-C stops)")
    view.add_argument("dir", help="results folder (from dffsm run)")
    view.add_argument("--speed", type=float, default=1.0,
                      help="playback speed, 0.001 to 1e4 (1 = real time)")  # fmt: skip
    view.add_argument("--loop", action="store_true", help="repeat forever")
    view.add_argument("--port", type=int, default=None, help="web port on 127.0.0.1")
    view.add_argument("--fps", type=float, default=60.0, help="display rate [frames/s]")
    view.set_defaults(func=_view)

    export = sub.add_parser("export", help="write a result as one self-contained HTML file")
    export.add_argument("dir", help="results folder (from dffsm run)")
    export.add_argument("--html", metavar="FILE", required=True, help="the HTML file to write")
    export.add_argument("--fps", type=float, default=30.0, help="display rate [frames/s]")
    export.add_argument("--speed", type=float, default=1.0,
                        help="playback speed, 0.001 to 1e4 (1 = real time)")  # fmt: skip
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
    """Run one ``dffsm`` command line; bad input is one line on stderr (``--verbose``: more).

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
        except KeyboardInterrupt:  # outside a run's loop (which keeps its result and says so)
            _replay(caught)
            print("dffsm: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:
            # the reader went away (``dffsm list | head``): nothing more to say, and the
            # interpreter's own flush of stdout at exit must not fail again
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 141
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
