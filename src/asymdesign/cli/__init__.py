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
    optionally a plot of the margins (:func:`asymdesign.plot.plot_wedge_margins`).
``asymdesign grasp FILE [--json]``
    Build a grasp described in TOML/JSON (:mod:`asymdesign.grasp.study`): equilibrium, ``M``,
    ``Kd``, ``Kp``, force closure, friction utilization, the certificates and the exact spectral
    abscissa. Exit status 0 on success (whatever the verdicts), 2 for invalid input.
``asymdesign sweep STUDY [OPTIONS]``
    Options ``[--grid NAME=MIN:MAX:NUM ...] [--csv OUT.csv] [--json] [--exact] [--method M]``
    ``[--scheduler ADDRESS] [--chunk-size N] [--progress | --quiet]``.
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

import os
import sys
import warnings
from collections.abc import Sequence

from .commands import COMMANDS
from .commands import study as run_study_command
from .common import (
    EXIT_BROKEN_PIPE,
    EXIT_CERTIFIED,
    EXIT_INVALID,
    EXIT_NOT_CERTIFIED,
    PROG,
)
from .parser import add_study_parser, build_parser

__all__ = [
    "EXIT_BROKEN_PIPE",
    "EXIT_CERTIFIED",
    "EXIT_INVALID",
    "EXIT_NOT_CERTIFIED",
    "add_study_parser",
    "build_parser",
    "main",
    "run_study_command",
    "study_main",
]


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
    command = COMMANDS[args.command]
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            code = command(args)
        sys.stdout.flush()
        if code != EXIT_INVALID:  # an invalid input gets its one error line, nothing else
            for w in caught:
                if not issubclass(w.category, (DeprecationWarning, PendingDeprecationWarning)):
                    _warning_line(w.message)
    except BrokenPipeError:  # e.g. `asymdesign demo | head`: the reader went away
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    return code


def _warning_line(message: Warning | str) -> None:
    """A warning meant for the user (not a developer's ``DeprecationWarning``; e.g. the
    ``FutureWarning`` of a deprecated file syntax) as one line on stderr after the output:
    ``asymdesign: warning: <message>``, without the source location of the library."""
    text = " ".join(str(message).split())
    print(f"{PROG}: warning: {text}", file=sys.stderr)


def study_main(argv: Sequence[str] | None = None) -> int:
    """``asymdesign study`` on its own (``python -m asymdesign.study FILE [-o OUTDIR]``).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments of ``asymdesign study`` (without the program name and ``study``);
        ``None`` uses ``sys.argv[1:]``.

    Returns
    -------
    int
        As :func:`main`.
    """
    return main(["study", *(sys.argv[1:] if argv is None else argv)])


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
