"""The module paths of dffsm before the subpackage layout, kept as aliases.

``import dffsm.robot`` still works and gives the very module now at
``dffsm.model.robot`` (so its private names are there too), with one
:class:`DeprecationWarning` per old name.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings
from collections.abc import Sequence
from types import ModuleType
from typing import Any

__all__ = ["MOVED", "install"]

#: Old module path -> new module path.
MOVED = {
    "dffsm.robot": "dffsm.model.robot",
    "dffsm.description": "dffsm.model.description",
    "dffsm.kinematics": "dffsm.model.kinematics",
    "dffsm.checks": "dffsm.model.checks",
    "dffsm.mjcf": "dffsm.model.mjcf",
    "dffsm.controllers": "dffsm.control.controllers",
    "dffsm.controllers.adsc": "dffsm.control.controllers.adsc",
    "dffsm.controllers.ct_pd": "dffsm.control.controllers.ct_pd",
    "dffsm.controllers.base": "dffsm.control.controllers.base",
    "dffsm.observers": "dffsm.control.observers",
    "dffsm.observers.smdo": "dffsm.control.observers.smdo",
    "dffsm.observers.base": "dffsm.control.observers.base",
    "dffsm.plant": "dffsm.simulation.plant",
    "dffsm.mujoco_plant": "dffsm.simulation.mujoco_plant",
    "dffsm.integrators": "dffsm.simulation.integrators",
    "dffsm.fastloop": "dffsm.simulation.fused",
    "dffsm.simulation.fastloop": "dffsm.simulation.fused",
    "dffsm.sweep": "dffsm.studies.sweep",
    "dffsm.tune": "dffsm.studies.tune",
    "dffsm.bench": "dffsm.studies.bench",
    "dffsm.viz": "dffsm.playback.viz",
    "dffsm.plots": "dffsm.playback.plots",
}


class _Alias(importlib.abc.Loader):
    """Loads an old name as the module at its new path."""

    def __init__(self, new: str) -> None:
        self.new = new

    def create_module(self, spec: Any) -> ModuleType:
        """The module at its new path (the import system then sets its ``__spec__``)."""
        warnings.warn(
            f"{spec.name} has moved to {self.new}; import it from there",
            DeprecationWarning,
            stacklevel=2,
        )
        module = importlib.import_module(self.new)
        self._real_spec = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run (the module ran under its new name); give it back its own spec."""
        module.__spec__ = self._real_spec
        module.__loader__ = getattr(self._real_spec, "loader", None)


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> Any:
        new = MOVED.get(fullname)
        if new is None:
            return None
        return importlib.util.spec_from_loader(fullname, _Alias(new))


def install() -> None:
    """Put the alias finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())
