"""Capture runs on the MuJoCo plant: the free target, the grasp's tolerance, momentum, results."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dffsm.exceptions import DffsmError, InvalidParameterError
from dffsm.results import ResultError, load_result
from dffsm.scenario import Scenario, load_scenario, scenario_from_dict
from dffsm.simulation import simulate
from dffsm.simulation.build import build
from dffsm.simulation.monitor import SelfCheckFailed
from dffsm.target import TargetState, predict

pytest.importorskip("mujoco")

SIMS = Path(__file__).resolve().parents[2] / "sims"


def _edited(name: str, **tables: dict[str, Any]) -> Scenario:
    """A shipped scenario with some keys of some tables changed."""
    base = load_scenario(SIMS / name)
    data = base.to_dict()
    data.pop("source")
    for table, keys in tables.items():
        if isinstance(data.get(table), list):
            data[table] = keys  # type: ignore[assignment]
        else:
            data.setdefault(table, {}).update(keys)
    return scenario_from_dict(data, base.source)


def _quick_capture(**capture: Any) -> Scenario:
    """capture_planar with the tools starting 2 cm outside their handles: it closes in ~1 s."""
    paths = [{"type": "constant", "point": [0.14, 2.25]},
             {"type": "constant", "point": [-0.14, 2.25]}]  # fmt: skip
    return _edited("capture_planar.toml", paths=paths,  # type: ignore[arg-type]
                   capture={"approach_time": 0.8, "hold": 0.3, "post_capture": "approach",
                            "detumble_time": 0.0,
                            **capture},
                   control={"duration": 3.0, "transient": 0.0})  # fmt: skip


@pytest.fixture(scope="module")
def quick() -> Any:
    return simulate(_quick_capture())


# the dual UR5's plant takes ~30 s to build on a cold cache: the spatial case is a slow test
@pytest.mark.parametrize(
    "name", ["capture_planar.toml", pytest.param("capture_3d.toml", marks=pytest.mark.slow)]
)
def test_a_free_target_keeps_its_momentum_and_energy_and_moves_as_predicted(name: str) -> None:
    """The target alone (the robot at rest, out of reach) in MuJoCo, and the predictor.

    Spatially it tumbles (three moments, spun off its axes); planar it turns about z.
    """
    tumbling = {"inertia": [0.02, 0.035, 0.05], "angular_velocity": [1.0, 2.0, 0.5]}
    scenario = _edited(name, target=tumbling if name == "capture_3d.toml" else {})
    robot, plant, _, _, q0, v0 = build(scenario)
    plant.reset(q0, v0, 0.0)
    target = scenario.target
    planar = robot.root == "planar"
    start = plant.target_state()
    inertia, m = target.inertia_matrix, target.mass

    def invariants(s: Any) -> np.ndarray:
        Iw = s.R @ inertia @ s.R.T
        energy = 0.5 * m * s.v @ s.v + 0.5 * s.w @ Iw @ s.w
        return np.concatenate([m * s.v, Iw @ s.w + m * np.cross(s.p, s.v), [energy]])

    first, h0 = invariants(start), plant.momentum()
    for _ in range(1000):
        plant.step(np.zeros(robot.n), 1e-3)
    now = plant.target_state()
    assert np.allclose(invariants(now), first, rtol=0, atol=1e-10)
    assert np.allclose(plant.momentum(), h0, rtol=0, atol=1e-12)
    guess = predict(start, 1.0, inertia, planar=planar)
    assert np.allclose(now.p, guess.p, atol=1e-12)
    assert np.allclose(now.R, guess.R, atol=1e-9)
    assert np.allclose(now.w, guess.w, atol=1e-9)


def test_the_grasp_closes_at_its_tolerance_and_not_before(quick: Any) -> None:
    r = quick
    events = r.info["capture"]
    assert events["closed"]
    tol = load_scenario(SIMS / "capture_planar.toml").capture
    assert max(events["distance_m"]) <= tol.position_tolerance
    assert max(events["relative_speed_mps"]) <= tol.velocity_tolerance
    before = r.t < events["time_s"] - 1e-9
    within = (r.tool_distance[before] <= tol.position_tolerance) & (
        r.tool_speed[before] <= tol.velocity_tolerance)  # fmt: skip
    assert not within.all(axis=1).any()  # at no earlier tick were both tools within
    # the run ends hold after the closure
    assert abs(r.info["simulated_time"] - (events["time_s"] + 0.3)) < 2e-3


def test_the_grasp_impulse_keeps_the_whole_systems_momentum(quick: Any) -> None:
    r = quick
    size = np.linalg.norm(r.momentum[0])
    assert r.info["capture"]["momentum_change"] <= 1e-9 * size
    k = int(np.searchsorted(r.t, r.info["capture"]["time_s"]))
    assert np.abs(r.momentum[k] - r.momentum[k - 1]).max() <= 1e-9 * size
    # until a pad first touches the target it stays to round-off (a contact's make and break
    # cost RK4 ~1e-6 relative: docs/capture.md)
    touch = int(np.argmax(np.abs(r.grasp_force).max(axis=(1, 2)) > 0))
    assert touch > 100
    assert np.abs(r.momentum[:touch] - r.momentum[0]).max() <= 1e-12 * size
    # the robot's own momentum does change: the grasp passes the target's to it
    assert np.abs(r.robot_momentum[k] - r.robot_momentum[k - 1]).max() > 1e-6 * size


def test_a_held_grasp_keeps_the_tools_on_the_points_they_hold(quick: Any) -> None:
    r = quick
    k = int(np.searchsorted(r.t, r.info["capture"]["time_s"]))
    assert np.abs(r.tool_distance[k:] - r.tool_distance[k]).max() < 1e-6
    assert np.linalg.norm(r.x[-1] - r.x_des[-1]) < 1e-6


def test_a_grasp_that_never_closes_says_why() -> None:
    r = simulate(_quick_capture(position_tolerance=1e-9).with_control(duration=1.0))
    events = r.info["capture"]
    assert not events["closed"]
    assert "never closed" in events["reason"] and "tolerance 1e-09 m" in events["reason"]
    assert len(events["nearest_distance_m"]) == 2


def test_a_capture_result_saves_and_loads_its_target_arrays(quick: Any, tmp_path: Path) -> None:
    quick.save(tmp_path / "run")
    back = load_result(tmp_path / "run")
    assert back.target_q is not None and back.target_q.shape == (len(back.t), 7)
    assert np.array_equal(back.grasp_force, quick.grasp_force)
    assert back.summary()["capture"]["closed"]
    npz = tmp_path / "run" / "result.npz"
    with np.load(npz) as data:
        arrays = {k: data[k] for k in data.files if k != "tool_speed"}
    np.savez(npz, **arrays)
    with pytest.raises(ResultError, match="without tool_speed"):
        load_result(tmp_path / "run")


def test_a_delayed_noisy_measurement_is_reproducible() -> None:
    scenario = _quick_capture(delay=0.02, noise_position=1e-4, noise_angle=1e-3)
    a, b = simulate(scenario), simulate(scenario)
    assert np.array_equal(a.tau, b.tau) and np.array_equal(a.x_des, b.x_des)
    quiet = simulate(_quick_capture(delay=0.02))
    assert not np.array_equal(a.x_des, quiet.x_des)  # the noise reaches the reference


def test_the_fused_capture_loop_is_the_object_loop() -> None:
    """The compiled controller on MuJoCo's step against the object loop: the same run."""
    scenario = _quick_capture().with_control(duration=1.2)
    fused, objects = simulate(scenario), simulate(scenario, loop="objects")
    assert fused.info["loop"] == "fused" and objects.info["loop"].startswith("objects")
    assert fused.info["capture"]["time_s"] == objects.info["capture"]["time_s"]
    # the same readings, the same compiled steps, the same MuJoCo step: the same numbers
    for name in ("tau", "x", "x_des", "q", "v", "target_q", "grasp_force", "momentum"):
        assert np.array_equal(getattr(fused, name), getattr(objects, name)), name
    # the true lumped disturbance is computed apart (the kernel's sums, the oracle's products)
    assert np.allclose(fused.delta, objects.delta, rtol=0, atol=1e-12)


