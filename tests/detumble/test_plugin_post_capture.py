"""A post-capture controller of one's own: one subclass in a file, named in the scenario."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from dffsm.scenario import ScenarioError
from dffsm.simulation import simulate

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "simulation"))
from test_capture import _quick_capture  # noqa: E402 - the capture tests' quick scenario

PLUGIN = Path(__file__).resolve().parents[1] / "plugins" / "post_capture.py"

pytest.importorskip("mujoco")


def test_a_plugin_takes_over_at_the_closure_with_its_own_table() -> None:
    spec = f"{PLUGIN}:JointDamper"
    scenario = _quick_capture(hold=0.6, post_capture=spec).with_table("post_capture_params", k=8.0)
    r = simulate(scenario)
    post = r.info["capture"]["post_capture"]
    ticks = round(0.6 * scenario.control.rate)
    assert post["controller"] == spec and post["k"] == 8.0
    assert abs(post["steps"] - ticks) <= 1  # every tick from the closure on
    assert r.info["loop"].startswith("objects")


def test_an_unknown_post_capture_name_lists_the_valid_ones() -> None:
    with pytest.raises(ScenarioError, match="'approach', 'coordinated'"):
        _quick_capture(post_capture="detumbler")
