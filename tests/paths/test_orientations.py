"""Desired orientations: every registered type's rates are the derivatives of its rotation;
bad orientations are refused with the field named; scenarios read them for pose tasks only."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scenario_edits import base_dict

from dffsm import registry
from dffsm.exceptions import InvalidParameterError, ScenarioError
from dffsm.numerics.so3 import rotation_matrices
from dffsm.orientations import FixedOrientation, SpinOrientation, WaypointOrientation
from dffsm.scenario import scenario_from_dict

#: One example of each registered type, spatial and planar.
EXAMPLES = {
    "fixed": [dict(rpy=(0.3, -1.2, 2.5)), dict(quaternion=(0.5, 0.5, -0.5, 0.5)), dict(yaw=2.0)],
    "spin": [dict(start_rpy=(3.0, 0.1, -0.4), axis=(0.0, 0.6, -0.8), rate=0.9),
             dict(start_yaw=-3.0, rate=-0.7)],
    "waypoints": [dict(rpy=((0, 0, 0), (0.5, -0.3, 2.0), (3.0, 0.1, 0.2)), times=(1.0, 3.0, 6.0)),
                  dict(quaternions=((1, 0, 0, 0), (0, 0, 0, 1)), times=(0.5, 2.0)),
                  dict(yaw=(0.0, 7.0, -1.0), times=(0.0, 2.0, 2.5))],
}  # fmt: skip


def test_every_registered_orientation_has_an_example():
    assert set(EXAMPLES) == set(registry.ORIENTATIONS)


def _cases():
    for kind, examples in EXAMPLES.items():
        for i, fields in enumerate(examples):
            yield pytest.param(kind, fields, id=f"{kind}-{i}")


@pytest.mark.parametrize(("kind", "fields"), list(_cases()))
def test_the_angular_velocity_and_acceleration_are_the_rotations_derivatives(kind, fields):
    cls, _ = registry.ORIENTATIONS.resolve(kind)
    ori = cls(**fields)
    t = np.linspace(-0.5, 7.0, 301) + 1e-3  # off the waypoints, where the jerk jumps
    h = 1e-6
    o, w, dw = ori.evaluate_many(t)
    plus, minus = ori.evaluate_many(t + h), ori.evaluate_many(t - h)
    assert o.shape == w.shape == dw.shape == (len(t), ori.rows)
    if ori.rows == 1:
        fd = (plus[0] - minus[0]) / (2 * h)
    else:
        Rp, Rm = (rotation_matrices(np.ascontiguousarray(a[0])).reshape(-1, 3, 3)
                  for a in (plus, minus))  # fmt: skip
        fd = np.array([pin.log3(a @ b.T) for a, b in zip(Rp, Rm, strict=True)]) / (2 * h)
        assert np.all(np.linalg.norm(o, axis=1) <= np.pi + 1e-12)
    np.testing.assert_allclose(fd, w, atol=1e-7)
    np.testing.assert_allclose((plus[1] - minus[1]) / (2 * h), dw, atol=1e-6)
    for k in (0, 100, 300):  # the pointwise evaluation is the table's
        for a, b in zip(ori.evaluate(float(t[k])), (o[k], w[k], dw[k]), strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-15)


def test_rotations_written_three_ways_are_the_same():
    R = pin.rpy.rpyToMatrix(0.3, -1.2, 2.5)
    quat = pin.Quaternion(R)
    a = FixedOrientation(rpy=(0.3, -1.2, 2.5)).evaluate(0.0)[0]
    b = FixedOrientation(quaternion=(quat.w, quat.x, quat.y, quat.z)).evaluate(0.0)[0]
    np.testing.assert_allclose(pin.exp3(a), R, atol=1e-15)
    np.testing.assert_allclose(pin.exp3(b), R, atol=1e-15)


def test_waypoints_are_reached_at_their_times_and_held_beyond():
    ori = WaypointOrientation(rpy=((0, 0, 0), (0.5, -0.3, 2.0)), times=(1.0, 3.0))
    end = pin.rpy.rpyToMatrix(0.5, -0.3, 2.0)
    for t in (3.0, 10.0):
        o, w, dw = ori.evaluate(t)
        np.testing.assert_allclose(pin.exp3(o), end, atol=1e-14)
        assert not w.any() and not dw.any()
    np.testing.assert_allclose(ori.evaluate(0.0)[0], 0.0, atol=1e-15)


@pytest.mark.parametrize(
    ("cls", "fields", "field", "words"),
    [
        (FixedOrientation, dict(quaternion=(0, 0, 0, 0)), "quaternion", "norm is 0"),
        (FixedOrientation, dict(quaternion=(1, 1, 0, 0)), "quaternion", "divide it by its norm"),
        (FixedOrientation, dict(quaternion=(1, 0, 0)), "quaternion", "give 4 numbers"),
        (FixedOrientation, dict(), "rpy", "exactly one of rpy, quaternion, yaw"),
        (FixedOrientation, dict(rpy=(0, 0, 0), yaw=1.0), "rpy", "exactly one"),
        (SpinOrientation, dict(start_yaw=0.0, start_quaternion=(1, 0, 0, 0), rate=1.0),
         "start_quaternion", "exactly one of start_rpy, start_quaternion, start_yaw"),
        (FixedOrientation, dict(rpy=(0, 0)), "rpy", "roll, pitch, yaw"),
        (SpinOrientation, dict(start_rpy=(0, 0, 0), axis=(0, 0, 2), rate=1.0), "axis",
         "unit axis"),
        (SpinOrientation, dict(start_rpy=(0, 0, 0), axis=(0, 0, 0), rate=1.0), "axis",
         "norm is 0"),
        (SpinOrientation, dict(start_rpy=(0, 0, 0), rate=1.0), "axis", "world axis"),
        (SpinOrientation, dict(start_yaw=0.0, axis=(0, 0, 1), rate=1.0), "axis", "about z"),
        (WaypointOrientation, dict(yaw=(0.0, 1.0), times=(1.0, 1.0)), "times", "increase"),
        (WaypointOrientation, dict(yaw=(0.0, 1.0, 2.0), times=(1.0, 2.0)), "times",
         "one time per waypoint"),
        (WaypointOrientation, dict(rpy=((0, 0, 0), (1, 2)), times=(0.0, 1.0)), "rpy[1]",
         "roll, pitch, yaw"),
    ],
)  # fmt: skip
def test_bad_orientations_are_refused_naming_the_field(cls, fields, field, words):
    with pytest.raises(InvalidParameterError, match=words) as info:
        cls(**fields)
    assert info.value.name == field


def _pose_paper(**orientation):
    data = base_dict()
    data["robot"]["task"] = "pose"
    for path in data["paths"]:
        if orientation:
            path["orientation"] = dict(orientation)
    return data


def test_a_pose_task_reads_one_orientation_per_path():
    scenario = scenario_from_dict(_pose_paper(type="spin", start_yaw=0.5, rate=0.1), "<test>")
    assert scenario.orientation_types == ("spin", "spin")
    assert all(isinstance(o, SpinOrientation) for o in scenario.orientations)
    # written out and read back the same (summary.json's scenario, sweeps' edits)
    data = scenario.to_dict()
    data.pop("source")
    again = scenario_from_dict(data, "<test>")
    assert again.orientations == scenario.orientations


@pytest.mark.parametrize(
    ("data", "where", "words"),
    [
        (_pose_paper(), "paths[0].orientation", "a pose task needs the desired orientation"),
        (_pose_paper(type="turn", yaw=0.0), "paths[0].orientation.type",
         "not an orientation type; choose one of: fixed, spin, waypoints"),
        (_pose_paper(type="fixed", yaw=0.0, roll=1.0), "paths[0].orientation.roll",
         "unknown key"),
        (_pose_paper(type="fixed", quaternion=[0, 0, 0, 0]), "paths[0].orientation",
         "unit quaternion"),
    ],
)  # fmt: skip
def test_bad_orientation_tables_name_the_table(data, where, words):
    with pytest.raises(ScenarioError, match=words) as info:
        scenario_from_dict(data, "<test>")
    assert str(info.value).startswith(where)


def test_an_orientation_on_a_position_task_is_refused():
    data = base_dict()
    data["paths"][1]["orientation"] = {"type": "fixed", "yaw": 0.0}
    with pytest.raises(ScenarioError, match='set \\[robot\\] task = "pose"'):
        scenario_from_dict(data, "<test>")
