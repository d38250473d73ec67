"""Fuzz the failure side: misbehaving plug-ins, two writers, kills during a save, corrupt folders.

CI runs it on a small fixed budget (``make fuzz``); from the repository::

    python benchmarks/fuzz_failures.py --seed 0 --cases 16

Four families of ``--cases`` cases each, drawn from the seed. A family's first
cases take each of its kinds once, so a budget of at least the number of kinds
covers them all (the kinds are listed in ``--help``'s epilog):

* **plugins**: a plug-in controller (NumPy, or the compiled form) that raises
  in ``__init__``, ``reset`` or ``step``, returns a string, None, a wrong shape,
  NaN or 1e300, exits (``SystemExit``, ``os._exit``), segfaults, interrupts, or
  writes into its measurement; run by ``dffsm run`` and, every third case, by
  ``dffsm sweep`` (in this process or a worker).
* **writers**: two of ``run``, ``compare`` and ``sweep`` started together on
  one ``--out``.
* **kills**: ``dffsm run`` (figures on) into a folder that holds an earlier
  result and its figures, killed with SIGKILL just before or just after its
  k-th file replacement or removal (every phase of a save), or at a random time;
  then a run into the same folder (a dead run's lock is taken over).
* **corrupt**: a result folder or a sweep folder broken one way (cut, flipped
  bytes, arrays of other shapes or types, a header claiming 10^11 rows, an
  info whose end effectors or joint names do not fit the arrays, a
  malformed or non-UTF-8 summary, a missing file), read by ``load_result``,
  ``dffsm plot``, ``dffsm export`` and ``dffsm sweep --resume``.

A finding is a traceback, a hang (``--timeout``), an exit status 2 without a
``dffsm: error:`` line, or a half folder: a result folder that a reader
refuses after a run or a kill, figures of the earlier run beside the new
result, a logged measurement that a plug-in changed, or a ``sweep.csv`` whose
rows are not those of one sweep. The exit status is 1 if there is any.
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures as cf
import csv
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "sims" / "paper.toml"

# -- running commands ----------------------------------------------------------------------


@dataclass
class Outcome:
    """What one command did."""

    argv: list[str]
    rc: int | None  # None: it hung and was killed
    out: str = ""
    err: str = ""


def dffsm(argv: list[str], cwd: Path, timeout: float, env: dict[str, str] | None = None) -> Outcome:
    """``python -m dffsm.cli ARGV`` in ``cwd``; a hang is killed and reported with rc None."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "dffsm.cli", *argv],
        cwd=cwd,
        env={**os.environ, **(env or {})},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        errors="replace",
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=timeout)
        return Outcome(argv, proc.returncode, out, err)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        return Outcome(argv, None, out, err)


def command_problems(o: Outcome) -> list[str]:
    """The findings any command can have: a hang, a traceback, a status 2 without its line."""
    found = []
    if o.rc is None:
        found.append("hang")
    if "Traceback (most recent call last)" in o.err:
        last = [line for line in o.err.splitlines() if line.strip()][-1:]
        found.append(f"traceback ({last[0][:120] if last else ''})")
    if o.rc == 2 and "dffsm: error:" not in o.err:
        found.append("exit 2 without a 'dffsm: error:' line")
    return found


def folder_problems(folder: Path) -> list[str]:
    """A result folder is absent, or whole: ``load_result`` reads it."""
    from dffsm.results import ResultError, load_result

    if not (folder / "result.npz").exists() and not (folder / "summary.json").exists():
        return []
    if not (folder / "result.npz").exists():
        return ["half folder: summary.json without result.npz"]
    try:
        load_result(folder)
    except ResultError as exc:
        return [f"half folder: {str(exc)[:160]}"]
    return []


