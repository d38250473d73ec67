"""The metrics of one run, as the sweep's table, its report and the tuner's cost read them."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = [
    "RANK_METRIC",
    "TIMING_COLUMNS",
    "DETUMBLE_COLUMNS",
    "arm_names",
    "capture_metrics",
    "mean_arm_rms",
    "run_metrics",
    "worse_arm_max",
]

#: Columns that differ between otherwise identical runs (wall-clock times, where it ran).
TIMING_COLUMNS = ("wall_time_s", "run_time_s")
#: The metric the worst runs are ranked by: the worse arm's RMS error [m].
RANK_METRIC = "rms_m"


def run_metrics(result: Any) -> dict[str, float]:
    """The sweep's metrics of one run.

    Args:
        result: A :class:`~dffsm.results.Result` (possibly partial, after a divergence).

    Returns:
        ``rms_<ee>_m`` and ``max_<ee>_m`` (tracking error after the transient, per
        arm), ``rms_m`` (the worse arm's RMS), ``max_tau_Nm``, ``rms_tau_Nm``
        (RMS of ``||tau||`` after the transient), ``observer_error_Nm`` (mean
        ``||delta - delta_hat||`` after the transient; only for a run with an
        observer estimate), ``max_momentum``,
        ``wall_time_s`` (the control loop) and ``simulated_s``; a pose task's runs
        add ``rms_<ee>_rad`` and ``max_<ee>_rad`` (the orientation error after the
        transient) and ``rms_rad`` (the worse arm's); a capture's add
        ``grasp_closed`` (1 or 0), ``grasp_s`` (when it closed) and, once closed,
        the detumbling figures of :func:`~dffsm.detumble.metrics.detumble_metrics`
        (``detumble_s``, ``detumble_from_grasp_s``: NaN where the spin never stayed
        under 1 %).
    """
    s = result.summary()
    out: dict[str, float] = {}
    for ee, e in s["tracking_error_m"].items():
        out[f"rms_{ee}_m"] = e["rms_after_transient"]
        out[f"max_{ee}_m"] = e["max_after_transient"]
    out[RANK_METRIC] = max(e["rms_after_transient"] for e in s["tracking_error_m"].values())
    turns = s.get("orientation_error_rad")
    if turns:
        for ee, e in turns.items():
            out[f"rms_{ee}_rad"] = e["rms_after_transient"]
            out[f"max_{ee}_rad"] = e["max_after_transient"]
        out["rms_rad"] = max(e["rms_after_transient"] for e in turns.values())
    transient = float(result.info.get("transient", 0.0))
    after = result.t >= transient
    if not after.any():
        after = np.ones_like(result.t, dtype=bool)
    out["max_tau_Nm"] = s["max_abs_tau_Nm"]
    out["rms_tau_Nm"] = float(np.sqrt(np.mean(np.sum(np.square(result.tau[after]), axis=1))))
    # the error of an estimate there is: a run without an observer has no such column
    # (an empty cell in a table that mixes controllers, not a NaN)
    if "delta_hat" in result.outputs:
        out["observer_error_Nm"] = s["observer_error_Nm"]["mean_after_transient"]
    out["max_momentum"] = s["max_abs_momentum"]
    out.update(capture_metrics(result.info.get("capture")))
    out["wall_time_s"] = s["wall_time_s"]
    out["simulated_s"] = s["simulated_time_s"]
    return out


#: The sweep's column of each detumbling figure (``summary.json["capture"]["detumble"]``).
DETUMBLE_COLUMNS = {
    "detumble_time_s": "detumble_s",
    "detumble_from_grasp_s": "detumble_from_grasp_s",
    "final_spin_fraction": "final_spin_fraction",
    "peak_internal_force_N": "peak_internal_force_N",
    "peak_base_angle_rad": "peak_base_angle_rad",
    "final_base_rate_radps": "final_base_rate_radps",
    "peak_torque_after_Nm": "peak_torque_after_Nm",
    "run_momentum_change": "run_momentum_change",
}


def capture_metrics(capture: Mapping[str, Any] | None) -> dict[str, float]:
    """A capture run's columns (none for a run without a target).

    Args:
        capture: ``summary.json["capture"]``, or None.

    Returns:
        ``grasp_closed``, ``grasp_s`` and the :data:`DETUMBLE_COLUMNS` there are.
    """
    if not capture:
        return {}
    out = {"grasp_closed": 1.0 if capture.get("closed") else 0.0,
           "grasp_s": float(capture.get("time_s", float("nan")))}  # fmt: skip
    for key, column in DETUMBLE_COLUMNS.items():
        value = capture.get("detumble", {}).get(key, float("nan"))
        out[column] = float("nan") if value is None else float(value)
    return out


def arm_names(metrics: Mapping[str, Any]) -> list[str]:
    """The end effectors in a run's metrics (the ``<ee>`` of ``rms_<ee>_m``).

    Args:
        metrics: The metrics (:func:`run_metrics`).

    Returns:
        The names, in the metrics' order.
    """
    return [
        k[4:-2] for k in metrics if k.startswith("rms_") and k.endswith("_m") and k != RANK_METRIC
    ]


def mean_arm_rms(metrics: Mapping[str, Any]) -> float:
    """The RMS tracking error after the transient, averaged over the arms [m].

    Args:
        metrics: The metrics (:func:`run_metrics`).

    Returns:
        The mean (NaN without arms).
    """
    return float(np.mean([metrics[f"rms_{a}_m"] for a in arm_names(metrics)]))


def worse_arm_max(metrics: Mapping[str, Any]) -> float:
    """The worse arm's max tracking error after the transient [m].

    Args:
        metrics: The metrics (:func:`run_metrics`).

    Returns:
        The largest of the arms' maxima.
    """
    return max(float(metrics[f"max_{a}_m"]) for a in arm_names(metrics))
