"""Convex stability design with cvxpy and Clarabel (DESIGN.md section 5).

Convexity theorem. Fix ``M = L L^T`` and ``Kd = R R^T`` and let ``Kp(x) = K0 + sum_i x_i K_i``.
With ``X~ = L^{-1} X L^{-T}`` and ``X^ = R^{-1} X R^{-T}`` the two certificates of DESIGN.md 2 are::

    Theorem 1 (Corollary 2.1):  sigma_max(Ka~(x)) <  beta * sqrt(lambda_min(Ks~(x)))
    damping-weighted (2.2):     sigma_max(Ka^(x)) <  sqrt(lambda_min(Ks~(x)))

with the constant ``beta = lambda_min(Kd~)``. ``Ks~(x)``, ``Ka~(x)``, ``Ka^(x)`` are affine in
``x``; ``sigma_max`` is convex, ``sqrt(lambda_min(.))`` concave (a nondecreasing concave function
of a concave one), so both are DCP constraints and the certified set of ``x`` is convex.

Problems
--------
:func:`max_parameter`
    ``max c^T x`` over the certified set and linear constraints (one conic program).
:func:`max_asymmetry`
    the largest ``t >= 0`` with ``Kp = Ks + t D`` certified; for ``D = Ka`` it is
    ``Certificate.admissible_scale``.
:func:`min_damping`
    ``min cost^T y`` with ``Kd(y) = Kd0 + sum_j y_j D_j`` through the LMI forms of DESIGN.md 5;
    with design directions in ``Kp`` too the problem is bilinear and is solved by a level search.

The solver's optimum lies on the criterion boundary, where the core certificate is (rightly)
inconclusive: every result is re-verified by :func:`asymdesign.certify` at a point backed off
toward a certified interior point (:func:`asymdesign.design.verify.back_off`), independent of the
solver's claim.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import cvxpy as cp
import numpy as np
from scipy.optimize import minimize_scalar

from ..criteria import InputError, certify, invariants
from ..errors import ModelError
from ..exact import spectral_abscissa
from ..system import System, congruence_solve
from .exact import exact_optimum, exact_optimum_nonlinear
from .family import AffineFamily, LinearConstraints, formation_error
from .finish import attach_exact, certified_toward, constrained
from .forms import design_form, design_method
from .result import DesignResult, ExactOptimum

__all__ = [
    "EXACT_EPS",
    "LMI_MARGIN",
    "SOLVER_OPTIONS",
    "WhitenedFamily",
    "criterion_constraints",
    "linear_constraints",
    "max_asymmetry",
    "max_parameter",
    "min_damping",
    "whiten_family",
]

#: Clarabel options: tighter than the defaults (1e-8) so optima match closed forms to ~1e-9.
SOLVER_OPTIONS: dict[str, Any] = {
    "tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10, "max_iter": 400,
}
#: Relative strictness margin of the LMI designs: the optimum satisfies ``ratio <= 1/(1+m)``.
LMI_MARGIN = 1e-7
#: Relative margin of the reference design that the LMI optimum is backed off toward.
REF_MARGIN = 1e-3
#: Margins of the reference designs tried in turn when the certificate, charged with the
#: rounding of forming ``Kd0 + sum_j y_j D_j`` (and ``Kp(x)``), needs more than ``REF_MARGIN``.
REF_MARGINS = (REF_MARGIN, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 3.0, 10.0)
#: Floor ``Kd~(y) >= PD_FLOOR * d * I`` keeping the damping strictly positive definite
#: (``d`` the damping scale of :class:`_DampingProblem`).
PD_FLOOR = 1e-9
#: A maximal relative criterion margin below ``EMPTY_TOL`` means "certified nowhere".
EMPTY_TOL = 1e-9
#: Default exact-stability threshold (spectral abscissa ``<= -eps``) of the exact counterpart.
EXACT_EPS = 1e-9
#: Cap of the level search when ``alpha(x)`` is unbounded, relative to the Ks~ coefficients.
LEVEL_CAP = 1e3
#: Geometric grid of the level search (points), before the bounded scalar refinement.
LEVEL_GRID = 12
_SOLVER = "CLARABEL"


# ---------------------------------------------------------------------------------------------
# whitened affine expressions
# ---------------------------------------------------------------------------------------------
def _sym(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X + X.T)


def _skew(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X - X.T)


@dataclass(frozen=True)
class WhitenedFamily:
    """Constant, normalized coefficient matrices of the whitened affine family.

    With ``c^2 = lambda_min(Ks~(x_ref))`` at a certified reference point (else ``||Ks~(0)||_2``,
    or the largest ``||Ks~_i||`` when ``Ks~(0) = 0``) the stored matrices are
    ``ks = Ks~_i / c^2``, ``ka = Ka~_i / (beta c)``, ``ka_d = Ka^_i / c`` (``i = 0..k``), so that
    both certificates read
    ``sigma_max(ka(x)) < sqrt(lambda_min(ks(x)))`` (resp. ``ka_d``) with right-hand sides of
    order one: the margins below are relative to ``c`` (``beta c`` for Theorem 1). Normalizing by
    ``alpha(x_ref)`` matters: the solver's ``sqrt(u)`` amplifies an error ``delta`` in ``u`` to
    ``delta/(2 sqrt(u))``, so ``u`` should be of order one near the optimum.

    Attributes
    ----------
    ks : tuple of ndarray
        ``L^{-1} sym(K_i) L^{-T} / c^2``, exactly symmetric (``M = L L^T``).
    ka : tuple of ndarray
        ``L^{-1} skew(K_i) L^{-T} / (beta c)``, exactly skew.
    ka_d : tuple of ndarray
        ``R^{-1} skew(K_i) R^{-T} / c``, exactly skew (``Kd = R R^T``).
    beta : float
        ``lambda_min(Kd~)`` (constant: ``M`` and ``Kd`` are fixed).
    scale : float
        ``c``.
    """

    ks: tuple[np.ndarray, ...]
    ka: tuple[np.ndarray, ...]
    ka_d: tuple[np.ndarray, ...]
    beta: float
    scale: float

    @property
    def dim(self) -> int:
        return len(self.ks) - 1

    def skew_terms(self, method: str) -> tuple[np.ndarray, ...]:
        """The normalized skew coefficients of ``method``'s left-hand side."""
        return design_form(method).skew_terms(self)


