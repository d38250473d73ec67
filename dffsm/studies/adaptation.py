"""What the adaptive law learned, after a run: ``||J_hat - J||`` over time, and a figure of it.

``J_hat(q, theta_hat)`` is the controller's estimate on its nominal model
(docs/math.md section 3.4); ``J`` is the true plant's generalized Jacobian at
the same configuration. Both change with ``q``, so the error is "at the current
configuration": a fixed ``theta_hat`` still gives an error that varies along
the path.

``python -m dffsm.studies.adaptation SCENARIO --out DIR`` runs the scenario
with its adaptation and with it held (``adsc-smdo-fixed``) and writes
``adaptation.png`` (``theta_hat - theta_hat(0)`` and ``||J_hat - J||`` over
time) and ``adaptation.json`` (the error at the start, its maximum and its
end, per run); ``make adaptation`` does it for ``sims/paper_tuned.toml``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["adaptation_figure", "jacobian_error", "main"]


def jacobian_error(scenario: Any, result: Any, every: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """``||J_hat(q, theta_hat) - J(q)||`` (Frobenius, [m/rad]) along a run.

    Args:
        scenario: The run's :class:`~dffsm.scenario.Scenario` (its plant gives ``J``).
        result: The run's :class:`~dffsm.results.Result` (``q``, ``v``, ``theta_hat``).
        every: Take every ``every``-th sample (the last one always).

    Returns:
        ``(t [s], error [m/rad])``.
    """
    from ..playback.motion import jhat_error_series
    from ..simulation import build

    robot, plant, *_ = build(scenario)
    ks = np.unique(np.r_[np.arange(0, len(result.t), max(int(every), 1)), len(result.t) - 1])
    t, err = jhat_error_series(result, nominal=robot, plant=plant.robot, ticks=ks)
    return np.asarray(t), err


def adaptation_figure(
    runs: Sequence[tuple[str, Any, tuple[np.ndarray, np.ndarray]]], path: Path
) -> None:
    """Write the figure: ``theta_hat - theta_hat(0)`` of the first run, ``||J_hat - J||`` of all.

    Args:
        runs: ``(label, result, (t, error))`` per run.
        path: The PNG file.
    """
    from ..playback.figkit import new_figure, save_figure

    fig = new_figure(figsize=(8, 6.5))
    top, bottom = fig.subplots(2, 1, sharex=True)
    label, result, _ = runs[0]
    top.plot(result.t, 1e3 * (result.theta_hat - result.theta_hat[0]), lw=0.8)
    top.set_ylabel("theta_hat - theta_hat(0) [mm]")
    top.set_title(f"{label}: the {result.theta_hat.shape[1]} kinematic parameters")
    for name, _, (t, err) in runs:
        bottom.plot(t, err, label=name)
    bottom.set_yscale("log")
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("||J_hat - J|| at q(t) [m/rad]")
    bottom.legend()
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m dffsm.studies.adaptation SCENARIO --out DIR [--duration S]``.

    Args:
        argv: The arguments (None: ``sys.argv[1:]``).

    Returns:
        0.
    """
    from ..files import make_folder, write_atomic
    from ..scenario import load_scenario
    from ..simulation import simulate

    parser = argparse.ArgumentParser(prog="python -m dffsm.studies.adaptation")
    parser.add_argument("scenario")
    parser.add_argument("--out", required=True)
    parser.add_argument("--duration", type=float, default=None, help="override [s]")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    out = make_folder(args.out)
    runs = []
    summary: dict[str, dict[str, Any]] = {}
    for name in (scenario.control.controller, "adsc-smdo-fixed"):
        result = simulate(scenario, duration=args.duration, controller=name)
        t, err = jacobian_error(scenario, result)
        runs.append((name, result, (t, err)))
        track = result.summary()["tracking_error_m"]
        summary[name] = {
            "J_error_start": float(err[0]),
            "J_error_max": float(err.max()),
            "J_error_end": float(err[-1]),
            "max_error_after_transient_m": {k: v["max_after_transient"] for k, v in track.items()},
        }
    adaptation_figure(runs, out / "adaptation.png")
    text = json.dumps(summary, indent=2) + "\n"
    write_atomic(out / "adaptation.json", lambda fh: fh.write(text))
    for name, s in summary.items():
        arms = s["max_error_after_transient_m"].items()
        print(
            f"{name}: ||J_hat - J|| {s['J_error_start']:.4g} -> {s['J_error_end']:.4g} m/rad "
            f"(max {s['J_error_max']:.4g}); max error after the transient "
            + ", ".join(f"{k} {1e3 * v:.4g} mm" for k, v in arms)
        )
    print(f"wrote {out / 'adaptation.png'} and {out / 'adaptation.json'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