# the dual UR5's fused kernels take ~40 s to compile on a cold cache: its runs are slow tests
@pytest.mark.parametrize(
    "name", ["capture_planar.toml", pytest.param("capture_3d.toml", marks=pytest.mark.slow)]
)
@pytest.mark.parametrize("controller", ["adsc-smdo", pytest.param("ct-pd", marks=pytest.mark.slow)])
def test_the_shipped_captures_close_and_hold(name: str, controller: str) -> None:
    """On the baseline (the approach's controller goes on after the closure: the fused loop)."""
    scenario = load_scenario(SIMS / name).with_table("capture", post_capture="approach")
    r = simulate(scenario, controller=controller)
    events = r.info["capture"]
    assert events["closed"] and events["time_s"] < scenario.capture.approach_time
    assert events["momentum_change"] <= 1e-9 * np.linalg.norm(r.momentum[0])
    assert events["max_distance_held_m"] <= scenario.capture.position_tolerance
    assert r.info["loop"] == "fused"
    # the run ends hold after the closure, the target then moving with the robot
    assert abs(r.info["simulated_time"] - events["time_s"] - scenario.capture.hold) < 0.01
    # and brought to rest by the detumbling ramp, tracked as a disturbance
    assert events["detumble"]["final_spin_fraction"] < 0.01