def whiten_family(family: AffineFamily, x_ref: np.ndarray | None = None) -> WhitenedFamily:
    """Whiten and normalize every coefficient of ``family`` once (triangular solves only).

    ``Ks~_i = L^{-1} sym(K_i) L^{-T}`` and ``Ka~_i = L^{-1} skew(K_i) L^{-T}`` with ``M = L L^T``,
    ``Ka^_i = R^{-1} skew(K_i) R^{-T}`` with ``Kd = R R^T``; results are re-symmetrized
    (resp. re-skewed) so that cvxpy sees exactly symmetric ``lambda_min`` arguments, then
    normalized as described in :class:`WhitenedFamily` (Clarabel scales each semidefinite
    cone uniformly, so the blocks should be of order one).
    """
    base = family.at(np.zeros(family.dim))
    L, R = base.chol_M, base.chol_Kd
    mats = (family.K0, *family.K)
    ks = [_sym(congruence_solve(L, _sym(K))) for K in mats]
    ka = [_skew(congruence_solve(L, _skew(K))) for K in mats]
    ka_d = [_skew(congruence_solve(R, _skew(K))) for K in mats]
    beta = invariants(base).beta
    norms = [float(np.linalg.norm(S, 2)) for S in ks]
    c2 = norms[0] if norms[0] > 0 else max(norms)
    if x_ref is not None:
        alpha_ref = float(np.linalg.eigvalsh(ks[0] + np.tensordot(x_ref, ks[1:], axes=1))[0])
        c2 = alpha_ref if alpha_ref > 0 else c2
    c = math.sqrt(c2) if c2 > 0 else 1.0
    return WhitenedFamily(tuple(S / c**2 for S in ks), tuple(A / (beta * c) for A in ka),
                          tuple(A / c for A in ka_d), beta, c)


def affine_matrix(mats: Sequence[np.ndarray], x: cp.Expression) -> cp.Expression:
    """The cvxpy expression ``mats[0] + sum_i x_i mats[i+1]`` (one sparse-friendly product)."""
    X0, dirs = mats[0], mats[1:]
    n = X0.shape[0]
    coef = np.column_stack([D.reshape(-1, order="F") for D in dirs])
    return X0 + cp.reshape(coef @ x, (n, n), order="F")


def criterion_constraints(family: AffineFamily | WhitenedFamily, x: cp.Expression, method: str,
                          margin: float | cp.Expression = 0.0) -> list[cp.Constraint]:
    """DCP form of a certificate for the affine family at the cvxpy variable ``x``.

    ``shapiro``: ``sigma_max(Ka~(x)) <= beta * sqrt(lambda_min(Ks~(x)))``;
    ``damping_weighted``: ``sigma_max(Ka^(x)) <= sqrt(lambda_min(Ks~(x)))``
    (DESIGN.md 2.1, 2.2 and 5), in the normalized form of :class:`WhitenedFamily` with the
    relative ``margin`` added to the left-hand side. ``margin = 0`` gives the closure of the
    certified set.
    """
    wf = family if isinstance(family, WhitenedFamily) else whiten_family(family)
    ks = affine_matrix(wf.ks, x)
    root = cp.sqrt(cp.lambda_min(0.5 * (ks + ks.T)))
    lhs = cp.sigma_max(affine_matrix(wf.skew_terms(design_method(method)), x))
    return [lhs + margin <= root]


def linear_constraints(constraints: LinearConstraints | None, x: cp.Expression,
                       slack: float | cp.Expression = 0.0) -> list[cp.Constraint]:
    """``A x + slack ||A_i|| <= b`` and ``lower + slack <= x <= upper - slack`` (finite bounds).

    ``slack > 0`` asks for a point strictly inside, by ``slack`` in each row's own scale.
    """
    if constraints is None:
        return []
    out: list[cp.Constraint] = []
    if constraints.A is not None:
        A, b = np.atleast_2d(constraints.A), np.atleast_1d(constraints.b)
        out.append(A @ x + slack * np.linalg.norm(A, axis=1) <= b)
    for bound, sign in ((constraints.lower, 1.0), (constraints.upper, -1.0)):
        if bound is None:
            continue
        bound = np.asarray(bound, dtype=np.float64)
        idx = np.flatnonzero(np.isfinite(bound))
        if idx.size:
            out.append(sign * (x[idx] - bound[idx]) >= slack)
    return out


# ---------------------------------------------------------------------------------------------
# solving and status mapping
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Solve:
    """One conic solve: mapped status, the solver's own status, wall time and iterations."""

    status: str
    solver_status: str
    time: float
    iterations: int | None
    message: str


_STATUS_MAP = {cp.OPTIMAL: "optimal", cp.OPTIMAL_INACCURATE: "optimal",
               cp.INFEASIBLE: "infeasible", cp.UNBOUNDED: "unbounded"}


def _is_solver_panic(exc: BaseException) -> bool:
    """Whether ``exc`` is a Rust panic raised through pyo3 (``pyo3_runtime.PanicException``).

    pyo3 derives ``PanicException`` from :class:`BaseException` (so that ``except Exception``
    does not swallow it) and creates the class at run time, so it cannot be imported: it is
    recognized by name and module anywhere in the exception's MRO. ``KeyboardInterrupt``,
    ``SystemExit`` and every other ``BaseException`` are not panics.
    """
    return any(cls.__name__ == "PanicException" and cls.__module__ == "pyo3_runtime"
               for cls in type(exc).__mro__)


