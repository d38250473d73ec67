"""Fuzz the input side: mutated scenarios and broken robot files must give a DffsmError or work.

Not part of the test suite (a few minutes on one core). Run from the repository::

    python benchmarks/fuzz_inputs.py --seed 1 --scenarios 300 --robots 40

Each scenario mutation edits one to three values of ``sims/paper.toml`` (wrong
types, shapes, NaN, inf, huge, zero, negative, strings, deleted or unknown keys,
other path and disturbance types), validates it, caps the run at 0.05 s and
builds everything a run needs (robot, plant, controller, start); every tenth is
also simulated. Each robot variant breaks one thing of the expanded
``robots/dffsm.urdf.xacro`` (a number, an element, a name, the XML) and loads it.

Reported: how many worked, how many were refused with a ``DffsmError``, and every
other exception (a crash) with its type and where it was raised; also clean
errors that came with warnings or with text on file descriptor 2 (noise). The
exit status is 1 if anything crashed.
"""

from __future__ import annotations

import argparse
import collections
import copy
import math
import random
import sys
import tempfile
import traceback
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import dffsm
from dffsm._stderr import capture_stderr
from dffsm.model.description import read_description, robots_dir
from dffsm.scenario import scenario_from_dict
from dffsm.simulation import simulate
from dffsm.simulation.runner import build
from dffsm.toml_files import read_toml

ROOT = Path(__file__).resolve().parent.parent

HOSTILE: list[Any] = [
    float("nan"), float("inf"), -float("inf"), 1e300, -1e300, 1e308, 1e-300, 0, 0.0, -1, -1.0,
    1e9, 2**31, 2**63, -(2**63), 3, "x", "", "nan", "1e300", True, False, [], [0.0], [1e300],
    [float("nan")] * 6, [[1.0]], {}, {"a": 1}, {"*": 1e300}, {"*": 0.0}, [1.0] * 7, ["a", 1.0],
]  # fmt: skip

TABLES: list[dict[str, Any]] = [
    {"type": "minimum-jerk", "start": [0.1, 2.2], "goal": [0.2, 2.1], "duration": 2.0},
    {"type": "line", "start": [0.1, 2.2], "velocity": [0.01, 0.0]},
    {"type": "constant", "point": [0.1, 2.2]},
    {"type": "sinusoid", "center": [0.1, 2.2], "amplitude": [0.01, 0.01], "omega": [1.0, 1.0]},
]
XACRO_ARGS = ["a_lengths", "b_masses", "a_inertias", "base_mass", "base_izz", "a_mount_yaw"]
XACRO_VALUES: list[Any] = [
    "0.2 0.75 1e300", "0 0 0", "-1 1 1", "1e-300 1 1", "0.2 0.75", "1 2 3 4", "a b c", 0, -5.0,
    1e300, 1e7, "1e10", [0.2, 0.75, 0.75], [0.0, 0.0, 0.0], "", "nan",
]  # fmt: skip
DISTURBANCES: list[dict[str, Any]] = [
    {"type": "band-limited", "rms": [0.05], "cutoff": 1.0, "components": 8},
    {"type": "constant", "value": [0.01] * 6},
    {"type": "none"},
]


def _leaves(node: Any, path: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    yield path
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))


def _mutate(data: dict[str, Any], rng: random.Random) -> str:
    """Edit one place of ``data`` in place; a description of the edit."""
    places = [p for p in _leaves(data) if p]
    place = rng.choice(places)
    parent = data
    for key in place[:-1]:
        parent = parent[key]
    last = place[-1]
    roll = rng.random()
    if roll < 0.08 and isinstance(parent, dict):
        del parent[last]
        return f"del {place}"
    if roll < 0.12 and isinstance(parent, dict):
        parent["bogus_key"] = 1.0
        return f"unknown key beside {place}"
    if roll < 0.2 and isinstance(data.get("paths"), list) and len(data["paths"]) == 2:
        table = data["paths"][rng.randrange(2)] = copy.deepcopy(rng.choice(TABLES))
        return f"path {table['type']}" + _spoil(table, rng)
    if roll < 0.3:
        table = data["disturbance"] = copy.deepcopy(rng.choice(DISTURBANCES))
        return f"disturbance {table['type']}" + _spoil(table, rng)
    if roll < 0.38 and isinstance(data.get("robot"), dict):
        key, value = rng.choice(XACRO_ARGS), rng.choice(XACRO_VALUES)
        data["robot"]["xacro_args"] = {key: value}
        return f"xacro {key} = {value!r}"
    value = copy.deepcopy(rng.choice(HOSTILE))
    parent[last] = value
    return f"{place} = {value!r}"


def _spoil(table: dict[str, Any], rng: random.Random) -> str:
    """Most of the time, one hostile value in a fresh table too."""
    keys = [k for k in table if k != "type"]
    if not keys or rng.random() < 0.3:
        return ""
    key = rng.choice(keys)
    table[key] = copy.deepcopy(rng.choice(HOSTILE))
    return f" with {key} = {table[key]!r}"


