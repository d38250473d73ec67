"""Reduced dynamics against the full Pinocchio model: the properties of docs/math.md section 2."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state
from hypothesis import given, settings
from hypothesis import strategies as st
from oracles import rk4_step

from dffsm.model.jhat import jhat_into, regressor_transpose_into, velocity_bodies

SEEDS = st.integers(0, 2**31 - 1)
PROPERTY = settings(max_examples=15, deadline=None)


def moved(robot, q, nu, h):
    return pin.integrate(robot.model, q, h * nu)


@PROPERTY
@given(seed=SEEDS)
def test_inertia_symmetric_positive_definite(robot, seed):
    q, dq = random_state(robot, seed)
    M = robot.reduced_dynamics(q, dq).M
    np.testing.assert_allclose(M, M.T, atol=1e-12 * np.abs(M).max())
    assert np.linalg.eigvalsh(0.5 * (M + M.T)).min() > 0


@PROPERTY
@given(seed=SEEDS)
def test_inertia_is_schur_complement(robot, seed):
    q, dq = random_state(robot, seed)
    nb = robot.nb
    H = pin.crba(robot.model, robot.data, q).copy()
    schur = H[nb:, nb:] - H[nb:, :nb] @ np.linalg.solve(H[:nb, :nb], H[:nb, nb:])
    red = robot.reduced_dynamics(q, dq)
    np.testing.assert_allclose(red.M, schur, atol=1e-12 * np.abs(H).max())
    np.testing.assert_allclose(red.M, red.T.T @ H @ red.T, atol=1e-12 * np.abs(H).max())


@PROPERTY
@given(seed=SEEDS)
def test_mdot_minus_2c_is_skew_symmetric(robot, seed):
    q, dq = random_state(robot, seed)
    red = robot.reduced_dynamics(q, dq)
    h = 1e-6
    Mp = robot.reduced_dynamics(moved(robot, q, red.nu, h), dq).M
    Mm = robot.reduced_dynamics(moved(robot, q, red.nu, -h), dq).M
    S = (Mp - Mm) / (2 * h) - 2 * red.C
    scale = np.abs(red.C).max() + 1e-9
    assert np.abs(S + S.T).max() < 1e-6 * scale
    # and it is not trivially zero: C carries the velocity
    assert np.abs(red.C).max() > 0


@PROPERTY
@given(seed=SEEDS)
def test_coriolis_long_form(robot, seed):
    """T' H T_dot vanishes because T' H = [0, M*]; so C* = T' C T is the whole term."""
    q, dq = random_state(robot, seed)
    red = robot.reduced_dynamics(q, dq)
    H = pin.crba(robot.model, robot.data, q).copy()
    TH = red.T.T @ H
    assert np.abs(TH[:, : robot.nb]).max() < 1e-12 * np.abs(H).max()
    np.testing.assert_allclose(TH[:, robot.nb :], red.M, atol=1e-12 * np.abs(H).max())
    h = 1e-6
    Tp = robot.velocity_map(moved(robot, q, red.nu, h))
    Tm = robot.velocity_map(moved(robot, q, red.nu, -h))
    Tdot = (Tp - Tm) / (2 * h)
    Cfull = pin.computeCoriolisMatrix(robot.model, robot.data, q, red.nu).copy()
    long_form = red.T.T @ Cfull @ red.T + red.T.T @ H @ Tdot
    np.testing.assert_allclose(red.C, long_form, atol=1e-6 * (np.abs(red.C).max() + 1))


@PROPERTY
@given(seed=SEEDS)
def test_reduced_equation_matches_aba(robot, seed):
    q, dq = random_state(robot, seed)
    tau = np.random.default_rng(seed + 1).standard_normal(robot.n) * 5.0
    red = robot.reduced_dynamics(q, dq)
    a = pin.aba(robot.model, robot.data, q, red.nu, np.r_[np.zeros(robot.nb), tau])
    residual = red.M @ a[robot.nb :] + red.C @ dq - tau
    assert np.abs(residual).max() < 1e-10


