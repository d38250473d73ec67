"""The closed chain of robot + held payload against Pinocchio's constrained dynamics (math §12)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import get_robot
from hypothesis import given, settings
from hypothesis import strategies as st

from dffsm.exceptions import InvalidParameterError, ShapeError
from dffsm.model.closed_chain import ClosedChain, Payload

SEEDS = st.integers(0, 2**31 - 1)
ROBOTS = ["paper", "variant", "dual-ur5"]


def held_chain(robot, seed: int, mass: float = 3.0) -> tuple[ClosedChain, np.ndarray]:
    """A payload between the tools of a seeded configuration, held there (the loop closed at q0)."""
    rng = np.random.default_rng(seed)
    q0 = robot.random_configuration(rng)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q0)
    oMa, oMb = (data.oMf[f] for f in robot.frame_ids[:2])
    turn = np.zeros(3) if robot.root == "planar" else rng.standard_normal(3)
    oMt = pin.SE3(pin.exp3(turn), 0.5 * (oMa.translation + oMb.translation) + [0.05, -0.02, 0.0])
    grasps = [((oMt.inverse() * M).translation, (oMt.inverse() * M).rotation) for M in (oMa, oMb)]
    inertia = np.diag([0.05, 0.07, 0.09]) + 0.01 * np.ones((3, 3))
    return robot.with_payload(Payload(mass, inertia), grasps), q0


def loop_rates(chain: ClosedChain, q: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Arm rates that keep the loop closed: a random point of ``J_c*``'s null space."""
    Jc = chain.dynamics(q, np.zeros(chain.n)).Jc
    null = np.linalg.svd(Jc)[2][chain.c :].T
    return null @ rng.standard_normal(null.shape[1])


def pinocchio_solution(chain: ClosedChain, q, nu, tau):
    """Pinocchio's constraintDynamics on the full model, base free: nu_dot, lambda (world)."""
    cm = chain.constraint_model()
    models = pin.StdVec_RigidConstraintModel()
    models.append(cm)
    datas = pin.StdVec_RigidConstraintData()
    datas.append(cm.createData())
    data = chain.model.createData()
    pin.initConstraintDynamics(chain.model, data, models, datas)
    full = np.concatenate([np.zeros(chain.nb), tau])
    # proximal iterations: a planar root leaves three of the six rows empty
    prox = pin.ProximalSettings(1e-14, 1e-10, 200)
    a = pin.constraintDynamics(chain.model, data, q, nu, full, models, datas, prox)
    pin.framesForwardKinematics(chain.model, data, q)
    R = (data.oMi[chain.joint_b] * chain.joint_b_tool).rotation
    world = np.concatenate([R @ data.lambda_c[:3], R @ data.lambda_c[3:]])
    return np.array(a), world[chain.rows]


@pytest.mark.parametrize("name", ROBOTS)
@settings(max_examples=8, deadline=None)
@given(seed=SEEDS, with_momentum=st.booleans())
def test_accelerations_and_grip_match_pinocchio_constraint_dynamics(name, seed, with_momentum):
    robot = get_robot(name)
    chain, _ = held_chain(robot, seed)
    rng = np.random.default_rng([seed, 1])
    q = robot.random_configuration(rng)
    dq = loop_rates(chain, q, rng)
    h = rng.standard_normal(robot.nb) if with_momentum else None
    tau = 5 * rng.standard_normal(robot.n)
    s = chain.forward(q, dq, tau, h)
    a, lam = pinocchio_solution(chain, q, s.nu, tau)
    nu_dot = s.T @ s.ddq + s.base_drift
    scale = 1 + np.abs(a).max()
    np.testing.assert_allclose(nu_dot, a, atol=1e-8 * scale)
    np.testing.assert_allclose(s.grip, lam, atol=1e-8 * (1 + np.abs(lam).max()))
    # the loop holds at acceleration level, and the momentum is the one asked for
    np.testing.assert_allclose(s.Jc @ s.ddq + s.gamma_c, 0.0, atol=1e-9 * scale)
    if h is not None:
        np.testing.assert_allclose(chain.momentum(q, s.nu), h, atol=1e-10)