def _solve(problem: cp.Problem) -> _Solve:
    """Solve with Clarabel; map cvxpy statuses onto :data:`asymdesign.design.STATUSES`.

    ``optimal``/``optimal_inaccurate`` -> ``"optimal"``, ``infeasible`` -> ``"infeasible"``,
    ``unbounded`` -> ``"unbounded"``; the ``*_inaccurate`` infeasibility/unboundedness claims,
    iteration limits and :class:`cvxpy.error.SolverError` -> ``"failed"``, and so is a Rust panic
    of Clarabel (``pyo3_runtime.PanicException``, e.g. ``"Eigval error"``; solver status
    ``"solver_panic"``). This is the only place where the designs call a conic solver.
    """
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():  # "inaccurate" is reported in solver_status instead
            warnings.filterwarnings("ignore", "Solution may be inaccurate", UserWarning)
            problem.solve(solver=_SOLVER, **SOLVER_OPTIONS)
    except cp.error.SolverError as exc:
        return _Solve("failed", "solver_error", time.perf_counter() - start, None,
                      f"Clarabel failed: {exc}")
    except BaseException as exc:  # a pyo3 panic is no Exception; everything else propagates
        if not _is_solver_panic(exc):
            raise
        return _Solve("failed", "solver_panic", time.perf_counter() - start, None,
                      f"Clarabel panicked: {exc}")
    elapsed = time.perf_counter() - start
    stats = problem.solver_stats
    iters = None if stats is None or stats.num_iters is None else int(stats.num_iters)
    status = _STATUS_MAP.get(problem.status, "failed")
    msg = "" if status != "failed" else f"solver status {problem.status!r}"
    return _Solve(status, str(problem.status), elapsed, iters, msg)


def _vector(name: str, value: Any, dim: int) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=np.float64))
    if arr.shape != (dim,) or not np.all(np.isfinite(arr)):
        raise ModelError(f"{name} must be {dim} finite number(s) (got shape {arr.shape})")
    return arr


def _failed(problem: str, method: str, solve: _Solve, names: Sequence[str],
            message: str = "", extra: dict[str, Any] | None = None) -> DesignResult:
    """A result without optimum (status infeasible, unbounded or failed): ``x = None``."""
    return DesignResult(problem, method, solve.status, None, math.nan, None, None, math.nan,
                        _SOLVER, solve.solver_status, solve.time, solve.iterations,
                        message=message or solve.message, names=tuple(names),
                        extra=extra or {})


def _strict_maker(make: Callable[[np.ndarray], System], constraints: LinearConstraints | None,
                  tol: float = 0.0) -> Callable[[np.ndarray], System]:
    """``make`` that refuses points violating the linear constraints (for :func:`back_off`)."""
    def feasible(z: np.ndarray) -> bool:
        return constraints is None or constraints.satisfied(z, tol=tol)

    return constrained(make, feasible, "the linear constraints")


def _normalized(constraints: LinearConstraints | None, dim: int) -> LinearConstraints | None:
    """Shapes checked against ``dim`` (``LinearConstraints`` normalizes its arrays itself)."""
    if constraints is not None:
        constraints.check(dim)
    return constraints


def _clip(constraints: LinearConstraints | None, x: np.ndarray) -> np.ndarray:
    """``x`` clipped into the bounds (the solver may overshoot them by its tolerance)."""
    x = np.asarray(x, dtype=np.float64)
    if constraints is None:
        return x
    lo = -np.inf if constraints.lower is None else np.asarray(constraints.lower, np.float64)
    hi = np.inf if constraints.upper is None else np.asarray(constraints.upper, np.float64)
    return np.clip(x, lo, hi)


def _verified(make: Callable[[np.ndarray], System], constraints: LinearConstraints | None,
              x_opt: np.ndarray, x_ref: np.ndarray | None, method: str,
              input_error: Callable[[np.ndarray], Any] | None = None):
    """:func:`back_off` inside the constraints: exactly, else to ``LinearConstraints`` tolerance.

    Returns ``(point, certificate, note)``; the second pass only matters for constraints
    without strict interior (equalities written as two inequalities).
    """
    for tol, note in ((0.0, ""), (1e-9, "certified point satisfies A x <= b to 1e-9 only")):
        found = certified_toward(_strict_maker(make, constraints, tol), x_opt, [x_ref], method,
                                 input_error)
        if found:
            _, cx, cert = found[0]
            return cx, cert, note
        if constraints is None:
            break
    return None, None, ""


# ---------------------------------------------------------------------------------------------
# max_parameter
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Reference:
    x: np.ndarray | None
    margin: float
    solve: _Solve
    message: str = ""


def _max_margin(wf: WhitenedFamily, cons: LinearConstraints | None, method: str) -> _Reference:
    """Chebyshev-like interior point: ``max t`` s.t. ``lhs(x) + t <= rhs(x)``, ``t <= cap``.

    ``t`` is relative (:class:`WhitenedFamily`); the cap ``t <= 1`` keeps the problem bounded
    when the margin grows without limit. A maximal margin below ``EMPTY_TOL`` means the strict
    criterion holds nowhere in the constraints (status ``"infeasible"``).
    """
    x, t = cp.Variable(wf.dim), cp.Variable()
    prob = cp.Problem(cp.Maximize(t), [*criterion_constraints(wf, x, method, t), t <= 1.0,
                                       *linear_constraints(cons, x)])
    solve = _solve(prob)
    if solve.status != "optimal":
        return _Reference(None, math.nan, solve, solve.message)
    margin = float(t.value)
    if margin <= EMPTY_TOL:
        empty = replace(solve, status="infeasible")
        return _Reference(None, margin, empty, f"the criterion holds nowhere strictly (largest "
                          f"margin {margin:.3g}): the certified set is empty")
    return _Reference(np.asarray(x.value, dtype=np.float64), margin, solve)


