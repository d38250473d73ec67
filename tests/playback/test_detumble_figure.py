"""The post-capture figure: spin, internal force, base attitude and torques, closure marked."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from capture_helpers import CLOSES_AT, with_target
from test_viz import synthetic_result

from dffsm import registry
from dffsm.detumble.metrics import base_angles, internal_forces
from dffsm.playback import detumble as figure
from dffsm.playback.options import FigureOptions, Run
from dffsm.results import Result


def _held(closes_at: float | None = CLOSES_AT) -> Result:
    r = with_target(synthetic_result("paper", duration=2.0), closes_at=closes_at)
    n = len(r.t)
    force = np.zeros((n, 2, 3))
    force[:, 0, 0], force[:, 1, 0] = 1.0 + r.t, -2.0  # |f_a - f_b| / 2 = (3 + t) / 2
    spin = np.zeros((n, 6))
    spin[:, 5] = 0.05 * np.exp(-r.t)
    return Result(**{**r.__dict__, "grasp_force": force, "target_v": spin})


def test_it_applies_to_a_capture_that_closed_only() -> None:
    assert figure.has_hold(_held())
    assert not figure.has_hold(_held(closes_at=None))
    assert not figure.has_hold(synthetic_result("paper", duration=2.0))
    assert registry.FIGURES["detumble"].applies_to(_held())


def test_it_draws_the_internal_force_after_the_closure_and_the_base_angle(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    kept: list[Any] = []
    monkeypatch.setattr(figure, "save_figure", lambda fig, path, *a: kept.append(fig) or path)
    r = _held()
    figure.detumble([Run("run", r)], tmp_path / "detumble.png", FigureOptions(dpi=60))
    ax_w, ax_f, ax_b, _ = kept[0].axes
    t, f = (np.asarray(a) for a in ax_f.lines[0].get_data())
    assert np.all(np.isnan(f[t < CLOSES_AT - 1e-9]))
    held = t >= CLOSES_AT
    np.testing.assert_allclose(f[held], 0.5 * (3.0 + t[held]), rtol=1e-12)
    # the closure is marked on every panel
    for ax in kept[0].axes:
        assert any(np.allclose(line.get_xdata(), CLOSES_AT) for line in ax.lines[1:])
    t_b, b = (np.asarray(a) for a in ax_b.lines[0].get_data())
    assert b[0] == 0.0 and np.all(b >= 0)


def test_base_angles_and_internal_forces_against_their_definitions() -> None:
    rng = np.random.default_rng(0)
    forces = rng.standard_normal((5, 2, 3))
    expected = [0.5 * np.linalg.norm(f[0] - f[1]) for f in forces]
    np.testing.assert_allclose(internal_forces(forces), expected)
    # planar: the yaw from (cos, sin), unwrapped through +-pi
    yaw = np.array([3.0, 3.1, -3.1, -3.0])
    q = np.column_stack([0 * yaw, 0 * yaw, np.cos(yaw), np.sin(yaw)])
    np.testing.assert_allclose(base_angles(q, True), [0, 0.1, 2 * np.pi - 6.1, 2 * np.pi - 6.0])
    # free-flyer: a turn of 0.3 rad about a tilted axis, whatever the quaternion's sign
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    half = 0.15
    quat = np.array([[0, 0, 0, 1.0], [*np.sin(half) * axis, np.cos(half)],
                     [*(-np.sin(half) * axis), -np.cos(half)]])  # fmt: skip
    q = np.column_stack([np.zeros((3, 3)), quat])
    np.testing.assert_allclose(base_angles(q, False), [0.0, 0.3, 0.3], atol=1e-12)
