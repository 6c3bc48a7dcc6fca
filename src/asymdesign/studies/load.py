"""The parsed study: :class:`Study` and :class:`Analysis`, built from a study file.

The file is read and validated by :mod:`asymdesign.files.analyses` (one parser per analysis
type); this module builds the parametric system and each analysis's options from that plain data.
The schema is in ``docs/study.md`` (and in the docstring of :mod:`asymdesign.study`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..files import (
    Located,
    check_keys,
    load_file,
    parse_header,
    parse_parameters,
    table,
    type_name,
)
from ..files.analyses import (
    ANALYSIS_TYPES,
    STUDY_KEYS,
    Parameter,
    analysis_entries,
    parameter_assumptions,
    parse_study_parameters,
)
from .registry import OPTIONS

__all__ = ["ANALYSIS_TYPES", "Analysis", "Parameter", "Study", "load_study_file"]


# ---------------------------------------------------------------------------------------------
# parsed study (the file is read by asymdesign.files.analyses)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Analysis:
    """One ``[[analysis]]`` entry, parsed: ``options`` holds the validated keys of its type."""

    index: int
    type: str
    name: str
    title: str | None
    options: dict[str, Any] = field(repr=False)


@dataclass(frozen=True)
class Study:
    """A parsed study file (:func:`load_study_file`)."""

    name: str | None
    description: str | None
    source: str
    parameters: dict[str, Parameter]
    system: Any  # ParametricSystem or None
    analyses: tuple[Analysis, ...]

    @property
    def directory(self) -> Path:
        """Directory of the study file (grasp files are relative to it)."""
        return Path(self.source).resolve().parent if self.source else Path.cwd()


def load_study_file(path: str | os.PathLike[str]) -> Study:
    """Parse and validate a study file (schema in the module docstring and ``docs/study.md``).

    Raises
    ------
    ModelError
        ``"<file>: <key path> (line N): <why>"``: unknown keys, wrong types, unknown symbols in
        expressions, empty ranges (``num < 1``, ``min > max``), unknown analysis types, values
        outside a parameter's declared sign, or a file that cannot be read.
    """
    where = os.fspath(path)
    return load_file(path, lambda loc, data: _build(loc, data, where))


def _build(loc: Located, data: dict[str, Any], source: str) -> Study:
    from ..symbolic.study import parametric_system

    check_keys(loc, data, STUDY_KEYS, "")
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise loc.error(key, f"must be a string (got {type_name(data[key])})", key)
    spec = table(loc, data, "parameters", False)
    assumptions = parameter_assumptions(loc, spec)
    if "system" in data:
        header = parse_header(loc, {k: v for k, v in data.items() if k in ("name", "system")},
                              (), allow_no_parameters=True, parameters=assumptions)
        symbols, psys = header.symbols, parametric_system(header, loc)
    else:
        symbols = parse_parameters(loc, assumptions, allow_empty=True)
        psys = None
    params = parse_study_parameters(loc, spec, symbols)
    directory = Path(source).resolve().parent if source else Path.cwd()
    entries = analysis_entries(loc, data, params, has_system=psys is not None,
                               directory=directory)
    analyses = tuple(Analysis(e.index, e.type, e.name, e.title,
                              OPTIONS[e.type](e.context, psys)) for e in entries)
    return Study(data.get("name"), data.get("description"), source, params, psys, analyses)