def _interior(wf: WhitenedFamily, cons: LinearConstraints | None, method: str,
              ref: _Reference) -> np.ndarray:
    """Move the max-margin point strictly inside the linear constraints.

    ``max s`` s.t. criterion margin ``>= margin/2`` and every linear row satisfied with slack
    ``s`` (``s <= 1 + ||x_ref||_inf``); returns the max-margin point when no positive slack
    exists (e.g. equality constraints).
    """
    if cons is None or (cons.A is None and cons.lower is None and cons.upper is None):
        return ref.x
    x, s = cp.Variable(wf.dim), cp.Variable()
    cap = 1.0 + float(np.max(np.abs(ref.x)))
    prob = cp.Problem(cp.Maximize(s), [*criterion_constraints(wf, x, method, 0.5 * ref.margin),
                                       *linear_constraints(cons, x, s), s <= cap])
    solve = _solve(prob)
    if solve.status == "optimal" and float(s.value) > 0:
        return np.asarray(x.value, dtype=np.float64)
    return ref.x


def _reference(family: AffineFamily, wf: WhitenedFamily, cons: LinearConstraints | None,
               method: str) -> _Reference:
    """A certified interior point: :func:`_max_margin`, then :func:`_interior`, then the core.

    When the core does not certify the max-margin point (the largest margin is at rounding
    level: ``sqrt(lambda_min)`` turns a solver error ``1e-16`` into a margin ``1e-8``), no point
    of the constraints is certifiable and the status is ``"infeasible"``.
    """
    ref = _max_margin(wf, cons, method)
    if ref.x is None:
        return ref
    x = _clip(cons, _interior(wf, cons, method, ref))
    cert = certify(family.at(x), method, input_error=family.input_error(x))
    if cert.certified and (cons is None or cons.satisfied(x)):
        return replace(ref, x=x)
    empty = replace(ref.solve, status="infeasible")
    return _Reference(None, ref.margin, empty, "the largest criterion margin is at rounding level"
                      f" ({ref.margin:.3g}) and its point is not certified ({cert.reason}): "
                      "the criterion certifies no point of the constraints")


def _check_reference(family: AffineFamily, x_ref: Any, cons: LinearConstraints | None,
                     method: str) -> np.ndarray:
    x_ref = _vector("x_ref", x_ref, family.dim)
    if cons is not None and not cons.satisfied(x_ref):
        raise ValueError("x_ref violates the linear constraints")
    cert = certify(family.at(x_ref), method, input_error=family.input_error(x_ref))
    if not cert.certified:
        raise ValueError(f"x_ref must be certified by {method} (with the rounding of forming "
                         f"Kp(x_ref) charged): {cert.reason}")
    return x_ref


def _exact_start(family: AffineFamily, certified_x: np.ndarray | None, x_ref: np.ndarray,
                 eps: float) -> np.ndarray:
    """Start of the exact search: the certified point when its spectral abscissa is ``<= -eps``.

    Where the criterion is exact (e.g. isotropic systems) the backed-off point is stable by a
    margin of rounding size only; the interior point ``x_ref`` is then used instead.
    """
    if certified_x is not None and spectral_abscissa(family.at(certified_x)) <= -eps:
        return certified_x
    return x_ref


def max_parameter(family: AffineFamily, objective: Sequence[float],
                  constraints: LinearConstraints | None = None, *,
                  method: str = "damping_weighted", x_ref: Sequence[float] | None = None,
                  exact: bool = True, eps: float = EXACT_EPS) -> DesignResult:
    """Maximize ``c^T x`` over the certified set of an affine family (one conic program).

    .. math::

        \\max_x\\; c^T x \\quad \\text{s.t.}\\quad
        \\sigma_{\\max}(K_a^\\wedge(x)) \\le \\sqrt{\\lambda_{\\min}(\\tilde K_s(x))}
        \\;(\\text{damping-weighted}),\\qquad A x \\le b,\\; l \\le x \\le u

    (Theorem 1: ``sigma_max(Ka~(x)) <= beta sqrt(lambda_min(Ks~(x)))``), DESIGN.md 5.

    Parameters
    ----------
    family : AffineFamily
        Fixed ``M``, ``Kd``; ``Kp(x) = K0 + sum_i x_i K_i``.
    objective : sequence of float
        ``c``, one entry per design variable.
    constraints : LinearConstraints, optional
    method : {"damping_weighted", "shapiro", "best"}
        ``"best"`` is ``"damping_weighted"`` (its certified set contains Theorem 1's).
    x_ref : sequence of float, optional
        A certified point inside the constraints to back off toward; by default the
        max-margin point (:func:`_max_margin`), moved strictly inside the linear constraints.
    exact : bool
        Also solve the problem under exact stability (``asymdesign.design.exact``), if present.
    eps : float
        Exact-stability threshold: spectral abscissa ``<= -eps``.

    Returns
    -------
    DesignResult
        ``x``: the solver's optimum (on the criterion boundary); ``certified_x``: a point backed
        off toward ``x_ref`` that the core certifies and that satisfies the constraints exactly.
        ``status`` ``"infeasible"`` when the strict criterion holds nowhere in the constraints,
        ``"unbounded"`` when ``c^T x`` is unbounded on the certified set.
    """
    method = design_method(method)
    c = _vector("objective", objective, family.dim)
    constraints = _normalized(constraints, family.dim)
    if x_ref is None:
        ref = _reference(family, whiten_family(family), constraints, method)
        if ref.x is None:
            return _failed("max_parameter", method, ref.solve, family.names, ref.message)
        extra = {"max_margin": ref.margin, "reference_solve_time": ref.solve.time}
        x_ref = ref.x
    else:
        x_ref, extra = _check_reference(family, x_ref, constraints, method), {}
    extra["x_ref"] = x_ref.tolist()
    result = _maximize(family, c, constraints, method, x_ref, extra)
    if not exact:
        return result
    cons = constraints if constraints is not None else LinearConstraints()

    def search() -> ExactOptimum:
        start = _exact_start(family, result.certified_x, x_ref, eps)
        return exact_optimum(family, c, cons, start=start, eps=eps)

    return attach_exact(result, search)


