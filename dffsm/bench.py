"""``dffsm bench``: where a control step's time goes, against the plain loop and the floor.

Figures printed (and returned as a dict, JSON-ready), all medians over
several repeats in one process:

- the cost per control step of the fast path, split into model (Pinocchio's
  ``crba`` and ``computeCoriolisMatrix`` with the base elimination and body
  rotations), controller (the rest of the ADSC tick), observer, plant (four
  RK4 stages through ``aba``) and the loop's own logging;
- the same for the reference loop: the NumPy versions of the controller,
  observer and plant (``step_reference``, ``advance_reference``), written the
  obvious way;
- the floor: the bare Pinocchio calls one step needs, timed alone;
- how the cost per step grows with the robot: 3, 6 and 9 links per arm,
  planar and spatial (free-flyer root).
"""

from __future__ import annotations

import dataclasses
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from . import kernels
from .kernels import base_elimination
from .scenario import Scenario, load_scenario
from .simulation import build

__all__ = ["run_benchmark", "format_report"]


def _median_us(fn: Callable[[], object], number: int, repeat: int) -> float:
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        runs.append((time.perf_counter() - start) / number)
    return 1e6 * statistics.median(runs)


def _record(scenario: Scenario, steps: int) -> tuple[Any, list[Any], list[np.ndarray]]:
    """Run the fast loop once and keep the measurements and torques of every tick."""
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


def _loop_costs(scenario: Scenario, steps: int, repeat: int, reference: bool) -> dict[str, float]:
    """Per-step cost of each part of the closed loop [us], fast or reference path."""
    (robot, plant, ctrl, _, q0, v0, h), meas, taus = _record(scenario, steps)
    nb = robot.nb
    model, data = ctrl._reduced.model, ctrl._reduced.data
    T = np.zeros((robot.nv, robot.n))
    T[nb:] = np.eye(robot.n)
    kin = ctrl.kin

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
        if reference:
            T_ref = robot.velocity_map(m.q)
            nu = T_ref @ m.v[nb:]
            pin.computeCoriolisMatrix(model, data, m.q, nu)
            return kin.rotations(data)
        _, nu, _ = base_elimination(H, nb, m.v[nb:], T)
        pin.computeCoriolisMatrix(model, data, m.q, nu)
        return kin.rotations_from_q(m.q)

    def controller_part(k: int) -> object:
        m = meas[k]
        ctrl._started = True
        return ctrl.step_reference(m.t, m) if reference else ctrl.step(m.t, m)

    obs = ctrl.observer

    def observer_part(k: int) -> object:
        dq, M, C = ctrl._last
        if obs is None:
            return None
        if reference:
            return obs.advance_reference(dq, M, C, taus[k], h)
        return obs.advance(dq, M, C, taus[k], h)

    def plant_part(k: int) -> object:
        m = meas[k]
        plant.reset(m.q, m.v, m.t)
        return plant.step_reference(taus[k], h) if reference else plant.step(taus[k], h)

    number = steps
    out = {
        "model": _median_us(cycle(model_part), number, repeat),
        "controller_total": _median_us(cycle(controller_part), number, repeat),
        "observer": _median_us(cycle(observer_part), number, repeat),
        "plant": _median_us(cycle(plant_part), number, repeat),
    }
    out["controller"] = max(out["controller_total"] - out["model"], 0.0)
    plant.reset(q0, v0)
    return out


def _floor(scenario: Scenario, steps: int, repeat: int) -> float:
    """The bare Pinocchio calls of one step [us].

    The controller's model, four RK4 stages, and the logging (momentum, true
    disturbance, end-effector positions).
    """
    (robot, plant, _, _, _, _, _), meas, _ = _record(scenario, steps)
    model, data = robot.model, robot.model.createData()
    pmodel, pdata = plant.model, plant.model.createData()
    nv = robot.nv
    zeros = np.zeros(nv)
    xi = 1e-4 * np.ones(nv)
    frames = robot.frame_ids

    def bare(k: int) -> None:
        m = meas[k]
        pin.crba(model, data, m.q)
        pin.computeCoriolisMatrix(model, data, m.q, m.v)
        for _ in range(4):
            pin.aba(pmodel, pdata, m.q, m.v, zeros)
        for _ in range(3):
            pin.dIntegrate(pmodel, m.q, xi, pin.ArgumentPosition.ARG1)
        for _ in range(4):
            pin.integrate(pmodel, m.q, xi)
        pin.crba(pmodel, pdata, m.q)
        pin.crba(model, data, m.q)
        pin.rnea(model, data, m.q, m.v, zeros)
        pin.forwardKinematics(pmodel, pdata, m.q)
        for f in frames:
            pin.updateFramePlacement(pmodel, pdata, f)

    state = {"k": 0}

    def call() -> None:
        k = state["k"]
        state["k"] = (k + 1) % steps
        bare(k)

    return _median_us(call, steps, repeat)


