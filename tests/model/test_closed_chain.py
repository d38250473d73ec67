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


def two_grips(chain: ClosedChain, q, nu, tau):
    """The payload as a body of its own, free, held by two 6-D welds: both grips from Pinocchio.

    Returns:
        Tool a's and tool b's wrenches on the payload at its CoM (world), and nu_dot.
    """
    robot = chain.robot
    model = pin.Model(robot.model)
    body = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "payload")
    inertia = pin.Inertia(chain.payload.mass, np.zeros(3), np.asarray(chain.payload.inertia))
    model.appendBodyToJoint(body, inertia, pin.SE3.Identity())
    data = model.createData()
    held_b = chain._held_a * chain.joint_a_payload.inverse() * chain.joint_a_handle  # noqa: SLF001
    ends = []
    for frame, held in zip(robot.frame_ids[:2], (chain._held_a, held_b), strict=True):  # noqa: SLF001
        ends.append((int(model.frames[frame].parentJoint), pin.SE3(model.frames[frame].placement),
                     held))  # fmt: skip
    pin.framesForwardKinematics(chain.model, chain.data, q)
    pose = chain.data.oMf[chain.payload_frame]
    J = pin.computeFrameJacobian(chain.model, chain.data, q, chain.payload_frame, pin.LOCAL)
    twist = J @ nu
    Q, V = np.concatenate([q, pin.SE3ToXYZQUAT(pose)]), np.concatenate([nu, twist])
    models, datas = pin.StdVec_RigidConstraintModel(), pin.StdVec_RigidConstraintData()
    for joint, place, held in ends:
        cm = pin.RigidConstraintModel(pin.ContactType.CONTACT_6D, model, joint, place, body, held,
                                      pin.ReferenceFrame.LOCAL)  # fmt: skip
        models.append(cm)
        datas.append(cm.createData())
    pin.initConstraintDynamics(model, data, models, datas)
    full = np.concatenate([np.zeros(robot.nb), tau, np.zeros(6)])
    a = pin.constraintDynamics(model, data, Q, V, full, models, datas,
                               pin.ProximalSettings(1e-14, 1e-10, 500))  # fmt: skip
    pin.framesForwardKinematics(model, data, Q)
    com = data.oMi[body].translation
    out = []
    for k, (joint, place, _) in enumerate(ends):
        tool = data.oMi[joint] * place
        lam = data.lambda_c[6 * k : 6 * k + 6]  # on the tool, its frame: the payload feels -lam
        f, m = -tool.rotation @ lam[:3], -tool.rotation @ lam[3:]
        out.append(np.concatenate([f, m + np.cross(tool.translation - com, f)]))
    return out[0], out[1], np.array(a)[: robot.model.nv]


@pytest.mark.parametrize("name", ROBOTS)
@settings(max_examples=5, deadline=None)
@given(seed=SEEDS)
def test_the_internal_wrench_is_pinocchios_with_the_payload_a_body_of_its_own(name, seed):
    """Held by two welds instead of fixed to tool a: the same motion, the same two grips."""
    robot = get_robot(name)
    chain, _ = held_chain(robot, seed)
    rng = np.random.default_rng([seed, 3])
    q = robot.random_configuration(rng)
    dq = loop_rates(chain, q, rng)
    h = rng.standard_normal(robot.nb)
    tau = 5 * rng.standard_normal(robot.n)
    s = chain.forward(q, dq, tau, h)
    w_a, w_b, a = two_grips(chain, q, s.nu, tau)
    rows = [0, 1, 5] if robot.root == "planar" else list(range(6))
    assert s.internal is not None
    scale = 1 + np.abs(w_a).max() + np.abs(w_b).max()
    np.testing.assert_allclose(s.internal, (0.5 * (w_b - w_a))[rows], atol=1e-8 * scale)
    np.testing.assert_allclose(s.T @ s.ddq + s.base_drift, a, atol=1e-8 * (1 + np.abs(a).max()))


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
    G = np.hstack([chain._shift(s.lever_a), chain._shift(s.lever_b)])  # noqa: SLF001
    np.testing.assert_allclose(G @ N, 0.0, atol=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_the_reduced_coriolis_matrix_is_skew_and_makes_the_bias(name):
    """n* = C* dq + the momentum's part, and M*_dot - 2 C* is skew (math section 2.4)."""
    robot = get_robot(name)
    chain, q = held_chain(robot, 6)
    rng = np.random.default_rng(6)
    dq = loop_rates(chain, q, rng)
    h = rng.standard_normal(robot.nb)
    s = chain.dynamics(q, dq, h)
    np.testing.assert_allclose(s.bias, s.C @ dq + s.momentum_bias, atol=1e-10)
    assert np.abs(chain.dynamics(q, dq).momentum_bias).max() == 0.0
    eps = 1e-6
    nu0 = s.T @ dq  # the motion C* belongs to: zero momentum
    ahead, behind = (pin.integrate(chain.model, q, k * eps * nu0) for k in (1, -1))
    M_dot = (chain.dynamics(ahead, dq).M - chain.dynamics(behind, dq).M) / (2 * eps)
    S = M_dot - 2 * s.C
    np.testing.assert_allclose(S + S.T, 0.0, atol=1e-6 * (1 + np.abs(M_dot).max()))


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
    with pytest.raises(InvalidParameterError, match="triangle inequality"):
        robot.with_payload(Payload(1.0, np.diag([0.1, 0.1, 0.3])), [(np.zeros(3), eye)] * 2)
    chain, q0 = held_chain(robot, 0)
    with pytest.raises(ShapeError, match="tau"):
        chain.forward(q0, np.zeros(robot.n), np.zeros(robot.n + 1))
