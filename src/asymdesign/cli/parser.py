"""The argument parser of the ``asymdesign`` command (:func:`build_parser`)."""

from __future__ import annotations

import argparse
import math
import textwrap
from typing import Any

from ..data import EXAMPLES_DIR, STUDY_SCHEMA
from ..version import __version__
from .common import METHOD_CHOICES, PROG, WEDGE_N

__all__ = ["add_study_parser", "build_parser"]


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
        prog=PROG,
        description="Certify the stability of M p'' + Kd p' + Kp p = 0 "
        "(M symmetric positive definite, Kd symmetric positive semidefinite, Kp asymmetric).",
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
        choices=METHOD_CHOICES,
        default="best",
        metavar="METHOD",
        help="criterion that decides the exit status: %(choices)s (default: %(default)s)",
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
                    help=f"wedge: number of sampled angles (default {WEDGE_N})")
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
    sw.add_argument("--grid", action="append", default=[], metavar="NAME=MIN:MAX:NUM",
                    help="grid axis np.linspace(START, STOP, NUM) (or NAME=VALUE for one value); "
                    "repeatable; replaces the file's axis of that name")
    sw.add_argument("--csv", metavar="OUT.csv", default=None, help="write every grid point")
    sw.add_argument("--json", action="store_true", help="print one JSON object")
    sw.add_argument("--exact", action=argparse.BooleanOptionalAction, default=None,
                    help="also compute the exact spectral abscissa (default: the file's "
                    "[sweep] exact, else no)")
    sw.add_argument("--method", choices=METHOD_CHOICES, default=None, metavar="METHOD",
                    help="criterion: %(choices)s (default: the file's [sweep] method, else "
                    "best)")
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



def add_study_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``study`` subcommand to an ``argparse`` subparsers object; return its parser."""
    p = subparsers.add_parser(
        "study",
        help="run a study file end to end: analyses, CSV tables, charts and a Markdown report",
        description=textwrap.fill(
            "Run every [[analysis]] of a study file (TOML or JSON: parameters with ranges, a "
            "parametric system, analyses certify | sweep | derive | design | grasp | loci) and "
            "write results.json, CSV tables, PNG and SVG charts, derivation.tex and report.md "
            "into OUTDIR.", width=78),
        # the paths on lines of their own, in the installed package (asymdesign.data)
        epilog=f"schema of study files (Markdown):\n  {STUDY_SCHEMA}\n"
        f"example study files:\n  {EXAMPLES_DIR / 'study_*.toml'}\n\n"
        "exit status: 0 on success (whatever the verdicts), 2 for invalid input or usage",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", metavar="FILE", help="study file (.toml or .json)")
    p.add_argument("-o", "--outdir", metavar="OUTDIR", default=None,
                   help="output directory (default: <file stem>_results in the current "
                   "directory)")
    p.add_argument("--quiet", action="store_true",
                   help="print nothing but errors (no progress lines or bar)")
    return p
