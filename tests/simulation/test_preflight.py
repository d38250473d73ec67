"""``dffsm check`` (simulation.preflight): the IK branch, where a path leaves the arm's reach."""

from __future__ import annotations

import numpy as np
import pytest
from scenario_edits import paper_tables as _paper_tables

import dffsm
from dffsm.scenario import scenario_from_dict


def test_check_names_the_ik_branch_and_where_a_path_leaves_the_reach():
    from dffsm.simulation.preflight import check_scenario

    data = _paper_tables(**{"control.duration": 20.0})
    del data["initial"]["joint_guess"]
    report = check_scenario(scenario_from_dict(data), samples=200)
    assert report.ik_branch.startswith("no initial.joint_guess")
    assert "signs per arm" in report.ik_branch
    assert report.problems == [] and report.unreachable_t is None
    # arm a's path runs straight up at 5 cm/s: 0.37 m of margin at the start
    data["paths"][0] = {"type": "line", "start": [0.1, 2.3], "velocity": [0.0, 0.05]}
    report = check_scenario(scenario_from_dict(data), samples=200)
    assert report.unreachable_t is not None and 5.0 < report.unreachable_t < 12.0
    assert any("cannot be followed" in p for p in report.problems)
    assert any(p.startswith("a_ee comes within") for p in report.problems)


def test_arm_reach_stops_at_the_root() -> None:
    """A tool frame on the base: its reach is its offset (the drifting-base check looped)."""
    from dffsm.model.kinematics import arm_reach
    from dffsm.simulation.reach import reach_problem

    ur5 = dffsm.load_robot("dual-ur5", end_effectors=("a_ee", "b_base"))
    (_, _), (joint, reach) = arm_reach(ur5.model, ur5.frame_ids)
    tool = ur5.model.frames[ur5.frame_ids[1]]
    assert joint == 1 and reach == pytest.approx(np.linalg.norm(tool.placement.translation))
    q = np.tile(ur5.neutral(), (2, 1))
    far = np.tile(ur5.task_position(ur5.neutral()) + 10.0, (2, 1))
    assert reach_problem(ur5, q, far) is not None
