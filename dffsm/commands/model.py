"""The ``info``, ``check``, ``export-mjcf`` and ``list`` commands: robots and the registry."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from dataclasses import asdict
from typing import TYPE_CHECKING

from .. import registry
from ..exceptions import DffsmError

if TYPE_CHECKING:
    from ..model.robot import FreeFloatingRobot

__all__ = ["check", "export_mjcf", "info", "list_registry"]


def _xacro_pairs(items: Sequence[str]) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise DffsmError(f"--arg takes NAME=VALUE, got {item!r}")
        out[key] = value
    return out


def _locks(items: Sequence[str]) -> dict[str, float | None]:
    """``--lock NAME`` (as the default locks) or ``--lock NAME=VALUE`` [rad or m], repeatable."""
    pairs: dict[str, float | None] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            pairs[name] = float(value) if sep else None
        except ValueError:
            raise DffsmError(f"--lock takes NAME or NAME=VALUE, got {item!r}") from None
    return pairs


def _load(args: argparse.Namespace) -> tuple[FreeFloatingRobot, str]:
    """The robot of ``info``/``export-mjcf``, and how its end effectors were chosen."""
    from ..exceptions import EndEffectorError
    from ..model.robot import load_robot

    given = tuple(s for s in args.end_effectors.split(",") if s) or None
    kwargs = {
        "root": args.root,
        "task": getattr(args, "task", "position"),
        "xacro_args": _xacro_pairs(args.arg) or None,
        "locked_joints": _locks(args.lock),
        "keep_joints": tuple(args.keep),
        "repair_inertia": args.repair_inertia,
    }
    try:
        return load_robot(args.robot, end_effectors=given, **kwargs), ""
    except EndEffectorError as exc:
        if exc.given or exc.suggestion is None:
            raise
        # no names and no a_ee/b_ee, but one leaf per arm: those are the tools
        robot = load_robot(args.robot, end_effectors=exc.suggestion, **kwargs)
        return robot, " (not given: the leaf frame of each arm; --end-effectors to choose)"


def info(args: argparse.Namespace) -> int:
    """``dffsm info``: describe a robot and check its reduced model.

    Args:
        args: The parsed command line.

    Returns:
        Exit status: 0.
    """
    from ..model.identities import self_check
    from ..model.locking import load_notes
    from ..model.root import root_note
    from ..model.tools import tool_frame_candidates

    robot, ee_note = _load(args)
    check = self_check(robot, samples=args.samples, seed=args.seed)
    theta_note = _theta_note(robot)
    if args.json:
        report = {
            "source": robot.source,
            "root": robot.root,
            "root_chosen": root_note(args.root, str(args.robot)),
            "task": robot.task,
            "dof": {"base": robot.nb, "arms": robot.n, "task": robot.m},
            "joints": list(robot.joint_names),
            "bodies": [{"name": b.name, "joint": b.joint, "mass_kg": b.mass} for b in robot.bodies],
            "end_effectors": list(robot.end_effectors),
            "locked": [
                {"joint": j.name, "value": None if j.value != j.value else j.value,
                 "reason": j.reason}
                for j in robot.locked
            ],
            "repaired": [asdict(fix) for fix in robot.repairs],
            "tool_frames": tool_frame_candidates(robot.model),
            "total_mass_kg": robot.total_mass,
            "self_check": asdict(check),
        }
        print(json.dumps(report, indent=2))
        return 0
    print(f"robot        {robot.source}")
    chosen = root_note(args.root, str(args.robot))
    print(f"root joint   {robot.root} ({robot.nb} base DoF; {chosen})")
    print(f"task         {robot.task} ({robot.m} rows)")
    print(f"arm joints   {robot.n}: {', '.join(robot.joint_names)}")
    print(f"end effectors {', '.join(robot.end_effectors)}{ee_note}")
    for line in load_notes(robot.locked, robot.repairs):
        print(line)
    print("bodies")
    for b in robot.bodies:
        print(f"  {b.name:<28s} {b.mass:10.4f} kg   (joint {b.joint})")
    print(f"total mass   {robot.total_mass:.4f} kg")
    print(f"kinematic parameters theta_k: {theta_note}")
    print(f"self-checks on {check.samples} random states (seed {args.seed}), worst residual:")
    rows = [
        ("M symmetry (relative)", check.symmetry, ""),
        ("M smallest eigenvalue", check.min_eigenvalue, "kg m^2"),
        ("dM/dt - 2C skew (relative, FD)", check.skew, ""),
        ("M ddq + C dq - tau vs aba", check.aba, "N m"),
        ("J dq - dx/dt (FD)", check.jacobian, "m/s"),
        ("base momentum of T dq", check.momentum, "kg m/s | kg m^2/s"),
        ("Y_k theta_k - x_dot", check.regressor, "m/s"),
        ("J_hat(theta_k) - J", check.j_hat, ""),
    ]
    for label, value, unit in rows:
        shown = f"{value:10.3e} {unit}" if value == value else "       n/a (no theta_k, above)"
        print(f"  {label:<34s} {shown}")
    return 0


def _theta_note(robot: FreeFloatingRobot) -> str:
    """The size of ``theta_k``, or why there is none."""
    from ..exceptions import UnsupportedJointError

    try:
        return str(robot.kinematic_parameters().size)
    except UnsupportedJointError as exc:
        return f"n/a: {exc}"


def check(args: argparse.Namespace) -> int:
    """``dffsm check``: a scenario's start points, reach, conditioning and limits.

    Args:
        args: The parsed command line.

    Returns:
        Exit status: 0, or 1 if a problem was found.
    """
    from ..scenario import load_scenario
    from ..simulation.preflight import check_scenario, format_check

    scenario = load_scenario(args.scenario)
    if args.duration is not None:
        scenario = scenario.with_control(duration=args.duration)
    report = check_scenario(scenario, samples=args.samples)
    print(format_check(report))
    return 1 if report.problems else 0


def export_mjcf(args: argparse.Namespace) -> int:
    """``dffsm export-mjcf``: write a robot as MJCF.

    Args:
        args: The parsed command line.

    Returns:
        Exit status of the export.
    """
    from ..model.mjcf import export_mjcf_command

    robot, ee_note = _load(args)
    if ee_note:
        print(f"end effectors {', '.join(robot.end_effectors)}{ee_note}")
    return export_mjcf_command(robot, args.output)


def list_registry(args: argparse.Namespace) -> int:
    """``dffsm list``: every family's registered members, with the summary of each.

    Args:
        args: The parsed command line.

    Returns:
        Exit status: 0.
    """
    families = {
        kind: {name: entry.summary for name, entry in family.items()}
        for kind, family in registry.FAMILIES.items()
    }
    if args.json:
        print(json.dumps(families, indent=2))
        return 0
    width = max(len(name) for family in families.values() for name in family)
    for kind, family in families.items():
        print(f"{kind}s:")
        for name, summary in family.items():
            print(f"  {name:<{width}s}  {summary}")
    print('or a plug-in of one\'s own: "path/to/file.py:Class" (relative to the scenario) or')
    print('"package.module:Class"; see docs/extending.md')
    return 0
