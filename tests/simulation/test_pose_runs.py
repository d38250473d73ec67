"""Pose tasks in closed loop: the logged rotations are the plant's forward kinematics, the
summary's orientation error their angle, results keep them; the shipped pose scenarios track."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scenario_edits import base_dict, paper_pose

from dffsm.playback import plots
from dffsm.results import load_result
from dffsm.scenario import load_scenario, scenario_from_dict
from dffsm.simulation import build, simulate

SIMS = Path(__file__).resolve().parents[2] / "sims"


@pytest.fixture(scope="module")
def planar_run():
    scenario = paper_pose()
    return scenario, simulate(scenario, duration=2.0)


def test_logged_poses_are_the_plants_forward_kinematics(planar_run):
    scenario, result = planar_run
    plant = build(scenario)[1]
    model, data = plant.robot.model, plant.robot.model.createData()
    frames = plant.robot.frame_ids
    assert result.x.shape == (len(result.t), 4) and result.R.shape == (len(result.t), 2, 2, 2)
    for k in range(0, len(result.t), 97):
        pin.framesForwardKinematics(model, data, result.q[k])
        for e, f in enumerate(frames):
            np.testing.assert_allclose(result.x[k, 2 * e : 2 * e + 2],
                                       data.oMf[f].translation[:2], rtol=0, atol=1e-13)  # fmt: skip
            np.testing.assert_allclose(result.R[k, e], data.oMf[f].rotation[:2, :2],
                                       rtol=0, atol=1e-13)  # fmt: skip
        yaws = [o.evaluate(float(result.t[k]))[0][0] for o in scenario.orientations]
        for e, yaw in enumerate(yaws):
            c, s = np.cos(yaw), np.sin(yaw)
            np.testing.assert_allclose(result.R_des[k, e], [[c, -s], [s, c]], atol=1e-15)


def test_the_orientation_error_is_the_angle_between_the_logged_rotations(planar_run):
    _, result = planar_run
    angles = result.orientation_errors()
    rel = np.swapaxes(result.R_des, -1, -2) @ result.R
    by_hand = np.abs(np.arctan2(rel[..., 1, 0], rel[..., 0, 0]))
    np.testing.assert_allclose(angles, by_hand, atol=1e-15)
    summary = result.summary()["orientation_error_rad"]
    assert list(summary) == ["a_ee", "b_ee"]
    assert summary["b_ee"]["max"] == pytest.approx(float(by_hand[:, 1].max()))
    # arm b turns 0.27 rad by 6 s: the error is what it tracks, not the turn itself
    assert summary["b_ee"]["final"] < 0.02


def test_a_pose_result_keeps_its_rotations_through_a_save(planar_run, tmp_path):
    _, result = planar_run
    result.save(tmp_path)
    again = load_result(tmp_path)
    assert np.array_equal(again.R, result.R) and np.array_equal(again.R_des, result.R_des)
    assert "orientation" in plots.figure_names(again)
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["orientation_error_rad"] == result.summary()["orientation_error_rad"]


def test_a_saved_pose_result_with_malformed_rotations_is_refused(planar_run, tmp_path):
    from dffsm.results import ResultError

    _, result = planar_run
    result.save(tmp_path)
    with np.load(tmp_path / "result.npz") as data:
        arrays = {k: data[k] for k in data.files}
    arrays["R"] = arrays["R"][:, :, :, :1]
    np.savez(tmp_path / "result.npz", **arrays)
    with pytest.raises(
        ResultError, match=r"R has shape \(2000, 2, 2, 1\), expected \(2000, E, 3, 3\)"
    ):
        load_result(tmp_path)


def test_a_position_result_has_no_rotations_and_no_orientation_figure():
    result = simulate(load_scenario(SIMS / "paper.toml"), duration=0.05)
    assert result.R is None and result.orientation_errors() is None
    assert "orientation_error_rad" not in result.summary()
    assert "orientation" not in plots.figure_names(result)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "controller", "position_mm", "orientation_mrad"),
    [("spatial_ur5_pose", "adsc-smdo", 0.4, 0.1), ("baxter_pose", "adsc-smdo", 0.2, 0.1),
     ("baxter_pose", "ct-pd", 0.3, 2.0)],
)  # fmt: skip
def test_the_shipped_pose_scenarios_track(name, controller, position_mm, orientation_mrad):
    scenario = load_scenario(SIMS / f"{name}.toml").with_control(controller=controller)
    summary = simulate(scenario).summary()
    for ee, err in summary["tracking_error_m"].items():
        assert err["rms_after_transient"] < position_mm * 1e-3, ee
        turn = summary["orientation_error_rad"][ee]
        assert turn["rms_after_transient"] < orientation_mrad * 1e-3, ee
        if controller == "adsc-smdo":  # the start offset's turn decays (ct-pd's error grows
            # with the disturbance it does not observe)
            assert turn["max"] > 10 * turn["rms_after_transient"]


def _free_flyer_paper_pose():
    """paper_pose() on a free-flyer root: the same planar motion through the spatial code."""
    data = base_dict()
    data["robot"].update(task="pose", root="free-flyer")
    data["initial"].pop("base_yaw", None)
    data["initial"].update(base_position=[0.0, 0.5, 0.0], base_rpy=[0.0, 0.0, 0.0],
                           offsets=[[0.0, -0.05, 0.0], [0.0, -0.05, 0.0]])  # fmt: skip
    for path in data["paths"]:
        path["center"] = [*path["center"], 0.0]
    data["paths"][0]["orientation"] = {"type": "fixed", "rpy": [0.0, 0.0, 2.5]}
    data["paths"][1]["orientation"] = {
        "type": "waypoints", "rpy": [[0, 0, 0.53], [0, 0, 0.8]], "times": [0.1, 6.0],
    }  # fmt: skip
    # c_0 pinned: the observer's sampled bound differs between the roots' random states
    data["observer"]["c_0"] = 1.0
    return scenario_from_dict(data, str(SIMS / "paper.toml"))


@pytest.mark.slow
def test_the_planar_yaw_run_is_the_spatial_run_of_the_same_planar_motion():
    """The paper robot on a free-flyer root moves in its plane: the log map's z row, the
    angular Jacobian's z row and the rest of the spatial code give the planar run."""
    planar = simulate(paper_pose().with_table("observer", c_0=1.0), duration=3.0)
    spatial = simulate(_free_flyer_paper_pose(), duration=3.0)
    n = len(planar.t)
    xyz = spatial.x.reshape(n, 2, 3)
    np.testing.assert_allclose(xyz[:, :, :2].reshape(n, 4), planar.x, rtol=0, atol=1e-13)
    assert not xyz[:, :, 2].any()
    np.testing.assert_allclose(spatial.R[:, :, :2, :2], planar.R, rtol=0, atol=1e-13)
    np.testing.assert_allclose(spatial.orientation_errors(), planar.orientation_errors(),
                               rtol=0, atol=1e-13)  # fmt: skip
    np.testing.assert_allclose(spatial.tau, planar.tau, rtol=0, atol=1e-9)
    assert planar.orientation_errors()[:, 1].max() > 1e-3  # arm b's turn is tracked, not nil


