"""Simulation results: arrays at the control ticks, their schema, metrics and files.

A :class:`Result` is written as ``result.npz`` (arrays named as in
:data:`SCHEMA`, plus a JSON ``info`` string) and ``summary.json``; both are
written atomically (a temporary file renamed into place), so an interrupted
write never leaves a truncated file behind.
"""

from __future__ import annotations

import json
import uuid
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import DffsmError
from .files import make_folder, write_atomic

__all__ = [
    "CAPTURE_SCHEMA",
    "POSE_SCHEMA",
    "SCHEMA",
    "Result",
    "ResultError",
    "load_result",
]

#: Array name -> (shape, unit, meaning). N is the number of control ticks.
SCHEMA: dict[str, tuple[str, str, str]] = {
    "t": ("(N,)", "s", "time of each control tick"),
    "q": ("(N, nq)", "m | rad | -", "plant configuration (Pinocchio: base pose, then joints)"),
    "v": ("(N, nv)", "m/s | rad/s", "plant velocity (base twist in the base frame, then dq)"),
    "tau": ("(N, n)", "N m", "joint torques applied over [t, t + h) (after saturation)"),
    "x": ("(N, m)", "m", "actual end-effector positions (plant); a pose task's positions only"),
    "x_des": ("(N, m)", "m", "desired end-effector positions (a pose task's: POSE_SCHEMA)"),
    "delta": ("(N, n)", "N m", "true lumped disturbance M0* ddq + C0* dq - tau (docs/math.md 8.4)"),
    "delta_hat": (
        "(N, n)",
        "N m",
        "observer estimate of delta (zeros, and not in info['outputs'], without an observer)",
    ),
    "theta_hat": ("(N, p)", "m", "kinematic parameter estimate theta_k_hat (p = 0 without one)"),
    "momentum": (
        "(N, nb)",
        "kg m/s | kg m^2/s",
        "plant centroidal momentum: world axes, angular part about the system CoM, linear first; "
        "planar [p_x, p_y, L_z] (constant; docs/math.md 10.1)",
    ),
}


#: The arrays a pose task's result adds (docs/pose.md). E is the number of end effectors.
POSE_SCHEMA: dict[str, tuple[str, str, str]] = {
    "R": (
        "(N, E, 3, 3)",
        "-",
        "actual end-effector rotations, world frame (plant); planar (N, E, 2, 2), the yaw's",
    ),
    "R_des": ("(N, E, 3, 3)", "-", "desired end-effector rotations (planar (N, E, 2, 2))"),
}


#: The arrays a capture's result adds (docs/capture.md). E is the number of end effectors.
CAPTURE_SCHEMA: dict[str, tuple[str, str, str]] = {
    "target_q": (
        "(N, 7)", "m | -", "target pose: CoM position, then quaternion (w, x, y, z), world",
    ),
    "target_v": (
        "(N, 6)", "m/s | rad/s", "target twist: CoM velocity, then angular velocity, world",
    ),
    "grasp_force": (
        "(N, E, 3)", "N",
        "force of the target on each tool (pad contact, then the grasp weld), world, at the "
        "start of each period",
    ),
    "tool_distance": ("(N, E)", "m", "distance of each tool point from its handle"),
    "tool_speed": ("(N, E)", "m/s", "speed of each tool point relative to its handle"),
    "robot_momentum": (
        "(N, nb)", "kg m/s | kg m^2/s",
        "the robot's own centroidal momentum (contact and the grasp change it); momentum is "
        "then the whole system's, robot and target",
    ),
}  # fmt: skip

#: Every optional group of arrays: a result holds all of a group or none.
_GROUPS = {"pose": POSE_SCHEMA, "capture": CAPTURE_SCHEMA}


class ResultError(DffsmError):
    """A results folder or file that cannot be read.

    Attributes:
        path: The folder or file.
    """

    def __init__(self, message: str, path: str) -> None:
        """Keep the path beside the message, for a caller to act on without parsing it."""
        super().__init__(message)
        self.path = path


