"""``type = "loci"``: eigenvalues in the complex plane along one parameter's range."""

from __future__ import annotations

from typing import Any

from ..files.analyses import AnalysisContext, parse_loci_analysis
from ..report.markdown import loci_headline, loci_summary, point_label
from .common import chart
from .registry import register, substituted
from .result import AnalysisResult
from .writer import Writer, chart_stem

__all__ = ["run_loci"]


def loci_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    """The options of a ``loci`` analysis, built when the study file loads."""
    o = parse_loci_analysis(ctx)
    return {"parameter": o["parameter"], "fixed": {n: v[1] for n, v in o["fixed"].items()},
            "system": substituted(psys, o["fixed"]), "num": o["num"]}


@register("loci", options=loci_options)
def run_loci(study: Any, a: Any, w: Writer, quiet: bool) -> AnalysisResult:
    """Eigenvalues and spectral abscissa at ``num`` values of the parameter; the loci chart."""
    import numpy as np

    from ..exact import eigenvalues
    from ..plot import plot_eigenvalue_loci

    o = a.options
    p = study.parameters[o["parameter"]]
    values = p.axis(o["num"])
    psys = o["system"]
    systems = [psys.at({p.name: float(t)}) for t in values]
    ax = chart(lambda: plot_eigenvalue_loci(systems, values, parameter=p.name, unit=p.unit,
                                            title=a.title))
    charts = w.chart(chart_stem(a.name, "loci"), ax)
    rows, absc = [], []
    for t, s in zip(values, systems, strict=True):
        lam = eigenvalues(s)
        absc.append(float(np.max(lam.real)))
        rows += [[float(t), k, float(z.real), float(z.imag)] for k, z in enumerate(lam)]
    table = w.csv(f"{a.name}.csv", [p.name, "index", "real", "imag"], rows)
    absc_arr = np.array(absc)
    flags = absc_arr < 0
    flips = np.flatnonzero(flags[1:] != flags[:-1])
    fixed = point_label(study.parameters, o["fixed"]) if o["fixed"] else ""
    summary = loci_summary(p, values, absc_arr, flips, fixed)
    data = {"parameter": p.name, "values": values.tolist(), "abscissa": absc,
            "crossings": [[float(values[k]), float(values[k + 1])] for k in flips],
            "fixed": o["fixed"], "csv": table}
    return AnalysisResult(a.name, a.type, a.title or f"eigenvalue loci over {p.name}",
                          tuple(summary), (table, *charts), (charts[0],), data, result=systems,
                          headline=loci_headline(p, values, flips))
