"""``dffsm bench``: where a control step's time goes, against the object loop and the floor.

Figures printed (and returned as a dict, JSON-ready), all medians over
several repeats in one process:

- the cost per control step of the fused loop (:mod:`dffsm.simulation.fused`, what
  ``dffsm run`` uses), measured whole over a run of ticks and split into model
  (``crba``, the base elimination, ``computeCoriolisMatrix``), controller
  (the ADSC kernel without the observer), observer (the SMDO's share of that
  kernel) and plant (four ``aba`` with the RK4 stages and the next reading);
- the same for the object loop (plant, controller and observer objects calling
  the same compiled algorithms one at a time from Python), and the fused
  loop's speed-up over it;
- the floor: the bare Pinocchio calls one fused step needs (``crba``,
  ``computeCoriolisMatrix``, four ``aba`` a substep), timed alone, in turn
  with the fused step;
- the real-time factor of the whole scenario run by ``simulate``: the loop and
  putting the result together (the ~0.2 s start-up, model building and
  kernel loading, excluded, as in ``summary.json``);
- how the cost per step grows with the robot: 3, 6 and 9 links per arm,
  planar and spatial (free-flyer root).
"""

from __future__ import annotations

import dataclasses
import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba
import numpy as np
import pinocchio as pin

from ..control.controllers import AdscController
from ..exceptions import DffsmError
from ..model.elimination import base_elimination_into
from ..params import check_count
from ..scenario import Scenario, load_scenario
from ..simulation import fused
from ..simulation.fused import FusedLoop, compose, fused_loop
from ..simulation.fused.coverage import entry_point
from ..simulation.object_loop import warm_up
from ..simulation.runner import build

__all__ = ["run_benchmark", "format_report"]


def _median_us(fn: Callable[[], object], number: int, repeat: int) -> float:
    fn()  # the first call may compile or load a kernel: not a step's cost
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        runs.append((time.perf_counter() - start) / number)
    return 1e6 * statistics.median(runs)


def _record(scenario: Scenario, steps: int) -> tuple[Any, list[Any], list[np.ndarray]]:
    """Run the object loop once and keep the measurements and torques of every tick."""
    robot, plant, ctrl, ref, q0, v0 = build(scenario)
    h = 1.0 / scenario.control.rate
    times = np.arange(steps) * h
    ref.tabulate(times)
    plant.tabulate_disturbance(h, steps)
    plant.reset(q0, v0)
    ctrl.reset(plant.measure())
    meas, taus = [], []
    for k in range(steps):
        m = plant.measure()
        m.t = float(times[k])
        tau = ctrl.step(m.t, m)
        ctrl.applied(tau)
        plant.step(tau, h)
        meas.append(m)
        taus.append(tau)
    return (robot, plant, ctrl, ref, q0, v0, h), meas, taus


def _loop_costs(scenario: Scenario, steps: int, repeat: int) -> dict[str, float]:
    """Per-step cost of each part of the object loop [us], medians of ``repeat``."""
    once = _loop_timer(scenario, steps)
    runs = [once() for _ in range(repeat)]
    return {key: statistics.median(r[key] for r in runs) for key in runs[0]}


