"""The registry of analysis types: ``type`` of an ``[[analysis]]`` table -> its runner.

An analysis module registers its runner with :func:`register`; the runner is called as
``runner(study, analysis, writer, quiet)`` and returns an
:class:`~asymdesign.studies.result.AnalysisResult`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["RUNNERS", "Runner", "analysis_types", "register"]

#: ``runner(study, analysis, writer, quiet) -> AnalysisResult``.
Runner = Callable[[Any, Any, Any, bool], Any]

#: Analysis type -> runner, in the order the modules registered them.
RUNNERS: dict[str, Runner] = {}


def register(name: str) -> Callable[[Runner], Runner]:
    """Decorator: register a runner for the analysis type ``name``.

    Parameters
    ----------
    name : str
        The ``type`` of the ``[[analysis]]`` tables it runs.

    Returns
    -------
    callable
        The decorator (it returns the runner unchanged).
    """
    def decorate(runner: Runner) -> Runner:
        if name in RUNNERS:
            raise ValueError(f"analysis type {name!r} is already registered")
        RUNNERS[name] = runner
        return runner

    return decorate


def analysis_types() -> tuple[str, ...]:
    """The registered analysis types, in registration order."""
    return tuple(RUNNERS)
