"""The numba cache's key: every compiled source counts, the command line does not."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import wlcli
from wlcli._numba_cache import COMPILED, source_digest

PACKAGE = Path(wlcli.__file__).resolve().parent


def _copy(tmp_path) -> Path:
    dest = tmp_path / "wlcli"
    shutil.copytree(PACKAGE, dest, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    return dest


def test_an_edit_to_compiled_code_changes_the_key_and_one_to_the_cli_does_not(tmp_path):
    pkg = _copy(tmp_path)
    key = source_digest(pkg)
    (pkg / "cli" / "bench.py").write_text((pkg / "cli" / "bench.py").read_text() + "\n# a comment\n")
    (pkg / "results" / "compare.py").write_text((pkg / "results" / "compare.py").read_text() + "\n")
    assert source_digest(pkg) == key
    for edited in ("selection/hand_coded.py", "world/kernels.py", "families/fullspace/kernels.py", "config.py"):
        path = pkg / edited
        original = path.read_text()
        path.write_text(original + "\n# changed\n")
        assert source_digest(pkg) != key, edited
        path.write_text(original)
        assert source_digest(pkg) == key


def test_every_module_with_compiled_code_is_in_the_key():
    compiled = re.compile(r"\bnjit\b|@K\.hot|@hot\b|numba\.")
    inside = lambda p: any(p.is_relative_to(PACKAGE / part) for part in COMPILED)  # noqa: E731
    outside = [
        p.relative_to(PACKAGE).as_posix()
        for p in PACKAGE.rglob("*.py")
        if compiled.search(p.read_text()) and not inside(p)
    ]
    assert outside == []
