"""Study files end to end: parameters with ranges, a parametric system and a list of analyses.

``asymdesign study FILE [-o OUTDIR] [--quiet]`` (or :func:`run_study`) reads one TOML/JSON file,
runs every analysis it lists and writes ``OUTDIR/``: ``results.json`` (strict JSON), one CSV per
table, charts as PNG and SVG, ``derivation.tex`` when a derivation is asked for, and
``report.md`` linking (and embedding) all of them. The full schema is in ``docs/study.md``.

Schema (every key other than these is an error naming the key path and its line)::

    name = "two_dof"                          # optional
    description = "..."                       # optional

    [parameters]                              # optional when only grasp analyses are listed
    s = { min = 0, max = 4, num = 201, unit = "N/m" }   # a range: np.linspace(min, max, num)
    d = { min = 0.25, max = 4, num = 61, value = 1, positive = true }
    k = { value = "3/2" }                     # no range: a fixed (nominal) value only
    # keys: min, max (numbers or expression strings, together), num (integer >= 1, default
    # 101), unit (string), value (nominal value used where an analysis fixes the parameter),
    # real / positive / nonnegative (assumptions, as in derivation studies)

    [system]                                  # numbers or expression strings (whitelist parser)
    M  = [[1, 0], [0, 2]]
    Kd = [["2*d/5", "d/10"], ["d/10", "3*d/10"]]
    Kp = [[3, "s - 1/2"], ["-s - 1/2", 2]]

    [[analysis]]                              # one table per analysis, run in order
    type = "sweep"                            # certify | sweep | derive | design | grasp | loci
    name = "margin"                           # optional: output file stem (letters, digits,
                                              #   '_' and '-'), default the type (+ _2, _3, ...)
    title = "..."                             # optional: heading in the report

Analysis types and their keys (``fixed`` / ``at`` give parameter values, numbers or expression
strings; parameters not given there take their ``value``):

``certify``
    ``at = { s = 0.25 }`` (or a list of such tables), ``rtol``. Every certificate and the exact
    verdict (:func:`asymdesign.compare`) plus the Lyapunov check at each point.
``sweep``
    ``parameters = ["s"]`` or ``["s", "d"]`` (default: every ranged parameter not in ``fixed``),
    ``fixed``, ``exact = true``, ``method = "best"``, ``refine = true`` (1 parameter: criterion
    limits by bisection and the exact boundary by Brent, :func:`asymdesign.stability_boundary`),
    ``xtol = 1e-10``. Batched by :func:`asymdesign.sweep.sweep`; margin chart (1 parameter) or
    stability chart (2 parameters).
``derive``
    The keys of a derivation study's ``[derive]`` table (:mod:`asymdesign.symbolic.study`):
    ``methods``, ``parameter``, ``domain`` (default the parameter's range), ``fixed`` (default
    the other parameters' values), ``exact``. Closed forms, admissible and exact sets;
    ``derivation.tex`` (:func:`asymdesign.symbolic.latex.study_latex`).
``design``
    The keys of a design study's ``[design]`` table (:mod:`asymdesign.design.study`):
    ``problem``, ``method``, ``objective``, ``bounds`` (default the free parameters' ranges),
    ``constraints``, ``exact``, ``n_starts``, ``seed``; plus ``fixed`` (parameters substituted
    before the design; ``max_asymmetry`` fixes every parameter, by default at its value).
``grasp``
    Either ``wedge = { mu = 0.9, ... }`` (the two-finger wedge family,
    :func:`asymdesign.grasp.wedge.wedge_study`; overrides of its numeric defaults) with ``n``
    (sampled angles, default 41) and ``phi_max_deg``, or ``file = "grasp.toml"`` (a grasp
    description, :mod:`asymdesign.grasp.study`, relative to the study file). Optional
    ``preload = { kind = "force", scale = [0.5, 4], n_grid = 21, phi_deg = 25 }``: the largest
    certified and exactly stable preload scale (:func:`asymdesign.grasp.max_preload`;
    ``phi_deg``, the wedge's head angle, is required for the wedge).
``loci``
    ``parameter`` (default the only ranged parameter), ``fixed``, ``num`` (default
    ``min(num, 51)`` of the parameter): eigenvalues in the complex plane along the range.

The file is read by :mod:`asymdesign.files.analyses`. Expression strings go through
:func:`asymdesign.files.parse_expression` (a whitelist); nothing from
the file is passed to ``eval`` or ``sympify``. Invalid files raise
:class:`~asymdesign.errors.ModelError` ``"<file>: <key path> (line N): <why>"``.
"""

from __future__ import annotations

import argparse
import csv
import html
import math
import os
import sys
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .errors import ModelError
from .files import (
    Located,
    check_keys,
    dumps_json,
    format_number,
    load_file,
    parse_header,
    parse_parameters,
    table,
    type_name,
)
from .files.analyses import (
    ANALYSIS_TYPES,
    STUDY_KEYS,
    AnalysisContext,
    Parameter,
    analysis_entries,
    parameter_assumptions,
    parse_certify_analysis,
    parse_derive_analysis,
    parse_design_analysis,
    parse_grasp_analysis,
    parse_loci_analysis,
    parse_study_parameters,
    parse_sweep_analysis,
)

__all__ = [
    "ANALYSIS_TYPES",
    "Analysis",
    "AnalysisResult",
    "Parameter",
    "Study",
    "StudyResult",
    "add_study_parser",
    "load_study_file",
    "main",
    "run_study",
    "run_study_command",
]

_LABELS = {"shapiro": "Theorem 1 (shapiro)", "damping_weighted": "damping-weighted",
           "best": "best", "exact": "exact"}
_PROG = "asymdesign"


# ---------------------------------------------------------------------------------------------
# parsed study (the file is read by asymdesign.files.analyses)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Analysis:
    """One ``[[analysis]]`` entry, parsed: ``options`` holds the validated keys of its type."""

    index: int
    type: str
    name: str
    title: str | None
    options: dict[str, Any] = field(repr=False)


@dataclass(frozen=True)
class Study:
    """A parsed study file (:func:`load_study_file`)."""

    name: str | None
    description: str | None
    source: str
    parameters: dict[str, Parameter]
    system: Any  # ParametricSystem or None
    analyses: tuple[Analysis, ...]

    @property
    def directory(self) -> Path:
        """Directory of the study file (grasp files are relative to it)."""
        return Path(self.source).resolve().parent if self.source else Path.cwd()