class Tally:
    """Outcomes of one family of inputs."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.counts: collections.Counter[str] = collections.Counter()
        self.crashes: collections.Counter[str] = collections.Counter()
        self.examples: dict[str, str] = {}
        self.noise: collections.Counter[str] = collections.Counter()

    def run(self, what: str, fn: Callable[[], object]) -> None:
        with warnings.catch_warnings(record=True) as caught, capture_stderr() as printed:
            warnings.simplefilter("always")
            try:
                fn()
            except dffsm.DffsmError as exc:
                outcome = "clean"
                message = str(exc)
            except Exception as exc:  # the finding
                outcome = "crash"
                frame = traceback.extract_tb(exc.__traceback__)[-1]
                key = f"{type(exc).__name__} at {Path(frame.filename).name}:{frame.lineno}"
                self.crashes[key] += 1
                self.examples.setdefault(key, f"{what}: {exc}"[:300])
            else:
                outcome = "ok"
        self.counts[outcome] += 1
        if outcome == "clean":
            if "\n" in message:
                self.noise["multi-line message"] += 1
            for w in caught:
                key = f"{w.category.__name__}: {str(w.message)[:60]}"
                self.noise[key] += 1
                self.examples.setdefault(key, f"{what} -> {message}"[:300])
            if printed.text.strip():
                self.noise["text on fd 2"] += 1
                self.examples.setdefault("text on fd 2", f"{what}: {printed.text[:200]}")

    def report(self) -> None:
        total = sum(self.counts.values())
        print(f"{self.name}: {total} inputs, " + ", ".join(f"{self.counts[k]} {k}"
              for k in ("ok", "clean", "crash")))  # fmt: skip
        for key, count in self.crashes.most_common():
            print(f"  CRASH {count:4d}  {key}\n           e.g. {self.examples[key]}")
        for key, count in self.noise.most_common():
            print(f"  noise {count:4d}  {key}\n           e.g. {self.examples.get(key, '')}")


def fuzz_scenarios(rng: random.Random, count: int) -> Tally:
    tally = Tally("scenarios")
    base = read_toml(ROOT / "sims" / "paper.toml")
    source = str(ROOT / "sims" / "fuzz.toml")
    for i in range(count):
        data = copy.deepcopy(base)
        edits = [_mutate(data, rng) for _ in range(rng.randint(1, 3))]
        also_run = i % 10 == 0

        def attempt(data: dict[str, Any] = data, also_run: bool = also_run) -> None:
            scenario = scenario_from_dict(data, source).with_control(duration=0.05)
            if also_run:
                simulate(scenario)
            else:
                build(scenario)

        tally.run("; ".join(edits), attempt)
    return tally


def _robot_variants(text: str, rng: random.Random) -> Iterator[tuple[str, str]]:
    import re

    numbers = list(re.finditer(r'(xyz|rpy|value|i[xyz]{2})="([^"]*)"', text))
    bad_numbers = ["nan", "inf", "-inf", "1e300", "-1", "0", "heavy", "", "1 2", "0 0 0", "1e-300"]
    elements = ["inertial", "mass", "inertia", "axis", "origin", "parent", "child", "limit"]
    while True:
        kind = rng.random()
        if kind < 0.6:
            m = rng.choice(numbers)
            value = rng.choice(bad_numbers)
            yield f"{m.group(1)}={value!r} at {m.start()}", (
                text[: m.start(2)] + value + text[m.end(2) :]
            )
        elif kind < 0.8:
            tag = rng.choice(elements)
            hits = list(re.finditer(rf"<{tag}\b[^>]*/>", text))
            if hits:
                m = rng.choice(hits)
                yield f"drop <{tag}> at {m.start()}", text[: m.start()] + text[m.end() :]
        elif kind < 0.9:
            joint_type = rng.choice(["weird", "floating", "prismatic", "continuous", "fixed", ""])
            yield f"joint type {joint_type!r}", text.replace(
                'type="revolute"', f'type="{joint_type}"', 1
            )
        elif kind < 0.95:
            cut = rng.randrange(len(text))
            yield f"truncated at {cut}", text[:cut]
        else:
            yield "child renamed", text.replace('child link="a_link2"', 'child link="nowhere"', 1)


def fuzz_robots(rng: random.Random, count: int) -> Tally:
    tally = Tally("robots")
    text = read_description(robots_dir() / "dffsm.urdf.xacro")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "r.urdf"
        variants = _robot_variants(text, rng)
        for _ in range(count):
            what, variant = next(variants)
            path.write_text(variant)

            def attempt() -> None:
                robot = dffsm.load_robot(str(path))
                red = robot.reduced_dynamics(robot.neutral(), robot.neutral()[robot.nq - robot.n :])
                if not all(math.isfinite(x) for x in red.M.ravel()):
                    raise RuntimeError("loaded with a non-finite M")

            tally.run(what, attempt)
    return tally


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scenarios", type=int, default=300)
    parser.add_argument("--robots", type=int, default=40)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    tallies = [fuzz_scenarios(rng, args.scenarios), fuzz_robots(rng, args.robots)]
    for tally in tallies:
        tally.report()
    return 1 if any(t.crashes for t in tallies) else 0


if __name__ == "__main__":
    sys.exit(main())
