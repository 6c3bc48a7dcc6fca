"""The ``asymdesign`` command line (also ``python -m asymdesign``).

Subcommands
-----------
``asymdesign certify FILE [--method M] [--json] [--rtol X]``
    Read a system file (``.toml``, ``.json`` or ``.npz``, see :mod:`asymdesign.io`), run every
    certificate and the exact spectral abscissa, print a table (or one JSON object with
    ``--json``). Exit status 0 when the selected method certifies stability, 1 when it does not
    (including an inconclusive verdict), 2 for invalid input or usage.
``asymdesign derive STUDY [--latex OUT.tex] [--json]``
    Closed-form criteria of a parametric study (:mod:`asymdesign.symbolic.study`): ``alpha``,
    ``beta``, ``gamma``, ``gamma_d`` in the parameters, the eigenvalue-free conditions, the
    admissible set of one parameter beside the exact stability set, optionally LaTeX.
    Exit status 0 on success, 2 for invalid input.
``asymdesign design STUDY [--json]``
    Solve a design study (:mod:`asymdesign.design.study`): the largest parameter, asymmetry or
    the cheapest damping that stays certified, re-verified by the core, beside the exact
    optimum. Exit status 0 when a certified optimum was found, 1 when the problem is
    infeasible, unbounded or the solver failed, 2 for invalid input.
``asymdesign grasp wedge [--phi-max DEG] [--n N] [--mu X] [--json] [--plot OUT.png]``
    The two-finger wedge study (:func:`asymdesign.grasp.wedge.wedge_study`): the default
    parameters, a table over the head angle ``phi`` and the largest ``phi`` certified by
    Theorem 1, by the damping-weighted bound, exactly, and the friction limit ``atan(mu)``;
    optionally a plot of the margins (:func:`asymdesign.plot.plot_wedge`).
``asymdesign grasp FILE [--json]``
    Build a grasp described in TOML/JSON (:mod:`asymdesign.grasp.study`): equilibrium, ``M``,
    ``Kd``, ``Kp``, force closure, friction utilization, the certificates and the exact spectral
    abscissa. Exit status 0 on success (whatever the verdicts), 2 for invalid input.
``asymdesign sweep STUDY [--grid NAME=START:STOP:NUM ...] [--csv OUT.csv] [--json] [--exact]
[--method M] [--scheduler ADDRESS] [--chunk-size N] [--progress | --quiet]``
    Certify a parametric study (:func:`asymdesign.sweep.load_sweep_study`: a derivation study
    with an optional ``[sweep]`` grid table) on every point of a Cartesian grid, batched
    (:func:`asymdesign.sweep.sweep`), optionally with the exact spectral abscissa and on a Dask
    scheduler; print a summary, write all points as CSV or print one JSON object. ``--grid``
    adds or replaces axes of the file's grid. Exit status 0 on success (whatever the
    verdicts), 2 for invalid input.
``asymdesign study FILE [-o OUTDIR] [--quiet]``
    Run a study file end to end (:mod:`asymdesign.study`: parameters with ranges, parametric
    matrices and ``[[analysis]]`` entries — certify, sweep, derive, design, grasp, loci) and
    write ``OUTDIR/`` with ``results.json``, CSV tables, PNG and SVG charts, the LaTeX
    derivation and a ``report.md`` linking them. Exit status 0 on success, 2 for invalid input.
``asymdesign demo``
    Print the built-in demonstration.

Invalid input is reported as one line ``asymdesign: error: <message>`` on stderr without a
traceback; any other exception is a bug and propagates.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from typing import TextIO

from . import __version__
from .criteria import METHODS, Certificate
from .errors import ModelError
from .exact import Comparison, compare
from .io import dumps_json, load_system
from .study import add_study_parser, run_study_command

__all__ = [
    "EXIT_BROKEN_PIPE",
    "EXIT_CERTIFIED",
    "EXIT_INVALID",
    "EXIT_NOT_CERTIFIED",
    "build_parser",
    "main",
]

EXIT_CERTIFIED = 0
EXIT_NOT_CERTIFIED = 1
EXIT_INVALID = 2
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a process killed by SIGPIPE

_PROG = "asymdesign"
_METHOD_CHOICES = ("best", *METHODS)


def _rtol(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value) or not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"must satisfy 0 <= rtol < 1 (got {text})")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer (got {text})")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``asymdesign`` command.

    Returns
    -------
    argparse.ArgumentParser
        With subcommands ``certify``, ``derive``, ``design``, ``grasp``, ``sweep`` and ``demo``
        and the ``--version`` option.
    """
    parser = argparse.ArgumentParser(
        prog=_PROG,
        description="Certify the stability of M p'' + Kd p' + Kp p = 0 "
        "(M, Kd symmetric positive definite, Kp asymmetric).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    cert = sub.add_parser(
        "certify",
        help="certify a system read from a .toml, .json or .npz file",
        description="Run the sufficient stability criteria and the exact spectral abscissa on a "
        "system file with matrices M, Kd and Kp.",
        epilog="exit status: 0 if the selected method certifies stability, 1 if not "
        "(including inconclusive), 2 for invalid input or usage",
    )
    cert.add_argument("file", metavar="FILE", help="system file (.toml, .json or .npz)")
    cert.add_argument(
        "--method",
        choices=_METHOD_CHOICES,
        default="best",
        help="criterion that decides the exit status (default: %(default)s)",
    )
    cert.add_argument(
        "--json", action="store_true", help="print one JSON object instead of a table"
    )
    cert.add_argument(
        "--rtol",
        type=_rtol,
        default=None,
        metavar="X",
        help="minimum relative half-width of the inconclusive band around ratio = 1 "
        "(default: the library default)",
    )

    der = sub.add_parser(
        "derive",
        help="closed-form criteria, admissible and exact sets of a parametric study",
        description="Derive alpha, beta, gamma, gamma_d in closed form for a parametric study "
        "(TOML or JSON), the admissible set of one parameter and the exact stability set.",
        epilog="exit status: 0 on success, 2 for invalid input or usage",
    )
    der.add_argument("file", metavar="STUDY", help="study file (.toml or .json)")
    der.add_argument("--latex", metavar="OUT.tex", help="write a standalone LaTeX document")
    der.add_argument("--json", action="store_true", help="print one JSON object")

    des = sub.add_parser(
        "design",
        help="solve a design study: largest certified parameter, asymmetry or cheapest damping",
        description="Solve a design problem (max_parameter, max_asymmetry, min_damping, "
        "nonlinear) subject to a certificate, and its exact counterpart.",
        epilog="exit status: 0 certified optimum found, 1 infeasible/unbounded/failed, "
        "2 for invalid input or usage",
    )
    des.add_argument("file", metavar="STUDY", help="study file (.toml or .json)")
    des.add_argument("--json", action="store_true", help="print one JSON object")

    gr = sub.add_parser(
        "grasp",
        help="grasp stability: the wedge study, or a grasp described in a TOML file",
        description="'asymdesign grasp wedge': certified and exact limits of the head angle of "
        "the two-finger wedge grasp. 'asymdesign grasp FILE': build a planar grasp described "
        "in TOML/JSON (schema: asymdesign.grasp.study) and certify it.",
        epilog="exit status: 0 on success, 2 for invalid input or usage",
    )
    gr.add_argument("target", metavar="wedge|FILE",
                    help="'wedge' for the wedge study, or a grasp file (.toml or .json)")
    gr.add_argument("--phi-max", type=float, default=None, metavar="DEG",
                    help="wedge: largest sampled head angle in degrees (default: just below "
                    "the friction limit)")
    gr.add_argument("--n", type=int, default=None, metavar="N",
                    help=f"wedge: number of sampled angles (default {_WEDGE_N})")
    gr.add_argument("--mu", type=float, default=None, metavar="X",
                    help="wedge: friction coefficient (default 0.9)")
    gr.add_argument("--json", action="store_true", help="print one JSON object")
    gr.add_argument("--plot", metavar="OUT.png", default=None,
                    help="wedge: write the margins-vs-phi plot (format from the suffix)")

    sw = sub.add_parser(
        "sweep",
        help="certify a parametric study on a grid of parameter values (batched, optional Dask)",
        description="Certify a parametric study (TOML/JSON with [parameters], [system] and an "
        "optional [sweep] grid) on every point of a Cartesian grid.",
        epilog="exit status: 0 on success (whatever the verdicts), 2 for invalid input or usage",
    )
    sw.add_argument("file", metavar="STUDY", help="study file (.toml or .json)")
    sw.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:NUM",
                    help="grid axis np.linspace(START, STOP, NUM) (or NAME=VALUE for one value); "
                    "repeatable; replaces the file's axis of that name")
    sw.add_argument("--csv", metavar="OUT.csv", default=None, help="write every grid point")
    sw.add_argument("--json", action="store_true", help="print one JSON object")
    sw.add_argument("--exact", action=argparse.BooleanOptionalAction, default=None,
                    help="also compute the exact spectral abscissa (default: the file's "
                    "[sweep] exact, else no)")
    sw.add_argument("--method", choices=_METHOD_CHOICES, default=None,
                    help="criterion (default: the file's [sweep] method, else best)")
    sw.add_argument("--scheduler", metavar="ADDRESS", default=None,
                    help="run the chunks on a Dask scheduler, e.g. tcp://host:8786 "
                    "(needs asymdesign[distributed])")
    sw.add_argument("--chunk-size", type=_positive_int, default=None, metavar="N",
                    help="grid points per batch (default 65536)")
    bar = sw.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_const", const=True,
                     default=None, help="always show a progress bar on stderr")
    bar.add_argument("--quiet", dest="progress", action="store_const", const=False,
                     help="never show a progress bar (default: only on a terminal)")

    sub.add_parser(
        "demo",
        help="print the built-in demonstration",
        description="Print the built-in demonstration of the certificates on example systems.",
    )
    add_study_parser(sub)
    return parser


