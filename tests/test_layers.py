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
    ["wlcli.errors", "wlcli.paths", "wlcli._gym", "wlcli._numba_cache", "wlcli.config", "wlcli.timing"],
    ["wlcli.world", "wlcli.agents", "wlcli.selection", "wlcli.results.stats"],
    ["wlcli.learning", "wlcli.settings", "wlcli.recipe"],
    ["wlcli.families", "wlcli.peers"],
    ["wlcli.experiment", "wlcli.results", "wlcli.problems"],
    ["wlcli.cli", "wlcli.__main__"],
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
