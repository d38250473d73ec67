"""Results: what a run estimated, shown by its figures and metrics; saved with no partial file."""

from __future__ import annotations

import errno
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import dffsm
from dffsm.files import OutputError
from dffsm.scenario import load_scenario
from dffsm.simulation import simulate

PAPER_TOML = Path(__file__).resolve().parents[2] / "sims" / "paper.toml"
PAPER = load_scenario(PAPER_TOML)


def _full_disk(*args: Any, **kwargs: Any) -> None:
    raise OSError(errno.ENOSPC, "No space left on device")


def test_a_full_disk_leaves_no_partial_file(tmp_path, monkeypatch):
    result = simulate(PAPER, duration=0.01)
    out = tmp_path / "out"
    result.save(out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def half_then_full(fh: Any, **arrays: Any) -> None:
        fh.write(b"PK half a zip")
        _full_disk()

    monkeypatch.setattr(np, "savez", half_then_full)
    with pytest.raises(OutputError) as err:
        result.save(out)
    assert err.value.cause.errno == errno.ENOSPC
    assert str(err.value) == f"cannot write {out / 'result.npz'}: No space left on device"
    # the old files as they were, and no temporary file
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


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


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"end_effectors": 5}, r"info\['end_effectors'\] is 5, expected a list of end-effector"),
        ({"end_effectors": ["a_ee"]}, r"x has 4 columns, not 2 task rows for each of the info's "
                                      r"end effectors \(a_ee\)"),
        ({"ee_dim": 3}, r"x has 4 columns, not 3 task rows"),
        ({"ee_dim": "2"}, r"info\['ee_dim'\] is \"2\", expected 2 \(planar\) or 3"),
        ({"joint_names": 7}, r"info\['joint_names'\] is 7, expected a list of at most 6 joint"),
        ({"joint_names": [f"j{k}" for k in range(9)]}, r"at most 6 joint names"),
        ({"arm_joints": [0, 1]}, r"info\['arm_joints'\] is \[0, 1\], expected lists of joint"),
        ({"arm_joints": [[0, 1, 2], [3, 4, 9]]}, r"indices in 0\.\.5"),
        ({"outputs": ["tau"]}, r"info\['outputs'\] is \[\"tau\"\]"),
        ({"transient": "soon"}, r"info\['transient'\] is \"soon\", expected a number"),
        ({"log_every": 0}, r"info\['log_every'\] is 0, expected an integer >= 1"),
        ({"scenario": "paper"}, r"info\['scenario'\] is \"paper\", expected a JSON object"),
    ],
)
def test_an_info_that_does_not_fit_its_arrays_is_refused(saved, tmp_path, capsys, change,
                                                         message):  # fmt: skip
    """What the figures read from the info, checked on reading: one line, not a traceback."""
    from dffsm.cli import main
    from dffsm.results import ResultError

    assert dffsm.load_result(saved).n_ee == 2  # the run's own info passes
    bad = tmp_path / "bad"
    bad.mkdir()
    with np.load(saved / "result.npz") as data:
        arrays = {k: data[k] for k in data.files}
    info = {**json.loads(str(arrays["info"])), **change}
    np.savez(bad / "result.npz", **{**arrays, "info": np.array(json.dumps(info))})
    with pytest.raises(ResultError, match=message) as err:
        dffsm.load_result(bad)
    assert "\n" not in str(err.value) and str(err.value).endswith("rerun to write it")
    assert main(["plot", str(bad), "--out", str(tmp_path / "figs")]) == 2
    assert capsys.readouterr().err.strip() == f"dffsm: error: {err.value}"


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A short run of the paper scenario, saved."""
    out = tmp_path_factory.mktemp("saved")
    simulate(PAPER, duration=0.01).save(out)
    return out