def load_study_file(path: str | os.PathLike[str]) -> Study:
    """Parse and validate a study file (schema in the module docstring and ``docs/study.md``).

    Raises
    ------
    ModelError
        ``"<file>: <key path> (line N): <why>"``: unknown keys, wrong types, unknown symbols in
        expressions, empty ranges (``num < 1``, ``min > max``), unknown analysis types, values
        outside a parameter's declared sign, or a file that cannot be read.
    """
    where = os.fspath(path)
    return load_file(path, lambda loc, data: _build(loc, data, where))


def _build(loc: Located, data: dict[str, Any], source: str) -> Study:
    from .symbolic.study import parametric_system

    check_keys(loc, data, STUDY_KEYS, "")
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise loc.error(key, f"must be a string (got {type_name(data[key])})", key)
    spec = table(loc, data, "parameters", False)
    assumptions = parameter_assumptions(loc, spec)
    if "system" in data:
        header = parse_header(loc, {k: v for k, v in data.items() if k in ("name", "system")},
                              (), allow_no_parameters=True, parameters=assumptions)
        symbols, psys = header.symbols, parametric_system(header, loc)
    else:
        symbols = parse_parameters(loc, assumptions, allow_empty=True)
        psys = None
    params = parse_study_parameters(loc, spec, symbols)
    directory = Path(source).resolve().parent if source else Path.cwd()
    entries = analysis_entries(loc, data, params, has_system=psys is not None,
                               directory=directory)
    analyses = tuple(Analysis(e.index, e.type, e.name, e.title,
                              _OPTIONS[e.type](e.context, psys)) for e in entries)
    return Study(data.get("name"), data.get("description"), source, params, psys, analyses)


def _substituted(psys: Any, fixed: dict[str, tuple[Any, float]]) -> Any:
    return psys.subs({n: v[0] for n, v in fixed.items()}) if fixed else psys


def _certify_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    from .criteria import DEFAULT_RTOL

    return parse_certify_analysis(ctx, default_rtol=DEFAULT_RTOL)


def _sweep_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    from .batch import BATCH_METHODS

    o = parse_sweep_analysis(ctx, methods=BATCH_METHODS)
    return {"parameters": o["parameters"], "fixed": {n: v[1] for n, v in o["fixed"].items()},
            "system": _substituted(psys, o["fixed"]), "method": o["method"],
            "exact": o["exact"], "refine": o["refine"], "xtol": o["xtol"]}


def _loci_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    o = parse_loci_analysis(ctx)
    return {"parameter": o["parameter"], "fixed": {n: v[1] for n, v in o["fixed"].items()},
            "system": _substituted(psys, o["fixed"]), "num": o["num"]}


def _derive_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    from .criteria import METHODS
    from .symbolic.study import derive_study

    symbols = {n: p.symbol for n, p in ctx.params.items()}
    section = parse_derive_analysis(ctx, symbols, methods=METHODS)
    return {"study": derive_study(psys, section)}


def _design_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    from .criteria import METHODS
    from .design.study import PROBLEMS, design_study

    section, fixed = parse_design_analysis(ctx, problems=PROBLEMS, methods=METHODS)
    study = design_study(_substituted(psys, fixed), section, where=ctx.base)
    return {"study": study, "fixed": {n: v[1] for n, v in fixed.items()}}


def _grasp_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    from .grasp.synthesis import KINDS
    from .grasp.wedge import DEFAULTS

    o = parse_grasp_analysis(ctx, wedge_keys=[k for k in DEFAULTS if k != "law"], kinds=KINDS)
    if "path" not in o:
        return o
    from .grasp.study import load_grasp_study

    try:
        grasp = load_grasp_study(o["path"])
    except ModelError as exc:
        raise ctx.err("file", str(exc)) from None
    return {"study": grasp, "file": o["file"], "preload": o["preload"]}


_OPTIONS = {"certify": _certify_options, "sweep": _sweep_options, "derive": _derive_options,
            "design": _design_options, "grasp": _grasp_options, "loci": _loci_options}


# ---------------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------------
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
        from . import __version__

        return {"name": self.name, "description": self.description, "file": self.source,
                "asymdesign": __version__, "outdir": self.outdir,
                "outputs": list(self.outputs), "elapsed": self.elapsed,
                "analyses": [a.to_dict() for a in self.analyses]}

    def _repr_html_(self) -> str:
        rows = [(a.name, a.type, a.headline or (a.summary[0] if a.summary else ""),
                 ", ".join(a.outputs))
                for a in self.analyses]
        head = (f"<b>study {html.escape(self.name or self.source or '')}</b>: "
                f"{len(self.analyses)} analyses, {len(self.outputs)} files in "
                f"<code>{html.escape(self.outdir)}</code> ({self.elapsed:.1f} s)")
        try:
            from .html import table_html
        except ImportError:  # pragma: no cover - html.py is part of the package
            table_html = None
        if table_html is not None:
            body = table_html(rows, header=["analysis", "type", "result", "outputs"])
        else:  # pragma: no cover
            cells = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r)
                            + "</tr>" for r in rows)
            body = f"<table>{cells}</table>"
        return f"<div>{head}{body}</div>"