def _loop_timer(scenario: Scenario, steps: int) -> Callable[[], dict[str, float]]:
    """A callable timing each part of the object loop once [us per step].

    The parts are what the objects' public methods do: the controller's step
    (its own model part timed apart, as the fused loop's is), the observer's
    advance at the recorded states, the plant's step.
    """
    (robot, plant, ctrl, _, q0, v0, h), meas, taus = _record(scenario, steps)
    nb, n, nv = robot.nb, robot.n, robot.nv
    model, data = robot.model, robot.model.createData()
    T, M, nu = np.zeros(nv * n), np.zeros(n * n), np.zeros(nv)
    T.reshape(nv, n)[nb:] = np.eye(n)
    A, L = np.zeros(nb * nb), np.zeros(nb * nb)
    reduced = [robot.reduced_dynamics(m.q, m.v[nb:]) for m in meas]

    def cycle(fn: Callable[[int], object]) -> Callable[[], object]:
        state = {"k": 0}

        def call() -> object:
            k = state["k"]
            state["k"] = (k + 1) % steps
            return fn(k)

        return call

    def model_part(k: int) -> object:
        m = meas[k]
        H = pin.crba(model, data, m.q)
        base_elimination_into(H, np.ascontiguousarray(m.v[nb:]), nb, n, T, M, nu, A, L)
        return pin.computeCoriolisMatrix(model, data, m.q, nu)

    def controller_part(k: int) -> object:
        m = meas[k]
        return ctrl.step(m.t, m)

    obs = getattr(ctrl, "observer", None)

    def observer_part(k: int) -> object:
        if obs is None:
            return None
        red = reduced[k]
        return obs.advance(meas[k].v[nb:], red.M, red.C, taus[k], h)

    def plant_part(k: int) -> object:
        m = meas[k]
        plant.reset(m.q, m.v, m.t)
        return plant.step(taus[k], h)

    def once() -> dict[str, float]:
        out = {
            "model": _median_us(cycle(model_part), steps, 1),
            "controller_total": _median_us(cycle(controller_part), steps, 1),
            "observer": _median_us(cycle(observer_part), steps, 1),
            "plant": _median_us(cycle(plant_part), steps, 1),
        }
        # the controller's step includes its model part: the difference of two timings
        out["controller"] = out["controller_total"] - out["model"]
        plant.reset(q0, v0)
        return out

    return once


def _fused_loop(scenario: Scenario, steps: int) -> FusedLoop:
    """A fused loop set up as :func:`dffsm.simulation.simulate` sets it up (ADSC only)."""
    robot, plant, ctrl, ref, q0, v0 = build(scenario)
    if not isinstance(ctrl, AdscController):  # the parts split controller and observer
        raise DffsmError(f"the bench's fused parts need an ADSC, not {ctrl.name!r}")
    h = 1.0 / scenario.control.rate
    plant.tabulate_disturbance(h, steps)
    plant.reset(q0, v0)
    return fused_loop(plant, ctrl, ref, steps, h)


def _fused_costs(
    scenario: Scenario,
    steps: int,
    repeat: int,
    reference: Callable[[], dict[str, float]] | None = None,
) -> dict[str, float]:
    """Per-step cost of the fused loop [us]: the whole tick measured, and its parts.

    The whole tick, the floor and (given its timer) the reference loop are
    timed in turn, ``repeat`` times, so the VM's slow swings hit them alike;
    the ratios are medians of the per-repeat ratios. The parts are timed at
    the state a run of ``steps`` ticks ends in, on a copy of the buffers,
    through the same entry points the loop calls.
    """
    loop = _fused_loop(scenario, steps)
    F0 = loop.F.copy()
    floor_timer = _floor_timer(scenario, steps)
    whole: list[float] = []
    floor: list[float] = []
    ratios: list[float] = []
    speedups: list[float] = []
    for _ in range(repeat):
        loop.F[:] = F0
        start = time.perf_counter()
        done, _ = loop.run()
        whole.append((time.perf_counter() - start) / max(done, 1))
        floor.append(floor_timer())
        ratios.append(whole[-1] / floor[-1])
        if reference is not None:
            parts = reference()
            step = sum(parts[p] for p in ("model", "controller", "observer", "plant"))
            speedups.append(step * 1e-6 / whole[-1])
    F = loop.F.copy()
    ctrl, plant = loop.controller, loop.plant
    nom, nd = ctrl.robot.model, ctrl.robot.model.createData()
    tm, td = plant.model, plant.model.createData()
    q, v, qm = loop.region(F, "q"), loop.region(F, "v"), loop.region(F, "qm")
    qs, vs, fs, nu = (loop.region(F, name) for name in ("qs", "vs", "fs", "nu"))
    e = loop.entries
    model_k, control_k, finish_k = e["model_kernel"], e["control"], e["finish_kernel"]
    stage_0, stage_1, stage_2 = e["stage_kernel_0"], e["stage_kernel_1"], e["stage_kernel_2"]
    shape = loop.shape
    codes = [fused.stage_code(shape, i) for i in range(3)]
    # not the last tick: there the finish kernel skips the next reading
    k = max(steps - 2, 0)
    sub = plant.substeps
    F_no_obs = F.copy()
    loop.without_observer(F_no_obs)
    # the controller alone: its step composed into a kernel without the observer's
    alone = compose.control_kernel(loop.layouts[0], None)
    C = pin.computeCoriolisMatrix(nom, nd, qm, nu)
    J = nd.J

    def model_part() -> None:
        model_k(F, pin.crba(nom, nd, qm), shape)
        pin.computeCoriolisMatrix(nom, nd, qm, nu)

    control_alone = entry_point(alone, (F_no_obs, C, J, shape))

    def controller_part() -> None:
        control_alone(F_no_obs, C, J, shape)

    def with_observer() -> None:
        control_k(F, C, J, shape)

    q0, v0 = q.copy(), v.copy()
    loop.set_counters(F, k, k * sub)
    loop.set_counters(F_no_obs, k, k * sub)

    def plant_part() -> None:
        # the same state and tick each time (~0.2 us, counted in): the finish kernel
        # advances the counters, and past the last tick the kernels would write
        # beyond the log
        q[:], v[:] = q0, v0
        loop.set_counters(F, k, k * sub)
        for _ in range(sub):
            stage_0(F, pin.aba(tm, td, q, v, fs), codes[0])
            stage_1(F, pin.aba(tm, td, qs, vs, fs), codes[1])
            stage_2(F, pin.aba(tm, td, qs, vs, fs), codes[2])
            finish_k(F, pin.aba(tm, td, qs, vs, fs), shape)

    number = max(steps, 200)
    out = {"model": _median_us(model_part, number, repeat)}
    out["controller"] = _median_us(controller_part, number, repeat)
    # the SMDO's share of the kernel: a difference of two timings, so it can come out
    # at (or, from noise, below) zero; reported as measured
    out["observer"] = _median_us(with_observer, number, repeat) - out["controller"]
    out["plant"] = _median_us(plant_part, number, repeat)
    out["whole"] = 1e6 * statistics.median(whole)
    out["floor"] = 1e6 * statistics.median(floor)
    out["ratio_to_floor"] = statistics.median(ratios)
    if speedups:
        out["speedup_vs_objects"] = statistics.median(speedups)
    return out


