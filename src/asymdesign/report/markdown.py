"""The study report: summary lines of each analysis type and ``report.md``.

The analysis modules of :mod:`asymdesign.studies` compute and write their tables and charts; the
readable lines they show (progress output, ``report.md``, ``results.json``'s ``summary`` and
``headline``) are written here, one group of functions per analysis type, and
:func:`study_report` assembles ``report.md``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..files import format_beside, format_bracket
from .format import (
    degrees,
    fmt,
    gyroscopic,
    gyroscopic_note,
    md_table,
    method_label,
    percent,
    point_text,
    set_text,
    wedge_limit_texts,
)

__all__ = [
    "CRITERIA_HEADER",
    "certify_headline",
    "certify_point_details",
    "certify_point_summary",
    "comparison_gyroscopic",
    "criteria_header",
    "criteria_rows",
    "derive_headline",
    "derive_summary",
    "design_headline",
    "design_summary",
    "grasp_summary",
    "loci_headline",
    "loci_summary",
    "point_label",
    "preload_summary",
    "progress_line",
    "proved_range_summary",
    "study_report",
    "sweep_headline",
    "sweep_limits_summary",
    "sweep_range_summary",
    "sweep_two_parameter_summary",
    "wedge_headline",
    "wedge_preload_head",
    "wedge_summary",
    "written_line",
]

#: Columns of the table of certificates (CSV and Markdown).
CRITERIA_HEADER = ["criterion", "alpha", "beta", "gamma", "gamma_d", "ratio", "margin",
                   "admissible_scale", "verdict"]

_DESCRIBE = {
    ".csv": "table (CSV)", ".png": "chart (PNG)", ".svg": "chart (SVG)",
    ".tex": "LaTeX derivation (compile with pdflatex; needs amsmath)",
    ".json": "every result as strict JSON", ".md": "this report",
}


def _stable(flag: bool) -> str:
    return "stable" if flag else "not stable"


def point_label(parameters: Mapping[str, Any], values: Mapping[str, float]) -> str:
    """``s = 0.25 N/m, d = 1`` for the given values of the study's parameters."""
    return ", ".join(parameters[n].label(v) for n, v in values.items()) or "no parameters"


def criteria_header(gyro: bool = False) -> list[str]:
    """:data:`CRITERIA_HEADER`, with a ``delta`` column after ``gamma_d`` for a gyroscopic
    system."""
    if not gyro:
        return list(CRITERIA_HEADER)
    k = CRITERIA_HEADER.index("gamma_d") + 1
    return [*CRITERIA_HEADER[:k], "delta", *CRITERIA_HEADER[k:]]


def comparison_gyroscopic(comparison: Any) -> bool:
    """Whether any certificate of a comparison is of a gyroscopic system (``delta > 0``)."""
    return any(gyroscopic(c) for c in comparison.certificates.values())


def criteria_rows(comparison: Any, gyro: bool | None = None) -> list[list[Any]]:
    """One row per certificate of a comparison, in the columns of :func:`criteria_header`
    (``gyro``: with ``delta``; default: when the comparison is gyroscopic)."""
    gyro = comparison_gyroscopic(comparison) if gyro is None else gyro
    rows = []
    for m, c in comparison.certificates.items():
        rows.append([m, c.alpha, c.beta, c.gamma, c.gamma_d, *([c.delta] if gyro else []),
                     c.ratio, c.margin, c.admissible_scale, c.verdict])
    return rows


# ---------------------------------------------------------------------------------------------
# certify
# ---------------------------------------------------------------------------------------------
def certify_point_summary(label: str, c: Any, lyap: Any) -> list[str]:
    """Summary lines of the certificates and the exact verdict at one point."""
    out = [f"at {label}: exact spectral abscissa {fmt(c.spectral_abscissa)} -> "
           f"{_stable(c.stable)} (Lyapunov check: {_stable(lyap.stable)}"
           f"); best certificate {c.best.method}: {c.best.verdict}"]
    for m, cert in c.certificates.items():
        if cert.proof is not None:  # a proof method: its margin and its own reason
            out.append(f"  {method_label(m)}: {cert.verdict}, margin {fmt(cert.margin)} "
                       f"({cert.reason})")
            continue
        out.append(f"  {method_label(m)}: {cert.verdict}, ratio {fmt(cert.ratio)}, "
                   f"admissible asymmetry scale {fmt(cert.admissible_scale)}")
    note = next((n for n in (gyroscopic_note(cert) for cert in c.certificates.values()
                             if cert.proof is None) if n), None)
    if note:
        out.append(f"  note: {note}")
    return out


