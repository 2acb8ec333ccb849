"""docs/ holds prose only, and each one-off study lives in a folder of its own under studies/ (issue 35).

A study's folder holds its scripts and a README.md naming each of them; the Makefile's targets run the
scripts from there, so every `studies/...` or `docs/...` path the Makefile names must exist.
"""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PROSE = {".md", ".png", ".svg", ".jpg", ".jpeg", ".gif"}
"""What docs/ may hold: Markdown, and the images a note shows."""
PATH = re.compile(r"(?<![\w/.-])((?:studies|docs)/[\w./-]*\w)")
"""A path under studies/ or docs/ as a Makefile or a README writes it, trailing punctuation left off."""
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)\s]*)?\)")
"""A Markdown link's target, its anchor left off: `[text](target#anchor)`."""


def files(folder: Path) -> list[Path]:
    """The files under `folder`, caches and hidden files left out."""
    return [
        p
        for p in folder.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and not any(s.startswith(".") for s in p.parts[-1:])
    ]


def study_folders() -> list[Path]:
    return sorted(p for p in (REPO / "studies").iterdir() if p.is_dir() and p.name != "__pycache__")


def test_docs_holds_prose_only():
    stray = sorted(str(p.relative_to(REPO)) for p in files(REPO / "docs") if p.suffix.lower() not in PROSE)
    assert not stray, f"docs/ holds prose only (move scripts into studies/NAME/): {stray}"


def test_every_study_has_a_readme_that_names_its_scripts():
    folders = study_folders()
    assert len(folders) >= 2  # the listing reached the studies
    missing = [f.name for f in folders if not (f / "README.md").is_file()]
    assert not missing, f"study folders without a README.md: {missing}"
    unnamed = [
        str(s.relative_to(REPO))
        for f in folders
        for s in files(f)
        if s.suffix in (".py", ".sh") and s.name not in (f / "README.md").read_text(encoding="utf-8")
    ]
    assert not unnamed, f"scripts their study's README.md does not name: {unnamed}"


def test_every_study_and_docs_path_the_makefile_names_exists():
    named = set(PATH.findall((REPO / "Makefile").read_text(encoding="utf-8")))
    assert any(n.startswith("studies/") for n in named)  # the pattern reached the targets' scripts
    absent = sorted(n for n in named if not (REPO / n).exists())
    assert not absent, f"paths the Makefile names that do not exist: {absent}"


def test_every_path_and_link_a_study_readme_names_exists():
    # the READMEs link the notes from the repository's root (`/docs/X.md`): a link that climbs up a folder
    # a folder, which tests/test_spec_refs.py refuses; a link without a leading '/' is the folder's own
    absent = []
    for readme in (REPO / "studies").glob("*/README.md"):
        text = readme.read_text(encoding="utf-8")
        targets = [REPO / n for n in PATH.findall(text)]
        for link in LINK.findall(text):
            targets.append(REPO / link[1:] if link.startswith("/") else readme.parent / link)
        absent += [f"{readme.relative_to(REPO)}: {t.relative_to(REPO)}" for t in targets if not t.exists()]
    assert not absent, f"paths the studies' READMEs name that do not exist: {absent}"


def test_the_path_pattern_reads_what_a_makefile_writes():
    sample = "\t$(BIN)/python studies/further/further_table.py\n# (docs/further.md), `docs/map.md`. x/docs/no.md"
    assert PATH.findall(sample) == ["studies/further/further_table.py", "docs/further.md", "docs/map.md"]
    assert LINK.findall("[docs/a.md](/docs/a.md), [b.py](b.py#L3) and [c](c/)") == ["/docs/a.md", "b.py", "c/"]
