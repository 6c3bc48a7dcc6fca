"""Every citation of the theory page points to a section that exists.

The code, tests, examples, benchmarks, README and docs cite the mathematics in one format,
``docs/theory.md, "<heading>"``, where ``<heading>`` is the exact text of a heading of
``docs/theory.md``; a citation may be broken across lines inside a docstring or a comment.
These tests fail, naming ``file:line``, when a cited heading does not exist, when a citation of
the page is not in that format, or when anything still refers to the design notes that live
outside the repository (they are not shipped, so no user could follow such a reference).
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
THEORY = ROOT / "docs" / "theory.md"
SCANNED = ("src", "tests", "examples", "benchmarks", "docs", "README.md")
SUFFIXES = {".py", ".md", ".toml", ".txt", ".rst", ".cfg", ".ini", ".yaml", ".yml", ".json"}

# Written in pieces so that this file does not cite or mention anything itself.
_PAGE = r"docs/theory\.md"
_NOTES = "DESIGN" + r"\.md"

# ``docs/theory.md, "<heading>"``; the whitespace after the comma and inside the heading may be
# a line break followed by indentation and, in a comment, by ``#``.
_BREAK = r"\s*(?:#[ \t]*)?"
CITATION = re.compile(_PAGE + r"," + _BREAK + r'"([^"\n]*(?:\n[^"\n]*)?)"')
# Any mention of the page followed by a comma or a parenthesis must be a citation as above.
CANDIDATE = re.compile(_PAGE + r"[ \t]*[,(]")
NOTES = re.compile(r"\b" + _NOTES + r"\b", re.IGNORECASE)
PLACEHOLDER = "<heading>"  # the format itself, as written in this file's messages


def theory_headings(text: str) -> list[str]:
    """The headings (any level) of a Markdown page, outside fenced code blocks."""
    headings, fenced = [], False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
        elif not fenced and (m := re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)):
            headings.append(m.group(1))
    return headings


def _normalize(heading: str) -> str:
    """A heading cited across a line break: collapse the break, indentation and ``#``."""
    return re.sub(r"\s*\n\s*(?:#\s*)?", " ", heading).strip()


def citation_problems(name: str, text: str, headings: set[str]) -> list[str]:
    """``file:line: problem`` for every bad citation or stray reference in ``text``."""

    def where(pos: int) -> str:
        return f"{name}:{text.count(chr(10), 0, pos) + 1}"

    problems = []
    good = set()
    for m in CITATION.finditer(text):
        good.add(m.start())
        heading = _normalize(m.group(1))
        if heading not in headings and heading != PLACEHOLDER:
            problems.append(f"{where(m.start())}: cites docs/theory.md section {heading!r}, "
                            "which is not a heading of docs/theory.md")
    for m in CANDIDATE.finditer(text):
        if m.start() not in good:
            problems.append(f"{where(m.start())}: a citation of docs/theory.md not in the form "
                            'docs/theory.md, "<heading>"')
    for m in NOTES.finditer(text):
        problems.append(f"{where(m.start())}: refers to {m.group(0)}, which is not in the "
                        'repository; cite docs/theory.md, "<heading>" instead')
    return problems


def scanned_files() -> list[Path]:
    files = []
    for entry in SCANNED:
        path = ROOT / entry
        if path.is_file():
            files.append(path)
        elif path.is_dir():
            files += sorted(p for p in path.rglob("*") if p.is_file() and p.suffix in SUFFIXES
                            and "__pycache__" not in p.parts)
    return files


def test_theory_headings_are_unique():
    headings = theory_headings(THEORY.read_text(encoding="utf-8"))
    duplicates = sorted({h for h in headings if headings.count(h) > 1})
    assert not duplicates, f"docs/theory.md: duplicate headings make citations ambiguous: " \
                           f"{duplicates}"


def test_every_citation_names_an_existing_section():
    headings = set(theory_headings(THEORY.read_text(encoding="utf-8")))
    files = scanned_files()
    assert len(files) > 50 and ROOT / "README.md" in files  # the scan found the tree
    problems, n_citations = [], 0
    for path in files:
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        n_citations += len(CITATION.findall(text))
        problems += citation_problems(str(path.relative_to(ROOT)), text, headings)
    assert not problems, "\n".join(problems)
    assert n_citations > 50  # the pattern still matches the citations in the tree


def test_the_check_can_fail():
    """The checker on synthetic text: good, bad, broken-line and malformed citations."""
    page = "docs/theory" + ".md"
    headings = {"Rounding", "Convexity of the certified set"}
    text = "\n".join([
        f'"""Fine ({page}, "Rounding").',                        # 1: good
        f"Across a line break ({page},",                         # 2: good, across lines
        '    "Convexity of the',                                 # 3
        '    certified set").',                                  # 4
        '"""',                                                   # 5
        f'x = 1  # a comment citing {page}, "No such section"',  # 6: bad heading
        f"y = 2  # {page},",                                     # 7: good, across comment lines
        '# "Rounding"',                                          # 8
        f"z = 3  # ({page}, Rounding)",                          # 9: not in the form
        f'w = 4  # {page} ("Rounding")',                         # 10: not in the form
        "v = 5  # see " + "DESIGN" + ".md section 2",            # 11: the notes
        f"u = 6  # the page [{page}]({page}) as a link",         # 12: a mention, no citation
    ])
    problems = citation_problems("synthetic.py", text, headings)
    lines = sorted(int(p.split(":")[1]) for p in problems)
    assert lines == [6, 9, 10, 11], problems
    assert any("'No such section'" in p for p in problems)
    assert citation_problems("ok.py", "\n".join(text.splitlines()[:5]), headings) == []
    # a heading is matched exactly: a near miss fails
    assert citation_problems("near.py", f'{page}, "rounding"', headings)
    assert theory_headings("# T\n## A b\n```\n## not a heading\n```\n### C\n") == ["T", "A b", "C"]
