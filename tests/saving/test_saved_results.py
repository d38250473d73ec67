"""Results: what a run estimated, shown by its figures and metrics; saved with no partial file."""

from __future__ import annotations

import errno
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
