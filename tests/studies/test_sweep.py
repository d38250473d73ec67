"""Sweeps: sampling, executors (local processes, Dask), resume, failures, records, replays."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from sweep_files import FAST, PAPER, ROOT, RUNS, SMALL, write

from dffsm.exceptions import DffsmError, DffsmWarning
from dffsm.scenario import ScenarioError, load_scenario
from dffsm.simulation import simulate
from dffsm.studies.metrics import TIMING_COLUMNS
from dffsm.studies.sweep import (
    SweepError,
    export_run,
    load_sweep,
    load_table,
    run_metrics,
    run_sweep,
    run_sweep_command,
    sample_seed,
    sweep_from_dict,
)

PAPER_TOML = PAPER
EXAMPLES = ROOT / "examples"


def comparable(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows without wall-clock times, NaN made comparable."""
    return [
        {k: "nan" if v != v else v for k, v in row.items() if k not in TIMING_COLUMNS}
        for row in rows
    ]


def test_sampling_depends_only_on_seed_and_sample(tmp_path: Path) -> None:
    spec = load_sweep(write(tmp_path, SMALL))
    more = spec.with_overrides(samples=50)
    assert [spec.values(i) for i in range(3)] == [more.values(i) for i in range(3)]
    assert spec.values(0) != spec.values(1)
    assert spec.with_overrides(seed=8).values(0) != spec.values(0)
    # each parameter has its own stream: dropping one leaves the others' draws alone
    c_1 = '[parameters.adsc]\nc_1 = { dist = "loguniform", low = 2.0, high = 10.0 }\n'
    assert c_1 in SMALL
    fewer = load_sweep(write(tmp_path, SMALL.replace(c_1, ""), "fewer.toml"))
    assert "adsc.c_1" not in fewer.values(0)
    assert all(fewer.values(0)[k] == v for k, v in spec.values(0).items() if k != "adsc.c_1")
    tasks = spec.tasks()
    assert [t.run_id for t in tasks[:2]] == ["00000-adsc-smdo", "00000-ct-pd"]
    assert tasks[0].seed == tasks[1].seed == sample_seed(7, 0)
    data = tasks[0].scenario
    v = tasks[0].values
    assert data["plant"]["mass_scale"]["a_link2"] == v["plant.mass_scale.a_link2"]
    assert data["plant"]["mass_scale"]["*"] == 1.1  # the base factor elsewhere
    # relative: the inertia factor multiplies paper.toml's 1.1 on every body
    assert data["plant"]["inertia_scale"]["b_link1"] == pytest.approx(
        1.1 * v["plant.inertia_scale.*"]
    )
    assert data["disturbance"]["amplitude"][1] == pytest.approx(0.06 * v["disturbance.scale"])
    assert data["initial"]["offsets"][0][1] in (-0.05, -0.03)
    assert data["control"]["duration"] == 0.3


def test_paper_sweep_file() -> None:
    spec = load_sweep(ROOT / "sims" / "sweep_paper.toml")
    assert spec.samples == 200 and spec.controllers == ("adsc-smdo", "adsc", "ct-pd")
    assert len(spec.parameters) == 3 * 7 + 1
    values = [spec.values(i) for i in range(200)]
    masses = [v["plant.mass_scale.a_link1"] for v in values]
    assert 0.8 <= min(masses) < 0.82 and 1.18 < max(masses) <= 1.2
    scales = [v["disturbance.scale"] for v in values]
    assert 0.5 <= min(scales) and max(scales) <= 2.0