@PROPERTY
@given(seed=SEEDS)
def test_generalized_jacobian_matches_finite_differences(robot, seed):
    q, dq = random_state(robot, seed)
    red = robot.reduced_dynamics(q, dq)
    h = 1e-6
    qp, qm = moved(robot, q, red.nu, h), moved(robot, q, red.nu, -h)
    xp, xm = robot.task_position(qp), robot.task_position(qm)
    rows_per_ee = len(robot.task_rows)
    fd = (xp - xm) / (2 * h)
    if robot.task == "pose" and robot.root == "free-flyer":
        # orientation rows are world angular velocities: difference the rotations
        for e, f in enumerate(robot.frame_ids):
            Rp = pin.updateFramePlacement(robot.model, robot.data, f).rotation
            pin.forwardKinematics(robot.model, robot.data, qp)
            Rp = pin.updateFramePlacement(robot.model, robot.data, f).rotation.copy()
            pin.forwardKinematics(robot.model, robot.data, qm)
            Rm = pin.updateFramePlacement(robot.model, robot.data, f).rotation.copy()
            fd[e * rows_per_ee + 3 : (e + 1) * rows_per_ee] = pin.log3(Rp @ Rm.T) / (2 * h)
    np.testing.assert_allclose(red.J @ dq, fd, atol=1e-6 * (np.abs(fd).max() + 1))


@PROPERTY
@given(seed=SEEDS)
def test_zero_momentum_velocity_has_zero_momentum(robot, seed):
    q, dq = random_state(robot, seed)
    nu = robot.zero_momentum_velocity(q, dq)
    np.testing.assert_array_equal(nu[robot.nb :], dq)
    assert np.abs(robot.base_momentum(q, nu)).max() < 1e-11
    # the world-frame (centroidal) momentum is zero too, linear and angular
    hg = pin.computeCentroidalMomentum(robot.model, robot.data, q, nu)
    assert np.abs(hg.vector).max() < 1e-11
    # while an arbitrary base velocity does carry momentum
    nu2 = nu.copy()
    nu2[0] += 0.1
    assert np.abs(robot.base_momentum(q, nu2)).max() > 1.0


@pytest.mark.parametrize("name", ["dual-ur5", "paper-free-flyer"])
def test_centroidal_route_agrees_with_h_rows(name):
    from conftest import get_robot

    robot = get_robot(name)
    for seed in range(5):
        q, _ = random_state(robot, seed)
        Ag = pin.computeCentroidalMap(robot.model, robot.data, q).copy()
        G_centroidal = -np.linalg.solve(Ag[:, :6], Ag[:, 6:])
        np.testing.assert_allclose(robot.velocity_map(q)[:6], G_centroidal, atol=1e-11)


@PROPERTY
@given(seed=SEEDS)
def test_kinematic_regressor_gives_end_effector_velocity(robot, seed):
    q, dq = random_state(robot, seed)
    red = robot.reduced_dynamics(q, dq)
    theta = robot.kinematic_parameters()
    Y = robot.kinematic_regressor(q, red.nu)
    assert Y.shape == (len(robot.pos_rows) * len(robot.end_effectors), theta.size)
    p, r = len(robot.pos_rows), len(robot.task_rows)
    xdot = red.J @ dq
    pos = np.concatenate([xdot[e * r : e * r + p] for e in range(len(robot.end_effectors))])
    np.testing.assert_allclose(Y @ theta, pos, atol=1e-12 * (np.abs(pos).max() + 1))
    np.testing.assert_allclose(robot.J_hat(q, theta), red.J, atol=1e-12)


