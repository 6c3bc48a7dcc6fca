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

import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import ModelError
from .files import (
    Located,
    check_keys,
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
# running and reporting: asymdesign.studies (re-exported), the command: asymdesign.cli
# ---------------------------------------------------------------------------------------------
_g = format_number  # the one number formatter (asymdesign.files.format_number)


from .cli import add_study_parser, run_study_command  # noqa: E402
from .cli import study_main as main  # noqa: E402
from .studies import AnalysisResult, StudyResult, run_study  # noqa: E402

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
