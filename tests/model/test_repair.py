"""Merged bodies and the inertia repair: what the dynamics use is what is checked.

The repair's claim is "the nearest physical inertia": checked against a brute
force search over the principal moments, and as properties (the result is
physical, a physical input is left alone, the principal axes are kept).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dffsm
from dffsm.exceptions import DffsmWarning
from dffsm.model.description import read_description, robots_dir
from dffsm.model.repair import MIN_RADIUS, nearest_physical_inertia
from dffsm.model.validation import inertia_problem

XACRO = robots_dir() / "dffsm.urdf.xacro"

moment = st.floats(-0.5, 2.0, allow_nan=False, allow_infinity=False)


def _rotation(seed: int) -> np.ndarray:
    Q, R = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    return Q * np.sign(np.diag(R))


def _feasible(x: np.ndarray, floor: float) -> bool:
    s = sorted(x)
    return bool(np.all(x >= floor - 1e-12) and s[0] + s[1] >= s[2] - 1e-12)


@settings(max_examples=200, deadline=None)
@given(
    moments=st.tuples(moment, moment, moment), mass=st.floats(0.01, 50.0), seed=st.integers(0, 99)
)
def test_repair_gives_a_physical_inertia_with_the_same_axes(moments, mass, seed):
    R = _rotation(seed)
    inertia = R @ np.diag(moments) @ R.T
    fixed = nearest_physical_inertia(mass, inertia)
    assert inertia_problem(mass, fixed) is None
    np.testing.assert_allclose(fixed, fixed.T, rtol=0, atol=0)
    # the principal axes are kept: R diagonalises the result too
    D = R.T @ fixed @ R
    np.testing.assert_allclose(D - np.diag(np.diag(D)), 0.0, atol=1e-12 * max(1.0, np.abs(D).max()))
    floor = 0.4 * mass * MIN_RADIUS**2
    if _feasible(np.linalg.eigvalsh(inertia), floor + 1e-9):  # inside the set: left alone
        np.testing.assert_allclose(fixed, 0.5 * (inertia + inertia.T), rtol=1e-12, atol=1e-15)


@settings(max_examples=300, deadline=None)
@given(
    moments=st.tuples(moment, moment, moment),
    scale=st.floats(-6.0, 3.0),
    mass=st.floats(-3.0, 2.0),
    seed=st.integers(0, 99),
)
def test_repair_is_physical_at_every_scale(moments, scale, mass, seed):
    """A -500 kg m^2 moment repaired to 1e-7: the input's round-off must not break the result."""
    R = _rotation(seed)
    inertia = 10**scale * (R @ np.diag(moments) @ R.T)
    assert inertia_problem(10**mass, nearest_physical_inertia(10**mass, inertia)) is None


@settings(max_examples=60, deadline=None)
@given(moments=st.tuples(moment, moment, moment), mass=st.floats(0.5, 20.0))
def test_repair_is_the_nearest_point_of_a_brute_force_grid(moments, mass):
    """No feasible point of a fine grid around the input is nearer than the repair."""
    x = np.array(moments)
    floor = 0.4 * mass * MIN_RADIUS**2
    fixed = np.diag(nearest_physical_inertia(mass, np.diag(x)))
    best = np.sum((fixed - x) ** 2)
    span = np.linspace(-1.0, 1.0, 41) * (np.abs(x).max() + 1.0)
    grid = np.array(list(itertools.product(span, repeat=3))) + x
    ok = np.all(grid >= floor, axis=1)
    s = np.sort(grid, axis=1)
    ok &= s[:, 0] + s[:, 1] >= s[:, 2]
    assert ok.any()
    assert best <= np.min(np.sum((grid[ok] - x) ** 2, axis=1)) + 1e-12
    assert _feasible(fixed, floor)


