"""docs/scenario-keys.md: every scenario and sweep key documented, and the file up to date."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from dffsm import scenario_keys as sk
from dffsm.scenario import TOP_LEVEL

DOC = Path(__file__).resolve().parents[1] / "docs/scenario-keys.md"


def test_every_key_has_a_meaning_and_a_type():
    keys = sk.scenario_keys() + sk.sweep_keys()
    undocumented = [f"{k.table}.{k.name}" for k in keys if not k.meaning]
    assert undocumented == []
    untyped = [f"{k.table}.{k.name}: {k.type}" for k in keys if "[" in k.type or "|" in k.type]
    assert untyped == []


def test_every_table_of_a_scenario_is_covered():
    documented = {"name", *sk.SCENARIO_TABLES, "paths", "disturbance", *sk.PARAM_TABLES}
    assert documented == set(TOP_LEVEL)
    for table, cls in sk.SCENARIO_TABLES.items():
        names = {k.name for k in sk.scenario_keys() if k.table == table}
        assert names == {f.name for f in dataclasses.fields(cls) if f.init}


def test_a_field_without_an_attributes_entry_shows_up():
    @dataclasses.dataclass(frozen=True)
    class Gains:
        """Gains.

        Attributes:
            kp: Stiffness [1/s^2], written
                over two lines.
        """

        kp: float = 1.0
        kd: float = 2.0

    docs = sk.attribute_docs(Gains)
    assert docs == {"kp": "Stiffness [1/s^2], written over two lines."}
    keys = list(sk._keys("t", Gains))
    assert [(k.name, k.unit, k.default, bool(k.meaning)) for k in keys] == [
        ("kp", "1/s^2", "1.0", True),
        ("kd", "-", "2.0", False),
    ]


def test_the_committed_reference_is_up_to_date():
    assert DOC.read_text() == sk.markdown(), (
        "docs/scenario-keys.md is stale: python -m dffsm.scenario_keys > docs/scenario-keys.md"
    )
