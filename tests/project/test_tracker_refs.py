"""The documentation speaks to users: no page, docstring, comment or message cites the project's tracker.

Users cannot read the tracker, so a tracker number ("before" one, or one in brackets) tells them nothing: a
page names the feature, the version or the commit instead. This test reads every Markdown page (README.md, CHANGELOG.md,
docs/**/*.md) and every .py file under core/, app/, benchmarks/, examples/, tests/ and docs/, and fails on a
tracker reference, listing each as path:line. The words of the pattern are built by concatenation, so that
this file's own source does not match it.
"""

from __future__ import annotations

import re
from pathlib import Path

from tests.support.paths import ROOT

_ISSUE = "iss" + "ue"
_HASH = "#"

#: a tracker reference in any checked file
TRACKER = re.compile("|".join((
    rf"\b{_ISSUE}s?[\s_-]*{_HASH}?\s*\d",          # the word, then a number (with or without the hash)
    rf"\(\s*{_ISSUE}",                              # the word in brackets
    rf"\bthe {_ISSUE}\b",                           # the word after "the", as in "the ...'s campaign"
    rf"\b{_ISSUE}s?\s*{_HASH}",                     # the word, then a hash
    rf"\b(?:PR|pull request|ticket|task|bug)s?\s*{_HASH}\s*\d",  # another tracker word, a hash and a number
    r"\b(?:task|ticket)s?\s+\d+\b",                # a tracker's numbered task (not a Dask task)
)), re.IGNORECASE)

#: in Markdown pages also a bare "#NN" (in code, "#222" is a colour and "#14" a history entry)
BARE_NUMBER = re.compile(rf"(?<![\w&{_HASH}/]){_HASH}\d{{1,5}}\b")

PAGES = ("README.md", "CHANGELOG.md", "docs/**/*.md")
CODE = ("core/**/*.py", "app/**/*.py", "benchmarks/**/*.py", "examples/**/*.py", "tests/**/*.py", "docs/**/*.py")


def _files() -> list[Path]:
    found: set[Path] = set()
    for pattern in PAGES + CODE:
        found.update(p for p in ROOT.glob(pattern) if p.is_file() and "__pycache__" not in p.parts)
    return sorted(found)


def tracker_references() -> list[str]:
    """Every tracker reference in the checked files, as "path:line: text"."""
    hits = []
    for path in _files():
        markdown = path.suffix == ".md"
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if TRACKER.search(line) or (markdown and BARE_NUMBER.search(line)):
                hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()[:160]}")
    return hits


def test_the_pattern_catches_tracker_references_and_spares_plain_words():
    def flagged(line: str, markdown: bool = False) -> bool:
        return bool(TRACKER.search(line) or (markdown and BARE_NUMBER.search(line)))

    i = _ISSUE
    for line in (f"before {i} #14", f"({i} 29)", f"{i.title()} 12: the solution", f"the {i}'s campaign",
                 f"all of {i}s 12, 13 and 14", f"{i}-29 table", f"{i}s #3", "see task " + "4", "PR " + _HASH + "12",
                 f"benchmarks/results/dashboard.{i}29.json"):
        assert flagged(line), line
    assert flagged("fixed in " + _HASH + "12", markdown=True)
    for line in ("issued as a warning", "the AccuracyWarning text (and issue it)", "one task per batch",
                 "cases per task (default 100)", "color:#222",
                 "same settings as " + _HASH + "14"):
        assert not flagged(line), line
    assert not flagged("[the dashboard](#the-dashboard), colour #ff7f0e", markdown=True)


def test_no_page_docstring_or_comment_cites_the_tracker():
    hits = tracker_references()
    assert not hits, f"{len(hits)} tracker references (say what is meant in the user's terms):\n" + "\n".join(hits)
