"""Closed loop: observer, controllers, plant integrator, scenario files and `dffsm run`."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from oracles import AdscOracle, plant_step

import dffsm
from dffsm.cli import main
from dffsm.control.observers import SlidingModeObserver, SmdoGains, coriolis_bound
from dffsm.disturbances import ConstantDisturbance, SinusoidalDisturbance
from dffsm.results import SCHEMA, load_result
from dffsm.scenario import ScenarioError, load_scenario, scenario_from_dict
from dffsm.simulation import SimulationDiverged, simulate
from dffsm.simulation.engines.pinocchio import Plant
from dffsm.studies.sweep import write_scenario
from dffsm.toml_files import read_toml

SIMS = Path(__file__).resolve().parent.parent / "sims"
PAPER = load_scenario(SIMS / "paper.toml")
TUNED = load_scenario(SIMS / "paper_tuned.toml")
START = np.array([0.0, -0.6, 1.2, 0.0, 0.6, -1.2])


def paper_start(robot):
    q = robot.neutral()
    q[:2] = [0.0, 0.5]
    q[4:] = START
    return q


def test_observer_alone_converges_to_known_disturbance(paper):
    """Exact model, so the lumped disturbance is the joint disturbance itself."""
    d = ConstantDisturbance((0.05, -0.06, 0.04, -0.05, 0.06, -0.04))
    plant = Plant(paper, d)
    plant.reset(paper_start(paper), np.zeros(paper.nv))
    gains = SmdoGains(
        lambda_1=0.3, lambda_2=2.0, lambda_3=2.0, lambda_4=0.3, c_0=coriolis_bound(paper)
    )
    obs = SlidingModeObserver(paper, None, 1e-3, **dataclasses.asdict(gains))
    obs.reset(np.zeros(paper.n))
    h = 1e-3
    err = []
    for k in range(4000):
        t = k * h
        dq = plant.v[paper.nb :]
        tau = 0.3 * np.sin(0.7 * t + np.arange(paper.n))
        red = paper.reduced_dynamics(plant.q, dq)
        obs.advance(dq, red.M, red.C, tau, h)
        plant.step(tau, h)
        err.append(np.linalg.norm(obs.estimate - d.evaluate(t)))
    err = np.array(err)
    d_norm = np.linalg.norm(d.value)
    assert err[0] == pytest.approx(d_norm, rel=0.05)
    # within 3 s the estimate is within 20 % of ||d|| and stays there
    assert err[3000:].max() < 0.2 * d_norm


def short(scenario, **control):
    return scenario.with_control(**control)


def test_error_decays_without_disturbance_and_exact_model():
    exact = PAPER.replace(
        plant=dataclasses.replace(PAPER.plant, mass_scale=1.0, inertia_scale=1.0),
        disturbance={"type": "none"},
    ).with_control(estimate_length_scale=1.0)
    e = simulate(exact, duration=10.0).error_norms()
    assert e[0].max() == pytest.approx(0.05, abs=1e-6)  # the 5 cm start offset
    assert e[-1].max() < 0.3 * e[0].max()
    assert e[-1].max() < e[5000].max() < e[1000].max()


def test_paper_setup_stays_bounded():
    r = simulate(PAPER, duration=10.0)
    e = r.error_norms()
    assert e.max() <= 0.05 + 1e-9
    assert e[-1].max() < 0.02
    assert np.abs(r.tau).max() < 5.0


def rms_after(result, t0):
    e = result.error_norms()[result.t >= t0]
    return float(np.sqrt(np.mean(e**2)))


def test_tuned_observer_beats_adsc_without_observer():
    with_obs = simulate(TUNED, duration=20.0)
    without = simulate(TUNED, duration=20.0, controller="adsc")
    assert rms_after(with_obs, 10.0) < rms_after(without, 10.0)
    obs_err = np.linalg.norm(with_obs.delta - with_obs.delta_hat, axis=1)[10000:].mean()
    assert obs_err < 0.2 * np.linalg.norm(with_obs.delta, axis=1)[10000:].mean()
    assert np.abs(without.delta_hat).max() == 0.0


def test_adaptation_reduces_jacobian_error_from_a_wrong_estimate():
    """Start on the path with an exact plant: the only error is kinematic.

    After one lap (20 s) the robot is back at its start configuration, so the
    Jacobian errors at t = 0 and t = 20 s compare like with like.
    """
    robot = dffsm.load_robot("paper")
    theta = robot.kinematic_parameters()
    base = PAPER.replace(
        plant=dataclasses.replace(PAPER.plant, mass_scale=1.0, inertia_scale=1.0),
        disturbance={"type": "none"},
        initial=dataclasses.replace(PAPER.initial, offsets=((0.0, 0.0), (0.0, 0.0))),
    )
    errors = {}
    for gamma in (0.0, 10.0):
        scenario = base.with_table("adsc", gamma_k=gamma, mu_k=0.0)
        r = simulate(scenario, duration=20.0)
        q, dq = r.q[-1], r.v[-1, robot.nb :]
        J = robot.reduced_dynamics(q, dq).J
        errors[gamma] = (
            np.linalg.norm(robot.J_hat(q, r.theta_hat[-1]) - J),
            np.linalg.norm(r.theta_hat[-1] - theta),
            np.linalg.norm(r.theta_hat[0] - theta),
        )
    fixed, adapted = errors[0.0], errors[10.0]
    assert fixed[1] == pytest.approx(fixed[2])  # gamma_k = 0 holds the estimate
    assert adapted[0] < 0.97 * fixed[0]
    assert adapted[1] < adapted[2]


def learned_kinematics(duration):
    """The tuned scenario (composite law) with its adaptation: ``||J_hat - J||`` along the run."""
    from dffsm.studies.adaptation import jacobian_error

    result = simulate(TUNED, duration=duration)
    _, err = jacobian_error(TUNED, result, every=50)
    return result, err


def test_composite_law_learns_the_kinematics_through_the_start_transient():
    """The fast variant of the 60 s test below: the first 10 s."""
    _, err = learned_kinematics(10.0)
    assert err.max() <= 1.05 * err[0]
    assert err[-1] <= 0.7 * err[0]


@pytest.mark.slow
def test_adaptation_through_the_start_transient_reduces_jacobian_error():
    """Issue 14 in the tuned scenario (the paper's start, plant and kinematic error).

    ``||J_hat - J||`` at the current configuration never exceeds its start by more
    than 5 %, is at least 30 % lower at 60 s, and the tracking error is no worse
    than with the adaptation off.
    """
    assert TUNED.table("adsc").adaptive_law == "composite"
    adapted, err = learned_kinematics(60.0)
    assert err.max() <= 1.05 * err[0]
    assert err[-1] <= 0.7 * err[0]
    fixed = simulate(TUNED, controller="adsc-smdo-fixed")
    on = adapted.summary()["tracking_error_m"]
    off = fixed.summary()["tracking_error_m"]
    for arm in on:
        assert on[arm]["max_after_transient"] <= off[arm]["max_after_transient"]
        assert on[arm]["rms_after_transient"] <= off[arm]["rms_after_transient"]


def smooth_plant(robot, substeps=1):
    d = SinusoidalDisturbance(
        amplitude=tuple(2.0 for _ in range(robot.n)),
        omega=(3.0,),
        phase=tuple(float(i) for i in range(robot.n)),
    )
    plant = Plant(robot, d, substeps=substeps)
    q = paper_start(robot) if robot.root == "planar" else robot.neutral()
    plant.reset(q, robot.zero_momentum_velocity(q, 0.5 * np.ones(robot.n)))
    return plant


def run_plant(robot, h, duration, substeps=1):
    plant = smooth_plant(robot, substeps)
    drift = 0.0
    # the input is the smooth disturbance alone, evaluated at the stages: a zero-order-held
    # torque would itself differ between step sizes at first order
    tau = np.zeros(robot.n)
    for _ in range(int(round(duration / h))):
        plant.step(tau, h)
        drift = max(drift, np.abs(plant.momentum()).max())
    return plant, drift


@pytest.mark.parametrize("name", ["paper", "dual-ur5"])
def test_plant_rk4_is_fourth_order_with_base_position(name):
    from conftest import get_robot

    robot = get_robot(name)
    ref, _ = run_plant(robot, 1e-3, 0.5, substeps=8)
    errors = []
    for h in (2e-2, 1e-2):
        p, _ = run_plant(robot, h, 0.5)
        # the configuration error in the tangent space: base position and yaw included
        errors.append(np.linalg.norm(pin.difference(robot.model, ref.q, p.q)))
        base_err = np.linalg.norm(pin.difference(robot.model, ref.q, p.q)[:3])
        assert base_err > 0
    ratio = errors[0] / errors[1]
    # fourth order gives ~16 (measured: 16 on the paper robot, 24-30 on the UR5s, whose leading
    # error term is small for this input); the frame-mixing shortcut gives 4 in the base position
    assert 12.0 < ratio < 32.0, ratio


def test_fast_plant_step_matches_reference_integrator(paper):
    a, b = smooth_plant(paper), smooth_plant(paper)
    for k in range(50):
        tau = np.sin(k * 1e-3 + np.arange(paper.n))
        a.step(tau, 1e-3)
        plant_step(b, tau, 1e-3)
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)
    np.testing.assert_allclose(a.v, b.v, atol=1e-12)


def test_momentum_drift_shrinks_with_the_step(paper):
    _, coarse = run_plant(paper, 2e-2, 1.0)
    _, fine = run_plant(paper, 1e-2, 1.0)
    assert fine < coarse / 8


def test_paper_scenario_conserves_momentum_for_60_s():
    r = simulate(PAPER)
    assert r.t[-1] == pytest.approx(60.0 - 1e-3)
    assert np.abs(r.momentum).max() < 1e-9


@pytest.mark.parametrize("loop", ["fused", "objects"])
def test_same_seed_gives_identical_runs(loop):
    noisy = PAPER.replace(
        plant=dataclasses.replace(PAPER.plant, noise_q=1e-5, noise_v=1e-4, noise_x=1e-5)
    )
    a = simulate(noisy, duration=0.5, seed=3, loop=loop)
    assert a.info["loop"].startswith("fused" if loop == "fused" else "objects")
    b = simulate(noisy, duration=0.5, seed=3, loop=loop)
    c = simulate(noisy, duration=0.5, seed=4, loop=loop)
    for name in SCHEMA:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(a.tau, c.tau)


def test_run_says_when_its_kernels_took_a_compile(tmp_path, capsys, monkeypatch):
    from dffsm.commands import run as run_command

    simulate(load_scenario(SIMS / "paper.toml"), duration=0.01)  # kernels now in memory
    argv = ["run", str(SIMS / "paper.toml"), "--duration", "0.05", "--quiet", "--no-plots"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    assert "compiled the kernels" not in capsys.readouterr().out
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert 0 <= summary["kernels_s"] < min(summary["startup_s"], run_command.COMPILE_NOTICE_S)
    monkeypatch.setattr(run_command, "COMPILE_NOTICE_S", -1.0)
    assert main([*argv, "--out", str(tmp_path / "b")]) == 0
    assert re.search(r"compiled the kernels in \d+\.\d s \(the first run", capsys.readouterr().out)


def test_run_writes_every_file(tmp_path):
    out = tmp_path / "run"
    assert (
        main(["run", str(SIMS / "paper.toml"), "--out", str(out), "--duration", "0.3", "--quiet"])
        == 0
    )
    for name in (
        "result.npz",
        "summary.json",
        "tracking.png",
        "torques.png",
        "errors.png",
        "observer.png",
    ):
        assert (out / name).stat().st_size > 0, name
    result = load_result(out)
    assert result.q.shape == (300, 10) and result.tau.shape == (300, 6)
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "tracking_error_m",
        "max_abs_tau_Nm",
        "observer_error_Nm",
        "max_abs_momentum",
        "wall_time_s",
        "real_time_factor",
        "loop_s",
        "loop",
        "seed",
        "versions",
        "scenario",
    ):
        assert key in summary, key
    assert summary["scenario"]["observer"]["lambda_1"] == 0.01
    assert summary["loop"] == "fused" and 0 < summary["loop_s"] <= summary["wall_time_s"]
    assert not list(out.glob(".*tmp"))


def test_compare_writes_table(tmp_path):
    out = tmp_path / "cmp"
    assert (
        main(
            [
                "compare",
                str(SIMS / "paper.toml"),
                "--controllers",
                "adsc-smdo,ct-pd",
                "--out",
                str(out),
                "--duration",
                "0.2",
                "--quiet",
            ]
        )
        == 0
    )
    table = (out / "comparison.md").read_text()
    assert "adsc-smdo" in table and "ct-pd" in table
    assert (out / "comparison.csv").read_text().count("\n") >= 3
    assert (out / "errors.png").stat().st_size > 0


def test_divergence_is_reported_and_partial_result_kept(tmp_path):
    wild = PAPER.with_table("adsc", c_2=1e5)
    with pytest.raises(SimulationDiverged) as err:
        simulate(wild, duration=2.0)
    assert err.value.time < 2.0
    assert err.value.quantity in ("v", "tau")
    assert f"{err.value.time:.4f}" in str(err.value)
    assert 0 < len(err.value.result.t) < 2000


def base_dict():
    return read_toml(SIMS / "paper.toml")


@pytest.mark.parametrize(
    "edit, match",
    [
        (
            lambda d: d["observer"].update(lambda_9=1.0),
            r"observer.lambda_9: unknown key; valid keys: lambda_1",
        ),
        (
            lambda d: d["observer"].update(lambda_2=-1.0),
            r"observer.lambda_2=-1.0: observer gains must be",
        ),
        (lambda d: d["adsc"].update(gamma_alpha=0.0), r"gamma_alpha=0.0: the filter time constant"),
        (lambda d: d["control"].update(rate=-5.0), r"control.rate: -5.0 must be a positive"),
        (lambda d: d["control"].update(controller="pid"), r"choose one of: 'adsc-smdo'"),
        (lambda d: d["plant"].update(substeps=0), r"plant.substeps: 0 must be an integer >= 1"),
        (lambda d: d.update(extra={}), r"extra: unknown table"),
        (lambda d: d["paths"][0].update(type="spiral"), r"paths\[0\].type: 'spiral' is not a path"),
        (lambda d: d["paths"].pop(), r"1 paths for 2 end effectors"),
        (lambda d: d["disturbance"].update(type="gust"), r"'gust' is not a disturbance"),
    ],
)
def test_invalid_scenarios_are_rejected(edit, match):
    data = base_dict()
    edit(data)
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict(data, str(SIMS / "paper.toml"))


def test_unreachable_start_is_reported():
    data = base_dict()
    data["paths"][0]["center"] = [0.1, 4.0]
    scenario = scenario_from_dict(data, str(SIMS / "paper.toml"))
    with pytest.raises(ScenarioError, match="unreachable start"):
        simulate(scenario, duration=0.01)


def test_bad_scale_pattern_is_reported():
    scenario = PAPER.with_control(estimate_length_scale={"c_*": 0.9})
    with pytest.raises(ScenarioError, match="matches no body; bodies: base, a_link1"):
        simulate(scenario, duration=0.01)


def test_spatial_ur5_runs_and_tracks():
    scenario = load_scenario(SIMS / "spatial_ur5.toml")
    r = simulate(scenario, duration=4.0)
    e = r.error_norms()
    assert r.x.shape[1] == 6
    assert e[-1].max() < 0.5 * e[0].max()
    assert np.abs(r.momentum).max() < 1e-9


@pytest.mark.parametrize(
    "path",
    [
        dffsm.paths.CirclePath(center=(0.1, 2.2), radius=0.1, omega=0.3, phase=0.2),
        dffsm.paths.CirclePath(
            center=(0.0, 1.0, 0.5), radius=0.05, omega=0.6, u=(0.8, 0.6, 0.0), v=(0.0, 0.0, 1.0)
        ),
        dffsm.paths.SinusoidPath(center=(0.0, 1.0), amplitude=(0.1, 0.2), omega=(1.0, 2.0)),
        dffsm.paths.LinePath(start=(0.0, 1.0), velocity=(0.01, -0.02)),
        dffsm.paths.ConstantPath(point=(0.3, 1.2)),
        dffsm.paths.MinimumJerkPath(start=(0.0, 1.0), goal=(0.2, 1.1), duration=2.0, t0=0.5),
    ],
)
def test_tabulated_paths_match_pointwise_evaluation(path):
    times = np.arange(4000) * 1e-3
    many = path.evaluate_many(times)
    for k in (0, 1, 499, 1500, 3999):
        for i, value in enumerate(path.evaluate(float(times[k]))):
            np.testing.assert_allclose(many[i][k], value, rtol=0, atol=1e-14)
    # a minimum-jerk move is smooth: its velocity is the derivative of its position
    fd = np.gradient(many[0], times, axis=0)
    np.testing.assert_allclose(fd[1:-1], many[1][1:-1], atol=1e-5)


@pytest.mark.parametrize("scenario_file", ["paper_tuned.toml", "spatial_ur5.toml"])
def test_compiled_control_step_matches_numpy_oracle(scenario_file):
    """The compiled ADSC and SMDO the loops call give the NumPy textbook's numbers."""
    from dffsm.simulation import build

    scenario = load_scenario(SIMS / scenario_file)
    runs = []
    for compiled in (True, False):
        robot, plant, ctrl, ref, q0, v0 = build(scenario)
        plant.reset(q0, v0)
        first = plant.measure()
        ctrl.reset(first)
        stepper = ctrl if compiled else AdscOracle(ctrl)
        if not compiled:
            stepper.observer.reset(first.v[robot.nb :])
        taus, thetas, deltas = [], [], []
        for k in range(300):
            t = k * 1e-3
            meas = plant.measure()
            tau = stepper.step(t, meas)
            stepper.applied(tau)
            plant.step(tau, 1e-3)
            taus.append(tau.copy())
            thetas.append(stepper.theta_hat.copy())
            deltas.append(stepper.observer.delta_hat.copy())
        runs.append((np.array(taus), np.array(thetas), np.array(deltas)))
    for fast_arr, ref_arr in zip(runs[0], runs[1], strict=True):
        # issue 5: the compiled path may not change results beyond 1e-12 (relative to the
        # quantity's scale: the tuned gains command ~100 N m before saturation, and the
        # composite law's early least squares amplify rounding by its conditioning)
        scale = max(1.0, float(np.abs(ref_arr).max()))
        np.testing.assert_allclose(fast_arr, ref_arr, rtol=0, atol=1e-12 * scale)
    assert np.abs(runs[0][2]).max() > 0  # the observer did move


@pytest.mark.parametrize(
    "dist",
    [
        SinusoidalDisturbance(amplitude=(0.1, 0.2), omega=(0.5, 3.0), phase=(0.0, 1.0)),
        ConstantDisturbance((0.1, -0.2)),
        dffsm.disturbances.BandLimitedDisturbance(rms=(0.1, 0.3), cutoff=2.0, n=2, seed=5),
    ],
)
def test_tabulated_disturbances_match_pointwise(dist):
    times = np.linspace(0.0, 7.0, 301)
    many = dist.evaluate_many(times)
    for k in (0, 17, 300):
        np.testing.assert_allclose(many[k], dist.evaluate(float(times[k])), rtol=0, atol=1e-14)


def test_band_limited_disturbance_has_its_rms_and_seed():
    d = dffsm.disturbances.BandLimitedDisturbance(rms=(0.1, 0.3), cutoff=2.0, n=2, seed=5)
    samples = d.evaluate_many(np.linspace(0.0, 2000.0, 200001))
    np.testing.assert_allclose(np.sqrt((samples**2).mean(axis=0)), [0.1, 0.3], rtol=0.15)
    same = dffsm.disturbances.BandLimitedDisturbance(rms=(0.1, 0.3), cutoff=2.0, n=2, seed=5)
    other = dffsm.disturbances.BandLimitedDisturbance(rms=(0.1, 0.3), cutoff=2.0, n=2, seed=6)
    assert np.array_equal(same.evaluate(1.3), d.evaluate(1.3))
    assert not np.array_equal(other.evaluate(1.3), d.evaluate(1.3))


def test_tabulated_plant_step_matches_direct_evaluation(paper):
    a, b = smooth_plant(paper), smooth_plant(paper)
    a.tabulate_disturbance(1e-3, 100)
    for k in range(100):
        tau = np.sin(k * 1e-3 + np.arange(paper.n))
        a.step(tau, 1e-3)
        plant_step(b, tau, 1e-3)
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)
    np.testing.assert_allclose(a.v, b.v, atol=1e-12)