class _Writer:
    """Writes files into the output directory and records them (relative names)."""

    def __init__(self, outdir: Path):
        self.dir = outdir
        self.files: list[str] = []

    def _add(self, name: str) -> str:
        if name not in self.files:
            self.files.append(name)
        return name

    def csv(self, name: str, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
        with open(self.dir / name, "w", encoding="utf-8", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(list(header))
            w.writerows([[_csv_cell(v) for v in row] for row in rows])
        return self._add(name)

    def sweep_csv(self, name: str, result: Any) -> str:
        result.to_csv(self.dir / name)
        return self._add(name)

    def chart(self, stem: str, fig_or_ax: Any) -> tuple[str, str]:
        from .plot import save

        save(fig_or_ax, self.dir / f"{stem}.png", dpi=110)
        save(fig_or_ax, self.dir / f"{stem}.svg")
        return self._add(f"{stem}.png"), self._add(f"{stem}.svg")

    def text(self, name: str, text: str) -> str:
        (self.dir / name).write_text(text, encoding="utf-8")
        return self._add(name)


def _csv_cell(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return v


_g = format_number  # ``f"{x:.6g}"`` with -, nan, inf (asymdesign.files.values)


def _pct(x: float | None) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.1f} %"


# ---------------------------------------------------------------------------------------------
# running
# ---------------------------------------------------------------------------------------------
def run_study(path_or_study: str | os.PathLike[str] | Study, outdir: str | os.PathLike[str], *,
              progress: bool | None = None, quiet: bool = False) -> StudyResult:
    """Run every analysis of a study and write tables, charts, ``results.json`` and ``report.md``.

    Parameters
    ----------
    path_or_study : path or Study
        A study file (parsed by :func:`load_study_file`) or a parsed :class:`Study`.
    outdir : path
        Output directory (created; existing files of the same names are replaced, others are
        left alone).
    progress : bool, optional
        A ``tqdm`` progress bar over the analyses on stderr; ``None``: when stderr is a terminal
        and there is more than one analysis.
    quiet : bool
        Print nothing (no progress lines or bar, warnings silenced); errors still raise.

    Returns
    -------
    StudyResult

    Raises
    ------
    ModelError
        Invalid study (naming the key and line) or an analysis that cannot run (naming it).
    OSError
        When the output directory or a file cannot be written.
    """
    t0 = time.perf_counter()
    study = path_or_study if isinstance(path_or_study, Study) else load_study_file(path_or_study)
    out = Path(os.fspath(outdir))
    out.mkdir(parents=True, exist_ok=True)
    writer = _Writer(out)
    show = (not quiet) and (progress if progress is not None else _isatty() and
                            len(study.analyses) > 1)
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=len(study.analyses), unit="analysis", desc="study", file=sys.stderr,
                   leave=False)

    def say(text: str) -> None:
        if quiet:
            return
        if bar is not None:
            bar.write(text, file=sys.stdout)
        else:
            print(text, file=sys.stdout)

    results: list[AnalysisResult] = []
    try:
        with warnings.catch_warnings():
            if quiet:
                warnings.simplefilter("ignore")
            for k, a in enumerate(study.analyses):
                if bar is not None:
                    bar.set_description(f"{a.type} {a.name}")
                t = time.perf_counter()
                try:
                    res = _RUNNERS[a.type](study, a, writer, quiet)
                except ModelError as exc:
                    src = f"{study.source}: " if study.source else ""
                    raise ModelError(f"{src}analysis[{a.index}] ({a.type} {a.name!r}): {exc}"
                                     ) from None
                res = replace(res, elapsed=time.perf_counter() - t)
                results.append(res)
                first = res.headline or (res.summary[0] if res.summary else "done")
                say(f"[{k + 1}/{len(study.analyses)}] {a.type} {a.name}: {first} "
                    f"({res.elapsed:.1f} s)")
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    derivations = [d for r in results if r.type == "derive" for d in r.result.values()]
    if derivations:
        from .symbolic.latex import study_latex

        writer.text("derivation.tex", study_latex(study.name, derivations))
    outputs = [*writer.files, "results.json", "report.md"]
    result = StudyResult(study.name, study.description, study.source, os.fspath(out),
                         tuple(results), tuple(outputs), time.perf_counter() - t0)
    writer.text("results.json", dumps_json(result.to_dict()) + "\n")
    writer.text("report.md", _report(study, result))
    say(f"wrote {len(outputs)} files to {os.fspath(out)} (report: "
        f"{os.fspath(out / 'report.md')})")
    return result


def _isatty() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def _point_label(study: Study, values: dict[str, float]) -> str:
    return ", ".join(study.parameters[n].label(v) for n, v in values.items()) or "no parameters"


def _criteria_rows(comparison: Any) -> list[list[Any]]:
    rows = []
    for m, c in comparison.certificates.items():
        rows.append([m, c.alpha, c.beta, c.gamma, c.gamma_d, c.ratio, c.margin,
                     c.admissible_scale, c.verdict])
    return rows


_CRITERIA_HEADER = ["criterion", "alpha", "beta", "gamma", "gamma_d", "ratio", "margin",
                    "admissible_scale", "verdict"]


def _md_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    def cell(v: Any) -> str:
        text = _g(v) if isinstance(v, float) else str(v)
        return text.replace("|", "\\|")

    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(cell(v) for v in r) + " |" for r in rows)]


def _run_certify(study: Study, a: Analysis, w: _Writer, quiet: bool) -> AnalysisResult:
    from .exact import compare, lyapunov_check

    o = a.options
    summary, details, data, rows, raw = [], [], [], [], []
    for point in o["points"]:
        system = study.system.at(point)
        c = compare(system, rtol=o["rtol"])
        lyap = lyapunov_check(system)
        raw.append(c)
        label = _point_label(study, point)
        verdict = "stable" if c.stable else "not stable"
        summary.append(f"at {label}: exact spectral abscissa {_g(c.spectral_abscissa)} -> "
                       f"{verdict} (Lyapunov check: {'stable' if lyap.stable else 'not stable'}"
                       f"); best certificate {c.best.method}: {c.best.verdict}")
        for m, cert in c.certificates.items():
            summary.append(f"  {_LABELS[m]}: {cert.verdict}, ratio {_g(cert.ratio)}, "
                           f"admissible asymmetry scale {_g(cert.admissible_scale)}")
        crit = _criteria_rows(c)
        rows += [[*point.values(), *r, c.spectral_abscissa, c.stable] for r in crit]
        details += [f"At {label}:", "", *_md_table(_CRITERIA_HEADER, crit), "",
                    f"Exact spectral abscissa {_g(c.spectral_abscissa)} ({verdict}).", ""]
        data.append({"at": point, "comparison": c.to_dict(), "lyapunov": lyap.to_dict()})
    names = list(study.parameters)
    table = w.csv(f"{a.name}.csv", [*names, *_CRITERIA_HEADER, "spectral_abscissa", "stable"],
                  rows)
    head = "; ".join(f"{_point_label(study, pt)}: {c.best.method} {c.best.verdict}, exactly "
                     f"{'stable' if c.stable else 'unstable'}"
                     for pt, c in zip(o["points"], raw, strict=True))
    return AnalysisResult(a.name, a.type, a.title or "certificates at given points",
                          tuple(summary), (table,), (), {"points": data}, details=tuple(details),
                          result=raw, headline=head)


