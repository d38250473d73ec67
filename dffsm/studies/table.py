"""``sweep.csv``: one row per run, its sampled values and its metrics.

CSV, as a few hundred rows need no columnar format and every tool reads it;
floats are written with ``repr``, so they read back exactly.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..files import write_atomic
from .errors import SweepError
from .spec import SweepSpec

__all__ = ["load_table", "write_table"]


def write_table(spec: SweepSpec, out: Path, records: Sequence[Mapping[str, Any]]) -> None:
    """Write ``sweep.csv`` (atomically).

    Args:
        spec: The sweep (its parameters are the value columns).
        out: The sweep folder.
        records: The runs' records, in row order.
    """
    columns = _columns(spec, records)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for rec in records:
        flat = {**rec, **rec["values"], **rec["metrics"]}
        writer.writerow([_cell(flat.get(c)) for c in columns])
    text = buf.getvalue()
    write_atomic(out / "sweep.csv", lambda fh: fh.write(text))


def load_table(out: str | Path) -> list[dict[str, Any]]:
    """Read a sweep's ``sweep.csv``.

    Args:
        out: The sweep folder.

    Returns:
        One dict per run; numbers as int or float, empty cells as None.

    Raises:
        SweepError: If there is no table.
    """
    path = Path(out) / "sweep.csv"
    if not path.is_file():
        raise SweepError(str(out), "has no sweep.csv (run the sweep first)")
    with path.open(newline="") as fh:
        return [{k: _parse_cell(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def _columns(spec: SweepSpec, records: Sequence[Mapping[str, Any]]) -> list[str]:
    metrics: list[str] = []
    for rec in records:
        for key in rec["metrics"]:
            if key not in metrics:
                metrics.append(key)
    head = ["run_id", "sample", "controller", "seed", "status"]
    return (
        head
        + [p.name for p in spec.parameters]
        + metrics
        + ["run_time_s", "diverged_at_s", "error"]
    )


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return str(value)


def _parse_cell(text: str) -> Any:
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text