def certify_point_details(label: str, c: Any) -> list[str]:
    """The Markdown table of the certificates at one point."""
    gyro = comparison_gyroscopic(c)
    return [f"At {label}:", "", *md_table(criteria_header(gyro), criteria_rows(c, gyro)), "",
            f"Exact spectral abscissa {fmt(c.spectral_abscissa)} ({_stable(c.stable)}).", ""]


def certify_headline(labels: Sequence[str], comparisons: Sequence[Any]) -> str:
    """One line: the best certificate and the exact verdict at every point."""
    return "; ".join(f"{label}: {c.best.method} {c.best.verdict}, exactly "
                     f"{'stable' if c.stable else 'unstable'}"
                     for label, c in zip(labels, comparisons, strict=True))


# ---------------------------------------------------------------------------------------------
# sweep
# ---------------------------------------------------------------------------------------------
def sweep_range_summary(r: Any, params: Sequence[Any], fixed: str) -> str:
    """The first summary line of a sweep: points, ranges, fixed parameters, invalid points."""
    each = len(params) > 1  # one parameter: its count is the total, said once
    ranges = " x ".join(f"{p.name} in [{fmt(p.min)}, {fmt(p.max)}]"
                        + (f" {p.unit}" if p.unit else "")
                        + (f" ({p.num} points)" if each else "") for p in params)
    return (f"{r.size} points, {ranges}" + (f"; fixed {fixed}" if fixed else "")
            + f"; {r.n_invalid} invalid")


def sweep_limits_summary(p: Any, r: Any, methods: Sequence[str], grid_b: Mapping[str, list],
                         limits: Any, stable: Any) -> list[str]:
    """Summary of a one-parameter sweep: certified counts, refined limits, exact boundary."""
    import numpy as np

    u = f" {p.unit}" if p.unit else ""
    out = []
    for m in methods:
        share = int(np.count_nonzero(r.certified[m]))
        flips = ", ".join(f"({fmt(lo)}, {fmt(hi)})" for lo, hi in grid_b[m]) or "none"
        line = f"{method_label(m)}: certified at {share} of {r.size} grid points"
        lim = None if limits is None else limits.criteria.get(m)  # a proof has no bisected limit
        if lim is not None:
            if lim.t is None:
                line += f"; not certified at {p.name} = {fmt(p.min)}{u}"
            elif lim.reached_hi:
                line += f"; certified on the whole range up to {p.name} = {fmt(lim.t)}{u}"
            else:
                line += (f"; largest certified {p.name} = {fmt(lim.t, 8)}{u} (bisection bracket "
                         f"{format_bracket(*lim.bracket)}, xtol {limits.exact.xtol:g})")
        line += f"; verdict flips on the grid between {p.name} = {flips}"
        out.append(line)
    if limits is not None:
        ex = limits.exact
        if ex.found:
            out.append(f"exact: {ex.direction} at {p.name} = {fmt(ex.t, 8)}{u} (Brent in the "
                       f"grid bracket [{fmt(ex.bracket[0])}, {fmt(ex.bracket[1])}], xtol "
                       f"{ex.xtol:g})")
            fr = [f"{method_label(m)} {percent(limits.fraction(m))}" for m in methods
                  if m in limits.criteria and limits.fraction(m) is not None]
            if fr:
                out.append("certified share of the exactly stable range: " + ", ".join(fr))
        else:
            word = "stable" if ex.stable_at_lo else "unstable"
            out.append(f"exact: no sign change of the spectral abscissa on the {limits.n_grid}-"
                       f"point grid ({word} on the whole range)")
        line = proved_range_summary(p, limits)
        if line:
            out.append(line)
    elif stable is not None:
        flips = ", ".join(f"({fmt(lo)}, {fmt(hi)})" for lo, hi in grid_b["exact"]) or "none"
        out.append(f"exact: stability changes on the grid between {p.name} = {flips}")
    if stable is not None:
        wrong = sum(int(np.count_nonzero(r.certified[m] & ~stable)) for m in methods)
        out.append(f"certified but exactly unstable: {wrong} points (must be 0)")
    return out


