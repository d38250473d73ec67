"""The benchmark runs and reports consistent figures (no timing assertions)."""

from __future__ import annotations

from pathlib import Path

from dffsm.bench import format_report, run_benchmark

SIMS = Path(__file__).resolve().parent.parent / "sims"


def test_benchmark_reports_every_part():
    report = run_benchmark(str(SIMS / "paper.toml"), steps=60, repeat=1, scaling=False)
    parts = ("model", "controller", "observer", "plant")
    for part in parts:
        for loop in ("fast_us", "objects_us", "reference_us"):
            assert report[loop][part] >= 0, (loop, part)  # a difference of two timings
    total = sum(report["reference_us"][p] for p in parts)
    assert abs(report["step_reference_us"] - total) < 1e-9
    assert report["step_fast_us"] == report["fast_us"]["whole"]
    assert report["floor_us"] > 0 and report["real_time_factor"] > 0
    assert report["ratio_to_floor"] > 0
    text = format_report(report)
    assert "floor (bare Pinocchio calls)" in text and "speed-up over the reference" in text


def test_bench_command_writes_json(tmp_path):
    import json

    from dffsm.cli import main

    out = tmp_path / "bench.json"
    argv = [
        "bench",
        "--scenario",
        str(SIMS / "paper.toml"),
        "--steps",
        "40",
        "--repeat",
        "1",
        "--no-scaling",
        "--json",
        str(out),
    ]
    assert main(argv) == 0
    report = json.loads(out.read_text())
    assert report["step_fast_us"] > 0 and "scaling" not in report
