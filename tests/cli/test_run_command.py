"""``dffsm run``: the files it writes, readable by others, a notice when the kernels compiled,
``--log-every``."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from dffsm.cli import main
from dffsm.results import load_result
from dffsm.scenario import load_scenario
from dffsm.simulation import simulate

SIMS = Path(__file__).resolve().parents[2] / "sims"
PAPER_TOML = SIMS / "paper.toml"


def test_run_says_when_its_kernels_took_a_compile(tmp_path, capsys, monkeypatch):
    from dffsm.commands import run as run_command

    simulate(load_scenario(SIMS / "paper.toml"), duration=0.01)  # kernels now in memory
    argv = ["run", str(SIMS / "paper.toml"), "--duration", "0.05", "--quiet", "--no-plots"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    assert "compiled the kernels" not in capsys.readouterr().out
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert 0 <= summary["kernels_s"] < min(summary["startup_s"], run_command.COMPILE_NOTICE_S)
    monkeypatch.setattr(run_command, "COMPILE_NOTICE_S", -1.0)
    assert main([*argv, "--out", str(tmp_path / "b")]) == 0
    assert re.search(r"compiled the kernels in \d+\.\d s \(the first run", capsys.readouterr().out)


def test_run_writes_every_file(tmp_path):
    out = tmp_path / "run"
    assert (
        main(["run", str(SIMS / "paper.toml"), "--out", str(out), "--duration", "0.3", "--quiet"])
        == 0
    )
    for name in (
        "result.npz",
        "summary.json",
        "tracking.png",
        "torques.png",
        "errors.png",
        "observer.png",
    ):
        assert (out / name).stat().st_size > 0, name
    result = load_result(out)
    assert result.q.shape == (300, 10) and result.tau.shape == (300, 6)
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "tracking_error_m",
        "max_abs_tau_Nm",
        "observer_error_Nm",
        "max_abs_momentum",
        "wall_time_s",
        "real_time_factor",
        "loop_s",
        "loop",
        "seed",
        "versions",
        "scenario",
    ):
        assert key in summary, key
    assert summary["scenario"]["observer"]["lambda_1"] == 0.01
    assert summary["loop"] == "fused" and 0 < summary["loop_s"] <= summary["wall_time_s"]
    assert not list(out.glob(".*tmp"))
    # a second run into the folder: the first one's figures do not stay beside its arrays
    (out / "notes.txt").write_text("mine")
    argv = ["run", str(SIMS / "paper.toml"), "--out", str(out), "--duration", "0.1", "--quiet"]
    assert main([*argv, "--format", "svg"]) == 0
    assert not list(out.glob("*.png")) and (out / "tracking.svg").is_file()
    assert main([*argv, "--no-plots"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "result.npz", "summary.json"]


def test_results_are_readable_by_others(tmp_path):
    import os
    import stat

    out = tmp_path / "r"
    assert (
        main(["run", str(SIMS / "paper.toml"), "--out", str(out), "--duration", "0.05", "--quiet"])
        == 0
    )
    umask = os.umask(0)
    os.umask(umask)
    for name in ("result.npz", "summary.json", "tracking.png"):
        mode = stat.S_IMODE((out / name).stat().st_mode)
        assert mode == 0o666 & ~umask, (name, oct(mode))


def test_cli_log_every(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["run", str(PAPER_TOML), "--out", str(out), "--duration", "0.05", "--no-plots"]
    assert main([*argv, "--log-every", "10", "--quiet"]) == 0
    with np.load(out / "result.npz") as data:
        assert len(data["t"]) == 5 and np.array_equal(data["t"], np.arange(0, 50, 10) * 1e-3)
    assert main([*argv, "--log-every", "0"]) == 2
    assert "control.log_every" in capsys.readouterr().err


def test_no_figures_beside_a_result_that_could_not_be_written(tmp_path, capsys):
    """The save fails (a folder where result.npz goes): the figures drawn meanwhile go too."""
    out = tmp_path / "out"
    (out / "result.npz").mkdir(parents=True)
    argv = ["run", str(PAPER_TOML), "--duration", "0.2", "--out", str(out)]
    assert main([*argv, "--quiet"]) == 2
    assert "cannot write" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["result.npz"]  # the folder in the way
