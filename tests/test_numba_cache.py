"""The numba cache's key: exactly the files compiled code is made of; old cache folders pruned."""

from __future__ import annotations

import ast
import dis
import importlib
import os
import re
import shutil
import subprocess
import sys
import time
import types
from pathlib import Path

import pytest

import wlcli
from wlcli import _numba_cache
from wlcli._numba_cache import COMPILED, KEEP_DAYS, KEEP_NEWEST, configure, prune, source_digest

PACKAGE = Path(wlcli.__file__).resolve().parent
DAY = 86400


def _copy(tmp_path) -> Path:
    dest = tmp_path / "wlcli"
    shutil.copytree(PACKAGE, dest, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", "*.so"))
    return dest


def test_an_edit_to_a_compiled_file_changes_the_key_and_one_to_any_other_file_does_not(tmp_path):
    pkg = _copy(tmp_path)
    key = source_digest(pkg)
    others = sorted({p.relative_to(pkg).as_posix() for p in pkg.rglob("*.py")} - set(COMPILED))
    assert {"config.py", "errors.py", "timing.py", "world/engine.py", "cli/app.py"} <= set(others)
    for edited in others:
        (pkg / edited).write_text((pkg / edited).read_text() + "\nX = 1  # changed\n")
    assert source_digest(pkg) == key
    for edited in COMPILED:
        path = pkg / edited
        original = path.read_text()
        path.write_text(original + "\n# changed\n")
        assert source_digest(pkg) != key, edited
        path.write_text(original)
    assert source_digest(pkg) == key
    (pkg / "world" / "kernels.py").unlink()  # a listed file gone changes the key, and hashing still works
    assert source_digest(pkg) != key


# --- the proof that COMPILED is exactly what compiled code is made of ------------------------------
def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _ours(obj) -> str | None:
    """The file (relative to the package) of a module of ours, else None."""
    f = getattr(obj, "__file__", None)
    return (
        Path(f).resolve().relative_to(PACKAGE).as_posix() if f and Path(f).resolve().is_relative_to(PACKAGE) else None
    )


class _Walk:
    """Every file of ours that can change what numba compiles, with why.

    numba compiles a function from its bytecode; what it takes from outside the function is what
    the bytecode loads from the module's globals (LOAD_GLOBAL, then LOAD_ATTR on a module), its
    closure and its defaults: functions it calls or inlines (compiled in their turn) and values it
    freezes into the code. A value's files are those whose top level binds it: the module that
    assigns it (and the values its right-hand side reads), or that imports it, and the module it
    was imported from."""

    def __init__(self):
        self.why: dict[str, set[str]] = {}
        self._bindings: dict[str, dict] = {}
        self._seen: set = set()

    def need(self, module, why: str) -> None:
        if (f := _ours(module)) is not None:
            self.why.setdefault(f, set()).add(why)

    def bindings(self, module) -> dict:
        """name -> [('from', module name, name) | ('set', names read, (name, attr) read)] at top level."""
        if module.__name__ not in self._bindings:
            out: dict = {}

            def walk(body):
                for node in body:
                    if isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)) and node.value is not None:
                        inner = list(ast.walk(node.value))
                        names = {n.id for n in inner if isinstance(n, ast.Name)}
                        attrs = {
                            (n.value.id, n.attr)
                            for n in inner
                            if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
                        }
                        for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
                            for n in ast.walk(target):
                                if isinstance(n, ast.Name):
                                    out.setdefault(n.id, []).append(("set", names, attrs))
                    elif isinstance(node, ast.ImportFrom) and node.level == 0:
                        for a in node.names:
                            out.setdefault(a.asname or a.name, []).append(("from", node.module, a.name))
                    elif isinstance(node, (ast.If, ast.Try, ast.With, ast.For)):
                        for part in (node.body, getattr(node, "orelse", []), getattr(node, "finalbody", [])):
                            walk(part)
                        for handler in getattr(node, "handlers", []):
                            walk(handler.body)

            walk(ast.parse(Path(module.__file__).read_text()).body)
            self._bindings[module.__name__] = out
        return self._bindings[module.__name__]

    def value(self, module, name: str, why: str) -> None:
        """The top-level `name` of `module` is read by compiled code."""
        if _ours(module) is None or (module.__name__, name) in self._seen:
            return
        self._seen.add((module.__name__, name))
        self.need(module, why)
        for binding in self.bindings(module).get(name, []):
            if binding[0] == "from":
                source = sys.modules.get(binding[1])
                if isinstance(getattr(source, binding[2], None), types.ModuleType):
                    self.need(getattr(source, binding[2]), why)
                elif source is not None:
                    self.value(source, binding[2], f"{why} <- {binding[1]}.{binding[2]}")
            else:
                for n in binding[1]:
                    v = vars(module).get(n)
                    if isinstance(v, types.ModuleType):
                        for base, attr in binding[2]:
                            if base == n:
                                self.value(v, attr, f"{why} <- {n}.{attr}")
                    elif n in vars(module):
                        self.value(module, n, f"{why} <- {n}")

    def function(self, py, why: str) -> None:
        from numba.core.ccallback import CFunc
        from numba.core.registry import CPUDispatcher

        if py in self._seen:
            return
        self._seen.add(py)
        module = sys.modules[py.__module__]
        self.need(module, why)
        used = [cell.cell_contents for cell in py.__closure__ or ()] + list(py.__defaults__ or ())
        stack = [py.__code__]
        while stack:
            code = stack.pop()
            stack += [c for c in code.co_consts if isinstance(c, types.CodeType)]
            ops = list(dis.get_instructions(code))
            for i, op in enumerate(ops):
                if op.opname != "LOAD_GLOBAL" or op.argval not in py.__globals__:
                    continue
                v = py.__globals__[op.argval]
                if not isinstance(v, types.ModuleType):
                    self.value(module, op.argval, f"{py.__qualname__} reads {op.argval}")
                j = i + 1
                while (
                    isinstance(v, types.ModuleType) and j < len(ops) and ops[j].opname in ("LOAD_ATTR", "LOAD_METHOD")
                ):
                    self.value(v, ops[j].argval, f"{py.__qualname__} reads {op.argval}.{ops[j].argval}")
                    v, j = getattr(v, ops[j].argval, None), j + 1
                used.append(v)
        for v in used:
            if isinstance(v, CPUDispatcher):
                self.function(v.py_func, f"{py.__qualname__} calls it")
            elif isinstance(v, CFunc):
                self.function(v._pyfunc, f"{py.__qualname__} calls it")
            elif isinstance(v, types.FunctionType) and _ours(sys.modules.get(v.__module__)):
                self.function(v, f"{py.__qualname__} uses it")
            elif isinstance(v, type) and _ours(sys.modules.get(v.__module__)):
                self.need(sys.modules[v.__module__], f"{py.__qualname__} uses class {v.__name__}")


