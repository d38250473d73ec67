"""A sweep's ``summary.md``: statistics per controller, the worst runs and the failed ones."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .metrics import RANK_METRIC, worse_arm_max
from .spec import SweepSpec

__all__ = [
    "controllers_of",
    "error_label",
    "one_swept_parameter",
    "summary_markdown",
    "worst_runs",
]

Record = Mapping[str, Any]


def controllers_of(records: Sequence[Record]) -> list[str]:
    """The controllers of the records, in order of first appearance."""
    return list(dict.fromkeys(r["controller"] for r in records))


def worst_runs(records: Sequence[Record], n: int) -> dict[str, list[Record]]:
    """The worst ``n`` runs of each controller.

    Divergences come first (the earliest first), then the rest by :data:`RANK_METRIC`;
    runs that raised have no result and are left out.

    Args:
        records: Run records.
        n: Runs per controller.

    Returns:
        Controller -> its worst runs, worst first.
    """
    return {
        c: _ranked([r for r in records if r["controller"] == c])[:n]
        for c in controllers_of(records)
    }


def _ranked(records: Sequence[Record]) -> list[Record]:
    def key(rec: Record) -> tuple[int, float]:
        if rec["status"] == "diverged":
            return (0, float(rec["diverged_at_s"] or 0.0))
        value = rec["metrics"].get(RANK_METRIC, float("nan"))
        return (1, -value if math.isfinite(value) else 0.0)

    return sorted((r for r in records if r["status"] != "error"), key=key)


def error_label(records: Sequence[Record]) -> str:
    """What the error metric is: after the transient, or the whole run for short runs.

    Returns:
        A label for tables and axes.
    """
    short = all(
        r["metrics"].get("simulated_s", 0.0) <= r["scenario"]["control"]["transient"]
        for r in records
        if r["metrics"]
    )
    return "RMS tracking error " + (
        "(runs within the transient: whole run)" if short else "after the transient"
    )


def summary_markdown(
    spec: SweepSpec, records: Sequence[Record], worst: Mapping[str, Sequence[Record]]
) -> str:
    """The text of ``summary.md``.

    Args:
        spec: The sweep.
        records: Its runs' records.
        worst: Controller -> its worst runs (:func:`worst_runs`).

    Returns:
        Markdown.
    """
    lines = [
        f"# Sweep {spec.source or ''}",
        "",
        f"{len(records)} runs of {spec.samples} samples (seed {spec.seed}) on "
        f"{spec.base.source or spec.base.name}; errors: {error_label(records)}, the worse arm "
        "(p95 of max: 95th percentile of the worse arm's max error after the transient).",
        "",
        "| controller | runs | ok | diverged | failed | median [mm] | p90 [mm] | max [mm] "
        "| p95 of max [mm] | median max tau [N m] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [_controller_row(c, records) for c in controllers_of(records)]
    lines += _by_parameter(records)
    lines += ["", "## Worst runs", "", "Replay one with `dffsm run worst/RUN.toml --out OUT`.", ""]
    lines += ["| run | sample | seed | status | rms [mm] | scenario |", "|---|---|---|---|---|---|"]
    for c in controllers_of(records):
        for rec in worst.get(c, ()):
            value = rec["metrics"].get(RANK_METRIC)
            rms = f"{1e3 * value:.4g}" if value is not None else "-"
            lines.append(
                f"| {rec['run_id']} | {rec['sample']} | {rec['seed']} | {rec['status']} | {rms} "
                f"| worst/{rec['run_id']}.toml |"
            )
    failed = [r for r in records if r["status"] == "error"]
    if failed:
        lines += ["", "## Failed runs", ""]
        lines += [f"- {r['run_id']} (seed {r['seed']}): {r['error']}" for r in failed]
    return "\n".join(lines) + "\n"


def one_swept_parameter(records: Sequence[Record]) -> tuple[str, list[float]] | None:
    """The sweep's parameter and its values, if it varies exactly one number over a few values.

    Returns:
        ``(name, sorted distinct values)``, or None.
    """
    names = {name for r in records for name in r.get("values", {})}
    if len(names) != 1:
        return None
    name = names.pop()
    values = {r["values"].get(name) for r in records}
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return None
    return (name, sorted(float(v) for v in values)) if len(values) <= 20 else None


def _by_parameter(records: Sequence[Record]) -> list[str]:
    """Error against the one swept parameter: a row per value, a column per controller."""
    swept = one_swept_parameter(records)
    if swept is None:
        return []
    name, values = swept
    controllers = controllers_of(records)
    lines = [
        "",
        f"## By {name}",
        "",
        f"{error_label(records)} of the worse arm [mm]; a run that stopped early gives its time.",
        "",
        f"| {name} | " + " | ".join(controllers) + " |",
        "|---|" + "---|" * len(controllers),
    ]
    for value in values:
        cells = []
        for c in controllers:
            rs = [r for r in records if r["controller"] == c and r["values"][name] == value]
            cells.append(_cell(rs))
        lines.append(f"| {value:g} | " + " | ".join(cells) + " |")
    return lines


def _cell(rs: Sequence[Record]) -> str:
    if not rs:
        return "-"
    ok = [r for r in rs if r["status"] == "ok"]
    if len(ok) < len(rs):
        bad = next(r for r in rs if r["status"] != "ok")
        at = bad.get("diverged_at_s")
        return f"stopped at {at:.1f} s" if at is not None else "failed"
    err = np.array([r["metrics"][RANK_METRIC] for r in ok]) * 1e3
    return f"{np.median(err):.3g}"


def _controller_row(controller: str, records: Sequence[Record]) -> str:
    rs = [r for r in records if r["controller"] == controller]
    ok = [r for r in rs if r["status"] == "ok"]
    err = np.array([r["metrics"][RANK_METRIC] for r in ok]) * 1e3
    # the worse arm's max error (after the transient), the tuned set's acceptance measure
    peak = np.array([worse_arm_max(r["metrics"]) for r in ok])
    tau = np.array([r["metrics"]["max_tau_Nm"] for r in ok])
    n_div = sum(r["status"] == "diverged" for r in rs)
    n_err = sum(r["status"] == "error" for r in rs)
    stats = (
        [
            f"{np.median(err):.4g}",
            f"{np.percentile(err, 90):.4g}",
            f"{err.max():.4g}",
            f"{1e3 * np.percentile(peak, 95):.4g}",
            f"{np.median(tau):.4g}",
        ]
        if len(ok)
        else ["-"] * 5
    )
    return (
        f"| {controller} | {len(rs)} | {len(ok)} | {n_div} | {n_err} | " + " | ".join(stats) + " |"
    )