def _error(message: object) -> int:
    """Print ``asymdesign: error: <message>`` as a single line on stderr; return exit status 2."""
    text = " ".join(str(message).split()) or type(message).__name__
    print(f"{_PROG}: error: {text}", file=sys.stderr)
    return EXIT_INVALID


def _fmt(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.6g}"


def _table(comparison: Comparison, selected: str) -> list[str]:
    header = ["criterion", "alpha", "beta", "gamma", "gamma_d", "ratio", "margin",
              "adm. scale", "verdict"]
    rows = [header]
    for method, c in comparison.certificates.items():
        label = f"{method} *" if method == selected else method
        rows.append([label, *(_fmt(v) for v in (c.alpha, c.beta, c.gamma, c.gamma_d, c.ratio,
                                                  c.margin, c.admissible_scale)), c.verdict])
    widths = [max(len(r[k]) for r in rows) for k in range(len(header))]
    lines = []
    for r in rows:
        cells = [r[0].ljust(widths[0])]
        cells += [r[k].rjust(widths[k]) for k in range(1, len(header) - 1)]
        cells.append(r[-1])
        lines.append("  ".join(cells).rstrip())
    return lines


def _report(stream: TextIO, file: str, name: str | None, comparison: Comparison,
            requested: str, chosen: Certificate) -> None:
    label = f"{name} " if name else ""
    print(f"system {label}(n = {comparison.n}) from {file}", file=stream)
    print("", file=stream)
    for line in _table(comparison, chosen.method):
        print(line, file=stream)
    print("", file=stream)
    verdict = "stable" if comparison.stable else "not stable"
    print(f"exact: spectral abscissa {_fmt(comparison.spectral_abscissa)} -> {verdict}",
          file=stream)
    which = f"best ({chosen.method})" if requested == "best" else requested
    print(f"method {which}: {chosen.verdict} -- {chosen.reason}", file=stream)


