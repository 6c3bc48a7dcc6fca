"""Plain-text printers of the command line, one per result type (:func:`text_lines`).

``text_lines(result, **context)`` dispatches on the class of ``result``
(:func:`functools.singledispatch`): a :class:`~asymdesign.exact.Comparison`, a
:class:`~asymdesign.sweep.SweepResult`, a :class:`~asymdesign.design.result.DesignResult`, a
:class:`~asymdesign.grasp.study.GraspAnalysis`, a :class:`~asymdesign.grasp.wedge.WedgeStudy`, a
:class:`~asymdesign.symbolic.derive.Derivation` or a
:class:`~asymdesign.symbolic.sets.ParameterSet`. The keyword ``context`` carries what the result
does not know (the file it came from, the study it belongs to). The printers of the heavier result
types (SymPy, cvxpy) register on first use, so printing a certificate imports neither.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import singledispatch
from typing import Any

from ..criteria import VERDICTS
from ..exact import Comparison
from ..sweep import SweepResult
from .format import (
    columns,
    fmt,
    gyroscopic,
    gyroscopic_note,
    point_text,
    set_text,
    wedge_limit_texts,
)

__all__ = ["WEDGE_ROWS", "comparison_table", "derive_lines", "text_lines"]

#: Rows of the wedge table the command line shows (evenly spread over the sampled angles).
WEDGE_ROWS = 13
#: Verdict words in the order of the sweep summary's columns (the verdict codes' order).
_SWEEP_WORDS = VERDICTS


@singledispatch
def text_lines(result: Any, **context: Any) -> list[str]:
    """The command line's plain-text report of a result, as lines (no trailing newlines).

    Parameters
    ----------
    result : Comparison, SweepResult, DesignResult, GraspAnalysis, WedgeStudy, Derivation or
        ParameterSet
    **context
        What the printer of that type needs besides the result: ``file``, ``name``,
        ``requested`` and ``chosen`` (Comparison), ``file``, ``study`` and ``csv_path``
        (SweepResult), ``study`` (DesignResult), ``file`` (GraspAnalysis), ``w0``, ``plot``
        and ``max_option`` (WedgeStudy: how the end of the range was set, e.g. ``"--phi-max"``).

    Returns
    -------
    list of str

    Raises
    ------
    TypeError
        For a result type without a printer.
    """
    if _register_heavy():
        return text_lines.dispatch(type(result))(result, **context)
    raise TypeError(f"no text printer for {type(result).__name__}")


_HEAVY_REGISTERED = False


def _register_heavy() -> bool:
    """Register the printers of result types whose modules import SymPy or cvxpy."""
    global _HEAVY_REGISTERED
    if _HEAVY_REGISTERED:
        return False
    from ..design.result import DesignResult
    from ..grasp.study import GraspAnalysis
    from ..grasp.wedge import WedgeStudy
    from ..symbolic.derive import Derivation
    from ..symbolic.sets import ParameterSet

    text_lines.register(DesignResult, _design_lines)
    text_lines.register(GraspAnalysis, _grasp_lines)
    text_lines.register(WedgeStudy, _wedge_lines)
    text_lines.register(Derivation, _derivation_lines)
    text_lines.register(ParameterSet, _set_lines)
    _HEAVY_REGISTERED = True
    return True


# ---------------------------------------------------------------------------------------------
# certificates
# ---------------------------------------------------------------------------------------------
def comparison_table(comparison: Comparison, selected: str) -> list[str]:
    """The table of every certificate of a comparison; the ``selected`` method marked ``*``.
    A gyroscopic system's table has a ``delta`` column after ``gamma_d``."""
    gyro = any(gyroscopic(c) for c in comparison.certificates.values())
    header = ["criterion", "alpha", "beta", "gamma", "gamma_d", *(["delta"] if gyro else []),
              "ratio", "margin", "adm. scale", "verdict"]
    rows = [header]
    for method, c in comparison.certificates.items():
        label = f"{method} *" if method == selected else method
        figures = (c.alpha, c.beta, c.gamma, c.gamma_d, *((c.delta,) if gyro else ()), c.ratio,
                   c.margin, c.admissible_scale)
        rows.append([label, *(fmt(v) for v in figures), c.verdict])
    widths = [max(len(r[k]) for r in rows) for k in range(len(header))]
    lines = []
    for r in rows:
        cells = [r[0].ljust(widths[0])]
        cells += [r[k].rjust(widths[k]) for k in range(1, len(header) - 1)]
        cells.append(r[-1])
        lines.append("  ".join(cells).rstrip())
    return lines


