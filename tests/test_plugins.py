"""Controllers, observers and adaptive laws as plug-ins, and the registry that names them."""

from __future__ import annotations

import re
import shutil
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest
from smoke import run_member

import dffsm
from dffsm import registry
from dffsm.control.compiled import CompiledForm
from dffsm.exceptions import DffsmError, UnknownNameError
from dffsm.plugins import PluginError
from dffsm.scenario import ScenarioError, load_scenario, scenario_from_dict
from dffsm.simulation import build, simulate
from dffsm.toml_files import read_toml

ROOT = Path(__file__).resolve().parent.parent
SIMS, EXAMPLES = ROOT / "sims", ROOT / "examples"
PAPER = load_scenario(SIMS / "paper.toml")
UR5 = load_scenario(SIMS / "spatial_ur5.toml")


def _max_error_after(result, t0):
    """Largest end-effector distance to its target after ``t0`` [m]."""
    keep = result.t >= t0
    p = result.info["ee_dim"]
    err = (result.x - result.x_des)[keep].reshape(int(keep.sum()), -1, p)
    return float(np.linalg.norm(err, axis=2).max())


# ---- the examples: a user's controller in a file of its own, in both forms ----------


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


# ---- the registry: every member runs, on a planar and a free-flyer robot -------------

MEMBERS = [
    (kind, name)
    for kind in ("controller", "observer", "adaptive law")
    for name in registry.names(kind)
]


@pytest.mark.parametrize("base", [PAPER, UR5], ids=["paper", "dual-ur5"])
@pytest.mark.parametrize("kind, name", MEMBERS, ids=[f"{k}:{n}" for k, n in MEMBERS])
def test_every_registered_member_runs(base, kind, name):
    result = run_member(kind, name, base)
    # the built-ins are compiled: they run on the fused loop
    assert result.info["loop"] == "fused"


# ---- the adaptive laws -----------------------------------------------------------------


def _law_run(name, params=None, gamma_k=5.0):
    data = PAPER.to_dict()
    data.pop("source")
    data["adsc"].update(adaptive_law=name, gamma_k=gamma_k)
    data["adaptive_law_params"] = params or {}
    scenario = scenario_from_dict(data, PAPER.source)
    robot, *_ = build(scenario)
    return simulate(scenario, duration=2.0), scenario


def test_projection_keeps_theta_hat_in_its_box():
    result, scenario = _law_run("projection", {"bound": 2e-3})
    theta = result.theta_hat
    drift = np.abs(theta - theta[0]).max(axis=0)
    assert drift.max() == pytest.approx(2e-3, rel=0, abs=1e-15)  # it reaches the box
    assert np.all(drift <= 2e-3 + 1e-15)
    free, _ = _law_run("projection", {"bound": 10.0})
    assert np.abs(free.theta_hat - free.theta_hat[0]).max() > 2e-3  # and would leave it


def test_e_modification_leaks_toward_the_prior_not_zero():
    sigma, _ = _law_run("sigma", gamma_k=5.0)
    emod, _ = _law_run("e-modification", gamma_k=5.0)
    prior = emod.theta_hat[0]
    # the paper's leakage pulls every component toward zero; e-mod's toward theta_hat(0)
    assert np.linalg.norm(emod.theta_hat[-1] - prior) < np.linalg.norm(sigma.theta_hat[-1] - prior)


def test_laws_differ_only_in_the_leakage():
    """With zero leakage the three laws are the same gradient step (the box far away)."""
    runs = []
    for name, params in (("sigma", {}), ("e-modification", {}), ("projection", {"bound": 1e3})):
        data = PAPER.to_dict()
        data.pop("source")
        data["adsc"].update(adaptive_law=name, gamma_k=2.0, mu_k=0.0)
        data["adaptive_law_params"] = params
        runs.append(simulate(scenario_from_dict(data, PAPER.source), duration=0.5))
    for run in runs[1:]:
        np.testing.assert_array_equal(run.theta_hat, runs[0].theta_hat)


