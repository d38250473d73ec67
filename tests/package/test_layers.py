"""The layers of docs/architecture.md hold: each imports only the layers below it, and no cycles.

Read from the sources with ``ast``: every import, at module level or inside a
function, except those under ``if TYPE_CHECKING:`` (annotations only). The
registry's targets are strings, imported on use: they are not edges.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "dffsm"

#: The layers, bottom first; a unit is a top-level module or subpackage of dffsm.
LAYERS = [
    # the base: errors, parameters, the registry of names, files, compiled math
    {"exceptions", "params", "registry", "plugins", "files", "toml_files", "measurement",
     "numerics", "_lazy", "_stderr", "_cache", "_jit", "_codegen"},
    # what a run is made of: peers that know nothing of each other
    {"model", "paths", "orientations", "disturbances", "results", "scenario"},
    # what reacts to a run's readings: the controllers, a capture's target
    {"control", "target"},
    # what controls the robot once it holds the target: both of the above, on the closed chain
    {"detumble"},
    {"simulation"},
    {"playback"},
    {"studies"},
    {"commands", "cli"},
]  # fmt: skip
RANK = {unit: i for i, layer in enumerate(LAYERS) for unit in layer}
#: The layers whose units may import each other: the base's small modules, the command line.
OPEN = {0, len(LAYERS) - 1}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path) -> list[tuple[str, int, bool]]:
    """``(module imported, line, at module level)`` of every runtime import of dffsm."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    typing_only: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            typing_only |= {id(sub) for sub in ast.walk(node)}
    top_level = {id(node) for node in tree.body} | {
        id(sub) for node in tree.body if not isinstance(node, (ast.FunctionDef, ast.ClassDef,
                                                              ast.AsyncFunctionDef))
        for sub in ast.walk(node)
    }  # fmt: skip
    out = []
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join([*base, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            if not target.startswith("dffsm"):
                continue
            targets = [f"{target}.{a.name}" for a in node.names] if not node.module else [target]
            out += [(t, node.lineno, id(node) in top_level) for t in targets]
        elif isinstance(node, ast.Import):
            out += [(a.name, node.lineno, id(node) in top_level) for a in node.names
                    if a.name.startswith("dffsm")]  # fmt: skip
    return out


def _unit(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "dffsm"


EDGES = [
    (_module_name(p), target, line, top)
    for p in sorted(PACKAGE.rglob("*.py"))
    for target, line, top in _imports(p)
]


def test_every_unit_has_a_layer():
    units = {_unit(m) for m, *_ in EDGES} | {_unit(t) for _, t, *_ in EDGES}
    assert units - {"dffsm", "__version__"} <= set(RANK)


def test_each_layer_imports_only_the_layers_below_it():
    wrong = []
    for module, target, line, _ in EDGES:
        a, b = _unit(module), _unit(target)
        if "dffsm" in (a, b) or "__version__" in (a, b) or a == b:
            continue
        if RANK[b] > RANK[a] or (RANK[a] == RANK[b] and RANK[a] not in OPEN):
            wrong.append(f"{module}:{line} imports {target}")
    assert wrong == []


def _modules() -> set[str]:
    return {_module_name(p) for p in PACKAGE.rglob("*.py")}


def test_no_module_level_import_cycles():
    modules = _modules()
    graph: dict[str, set[str]] = defaultdict(set)
    for module, target, _, top in EDGES:
        if not top:
            continue
        # "from .pkg import name" names a module when there is one, else the package
        while target not in modules and "." in target:
            target = target.rpartition(".")[0]
        if target != module:
            graph[module].add(target)
    cycles = []
    state: dict[str, int] = {}

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt) :] + [nxt] if nxt in stack else [node, nxt]
                # a package importing its own submodules (its __init__) is no cycle
                if not all(c.startswith(cycle[0]) for c in cycle):
                    cycles.append(" -> ".join(cycle))
            elif nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
    assert cycles == []


@pytest.mark.parametrize("module", ["dffsm", "dffsm.scenario", "dffsm.registry"])
def test_reading_names_and_scenarios_loads_no_heavy_library(module):
    import subprocess
    import sys

    code = (
        f"import sys, {module}; heavy = [m for m in ('numba', 'pinocchio', 'scipy', "
        "'matplotlib') if m in sys.modules]; assert not heavy, heavy"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