@dataclass
class Result:
    """One closed-loop run, sampled at the control ticks.

    Attributes:
        t: Tick times (N) [s].
        q: Plant configurations (N, nq).
        v: Plant velocities (N, nv) [m/s, rad/s].
        tau: Applied joint torques (N, n) [N m].
        x: Actual end-effector positions (N, m) [m]; a pose task's positions only
            (its rotations are :attr:`R`).
        x_des: Desired end-effector positions (N, m) [m].
        delta: True lumped disturbance (N, n) [N m].
        delta_hat: Observer estimate (N, n) [N m].
        theta_hat: Kinematic parameter estimate (N, p) [m].
        momentum: Plant centroidal momentum, world axes, about the system CoM (N, nb)
            [kg m/s, kg m^2/s].
        info: Metadata: ``robot``, ``end_effectors``, ``ee_dim`` (task rows per
            end effector), ``joint_names``, ``controller``, ``seed``,
            ``transient`` [s], ``scenario`` (fully resolved), ``loop``
            (``"fused"`` for :mod:`dffsm.simulation.fused`, else ``"objects: <why>"``),
            ``loop_s`` [s] (the control loop alone), ``wall_time`` [s] (the
            loop and putting the result together), ``startup_s`` [s] (model
            building and kernel loading, before both), ``kernels_s`` [s] (the
            part of it spent loading, or on a first run compiling, the
            kernels), ``diverged`` (a message, when the run stopped early or
            failed a self-check), ``stopped`` (a message, when a part of the run
            raised or it was interrupted), ``save_id`` (set when saved, the same in
            ``summary.json``: a folder whose two files differ is half written),
            ``log_every`` (ticks per logged sample),
            ``simulated_time`` [s] (the ticks run, times the period), ``events``
            (singularity and joint-limit notices,
            :func:`dffsm.simulation.monitor.arm_events`) and ``robot_file``
            (``path``: the robot file, absolute; ``sha256``: the hash of its
            URDF text, xacro expanded).
        folder: The folder it was read from (:func:`load_result`; empty for a new
            run): a re-load finds a robot file copied along with the result there.
        R: A pose task's actual end-effector rotations (N, E, 3, 3), planar
            (N, E, 2, 2); None for a position task.
        R_des: The desired rotations, shaped as ``R``; None for a position task.
        target_q: A capture's target pose (N, 7) [m, -]; None without a target
            (:data:`CAPTURE_SCHEMA`, like the next four).
        target_v: Its twist (N, 6) [m/s, rad/s].
        grasp_force: The target's force on each tool (N, E, 3) [N].
        tool_distance: Each tool's distance from its handle (N, E) [m].
        tool_speed: Each tool's speed relative to its handle (N, E) [m/s].
        robot_momentum: The robot's own momentum (N, nb); :attr:`momentum` is then
            the whole system's.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    x: np.ndarray
    x_des: np.ndarray
    delta: np.ndarray
    delta_hat: np.ndarray
    theta_hat: np.ndarray
    momentum: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)
    folder: str = ""
    R: np.ndarray | None = None
    R_des: np.ndarray | None = None
    target_q: np.ndarray | None = None
    target_v: np.ndarray | None = None
    grasp_force: np.ndarray | None = None
    tool_distance: np.ndarray | None = None
    tool_speed: np.ndarray | None = None
    robot_momentum: np.ndarray | None = None

    def arrays(self) -> dict[str, np.ndarray]:
        """Every array the result holds by name: :data:`SCHEMA`'s, then the optional groups'.

        Returns:
            Name -> array (the result's own, not copies).
        """
        out = {name: getattr(self, name) for name in SCHEMA}
        for group in _GROUPS.values():
            out.update({k: getattr(self, k) for k in group if getattr(self, k) is not None})
        return out

    def rows(self, keep: np.ndarray) -> Result:
        """The result at some of its samples (a time window, say), with the same info.

        Args:
            keep: A boolean mask over the samples, or their indices.

        Returns:
            A new result; the arrays are copies.
        """
        arrays = {name: np.asarray(a)[keep] for name, a in self.arrays().items()}
        return Result(**arrays, info=dict(self.info), folder=self.folder)

    @property
    def n_ee(self) -> int:
        """As many as ``info["end_effectors"]`` names; 2 (a dual arm) when it names none."""
        return len(self.info.get("end_effectors", ())) or 2

    @property
    def ee_dim(self) -> int:
        """Task rows per end effector (2 planar, 3 spatial)."""
        return int(self.info.get("ee_dim", self.x.shape[1] // self.n_ee))

    @property
    def outputs(self) -> tuple[str, ...]:
        """What the controller estimated: ``"delta_hat"`` (an observer), ``"theta_hat"``.

        Results written before this was recorded count as having both.
        """
        return tuple(self.info.get("outputs", ("delta_hat", "theta_hat")))

    def error_norms(self) -> np.ndarray:
        """``||x - x_d||`` per end effector over time (N, n_ee) [m]: the position error."""
        err = (self.x - self.x_des).reshape(len(self.t), self.n_ee, self.ee_dim)
        return np.asarray(np.linalg.norm(err, axis=2))

    def orientation_errors(self) -> np.ndarray | None:
        """The angle of ``R_d' R`` per end effector over time (N, n_ee) [rad], in [0, pi].

        Returns:
            The angles, or None for a position task.
        """
        if self.R is None or self.R_des is None:
            return None
        rel = np.swapaxes(self.R_des, -1, -2) @ self.R
        if rel.shape[-1] == 2:
            return np.asarray(np.abs(np.arctan2(rel[..., 1, 0], rel[..., 0, 0])))
        from .numerics.so3 import rotation_vectors

        w = rotation_vectors(np.ascontiguousarray(rel.reshape(-1, 9), dtype=float))
        return np.asarray(np.linalg.norm(w, axis=1)).reshape(rel.shape[:2])

    def summary(self) -> dict[str, Any]:
        """Metrics of the run (what ``summary.json`` holds).

        Returns:
            A JSON-ready dict; lengths [m], torques [N m], times [s].
        """
        e = self.error_norms()
        transient = float(self.info.get("transient", 0.0))
        after = self.t >= transient
        if not after.any():
            after = np.ones_like(self.t, dtype=bool)
        names = list(self.info.get("end_effectors", [f"ee{i}" for i in range(self.n_ee)]))
        dd = np.linalg.norm(self.delta - self.delta_hat, axis=1)
        duration = float(self.t[-1] - self.t[0]) if len(self.t) > 1 else 0.0
        h = float(self.info.get("control_period", 0.0))
        wall = float(self.info.get("wall_time", float("nan")))
        # with log_every > 1 the log's span is not the run's
        simulated = float(self.info.get("simulated_time", duration + h))
        out: dict[str, Any] = {
            "tracking_error_m": _error_figures(e, after, names),
            "transient_s": transient,
            "max_abs_tau_Nm": float(np.abs(self.tau).max()),
            "observer_error_Nm": {
                "final": float(dd[-1]),
                "mean": float(dd.mean()),
                "mean_after_transient": float(dd[after].mean()),
                "delta_norm_mean": float(np.linalg.norm(self.delta, axis=1).mean()),
            },
            "max_abs_momentum": float(np.abs(self.momentum).max()),
            **self._motion_summary(),
            "simulated_time_s": simulated,
            "wall_time_s": wall,
            "startup_s": float(self.info.get("startup_s", float("nan"))),
            "kernels_s": float(self.info.get("kernels_s", float("nan"))),
            "real_time_factor": simulated / wall if wall > 0 else float("nan"),
            "loop_s": float(self.info.get("loop_s", float("nan"))),
            "steps": len(self.t),
        }
        angles = self.orientation_errors()
        if angles is not None:
            out["orientation_error_rad"] = _error_figures(angles, after, names)
        if "capture" in self.info:
            out["capture"] = self.info["capture"]
        out["outputs"] = list(self.outputs)
        keys = ("controller", "loop", "seed", "robot", "robot_file", "diverged", "stopped",
                "events", "events_not_listed", "log_every", "versions")  # fmt: skip
        for key in (*keys, "scenario"):
            if key in self.info:
                out[key] = self.info[key]
        return out

    def _motion_summary(self) -> dict[str, Any]:
        """The momentum (its start and how constant it stayed) and the base drift."""
        h = self.momentum
        h0 = h[0]
        change = float(np.abs(h - h0).max())
        size = float(np.linalg.norm(h0))
        planar = h.shape[1] == 3
        p = self.q[:, :2] if planar else self.q[:, :3]
        if planar:
            yaw = np.unwrap(np.arctan2(self.q[:, 3], self.q[:, 2]))
            turn = np.abs(yaw - yaw[0])
        else:  # angle of R_0' R(t) from the quaternions (x, y, z, w)
            dots = np.abs(self.q[:, 3:7] @ self.q[0, 3:7])
            turn = 2.0 * np.arccos(np.clip(dots, 0.0, 1.0))
        moved = np.linalg.norm(p - p[0], axis=1)
        return {
            "momentum": {
                "frame": "world axes, angular part about the system CoM",
                "layout": "[p_x, p_y, L_z]" if planar else "[p_x, p_y, p_z, L_x, L_y, L_z]",
                "unit": "kg m/s | kg m^2/s",
                "initial": h0.tolist(),
                "max_change": change,
                "max_change_rel": change / size if size > 0 else None,
            },
            "base_drift": {
                "position_final_m": float(moved[-1]),
                "position_max_m": float(moved.max()),
                "attitude_final_rad": float(turn[-1]),
                "attitude_max_rad": float(turn.max()),
            },
        }

    def save(self, folder: str | Path, summary: Mapping[str, Any] | None = None) -> list[Path]:
        """Write ``result.npz`` and ``summary.json`` into ``folder`` atomically.

        Args:
            folder: Output folder (created if missing).
            summary: What :meth:`summary` returns, if the caller has it already
                (it reads every sample: 20 ms for a 60 s run).

        Returns:
            The files written.

        Raises:
            OutputError: If the folder or a file cannot be written (nothing
                partial is left behind).
        """
        folder = make_folder(folder)
        # one id in both files: a reader tells a folder whose two files come from two saves
        self.info["save_id"] = uuid.uuid4().hex
        arrays: dict[str, Any] = dict(self.arrays())
        arrays["info"] = np.array(json.dumps(self.info, default=_json_default))
        npz = folder / "result.npz"

        def write_npz(fh: Any) -> None:
            # stored, not deflated: float logs shrink by a fifth only, and zlib took 1.6 s of
            # a 60 s run's 2.7 s (np.savez: 0.1 s); np.load reads both
            np.savez(fh, **arrays)

        # the summary first: if it cannot be made, neither file is touched
        made = dict(self.summary() if summary is None else summary)
        made["save_id"] = self.info["save_id"]
        text = json.dumps(made, indent=2, default=_json_default) + "\n"
        path = folder / "summary.json"
        # the old summary goes once the new arrays are whole, before they take the name:
        # stopped anywhere, the folder holds one whole result (result.npz is complete
        # without its summary, which is drawn from it), never the arrays of one save
        # beside the summary of another; a failed write leaves the old files as they were
        write_atomic(npz, write_npz, binary=True, stale=(path,))
        write_atomic(path, lambda fh: fh.write(text))
        return [npz, path]


def load_result(folder: str | Path) -> Result:
    """Read a result written by :meth:`Result.save`.

    Args:
        folder: The results folder (or its ``result.npz``).

    Returns:
        The result.

    Raises:
        ResultError: If there is no readable result there.
    """
    folder = Path(folder)
    npz = folder if folder.suffix == ".npz" else folder / "result.npz"
    if not npz.is_file():
        raise ResultError(
            f"no result in {folder}: {npz.name} is missing (write one with `dffsm run`)",
            str(folder),
        )
    try:
        _check_sizes(npz)
        with np.load(npz, allow_pickle=False) as data:
            missing = [name for name in SCHEMA if name not in data]
            if missing:
                raise ResultError(f"{npz} lacks arrays {missing}", str(npz))
            arrays = {name: data[name] for name in SCHEMA}
            for group in _GROUPS.values():
                arrays.update({name: data[name] for name in group if name in data})
            info = json.loads(str(data["info"])) if "info" in data else {}
    except ResultError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error,
            RuntimeError, NotImplementedError, MemoryError) as exc:  # fmt: skip
        # truncated, empty, or not an npz at all; a pickled array (allow_pickle) is ValueError
        why = str(exc) or type(exc).__name__
        message = f"{npz} is not a readable result ({why}); rerun to write it"
        raise ResultError(message, str(npz)) from exc
    _check_arrays(arrays, info, npz)
    _check_info(info, arrays, npz)
    _check_summary(info, npz.parent / "summary.json", npz)
    return Result(**arrays, info=info, folder=str(npz.parent.resolve()))


#: The most a deflated member may expand: zlib's limit is about 1032 to 1.
_DEFLATE_RATIO = 1100


def _check_sizes(npz: Path) -> None:
    """Refuse an array whose header claims more data than its file can hold, before reading it.

    ``np.load`` allocates what a header says; a cut or hostile file claiming 10^11 rows
    would end in a MemoryError (or the out-of-memory killer), not in this error. The
    bound is the member's bytes as they lie in the file (the zip's own size fields can
    lie too): all of them for a stored member, zlib's largest ratio for a deflated one.
    """
    on_disk = npz.stat().st_size
    with zipfile.ZipFile(npz) as archive:
        for member in archive.infolist():
            if member.header_offset + member.compress_size > on_disk:
                raise ResultError(
                    f"{npz}: {member.filename} reaches past the end of the file; the file is "
                    "cut or not a result; rerun to write it", str(npz),
                )  # fmt: skip
            stored = member.compress_type == zipfile.ZIP_STORED
            room = member.compress_size * (1 if stored else _DEFLATE_RATIO)
            with archive.open(member) as fh:
                major, _ = np.lib.format.read_magic(fh)
                read = (np.lib.format.read_array_header_1_0 if major == 1
                        else np.lib.format.read_array_header_2_0)  # fmt: skip
                shape, _, dtype = read(fh)
                claimed = int(np.prod(shape, dtype=object)) * dtype.itemsize
                if claimed > min(room, member.file_size):
                    raise ResultError(
                        f"{npz}: {member.filename} claims {claimed} bytes of data in "
                        f"{member.compress_size}; the file is cut or not a result; rerun to "
                        "write it", str(npz),
                    )  # fmt: skip


def _check_arrays(arrays: Mapping[str, np.ndarray], info: object, npz: Path) -> None:
    """Refuse arrays that are not :data:`SCHEMA`'s (and a pose result's :data:`POSE_SCHEMA`'s)."""
    if not isinstance(info, dict):
        raise ResultError(f"{npz}: its info is not a JSON object; rerun to write it", str(npz))
    for kind, group in _GROUPS.items():
        held = [name for name in group if name in arrays]
        if held and len(held) != len(group):
            missing = ", ".join(name for name in group if name not in held)
            every = "both" if len(group) == 2 else f"all of {', '.join(group)}"
            raise ResultError(
                f"{npz} holds {held[0]} without {missing}: a {kind} result has {every}; "
                "rerun to write it",
                str(npz),
            )
    t = arrays["t"]
    if t.ndim != 1:
        raise ResultError(f"{npz}: t has shape {t.shape}, expected (N,)", str(npz))
    for name, a in arrays.items():
        if not np.issubdtype(a.dtype, np.floating):
            raise ResultError(f"{npz}: {name} holds {a.dtype}, expected floats", str(npz))
        if name in POSE_SCHEMA:
            k = a.shape[-1] if a.ndim == 4 else 0
            named = info.get("end_effectors")
            n_ee = len(named) if isinstance(named, list) and named else (a.shape[1:2] or (0,))[0]
            ok = a.ndim == 4 and a.shape[:3] == (t.size, n_ee, k) and k in (2, 3)
            if not ok:
                shape = POSE_SCHEMA[name][0].replace("N", str(t.size))
                raise ResultError(f"{npz}: {name} has shape {a.shape}, expected {shape}", str(npz))
        elif name in CAPTURE_SCHEMA:
            want = CAPTURE_SCHEMA[name][0].count(",") + 1
            if a.ndim != want or a.shape[0] != t.size:
                shape = CAPTURE_SCHEMA[name][0].replace("N", str(t.size))
                raise ResultError(f"{npz}: {name} has shape {a.shape}, expected {shape}", str(npz))
        elif name != "t" and (a.ndim != 2 or a.shape[0] != t.size):
            shape = SCHEMA[name][0].replace("N", str(t.size))
            raise ResultError(f"{npz}: {name} has shape {a.shape}, expected {shape}", str(npz))


