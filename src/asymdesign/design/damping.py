"""Cheapest certified damping by LMIs and a level search (cvxpy + Clarabel;
docs/theory.md, "Design by optimization").

:func:`min_damping` (re-exported by :mod:`asymdesign.design.convex`): ``min cost^T y`` with
``Kd(y) = Kd0 + sum_j y_j D_j`` through the LMI forms of the criteria
(:mod:`asymdesign.design.forms`); with design directions in ``Kp`` too the problem is bilinear
and is solved by a quasi-convex search over the stiffness level.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import cvxpy as cp
import numpy as np
from scipy.optimize import minimize_scalar

from ..criteria import InputUncertainty, invariants
from ..errors import ModelError
from ..system import System, congruence_solve
from .conic import (
    EXACT_EPS,
    SOLVER,
    ConicSolve,
    affine_matrix,
    checked_constraints,
    checked_vector,
    clip_to_bounds,
    failed_result,
    linear_constraints,
    skew,
    solve_conic,
    sym,
    verified_point,
)
from .exact import METHOD_LOWER_BOUND, exact_optimum_nonlinear
from .exact_problem import ExactProblem, stability_margin
from .family import LinearConstraints, formation_error
from .finish import attach_exact
from .forms import design_form, design_method
from .result import DesignResult, ExactOptimum

__all__ = ["LEVEL_CAP", "LEVEL_GRID", "LMI_MARGIN", "NOT_ATTAINED_RTOL", "PD_FLOOR",
           "REF_MARGIN", "REF_MARGINS", "SEGMENT_STEPS", "DampingProblem", "damping_problem",
           "min_damping"]

#: Relative strictness margin of the LMI designs: the optimum satisfies ``ratio <= 1/(1+m)``.
LMI_MARGIN = 1e-7
#: Relative margin of the reference design that the LMI optimum is backed off toward.
REF_MARGIN = 1e-3
#: Margins of the reference designs tried in turn when the certificate, charged with the
#: rounding of forming ``Kd0 + sum_j y_j D_j`` (and ``Kp(x)``), needs more than ``REF_MARGIN``.
REF_MARGINS = (REF_MARGIN, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 3.0, 10.0)
#: Floor ``Kd~(y) >= PD_FLOOR * d * I`` keeping the damping strictly positive definite
#: (``d`` the damping scale of :class:`DampingProblem`).
PD_FLOOR = 1e-9
#: Cap of the level search when ``alpha(x)`` is unbounded, relative to the Ks~ coefficients.
LEVEL_CAP = 1e3
#: Geometric grid of the level search (points), before the bounded scalar refinement.
LEVEL_GRID = 12
#: An exact cost within this fraction of the way from the constraints' own lower bound to the
#: certified cost counts as that bound: status ``"not_attained"`` (:func:`_exact_damping`).
NOT_ATTAINED_RTOL = 1e-6
#: Fractions of the segment from the constraints' cheapest point to the certified design at
#: which exact stability is tried before any search (:func:`_exact_damping`).
SEGMENT_STEPS = (1e-9, 1e-8, 1e-7, 1e-6)


@dataclass(frozen=True)
class DampingProblem:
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

    def input_error(self, z: np.ndarray) -> InputUncertainty:
        """Rounding bound of the matrices :meth:`system` forms at ``z = (y, x)``.

        ``Kd(y) = Kd0 + sum_j y_j D_j`` and ``Kp(x) = Kp + sum_i x_i K_i`` both cancel when the
        offsets are large (:func:`asymdesign.design.family.formation_error`); ``Kd(y)`` is
        exactly symmetric (so are ``Kd0`` and ``D_j``), its error too. Without stiffness
        directions ``Kp`` is the given matrix and no ``Ks``/``Ka`` error is charged.
        """
        z = np.asarray(z, dtype=np.float64)
        e_d = formation_error(self.raw_kd[0], self.raw_kd[1:], z[: self.m])
        e_k = formation_error(self.kp[0], self.kp[1:], z[self.m:])
        return InputUncertainty(Ks=e_k, Kd=e_d, Ka=e_k)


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
        raise ModelError(f"min_damping does not support gyroscopic damping yet: {name} has a "
                         "skew part (Kd0 and the damping directions D_j must be symmetric); "
                         "for a gyroscopic system decide a damping by asymdesign.proofs."
                         "certify_interval over an AffineFamily with damping directions D")
    return sym(A)


def damping_problem(M: Any, Kp: Any, Kd0: Any, D: Sequence[Any], cost: Any,
                     constraints: LinearConstraints | None, method: str,
                     Kp_directions: Sequence[Any] | None) -> DampingProblem:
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
    kd = [sym(congruence_solve(L, X)) for X in raw_kd]
    ks = [sym(congruence_solve(L, sym(K))) for K in kps]
    ka = [skew(congruence_solve(L, skew(K))) for K in kps]
    c = checked_vector("cost", cost, len(D))
    constraints = checked_constraints(constraints, len(D) + len(kps) - 1)
    inv = invariants(base)
    c2 = inv.alpha if inv.alpha > 0 else _first_positive(np.linalg.norm(S, 2) for S in ks)
    d = (inv.gamma / math.sqrt(inv.alpha) if inv.alpha > 0 and inv.gamma > 0
         else _first_positive(np.linalg.norm(X, 2) for X in kd))
    return DampingProblem(np.asarray(base.M), raw_kd, kps, tuple(X / d for X in kd),
                           tuple(S / c2 for S in ks), tuple(A / (math.sqrt(c2) * d) for A in ka),
                           c, constraints, method, c2, d, inv.alpha)


def _first_positive(values: Any) -> float:
    """The first positive value (norms of the constant term first), else 1."""
    return next((float(v) for v in values if v > 0), 1.0)


def _level_problem(dp: DampingProblem, margin: float):
    """The fixed-level SDP in ``(y, x)`` with the level ``a`` as a cvxpy Parameter.

    Whitened LMIs (congruence by ``L^{-1}``, ``M~ = I``), ``s = sqrt(a)/(1 + margin)``, in the
    normalized data of :class:`DampingProblem`::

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

    def __init__(self, dp: DampingProblem, margin: float) -> None:
        self.dp, self.margin = dp, margin
        self.prob, self.a, self.s, self.y, self.x = _level_problem(dp, margin)
        self.history: list[tuple[float, float, str]] = []
        self.best: tuple[float, ConicSolve, np.ndarray, float] | None = None
        self.last: ConicSolve | None = None

    def solve(self, level: float) -> tuple[ConicSolve, np.ndarray | None, float]:
        """Optimal ``(solve, z, cost)`` at the level ``a = level`` (unnormalized)."""
        self.a.value = level / self.dp.c2
        self.s.value = math.sqrt(level / self.dp.c2) / (1.0 + self.margin)
        res = self.last = solve_conic(self.prob)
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


