"""A new member of each family is one module and one registry entry: nothing else needs an edit.

The members are in ``tests/members/``, one module each, written as a built-in
would be; the fixture registers them with one :class:`~dffsm.registry.Entry`
each (:meth:`~dffsm.registry.Family.add`), as a line in ``dffsm/registry.py``
would. Scenario validation, the key reference, ``dffsm list``, the command
line's help, a sweep (in spawned workers), the figures and the smoke test
pick them up.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from smoke import run_member

from dffsm import registry
from dffsm.cli import main
from dffsm.registry import Entry, FigureEntry
from dffsm.scenario import ScenarioError, scenario_from_dict
from dffsm.simulation import simulate
from dffsm.toml_files import read_toml

ROOT = Path(__file__).resolve().parents[2]
SIMS = ROOT / "sims"

NEW = [
    ("controller", Entry("test-hold", "members.controller:HoldController", "damps the joints")),
    ("observer", Entry("test-low-pass", "members.observer:LowPassObserver", "low-pass estimate")),
    ("adaptive law", Entry("test-scaled", "members.law:ScaledLaw", "a scaled gradient step")),
    ("path", Entry("test-eight", "members.path:EightPath", "a figure eight")),
    ("disturbance", Entry("test-step", "members.disturbance:StepDisturbance", "a torque step")),
    ("engine", Entry("test-friction", "members.engine:FrictionPlant", "aba with friction")),
    ("figure", FigureEntry("test-speed", "members.figure:joint_speed", "||dq|| over time")),
]


@pytest.fixture
def new_members():
    for kind, entry in NEW:
        registry.FAMILIES[kind].add(entry)
    yield {kind: entry.name for kind, entry in NEW}
    for kind, entry in NEW:
        registry.FAMILIES[kind].remove(entry.name)


def _scenario(**edits):
    """The paper scenario with every new member in it (a 0.2 s run)."""
    data = read_toml(SIMS / "paper.toml")
    data["control"].update(observer="test-low-pass", duration=0.2, transient=0.1)
    data["adsc"]["adaptive_law"] = "test-scaled"
    data["adaptive_law_params"] = {"scale": 0.25}
    data["low_pass"] = {"tau_f": 0.02}
    data["plant"]["engine"] = "test-friction"
    data["friction"] = {"damping": 0.02}
    for path in data["paths"]:
        center = path.pop("center")
        path.clear()
        path.update(type="test-eight", center=center, radius=0.05)
    data["disturbance"] = {"type": "test-step", "value": [0.01] * 6, "t0": 0.05}
    for table, keys in edits.items():
        data.setdefault(table, {}).update(keys)
    return data


def test_scenarios_read_and_check_the_new_members_tables(new_members):
    scenario = scenario_from_dict(_scenario(), str(SIMS / "paper.toml"))
    assert scenario.table("low_pass").tau_f == 0.02
    assert scenario.table("friction").damping == 0.02
    assert scenario.table("adaptive_law_params").scale == 0.25
    assert scenario.path_types == ("test-eight", "test-eight")
    with pytest.raises(ScenarioError, match=r"low_pass\.tau: unknown key; valid keys: tau_f"):
        scenario_from_dict(_scenario(low_pass={"tau": 1.0}))
    with pytest.raises(ScenarioError, match=r"friction\.damping=-1\.0: must be finite and non"):
        scenario_from_dict(_scenario(friction={"damping": -1.0}))
    with pytest.raises(ScenarioError, match=r"adaptive_law_params\.bound: unknown key"):
        scenario_from_dict(_scenario(adaptive_law_params={"bound": 1.0}))
    hold = _scenario(control={"controller": "test-hold", "observer": ""}, hold={"kp": 1.0})
    assert scenario_from_dict(hold).table("hold").kp == 1.0
    with pytest.raises(ScenarioError, match=r"hold\.kp=-2\.0: must be finite and non-negative"):
        scenario_from_dict(_scenario(control={"controller": "test-hold"}, hold={"kp": -2.0}))


def test_a_table_no_member_declares_is_still_refused(new_members):
    with pytest.raises(ScenarioError, match=r"held: unknown table; valid tables: .*\bhold\b"):
        scenario_from_dict(_scenario(held={"kp": 1.0}))


def test_runs_use_every_new_member(new_members):
    result = simulate(scenario_from_dict(_scenario(), str(SIMS / "paper.toml")))
    assert result.info["loop"].startswith("objects: the plant is FrictionPlant")
    assert np.isfinite(result.tau).all() and "delta_hat" in result.outputs
    assert np.abs(result.delta_hat).max() > 0  # the observer ran
    # the desired path is the figure eight: its x moves at r w at t = 0
    step = result.x_des[1, 0] - result.x_des[0, 0]
    assert step == pytest.approx(0.05 * 0.5 * 1e-3, rel=1e-3)
    hold = _scenario(control={"controller": "test-hold", "observer": ""}, hold={"kp": 1.0})
    result = simulate(scenario_from_dict(hold, str(SIMS / "paper.toml")))
    assert result.info["controller"] == "test-hold"


def test_the_smoke_test_covers_the_new_members(new_members):
    for kind, name in new_members.items():
        if kind not in ("controller", "observer", "adaptive law"):
            continue
        result = run_member(kind, name)
        assert np.isfinite(result.tau).all()


def test_the_key_reference_documents_the_new_tables(new_members):
    from dffsm.studies import keys

    text = keys.markdown()
    for heading in ("`hold (controller test-hold)`", "`low_pass (observer test-low-pass)`",
                    "`friction (engine test-friction)`", '`paths (type = "test-eight")`',
                    '`disturbance (type = "test-step")`'):  # fmt: skip
        assert heading in text
    assert "| `damping` | number | N m s/rad |" in text


def test_dffsm_list_and_the_help_name_the_new_members(new_members, capsys):
    assert main(["list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    for kind, name in new_members.items():
        assert name in listed[kind]
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    assert "test-hold" in capsys.readouterr().out.replace("\n", " ").replace("- ", "-")


def test_a_sweep_runs_the_new_members_in_its_workers(new_members, tmp_path):
    """The workers are spawned processes: the members registered here reach them."""
    import tomli_w

    from dffsm.studies.sweep import load_sweep, load_table, run_sweep

    base = tmp_path / "base.toml"
    hold = _scenario(control={"controller": "test-hold", "observer": ""}, hold={"kp": 1.0})
    hold["robot"]["path"] = "paper"
    base.write_text(tomli_w.dumps(hold))
    spec = tmp_path / "sweep.toml"
    spec.write_text(
        '[sweep]\nbase = "base.toml"\ncontrollers = ["test-hold"]\nsamples = 2\n'
        '[parameters.hold]\nkp = { dist = "grid", values = [0.5, 1.0] }\n'
    )
    report = run_sweep(load_sweep(spec), tmp_path / "out", workers=1, quiet=True, plots=False)
    assert dict(report.status) == {"ok": 2}
    rows = load_table(tmp_path / "out")
    assert sorted(r["hold.kp"] for r in rows) == [0.5, 1.0]


def test_saved_results_get_the_new_figure(new_members, tmp_path):
    from dffsm.playback.plots import figure_names, save_all

    result = simulate(scenario_from_dict(_scenario(), str(SIMS / "paper.toml")), duration=0.05)
    assert "test-speed" in figure_names(result)
    written = save_all(result, tmp_path, only=["test-speed"])
    assert [p.name for p in written] == ["test-speed.png"] and written[0].stat().st_size > 0
