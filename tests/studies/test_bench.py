"""The benchmark runs and reports consistent figures (no timing assertions)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dffsm.studies.bench import format_report, run_benchmark

SIMS = Path(__file__).resolve().parents[2] / "sims"


@pytest.mark.slow
def test_benchmark_reports_every_part():
    report = run_benchmark(str(SIMS / "paper.toml"), steps=60, repeat=1, scaling=False)
    parts = ("model", "controller", "observer", "plant")
    # the object loop's controller part is a difference of two timings (its step less
    # its model part), which noise on a loaded machine can take below zero: finite only
    for part in ("model", "controller_total", "observer", "plant"):
        assert report["objects_us"][part] > 0, part
    assert np.isfinite(report["objects_us"]["controller"])
    for part in ("model", "controller", "plant"):
        assert report["fast_us"][part] > 0, part
    o = report["objects_us"]
    assert o["controller"] == o["controller_total"] - o["model"]
    assert report["step_objects_us"] == sum(o[p] for p in parts)
    assert report["step_fast_us"] == report["fast_us"]["whole"]
    for key in ("floor_us", "ratio_to_floor", "speedup_vs_objects", "real_time_factor"):
        assert report[key] > 0, key
    json.dumps(report)  # JSON-ready, as --json writes it
    text = format_report(report)
    assert "floor (bare Pinocchio calls)" in text and "speed-up over the object loop" in text


@pytest.mark.slow
def test_bench_command_writes_json(tmp_path):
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
        "--plugin",
        str(SIMS.parent / "examples" / "task_pd_compiled.toml"),
    ]
    assert main(argv) == 0
    report = json.loads(out.read_text())
    assert report["step_fast_us"] > 0 and "scaling" not in report
    plugin = report["plugin"]
    assert plugin["plugin"] == "task_pd_compiled.py:TaskPDCompiled" and plugin["builtin"] == "ct-pd"
    assert plugin["plugin_us"] > 0 and plugin["ratio"] > 0


@pytest.mark.slow
def test_run_benchmark_prints_every_phase_and_the_ratio(capsys):
    """benchmarks/bench_run.py reads `dffsm run --timings` back: a changed row breaks it."""
    import importlib.util

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("bench_run", root / "benchmarks/bench_run.py")
    assert spec is not None and spec.loader is not None
    bench_run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench_run)
    scenario = str(root / "sims/paper.toml")
    assert bench_run.main(["--runs", "1", "--duration", "0.5", "--scenario", scenario]) == 0
    rows = {}
    for line in capsys.readouterr().out.splitlines()[2:]:
        rows[line[2:34].strip()] = line[34:].split()
    assert {"control loop (loop_s)", "waiting for the figures", "total / loop_s"} <= set(rows)
    with_figures, without = rows["total / loop_s"][0], rows["total / loop_s"][2]
    assert float(with_figures) > 1.0 and float(without) > 1.0
    assert len(rows["(figures, drawn in parallel)"]) == 2  # no column without figures
