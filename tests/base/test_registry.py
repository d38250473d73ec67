"""The registry of names and plug-in loading: unknown names, bad specs, unreadable files."""

from __future__ import annotations

import pytest

import dffsm
from dffsm import registry
from dffsm.exceptions import UnknownNameError
from dffsm.plugins import PluginError


def test_registry_resolve_refuses_unknown_names_and_bad_specs():
    with pytest.raises(UnknownNameError, match="no controller named 'pid'"):
        registry.resolve("controller", "pid")
    with pytest.raises(PluginError, match="write 'path/to/file.py:Class'"):
        registry.resolve("controller", "file.py:")
    cls, options = registry.resolve("controller", "adsc")
    assert cls is dffsm.control.AdscController and options["observer"] == "none"


@pytest.mark.parametrize(
    "where, match",
    [
        ("./sub", "is not a file"),
        ("x" * 300 + ".py", "File name too long"),
        ("nope.py", "does not exist"),
    ],
)
def test_plugin_paths_that_cannot_be_read(tmp_path, where, match):
    (tmp_path / "sub").mkdir()
    with pytest.raises(PluginError, match=match):
        registry.resolve("controller", f"{where}:Mine", tmp_path)


def test_a_module_plugin_that_fails_on_import(tmp_path, monkeypatch):
    (tmp_path / "broken_plugin_mod.py").write_text("raise KeyError('boom')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(PluginError, match="importing module 'broken_plugin_mod' failed: KeyError"):
        registry.resolve("controller", "broken_plugin_mod:Mine")
