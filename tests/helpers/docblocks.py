"""Execute the code blocks of the README and of the documentation pages (Sybil).

Every page is a test document, run in page order in one namespace and one scratch directory
that holds a copy of ``examples/``:

* ```` ```python ```` blocks run as code; a block that starts with ``>>>`` is a doctest whose
  printed output is checked (``ELLIPSIS`` and ``NORMALIZE_WHITESPACE``);
* ```` ```console ```` blocks run each ``$ command`` line in a shell (the project's ``src`` first
  on ``PYTHONPATH``, the interpreter's ``bin`` first on ``PATH``); the lines after a command are
  its expected output (stdout and stderr together, checked like a doctest, ``...`` matches
  anything). A command must exit 0 unless its line ends with ``# exit N``;
* ```` ```toml ```` blocks are parsed with :mod:`tomllib`; after ``<!-- save: NAME -->`` the
  block is also written to ``NAME`` in the scratch directory for the commands that follow;
* ``<!-- skip: next "reason" -->`` skips the next block (Sybil's skip directive; also
  ``skip: start`` / ``skip: end`` and ``skip: next if(condition, reason="...")``).

Blocks of any other language (``text`` for formulas and displayed output) are not run;
``tests/test_docs_blocks.py`` checks that no page has a block the runner does not know.
"""

from __future__ import annotations

import doctest
import os
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from sybil import Document, Example, Region, Sybil
from sybil.parsers.markdown import CodeBlockParser, PythonCodeBlockParser, SkipParser
from sybil.parsers.markdown.lexers import DirectiveInHTMLCommentLexer

ROOT = Path(__file__).resolve().parents[2]
PATTERNS = ("README.md", "docs/*.md", "docs/**/*.md", "benchmarks/README.md")
EXCLUDES = ("docs/_build/**",)
RUN_LANGUAGES = ("python", "console", "toml")
SHOWN_LANGUAGES = ("text",)  # displayed, never run: formulas, printed output
OPTIONFLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
COMMAND_TIMEOUT = 600.0  # seconds per console command
_EXIT = re.compile(r"#\s*exit\s+(\d+)\s*$")


@contextmanager
def working_directory(path: Path) -> Iterator[None]:
    """Run the body with ``path`` as the current directory."""
    before = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(before)


def _in_scratch(parser: Callable[[Document], Iterable[Region]]):
    """Wrap a parser so that the evaluators of its regions run in the page's scratch directory."""

    def parse(document: Document) -> Iterator[Region]:
        for region in parser(document):
            inner = region.evaluator

            def evaluate(example: Example, inner=inner) -> Any:
                with working_directory(example.namespace["scratch"]):
                    return inner(example)

            region.evaluator = evaluate
            yield region

    return parse


def split_console(source: str) -> list[tuple[str, str, int]]:
    """``(command, expected output, expected exit status)`` for each ``$`` line of a block."""
    steps: list[list] = []
    lines = iter(source.splitlines())
    for line in lines:
        if line.startswith("$ "):
            command = line[2:]
            while command.endswith("\\"):
                command = command[:-1] + " " + next(lines, "").strip()
            m = _EXIT.search(command)
            steps.append([command, [], int(m.group(1)) if m else 0])
        elif steps:
            steps[-1][1].append(line)
        elif line.strip():
            raise ValueError(f"console block: output before the first '$ ' command: {line!r}")
    return [(c, "\n".join(out).strip() + "\n" if any(o.strip() for o in out) else "", s)
            for c, out, s in steps]


def command_environment() -> dict[str, str]:
    """The environment of a console command: this checkout's code, this interpreter's scripts."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")]).rstrip(
        os.pathsep
    )
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env["MPLBACKEND"] = "Agg"
    return env


def evaluate_console(example: Example) -> str | None:
    """Run every command of a console block; a message when one fails or prints otherwise."""
    checker = doctest.OutputChecker()
    for command, want, status in split_console(example.parsed):
        done = subprocess.run(
            command, shell=True, cwd=example.namespace["scratch"], env=command_environment(),
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            timeout=COMMAND_TIMEOUT, check=False,
        )
        got = done.stdout
        if done.returncode != status:
            return (f"$ {command}\nexit status {done.returncode}, expected {status}; "
                    f"output:\n{got}")
        if want and not checker.check_output(want, got, OPTIONFLAGS):
            return f"$ {command}\nexpected output:\n{want}\ngot:\n{got}"
    return None


def evaluate_toml(example: Example) -> None:
    """Parse a TOML block; write it to the file a preceding ``save`` directive named."""
    tomllib.loads(example.parsed)
    name = example.namespace.pop("save_next", None)
    if name is not None:
        (Path(example.namespace["scratch"]) / name).write_text(example.parsed)


class SaveParser:
    """``<!-- save: NAME -->``: the next TOML block is also written to ``NAME``."""

    def __init__(self) -> None:
        self.lexer = DirectiveInHTMLCommentLexer(directive="save", arguments=r"[\w./-]+")

    def __call__(self, document: Document) -> Iterator[Region]:
        for lexed in self.lexer(document):
            name = lexed.lexemes["arguments"].strip()
            if name.startswith("/") or ".." in Path(name).parts:
                raise ValueError(f"{document.path}: save: {name!r} must stay in the scratch dir")
            yield Region(lexed.start, lexed.end, name, self.evaluate)

    @staticmethod
    def evaluate(example: Example) -> None:
        example.namespace["save_next"] = example.parsed


def setup(namespace: dict[str, Any]) -> None:
    """A scratch directory with a copy of ``examples/`` for one page."""
    scratch = Path(tempfile.mkdtemp(prefix="asymdesign_docs_"))
    shutil.copytree(ROOT / "examples", scratch / "examples")
    namespace["scratch"] = scratch
    namespace["ROOT"] = ROOT


def teardown(namespace: dict[str, Any]) -> None:
    """Remove the page's scratch directory."""
    shutil.rmtree(namespace["scratch"], ignore_errors=True)


def parsers() -> list:
    """The parsers of every page, in the order Sybil applies them."""
    return [
        SkipParser(),
        SaveParser(),
        _in_scratch(PythonCodeBlockParser(doctest_optionflags=OPTIONFLAGS)),
        _in_scratch(CodeBlockParser("console", evaluate_console)),
        _in_scratch(CodeBlockParser("toml", evaluate_toml)),
    ]


def markdown_sybil() -> Sybil:
    """The Sybil collector of the README and every documentation page."""
    return Sybil(
        parsers=parsers(), path=str(ROOT), patterns=list(PATTERNS), excludes=list(EXCLUDES),
        setup=setup, teardown=teardown, name="docs",
    )