def _floor_timer(scenario: Scenario, steps: int) -> Callable[[], float]:
    """A callable timing the bare Pinocchio work of ``steps`` fused steps [s per step].

    ``crba`` and Coriolis on the nominal model and four ``aba`` a substep on
    the plant, at the recorded states of a run, in a plain loop over them:
    the calls and the loop's own iteration, nothing else.
    """
    (robot, plant, _, _, _, _, _), meas, _ = _record(scenario, steps)
    model, data = robot.model, robot.model.createData()
    pmodel, pdata = plant.model, plant.model.createData()
    tau = np.zeros(robot.nv)
    substeps = range(plant.substeps)
    crba, coriolis, aba = pin.crba, pin.computeCoriolisMatrix, pin.aba
    states = [(m.q, m.v) for m in meas]

    def timed() -> float:
        start = time.perf_counter()
        for q, v in states:
            crba(model, data, q)
            coriolis(model, data, q, v)
            for _ in substeps:
                aba(pmodel, pdata, q, v, tau)
                aba(pmodel, pdata, q, v, tau)
                aba(pmodel, pdata, q, v, tau)
                aba(pmodel, pdata, q, v, tau)
        return (time.perf_counter() - start) / len(states)

    return timed


def _scaling_scenario(base: Scenario, links: int, root: str) -> Scenario:
    """The paper scenario on a robot with ``links`` links per arm, paths at its reach."""
    from ..model.robot import load_robot
    from ..simulation.start import PLANAR_BASE_POSITION

    length = 1.7 / links
    args = {
        f"{arm}_{key}": " ".join([value] * links)
        for arm in "ab"
        for key, value in (("lengths", f"{length:.4f}"), ("masses", "5"), ("inertias", "0.05"))
    }
    robot_cfg = dataclasses.replace(base.robot, root=root, xacro_args=args)
    guess = [0.0] + [(-0.5 if i % 2 else 0.5) * 3 / links for i in range(links - 1)]
    joint_guess = tuple(guess + [-g for g in guess])
    robot = load_robot("paper", root=root, xacro_args=args)
    q = robot.neutral()
    q[:2] = (base.initial.base_position or PLANAR_BASE_POSITION)[:2]
    if root == "planar":
        q[2], q[3] = 1.0, 0.0
    q = robot.with_joint_angles(q, joint_guess)
    x = robot.task_position(q)
    p = len(robot.pos_rows)
    from ..paths import CirclePath

    paths = []
    for e in range(2):
        start = x[e * p : (e + 1) * p]
        center = start.copy()
        center[1] -= 0.05  # the circle passes through the start at t = 0
        paths.append(CirclePath(center=tuple(center), radius=0.05, omega=0.3))
    initial = dataclasses.replace(
        base.initial,
        base_position=tuple(q[:3]) if root == "free-flyer" else tuple(q[:2]),
        joint_guess=joint_guess,
        offsets=(),
    )
    disturbance = {"type": "sinusoid", "amplitude": [0.05] * robot.n, "omega": [0.05]}
    return base.replace(
        robot=robot_cfg, paths=tuple(paths), initial=initial, disturbance=disturbance
    )