class Tally:
    """Outcomes of one family: cases per kind, and the findings with an example each."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.cases: collections.Counter[str] = collections.Counter()
        self.findings: collections.Counter[str] = collections.Counter()
        self.examples: dict[str, str] = {}
        self.seconds = 0.0
        self.note = ""

    #: Print every case's outcome as it comes (``--show``).
    show = False

    def add(self, kind: str, problems: list[str], example: str) -> None:
        if self.show:
            print(f"  [{self.name}] {kind}: {'; '.join(problems) or 'ok'} <- {example[:300]}")
        self.cases[kind] += 1
        for problem in problems:
            key = f"{kind}: {problem}"
            self.findings[key] += 1
            self.examples.setdefault(key, example[:400])

    def report(self) -> None:
        total = sum(self.cases.values())
        found = sum(self.findings.values())
        note = f"; {self.note}" if self.note else ""
        print(f"{self.name}: {total} cases of {len(self.cases)} kinds, {found} findings "
              f"({self.seconds:.0f} s{note})")  # fmt: skip
        for key, count in self.findings.most_common():
            print(f"  FINDING {count:3d}  {key}\n              e.g. {self.examples[key]}")


def schedule(kinds: list[str], count: int, rng: random.Random) -> list[str]:
    """Each kind once (in a seeded order), then seeded draws."""
    first = rng.sample(kinds, len(kinds))
    return (first + [rng.choice(kinds) for _ in range(max(0, count - len(kinds)))])[:count]


def scenario_text(controller: str, extra: str = "") -> str:
    text = PAPER.read_text()
    return text.replace('controller = "adsc-smdo"', f'controller = "{controller}"') + extra


# -- plug-ins --------------------------------------------------------------------------------

PLUGIN = '''
import ctypes, os, sys
import numpy as np
import dffsm

class Mine(dffsm.Controller):
    def __init__(self, robot, reference, period, mode=0.0):
        self.robot, self.mode = robot, int(mode)
        if self.mode == 1:
            raise RuntimeError("no controller today")
    def reset(self, measurement):
        if self.mode == 2:
            raise ValueError("cannot reset")
    def step(self, t, m):
        mode, n = self.mode, self.robot.n
        if mode == 12:
            m.x[:] = 99.0
            m.q[:] = 0.0
        if t < 0.01 or mode in (0, 12):
            return np.zeros(n)
        if mode == 3: raise ZeroDivisionError("step failed")
        if mode == 4: return "torques"
        if mode == 5: return None
        if mode == 6: return np.zeros(n + 1)
        if mode == 7: return np.full(n, np.nan)
        if mode == 8: return np.full(n, 1e300)
        if mode == 9: raise SystemExit(0)
        if mode == 10: raise KeyboardInterrupt
        if mode == 11: os._exit(3)
        if mode == 13: ctypes.string_at(0)
        return np.zeros(n)
'''
PLUGIN_MODES = {
    "raises in __init__": 1, "raises in reset": 2, "raises in step": 3, "returns a string": 4,
    "returns None": 5, "returns a wrong shape": 6, "returns NaN": 7, "returns 1e300": 8,
    "SystemExit(0) in step": 9, "KeyboardInterrupt in step": 10, "os._exit(3) in step": 11,
    "writes into its measurement": 12, "segfaults in step": 13,
}  # fmt: skip
#: Kinds that end the process itself: it cannot answer, only leave no half folder.
PROCESS_ENDING = {"os._exit(3) in step", "segfaults in step"}

COMPILED = '''
from typing import Any, NamedTuple
import numpy as np
from numba import njit
from dffsm.control.compiled import CompiledController, CompiledForm

class Gains(NamedTuple):
    mode: float

@njit(cache=True)
def bad_step(tick, gains, tables, state, work, tau):
    for i in range(tau.size):
        tau[i] = 0.0
    if tick.t > 0.01:
        if gains.mode == 1.0:
            return -5
        if gains.mode == 2.0:
            raise ValueError("compiled step failed")
    return 0

class Bad(CompiledController):
    def __init__(self, robot, reference, period, mode=0.0):
        super().__init__(robot, reference, period)
        self.mode = float(mode)
    def compiled(self):
        return CompiledForm(step=bad_step, gains=Gains(self.mode))
'''
COMPILED_MODES = {"compiled step returns -5": 1.0, "compiled step raises": 2.0}


def _plugin_case(kind: str, index: int, where: Path, timeout: float) -> tuple[list[str], str]:
    folder = where / f"p{index}"
    folder.mkdir()
    if kind in COMPILED_MODES:
        (folder / "bad.py").write_text(COMPILED)
        spec, mode = "bad.py:Bad", COMPILED_MODES[kind]
    else:
        (folder / "mine.py").write_text(PLUGIN)
        spec, mode = "mine.py:Mine", PLUGIN_MODES[kind]
    params = f"\n[controller_params]\nmode = {mode!r}\n"
    (folder / "s.toml").write_text(scenario_text(spec, params))
    if index % 3 == 2:
        return _plugin_sweep(folder, spec, mode, index, timeout)
    o = dffsm(["run", "s.toml", "--out", "out", "--duration", "0.05", "--no-plots", "--quiet"],
              folder, timeout)  # fmt: skip
    problems = command_problems(o) + folder_problems(folder / "out")
    if kind not in PROCESS_ENDING and o.rc not in (0, 2):
        problems.append(f"exit status {o.rc}")
    if kind not in PROCESS_ENDING and kind != "writes into its measurement" and o.rc == 0:
        problems.append("a failing plug-in's run exited 0")
    if kind == "writes into its measurement" and (folder / "out" / "result.npz").exists():
        from dffsm.results import load_result

        result = load_result(folder / "out")
        if (result.x == 99.0).any() or not result.q[:, 3:].any():
            problems.append("the plug-in's writes reached the log")
    return problems, f"{o.argv} -> {o.rc}: {o.err.strip()[-300:]}"


def _plugin_sweep(
    folder: Path, spec: str, mode: float, index: int, timeout: float
) -> tuple[list[str], str]:
    """The same plug-in in a sweep: its failure is one run's record, the other run completes."""
    workers = str((index // 3) % 2)
    (folder / "sweep.toml").write_text(
        f'[sweep]\nbase = "s.toml"\ncontrollers = ["{spec}"]\nduration = 0.05\n\n'
        f"[parameters.controller_params]\nmode = {{ dist = \"grid\", values = [0.0, {mode}] }}\n"
    )
    argv = ["sweep", "sweep.toml", "--out", "sw", "--workers", workers, "--quiet"]
    o = dffsm(argv, folder, timeout)
    problems = command_problems(o)
    rows = _rows(folder / "sw" / "sweep.csv")
    if o.rc not in (0, 1):
        problems.append(f"sweep exit status {o.rc}")
    elif len(rows) != 2 or rows[0].get("status") != "ok":
        problems.append(f"sweep recorded {[(r.get('sample'), r.get('status')) for r in rows]}")
    again = dffsm([*argv, "--resume"], folder, timeout)
    problems += [f"--resume: {p}" for p in command_problems(again)]
    if again.rc not in (0, 1):
        problems.append(f"--resume exit status {again.rc}")
    return problems, f"{o.argv} -> {o.rc}: {o.err.strip()[-300:]}"


def _rows(path: Path) -> list[dict[str, str]]:
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            return sorted(csv.DictReader(fh), key=lambda r: int(r.get("sample") or 0))
    except (OSError, ValueError):
        return []


def fuzz_plugins(rng: random.Random, count: int, where: Path, timeout: float) -> Tally:
    tally = Tally("plugins")
    kinds = schedule([*PLUGIN_MODES, *COMPILED_MODES], count, rng)
    with cf.ThreadPoolExecutor(2) as pool:
        futures = {pool.submit(_plugin_case, k, i, where, timeout): k for i, k in enumerate(kinds)}
        for future in cf.as_completed(futures):
            tally.add(futures[future], *future.result())
    return tally


# -- two writers -------------------------------------------------------------------------------

SWEEP = '''[sweep]
base = "{base}"
samples = {samples}
seed = {seed}
controllers = ["ct-pd"]
duration = 0.5

[parameters.plant.mass_scale]
"*" = {{ dist = "uniform", low = 0.9, high = 1.1 }}
'''


def _writer_argv(command: str, seed: int, folder: Path) -> list[str]:
    if command == "run":
        return ["run", str(PAPER), "--out", "out", "--duration", "20", "--seed", str(seed),
                "--no-plots", "--quiet"]  # fmt: skip
    if command == "compare":
        return ["compare", str(PAPER), "--controllers", "ct-pd", "--out", "out", "--duration",
                "20", "--seed", str(seed), "--quiet"]  # fmt: skip
    path = folder / f"sweep{seed}.toml"
    path.write_text(SWEEP.format(base=PAPER, samples=2 + seed % 2, seed=seed))
    return ["sweep", path.name, "--out", "out", "--workers", "1", "--quiet"]


def _writers_case(pair: str, index: int, where: Path, timeout: float,
                  stagger: float) -> tuple[list[str], str]:  # fmt: skip
    folder = where / f"w{index}"
    folder.mkdir()
    first, second = pair.split("+")
    argvs = [_writer_argv(first, 2 * index, folder), _writer_argv(second, 2 * index + 1, folder)]
    with cf.ThreadPoolExecutor(2) as pool:
        one = pool.submit(dffsm, argvs[0], folder, timeout)
        time.sleep(stagger)
        two = pool.submit(dffsm, argvs[1], folder, timeout)
        outcomes = [one.result(), two.result()]
    problems = [p for o in outcomes for p in command_problems(o)]
    for o in outcomes:
        if o.rc not in (0, 2):
            problems.append(f"{o.argv[0]} exit status {o.rc}")
        elif o.rc == 2 and "is being written by process" not in o.err and "sweep" not in o.err:
            problems.append(f"{o.argv[0]} refused for another reason: {o.err.strip()[-160:]}")
    out = folder / "out"
    if "run" in (first, second) or "compare" in (first, second):
        problems += folder_problems(out)
    rows = _rows(out / "sweep.csv")
    if rows and len(rows) not in (2, 3):
        problems.append(f"sweep.csv holds {len(rows)} rows: two sweeps' runs")
    detail = " | ".join(f"{o.argv[0]} -> {o.rc}: {o.err.strip()[-120:]}" for o in outcomes)
    return problems, detail


def fuzz_writers(rng: random.Random, count: int, where: Path, timeout: float) -> Tally:
    tally = Tally("writers")
    pairs = ["run+run", "run+compare", "compare+run", "sweep+sweep", "sweep+run", "run+sweep"]
    for i, pair in enumerate(schedule(pairs, count, rng)):
        tally.add(pair, *_writers_case(pair, i, where, timeout, rng.uniform(0.0, 1.5)))
    return tally


# -- kills during a save -----------------------------------------------------------------------

#: Run as ``python -c KILLER ARGV``: dffsm's CLI, killed (SIGKILL) by itself just before or
#: just after its FUZZ_KILL_AT-th file replacement or removal; FUZZ_KILL_AT=0 counts them.
KILLER = """
import os, signal, sys
at, when = int(os.environ["FUZZ_KILL_AT"]), os.environ["FUZZ_KILL_WHEN"]
main_pid, count = os.getpid(), [0]

def hooked(real):
    def call(*args, **kwargs):
        mine = os.getpid() == main_pid
        if mine:
            count[0] += 1
        if mine and count[0] == at and when == "before":
            os.kill(main_pid, signal.SIGKILL)
        try:
            return real(*args, **kwargs)
        finally:  # after, even when it raised (a removal of a missing file)
            if mine and count[0] == at and when == "after":
                os.kill(main_pid, signal.SIGKILL)
    return call

os.replace, os.unlink, os.rename = hooked(os.replace), hooked(os.unlink), hooked(os.rename)
from dffsm.cli import main
status = main(sys.argv[1:])
if at == 0:
    print(f"fuzz-file-operations {count[0]}", file=sys.stderr)
sys.exit(status)
"""


def _killed_run(folder: Path, at: int, when: str, timeout: float) -> Outcome:
    argv = ["run", str(PAPER), "--out", "out", "--duration", "0.5", "--seed", "1", "--quiet"]
    env = {**os.environ, "FUZZ_KILL_AT": str(at), "FUZZ_KILL_WHEN": when}
    try:
        proc = subprocess.run([sys.executable, "-c", KILLER, *argv], cwd=folder, env=env,
                              capture_output=True, text=True, timeout=timeout)  # fmt: skip
    except subprocess.TimeoutExpired as exc:
        return Outcome(argv, None, str(exc.stdout or ""), str(exc.stderr or ""))
    return Outcome(argv, proc.returncode, proc.stdout, proc.stderr)


def _kill_case(kind: str, at: int, index: int, earlier: Path, where: Path,
               timeout: float, delay: float) -> tuple[list[str], str]:  # fmt: skip
    from dffsm.results import ResultError, load_result

    folder = where / f"k{index}"
    shutil.copytree(earlier, folder / "out")
    old_id = load_result(folder / "out").info["save_id"]
    start = time.time()
    if kind == "at a random time":
        proc = subprocess.Popen(
            [sys.executable, "-m", "dffsm.cli", "run", str(PAPER), "--out", "out", "--duration",
             "0.5", "--seed", "1", "--quiet"], cwd=folder, stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE, text=True)  # fmt: skip
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.communicate()
        o = Outcome([f"run (killed at {delay:.2f} s)"], proc.returncode)
    else:
        o = _killed_run(folder, at, kind.split()[0], timeout)
    problems = [p for p in command_problems(o) if not p.startswith("exit 2")]
    problems += folder_problems(folder / "out")
    if not problems and (folder / "out" / "result.npz").exists():
        try:
            now = load_result(folder / "out").info["save_id"]
        except ResultError:
            now = None
        figures = [p for p in (folder / "out").iterdir() if p.suffix in (".png", ".pdf", ".svg")]
        old = [p.name for p in figures if p.stat().st_mtime < start]
        if old and now != old_id:
            problems.append(f"half folder: the earlier run's {old[0]} beside the new result")
    after = dffsm(["run", str(PAPER), "--out", "out", "--duration", "0.02", "--no-plots",
                   "--quiet"], folder, timeout)  # fmt: skip
    problems += [f"the next run: {p}" for p in command_problems(after)]
    if after.rc != 0:
        problems.append(f"the next run into the folder exited {after.rc}: {after.err[-160:]}")
    return problems, f"{kind} #{at}: {o.rc}: {o.err.strip()[-200:]}"


def fuzz_kills(rng: random.Random, count: int, where: Path, timeout: float) -> Tally:
    tally = Tally("kills")
    earlier = where / "earlier"
    made = dffsm(["run", str(PAPER), "--out", str(earlier), "--duration", "0.3", "--quiet"],
                 where, timeout)  # fmt: skip
    if made.rc != 0:
        tally.add("setup", [f"the earlier run failed: {made.err[-200:]}"], str(made.argv))
        return tally
    census = _killed_run(where, 0, "never", timeout)
    ops = [int(w.split()[1]) for w in census.err.splitlines() if w.startswith("fuzz-file-op")]
    total = ops[0] if ops and census.rc == 0 else 0
    if not total:
        tally.add("setup", [f"counting the file operations failed: {census.err[-200:]}"], "")
        return tally
    # every operation before and after, in a seeded order; then random times
    phases = [(w, k) for k in range(1, total + 1) for w in ("before", "after")]
    rng.shuffle(phases)
    cases = [(f"{w} file operation k", k) for w, k in phases[: max(1, count - count // 4)]]
    cases += [("at a random time", 0)] * (count - len(cases))
    for i, (kind, at) in enumerate(cases[:count]):
        delay = rng.uniform(0.3, 3.5)
        tally.add(kind, *_kill_case(kind, at, i, earlier, where, timeout, delay))
    tally.note = f"a run makes {total} file replacements and removals"
    return tally


# -- corrupt folders -----------------------------------------------------------------------


def _npz_with(src: Path, dst: Path, change: Callable[[dict[str, object]], None]) -> None:
    import numpy as np

    with np.load(src) as data:
        arrays: dict[str, object] = {k: data[k] for k in data.files}
    change(arrays)
    with dst.open("wb") as fh:
        np.savez(fh, **arrays)  # type: ignore[arg-type]


def _huge_header(src: Path, dst: Path) -> None:
    """An npz whose ``t`` claims 10^11 rows and holds a few bytes."""
    import numpy as np

    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "t.npy":
                header = {"descr": "<f8", "fortran_order": False, "shape": (10**11,)}
                buf = __import__("io").BytesIO()
                np.lib.format.write_array_header_1_0(buf, header)
                data = buf.getvalue() + b"\0" * 64
            zout.writestr(item, data)


def _corrupt_result(kind: str, good: Path, folder: Path, rng: random.Random) -> None:
    import numpy as np

    shutil.copytree(good, folder)
    npz, summary = folder / "result.npz", folder / "summary.json"
    data = npz.read_bytes()
    if kind == "cut result.npz":
        npz.write_bytes(data[: rng.randrange(len(data))])
    elif kind == "empty result.npz":
        npz.write_bytes(b"")
    elif kind == "flipped bytes":
        raw = bytearray(data)
        for _ in range(rng.randint(1, 20)):
            raw[rng.randrange(len(raw))] ^= 1 << rng.randrange(8)
        npz.write_bytes(bytes(raw))
    elif kind == "no result.npz":
        npz.unlink()
    elif kind == "no summary.json":
        summary.unlink()
    elif kind == "non-UTF-8 summary":
        summary.write_bytes(b"\xff\xfe{\x00\x80")
    elif kind == "summary is a list":
        summary.write_text("[1, 2, 3]")
    elif kind == "summary of another save":
        text = json.loads(summary.read_text())
        summary.write_text(json.dumps({**text, "save_id": "0" * 32}))
    elif kind == "an array missing":
        _npz_with(npz, npz, lambda a: a.pop("q"))
    elif kind == "rows of another length":
        _npz_with(npz, npz, lambda a: a.update(v=a["v"][:-3]))  # type: ignore[index]
    elif kind == "t is 2-D":
        _npz_with(npz, npz, lambda a: a.update(t=np.zeros((3, 3))))
    elif kind == "integer arrays":
        _npz_with(npz, npz, lambda a: a.update(tau=np.zeros_like(a["tau"], dtype=np.int64)))
    elif kind == "object arrays":
        _npz_with(npz, npz, lambda a: a.update(x=np.array([{"a": 1}], dtype=object)))
    elif kind == "info not JSON":
        _npz_with(npz, npz, lambda a: a.update(info=np.array("{not json")))
    elif kind == "info a list":
        _npz_with(npz, npz, lambda a: a.update(info=np.array("[1]")))
    elif kind in INFO_CHANGES:  # an info key the figures read, of another type or length
        def edit(a: dict[str, object]) -> None:
            info = {**json.loads(str(a["info"])), **INFO_CHANGES[kind]}
            a["info"] = np.array(json.dumps(info))

        _npz_with(npz, npz, edit)
    elif kind == "a header of 10^11 rows":
        _huge_header(good / "result.npz", npz)
    elif kind == "a folder named result.npz":
        npz.unlink()
        npz.mkdir()


RESULT_KINDS = [
    "cut result.npz", "empty result.npz", "flipped bytes", "no result.npz", "no summary.json",
    "non-UTF-8 summary", "summary is a list", "summary of another save", "an array missing",
    "rows of another length", "t is 2-D", "integer arrays", "object arrays", "info not JSON",
    "info a list", "a header of 10^11 rows", "a folder named result.npz",
    "info: end_effectors a number", "info: one end effector of two", "info: joint_names a number",
]  # fmt: skip
#: The corrupt kinds that change one key of a result's info.
INFO_CHANGES: dict[str, dict[str, object]] = {
    "info: end_effectors a number": {"end_effectors": 5},
    "info: one end effector of two": {"end_effectors": ["a_ee"]},
    "info: joint_names a number": {"joint_names": 7},
}
SWEEP_KINDS = [
    "a record cut", "a record not JSON", "sweep.json cut", "sweep.json non-UTF-8", "no sweep.json",
    "sweep.csv garbage", "no runs folder", "runs is a file",
]  # fmt: skip


def _corrupt_sweep(kind: str, good: Path, folder: Path, rng: random.Random) -> None:
    shutil.copytree(good, folder)
    records = sorted((folder / "runs").glob("*.json"))
    if kind == "a record cut" and records:
        text = records[0].read_bytes()
        records[0].write_bytes(text[: rng.randrange(max(1, len(text)))])
    elif kind == "a record not JSON" and records:
        records[0].write_bytes(b"\x00\xff not json")
    elif kind == "sweep.json cut":
        text = (folder / "sweep.json").read_bytes()
        (folder / "sweep.json").write_bytes(text[: rng.randrange(max(1, len(text)))])
    elif kind == "sweep.json non-UTF-8":
        (folder / "sweep.json").write_bytes(b"\xff\xfe\x80")
    elif kind == "no sweep.json":
        (folder / "sweep.json").unlink()
    elif kind == "sweep.csv garbage":
        (folder / "sweep.csv").write_bytes(b"\x00\x01,,,\n\xff")
    elif kind == "no runs folder":
        shutil.rmtree(folder / "runs")
    elif kind == "runs is a file":
        shutil.rmtree(folder / "runs")
        (folder / "runs").write_text("")


def _read_result(kind: str, index: int, good: Path, where: Path, rng: random.Random,
                 timeout: float) -> tuple[list[str], str]:  # fmt: skip
    from dffsm.exceptions import DffsmError
    from dffsm.results import load_result

    folder = where / f"c{index}"
    _corrupt_result(kind, good, folder, rng)
    problems = []
    try:
        load_result(folder)
    except DffsmError:
        pass
    except BaseException as exc:  # the finding
        problems.append(f"load_result raised {type(exc).__name__}: {str(exc)[:100]}")
    detail = ""
    for argv in (["plot", str(folder), "--out", str(where / f"c{index}-fig")],
                 ["export", str(folder), "--html", str(where / f"c{index}.html")]):  # fmt: skip
        o = dffsm(argv, where, timeout)
        problems += [f"{argv[0]}: {p}" for p in command_problems(o)]
        if o.rc not in (0, 2):
            problems.append(f"{argv[0]} exit status {o.rc}")
        detail += f"{argv[0]} -> {o.rc}: {o.err.strip()[-120:]} | "
    return problems, detail


def _resume_sweep(kind: str, index: int, good: Path, sweep: Path, where: Path,
                  rng: random.Random, timeout: float) -> tuple[list[str], str]:  # fmt: skip
    folder = where / f"s{index}"
    _corrupt_sweep(kind, good, folder, rng)
    o = dffsm(["sweep", str(sweep), "--out", str(folder), "--resume", "--workers", "0",
               "--quiet"], where, timeout)  # fmt: skip
    problems = command_problems(o)
    if o.rc not in (0, 1, 2):
        problems.append(f"sweep --resume exit status {o.rc}")
    rows = _rows(folder / "sweep.csv")
    if o.rc == 0 and len(rows) != 2:
        problems.append(f"a finished sweep.csv holds {len(rows)} rows, not 2")
    return problems, f"resume -> {o.rc}: {o.err.strip()[-200:]}"


def fuzz_corrupt(rng: random.Random, count: int, where: Path, timeout: float) -> Tally:
    tally = Tally("corrupt")
    good = where / "good"
    made = dffsm(["run", str(PAPER), "--out", str(good), "--duration", "0.1", "--no-plots",
                  "--quiet"], where, timeout)  # fmt: skip
    sweep = where / "sweep.toml"
    sweep.write_text(SWEEP.format(base=PAPER, samples=2, seed=5).replace("0.5", "0.05"))
    swept = dffsm(["sweep", str(sweep), "--out", str(where / "good-sweep"), "--workers", "0",
                   "--quiet"], where, timeout)  # fmt: skip
    if made.rc != 0 or swept.rc != 0:
        tally.add("setup", [f"the good folders failed: {made.err[-100:]} {swept.err[-100:]}"], "")
        return tally
    kinds = schedule([*RESULT_KINDS, *(f"sweep: {k}" for k in SWEEP_KINDS)], count, rng)
    seeds = [rng.randrange(2**32) for _ in kinds]
    with cf.ThreadPoolExecutor(2) as pool:
        futures = {}
        for i, (kind, seed) in enumerate(zip(kinds, seeds, strict=True)):
            local = random.Random(seed)
            if kind.startswith("sweep: "):
                job = pool.submit(_resume_sweep, kind[7:], i, where / "good-sweep", sweep,
                                  where, local, timeout)  # fmt: skip
            else:
                job = pool.submit(_read_result, kind, i, good, where, local, timeout)
            futures[job] = kind
        for future in cf.as_completed(futures):
            tally.add(futures[future], *future.result())
    return tally


FAMILIES = {"plugins": fuzz_plugins, "writers": fuzz_writers, "kills": fuzz_kills,
            "corrupt": fuzz_corrupt}  # fmt: skip


def main() -> int:
    kinds = (f"plugins: {', '.join([*PLUGIN_MODES, *COMPILED_MODES])}. "
             f"corrupt: {', '.join(RESULT_KINDS)}; sweep: {', '.join(SWEEP_KINDS)}.")  # fmt: skip
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog=kinds)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cases", type=int, default=16, help="cases per family")
    parser.add_argument("--families", default=",".join(FAMILIES), help="comma-separated")
    parser.add_argument("--timeout", type=float, default=300.0, help="a hang [s]")
    parser.add_argument("--show", action="store_true", help="print every case's outcome")
    args = parser.parse_args()
    Tally.show = args.show
    names = [n.strip() for n in args.families.split(",") if n.strip()]
    unknown = [n for n in names if n not in FAMILIES]
    if unknown or args.cases < 1:
        parser.error(f"families are {', '.join(FAMILIES)}; --cases >= 1")
    rng = random.Random(args.seed)
    tallies = []
    with tempfile.TemporaryDirectory(prefix="dffsm-fuzz-") as tmp:
        for name in names:
            where = Path(tmp) / name
            where.mkdir()
            start = time.perf_counter()
            tally = FAMILIES[name](random.Random(rng.randrange(2**32)), args.cases, where,
                                   args.timeout)  # fmt: skip
            tally.seconds = time.perf_counter() - start
            tally.report()
            tallies.append(tally)
    found = sum(sum(t.findings.values()) for t in tallies)
    print(f"{found} findings")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