@PROPERTY
@given(seed=SEEDS)
def test_virtual_manipulator_reproduces_positions(robot, seed):
    """p_e - p_G = sum_b R_b w_b exactly, against Pinocchio's own CoM and frames."""
    q, _ = random_state(robot, seed)
    rel = robot.kinematics.relative_positions(q)
    com = pin.centerOfMass(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    for e, f in enumerate(robot.frame_ids):
        np.testing.assert_allclose(rel[e], robot.data.oMf[f].translation - com, atol=1e-12)


def test_planar_parameters_drop_the_z_components(paper):
    theta = paper.kinematic_parameters()
    # two end effectors x seven bodies x (x, y)
    assert theta.size == 2 * 7 * 2
    assert paper.kinematics.mask[:, :, 2].sum() == 0


def test_wrong_theta_changes_j_hat(paper):
    q, _ = random_state(paper, 3)
    theta = paper.kinematic_parameters()
    assert np.abs(paper.J_hat(q, 1.05 * theta) - paper.J_hat(q, theta)).max() > 1e-3


def test_uniform_mass_scaling_leaves_kinematics_unchanged(paper):
    """docs/math.md section 3.3: a uniform mass scale leaves w_b and G alone."""
    heavy = paper.perturbed(mass_scale=1.3, inertia_scale=1.3)
    q, _ = random_state(paper, 4)
    np.testing.assert_allclose(heavy.kinematic_parameters(), paper.kinematic_parameters())
    np.testing.assert_allclose(heavy.velocity_map(q), paper.velocity_map(q), atol=1e-13)
    longer = paper.perturbed(length_scale={"a_link2": 1.1})
    assert np.abs(longer.kinematic_parameters() - paper.kinematic_parameters()).max() > 0.01


def test_perturbed_scales_masses_and_lengths(paper):
    p = paper.perturbed(mass_scale=1.1, inertia_scale={"base": 2.0}, length_scale={"a_link3": 2.0})
    assert p.total_mass == pytest.approx(1.1 * paper.total_mass)
    base = p.bodies[0]
    assert np.array(base.inertia) == pytest.approx(2.0 * np.array(paper.bodies[0].inertia))
    q = paper.neutral()
    # arm a points along +y: its last link (0.75 m) doubled moves the tip by 0.75 m
    dx = p.task_position(q) - paper.task_position(q)
    np.testing.assert_allclose(dx, [0.0, 0.75, 0.0, 0.0], atol=1e-12)
    # the original is untouched
    assert paper.total_mass == pytest.approx(150.0)


def rk4_momentum_drift(robot, h, duration=1.0):
    q, dq = random_state(robot, 11)
    v = robot.zero_momentum_velocity(q, 0.5 * dq)

    def accel(qq, vv):
        return robot.forward_dynamics(qq, vv, tau_of(qq))

    def tau_of(qq):
        # state-dependent, smooth, arbitrary torques
        return 3.0 * np.sin(np.arange(1, robot.n + 1) * qq[-robot.n :])

    worst = 0.0
    for _ in range(int(round(duration / h))):
        q, v = rk4_step(robot.model, q, v, accel, h)
        worst = max(worst, np.abs(robot.base_momentum(q, v)).max())
    return worst


@pytest.mark.parametrize("name", ["paper", "dual-ur5"])
def test_momentum_stays_zero_under_aba_rk4(name):
    from conftest import get_robot

    robot = get_robot(name)
    drift = rk4_momentum_drift(robot, 1e-3, duration=0.5)
    assert drift < 1e-9


@PROPERTY
@given(seed=SEEDS)
def test_compiled_kinematics_match_the_model(position_robot, seed):
    """The compiled J_hat and Y_k' z the loops call equal the model's NumPy J_hat and Y_k."""
    robot = position_robot
    kin = robot.kinematics
    q, dq = random_state(robot, seed)
    rng = np.random.default_rng(seed)
    theta = kin.parameters() * (1 + 0.1 * rng.standard_normal(kin.n_params))
    red = robot.reduced_dynamics(q, dq)
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, q)
    nv, n, nb, m = robot.nv, robot.n, robot.nb, robot.m
    pe, nbod = len(robot.pos_rows), robot.model.njoints - 1
    slots = np.argwhere(kin.mask).astype(np.int64).ravel()
    parent, vbody = np.asarray(kin.fk[1], dtype=np.int64), velocity_bodies(robot.model)
    R = kin.rotations(data).reshape(-1)
    Jh = np.zeros(m * n)
    sizes = (nv, n, nb, pe, nbod, m // pe, theta.size)
    jhat_into(R, theta, slots, parent, vbody, data.J, np.ascontiguousarray(red.T).ravel(), sizes,
              np.zeros(m // pe * nbod * 3), np.zeros(nbod * 3), np.zeros(m * nv), Jh)  # fmt: skip
    np.testing.assert_allclose(Jh.reshape(m, n), kin.jacobian(q, red.T, theta), atol=1e-13)
    z = rng.standard_normal(robot.m)
    ytz = np.zeros(theta.size)
    regressor_transpose_into(R, z, red.nu, slots, parent, vbody, data.J, (nv, pe, nbod, theta.size),
                             np.zeros(nbod * 3), ytz)  # fmt: skip
    np.testing.assert_allclose(ytz, kin.regressor(q, red.nu).T @ z, atol=1e-13)


@PROPERTY
@given(seed=SEEDS)
def test_compiled_body_rotations_match_pinocchio(robot, seed):
    q, _ = random_state(robot, seed)
    kin = robot.kinematics
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    np.testing.assert_allclose(kin.rotations_from_q(q), kin.rotations(data), atol=1e-14)


@PROPERTY
@given(seed=SEEDS)
def test_compiled_base_elimination_matches_the_model(robot, seed):
    """The loops' compiled T, M*, nu and C* equal the model API's (LAPACK) reduced dynamics."""
    from dffsm.model.elimination import base_elimination_into, reduced_coriolis_into

    q, dq = random_state(robot, seed)
    red = robot.reduced_dynamics(q, dq)
    nv, n, nb = robot.nv, robot.n, robot.nb
    model, data = robot.model, robot.model.createData()
    T = np.zeros((nv, n))
    T[nb:] = np.eye(n)
    M, nu, A, L = np.zeros(n * n), np.zeros(nv), np.zeros(nb * nb), np.zeros(nb * nb)
    assert base_elimination_into(pin.crba(model, data, q), dq, nb, n, T.reshape(-1), M, nu, A, L)
    C, CT = np.zeros(n * n), np.zeros(nv * n)
    Cf = pin.computeCoriolisMatrix(model, data, q, nu)
    reduced_coriolis_into(Cf, T.reshape(-1), CT, C, nv, n, nb)
    scale = max(1.0, float(np.abs(red.M).max()))
    np.testing.assert_allclose(T, red.T, atol=1e-12)
    np.testing.assert_allclose(M.reshape(n, n), red.M, atol=1e-12 * scale)
    np.testing.assert_allclose(nu, red.nu, atol=1e-12 * max(1.0, float(np.abs(red.nu).max())))
    np.testing.assert_allclose(
        C.reshape(n, n), red.C, atol=1e-11 * max(1.0, float(np.abs(red.C).max()))
    )


@PROPERTY
@given(seed=SEEDS)
def test_joint_angles_are_the_coordinates_integrate_moves(robot, seed):
    """Setting angles agrees with Pinocchio's integration from zero, continuous joints too."""
    rng = np.random.default_rng(seed)
    angles = rng.uniform(-np.pi, np.pi, robot.n)
    q0 = robot.random_configuration(rng)
    q = robot.with_joint_angles(q0, angles)
    zero = robot.with_joint_angles(q0, np.zeros(robot.n))
    expected = pin.integrate(robot.model, zero, np.concatenate([np.zeros(robot.nb), angles]))
    np.testing.assert_allclose(q, expected, rtol=0, atol=1e-14)
    np.testing.assert_allclose(robot.joint_angles(q), angles, rtol=0, atol=1e-14)
    base = robot.model.joints[2].idx_q  # the root's coordinates come first
    np.testing.assert_array_equal(q[:base], q0[:base])


class _Held:
    """A reference that holds one task point (m), at rest."""

    def __init__(self, x):
        self.x = np.asarray(x, dtype=float)

    def evaluate(self, t):
        return self.x, np.zeros_like(self.x), np.zeros_like(self.x)


def test_the_compiled_tick_has_pinocchios_jacobian_and_the_log_map_error(robot):
    """Position and (pose tasks) orientation rows of the loops' J_g, and tick.e."""
    from dffsm.control.tick import TickBuilder
    from dffsm.measurement import Measurement
    from dffsm.numerics.so3 import task_errors

    pe = len(robot.pos_rows)
    po = len(robot.task_rows) - pe
    for seed in range(3):
        q, dq = random_state(robot, seed)
        v = np.concatenate([np.zeros(robot.nb), dq])  # the base's part is not read
        target = robot.task_position(random_state(robot, seed + 10)[0])
        builder = TickBuilder(robot, _Held(target), 1e-3, ("J",))
        x = robot.task_position(q)
        tick = builder.build(0, 0.0, Measurement(t=0.0, q=q, v=v, x=x), np.zeros(robot.n))
        expected = robot.reduced_dynamics(q, dq).J
        np.testing.assert_allclose(tick.J, expected, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(tick.e, task_errors(x[None], target[None], pe, po)[0])
        if po:
            assert np.abs(expected[pe : pe + po]).max() > 0.1  # real angular rows
