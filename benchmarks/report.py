"""Regenerate every generated table in the docs from the published data in docs/data.

    python -m benchmarks.report            # rewrite each generated block in docs/ from docs/data
    python -m benchmarks.report --check    # change nothing; exit 1 naming each block that differs

A generated block in a page of docs/ is the text between

    <!-- generated: NAME -->
    <!-- end generated: NAME -->

and NAME is one of `TABLES`: a function of the published data folder (docs/data) that returns the
block's markdown. A table is never typed by hand: edit its generator (or the data, by publishing a
study again with `python -m benchmarks.published`), then run this command.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable
from pathlib import Path

from benchmarks.docs_tables import TABLES as RESULT_TABLES

ROOT = Path(__file__).resolve().parents[1]
DOCS, DATA = ROOT / "docs", ROOT / "docs" / "data"


def _default_study(data: Path) -> str:
    from benchmarks.default_study import table
    return table(data / "default-study-2026-12-18.csv")


def _claims(data: Path) -> str:
    from benchmarks.claims_table import claims_table
    return claims_table(data)


def _duckie(data: Path) -> str:
    from benchmarks.duckie_tables import duckie_table
    return duckie_table(data)


def _duckie_claims(data: Path) -> str:
    from benchmarks.claims_table import claims_by_teacher_table
    from benchmarks.duckie_tables import DUCKIE_DATA
    return claims_by_teacher_table(data, DUCKIE_DATA)


def _car_paper_claims(data: Path) -> str:
    from benchmarks.car_paper_tables import CAR_PAPER_DATA
    from benchmarks.claims_table import claims_by_teacher_table
    return claims_by_teacher_table(data, CAR_PAPER_DATA)


def _car_paper_rates(data: Path) -> str:
    from benchmarks.car_paper_tables import CAR_PAPER_DATA, correction_rate_table
    return correction_rate_table(data, CAR_PAPER_DATA)


def _car_paper_rate_claims(data: Path) -> str:
    from benchmarks.car_paper_tables import CAR_PAPER_DATA, rate_claims_table
    return rate_claims_table(data, CAR_PAPER_DATA)


def _default_candidates(data: Path) -> str:
    from benchmarks.methods_table import default_candidates_table
    return default_candidates_table(data)


def _teacher_targets(data: Path) -> str:
    from benchmarks.methods_table import teacher_targets_table
    return teacher_targets_table(data)


def _methods(task: str) -> Callable[[Path], str]:
    from benchmarks.methods_table import methods_table
    return methods_table(task)


TABLES: dict[str, Callable[[Path], str]] = {
    "default-study": _default_study,
    "claims": _claims,
    "duckie-study": _duckie,
    "duckie-claims": _duckie_claims,
    "car-paper-claims": _car_paper_claims,
    "car-paper-rates": _car_paper_rates,
    "car-paper-rate-claims": _car_paper_rate_claims,
    "methods-default-candidates": _default_candidates,
    "methods-teacher-targets": _teacher_targets,
    **{f"methods-{task}": _methods(task) for task in ("reacher", "pusher", "car_racing", "duckie")},
    **RESULT_TABLES,
}
"""Each generated block's name and the function that makes its markdown from docs/data."""

BLOCK = re.compile(r"(<!-- generated: (?P<name>[\w.-]+) -->\n)(?P<body>.*?)(<!-- end generated: (?P=name) -->)",
                   re.DOTALL)


class ReportError(Exception):
    """A page names a block no generator makes, or a generator's data is missing."""


def regenerate(text: str, data: Path, page: str = "page") -> tuple[str, list[str]]:
    """`text` with each generated block made anew from `data`, and the names of the blocks that changed."""
    changed: list[str] = []

    def fill(match: re.Match) -> str:
        name = match["name"]
        if name not in TABLES:
            raise ReportError(f"{page}: generated block {name!r} has no generator; the generators: "
                              f"{', '.join(sorted(TABLES))}")
        body = TABLES[name](data)
        body = body if body.endswith("\n") else body + "\n"
        if body != match["body"]:
            changed.append(name)
        return match.group(1) + body + match.group(4)
    return BLOCK.sub(fill, text), changed


def pages(docs: Path) -> list[Path]:
    """The pages of docs/ (and the README beside it) that hold generated blocks."""
    candidates = sorted(docs.rglob("*.md")) + [docs.parent / "README.md"]
    return [page for page in candidates if page.is_file() and "<!-- generated: " in page.read_text()]


def run(docs: Path = DOCS, data: Path = DATA, check: bool = False) -> list[str]:
    """Regenerate (or, with `check`, only compare) every generated block; returns 'page: block' for
    each block that differed."""
    differing = []
    for page in pages(docs):
        text = page.read_text()
        new, changed = regenerate(text, data, str(page.relative_to(docs.parent)))
        differing += [f"{page.relative_to(docs.parent)}: {name}" for name in changed]
        if changed and not check:
            page.write_text(new)
    return differing


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.report", description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if a block differs")
    args = parser.parse_args(argv)
    try:
        differing = run(check=args.check)
    except (ReportError, OSError, LookupError) as error:
        print(f"error: {error}", file=sys.stderr)
        raise SystemExit(2)
    if args.check:
        for entry in differing:
            print(f"{entry}: differs from what docs/data generates (run python -m benchmarks.report)")
        raise SystemExit(1 if differing else 0)
    print("\n".join(f"regenerated {entry}" for entry in differing) or "every generated block was up to date")


if __name__ == "__main__":
    main()
