"""``dffsm sweep`` and ``dffsm sweep --replay``, as a user types them."""

from __future__ import annotations

from pathlib import Path


def test_sweep_and_replay_from_the_command_line(tmp_path):
    """`dffsm sweep` and `dffsm sweep --replay` through main(), as a user types them."""
    from dffsm.cli import main

    out = tmp_path / "cli"
    sweep_file = Path(__file__).resolve().parents[2] / "sims" / "sweep_paper.toml"
    argv = [
        "sweep",
        str(sweep_file),
        "--out",
        str(out),
        "--samples",
        "1",
        "--duration",
        "0.2",
        "--workers",
        "0",
        "--quiet",
    ]
    assert main(argv) == 0
    run_id = (out / "sweep.csv").read_text().splitlines()[1].split(",")[0]
    target = tmp_path / "replay.toml"
    assert main(argv[:4] + ["--replay", run_id, "--replay-to", str(target)]) == 0
    assert "[control]" in target.read_text()
    # the default target is in the sweep folder; an id that is not the sweep's makes nothing
    assert main(argv[:4] + ["--replay", run_id]) == 0
    assert (out / "replays" / f"{run_id}.toml").is_file()
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    assert main(argv[:4] + ["--replay", "../../x"]) == 2
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before
