"""Every code block of the README and of the documentation pages is run by ``make test``.

The blocks themselves run as Sybil examples (``tests/helpers/docblocks.py``, collected by the
root ``conftest.py``). These tests check that nothing escapes the runner: every page the site or
the repository shows is collected, every block is fenced with a language the runner knows (an
indented block would be shown but never run), and every skipped block says why.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from markdown_it import MarkdownIt
from sybil import Document

from helpers.docblocks import EXCLUDES, PATTERNS, ROOT, RUN_LANGUAGES, SHOWN_LANGUAGES, parsers

PAGES = sorted({
    p for pattern in PATTERNS for p in ROOT.glob(pattern)
    if not any(p.relative_to(ROOT).match(ex) for ex in EXCLUDES)
    and "_build" not in p.relative_to(ROOT).parts
})
SKIP = re.compile(r"<!--\s*skip:\s*(start|next|end)\b(.*?)-->")


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


def blocks(path: Path) -> list[tuple[int, int, str, str]]:
    """``(first line, last line, kind, language)`` of every code block, as CommonMark parses it."""
    found = []
    for token in MarkdownIt("commonmark").parse(path.read_text()):
        first, end = (token.map[0] + 1, token.map[1]) if token.map else (0, 0)
        if token.type == "fence":
            found.append((first, end, "fence", token.info.split()[0] if token.info else ""))
        elif token.type == "code_block":
            found.append((first, end, "indented", ""))
    return found


def test_pages_are_collected():
    """The README and the pages of docs/ are among the documents the runner collects."""
    names = {_rel(p) for p in PAGES}
    assert "README.md" in names
    assert {"docs/theory.md", "docs/study.md", "docs/architecture.md"} <= names


@pytest.mark.parametrize("page", PAGES, ids=_rel)
def test_every_block_is_fenced_with_a_known_language(page: Path):
    """No indented code blocks; every fence is a run language, ``text``, or a MyST directive."""
    problems = []
    for line, _end, kind, language in blocks(page):
        if kind == "indented":
            problems.append(f"{_rel(page)}:{line}: indented code block (fence it with a language)")
        elif not (language in RUN_LANGUAGES or language in SHOWN_LANGUAGES
                  or language.startswith("{")):
            problems.append(f"{_rel(page)}:{line}: fence language {language!r} is not run")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("page", PAGES, ids=_rel)
def test_every_run_block_is_an_example(page: Path):
    """The runner finds every python, console and toml fence of the page (none slips past)."""
    lines = {example.line for example in Document.parse(str(page), *parsers())}
    missing = [first for first, end, kind, language in blocks(page)
               if kind == "fence" and language in RUN_LANGUAGES
               and not any(first <= line <= end for line in lines)]
    assert not missing, f"{_rel(page)}: blocks at lines {missing} are not collected"


@pytest.mark.parametrize("page", PAGES, ids=_rel)
def test_every_skip_gives_a_reason(page: Path):
    """``skip: next`` and ``skip: start`` name the reason the block cannot run here."""
    bare = [m.group(0) for m in SKIP.finditer(page.read_text())
            if m.group(1) != "end" and not m.group(2).strip()]
    assert not bare, f"{_rel(page)}: skips without a reason: {bare}"
