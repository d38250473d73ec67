"""Long runs: every n-th tick logged and runs in chunks give the one-chunk run's numbers bit for
bit; 10^7 ticks fit in a gigabyte."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dffsm.results import SCHEMA
from dffsm.scenario import load_scenario
from dffsm.simulation import runner, simulate
from dffsm.simulation.fused import chunked

ROOT = Path(__file__).resolve().parents[2]
PAPER_TOML = ROOT / "sims" / "paper.toml"
PAPER = load_scenario(PAPER_TOML)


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


#: The child runs the command and prints its own peak memory: ``VmHWM`` of the process
#: after ``exec``. A ``wait4`` usage would not do: Linux carries the spawning process's
#: peak (pytest's, a gigabyte after the other slow tests) across the exec into the child's.
_PEAK = """
import sys
from dffsm.cli import main
status = main(sys.argv[1:])
for line in open("/proc/self/status"):
    if line.startswith("VmHWM:"):
        print(int(line.split()[1]) * 1024)
sys.exit(status)
"""


@pytest.mark.slow
def test_a_ten_thousand_second_run_fits_in_a_gigabyte(tmp_path):
    """10^7 ticks of the paper run, every 100th logged: bounded by the chunk, not the run."""
    # compiled here first (cached on disk), so that the child's memory is the run's, not
    # LLVM's: on a cold cache (the slow tests alone, on a fresh clone) it was 1.2 GB
    simulate(PAPER, duration=0.01)
    out = tmp_path / "long"
    argv = ["run", str(PAPER_TOML), "--duration", "10000", "--log-every", "100"]
    proc = subprocess.run(
        [sys.executable, "-c", _PEAK, *argv, "--no-plots", "--quiet", "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    peak = int(proc.stdout.split()[-1])
    assert peak < 1e9, f"peak resident memory {peak / 1e6:.0f} MB"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == 100_000 and summary["simulated_time_s"] == pytest.approx(1e4)
