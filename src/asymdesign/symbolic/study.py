"""Derivation studies: a TOML/JSON file declaring parameters, matrices and what to derive.

Schema (every key other than these is an error naming the key and its line)::

    name = "two_dof"                      # optional
    description = "..."                   # optional

    [parameters]                          # each parameter with optional assumptions
    s = {}                                # real (the default)
    k = { positive = true }               # positive / nonnegative / real

    [system]                              # numbers or expression strings
    M  = [[1, 0], [0, 2]]
    Kd = [["2/5", "1/10"], ["1/10", "3/10"]]
    Kp = [[3, "s - 1/2"], ["-s - 1/2", 2]]

    [derive]                              # optional
    methods = ["damping_weighted", "shapiro"]
    parameter = "s"                       # default: the only parameter
    domain = [0, 10]                      # numbers or expressions such as "pi/4"
    fixed = { k = 2 }                     # values of the other parameters
    exact = true                          # Liénard–Chipart region (n <= 4)

The file is read by :mod:`asymdesign.files` (:func:`~asymdesign.files.parse_header`,
:func:`~asymdesign.files.parse_derive_section`). Expression strings go through
:func:`asymdesign.files.parse_expression` (a whitelist): numbers,
declared parameters, ``pi``, ``E``, ``+ - * / **``, parentheses and elementary functions. Nothing is
evaluated.
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import sympy as sp

from ..criteria import METHODS
from ..errors import ModelError
from ..files import (
    HEADER_KEYS,
    SHARED_SECTIONS,
    DeriveSection,
    Header,
    Located,
    check_keys,
    load_file,
    parse_derive_section,
    parse_entry,
    parse_matrix,
    parse_parameters,
    table,
)
from ..files import parse_header as parse_file_header
from .derive import Derivation, derive
from .parametric import ParametricSystem

__all__ = [
    "DeriveStudy",
    "Located",
    "check_keys",
    "derive_study",
    "load_derive_study",
    "load_study",
    "parametric_system",
    "parse_entry",
    "parse_header",
    "parse_matrix",
    "parse_parameters",
    "run_derive_study",
    "table",
]

T = TypeVar("T")


@dataclass(frozen=True)
class DeriveStudy:
    """A parsed derivation study."""

    name: str | None
    description: str | None
    system: ParametricSystem
    methods: tuple[str, ...]
    parameter: str | None
    domain: tuple[sp.Expr, sp.Expr] | None
    fixed: dict[str, sp.Expr] = field(default_factory=dict)
    exact: bool = True


def parametric_system(header: Header, loc: Located | None = None) -> ParametricSystem:
    """The :class:`ParametricSystem` of a parsed file header.

    Parameters
    ----------
    header : asymdesign.files.Header
        From :func:`asymdesign.files.parse_header`.
    loc : asymdesign.files.Located, optional
        The file's text: errors of the system (``M is not symmetric ...``) then name the
        matrix and its line, ``system.M (line 7): M is not ...``.

    Returns
    -------
    ParametricSystem
    """
    try:
        return ParametricSystem(header.M, header.Kd, header.Kp, list(header.symbols.values()),
                                name=header.name)
    except ModelError as exc:
        m = re.match(r"^(M|Kd|Kp) ", str(exc))
        if loc is None or m is None:
            raise
        raise loc.error(f"system.{m.group(1)}", str(exc), m.group(1), "system") from None


def parse_header(loc: Located, data: dict[str, Any], top: set[str], *,
                 allow_no_parameters: bool = False
                 ) -> tuple[dict[str, sp.Symbol], ParametricSystem]:
    """Deprecated: :func:`asymdesign.files.parse_header` (the one header parser) and
    :func:`parametric_system`.

    ``top`` is the set of allowed top-level keys. Returns the declared symbols and the system.
    """
    warnings.warn("asymdesign.symbolic.study.parse_header is deprecated: use "
                  "asymdesign.files.parse_header and parametric_system", DeprecationWarning,
                  stacklevel=2)
    header = parse_file_header(loc, data, set(top) - set(HEADER_KEYS),
                               allow_no_parameters=allow_no_parameters)
    return header.symbols, parametric_system(header)


def derive_study(system: ParametricSystem, section: DeriveSection, *, name: str | None = None,
                 description: str | None = None) -> DeriveStudy:
    """A :class:`DeriveStudy` of ``system`` from a parsed ``[derive]`` section."""
    return DeriveStudy(name, description, system, section.methods, section.parameter,
                       section.domain, dict(section.fixed), section.exact)


def load_derive_study(path: str | os.PathLike[str]) -> DeriveStudy:
    """Parse a derivation study file (schema in the module docstring).

    Raises
    ------
    ModelError
        Prefixed with the file name, naming the key (and line) and the reason.
    """
    return load_file(path, _build)


def load_study(path: str | os.PathLike[str], build: Callable[[Located, dict[str, Any]], T]) -> T:
    """Deprecated: :func:`asymdesign.files.load_file` (same arguments)."""
    warnings.warn("asymdesign.symbolic.study.load_study is deprecated; use "
                  "asymdesign.files.load_file", DeprecationWarning, stacklevel=2)
    return load_file(path, build)


def _build(loc: Located, data: dict[str, Any]) -> DeriveStudy:
    header = parse_file_header(loc, data, SHARED_SECTIONS)
    section = parse_derive_section(loc, table(loc, data, "derive", False), header.symbols,
                                   methods=METHODS)
    return derive_study(parametric_system(header, loc), section, name=header.name,
                        description=header.description)


def run_derive_study(study: DeriveStudy) -> dict[str, Derivation]:
    """Derive every requested method; one ``Derivation`` per method."""
    out = {}
    for method in study.methods:
        try:
            out[method] = derive(study.system, method, parameter=study.parameter,
                                 domain=study.domain, fixed=study.fixed, exact=study.exact)
        except ValueError as exc:
            if isinstance(exc, ModelError):
                raise
            raise ModelError(f"derive: {exc}") from None
    return out