def _certify(args: argparse.Namespace) -> int:
    try:
        system = load_system(args.file)
    except (ModelError, OSError, ValueError) as exc:
        return _error(exc)
    kwargs = {} if args.rtol is None else {"rtol": args.rtol}
    try:
        comparison = compare(system, **kwargs)
    except ModelError as exc:
        return _error(exc)
    chosen = comparison.best if args.method == "best" else comparison.certificates[args.method]
    if args.json:
        payload = comparison.to_dict()
        payload["method"] = args.method
        payload["certified"] = bool(chosen.certified)
        print(dumps_json(payload), file=sys.stdout)
    else:
        _report(sys.stdout, args.file, system.name, comparison, args.method, chosen)
    return EXIT_CERTIFIED if chosen.certified else EXIT_NOT_CERTIFIED


def _derive(args: argparse.Namespace) -> int:
    from .symbolic.latex import study_latex
    from .symbolic.study import load_derive_study, run_derive_study

    try:
        study = load_derive_study(args.file)
        derivations = run_derive_study(study)
    except (ModelError, OSError) as exc:
        return _error(exc)
    if args.latex:
        try:
            with open(args.latex, "w", encoding="utf-8") as fh:
                fh.write(study_latex(study.name, list(derivations.values())))
        except OSError as exc:
            return _error(f"cannot write {args.latex}: {exc.strerror or exc}")
    if args.json:
        payload = {"name": study.name, "parameters": [p.name for p in study.system.params],
                   "derivations": {m: d.to_dict() for m, d in derivations.items()}}
        print(dumps_json(payload), file=sys.stdout)
    else:
        _derive_report(sys.stdout, study, derivations)
    return 0