def _max_level(dp: DampingProblem) -> tuple[float, str, ConicSolve]:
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
    res = solve_conic(cp.Problem(cp.Maximize(a), cons))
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
    """Cheapest certified damping ``Kd(y) = Kd0 + sum_j y_j D_j`` (LMI forms of
    docs/theory.md, "Design by optimization").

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
        Also minimize the cost under exact stability (spectral abscissa ``<= -eps``):
        ``exact.objective`` is then that cost, and ``exact_ratio`` the criterion cost over the
        exact cost (``>= 1``: the criterion asks for more damping). The constraints' own
        cheapest point is tried first (status ``"optimal"`` when it is exactly stable), then
        points just off it toward the certified design: when exact stability holds within a
        fraction :data:`NOT_ATTAINED_RTOL` of the way, the exact infimum is the constraints'
        bound (typically 0: the undamped system is marginally stable and any damping is
        enough), not attained with the margin ``eps``; status ``"not_attained"`` and no
        ``exact_ratio`` (a ratio to a cost of the order of ``eps`` means nothing). Otherwise
        the derivative-free search of :func:`asymdesign.design.exact.exact_optimum_nonlinear`
        runs from the certified point (:func:`_exact_damping`).
    names : sequence of str, optional
        Names of the stacked variables (default ``y0.., x0..``).

    Returns
    -------
    DesignResult
        ``x`` is ``z = (y, x)`` (names ``y0.., x0..``); ``extra["level"]`` is the level ``a``
        (``alpha`` for fixed ``Kp``), ``extra["level_search"]`` the ``(a, cost)`` pairs tried.
        ``certified_x`` is certified by :func:`asymdesign.certify` with the rounding of forming
        ``Kd(y)`` and ``Kp(x)`` charged (:meth:`DampingProblem.input_error`), backed off toward
        the design at the same level with margin ``REF_MARGIN`` when needed (larger margins,
        :data:`REF_MARGINS`, when that rounding needs them).
    """
    method = design_method(method)
    dp = damping_problem(M, Kp, Kd0, D, cost, constraints, method, Kp_directions)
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
        last = solver.last or ConicSolve(status, "not solved", 0.0, None, "")
        if last.status == "failed" and not solver.unbounded:
            status = "failed"
        return failed_result("min_damping", method, replace(last, status=status), names,
                             note or last.message, extra)
    level, res, z, value = solver.best
    extra["level"] = level
    cz, cert = _certify_damping(dp, z, level)
    msg = "; ".join(m for m in (note, "" if cz is not None else
                                "no certified point found near the optimum") if m)
    result = DesignResult("min_damping", method, "optimal", z, value, cz, cert,
                          math.nan if cz is None else float(dp.cost @ cz[: dp.m]), SOLVER,
                          res.solver_status, res.time, res.iterations, message=msg,
                          names=names, extra=extra)
    if not exact or cz is None:
        return result
    return attach_exact(result, lambda: _exact_damping(dp, cz, eps))


