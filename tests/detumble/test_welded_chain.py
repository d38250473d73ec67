"""The closed-chain model against MuJoCo's welded robot + target, to the soft welds' own give."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dffsm.model.closed_chain import Payload
from dffsm.scenario import load_scenario
from dffsm.simulation.build import build

pytest.importorskip("mujoco")

SIMS = Path(__file__).resolve().parents[2] / "sims"


# the dual UR5's plant takes ~30 s to build on a cold cache: the spatial case is a slow test
@pytest.mark.parametrize(
    "name", ["capture_planar.toml", pytest.param("capture_3d.toml", marks=pytest.mark.slow)]
)
def test_mujocos_welded_system_follows_the_closed_chain_within_its_welds_give(name: str) -> None:
    """Welded at the start, both move under the same torques for 1 s.

    MuJoCo's welds are soft (solref/solimp): the loop opens by some small
    amount ``g`` along its run. The joint angles agree to a small multiple of
    ``g`` (measured: 3.1 g planar), and the whole system's momentum stays.
    """
    scenario = load_scenario(SIMS / name)
    _, plant, _, _, q0, v0 = build(scenario)
    plant.reset(q0, v0, 0.0)
    plant.close_grasp()
    points, rotations = plant.grasp_points()
    target = scenario.target
    assert target is not None
    chain = plant.robot.with_payload(
        Payload(target.mass, target.inertia_matrix), [(points[i], rotations[i]) for i in range(2)]
    )
    nb, n = plant.nb, plant.robot.n
    h = plant.system_momentum()
    q, dq = plant.q.copy(), plant.v[nb:].copy()
    assert np.allclose(chain.velocity(q, dq, h), plant.v, atol=1e-12)
    tau = 0.5 * np.random.default_rng(0).standard_normal(n)
    gap = apart = 0.0
    for _ in range(500):
        plant.step(tau, 2e-3)
        q, dq = chain.rk4_step(q, dq, tau, 2e-3, h)
        gap = max(gap, float(np.abs(chain.loop_error(plant.q)).max()))
        apart = max(apart, float(np.abs(plant.q[-n:] - q[-n:]).max()))
    assert 0 < gap < 1e-5
    assert apart < 10 * gap
    assert np.abs(plant.system_momentum() - h).max() < 1e-6 * (1 + np.abs(h).max())
    assert np.abs(chain.loop_error(q)).max() < 1e-8  # the model's own loop, RK4 only
