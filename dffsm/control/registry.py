"""The one registry of names: controllers, observers and adaptive laws.

Scenario validation, the CLI's help, the sweep, the tuner, the benchmark and
the smoke tests read the names from here, and nowhere else. A built-in is an
:class:`Entry`: where its class lives (imported on use) and the keyword
arguments it is made with. A user's class is named in a scenario instead of a
built-in, as ``"path/to/file.py:Class"`` (relative to the scenario file) or
``"package.module:Class"``; :func:`resolve` loads either.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from ..exceptions import DffsmError, UnknownNameError

__all__ = [
    "ADAPTIVE_LAWS",
    "CONTROLLERS",
    "FAMILIES",
    "OBSERVERS",
    "Entry",
    "PluginError",
    "is_plugin_spec",
    "names",
    "resolve",
]


class PluginError(DffsmError):
    """A plug-in that cannot be loaded or does not implement its interface.

    Attributes:
        spec: The plug-in as the scenario names it (``"file.py:Class"``, ...).
        kind: The family (``"controller"``, ``"observer"``, ``"adaptive law"``).
    """

    def __init__(self, kind: str, spec: str, problem: str) -> None:
        """Name the family, the spec and the problem."""
        super().__init__(f"{kind} {spec!r}: {problem}")
        self.kind = kind
        self.spec = spec


@dataclass(frozen=True)
class Entry:
    """A built-in member of a family.

    Attributes:
        name: The registry name (what a scenario writes).
        target: ``"module:Class"`` of the implementing class, imported on use.
        summary: One line for the CLI's help and the docs.
        options: Keyword arguments the class is made with for this name (e.g.
            the ADSC's ``observer`` and ``adapt``), on top of the scenario's.
    """

    name: str
    target: str
    summary: str
    options: Mapping[str, Any] = field(default_factory=dict)

    def load(self) -> type:
        """The implementing class.

        Returns:
            The class.
        """
        module, _, cls = self.target.partition(":")
        return getattr(importlib.import_module(module), cls)


def _family(*entries: Entry) -> Mapping[str, Entry]:
    return MappingProxyType({e.name: e for e in entries})


_ADSC = "dffsm.control.controllers.adsc:AdscController"

#: Controllers by name.
CONTROLLERS = _family(
    Entry(
        "adsc-smdo",
        _ADSC,
        "ADSC with the sliding-mode observer and kinematic adaptation (the paper)",
        {"observer": "smdo", "adapt": True},
    ),
    Entry("adsc", _ADSC, "ADSC with kinematic adaptation, no observer", {"observer": "none"}),
    Entry(
        "adsc-smdo-fixed",
        _ADSC,
        "ADSC with the observer, kinematic adaptation off",
        {"observer": "smdo", "adapt": False},
    ),
    Entry(
        "ct-pd",
        "dffsm.control.controllers.ct_pd:ComputedTorquePD",
        "task-space computed torque + PD on the nominal model",
    ),
    Entry(
        "adsc-smdo-momentum",
        _ADSC,
        "the paper's ADSC + SMDO feeding the momentum's task drift forward (docs/math.md 10.5)",
        {"observer": "smdo", "adapt": True, "momentum_feedforward": True},
    ),
    Entry(
        "ct-pd-momentum",
        "dffsm.control.controllers.ct_pd:ComputedTorquePD",
        "computed torque + PD with the momentum's task drift in its velocity estimate",
        {"momentum_feedforward": True},
    ),
)

#: Disturbance observers by name (``"none"``: run without one).
OBSERVERS = _family(
    Entry(
        "smdo",
        "dffsm.control.observers.smdo:SlidingModeObserver",
        "sliding-mode disturbance observer on the nominal reduced model (the paper)",
    ),
)

#: Adaptive laws of the ADSC's kinematic estimate by name.
ADAPTIVE_LAWS = _family(
    Entry(
        "sigma",
        "dffsm.control.laws:SigmaModification",
        "gamma_k (Y_k' z_1 - mu_k theta_hat): leakage toward zero (the paper)",
    ),
    Entry(
        "e-modification",
        "dffsm.control.laws:EModification",
        "gamma_k (Y_k' z_1 - mu_k ||z_1|| (theta_hat - theta_hat(0))): leakage toward the "
        "prior, scaled by the error",
    ),
    Entry(
        "projection",
        "dffsm.control.laws:BoxProjection",
        "gamma_k Y_k' z_1, projected onto a box of half-width `bound` [m] around theta_hat(0)",
    ),
    Entry(
        "composite",
        "dffsm.control.laws:CompositeLaw",
        "gamma_k Y_k' z_1 + gamma_p (theta_ls - theta_hat): pulled toward the regularised "
        "least-squares fit of the end-effector displacements so far, leaking toward the prior",
    ),
)

#: Each family by the word the messages use for it.
FAMILIES: Mapping[str, Mapping[str, Entry]] = MappingProxyType(
    {"controller": CONTROLLERS, "observer": OBSERVERS, "adaptive law": ADAPTIVE_LAWS}
)


def names(kind: str) -> tuple[str, ...]:
    """The registered names of a family.

    Args:
        kind: ``"controller"``, ``"observer"`` or ``"adaptive law"``.

    Returns:
        The names, in registry order.
    """
    return tuple(FAMILIES[kind])


def is_plugin_spec(spec: str) -> bool:
    """Whether ``spec`` names a user's class (``"file.py:Class"``, ``"module:Class"``).

    Args:
        spec: A registry name or a plug-in spec.

    Returns:
        True for a plug-in spec.
    """
    return ":" in spec


def resolve(kind: str, spec: str, base: Path | None = None) -> tuple[type, Mapping[str, Any]]:
    """The class a scenario names, and the options its registry entry adds.

    Args:
        kind: The family (a key of :data:`FAMILIES`).
        spec: A registered name, ``"path/to/file.py:Class"`` or ``"package.module:Class"``.
        base: The folder a relative file path is taken from (the scenario's).

    Returns:
        ``(cls, options)``; a plug-in's options are empty.

    Raises:
        UnknownNameError: If ``spec`` is neither registered nor a plug-in spec.
        PluginError: If the file, module or class cannot be loaded.
    """
    family = FAMILIES[kind]
    if not isinstance(spec, str):
        raise UnknownNameError(kind, repr(spec), list(family))
    if spec in family:
        entry = family[spec]
        return entry.load(), entry.options
    if not is_plugin_spec(spec):
        raise UnknownNameError(kind, spec, [*family, "path/to/file.py:Class", "module:Class"])
    where, _, name = spec.rpartition(":")
    if not where or not name.isidentifier():
        raise PluginError(kind, spec, "write 'path/to/file.py:Class' or 'package.module:Class'")
    if where.endswith(".py") or "/" in where or "\\" in where:
        module = _load_file(kind, spec, Path(where) if base is None else base / where)
    else:
        try:
            module = importlib.import_module(where)
        except ImportError as exc:
            raise PluginError(kind, spec, f"cannot import module {where!r}: {exc}") from exc
        except Exception as exc:  # the module's own code failed on import
            why = f"{type(exc).__name__}: {exc}"
            raise PluginError(kind, spec, f"importing module {where!r} failed: {why}") from exc
    cls = getattr(module, name, None)
    if not isinstance(cls, type):
        found = sorted(k for k, v in vars(module).items() if isinstance(v, type) and k[0] != "_")
        raise PluginError(
            kind, spec, f"no class {name!r} in {where}; classes there: {', '.join(found) or 'none'}"
        )
    return cls, {}


def _load_file(kind: str, spec: str, path: Path) -> Any:
    """Import a plug-in's Python file as a module of its own (named after its path)."""
    try:
        path = path.resolve()
        if not path.exists():
            raise PluginError(kind, spec, f"file {path} does not exist")
        if not path.is_file():
            raise PluginError(kind, spec, f"{path} is not a file")
        text = path.read_bytes()
    except OSError as exc:  # a name too long, no permission, ...
        raise PluginError(kind, spec, f"cannot read {path}: {exc.strerror or exc}") from exc
    # the content in the key: a file edited between two runs in one session is read anew
    digest = hashlib.sha1(str(path).encode() + b"\0" + text).hexdigest()[:12]
    stem = "".join(c if c.isalnum() or c == "_" else "_" for c in path.stem)
    key = f"dffsm_plugin_{digest}_{stem}"
    if key in sys.modules:
        return sys.modules[key]
    module_spec = importlib.util.spec_from_file_location(key, path)
    if module_spec is None or module_spec.loader is None:
        raise PluginError(kind, spec, f"{path} is not a Python file")
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[key] = module
    try:
        module_spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[key]
        raise PluginError(
            kind, spec, f"importing {path} failed: {type(exc).__name__}: {exc}"
        ) from exc
    return module
