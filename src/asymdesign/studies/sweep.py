"""``type = "sweep"``: batched certificates on a grid of one or two parameters, with charts.

One parameter: the margin chart and, with ``refine``, the criterion limits by bisection, the
exact boundary by Brent and, when the family is affine in the parameter (option ``proof``,
default: when affine), the range proved by Lyapunov certificates over pieces
(:func:`asymdesign.stability_boundary`; docs/theory.md, "Proofs over parameter sets"), shaded on
the margin chart. Two parameters: the stability chart (with ``exact``) or the hierarchy chart.
"""

from __future__ import annotations

from typing import Any

from ..criteria import METHODS
from ..errors import ModelError
from ..files.analyses import AnalysisContext, parse_sweep_analysis
from ..report.markdown import (
    point_label,
    sweep_headline,
    sweep_limits_summary,
    sweep_range_summary,
    sweep_two_parameter_summary,
)
from .common import chart
from .registry import register, substituted
from .result import AnalysisResult
from .writer import Writer, chart_stem

__all__ = ["limit_rows", "run_sweep"]

_LIMITS_HEADER = ["limit", "value", "bracket_lo", "bracket_hi", "tolerance", "note"]


def sweep_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    """The options of a ``sweep`` analysis, built when the study file loads."""
    from ..sweep import SWEEP_METHODS

    o = parse_sweep_analysis(ctx, methods=SWEEP_METHODS)
    system = substituted(psys, o["fixed"])
    if o["proof"] is True:
        _check_proof(ctx, system, o)
    return {"parameters": o["parameters"], "fixed": {n: v[1] for n, v in o["fixed"].items()},
            "system": system, "method": o["method"], "exact": o["exact"],
            "refine": o["refine"], "xtol": o["xtol"], "proof": o["proof"]}


def _check_proof(ctx: AnalysisContext, system: Any, o: dict[str, Any]) -> None:
    """``proof = true`` needs one swept parameter, ``refine`` and an affine family."""
    from ..proofs import affine_data

    if len(o["parameters"]) != 1 or not o["refine"]:
        raise ctx.err("proof", "a proof over the range needs one swept parameter and refine = "
                      "true")
    try:
        affine_data(system)
    except ModelError as exc:
        raise ctx.err("proof", f"the swept family is not affine in {o['parameters'][0]}, so no "
                      f"Lyapunov proof over the range applies ({exc}); set proof = false") from None


@register("sweep", options=sweep_options)
def run_sweep(study: Any, a: Any, w: Writer, quiet: bool) -> AnalysisResult:
    """Sweep the grid of the analysis' parameters; write the points, charts and limits."""
    import numpy as np

    from ..plot import plot_hierarchy, plot_sweep_margin, plot_sweep_stability_chart
    from ..sweep import sweep

    o = a.options
    params = [study.parameters[n] for n in o["parameters"]]
    grid = {p.name: p.axis() for p in params}
    r = sweep(o["system"], grid, method=o["method"], exact=o["exact"],
              progress=False if quiet else None)
    files = [w.sweep_csv(f"{a.name}.csv", r)]
    charts: list[str] = []
    methods = [m for m in r.methods if m != "best"]
    # the charts draw criteria (their ratios and margins); a proof method's sweep is tabled only
    charted = [m for m in methods if m in METHODS]
    counts = {m: {v: int(np.count_nonzero(r.verdict[m] == v)) for v in np.unique(r.verdict[m])}
              for m in r.methods}
    fixed = point_label(study.parameters, o["fixed"]) if o["fixed"] else ""
    summary = [sweep_range_summary(r, params, fixed)]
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
        limits = None
        if o["refine"] and p.min < p.max:
            limits = _refine(o["system"], p, o["xtol"], o.get("proof", "auto"))
        proved = None if limits is None else limits.proved
        if charted:
            ax = chart(lambda: plot_sweep_margin(r, unit=p.unit, methods=charted,
                                                 title=a.title, proved=proved, boundary=limits))
            charts.append(w.chart(chart_stem(a.name, "margin"), ax)[0])
            files += [charts[-1], charts[-1][:-4] + ".svg"]
        grid_b = {m: r.boundary(m) for m in [*methods, *(["exact"] if stable is not None
                                                         else [])]}
        data["grid_boundaries"] = {m: [list(b) for b in v] for m, v in grid_b.items()}
        if limits is not None:
            data["limits"] = limits.to_dict()
            files.append(w.csv(f"{a.name}_limits.csv", _LIMITS_HEADER, limit_rows(limits)))
        summary += sweep_limits_summary(p, r, methods, grid_b, limits, stable)
    else:
        px, py = params
        if charted and stable is not None:
            fig = chart(lambda: plot_sweep_stability_chart(r, units=(px.unit, py.unit),
                                                           methods=charted, title=a.title))
            charts.append(w.chart(chart_stem(a.name, "chart"), fig)[0])
            files += [charts[-1], charts[-1][:-4] + ".svg"]
        elif charted:
            fig = chart(lambda: plot_hierarchy(r, methods=charted, units=(px.unit, py.unit),
                                               title=a.title))
            charts.append(w.chart(chart_stem(a.name, "hierarchy"), fig)[0])
            files += [charts[-1], charts[-1][:-4] + ".svg"]
        lines, along = sweep_two_parameter_summary(px, py, r, methods, stable)
        summary += lines
        data["along_first_parameter"] = along
    return AnalysisResult(a.name, a.type, a.title or f"sweep over {', '.join(r.parameters)}",
                          tuple(summary), tuple(files), tuple(charts), data, result=r,
                          headline=sweep_headline(params, r, methods, data))


def _refine(psys: Any, p: Any, xtol: float, proof: bool | str = "auto") -> Any:
    """:func:`asymdesign.stability_boundary` of the swept family (the parametric system itself
    when ``p`` is its only parameter, so that an affine family gets its proved range)."""
    from ..exact import stability_boundary

    def family(t: float) -> Any:
        return psys.at({p.name: t})

    one = [q.name for q in getattr(psys, "params", ())] == [p.name]
    try:
        return stability_boundary(psys if one else family, p.min, p.max, n_grid=max(2, p.num),
                                  xtol=xtol, proof=proof if one else False)
    except ValueError as exc:
        raise ModelError(f"boundary search: {exc}") from None


def limit_rows(b: Any) -> list[list[Any]]:
    """Rows of ``<name>_limits.csv``: each criterion's limit and the exact boundary.

    Parameters
    ----------
    b : StabilityBoundary

    Returns
    -------
    list of list
        ``limit, value, bracket_lo, bracket_hi, tolerance, note``; with a proof, a last row
        ``lyapunov_proof`` (value ``proved_upto``, "bracket" the proved range ``[lo, t]``,
        tolerance the smallest piece).
    """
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
    pr = getattr(b, "proved", None)
    if pr is not None:
        frac = b.proved_fraction
        note = (f"Lyapunov proof, {pr.n_pieces} pieces"
                + ("" if frac is None else f", {frac:.7f} of the exact boundary"))
        rows.append(["lyapunov_proof", pr.proved_upto, pr.lo, pr.proved_upto, pr.min_width,
                     note if pr.proved_upto is not None else pr.reason])
    return rows
