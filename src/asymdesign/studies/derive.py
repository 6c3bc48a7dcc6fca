"""``type = "derive"``: closed-form criteria, admissible and exact sets (``derivation.tex``)."""

from __future__ import annotations

from typing import Any

from ..files.analyses import AnalysisContext, parse_derive_analysis
from ..report.markdown import derive_headline, derive_summary
from .registry import register
from .result import AnalysisResult
from .writer import Writer

__all__ = ["run_derive"]


def derive_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    """The options of a ``derive`` analysis, built when the study file loads."""
    from ..criteria import METHODS
    from ..symbolic.study import derive_study

    symbols = {n: p.symbol for n, p in ctx.params.items()}
    section = parse_derive_analysis(ctx, symbols, methods=METHODS)
    return {"study": derive_study(psys, section)}


@register("derive", options=derive_options)
def run_derive(study: Any, a: Any, w: Writer, quiet: bool) -> AnalysisResult:
    """Run the derivation study of the analysis; write the sets as CSV.

    The runner writes ``derivation.tex`` once, with every derivation of the study.
    """
    from ..symbolic.study import run_derive_study

    ds = a.options["study"]
    derivations = run_derive_study(ds)
    rows = []
    for m, d in derivations.items():
        if d.parameter is None:
            continue
        for kind, pset in (("admissible", d.admissible),
                           ("exact", None if d.exact is None else d.exact.set)):
            if pset is None:
                continue
            rows += [[m, kind, str(d.parameter), lo, hi, pset.exact, pset.tolerance,
                      str(pset.set)] for lo, hi in pset.intervals()]
    table = w.csv(f"{a.name}_sets.csv", ["method", "set", "parameter", "lo", "hi", "exact",
                                         "tolerance", "sympy"], rows)
    data = {"parameter": ds.parameter, "fixed": {k: str(v) for k, v in ds.fixed.items()},
            "derivations": {m: d.to_dict() for m, d in derivations.items()},
            "latex": "derivation.tex"}
    return AnalysisResult(a.name, a.type, a.title or "closed-form derivation",
                          tuple(derive_summary(derivations)), (table, "derivation.tex"), (),
                          data, result=derivations, headline=derive_headline(derivations))
