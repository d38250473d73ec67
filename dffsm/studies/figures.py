"""A sweep's figures: the error distribution per controller, as box/violin plots and CDFs.

A sweep of one numeric parameter also gets the error against that parameter
(``errors_vs_<parameter>.png``), one line per controller.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .metrics import arm_names
from .report import controllers_of, error_label, one_swept_parameter

__all__ = ["error_plots"]

Record = Mapping[str, Any]


def error_plots(out: Path, records: Sequence[Record]) -> None:
    """Write ``errors_box.png`` and ``errors_cdf.png`` (nothing without a run's metrics).

    Args:
        out: The sweep folder.
        records: The runs' records.
    """
    # figures of their own, outside pyplot: a notebook's backend stays as it is
    from ..playback.figkit import save_figure

    arms = next((a for a in (arm_names(r["metrics"]) for r in records) if a), [])
    if not arms:
        return
    controllers = controllers_of(records)
    label = error_label(records)
    labels = []
    data: dict[str, list[np.ndarray]] = {a: [] for a in arms}
    for c in controllers:
        rs = [r for r in records if r["controller"] == c]
        ok = [r for r in rs if r["status"] == "ok"]
        bad = len(rs) - len(ok)
        labels.append(f"{c}\n({len(ok)} ok" + (f", {bad} failed)" if bad else ")"))
        for a in arms:
            data[a].append(np.array([1e3 * r["metrics"][f"rms_{a}_m"] for r in ok]))
    save_figure(_box(arms, data, labels, label), out / "errors_box.png")
    runs = [sum(r["controller"] == c for r in records) for c in controllers]
    save_figure(_cdf(arms, data, controllers, runs, label), out / "errors_cdf.png")
    swept = one_swept_parameter(records)
    if swept is not None:
        fig = _against(records, swept[0], controllers, label)
        save_figure(fig, out / f"errors_vs_{swept[0]}.png")


def _figure(**kwargs: Any) -> Any:
    from ..playback.figkit import new_figure

    return new_figure(**kwargs)


def _against(records: Sequence[Record], name: str, controllers: list[str], label: str) -> Any:
    """The worse arm's error against the swept parameter, a line per controller.

    A run that stopped early (diverged, or its paths out of reach) is a cross
    at its error up to then.
    """
    fig = _figure(figsize=(6.5, 4.2))
    ax = fig.subplots()
    for k, c in enumerate(controllers):
        rs = sorted((r for r in records if r["controller"] == c), key=lambda r: r["values"][name])
        for ok, style in ((True, "o-"), (False, "x")):
            pts = [
                (r["values"][name], 1e3 * r["metrics"]["rms_m"])
                for r in rs
                if (r["status"] == "ok") == ok and r["metrics"]
            ]
            if pts:
                xs, ys = zip(*pts, strict=True)
                tag = c if ok else f"{c}: stopped early"
                ax.plot(xs, ys, style, color=f"C{k}", label=tag, markersize=6 if ok else 9)
    ax.set_yscale("log")
    ax.set_xlabel(name)
    ax.set_ylabel(f"{label}, worse arm [mm]", fontsize="small")
    ax.grid(True, which="both", alpha=0.4)
    ax.legend(fontsize="small")
    fig.tight_layout()
    return fig


def _box(arms: list[str], data: dict[str, list[np.ndarray]], labels: list[str], label: str) -> Any:
    fig = _figure(figsize=(4.5 * len(arms) + 1, 4.2))
    axes = fig.subplots(1, len(arms), squeeze=False)
    for ax, a in zip(axes[0], arms, strict=True):
        present = [i for i, d in enumerate(data[a]) if len(d)]
        spread = [i for i in present if len(data[a][i]) > 1 and np.ptp(data[a][i]) > 0]
        if spread:  # a kernel density needs two distinct values
            ax.violinplot([data[a][i] for i in spread], positions=spread, showextrema=False)
        if present:
            ax.boxplot([data[a][i] for i in present], positions=present, widths=0.25)
        ax.set_xticks(range(len(labels)), labels, fontsize="small")
        ax.set_yscale("log")
        ax.set_ylabel(f"{label} [mm]", fontsize="small")
        ax.set_title(f"arm {a}")
        ax.grid(True, which="both", axis="y", alpha=0.4)
    fig.suptitle("tracking error over the sweep, by controller")
    fig.tight_layout()
    return fig


def _cdf(
    arms: list[str],
    data: dict[str, list[np.ndarray]],
    controllers: list[str],
    runs: list[int],
    label: str,
) -> Any:
    fig = _figure(figsize=(4.5 * len(arms) + 1, 4.2))
    axes = fig.subplots(1, len(arms), squeeze=False)
    for ax, a in zip(axes[0], arms, strict=True):
        for k, c in enumerate(controllers):
            values = np.sort(data[a][k])
            if not runs[k] or not len(values):
                continue
            # failed runs count as an infinite error: the curve tops out below 1
            frac = np.arange(1, len(values) + 1) / runs[k]
            ax.step(values, frac, where="post", color=f"C{k}", label=c)
        ax.set_xscale("log")
        ax.set_ylim(0, 1.02)
        ax.set_xlabel(f"{label} [mm]", fontsize="small")
        ax.set_ylabel("fraction of runs")
        ax.set_title(f"arm {a}")
        ax.grid(True, which="both", alpha=0.4)
        ax.legend(fontsize="small", loc="lower right")
    fig.suptitle("cumulative distribution of the tracking error")
    fig.tight_layout()
    return fig