def _compiled_functions():
    """Every compiled function of the package, importing each module that can define one."""
    from numba.core.ccallback import CFunc
    from numba.core.registry import CPUDispatcher

    sources = {p: p.read_text() for p in PACKAGE.rglob("*.py") if p.name != "__main__.py"}
    direct = re.compile(r"\b(numba|njit|cfunc|jitclass|structref|intrinsic)\b")
    for path in (p for p, text in sources.items() if direct.search(text)):
        importlib.import_module(_module_name(path))
    # the package's own wrappers of njit/cfunc (`hot`, `hot32`, ...): the modules decorating with them too
    wrappers = set()
    for name, module in list(sys.modules.items()):
        if name.startswith("wlcli") and _ours(module):
            for k, v in vars(module).items():
                if (
                    isinstance(v, types.FunctionType)
                    and v.__module__ == name
                    and {"njit", "cfunc"} & set(v.__code__.co_names)
                ):
                    wrappers.add(k)
    assert {"hot", "hot32"} <= wrappers
    decorated = re.compile(r"^\s*@(\w+\.)?(" + "|".join(sorted(wrappers)) + r")\b", re.M)
    for path in (p for p, text in sources.items() if decorated.search(text)):
        importlib.import_module(_module_name(path))
    found = []
    for name, module in list(sys.modules.items()):
        if name.startswith("wlcli") and _ours(module):
            for v in vars(module).values():
                if isinstance(v, CPUDispatcher) and v.py_func.__module__ == name:
                    found.append(v.py_func)
                elif isinstance(v, CFunc) and v._pyfunc.__module__ == name:
                    found.append(v._pyfunc)
    return found


def test_the_key_is_exactly_the_files_that_compiled_code_is_made_of():
    walk = _Walk()
    functions = _compiled_functions()
    assert len(functions) > 50
    for py in functions:
        walk.function(py, "compiled")
    assert sorted(walk.why) == sorted(COMPILED), {f: sorted(w)[:3] for f, w in walk.why.items() if f not in COMPILED}
    for dropped in ("config.py", "errors.py", "timing.py", "world/engine.py"):
        assert dropped not in walk.why


# --- pruning ------------------------------------------------------------------------------------
NOW = 1_700_000_000.0


def _folder(base: Path, key: str, days: float, child_days: float | None = None) -> Path:
    """A cache folder last touched `days` ago, its one source folder (numba's files) `child_days` ago."""
    folder = base / f"numba-{key * 16}"
    (folder / "world_0123").mkdir(parents=True)
    (folder / "world_0123" / "step.nbi").write_text("x")
    child = days if child_days is None else child_days
    os.utime(folder / "world_0123" / "step.nbi", (NOW - child * DAY,) * 2)
    os.utime(folder / "world_0123", (NOW - child * DAY,) * 2)
    os.utime(folder, (NOW - days * DAY,) * 2)
    return folder


