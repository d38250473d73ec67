"""The sweep report: a sweep of one parameter is tabulated by it."""

from __future__ import annotations

from dffsm.studies import report
from dffsm.studies.report import one_swept_parameter


def test_a_sweep_of_one_parameter_tabulates_it():
    records = [
        {"controller": c, "values": {"initial.momentum.2": v}, "status": s, "diverged_at_s": at,
         "metrics": {"rms_m": e, "simulated_s": 60.0}, "scenario": {"control": {"transient": 20.0}}}
        for c, v, s, at, e in [
            ("a", 0.0, "ok", None, 1e-3), ("a", 0.5, "diverged", 31.25, 2e-2),
            ("b", 0.0, "ok", None, 2e-3), ("b", 0.5, "ok", None, 3e-3),
        ]
    ]  # fmt: skip
    assert one_swept_parameter(records) == ("initial.momentum.2", [0.0, 0.5])
    lines = report._by_parameter(records)
    assert "| 0 | 1 | 2 |" in lines
    assert "| 0.5 | stopped at 31.2 s | 3 |" in lines
