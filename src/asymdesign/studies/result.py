"""The results of a study run: an :class:`AnalysisResult` per analysis, a :class:`StudyResult`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..report.html import study_result_html

__all__ = ["AnalysisResult", "StudyResult"]


@dataclass(frozen=True)
class AnalysisResult:
    """The outcome of one analysis.

    Attributes
    ----------
    name, type, title : str
    summary : tuple of str
        Short readable lines (limits with their brackets and tolerances).
    outputs : tuple of str
        Files written, relative to the output directory.
    charts : tuple of str
        The PNG charts among ``outputs`` (embedded in the report).
    data : dict
        JSON-ready result (the ``to_dict()`` of the underlying results).
    elapsed : float
        Seconds.
    details : tuple of str
        Extra Markdown for the report (tables).
    result : Any
        The underlying result object(s) (``SweepResult``, ``Comparison``, ...).
    headline : str
        One line for progress output and the HTML summary.
    """

    name: str
    type: str
    title: str
    summary: tuple[str, ...]
    outputs: tuple[str, ...]
    charts: tuple[str, ...]
    data: dict[str, Any] = field(repr=False, compare=False)
    elapsed: float = 0.0
    details: tuple[str, ...] = field(default=(), repr=False)  # extra Markdown (tables)
    result: Any = field(default=None, repr=False, compare=False)
    headline: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the entry of ``results.json``'s ``analyses``)."""
        return {"name": self.name, "type": self.type, "title": self.title,
                "headline": self.headline or (self.summary[0] if self.summary else ""),
                "summary": list(self.summary), "outputs": list(self.outputs),
                "elapsed": self.elapsed, "result": self.data}


@dataclass(frozen=True)
class StudyResult:
    """Everything :func:`run_study` wrote.

    Attributes
    ----------
    name, description : str or None
    source : str
        The study file ("" for a study built in memory).
    outdir : str
        The output directory.
    analyses : tuple of AnalysisResult
    outputs : tuple of str
        Every file written, relative to ``outdir`` (``results.json`` and ``report.md`` last).
    elapsed : float
        Seconds for the whole run.
    """

    name: str | None
    description: str | None
    source: str
    outdir: str
    analyses: tuple[AnalysisResult, ...]
    outputs: tuple[str, ...]
    elapsed: float

    def path(self, output: str) -> Path:
        """Absolute path of one of :attr:`outputs`."""
        return Path(self.outdir) / output

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (``results.json``)."""
        from ..version import __version__

        return {"name": self.name, "description": self.description, "file": self.source,
                "asymdesign": __version__, "outdir": self.outdir,
                "outputs": list(self.outputs), "elapsed": self.elapsed,
                "analyses": [a.to_dict() for a in self.analyses]}

    def _repr_html_(self) -> str:
        """HTML summary for notebooks (:func:`asymdesign.report.html.study_result_html`)."""
        return study_result_html(self)