#: The info keys readers take as numbers (``float()``): a number each, when present.
_INFO_NUMBERS = ("transient", "control_period", "wall_time", "startup_s", "kernels_s", "loop_s",
                 "simulated_time")  # fmt: skip
#: The info keys readers take as tables (``.get()``): a JSON object each, when present.
_INFO_TABLES = ("scenario", "capture", "robot_file")


def _check_info(info: Mapping[str, Any], arrays: Mapping[str, np.ndarray], npz: Path) -> None:
    """Refuse an info whose keys the readers use do not fit its arrays (types and lengths).

    The figures split ``x`` by ``end_effectors`` and ``ee_dim``, label joints with
    ``joint_names`` and group them by ``arm_joints``; a wrong one would end in a
    traceback deep in a plot, so it is refused here, named, with what was expected.
    """

    def refuse(key: str, expected: str) -> None:
        value = json.dumps(info[key], default=str)
        value = value if len(value) <= 40 else value[:37] + "..."
        raise ResultError(f"{npz}: info[{key!r}] is {value}, expected {expected}; rerun to "
                          "write it", str(npz))  # fmt: skip

    def number(value: object) -> bool:
        return isinstance(value, (int, float)) and not isinstance(value, bool)

    def integer(value: object) -> bool:
        return isinstance(value, int) and not isinstance(value, bool)

    def strings(value: object) -> bool:
        return isinstance(value, list) and all(isinstance(v, str) for v in value)

    m, n = arrays["x"].shape[1], arrays["tau"].shape[1]
    names = info.get("end_effectors")
    if "end_effectors" in info and not (strings(names) and names):
        refuse("end_effectors", "a list of end-effector names")
    n_ee = len(names) if names else 2  # none named: a dual arm (Result.n_ee)
    ee_dim = info.get("ee_dim", m // n_ee)
    if "ee_dim" in info and (not integer(ee_dim) or ee_dim not in (2, 3)):
        refuse("ee_dim", "2 (planar) or 3 (task rows per end effector)")
    if n_ee * ee_dim != m:
        which = ", ".join(names) if names else "none named: 2"
        raise ResultError(
            f"{npz}: x has {m} columns, not {ee_dim} task rows for each of the info's end "
            f"effectors ({which}); rerun to write it", str(npz),
        )  # fmt: skip
    for name in ("R", "grasp_force", "tool_distance", "tool_speed"):
        if name in arrays and arrays[name].shape[1] != n_ee:
            raise ResultError(f"{npz}: {name} has {arrays[name].shape[1]} end effectors, the "
                              f"info {n_ee}; rerun to write it", str(npz))  # fmt: skip
    joints = info.get("joint_names", [])
    if "joint_names" in info and not (strings(joints) and len(joints) <= n):
        refuse("joint_names", f"a list of at most {n} joint names (tau has {n} columns)")
    groups = info.get("arm_joints")
    if "arm_joints" in info and not (
        isinstance(groups, list) and all(isinstance(g, list) for g in groups)
        and all(integer(j) and 0 <= j < n for g in groups for j in g)
    ):  # fmt: skip
        refuse("arm_joints", f"lists of joint indices in 0..{n - 1}, one per arm")
    outputs = info.get("outputs", [])
    if "outputs" in info and not (strings(outputs) and set(outputs) <= {"delta_hat", "theta_hat"}):
        refuse("outputs", "a list of 'delta_hat', 'theta_hat'")
    for key in _INFO_NUMBERS:
        if key in info and not number(info[key]):
            refuse(key, "a number")
    if "log_every" in info and not (integer(info["log_every"]) and info["log_every"] >= 1):
        refuse("log_every", "an integer >= 1")
    for key in _INFO_TABLES:
        if key in info and not isinstance(info[key], dict):
            refuse(key, "a JSON object")


def _check_summary(info: Mapping[str, Any], path: Path, npz: Path) -> None:
    """Refuse a folder whose ``summary.json`` was written by another save than its arrays."""
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return  # no summary (or not ours): the arrays stand alone
    mine = info.get("save_id")
    theirs = summary.get("save_id") if isinstance(summary, dict) else None
    if mine is not None and theirs is not None and mine != theirs:
        raise ResultError(
            f"{npz.parent}: result.npz and summary.json come from two different saves (a run "
            "was stopped while writing, or two wrote at once); rerun into this folder",
            str(npz.parent),
        )


def _error_figures(e: np.ndarray, after: np.ndarray, names: list[str]) -> dict[str, Any]:
    """RMS, max and final of each end effector's error, over the run and after the transient."""
    return {
        name: {
            "rms": _rms(e[:, i]),
            "max": float(e[:, i].max()),
            "rms_after_transient": _rms(e[after, i]),
            "max_after_transient": float(e[after, i].max()),
            "final": float(e[-1, i]),
        }
        for i, name in enumerate(names)
    }


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


def _json_default(obj: object) -> object:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, Mapping):
        return dict(obj)
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")
