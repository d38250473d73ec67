"""``dffsm compare``: the table of the controllers, kept going when one diverges."""

from __future__ import annotations

from pathlib import Path

from scenario_edits import base_dict

from dffsm.cli import main
from dffsm.studies.sweep import write_scenario

SIMS = Path(__file__).resolve().parents[2] / "sims"


def test_compare_writes_table(tmp_path):
    out = tmp_path / "cmp"
    assert (
        main(
            [
                "compare",
                str(SIMS / "paper.toml"),
                "--controllers",
                "adsc-smdo,ct-pd",
                "--out",
                str(out),
                "--duration",
                "0.2",
                "--quiet",
            ]
        )
        == 0
    )
    table = (out / "comparison.md").read_text()
    assert "adsc-smdo" in table and "ct-pd" in table
    assert (out / "comparison.csv").read_text().count("\n") >= 3
    assert (out / "errors.png").stat().st_size > 0


def test_compare_keeps_going_when_one_controller_diverges(tmp_path):
    data = base_dict()
    data["ct_pd"]["kp"] = 1e9
    path = write_scenario(data, tmp_path / "wild.toml")
    out = tmp_path / "cmp"
    argv = [
        "compare",
        str(path),
        "--controllers",
        "ct-pd,adsc",
        "--out",
        str(out),
        "--duration",
        "0.3",
        "--quiet",
    ]
    assert main(argv) == 0
    table = (out / "comparison.md").read_text()
    assert "ct-pd (diverged at t =" in table and "| adsc |" in table
    assert (out / "ct-pd" / "result.npz").exists()
