"""Nothing lost when a part of a run fails: plug-in exceptions, interrupts, half folders, locks.

A plug-in that raises in ``step``, ``reset`` or its compiled step, and Ctrl-C in
a run, end it with one line naming what raised and when, and the result up to
the last whole tick. A result folder is read only when whole; one writer holds
an output folder at a time.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scenario_edits import scenario_with

import dffsm
from dffsm.cli import main
from dffsm.exceptions import DffsmWarning
from dffsm.files import LOCK_NAME, FolderBusyError, folder_lock
from dffsm.results import ResultError, load_result
from dffsm.simulation.monitor import INTERRUPTED, RAISED, RunStopped

ROOT = Path(__file__).resolve().parents[2]

FAILING = (
    "import numpy as np\nimport dffsm\n\n"
    "class Mine(dffsm.Controller):\n"
    "    def __init__(self, robot, reference, period, at):\n"
    "        self.robot, self.h, self.at = robot, period, at\n"
    "    def reset(self, measurement):\n        pass\n"
    "    def step(self, t, measurement):\n"
    "        measurement.x[:] = 99.0  # a plug-in that writes into what it is given\n"
    "        if t >= self.at:\n"
    "            raise ValueError(f'no torque at {t}')\n"
    "        return np.zeros(self.robot.n)\n"
)


def test_a_plugin_that_raises_in_step_ends_the_run_with_the_ticks_before(tmp_path):
    scenario = scenario_with(tmp_path, "mine.py:Mine", FAILING, {"at": 0.0105})
    with pytest.raises(RunStopped) as err:
        dffsm.simulate(scenario, duration=0.05)
    exc = err.value
    assert exc.quantity == RAISED and exc.time == pytest.approx(0.011)
    assert "Mine.step raised ValueError: no torque at 0.011" in str(exc)
    assert "mine.py:" in str(exc)  # the plug-in's own line
    result = exc.result
    assert len(result.t) == 11 and np.isfinite(result.q).all()
    # the measurement the plug-in scribbled on is not what was logged
    assert np.abs(result.x).max() < 5.0
    assert result.info["stopped"] == str(exc)


def test_a_plugin_that_raises_in_reset_says_so(tmp_path):
    source = FAILING.replace("    def reset(self, measurement):\n        pass\n",
                             "    def reset(self, measurement):\n        1 / 0\n")  # fmt: skip
    scenario = scenario_with(tmp_path, "mine.py:Mine", source, {"at": 1.0})
    with pytest.raises(RunStopped, match="Mine.reset raised ZeroDivisionError") as err:
        dffsm.simulate(scenario, duration=0.01)
    assert len(err.value.result.t) == 0


def test_the_cli_writes_the_partial_result_and_exits_2(tmp_path, capsys):
    (tmp_path / "mine.py").write_text(FAILING)
    text = (ROOT / "sims" / "paper.toml").read_text()
    text = text.replace('controller = "adsc-smdo"', 'controller = "mine.py:Mine"')
    path = tmp_path / "s.toml"
    path.write_text(text + "\n[controller_params]\nat = 0.02\n")
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-plots", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "Mine.step raised ValueError" in err and "Traceback" not in err
    assert len(load_result(out).t) == 20
    assert not (out / LOCK_NAME).exists()


class Interrupting(dffsm.Controller):
    """Stops at 5 ms: by SIGINT to its own process (as Ctrl-C), or by raising the exception."""

    def __init__(self, robot, by_signal):
        self.robot, self.by_signal = robot, by_signal

    def reset(self, measurement):
        pass

    def step(self, t, measurement):
        if t >= 0.005:
            if self.by_signal:
                os.kill(os.getpid(), signal.SIGINT)
            raise KeyboardInterrupt
        return np.zeros(self.robot.n)


def test_interrupt_keeps_the_result_so_far():
    scenario = dffsm.load_scenario(ROOT / "sims" / "paper.toml")
    robot = dffsm.load_robot("paper")
    with pytest.raises(RunStopped) as err:
        dffsm.simulate(scenario, controller=Interrupting(robot, True), duration=0.05)
    assert err.value.quantity == INTERRUPTED
    assert str(err.value).startswith("interrupted at t = 0.0050 s")
    assert len(err.value.result.t) == 5
    # the handler that told the signal apart is gone with the run
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_plugins_own_keyboard_interrupt_is_its_failure_not_an_interrupt(tmp_path, capsys):
    """Not a signal: named like any plug-in exception, in simulate and in dffsm run."""
    scenario = dffsm.load_scenario(ROOT / "sims" / "paper.toml")
    robot = dffsm.load_robot("paper")
    with pytest.raises(RunStopped) as err:
        dffsm.simulate(scenario, controller=Interrupting(robot, False), duration=0.05)
    assert err.value.quantity == RAISED
    assert "at t = 0.0050 s: Interrupting.step raised KeyboardInterrupt" in str(err.value)
    assert len(err.value.result.t) == 5
    source = FAILING.replace("raise ValueError(f'no torque at {t}')", "raise KeyboardInterrupt")
    (tmp_path / "mine.py").write_text(source)
    text = (ROOT / "sims" / "paper.toml").read_text()
    path = tmp_path / "s.toml"
    path.write_text(text.replace('controller = "adsc-smdo"', 'controller = "mine.py:Mine"')
                    + "\n[controller_params]\nat = 0.02\n")  # fmt: skip
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-plots", "--quiet"]) == 2
    err_text = capsys.readouterr().err
    assert "Mine.step raised KeyboardInterrupt (in step, mine.py:" in err_text
    assert "interrupted" not in err_text and "Traceback" not in err_text
    assert len(load_result(out).t) == 20


WRITES_REFERENCE = (
    "import dffsm\n\n"
    "class Mine(dffsm.Controller):\n"
    "    def __init__(self, robot, reference, period, scribble=0.0):\n"
    "        self.robot, self.reference, self.scribble = robot, reference, scribble\n"
    "    def reset(self, measurement):\n        pass\n"
    "    def step(self, t, measurement):\n"
    "        x_d, xd_d, _ = self.reference.evaluate(t)  # the path's table, shared\n"
    "        if self.scribble:\n"
    "            x_d[:] = 99.0\n"
    "        return -measurement.v[-self.robot.n:]\n"
)


@pytest.mark.parametrize(
    ("loop", "spec", "source"),
    [("fused", f"{ROOT / 'tests' / 'plugins' / 'scribbler.py'}:Scribbler", ""),
     ("objects", "mine.py:Mine", WRITES_REFERENCE)],
)  # fmt: skip
def test_a_step_that_writes_into_its_reference_does_not_change_the_log(tmp_path, loop, spec,
                                                                       source):  # fmt: skip
    """The logged x_des is the path's, whatever a step wrote into tick.x_d or the path's table."""
    clean = dffsm.simulate(scenario_with(tmp_path, spec, source), duration=0.02, loop=loop)
    scenario = scenario_with(tmp_path, spec, source, params={"scribble": 1.0})
    written = dffsm.simulate(scenario, duration=0.02, loop=loop)
    assert written.info["loop"].startswith(loop)
    assert np.abs(written.x_des).max() < 5.0
    np.testing.assert_array_equal(written.x_des, clean.x_des)
    np.testing.assert_array_equal(written.q, clean.q)  # what the step wrote went nowhere


# ---------------------------------------------------------------- whole folders
@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    out = tmp_path_factory.mktemp("saved")
    result = dffsm.simulate(dffsm.load_scenario(ROOT / "sims" / "paper.toml"), duration=0.02)
    result.save(out)
    return out


def test_a_truncated_or_empty_result_is_one_error(saved, tmp_path):
    data = (saved / "result.npz").read_bytes()
    for name, content in (("cut", data[: len(data) // 2]), ("empty", b""), ("text", b"hello")):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "result.npz").write_bytes(content)
        with pytest.raises(ResultError, match="is not a readable result"):
            load_result(folder)
        assert main(["plot", str(folder), "--out", str(tmp_path / "fig")]) == 2


@pytest.mark.parametrize("lie", [False, True])
def test_a_header_claiming_more_than_the_file_holds_is_refused_before_allocating(tmp_path, lie):
    """10^11 rows in a 128-byte member (and a zip that says the member is a terabyte)."""
    import io
    import zipfile

    from dffsm.results import SCHEMA

    with zipfile.ZipFile(tmp_path / "result.npz", "w", zipfile.ZIP_STORED) as archive:
        for name in SCHEMA:
            buf = io.BytesIO()
            if name == "t":
                header = {"descr": "<f8", "fortran_order": False, "shape": (10**11,)}
                np.lib.format.write_array_header_1_0(buf, header)
            else:
                np.lib.format.write_array(buf, np.zeros((1, 1)))
            archive.writestr(f"{name}.npy", buf.getvalue())
        if lie:
            archive.getinfo("t.npy").file_size = 10**12
    with pytest.raises(ResultError, match="t.npy claims 800000000000 bytes"):
        load_result(tmp_path)


def test_arrays_of_the_wrong_shape_or_info_are_refused(saved, tmp_path):
    with np.load(saved / "result.npz") as data:
        arrays = {k: data[k] for k in data.files}
    bad = dict(arrays, q=arrays["q"][:-1])
    np.savez(tmp_path / "result.npz", **bad)
    with pytest.raises(ResultError, match=r"q has shape \(19, \d+\), expected \(20, nq\)"):
        load_result(tmp_path)
    np.savez(tmp_path / "result.npz", **dict(arrays, info=np.array("[1, 2]")))
    with pytest.raises(ResultError, match="info is not a JSON object"):
        load_result(tmp_path)


def test_arrays_and_summary_of_two_saves_are_refused(saved, tmp_path):
    first = load_result(saved)
    first.save(tmp_path)
    summary = (tmp_path / "summary.json").read_text()
    first.save(tmp_path)  # a second save, as if the first one's summary survived a kill
    (tmp_path / "summary.json").write_text(summary)
    with pytest.raises(ResultError, match="two different saves"):
        load_result(tmp_path)


@pytest.mark.parametrize(
    ("rename", "when", "survivor", "with_summary"),
    [(1, "before", "old", False), (1, "after", "new", False), (2, "before", "new", False),
     (2, "after", "new", True)],
)  # fmt: skip
def test_a_save_stopped_at_any_rename_leaves_one_whole_result(
    saved, tmp_path, monkeypatch, rename, when, survivor, with_summary
):
    """Stopped just before or after either file takes its name: the folder holds one result."""
    import dffsm.files as files

    old = load_result(saved)
    old.save(tmp_path)
    new = dffsm.simulate(dffsm.load_scenario(ROOT / "sims" / "paper.toml"), duration=0.01)
    calls = []
    real = os.replace

    def stopping(src, dst):
        calls.append(dst)
        if len(calls) == rename and when == "before":
            raise KeyboardInterrupt  # as a kill would, with what was written so far
        real(src, dst)
        if len(calls) == rename and when == "after":
            raise KeyboardInterrupt

    monkeypatch.setattr(files.os, "replace", stopping)
    with pytest.raises(KeyboardInterrupt):
        new.save(tmp_path)
    monkeypatch.undo()
    assert (tmp_path / "summary.json").exists() == with_summary  # never the other save's
    found = load_result(tmp_path)
    expected = old if survivor == "old" else new
    np.testing.assert_array_equal(found.q, expected.q)
    assert found.info["save_id"] == expected.info["save_id"]
    assert not list(tmp_path.glob(".*.tmp"))


def test_a_run_removes_the_earlier_figures_before_it_writes(tmp_path, monkeypatch, capsys):
    """A run that fails while saving leaves no figure of the earlier run beside the folder."""
    from dffsm.files import OutputError

    for name in ("tracking.png", "torques.pdf", "notes.txt"):
        (tmp_path / name).write_text("an earlier run's")

    def failing(self, folder, summary=None):
        raise OutputError(Path(folder) / "result.npz", OSError(28, "No space left on device"))

    monkeypatch.setattr(dffsm.results.Result, "save", failing)
    argv = ["run", str(ROOT / "sims" / "paper.toml"), "--out", str(tmp_path), "--duration",
            "0.02", "--no-plots", "--quiet"]  # fmt: skip
    assert main(argv) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]  # the user's file stays


# ---------------------------------------------------------------- one writer
def test_a_second_writer_is_refused_with_the_holder(tmp_path):
    holder = subprocess.Popen(
        [sys.executable, "-c", "import time; time.sleep(60)"], stdout=subprocess.DEVNULL
    )
    try:
        import socket

        (tmp_path / LOCK_NAME).write_text(f"{holder.pid} {socket.gethostname()} dffsm sweep\n")
        with pytest.raises(FolderBusyError, match=f"process {holder.pid} .dffsm sweep.") as err:
            with folder_lock(tmp_path, "dffsm run"):
                pass
        assert err.value.pid == holder.pid
    finally:
        holder.kill()
        holder.wait()
    # the holder is gone: its lock is taken over, said so, and removed after
    with pytest.warns(DffsmWarning, match="took over process .* no longer runs"):
        with folder_lock(tmp_path, "dffsm run"):
            assert (tmp_path / LOCK_NAME).read_text().startswith(str(os.getpid()))
    assert not (tmp_path / LOCK_NAME).exists()


def test_compare_refuses_an_empty_controller_list(capsys):
    assert main(["compare", str(ROOT / "sims" / "paper.toml"), "--controllers", ",",
                 "--out", "/tmp/never"]) == 2  # fmt: skip
    assert "names no controller" in capsys.readouterr().err


def test_the_fused_loop_stops_whole_on_an_interrupt_between_ticks():
    """Ctrl-C between two kernel calls: the ticks before are whole, the objects in their state."""
    from dffsm.simulation import build
    from dffsm.simulation import fused as fastloop

    robot, plant, ctrl, reference, q0, v0 = build(dffsm.load_scenario(ROOT / "sims/paper.toml"))
    steps, h = 500, 1e-3
    plant.reset(q0, v0)
    plant.tabulate_disturbance(h, steps)
    loop = fastloop.fused_loop(plant, ctrl, reference, steps, h)

    def progress(tick: int) -> None:
        if tick >= 100:
            raise KeyboardInterrupt

    done, status = loop.run(progress)
    assert 100 <= done < steps and status == fastloop.RAISED
    assert loop.problem(status, done) == (INTERRUPTED, "the result up to then is kept")
    assert plant.t == pytest.approx(done * h)
    assert len(loop.columns(done)["q"]) == done


def test_a_log_too_sparse_for_the_run_or_its_transient_is_refused():
    paper = dffsm.load_scenario(ROOT / "sims" / "paper.toml")  # 60 s, transient 20 s
    with pytest.raises(dffsm.ScenarioError, match="keeps only the first of the run's 60000"):
        paper.with_control(log_every=60000)
    short = paper.with_control(duration=25.0, transient=24.5)  # ticks 0..24999; after: 24500
    with pytest.raises(dffsm.ScenarioError, match=r"logs no tick after the transient.*at most 500"):
        short.with_control(log_every=12000)  # logs ticks 0, 12000 and 24000
    assert short.with_control(log_every=500).control.log_every == 500  # 24500 is logged
