"""Running the ``asymdesign`` command in tests and reading its output."""

from __future__ import annotations

import json
import os
from typing import Any

import pytest

from asymdesign.cli import main

from .paths import ROOT

__all__ = ["assert_one_line_error", "run", "strict_json", "subprocess_env"]


def run(capsys: pytest.CaptureFixture[str], *argv: Any) -> tuple[int, str, str]:
    """Run ``asymdesign *argv`` in-process: ``(exit code, stdout, stderr)``."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def strict_json(text: str) -> Any:
    """Parse JSON, failing on the non-standard tokens ``NaN``, ``Infinity`` and ``-Infinity``."""
    def reject(token: str) -> Any:
        raise AssertionError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=reject)


def assert_one_line_error(err: str, *fragments: str) -> None:
    """``err`` is exactly one ``asymdesign: error: ...`` line holding every fragment."""
    assert err.startswith("asymdesign: error: "), err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in err, f"{fragment!r} not in {err!r}"


def subprocess_env() -> dict[str, str]:
    """The environment for a ``python -m asymdesign`` subprocess: this checkout's ``src`` first."""
    env = dict(os.environ)
    src = str(ROOT / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env
