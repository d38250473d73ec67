"""Faults and long runs (issue 15): unwritable outputs, corrupt records, self-checks, log_every."""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from dffsm.cli import main
from dffsm.files import OutputError, make_folder, write_atomic
from dffsm.results import SCHEMA
from dffsm.scenario import ScenarioError, load_scenario
from dffsm.simulation import SimulationDiverged, runner, simulate
from dffsm.simulation.fused import chunked
from dffsm.simulation.monitor import SelfCheckFailed, arm_events, momentum_drift
from dffsm.studies.metrics import TIMING_COLUMNS
from dffsm.studies.sweep import load_sweep, load_table, run_sweep

ROOT = Path(__file__).resolve().parents[1]
PAPER_TOML = ROOT / "sims" / "paper.toml"
PAPER = load_scenario(PAPER_TOML)


def _full_disk(*args: Any, **kwargs: Any) -> None:
    raise OSError(errno.ENOSPC, "No space left on device")


def _files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*"))


# ---- output folders ----------------------------------------------------------------


def test_an_output_path_that_is_a_file_is_refused_with_the_path_and_the_cause(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("keep me")
    with pytest.raises(OutputError) as err:
        make_folder(blocker)
    assert err.value.path == str(blocker) and isinstance(err.value.cause, FileExistsError)
    assert str(err.value) == f"cannot use {blocker} as the output folder: File exists"
    assert blocker.read_text() == "keep me"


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


def test_a_read_only_folder_is_a_clean_error(tmp_path, monkeypatch):
    # as root a chmod does not stop a write: the refusal is what mkstemp would raise
    def refuse(*args: Any, **kwargs: Any) -> None:
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(OutputError, match=r"cannot write .*x\.txt: Permission denied"):
        write_atomic(tmp_path / "x.txt", lambda fh: fh.write("x"))
    assert _files(tmp_path) == []


def test_cli_run_export_and_sweep_to_unwritable_places_exit_2_with_one_line(
    tmp_path, monkeypatch, capsys
):
    blocker = tmp_path / "file"
    blocker.write_text("")
    # run: the output folder is a file
    assert main(["run", str(PAPER_TOML), "--out", str(blocker), "--duration", "0.01"]) == 2
    err = capsys.readouterr().err
    assert err == f"dffsm: error: cannot use {blocker} as the output folder: File exists\n"
    # export: the HTML's folder is a file
    res = tmp_path / "res"
    simulate(PAPER, duration=0.01).save(res)
    assert main(["export", str(res), "--html", str(blocker / "x.html")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"dffsm: error: cannot use {blocker} as the output folder: ")
    assert err.count("\n") == 1
    # sweep: the folder is a file, then the disk fills up as the table is written
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'[sweep]\nbase = "{PAPER_TOML}"\nsamples = 1\nduration = 0.01\n')
    argv = ["sweep", str(sweep), "--workers", "0", "--quiet"]
    assert main([*argv, "--out", str(blocker)]) == 2
    assert "as the output folder: File exists" in capsys.readouterr().err
    from dffsm.studies import table

    monkeypatch.setattr(table, "write_atomic", _failing_write_atomic)
    out = tmp_path / "sw"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == f"dffsm: error: cannot write {out / 'sweep.csv'}: No space left on device\n"
    assert not (out / "sweep.csv").exists()
    assert not [p for p in out.rglob("*.tmp")]


def _failing_write_atomic(path: Path, write: Any, binary: bool = False) -> None:
    def write_then_fill(fh: Any) -> None:
        write(fh)
        _full_disk()

    write_atomic(path, write_then_fill, binary)


# ---- sweep records -------------------------------------------------------------------


def test_a_truncated_record_is_redone_on_resume(tmp_path, capsys):
    path = tmp_path / "sweep.toml"
    path.write_text(
        f'[sweep]\nbase = "{PAPER_TOML}"\nsamples = 3\ncontrollers = ["ct-pd"]\nduration = 0.05\n'
        '[parameters.disturbance]\nscale = { dist = "uniform", low = 0.5, high = 2.0 }\n'
    )
    spec = load_sweep(path)
    out, fresh = tmp_path / "out", tmp_path / "fresh"
    run_sweep(spec, fresh, workers=0, quiet=True, plots=False)
    run_sweep(spec, out, workers=0, quiet=True, plots=False)
    victim = sorted((out / "runs").glob("*.json"))[1]
    text = victim.read_text()
    victim.write_text(text[: len(text) // 2])  # a disk that filled up, a copy cut short
    report = run_sweep(spec, out, workers=0, resume=True, plots=False)
    err = capsys.readouterr().err
    assert f"runs/{victim.name} is not a whole record of this sweep" in err
    assert report.complete and report.new == 1 and report.skipped == 2
    assert json.loads(victim.read_text())["run_id"] == victim.stem

    def rows(folder: Path) -> list[dict[str, Any]]:
        return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in load_table(folder)]

    assert rows(out) == rows(fresh)


# ---- self-checks -------------------------------------------------------------------


def test_momentum_drift_beyond_the_tolerance_stops_the_run_with_its_result():
    tol = 1e-17  # absurdly small: the 1e-14 round-off drift of the paper run breaks it
    with pytest.raises(SelfCheckFailed) as err:
        simulate(PAPER.with_control(momentum_tolerance=tol), duration=0.2)
    exc = err.value
    assert isinstance(exc, SimulationDiverged) and exc.quantity == "momentum"
    result = exc.result
    drift = np.abs(result.momentum - result.momentum[0]).max(axis=1)
    # cut at the first tick beyond the tolerance, and that tick is the one reported
    assert drift[-1] > tol and (drift[:-1] <= tol).all()
    assert exc.time == result.t[-1] and exc.value == drift[-1] and exc.limit == tol
    assert str(exc) == (
        f"self-check failed at t = {exc.time:.4f} s: momentum drifted by {exc.value:.3g} "
        f"[kg m/s | kg m^2/s] from its start, beyond control.momentum_tolerance = {tol:g}"
    )
    assert result.info["diverged"].startswith(f"at t = {exc.time:.4f} s: momentum drifted")
    # the default tolerance lets the paper run through
    assert np.abs(simulate(PAPER, duration=0.2).momentum).max() < 1e-12


def test_a_long_run_stops_at_the_end_of_the_chunk_that_drifted(monkeypatch):
    monkeypatch.setattr(runner, "chunk_ticks", lambda s, e: chunked.chunk_ticks(s, e, limit=40))
    with pytest.raises(SelfCheckFailed) as err:
        simulate(PAPER.with_control(momentum_tolerance=1e-17), duration=0.5)
    # it failed within the first chunks, and did not run the 500 ticks
    assert err.value.result.info["simulated_time"] < 0.5
    assert momentum_drift(np.zeros((2, 3)), np.zeros(3), 1e-3) is None
    row, value = momentum_drift(np.array([[0.0, 0, 0], [np.nan, 0, 0]]), np.zeros(3), 1.0)
    assert row == 1 and np.isnan(value)  # a NaN momentum fails the check too


def test_a_lost_positive_definite_m_star_stops_the_run_and_says_when(monkeypatch):
    build = runner.build

    def corrupted(scenario):
        robot, *rest = build(scenario)
        # after the controller is made: the kernels' crba of the nominal model sees it
        inertia = robot.model.inertias[robot.model.getJointId("a_joint3")]
        inertia.inertia = -50.0 * np.eye(3)
        robot.model.inertias[robot.model.getJointId("a_joint3")] = inertia
        return (robot, *rest)

    monkeypatch.setattr(runner, "build", corrupted)
    with pytest.raises(SimulationDiverged) as err:
        simulate(PAPER, duration=0.05)
    assert err.value.quantity == "M*" and err.value.time == 0.0
    assert "M* is not positive definite: smallest eigenvalue -" in str(err.value)
    assert "(must be > 0)" in str(err.value)


def test_invalid_check_settings_are_refused():
    for key, value in (("log_every", 0), ("log_every", 1.5), ("momentum_tolerance", 0.0),
                       ("singular_value_limit", -1.0)):  # fmt: skip
        with pytest.raises(ScenarioError, match=f"control.{key}"):
            simulate(PAPER.with_control(**{key: value}), duration=0.01)


def test_command_line_overrides_are_checked_by_every_command(capsys):
    """``--duration`` and ``--log-every`` go through with_control, which checks them."""
    from dffsm.cli import main

    for argv in (
        ["check", str(PAPER_TOML), "--duration", "-5"],
        ["check", str(PAPER_TOML), "--duration", "nan"],
    ):
        assert main(argv) == 2
        assert "control.duration" in capsys.readouterr().err


# ---- long runs: log_every and chunks -----------------------------------------------


def _noisy(scenario):
    return scenario.replace(
        plant=dataclasses.replace(scenario.plant, noise_q=1e-5, noise_v=1e-4, noise_x=1e-5)
    )


@pytest.mark.parametrize("loop", ["fused", "objects"])
def test_log_every_keeps_every_nth_tick_bit_for_bit(loop):
    full = simulate(PAPER, duration=0.1, loop=loop)
    every = simulate(PAPER.with_control(log_every=7), duration=0.1, loop=loop)
    for name in SCHEMA:
        assert np.array_equal(getattr(every, name), getattr(full, name)[::7]), name
    assert every.info["log_every"] == 7
    assert every.summary()["simulated_time_s"] == pytest.approx(0.1, abs=1e-12)


@pytest.mark.parametrize("log_every", [1, 3])
def test_a_run_in_chunks_is_the_run_in_one_bit_for_bit(monkeypatch, log_every):
    """Noise, disturbance, observer: a chunked run gives the one-chunk run's numbers."""
    scenario = _noisy(PAPER).with_control(log_every=log_every)
    one = simulate(scenario, duration=0.1)
    monkeypatch.setattr(runner, "chunk_ticks", lambda s, e: chunked.chunk_ticks(s, e, limit=20))
    seen = []
    real = chunked.FusedLoop.rewind

    def spy(self, ref, dist, tick0):
        seen.append(tick0)
        real(self, ref, dist, tick0)

    monkeypatch.setattr(chunked.FusedLoop, "rewind", spy)
    many = simulate(scenario, duration=0.1)
    chunk = 20 if log_every == 1 else 21  # a multiple of log_every
    assert seen == list(range(chunk, 100, chunk))
    for name in SCHEMA:
        assert np.array_equal(getattr(many, name), getattr(one, name)), name


def test_cli_log_every(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["run", str(PAPER_TOML), "--out", str(out), "--duration", "0.05", "--no-plots"]
    assert main([*argv, "--log-every", "10", "--quiet"]) == 0
    with np.load(out / "result.npz") as data:
        assert len(data["t"]) == 5 and np.array_equal(data["t"], np.arange(0, 50, 10) * 1e-3)
    assert main([*argv, "--log-every", "0"]) == 2
    assert "control.log_every" in capsys.readouterr().err


# ---- singularity and joint-limit notices -------------------------------------------


def test_singularity_notices_once_per_episode_with_the_smallest_singular_value():
    robot = runner.build(PAPER)[0]
    t = np.arange(0, 200) * 1e-3
    q = np.tile(pin.neutral(robot.model), (len(t), 1))
    # arm a straight (singular) from 50 to 120 ms, bent elsewhere; arm b always bent
    q[:, 5] = q[:, 8] = 0.8
    q[50:120, 5] = 0.0
    q[50:120, 6] = 0.0
    q[:, 4] = 0.3
    events = arm_events(robot, t, q, 1e-3)
    assert [(e["arm"], e["kind"], e["t_s"], e["until_s"]) for e in events] == [
        ("a_ee", "singularity", 0.05, 0.11)  # sampled every 10 ms
    ]
    assert events[0]["value"] < 1e-12 and events[0]["limit"] == 1e-3
    # a threshold above every singular value: one event per arm, not one per tick
    events = arm_events(robot, t, q, 100.0)
    assert [(e["arm"], e["t_s"], e["until_s"]) for e in events] == [
        ("a_ee", 0.0, 0.19),
        ("b_ee", 0.0, 0.19),
    ]
    fid = robot.frame_ids[1]
    jac = pin.computeFrameJacobian(robot.model, robot.model.createData(), q[0], fid,
                                   pin.LOCAL_WORLD_ALIGNED)[:2, 6:9]  # fmt: skip
    assert events[1]["value"] == pytest.approx(np.linalg.svd(jac, compute_uv=False).min())


def test_joint_limit_notices_and_the_cli_lines(tmp_path, capsys):
    robot = runner.build(PAPER)[0]
    i = robot.model.joints[robot.model.getJointId("b_joint2")].idx_q
    t = np.arange(10) * 0.5
    q = np.tile(pin.neutral(robot.model), (len(t), 1))
    q[:, i] = [0, 6.0, 6.3, 6.4, 6.0, 6.29, 0, 0, -6.3, 0]
    events = arm_events(robot, t, q, 0.0)
    assert [(e["t_s"], e["until_s"], e["value"], e["joint"]) for e in events] == [
        (1.0, 1.5, 6.4, "b_joint2"),
        (2.5, 2.5, 6.29, "b_joint2"),
        (4.0, 4.0, -6.3, "b_joint2"),
    ]
    assert events[0]["limit"] == robot.model.upperPositionLimit[i] and events[0]["arm"] == "b_ee"
    # the run's summary and console: one line an event
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        PAPER_TOML.read_text().replace("seed = 0\n", "seed = 0\nsingular_value_limit = 100.0\n")
    )
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out), "--duration", "0.05", "--no-plots"]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("notice:")]
    assert len(lines) == 2
    for line, arm in zip(lines, ("a_ee", "b_ee"), strict=True):
        assert line.startswith(
            f"notice: {arm} near a singularity, t = 0.000 s to 0.040 s: smallest singular value "
        )
        assert line.endswith(" m/rad (limit 100)")
    summary = json.loads((out / "summary.json").read_text())
    assert [(e["arm"], e["kind"]) for e in summary["events"]] == [
        ("a_ee", "singularity"),
        ("b_ee", "singularity"),
    ]
    assert simulate(PAPER, duration=0.05).info["events"] == []


@pytest.mark.slow
def test_a_ten_thousand_second_run_fits_in_a_gigabyte(tmp_path):
    """10^7 ticks of the paper run, every 100th logged: bounded by the chunk, not the run."""
    out = tmp_path / "long"
    argv = ["run", str(PAPER_TOML), "--duration", "10000", "--log-every", "100"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "dffsm.cli", *argv, "--no-plots", "--quiet", "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
    )
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    assert proc.returncode == 0
    assert usage.ru_maxrss * 1024 < 1e9  # ru_maxrss is in kB on Linux
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == 100_000 and summary["simulated_time_s"] == pytest.approx(1e4)
