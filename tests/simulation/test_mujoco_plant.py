"""Independent validation: the MuJoCo plant against the Pinocchio plant.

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
from dffsm.model.mjcf import MjcfError
from dffsm.scenario import load_scenario
from dffsm.simulation import build, simulate
from dffsm.simulation.engines.pinocchio import Plant

try:
    import mujoco
except ImportError:  # pragma: no cover - CI installs it through the test extra
    mujoco = None

needs_mujoco = pytest.mark.skipif(
    mujoco is None, reason="mujoco is not installed (pip install 'dffsm[mujoco]')"
)
SIMS = Path(__file__).resolve().parents[2] / "sims"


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


def test_missing_mujoco_is_a_clear_error(monkeypatch):
    from dffsm.simulation.engines.mujoco import MujocoUnavailableError

    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco -> ImportError
    scenario = load_scenario(SIMS / "paper.toml")
    on_mujoco = scenario.replace(plant=dataclasses.replace(scenario.plant, engine="mujoco"))
    with pytest.raises(MujocoUnavailableError, match=r"dffsm\[mujoco\]") as info:
        build(on_mujoco)
    assert isinstance(info.value, (MjcfError, dffsm.DffsmError))


@needs_mujoco
@pytest.mark.slow
def test_a_pose_task_on_mujoco_is_the_pinocchio_run():
    """MuJoCo's sites give the same orientation rows: the planar pose run agrees."""
    from scenario_edits import paper_pose

    scenario = paper_pose()
    ref = simulate(scenario, duration=0.5)
    mj = simulate(scenario.replace(plant=dataclasses.replace(scenario.plant, engine="mujoco")),
                  duration=0.5)  # fmt: skip
    assert mj.info["loop"].startswith("objects")
    np.testing.assert_allclose(mj.x, ref.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(mj.R, ref.R, rtol=0, atol=1e-12)
    np.testing.assert_allclose(mj.tau, ref.tau, rtol=0, atol=1e-9)
