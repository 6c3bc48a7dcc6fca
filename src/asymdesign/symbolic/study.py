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

Expression strings go through :func:`asymdesign.io.parse_expression` (a whitelist): numbers,
declared parameters, ``pi``, ``E``, ``+ - * / **``, parentheses and elementary functions. Nothing is
evaluated.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import sympy as sp

from ..criteria import METHODS
from ..errors import ModelError
from ..io import key_line, parse_expression, read_table
from .derive import Derivation, derive
from .parametric import ParametricSystem

__all__ = [
    "DeriveStudy",
    "Located",
    "check_keys",
    "load_derive_study",
    "load_study",
    "parse_entry",
    "parse_header",
    "parse_matrix",
    "parse_parameters",
    "run_derive_study",
    "table",
]

_TOP = {"name", "description", "parameters", "system", "derive", "sweep"}  # [sweep]: sweep.py
T = TypeVar("T")
_ASSUMPTIONS = {"real", "positive", "nonnegative"}
_DERIVE = {"methods", "parameter", "domain", "fixed", "exact"}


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


class Located:
    """Error helper for study files: names the key and, when it can be found, its line."""

    def __init__(self, text: str):
        self.text = text

    def error(self, path: str, why: str, key: str | None = None,
              section: str | None = None) -> ModelError:
        line = key_line(self.text, key, section) if key else None
        at = f" (line {line})" if line else ""
        return ModelError(f"{path}{at}: {why}")


def check_keys(loc: Located, mapping: dict[str, Any], allowed: set[str], path: str,
               section: str | None = None) -> None:
    """Refuse keys outside ``allowed``, naming the key path and its line."""
    for key in mapping:
        if key not in allowed:
            raise loc.error(f"{path}.{key}" if path else key,
                            f"unknown key (allowed: {', '.join(sorted(allowed))})", key, section)


def table(loc: Located, data: dict[str, Any], key: str, required: bool) -> dict[str, Any]:
    """The sub-table ``data[key]`` (``{}`` when absent and not required)."""
    value = data.get(key)
    if value is None:
        if required:
            raise ModelError(f"missing table [{key}]")
        return {}
    if not isinstance(value, dict):
        raise loc.error(key, f"must be a table (got {type(value).__name__})", key)
    return value


def parse_parameters(loc: Located, spec_table: dict[str, Any], *,
                     allow_empty: bool = False) -> dict[str, sp.Symbol]:
    """Declared parameters with their assumptions (``[parameters]`` table)."""
    symbols: dict[str, sp.Symbol] = {}
    for name, spec in spec_table.items():
        where = f"parameters.{name}"
        if not name.isidentifier() or name.startswith("_") or name in ("pi", "E"):
            raise loc.error(where, "parameter names must be identifiers (not pi, E, or _x)",
                            name, "parameters")
        if not isinstance(spec, dict):
            raise loc.error(where, "must be a table of assumptions, e.g. { positive = true }",
                            name, "parameters")
        check_keys(loc, spec, _ASSUMPTIONS, where, "parameters")
        for key, val in spec.items():
            if not isinstance(val, bool):
                raise loc.error(f"{where}.{key}", "must be true or false", name, "parameters")
        assumptions = {"real": True} | {k: v for k, v in spec.items() if v}
        symbols[name] = sp.Symbol(name, **assumptions)
    if not symbols and not allow_empty:
        raise ModelError("[parameters] declares no parameter")
    return symbols


def parse_entry(loc: Located, value: Any, symbols: dict[str, sp.Symbol], where: str,
                key: str, section: str) -> sp.Expr:
    """A number (exact) or an expression string (whitelist parser) at ``where``."""
    if isinstance(value, bool):
        raise loc.error(where, "must be a number or an expression string (got bool)", key,
                        section)
    if isinstance(value, int):
        return sp.Integer(value)
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise loc.error(where, "must be finite", key, section)
        return sp.Rational(repr(value))
    if isinstance(value, str):
        try:
            return parse_expression(value, symbols, where=where)
        except ModelError as exc:
            line = key_line(loc.text, key, section)
            raise ModelError(f"{exc}" + (f" (line {line})" if line else "")) from None
    raise loc.error(where, f"must be a number or an expression string "
                    f"(got {type(value).__name__})", key, section)


