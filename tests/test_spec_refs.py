"""The specification lives in the repository: every "SPEC §N" names a heading of docs/spec.md, and no
tracked file points to a path outside the repository (issue 35).

Files are listed with `git ls-files`, so what is checked is what a clone has. results/ is left
out: it is output (its world files copy a preset's description), not text a reader follows.
"""

from __future__ import annotations

import re
import subprocess
from functools import cache
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SPEC = REPO / "docs" / "spec.md"

SECTIONS = {"1", "2", "3", "4", "5", "6", "7", "8", "9"} | {f"2.{k}" for k in range(1, 8)} | {"9.1"}
"""The numbers the first specification used (its steps of §2 included), which docs/spec.md keeps so
that a reference reads the same in both."""

HEADING = re.compile(r"^#{1,6}\s+(\d+(?:\.\d+)*)\.?\s", re.MULTILINE)
NUM = r"\d+(?:\.\d+)?"  # a trailing dot ends the sentence: "SPEC §2." is §2
REF = re.compile(rf"SPEC\s+§({NUM})((?:\s*(?:-|–|,|and)\s*§{NUM})*)")
"""One reference and the sections chained to it: "SPEC §1-§4", "SPEC §8, §9", "SPEC §2.1"; a line
break may fall between "SPEC" and "§"."""
OLD_SPEC = re.compile(r"SPEC" + r"\.md")
"""The file outside the repository that the references used to name."""
OUTSIDE = re.compile(r"\.\./|/work/")
"""A relative path climbing out of its folder, or this machine's absolute work folder."""

REF_SCOPE = ("wlcli/", "tests/", "docs/", "recipes/", "studies/", ".ci/", "Makefile", "README.md", "pyproject.toml")
OUTSIDE_EXEMPT = {
    "tests/test_paths.py": "checks that a problem named '../../x' gets the safe folder name 'x'",
    "wlcli/paths.py": "its docstring shows that same example of a name made safe",
    "tests/test_spec_refs.py": "this file: its own patterns and the strings that test them",
    "tests/test_problem_inputs.py": "a problem named '../../x' must write inside --out",
    "wlcli/experiment/problem_compare.py": "its comment names that case",
    "docs/own_problem.md": "it says what a problem named '../../x' writes",
}
"""Files whose '../' is test data about escaping paths, not a path to follow (each reason says why)."""


@cache
def tracked() -> tuple[str, ...]:
    """Tracked text files outside results/, relative to the repository root."""
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: nothing tracked to check")
    files = []
    for name in out.decode().split("\0"):
        path = REPO / name
        if name and not name.startswith("results/") and path.is_file() and b"\0" not in path.read_bytes()[:8192]:
            files.append(name)
    return tuple(files)


@cache
def text(name: str) -> str:
    return (REPO / name).read_text(encoding="utf-8", errors="replace")


def sections(markdown: str) -> set[str]:
    """The section numbers of a document's headings ("## 2. Dynamics", "### 2.1 The animat moves")."""
    return set(HEADING.findall(markdown))


def references(content: str) -> list[tuple[int, str]]:
    """(line, section) of every section a "SPEC §" reference names, chained ones included."""
    found = []
    for match in REF.finditer(content):
        line = content.count("\n", 0, match.start()) + 1
        found.append((line, match.group(1)))
        found += [(line, n) for n in re.findall(rf"§({NUM})", match.group(2))]
    return found


def offenders(pattern: re.Pattern, names) -> list[str]:
    return [
        f"{name}:{text(name).count(chr(10), 0, m.start()) + 1}: {m.group(0)!r}"
        for name in names
        for m in pattern.finditer(text(name))
    ]


def in_scope(name: str) -> bool:
    return name.startswith(REF_SCOPE) or name in REF_SCOPE


def test_the_spec_keeps_the_first_specifications_section_numbers():
    assert sections(SPEC.read_text(encoding="utf-8")) == SECTIONS


def test_every_spec_reference_names_a_section_of_docs_spec():
    have = sections(SPEC.read_text(encoding="utf-8"))
    names = [n for n in tracked() if in_scope(n)]
    assert "README.md" in names and "wlcli/config.py" in names  # the listing reached the files
    bad = [f"{n}:{line}: SPEC §{s}" for n in names for line, s in references(text(n)) if s not in have]
    assert not bad, "references to sections docs/spec.md does not have:\n" + "\n".join(bad)


@pytest.mark.parametrize("part", ["repository", "README.md"])
def test_no_file_names_the_old_specification(part):
    names = [n for n in tracked() if in_scope(n) and (n == "README.md") == (part == "README.md")]
    bad = offenders(OLD_SPEC, [n for n in names if n not in OUTSIDE_EXEMPT])
    assert not bad, "files naming the old specification (point them to docs/spec.md):\n" + "\n".join(bad)


@pytest.mark.parametrize("part", ["repository", "README.md"])
def test_no_tracked_file_points_outside_the_repository(part):
    names = [n for n in tracked() if (n == "README.md") == (part == "README.md") and n not in OUTSIDE_EXEMPT]
    bad = offenders(OUTSIDE, names)
    assert not bad, "paths outside the repository:\n" + "\n".join(bad)


def test_each_exemption_is_still_needed():
    stale = [n for n in OUTSIDE_EXEMPT if n not in tracked() or not OUTSIDE.search(text(n))]
    assert not stale, f"exempt files that no longer hold a '../' (drop them from OUTSIDE_EXEMPT): {stale}"


def test_the_patterns_catch_what_they_should():
    ref = "SPEC " + "§"
    sample = f"a {ref}2. b\n{ref}1-§4 and {ref}8, §9, then {ref}2.1's rule; {ref}4, the paper's §3.1"
    assert references(sample) == [(1, "2"), (2, "1"), (2, "4"), (2, "8"), (2, "9"), (2, "2.1"), (2, "4")]
    assert references("as the agents are (SPEC\n§5)") == [(1, "5")]
    assert sections("# Title\n## 2. Dynamics\n### 2.1 The animat moves\n## 9.1 x\n§3 in prose\n") == {
        "2",
        "2.1",
        "9.1",
    }
    assert OUTSIDE.search("see `../shared/x`") and OUTSIDE.search("/work/x")
    assert not OUTSIDE.search('cd "$(dirname "$0")/.."') and not OUTSIDE.search("docs/spec.md")