@text_lines.register
def _comparison_lines(comparison: Comparison, *, file: str, name: str | None = None,
                      requested: str = "best", chosen: Any = None) -> list[str]:
    chosen = comparison.best if chosen is None else chosen
    label = f"{name} " if name else ""
    verdict = "stable" if comparison.stable else "not stable"
    exact = (f"exact: spectral abscissa {fmt(comparison.spectral_abscissa)} -> {verdict}"
             if comparison.stable is not None else
             f"exact: not computed (n = {comparison.n} > COMPARE_EXACT_MAX_N; the dense "
             "reference would not fit)")
    which = f"best ({chosen.method})" if requested == "best" else requested
    notes = [n for n in (gyroscopic_note(c) for c in comparison.certificates.values()
                         if c.proof is None) if n][:1]
    return [f"system {label}(n = {comparison.n}) from {file}", "",
            *comparison_table(comparison, chosen.method), "",
            exact,
            f"method {which}: {chosen.verdict} -- {chosen.reason}",
            *(f"note: {n}" for n in notes)]


# ---------------------------------------------------------------------------------------------
# sweeps
# ---------------------------------------------------------------------------------------------
@text_lines.register
def _sweep_lines(r: SweepResult, *, file: str, study: Any, csv_path: str | None = None
                 ) -> list[str]:
    import numpy as np

    label = f"{study.name} " if study.name else ""
    out = [f"sweep {label}(n = {r.n}) from {file}: {r.size} points, {r.n_invalid} invalid "
           "(M not positive definite, Kd not positive semidefinite, or non-finite)"]
    for name, axis in zip(r.parameters, r.axes, strict=True):
        out.append(f"  {name}: {len(axis)} value(s) in [{fmt(float(axis.min()))}, "
                   f"{fmt(float(axis.max()))}]")
    out.append("")
    rows = [["method", *_SWEEP_WORDS]]
    for m in r.methods:
        rows.append([m, *(str(int(np.count_nonzero(r.verdict[m] == w))) for w in _SWEEP_WORDS)])
    out += columns(rows)
    if r.abscissa is not None:
        stable = r.abscissa < 0
        out += ["", f"exact: {int(np.count_nonzero(stable))} stable, "
                f"{int(np.count_nonzero(r.abscissa >= 0))} not stable"]
        for m in r.methods:
            wrong = int(np.count_nonzero(r.certified[m] & ~stable))
            share = np.count_nonzero(r.certified[m]) / max(np.count_nonzero(stable), 1)
            out.append(f"  {m}: certifies {share:.1%} of the stable points; certified but not "
                       f"stable: {wrong}")
    if len(r.shape) == 1:
        out.append("")
        keys = [*r.methods, *(["exact"] if r.abscissa is not None else [])]
        for m in keys:
            br = r.boundary(m)
            text = ", ".join(f"({fmt(a)}, {fmt(b)})" for a, b in br) or "none on the grid"
            what = "stability" if m == "exact" else "certification"
            out.append(f"  {m} {what} changes between {r.parameters[0]} = {text}")
    if csv_path:
        out += ["", f"{r.size} rows written to {csv_path}"]
    return out


# ---------------------------------------------------------------------------------------------
# derivations
# ---------------------------------------------------------------------------------------------
def _set_lines(pset: Any) -> list[str]:
    kind = "exact" if pset.exact else f"numeric, tol {pset.tolerance:.1e}"
    return [f"{set_text(pset, 6)}   [{kind}: {pset.set}]"]


def _set_line(pset: Any) -> str:
    return "not computed" if pset is None else text_lines(pset)[0]


