"""A sweep folder's log of runs: one JSON record per finished run, and ``sweep.json``.

A record is written atomically as its run finishes, so an interrupted sweep
loses only the runs under way; ``sweep.json`` holds the sweep's fingerprint
(a resumed sweep must be the same sweep) and the timing of each invocation.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..files import make_folder, write_atomic
from .errors import SweepError
from .runs import RunTask
from .scenario_files import export_record
from .spec import SweepSpec

__all__ = [
    "RECORD_KEYS",
    "done_runs",
    "export_run",
    "folder_state",
    "load_records",
    "read_json",
    "valid_record",
    "write_json",
    "write_record",
]


def _runs_dir(out: Path) -> Path:
    return out / "runs"


def read_json(path: Path) -> dict[str, Any] | None:
    """A JSON object from a file.

    Args:
        path: The file.

    Returns:
        The object, or None if the file is missing, unreadable or not an object.
    """
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def write_json(path: Path, data: Any) -> None:
    """Write JSON atomically (NumPy scalars and paths as plain values).

    Args:
        path: The file.
        data: The object.
    """
    text = json.dumps(data, indent=1, default=_json_default) + "\n"
    write_atomic(path, lambda fh: fh.write(text))


def _json_default(obj: object) -> object:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def folder_state(spec: SweepSpec, out: Path, resume: bool) -> dict[str, Any]:
    """Check an output folder against the sweep, and make the state to write to ``sweep.json``.

    Args:
        spec: The sweep.
        out: The output folder (it may not exist yet).
        resume: Whether the folder's records are to be kept and completed.

    Returns:
        The state, with the earlier invocations when resuming.

    Raises:
        SweepError: If the folder holds another sweep, or runs without ``resume``,
            or runs but no ``sweep.json``.
    """
    finger = spec.fingerprint()
    state_path = out / "sweep.json"
    state = read_json(state_path) if state_path.exists() else None
    runs = list(_runs_dir(out).glob("*.json")) if _runs_dir(out).is_dir() else []
    if state is not None and resume:
        old = state.get("fingerprint", {})
        if old.get("hash") != finger["hash"]:
            changed = [k for k in finger if k != "hash" and old.get(k) != finger[k]]
            raise SweepError(
                str(out),
                "holds another sweep; it differs in: "
                + (", ".join(changed) or "its fingerprint")
                + " (only samples may change on --resume)",
                value=changed,
            )
    elif runs and not resume:
        raise SweepError(
            str(out),
            f"already holds {len(runs)} run records; pass --resume to finish that sweep "
            "or choose another --out",
            value=len(runs),
        )
    elif runs and state is None:
        raise SweepError(str(out), "holds run records but no sweep.json: not a sweep folder")
    invocations = list(state.get("invocations", [])) if state and resume else []
    return {
        "format": 1,
        "source": spec.source,
        "samples": spec.samples,
        "worst": spec.worst,
        "fingerprint": finger,
        "invocations": invocations,
    }


#: What every record holds (:func:`~dffsm.studies.runs.execute`, and the sweep's fingerprint).
RECORD_KEYS = ("run_id", "sample", "controller", "seed", "values", "status", "error",
               "metrics", "run_time_s", "scenario", "fingerprint")  # fmt: skip


def valid_record(rec: Any, run_id: str, fingerprint: str | None = None) -> bool:
    """Whether a record read back is a whole record of that run (of that sweep).

    A record is written atomically, but a disk that filled up, a copy cut
    short or a hand edit can still leave one that is not.

    Args:
        rec: What :func:`read_json` returned.
        run_id: The run the file is named after.
        fingerprint: The sweep's fingerprint hash (None: not checked).

    Returns:
        True if it has every key, names that run, and (if given) the fingerprint.
    """
    return (
        isinstance(rec, dict)
        and all(key in rec for key in RECORD_KEYS)
        and rec["run_id"] == run_id
        and isinstance(rec["metrics"], dict)
        and isinstance(rec["values"], dict)
        and (fingerprint is None or rec["fingerprint"] == fingerprint)
    )


def done_runs(out: Path, fingerprint: str | None = None) -> tuple[set[str], list[Path]]:
    """The runs that have a valid record, and the record files that are not valid.

    Creates the folder of records if missing.

    Args:
        out: The sweep folder.
        fingerprint: The sweep's fingerprint hash (None: not checked).

    Returns:
        ``(run ids, bad files)``: a bad file's run is to be redone (its new
        record replaces the file).
    """
    runs_dir = make_folder(_runs_dir(out))
    done, bad = set(), []
    for path in sorted(runs_dir.glob("*.json")):
        if valid_record(read_json(path), path.stem, fingerprint):
            done.add(path.stem)
        else:
            bad.append(path)
    return done, bad


def write_record(out: Path, rec: dict[str, Any]) -> None:
    """Write one run's record (atomically: a record on disk is a finished run).

    Args:
        out: The sweep folder.
        rec: The record (:func:`~dffsm.studies.runs.execute`).
    """
    write_json(_runs_dir(out) / f"{rec['run_id']}.json", rec)


def load_records(out: Path, tasks: Sequence[RunTask]) -> list[dict[str, Any]]:
    """The records of the sweep's tasks that exist, in task order.

    Args:
        out: The sweep folder.
        tasks: The sweep's runs.

    Returns:
        The records.
    """
    runs_dir = _runs_dir(out)
    records = []
    for task in tasks:
        rec = read_json(runs_dir / f"{task.run_id}.json")
        if rec is not None and valid_record(rec, task.run_id):
            records.append(rec)
    return records


def export_run(out: str | Path, run_id: str, path: str | Path, make_parent: bool = False) -> Path:
    """Write the resolved scenario of any run of a sweep, to replay it with ``dffsm run``.

    Args:
        out: The sweep folder.
        run_id: The run (``"00017-adsc"``, as in ``sweep.csv``).
        path: The TOML file to write.
        make_parent: Create the file's folder (``replays/`` in the sweep folder) once the
            run is known to be the sweep's.

    Returns:
        The path written.

    Raises:
        SweepError: If the folder has no such run.
    """
    out = Path(out)
    known = sorted(p.stem for p in _runs_dir(out).glob("*.json"))
    # only an id the sweep lists: a path in it must not reach outside the folder
    rec = read_json(_runs_dir(out) / f"{run_id}.json") if run_id in known else None
    if rec is None:
        raise SweepError(
            str(out),
            f"has no run {run_id!r}; runs: "
            + (", ".join(known[:6]) + (", ..." if len(known) > 6 else "") or "(none)"),
            value=run_id,
        )
    if make_parent:
        make_folder(Path(path).parent)
    header = (
        f"Run {rec['run_id']} of the sweep in {out} (sample {rec['sample']}, seed {rec['seed']}, "
        f"{rec['status']})."
    )
    return export_record(rec, Path(path), header)
