"""The paper scenario's tables, edited for a test: shared by the tests of several layers."""

from __future__ import annotations

from pathlib import Path

import tomllib

from dffsm.scenario import scenario_from_dict
from dffsm.toml_files import read_toml

ROOT = Path(__file__).resolve().parents[1]
SIMS = ROOT / "sims"
PAPER_TOML = SIMS / "paper.toml"


def paper_tables(**changes):
    """sims/paper.toml's tables, with ``{"table.key": value}`` changes."""
    data = read_toml(ROOT / "sims/paper.toml")
    for key, value in changes.items():
        table, _, name = key.partition(".")
        data[table][name] = value
    return data


def paper_with(**initial):
    """The paper scenario with these ``[initial]`` keys."""
    data = tomllib.loads(PAPER_TOML.read_text())
    data["initial"].update(initial)
    return scenario_from_dict(data, str(PAPER_TOML))


def base_dict():
    """sims/paper.toml's tables."""
    return read_toml(SIMS / "paper.toml")


def scenario_with(tmp_path, controller, source="", params=None, **tables):
    """The paper scenario run by ``controller``, its plug-in file ``mine.py`` in ``tmp_path``."""
    if source:
        (tmp_path / "mine.py").write_text(source)
    data = read_toml(SIMS / "paper.toml")
    data["control"]["controller"] = controller
    if params is not None:
        data["controller_params"] = params
    data.update(tables)
    return scenario_from_dict(data, str(tmp_path / "s.toml"))


def paper_pose():
    """The paper scenario as a pose task: arm a holds its start yaw, arm b turns by 0.27 rad."""
    data = base_dict()
    data["robot"]["task"] = "pose"
    data["paths"][0]["orientation"] = {"type": "fixed", "yaw": 2.5}
    data["paths"][1]["orientation"] = {"type": "waypoints", "yaw": [0.53, 0.8], "times": [0.1, 6.0]}
    return scenario_from_dict(data, str(PAPER_TOML))
