"""docs/notebooks.md, run headless: its cells in order, each one's last expression displayed."""

from __future__ import annotations

import ast
import os
import re
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("meshcat")
IPython = pytest.importorskip("IPython")

ROOT = Path(__file__).resolve().parents[2]
RECIPE = ROOT / "docs" / "notebooks.md"


class _Events:
    def register(self, *args: object) -> None:
        pass


class ZMQInteractiveShell:
    """Stands for Jupyter's kernel shell: what `in_notebook` looks for."""

    events = _Events()  # where pyplot, when imported, hooks its redraws


def cells() -> list[str]:
    return re.findall(r"```python\n(.*?)```", RECIPE.read_text(), flags=re.S)


def run_cell(source: str, namespace: dict[str, Any]) -> Any:
    """Run a cell as Jupyter does: statements, then the value of a last expression."""
    tree = ast.parse(source)
    last = tree.body.pop() if tree.body and isinstance(tree.body[-1], ast.Expr) else None
    exec(compile(tree, "<cell>", "exec"), namespace)
    if last is None:
        return None
    return eval(compile(ast.Expression(last.value), "<cell>", "eval"), namespace)


def test_notebook_recipe(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # the recipe writes under out/, relative to the repository: here, under tmp_path
    (tmp_path / "sims").symlink_to(ROOT / "sims")
    (tmp_path / "robots").symlink_to(ROOT / "robots")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(IPython, "get_ipython", lambda: ZMQInteractiveShell())
    namespace: dict[str, Any] = {}
    shown = [run_cell(cell, namespace) for cell in cells()]
    assert len(shown) == 6
    rms, png, svg, animation, viewer, closed = shown
    assert 0 < rms < 0.1  # [m]
    assert png.data.startswith(b"\x89PNG") and "<svg" in svg.data
    html = animation._repr_html_()
    assert html.startswith("<iframe srcdoc=") and "dffsm-payload" in html
    # the live viewer returned at once (a notebook's cell must not hang) and is served
    assert (
        viewer._repr_html_()
        == f'<iframe src="{viewer.url}" style="width: 100%; height: 520px; border: 0"></iframe>'
    )
    assert closed is None and not viewer.running
    assert "meshcat viewer: http://127.0.0.1:" in capsys.readouterr().out
    assert sorted(os.listdir(tmp_path / "out" / "notebook"))[:3] == [
        "base.png",
        "errors.png",
        "errors.svg",
    ]
