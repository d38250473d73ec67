"""The smoke test of a registry member: it runs, on a planar or a free-flyer robot, and tracks.

Shared by the test parametrized over the registry (``control/test_registered_members.py``)
and the test that registers new members at run time (``package/test_extending.py``), so a
new member is covered without an edit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dffsm.scenario import Scenario, load_scenario
from dffsm.simulation import simulate

SIMS = Path(__file__).resolve().parents[1] / "sims"
PAPER = load_scenario(SIMS / "paper.toml")

#: The controller each family's member runs under (its own, for a controller).
HOSTS = {"observer": "adsc", "adaptive law": "adsc-smdo"}


def run_member(kind: str, name: str, base: Scenario = PAPER, duration: float = 0.5):
    """Run a member of the controller, observer or adaptive-law family for ``duration``.

    Returns:
        The result, after checking that the torques are finite and nonzero and the
        end effectors stay on their paths to within 0.2 m over the last 0.1 s.
    """
    scenario = base
    if kind == "controller":
        scenario = scenario.with_control(controller=name, observer="")
    elif kind == "observer":
        scenario = scenario.with_control(controller=HOSTS[kind], observer=name)
    else:
        scenario = scenario.with_control(controller=HOSTS[kind], observer="")
        scenario = scenario.with_table("adsc", adaptive_law=name, gamma_k=0.5)
    result = simulate(scenario, duration=duration)
    assert np.isfinite(result.tau).all() and np.abs(result.tau).max() > 0
    late = result.t >= duration - 0.1
    pe = result.ee_dim
    err = np.linalg.norm((result.x - result.x_des)[late].reshape(late.sum(), -1, pe), axis=2)
    assert err.max() < 0.2
    return result