def _derivation_lines(d: Any) -> list[str]:
    out = [f"== {d.method}"]
    for name in ("alpha", "beta", "gamma", "gamma_d"):
        val = getattr(d, name)
        out.append(f"  {name:<8}= {val if val is not None else 'no closed form'}")
    if d.delta is not None:  # gyroscopic: beta, gamma_d are those of the symmetric part D
        out.append(f"  {'delta':<8}= {d.delta}")
    out += [f"  condition: {cond} > 0" for cond in d.conditions]
    out += [f"  note: {note}" for note in d.notes]
    if d.parameter is not None:
        out.append(f"  admissible {d.parameter}: {_set_line(d.admissible)}")
        if d.exact is not None:
            out.append(f"  exactly stable {d.parameter}: {_set_line(d.exact.set)}")
        if d.measure_ratio is not None:
            out.append(f"  certified fraction of the exact set: {d.measure_ratio:.4f}")
    return out


def derive_lines(study: Any, derivations: Mapping[str, Any]) -> list[str]:
    """The report of ``asymdesign derive``: the study's header and one block per method."""
    psys = study.system
    label = f"{study.name} " if study.name else ""
    params = ", ".join(p.name for p in psys.params)
    out = [f"study {label}(n = {psys.n}, parameters: {params})"]
    for d in derivations.values():
        out += ["", *text_lines(d)]
    return out


# ---------------------------------------------------------------------------------------------
# designs
# ---------------------------------------------------------------------------------------------
def _design_lines(r: Any, *, study: Any) -> list[str]:
    label = f" {study.name}" if study.name else ""
    out = [f"design study{label}: {r.problem} subject to {r.method}",
           f"  status: {r.status} (solver {r.solver}: {r.solver_status}, "
           f"{r.solve_time:.3f} s, {r.iterations} iterations)"]
    if r.message:
        out.append(f"  message: {r.message}")
    if not r.ok:
        return out
    out.append(f"  criterion optimum: {point_text(r.names, r.x)}   objective {fmt(r.objective)}")
    if r.certificate is not None:
        out.append(f"  certified point:   {point_text(r.names, r.certified_x)}   objective "
                   f"{fmt(r.certified_objective)}   (core: {r.certificate.verdict}, ratio "
                   f"{r.certificate.ratio:.9g})")
    else:
        out.append("  certified point:   none found (the core did not certify near the optimum)")
    if r.exact is not None:
        ex = r.exact
        out.append(f"  exact optimum:     {point_text(r.names, ex.x)}   objective "
                   f"{fmt(ex.objective)}   ({ex.method}, {ex.status}, abscissa "
                   f"{fmt(ex.spectral_abscissa)})")
        if r.exact_ratio is not None:
            out.append(f"  criterion / exact: {r.exact_ratio:.4f}")
    return out


# ---------------------------------------------------------------------------------------------
# grasps
# ---------------------------------------------------------------------------------------------
def _matrix_lines(name: str, A: Any, unit: str) -> list[str]:
    cells = [[f"{v: .6g}" for v in row] for row in A]
    width = max(len(c) for row in cells for c in row)
    out = [f"{name} [{unit}] ="]
    out += ["  [" + "  ".join(c.rjust(width) for c in row) + " ]" for row in cells]
    return out


def _grasp_lines(analysis: Any, *, file: str) -> list[str]:
    g, c, st = analysis.grasp, analysis.comparison, analysis.study
    label = f"{st.name} " if st.name else ""
    out = [f"grasp {label}from {file}: {len(g.contacts)} contacts, q = (x, y, theta)"]
    if st.description:
        out.append(f"  {st.description}")
    out.append("")
    q = g.q
    out.append(f"equilibrium q* = ({q[0]:.6g} m, {q[1]:.6g} m, {q[2]:.6g} rad) after "
               f"{g.newton_iterations} Newton steps; residual {g.residual:.3g} N")
    if math.isfinite(g.jacobian_error):
        out.append(f"AD Jacobian vs finite differences: relative error {g.jacobian_error:.2e}")
    fc = g.force_closure
    out.append(f"force closure: {'yes' if fc.closed else 'no'} (rank {fc.rank}, LP margin "
               f"{fc.margin:.4g})")
    out += [f"asymmetry ||Ka||_F / ||Kp||_F (scaled): {g.asymmetry:.4g}", ""]
    for name, A, unit in (("M", g.M, "kg, kg, kg m^2"), ("Kd", g.Kd, "N s/m, N s, N m s"),
                          ("Kp", g.Kp, "N/m, N, N m")):
        out += _matrix_lines(name, A, unit)
    out.append("")
    rows = [["contact", "dn [m]", "dt [m]", "fn [N]", "ft [N]", "mu", "|ft|/(mu fn)"]]
    for s in g.contacts:
        rows.append([s.name, *(fmt(v) for v in (s.dn, s.dt, s.fn, s.ft, s.mu, s.utilization))])
    out += [*columns(rows), "", *comparison_table(c, c.best.method), ""]
    verdict = "stable" if c.stable else "not stable"
    out += [f"exact: spectral abscissa {fmt(c.spectral_abscissa)} 1/s -> {verdict}",
            f"best certificate ({c.best.method}): {c.best.verdict} -- {c.best.reason}"]
    return out