def test_composite_law_moves_theta_hat_toward_the_true_kinematics():
    """Its prediction error is zero at the true parameters: the start transient cannot push."""
    robot = dffsm.load_robot("paper")
    truth = robot.kinematic_parameters()  # the plant's: uniform mass scaling keeps them
    result, _ = _law_run("composite", {"gamma_p": 5.0, "prior": 1e-6}, gamma_k=0.0)
    dist = np.linalg.norm(result.theta_hat - truth, axis=1)
    assert dist.max() <= dist[0] + 1e-12
    assert dist[-1] < 0.75 * dist[0]  # measured: 0.071 -> 0.048 in 2 s
    sigma, _ = _law_run("sigma", gamma_k=5.0)  # z_1 alone drives it the other way (0.17)
    assert np.linalg.norm(sigma.theta_hat[-1] - truth) > 1.5 * dist[0]


@pytest.mark.parametrize(
    "params, match",
    [
        ({"gamma_p": 0.0}, "adaptive_law_params.gamma_p"),
        ({"gamma_p": 5e3}, "adaptive_law_params.gamma_p.*<= 1000"),
        ({"prior": -1.0}, "adaptive_law_params.prior"),
        ({"prior": True}, "adaptive_law_params.prior"),
    ],
)
def test_composite_law_refuses_bad_parameters(params, match):
    from dffsm.control.laws import CompositeLaw
    from dffsm.exceptions import InvalidParameterError

    with pytest.raises(InvalidParameterError, match=match):
        CompositeLaw(0.01, 0.01, np.zeros(4), **params)


def test_composite_update_alone_is_the_tracking_term():
    """Without the tick's positions there is nothing to fit: no pull, no leakage."""
    from dffsm.control.laws import CompositeLaw, SigmaModification

    rng = np.random.default_rng(3)
    theta, ytz, z1 = rng.normal(size=6), rng.normal(size=6), rng.normal(size=2)
    composite = CompositeLaw(2.0, 0.5, theta, gamma_p=50.0).update(theta, ytz, z1, 1e-3)
    plain = SigmaModification(2.0, 0.0, theta).update(theta, ytz, z1, 1e-3)
    np.testing.assert_array_equal(composite, plain)


def test_a_numpy_adaptive_law_runs_on_the_object_loop(tmp_path):
    (tmp_path / "law.py").write_text(
        "import numpy as np\n"
        "from dffsm.control.laws import AdaptiveLaw\n\n"
        "class Frozen(AdaptiveLaw):\n"
        "    def __init__(self, gamma_k, mu_k, theta0, scale=1.0):\n"
        "        super().__init__(gamma_k, mu_k, theta0)\n"
        "        self.scale = scale\n\n"
        "    def update(self, theta, ytz, z1, h):\n"
        "        return theta + self.scale * h * self.gamma_k * ytz\n"
    )
    data = read_toml(SIMS / "paper.toml")
    data["adsc"]["adaptive_law"] = "law.py:Frozen"
    data["adsc"]["gamma_k"] = 2.0
    data["adaptive_law_params"] = {"scale": 0.0}
    scenario = scenario_from_dict(data, str(tmp_path / "s.toml"))
    result = simulate(scenario, duration=0.2)
    assert "adaptive law Frozen has no compiled form" in result.info["loop"]
    np.testing.assert_array_equal(
        result.theta_hat, np.broadcast_to(result.theta_hat[0], result.theta_hat.shape)
    )


# ---- bad plug-ins: each a DffsmError that names the problem and the choices -------------


def _scenario_with(tmp_path, controller, source="", params=None, **tables):
    if source:
        (tmp_path / "mine.py").write_text(source)
    data = read_toml(SIMS / "paper.toml")
    data["control"]["controller"] = controller
    if params is not None:
        data["controller_params"] = params
    data.update(tables)
    return scenario_from_dict(data, str(tmp_path / "s.toml"))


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


def test_a_compiled_step_of_the_wrong_signature_is_refused(tmp_path):
    source = (
        "from numba import njit\nfrom dffsm.control.compiled import CompiledController, "
        "CompiledForm\n\n@njit\ndef step(tick, tau):\n    return 0\n\n"
        "class Mine(CompiledController):\n"
        "    def compiled(self):\n        return CompiledForm(step=step)\n"
    )
    scenario = _scenario_with(tmp_path, "mine.py:Mine", source, {})
    with pytest.raises(DffsmError, match=r"step\(tick, tau\); the signature is step\(tick, gains"):
        simulate(scenario, duration=0.01)
    plain = source.replace("@njit\n", "")
    scenario = _scenario_with(tmp_path, "mine.py:Mine", plain, {})
    with pytest.raises(DffsmError, match="not a numba function: decorate it with @numba.njit"):
        simulate(scenario, duration=0.01)


