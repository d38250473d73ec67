"""Independent validation: the MJCF export and the MuJoCo plant against Pinocchio (issue 5).

(a) forward accelerations against ``aba``; (b) a 10 s open-loop replay on both
plants; (c) the paper scenario closed loop on both engines; (d) momentum drift.
The numbers are printed (``pytest -s``) as well as asserted.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import get_robot

import dffsm
from dffsm.disturbances import SinusoidalDisturbance
from dffsm.model.mjcf import MjcfError, export_mjcf_command, joint_specs, to_mjcf
from dffsm.scenario import ScenarioError, load_scenario, scenario_from_dict
from dffsm.simulation import build, simulate
from dffsm.simulation.engines.pinocchio import Plant

try:
    import mujoco
except ImportError:  # pragma: no cover - CI installs it through the test extra
    mujoco = None

needs_mujoco = pytest.mark.skipif(
    mujoco is None, reason="mujoco is not installed (pip install 'dffsm[mujoco]')"
)
SIMS = Path(__file__).resolve().parent.parent / "sims"
PAPER_DISTURBANCE = SinusoidalDisturbance(
    amplitude=(0.05, 0.06, 0.04), omega=(0.05,), phase=(0.0, np.pi / 2, 0.0)
)


def _plant(robot, disturbance=None):
    from dffsm.simulation.engines.mujoco import MujocoPlant

    return MujocoPlant(robot, disturbance)


def _continuous_paper() -> dffsm.FreeFloatingRobot:
    """The paper robot with unbounded (continuous) joints: q holds (cos, sin) per joint."""
    urdf = get_robot("paper").urdf.replace('type="revolute"', 'type="continuous"')
    return dffsm.robot_from_urdf(urdf, root="planar", source="paper-continuous")


def _disturbance(n: int) -> SinusoidalDisturbance:
    """The paper's joint disturbance pattern, repeated over n joints [N m]."""
    k = np.arange(n) % 3
    return SinusoidalDisturbance(
        amplitude=tuple(float(a) for a in np.array([0.05, 0.06, 0.04])[k]),
        omega=(0.05,),
        phase=tuple(float(p) for p in np.array([0.0, np.pi / 2, 0.0])[k]),
    )


# ---------------------------------------------------------------------- MJCF export


@needs_mujoco
@pytest.mark.parametrize("name", ["paper", "variant", "dual-ur5", "paper-free-flyer"])
def test_mjcf_has_the_pinocchio_tree_and_inertias(name):
    robot = get_robot(name)
    xml = to_mjcf(robot)
    m = mujoco.MjModel.from_xml_string(xml)
    assert m.nv == robot.nv
    assert m.nq == robot.nq - (1 if robot.root == "planar" else 0)
    assert m.nbody - 1 == robot.model.njoints - 1
    assert np.all(m.opt.gravity == 0)
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    assert np.all(m.dof_damping == 0) and np.all(m.dof_armature == 0)
    assert np.all(m.dof_frictionloss == 0) and not np.any(m.jnt_limited)
    for k, body in enumerate(robot.bodies, start=1):
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body.name)
        assert b == k
        assert m.body_parentid[b] == robot.model.parents[k]
        assert m.body_mass[b] == pytest.approx(body.mass, rel=1e-15)
        np.testing.assert_allclose(m.body_ipos[b], body.com, atol=1e-15)
        # MuJoCo stores the principal moments: compare the eigenvalues
        eig = np.linalg.eigvalsh(np.array(body.inertia))
        np.testing.assert_allclose(np.sort(m.body_inertia[b]), eig, rtol=1e-12, atol=1e-15)
    for ee in robot.end_effectors:
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, ee) >= 0
    assert m.nu == robot.n


def test_mjcf_without_visuals_or_actuators():
    xml = to_mjcf(get_robot("paper"), visual=False, actuators=False)
    assert "<geom type" not in xml and "<actuator" not in xml
    if mujoco is not None:
        m = mujoco.MjModel.from_xml_string(xml)
        assert m.ngeom == 0 and m.nu == 0 and m.nsite == 2
    assert 'gravity="0 0 0"' in xml and "fullinertia" in xml


