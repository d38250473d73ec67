"""The fused closed loop against the object loop, and its kernels against Pinocchio."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import VARIANT_ARGS
from scenario_edits import paper_pose

from dffsm.control.controllers import AdscController
from dffsm.exceptions import DffsmError, InvalidParameterError, ShapeError, UnsupportedRunError
from dffsm.model.robot import load_robot
from dffsm.scenario import load_scenario
from dffsm.simulation import SimulationDiverged, build, simulate
from dffsm.simulation import fused as fastloop
from dffsm.simulation.fused import coverage, layout

SIMS = Path(__file__).resolve().parents[2] / "sims"
PAPER = load_scenario(SIMS / "paper.toml")
FIELDS = ("q", "v", "tau", "x", "x_des", "delta", "delta_hat", "theta_hat", "momentum")


def object_loop(monkeypatch: pytest.MonkeyPatch, scenario, **kw):
    return simulate(scenario, loop="objects", **kw)


def plant_with(**fields):
    return PAPER.replace(plant=dataclasses.replace(PAPER.plant, **fields))


def with_momentum(scenario, h):
    return scenario.replace(initial=dataclasses.replace(scenario.initial, momentum=h))


CASES = {
    "paper adsc-smdo": PAPER,
    "adsc (no observer)": PAPER.with_control(controller="adsc"),
    "adsc-smdo-fixed": PAPER.with_control(controller="adsc-smdo-fixed"),
    "tuned": load_scenario(SIMS / "paper_tuned.toml"),
    "sensor noise": plant_with(noise_q=1e-5, noise_v=1e-4, noise_x=1e-5),
    "two substeps, torque limit": plant_with(substeps=2, torque_limit=0.5),
    "no disturbance": PAPER.replace(disturbance={"type": "none"}),
    "free-flyer UR5": load_scenario(SIMS / "spatial_ur5.toml"),
    "free-flyer UR5, noise, three substeps, torque limit": (
        lambda sc: sc.replace(
            plant=dataclasses.replace(
                sc.plant, noise_q=1e-5, noise_v=1e-4, noise_x=1e-5, substeps=3, torque_limit=2.0
            )
        )
    )(load_scenario(SIMS / "spatial_ur5.toml")),
    "ct-pd": PAPER.with_control(controller="ct-pd"),
    "ct-pd, noise, two substeps, torque limit": plant_with(
        noise_q=1e-5, noise_v=1e-4, noise_x=1e-5, substeps=2, torque_limit=0.5
    ).with_control(controller="ct-pd"),
    "ct-pd, free-flyer UR5": load_scenario(SIMS / "spatial_ur5.toml").with_control(
        controller="ct-pd"
    ),
    "momentum, adsc-smdo": with_momentum(PAPER, (2.0, -1.0, 3.0)),
    "momentum, adsc-smdo-momentum": with_momentum(PAPER, (2.0, -1.0, 3.0)).with_control(
        controller="adsc-smdo-momentum"
    ),
    "ct-pd-momentum, momentum, free-flyer UR5": with_momentum(
        load_scenario(SIMS / "spatial_ur5.toml"), (1.0, -0.5, 0.3, 0.2, -0.4, 0.6)
    ).with_control(controller="ct-pd-momentum"),
    "pose, planar": paper_pose(),
}
#: Pose tasks on the free-flyer UR5: their kernels' compile is the slow tests' (a minute, cold).
POSE_CASES = {
    "pose, free-flyer UR5": load_scenario(SIMS / "spatial_ur5_pose.toml"),
    "ct-pd, pose, free-flyer UR5": load_scenario(SIMS / "spatial_ur5_pose.toml").with_control(
        controller="ct-pd"
    ),
    "pose, noise, momentum feedforward, free-flyer UR5": with_momentum(
        load_scenario(SIMS / "spatial_ur5_pose.toml"), (1.0, -0.5, 0.3, 0.2, -0.4, 0.6)
    )
    .with_control(controller="adsc-smdo-momentum")
    .replace(
        plant=dataclasses.replace(
            load_scenario(SIMS / "spatial_ur5_pose.toml").plant,
            noise_q=1e-5,
            noise_v=1e-4,
            noise_x=1e-5,
        )
    ),
}


@pytest.mark.parametrize("name", list(CASES))
def test_fused_loop_matches_object_loop(name, monkeypatch):
    """300 ticks of the fused loop equal the object loop to 1e-12 of each field's size.

    Both call the same compiled algorithms; what differs is the glue (the
    object plant's RK4 and noisy readings through Pinocchio), which rounds
    differently. The computed torque's ``J_dot dq`` is a backward difference
    over one period, which scales such round-off in ``J`` by ``1/h``; there the
    two agree to 1e-11.
    """
    scenario = CASES[name]
    fast = simulate(scenario, duration=0.3)
    assert fast.info["loop"] == "fused"
    ref = object_loop(monkeypatch, scenario, duration=0.3)
    assert ref.info["loop"] == "objects: asked for (loop='objects')"
    assert_same_run(fast, ref, rtol=1e-11 if name.startswith("ct-pd") else 1e-12)
    if name.startswith("momentum") or "momentum," in name:
        assert np.abs(ref.momentum).max() > 0.1
    if name.startswith("pose"):
        np.testing.assert_allclose(fast.R, ref.R, rtol=0, atol=1e-12)
        np.testing.assert_allclose(fast.R_des, ref.R_des, rtol=0, atol=1e-15)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(POSE_CASES))
def test_fused_loop_matches_object_loop_on_spatial_pose_tasks(name, monkeypatch):
    """As above, a pose task's orientation rows and rotations too."""
    scenario = POSE_CASES[name]
    fast = simulate(scenario, duration=0.3)
    assert fast.info["loop"] == "fused"
    ref = object_loop(monkeypatch, scenario, duration=0.3)
    assert_same_run(fast, ref, rtol=1e-11 if name.startswith("ct-pd") else 1e-12)
    np.testing.assert_allclose(fast.R, ref.R, rtol=0, atol=1e-12)


def assert_same_run(fast, ref, rtol=1e-12):
    """Every field to ``rtol`` of its own size; a zero momentum only to stay at round-off."""
    for field in FIELDS:
        a, b = getattr(fast, field), getattr(ref, field)
        assert a.shape == b.shape, field
        if not b.size:
            continue
        err = float(np.abs(a - b).max())
        if field == "momentum" and np.abs(b).max() < 1e-10:
            assert max(np.abs(a).max(), np.abs(b).max()) < 1e-10, field
            continue
        scale = float(np.abs(b).max())
        assert err <= rtol * scale, f"{field}: {err:.3g} (scale {scale:.3g})"


def test_fused_loop_on_another_arm_geometry(monkeypatch):
    """A 4+2-link robot: other sizes of every buffer region."""
    scenario = GEOMETRIES["variant"]
    fast = simulate(scenario, duration=0.2)
    ref = object_loop(monkeypatch, scenario, duration=0.2)
    assert fast.info["loop"] == "fused"
    assert_same_run(fast, ref)


def test_fused_loop_reports_divergence_like_the_object_loop(monkeypatch):
    wild = PAPER.with_table("adsc", c_2=1e5)
    with pytest.raises(SimulationDiverged) as fast:
        simulate(wild, duration=2.0)
    with pytest.raises(SimulationDiverged) as ref:
        object_loop(monkeypatch, wild, duration=2.0)
    assert fast.value.time == ref.value.time
    assert fast.value.quantity == ref.value.quantity
    assert str(fast.value) == str(ref.value)
    assert len(fast.value.result.t) == len(ref.value.result.t) > 0
    np.testing.assert_allclose(fast.value.result.q, ref.value.result.q, rtol=0, atol=1e-9)


def test_fused_loop_leaves_the_objects_in_the_final_state():
    robot, plant, ctrl, reference, q0, v0 = build(PAPER)
    steps, h = 50, 1e-3
    plant.reset(q0, v0)
    plant.tabulate_disturbance(h, steps)
    loop = fastloop.fused_loop(plant, ctrl, reference, steps, h)
    done, status = loop.run()
    assert (done, status) == (steps, fastloop.OK)
    assert plant.t == pytest.approx(steps * h)
    assert np.array_equal(plant.q, loop.view("q"))
    npar = ctrl.theta0.size
    assert np.array_equal(ctrl.theta_hat, loop.view("c_state")[:npar])
    assert ctrl.observer is not None
    assert np.array_equal(ctrl.observer.delta_hat, loop.view("o_state")[: robot.n])


@pytest.mark.parametrize(
    "geometry",
    ["paper", "free-flyer UR5", pytest.param("pose, free-flyer UR5", marks=pytest.mark.slow)],
)
def test_computed_torque_jacobian_is_pinocchios(geometry):
    """The ct-pd kernel's J (from data.J, moved to the nominal frames) is the object step's J."""
    scenario = GEOMETRIES[geometry].with_control(controller="ct-pd")
    plant, loop = _loop_for(scenario, steps=3)
    loop.warm_up()
    ctrl, model = loop.controller, loop.controller.robot.model
    nom, nd = loop.nominal
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = pin.randomConfiguration(model, -3 * np.ones(model.nq), 3 * np.ones(model.nq))
        v = rng.standard_normal(model.nv)
        loop.view("qm")[:], loop.view("vm")[:] = q, v
        loop.set_counters(loop.F, 0, 0)
        loop.entries["model_kernel"](loop.F, pin.crba(nom, nd, q), loop.shape)
        C = pin.computeCoriolisMatrix(nom, nd, q, loop.view("nu"))
        assert loop.entries["control"](loop.F, C, nd.J, loop.shape) == fastloop.OK
        expected = ctrl.robot.reduced_dynamics(q, v[ctrl.robot.nb :]).J
        J = loop.view("J").reshape(expected.shape)
        assert np.abs(expected).max() > 0.1  # a real Jacobian, not zeros
        np.testing.assert_allclose(J, expected, rtol=0, atol=1e-13)


def test_other_runs_take_the_object_loop_and_say_why():
    pytest.importorskip("mujoco")
    result = simulate(plant_with(engine="mujoco"), duration=0.05)
    assert result.info["loop"].startswith("objects")
    assert "not the Pinocchio plant" in result.info["loop"]


class _TweakedAdsc(AdscController):
    """A subclass that changes the step but not its compiled form: the objects run it."""

    name = "tweaked"

    def step(self, t, measurement):
        return 0.5 * super().step(t, measurement)


def test_fused_loop_refuses_what_it_does_not_cover():
    robot, plant, ctrl, *_ = build(PAPER)
    ctrl.__class__ = _TweakedAdsc
    reason = "overrides its step but not its compiled form"
    assert reason in (fastloop.unsupported(plant, ctrl) or "")
    with pytest.raises(UnsupportedRunError, match=f"does not cover this run: .*{reason}") as err:
        fastloop.FusedLoop(plant, ctrl, np.zeros((1, 12)), 1, 1e-3)
    assert reason in err.value.reason


def test_fused_loop_states_a_wrong_reference_shape():
    plant, loop = _loop_for(PAPER, steps=5)
    ctrl = loop.controller
    with pytest.raises(ShapeError, match=r"ref has shape \(3, 8\), expected \(5, 12\)"):
        fastloop.FusedLoop(plant, ctrl, np.zeros((3, 8)), 5, 1e-3)


def test_paper_run_records_the_fused_loop_and_its_time():
    result = simulate(PAPER, duration=0.1)
    assert result.info["loop"] == "fused"
    assert 0 < result.info["loop_s"] <= result.info["wall_time"]


def _loop_for(scenario, steps=5):
    robot, plant, ctrl, reference, q0, v0 = build(scenario)
    h = 1.0 / scenario.control.rate
    plant.reset(q0, v0)
    plant.tabulate_disturbance(h, steps)
    ref = np.hstack(reference.evaluate_many(np.arange(steps) * h))
    return plant, fastloop.FusedLoop(plant, ctrl, ref, steps, h)


GEOMETRIES = {
    "paper": PAPER,
    "variant": PAPER.replace(robot=dataclasses.replace(PAPER.robot, xacro_args=VARIANT_ARGS)),
    "free-flyer UR5": load_scenario(SIMS / "spatial_ur5.toml"),
    "pose, planar": paper_pose(),
    "pose, free-flyer UR5": load_scenario(SIMS / "spatial_ur5_pose.toml"),
}


@pytest.mark.parametrize(
    "geometry",
    [g if g != "pose, free-flyer UR5" else pytest.param(g, marks=pytest.mark.slow)
     for g in GEOMETRIES],
)  # fmt: skip
def test_compiled_momentum_and_positions_match_pinocchio(geometry):
    """At states with momentum (not the run's zero), the reading's h and x equal Pinocchio's."""
    scenario = GEOMETRIES[geometry]
    plant, loop = _loop_for(scenario)
    model = plant.model
    rng = np.random.default_rng(11)
    loop.warm_up()
    for _ in range(10):
        q = pin.randomConfiguration(model, -3 * np.ones(model.nq), 3 * np.ones(model.nq))
        v = rng.standard_normal(model.nv)
        loop.view("q")[:] = q
        loop.view("v")[:] = v
        loop.entries["measure_kernel"](loop.F, loop.I, 0, loop.shape)
        expected = plant.robot.centroidal_momentum(q, v)
        assert np.abs(expected).max() > 0.1
        np.testing.assert_allclose(loop.view("mom"), expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(loop.view("xm"), plant.robot.task_position(q), atol=1e-13)


def test_fused_loop_refuses_runs_it_would_get_wrong():
    plant, loop = _loop_for(PAPER)
    ctrl = loop.controller
    with pytest.raises(InvalidParameterError, match="steps"):
        fastloop.FusedLoop(plant, ctrl, np.zeros((0, 8)), 0, 1e-3)
    # a disturbance table for another step, too short, or none; a clock not at 0
    plant.tabulate_disturbance(2e-3, 5)
    with pytest.raises(UnsupportedRunError, match="disturbance table"):
        fastloop.FusedLoop(plant, ctrl, np.zeros((5, 8)), 5, 1e-3)
    plant.tabulate_disturbance(1e-3, 3)
    with pytest.raises(UnsupportedRunError, match="needs 11 at"):
        fastloop.FusedLoop(plant, ctrl, np.zeros((5, 8)), 5, 1e-3)
    plant._table = None
    with pytest.raises(UnsupportedRunError, match="not tabulated"):
        fastloop.FusedLoop(plant, ctrl, np.zeros((5, 8)), 5, 1e-3)
    plant.tabulate_disturbance(1e-3, 5)
    plant.t = 0.01
    with pytest.raises(UnsupportedRunError, match="clock starts at 0.01 s"):
        fastloop.FusedLoop(plant, ctrl, np.zeros((5, 8)), 5, 1e-3)


def test_unsupported_names_structural_mismatches_and_subclasses():
    robot, plant, ctrl, *_ = build(PAPER)
    assert fastloop.unsupported(plant, ctrl) is None
    other = build(PAPER.replace(robot=dataclasses.replace(PAPER.robot, xacro_args=VARIANT_ARGS)))
    assert "differ in structure" in (fastloop.unsupported(other[1], ctrl) or "")
    # the same tree, an end effector on another body
    model = ctrl.robot.model
    f = ctrl.robot.frame_ids[0]
    frame = model.frames[f]
    frame.parentJoint = frame.parentJoint - 1
    model.frames[f] = frame
    assert "differ in structure" in (fastloop.unsupported(plant, ctrl) or "")
    frame.parentJoint = frame.parentJoint + 1
    model.frames[f] = frame
    assert fastloop.unsupported(plant, ctrl) is None

    class Tweaked(type(ctrl)):  # type: ignore[misc]
        def step(self, t, measurement):
            return super().step(t, measurement)

    ctrl.__class__ = Tweaked
    assert "Tweaked overrides its step" in (fastloop.unsupported(plant, ctrl) or "")

    class Recompiled(Tweaked):
        def compiled(self):
            return super().compiled()

    ctrl.__class__ = Recompiled  # a compiled form defined with the step: fused again
    assert fastloop.unsupported(plant, ctrl) is None


def _rotated_root(robot):
    model = robot.model.copy()
    placement = model.jointPlacements[1]
    model.jointPlacements[1] = pin.SE3(
        pin.rpy.rpyToMatrix(0.0, 0.0, 0.4), placement.translation + 0.1
    )
    return type(robot)(
        model,
        root=robot.root,
        task=robot.task,
        end_effectors=robot.end_effectors,
        urdf=robot.urdf,
        source=robot.source,
    )


@pytest.mark.parametrize("name", ["paper", "dual-ur5"])
def test_compiled_positions_follow_a_rotated_root_placement(name):
    """The object plant's compiled x against Pinocchio; the fused loop refuses such a root."""
    from dffsm.simulation.engines.pinocchio import Plant

    robot = _rotated_root(load_robot(name))
    plant = Plant(robot)
    for _ in range(5):
        q = pin.randomConfiguration(robot.model, -np.ones(robot.nq), np.ones(robot.nq))
        plant.reset(q, np.zeros(robot.nv))
        np.testing.assert_allclose(plant.task_positions(), robot.task_position(q), atol=1e-13)
    _, _, ctrl, *_ = build(PAPER)
    if name == "paper":
        assert "placement is rotated" in (fastloop.unsupported(plant, ctrl) or "")


@pytest.mark.parametrize("controller", ["adsc-smdo", "ct-pd"])
def test_fused_loop_stops_on_a_non_finite_torque_like_the_object_loop(controller):
    plant, loop = _loop_for(PAPER.with_control(controller=controller), steps=20)
    ref = loop.view("ref").reshape(20, 12)
    ref[5, 0] = np.nan
    loop.controller.reset(loop.measure_first())
    loop.load_controller()
    done, status = loop.run()
    assert (done, status) == (5, fastloop.TAU_NOT_FINITE)
    assert loop.problem(status, done) == ("tau", "is not finite")
    for name, field in loop.columns(20).items():
        assert np.all(field[5:] == 0.0) and np.all(np.isfinite(field[:5])), name


def test_shape_code_round_trips_and_refuses_what_does_not_fit():
    rng = np.random.default_rng(3)
    names = [name for name, _ in layout.SHAPE_FIELDS]
    for _ in range(200):
        sizes = {name: int(rng.integers(0, 1 << bits)) for name, bits in layout.SHAPE_FIELDS}
        code = fastloop.shape_code(sizes)
        for stage in range(3):
            staged = fastloop.stage_code(code, stage)
            assert 0 <= staged < 1 << 63  # an int64 literal
            assert layout.sizes_of.py_func(staged) == tuple(sizes[name] for name in names)
            assert (staged >> layout.STAGE_SHIFT) & 3 == stage
    sizes["np"] = 1024
    with pytest.raises(UnsupportedRunError, match="np = 1024 does not fit the 10-bit"):
        fastloop.shape_code(sizes)


@pytest.mark.parametrize("controller", ["adsc-smdo", "ct-pd"])
def test_kernels_write_nothing_past_the_last_tick(controller):
    """The counters live in the buffer; a kernel called past the end refuses, not overwrites.

    Past the last tick, and with the substep counter off its tick (as a stop
    between the finishing stage's two counter updates would leave it).
    """
    scenario = plant_with(substeps=2).with_control(controller=controller)
    plant, loop = _loop_for(scenario, steps=3)
    loop.controller.reset(loop.measure_first())
    loop.load_controller()
    assert loop.run() == (3, fastloop.OK)
    assert loop.counters == (3, 6)
    nom, nd = loop.nominal
    C = pin.computeCoriolisMatrix(nom, nd, loop.view("qm"), loop.view("nu"))
    a = pin.aba(plant.model, plant.data, loop.view("q"), loop.view("v"), loop.view("fs"))
    for tick, substep in ((3, 6), (2, 10**9), (2, 3)):
        loop.set_counters(loop.F, tick, substep)
        before = loop.F.view(np.int64).copy()  # bit patterns: the int part is not floats
        entries = loop.entries
        if tick == 3:
            assert entries["control"](loop.F, C, nd.J, loop.shape) == fastloop.PAST_END
        for stage in range(3):
            entries[f"stage_kernel_{stage}"](loop.F, a, fastloop.stage_code(loop.shape, stage))
        assert entries["finish_kernel"](loop.F, a, loop.shape) == fastloop.PAST_END
        entries["measure_kernel"](loop.F, loop.I, 3, loop.shape)
        assert np.array_equal(loop.F.view(np.int64), before), (tick, substep)
    with pytest.raises(DffsmError, match="ran past its 3 ticks"):
        loop.problem(fastloop.PAST_END, 3)
    # and a loop that has run does not run again from its replayed tables
    with pytest.raises(DffsmError, match=r"has run \(to tick 2 of 3\); build a new one"):
        loop.run()


def test_computed_torque_state_goes_back_and_forth():
    """After a run the controller holds the last tick's J; a J already held is loaded."""
    plant, loop = _loop_for(PAPER.with_control(controller="ct-pd"), steps=20)
    ctrl = loop.controller
    ctrl.reset(loop.measure_first())
    loop.load_controller()
    mn = ctrl.robot.m * ctrl.robot.n
    assert loop.view("c_state")[mn] == 0.0  # not started
    assert loop.run() == (20, fastloop.OK)
    nb = ctrl.robot.nb
    expected = ctrl.robot.reduced_dynamics(loop.view("qm"), loop.view("vm")[nb:]).J
    assert ctrl.j_prev is not None
    np.testing.assert_allclose(ctrl.j_prev.reshape(expected.shape), expected, rtol=0, atol=1e-13)
    plant, other = _loop_for(PAPER.with_control(controller="ct-pd"), steps=5)
    other.controller.j_prev = ctrl.j_prev
    other.load_controller()
    assert other.view("c_state")[mn] == 1.0
    assert np.array_equal(other.view("c_state")[:mn], ctrl.j_prev.ravel())


def _loop_that_ran(scenario, steps=5):
    plant, loop = _loop_for(scenario, steps)
    loop.controller.reset(loop.measure_first())
    loop.load_controller()
    assert loop.run() == (steps, fastloop.OK)
    return loop


@pytest.mark.parametrize(
    "status, match",
    [
        (fastloop.CONTROLLER_FAILED + 1, "AdscController: damped least squares failed at t=0.003"),
        (fastloop.OBSERVER_FAILED + 1, "SlidingModeObserver: M0 is not positive definite"),
        (fastloop.CONTROLLER_FAILED + 7, "AdscController: its compiled step returned 7"),
        (99, "unknown status 99"),
    ],
)
def test_step_failures_raise_what_the_object_loop_raises(status, match):
    """With M* positive definite, a failed step is the step's own failure."""
    loop = _loop_that_ran(PAPER)
    with pytest.raises(DffsmError, match=match):
        loop.problem(status, 3)


def test_lost_definiteness_is_reported_with_the_smallest_eigenvalue():
    """H_bb or M* not positive definite stops the run as a divergence, with the value."""
    loop = _loop_that_ran(PAPER)
    quantity, detail = loop.problem(fastloop.BASE_NOT_PD, 3)
    assert quantity == "the base inertia H_bb"
    low = np.linalg.eigvalsh(loop.view("A").reshape(3, 3)).min()
    assert f"smallest eigenvalue {low:.4g} [kg, kg m^2] (must be > 0)" in detail
    n = loop.controller.robot.n
    mr = loop.view("Mr")
    mr[0] = -2.0  # the first diagonal entry: M* indefinite
    low = np.linalg.eigvalsh(0.5 * (mr.reshape(n, n) + mr.reshape(n, n).T)).min()
    assert low < 0
    assert loop.problem(fastloop.OBSERVER_FAILED + 1, 3) == (
        "M*",
        f"is not positive definite: smallest eigenvalue {low:.4g} [kg m^2] (must be > 0)",
    )


def test_entry_points_are_looked_up_for_the_arrays_passed():
    """An entry point checks nothing, so each is the one compiled for the very array kinds given.

    Handed Pinocchio's Coriolis matrix (not symmetric) and an F-order copy of
    it, the lookup gives two entry points, and both read it right.
    """
    plant, loop = _loop_for(PAPER, steps=3)
    loop.controller.reset(loop.measure_first())
    loop.load_controller()
    nom, nd = loop.nominal
    F0 = loop.F.copy()
    loop.region(F0, "vm")[:] = np.random.default_rng(5).standard_normal(loop.controller.robot.nv)
    loop.entries["model_kernel"](F0, pin.crba(nom, nd, loop.region(F0, "qm")), loop.shape)
    C = pin.computeCoriolisMatrix(nom, nd, loop.region(F0, "qm"), loop.region(F0, "nu"))
    assert not np.allclose(C, C.T)
    kernel = loop._control_kernel
    entries, outputs = [], []
    for arr in (C, np.asfortranarray(C)):
        F = F0.copy()
        args = (F, arr, nd.J, loop.shape)
        entries.append(coverage.entry_point(kernel, args))
        assert entries[-1](*args) == fastloop.OK
        outputs.append(loop.region(F, "Cr").copy())
    assert entries[0] is not entries[1]
    assert np.array_equal(outputs[0], outputs[1])
    # the run's lookup is redone only when the kinds of Pinocchio's arrays change
    kept = loop.entries
    loop.warm_up()
    assert loop.entries == kept
    loop._kinds = ("another kind",)
    loop.warm_up()
    assert all(loop.entries[key] is kept[key] for key in kept)  # the same kinds: the same points
    # the hazard the lookup avoids: the C-order entry point reads the F-order copy transposed
    F = F0.copy()
    entries[0](F, np.asfortranarray(C), nd.J, loop.shape)
    assert not np.allclose(loop.region(F, "Cr"), outputs[0])
    T = loop.region(F0, "T").reshape(loop.controller.robot.nv, -1)
    np.testing.assert_allclose(outputs[0].reshape(T.shape[1], -1), T.T @ C @ T, atol=1e-12)