@pytest.mark.parametrize(
    "where, value, kind",
    [
        ("control.controller", "adsc-smo", "controller"),
        ("control.observer", "kalman", "observer"),
        ("adsc.adaptive_law", "leaky", "adaptive_law"),
    ],
)
def test_unknown_names_list_the_registered_ones(where, value, kind):
    data = read_toml(SIMS / "paper.toml")
    table, key = where.split(".")
    data[table][key] = value
    with pytest.raises(ScenarioError, match=rf"{where}: {kind}='{value}' is not supported") as err:
        scenario_from_dict(data)
    family = registry.FAMILIES[kind.replace("_", " ")]
    assert all(name in str(err.value) for name in family)
    assert "path/to/file.py:Class" in str(err.value)


def test_registry_resolve_refuses_unknown_names_and_bad_specs():
    with pytest.raises(UnknownNameError, match="no controller named 'pid'"):
        registry.resolve("controller", "pid")
    with pytest.raises(PluginError, match="write 'path/to/file.py:Class'"):
        registry.resolve("controller", "file.py:")
    cls, options = registry.resolve("controller", "adsc")
    assert cls is dffsm.control.AdscController and options["observer"] == "none"


def test_a_controller_without_an_observer_refuses_one(tmp_path):
    scenario = _scenario_with(tmp_path, "mine.py:Mine", GOOD, {"gain": 1.0})
    scenario = scenario.with_control(observer="smdo")
    with pytest.raises(PluginError, match="takes no observer; remove \\[control\\] observer"):
        simulate(scenario, duration=0.01)


def test_registry_names_feed_the_cli_help(capsys):
    from dffsm.cli import main

    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = re.sub(r"-\s+", "-", capsys.readouterr().out)  # argparse wraps at hyphens
    for name in registry.names("controller"):
        assert name in text


def test_outputs_follow_what_the_controller_estimates(tmp_path):
    """A run says what it estimated; figures and sweep metrics show only that."""
    from dffsm.playback.plots import save_all
    from dffsm.studies.metrics import run_metrics

    with_obs = simulate(PAPER, duration=0.05)
    without = simulate(PAPER.with_control(controller="ct-pd"), duration=0.05)
    assert with_obs.outputs == ("delta_hat", "theta_hat")
    assert without.outputs == () and without.theta_hat.shape == (len(without.t), 0)
    assert np.isfinite(run_metrics(with_obs)["observer_error_Nm"])
    assert "observer_error_Nm" not in run_metrics(without)  # no column of NaNs
    names = [p.name for p in save_all(without, tmp_path / "ct")]
    assert "observer.png" not in names and "tracking.png" in names
    assert "observer.png" in [p.name for p in save_all(with_obs, tmp_path / "adsc")]
    saved = tmp_path / "saved"
    without.save(saved)
    assert dffsm.load_result(saved).outputs == ()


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
    with pytest.raises(dffsm.ShapeError, match=r"Mine.step\(t=0 s\) torque has shape \(2,\), "
                       r"expected \(6,\)"):  # fmt: skip
        simulate(scenario, duration=0.01)


@pytest.mark.parametrize(
    "where, match",
    [
        ("./sub", "is not a file"),
        ("x" * 300 + ".py", "File name too long"),
        ("nope.py", "does not exist"),
    ],
)
def test_plugin_paths_that_cannot_be_read(tmp_path, where, match):
    (tmp_path / "sub").mkdir()
    with pytest.raises(PluginError, match=match):
        registry.resolve("controller", f"{where}:Mine", tmp_path)


PLUGINS = Path(__file__).resolve().parent / "plugins"
DAMPER = f"{PLUGINS / 'damper.py'}"