def test_repair_of_the_cases_real_files_carry():
    # a point mass (icub's wrist) becomes a small ball; massless stays massless
    np.testing.assert_allclose(
        nearest_physical_inertia(2.0, np.zeros((3, 3))), 0.4 * 2.0 * MIN_RADIUS**2 * np.eye(3)
    )
    np.testing.assert_array_equal(nearest_physical_inertia(0.0, np.zeros((3, 3))), 0.0)
    # a triangle broken by a little (romeo's shoulder): moved symmetrically, by a little
    fixed = np.diag(nearest_physical_inertia(0.86, np.diag([5.2e-4, 3.08e-3, 3.607e-3])))
    assert fixed[0] + fixed[1] == pytest.approx(fixed[2], rel=1e-12)
    np.testing.assert_allclose(
        fixed - [5.2e-4, 3.08e-3, 3.607e-3], np.array([1, 1, -1]) * (fixed[0] - 5.2e-4)
    )


def _paper_with(tmp_path, link: str, inertia: str) -> str:
    text = read_description(XACRO)
    start = text.index("<inertia ", text.index(f'<link name="{link}"'))
    end = text.index("/>", start) + 2
    path = tmp_path / "bad.urdf"
    path.write_text(text[:start] + inertia + text[end:])
    return str(path)


def test_unphysical_body_refused_with_the_repair_named_then_repaired(tmp_path):
    path = _paper_with(
        tmp_path, "a_link2", '<inertia ixx="0.01" iyy="0.01" izz="0.5" ixy="0" ixz="0" iyz="0"/>'
    )
    with pytest.raises(dffsm.InertiaError, match="triangle") as err:
        dffsm.load_robot(path)
    assert err.value.body == "a_link2" and "repair_inertia" in str(err.value)
    with pytest.warns(DffsmWarning, match="repaired body a_link2"):
        robot = dffsm.load_robot(path, repair_inertia=True)
    (fix,) = robot.repairs
    assert fix.body == "a_link2" and fix.before == pytest.approx((0.01, 0.01, 0.5))
    assert inertia_problem(fix.mass, np.diag(fix.after)) is None
    assert "a_link2" in fix.describe() and "kg m^2" in fix.describe()
    # the repair is kept by the plant's perturbed copy
    assert robot.perturbed(mass_scale=1.1).repairs == robot.repairs


def test_what_no_repair_mends_is_refused_still(tmp_path):
    text = read_description(XACRO)
    start = text.index('<mass value="', text.index('<link name="b_link1"'))
    end = text.index("/>", start) + 2
    path = tmp_path / "negative.urdf"
    path.write_text(text[:start] + '<mass value="-3"/>' + text[end:])
    for repair in (False, True):
        with pytest.raises(dffsm.RobotDescriptionError, match="negative"):
            dffsm.load_robot(path, repair_inertia=repair)


def test_a_fixed_link_without_inertia_is_merged_before_the_check(tmp_path):
    """A near-massless sensor frame on a fixed joint loads: its parent's body is physical."""
    text = read_description(XACRO)
    sensor = (
        '<link name="a_camera"><inertial><mass value="0.0001"/><origin xyz="0 0 0"/>'
        '<inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<joint name="a_camera_mount" type="fixed"><parent link="a_link3"/>'
        '<child link="a_camera"/><origin xyz="0.1 0 0"/></joint>'
    )
    end = text.rindex("</robot>")
    path = tmp_path / "sensor.urdf"
    path.write_text(text[:end] + sensor + text[end:])
    robot = dffsm.load_robot(path)
    assert robot.total_mass == pytest.approx(dffsm.load_robot(XACRO).total_mass + 1e-4)
    # but a merged body that stays unphysical is named with its links
    bad = sensor.replace('mass value="0.0001"', 'mass value="50"').replace(
        'ixx="0" iyy="0" izz="0"', 'ixx="-9" iyy="1" izz="1"'
    )
    path.write_text(text[:end] + bad + text[end:])
    with pytest.raises(dffsm.InertiaError) as err:
        dffsm.load_robot(path)
    assert err.value.body == "a_link3" and set(err.value.links) == {"a_link3", "a_camera", "a_ee"}
    assert "a_camera" in str(err.value)
