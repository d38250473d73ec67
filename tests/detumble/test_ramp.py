"""The detumbling ramp: its clock's rates, and the held points' rates on it, by differences."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from dffsm.target.motion import blend_weight, detumble_time

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "target"))
from test_approach import _reference  # noqa: E402 - the approach's own test builds the reference

from dffsm.numerics.so3 import rotation_matrices, rotation_vectors  # noqa: E402


def _R(w: np.ndarray) -> np.ndarray:
    return rotation_matrices(np.ascontiguousarray(w).reshape(1, 3))[0].reshape(3, 3)


@pytest.mark.parametrize("duration", [0.5, 4.0])
def test_the_clock_slows_from_one_to_rest_with_exact_rates(duration: float) -> None:
    dt = 1e-6 * duration
    assert detumble_time(0.0, duration) == (0.0, 1.0, 0.0)
    assert detumble_time(2 * duration, duration) == (0.5 * duration, 0.0, 0.0)
    for u in (0.1, 0.37, 0.5, 0.8, 0.99):
        e = u * duration
        lo, mid, hi = (detumble_time(x, duration) for x in (e - dt, e, e + dt))
        assert abs((hi[0] - lo[0]) / (2 * dt) - mid[1]) < 1e-8
        assert abs((hi[1] - lo[1]) / (2 * dt) - mid[2]) < 1e-6 / duration
        assert abs(mid[1] - (1.0 - blend_weight(e, duration)[0])) < 1e-15
    # the clock is continuous where the ramp ends
    assert abs(detumble_time(duration * (1 - 1e-9), duration)[0] - 0.5 * duration) < 1e-8


@pytest.mark.parametrize("name", ["capture_planar.toml", "capture_3d.toml",
                                  "capture_3d.toml:tumbling"])  # fmt: skip
def test_held_points_on_the_ramp_have_exact_rates_and_come_to_rest(name: str) -> None:
    scenario, robot, ref = _reference(name)
    start = ref.start
    assert start is not None and ref.detumble_time > 0
    planar = robot.root == "planar"
    points = np.array([[0.1, 0.02, 0.0], [-0.1, 0.0, 0.0 if planar else 0.03]])
    rotations = np.array([np.eye(3), _R(np.array([0.0, 0.0, 0.4]))])
    ref.grasped(points, rotations)
    ref.observe(start)
    assert ref.closed_state is start
    ref.observe(type(start)(start.t + 1.0, start.p + 1.0, start.R, start.v, start.w))
    assert ref.closed_state is start  # later measurements do not move the ramp's start
    pe = len(robot.pos_rows)
    D = ref.detumble_time
    dt = 1e-5
    x0 = ref.evaluate(0.0)[1].copy()
    assert np.abs(x0).max() > 0  # it starts moving with the target
    for t in (0.3 * D, 0.6 * D, 0.95 * D):
        lo, mid, hi = ([a.copy() for a in ref.evaluate(s)] for s in (t - dt, t, t + dt))
        width = len(mid[0]) // 2
        for i in range(2):
            p = slice(i * width, i * width + pe)
            assert np.allclose((hi[0][p] - lo[0][p]) / (2 * dt), mid[1][p], atol=1e-7)
            o = slice(i * width + pe, (i + 1) * width)
            if width == pe + 3:
                rel = np.ascontiguousarray(_R(hi[0][o]) @ _R(lo[0][o]).T).reshape(1, 9)
                assert np.allclose(rotation_vectors(rel)[0] / (2 * dt), mid[1][o], atol=1e-6)
            elif width == pe + 1:
                assert abs((hi[0][o] - lo[0][o])[0] / (2 * dt) - mid[1][o][0]) < 1e-6
        assert np.allclose((hi[1] - lo[1]) / (2 * dt), mid[2], atol=2e-5)
    x_end, xd_end, xdd_end = (a.copy() for a in ref.evaluate(D + 1.0))
    assert np.allclose(xd_end, 0.0, atol=1e-14) and np.allclose(xdd_end, 0.0, atol=1e-14)
    assert np.allclose(ref.evaluate(D + 5.0)[0], x_end, atol=1e-14)