def test_a_compiled_plugin_logs_its_outputs_alike_on_both_loops(tmp_path):
    scenario = _scenario_with(tmp_path, f"{DAMPER}:Damper", params={})
    fused = simulate(scenario, duration=0.05)
    objects = simulate(scenario, duration=0.05, loop="objects")
    assert fused.info["loop"] == "fused" and objects.info["loop"].startswith("objects")
    for run in (fused, objects):
        assert run.outputs == ("theta_hat",)
        # npar (2) reaches the step alike on both loops: theta_hat[0] grows by 2 h a tick
        np.testing.assert_allclose(run.theta_hat[-1, 0], 2 * 1e-3 * len(run.t), rtol=1e-12)
    np.testing.assert_array_equal(fused.theta_hat, objects.theta_hat)
    np.testing.assert_allclose(fused.tau, objects.tau, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "cls, result, loop, match",
    [
        ("Damper", 7, "auto", "Damper: seven at t=0 s"),
        ("Damper", 7, "objects", "Damper: seven at t=0 s"),
        ("Damper", 5000, "auto", r"returned 999 \(or a code beyond 1..999\)"),
        ("NoCode", 0, "auto", "compiled step of NoCode does not compile"),
        ("NoCode", 0, "objects", "compiled step of NoCode does not compile|returned None"),
    ],
)
def test_a_compiled_step_that_fails_or_returns_no_code(tmp_path, cls, result, loop, match):
    scenario = _scenario_with(tmp_path, f"{DAMPER}:{cls}", params={"result": result})
    with pytest.raises(DffsmError, match=match):
        simulate(scenario, duration=0.05, loop=loop)


class _Work(NamedTuple):
    G: object


class _State(NamedTuple):
    x: object


class _Tables(NamedTuple):
    t: object


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"work": _Work(2.5)}, r"work\.G: 2\.5 is not a shape"),
        ({"work": _Work((-1, 2))}, r"work\.G: \(-1, 2\) is not a shape"),
        ({"work": (3,)}, "work: give a NamedTuple, not tuple"),
        ({"work": _Work((1 << 20, 1 << 20))}, r"beyond the .* \(2 GiB\) a form may hold"),
        ({"needs": "J"}, "give a tuple such as"),
        ({"needs": ("X",)}, "unknown; choose among"),
        ({"outputs": {"theta_hat": "nothing"}}, "'nothing' is not a state field; state has: x"),
        ({"state": _State(1.0)}, "a state field must be an array"),
        ({"tables": _Tables(np.array([0.5]))}, "is not an integer table"),
    ],
)
def test_compiled_forms_are_checked(kwargs, match):
    """A form that cannot be laid out is refused before any tick, naming the field."""
    from dffsm.control.forms import FormLayout

    form = {"step": None, "state": _State(np.zeros(2)), **kwargs}
    with pytest.raises(DffsmError, match=match):
        FormLayout("Mine", CompiledForm(**form))


def test_a_law_that_overrides_a_builtin_update_runs_as_written(tmp_path):
    (tmp_path / "law.py").write_text(
        "from dffsm.control.laws import SigmaModification\n\n"
        "class Still(SigmaModification):\n"
        "    def update(self, theta, ytz, z1, h):\n"
        "        return theta\n"
    )
    data = read_toml(SIMS / "paper.toml")
    data["adsc"].update(adaptive_law="law.py:Still", gamma_k=5.0)
    result = simulate(scenario_from_dict(data, str(tmp_path / "s.toml")), duration=0.1)
    assert "adaptive law Still has no compiled form" in result.info["loop"]
    assert np.array_equal(result.theta_hat[-1], result.theta_hat[0])  # the override ran


def test_builtins_refuse_plugin_parameter_tables(tmp_path):
    data = read_toml(SIMS / "paper.toml")
    data["controller_params"] = {"c_1": 3.0}
    with pytest.raises(PluginError, match=r"built-in, whose gains are in \[adsc\]"):
        simulate(scenario_from_dict(data, str(tmp_path / "s.toml")), duration=0.01)
    data.pop("controller_params")
    data["observer_params"] = {"lambda_1": 3.0}
    with pytest.raises(PluginError, match=r"built-in, whose gains are in \[observer\]"):
        simulate(scenario_from_dict(data, str(tmp_path / "s.toml")), duration=0.01)