def test_a_saved_pose_result_missing_one_rotation_array_is_refused(planar_run, tmp_path):
    from dffsm.results import ResultError

    _, result = planar_run
    result.save(tmp_path)
    with np.load(tmp_path / "result.npz") as data:
        arrays = {k: data[k] for k in data.files if k != "R_des"}
    np.savez(tmp_path / "result.npz", **arrays)
    with pytest.raises(ResultError, match="holds R without R_des: a pose result has both"):
        load_result(tmp_path)


@pytest.mark.parametrize("name", ["spatial_ur5_pose", "baxter_pose"])
def test_check_follows_the_shipped_pose_scenarios(name):
    """``dffsm check`` follows a pose on the log map: Baxter's R_d is a half turn, where the
    rotation vector of the gripper flips sign from tick to tick."""
    from dffsm.simulation.preflight import check_scenario

    scenario = load_scenario(SIMS / f"{name}.toml")
    report = check_scenario(scenario, samples=30)
    assert report.unreachable_t is None, report.problems
    start = scenario.paths[0].evaluate(0.0)[0]
    assert np.linalg.norm(np.array(report.arms[0].path_start) - start) < 1e-12
    assert len(report.arms[0].start) == 3


def test_a_controller_that_does_not_track_orientations_is_refused_on_a_pose_task():
    from dffsm.plugins import PluginError

    data = base_dict()
    data["robot"]["task"] = "pose"
    for path, yaw in zip(data["paths"], (2.5, 0.5), strict=True):
        path["orientation"] = {"type": "fixed", "yaw": yaw}
    data["control"]["controller"] = "../examples/task_pd.py:TaskPD"  # position only
    with pytest.raises(PluginError, match="does not track orientations"):
        build(scenario_from_dict(data, str(SIMS / "paper.toml")))
