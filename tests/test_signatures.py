"""Functions of more than five parameters take the rest by keyword (issue 35, "Names that say one thing").

A call `f(a, b, c, d, e, f, g)` says nothing of what its sixth and seventh arguments are, and a
reordered signature goes on running with its arguments swapped; a `*` after the natural first few
makes every caller name them. Exempt: the files of compiled code (`COMPILED`: numba kernels take no
keyword-only arguments) and `cli/` (typer calls its commands by keyword).
"""

from __future__ import annotations

import ast
from pathlib import Path

import wlcli
from wlcli._numba_cache import COMPILED

MAX_POSITIONAL = 5
EXEMPT = ("cli/",)
PACKAGE = Path(wlcli.__file__).parent


def positional(node: ast.FunctionDef | ast.AsyncFunctionDef) -> list[str]:
    """The parameters a caller may pass by position, self and cls not counted."""
    return [a.arg for a in node.args.posonlyargs + node.args.args if a.arg not in ("self", "cls")]


def too_many(source: str, where: str) -> list[str]:
    """'where:line name (n positional: a, b, ...)' for each function of `source` over MAX_POSITIONAL."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            names = positional(node)
            if len(names) > MAX_POSITIONAL:
                out.append(f"{where}:{node.lineno} {node.name} ({len(names)} positional: {', '.join(names)})")
    return out


def test_the_scan_counts_what_a_caller_may_pass_by_position():
    source = (
        "def six(a, b, c, d, e, f): ...\n"
        "def starred(a, b, c, d, e, *, f, g): ...\n"
        "def only(a, b, c, /, d, e, f=1): ...\n"
        "class K:\n"
        "    def method(self, a, b, c, d, e): ...\n"
        "    @classmethod\n"
        "    def make(cls, a, b, c, d, e, f): ...\n"
        "def outer():\n"
        "    def inner(a, b, c, d, e, f, *rest, **named): ...\n"
    )
    found = too_many(source, "x.py")
    assert [f.split()[1] for f in found] == ["six", "only", "make", "inner"]
    assert found[0] == "x.py:1 six (6 positional: a, b, c, d, e, f)"


def test_no_function_of_the_package_takes_more_than_five_positional_parameters():
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) > 50  # the package, not an empty folder
    found = []
    for path in files:
        rel = path.relative_to(PACKAGE).as_posix()
        if rel in COMPILED or rel.startswith(EXEMPT):
            continue
        found += too_many(path.read_text(), rel)
    assert not found, (
        f"{len(found)} functions take more than {MAX_POSITIONAL} parameters by position; put a `*` after the "
        f"natural first few (or bundle those that travel together) and name them at every call:\n  "
        + "\n  ".join(found)
    )