def test_a_module_plugin_that_fails_on_import(tmp_path, monkeypatch):
    (tmp_path / "broken_plugin_mod.py").write_text("raise KeyError('boom')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(PluginError, match="importing module 'broken_plugin_mod' failed: KeyError"):
        registry.resolve("controller", "broken_plugin_mod:Mine")


def test_a_sweep_runs_a_plugin_named_by_its_file(tmp_path):
    """Plug-in specs are run ids and worst-case scenario files that still find the plug-in."""
    from dffsm.studies.sweep import load_sweep, run_sweep

    for name in ("task_pd_compiled.py", "task_pd_compiled.toml"):
        shutil.copy(EXAMPLES / name, tmp_path / name)
    (tmp_path / "sweep.toml").write_text(
        '[sweep]\nbase = "task_pd_compiled.toml"\nsamples = 2\nseed = 0\nworst = 1\n'
        'controllers = ["task_pd_compiled.py:TaskPDCompiled", "ct-pd"]\n\n'
        '[parameters.control.duration]\ndist = "choice"\nvalues = [0.2]\n'
    )
    report = run_sweep(load_sweep(tmp_path / "sweep.toml"), tmp_path / "out", workers=1,
                       quiet=True, plots=False)  # fmt: skip
    assert report is not None
    worst = sorted((tmp_path / "out" / "worst").glob("*TaskPDCompiled*.toml"))
    assert worst, sorted(p.name for p in (tmp_path / "out").rglob("*"))
    replay = load_scenario(worst[0])
    assert replay.control.controller.startswith(str(tmp_path))  # absolute: found from anywhere
    assert simulate(replay, duration=0.05).info["loop"] == "fused"


def test_the_list_command_prints_every_registered_name(capsys):
    import json

    from dffsm.cli import main

    assert main(["list"]) == 0
    text = capsys.readouterr().out
    for family in registry.FAMILIES.values():
        for name, entry in family.items():
            assert name in text and entry.summary in text
    assert main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == set(registry.FAMILIES) and set(data["controller"]) == set(
        registry.names("controller")
    )


def test_composite_law_refuses_a_moving_start(tmp_path):
    """Its displacement fit assumes a fixed centre of mass: a start with momentum is refused."""
    from dffsm.scenario import ScenarioError, load_scenario

    text = Path("sims/paper.toml").read_text()
    text = text.replace("[adsc]\n", '[adsc]\nadaptive_law = "composite"\n', 1)
    text = text.replace("[initial]\n", "[initial]\nmomentum = [0.0, 0.0, 0.1]\n", 1)
    bad = tmp_path / "s.toml"
    bad.write_text(text)
    with pytest.raises(ScenarioError, match="composite law assumes zero momentum"):
        load_scenario(bad)
    load_scenario(bad.write_text(text.replace("0.0, 0.0, 0.1", "0.0, 0.0, 0.0")) and bad)


@pytest.mark.slow
@pytest.mark.parametrize("loop", ["fused", "objects"])
def test_the_bounds_check_switch_names_a_step_that_writes_past_its_scratch(tmp_path, loop):
    """With DFFSM_BOUNDSCHECK=1 (a cache of its own: it compiles everything once) the run stops."""
    import os
    import subprocess
    import sys

    code = (
        "import dffsm, sys\n"
        "from dffsm.scenario import scenario_from_dict\n"
        "from dffsm.toml_files import read_toml\n"
        f"data = read_toml({str(SIMS / 'paper.toml')!r})\n"
        f"data['control']['controller'] = {str(PLUGINS / 'overrun.py')!r} + ':Overrun'\n"
        "s = scenario_from_dict(data, 'x.toml')\n"
        "try:\n"
        f"    dffsm.simulate(s, duration=0.01, loop={loop!r})\n"
        "except dffsm.DffsmError as exc:\n"
        "    print(exc); sys.exit(3)\n"
    )
    env = {**os.environ, "DFFSM_BOUNDSCHECK": "1"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 3, done.stderr[-2000:]
    assert "Overrun" in done.stdout and "indexed past an array" in done.stdout
