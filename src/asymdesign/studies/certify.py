"""``type = "certify"``: every certificate, the exact verdict and the Lyapunov check at points."""

from __future__ import annotations

from typing import Any

from ..files.analyses import AnalysisContext, parse_certify_analysis
from ..report.markdown import (
    certify_headline,
    certify_point_details,
    certify_point_summary,
    criteria_header,
    criteria_rows,
    point_label,
)
from .registry import register
from .result import AnalysisResult
from .writer import Writer

__all__ = ["run_certify"]


def certify_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    """The options of a ``certify`` analysis, built when the study file loads."""
    from ..criteria import DEFAULT_RTOL

    return parse_certify_analysis(ctx, default_rtol=DEFAULT_RTOL)


@register("certify", options=certify_options)
def run_certify(study: Any, a: Any, w: Writer, quiet: bool) -> AnalysisResult:
    """Compare the certificates with the exact verdict at each point of ``at``."""
    from ..exact import compare, lyapunov_check

    o = a.options
    gyro = bool(getattr(study.system, "gyroscopic", False))  # a delta column in the table
    summary, details, data, rows, raw = [], [], [], [], []
    for point in o["points"]:
        system = study.system.at(point)
        c = compare(system, rtol=o["rtol"])
        lyap = lyapunov_check(system)
        raw.append(c)
        label = point_label(study.parameters, point)
        summary += certify_point_summary(label, c, lyap)
        rows += [[*point.values(), *r, c.spectral_abscissa, c.stable]
                 for r in criteria_rows(c, gyro)]
        details += certify_point_details(label, c)
        data.append({"at": point, "comparison": c.to_dict(), "lyapunov": lyap.to_dict()})
    names = list(study.parameters)
    table = w.csv(f"{a.name}.csv", [*names, *criteria_header(gyro), "spectral_abscissa",
                                    "stable"], rows)
    head = certify_headline([point_label(study.parameters, pt) for pt in o["points"]], raw)
    return AnalysisResult(a.name, a.type, a.title or "certificates at given points",
                          tuple(summary), (table,), (), {"points": data}, details=tuple(details),
                          result=raw, headline=head)
