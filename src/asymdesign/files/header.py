"""The header shared by parametric files: ``name``, ``description``, ``[parameters]``, ``[system]``.

Derivation, sweep, design and full study files all start the same way: optional ``name`` and
``description`` strings, a ``[parameters]`` table of assumption tables (``k = { positive = true
}``) and a ``[system]`` table of the matrices ``M``, ``Kd``, ``Kp`` (numbers or expression
strings; the schema is in :mod:`asymdesign.symbolic.study`).

:func:`parse_header` validates it and returns a :class:`Header` of SymPy symbols and matrices;
the caller builds the :class:`~asymdesign.symbolic.ParametricSystem` (a higher layer). Each
command then reads its own section with the parser of :mod:`asymdesign.files.sections`.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any

import sympy as sp

from ..errors import ModelError
from .expressions import EXPRESSION_CONSTANTS, parse_matrix
from .locate import Located, check_keys, table

__all__ = [
    "ASSUMPTIONS",
    "HEADER_KEYS",
    "MATRICES",
    "SHARED_SECTIONS",
    "Header",
    "parse_header",
    "parse_parameters",
]

#: Top-level keys of every parametric file.
HEADER_KEYS = ("name", "description", "parameters", "system")
#: Assumption flags of a parameter.
ASSUMPTIONS = ("real", "positive", "nonnegative")
#: The matrices of ``[system]``.
MATRICES = ("M", "Kd", "Kp")
#: Sections that may share one parametric file (``asymdesign derive``, ``asymdesign design`` and
#: ``asymdesign sweep`` read the same file, each its own section and ignoring the others').
SHARED_SECTIONS = ("derive", "design", "sweep")


@dataclass(frozen=True)
class Header:
    """A validated header: the declared symbols and the three SymPy matrices."""

    name: str | None
    description: str | None
    symbols: dict[str, sp.Symbol]
    M: sp.Matrix
    Kd: sp.Matrix
    Kp: sp.Matrix


def parse_parameters(loc: Located, spec_table: Mapping[str, Any], *,
                     allow_empty: bool = False) -> dict[str, sp.Symbol]:
    """Declared parameters with their assumptions (the ``[parameters]`` table).

    Parameters
    ----------
    loc : Located
    spec_table : mapping
        ``name -> { positive = true, ... }``.
    allow_empty : bool
        Accept a table that declares no parameter.

    Returns
    -------
    dict of str to sympy.Symbol
        Real symbols carrying the declared assumptions, in the file's order.

    Raises
    ------
    ModelError
        Names that are not identifiers (or ``pi``, ``E``, ``_x``), unknown or non-boolean
        assumptions, no parameter (unless ``allow_empty``).
    """
    symbols: dict[str, sp.Symbol] = {}
    for name, spec in spec_table.items():
        where = f"parameters.{name}"
        if not name.isidentifier() or name.startswith("_") or name in EXPRESSION_CONSTANTS:
            raise loc.error(where, "parameter names must be identifiers (not pi, E, or _x)",
                            name, "parameters")
        if not isinstance(spec, dict):
            raise loc.error(where, "must be a table of assumptions, e.g. { positive = true }",
                            name, "parameters")
        check_keys(loc, spec, ASSUMPTIONS, where, "parameters")
        for key, val in spec.items():
            if not isinstance(val, bool):
                raise loc.error(f"{where}.{key}", "must be true or false", name, "parameters")
        assumptions = {"real": True} | {k: v for k, v in spec.items() if v}
        symbols[name] = sp.Symbol(name, **assumptions)
    if not symbols and not allow_empty:
        raise ModelError("[parameters] declares no parameter")
    return symbols


def parse_header(loc: Located, data: Mapping[str, Any], sections: Collection[str], *,
                 allow_no_parameters: bool = False,
                 parameters: Mapping[str, Any] | None = None) -> Header:
    """Top-level keys, ``name``/``description``, ``[parameters]`` and ``[system]`` of a file.

    Parameters
    ----------
    loc : Located
    data : mapping
        The decoded file.
    sections : collection of str
        The other top-level keys the file may hold (each must be a table, not checked further
        here: the command's section parser reads its own).
    allow_no_parameters : bool
        A file without parameters (a numeric system) is valid.
    parameters : mapping, optional
        The assumption tables to declare instead of ``data["parameters"]`` (full studies,
        whose parameter tables also hold ranges).

    Returns
    -------
    Header

    Raises
    ------
    ModelError
        Naming the key path and its line.
    """
    check_keys(loc, data, set(HEADER_KEYS) | set(sections), "")
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise loc.error(key, "must be a string", key)
    for key in sections:
        table(loc, data, key, False)
    spec = parameters if parameters is not None else table(loc, data, "parameters",
                                                           not allow_no_parameters)
    symbols = parse_parameters(loc, spec, allow_empty=allow_no_parameters)
    system = table(loc, data, "system", True)
    check_keys(loc, system, MATRICES, "system", "system")
    missing = [k for k in MATRICES if k not in system]
    if missing:
        raise ModelError(f"[system] is missing {', '.join(missing)}")
    mats = [parse_matrix(loc, system[k], symbols, k) for k in MATRICES]
    return Header(data.get("name"), data.get("description"), symbols, *mats)