@pytest.mark.slow
def test_dask_cluster_gives_the_local_table(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    spec = load_sweep(write(tmp_path, SMALL))
    local = run_sweep(spec, tmp_path / "local", workers=2, quiet=True)
    assert local.complete and local.status == {"ok": 6}
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        dask = run_sweep(
            spec, tmp_path / "dask", scheduler=cluster.scheduler_address, quiet=True, plots=False
        )
    assert dask.complete and dask.slots == 2
    a, b = load_table(tmp_path / "local"), load_table(tmp_path / "dask")
    assert len(a) == 6 and comparable(a) == comparable(b)
    assert {"rms_a_ee_m", "rms_b_ee_m", "max_tau_Nm", "observer_error_Nm", "max_momentum"} <= set(
        a[0]
    )
    for name in ("sweep.csv", "summary.md", "errors_box.png", "errors_cdf.png"):
        assert (tmp_path / "local" / name).stat().st_size > 0
    # a worst case replays exactly with the ordinary simulation
    worst = sorted((tmp_path / "local" / "worst").glob("*-ct-pd.toml"))
    assert len(worst) == 2
    record = json.loads((tmp_path / "local" / "runs" / f"{worst[0].stem}.json").read_text())
    replay = run_metrics(simulate(load_scenario(worst[0])))
    assert replay["rms_m"] == record["metrics"]["rms_m"]


def _start(path: Path, out: Path, workers: int) -> subprocess.Popen[bytes]:
    code = (
        "import sys; from dffsm.studies.sweep import run_sweep_command; "
        f"sys.exit(run_sweep_command({str(path)!r}, {str(out)!r}, workers={workers}, quiet=True))"
    )
    return subprocess.Popen(
        [sys.executable, "-c", code],
        cwd=ROOT,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def _wait_for_runs(proc: subprocess.Popen[bytes], runs: Path, n: int) -> None:
    deadline = time.monotonic() + 60
    while len(list(runs.glob("*.json"))) < n:
        assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
        assert time.monotonic() < deadline, "the sweep made no progress"
        time.sleep(0.02)


def _snapshot(runs: Path) -> dict[str, tuple[int, int]]:
    return {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in runs.glob("*.json")}


@pytest.mark.slow
def test_resume_after_kill_reruns_nothing_finished(tmp_path: Path) -> None:
    path = write(tmp_path, FAST)
    out = tmp_path / "killed"
    proc = _start(path, out, workers=1)
    try:
        _wait_for_runs(proc, out / "runs", 3)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and its worker processes, hard
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    before = _snapshot(out / "runs")
    assert 3 <= len(before) < RUNS, "the kill came too late to interrupt the sweep"
    # the killed driver left its lock: taken over, and said so
    with pytest.warns(DffsmWarning, match=f"took over process {proc.pid}'s lock"):
        report = run_sweep(load_sweep(path), out, workers=0, resume=True, quiet=True, plots=False)
    assert report.complete and report.skipped == len(before) and report.new == RUNS - len(before)
    after = _snapshot(out / "runs")
    assert len(after) == RUNS and {k: after[k] for k in before} == before  # not rewritten
    # the resumed sweep is the uninterrupted one
    fresh = run_sweep(load_sweep(path), tmp_path / "fresh", workers=0, quiet=True, plots=False)
    assert fresh.complete
    assert comparable(load_table(out)) == comparable(load_table(tmp_path / "fresh"))
    # a second resume has nothing to do
    again = run_sweep(load_sweep(path), out, workers=0, resume=True, quiet=True, plots=False)
    assert again.new == 0 and again.skipped == RUNS


@pytest.mark.slow
def test_sigterm_stops_cleanly_and_resumes(tmp_path: Path) -> None:
    psutil = pytest.importorskip("psutil")
    path = write(tmp_path, FAST)
    out = tmp_path / "termed"
    proc = _start(path, out, workers=2)
    try:
        _wait_for_runs(proc, out / "runs", 2)
        children = psutil.Process(proc.pid).children(recursive=True)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=30) == 130
        gone, alive = psutil.wait_procs(children, timeout=10)
        assert not alive, f"worker processes left behind: {alive}"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    done = len(list((out / "runs").glob("*.json")))
    assert done < RUNS
    assert len(load_table(out)) == done  # the table of what finished
    code = run_sweep_command(path, out, workers=0, resume=True, quiet=True)
    assert code == 0 and len(load_table(out)) == RUNS


def test_failed_runs_are_recorded_and_the_rest_complete(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        f"""
[sweep]
base = "{PAPER}"
controllers = ["ct-pd"]
duration = 0.2

[parameters.ct_pd]
kp = {{ dist = "grid", values = [25.0, 1e8] }}   # 1e8: unstable at 1 kHz

[parameters.plant.mass_scale]
a_link1 = {{ dist = "grid", values = [1.0, -1.0] }}   # -1: not a mass
""",
    )
    out = tmp_path / "out"
    assert run_sweep_command(path, out, workers=0, quiet=True) == 0
    rows = {row["sample"]: row for row in load_table(out)}
    assert [rows[i]["status"] for i in range(4)] == ["ok", "error", "diverged", "error"]
    assert rows[0]["rms_m"] > 0 and rows[0]["error"] is None
    assert "ScenarioError" in rows[1]["error"] and "mass_scale" in rows[1]["error"]
    assert "diverged" in rows[2]["error"] and rows[2]["diverged_at_s"] < 0.01
    assert rows[2]["rms_m"] is not None  # metrics of the partial run
    summary = (out / "summary.md").read_text()
    assert "| ct-pd | 4 | 1 | 1 | 2 |" in summary and "## Failed runs" in summary
    # the worst run is the divergence
    assert (out / "worst" / "00002-ct-pd.toml").is_file()
    # any run can be written out for `dffsm run`
    replay = load_scenario(export_run(out, "00000-ct-pd", tmp_path / "r.toml"))
    assert replay.table("ct_pd").kp == 25.0 and replay.control.seed == rows[0]["seed"]
    with pytest.raises(SweepError, match="has no run '00009-ct-pd'; runs: 00000-ct-pd"):
        export_run(out, "00009-ct-pd", tmp_path / "x.toml")


BASE = f'[sweep]\nbase = "{PAPER}"\nsamples = 2\n'


@pytest.mark.parametrize(
    ("text", "where", "message"),
    [
        (BASE + "sampels = 3\n", "sweep.sampels", "valid keys: base, samples, seed"),
        (BASE.replace("samples = 2", "samples = -4"), "sweep.samples", "positive integer"),
        (
            BASE + '[parameters.adsc]\nc_1 = { dist = "gauss", std = 1 }\n',
            "parameters.adsc.c_1.dist",
            "unknown distribution 'gauss'; choose one of: uniform",
        ),
        (
            BASE + '[parameters.adsc]\nc_9 = { dist = "uniform", low = 1, high = 2 }\n',
            "parameters.adsc.c_9",
            "the scenario has no adsc.c_9; adsc has: c_1, c_2",
        ),
        (
            BASE + '[parameters]\nadcs.c_1 = { dist = "uniform", low = 1, high = 2 }\n',
            "parameters.adcs.c_1",
            "not a scenario table; valid tables: robot, plant",
        ),
        (
            BASE + '[parameters.adsc]\nc_1 = { dist = "uniform", lo = 1, high = 2 }\n',
            "parameters.adsc.c_1.lo",
            "valid keys: dist, relative, each, seed, low, high",
        ),
        (
            BASE + '[parameters.adsc]\nc_1 = { dist = "uniform", low = 3, high = 2 }\n',
            "parameters.adsc.c_1",
            "low = 3 is above high = 2",
        ),
        (
            BASE + "[parameters.adsc]\nc_1 = { low = 1, high = 2 }\n",
            "parameters.adsc.c_1",
            "needs dist",
        ),
        (
            BASE + '[parameters.plant.mass_scale]\n"c_*" = { dist = "uniform", low = 1, '
            "high = 2 }\n",
            "parameters.plant.mass_scale.c_*",
            "matches no body; bodies: base",
        ),
        (
            BASE + '[parameters.initial]\n"offsets.2.0" = { dist = "normal", std = 0.01 }\n',
            "parameters.initial.offsets.2.0",
            "a list of 2 entries",
        ),
        (
            BASE + '[parameters.control]\ncontroller = { dist = "uniform", low = 0, high = 1 }\n',
            "parameters.control.controller",
            'not a number: use dist = "choice"',
        ),
        (
            BASE + '[parameters.adsc]\nc_1 = { dist = "uniform", low = 1, high = 2, each = true }'
            "\n",
            "parameters.adsc.c_1.each",
            "scale tables only",
        ),
        (
            BASE + '[parameters.control]\ncontroller = { dist = "choice", values = ["pid"] }\n',
            "parameters.control.controller",
            "'pid' is not a controller",
        ),
        (BASE + 'controllers = ["adsc", "lqr"]\n', "sweep.controllers", "'lqr'"),
        (BASE + "[parameters.adsc]\nc_1 = -1.0\n", "parameters", "constants give an invalid"),
        (BASE + "[scenario]\n", "scenario", "unknown table; valid tables: sweep, parameters"),
        ("[sweep]\nsamples = 2\n", "sweep.base", "give the base scenario"),
    ],
)
def test_invalid_sweep_files_are_rejected(
    tmp_path: Path, text: str, where: str, message: str
) -> None:
    with pytest.raises(SweepError) as info:
        load_sweep(write(tmp_path, text))
    assert info.value.where == where
    assert message in str(info.value)
    assert isinstance(info.value, ScenarioError) and isinstance(info.value, DffsmError)


def test_invalid_overrides_and_folders(tmp_path: Path) -> None:
    path = write(tmp_path, FAST)
    spec = load_sweep(path)
    with pytest.raises(SweepError, match="positive integer") as info:
        spec.with_overrides(samples=-1)
    assert info.value.value == -1
    with pytest.raises(SweepError, match="positive number"):
        spec.with_overrides(duration=0.0)
    out = tmp_path / "out"
    run_sweep(spec.with_overrides(samples=1, duration=0.05), out, workers=0, quiet=True)
    with pytest.raises(SweepError, match="pass --resume"):
        run_sweep(spec.with_overrides(samples=1, duration=0.05), out, workers=0, quiet=True)
    with pytest.raises(SweepError, match="differs in: seed"):
        run_sweep(
            spec.with_overrides(samples=1, duration=0.05, seed=3),
            out,
            workers=0,
            resume=True,
            quiet=True,
        )
    with pytest.raises(SweepError, match="must be an integer >= 0"):
        run_sweep(spec, tmp_path / "x", workers=-2, quiet=True)
    with pytest.raises(SweepError, match="does not exist"):
        load_sweep(tmp_path / "missing.toml")
    with pytest.raises(SweepError, match="not valid TOML"):
        load_sweep(write(tmp_path, "[sweep\n", "bad.toml"))
    with pytest.raises(SweepError, match="base scenario is given twice"):
        sweep_from_dict({"sweep": {"base": "x", "samples": 1}}, base=spec.base)


def test_a_truncated_record_is_redone_on_resume(tmp_path, capsys):
    path = tmp_path / "sweep.toml"
    path.write_text(
        f'[sweep]\nbase = "{PAPER_TOML}"\nsamples = 3\ncontrollers = ["ct-pd"]\nduration = 0.05\n'
        '[parameters.disturbance]\nscale = { dist = "uniform", low = 0.5, high = 2.0 }\n'
    )
    spec = load_sweep(path)
    out, fresh = tmp_path / "out", tmp_path / "fresh"
    run_sweep(spec, fresh, workers=0, quiet=True, plots=False)
    run_sweep(spec, out, workers=0, quiet=True, plots=False)
    victim = sorted((out / "runs").glob("*.json"))[1]
    text = victim.read_text()
    victim.write_text(text[: len(text) // 2])  # a disk that filled up, a copy cut short
    report = run_sweep(spec, out, workers=0, resume=True, plots=False)
    err = capsys.readouterr().err
    assert f"runs/{victim.name} is not a whole record of this sweep" in err
    assert report.complete and report.new == 1 and report.skipped == 2
    assert json.loads(victim.read_text())["run_id"] == victim.stem

    def rows(folder: Path) -> list[dict[str, Any]]:
        return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in load_table(folder)]

    assert rows(out) == rows(fresh)


def test_replay_takes_only_the_sweeps_own_run_ids(tmp_path):
    from dffsm.studies.errors import SweepError
    from dffsm.studies.sweep import export_run

    (tmp_path / "sweep" / "runs").mkdir(parents=True)
    secret = tmp_path / "secret.json"
    secret.write_text('{"run_id": "x", "sample": 0, "seed": 0, "status": "ok", "scenario": {}}')
    with pytest.raises(SweepError, match=r"has no run '../../secret'"):
        export_run(tmp_path / "sweep", "../../secret", tmp_path / "out.toml")
    assert not (tmp_path / "out.toml").exists()


def test_a_sweep_runs_a_plugin_named_by_its_file(tmp_path):
    """Plug-in specs are run ids and worst-case scenario files that still find the plug-in."""
    from dffsm.studies.sweep import load_sweep, run_sweep

    for name in ("task_pd_compiled.py", "task_pd_compiled.toml"):
        shutil.copy(EXAMPLES / name, tmp_path / name)
    (tmp_path / "sweep.toml").write_text(
        '[sweep]\nbase = "task_pd_compiled.toml"\nsamples = 2\nseed = 0\nworst = 1\n'
        'controllers = ["task_pd_compiled.py:TaskPDCompiled", "ct-pd"]\n\n'
        '[parameters.control.duration]\ndist = "choice"\nvalues = [0.2]\n'
    )
    report = run_sweep(load_sweep(tmp_path / "sweep.toml"), tmp_path / "out", workers=1,
                       quiet=True, plots=False)  # fmt: skip
    assert report is not None
    worst = sorted((tmp_path / "out" / "worst").glob("*TaskPDCompiled*.toml"))
    assert worst, sorted(p.name for p in (tmp_path / "out").rglob("*"))
    replay = load_scenario(worst[0])
    assert replay.control.controller.startswith(str(tmp_path))  # absolute: found from anywhere
    assert simulate(replay, duration=0.05).info["loop"] == "fused"


CRASHING = """
import ctypes, os, signal, sys
import numpy as np
import dffsm

class Mine(dffsm.Controller):
    def __init__(self, robot, reference, period, mode=0.0):
        self.robot, self.mode = robot, int(mode)
    def reset(self, measurement):
        pass
    def step(self, t, measurement):
        if t > 0.01:
            if self.mode == 1:
                ctypes.string_at(0)  # a segfault
            if self.mode == 2:
                os._exit(3)
            if self.mode == 3:
                sys.exit(0)
            if self.mode == 4:
                raise KeyboardInterrupt  # the plug-in's own: not the sweep's Ctrl-C
            if self.mode == 5:
                os._exit(130)  # the status of an interrupted child, yet not an interrupt
            if self.mode == 6:
                os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C, as it reaches the run's process
        return np.zeros(self.robot.n)
"""


@pytest.mark.parametrize("workers", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_a_run_that_kills_its_process_is_that_runs_failure(tmp_path, workers):
    """A segfault, os._exit, sys.exit and a raised KeyboardInterrupt: each its run's failure."""
    _crashing_sweep(tmp_path, [0, 1, 2, 3, 4, 5])
    out = tmp_path / "out"
    assert run_sweep_command(tmp_path / "sweep.toml", out, workers=workers, quiet=True) == 0
    rows = {row["sample"]: row for row in load_table(out)}
    assert [rows[i]["status"] for i in range(6)] == ["ok"] + ["error"] * 5
    assert "killed by SIGSEGV" in rows[1]["error"]
    assert "exited with status 3" in rows[2]["error"]
    assert "Mine.step raised SystemExit" in rows[3]["error"]
    assert "Mine.step raised KeyboardInterrupt" in rows[4]["error"]
    assert "exited with status 130" in rows[5]["error"]
    # resumed, the recorded failures are not run again, and it finishes
    assert run_sweep_command(tmp_path / "sweep.toml", out, workers=workers, quiet=True,
                             resume=True) == 0  # fmt: skip


def _crashing_sweep(tmp_path: Path, modes: list[int]) -> None:
    """A sweep in ``tmp_path`` of CRASHING's plug-in, one sample per mode (in that order)."""
    (tmp_path / "mine.py").write_text(CRASHING)
    text = PAPER.read_text().replace('controller = "adsc-smdo"', 'controller = "mine.py:Mine"')
    (tmp_path / "base.toml").write_text(text + "\n[controller_params]\nmode = 0.0\n")
    values = ", ".join(f"{m:.1f}" for m in modes)
    (tmp_path / "sweep.toml").write_text(
        '[sweep]\nbase = "base.toml"\ncontrollers = ["mine.py:Mine"]\nduration = 0.05\n\n'
        f'[parameters.controller_params]\nmode = {{ dist = "grid", values = [{values}] }}\n'
    )


def test_ctrl_c_in_a_run_still_stops_the_sweep(tmp_path, capsys):
    """SIGINT delivered to a run's process is the sweep's interrupt: the run is lost, not failed."""
    _crashing_sweep(tmp_path, [0, 6, 0])
    out = tmp_path / "out"
    assert run_sweep_command(tmp_path / "sweep.toml", out, workers=0, quiet=True) == 130
    assert [p.stem[:5] for p in sorted((out / "runs").glob("*.json"))] == ["00000"]
    assert "1/3 runs recorded" in capsys.readouterr().out