def _whole_step_us(scenario: Scenario, steps: int) -> float:
    """One fused run of ``steps`` ticks of any controller with a compiled form [us a tick]."""
    robot, plant, ctrl, ref, q0, v0 = build(scenario)
    h = 1.0 / scenario.control.rate
    plant.tabulate_disturbance(h, steps)
    plant.reset(q0, v0)
    loop = fused_loop(plant, ctrl, ref, steps, h)
    start = time.perf_counter()
    done, _ = loop.run()
    return 1e6 * (time.perf_counter() - start) / max(done, 1)


def plugin_costs(
    plugin_path: str, builtin: Scenario, steps: int, repeat: int
) -> dict[str, float | str]:
    """A compiled plug-in's fused step against a built-in's, timed in turn [us].

    Args:
        plugin_path: A scenario whose controller is a compiled plug-in.
        builtin: The scenario of the built-in to compare with (``ct-pd`` does the
            same arithmetic as ``examples/task_pd_compiled.py``, plus ``J_dot dq``).
        steps: Ticks per run.
        repeat: Runs of each; the ratio is the median of per-repeat ratios.

    Returns:
        ``plugin_us``, ``builtin_us`` (medians), ``ratio`` and the names.
    """
    plugin = load_scenario(plugin_path)
    _whole_step_us(plugin, 10)  # compile or load both first
    _whole_step_us(builtin, 10)
    pairs = [(_whole_step_us(plugin, steps), _whole_step_us(builtin, steps)) for _ in range(repeat)]
    return {
        "plugin": plugin.control.controller,
        "builtin": builtin.control.controller,
        "plugin_us": statistics.median(p for p, _ in pairs),
        "builtin_us": statistics.median(b for _, b in pairs),
        "ratio": statistics.median(p / b for p, b in pairs),
    }


