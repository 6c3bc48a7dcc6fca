"""Moved to :mod:`asymdesign.report.html`; this path re-exports it."""

from .report.html import (
    VERDICT_COLOURS,
    certificate_html,
    design_result_html,
    sweep_html,
    table_html,
    verdict_badge,
)

__all__ = [
    "VERDICT_COLOURS",
    "certificate_html",
    "design_result_html",
    "sweep_html",
    "table_html",
    "verdict_badge",
]