def proved_range_summary(p: Any, limits: Any) -> str:
    """The range proved by Lyapunov certificates (``StabilityBoundary.proved``), one line.

    ``"proved: s in [lo, t] N/m, 0.9999999 of the exact boundary, N pieces, 0.71 s (Lyapunov
    certificates over pieces)"``; ``""`` when no proof ran.
    """
    pr = getattr(limits, "proved", None)
    if pr is None:
        return ""
    u = f" {p.unit}" if p.unit else ""
    if pr.proved_upto is None:
        return f"proved: nothing by Lyapunov certificates ({pr.reason})"
    frac = limits.proved_fraction
    share = (f"{frac:.7g} of the exact boundary" if frac is not None else
             "the whole range" if pr.complete else f"{pr.fraction:.7g} of the range")
    return (f"proved: {p.name} in [{fmt(pr.lo)}, {fmt(pr.proved_upto, 10)}]{u}, {share}, "
            f"{pr.n_pieces} pieces, {pr.seconds:.2f} s (Lyapunov certificates over pieces)")


def _leading(x: Any, flags: Any) -> tuple[float | None, float | None]:
    """Last value of the leading run of True, and the first False after it."""
    import numpy as np

    if not flags[0]:
        return None, float(x[0])
    off = np.flatnonzero(~flags)
    if off.size == 0:
        return float(x[-1]), None
    return float(x[off[0] - 1]), float(x[off[0]])


def sweep_two_parameter_summary(px: Any, py: Any, r: Any, methods: Sequence[str], stable: Any
                                ) -> tuple[list[str], list[dict[str, Any]]]:
    """Summary of a two-parameter sweep, and the limits along the first parameter.

    Returns
    -------
    lines : list of str
    along : list of dict
        ``{"at": y, "text": ...}`` at the first, middle and last value of the second parameter.
    """
    import numpy as np

    out = []
    n_stable = None if stable is None else int(np.count_nonzero(stable))
    for m in methods:
        k = int(np.count_nonzero(r.certified[m]))
        share = f" ({percent(k / n_stable)} of the stable points)" if n_stable else ""
        out.append(f"{method_label(m)}: certified at {k} of {r.size} points{share}")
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
            parts.append(f"{method_label(m)} {px.name} <= {fmt(t)}")
        if stable is not None:
            _, lost = _leading(x, stable[:, j])
            parts.append(f"exact: first unstable {px.name} = {fmt(lost)}")
        along.append({"at": float(y[j]), "text": "; ".join(parts)})
        out.append(f"at {py.label(float(y[j]))}: " + "; ".join(parts)
                   + f" (grid step {fmt(step)})")
    return out, along


def sweep_headline(params: Sequence[Any], r: Any, methods: Sequence[str],
                   data: Mapping[str, Any]) -> str:
    """One line: the refined limits (one parameter) or the certified counts."""
    import numpy as np

    head = f"{r.size} points"
    if "limits" in data:
        p = params[0]
        lim = data["limits"]
        # 8 digits, as the summary: a proved range just below the exact boundary must not print
        # as the same number ("proved s <= 1.47158, exact boundary s = 1.47158")
        parts = [f"{method_label(m)} {p.name} <= {fmt(lim['criteria'][m]['t'], 8)}"
                 for m in methods if m in lim["criteria"]]
        pr = lim.get("proved")
        if pr is not None and pr["proved_upto"] is not None:
            parts.append(f"proved {p.name} <= {fmt(pr['proved_upto'], 8)}")
        ex = lim["exact"]
        parts.append(f"exact boundary {p.name} = {fmt(ex['t'], 8)}" if ex["found"] else
                     "exact: no boundary in the range")
        return f"{head}; " + ", ".join(parts)
    counts = ", ".join(f"{method_label(m)} {int(np.count_nonzero(r.certified[m]))}"
                       for m in methods)
    stable = data.get("stable_points")
    return f"{head}; certified: {counts}" + (f"; exactly stable: {stable}"
                                              if stable is not None else "")


