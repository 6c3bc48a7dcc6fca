"""The wheel is self-contained (issue 18): it ships the example files, the study-file schema,
the PEP 561 marker and the license, and the command points to the shipped schema.

The wheel is built from a copy of the checkout (``pip wheel --no-deps --no-build-isolation``,
with the setuptools of the test environment, so no network is needed) and read with
:mod:`zipfile`.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from asymdesign import data
from helpers.cli import run
from helpers.paths import EXAMPLES, ROOT

#: The files of examples/ that the wheel ships.
SHIPPED_SUFFIXES = (".toml", ".json", ".py")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Iterator[zipfile.ZipFile]:
    pytest.importorskip("setuptools", minversion="77")  # license = "MIT" (SPDX), license-files
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "checkout"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(ROOT / name, src / name)
    skip = shutil.ignore_patterns("__pycache__", "*.egg-info", "*.pyc")
    for name in ("src", "examples", "docs"):  # src/asymdesign/data links to examples/, docs/
        shutil.copytree(ROOT / name, src / name, symlinks=True, ignore=skip)
    out = tmp / "whl"
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "--no-build-isolation",
         "--no-index", "-q", "-w", str(out)],
        capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (path,) = out.glob("asymdesign-*.whl")
    with zipfile.ZipFile(path) as zf:
        yield zf


def test_wheel_ships_the_examples_and_the_study_schema(wheel: zipfile.ZipFile) -> None:
    examples = sorted(p for p in EXAMPLES.iterdir() if p.suffix in SHIPPED_SUFFIXES)
    assert {p.name for p in examples} >= {"two_dof.toml", "two_dof.json", "study_two_dof.toml",
                                          "paper_two_dof.py"}
    for path in examples:
        assert wheel.read(f"asymdesign/data/examples/{path.name}") == path.read_bytes(), path
    schema = wheel.read("asymdesign/data/study.md")
    assert schema == (ROOT / "docs" / "study.md").read_bytes()


def test_wheel_ships_py_typed_the_license_and_every_module(wheel: zipfile.ZipFile) -> None:
    names = set(wheel.namelist())
    assert "asymdesign/py.typed" in names
    (info,) = {n.split("/")[0] for n in names if n.endswith(".dist-info/METADATA")}
    assert wheel.read(f"{info}/licenses/LICENSE") == (ROOT / "LICENSE").read_bytes()
    package = ROOT / "src" / "asymdesign"
    modules = {f"asymdesign/{p.relative_to(package).as_posix()}" for p in package.rglob("*.py")}
    assert modules <= names, sorted(modules - names)
    entry_points = wheel.read(f"{info}/entry_points.txt").decode()
    assert "asymdesign = asymdesign.cli:main" in entry_points


def test_wheel_metadata(wheel: zipfile.ZipFile) -> None:
    (meta,) = [n for n in wheel.namelist() if n.endswith(".dist-info/METADATA")]
    lines = wheel.read(meta).decode().splitlines()
    assert "License-Expression: MIT" in lines
    assert "Requires-Python: >=3.11" in lines
    for version in ("3.11", "3.12", "3.13"):
        assert f"Classifier: Programming Language :: Python :: {version}" in lines
    assert "Provides-Extra: control" in lines
    assert 'Requires-Dist: control>=0.10; extra == "control"' in lines
    assert not any(line.startswith("Requires-Dist: control") and "extra" not in line
                   for line in lines)  # python-control is optional


def test_shipped_paths_exist_in_the_checkout() -> None:
    assert data.STUDY_SCHEMA.is_file()
    assert data.STUDY_SCHEMA.read_bytes() == (ROOT / "docs" / "study.md").read_bytes()
    assert data.example("two_dof.toml").read_bytes() == (EXAMPLES / "two_dof.toml").read_bytes()
    with pytest.raises(FileNotFoundError, match=r"no example file 'nope\.toml'.*two_dof\.toml"):
        data.example("nope.toml")
    with pytest.raises(FileNotFoundError, match="no example file"):
        data.example("../study.md")


def test_study_help_points_to_the_shipped_schema(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "study", "--help")
    assert code == 0
    shown = [Path(line.strip()) for line in out.splitlines() if line.strip().endswith(".md")]
    assert shown == [data.STUDY_SCHEMA]
    assert str(data.EXAMPLES_DIR) in out
