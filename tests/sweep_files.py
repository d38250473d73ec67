"""Sweep files for the tests of sweeps and tuning: a small mixed one, a fast one, a writer."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "sims" / "paper.toml"

SMALL = f"""
[sweep]
base = "{PAPER}"
samples = 3
seed = 7
controllers = ["adsc-smdo", "ct-pd"]
duration = 0.3
worst = 2

[parameters.plant.mass_scale]
"a_*" = {{ dist = "uniform", low = 0.8, high = 1.2, each = true }}

[parameters.plant.inertia_scale]
"*" = {{ dist = "normal", std = 0.05, relative = true, low = 0.5 }}

[parameters.disturbance]
scale = {{ dist = "uniform", low = 0.5, high = 2.0 }}

[parameters.adsc]
c_1 = {{ dist = "loguniform", low = 2.0, high = 10.0 }}

[parameters.initial]
"offsets.0.1" = {{ dist = "choice", values = [-0.05, -0.03] }}
"""


def write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


RUNS = 16
FAST = f"""
[sweep]
base = "{PAPER}"
samples = {RUNS}
controllers = ["ct-pd"]
duration = 2.0

[parameters.disturbance]
scale = {{ dist = "uniform", low = 0.5, high = 2.0 }}
"""
