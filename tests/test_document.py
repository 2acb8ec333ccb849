"""docs/results.md is what `wl compare --document` makes of the committed tables."""

from pathlib import Path

from wlcli.results.document import results_document

REPO = Path(__file__).resolve().parent.parent


def test_committed_document_matches_the_tables():
    assert (REPO / "docs" / "results.md").read_text() == results_document(REPO / "results" / "tables")


def test_order_headings_and_unknown_tables(tmp_path):
    (tmp_path / "zz_extra.md").write_text("| a |\n| --- |\n| 1 |\n")
    (tmp_path / "house_robot.md").write_text("| m |\n| --- |\n| wq |\n")
    (tmp_path / "claims.md").write_text("# Claims\n\n| c |\n| --- |\n| x |\n")
    text = results_document(tmp_path)
    claims, house, extra = (text.index(s) for s in ("claims.md`", "house_robot.md`", "zz_extra.md`"))
    assert claims < house < extra  # the listed order, then the rest
    assert "\n### Claims\n" in text and "\n# Claims" not in text  # its own heading under the section's
    assert "map.md" not in text  # a table that is not there is left out
