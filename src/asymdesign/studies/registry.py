"""The registry of analysis types: ``type`` of an ``[[analysis]]`` table -> its runner.

An analysis module registers its runner and its options builder with :func:`register`; the
runner is called as
``runner(study, analysis, writer, quiet)`` and returns an
:class:`~asymdesign.studies.result.AnalysisResult`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["OPTIONS", "RUNNERS", "Options", "Runner", "analysis_types", "register",
           "substituted"]

#: ``runner(study, analysis, writer, quiet) -> AnalysisResult``.
Runner = Callable[[Any, Any, Any, bool], Any]
#: ``options(context, parametric_system) -> dict``: the analysis's options, built when the study
#: file loads from its parsed ``[[analysis]]`` table (:mod:`asymdesign.files.analyses`).
Options = Callable[[Any, Any], dict[str, Any]]

#: Analysis type -> runner, in the order the modules registered them.
RUNNERS: dict[str, Runner] = {}
#: Analysis type -> options builder.
OPTIONS: dict[str, Options] = {}


def register(name: str, *, options: Options) -> Callable[[Runner], Runner]:
    """Decorator: register a runner and its options builder for the analysis type ``name``.

    Parameters
    ----------
    name : str
        The ``type`` of the ``[[analysis]]`` tables it runs.
    options : callable
        Builds the analysis's options when the study file loads.

    Returns
    -------
    callable
        The decorator (it returns the runner unchanged).
    """
    def decorate(runner: Runner) -> Runner:
        if name in RUNNERS:
            raise ValueError(f"analysis type {name!r} is already registered")
        RUNNERS[name] = runner
        OPTIONS[name] = options
        return runner

    return decorate


def substituted(psys: Any, fixed: dict[str, tuple[Any, float]]) -> Any:
    """``psys`` with the ``fixed`` parameters substituted (exact values), or ``psys``."""
    return psys.subs({n: v[0] for n, v in fixed.items()}) if fixed else psys


def analysis_types() -> tuple[str, ...]:
    """The registered analysis types, in registration order."""
    return tuple(RUNNERS)