def _maximize(family: AffineFamily, c: np.ndarray, constraints: LinearConstraints | None,
              method: str, x_ref: np.ndarray, extra: dict[str, Any]) -> DesignResult:
    """The conic program of :func:`max_parameter` (normalized at ``x_ref``) and its back-off."""
    wf = whiten_family(family, x_ref)
    x = cp.Variable(family.dim)
    prob = cp.Problem(cp.Maximize(c @ x), [*criterion_constraints(wf, x, method),
                                            *linear_constraints(constraints, x)])
    solve = _solve(prob)
    if solve.status != "optimal":
        return _failed("max_parameter", method, solve, family.names, extra=extra)
    x_opt = _clip(constraints, x.value)
    cx, cert, message = _verified(family.at, constraints, x_opt, x_ref, method,
                                  family.input_error)
    message = message if cx is not None else "no certified point found between x and x_ref"
    return DesignResult(
        "max_parameter", method, "optimal", x_opt, float(c @ x_opt), cx, cert,
        math.nan if cx is None else float(c @ cx), _SOLVER, solve.solver_status, solve.time,
        solve.iterations, message=message, names=tuple(family.names), extra=extra)


# ---------------------------------------------------------------------------------------------
# max_asymmetry
# ---------------------------------------------------------------------------------------------
def max_asymmetry(system: System, direction: Any = None, *, method: str = "damping_weighted",
                  exact: bool = True, eps: float = EXACT_EPS) -> DesignResult:
    """Largest ``t >= 0`` such that ``Kp(t) = Ks + t D`` is certified.

    For ``D = Ka`` (the default) both criteria scale as ``ratio(t) = t ratio(1)``, so the optimum
    is ``Certificate.admissible_scale = 1/ratio`` (DESIGN.md 2.3); ``D`` may be any matrix (a
    symmetric part changes ``alpha`` too, the family stays affine). ``Ka = 0`` or ``D = 0``:
    status ``"unbounded"``; ``Ks`` not positive definite on ``t >= 0``: ``"infeasible"``.
    ``exact=True`` also computes the exact-stability counterpart (``asymdesign.design.exact``).
    """
    system = system.dense()
    D = np.asarray(system.Ka if direction is None else direction, dtype=np.float64)
    family = AffineFamily(system.M, system.Kd, system.Ks, [D], names=["t"])
    res = max_parameter(family, [1.0], LinearConstraints.box([0.0], None), method=method,
                        exact=exact, eps=eps)
    if res.status == "infeasible" and not res.message and not certify(system.replace(
            Kp=system.Ks), method).applicable:
        res = replace(res, message="Ks is not positive definite: the criterion does not apply "
                      "at any scale of the asymmetry")
    return replace(res, problem="max_asymmetry")


# ---------------------------------------------------------------------------------------------
# min_damping
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _DampingProblem:
    """Data of ``min cost^T y`` with ``Kd(y) = Kd0 + sum_j y_j D_j`` and ``Kp(x)``.

    ``raw_kd = (Kd0, D_1, ...)`` and ``kp = (Kp, K_1, ...)`` as given. The SDP data are whitened
    by ``M = L L^T`` and normalized so that the semidefinite blocks are of order one:
    ``kd = Kd~_j / d``, ``ks = Ks~_i / c2``, ``ka = Ka~_i / (sqrt(c2) d)`` with the stiffness scale
    ``c2`` (``alpha`` of ``Kp`` when positive) and the damping scale ``d`` (``gamma/sqrt(alpha)``,
    the damping level Theorem 1 needs, when positive). Every LMI of :func:`_level_problem` is
    invariant under this scaling, with the level ``a`` read as ``a/c2``.
    """

    M: np.ndarray
    raw_kd: tuple[np.ndarray, ...]
    kp: tuple[np.ndarray, ...]
    kd: tuple[np.ndarray, ...]
    ks: tuple[np.ndarray, ...]
    ka: tuple[np.ndarray, ...]
    cost: np.ndarray
    constraints: LinearConstraints | None
    method: str
    c2: float
    dscale: float
    alpha: float

    @property
    def m(self) -> int:
        return len(self.kd) - 1

    @property
    def k(self) -> int:
        return len(self.ks) - 1

    def system(self, z: np.ndarray) -> System:
        """The numeric system at ``z = (y, x)``."""
        return System(self.M, _combine(self.raw_kd, z[: self.m]), _combine(self.kp, z[self.m:]))

    def input_error(self, z: np.ndarray) -> InputError:
        """Rounding bound of the matrices :meth:`system` forms at ``z = (y, x)``.

        ``Kd(y) = Kd0 + sum_j y_j D_j`` and ``Kp(x) = Kp + sum_i x_i K_i`` both cancel when the
        offsets are large (:func:`asymdesign.design.family.formation_error`); ``Kd(y)`` is
        exactly symmetric (so are ``Kd0`` and ``D_j``), its error too. Without stiffness
        directions ``Kp`` is the given matrix and no ``Ks``/``Ka`` error is charged.
        """
        z = np.asarray(z, dtype=np.float64)
        e_d = formation_error(self.raw_kd[0], self.raw_kd[1:], z[: self.m])
        e_k = formation_error(self.kp[0], self.kp[1:], z[self.m:])
        return InputError(Ks=e_k, Kd=e_d, Ka=e_k)