def _set_text(pset) -> str:
    if pset is None:
        return "not computed"
    ivs = pset.intervals()
    text = " U ".join(f"({_fmt(a)}, {_fmt(b)})" for a, b in ivs) if ivs else "empty"
    kind = "exact" if pset.exact else f"numeric, tol {pset.tolerance:.1e}"
    return f"{text}   [{kind}: {pset.set}]"


def _derive_report(stream: TextIO, study, derivations) -> None:
    psys = study.system
    label = f"{study.name} " if study.name else ""
    params = ", ".join(p.name for p in psys.params)
    print(f"study {label}(n = {psys.n}, parameters: {params})", file=stream)
    for method, d in derivations.items():
        print(f"\n== {method}", file=stream)
        for name in ("alpha", "beta", "gamma", "gamma_d"):
            val = getattr(d, name)
            print(f"  {name:<8}= {val if val is not None else 'no closed form'}", file=stream)
        for cond in d.conditions:
            print(f"  condition: {cond} > 0", file=stream)
        for note in d.notes:
            print(f"  note: {note}", file=stream)
        if d.parameter is not None:
            print(f"  admissible {d.parameter}: {_set_text(d.admissible)}", file=stream)
            if d.exact is not None:
                print(f"  exactly stable {d.parameter}: {_set_text(d.exact.set)}", file=stream)
            if d.measure_ratio is not None:
                print(f"  certified fraction of the exact set: {d.measure_ratio:.4f}",
                      file=stream)


def _design(args: argparse.Namespace) -> int:
    from .design.study import load_design_study, run_design_study

    try:
        study = load_design_study(args.file)
        result = run_design_study(study)
    except (ModelError, OSError) as exc:
        return _error(exc)
    if args.json:
        print(dumps_json({"name": study.name, **result.to_dict()}), file=sys.stdout)
    else:
        _design_report(sys.stdout, study, result)
    return EXIT_CERTIFIED if result.ok and result.certificate is not None else EXIT_NOT_CERTIFIED


def _vec(names, x) -> str:
    if x is None:
        return "-"
    return ", ".join(f"{n} = {v:.10g}" for n, v in zip(names, x, strict=False))