def _run_sweep(study: Study, a: Analysis, w: _Writer, quiet: bool) -> AnalysisResult:
    import numpy as np

    from .plot import plot_hierarchy, plot_sweep_margin, plot_sweep_stability_chart
    from .sweep import sweep

    o = a.options
    params = [study.parameters[n] for n in o["parameters"]]
    grid = {p.name: p.axis() for p in params}
    r = sweep(o["system"], grid, method=o["method"], exact=o["exact"],
              progress=False if quiet else None)
    files = [w.sweep_csv(f"{a.name}.csv", r)]
    charts: list[str] = []
    methods = [m for m in r.methods if m != "best"]
    counts = {m: {v: int(np.count_nonzero(r.verdict[m] == v)) for v in np.unique(r.verdict[m])}
              for m in r.methods}
    fixed = _point_label(study, o["fixed"]) if o["fixed"] else ""
    ranges = " x ".join(f"{p.name} in [{_g(p.min)}, {_g(p.max)}]"
                        + (f" {p.unit}" if p.unit else "") + f" ({p.num} points)" for p in params)
    summary = [f"{r.size} points, {ranges}" + (f"; fixed {fixed}" if fixed else "")
               + f"; {r.n_invalid} invalid"]
    data: dict[str, Any] = {
        "parameters": list(r.parameters), "axes": [ax.tolist() for ax in r.axes],
        "shape": list(r.shape), "fixed": o["fixed"], "method": r.method, "n": r.n,
        "exact": o["exact"], "n_invalid": r.n_invalid, "counts": counts, "csv": files[0]}
    stable = None if r.abscissa is None else (r.abscissa < 0)
    if stable is not None:
        data["stable_points"] = int(np.count_nonzero(stable))
        wrong = {m: int(np.count_nonzero(r.certified[m] & ~stable)) for m in methods}
        data["certified_but_unstable"] = wrong
    if len(params) == 1:
        p = params[0]
        ax = _plot(lambda: plot_sweep_margin(r, unit=p.unit, methods=methods, title=a.title))
        charts.append(w.chart(f"{a.name}_margin", ax)[0])
        files += [charts[-1], charts[-1][:-4] + ".svg"]
        grid_b = {m: r.boundary(m) for m in [*methods, *(["exact"] if stable is not None
                                                         else [])]}
        data["grid_boundaries"] = {m: [list(b) for b in v] for m, v in grid_b.items()}
        limits = None
        if o["refine"] and p.min < p.max:
            limits = _refine(o["system"], p, o["xtol"])
            data["limits"] = limits.to_dict()
            files.append(w.csv(f"{a.name}_limits.csv", ["limit", "value", "bracket_lo",
                                                        "bracket_hi", "tolerance", "note"],
                               _limit_rows(limits)))
        summary += _limits_summary(p, r, methods, grid_b, limits, stable)
    else:
        px, py = params
        if stable is not None:
            chart = _plot(lambda: plot_sweep_stability_chart(r, units=(px.unit, py.unit),
                                                             methods=methods, title=a.title))
            stem = f"{a.name}_chart"
        else:
            chart = _plot(lambda: plot_hierarchy(r, methods=methods, units=(px.unit, py.unit),
                                                 title=a.title))
            stem = f"{a.name}_hierarchy"
        charts.append(w.chart(stem, chart)[0])
        files += [charts[-1], charts[-1][:-4] + ".svg"]
        summary += _two_param_summary(px, py, r, methods, stable, data)
    return AnalysisResult(a.name, a.type, a.title or f"sweep over {', '.join(r.parameters)}",
                          tuple(summary), tuple(files), tuple(charts), data, result=r,
                          headline=_sweep_headline(params, r, methods, data))


def _sweep_headline(params: list[Parameter], r: Any, methods: list[str],
                    data: dict[str, Any]) -> str:
    import numpy as np

    head = f"{r.size} points"
    if "limits" in data:
        p = params[0]
        lim = data["limits"]
        parts = [f"{_LABELS[m]} {p.name} <= {_g(lim['criteria'][m]['t'])}" for m in methods]
        ex = lim["exact"]
        parts.append(f"exact boundary {p.name} = {_g(ex['t'])}" if ex["found"] else
                     "exact: no boundary in the range")
        return f"{head}; " + ", ".join(parts)
    counts = ", ".join(f"{_LABELS[m]} {int(np.count_nonzero(r.certified[m]))}" for m in methods)
    stable = data.get("stable_points")
    return f"{head}; certified: {counts}" + (f"; exactly stable: {stable}"
                                              if stable is not None else "")


def _plot(make: Any) -> Any:
    """Run a chart function; its ModelError names the chart."""
    try:
        return make()
    except ModelError as exc:
        raise ModelError(f"chart: {exc}") from None


def _refine(psys: Any, p: Parameter, xtol: float):
    from .exact import stability_boundary

    def family(t: float):
        return psys.at({p.name: t})

    try:
        return stability_boundary(family, p.min, p.max, n_grid=max(2, p.num), xtol=xtol)
    except ValueError as exc:
        raise ModelError(f"boundary search: {exc}") from None


def _limit_rows(b: Any) -> list[list[Any]]:
    rows = []
    for m, lim in b.criteria.items():
        lo, hi = lim.bracket if lim.bracket is not None else (None, None)
        note = ("not certified at the start of the range" if lim.t is None else
                "certified on the whole range" if lim.reached_hi else "bisection")
        rows.append([m, lim.t, lo, hi, b.exact.xtol, note])
    ex = b.exact
    lo, hi = ex.bracket if ex.bracket is not None else (None, None)
    rows.append(["exact", ex.t, lo, hi, ex.xtol,
                 ex.direction if ex.found else
                 f"no sign change ({'stable' if ex.stable_at_lo else 'unstable'} throughout)"])
    return rows


