"""Small self-contained HTML summaries for notebooks (``_repr_html_``).

* :func:`certificate_html` — one :class:`asymdesign.Certificate`: verdict badge and the figures
  ``alpha, beta, gamma, gamma_d, ratio, margin, admissible_scale, tolerance`` and the reason
  (and ``delta`` with the reduced ``alpha`` for a gyroscopic system).
* :func:`design_result_html` — a :class:`asymdesign.design.result.DesignResult`: status, optimum,
  the core's re-verified certificate and the exact optimum beside it.
* :func:`sweep_html` — a sweep result (duck-typed like :class:`asymdesign.sweep.SweepResult`):
  parameter ranges, verdict counts per method, exact stability count, and the first rows.
* :func:`table_html` — the generic two-column or multi-column table they are built from.

Every string that comes from data (names, reasons, messages, keys) passes through
:func:`html.escape`; the markup uses inline styles only (no ``<style>`` or ``<script>``
elements, nothing that leaks into the rest of a notebook page).
"""

from __future__ import annotations

import html
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from ..criteria import VERDICTS_BY_STRENGTH, get, names
from .format import fmt, gyroscopic, gyroscopic_note, method_label

__all__ = [
    "VERDICT_COLOURS",
    "certificate_html",
    "design_result_html",
    "study_result_html",
    "sweep_html",
    "table_html",
    "verdict_badge",
]

#: (text colour, background colour) of each verdict; also used for design statuses.
VERDICT_COLOURS: dict[str, tuple[str, str]] = {
    "certified": ("#0f5132", "#d1e7dd"),
    "not certified": ("#842029", "#f8d7da"),
    "inconclusive": ("#664d03", "#fff3cd"),
    "not applicable": ("#41464b", "#e2e3e5"),
    "invalid": ("#ffffff", "#6c757d"),
    "stable": ("#0f5132", "#d1e7dd"),
    "unstable": ("#842029", "#f8d7da"),
    "optimal": ("#0f5132", "#d1e7dd"),
    "infeasible": ("#842029", "#f8d7da"),
    "unbounded": ("#842029", "#f8d7da"),
    "failed": ("#842029", "#f8d7da"),
}
_NEUTRAL = ("#212529", "#e9ecef")
_TABLE = ('style="border-collapse:collapse;font-family:monospace,monospace;font-size:90%;'
          'margin:0.3em 0"')
_CELL = 'style="border:1px solid #ccc;padding:2px 8px;text-align:left;vertical-align:top"'
_HEAD = ('style="border:1px solid #ccc;padding:2px 8px;text-align:left;background:#f3f3f3;'
         'font-weight:bold"')
_MAX_ITEMS = 8  # array-valued cells show at most this many entries


class _Html(str):
    """A string that is already markup: :func:`table_html` does not escape it."""

    __slots__ = ()