def test_joint_specs_reject_unsupported_joints():
    model = pin.Model()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.addJoint(root, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(dffsm.UnsupportedJointError, match="ball"):
        joint_specs(model)
    model = pin.Model()
    model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "hinge_root")
    with pytest.raises(dffsm.UnsupportedJointError, match="JointModelPlanar"):
        joint_specs(model)


def test_export_mjcf_command(tmp_path, capsys):
    out = tmp_path / "sub" / "paper.xml"
    assert export_mjcf_command("paper", str(out), None, {}) == 0
    text = out.read_text()
    assert text.startswith("<mujoco") and "root_joint_yaw" in text
    assert "wrote" in capsys.readouterr().out
    assert not list(out.parent.glob(".*.tmp"))  # atomic write left no temporary file
    variant = tmp_path / "variant.xml"
    two_links = {"a_lengths": "0.3 0.5", "a_masses": "4 8", "a_inertias": "0.04 0.08"}
    assert export_mjcf_command("paper", str(variant), "free-flyer", two_links) == 0
    assert "<freejoint" in variant.read_text() and "a_link3" not in variant.read_text()
    with pytest.raises(dffsm.DffsmError):
        export_mjcf_command("no-such-robot", str(tmp_path / "x.xml"), None, {})
    if mujoco is not None:
        assert mujoco.MjModel.from_xml_path(str(out)).nv == 9


# ---------------------------------------------------------------------- (a) accelerations


@needs_mujoco
@pytest.mark.parametrize("name", ["paper", "variant", "dual-ur5", "paper-continuous"])
def test_accelerations_match_aba(name):
    robot = _continuous_paper() if name == "paper-continuous" else get_robot(name)
    plant = _plant(robot)
    rng = np.random.default_rng(7)
    worst = worst_v = worst_x = worst_p = 0.0
    body = mujoco.mj_name2id(plant.mj_model, mujoco.mjtObj.mjOBJ_BODY, robot.body_names[0])
    twist = np.zeros(6)
    for _ in range(25):
        q = robot.random_configuration(rng)
        v = rng.standard_normal(robot.nv)
        tau = 3.0 * rng.standard_normal(robot.n)
        a_pin = robot.forward_dynamics(q, v, tau)
        a_mj = plant.accel(q, v, tau, 0.0)
        worst = max(worst, float(np.abs(a_mj - a_pin).max() / max(1.0, np.abs(a_pin).max())))
        plant.reset(q, v)
        # round trip of the conventions, and MuJoCo's own reading of the base twist
        assert np.abs(pin.difference(robot.model, q, plant.q)).max() < 1e-12
        np.testing.assert_allclose(plant.v, v, atol=1e-12)
        plant._sync()
        xbody = mujoco.mjtObj.mjOBJ_XBODY  # the body frame, local axes: (angular, linear)
        mujoco.mj_objectVelocity(plant.mj_model, plant.mj_data, xbody, body, twist, 1)
        base = np.concatenate([twist[3:], twist[:3]])  # (angular, linear) -> (linear, angular)
        base = base[[0, 1, 5]] if robot.root == "planar" else base
        worst_v = max(worst_v, float(np.abs(base - v[: robot.nb]).max()))
        worst_x = max(worst_x, float(np.abs(plant.task_positions() - robot.task_position(q)).max()))
        worst_p = max(
            worst_p, float(np.abs(plant.momentum() - robot.centroidal_momentum(q, v)).max())
        )
    print(
        f"\n{name}: max |a_mj - a_pin| / max(1, |a_pin|) = {worst:.2e}, base twist {worst_v:.1e}, "
        f"task positions {worst_x:.1e} m, momentum {worst_p:.1e}"
    )
    assert worst < 1e-10
    assert worst_v < 1e-12
    assert worst_x < 1e-12
    assert worst_p < 1e-10


@needs_mujoco
def test_disturbance_enters_like_a_joint_torque(paper):
    d = PAPER_DISTURBANCE
    dist = SinusoidalDisturbance(d.amplitude * 2, d.omega, d.phase * 2)
    rng = np.random.default_rng(3)
    q, v = paper.random_configuration(rng), rng.standard_normal(paper.nv)
    tau, t = rng.standard_normal(paper.n), 12.3
    a = _plant(paper, dist).accel(q, v, tau, t)
    a_ref = Plant(paper, dist).accel(q, v, tau, t)
    np.testing.assert_allclose(a, a_ref, atol=1e-10)