def _exact_damping(dp: DampingProblem, start: np.ndarray, eps: float) -> ExactOptimum:
    """The cheapest exactly stable damping, searched from the certified design ``start``.

    The cost is bounded below by the constraints alone: ``f_lin = min cost^T y`` over them and
    ``Kd(y) >= 0`` (a small SDP, :func:`_cheapest_point`, to its accuracy), with minimizer
    ``z_lin``. When ``z_lin`` is exactly stable it is the exact optimum (status ``"optimal"``,
    a global one). When a point a fraction ``t <= NOT_ATTAINED_RTOL`` of the way from ``z_lin``
    to ``start`` is (the fractions :data:`SEGMENT_STEPS`), the exact infimum lies in
    ``[f_lin, f_lin + t (cost(start) - f_lin)]``: it is the constraints' bound, not attained
    with the margin ``eps`` at ``z_lin`` (status ``"not_attained"``; typically ``f_lin = 0``,
    the undamped system marginally stable, its spectral abscissa at least 0 since the
    eigenvalues sum to ``-trace(M^{-1} D) = 0``, docs/theory.md, "Exact references", and any
    damping enough: the eps-margin optimum, of the order of ``eps``, would give a meaningless
    criterion/exact ratio).
    Otherwise the derivative-free search of
    :func:`asymdesign.design.exact.exact_optimum_nonlinear` runs from ``start``; a result that
    ends within that tolerance of ``f_lin`` is relabelled ``"not_attained"`` too.
    """
    dim, m = start.shape[0], dp.m
    cons = dp.constraints
    lb, ub = _bound_arrays(cons, dim)
    A = np.zeros((0, dim)) if cons is None or cons.A is None else np.atleast_2d(cons.A)
    b = np.zeros(0) if cons is None or cons.A is None else np.atleast_1d(cons.b)
    g = None
    if A.shape[0]:
        def g(z):
            return A @ z - b

    def cost(z: np.ndarray) -> float:
        return float(dp.cost @ np.asarray(z)[:m])

    prob = ExactProblem(dim, start, eps, stability_margin(dp.system, eps),
                        lambda z: -cost(z), lb, ub, A, b, np.ones(dim), math.inf, sense=-1.0)
    f_c = cost(start)
    z_lin = _cheapest_point(dp)
    if z_lin is not None:
        z_lin = _snapped(prob, z_lin)
    if z_lin is not None and cost(z_lin) <= f_c:
        at_bound = _at_the_bound(prob, z_lin, cost)
        if at_bound is not None:
            return at_bound
    ex = exact_optimum_nonlinear(dp.system, cost, lb, ub, start=start, constraints=g, eps=eps,
                                 minimize=True)
    if z_lin is None or ex.x is None or ex.status not in ("optimal", "feasible", "failed"):
        return ex
    f_lin = cost(z_lin)
    if f_lin < ex.objective <= f_lin + NOT_ATTAINED_RTOL * (f_c - f_lin):
        return replace(ex, status="not_attained", message=(
            f"{_bound_note(f_lin, prob.value(z_lin) - eps, eps)}; the search ended within "
            f"{NOT_ATTAINED_RTOL:g} of the way from it to the certified cost {f_c:.6g} (cost "
            f"{ex.objective:.6g}, the point returned); {ex.message}"))
    return ex