def test_the_coordinated_controller_takes_over_at_the_closure_and_detumbles() -> None:
    """capture_planar's tools start at the handles: the closure, then both arms as one chain."""
    base = _quick_capture(hold=1.6, detumble_time=0.8, post_capture="coordinated")
    r = simulate(base)
    events = r.info["capture"]
    assert events["closed"] and events["post_capture"]["controller"] == "coordinated"
    d = events["detumble"]
    assert d["final_spin_fraction"] < 0.01 and d["detumble_time_s"] < 1.6
    assert d["run_momentum_change"] <= 1e-9 * (1 + np.linalg.norm(r.momentum[0]))
    baseline = simulate(base.with_table("capture", post_capture="approach"))
    # the coordinated grip squeezes the target far less than two arms tracking apart
    assert d["peak_internal_force_N"] < 0.5 * baseline.info["capture"]["detumble"][
        "peak_internal_force_N"]
    assert r.info["loop"].startswith("objects") and baseline.info["loop"] == "fused"


def test_pads_that_touch_the_target_at_the_start_are_refused() -> None:
    with pytest.raises(InvalidParameterError, match="pads of a_ee, b_ee touch the target at the"):
        simulate(_quick_capture(pad_radius=0.2).with_control(duration=0.1))


@pytest.mark.slow  # the dual UR5's plant: ~30 s to build on a cold cache
def test_a_pad_contact_is_the_spring_damper_the_scenario_gives(tmp_path: Path) -> None:
    """Pressed 1 and 2 mm into the target, frictionless, at rest: k [N/m] times the depth."""
    import mujoco

    scenario = _edited("capture_3d.toml", capture={"friction": 0.0, "stiffness": 2500.0})
    robot, plant, _, _, q0, _ = build(scenario)
    plant.reset(q0, np.zeros(robot.nv), 0.0)
    pad = plant.mj_data.site_xpos[plant._tool_index[0]].copy()  # arm a's tool, on the +x face
    half, r = 0.5 * scenario.target.size[0], scenario.capture.pad_radius
    m, d = plant.mj_model, plant.mj_data
    for depth in (1e-3, 2e-3):
        centre = pad - np.array([r + half - depth, 0.0, 0.0])
        plant.set_target(TargetState(0.0, centre, np.eye(3), np.zeros(3), np.zeros(3)))
        d.qpos[:], d.qvel[:] = plant.qpos, plant.qvel
        mujoco.mj_forward(m, d)
        force = np.zeros(6)
        mujoco.mj_contactForce(m, d, 0, force)
        assert d.ncon == 1 and abs(force[0] - 2500.0 * depth) < 0.005 * 2500.0 * depth


def test_a_capture_cut_by_a_failed_self_check_reports_what_its_rows_hold() -> None:
    """A pad contact before the grasp moves the momentum by ~1e-11 here: a tight tolerance cuts."""
    scenario = _quick_capture().with_control(momentum_tolerance=1e-12)
    with pytest.raises(SelfCheckFailed) as failed:
        simulate(scenario)
    r = failed.value.result
    events = r.info["capture"]
    closes = simulate(_quick_capture()).info["capture"]["time_s"]
    assert r.t[-1] < closes and not events["closed"]  # the grasp came after the cut
    assert "never closed" in events["reason"]


def test_a_controller_instance_cannot_run_a_capture() -> None:
    from dffsm.control.controllers.ct_pd import ComputedTorquePD

    scenario = _quick_capture()
    robot, _, ctrl, _, _, _ = build(scenario.with_control(controller="ct-pd"))
    assert isinstance(ctrl, ComputedTorquePD)
    with pytest.raises(DffsmError, match="controller instance cannot run a capture"):
        simulate(scenario, controller=ctrl)


def test_a_delayed_measurement_is_dropped_at_the_grasp() -> None:
    """After the impulse the reference follows the held points from the state now.

    (A measurement from before it would carry the free target on: 0.4 mm against the welds.)
    What stays is the delay's own: the held target no longer moves free.
    """
    r = simulate(_quick_capture(delay=0.05))
    k = int(np.searchsorted(r.t, r.info["capture"]["time_s"]))
    after = np.linalg.norm(r.x[k:] - r.x_des[k:], axis=1)
    assert after.max() < 5e-5


def test_a_noisy_target_measurement_does_not_move_the_coordinated_goal() -> None:
    """The goal starts where the joints put the held target, not where a noisy camera does."""
    noisy = {"noise_position": 0.005, "noise_angle": 0.05, "noise_velocity": 0.005,
             "noise_angular_velocity": 0.02}  # fmt: skip
    r = simulate(_quick_capture(hold=1.6, detumble_time=0.8, post_capture="coordinated", **noisy))
    d = r.info["capture"]["detumble"]
    assert d["final_spin_fraction"] < 0.01 and d["peak_torque_after_Nm"] < 0.1
    assert r.info["controller"] == "adsc-smdo + coordinated"


def test_two_arm_post_capture_controllers_refuse_a_third_tool() -> None:
    from dffsm.detumble.base import hand_over_controller
    from dffsm.exceptions import ScenarioError

    scenario = _quick_capture(post_capture="coordinated")
    robot, _, ctrl, *_ = build(scenario)
    robot.end_effectors = (*robot.end_effectors, "a_link3")
    with pytest.raises(ScenarioError, match="3 end effectors"):
        hand_over_controller(scenario, robot, ctrl, 0.002)
