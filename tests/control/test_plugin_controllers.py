"""A user's controller in a file of its own, in both forms; bad plug-ins say what to fix."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from scenario_edits import scenario_with as _scenario_with

from dffsm.exceptions import DffsmError
from dffsm.plugins import PluginError
from dffsm.scenario import load_scenario, scenario_from_dict
from dffsm.simulation import build, simulate
from dffsm.simulation.monitor import RunStopped
from dffsm.toml_files import read_toml

ROOT = Path(__file__).resolve().parents[2]
SIMS, EXAMPLES = ROOT / "sims", ROOT / "examples"


def _max_error_after(result, t0):
    """Largest end-effector distance to its target after ``t0`` [m]."""
    keep = result.t >= t0
    p = result.info["ee_dim"]
    err = (result.x - result.x_des)[keep].reshape(int(keep.sum()), -1, p)
    return float(np.linalg.norm(err, axis=2).max())


@pytest.fixture(scope="module")
def example_runs():
    return {
        name: simulate(load_scenario(EXAMPLES / f"{name}.toml"), duration=3.0)
        for name in ("task_pd", "task_pd_compiled")
    }


def test_example_controllers_track_from_their_scenario_files(example_runs):
    numpy_run, compiled_run = example_runs["task_pd"], example_runs["task_pd_compiled"]
    assert numpy_run.info["loop"].startswith("objects: the controller TaskPD has no compiled form")
    assert compiled_run.info["loop"] == "fused"
    for run in (numpy_run, compiled_run):
        start = _max_error_after(run, 0.0)
        assert start > 0.04  # the paper's 5 cm start offset
        assert _max_error_after(run, 2.5) < 0.05 * start  # and converged
    # the same law in two forms: the same torques up to the order of the sums
    np.testing.assert_allclose(compiled_run.tau, numpy_run.tau, rtol=0, atol=1e-8)


def test_compiled_plugin_runs_the_same_step_on_the_object_loop():
    scenario = load_scenario(EXAMPLES / "task_pd_compiled.toml")
    fused = simulate(scenario, duration=0.3)
    objects = simulate(scenario, duration=0.3, loop="objects")
    assert objects.info["loop"].startswith("objects")
    np.testing.assert_allclose(objects.tau, fused.tau, rtol=0, atol=1e-12)


def test_simulate_takes_a_controller_instance():
    import sys

    sys.path.insert(0, str(EXAMPLES))
    try:
        from task_pd import TaskPD
    finally:
        sys.path.remove(str(EXAMPLES))
    scenario = load_scenario(EXAMPLES / "task_pd.toml")
    robot, _, _, reference, _, _ = build(scenario)
    stiff = simulate(scenario, controller=TaskPD(robot, reference, 1e-3, kp=64.0, kd=16.0),
                     duration=1.0)  # fmt: skip
    soft = simulate(scenario, duration=1.0)
    assert stiff.info["controller"] == "TaskPD"
    assert _max_error_after(stiff, 0.8) < _max_error_after(soft, 0.8)
    with pytest.raises(DffsmError, match="is not a dffsm.Controller"):
        simulate(scenario, controller=object(), duration=0.1)  # type: ignore[arg-type]


def test_a_plugin_scenario_resolves_its_file_from_the_scenario_folder(tmp_path):
    for name in ("task_pd.py", "task_pd.toml"):
        shutil.copy(EXAMPLES / name, tmp_path / name)
    result = simulate(load_scenario(tmp_path / "task_pd.toml"), duration=0.05)
    assert result.info["controller"] == "task_pd.py:TaskPD"


GOOD = (
    "import numpy as np\nimport dffsm\n\n"
    "class Mine(dffsm.Controller):\n"
    "    def __init__(self, robot, reference, period, gain):\n"
    "        self.robot, self.h, self.gain = robot, period, gain\n"
    "    def reset(self, measurement):\n        pass\n"
    "    def step(self, t, measurement):\n        return np.zeros(self.robot.n)\n"
)


@pytest.mark.parametrize(
    "controller, source, params, match",
    [
        ("missing.py:Mine", "", None, r"file .*missing.py does not exist"),
        ("mine.py:Other", GOOD, None, r"no class 'Other' in mine.py; classes there: Mine"),
        ("no_such_module_here:Mine", "", None, "cannot import module 'no_such_module_here'"),
        ("mine.py:Mine", "class Mine:\n    pass\n", None, "subclass dffsm.Controller"),
        (
            "mine.py:Mine",
            "import dffsm\nclass Mine(dffsm.Controller):\n    pass\n",
            None,
            "does not define reset, step",
        ),
        ("mine.py:Mine", GOOD, {"gain": 1.0, "gian": 2.0}, r"gian.*Mine takes: gain"),
        ("mine.py:Mine", GOOD, {}, r"missing a required argument: 'gain'.*takes: gain"),
        (
            "mine.py:Mine",
            "raise RuntimeError('boom')\n",
            None,
            "importing .*mine.py failed: RuntimeError: boom",
        ),
    ],
)
def test_bad_plugins_say_what_to_fix(tmp_path, controller, source, params, match):
    scenario = _scenario_with(tmp_path, controller, source, params)
    with pytest.raises(PluginError, match=match) as err:
        simulate(scenario, duration=0.01)
    assert err.value.kind == "controller" and err.value.spec == controller


def test_a_controller_without_an_observer_refuses_one(tmp_path):
    scenario = _scenario_with(tmp_path, "mine.py:Mine", GOOD, {"gain": 1.0})
    scenario = scenario.with_control(observer="smdo")
    with pytest.raises(PluginError, match="takes no observer; remove \\[control\\] observer"):
        simulate(scenario, duration=0.01)


def test_a_plugin_that_fails_says_so(tmp_path):
    raising = GOOD.replace("self.robot, self.h, self.gain = robot, period, gain",
                           "raise ValueError('gain must be positive')")  # fmt: skip
    scenario = _scenario_with(tmp_path, "mine.py:Mine", raising, {"gain": -1.0})
    with pytest.raises(PluginError, match=r"Mine\(\.\.\., \*\*\[controller_params\]\) failed: "
                       "ValueError: gain must be positive"):  # fmt: skip
        simulate(scenario, duration=0.01)
    wrong = GOOD.replace("return np.zeros(self.robot.n)", "return np.zeros(2)")
    scenario = _scenario_with(tmp_path / "w", "mine.py:Mine", "", {"gain": 1.0})
    (tmp_path / "w").mkdir(exist_ok=True)
    (tmp_path / "w" / "mine.py").write_text(wrong)
    with pytest.raises(RunStopped, match=r"Mine.step raised ShapeError: Mine.step\(t=0 s\) torque "
                       r"has shape \(2,\), expected \(6,\)$"):  # fmt: skip
        simulate(scenario, duration=0.01)


def test_builtins_refuse_plugin_parameter_tables(tmp_path):
    data = read_toml(SIMS / "paper.toml")
    data["controller_params"] = {"c_1": 3.0}
    with pytest.raises(PluginError, match=r"built-in, whose gains are in \[adsc\]"):
        simulate(scenario_from_dict(data, str(tmp_path / "s.toml")), duration=0.01)
    data.pop("controller_params")
    data["observer_params"] = {"lambda_1": 3.0}
    with pytest.raises(PluginError, match=r"built-in, whose gains are in \[observer\]"):
        simulate(scenario_from_dict(data, str(tmp_path / "s.toml")), duration=0.01)


def test_a_plugin_imports_the_module_beside_it(tmp_path):
    """The plug-in's folder is importable while it loads; the path does not stay behind."""
    import sys
    import uuid

    helper = f"my_gains_{uuid.uuid4().hex[:8]}"  # a name no earlier test imported
    (tmp_path / f"{helper}.py").write_text("GAIN = 0.0\n")
    source = GOOD.replace("import dffsm\n", f"import dffsm\nfrom {helper} import GAIN\n")
    scenario = _scenario_with(tmp_path, "mine.py:Mine", source, {"gain": 1.0})
    result = simulate(scenario, duration=0.01)
    assert result.info["controller"] == "mine.py:Mine" and not np.any(result.tau)
    assert str(tmp_path) not in sys.path
