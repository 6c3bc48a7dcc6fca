"""``type = "rotor"``: a ROSS example rotor or a Jeffcott rotor: modes at a speed, the threshold
speed and stability map over a speed range, the API 684 Level I cross-coupling threshold."""

from __future__ import annotations

import math
from typing import Any

from ..files.analyses import AnalysisContext, parse_rotor_analysis
from .common import chart
from .registry import register
from .result import AnalysisResult
from .writer import Writer, chart_stem

__all__ = ["rotor_model", "run_rotor"]

_MODES_HEADER = ["mode", "real", "imag", "damped_frequency", "natural_frequency",
                 "damping_ratio", "log_dec", "whirl"]


def rotor_options(ctx: AnalysisContext, psys: Any) -> dict[str, Any]:
    """The options of a ``rotor`` analysis, built when the study file loads (the model is built
    when the analysis runs: ROSS takes seconds to import)."""
    from ..rotor.ross import ROSS_EXAMPLES

    return parse_rotor_analysis(ctx, examples=ROSS_EXAMPLES)


def rotor_model(o: dict[str, Any]) -> Any:
    """The :class:`~asymdesign.rotor.RotorModel` of a rotor analysis's options."""
    from ..rotor import jeffcott_rotor, ross_example

    if o["ross"] is not None:
        return ross_example(o["ross"])
    return jeffcott_rotor(**o["jeffcott"])


def _g(x: float | None, unit: str = "") -> str:
    return "none" if x is None else f"{x:.10g}{unit}"


def _threshold_line(th: Any, lo: float, hi: float) -> str:
    """The threshold speed in one sentence (range, grid and tolerance said once)."""
    grid = f"{th.n_grid} grid speeds on [{lo:g}, {hi:g}] rad/s, rtol {th.rtol:g}"
    if th.found:  # the reason reads "threshold speed in [a, b] rad/s; the ... mode ..."
        return f"{th.reason} ({grid})"
    if th.stable_at_lo:  # the reason names the range and the grid
        return f"threshold speed: none, {th.reason} (rtol {th.rtol:g})"
    return f"threshold speed on [{lo:g}, {hi:g}] rad/s: {th.reason}"


@register("rotor", options=rotor_options)
def run_rotor(study: Any, a: Any, w: Writer, quiet: bool) -> AnalysisResult:
    """Threshold speed, stability map chart, modes at ``speed``, ``Q0`` at ``node``."""
    import numpy as np

    from ..plot import plot_stability_map
    from ..rotor import (
        OVERDAMPED,
        cross_coupling_threshold,
        modal,
        stability_map,
        threshold_speed,
    )

    o = a.options
    model = rotor_model(o)
    lo, hi, num = o["speeds"]
    th = threshold_speed(model, lo, hi, n_grid=num, rtol=o["rtol"])
    smap = stability_map(model, np.linspace(lo, hi, num), n_modes=o["modes"], threshold=th)
    ax = chart(lambda: plot_stability_map(smap, title=a.title))
    charts = w.chart(chart_stem(a.name, "map"), ax.figure)
    rows = [[float(s), k + 1, smap.frequencies[i, k], smap.log_dec[i, k],
             smap.whirl[i][k] if k < len(smap.whirl[i]) else ""]
            for i, s in enumerate(smap.speeds) for k in range(smap.log_dec.shape[1])]
    files = [w.csv(f"{a.name}_map.csv", ["speed", "mode", "damped_frequency", "log_dec",
                                         "whirl"], rows), *charts]
    summary = [f"model: {model.name} ({model.source}), {model.n} dofs, nodes "
               f"{model.nodes[0]}..{model.nodes[-1]}",
               _threshold_line(th, lo, hi)]
    data: dict[str, Any] = {"model": model.to_dict(), "threshold_speed": th.to_dict(),
                            "stability_map": smap.to_dict(), "csv": files[0]}
    result: dict[str, Any] = {"model": model, "threshold_speed": th, "stability_map": smap}
    details: list[str] = []
    if o["speed"] is not None:
        res = modal(model, o["speed"])
        mrows = [[m.index + 1, m.eigenvalue.real, m.eigenvalue.imag, m.damped_frequency,
                  m.natural_frequency, m.damping_ratio, m.log_dec, m.whirl] for m in res.modes]
        files.append(w.csv(f"{a.name}_modes.csv", _MODES_HEADER, mrows))
        osc = res.oscillating()
        least = min(osc, key=lambda m: m.log_dec) if osc else None
        first = res.first("forward")
        summary.append(f"at {res.speed:g} rad/s: spectral abscissa {res.abscissa:.6g} 1/s"
                       + ("" if least is None else
                          f"; least damped mode {least.damped_frequency:.6g} rad/s "
                          f"({least.whirl or 'whirl not computed'}), log dec "
                          f"{least.log_dec:.6g}")
                       + ("" if first is None else
                          f"; first forward mode {first.damped_frequency:.6g} rad/s, log dec "
                          f"{first.log_dec:.6g}"))
        head = "| mode | frequency [rad/s] | damping ratio | log dec | whirl |"
        table = [head, "|---|---|---|---|---|"] + [
            f"| {k + 1} | {m.damped_frequency:.6g} | {m.damping_ratio:.4g} | "
            f"{m.log_dec:.4g} | {m.whirl} |" for k, m in enumerate(osc[: o["modes"]])]
        details.append(f"Lowest oscillating modes (damping ratio below {OVERDAMPED:g}) at "
                       f"{res.speed:g} rad/s:\n\n" + "\n".join(table))
        data["modal"] = res.to_dict()
        result["modal"] = res
    if o["node"] is not None:
        cc = cross_coupling_threshold(model, o["speed"], o["node"], q_max=o["q_max"],
                                      n_grid=o["n_grid"], rtol=o["rtol"], proof=o["proof"],
                                      proof_time_budget=o["proof_time_budget"])
        where = ("" if f"at node {cc.node}" in cc.reason else f" at node {cc.node},")
        line = f"cross-coupling threshold{where} at {cc.speed:g} rad/s: {cc.reason}"
        if cc.proved is not None:
            frac = cc.proved_fraction
            line += (f"; proved stable for q in [0, {_g(cc.proved_upto)}] N/m"
                     + ("" if frac is None or not math.isfinite(frac)
                        else f" ({100 * frac:.4g}% of Q0)")
                     + f" by Lyapunov certificates ({cc.proved.n_pieces} pieces, "
                     f"{cc.proved.seconds:.3g} s)")
        summary.append(line)
        data["cross_coupling"] = cc.to_dict()
        result["cross_coupling"] = cc
    headline = (f"threshold speed {th.speed:.6g} rad/s" if th.found else
                "no threshold speed in the range")
    if "cross_coupling" in result and result["cross_coupling"].found:
        headline += f"; Q0 {result['cross_coupling'].q0:.6g} N/m"
    return AnalysisResult(a.name, a.type, a.title or f"rotor {model.name}", tuple(summary),
                          tuple(files), (charts[0],), data, details=tuple(details),
                          result=result, headline=headline)