@pytest.mark.parametrize("name", ["paper", "variant", "dual-ur5", "paper-free-flyer"])
def test_compiled_end_effector_positions_match_pinocchio(name):
    from conftest import get_robot, random_state

    robot = get_robot(name)
    plant = Plant(robot)
    assert plant._ee_tables is not None
    for seed in range(5):
        q, _ = random_state(robot, seed)
        plant.reset(q, np.zeros(robot.nv))
        np.testing.assert_allclose(plant.task_positions(), robot.task_position(q), atol=1e-13)


def test_plant_clock_stays_on_the_tabulated_grid(paper):
    """20 s of 1 ms steps read the disturbance table throughout (no silent fallback)."""
    plant = smooth_plant(paper)
    steps = 20000
    plant.tabulate_disturbance(1e-3, steps)
    calls = {"n": 0}
    direct = plant.accel

    def counting(*args):
        calls["n"] += 1
        return direct(*args)

    plant.accel = counting  # only the untabulated path calls it
    tau = np.zeros(paper.n)
    for _ in range(steps):
        plant.step(tau, 1e-3)
    assert calls["n"] == 0
    assert plant.t == pytest.approx(20.0, abs=1e-12)


@pytest.mark.parametrize(
    "table, key, value, match",
    [
        ("control", "transient", "x", "control.transient: 'x' must be a finite number"),
        ("plant", "torque_limit", "x", "plant.torque_limit: 'x' must be a number >= 0 \\[N m\\]"),
        ("disturbance", "type", ["sinusoid"], "is not a disturbance"),
        ("initial", "base_position", "ab", "initial.base_position: 'ab' must be a list of numbers"),
        ("initial", "joint_guess", ["a"] * 6, "must be a list of numbers"),
        ("robot", "path", 5, "robot.path: 5 must be a string"),
        ("robot", "end_effectors", "a_ee", "must be a list of strings"),
        ("control", "seed", 1.5, "control.seed: 1.5 must be an integer"),
        ("control", "seed", -1, "control.seed: -1 must be an integer >= 0"),
    ],
)
def test_wrongly_typed_scenario_values_are_rejected(table, key, value, match):
    data = base_dict()
    data[table][key] = value
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict(data, str(SIMS / "paper.toml"))


