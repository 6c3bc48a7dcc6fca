"""Study runs: one module per analysis type, a registry, the runner and the writer.

* :mod:`asymdesign.studies.registry` — analysis type -> runner (:func:`register`).
* :mod:`asymdesign.studies.certify`, ``sweep``, ``derive``, ``design``, ``grasp``, ``loci``,
  ``rotor`` — one
  module per analysis type; each registers its runner when imported (below, in the order of the
  schema). Adding an analysis type is one new module (and its import here).
* :mod:`asymdesign.studies.runner` — :func:`run_study`: every analysis in order, then
  ``derivation.tex``, ``results.json`` and ``report.md``.
* :mod:`asymdesign.studies.writer` — :class:`Writer`: files in the output directory.
* :mod:`asymdesign.studies.result` — :class:`AnalysisResult`, :class:`StudyResult`.

The readable lines of each analysis come from :mod:`asymdesign.report.markdown`; the study file
is parsed by :func:`asymdesign.studies.load.load_study_file`.
"""

# isort: off
# importing each analysis module registers its runner; this order is the schema's
from . import certify, sweep, derive, design, grasp, loci, rotor  # noqa: F401
# isort: on
from .registry import RUNNERS, analysis_types, register
from .result import AnalysisResult, StudyResult
from .runner import run_study
from .writer import Writer

#: Analysis types of ``[[analysis]]`` tables, in the order of the schema.
ANALYSIS_TYPES = analysis_types()

__all__ = [
    "ANALYSIS_TYPES",
    "RUNNERS",
    "AnalysisResult",
    "StudyResult",
    "Writer",
    "analysis_types",
    "register",
    "run_study",
]
