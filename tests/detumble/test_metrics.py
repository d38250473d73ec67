"""The detumbling figures of merit against logs whose answers are known by construction."""

from __future__ import annotations

import numpy as np

from dffsm.detumble.metrics import detumble_metrics


def _log(spin: np.ndarray, t: np.ndarray) -> dict[str, np.ndarray]:
    n = len(t)
    target_v = np.zeros((n, 6))
    target_v[:, 5] = spin
    yaw = 0.01 * t
    q = np.column_stack([0 * t, 0 * t, np.cos(yaw), np.sin(yaw), np.zeros((n, 6))])
    v = np.zeros((n, 9))
    v[:, 2] = 0.01
    return {"t": t, "q": q, "v": v, "tau": np.ones((n, 6)) * np.where(t >= 1.0, 0.5, 2.0)[:, None],
            "target_v": target_v, "grasp_force": np.zeros((n, 2, 3)),
            "momentum": np.zeros((n, 3))}  # fmt: skip


def test_the_times_count_from_the_closure_against_the_start_and_the_grasp_spins() -> None:
    t = np.arange(0, 5.0, 0.01)
    # 1 rad/s until the closure at 1 s, then 0.2 rad/s decaying by e every 0.5 s
    spin = np.where(t < 1.0, 1.0, 0.2 * np.exp(-(t - 1.0) / 0.5))
    d = detumble_metrics(_log(spin, t), 1.0, planar=True)
    assert d["grasp_spin_radps"] == 0.2
    # under 1 % of 1 rad/s: 0.2 e^{-x/0.5} < 0.01, x > 0.5 ln 20 = 1.498 s
    assert abs(d["detumble_time_s"] - 0.5 * np.log(20)) < 0.011
    # under 1 % of 0.2 rad/s: x > 0.5 ln 100 = 2.303 s
    assert abs(d["detumble_from_grasp_s"] - 0.5 * np.log(100)) < 0.011
    assert d["peak_torque_after_Nm"] == 0.5 and d["peak_torque_Nm"] == 2.0
    assert abs(d["peak_base_angle_rad"] - 0.01 * (t[-1] - 1.0)) < 1e-9
    assert abs(d["peak_base_angle_run_rad"] - 0.01 * t[-1]) < 1e-9
    assert d["final_base_rate_radps"] == 0.01


def test_a_spin_that_never_settles_is_none_and_no_spin_is_settled_at_once() -> None:
    t = np.arange(0, 2.0, 0.01)
    assert detumble_metrics(_log(np.ones_like(t), t), 1.0, True)["detumble_time_s"] is None
    assert detumble_metrics(_log(np.zeros_like(t), t), 1.0, True)["detumble_time_s"] == 0.0
