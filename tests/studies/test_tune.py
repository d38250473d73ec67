"""Gain tuning (dffsm.studies.tune): better than the scenario's gains; bad requests refused."""

from __future__ import annotations

from pathlib import Path

import pytest
from sweep_files import FAST, PAPER, SMALL, write

from dffsm.scenario import load_scenario
from dffsm.studies.tune import TuneError, resolve_parameters, tune_command


def test_tune_improves_on_the_scenario(tmp_path: Path) -> None:
    out = tmp_path / "best.toml"
    code = tune_command(
        PAPER,
        "c_1,c_2",
        8,
        out,
        plants=2,
        duration=0.3,
        workers=0,
        controller="adsc",
        quiet=True,
    )
    assert code == 0
    best = load_scenario(out)
    assert best.control.controller == "adsc" and best.control.duration == 60.0
    log = (tmp_path / "best.evals.csv").read_text().splitlines()
    assert len(log) == 1 + 8 and log[0].startswith("eval,generation,adsc.c_1,adsc.c_2,cost")
    costs = [float(line.split(",")[4]) for line in log[1:]]
    assert log[1].split(",")[2:4] == ["5.0", "1.0"]  # the scenario's own gains first
    assert min(costs) <= costs[0]
    best_c_1 = float(log[1 + costs.index(min(costs))].split(",")[2])
    assert best.table("adsc").c_1 == pytest.approx(best_c_1)
    header = out.read_text().splitlines()[0]
    assert header.startswith("# Tuned by dffsm tune")


def test_tune_on_a_sweep_file_and_bad_requests(tmp_path: Path) -> None:
    path = write(tmp_path, FAST)
    out = tmp_path / "t.toml"
    assert (
        tune_command(path, ["kp=5:100"], 5, out, plants=1, duration=0.2, workers=0, quiet=True) == 0
    )
    assert 5 <= load_scenario(out).table("ct_pd").kp <= 100
    base = load_scenario(PAPER).to_dict()
    with pytest.raises(TuneError, match="has no effect on 'adsc'"):
        resolve_parameters("kp", base, "adsc")
    with pytest.raises(TuneError, match="no such gain for 'adsc'; its gains: c_1, c_2"):
        resolve_parameters("c_9", base, "adsc")
    with pytest.raises(TuneError, match="log space: give bounds") as info:
        resolve_parameters("c_0", base, "adsc-smdo")
    assert info.value.value == 0.0
    with pytest.raises(TuneError, match="LOW:HIGH"):
        resolve_parameters("c_1=3", base, "adsc")
    with pytest.raises(TuneError, match="adsc-smdo, ct-pd: choose one to tune"):
        tune_command(write(tmp_path, SMALL), "c_1", 5, out, workers=0, quiet=True)
    with pytest.raises(TuneError, match=">= 5"):
        tune_command(PAPER, "c_1", 3, out, workers=0, quiet=True)