@needs_mujoco
def test_mujoco_plant_clock_stays_on_the_tabulated_grid(paper):
    """As for the Pinocchio plant: 10 s of 1 ms steps read the table throughout.

    ``t += dt`` summed up leaves the 1e-9 grid band after ~8000 steps; the
    clock is set back to ``j dt`` after each tabulated period instead.
    """
    dist = _disturbance(paper.n)

    class Counting:  # only the untabulated path calls evaluate
        calls = 0
        evaluate_many = staticmethod(dist.evaluate_many)

        def evaluate(self, t):
            Counting.calls += 1
            return dist.evaluate(t)

    plant = _plant(paper, Counting())
    plant.reset(paper.neutral(), np.zeros(paper.nv))
    steps = 10000
    plant.tabulate_disturbance(1e-3, steps)
    tau = np.zeros(paper.n)
    for _ in range(steps):
        plant.step(tau, 1e-3)
    assert Counting.calls == 0
    assert plant.t == pytest.approx(10.0, abs=1e-12)


# ---------------------------------------------------------------------- (b) replay


def _replay(robot, plant, q0, v0, steps, h, scale):
    """Drive a plant with a smooth torque sequence; sample every 10 ticks."""
    plant.reset(q0, v0)
    plant.tabulate_disturbance(h, steps)
    phase = np.arange(robot.n)
    qs, vs, xs = [], [], []
    start = time.perf_counter()
    for k in range(steps):
        t = k * h
        tau = scale * np.sin(0.6 * t + phase) * (1.0 + 0.5 * np.cos(0.25 * t))
        plant.step(tau, h)
        if k % 10 == 9:
            qs.append(plant.q.copy())
            vs.append(plant.v.copy())
            xs.append(plant.task_positions())
    return np.array(qs), np.array(vs), np.array(xs), time.perf_counter() - start


@needs_mujoco
@pytest.mark.parametrize("name", ["paper", "dual-ur5"])
def test_replay_trajectories_agree(name):
    robot = get_robot(name)
    dist = _disturbance(robot.n)
    rng = np.random.default_rng(11)
    q0 = robot.random_configuration(rng, base_scale=0.3)
    v0 = robot.zero_momentum_velocity(q0, 0.2 * rng.standard_normal(robot.n))
    # torques scaled by the reduced inertia: joint accelerations ~0.2 rad/s^2 [N m]
    scale = 0.2 * np.diag(robot.reduced_dynamics(q0, np.zeros(robot.n)).M)
    h, steps = 1e-3, 10_000
    ref = _replay(robot, Plant(robot, dist), q0, v0, steps, h, scale)
    mj = _replay(robot, _plant(robot, dist), q0, v0, steps, h, scale)
    diff = np.array([pin.difference(robot.model, a, b) for a, b in zip(ref[0], mj[0], strict=True)])
    dev_base = float(np.abs(diff[:, : robot.nb]).max())
    dev_joint = float(np.abs(diff[:, robot.nb :]).max())
    dev_v = float(np.abs(ref[1] - mj[1]).max())
    dev_x = float(np.abs(ref[2] - mj[2]).max())
    travel = float(np.abs(ref[0][:, -robot.n :] - ref[0][0, -robot.n :]).max())
    print(
        f"\n{name}: 10 s at 1 kHz, joints travel up to {travel:.2f} rad; max deviation "
        f"base {dev_base:.1e}, joints {dev_joint:.1e} rad, rates {dev_v:.1e}, "
        f"end effectors {dev_x:.1e} m; wall pinocchio {ref[3]:.2f} s, mujoco {mj[3]:.2f} s"
    )
    assert travel > 0.5  # the replay moves the arms
    assert dev_base < 1e-6 and dev_joint < 1e-6 and dev_x < 1e-6 and dev_v < 1e-6


# ---------------------------------------------------------------------- (c), (d) closed loop

HORIZON = 10.0  # [s], a shortened paper run


@pytest.fixture(scope="module")
def paper_runs():
    if mujoco is None:
        pytest.skip("mujoco is not installed (pip install 'dffsm[mujoco]')")
    scenario = load_scenario(SIMS / "paper.toml").with_control(duration=HORIZON, transient=5.0)
    on_mujoco = scenario.replace(plant=dataclasses.replace(scenario.plant, engine="mujoco"))
    runs = {}
    for engine, sc in (("pinocchio", scenario), ("mujoco", on_mujoco)):
        start = time.perf_counter()
        runs[engine] = simulate(sc)
        runs[engine].info["test_wall_s"] = time.perf_counter() - start
    return scenario, on_mujoco, runs


