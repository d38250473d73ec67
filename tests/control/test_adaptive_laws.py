"""The adaptive laws: the leakage of each, the composite law's fit, and laws of a user's own."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import dffsm
from dffsm.scenario import load_scenario, scenario_from_dict
from dffsm.simulation import build, simulate
from dffsm.toml_files import read_toml

SIMS = Path(__file__).resolve().parents[2] / "sims"
PAPER = load_scenario(SIMS / "paper.toml")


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


def test_composite_law_refuses_a_moving_start(tmp_path):
    """Its displacement fit assumes a fixed centre of mass: a start with momentum is refused."""
    from dffsm.scenario import ScenarioError, load_scenario

    text = (Path(__file__).resolve().parents[2] / "sims/paper.toml").read_text()
    text = text.replace("[adsc]\n", '[adsc]\nadaptive_law = "composite"\n', 1)
    text = text.replace("[initial]\n", "[initial]\nmomentum = [0.0, 0.0, 0.1]\n", 1)
    bad = tmp_path / "s.toml"
    bad.write_text(text)
    with pytest.raises(ScenarioError, match="composite law assumes zero momentum"):
        load_scenario(bad)
    load_scenario(bad.write_text(text.replace("0.0, 0.0, 0.1", "0.0, 0.0, 0.0")) and bad)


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
