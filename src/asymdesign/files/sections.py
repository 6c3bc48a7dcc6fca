"""Section parsers of parametric files: ``[derive]``, ``[design]`` and ``[sweep]``.

Each parser reads one section table, given the declared symbols, and returns plain validated
data (SymPy expressions, floats, arrays); the command builds its objects from it. A parser
knows only its own section. The key path of messages is ``path`` (``derive`` in a derivation
file, ``analysis[2]`` in a full study) and lines are looked up in ``section``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from ..errors import ModelError
from .expressions import parse_entry
from .locate import Located, check_keys
from .ranges import parse_range
from .values import real

__all__ = [
    "DERIVE_KEYS",
    "DESIGN_KEYS",
    "SWEEP_OPTIONS",
    "DeriveSection",
    "DesignSection",
    "SweepSection",
    "parse_derive_section",
    "parse_design_section",
    "parse_sweep_section",
]

#: Keys of a ``[derive]`` section.
DERIVE_KEYS = ("methods", "parameter", "domain", "fixed", "exact")
#: Keys of a ``[design]`` section.
DESIGN_KEYS = ("problem", "method", "objective", "bounds", "constraints", "exact", "n_starts",
               "seed")
#: Options of a ``[sweep]`` section (its other keys are grid axes named by a parameter).
SWEEP_OPTIONS = ("exact", "method")


# ------------------------------------------------------------------------------------- derive
@dataclass(frozen=True)
class DeriveSection:
    """A validated ``[derive]`` section."""

    methods: tuple[str, ...]
    parameter: str | None
    domain: tuple[sp.Expr, sp.Expr] | None
    fixed: dict[str, sp.Expr] = field(default_factory=dict)
    exact: bool = True


def parse_derive_section(loc: Located, spec: Mapping[str, Any],
                         symbols: Mapping[str, sp.Symbol], *, methods: Sequence[str],
                         path: str = "derive", section: str | None = "derive"
                         ) -> DeriveSection:
    """Validate a ``[derive]`` section.

    Parameters
    ----------
    loc : Located
    spec : mapping
        Keys :data:`DERIVE_KEYS`: ``methods`` (default all), ``parameter`` (default the only
        free one), ``domain = [lo, hi]``, ``fixed = { name = value }``, ``exact``.
    symbols : mapping of str to sympy.Symbol
        The declared parameters.
    methods : sequence of str
        The criteria that may be derived.
    path, section : str
        Key path prefix of messages, and where lines are looked up.

    Returns
    -------
    DeriveSection

    Raises
    ------
    ModelError
        Naming ``path.<key>`` and its line.
    """
    check_keys(loc, spec, DERIVE_KEYS, path, section)
    chosen = spec.get("methods", list(methods))
    if isinstance(chosen, str):
        chosen = [chosen]
    if not isinstance(chosen, list) or not chosen or any(m not in methods for m in chosen):
        raise loc.error(f"{path}.methods", f"must be a list from {', '.join(methods)}",
                        "methods", section)
    parameter = spec.get("parameter")
    if parameter is not None and parameter not in symbols:
        raise loc.error(f"{path}.parameter", f"unknown parameter {parameter!r}", "parameter",
                        section)
    domain = None
    if "domain" in spec:
        dom = spec["domain"]
        if not isinstance(dom, list) or len(dom) != 2:
            raise loc.error(f"{path}.domain", "must be [lo, hi]", "domain", section)
        domain = tuple(parse_entry(loc, v, {}, f"{path}.domain[{i}]", "domain", section)
                       for i, v in enumerate(dom))
        if not bool(domain[0] < domain[1]):
            raise loc.error(f"{path}.domain", f"is empty ({domain[0]} >= {domain[1]})",
                            "domain", section)
    fixed_spec = spec.get("fixed", {})
    if not isinstance(fixed_spec, dict):
        raise loc.error(f"{path}.fixed", "must be a table", "fixed", section)
    fixed = {}
    for name, val in fixed_spec.items():
        if name not in symbols:
            raise loc.error(f"{path}.fixed.{name}", "unknown parameter", name, section)
        fixed[name] = parse_entry(loc, val, {}, f"{path}.fixed.{name}", name, section)
    exact = spec.get("exact", True)
    if not isinstance(exact, bool):
        raise loc.error(f"{path}.exact", "must be true or false", "exact", section)
    free = [p for p in symbols if p not in fixed]
    if parameter is None and len(free) == 1:
        parameter = free[0]
    return DeriveSection(tuple(chosen), parameter, domain, fixed, exact)


# ------------------------------------------------------------------------------------- design
@dataclass(frozen=True)
class DesignSection:
    """A validated ``[design]`` section (constraints as expressions ``g <= 0``)."""

    problem: str
    method: str
    objective: sp.Expr | None
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    constraints: tuple[sp.Expr, ...] = ()
    exact: bool = True
    n_starts: int = 5
    seed: int = 0


def parse_design_section(loc: Located, spec: Mapping[str, Any],
                         symbols: Mapping[str, sp.Symbol], *, problems: Sequence[str],
                         methods: Sequence[str], path: str = "design",
                         section: str | None = "design",
                         no_objective: Sequence[str] = ("max_asymmetry",)) -> DesignSection:
    """Validate a ``[design]`` section.

    Parameters
    ----------
    loc : Located
    spec : mapping
        Keys :data:`DESIGN_KEYS`.
    symbols : mapping of str to sympy.Symbol
        The free (design) parameters.
    problems : sequence of str
        The design problems.
    methods : sequence of str
        The criteria a design may be certified by (``method``, default
        ``"damping_weighted"``).
    path, section : str
        Key path prefix of messages, and where lines are looked up.
    no_objective : sequence of str
        Problems without an objective, on a numeric system (no parameters).

    Returns
    -------
    DesignSection

    Raises
    ------
    ModelError
        Naming ``path.<key>`` and its line.
    """
    check_keys(loc, spec, DESIGN_KEYS, path, section)

    def err(key: str, why: str) -> ModelError:
        return loc.error(f"{path}.{key}", why, key, section)

    problem = spec.get("problem")
    if problem not in problems:
        raise err("problem", f"must be one of {', '.join(problems)} (got {problem!r})")
    method = spec.get("method", "damping_weighted")
    if method not in methods:
        raise err("method", f"must be one of {', '.join(methods)} (got {method!r})")
    objective = None
    if problem not in no_objective:
        if "objective" not in spec:
            raise err("objective", "is required for this problem")
        objective = parse_entry(loc, spec["objective"], symbols, f"{path}.objective",
                                "objective", section)
    elif symbols:
        raise loc.error("parameters", f"{problem} takes a numeric system: declare no "
                        "parameters", "parameters")
    bounds = _bounds(loc, spec.get("bounds", {}), symbols, path, section)
    constraints = _constraints(loc, spec.get("constraints", []), symbols, path, section)
    exact = spec.get("exact", True)
    if not isinstance(exact, bool):
        raise err("exact", "must be true or false")
    n_starts, seed = spec.get("n_starts", 5), spec.get("seed", 0)
    for key, val, lo in (("n_starts", n_starts, 1), ("seed", seed, 0)):
        if isinstance(val, bool) or not isinstance(val, int) or val < lo:
            raise err(key, f"must be an integer >= {lo}")
    return DesignSection(problem, method, objective, bounds, constraints, exact, n_starts, seed)


def _bounds(loc: Located, spec: Any, symbols: Mapping[str, sp.Symbol], path: str,
            section: str | None) -> dict[str, tuple[float, float]]:
    if not isinstance(spec, dict):
        raise loc.error(f"{path}.bounds", "must be a table { name = [lo, hi] }", "bounds",
                        section)
    out = {}
    for name, pair in spec.items():
        where = f"{path}.bounds.{name}"
        if name not in symbols:
            raise loc.error(where, "unknown parameter", name, section)
        if not isinstance(pair, list) or len(pair) != 2:
            raise loc.error(where, "must be [lo, hi]", name, section)
        lo, hi = (float(parse_entry(loc, v, {}, f"{where}[{i}]", name, section))
                  for i, v in enumerate(pair))
        if not lo < hi:
            raise loc.error(where, f"is empty ({lo} >= {hi})", name, section)
        out[name] = (lo, hi)
    return out


def _constraints(loc: Located, spec: Any, symbols: Mapping[str, sp.Symbol], path: str,
                 section: str | None) -> tuple[sp.Expr, ...]:
    if not isinstance(spec, list) or not all(isinstance(c, str) for c in spec):
        raise loc.error(f"{path}.constraints", 'must be a list of strings like "s <= 3"',
                        "constraints", section)
    out = []
    for i, text in enumerate(spec):
        where = f"{path}.constraints[{i}]"
        for op in ("<=", ">="):
            if text.count(op) == 1 and text.count("<") + text.count(">") == 1:
                lhs, rhs = text.split(op)
                left = parse_entry(loc, lhs, symbols, where, "constraints", section)
                right = parse_entry(loc, rhs, symbols, where, "constraints", section)
                out.append(sp.expand(left - right if op == "<=" else right - left))
                break
        else:
            raise loc.error(where, f"{text!r} must be one inequality 'lhs <= rhs' or "
                            "'lhs >= rhs'", "constraints", section)
    return tuple(out)


# -------------------------------------------------------------------------------------- sweep
@dataclass(frozen=True)
class SweepSection:
    """A validated ``[sweep]`` section: grid axes (read-only arrays) and options."""

    grid: dict[str, np.ndarray] = field(default_factory=dict)
    exact: bool = False
    method: str = "best"


def parse_sweep_section(loc: Located, spec: Mapping[str, Any],
                        symbols: Mapping[str, sp.Symbol], *, methods: Sequence[str],
                        path: str = "sweep", section: str | None = "sweep") -> SweepSection:
    """Validate a ``[sweep]`` section.

    Parameters
    ----------
    loc : Located
    spec : mapping
        Keys naming a declared parameter are grid axes (a range
        ``{ min = ..., max = ..., num = ... }``, a list of values or one value; numbers or
        expression strings); ``exact`` (bool) and ``method`` (one of ``methods``) are options.
    symbols : mapping of str to sympy.Symbol
    methods : sequence of str
        The allowed values of ``method``.
    path, section : str
        Key path prefix of messages, and where lines are looked up.

    Returns
    -------
    SweepSection

    Raises
    ------
    ModelError
        Naming ``path.<key>`` and its line.
    """
    grid: dict[str, np.ndarray] = {}
    exact, method = False, "best"
    for key, value in spec.items():
        if key in symbols:
            grid[key] = _axis(loc, key, value, path, section)
        elif key == "exact":
            if not isinstance(value, bool):
                raise loc.error(f"{path}.exact", "must be true or false", "exact", section)
            exact = value
        elif key == "method":
            if value not in methods:
                raise loc.error(f"{path}.method", f"must be one of {', '.join(methods)} "
                                f"(got {value!r})", "method", section)
            method = value
        else:
            check_keys(loc, {key: value}, set(symbols) | set(SWEEP_OPTIONS), path, section)
    return SweepSection(grid, exact, method)


def _axis(loc: Located, key: str, value: Any, path: str, section: str | None) -> np.ndarray:
    where = f"{path}.{key}"
    if isinstance(value, dict):
        rng = parse_range(loc, value, where, key, section, ordered=False, exclusive=True)
        assert rng is not None
        axis = rng.axis()
    elif isinstance(value, list):
        if not value:
            raise loc.error(where, "is an empty list of values", key, section)
        axis = np.array([real(loc, v, f"{where}[{i}]", key, section)[1]
                         for i, v in enumerate(value)])
    elif isinstance(value, (int, float, str)) and not isinstance(value, bool):
        axis = np.array([real(loc, value, where, key, section)[1]])
    else:
        raise loc.error(where, "must be { min = ..., max = ..., num = ... }, a list of "
                        f"values or a number (got {type(value).__name__})", key, section)
    axis.setflags(write=False)
    return axis
