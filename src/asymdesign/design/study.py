"""Design studies: a TOML/JSON file naming a design problem (``asymdesign design``).

The file declares parameters and matrices like a derivation study
(:mod:`asymdesign.symbolic.study`) and a ``[design]`` table::

    [design]
    problem = "max_parameter"     # max_parameter | max_asymmetry | min_damping | nonlinear
    method = "damping_weighted"   # or "shapiro"
    objective = "s"               # linear (nonlinear: any) expression in the parameters;
                                  # maximized (min_damping: the damping cost, minimized)
    bounds = { s = [0, 10] }      # optional, per parameter
    constraints = ["s <= 3"]      # optional inequalities "lhs <= rhs" or "lhs >= rhs"
    exact = true                  # also solve the problem under exact stability

Problems:

``max_parameter``
    ``M``, ``Kd`` constant, ``Kp`` affine in the parameters: a conic program (cvxpy + Clarabel).
``max_asymmetry``
    A numeric system (no parameters): the largest scale of its skew part ``Ka``.
``min_damping``
    ``M``, ``Kp`` constant, ``Kd`` affine in the parameters: the cheapest certified damping.
``nonlinear``
    Any parametrization: CasADi + IPOPT from several starts (``n_starts``, ``seed``).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from ..criteria import METHODS
from ..errors import ModelError
from ..symbolic.parametric import ParametricSystem
from ..symbolic.study import Located, check_keys, load_study, parse_entry, parse_header
from ..symbolic.study import table as sub_table
from .family import AffineFamily, LinearConstraints, affine_parts
from .result import DesignResult

__all__ = ["PROBLEMS", "DesignStudy", "build_design_study", "load_design_study",
           "run_design_study"]

PROBLEMS = ("max_parameter", "max_asymmetry", "min_damping", "nonlinear")
_TOP = {"name", "description", "parameters", "system", "design"}
_DESIGN = {"problem", "method", "objective", "bounds", "constraints", "exact", "n_starts", "seed"}


@dataclass(frozen=True)
class DesignStudy:
    """A parsed design study."""

    name: str | None
    description: str | None
    system: ParametricSystem
    problem: str
    method: str
    objective: sp.Expr | None
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    constraints: tuple[sp.Expr, ...] = ()  # each expression g <= 0
    exact: bool = True
    n_starts: int = 5
    seed: int = 0


def load_design_study(path: str | os.PathLike[str]) -> DesignStudy:
    """Parse a design study file (schema in the module docstring); ModelError naming the key."""
    return load_study(path, build_design_study)


def build_design_study(loc: Located, data: dict[str, Any]) -> DesignStudy:
    """The :class:`DesignStudy` of a parsed study table (``loc`` locates keys for errors)."""
    symbols, psys = parse_header(loc, data, _TOP, allow_no_parameters=True)
    spec = sub_table(loc, data, "design", True)
    check_keys(loc, spec, _DESIGN, "design", "design")

    def err(key: str, why: str) -> ModelError:
        return loc.error(f"design.{key}", why, key, "design")

    problem = spec.get("problem")
    if problem not in PROBLEMS:
        raise err("problem", f"must be one of {', '.join(PROBLEMS)} (got {problem!r})")
    method = spec.get("method", "damping_weighted")
    if method not in METHODS:
        raise err("method", f"must be one of {', '.join(METHODS)} (got {method!r})")
    objective = None
    if problem != "max_asymmetry":
        if "objective" not in spec:
            raise err("objective", "is required for this problem")
        objective = parse_entry(loc, spec["objective"], symbols, "design.objective",
                                "objective", "design")
    elif symbols:
        raise loc.error("parameters", "max_asymmetry takes a numeric system: declare no "
                        "parameters", "parameters")
    bounds = _bounds(loc, spec.get("bounds", {}), symbols)
    constraints = _constraints(loc, spec.get("constraints", []), symbols)
    exact = spec.get("exact", True)
    if not isinstance(exact, bool):
        raise err("exact", "must be true or false")
    n_starts, seed = spec.get("n_starts", 5), spec.get("seed", 0)
    for key, val, lo in (("n_starts", n_starts, 1), ("seed", seed, 0)):
        if isinstance(val, bool) or not isinstance(val, int) or val < lo:
            raise err(key, f"must be an integer >= {lo}")
    return DesignStudy(data.get("name"), data.get("description"), psys, problem, method,
                       objective, bounds, constraints, exact, n_starts, seed)


_build = build_design_study  # the name asymdesign.study still imports


def _bounds(loc: Located, spec: Any, symbols: dict[str, sp.Symbol]) -> dict[str, tuple]:
    if not isinstance(spec, dict):
        raise loc.error("design.bounds", "must be a table { name = [lo, hi] }", "bounds",
                        "design")
    out = {}
    for name, pair in spec.items():
        where = f"design.bounds.{name}"
        if name not in symbols:
            raise loc.error(where, "unknown parameter", name, "design")
        if not isinstance(pair, list) or len(pair) != 2:
            raise loc.error(where, "must be [lo, hi]", name, "design")
        lo, hi = (float(parse_entry(loc, v, {}, f"{where}[{i}]", name, "design"))
                  for i, v in enumerate(pair))
        if not lo < hi:
            raise loc.error(where, f"is empty ({lo} >= {hi})", name, "design")
        out[name] = (lo, hi)
    return out


def _constraints(loc: Located, spec: Any, symbols: dict[str, sp.Symbol]) -> tuple[sp.Expr, ...]:
    if not isinstance(spec, list) or not all(isinstance(c, str) for c in spec):
        raise loc.error("design.constraints", 'must be a list of strings like "s <= 3"',
                        "constraints", "design")
    out = []
    for i, text in enumerate(spec):
        where = f"design.constraints[{i}]"
        for op in ("<=", ">="):
            if text.count(op) == 1 and text.count("<") + text.count(">") == 1:
                lhs, rhs = text.split(op)
                left = parse_entry(loc, lhs, symbols, where, "constraints", "design")
                right = parse_entry(loc, rhs, symbols, where, "constraints", "design")
                out.append(sp.expand(left - right if op == "<=" else right - left))
                break
        else:
            raise loc.error(where, f"{text!r} must be one inequality 'lhs <= rhs' or "
                            "'lhs >= rhs'", "constraints", "design")
    return tuple(out)


# ------------------------------------------------------------------------------ running
def _linear(expr: sp.Expr, params: tuple[sp.Symbol, ...], what: str) -> tuple[np.ndarray, float]:
    """Coefficients and constant of an affine expression (ModelError otherwise)."""
    expr = sp.expand(expr)
    if params:
        try:
            poly = sp.Poly(expr, *params)
        except sp.PolynomialError:
            poly = None
        if poly is None or poly.total_degree() > 1 or not all(
                c.is_number for c in poly.coeffs()):
            raise ModelError(f"{what} must be linear in the parameters (got {expr}); use "
                             "problem = \"nonlinear\"")
    coeffs = np.array([float(expr.diff(p)) for p in params], dtype=np.float64)
    const = float(expr.subs(dict.fromkeys(params, 0)))
    return coeffs, const


def _linear_constraints(study: DesignStudy, params: tuple[sp.Symbol, ...]) -> LinearConstraints:
    names = [p.name for p in params]
    lower = [study.bounds.get(nm, (None, None))[0] for nm in names]
    upper = [study.bounds.get(nm, (None, None))[1] for nm in names]
    rows, rhs = [], []
    for i, g in enumerate(study.constraints):
        a, c = _linear(g, params, f"design.constraints[{i}]")
        rows.append(a)
        rhs.append(-c)
    A = np.array(rows) if rows else None
    b = np.array(rhs) if rows else None
    return LinearConstraints(A, b, lower, upper)


def run_design_study(study: DesignStudy) -> DesignResult:
    """Solve the study's design problem (re-verified by the core, exact counterpart attached)."""
    from . import convex, nonlinear

    psys = study.system
    params = psys.params
    if study.problem == "max_asymmetry":
        return convex.max_asymmetry(psys.at([]), method=study.method, exact=study.exact)
    if study.problem == "nonlinear":
        names = [p.name for p in params]
        lb = [study.bounds.get(nm, (-np.inf, np.inf))[0] for nm in names]
        ub = [study.bounds.get(nm, (-np.inf, np.inf))[1] for nm in names]
        return nonlinear.design_nonlinear(psys, study.objective, lb, ub, method=study.method,
                                          constraints=list(study.constraints) or None,
                                          n_starts=study.n_starts, seed=study.seed,
                                          exact=study.exact)
    c, const = _linear(study.objective, params, "design.objective")
    if not np.any(c):
        raise ModelError(f"design.objective {study.objective} does not depend on the parameters")
    cons = _linear_constraints(study, params)
    if study.problem == "max_parameter":
        family = AffineFamily.from_parametric(psys)
        res = convex.max_parameter(family, c, cons, method=study.method, exact=study.exact)
        return _shift_objective(res, const)
    # min_damping: Kd affine in the parameters, M and Kp constant
    dep = sorted(str(s) for s in psys.M.free_symbols | psys.Kp.free_symbols)
    if dep:
        raise ModelError(f"min_damping needs constant M and Kp (they depend on {', '.join(dep)})")
    Kd0, D = affine_parts(psys.Kd, params, "Kd")
    M = np.array(psys.M.evalf(), dtype=np.float64)
    Kp = np.array(psys.Kp.evalf(), dtype=np.float64)
    res = convex.min_damping(M, Kp, Kd0, D, c, cons, method=study.method, exact=study.exact,
                             names=[p.name for p in params])
    return _shift_objective(res, const)


def _shift_objective(res: DesignResult, const: float) -> DesignResult:
    """Add the objective's constant term (the solvers optimize ``c^T x`` only)."""
    if const == 0.0:
        return res
    exact = res.exact
    if exact is not None and exact.x is not None:
        exact = dataclasses.replace(exact, objective=exact.objective + const)
    return dataclasses.replace(res, objective=res.objective + const,
                               certified_objective=res.certified_objective + const, exact=exact)