def _combine(mats: Sequence[np.ndarray], coef: np.ndarray) -> np.ndarray:
    """``mats[0] + sum_i coef_i mats[i+1]``."""
    out = np.array(mats[0], dtype=np.float64)
    for c, X in zip(coef, mats[1:], strict=True):
        out = out + c * X
    return out


def _sym_input(name: str, X: Any, n: int) -> np.ndarray:
    A = np.asarray(X, dtype=np.float64)
    if A.shape != (n, n) or not np.all(np.isfinite(A)):
        raise ModelError(f"{name} must be a finite {n}x{n} matrix (got shape {A.shape})")
    if np.max(np.abs(A - A.T), initial=0.0) > 1e-10 * np.max(np.abs(A), initial=0.0):
        raise ModelError(f"{name} must be symmetric (damping directions are symmetric)")
    return _sym(A)


def _damping_problem(M: Any, Kp: Any, Kd0: Any, D: Sequence[Any], cost: Any,
                     constraints: LinearConstraints | None, method: str,
                     Kp_directions: Sequence[Any] | None) -> _DampingProblem:
    """Validate the inputs of :func:`min_damping`; whiten and normalize the SDP data."""
    base = System(M, M, Kp)  # validates M (SPD) and Kp; alpha and gamma need no damping
    n, L = base.n, base.chol_M
    if len(D) == 0:
        raise ModelError("min_damping needs at least one damping direction D_j")
    raw_kd = (_sym_input("Kd0", Kd0, n), *(_sym_input(f"D[{j}]", Dj, n)
                                           for j, Dj in enumerate(D)))
    kps = (np.asarray(base.Kp), *(np.asarray(K, dtype=np.float64)
                                  for K in (Kp_directions or ())))
    for i, K in enumerate(kps[1:]):
        if K.shape != (n, n) or not np.all(np.isfinite(K)):
            raise ModelError(f"Kp_directions[{i}] must be a finite {n}x{n} matrix")
    kd = [_sym(congruence_solve(L, X)) for X in raw_kd]
    ks = [_sym(congruence_solve(L, _sym(K))) for K in kps]
    ka = [_skew(congruence_solve(L, _skew(K))) for K in kps]
    c = _vector("cost", cost, len(D))
    constraints = _normalized(constraints, len(D) + len(kps) - 1)
    inv = invariants(base)
    c2 = inv.alpha if inv.alpha > 0 else _first_positive(np.linalg.norm(S, 2) for S in ks)
    d = (inv.gamma / math.sqrt(inv.alpha) if inv.alpha > 0 and inv.gamma > 0
         else _first_positive(np.linalg.norm(X, 2) for X in kd))
    return _DampingProblem(np.asarray(base.M), raw_kd, kps, tuple(X / d for X in kd),
                           tuple(S / c2 for S in ks), tuple(A / (math.sqrt(c2) * d) for A in ka),
                           c, constraints, method, c2, d, inv.alpha)


def _first_positive(values: Any) -> float:
    """The first positive value (norms of the constant term first), else 1."""
    return next((float(v) for v in values if v > 0), 1.0)


def _level_problem(dp: _DampingProblem, margin: float):
    """The fixed-level SDP in ``(y, x)`` with the level ``a`` as a cvxpy Parameter.

    Whitened LMIs (congruence by ``L^{-1}``, ``M~ = I``), ``s = sqrt(a)/(1 + margin)``, in the
    normalized data of :class:`_DampingProblem`::

        Ks~(x) - a I >= 0                               (alpha(x) >= a; no x: a = alpha)
        Kd~(y) - PD_FLOOR d I >= 0                      (Kd(y) positive definite)
        shapiro:   Kd~(y) - b I >= 0,  sigma_max(Ka~(x)) <= s b      (gamma <= beta sqrt(a)/(1+m))
        damping:   [[s Kd~(y), Ka~(x)], [Ka~(x)^T, s Kd~(y)]] >= 0   (gamma_d <= s)

    Returns ``(problem, a, s, y, x)``.
    """
    a, s = cp.Parameter(nonneg=True), cp.Parameter(nonneg=True)
    y = cp.Variable(dp.m)
    x = cp.Variable(dp.k) if dp.k else None
    kd = affine_matrix(dp.kd, y)
    kd = 0.5 * (kd + kd.T)
    eye = np.eye(dp.kd[0].shape[0])
    cons = [kd - PD_FLOOR * eye >> 0]
    if x is not None:
        ks = affine_matrix(dp.ks, x)
        cons.append(0.5 * (ks + ks.T) - a * eye >> 0)
        ka = affine_matrix(dp.ka, x)
    else:
        ka = cp.Constant(dp.ka[0])
    cons += design_form(dp.method).level_constraints(kd, ka, s, eye)
    z = y if x is None else cp.hstack([y, x])
    cons += linear_constraints(dp.constraints, z)
    prob = cp.Problem(cp.Minimize(dp.cost @ y), cons)
    return prob, a, s, y, x


class _LevelSolver:
    """Solves the fixed-level SDP for given ``a`` (compiled once, ``a`` a cvxpy Parameter).

    ``history`` holds ``(a, cost, status)`` of every solve (cost ``inf`` unless optimal) and
    ``best`` the ``(a, solve, z, cost)`` of the cheapest optimal one.
    """

    def __init__(self, dp: _DampingProblem, margin: float) -> None:
        self.dp, self.margin = dp, margin
        self.prob, self.a, self.s, self.y, self.x = _level_problem(dp, margin)
        self.history: list[tuple[float, float, str]] = []
        self.best: tuple[float, _Solve, np.ndarray, float] | None = None
        self.last: _Solve | None = None

    def solve(self, level: float) -> tuple[_Solve, np.ndarray | None, float]:
        """Optimal ``(solve, z, cost)`` at the level ``a = level`` (unnormalized)."""
        self.a.value = level / self.dp.c2
        self.s.value = math.sqrt(level / self.dp.c2) / (1.0 + self.margin)
        res = self.last = _solve(self.prob)
        if res.status != "optimal":
            self.history.append((level, math.inf, res.status))
            return res, None, math.inf
        parts = [self.y.value] + ([] if self.x is None else [self.x.value])
        z = np.concatenate([np.atleast_1d(p) for p in parts]).astype(np.float64)
        cost = float(self.dp.cost @ z[: self.dp.m])
        self.history.append((level, cost, res.status))
        if self.best is None or cost < self.best[3]:
            self.best = (level, res, z, cost)
        return res, z, cost

    @property
    def unbounded(self) -> bool:
        """Some level is unbounded: its LMI set lies in the certified set, so the design is."""
        return any(h[2] == "unbounded" for h in self.history)


