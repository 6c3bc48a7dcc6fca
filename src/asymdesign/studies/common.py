"""What several analysis types share: charts and searches whose errors name what failed."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..errors import ModelError

__all__ = ["chart", "preload"]


def chart(make: Callable[[], Any]) -> Any:
    """Run a chart function; its ModelError names the chart."""
    try:
        return make()
    except ModelError as exc:
        raise ModelError(f"chart: {exc}") from None


def preload(run: Callable[[], Any]) -> Any:
    """Run a preload search; its ValueError (other than ModelError) becomes a ModelError."""
    try:
        return run()
    except ValueError as exc:
        if isinstance(exc, ModelError):
            raise
        raise ModelError(f"preload: {exc}") from None