# ---------------------------------------------------------------------------------------------
# derive
# ---------------------------------------------------------------------------------------------
def _derivation_sets(d: Any) -> list[tuple[str, Any]]:
    return [(kind, pset) for kind, pset in (("admissible", d.admissible),
                                            ("exact", None if d.exact is None else d.exact.set))
            if pset is not None]


def derive_summary(derivations: Mapping[str, Any]) -> list[str]:
    """Closed forms, notes, admissible and exact sets of each derivation."""
    out = []
    for m, d in derivations.items():
        forms = ", ".join(f"{k} = `{getattr(d, k)}`" for k in ("alpha", "beta", "gamma",
                                                                "gamma_d", "delta")
                          if getattr(d, k) is not None)
        out.append(f"{method_label(m)}: {forms or 'no closed form'}")
        for note in d.notes:
            out.append(f"  note: {note}")
        if d.parameter is not None:
            for kind, pset in _derivation_sets(d):
                how = "exact" if pset.exact else f"numeric, tolerance {pset.tolerance:.1e}"
                what = "criterion holds" if kind == "admissible" else "exactly stable"
                out.append(f"  {what} for {d.parameter} in {set_text(pset.set)} ({how}: "
                           f"`{pset.set}`)")
            if d.measure_ratio is not None:
                out.append(f"  certified share of the exactly stable set: "
                           f"{percent(d.measure_ratio)}")
    return out


def derive_headline(derivations: Mapping[str, Any]) -> str:
    """One line: the admissible set of each method and the exactly stable set."""
    head = "; ".join(f"{method_label(m)} admissible {d.parameter}: {set_text(d.admissible.set)}"
                     for m, d in derivations.items() if d.admissible is not None)
    first = next(iter(derivations.values()), None)
    if first is not None and first.exact is not None and first.exact.set is not None:
        head += f"; exactly stable: {set_text(first.exact.set.set)}"
    return head


# ---------------------------------------------------------------------------------------------
# design
# ---------------------------------------------------------------------------------------------
def design_summary(problem: str, method: str, r: Any, names: Sequence[str]) -> list[str]:
    """Status, the criterion optimum, the re-verified point and the exact optimum."""
    out = [f"{problem} subject to {method_label(method)}: {r.status}"
           + (f" ({r.message})" if getattr(r, "message", "") else "")]
    if r.ok:
        out.append(f"criterion optimum {point_text(names, r.x)}, objective {fmt(r.objective, 8)}")
        if r.certificate is not None:
            out.append(f"certified point {point_text(names, r.certified_x)}, objective "
                       f"{fmt(r.certified_objective, 8)} (re-verified by asymdesign.certify: "
                       f"{r.certificate.verdict}, ratio {fmt(r.certificate.ratio, 9)})")
        else:
            out.append("no certified point found near the optimum")
    if r.exact is not None:
        ex = r.exact
        out.append(f"exact optimum {point_text(names, ex.x)}, objective {fmt(ex.objective, 8)} "
                   f"({ex.method}, {ex.status}, spectral abscissa "
                   f"{format_beside(ex.spectral_abscissa, -ex.eps)} <= -{ex.eps:g}"
                   + (f", Brent bracket {format_bracket(*ex.bracket)}"
                      if ex.bracket is not None else "") + ")")
        if r.exact_ratio is not None:
            out.append(f"criterion / exact objective: {r.exact_ratio:.4f}")
    return out


def design_headline(summary: Sequence[str], r: Any) -> str:
    """One line: the status, the objective and the exact optimum's objective."""
    head = summary[0] + (f", objective {fmt(r.objective)}" if r.ok else "")
    if r.exact is not None and r.exact.x is not None:
        head += f" (exact optimum {fmt(r.exact.objective)})"
    return head


