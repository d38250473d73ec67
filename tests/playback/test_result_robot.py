"""A saved result rebuilds its robot from anywhere: the file it names, or the copy beside it."""

from __future__ import annotations

import hashlib
import shutil

import pytest
import tomli_w
from conftest import get_robot
from scenario_edits import paper_tables as _paper_tables

import dffsm
from dffsm.cli import main
from dffsm.exceptions import DffsmWarning


def test_result_rebuilds_its_robot_from_anywhere(tmp_path, monkeypatch):
    from dffsm.playback.robot import robot_for_result

    scen = tmp_path / "scen"
    scen.mkdir()
    text = get_robot("paper").urdf
    (scen / "robot.urdf").write_text(text)
    data = _paper_tables(**{"robot.path": "robot.urdf", "control.duration": 0.05})
    (scen / "s.toml").write_bytes(tomli_w.dumps(data).encode())
    monkeypatch.chdir(tmp_path)
    assert main(["run", "scen/s.toml", "--out", "out", "--no-plots", "--quiet"]) == 0
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    result = dffsm.load_result(tmp_path / "out")
    record = result.info["robot_file"]
    assert record == {
        "path": str((scen / "robot.urdf").resolve()),
        "sha256": hashlib.sha256(text.encode()).hexdigest(),
    }
    assert robot_for_result(result).nq == result.q.shape[1]
    # the result and its robot file moved together: found beside the result
    moved = tmp_path / "moved"
    shutil.copytree(tmp_path / "out", moved)
    shutil.move(scen / "robot.urdf", moved / "robot.urdf")
    assert robot_for_result(dffsm.load_result(moved)).source == str(moved / "robot.urdf")
    (moved / "robot.urdf").write_text(text.replace("<robot ", "<!-- edited -->\n<robot ", 1))
    with pytest.warns(DffsmWarning, match="has changed since the run"):
        robot_for_result(dffsm.load_result(moved))
