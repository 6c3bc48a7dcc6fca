"""The paper's 2-DOF example end to end: closed forms, criterion limits, exact boundary, a chart.

    M = diag(1, 2),  Kd = [[0.4, 0.1], [0.1, 0.3]],  Kp = [[3, s - 1/2], [-s - 1/2, 2]]

The circulatory stiffness ``s`` (the skew part of ``Kp`` is ``s [[0, 1], [-1, 0]]``) is raised from
0 until the system flutters. Prints the closed forms of ``alpha, beta, gamma(s), gamma_d(s)``,
the admissible sets of Theorem 1 and of the damping-weighted bound as exact intervals, the exact
(Liénard–Chipart) stability set, the numeric limits with their brackets, and writes the margin
chart.

Usage::

    python examples/paper_two_dof.py [-o OUTDIR] [CHART.png|.svg|.pdf]

The chart is written to ``CHART`` when given, else to ``OUTDIR/paper_two_dof_margin.png``;
``OUTDIR`` defaults to ``paper_two_dof_results`` in the current directory and is created when
missing. Nothing else is written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import sympy as sp

import asymdesign as ad
from asymdesign import criteria
from asymdesign.examples import two_dof
from asymdesign.plot import plot_sweep_margin, save
from asymdesign.report import set_text
from asymdesign.symbolic import ParametricSystem, derive

LABELS = criteria.labels()  # the readable name of each registered criterion


def interval_text(pset) -> str:
    """The set with 6 significant digits, open and closed ends as they are (the report's
    printer)."""
    return set_text(pset, digits=6)


#: The default output directory (in the current directory) and the default chart name.
DEFAULT_OUTDIR = "paper_two_dof_results"
CHART_NAME = "paper_two_dof_margin.png"


def chart_path(argv: list[str]) -> Path:
    """The chart file the arguments name (its directory created): ``CHART``, else
    ``OUTDIR/paper_two_dof_margin.png``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("chart", nargs="?", metavar="CHART",
                        help="the margin chart (.png, .svg or .pdf); default OUTDIR/" + CHART_NAME)
    parser.add_argument("-o", "--outdir", default=DEFAULT_OUTDIR, metavar="OUTDIR",
                        help="directory of the chart (default: %(default)s in the current "
                        "directory)")
    args = parser.parse_args(argv)
    chart = Path(args.chart) if args.chart else Path(args.outdir) / CHART_NAME
    chart.parent.mkdir(parents=True, exist_ok=True)
    return chart


def main(argv: list[str]) -> int:
    chart = chart_path(argv)
    s = sp.Symbol("s", real=True)
    R = sp.Rational
    family = ParametricSystem([[1, 0], [0, 2]], [[R(2, 5), R(1, 10)], [R(1, 10), R(3, 10)]],
                              [[3, s - R(1, 2)], [-s - R(1, 2), 2]], [s], name="two_dof")

    print("2-DOF example: M = diag(1, 2), Kd = [[0.4, 0.1], [0.1, 0.3]], "
          "Kp = [[3, s - 1/2], [-s - 1/2, 2]]")
    print("\nclosed forms (asymdesign.symbolic.derive):")
    derivations = {m: derive(family, m, domain=(0, 4)) for m in ("shapiro", "damping_weighted")}
    d = derivations["damping_weighted"]
    for name in ("alpha", "beta", "gamma", "gamma_d"):
        value = getattr(d, name)
        print(f"  {name:<8}= {sp.sstr(value):<28} ~ {float(value.subs(s, 1)):.6g}"
              + (" at s = 1" if value.has(s) else ""))
    print("\nadmissible sets of s in [0, 4] (exact intervals, numeric endpoints):")
    for m, dv in derivations.items():
        print(f"  {LABELS[m]:<22} {interval_text(dv.admissible):<22} = {dv.admissible.set}")
    exact_set = d.exact.set
    print(f"  {'exactly stable':<22} {interval_text(exact_set):<22} = {exact_set.set}")

    print("\nnumeric limits (asymdesign.stability_boundary on a 201-point grid):")
    b = ad.stability_boundary(two_dof, 0.0, 4.0, n_grid=201, xtol=1e-12)
    for m, lim in b.criteria.items():
        print(f"  {LABELS[m]:<22} s <= {lim.t:.10f}  bracket [{lim.bracket[0]:.12f}, "
              f"{lim.bracket[1]:.12f}]  ({b.fraction(m):.1%} of the exact range)")
    ex = b.exact
    print(f"  {'exact':<22} s  = {ex.t:.10f}  {ex.direction}; grid bracket "
          f"[{ex.bracket[0]:g}, {ex.bracket[1]:g}], Brent xtol {ex.xtol:g}")
    closed = float(sp.sqrt(26203) / 110)
    print(f"  closed form of the exact boundary sqrt(26203)/110 = {closed:.10f} "
          f"(difference {abs(ex.t - closed):.1e})")

    grid = {"s": np.linspace(0.0, 4.0, 401)}
    result = ad.sweep(family, grid, exact=True, progress=False)
    ax = plot_sweep_margin(result, unit="N/m", methods=["shapiro", "damping_weighted"],
                           title="2-DOF example: certificate margins vs s")
    save(ax, chart)
    print(f"\nmargin chart written to {chart}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