@needs_mujoco
def test_engine_mujoco_builds_the_mujoco_plant(paper_runs):
    from dffsm.simulation.engines.mujoco import MujocoPlant

    _, on_mujoco, runs = paper_runs
    assert isinstance(build(on_mujoco)[1], MujocoPlant)
    assert runs["mujoco"].info["scenario"]["plant"]["engine"] == "mujoco"


@needs_mujoco
def test_paper_scenario_same_tracking_error_on_both_engines(paper_runs):
    _, _, runs = paper_runs
    pin_sum, mj_sum = runs["pinocchio"].summary(), runs["mujoco"].summary()
    lines = []
    for ee, ref in pin_sum["tracking_error_m"].items():
        got = mj_sum["tracking_error_m"][ee]
        for key in ("rms", "rms_after_transient", "max_after_transient", "final"):
            assert float(f"{got[key]:.4g}") == float(f"{ref[key]:.4g}"), (ee, key)
            assert abs(got[key] - ref[key]) < 1e-6
        lines.append(f"{ee}: rms {ref['rms']:.4g} / {got['rms']:.4g} m")
    dev_x = float(np.abs(runs["pinocchio"].x - runs["mujoco"].x).max())
    dev_tau = float(np.abs(runs["pinocchio"].tau - runs["mujoco"].tau).max())
    walls = [runs[e].info["test_wall_s"] for e in ("pinocchio", "mujoco")]
    print(
        f"\npaper, {HORIZON:g} s (pinocchio / mujoco): {'; '.join(lines)}; "
        f"max |x_pin - x_mj| = {dev_x:.1e} m, max |tau_pin - tau_mj| = {dev_tau:.1e} N m; "
        f"wall {walls[0]:.2f} s / {walls[1]:.2f} s"
    )
    assert dev_x < 1e-6


@needs_mujoco
def test_momentum_drift_of_both_plants(paper_runs):
    scenario, _, runs = paper_runs
    drift_pin = float(np.abs(runs["pinocchio"].momentum).max())
    # the logged momentum is the MuJoCo plant's own; recompute the MuJoCo run's
    # from MuJoCo's own subtree momenta along its trajectory
    plant = build(scenario.replace(plant=dataclasses.replace(scenario.plant, engine="mujoco")))[1]
    res = runs["mujoco"]
    own = []
    for k in range(0, len(res.t), 100):
        plant.reset(res.q[k], res.v[k], res.t[k])
        own.append(plant.momentum())
    drift_mj_logged = float(np.abs(res.momentum).max())
    drift_mj_own = float(np.abs(np.array(own)).max())
    print(
        f"\nmomentum drift over {HORIZON:g} s (started at zero): pinocchio {drift_pin:.1e}, "
        f"mujoco {drift_mj_logged:.1e} (logged) / {drift_mj_own:.1e} (mj_subtreeVel) "
        "[kg m/s | kg m^2/s]"
    )
    assert drift_pin < 1e-9 and drift_mj_logged < 1e-9 and drift_mj_own < 1e-9


# ---------------------------------------------------------------------- errors


def test_engine_must_be_known():
    data = {
        "plant": {"engine": "bullet"},
        "paths": [
            {"type": "constant", "point": [0.1, 2.2]},
            {"type": "constant", "point": [-0.1, 2.1]},
        ],
    }
    with pytest.raises(ScenarioError, match="plant.engine.*'pinocchio', 'mujoco'"):
        scenario_from_dict(data)


def test_missing_mujoco_is_a_clear_error(monkeypatch):
    from dffsm.simulation.engines.mujoco import MujocoUnavailableError

    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco -> ImportError
    scenario = load_scenario(SIMS / "paper.toml")
    on_mujoco = scenario.replace(plant=dataclasses.replace(scenario.plant, engine="mujoco"))
    with pytest.raises(MujocoUnavailableError, match=r"dffsm\[mujoco\]") as info:
        build(on_mujoco)
    assert isinstance(info.value, (MjcfError, dffsm.DffsmError))
