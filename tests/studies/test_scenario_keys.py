"""docs/scenario-keys.md: every scenario and sweep key documented, and the file up to date."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from dffsm import registry
from dffsm.scenario import CORE_TABLES
from dffsm.scenario.members import member_tables
from dffsm.studies import keys as sk

DOC = Path(__file__).resolve().parents[2] / "docs/scenario-keys.md"


def test_every_key_has_a_meaning_and_a_type():
    keys = sk.scenario_keys() + sk.sweep_keys()
    undocumented = [f"{k.table}.{k.name}" for k in keys if not k.meaning]
    assert undocumented == []
    untyped = [f"{k.table}.{k.name}: {k.type}" for k in keys if "[" in k.type or "|" in k.type]
    assert untyped == []


def test_every_table_of_a_scenario_is_covered():
    """The core tables, every member's table and every path and disturbance type."""
    tables = {k.table.split(" (")[0] for k in sk.scenario_keys()}
    free = set(registry.FAMILIES[f].plugin_table for f in registry.FAMILIES) - {""}
    documented = {"name", *tables, *free}
    assert {"paths", "disturbance"} <= documented
    assert set(CORE_TABLES) | set(member_tables()) <= documented | {"name"}
    for table, cls in sk.CORE.items():
        names = {k.name for k in sk.scenario_keys() if k.table == table}
        assert names == {f.name for f in dataclasses.fields(cls) if f.init}
    for kind in registry.PATHS:
        assert any(k.table == f'paths (type = "{kind}")' for k in sk.scenario_keys())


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
        "docs/scenario-keys.md is stale: python -m dffsm.studies.keys > docs/scenario-keys.md"
    )
