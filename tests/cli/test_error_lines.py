"""The command line's errors: one line and exit status 2, the detail behind ``--verbose``,
warnings kept back before a clean error."""

from __future__ import annotations

import errno
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

import dffsm
from dffsm.cli import main
from dffsm.files import write_atomic
from dffsm.model.description import read_description, robots_dir
from dffsm.scenario import load_scenario
from dffsm.simulation import simulate

ROOT = Path(__file__).resolve().parents[2]
SIMS = ROOT / "sims"
PAPER_TOML = SIMS / "paper.toml"
PAPER = load_scenario(PAPER_TOML)


@pytest.fixture(scope="module")
def paper_urdf() -> str:
    return read_description(robots_dir() / "dffsm.urdf.xacro")


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "dffsm.cli", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_cli_a_broken_robot_run_prints_one_line_and_exits_2(tmp_path, paper_urdf):
    (tmp_path / "bad.urdf").write_text(paper_urdf.replace('type="revolute"', 'type="weird"', 1))
    scenario = (ROOT / "sims" / "paper.toml").read_text()
    (tmp_path / "s.toml").write_text(scenario.replace('path = "paper"', 'path = "bad.urdf"', 1))
    args = ("run", "s.toml", "--out", "out", "--duration", "0.01", "--no-plots", "--quiet")
    quiet = _cli(*args, cwd=tmp_path)
    assert quiet.returncode == 2
    assert quiet.stderr.count("\n") == 1, quiet.stderr
    assert quiet.stderr.startswith("dffsm: error: Pinocchio could not build")
    assert "--verbose" in quiet.stderr
    loud = _cli("--verbose", *args, cwd=tmp_path)
    assert loud.returncode == 2
    assert "Traceback" in loud.stderr and "joint.cpp" in loud.stderr


def test_cli_warnings_before_a_clean_error_wait_behind_verbose(monkeypatch, capsys, recwarn):
    import warnings

    from dffsm import cli
    from dffsm.exceptions import DffsmWarning

    def failing(args):
        warnings.warn("overflow encountered in dot", RuntimeWarning, stacklevel=1)
        raise dffsm.DffsmError("what to fix\nwhat came before")

    monkeypatch.setattr(cli, "_list", failing)
    assert cli.main(["list"]) == 2
    assert capsys.readouterr().err == "dffsm: error: what to fix (dffsm --verbose shows more)\n"
    assert not [w for w in recwarn if "overflow" in str(w.message)]
    with pytest.warns(RuntimeWarning, match="overflow encountered in dot"):
        assert cli.main(["--verbose", "list"]) == 2
    err = capsys.readouterr().err
    assert "what came before" in err and "Traceback" in err

    def working(args):
        warnings.warn("kept on success", RuntimeWarning, stacklevel=1)
        return 0

    monkeypatch.setattr(cli, "_list", working)
    with pytest.warns(RuntimeWarning, match="kept on success"):
        assert cli.main(["list"]) == 0

    def own_warning(args):
        warnings.warn("joint a_joint1 past its limit", DffsmWarning, stacklevel=1)
        raise dffsm.DffsmError("what to fix")

    monkeypatch.setattr(cli, "_list", own_warning)
    capsys.readouterr()
    assert cli.main(["list"]) == 2  # dffsm's own one-line warnings are meant to be seen
    assert capsys.readouterr().err == (
        "dffsm: warning: joint a_joint1 past its limit\ndffsm: error: what to fix\n"
    )


def _full_disk(*args: Any, **kwargs: Any) -> None:
    raise OSError(errno.ENOSPC, "No space left on device")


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


def test_command_line_overrides_are_checked_by_every_command(capsys):
    """``--duration`` and ``--log-every`` go through with_control, which checks them."""
    from dffsm.cli import main

    for argv in (
        ["check", str(PAPER_TOML), "--duration", "-5"],
        ["check", str(PAPER_TOML), "--duration", "nan"],
    ):
        assert main(argv) == 2
        assert "control.duration" in capsys.readouterr().err


SWEEP_TOML = SIMS / "sweep_paper.toml"
#: A bad value of every numeric option, and the words its one-line error must hold.
BAD_NUMBERS = [
    (["info", "paper", "--samples", "0"], "samples=0"),
    (["info", "paper", "--samples", "100001"], "100 000"),
    (["info", "paper", "--seed", "-1"], "seed=-1"),
    (["check", str(PAPER_TOML), "--samples", "-1"], "samples=-1"),
    (["check", str(PAPER_TOML), "--samples", "99999999999"], "1 000 000"),
    (["run", str(PAPER_TOML), "--out", "{out}", "--seed", "-1"], "control.seed"),
    (["run", str(PAPER_TOML), "--out", "{out}", "--duration", "0.1", "--log-every", "500"],
     "of the run's 100 ticks"),
    (["compare", str(PAPER_TOML), "--out", "{out}", "--seed", "-1"], "control.seed"),
    (["compare", str(PAPER_TOML), "--out", "{out}", "--log-every", "0"], "control.log_every"),
    (["bench", "--scenario", str(PAPER_TOML), "--steps", "10000000000"], "steps="),
    (["bench", "--scenario", str(PAPER_TOML), "--repeat", "0"], "repeat=0"),
    (["sweep", str(SWEEP_TOML), "--out", "{out}", "--workers", "100000"], "cores"),
    (["sweep", str(SWEEP_TOML), "--out", "{out}", "--samples", "0"], "--samples"),
    (["sweep", str(SWEEP_TOML), "--out", "{out}", "--seed", "-1"], "--seed"),
    (["tune", str(PAPER_TOML), "--params", "c_1", "--budget", "5", "--out", "{out}/t.toml",
      "--span", "1e300"], "span"),
    (["tune", str(PAPER_TOML), "--params", "c_1", "--budget", "5", "--out", "{out}/t.toml",
      "--plants", "0"], "plants"),
    # before the folder is read (it does not exist here): the option is the first problem
    (["export", "{out}", "--html", "{out}.html", "--speed", "1e-12"], "speed=1e-12"),
    (["export", "{out}", "--html", "{out}.html", "--fps", "1000"], "fps=1000"),
    (["view", "{out}", "--speed", "1e-12"], "[0.001, 10000]"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("argv", "words"), BAD_NUMBERS, ids=[" ".join(a[:1] + a[-2:]) for a, _ in BAD_NUMBERS]
)
def test_every_numeric_option_is_bounded_before_any_work(argv, words, tmp_path, capsys):
    """A bad count, seed or size is one line and exit 2, before a run, a compile or a folder."""
    out = tmp_path / "out"
    argv = [a.replace("{out}", str(out)) for a in argv]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert words in captured.err, captured.err
    assert captured.err.count("\n") == 1, captured.err
    assert "running" not in captured.out
    assert not out.exists() or not any(out.iterdir())


def test_run_to_an_unusable_folder_fails_before_simulating(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    argv = ["run", str(SIMS / "paper.toml"), "--out", str(blocker / "out"), "--quiet"]
    assert main(argv) == 2
    assert "cannot use" in capsys.readouterr().err