def _design_report(stream: TextIO, study, r) -> None:
    label = f" {study.name}" if study.name else ""
    print(f"design study{label}: {r.problem} subject to {r.method}", file=stream)
    print(f"  status: {r.status} (solver {r.solver}: {r.solver_status}, "
          f"{r.solve_time:.3f} s, {r.iterations} iterations)", file=stream)
    if r.message:
        print(f"  message: {r.message}", file=stream)
    if not r.ok:
        return
    print(f"  criterion optimum: {_vec(r.names, r.x)}   objective {_fmt(r.objective)}",
          file=stream)
    if r.certificate is not None:
        print(f"  certified point:   {_vec(r.names, r.certified_x)}   objective "
              f"{_fmt(r.certified_objective)}   (core: {r.certificate.verdict}, ratio "
              f"{r.certificate.ratio:.9g})", file=stream)
    else:
        print("  certified point:   none found (the core did not certify near the optimum)",
              file=stream)
    if r.exact is not None:
        ex = r.exact
        print(f"  exact optimum:     {_vec(r.names, ex.x)}   objective {_fmt(ex.objective)}   "
              f"({ex.method}, {ex.status}, abscissa {_fmt(ex.spectral_abscissa)})", file=stream)
        if r.exact_ratio is not None:
            print(f"  criterion / exact: {r.exact_ratio:.4f}", file=stream)


_WEDGE_N = 41
_WEDGE_ROWS = 13
_WEDGE_ONLY = ("phi_max", "n", "mu", "plot")


def _grasp(args: argparse.Namespace) -> int:
    if args.target == "wedge":
        return _grasp_wedge(args)
    given = [f"--{k.replace('_', '-')}" for k in _WEDGE_ONLY if getattr(args, k) is not None]
    if given:
        return _error(f"{', '.join(given)}: only for 'asymdesign grasp wedge'")
    from .grasp.study import load_grasp_study, run_grasp_study

    try:
        study = load_grasp_study(args.target)
        analysis = run_grasp_study(study)
    except (ModelError, OSError) as exc:
        return _error(exc)
    if args.json:
        print(dumps_json(analysis.to_dict()), file=sys.stdout)
    else:
        _grasp_report(sys.stdout, args.target, analysis)
    return 0


def _matrix_lines(name: str, A, unit: str) -> list[str]:
    cells = [[f"{v: .6g}" for v in row] for row in A]
    width = max(len(c) for row in cells for c in row)
    out = [f"{name} [{unit}] ="]
    out += ["  [" + "  ".join(c.rjust(width) for c in row) + " ]" for row in cells]
    return out


def _grasp_report(stream: TextIO, file: str, analysis) -> None:
    g, c, st = analysis.grasp, analysis.comparison, analysis.study
    label = f"{st.name} " if st.name else ""
    print(f"grasp {label}from {file}: {len(g.contacts)} contacts, q = (x, y, theta)", file=stream)
    if st.description:
        print(f"  {st.description}", file=stream)
    print("", file=stream)
    q = g.q
    print(f"equilibrium q* = ({q[0]:.6g} m, {q[1]:.6g} m, {q[2]:.6g} rad) after "
          f"{g.newton_iterations} Newton steps; residual {g.residual:.3g} N", file=stream)
    if math.isfinite(g.jacobian_error):
        print(f"AD Jacobian vs finite differences: relative error {g.jacobian_error:.2e}",
              file=stream)
    fc = g.force_closure
    print(f"force closure: {'yes' if fc.closed else 'no'} (rank {fc.rank}, LP margin "
          f"{fc.margin:.4g})", file=stream)
    print(f"asymmetry ||Ka||_F / ||Kp||_F (scaled): {g.asymmetry:.4g}", file=stream)
    print("", file=stream)
    for name, A, unit in (("M", g.M, "kg, kg, kg m^2"), ("Kd", g.Kd, "N s/m, N s, N m s"),
                          ("Kp", g.Kp, "N/m, N, N m")):
        for line in _matrix_lines(name, A, unit):
            print(line, file=stream)
    print("", file=stream)
    rows = [["contact", "dn [m]", "dt [m]", "fn [N]", "ft [N]", "mu", "|ft|/(mu fn)"]]
    for s in g.contacts:
        rows.append([s.name, *(_fmt(v) for v in (s.dn, s.dt, s.fn, s.ft, s.mu, s.utilization))])
    for line in _columns(rows):
        print(line, file=stream)
    print("", file=stream)
    for line in _table(c, c.best.method):
        print(line, file=stream)
    print("", file=stream)
    verdict = "stable" if c.stable else "not stable"
    print(f"exact: spectral abscissa {_fmt(c.spectral_abscissa)} 1/s -> {verdict}", file=stream)
    print(f"best certificate ({c.best.method}): {c.best.verdict} -- {c.best.reason}",
          file=stream)


