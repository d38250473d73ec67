"""The registry smoke test: every controller, observer and adaptive law runs, planar and
free-flyer, on the fused loop."""

from __future__ import annotations

from pathlib import Path

import pytest
from smoke import run_member

from dffsm import registry
from dffsm.scenario import load_scenario

SIMS = Path(__file__).resolve().parents[2] / "sims"
PAPER = load_scenario(SIMS / "paper.toml")
UR5 = load_scenario(SIMS / "spatial_ur5.toml")


MEMBERS = [
    (kind, name)
    for kind in ("controller", "observer", "adaptive law")
    for name in registry.names(kind)
]


# The free-flyer column compiles every member's kernels for the UR5's shape (~20 s each
# on a fresh install): it runs with the slow tests, which CI runs too.
@pytest.mark.parametrize(
    "base", [PAPER, pytest.param(UR5, marks=pytest.mark.slow)], ids=["paper", "dual-ur5"]
)
@pytest.mark.parametrize("kind, name", MEMBERS, ids=[f"{k}:{n}" for k, n in MEMBERS])
def test_every_registered_member_runs(base, kind, name):
    result = run_member(kind, name, base)
    # the built-ins are compiled: they run on the fused loop
    assert result.info["loop"] == "fused"