# ---------------------------------------------------------------------------------------------
# grasp
# ---------------------------------------------------------------------------------------------
def grasp_summary(name: str, g: Any, c: Any) -> list[str]:
    """Contacts, force closure, friction utilization and the certificates of a grasp."""
    out = [f"grasp {name}: {len(g.contacts)} contacts, force closure "
           f"{'yes' if g.force_closure.closed else 'no'}, friction utilization "
           f"{fmt(g.max_utilization, 4)}; exact spectral abscissa "
           f"{fmt(c.spectral_abscissa)} -> {_stable(c.stable)}"]
    for m, cert in c.certificates.items():
        if cert.proof is not None:  # a proof has a margin, not a ratio (certify_point_summary)
            out.append(f"  {method_label(m)}: {cert.verdict}, margin {fmt(cert.margin)}")
        else:
            out.append(f"  {method_label(m)}: {cert.verdict}, ratio {fmt(cert.ratio)}")
    return out


def preload_summary(pr: Any) -> list[str]:
    """The preload limits of :func:`asymdesign.grasp.max_preload`, one line each."""
    out = [f"  {pr.kind} preload scale t in [{fmt(pr.lo)}, {fmt(pr.hi)}] (t = 1: as described)"]
    for lim in [*pr.criteria.values(), pr.validity]:
        label = "valid grasp" if lim.method == "valid" else method_label(lim.method)
        if lim.t is None:
            out.append(f"  {label}: fails at the start t = {fmt(pr.start)} ({lim.failure})")
        elif lim.reached_hi:
            out.append(f"  {label}: up to the end of the range t = {fmt(lim.t)}")
        else:
            out.append(f"  {label}: t <= {fmt(lim.t, 8)} (bisection bracket "
                       f"{format_bracket(*lim.bracket)}; beyond: {lim.failure})")
    ex = pr.exact
    if pr.exact_limit is not None and ex.bracket is None:
        out.append(f"  exact: stable up to the end of the range t = {fmt(pr.exact_limit)} "
                   f"(spectral abscissa <= -{ex.eps:g} on the grid)")
    elif pr.exact_limit is not None:
        out.append(f"  exact: t <= {fmt(pr.exact_limit, 8)} ({ex.method}, Brent bracket "
                   f"{format_bracket(*ex.bracket)}"
                   + (f"; beyond: {pr.exact_failure}" if pr.exact_failure else "") + ")")
    else:
        out.append(f"  exact: {ex.status} ({pr.exact_failure or ex.message})")
    return out


def _share(a: float | None, b: float) -> float | None:
    return None if a is None or not b else a / b


def wedge_summary(p: Mapping[str, Any], st: Any, max_option: str = "phi_max_deg") -> list[str]:
    """The certified and exact limits of the head angle (degrees) and the friction limit.

    ``max_option`` names the key that set the end of the range (see
    :func:`asymdesign.report.format.wedge_limit_texts`).
    """
    lim = wedge_limit_texts(st, max_option)
    out = [f"wedge grasp (mu = {p['mu']:g}, squeeze {p['squeeze']:g} N), head angle phi examined "
           f"on {lim['range']}: Theorem 1 certifies {lim['shapiro']}, damping-weighted "
           f"{lim['damping_weighted']} (bisection, xtol 1e-8 rad)",
           f"exact: {lim['exact']}"]
    share = ">= " if st.phi_max < st.phi_limit else ""
    def frac(m: str) -> str:
        return (share if st.reached_max.get(m, False) else "") + percent(
            _share(getattr(st, f"phi_{m}"), st.phi_friction))
    out.append(f"friction limit {lim['friction']}; certified share of it: "
               f"Theorem 1 {frac('shapiro')}, damping-weighted {frac('damping_weighted')}")
    return out


def wedge_preload_head(phi_deg: float) -> str:
    """The line that introduces the preload limits of the wedge at one head angle."""
    return f"preload at phi = {phi_deg:g} deg:"


