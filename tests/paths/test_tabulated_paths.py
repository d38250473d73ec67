"""The path types: a path's table holds its pointwise values; a motion's rate is its derivative."""

from __future__ import annotations

import numpy as np
import pytest

import dffsm.paths


@pytest.mark.parametrize(
    "path",
    [
        dffsm.paths.CirclePath(center=(0.1, 2.2), radius=0.1, omega=0.3, phase=0.2),
        dffsm.paths.CirclePath(
            center=(0.0, 1.0, 0.5), radius=0.05, omega=0.6, u=(0.8, 0.6, 0.0), v=(0.0, 0.0, 1.0)
        ),
        dffsm.paths.SinusoidPath(center=(0.0, 1.0), amplitude=(0.1, 0.2), omega=(1.0, 2.0)),
        dffsm.paths.LinePath(start=(0.0, 1.0), velocity=(0.01, -0.02)),
        dffsm.paths.ConstantPath(point=(0.3, 1.2)),
        dffsm.paths.MinimumJerkPath(start=(0.0, 1.0), goal=(0.2, 1.1), duration=2.0, t0=0.5),
    ],
)
def test_tabulated_paths_match_pointwise_evaluation(path):
    times = np.arange(4000) * 1e-3
    many = path.evaluate_many(times)
    for k in (0, 1, 499, 1500, 3999):
        for i, value in enumerate(path.evaluate(float(times[k]))):
            np.testing.assert_allclose(many[i][k], value, rtol=0, atol=1e-14)
    # a minimum-jerk move is smooth: its velocity is the derivative of its position
    fd = np.gradient(many[0], times, axis=0)
    np.testing.assert_allclose(fd[1:-1], many[1][1:-1], atol=1e-5)