def test_pruning_removes_the_old_and_keeps_the_current_the_recent_and_what_is_being_written(tmp_path):
    assert (KEEP_DAYS, KEEP_NEWEST) == (7, 3)
    base = tmp_path / "wlcli"
    current = _folder(base, "0", 400)  # the current key is never removed, however old
    writing = _folder(base, "1", 90, child_days=0.5)  # a process wrote into it 12 hours ago
    recent = [_folder(base, k, d) for k, d in zip("234", (1, 3, 6.5), strict=True)]
    old = [_folder(base, k, d) for k, d in zip("567", (7.5, 30, 60), strict=True)]
    strangers = [base / "numba-notahash", base / "other", base / f"numba-{'a' * 15}", base / f"numba-{'A' * 16}"]
    for s in strangers:
        s.mkdir()
        os.utime(s, (NOW - 400 * DAY,) * 2)
    stray_file = base / f"numba-{'b' * 16}"
    stray_file.write_text("not a folder")
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (outside / "keep.txt").write_text("x")
    os.utime(outside, (NOW - 400 * DAY,) * 2)
    link = base / f"numba-{'c' * 16}"
    link.symlink_to(outside, target_is_directory=True)
    leftover = base / f".numba-{'d' * 16}.pruning-12345"  # a prune killed half-way
    leftover.mkdir()

    removed = prune(base, current, now=NOW)

    assert sorted(removed) == sorted(old)
    assert not any(f.exists() for f in old + [leftover])
    for kept in [current, writing, *recent, *strangers, stray_file, link, outside / "keep.txt"]:
        assert kept.exists(), kept
    assert prune(base, current, now=NOW) == []  # a second pass (another process) finds nothing more


def test_the_newest_three_stay_however_old(tmp_path):
    base = tmp_path / "wlcli"
    current = _folder(base, "0", 100)
    folders = [_folder(base, k, d) for k, d in zip("12345", (10, 20, 30, 40, 50), strict=True)]
    assert sorted(prune(base, current, now=NOW)) == folders[3:]
    assert all(f.exists() for f in folders[:3] + [current])


def test_a_folder_another_process_prunes_first_is_left_to_it(tmp_path, monkeypatch):
    base = tmp_path / "wlcli"
    current = _folder(base, "0", 0)
    folders = [_folder(base, k, d) for k, d in zip("123456", (1, 2, 3, 40, 50, 60), strict=True)]
    rename = os.rename

    def racing(src, dst):
        if Path(src) == folders[4]:
            raise FileNotFoundError(src)  # renamed away by the other process a moment ago
        rename(src, dst)

    monkeypatch.setattr(_numba_cache.os, "rename", racing)
    assert sorted(prune(base, current, now=NOW)) == [folders[3], folders[5]]
    assert folders[4].exists()
    assert prune(tmp_path / "absent", current, now=NOW) == []


def test_configure_points_numba_at_the_key_marks_it_used_and_prunes(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr(_numba_cache, "KEEP_NEWEST", 0)
    base = tmp_path / "wlcli"
    current = base / f"numba-{source_digest(PACKAGE)}"
    current.mkdir(parents=True)
    os.utime(current, (time.time() - 100 * DAY,) * 2)
    stale = _folder(base, "e", 0)
    os.utime(stale, (time.time() - 8 * DAY,) * 2)
    os.utime(stale / "world_0123", (time.time() - 8 * DAY,) * 2)
    configure()
    assert os.environ["NUMBA_CACHE_DIR"] == str(current)
    assert time.time() - current.stat().st_mtime < 60  # touched: in use
    assert not stale.exists()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))  # the user's own: nothing pruned
    stale = _folder(base, "f", 400)
    configure()
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "mine") and stale.exists()


_SHARE = """
import sys
sys.path.insert(0, sys.argv[1])
import os, numpy as np, wlcli
from wlcli.problems import ant_kernels as K
assert K.__file__.startswith(sys.argv[1]), K.__file__
rng = K.new_rng(7)
print(K.integers(rng, 10), K.integers.stats.cache_hits.get(K.integers.signatures[0], 0), os.environ["NUMBA_CACHE_DIR"])
"""


def test_two_copies_of_the_sources_at_different_paths_share_what_one_compiled(tmp_path):
    # A fresh clone, a worktree or the installed wheel has the same compiled sources at another path:
    # the second loads the first's kernels from the cache instead of compiling them again
    # (PackageLocator); a copy with an edited compiled file starts its own key and compiles.
    if not _numba_cache._shares_cache():
        pytest.skip("numba other than 0.68: each copy compiles for itself")
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")} | {"XDG_CACHE_HOME": str(tmp_path / "c")}

    def run(folder: Path) -> list[str]:
        out = subprocess.run([sys.executable, "-c", _SHARE, str(folder)], env=env, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr[-2000:]
        return out.stdout.split()

    first, second = (_copy(tmp_path / name).parent for name in ("a", "b"))
    draw, hits, cache = run(first)
    assert hits == "0" and Path(cache).parent == tmp_path / "c" / "wlcli"
    assert run(second) == [draw, "1", cache]  # the same draw, loaded from the first copy's compile
    assert (Path(cache) / "wlcli" / "problems").is_dir()
    edited = _copy(tmp_path / "e")
    kernels = edited / "problems" / "ant_kernels.py"
    kernels.write_text(kernels.read_text() + "\n# edited\n")
    draw_e, hits_e, cache_e = run(edited.parent)
    assert (draw_e, hits_e) == (draw, "0") and cache_e != cache