def wedge_headline(st: Any, max_option: str = "phi_max_deg") -> str:
    """One line: the certified, exact and friction limits of the head angle (degrees)."""
    clipped = st.phi_max < st.phi_limit

    def crit(m: str) -> str:
        text = degrees(getattr(st, f"phi_{m}"))
        return text + (" (beyond phi-max)" if clipped and st.reached_max.get(m, False) else "")

    exact = (degrees(st.phi_exact) if st.phi_exact is not None else
             wedge_limit_texts(st, max_option)["exact"])
    return (f"phi <= {crit('shapiro')} (Theorem 1), {crit('damping_weighted')} "
            f"(damping-weighted); exact: {exact}; friction limit {degrees(st.phi_friction)}"
            + (f" (beyond {max_option} = {degrees(st.phi_max)})" if clipped else ""))


# ---------------------------------------------------------------------------------------------
# loci
# ---------------------------------------------------------------------------------------------
def _crossings(values: Any, flips: Any) -> str:
    return ", ".join(f"({fmt(values[k])}, {fmt(values[k + 1])})" for k in flips) or "none"


def loci_summary(p: Any, values: Any, abscissa: Any, flips: Any, fixed: str) -> list[str]:
    """The range, the spectral abscissa along it and the crossings of the imaginary axis."""
    return [f"{len(values)} values of {p.name} in [{fmt(p.min)}, {fmt(p.max)}]"
            + (f" {p.unit}" if p.unit else "")
            + (f"; fixed {fixed}" if fixed else "")
            + f": spectral abscissa from {fmt(abscissa[0])} to {fmt(abscissa[-1])} "
            f"(max {fmt(abscissa.max())})",
            f"eigenvalues cross the imaginary axis between {p.name} = "
            f"{_crossings(values, flips)} (grid)"]


def loci_headline(p: Any, values: Any, flips: Any) -> str:
    """One line: the number of values and the crossings."""
    return (f"{len(values)} values; imaginary axis crossed between "
            f"{p.name} = {_crossings(values, flips)}")


# ---------------------------------------------------------------------------------------------
# progress output and report.md
# ---------------------------------------------------------------------------------------------
def progress_line(k: int, total: int, res: Any) -> str:
    """``[k+1/total] type name: headline (elapsed s)``, printed after each analysis (the name
    alone when it is the type)."""
    first = res.headline or (res.summary[0] if res.summary else "done")
    what = res.name if res.name == res.type else f"{res.type} {res.name}"
    return f"[{k + 1}/{total}] {what}: {first} ({res.elapsed:.1f} s)"


def written_line(result: Any, report: Any) -> str:
    """The last line of a study run: how many files where, and the report's path."""
    return (f"wrote {len(result.outputs)} files to {result.outdir} (report: "
            f"{os.fspath(report)})")


def study_report(study: Any, result: Any) -> str:
    """The Markdown report of a study run (``report.md``).

    Parameters
    ----------
    study : Study
        The parsed study (name, description, source, parameters, system).
    result : StudyResult
        What the run wrote (analyses with their summaries, details, charts and files).

    Returns
    -------
    str
    """
    from ..version import __version__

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
            rng = f"[{fmt(p.min)}, {fmt(p.max)}], {p.num} points" if p.ranged else "-"
            value = fmt(float(p.value)) if p.value is not None else "-"
            rows.append([p.name, rng, p.unit or "-", value,
                         ", ".join(p.to_dict()["assumptions"])])
        lines += ["## Parameters", "", *md_table(["parameter", "range", "unit", "value",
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
        kind = "" if a.name == a.type else f", {a.type}"
        lines += [f"## {k}. {a.title} (`{a.name}`{kind})", ""]
        lines += [f"  - {s.strip()}" if s.startswith("  ") else f"- {s}" for s in a.summary]
        lines.append("")
        if a.details:
            lines += [*a.details, ""]
        for png in a.charts:
            alt = a.name if Path(png).stem == a.name else f"{a.name}: {Path(png).stem}"
            lines += [f"![{alt}]({png})", ""]
        links = " · ".join(f"[{f}]({f})" for f in a.outputs)
        lines += [f"Files: {links}", ""]
    return "\n".join(lines).rstrip() + "\n"
