"""Root pytest configuration: the README and the documentation pages are tests too.

The code blocks of ``README.md``, ``docs/**/*.md`` and ``benchmarks/README.md`` are collected by
Sybil (``tests/helpers/docblocks.py`` says how each kind of block runs). The blocks of one page
share a namespace and run in order, so under pytest-xdist they form one ``xdist_group`` (the
Makefile runs ``--dist loadgroup``).
"""

import os
import sys
from pathlib import Path

import pytest

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("MPLBACKEND", "Agg")

_TESTS = str(Path(__file__).resolve().parent / "tests")
if _TESTS not in sys.path:
    sys.path.insert(0, _TESTS)

from helpers.docblocks import markdown_sybil  # noqa: E402

pytest_collect_file = markdown_sybil().pytest()


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Keep the blocks of one page on one worker, in page order."""
    for item in items:
        if type(item).__module__.startswith("sybil"):
            item.add_marker(pytest.mark.xdist_group(f"page:{item.path}"))