def _scaling_scenario(base: Scenario, links: int, root: str) -> Scenario:
    """The paper scenario on a robot with ``links`` links per arm, paths at its reach."""
    from .robot import load_robot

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
    q[:2] = base.initial.base_position[:2]
    if root == "planar":
        q[2], q[3] = 1.0, 0.0
    q[robot.nq - robot.n :] = joint_guess
    x = robot.task_position(q)
    p = len(robot.pos_rows)
    from .references import CirclePath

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


def run_benchmark(
    scenario_path: str = "sims/paper.toml",
    *,
    steps: int = 2000,
    repeat: int = 5,
    scaling: bool = True,
) -> dict[str, Any]:
    """Measure the closed loop; see the module docstring for the figures.

    Args:
        scenario_path: Scenario file.
        steps: Control ticks per measurement.
        repeat: Repeats; medians are reported.
        scaling: Also measure 3, 6 and 9 links per arm, planar and spatial.

    Returns:
        The figures [us per control step unless named otherwise].
    """
    kernels.warm_up()
    scenario = load_scenario(scenario_path)
    fast = _loop_costs(scenario, steps, repeat, reference=False)
    ref = _loop_costs(scenario, steps, max(1, repeat // 2), reference=True)
    floor = _floor(scenario, steps, repeat)
    from .simulation import simulate

    rtfs = []
    for _ in range(max(1, repeat // 2)):
        result = simulate(scenario, duration=10.0)
        rtfs.append(result.summary()["real_time_factor"])
    step_fast = fast["model"] + fast["controller"] + fast["observer"] + fast["plant"]
    step_ref = ref["model"] + ref["controller"] + ref["observer"] + ref["plant"]
    rtf = statistics.median(rtfs)
    report: dict[str, Any] = {
        "scenario": scenario_path,
        "machine": f"{platform.machine()} {platform.processor()}".strip(),
        "python": platform.python_version(),
        "pinocchio": pin.__version__,
        "fast_us": fast,
        "reference_us": ref,
        "step_fast_us": step_fast,
        "step_reference_us": step_ref,
        "floor_us": floor,
        "speedup_vs_reference": step_ref / step_fast,
        "ratio_to_floor": step_fast / floor,
        "real_time_factor": rtf,
        "loop_overhead_us": max(1e6 / (1000.0 * rtf) - step_fast, 0.0),
    }
    if scaling:
        rows = []
        for root in ("planar", "free-flyer"):
            for links in (3, 6, 9):
                sc = _scaling_scenario(scenario, links, root)
                costs = _loop_costs(sc, max(steps // 4, 200), max(1, repeat // 2), reference=False)
                rows.append(
                    {
                        "root": root,
                        "links_per_arm": links,
                        "step_us": costs["model"]
                        + costs["controller"]
                        + costs["observer"]
                        + costs["plant"],
                        **{f"{k}_us": v for k, v in costs.items() if k != "controller_total"},
                    }
                )
        report["scaling"] = rows
    return report


def format_report(report: dict[str, Any]) -> str:
    """Human-readable text of :func:`run_benchmark`'s figures.

    Args:
        report: The figures.

    Returns:
        A table as text.
    """
    f, r = report["fast_us"], report["reference_us"]
    lines = [
        f"scenario {report['scenario']} on {report['machine']}, pinocchio {report['pinocchio']}",
        "cost per control step [us]     fast   reference",
    ]
    for key in ("model", "controller", "observer", "plant"):
        lines.append(f"  {key:<26s} {f[key]:8.1f} {r[key]:10.1f}")
    lines += [
        f"  {'step (sum)':<26s} {report['step_fast_us']:8.1f} {report['step_reference_us']:10.1f}",
        f"  {'loop (logging, checks)':<26s} {report['loop_overhead_us']:8.1f}",
        f"floor (bare Pinocchio calls)   {report['floor_us']:8.1f} us",
        f"speed-up over the reference    {report['speedup_vs_reference']:8.2f}x",
        f"ratio to the floor             {report['ratio_to_floor']:8.2f}x",
        f"real-time factor (10 s run)    {report['real_time_factor']:8.2f}x",
    ]
    if "scaling" in report:
        lines.append("scaling             links/arm   step [us]   model  controller  plant")
        for row in report["scaling"]:
            lines.append(
                f"  {row['root']:<18s} {row['links_per_arm']:6d} {row['step_us']:11.1f} "
                f"{row['model_us']:7.1f} {row['controller_us']:10.1f} {row['plant_us']:7.1f}"
            )
    return "\n".join(lines)