def _limits_summary(p: Parameter, r: Any, methods: list[str], grid_b: dict[str, list],
                    limits: Any, stable: Any) -> list[str]:
    import numpy as np

    u = f" {p.unit}" if p.unit else ""
    out = []
    for m in methods:
        share = int(np.count_nonzero(r.certified[m]))
        flips = ", ".join(f"({_g(lo)}, {_g(hi)})" for lo, hi in grid_b[m]) or "none"
        line = f"{_LABELS[m]}: certified at {share} of {r.size} grid points"
        if limits is not None:
            lim = limits.criteria[m]
            if lim.t is None:
                line += f"; not certified at {p.name} = {_g(p.min)}{u}"
            elif lim.reached_hi:
                line += f"; certified on the whole range up to {p.name} = {_g(lim.t)}{u}"
            else:
                line += (f"; largest certified {p.name} = {_g(lim.t, 8)}{u} (bisection, bracket "
                         f"[{_g(lim.bracket[0], 10)}, {_g(lim.bracket[1], 10)}], xtol "
                         f"{limits.exact.xtol:g})")
        line += f"; verdict flips on the grid between {p.name} = {flips}"
        out.append(line)
    if limits is not None:
        ex = limits.exact
        if ex.found:
            out.append(f"exact: {ex.direction} at {p.name} = {_g(ex.t, 8)}{u} (Brent, bracket "
                       f"[{_g(ex.bracket[0])}, {_g(ex.bracket[1])}], xtol {ex.xtol:g})")
            fr = [f"{_LABELS[m]} {_pct(limits.fraction(m))}" for m in methods
                  if limits.fraction(m) is not None]
            if fr:
                out.append("certified share of the exactly stable range: " + ", ".join(fr))
        else:
            word = "stable" if ex.stable_at_lo else "unstable"
            out.append(f"exact: no sign change of the spectral abscissa on the {limits.n_grid}-"
                       f"point grid ({word} on the whole range)")
    elif stable is not None:
        flips = ", ".join(f"({_g(lo)}, {_g(hi)})" for lo, hi in grid_b["exact"]) or "none"
        out.append(f"exact: stability changes on the grid between {p.name} = {flips}")
    if stable is not None:
        wrong = sum(int(np.count_nonzero(r.certified[m] & ~stable)) for m in methods)
        out.append(f"certified but exactly unstable: {wrong} points (must be 0)")
    return out


def _leading(x: Any, flags: Any) -> tuple[float | None, float | None]:
    """Last value of the leading run of True, and the first False after it."""
    import numpy as np

    if not flags[0]:
        return None, float(x[0])
    off = np.flatnonzero(~flags)
    if off.size == 0:
        return float(x[-1]), None
    return float(x[off[0] - 1]), float(x[off[0]])