def _wedge_lines(study: Any, *, w0: dict, plot: str | None = None,
                 max_option: str = "phi_max") -> list[str]:
    import numpy as np

    from ..grasp.contact import ALUMINIUM_6061, NATURAL_RUBBER
    from ..plot import wedge_margins

    p = study.params
    law = p["law"]
    out = ["wedge study: two fingers squeeze a plate whose top flank leans by the head angle phi",
           "parameters:",
           # the CLI always uses the default law, asymdesign.grasp.contact.default_contact
           f"  fingertips     {NATURAL_RUBBER.name} (E = {NATURAL_RUBBER.E:.3g} Pa, nu = "
           f"{NATURAL_RUBBER.nu:g}) on {ALUMINIUM_6061.name} (E = {ALUMINIUM_6061.E:.3g} "
           f"Pa, nu = {ALUMINIUM_6061.nu:g}), flat",
           f"  contact law    {law.get('law', law)}: E* = {law.get('E_star', math.nan):.4g} Pa, "
           f"G* = {law.get('G_star', math.nan):.4g} Pa, R = {law.get('R', math.nan):.4g} m",
           f"  tip radius     {p['tip_radius'] * 1e3:g} mm",
           f"  friction mu    {law.get('mu', p['mu']):g}",
           f"  squeeze force  {p['squeeze']:g} N per finger",
           f"  damping        cn = {p['cn']:g} N s/m, ct = {p['ct']:g} N s/m per contact",
           f"  part           {p['length'] * 1e3:g} x {p['height'] * 1e3:g} x "
           f"{p['thickness'] * 1e3:g} mm, density {p['density']:g} kg/m^3, grasp line "
           f"x_c = {p['x_c'] * 1e3:g} mm"]
    mass = "from the plate" if p["mass"] is None else "given"
    out.append(f"  mass           {w0['mass_used'] * 1e3:.4g} g at phi = 0 ({mass})")
    inertia = "from the plate" if p["inertia"] is None else "given"
    out += [f"  inertia        {w0['inertia_used']:.4g} kg m^2 at phi = 0 ({inertia})", ""]
    margins = wedge_margins(study)
    names = [n for n in study.certified if n in margins]  # the criteria the study evaluated
    m = len(study.phi)
    idx = np.unique(np.round(np.linspace(0, m - 1, min(m, WEDGE_ROWS))).astype(int))
    rows = [["phi [deg]", "alpha", "beta", "gamma", "gamma_d", *(f"ratio {n}" for n in names),
             "abscissa", "certified"]]
    for i in idx:
        certified = [n for n in names if bool(study.certified[n][i])]
        cert = ("all" if len(certified) == len(names) else "+".join(certified)) or "none"
        ratios = [1.0 - float(margins[n][i]) for n in names]
        rows.append([f"{math.degrees(study.phi[i]):.3f}",
                     *(fmt(float(v)) for v in (study.alpha[i], study.beta[i], study.gamma[i],
                                               study.gamma_d[i], *ratios, study.abscissa[i])),
                     cert])
    out += columns(rows)
    if len(idx) < m:
        out.append(f"({len(idx)} of {m} sampled angles shown; --json gives all)")
    lim = wedge_limit_texts(study, max_option)
    out += ["", f"limits on the head angle phi, examined on {lim['range']}:",
            f"  Theorem 1 (shapiro)     {lim['shapiro']}",
            f"  damping-weighted bound  {lim['damping_weighted']}",
            f"  exact                   {lim['exact']}",
            f"  friction limit          {lim['friction']}"]
    if plot:
        out += ["", f"plot written to {plot}"]
    return out
