"""``dffsm info`` and ``dffsm export-mjcf`` on a robot file: how its root and tools were chosen."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import get_robot

from dffsm.cli import main


@pytest.fixture(scope="module")
def tools_urdf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The paper robot as a file whose tools are named left_tool and right_tool."""
    text = get_robot("paper").urdf.replace("a_ee", "left_tool").replace("b_ee", "right_tool")
    path = tmp_path_factory.mktemp("tools") / "planar_tools.urdf"
    path.write_text(text)
    return path


def test_info_says_how_the_root_and_tools_were_chosen(tools_urdf, capsys, tmp_path):
    assert main(["info", str(tools_urdf), "--samples", "2"]) == 0
    out = capsys.readouterr().out
    assert "planar (3 base DoF; the default for a file: every arm joint turns" in out
    assert "end effectors left_tool, right_tool (not given: the leaf frame of each arm" in out
    xml = tmp_path / "tools.xml"
    assert main(["export-mjcf", str(tools_urdf), "-o", str(xml)]) == 0
    assert 'site name="left_tool"' in xml.read_text()
