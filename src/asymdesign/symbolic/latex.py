"""Moved to :mod:`asymdesign.report.latex`; this path re-exports it."""

from ..report.latex import (
    derivation_latex,
    derivation_latex_inline,
    set_latex,
    study_latex,
    tex,
)

__all__ = ["derivation_latex", "derivation_latex_inline", "set_latex", "study_latex", "tex"]