def _columns(rows: list[list[str]]) -> list[str]:
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    return ["  ".join([r[0].ljust(widths[0])] + [r[k].rjust(widths[k])
                                                for k in range(1, len(r))]).rstrip()
            for r in rows]


def _grasp_wedge(args: argparse.Namespace) -> int:
    from .grasp.wedge import DEFAULTS, wedge_params

    n = _WEDGE_N if args.n is None else args.n
    if not 2 <= n <= 100_000:
        return _error(f"--n must be between 2 and 100000 (got {n})")
    params = {}
    if args.mu is not None:
        if not math.isfinite(args.mu) or args.mu <= 0:
            return _error(f"--mu must be a positive finite number (got {args.mu:g})")
        params["mu"] = args.mu
    mu = params.get("mu", DEFAULTS["mu"])
    p = wedge_params(**params)
    geo = math.atan(p["height"] / (p["length"] - p["x_c"]))
    hi = min(math.atan(mu), geo) * (1.0 - 1e-6)
    top = hi
    if args.phi_max is not None:
        if not math.isfinite(args.phi_max) or args.phi_max <= 0:
            return _error(f"--phi-max must be a positive number of degrees (got "
                          f"{args.phi_max:g})")
        top = math.radians(args.phi_max)
        if top > hi:
            return _error(f"--phi-max {args.phi_max:g} deg is beyond the wedge's limit "
                          f"{math.degrees(hi):.4f} deg (friction limit atan(mu) or geometry)")
    import numpy as np

    from .grasp.wedge import wedge_grasp, wedge_study

    try:
        study = wedge_study(np.linspace(0.0, top, n), **params)
        g0 = wedge_grasp(0.0, check_jacobian=False, **params)
    except ModelError as exc:
        return _error(exc)
    if args.plot:
        from .plot import plot_wedge

        try:
            plot_wedge(study, args.plot)
        except (OSError, ValueError) as exc:
            return _error(f"cannot write {args.plot}: {exc}")
    if args.json:
        print(dumps_json(study.to_dict()), file=sys.stdout)
    else:
        _wedge_report(sys.stdout, study, g0.description["wedge"])
        if args.plot:
            print(f"\nplot written to {args.plot}", file=sys.stdout)
    return 0


def _deg(x: float | None) -> str:
    return "-" if x is None else f"{math.degrees(x):.4f} deg"


