"""The printers: command-line text, report Markdown, HTML and LaTeX, one per result type.

* :mod:`asymdesign.report.format` — the formatting primitives every printer shares: the number
  formatter :func:`fmt` (with :func:`percent` and :func:`degrees`), the method labels
  (:func:`method_label`), parameter sets (:func:`set_text`) and tables.
* :mod:`asymdesign.report.text` — :func:`text_lines`, the command line's text report,
  dispatched on the result's class.
* :mod:`asymdesign.report.markdown` — the summaries and the ``report.md`` of a study.
* :mod:`asymdesign.report.html` — notebook summaries (``_repr_html_``).
* :mod:`asymdesign.report.latex` — LaTeX of derivations (``to_latex``, ``_repr_latex_``).

Importing this package registers with :mod:`asymdesign.display` the printers that results of
lower layers use (they never import a printer): ``derivation_latex``,
``derivation_latex_inline``, ``certificate_html``, ``design_result_html`` and ``sweep_html``.
"""

from typing import Any

from .. import display
from . import html
from .format import fmt, method_label, set_text
from .text import text_lines

__all__ = ["fmt", "method_label", "set_text", "text_lines"]


def _derivation_latex(d: Any) -> str:
    from .latex import derivation_latex

    return derivation_latex(d)


def _derivation_latex_inline(d: Any) -> str:
    from .latex import derivation_latex_inline

    return derivation_latex_inline(d)


display.register("derivation_latex", _derivation_latex)
display.register("derivation_latex_inline", _derivation_latex_inline)
display.register("certificate_html", html.certificate_html)
display.register("design_result_html", html.design_result_html)
display.register("sweep_html", html.sweep_html)
