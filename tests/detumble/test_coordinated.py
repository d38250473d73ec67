"""The coordinated controller on the closed chain: it detumbles, and splits the load evenly."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import get_robot

from dffsm.detumble.coordinated import CoordinatedDetumbling
from dffsm.measurement import Measurement
from dffsm.model.closed_chain import ClosedChain
from dffsm.target.motion import TargetState

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "model"))
from test_closed_chain import held_chain, loop_rates  # noqa: E402 - the model test's own chain

H = 2e-3


#: Seeds whose held chain is away from a singularity (its target Jacobian's smallest
#: singular value in the loop's null space above the damping's threshold).
SEEDS = {"paper": 7, "dual-ur5": 6}


def spinning(name: str, speed: float):
    """A held payload moving with the arms (the loop closed), as at a grasp's closure."""
    robot = get_robot(name)
    seed = SEEDS[name]
    chain, q = held_chain(robot, seed)
    dq = loop_rates(chain, q, np.random.default_rng(seed))
    dq *= speed / np.abs(dq).max()
    s = chain.dynamics(q, dq)
    pose = chain.data.oMf[chain.payload_frame]
    twist = np.zeros(6)
    twist[chain.rows] = s.twist
    closed = TargetState(0.0, pose.translation.copy(), pose.rotation.copy(), twist[:3], twist[3:])
    return robot, chain, q, dq, closed


def run(chain: ClosedChain, true: ClosedChain, q, dq, closed, seconds: float, **gains):
    ctrl = CoordinatedDetumbling(chain, closed, H, 2.0, **gains)
    h = np.zeros(chain.nb)
    rows = []
    for k in range(int(seconds / H)):
        t = k * H
        nu = true.velocity(q, dq, h)
        tau = ctrl.step(t, Measurement(t, q, nu, np.zeros(1)))
        state = true.forward(q, dq, tau, h)
        rows.append((t, np.abs(state.twist).max(), np.abs(state.internal).max(), abs(nu[2])
                     if chain.planar else np.linalg.norm(nu[3:6])))  # fmt: skip
        q, dq = true.rk4_step(q, dq, tau, H, h)
    return ctrl, np.array(rows), q


@pytest.mark.parametrize("name", ["paper", "dual-ur5"])
def test_the_held_target_comes_to_rest_with_no_internal_wrench_on_its_own_model(name: str) -> None:
    _, chain, q, dq, closed = spinning(name, 1.0)
    _, rows, q_end = run(chain, chain, q, dq, closed, 4.0)
    twist0 = np.abs(closed.v).max() + np.abs(closed.w).max()
    assert rows[-1, 1] < 0.01 * twist0
    # on its own model the controller's grip leaves nothing internal, but for what its
    # feedback on the loop's drift (RK4's, ~1e-9 m/s here) asks beyond the model's own
    assert rows[:, 2].max() < 1e-4 * chain.payload.mass
    assert rows[0, 2] < 1e-12 * chain.payload.mass
    assert np.abs(chain.loop_error(q_end)).max() < 1e-5  # RK4 alone; the loop feedback holds it


# the dual UR5's case takes ~8 s: a slow test
@pytest.mark.parametrize("name", ["paper", pytest.param("dual-ur5", marks=pytest.mark.slow)])
def test_a_heavier_true_robot_is_detumbled_too(name: str) -> None:
    robot, chain, q, dq, closed = spinning(name, 1.0)
    held = [(p.translation, p.rotation) for p in (chain._held_a, chain._held_a * (  # noqa: SLF001
        chain.joint_a_payload.inverse() * chain.joint_a_handle))]  # fmt: skip
    true = ClosedChain(robot.perturbed(mass_scale=1.2, inertia_scale=1.2), chain.payload, held)
    _, rows, _ = run(chain, true, q, dq, closed, 3.5)
    assert rows[-1, 1] < 0.02 * (np.abs(closed.v).max() + np.abs(closed.w).max())


def test_a_squeeze_is_the_internal_force_asked_for() -> None:
    _, chain, q, dq, closed = spinning("dual-ur5", 0.5)
    ctrl = CoordinatedDetumbling(chain, closed, H, 2.0, squeeze=3.0)
    tau = ctrl.step(0.0, Measurement(0.0, q, chain.velocity(q, dq, None), np.zeros(1)))
    s = chain.forward(q, dq, tau)
    assert s.internal is not None
    line = s.lever_a - s.lever_b
    np.testing.assert_allclose(s.internal[:3], 3.0 * line / np.linalg.norm(line), atol=1e-9)
    # the pair acts along the line between the grasps: no net moment of its own
    np.testing.assert_allclose(s.internal[3:], np.cross(0.5 * (s.lever_a + s.lever_b),
                                                        s.internal[:3]), atol=1e-9)  # fmt: skip