@pytest.mark.parametrize("name", ROBOTS)
def test_grip_has_no_base_rows_so_the_momentum_is_the_trees(name):
    """J_c's base columns vanish: a rigid motion of the whole system moves both ends alike."""
    robot = get_robot(name)
    chain, q0 = held_chain(robot, 3)
    model, data = chain.model, chain.data
    pin.computeJointJacobians(model, data, q0)
    pin.forwardKinematics(model, data, q0, np.zeros(model.nv), np.zeros(model.nv))
    Jc, _, _ = chain._loop(data)  # noqa: SLF001 - the full-width Jacobian, before T
    np.testing.assert_allclose(Jc[:, : robot.nb], 0.0, atol=1e-12)


@pytest.mark.parametrize("name", ["paper", "dual-ur5"])
@settings(max_examples=3, deadline=None)
@given(seed=SEEDS)
def test_a_free_hold_keeps_energy_momentum_and_the_loop(name, seed):
    """Unactuated, the held chain keeps its kinetic energy and momentum, and its loop closed."""
    robot = get_robot(name)
    chain, q = held_chain(robot, seed)
    rng = np.random.default_rng([seed, 2])
    dq = 0.3 * loop_rates(chain, q, rng)
    h = 0.5 * rng.standard_normal(robot.nb)
    tau = np.zeros(robot.n)

    def energy(q, dq):
        s = chain.dynamics(q, dq, h)
        M = pin.crba(chain.model, chain.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        return 0.5 * s.nu @ M @ s.nu, chain.momentum(q, s.nu)

    e0, h0 = energy(q, dq)
    for _ in range(100):
        q, dq = chain.rk4_step(q, dq, tau, 2e-3, h)
    e1, h1 = energy(q, dq)
    assert abs(e1 - e0) <= 1e-6 * e0
    np.testing.assert_allclose(h1, h0, atol=1e-9)
    assert np.abs(chain.loop_error(q)).max() < 1e-6


@pytest.mark.parametrize("name", ROBOTS)
def test_internal_directions_span_the_grasp_maps_null_space(name):
    robot = get_robot(name)
    chain, q0 = held_chain(robot, 5)
    rng = np.random.default_rng(5)
    s = chain.forward(q0, loop_rates(chain, q0, rng), rng.standard_normal(robot.n))
    N = chain.internal_directions(s)
    c = chain.c
    assert N.shape == (2 * c, c)
    np.testing.assert_allclose(N.T @ N, np.eye(c), atol=1e-12)
    G = np.hstack([chain._shift(chain._lever_a()), chain._shift(s.lever_b)])  # noqa: SLF001
    np.testing.assert_allclose(G @ N, 0.0, atol=1e-12)
    # w_a + w_b is the payload's inertial wrench; the internal wrench is what is left over
    assert s.ddq is not None and s.grip is not None and s.internal is not None
    F = chain.object_wrench(s, s.Jo @ s.ddq + s.gamma_o)
    w_b = chain.at_com(-s.grip, s.lever_b)
    w_a = F - w_b
    np.testing.assert_allclose(s.internal, 0.5 * (w_b - w_a), atol=1e-10)


def test_bad_grasps_and_payloads_are_refused_by_name():
    robot = get_robot("paper")
    eye = np.eye(3)
    with pytest.raises(InvalidParameterError, match="grasps"):
        robot.with_payload(Payload(1.0, eye), [(np.zeros(3), eye)])
    with pytest.raises(ShapeError, match=r"grasps\[1\] point"):
        robot.with_payload(Payload(1.0, eye), [(np.zeros(3), eye), (np.zeros(2), eye)])
    with pytest.raises(ShapeError, match="payload.inertia"):
        robot.with_payload(Payload(1.0, np.eye(2)), [(np.zeros(3), eye)] * 2)
    with pytest.raises(InvalidParameterError, match="payload.mass"):
        robot.with_payload(Payload(-1.0, eye), [(np.zeros(3), eye)] * 2)
    with pytest.raises(InvalidParameterError, match="positive definite"):
        robot.with_payload(Payload(1.0, -eye), [(np.zeros(3), eye)] * 2)
    chain, q0 = held_chain(robot, 0)
    with pytest.raises(ShapeError, match="tau"):
        chain.forward(q0, np.zeros(robot.n), np.zeros(robot.n + 1))