def _bound_arrays(cons: LinearConstraints | None, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds as float arrays (``-inf``/``inf`` where absent)."""
    lo = np.full(dim, -np.inf)
    hi = np.full(dim, np.inf)
    if cons is not None and cons.lower is not None:
        lo = np.asarray(cons.lower, dtype=np.float64).copy()
    if cons is not None and cons.upper is not None:
        hi = np.asarray(cons.upper, dtype=np.float64).copy()
    lo[np.isnan(lo)] = -np.inf
    hi[np.isnan(hi)] = np.inf
    return lo, hi


def _cheapest_point(dp: DampingProblem) -> np.ndarray | None:
    """``z = argmin cost^T y`` over the linear constraints and ``Kd(y) >= 0`` alone (what a
    :class:`~asymdesign.system.System` accepts; no stability), a small SDP; ``None`` when
    unbounded or not solved."""
    y = cp.Variable(dp.m)
    x = cp.Variable(dp.k) if dp.k else None
    kd = affine_matrix(dp.kd, y)
    z = y if x is None else cp.hstack([y, x])
    prob = cp.Problem(cp.Minimize(dp.cost @ y),
                      [0.5 * (kd + kd.T) >> 0, *linear_constraints(dp.constraints, z)])
    if solve_conic(prob).status != "optimal" or y.value is None:
        return None
    parts = [y.value] + ([] if x is None else [x.value])
    return np.concatenate([np.atleast_1d(p) for p in parts]).astype(np.float64)


def _snapped(prob: ExactProblem, z: np.ndarray) -> np.ndarray | None:
    """The SDP's point ``z`` with entries within ``1e-8`` (relative) of a bound moved onto it,
    when that point is still feasible and a valid system (``Kd(y) >= 0``); else ``z`` projected
    onto the linear constraints (:meth:`ExactProblem.project`)."""
    z = prob.project(z)
    if z is None:
        return None
    tol = 1e-8 * np.maximum(1.0, np.abs(z))
    snap = np.where(np.abs(z - prob.lower) <= tol, prob.lower,
                    np.where(np.abs(z - prob.upper) <= tol, prob.upper, z))
    if prob.feasible(snap) and math.isfinite(prob.value(snap)):
        return snap
    return z


def _bound_note(f_lin: float, sa_lin: float, eps: float) -> str:
    sa = f"spectral abscissa {sa_lin:.3g}" if math.isfinite(sa_lin) else "not a valid system"
    return (f"exact infimum {f_lin:.6g}: the cheapest point of the constraints and Kd(y) >= 0 "
            f"alone, not attained with the margin eps = {eps:g} there ({sa}); no criterion / "
            f"exact ratio is given")


def _at_the_bound(prob: ExactProblem, z_lin: np.ndarray, cost: Callable[[np.ndarray], float]
                  ) -> ExactOptimum | None:
    """The exact optimum when it is (or approaches) the constraints' cheapest point ``z_lin``;
    ``None`` when stability binds there (then the search decides)."""
    sa_lin = prob.value(z_lin) - prob.eps
    f_lin = cost(z_lin)
    for t in (0.0, *SEGMENT_STEPS):
        z = z_lin + t * (prob.start - z_lin)
        if not prob.verified(z):
            continue
        if cost(z) <= f_lin:
            sa = prob.value(z) - prob.eps
            return ExactOptimum(z, cost(z), METHOD_LOWER_BOUND, "optimal", sa, prob.eps, None,
                                f"exactly stable (spectral abscissa {sa:.3g} <= -eps) at the "
                                f"cost {f_lin:.6g} of the cheapest point of the constraints and "
                                f"Kd(y) >= 0 alone: the global exact optimum (to the SDP's "
                                f"accuracy), stability does not bind")
        sa = prob.value(z) - prob.eps
        return ExactOptimum(z, cost(z), METHOD_LOWER_BOUND, "not_attained", sa, prob.eps, None, (
            f"{_bound_note(f_lin, sa_lin, prob.eps)}; exact stability holds at the fraction "
            f"t = {t:g} of the way to the certified design, cost {cost(z):.6g} (the point "
            f"returned): the exact infimum lies in [{f_lin:.6g}, {cost(z):.6g}]"))
    return None


def _run_levels(dp: DampingProblem, solver: _LevelSolver, grid: int) -> str:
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


def _certify_damping(dp: DampingProblem, z: np.ndarray, level: float):
    """Core certificate at ``z``; else back off toward the ``REF_MARGIN`` design at ``level``.

    Every certificate is charged with the rounding of forming ``Kd(y)`` and ``Kp(x)``
    (:meth:`DampingProblem.input_error`): the certified matrices are the ones a user builds
    from the returned ``z``. At a fixed level the LMI set is convex and inside the certified set,
    so the segment between the two designs stays certified (up to rounding). When that rounding
    is large (a large offset cancelled by a large multiple of a direction), reference designs
    with the larger margins of :data:`REF_MARGINS` are tried in turn.
    """
    z = clip_to_bounds(dp.constraints, z)
    cz, cert, _ = verified_point(dp.system, dp.constraints, z, None, dp.method, dp.input_error)
    if cz is not None:
        return cz, cert
    for margin in REF_MARGINS:
        ref = _LevelSolver(dp, margin).solve(level)[1]
        if ref is None:  # a larger margin only shrinks the LMI set
            break
        cz, cert, _ = verified_point(dp.system, dp.constraints, z,
                                     clip_to_bounds(dp.constraints, ref), dp.method,
                                     dp.input_error)
        if cz is not None:
            return cz, cert
    return None, None