@pytest.mark.parametrize("duration", [-1.0, float("nan"), float("inf"), 0.0, 1e-4])
def test_bad_duration_override_is_rejected(duration):
    with pytest.raises(ScenarioError, match="control.duration"):
        simulate(PAPER, duration=duration)


def test_run_to_an_unusable_folder_fails_before_simulating(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    argv = ["run", str(SIMS / "paper.toml"), "--out", str(blocker / "out"), "--quiet"]
    assert main(argv) == 2
    assert "cannot use" in capsys.readouterr().err


def test_compare_keeps_going_when_one_controller_diverges(tmp_path):
    data = base_dict()
    data["ct_pd"]["kp"] = 1e9
    path = write_scenario(data, tmp_path / "wild.toml")
    out = tmp_path / "cmp"
    argv = [
        "compare",
        str(path),
        "--controllers",
        "ct-pd,adsc",
        "--out",
        str(out),
        "--duration",
        "0.3",
        "--quiet",
    ]
    assert main(argv) == 0
    table = (out / "comparison.md").read_text()
    assert "ct-pd (diverged at t =" in table and "| adsc |" in table
    assert (out / "ct-pd" / "result.npz").exists()


def test_results_are_readable_by_others(tmp_path):
    import os
    import stat

    out = tmp_path / "r"
    assert (
        main(["run", str(SIMS / "paper.toml"), "--out", str(out), "--duration", "0.05", "--quiet"])
        == 0
    )
    umask = os.umask(0)
    os.umask(umask)
    for name in ("result.npz", "summary.json", "tracking.png"):
        mode = stat.S_IMODE((out / name).stat().st_mode)
        assert mode == 0o666 & ~umask, (name, oct(mode))
