"""Design studies: a TOML/JSON file naming a design problem (``asymdesign design``).

The file declares parameters and matrices like a derivation study
(:mod:`asymdesign.symbolic.study`) and a ``[design]`` table, read by
:func:`asymdesign.files.parse_design_section`::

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

The linear objective and constraints of ``max_parameter`` and ``min_damping`` are compiled when
the study is built (:func:`design_study`, at load time): a nonlinear or constant objective is an
error of the file, before anything runs.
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
from ..files import (
    SHARED_SECTIONS,
    DesignSection,
    Located,
    load_file,
    parse_design_section,
    parse_header,
    table,
)
from ..symbolic.parametric import ParametricSystem
from ..symbolic.study import parametric_system
from .family import AffineFamily, LinearConstraints, affine_parts
from .result import DesignResult

__all__ = ["PROBLEMS", "DesignStudy", "LinearProgram", "design_study", "load_design_study",
           "run_design_study"]

PROBLEMS = ("max_parameter", "max_asymmetry", "min_damping", "nonlinear")
_LINEAR = ("max_parameter", "min_damping")


@dataclass(frozen=True)
class LinearProgram:
    """A compiled linear objective ``c^T x + const`` and linear constraints (and bounds);
    ``source`` is what it was compiled from (:func:`_source`)."""

    c: np.ndarray
    const: float
    constraints: LinearConstraints
    source: tuple[Any, ...] = ()


@dataclass(frozen=True)
class DesignStudy:
    """A parsed design study (``program``: the compiled linear objective, when linear)."""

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
    program: LinearProgram | None = field(default=None, repr=False, compare=False)


def load_design_study(path: str | os.PathLike[str]) -> DesignStudy:
    """Parse a design study file (schema in the module docstring); ModelError naming the key."""
    return load_file(path, _build)


def design_study(system: ParametricSystem, section: DesignSection, *, name: str | None = None,
                 description: str | None = None, where: str = "design") -> DesignStudy:
    """A :class:`DesignStudy` of ``system`` from a parsed ``[design]`` section.

    The objective and constraints of the linear problems are compiled here.

    Parameters
    ----------
    system : ParametricSystem
        Its parameters are the design variables.
    section : asymdesign.files.DesignSection
    name, description : str, optional
    where : str
        Key path of the section, for messages (``design`` or ``analysis[2]``).

    Raises
    ------
    ModelError
        A nonlinear objective or constraint of a linear problem, or an objective that does not
        depend on the parameters.
    """
    study = DesignStudy(name, description, system, section.problem, section.method,
                        section.objective, dict(section.bounds), section.constraints,
                        section.exact, section.n_starts, section.seed)
    if study.problem in _LINEAR:
        study = dataclasses.replace(study, program=_compile(study, where))
    return study


def _build(loc: Located, data: dict[str, Any]) -> DesignStudy:
    header = parse_header(loc, data, SHARED_SECTIONS, allow_no_parameters=True)
    section = parse_design_section(loc, table(loc, data, "design", True), header.symbols,
                                   problems=PROBLEMS, methods=METHODS)
    return design_study(parametric_system(header, loc), section, name=header.name,
                        description=header.description)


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


def _linear_constraints(study: DesignStudy, params: tuple[sp.Symbol, ...],
                        where: str = "design") -> LinearConstraints:
    names = [p.name for p in params]
    lower = [study.bounds.get(nm, (None, None))[0] for nm in names]
    upper = [study.bounds.get(nm, (None, None))[1] for nm in names]
    rows, rhs = [], []
    for i, g in enumerate(study.constraints):
        a, c = _linear(g, params, f"{where}.constraints[{i}]")
        rows.append(a)
        rhs.append(-c)
    A = np.array(rows) if rows else None
    b = np.array(rhs) if rows else None
    return LinearConstraints(A, b, lower, upper)


def _compile(study: DesignStudy, where: str = "design") -> LinearProgram:
    """The linear objective and constraints of a linear problem (ModelError otherwise)."""
    params = study.system.params
    c, const = _linear(study.objective, params, f"{where}.objective")
    if not np.any(c):
        raise ModelError(f"{where}.objective {study.objective} does not depend on the "
                         "parameters")
    return LinearProgram(c, const, _linear_constraints(study, params, where), _source(study))


def _source(study: DesignStudy) -> tuple[Any, ...]:
    """The parts of a study its linear program is compiled from."""
    return (study.objective, study.constraints, tuple(sorted(study.bounds.items())),
            tuple(study.system.params))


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
    program = study.program
    if program is None or program.source != _source(study):  # built directly, or replaced
        program = _compile(study)
    c, const, cons = program.c, program.const, program.constraints
    if study.problem == "max_parameter":
        dep = sorted(str(s) for s in psys.M.free_symbols | psys.Kd.free_symbols)
        if dep:  # from_parametric accepts an affine Kd; the convexity theorem does not
            raise ModelError(f"M or Kd depend on the parameters ({', '.join(dep)}): the "
                             "convexity theorem needs fixed M and Kd")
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
