"""The handlers of the ``asymdesign`` subcommands: read the input, run, print.

Each handler takes the parsed arguments and returns the exit status; it calls the library to
compute and :func:`asymdesign.report.text_lines` to print (no formatting here). Invalid input is
reported through :func:`asymdesign.cli.common.error`. Each handler imports what it needs, so
that ``asymdesign --version`` and ``asymdesign --help`` import no numerical package.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any

from ..errors import ModelError
from .common import EXIT_CERTIFIED, EXIT_NOT_CERTIFIED, WEDGE_N, error

__all__ = ["COMMANDS", "certify", "demo", "derive", "design", "grasp", "study", "sweep"]

_WEDGE_ONLY = ("phi_max", "n", "mu", "plot")


def _emit(args: argparse.Namespace, payload: Callable[[], Any], lines: Callable[[], list[str]]
          ) -> None:
    """Print ``payload()`` as one JSON object with ``--json``, else the text ``lines()``."""
    from ..files import dumps_json

    if args.json:
        print(dumps_json(payload()), file=sys.stdout)
        return
    for line in lines():
        print(line, file=sys.stdout)


def certify(args: argparse.Namespace) -> int:
    """``asymdesign certify FILE``: 0 certified, 1 not (or inconclusive), 2 invalid input."""
    from dataclasses import replace

    from ..criteria import certify as certify_system
    from ..exact import compare
    from ..files import load_system
    from ..report import text_lines

    try:
        system = load_system(args.file)
    except (ModelError, OSError, ValueError) as exc:
        return error(exc)
    kwargs = {} if args.rtol is None else {"rtol": args.rtol}
    try:
        comparison = compare(system, **kwargs)
    except ModelError as exc:
        return error(exc)
    try:
        chosen = (comparison.best if args.method == "best" else
                  comparison.certificates.get(args.method) or
                  certify_system(system, args.method, **kwargs))
    except ModelError as exc:  # a proof beyond its size limit
        return error(exc)
    if args.method != "best" and args.method not in comparison.certificates:
        comparison = replace(comparison, certificates={**comparison.certificates,
                                                       args.method: chosen})
    _emit(args, lambda: {**comparison.to_dict(), "method": args.method,
                         "certified": bool(chosen.certified)},
          lambda: text_lines(comparison, file=args.file, name=system.name,
                             requested=args.method, chosen=chosen))
    return EXIT_CERTIFIED if chosen.certified else EXIT_NOT_CERTIFIED


def derive(args: argparse.Namespace) -> int:
    """``asymdesign derive STUDY``: 0 on success, 2 invalid input."""
    from ..report.latex import study_latex
    from ..report.text import derive_lines
    from ..symbolic.study import load_derive_study, run_derive_study

    try:
        study = load_derive_study(args.file)
        derivations = run_derive_study(study)
    except (ModelError, OSError) as exc:
        return error(exc)
    if args.latex:
        try:
            with open(args.latex, "w", encoding="utf-8") as fh:
                fh.write(study_latex(study.name, list(derivations.values())))
        except OSError as exc:
            return error(f"cannot write {args.latex}: {exc.strerror or exc}")
    _emit(args, lambda: {"name": study.name, "parameters": [p.name for p in study.system.params],
                         "derivations": {m: d.to_dict() for m, d in derivations.items()}},
          lambda: derive_lines(study, derivations))
    return 0


def design(args: argparse.Namespace) -> int:
    """``asymdesign design STUDY``: 0 certified optimum, 1 none, 2 invalid input."""
    from ..design.study import load_design_study, run_design_study
    from ..report import text_lines

    try:
        study = load_design_study(args.file)
        result = run_design_study(study)
    except (ModelError, OSError) as exc:
        return error(exc)
    _emit(args, lambda: {"name": study.name, **result.to_dict()},
          lambda: text_lines(result, study=study))
    return EXIT_CERTIFIED if result.ok and result.certificate is not None else EXIT_NOT_CERTIFIED


def grasp(args: argparse.Namespace) -> int:
    """``asymdesign grasp wedge|FILE``: 0 on success, 2 invalid input."""
    if args.target == "wedge":
        return _grasp_wedge(args)
    given = [f"--{k.replace('_', '-')}" for k in _WEDGE_ONLY if getattr(args, k) is not None]
    if given:
        return error(f"{', '.join(given)}: only for 'asymdesign grasp wedge'")
    from ..grasp.study import load_grasp_study, run_grasp_study
    from ..report import text_lines

    try:
        study = load_grasp_study(args.target)
        analysis = run_grasp_study(study)
    except (ModelError, OSError) as exc:
        return error(exc)
    _emit(args, analysis.to_dict, lambda: text_lines(analysis, file=args.target))
    return 0


def _grasp_wedge(args: argparse.Namespace) -> int:
    from ..grasp.wedge import wedge_params, wedge_phi_limit

    n = WEDGE_N if args.n is None else args.n
    if not 2 <= n <= 100_000:
        return error(f"--n must be between 2 and 100000 (got {n})")
    params = {}
    if args.mu is not None:
        if not math.isfinite(args.mu) or args.mu <= 0:
            return error(f"--mu must be a positive finite number (got {args.mu:g})")
        params["mu"] = args.mu
    hi = wedge_phi_limit(wedge_params(**params))
    top = hi
    if args.phi_max is not None:
        if not math.isfinite(args.phi_max) or args.phi_max <= 0:
            return error(f"--phi-max must be a positive number of degrees (got "
                         f"{args.phi_max:g})")
        top = math.radians(args.phi_max)
        if top > hi:
            return error(f"--phi-max {args.phi_max:g} deg is beyond the wedge's limit "
                         f"{math.degrees(hi):.4f} deg (friction limit atan(mu) or geometry)")
    import numpy as np

    from ..grasp.wedge import wedge_grasp, wedge_study
    from ..report import text_lines

    try:
        study = wedge_study(np.linspace(0.0, top, n), phi_max=top, **params)
        g0 = wedge_grasp(0.0, check_jacobian=False, **params)
    except ModelError as exc:
        return error(exc)
    if args.plot:
        from ..plot import plot_wedge_margins

        try:
            plot_wedge_margins(study, args.plot)
        except (OSError, ValueError) as exc:
            return error(f"cannot write {args.plot}: {exc}")
    _emit(args, study.to_dict,
          lambda: text_lines(study, w0=g0.description["wedge"], plot=args.plot,
                             max_option="--phi-max"))
    return 0


def _grid_option(text: str, declared: Sequence[str]):
    """``NAME=MIN:MAX:NUM`` (np.linspace) or ``NAME=VALUE`` of ``--grid``."""
    from ..files import parse_range_option

    name, rng = parse_range_option(text, declared)
    return name, rng.axis()


def sweep(args: argparse.Namespace) -> int:
    """``asymdesign sweep STUDY``: 0 on success (whatever the verdicts), 2 invalid input."""
    from ..report import text_lines
    from ..sweep import DEFAULT_CHUNK_SIZE, load_sweep_study
    from ..sweep import sweep as run_sweep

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
                             "them in [sweep] (e.g. s = { min = 0, max = 1, num = 11 }) or "
                             "with --grid NAME=MIN:MAX:NUM")
        method = args.method or study.method
        exact = study.exact if args.exact is None else args.exact
        result = run_sweep(study.system, grid, method=method, exact=exact,
                           chunk_size=args.chunk_size or DEFAULT_CHUNK_SIZE,
                           client=args.scheduler, progress=args.progress)
    except (ModelError, OSError) as exc:
        return error(exc)
    except ImportError as exc:
        return error(exc)
    if args.csv:
        try:
            result.to_csv(args.csv)
        except OSError as exc:
            return error(f"cannot write {args.csv}: {exc.strerror or exc}")
    _emit(args, lambda: {"name": study.name, **result.to_dict()},
          lambda: text_lines(result, file=args.file, study=study, csv_path=args.csv))
    return 0


def study(args: argparse.Namespace) -> int:
    """``asymdesign study FILE``: run the study; 0 on success, 2 invalid input."""
    from pathlib import Path

    from ..studies import run_study

    outdir = args.outdir if args.outdir else Path.cwd() / f"{Path(args.file).stem}_results"
    try:
        run_study(args.file, outdir, quiet=args.quiet)
    except (ModelError, OSError) as exc:
        return error(exc)
    return 0


def demo(args: argparse.Namespace) -> int:
    """``asymdesign demo``: print the built-in demonstration."""
    from ..examples import run_demo

    run_demo(sys.stdout)
    return 0


#: Subcommand name -> handler.
COMMANDS = {"certify": certify, "derive": derive, "design": design, "grasp": grasp,
            "sweep": sweep, "study": study, "demo": demo}
