"""``dffsm check``: what it prints for the paper scenario."""

from __future__ import annotations

from pathlib import Path

from dffsm.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_check_the_paper_scenario(capsys):
    assert main(["check", str(ROOT / "sims/paper.toml"), "--duration", "20"]) == 0
    out = capsys.readouterr().out
    assert "start IK     from initial.joint_guess" in out and "no problems found" in out
    assert "root joint   planar (as given)" in out
    assert "min margin [m]" in out and "min sigma [m/rad]" in out and "offset [mm]" in out
