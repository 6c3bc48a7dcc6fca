"""Paths of the source checkout."""

from __future__ import annotations

from pathlib import Path

__all__ = ["EXAMPLES", "ROOT"]

#: The repository root (holds ``src/``, ``tests/`` and ``examples/``).
ROOT = Path(__file__).resolve().parents[2]
#: The example system, study and grasp files.
EXAMPLES = ROOT / "examples"