def _wedge_report(stream: TextIO, study, w0: dict) -> None:
    import numpy as np

    from .grasp.contact import ALUMINIUM_6061, NATURAL_RUBBER
    from .plot import wedge_margins

    p = study.params
    law = p["law"]
    print("wedge study: two fingers squeeze a plate whose top flank leans by the head angle phi",
          file=stream)
    print("parameters:", file=stream)
    # the CLI always uses the default law, asymdesign.grasp.contact.default_contact
    print(f"  fingertips     {NATURAL_RUBBER.name} (E = {NATURAL_RUBBER.E:.3g} Pa, nu = "
          f"{NATURAL_RUBBER.nu:g}) on {ALUMINIUM_6061.name} (E = {ALUMINIUM_6061.E:.3g} "
          f"Pa, nu = {ALUMINIUM_6061.nu:g}), flat", file=stream)
    print(f"  contact law    {law.get('law', law)}: E* = {law.get('E_star', math.nan):.4g} Pa, "
          f"G* = {law.get('G_star', math.nan):.4g} Pa, R = {law.get('R', math.nan):.4g} m",
          file=stream)
    print(f"  tip radius     {p['tip_radius'] * 1e3:g} mm", file=stream)
    print(f"  friction mu    {law.get('mu', p['mu']):g}", file=stream)
    print(f"  squeeze force  {p['squeeze']:g} N per finger", file=stream)
    print(f"  damping        cn = {p['cn']:g} N s/m, ct = {p['ct']:g} N s/m per contact",
          file=stream)
    print(f"  part           {p['length'] * 1e3:g} x {p['height'] * 1e3:g} x "
          f"{p['thickness'] * 1e3:g} mm, density {p['density']:g} kg/m^3, grasp line "
          f"x_c = {p['x_c'] * 1e3:g} mm", file=stream)
    mass = "from the plate" if p["mass"] is None else "given"
    print(f"  mass           {w0['mass_used'] * 1e3:.4g} g at phi = 0 ({mass})", file=stream)
    inertia = "from the plate" if p["inertia"] is None else "given"
    print(f"  inertia        {w0['inertia_used']:.4g} kg m^2 at phi = 0 ({inertia})",
          file=stream)
    print("", file=stream)
    margins = wedge_margins(study)
    ratio_s, ratio_d = 1.0 - margins["shapiro"], 1.0 - margins["damping_weighted"]
    m = len(study.phi)
    idx = np.unique(np.round(np.linspace(0, m - 1, min(m, _WEDGE_ROWS))).astype(int))
    rows = [["phi [deg]", "alpha", "beta", "gamma", "gamma_d", "ratio Thm1", "ratio dw",
             "abscissa", "certified"]]
    for i in idx:
        cs, cd = bool(study.certified["shapiro"][i]), bool(study.certified["damping_weighted"][i])
        cert = "both" if cs and cd else "Thm1" if cs else "dw" if cd else "none"
        rows.append([f"{math.degrees(study.phi[i]):.3f}",
                     *(_fmt(float(v)) for v in (study.alpha[i], study.beta[i], study.gamma[i],
                                                study.gamma_d[i], ratio_s[i], ratio_d[i],
                                                study.abscissa[i])), cert])
    for line in _columns(rows):
        print(line, file=stream)
    if len(idx) < m:
        print(f"({len(idx)} of {m} sampled angles shown; --json gives all)", file=stream)
    print("", file=stream)
    print("limits on the head angle phi:", file=stream)
    print(f"  Theorem 1 (shapiro)     phi <= {_deg(study.phi_shapiro)}"
          + ("" if study.phi_shapiro is not None else " (phi = 0 not certified)"), file=stream)
    print(f"  damping-weighted bound  phi <= {_deg(study.phi_damping_weighted)}"
          + ("" if study.phi_damping_weighted is not None else " (phi = 0 not certified)"),
          file=stream)
    if study.phi_exact is not None:
        lo, hi = study.exact_bracket or (study.phi_exact, study.phi_exact)
        exact = (f"phi <  {_deg(study.phi_exact)} (stability lost in "
                 f"[{math.degrees(lo):.4f}, {math.degrees(hi):.4f}] deg)")
    elif study.stable_to_friction_limit:
        where = "the friction limit" if study.phi_max >= study.phi_friction * (1 - 1e-5) \
            else f"{_deg(study.phi_max)} (geometric limit of the part)"
        exact = f"stable up to {where}"
    else:
        exact = "not stable at phi = 0"
    print(f"  exact                   {exact}", file=stream)
    print(f"  friction limit          atan(mu) = {_deg(study.phi_friction)}", file=stream)


def _grid_option(text: str, declared: Sequence[str]):
    """``NAME=START:STOP:NUM`` (np.linspace) or ``NAME=VALUE`` of ``--grid``."""
    from .files import parse_range_option

    name, rng = parse_range_option(text, declared)
    return name, rng.axis()


