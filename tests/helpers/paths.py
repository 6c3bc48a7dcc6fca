"""Paths of the source checkout."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

__all__ = ["EXAMPLES", "ROOT", "load_benchmark", "load_example"]

#: The repository root (holds ``src/``, ``tests/`` and ``examples/``).
ROOT = Path(__file__).resolve().parents[2]
#: The example system, study and grasp files.
EXAMPLES = ROOT / "examples"


def load_benchmark(name: str) -> ModuleType:
    """The benchmark script ``benchmarks/<name>.py`` imported as a module (its ``main`` is not
    run), so that a test can run a small version of it."""
    return _load_script(ROOT / "benchmarks" / f"{name}.py", name)


def load_example(name: str) -> ModuleType:
    """The example script ``examples/<name>.py`` imported as a module (its ``main`` is not
    run)."""
    return _load_script(EXAMPLES / f"{name}.py", name)


def _load_script(path: Path, name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
