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

# A compatibility facade at the top of the package: the study model lives in
# asymdesign.studies.load, the runner in asymdesign.studies, the command in asymdesign.cli.
from __future__ import annotations

import sys

from .cli import add_study_parser, run_study_command
from .cli import study_main as main
from .studies import AnalysisResult, StudyResult, run_study
from .studies.load import ANALYSIS_TYPES, Analysis, Parameter, Study, load_study_file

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

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