def parse_matrix(loc: Located, value: Any, symbols: dict[str, sp.Symbol],
                 key: str) -> sp.Matrix:
    """A matrix of numbers / expression strings at ``system.<key>``."""
    where = f"system.{key}"
    if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
        raise loc.error(where, "must be a non-empty list of rows", key, "system")
    width = len(value[0])
    for i, row in enumerate(value):
        if len(row) != width:
            raise loc.error(where, f"row {i + 1} has {len(row)} entries, expected {width}",
                            key, "system")
    return sp.Matrix([[parse_entry(loc, e, symbols, f"{where}[{i}][{j}]", key, "system")
                       for j, e in enumerate(row)] for i, row in enumerate(value)])


def load_derive_study(path: str | os.PathLike[str]) -> DeriveStudy:
    """Parse a derivation study file (schema in the module docstring).

    Raises
    ------
    ModelError
        Prefixed with the file name, naming the key (and line) and the reason.
    """
    return load_study(path, _build)


def load_study(path: str | os.PathLike[str], build: Callable[[Located, dict[str, Any]], T]) -> T:
    """Read a TOML/JSON study and run ``build(loc, data)``; errors prefixed with the file."""
    where = os.fspath(path)
    data, text = read_table(path)
    loc = Located(text)
    try:
        return build(loc, data)
    except ModelError as exc:
        raise ModelError(f"{where}: {exc}") from None


def parse_header(loc: Located, data: dict[str, Any], top: set[str], *,
                 allow_no_parameters: bool = False
                 ) -> tuple[dict[str, sp.Symbol], ParametricSystem]:
    """Top-level keys, ``name``/``description``, ``[parameters]`` and ``[system]`` of a study."""
    check_keys(loc, data, top, "")
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise loc.error(key, "must be a string", key)
    symbols = parse_parameters(loc, table(loc, data, "parameters", not allow_no_parameters),
                               allow_empty=allow_no_parameters)
    system = table(loc, data, "system", True)
    check_keys(loc, system, {"M", "Kd", "Kp"}, "system", "system")
    missing = [k for k in ("M", "Kd", "Kp") if k not in system]
    if missing:
        raise ModelError(f"[system] is missing {', '.join(missing)}")
    mats = [parse_matrix(loc, system[k], symbols, k) for k in ("M", "Kd", "Kp")]
    return symbols, ParametricSystem(*mats, list(symbols.values()), name=data.get("name"))


def _build(loc: Located, data: dict[str, Any]) -> DeriveStudy:
    symbols, psys = parse_header(loc, data, _TOP)
    spec = table(loc, data, "derive", False)
    check_keys(loc, spec, _DERIVE, "derive", "derive")
    methods = spec.get("methods", list(METHODS))
    if isinstance(methods, str):
        methods = [methods]
    if not isinstance(methods, list) or not methods or any(m not in METHODS for m in methods):
        raise loc.error("derive.methods", f"must be a list from {', '.join(METHODS)}",
                        "methods", "derive")
    parameter = spec.get("parameter")
    if parameter is not None and parameter not in symbols:
        raise loc.error("derive.parameter", f"unknown parameter {parameter!r}", "parameter",
                        "derive")
    domain = None
    if "domain" in spec:
        dom = spec["domain"]
        if not isinstance(dom, list) or len(dom) != 2:
            raise loc.error("derive.domain", "must be [lo, hi]", "domain", "derive")
        domain = tuple(parse_entry(loc, v, {}, f"derive.domain[{i}]", "domain", "derive")
                       for i, v in enumerate(dom))
        if not bool(domain[0] < domain[1]):
            raise loc.error("derive.domain", f"is empty ({domain[0]} >= {domain[1]})",
                            "domain", "derive")
    fixed_spec = spec.get("fixed", {})
    if not isinstance(fixed_spec, dict):
        raise loc.error("derive.fixed", "must be a table", "fixed", "derive")
    fixed = {}
    for name, val in fixed_spec.items():
        if name not in symbols:
            raise loc.error(f"derive.fixed.{name}", "unknown parameter", name, "derive")
        fixed[name] = parse_entry(loc, val, {}, f"derive.fixed.{name}", name, "derive")
    exact = spec.get("exact", True)
    if not isinstance(exact, bool):
        raise loc.error("derive.exact", "must be true or false", "exact", "derive")
    free = [p for p in symbols if p not in fixed]
    if parameter is None and len(free) == 1:
        parameter = free[0]
    return DeriveStudy(data.get("name"), data.get("description"), psys, tuple(methods),
                       parameter, domain, fixed, exact)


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
