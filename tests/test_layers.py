"""The import graph of wlcli/ goes one way: no circle, and no layer imports one above it (docs/layers.md)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "wlcli"


def _modules() -> dict[str, Path]:
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """Every wlcli module `name` imports, at the top or inside a function."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("wlcli"):
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in MODULES else node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("wlcli"))
    found.discard(name)
    return {m for m in found if m in MODULES}


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _cycle() -> list[str] | None:
    """One import circle, as the list of modules around it, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for d in sorted(GRAPH[m]):
            if state.get(d) == 1:
                return stack[stack.index(d) :] + [d]
            if d not in state and (found := visit(d)):
                return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(GRAPH):
        if m not in state and (found := visit(m)):
            return found
    return None


def test_the_walk_sees_the_imports_it_should():
    # the walk itself: a known edge at the top, and one inside a function
    assert "wlcli.learning" in GRAPH["wlcli.families.tabular"]
    assert "wlcli.families.fullspace.methods" in GRAPH["wlcli.experiment.collection"]


def test_there_is_no_import_circle():
    assert _cycle() is None, " -> ".join(_cycle())


LAYERS = [
    ["wlcli.errors", "wlcli.paths", "wlcli._gym", "wlcli._numba_cache", "wlcli.config", "wlcli.timing"]
    + ["wlcli.defaults"],
    ["wlcli.world", "wlcli.agents", "wlcli.selection", "wlcli.results.stats"],
    ["wlcli.learning", "wlcli.settings", "wlcli.recipe"],
    ["wlcli.families", "wlcli.peers", "wlcli.problems"],
    ["wlcli.experiment", "wlcli.results"],
    ["wlcli.cli", "wlcli.__main__", "wlcli._warm"],
]
"""Lowest first; a module may import its own layer and the ones below."""


def _layer(module: str) -> int:
    best = None
    for i, prefixes in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and (best is None or len(p) > best[1]):
                best = (i, len(p))
    if best is None:
        raise AssertionError(f"{module} is in no layer of LAYERS")
    return best[0]


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m != "wlcli"))
def test_no_module_imports_a_layer_above_its_own(module):
    up = sorted(d for d in GRAPH[module] if d != "wlcli" and _layer(d) > _layer(module))
    assert not up, f"{module} (layer {_layer(module)}) imports {up} from above"


HOUSE = (
    "wlcli.world",
    "wlcli.agents.collection",
    "wlcli.families",
    "wlcli.learning",
    "wlcli.config",
    "wlcli.selection.hand_coded",
    "wlcli.selection.hand_coded_plus",
    "wlcli.selection.agent_hierarchy",
)
"""The house robot's world, agents, programs, loops and settings."""


def _reached(module: str) -> set[str]:
    """Every module `module` imports, directly or through others."""
    seen, todo = set(), [module]
    while todo:
        for d in GRAPH[todo.pop()]:
            if d not in seen:
                seen.add(d)
                todo.append(d)
    return seen


@pytest.mark.parametrize("module", ["wlcli.problems", "wlcli.selection.arbiters", "wlcli.agents.tables",
                                    "wlcli.agents.layout", "wlcli.agents.nets", "wlcli.selection.memory"]
                         + sorted(m for m in MODULES if m.startswith("wlcli.problems.")))  # fmt: skip
def test_the_methods_and_the_problem_interface_reach_nothing_of_the_house(module):
    # Issue 36: a method's rules and the problem interface take their sizes from a problem's layout, so
    # none of them imports the house robot, even through another module (its problem is assembled
    # above them, wlcli/experiment/house_problem.py).
    house = sorted(m for m in _reached(module) if any(m == h or m.startswith(h + ".") for h in HOUSE))
    assert not house, f"{module} reaches {house}"


def test_the_house_reach_check_sees_the_house():
    assert "wlcli.world.engine" in _reached("wlcli.experiment.house_problem")