def _sweep(args: argparse.Namespace) -> int:
    from .sweep import DEFAULT_CHUNK_SIZE, load_sweep_study, sweep

    try:
        study = load_sweep_study(args.file)
        declared = [p.name for p in study.system.params]
        grid = dict(study.grid)
        for text in args.grid:
            name, axis = _grid_option(text, declared)
            grid[name] = axis
        missing = [p for p in declared if p not in grid]
        if missing:
            raise ModelError(f"{args.file}: no grid for parameter(s) {', '.join(missing)}: give "
                             "them in [sweep] (e.g. s = { start = 0, stop = 1, num = 11 }) or "
                             "with --grid NAME=START:STOP:NUM")
        method = args.method or study.method
        exact = study.exact if args.exact is None else args.exact
        result = sweep(study.system, grid, method=method, exact=exact,
                       chunk_size=args.chunk_size or DEFAULT_CHUNK_SIZE,
                       client=args.scheduler, progress=args.progress)
    except (ModelError, OSError) as exc:
        return _error(exc)
    except ImportError as exc:
        return _error(exc)
    if args.csv:
        try:
            result.to_csv(args.csv)
        except OSError as exc:
            return _error(f"cannot write {args.csv}: {exc.strerror or exc}")
    if args.json:
        print(dumps_json({"name": study.name, **result.to_dict()}), file=sys.stdout)
    else:
        _sweep_report(sys.stdout, args.file, study, result, args.csv)
    return 0


def _sweep_report(stream: TextIO, file: str, study, r, csv_path: str | None) -> None:
    import numpy as np

    label = f"{study.name} " if study.name else ""
    print(f"sweep {label}(n = {r.n}) from {file}: {r.size} points, {r.n_invalid} invalid "
          "(M or Kd not positive definite, or non-finite)", file=stream)
    for name, axis in zip(r.parameters, r.axes, strict=True):
        print(f"  {name}: {len(axis)} value(s) in [{_fmt(float(axis.min()))}, "
              f"{_fmt(float(axis.max()))}]", file=stream)
    print("", file=stream)
    words = ("certified", "not certified", "inconclusive", "not applicable", "invalid")
    rows = [["method", *words]]
    for m in r.methods:
        rows.append([m, *(str(int(np.count_nonzero(r.verdict[m] == w))) for w in words)])
    for line in _columns(rows):
        print(line, file=stream)
    if r.abscissa is not None:
        stable = r.abscissa < 0
        print("", file=stream)
        print(f"exact: {int(np.count_nonzero(stable))} stable, "
              f"{int(np.count_nonzero(r.abscissa >= 0))} not stable", file=stream)
        for m in r.methods:
            wrong = int(np.count_nonzero(r.certified[m] & ~stable))
            share = np.count_nonzero(r.certified[m]) / max(np.count_nonzero(stable), 1)
            print(f"  {m}: certifies {share:.1%} of the stable points; certified but not "
                  f"stable: {wrong}", file=stream)
    if len(r.shape) == 1:
        print("", file=stream)
        keys = [*r.methods, *(["exact"] if r.abscissa is not None else [])]
        for m in keys:
            br = r.boundary(m)
            text = ", ".join(f"({_fmt(a)}, {_fmt(b)})" for a, b in br) or "none on the grid"
            what = "stability" if m == "exact" else "certification"
            print(f"  {m} {what} changes between {r.parameters[0]} = {text}", file=stream)
    if csv_path:
        print(f"\n{r.size} rows written to {csv_path}", file=stream)


def _demo(args: argparse.Namespace) -> int:
    from .examples import run_demo

    run_demo(sys.stdout)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``asymdesign`` command.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; ``None`` uses ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 certified (or ``demo``/``--version``), 1 not certified or inconclusive,
        2 invalid input or usage error (argparse's status is returned, not raised),
        141 when stdout was closed by the reader (broken pipe).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # usage errors (2), --help and --version (0)
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else EXIT_INVALID)
    command = {"certify": _certify, "derive": _derive, "design": _design,
               "grasp": _grasp, "sweep": _sweep, "study": run_study_command,
               "demo": _demo}[args.command]
    try:
        code = command(args)
        sys.stdout.flush()
    except BrokenPipeError:  # e.g. `asymdesign demo | head`: the reader went away
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    return code


def _silence_stdout() -> None:
    """Point the stdout file descriptor at /dev/null so the interpreter's final flush is quiet."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # in-process capture: nothing to redirect
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
    finally:
        os.close(devnull)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