def run_benchmark(
    scenario_path: str = "sims/paper.toml",
    *,
    steps: int = 2000,
    repeat: int = 5,
    scaling: bool = True,
    plugin: str | None = None,
) -> dict[str, Any]:
    """Measure the closed loop; see the module docstring for the figures.

    Args:
        scenario_path: Scenario file.
        steps: Control ticks per measurement.
        repeat: Repeats; medians are reported.
        scaling: Also measure 3, 6 and 9 links per arm, planar and spatial.
        plugin: A scenario whose controller is a compiled plug-in, to time against
            the built-in ``ct-pd`` on ``scenario_path`` (:func:`plugin_costs`).

    Returns:
        The figures [us per control step unless named otherwise].

    Raises:
        InvalidParameterError: If ``steps`` is not in 1..100000 or ``repeat`` not in 1..1000.
    """
    check_count("steps", steps, 1, 100_000, "every tick's measurement is kept for the replay")
    check_count("repeat", repeat, 1, 1000)
    warm_up()
    scenario = load_scenario(scenario_path)
    objects_once = _loop_timer(scenario, steps)
    object_runs: list[dict[str, float]] = []

    def objects_timer() -> dict[str, float]:
        object_runs.append(objects_once())
        return object_runs[-1]

    fused = _fused_costs(scenario, steps, repeat, objects_timer)
    objects = {key: statistics.median(r[key] for r in object_runs) for key in object_runs[0]}
    floor = fused.pop("floor")
    ratio = fused.pop("ratio_to_floor")
    speedup = fused.pop("speedup_vs_objects")
    from ..simulation.runner import simulate

    rtfs = []
    for _ in range(max(1, repeat // 2)):
        result = simulate(scenario)
        rtfs.append(result.summary()["real_time_factor"])
    parts = ("model", "controller", "observer", "plant")
    step_fused = fused["whole"]
    step_objects = sum(objects[p] for p in parts)
    report: dict[str, Any] = {
        "scenario": scenario_path,
        "machine": _machine(),
        "python": platform.python_version(),
        "pinocchio": pin.__version__,
        "numba": numba.__version__,
        "fast_us": fused,
        "objects_us": objects,
        "step_fast_us": step_fused,
        "step_objects_us": step_objects,
        "floor_us": floor,
        "speedup_vs_objects": speedup,
        "ratio_to_floor": ratio,
        "real_time_factor": statistics.median(rtfs),
        "targets": {"step_us": 16.5, "real_time_factor": 60.0, "floor": 1.2},
    }
    if plugin is not None:
        builtin = scenario.with_control(controller="ct-pd")
        report["plugin"] = plugin_costs(plugin, builtin, steps, repeat)
    if scaling:
        rows = []
        for root in ("planar", "free-flyer"):
            for links in (3, 6, 9):
                sc = _scaling_scenario(scenario, links, root)
                n = max(steps // 4, 200)
                costs = _fused_costs(sc, n, max(1, repeat // 2))
                rows.append(
                    {
                        "root": root,
                        "links_per_arm": links,
                        "step_us": costs.pop("whole"),
                        "ratio_to_floor": costs.pop("ratio_to_floor"),
                        **{f"{k}_us": v for k, v in costs.items()},
                    }
                )
        report["scaling"] = rows
    return report


def _machine() -> str:
    """CPU model and core count, for the record."""
    name = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                name = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{name}, {os.cpu_count()} cores, {platform.system()} {platform.machine()}"


def format_report(report: dict[str, Any]) -> str:
    """Human-readable text of :func:`run_benchmark`'s figures.

    Args:
        report: The figures.

    Returns:
        A table as text.
    """
    f, o = report["fast_us"], report["objects_us"]
    target = report["targets"]
    lines = [
        f"scenario {report['scenario']}",
        f"machine  {report['machine']}; pinocchio {report['pinocchio']}, numba {report['numba']}",
        "cost per control step [us]        fused   objects",
    ]
    for key in ("model", "controller", "observer", "plant"):
        lines.append(f"  {key:<30s} {f[key]:7.1f} {o[key]:9.1f}")
    lines += [
        f"  {'step':<30s} {report['step_fast_us']:7.1f} {report['step_objects_us']:9.1f}",
        "  (fused: the whole tick measured over a run; others: the parts summed)",
        f"floor (bare Pinocchio calls)      {report['floor_us']:7.1f} us",
        f"ratio to the floor                {report['ratio_to_floor']:7.2f}x   (target "
        f"{target['floor']:g}x; median of the per-repeat ratios, step and floor timed in turn)",
        f"speed-up over the object loop     {report['speedup_vs_objects']:7.2f}x   "
        "(median of the per-repeat ratios, timed in turn)",
        f"real-time factor (whole scenario) {report['real_time_factor']:7.1f}x   (target "
        f"{target['real_time_factor']:g}x; the loop and the result, start-up excluded)",
    ]
    if "plugin" in report:
        pl = report["plugin"]
        lines.append(
            f"compiled plug-in {pl['plugin']}: {pl['plugin_us']:.1f} us a fused step, "
            f"{pl['ratio']:.3f}x the built-in {pl['builtin']} ({pl['builtin_us']:.1f} us)"
        )
    if "scaling" in report:
        lines.append("scaling, fused    links/arm   step [us]   floor [us]   ratio")
        for row in report["scaling"]:
            lines.append(
                f"  {row['root']:<16s} {row['links_per_arm']:6d} {row['step_us']:11.1f} "
                f"{row['floor_us']:12.1f} {row['ratio_to_floor']:7.2f}"
            )
    return "\n".join(lines)