def _two_param_summary(px: Parameter, py: Parameter, r: Any, methods: list[str], stable: Any,
                       data: dict[str, Any]) -> list[str]:
    import numpy as np

    out = []
    n_stable = None if stable is None else int(np.count_nonzero(stable))
    for m in methods:
        k = int(np.count_nonzero(r.certified[m]))
        share = f" ({_pct(k / n_stable)} of the stable points)" if n_stable else ""
        out.append(f"{_LABELS[m]}: certified at {k} of {r.size} points{share}")
    if stable is not None:
        wrong = sum(int(np.count_nonzero(r.certified[m] & ~stable)) for m in methods)
        out.append(f"exact: {n_stable} stable, {r.size - n_stable} not stable; certified but "
                   f"exactly unstable: {wrong} (must be 0)")
    x, y = r.axes
    step = float(x[1] - x[0]) if len(x) > 1 else 0.0
    picks = sorted({0, len(y) // 2, len(y) - 1})
    along = []
    for j in picks:
        parts = []
        for m in methods:
            t, _ = _leading(x, r.certified[m][:, j])
            parts.append(f"{_LABELS[m]} {px.name} <= {_g(t)}")
        if stable is not None:
            _, lost = _leading(x, stable[:, j])
            parts.append(f"exact: first unstable {px.name} = {_g(lost)}")
        along.append({"at": float(y[j]), "text": "; ".join(parts)})
        out.append(f"at {py.label(float(y[j]))}: " + "; ".join(parts)
                   + f" (grid step {_g(step)})")
    data["along_first_parameter"] = along
    return out


def _run_derive(study: Study, a: Analysis, w: _Writer, quiet: bool) -> AnalysisResult:
    from .symbolic.study import run_derive_study

    ds = a.options["study"]
    derivations = run_derive_study(ds)
    summary, rows = [], []
    for m, d in derivations.items():
        forms = ", ".join(f"{k} = `{getattr(d, k)}`" for k in ("alpha", "beta", "gamma",
                                                                "gamma_d")
                          if getattr(d, k) is not None)
        summary.append(f"{_LABELS[m]}: {forms or 'no closed form'}")
        for note in d.notes:
            summary.append(f"  note: {note}")
        if d.parameter is not None:
            sets = [("admissible", d.admissible),
                    ("exact", None if d.exact is None else d.exact.set)]
            for kind, pset in sets:
                if pset is None:
                    continue
                ivs = pset.intervals()
                text = _set_text(pset.set)
                how = "exact" if pset.exact else f"numeric, tolerance {pset.tolerance:.1e}"
                what = "criterion holds" if kind == "admissible" else "exactly stable"
                summary.append(f"  {what} for {d.parameter} in {text} ({how}: `{pset.set}`)")
                rows += [[m, kind, str(d.parameter), lo, hi, pset.exact, pset.tolerance,
                          str(pset.set)] for lo, hi in ivs]
            if d.measure_ratio is not None:
                summary.append(f"  certified share of the exactly stable set: "
                               f"{_pct(d.measure_ratio)}")
    table = w.csv(f"{a.name}_sets.csv", ["method", "set", "parameter", "lo", "hi", "exact",
                                         "tolerance", "sympy"], rows)
    data = {"parameter": ds.parameter, "fixed": {k: str(v) for k, v in ds.fixed.items()},
            "derivations": {m: d.to_dict() for m, d in derivations.items()},
            "latex": "derivation.tex"}
    head = "; ".join(f"{_LABELS[m]} admissible {d.parameter}: {_set_text(d.admissible.set)}"
                     for m, d in derivations.items() if d.admissible is not None)
    first = next(iter(derivations.values()), None)
    if first is not None and first.exact is not None and first.exact.set is not None:
        head += f"; exactly stable: {_set_text(first.exact.set.set)}"
    return AnalysisResult(a.name, a.type, a.title or "closed-form derivation", tuple(summary),
                          (table, "derivation.tex"), (), data, result=derivations,
                          headline=head)


def _set_text(sset: Any) -> str:
    """A SymPy set of intervals as ``[0, 0.321446) U (2, 3]`` (numeric endpoints)."""
    import sympy as sp

    parts = list(sset.args) if isinstance(sset, sp.Union) else [sset]
    out = []
    for iv in parts:
        if isinstance(iv, sp.Interval):
            lo, hi = (float(sp.N(e, 15)) for e in (iv.start, iv.end))
            out.append(f"{'(' if iv.left_open else '['}{_g(lo, 8)}, {_g(hi, 8)}"
                       f"{')' if iv.right_open else ']'}")
        elif isinstance(iv, sp.FiniteSet):
            out.append("{" + ", ".join(_g(float(sp.N(e, 15)), 8) for e in iv.args) + "}")
        elif iv is sp.S.EmptySet:
            continue
        else:
            out.append(str(iv))
    return " U ".join(out) or "empty"


def _run_design(study: Study, a: Analysis, w: _Writer, quiet: bool) -> AnalysisResult:
    from .design.study import run_design_study

    ds = a.options["study"]
    r = run_design_study(ds)
    names = list(r.names) if getattr(r, "names", None) else [p.name for p in ds.system.params]

    def vec(x: Any) -> str:
        if x is None:
            return "-"
        return ", ".join(f"{n} = {float(v):.10g}" for n, v in zip(names, x, strict=False))

    summary = [f"{ds.problem} subject to {_LABELS[ds.method]}: {r.status}"
               + (f" ({r.message})" if getattr(r, "message", "") else "")]
    rows = [["criterion optimum", r.objective, *_pad(r.x, names)]]
    if r.ok:
        summary.append(f"criterion optimum {vec(r.x)}, objective {_g(r.objective, 8)}")
        if r.certificate is not None:
            summary.append(f"certified point {vec(r.certified_x)}, objective "
                           f"{_g(r.certified_objective, 8)} (re-verified by asymdesign.certify: "
                           f"{r.certificate.verdict}, ratio {_g(r.certificate.ratio, 9)})")
            rows.append(["certified point", r.certified_objective, *_pad(r.certified_x, names)])
        else:
            summary.append("no certified point found near the optimum")
    if r.exact is not None:
        ex = r.exact
        summary.append(f"exact optimum {vec(ex.x)}, objective {_g(ex.objective, 8)} "
                       f"({ex.method}, {ex.status}, spectral abscissa "
                       f"{_g(ex.spectral_abscissa)} <= -{ex.eps:g}"
                       + (f", bracket [{_g(ex.bracket[0], 10)}, {_g(ex.bracket[1], 10)}]"
                          if ex.bracket is not None else "") + ")")
        rows.append(["exact optimum", ex.objective, *_pad(ex.x, names)])
        if r.exact_ratio is not None:
            summary.append(f"criterion / exact objective: {r.exact_ratio:.4f}")
    table = w.csv(f"{a.name}.csv", ["point", "objective", *names], rows)
    data = {"fixed": a.options["fixed"], "design": r.to_dict()}
    head = summary[0] + (f", objective {_g(r.objective)}" if r.ok else "")
    if r.exact is not None and r.exact.x is not None:
        head += f" (exact optimum {_g(r.exact.objective)})"
    return AnalysisResult(a.name, a.type, a.title or f"design: {ds.problem}", tuple(summary),
                          (table,), (), data, result=r, headline=head)


def _pad(x: Any, names: list[str]) -> list[Any]:
    return [None] * len(names) if x is None else [float(v) for v in x]


def _deg(x: float | None) -> str:
    return "-" if x is None else f"{math.degrees(x):.4f} deg"


def _run_grasp(study: Study, a: Analysis, w: _Writer, quiet: bool) -> AnalysisResult:
    o = a.options
    if "wedge" in o:
        return _run_wedge(a, w, o)
    from .grasp.study import run_grasp_study

    g_study = o["study"]
    path = g_study.source
    an = run_grasp_study(g_study)
    g, c = an.grasp, an.comparison
    summary = [f"grasp {g_study.name or o['file']}: {len(g.contacts)} contacts, force closure "
               f"{'yes' if g.force_closure.closed else 'no'}, friction utilization "
               f"{_g(g.max_utilization, 4)}; exact spectral abscissa "
               f"{_g(c.spectral_abscissa)} -> {'stable' if c.stable else 'not stable'}"]
    for m, cert in c.certificates.items():
        summary.append(f"  {_LABELS[m]}: {cert.verdict}, ratio {_g(cert.ratio)}")
    files = [w.csv(f"{a.name}.csv", _CRITERIA_HEADER, _criteria_rows(c)),
             w.csv(f"{a.name}_contacts.csv",
                   ["contact", "dn", "dt", "fn", "ft", "mu", "utilization"],
                   [[s.name, s.dn, s.dt, s.fn, s.ft, s.mu, s.utilization] for s in g.contacts])]
    data: dict[str, Any] = {"file": os.fspath(path), "grasp": an.to_dict()}
    result: dict[str, Any] = {"grasp": an}
    if o["preload"] is not None:
        from .grasp.synthesis import max_preload

        pr = _preload(lambda: max_preload(g, kind=o["preload"]["kind"],
                                          scale=o["preload"]["scale"],
                                          n_grid=o["preload"]["n_grid"]))
        summary += _preload_summary(pr)
        files.append(w.csv(f"{a.name}_preload.csv", _PRELOAD_HEADER, _preload_rows(pr)))
        data["preload"] = pr.to_dict()
        result["preload"] = pr
    return AnalysisResult(a.name, a.type, a.title or f"grasp {g_study.name or o['file']}",
                          tuple(summary), tuple(files), (), data, result=result)


def _preload(run: Any) -> Any:
    try:
        return run()
    except ValueError as exc:
        if isinstance(exc, ModelError):
            raise
        raise ModelError(f"preload: {exc}") from None


def _run_wedge(a: Analysis, w: _Writer, o: dict[str, Any]) -> AnalysisResult:
    import numpy as np

    from .grasp.wedge import wedge_grasp, wedge_params, wedge_study
    from .plot import plot_wedge, wedge_margins

    p = wedge_params(**o["wedge"])
    mu = p["mu"]
    geo = math.atan(p["height"] / (p["length"] - p["x_c"]))
    hi = min(math.atan(mu), geo) * (1.0 - 1e-6)
    top = hi
    if o["phi_max_deg"] is not None:
        top = math.radians(o["phi_max_deg"])
        if top > hi:
            raise ModelError(f"phi_max_deg = {o['phi_max_deg']:g} is beyond the wedge's limit "
                             f"{math.degrees(hi):.4f} deg (friction limit atan(mu) or geometry)")
    st = wedge_study(np.linspace(0.0, top, o["n"]), **o["wedge"])
    margins = wedge_margins(st)
    rows = [[math.degrees(float(st.phi[i])), *(float(v[i]) for v in (
        st.alpha, st.beta, st.gamma, st.gamma_d, st.ka_norm, st.abscissa)),
        1.0 - float(margins["shapiro"][i]), 1.0 - float(margins["damping_weighted"][i]),
        bool(st.certified["shapiro"][i]), bool(st.certified["damping_weighted"][i])]
        for i in range(len(st.phi))]
    files = [w.csv(f"{a.name}.csv", ["phi_deg", "alpha", "beta", "gamma", "gamma_d", "ka_norm",
                                     "abscissa", "ratio_shapiro", "ratio_damping_weighted",
                                     "certified_shapiro", "certified_damping_weighted"], rows)]
    fig = plot_wedge(st)
    chart = w.chart(f"{a.name}_margins", fig)
    files += list(chart)
    summary = [f"wedge grasp (mu = {mu:g}, squeeze {p['squeeze']:g} N): Theorem 1 certifies "
               f"phi <= {_deg(st.phi_shapiro)}, damping-weighted phi <= "
               f"{_deg(st.phi_damping_weighted)} (bisection, xtol 1e-8 rad)"]
    if st.phi_exact is not None:
        lo, hi_b = st.exact_bracket
        summary.append(f"exact: stability lost at phi = {_deg(st.phi_exact)} (Brent, bracket "
                       f"[{math.degrees(lo):.4f}, {math.degrees(hi_b):.4f}] deg)")
    elif st.stable_to_friction_limit:
        summary.append(f"exact: stable up to the end of the range phi = {_deg(st.phi_max)} (no "
                       "sign change of the spectral abscissa on the grid)")
    else:
        summary.append("exact: not stable at phi = 0")
    summary.append(f"friction limit atan(mu) = {_deg(st.phi_friction)}; certified share of it: "
                   f"Theorem 1 {_pct(_ratio(st.phi_shapiro, st.phi_friction))}, damping-weighted "
                   f"{_pct(_ratio(st.phi_damping_weighted, st.phi_friction))}")
    data: dict[str, Any] = {"wedge": st.to_dict()}
    result: dict[str, Any] = {"wedge": st}
    if o["preload"] is not None:
        from .grasp.synthesis import max_preload

        pl = o["preload"]
        phi = math.radians(pl["phi_deg"])
        if phi > hi:
            raise ModelError(f"preload.phi_deg = {pl['phi_deg']:g} is beyond the wedge's limit "
                             f"{math.degrees(hi):.4f} deg")
        g = wedge_grasp(phi, check_jacobian=False, **o["wedge"])
        pr = _preload(lambda: max_preload(g, kind=pl["kind"], scale=pl["scale"],
                                          n_grid=pl["n_grid"]))
        summary.append(f"preload at phi = {pl['phi_deg']:g} deg:")
        summary += _preload_summary(pr)
        files.append(w.csv(f"{a.name}_preload.csv", _PRELOAD_HEADER, _preload_rows(pr)))
        data["preload"] = {"phi_deg": pl["phi_deg"], **pr.to_dict()}
        result["preload"] = pr
    return AnalysisResult(a.name, a.type, a.title or "wedge grasp: limits of the head angle",
                          tuple(summary), tuple(files), (chart[0],), data, result=result,
                          headline=f"phi <= {_deg(st.phi_shapiro)} (Theorem 1), "
                          f"{_deg(st.phi_damping_weighted)} (damping-weighted); exact: "
                          + (_deg(st.phi_exact) if st.phi_exact is not None else
                             f"stable to {_deg(st.phi_max)}")
                          + f"; friction limit {_deg(st.phi_friction)}")


def _ratio(a: float | None, b: float) -> float | None:
    return None if a is None or not b else a / b


_PRELOAD_HEADER = ["limit", "scale", "bracket_lo", "bracket_hi", "reached_hi", "failure"]


def _preload_rows(pr: Any) -> list[list[Any]]:
    rows = []
    for lim in [*pr.criteria.values(), pr.validity]:
        lo, hi = lim.bracket if lim.bracket is not None else (None, None)
        rows.append([lim.method, lim.t, lo, hi, lim.reached_hi, lim.failure])
    ex = pr.exact
    lo, hi = ex.bracket if ex.bracket is not None else (None, None)
    rows.append(["exact", pr.exact_limit, lo, hi, None, pr.exact_failure])
    return rows


def _preload_summary(pr: Any) -> list[str]:
    out = [f"  {pr.kind} preload scale t in [{_g(pr.lo)}, {_g(pr.hi)}] (t = 1: as described)"]
    for lim in [*pr.criteria.values(), pr.validity]:
        label = "valid grasp" if lim.method == "valid" else _LABELS[lim.method]
        if lim.t is None:
            out.append(f"  {label}: fails at the start t = {_g(pr.start)} ({lim.failure})")
        elif lim.reached_hi:
            out.append(f"  {label}: up to the end of the range t = {_g(lim.t)}")
        else:
            out.append(f"  {label}: t <= {_g(lim.t, 8)} (bracket [{_g(lim.bracket[0], 10)}, "
                       f"{_g(lim.bracket[1], 10)}]; beyond: {lim.failure})")
    ex = pr.exact
    if pr.exact_limit is not None and ex.bracket is None:
        out.append(f"  exact: stable up to the end of the range t = {_g(pr.exact_limit)} "
                   f"(spectral abscissa <= -{ex.eps:g} on the grid)")
    elif pr.exact_limit is not None:
        out.append(f"  exact: t <= {_g(pr.exact_limit, 8)} ({ex.method}, bracket "
                   f"[{_g(ex.bracket[0], 10)}, {_g(ex.bracket[1], 10)}]"
                   + (f"; beyond: {pr.exact_failure}" if pr.exact_failure else "") + ")")
    else:
        out.append(f"  exact: {ex.status} ({pr.exact_failure or ex.message})")
    return out


def _run_loci(study: Study, a: Analysis, w: _Writer, quiet: bool) -> AnalysisResult:
    import numpy as np

    from .exact import eigenvalues
    from .plot import plot_eigenvalue_loci

    o = a.options
    p = study.parameters[o["parameter"]]
    values = p.axis(o["num"])
    psys = o["system"]
    systems = [psys.at({p.name: float(t)}) for t in values]
    ax = _plot(lambda: plot_eigenvalue_loci(systems, values, parameter=p.name, unit=p.unit,
                                            title=a.title))
    chart = w.chart(f"{a.name}_loci", ax)
    rows, absc = [], []
    for t, s in zip(values, systems, strict=True):
        lam = eigenvalues(s)
        absc.append(float(np.max(lam.real)))
        rows += [[float(t), k, float(z.real), float(z.imag)] for k, z in enumerate(lam)]
    table = w.csv(f"{a.name}.csv", [p.name, "index", "real", "imag"], rows)
    absc_arr = np.array(absc)
    flags = absc_arr < 0
    flips = np.flatnonzero(flags[1:] != flags[:-1])
    crossing = ", ".join(f"({_g(values[k])}, {_g(values[k + 1])})" for k in flips) or "none"
    summary = [f"{len(values)} values of {p.name} in [{_g(p.min)}, {_g(p.max)}]"
               + (f" {p.unit}" if p.unit else "")
               + (f"; fixed {_point_label(study, o['fixed'])}" if o["fixed"] else "")
               + f": spectral abscissa from {_g(absc_arr[0])} to {_g(absc_arr[-1])} "
               f"(max {_g(absc_arr.max())})",
               f"eigenvalues cross the imaginary axis between {p.name} = {crossing} (grid)"]
    data = {"parameter": p.name, "values": values.tolist(), "abscissa": absc,
            "crossings": [[float(values[k]), float(values[k + 1])] for k in flips],
            "fixed": o["fixed"], "csv": table}
    return AnalysisResult(a.name, a.type, a.title or f"eigenvalue loci over {p.name}",
                          tuple(summary), (table, *chart), (chart[0],), data, result=systems,
                          headline=f"{len(values)} values; imaginary axis crossed between "
                          f"{p.name} = {crossing}")


_RUNNERS = {"certify": _run_certify, "sweep": _run_sweep, "derive": _run_derive,
            "design": _run_design, "grasp": _run_grasp, "loci": _run_loci}


# ---------------------------------------------------------------------------------------------
# report
# ---------------------------------------------------------------------------------------------
_DESCRIBE = {
    ".csv": "table (CSV)", ".png": "chart (PNG)", ".svg": "chart (SVG)",
    ".tex": "LaTeX derivation (compile with pdflatex; needs amsmath)",
    ".json": "every result as strict JSON", ".md": "this report",
}


def _report(study: Study, result: StudyResult) -> str:
    from . import __version__

    title = study.name or Path(study.source).stem or "study"
    lines = [f"# Study `{title}`", ""]
    if study.description:
        lines += [study.description, ""]
    src = f"`{study.source}`" if study.source else "a study built in memory"
    lines += [f"Source: {src}; asymdesign {__version__}; {len(result.analyses)} analyses in "
              f"{result.elapsed:.1f} s.", ""]
    if study.parameters:
        rows = []
        for p in study.parameters.values():
            rng = f"[{_g(p.min)}, {_g(p.max)}], {p.num} points" if p.ranged else "-"
            value = _g(float(p.value)) if p.value is not None else "-"
            rows.append([p.name, rng, p.unit or "-", value,
                         ", ".join(p.to_dict()["assumptions"])])
        lines += ["## Parameters", "", *_md_table(["parameter", "range", "unit", "value",
                                                   "assumptions"], rows), ""]
    if study.system is not None:
        import sympy as sp

        lines += [f"## System (n = {study.system.n})", "", "```"]
        lines += [f"{k} = {sp.sstr(getattr(study.system, k).tolist())}" for k in ("M", "Kd",
                                                                                  "Kp")]
        lines += ["```", ""]
    lines += ["## Outputs", ""]
    for f in result.outputs:
        lines.append(f"- [{f}]({f}): {_DESCRIBE.get(Path(f).suffix, 'file')}")
    lines.append("")
    for k, a in enumerate(result.analyses, start=1):
        lines += [f"## {k}. {a.title} (`{a.name}`, {a.type})", ""]
        lines += [f"  - {s.strip()}" if s.startswith("  ") else f"- {s}" for s in a.summary]
        lines.append("")
        if a.details:
            lines += [*a.details, ""]
        for png in a.charts:
            lines += [f"![{a.name}: {Path(png).stem}]({png})", ""]
        links = " · ".join(f"[{f}]({f})" for f in a.outputs)
        lines += [f"Files: {links}", ""]
    return "\n".join(lines).rstrip() + "\n"


# ---------------------------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------------------------
def add_study_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``study`` subcommand to an ``argparse`` subparsers object; return its parser."""
    p = subparsers.add_parser(
        "study",
        help="run a study file end to end: analyses, CSV tables, charts and a Markdown report",
        description="Run every [[analysis]] of a study file (TOML or JSON: parameters with "
        "ranges, a parametric system, analyses certify | sweep | derive | design | grasp | "
        "loci; schema in docs/study.md) and write results.json, CSV tables, PNG and SVG "
        "charts, derivation.tex and report.md into OUTDIR.",
        epilog="exit status: 0 on success (whatever the verdicts), 2 for invalid input or usage",
    )
    p.add_argument("file", metavar="FILE", help="study file (.toml or .json)")
    p.add_argument("-o", "--outdir", metavar="OUTDIR", default=None,
                   help="output directory (default: <file stem>_results in the current "
                   "directory)")
    p.add_argument("--quiet", action="store_true",
                   help="print nothing but errors (no progress lines or bar)")
    return p


def run_study_command(args: argparse.Namespace) -> int:
    """``asymdesign study``: run the study; 0 on success, 2 (one line on stderr) for invalid
    input."""
    outdir = args.outdir if args.outdir else Path.cwd() / f"{Path(args.file).stem}_results"
    try:
        run_study(args.file, outdir, quiet=args.quiet)
    except (ModelError, OSError) as exc:
        text = " ".join(str(exc).split()) or type(exc).__name__
        print(f"{_PROG}: error: {text}", file=sys.stderr)
        return 2
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``asymdesign study`` on its own (``python -m asymdesign.study FILE [-o OUTDIR]``)."""
    parser = argparse.ArgumentParser(prog=_PROG)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    add_study_parser(sub)
    args_in = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(["study", *args_in])
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 2)
    return run_study_command(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
