"""The docs' tables are what `python -m benchmarks.report` generates from docs/data: a table
edited by hand is found, and running the report restores it."""

import shutil

import pytest

from benchmarks import report


def test_every_generated_block_in_the_docs_is_what_the_data_gives():
    assert report.pages(report.DOCS), "no page holds a generated block"
    assert report.run(check=True) == []


@pytest.fixture
def copy(tmp_path):
    """docs/ (with docs/data) and the README, copied: the report may write there."""
    shutil.copytree(report.DOCS, tmp_path / "docs")
    shutil.copy(report.ROOT / "README.md", tmp_path / "README.md")
    return tmp_path / "docs"


def test_a_figure_deleted_by_hand_is_found_and_restored(copy):
    page = copy / "results" / "tuned-default.md"
    original = page.read_text()
    start = original.index("<!-- generated: default-study -->")
    row = original.index("| default-s200 | defaults | A |", start)
    figure_end = original.index(" / ", row)
    edited = original[:figure_end - 4] + original[figure_end:]  # the median's last digits gone
    page.write_text(edited)
    assert report.run(copy, copy / "data", check=True) == ["docs/results/tuned-default.md: default-study"]
    assert page.read_text() == edited  # --check changes nothing
    assert report.run(copy, copy / "data") == ["docs/results/tuned-default.md: default-study"]
    assert page.read_text() == original


def test_a_block_no_generator_makes_is_refused(copy):
    page = copy / "results.md"
    page.write_text(page.read_text() + "\n<!-- generated: typed-by-hand -->\n| 1 |\n<!-- end generated: typed-by-hand -->\n")
    with pytest.raises(report.ReportError, match="typed-by-hand"):
        report.run(copy, copy / "data", check=True)


def test_a_cell_edited_by_hand_in_a_study_page_is_found(copy):
    page = copy / "results" / "teacher-study.md"
    original = page.read_text()
    row = original.index("| 0.4 | credit 0.35-0.45 s | 7 | ")
    page.write_text(original[:row] + original[row:].replace(" | 7 | ", " | 8 | ", 1))
    assert report.run(copy, copy / "data", check=True) == ["docs/results/teacher-study.md: teachers-delay"]
    assert report.run(copy, copy / "data") == ["docs/results/teacher-study.md: teachers-delay"]
    assert page.read_text() == original
