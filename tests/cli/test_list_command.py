"""``dffsm list`` and the help name every member of the registry."""

from __future__ import annotations

import re

import pytest

from dffsm import registry


def test_registry_names_feed_the_cli_help(capsys):
    from dffsm.cli import main

    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = re.sub(r"-\s+", "-", capsys.readouterr().out)  # argparse wraps at hyphens
    for name in registry.names("controller"):
        assert name in text


def test_the_list_command_prints_every_registered_name(capsys):
    import json

    from dffsm.cli import main

    assert main(["list"]) == 0
    text = capsys.readouterr().out
    for family in registry.FAMILIES.values():
        for name, entry in family.items():
            assert name in text and entry.summary in text
    assert main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == set(registry.FAMILIES) and set(data["controller"]) == set(
        registry.names("controller")
    )