def _max_level(dp: _DampingProblem) -> tuple[float, str, _Solve]:
    """``a_max = max alpha(x)`` over the linear constraints (``max a`` s.t. ``Ks~(x) >= a I``).

    Unbounded (``Ks`` grows without limit): capped at ``LEVEL_CAP`` times the largest
    ``||Ks~ coefficient||``, reported in the message. Returns the unnormalized level (``nan``
    when there is none), a note and the solve.
    """
    x, a = cp.Variable(dp.k), cp.Variable()
    y = cp.Variable(dp.m)
    ks = affine_matrix(dp.ks, x)
    cap = LEVEL_CAP * max(max(float(np.linalg.norm(S, 2)) for S in dp.ks), 1e-300)
    cons = [0.5 * (ks + ks.T) - a * np.eye(ks.shape[0]) >> 0, a <= cap,
            *linear_constraints(dp.constraints, cp.hstack([y, x]))]
    res = _solve(cp.Problem(cp.Maximize(a), cons))
    if res.status not in ("optimal", "infeasible"):
        return math.nan, f"the largest level alpha(x) was not found: {res.message}", res
    if res.status == "infeasible" or a.value <= 0:
        empty = replace(res, status="infeasible")
        return math.nan, "Ks(x) is positive definite nowhere in the constraints", empty
    level = float(a.value) * dp.c2
    capped = float(a.value) >= cap * (1 - 1e-6)
    return level, f"alpha(x) is unbounded; level capped at {level:.3g}" if capped else "", res


def _level_search(solver: _LevelSolver, a_max: float, grid: int) -> None:
    """Minimize ``f(a)`` = optimal cost at level ``a`` over ``(0, a_max]``.

    A geometric grid ``a_max * 10^(-6 .. 0)`` locates the best level; a bounded Brent/golden
    search (``scipy.optimize.minimize_scalar(method="bounded")``) in ``log a`` refines it
    between the grid neighbours. This is a quasi-convex (unimodal) level search: it finds the
    global optimum when ``f`` is unimodal, and otherwise still returns a certified design whose
    cost is an upper bound. Infeasible levels count as ``+inf`` (a finite penalty for Brent).
    The cheapest design seen is kept in ``solver.best``.
    """
    levels = a_max * np.logspace(-6.0, 0.0, grid)
    costs = [solver.solve(float(lv))[2] for lv in levels]
    best = int(np.argmin(costs))
    if not math.isfinite(costs[best]):
        return
    penalty = costs[best] + abs(costs[best]) + 1.0
    lo, hi = levels[max(best - 1, 0)], levels[min(best + 1, grid - 1)]

    def f(log_a: float) -> float:
        cost = solver.solve(math.exp(log_a))[2]
        return cost if math.isfinite(cost) else penalty

    minimize_scalar(f, bounds=(math.log(lo), math.log(hi)), method="bounded",
                    options={"xatol": 1e-7})


