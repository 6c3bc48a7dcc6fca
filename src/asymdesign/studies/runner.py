"""The study runner: every analysis of a study in order, then ``results.json`` and ``report.md``."""

from __future__ import annotations

import os
import sys
import time
import warnings
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ModelError
from ..files import dumps_json
from ..report.markdown import progress_line, study_report, written_line
from .registry import RUNNERS
from .result import AnalysisResult, StudyResult
from .writer import Writer

if TYPE_CHECKING:
    from .load import Study

__all__ = ["run_study"]


def run_study(path_or_study: str | os.PathLike[str] | Study, outdir: str | os.PathLike[str], *,
              progress: bool | None = None, quiet: bool = False) -> StudyResult:
    """Run every analysis of a study and write tables, charts, ``results.json`` and ``report.md``.

    Parameters
    ----------
    path_or_study : path or Study
        A study file (parsed by :func:`load_study_file`) or a parsed :class:`Study`.
    outdir : path
        Output directory (created; existing files of the same names are replaced, others are
        left alone).
    progress : bool, optional
        A ``tqdm`` progress bar over the analyses on stderr; ``None``: when stderr is a terminal
        and there is more than one analysis.
    quiet : bool
        Print nothing (no progress lines or bar, warnings silenced); errors still raise.

    Returns
    -------
    StudyResult

    Raises
    ------
    ModelError
        Invalid study (naming the key and line) or an analysis that cannot run (naming it).
    OSError
        When the output directory or a file cannot be written.
    """
    t0 = time.perf_counter()
    from .load import Study, load_study_file

    study = path_or_study if isinstance(path_or_study, Study) else load_study_file(path_or_study)
    out = Path(os.fspath(outdir))
    out.mkdir(parents=True, exist_ok=True)
    writer = Writer(out)
    show = (not quiet) and (progress if progress is not None else _isatty() and
                            len(study.analyses) > 1)
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=len(study.analyses), unit="analysis", desc="study", file=sys.stderr,
                   leave=False)

    def say(text: str) -> None:
        if quiet:
            return
        if bar is not None:
            bar.write(text, file=sys.stdout)
        else:
            print(text, file=sys.stdout)

    results: list[AnalysisResult] = []
    try:
        with warnings.catch_warnings():
            if quiet:
                warnings.simplefilter("ignore")
            for k, a in enumerate(study.analyses):
                if bar is not None:
                    bar.set_description(f"{a.type} {a.name}")
                t = time.perf_counter()
                try:
                    res = RUNNERS[a.type](study, a, writer, quiet)
                except ModelError as exc:
                    src = f"{study.source}: " if study.source else ""
                    raise ModelError(f"{src}analysis[{a.index}] ({a.type} {a.name!r}): {exc}"
                                     ) from None
                res = replace(res, elapsed=time.perf_counter() - t)
                results.append(res)
                say(progress_line(k, len(study.analyses), res))
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    derivations = [d for r in results if r.type == "derive" for d in r.result.values()]
    if derivations:
        from ..report.latex import study_latex

        writer.text("derivation.tex", study_latex(study.name, derivations))
    outputs = [*writer.files, "results.json", "report.md"]
    result = StudyResult(study.name, study.description, study.source, os.fspath(out),
                         tuple(results), tuple(outputs), time.perf_counter() - t0)
    writer.text("results.json", dumps_json(result.to_dict()) + "\n")
    writer.text("report.md", study_report(study, result))
    say(written_line(result, out / "report.md"))
    return result


def _isatty() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False