def _esc(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _format(value: Any) -> str:
    """Plain text of a cell value: floats to 6 significant digits, ``inf``, ``nan``, yes/no."""
    if value is None:
        return "-"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return fmt(value)
    if isinstance(value, np.ndarray | list | tuple):
        flat = np.asarray(value, dtype=object).ravel().tolist()
        items = [_format(v) for v in flat[:_MAX_ITEMS]]
        if len(flat) > _MAX_ITEMS:
            items.append(f"... ({len(flat)} entries)")
        return "[" + ", ".join(items) + "]"
    return str(value)


def _cell(value: Any) -> str:
    return value if isinstance(value, _Html) else _esc(_format(value))


def verdict_badge(verdict: str) -> str:
    """A colour-coded inline badge for a verdict or status string (escaped)."""
    fg, bg = VERDICT_COLOURS.get(str(verdict), _NEUTRAL)
    return _Html(f'<span style="color:{fg};background:{bg};padding:1px 6px;border-radius:3px;'
                 f'font-weight:bold">{_esc(verdict)}</span>')


def table_html(rows: Mapping[str, Any] | Iterable[Sequence[Any]], *,
               header: Sequence[Any] | None = None, caption: str | None = None) -> str:
    """An HTML table with every cell escaped.

    Parameters
    ----------
    rows : mapping or iterable of sequences
        A mapping gives a two-column table ``key | value``; otherwise each item is one row.
        Cell values are formatted by type: floats to 6 significant digits (``inf``, ``nan``),
        booleans ``yes``/``no``, ``None`` ``-``, arrays as bracketed lists (at most 8 entries).
    header : sequence of str, optional
        Column headings (escaped like the cells).
    caption : str, optional

    Returns
    -------
    str
        ``<table>...</table>`` with inline styles.
    """
    items = list(rows.items()) if isinstance(rows, Mapping) else [tuple(r) for r in rows]
    parts = [f"<table {_TABLE}>"]
    if caption is not None:
        parts.append(f'<caption style="text-align:left;font-weight:bold">{_esc(caption)}'
                     "</caption>")
    if header is not None:
        parts.append("<thead><tr>" + "".join(f"<th {_HEAD}>{_cell(h)}</th>" for h in header)
                     + "</tr></thead>")
    parts.append("<tbody>")
    for row in items:
        parts.append("<tr>" + "".join(f"<td {_CELL}>{_cell(v)}</td>" for v in row) + "</tr>")
    parts.append("</tbody></table>")
    return "".join(parts)


def _box(title: str, body: str) -> str:
    return (f'<div style="display:inline-block;margin:0.2em 0">'
            f'<div style="font-weight:bold;margin-bottom:0.2em">{title}</div>{body}</div>')


def certificate_html(cert: Any, *, title: str | None = None) -> str:
    """HTML summary of a :class:`asymdesign.Certificate`.

    Parameters
    ----------
    cert : Certificate
        Read through its attributes ``method, verdict, alpha, beta, gamma, gamma_d, ratio,
        margin, admissible_scale, tolerance, reason``.
    title : str, optional
        Heading; default ``"Certificate: <method>"``.

    Returns
    -------
    str
        A heading with the colour-coded verdict and a table of the figures, with the criterion
        (``gamma < beta sqrt(alpha)`` for Theorem 1, ``gamma_d < sqrt(alpha)`` for the
        damping-weighted bound, docs/theory.md, "Certificates").
    """
    method = str(cert.method)
    criterion = get(method).condition if method in names() else ""
    rows: list[tuple[str, Any]] = [
        ("verdict", verdict_badge(cert.verdict)),
        ("method", method_label(method)),
        ("criterion", criterion or None),
        ("alpha = lambda_min(Ks, M)", cert.alpha),
        ("beta = lambda_min(Kd, M)", cert.beta),
        ("gamma = ||Ka~||_2", cert.gamma),
        ("gamma_d = rho(Kd^-1 Ka)", cert.gamma_d),
        *([("delta = ||G~||_2", cert.delta), ("gyroscopic", gyroscopic_note(cert))]
          if gyroscopic(cert) else []),
        ("ratio", cert.ratio),
        ("margin", cert.margin),
        ("admissible_scale", cert.admissible_scale),
        ("tolerance", cert.tolerance),
        ("reason", cert.reason),
    ]
    head = _esc(title if title is not None else f"Certificate: {method}")
    return _box(f"{head} {verdict_badge(cert.verdict)}", table_html(rows))


def design_result_html(result: Any, *, title: str | None = None) -> str:
    """HTML summary of a :class:`asymdesign.design.result.DesignResult`.

    Parameters
    ----------
    result : DesignResult
        Read through its attributes (problem, method, status, names, x, objective,
        certified_x, certified_objective, certificate, solver, solver_status, solve_time,
        iterations, exact, exact_ratio, message, extra).
    title : str, optional
        Heading; default ``"Design: <problem> (<method>)"``.

    Returns
    -------
    str
        A heading with the colour-coded status, a table of the solver's optimum and of the
        core-certified point, the exact optimum (when present) and the nested
        :func:`certificate_html` of the re-verified certificate.
    """
    names = tuple(getattr(result, "names", ()) or ())

    def point(x: Any) -> Any:
        if x is None:
            return None
        arr = np.atleast_1d(np.asarray(x, dtype=float))
        if names and len(names) == arr.size:
            return ", ".join(f"{n} = {_format(v)}" for n, v in zip(names, arr, strict=True))
        return arr

    rows: list[tuple[str, Any]] = [
        ("status", verdict_badge(result.status)),
        ("problem", result.problem),
        ("method", method_label(str(result.method))),
        ("x (solver)", point(result.x)),
        ("objective (solver)", result.objective),
        ("certified_x (re-verified)", point(result.certified_x)),
        ("certified objective", result.certified_objective),
        ("solver", f"{result.solver} ({result.solver_status})"),
        ("solve time [s]", result.solve_time),
        ("iterations", result.iterations),
    ]
    exact = getattr(result, "exact", None)
    if exact is not None:
        rows += [
            ("exact optimum x", point(exact.x)),
            ("exact objective", exact.objective),
            ("exact method / status", f"{exact.method} / {exact.status}"),
            ("exact spectral abscissa", exact.spectral_abscissa),
            ("exact bracket", None if exact.bracket is None else list(exact.bracket)),
            ("criterion / exact objective", getattr(result, "exact_ratio", None)),
        ]
    if getattr(result, "message", ""):
        rows.append(("message", result.message))
    for key, value in (getattr(result, "extra", None) or {}).items():
        text = _format(value)
        rows.append((f"extra: {key}", text if len(text) <= 120 else text[:117] + "..."))
    head = _esc(title if title is not None else f"Design: {result.problem} ({result.method})")
    body = table_html(rows)
    cert = getattr(result, "certificate", None)
    if cert is not None:
        body += certificate_html(cert, title="Re-verified certificate at certified_x")
    return _box(f"{head} {verdict_badge(result.status)}", body)


_VERDICTS = VERDICTS_BY_STRENGTH


def _get(obj: Any, name: str, default: Any = None) -> Any:
    if isinstance(obj, Mapping):
        return obj.get(name, default)
    return getattr(obj, name, default)


def sweep_html(sweep_result: Any, *, title: str | None = None, max_rows: int = 20) -> str:
    """HTML summary of a sweep result.

    Parameters
    ----------
    sweep_result : SweepResult or mapping
        Read through ``parameters``, ``axes``, ``shape``, ``verdict`` (method -> array of
        verdict strings), ``ratio`` (method -> array), optional ``abscissa`` and the invariants
        ``alpha, beta, gamma, gamma_d``.
    title : str, optional
        Heading; default ``"Sweep over <parameters>"``.
    max_rows : int
        One-parameter sweeps list their first ``max_rows`` points (parameter, invariants,
        ratio and verdict per method, abscissa); 0 omits the list.

    Returns
    -------
    str
        Heading, a table of the parameter axes (count, min, max), a table of verdict counts per
        method (colour-coded headings) with the certified fraction and, with ``abscissa``, the
        count of exactly stable points and of certified-but-unstable points (which must be 0).
    """
    params = [str(p) for p in (_get(sweep_result, "parameters", ()) or ())]
    axes = [np.asarray(a, dtype=float) for a in (_get(sweep_result, "axes", ()) or ())]
    verdicts = {m: np.asarray(v).astype(str)
                for m, v in (_get(sweep_result, "verdict", {}) or {}).items()}
    ratios = {m: np.asarray(v, dtype=float)
              for m, v in (_get(sweep_result, "ratio", {}) or {}).items()}
    sa = _get(sweep_result, "abscissa", None)
    sa = None if sa is None else np.asarray(sa, dtype=float)
    shape = tuple(_get(sweep_result, "shape", ()) or tuple(a.size for a in axes))
    total = int(np.prod(shape)) if shape else 0

    axis_rows = [(p, a.size, float(a.min()) if a.size else None,
                  float(a.max()) if a.size else None)
                 for p, a in zip(params, axes, strict=False)]
    parts = [table_html(axis_rows, header=("parameter", "points", "min", "max"),
                        caption=f"grid {' x '.join(str(s) for s in shape)} = {total} points")]

    header = ["method", *(verdict_badge(v) for v in _VERDICTS), "certified fraction"]
    count_rows = []
    stable = None if sa is None else sa < 0.0
    for m, arr in verdicts.items():
        counts = [int(np.count_nonzero(arr == v)) for v in _VERDICTS]
        frac = counts[0] / arr.size if arr.size else None
        count_rows.append([method_label(m), *counts, frac])
    if count_rows:
        parts.append(table_html(count_rows, header=header, caption="verdicts per method"))
    if stable is not None:
        certified_any = np.zeros(stable.shape, bool)
        for arr in verdicts.values():
            if arr.shape == stable.shape:
                certified_any |= arr == "certified"
        bug = int(np.count_nonzero(certified_any & ~stable & ~np.isnan(sa)))
        bug_cell: Any = bug if bug == 0 else _Html(
            '<span style="color:#fff;background:#b02a37;padding:1px 6px;font-weight:bold">'
            f"{bug} CERTIFIED BUT UNSTABLE (bug)</span>")
        exact_rows = [
            ("exactly stable points", int(np.count_nonzero(stable))),
            ("stable but not certified (conservatism)",
             int(np.count_nonzero(stable & ~certified_any))),
            ("certified but unstable (must be 0)", bug_cell),
        ]
        parts.append(table_html(exact_rows, caption="exact spectral abscissa"))
    if len(axes) == 1 and max_rows > 0 and axes[0].size:
        parts.append(_point_rows(sweep_result, params[0] if params else "parameter", axes[0],
                                 verdicts, ratios, sa, max_rows))
    name = _get(sweep_result, "name", None)
    default = f"Sweep over {', '.join(params) or '(no parameters)'}"
    if name:
        default += f" ({name})"
    head = _esc(title if title is not None else default)
    return _box(head, "".join(parts))


def _point_rows(sweep_result: Any, parameter: str, values: np.ndarray,
                verdicts: Mapping[str, np.ndarray], ratios: Mapping[str, np.ndarray],
                sa: np.ndarray | None, max_rows: int) -> str:
    figures = {k: _get(sweep_result, k, None) for k in ("alpha", "beta", "gamma", "gamma_d",
                                                         "delta")}
    figures = {k: np.asarray(v, dtype=float) for k, v in figures.items() if v is not None}
    if "delta" in figures and not np.any(figures["delta"] > 0):  # shown for gyroscopic sweeps
        del figures["delta"]
    header = [parameter, *figures]
    for m in verdicts:
        header += [f"ratio {m}", f"verdict {m}"]
    if sa is not None:
        header.append("abscissa")
    rows = []
    n = min(values.size, max_rows)
    for k in range(n):
        row: list[Any] = [float(values[k])]
        row += [float(v[k]) for v in figures.values()]
        for m, arr in verdicts.items():
            row += [float(ratios[m][k]) if m in ratios else None, verdict_badge(arr[k])]
        if sa is not None:
            row.append(float(sa[k]))
        rows.append(row)
    caption = (f"first {n} of {values.size} points" if values.size > n
               else f"all {values.size} points")
    return table_html(rows, header=header, caption=caption)


def study_result_html(result: Any) -> str:
    """HTML summary of a study run (:class:`asymdesign.studies.StudyResult`): one row per
    analysis with its headline and output files."""
    rows = [(a.name, a.type, a.headline or (a.summary[0] if a.summary else ""),
             ", ".join(a.outputs))
            for a in result.analyses]
    head = (f"<b>study {html.escape(result.name or result.source or '')}</b>: "
            f"{len(result.analyses)} analyses, {len(result.outputs)} files in "
            f"<code>{html.escape(result.outdir)}</code> ({result.elapsed:.1f} s)")
    body = table_html(rows, header=["analysis", "type", "result", "outputs"])
    return f"<div>{head}{body}</div>"