def min_damping(M: Any, Kp: Any, Kd0: Any, D: Sequence[Any], cost: Sequence[float],
                constraints: LinearConstraints | None = None, *,
                method: str = "damping_weighted", Kp_directions: Sequence[Any] | None = None,
                margin: float = LMI_MARGIN, level_grid: int = LEVEL_GRID,
                exact: bool = True, eps: float = EXACT_EPS,
                names: Sequence[str] | None = None) -> DesignResult:
    """Cheapest certified damping ``Kd(y) = Kd0 + sum_j y_j D_j`` (LMI forms of DESIGN.md 5).

    Fixed ``Kp``: ``alpha`` and ``gamma`` are constants and, with the relative margin ``m``,

    * Theorem 1: ``Kd(y) - (1+m) gamma/sqrt(alpha) M >= 0``
      (``beta(y) >= (1+m) gamma/sqrt(alpha)``),
    * damping-weighted: ``[[sqrt(alpha)/(1+m) Kd(y), Ka], [Ka^T, sqrt(alpha)/(1+m) Kd(y)]] >= 0``
      (``rho(Kd(y)^{-1} Ka) <= sqrt(alpha)/(1+m)``, Schur complement),

    one SDP, linear in ``y``, plus ``Kd(y) >= PD_FLOOR * d * M`` for strict definiteness.
    With ``Kp(x) = Kp + sum_i x_i K_i`` (``Kp_directions``) the conditions are bilinear; for a
    fixed level ``a`` (``Ks(x) - a M >= 0``, ``sqrt(alpha)`` replaced by ``sqrt(a)``) they are an
    SDP in ``(y, x)``, and ``a`` is found by a one-dimensional quasi-convex level search
    (:func:`_level_search`). The margin ``m`` (default ``LMI_MARGIN = 1e-7``) makes the optimum
    strictly certified: ``ratio <= 1/(1+m)`` up to the solver's accuracy (~1e-10).

    Parameters
    ----------
    M, Kp : array_like
        Mass (SPD) and stiffness at ``x = 0``.
    Kd0, D : array_like, sequence of array_like
        Damping offset and symmetric damping directions.
    cost : sequence of float
        ``cost^T y`` is minimized.
    constraints : LinearConstraints, optional
        On the stacked vector ``z = (y, x)``.
    method : {"damping_weighted", "shapiro", "best"}
    Kp_directions : sequence of array_like, optional
        Stiffness design directions ``K_i``.
    margin : float
        Relative strictness margin ``m``.
    level_grid : int
        Points of the level grid.
    exact : bool
        Also minimize the cost under exact stability (spectral abscissa ``<= -eps``), by the
        derivative-free search of :func:`asymdesign.design.exact.exact_optimum_nonlinear` from
        the certified point; ``exact.objective`` is then that cost, and ``exact_ratio`` the
        criterion cost over the exact cost (``>= 1``: the criterion asks for more damping).
    names : sequence of str, optional
        Names of the stacked variables (default ``y0.., x0..``).

    Returns
    -------
    DesignResult
        ``x`` is ``z = (y, x)`` (names ``y0.., x0..``); ``extra["level"]`` is the level ``a``
        (``alpha`` for fixed ``Kp``), ``extra["level_search"]`` the ``(a, cost)`` pairs tried.
        ``certified_x`` is certified by :func:`asymdesign.certify` with the rounding of forming
        ``Kd(y)`` and ``Kp(x)`` charged (:meth:`_DampingProblem.input_error`), backed off toward
        the design at the same level with margin ``REF_MARGIN`` when needed (larger margins,
        :data:`REF_MARGINS`, when that rounding needs them).
    """
    method = design_method(method)
    dp = _damping_problem(M, Kp, Kd0, D, cost, constraints, method, Kp_directions)
    default = (*(f"y{j}" for j in range(dp.m)), *(f"x{i}" for i in range(dp.k)))
    names = tuple(names) if names is not None else default
    if len(names) != len(default):
        raise ModelError(f"{len(names)} name(s) for {len(default)} design variable(s)")
    solver = _LevelSolver(dp, margin)
    note = _run_levels(dp, solver, level_grid)
    extra: dict[str, Any] = {"margin": margin,
                             "level_search": [[a, f] for a, f, _ in solver.history]}
    if solver.best is None:
        status = "unbounded" if solver.unbounded else "infeasible"
        last = solver.last or _Solve(status, "not solved", 0.0, None, "")
        if last.status == "failed" and not solver.unbounded:
            status = "failed"
        return _failed("min_damping", method, replace(last, status=status), names,
                       note or last.message, extra)
    level, res, z, value = solver.best
    extra["level"] = level
    cz, cert = _certify_damping(dp, z, level)
    msg = "; ".join(m for m in (note, "" if cz is not None else
                                "no certified point found near the optimum") if m)
    result = DesignResult("min_damping", method, "optimal", z, value, cz, cert,
                          math.nan if cz is None else float(dp.cost @ cz[: dp.m]), _SOLVER,
                          res.solver_status, res.time, res.iterations, message=msg,
                          names=names, extra=extra)
    if not exact or cz is None:
        return result
    return attach_exact(result, lambda: _exact_damping(dp, cz, eps))


def _exact_damping(dp: _DampingProblem, start: np.ndarray, eps: float) -> ExactOptimum:
    """The cheapest exactly stable damping, searched from the certified design ``start``."""
    dim = start.shape[0]
    cons = dp.constraints
    lb = np.full(dim, -np.inf) if cons is None or cons.lower is None else cons.lower
    ub = np.full(dim, np.inf) if cons is None or cons.upper is None else cons.upper
    g = None
    if cons is not None and cons.A is not None:
        def g(z):
            return cons.A @ z - cons.b
    m = dp.m

    def neg_cost(z: np.ndarray) -> float:
        return -float(dp.cost @ z[:m])

    ex = exact_optimum_nonlinear(dp.system, neg_cost, lb, ub, start=start, constraints=g,
                                 eps=eps)
    return replace(ex, objective=-ex.objective)


def _run_levels(dp: _DampingProblem, solver: _LevelSolver, grid: int) -> str:
    """Solve at ``a = alpha`` for fixed ``Kp``; else search ``a`` in ``(0, max alpha(x)]``.

    Returns a note for the result's message (why nothing was solved, or a capped level).
    """
    if dp.k == 0:
        if dp.alpha <= 0:
            return (f"Ks is not positive definite (alpha = {dp.alpha:.3g}): no damping "
                    "certifies this stiffness")
        solver.solve(dp.alpha)
        return ""
    a_max, note, res = _max_level(dp)
    if not math.isfinite(a_max):
        solver.last = res
        return note
    _level_search(solver, a_max, grid)
    if solver.best is None and not solver.unbounded and not note:
        note = "the level problem is infeasible at every level"
    return note


def _certify_damping(dp: _DampingProblem, z: np.ndarray, level: float):
    """Core certificate at ``z``; else back off toward the ``REF_MARGIN`` design at ``level``.

    Every certificate is charged with the rounding of forming ``Kd(y)`` and ``Kp(x)``
    (:meth:`_DampingProblem.input_error`): the certified matrices are the ones a user builds
    from the returned ``z``. At a fixed level the LMI set is convex and inside the certified set,
    so the segment between the two designs stays certified (up to rounding). When that rounding
    is large (a large offset cancelled by a large multiple of a direction), reference designs
    with the larger margins of :data:`REF_MARGINS` are tried in turn.
    """
    z = _clip(dp.constraints, z)
    cz, cert, _ = _verified(dp.system, dp.constraints, z, None, dp.method, dp.input_error)
    if cz is not None:
        return cz, cert
    for margin in REF_MARGINS:
        ref = _LevelSolver(dp, margin).solve(level)[1]
        if ref is None:  # a larger margin only shrinks the LMI set
            break
        cz, cert, _ = _verified(dp.system, dp.constraints, z, _clip(dp.constraints, ref),
                                dp.method, dp.input_error)
        if cz is not None:
            return cz, cert
    return None, None
