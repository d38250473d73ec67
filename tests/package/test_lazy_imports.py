"""Lazy imports: ``import dffsm`` loads no numba, SciPy, matplotlib or Pinocchio until used."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import dffsm

ROOT = Path(__file__).resolve().parents[2]


def test_imports_are_lazy() -> None:
    code = (
        "import sys, dffsm, dffsm.cli\n"
        "heavy = ('numba', 'scipy.linalg', 'matplotlib', 'pinocchio')\n"
        "print([m for m in heavy if m in sys.modules])\n"
        "print(dffsm.viz.__name__, dffsm.simulate.__module__, 'numba' in sys.modules)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    ).stdout.splitlines()
    assert out == ["[]", "dffsm.playback.viz dffsm.simulation.runner True"]
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        dffsm.nonsense  # noqa: B018


def test_importing_dffsm_does_not_import_numba():
    code = "import dffsm, sys; assert 'numba' not in sys.modules, 'numba imported'"
    subprocess.run([sys.executable, "-c", code], check=True)
