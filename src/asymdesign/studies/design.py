"""``type = "design"``: a design problem subject to a certificate, and its exact counterpart."""

from __future__ import annotations

from typing import Any

from ..files.analyses import AnalysisContext, parse_design_analysis
from ..report.markdown import design_headline, design_summary
from .registry import register, substituted
from .result import AnalysisResult
from .writer import Writer

__all__ = ["run_design"]


def _pad(x: Any, names: list[str]) -> list[Any]:
    return [None] * len(names) if x is None else [float(v) for v in x]


def design_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    """The options of a ``design`` analysis, built when the study file loads."""
    from ..criteria import METHODS
    from ..design.study import PROBLEMS, design_study

    section, fixed = parse_design_analysis(ctx, problems=PROBLEMS, methods=METHODS)
    study = design_study(substituted(psys, fixed), section, where=ctx.base)
    return {"study": study, "fixed": {n: v[1] for n, v in fixed.items()}}


@register("design", options=design_options)
def run_design(study: Any, a: Any, w: Writer, quiet: bool) -> AnalysisResult:
    """Solve the design study of the analysis; write its optimum points as CSV."""
    from ..design.study import run_design_study

    ds = a.options["study"]
    r = run_design_study(ds)
    names = list(r.names) if getattr(r, "names", None) else [p.name for p in ds.system.params]
    summary = design_summary(ds.problem, ds.method, r, names)
    rows = [["criterion optimum", r.objective, *_pad(r.x, names)]]
    if r.ok and r.certificate is not None:
        rows.append(["certified point", r.certified_objective, *_pad(r.certified_x, names)])
    if r.exact is not None:
        rows.append(["exact optimum", r.exact.objective, *_pad(r.exact.x, names)])
    table = w.csv(f"{a.name}.csv", ["point", "objective", *names], rows)
    data = {"fixed": a.options["fixed"], "design": r.to_dict()}
    return AnalysisResult(a.name, a.type, a.title or f"design: {ds.problem}", tuple(summary),
                          (table,), (), data, result=r, headline=design_headline(summary, r))
