"""``type = "grasp"``: a grasp file or the two-finger wedge family, optionally preload limits."""

from __future__ import annotations

import math
import os
from typing import Any

from ..errors import ModelError
from ..files.analyses import AnalysisContext, parse_grasp_analysis
from ..report.markdown import (
    CRITERIA_HEADER,
    criteria_rows,
    grasp_summary,
    preload_summary,
    wedge_headline,
    wedge_preload_head,
    wedge_summary,
)
from .common import preload
from .registry import register
from .result import AnalysisResult
from .writer import Writer, chart_stem

__all__ = ["preload_rows", "run_grasp"]

_PRELOAD_HEADER = ["limit", "scale", "bracket_lo", "bracket_hi", "reached_hi", "failure"]
_WEDGE_HEADER = ["phi_deg", "alpha", "beta", "gamma", "gamma_d", "ka_norm", "abscissa",
                 "ratio_shapiro", "ratio_damping_weighted", "certified_shapiro",
                 "certified_damping_weighted"]


def grasp_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    """The options of a ``grasp`` analysis, built when the study file loads."""
    from ..grasp.synthesis import KINDS
    from ..grasp.wedge import DEFAULTS

    o = parse_grasp_analysis(ctx, wedge_keys=[k for k in DEFAULTS if k != "law"], kinds=KINDS)
    if "path" not in o:
        return o
    from ..grasp.study import load_grasp_study

    try:
        grasp = load_grasp_study(o["path"])
    except ModelError as exc:
        raise ctx.err("file", str(exc)) from None
    return {"study": grasp, "file": o["file"], "preload": o["preload"]}


@register("grasp", options=grasp_options)
def run_grasp(study: Any, a: Any, w: Writer, quiet: bool) -> AnalysisResult:
    """Certify a grasp described in a file, or run the wedge study."""
    o = a.options
    if "wedge" in o:
        return _run_wedge(a, w, o)
    from ..grasp.study import run_grasp_study

    g_study = o["study"]
    path = g_study.source
    an = run_grasp_study(g_study)
    g, c = an.grasp, an.comparison
    summary = grasp_summary(g_study.name or o["file"], g, c)
    files = [w.csv(f"{a.name}.csv", CRITERIA_HEADER, criteria_rows(c, False)),
             w.csv(f"{a.name}_contacts.csv",
                   ["contact", "dn", "dt", "fn", "ft", "mu", "utilization"],
                   [[s.name, s.dn, s.dt, s.fn, s.ft, s.mu, s.utilization] for s in g.contacts])]
    data: dict[str, Any] = {"file": os.fspath(path), "grasp": an.to_dict()}
    result: dict[str, Any] = {"grasp": an}
    if o["preload"] is not None:
        from ..grasp.synthesis import max_preload

        pr = preload(lambda: max_preload(g, kind=o["preload"]["kind"],
                                         scale=o["preload"]["scale"],
                                         n_grid=o["preload"]["n_grid"]))
        summary += preload_summary(pr)
        files.append(w.csv(f"{a.name}_preload.csv", _PRELOAD_HEADER, preload_rows(pr)))
        data["preload"] = pr.to_dict()
        result["preload"] = pr
    return AnalysisResult(a.name, a.type, a.title or f"grasp {g_study.name or o['file']}",
                          tuple(summary), tuple(files), (), data, result=result)


def _run_wedge(a: Any, w: Writer, o: dict[str, Any]) -> AnalysisResult:
    import numpy as np

    from ..grasp.wedge import wedge_grasp, wedge_params, wedge_phi_limit, wedge_study
    from ..plot import plot_wedge_margins, wedge_margins

    p = wedge_params(**o["wedge"])
    hi = wedge_phi_limit(p)
    top = hi
    if o["phi_max_deg"] is not None:
        top = math.radians(o["phi_max_deg"])
        if top > hi:
            raise ModelError(f"phi_max_deg = {o['phi_max_deg']:g} is beyond the wedge's limit "
                             f"{math.degrees(hi):.4f} deg (friction limit atan(mu) or geometry)")
    st = wedge_study(np.linspace(0.0, top, o["n"]), phi_max=top, **o["wedge"])
    margins = wedge_margins(st)
    rows = [[math.degrees(float(st.phi[i])), *(float(v[i]) for v in (
        st.alpha, st.beta, st.gamma, st.gamma_d, st.ka_norm, st.abscissa)),
        1.0 - float(margins["shapiro"][i]), 1.0 - float(margins["damping_weighted"][i]),
        bool(st.certified["shapiro"][i]), bool(st.certified["damping_weighted"][i])]
        for i in range(len(st.phi))]
    files = [w.csv(f"{a.name}.csv", _WEDGE_HEADER, rows)]
    charts = w.chart(chart_stem(a.name, "margins"), plot_wedge_margins(st).figure)
    files += list(charts)
    summary = wedge_summary(p, st, max_option="phi_max_deg")
    data: dict[str, Any] = {"wedge": st.to_dict()}
    result: dict[str, Any] = {"wedge": st}
    if o["preload"] is not None:
        from ..grasp.synthesis import max_preload

        pl = o["preload"]
        phi = math.radians(pl["phi_deg"])
        if phi > hi:
            raise ModelError(f"preload.phi_deg = {pl['phi_deg']:g} is beyond the wedge's limit "
                             f"{math.degrees(hi):.4f} deg")
        g = wedge_grasp(phi, check_jacobian=False, **o["wedge"])
        pr = preload(lambda: max_preload(g, kind=pl["kind"], scale=pl["scale"],
                                         n_grid=pl["n_grid"]))
        summary.append(wedge_preload_head(pl["phi_deg"]))
        summary += preload_summary(pr)
        files.append(w.csv(f"{a.name}_preload.csv", _PRELOAD_HEADER, preload_rows(pr)))
        data["preload"] = {"phi_deg": pl["phi_deg"], **pr.to_dict()}
        result["preload"] = pr
    return AnalysisResult(a.name, a.type, a.title or "wedge grasp: limits of the head angle",
                          tuple(summary), tuple(files), (charts[0],), data, result=result,
                          headline=wedge_headline(st, max_option="phi_max_deg"))


def preload_rows(pr: Any) -> list[list[Any]]:
    """Rows of ``<name>_preload.csv``: each limit of a :class:`~asymdesign.grasp.PreloadResult`.

    Parameters
    ----------
    pr : PreloadResult

    Returns
    -------
    list of list
        ``limit, scale, bracket_lo, bracket_hi, reached_hi, failure``.
    """
    rows = []
    for lim in [*pr.criteria.values(), pr.validity]:
        lo, hi = lim.bracket if lim.bracket is not None else (None, None)
        rows.append([lim.method, lim.t, lo, hi, lim.reached_hi, lim.failure])
    ex = pr.exact
    lo, hi = ex.bracket if ex.bracket is not None else (None, None)
    rows.append(["exact", pr.exact_limit, lo, hi, None, pr.exact_failure])
    return rows
