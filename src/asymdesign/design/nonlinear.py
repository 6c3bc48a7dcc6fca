"""Nonlinear designs with CasADi + IPOPT (docs/theory.md, "Design by optimization").

A parametrization ``p -> (M(p), Kd(p), Kp(p))`` (a ``casadi.Function`` or a
:class:`~asymdesign.symbolic.ParametricSystem`), bounds ``lb <= p <= ub``, optional constraints
``g(p) <= 0`` and an objective to maximize. The criterion enters as constraints in one of two
formulations:

``"cholesky"`` (any ``n``): levels and lower-triangular factor variables whose diagonals are
``>= delta > 0``; a factorization ``X = L L^T`` with a positive diagonal has
``det X = prod l_ii^2 >= delta^(2m) > 0``, so it proves ``X`` positive *definite*. Each block is
divided by a positive constant (its magnitude at the start points) before it is factored.

* damping-weighted (docs/theory.md, "Certificates"): ``Ks - a M = L1 L1^T`` and
  ``[[Kd, Ka], [Ka^T, a Kd]] = L2 L2^T``. The first says ``a < alpha``, the second (Schur
  complement ``a Kd - Ka^T Kd^{-1} Ka > 0``) ``gamma_d^2 < a``: together ``gamma_d^2 < alpha``.
  When ``M`` depends on ``p`` a third block ``M = L0 L0^T`` keeps the model valid.
* Theorem 1 (docs/theory.md, "Certificates"): ``Ks - a M = L1 L1^T``, ``Kd - b M = L2 L2^T`` and
  ``[[M, Ka], [Ka^T, b^2 a M]] = L3 L3^T`` with ``a, b >= 0``: ``a < alpha``, ``b < beta``,
  ``gamma^2 < b^2 a``, hence ``gamma < beta sqrt(alpha)``.

``"closed_form"`` (``n <= 3``, ParametricSystem input): the eigenvalue-free conditions
``c_i(p) > 0`` of :func:`asymdesign.symbolic.derive` and its validity minors, each divided by its
magnitude at the start points, as ``c_i(p) / |c_i| >= delta^2`` (the same strictness as a last
pivot ``l_nn^2 >= delta^2`` in the Cholesky form).

IPOPT is a local solver: each of ``n_starts`` starts is solved and reported. When no start is
certified, a centering NLP (maximize the smallest eigenvalue margin ``t`` of the scaled blocks,
``X/s - t I = L L^T``) is solved from the starts until it reaches a certified point, and the design
NLP is solved once more from there. Every optimum is re-verified by the core
(:func:`asymdesign.design.back_off` toward certified points, :func:`asymdesign.certify`), which is
the only claim a result makes; IPOPT's word is recorded, never trusted.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from ..criteria import Certificate, invariants
from ..errors import ModelError
from ..symbolic.parametric import ParametricSystem, to_casadi_matrix
from ..system import System
from .exact import exact_optimum_nonlinear
from .finish import attach_exact, certified_toward, constrained
from .forms import design_form, design_method
from .ipopt_options import IPOPT_SUCCESS, casadi_module, ipopt_options
from .parametrization import (
    Parametrization,
    casadi_expression,
    design_box,
    numeric_roots,
    symbolic_parameters,
    user_constraints,
)
from .result import DesignResult, ExactOptimum

__all__ = [
    "DEFAULT_DELTA",
    "FORMULATIONS",
    "VERIFY_STEP",
    "Parametrization",
    "design_nonlinear",
    "max_parameter_nonlinear",
]

#: Criterion formulations of the NLP.
FORMULATIONS = ("cholesky", "closed_form", "auto")
#: Default lower bound on the diagonals of the Cholesky factor variables (scaled blocks): the
#: last pivot ``l_nn^2 >= delta^2 ~ 1e-9`` stays above IPOPT's constraint tolerance (1e-10), so
#: a converged point is on the certified side, while the optimum moves by only ``O(delta^2)``.
DEFAULT_DELTA = 3e-5
#: A start counts as re-verified when a certified point lies within this relative step of its
#: optimum on a back-off segment (:data:`asymdesign.design.verify.BACKOFF_STEPS`).
VERIFY_STEP = 1e-2
#: IPOPT options of the criterion NLPs beyond the shared ones.
_NLP_IPOPT: dict[str, Any] = {
    "ipopt.constr_viol_tol": 1e-10,
    # keep iterates near the feasible set: the factor equations are only linearized per step
    "ipopt.mu_strategy": "adaptive",
    "ipopt.theta_max_fact": 0.1,
}
_FEAS_TOL = 1e-9


# ---------------------------------------------------------------------------------------------
# criterion blocks
# ---------------------------------------------------------------------------------------------
def _levels(method: str) -> tuple[str, ...]:
    return design_form(method).nlp_levels


def _blocks(method: str, M: Any, Kd: Any, Kp: Any, lv: Any, p: Any) -> list[Any]:
    """The matrices that must be positive definite (docs/theory.md, "Design by optimization";
    module docstring)."""
    return design_form(method).nlp_blocks(M, Kd, Kp, lv, p)


def _initial_levels(method: str, system: System | None) -> np.ndarray:
    """Levels between the bounds they certify when the start is certified, else inside them."""
    if system is None:
        return np.ones(len(_levels(method)))
    return design_form(method).initial_levels(invariants(system))


def _tril(X: Any) -> Any:
    ca = casadi_module()
    m = X.shape[0]
    return ca.vertcat(*[X[i, j] for j in range(m) for i in range(j, m)])


def _lower(v: Any, m: int) -> Any:
    """Lower-triangular ``L`` filled column-wise from ``v``."""
    ca = casadi_module()
    L = (ca.MX if isinstance(v, ca.MX) else ca.SX)(m, m)
    k = 0
    for j in range(m):
        for i in range(j, m):
            L[i, j] = v[k]
            k += 1
    return L


def _init_factor(X: np.ndarray, delta: float) -> np.ndarray:
    """A lower factor of ``X`` if it is positive definite with pivots ``>= delta``, else of its
    eigenvalue-clipped projection (an infeasible but sensible start)."""
    X = 0.5 * (X + X.T)
    try:
        L = np.linalg.cholesky(X)
        if np.all(np.diag(L) >= delta):
            return L
    except np.linalg.LinAlgError:
        pass
    w, V = np.linalg.eigh(X)
    floor = max(1e-3 * max(float(np.max(np.abs(w))), 1e-12), 4 * delta * delta)
    return np.linalg.cholesky((V * np.maximum(w, floor)) @ V.T)


# ---------------------------------------------------------------------------------------------
# the NLP
# ---------------------------------------------------------------------------------------------
@dataclass
class _NLP:
    """One compiled NLP in ``z = (p, levels, factor entries[, t])``."""

    solver: Any
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    init: Callable[[np.ndarray], np.ndarray]
    dim: int


@dataclass
class _Setup:
    """Everything shared by the main and the centering NLP."""

    par: Parametrization
    method: str
    formulation: str
    p: Any
    matrices: tuple[Any, Any, Any]
    objective: Any
    user: Any
    lb: np.ndarray
    ub: np.ndarray
    delta: float
    options: dict[str, Any]
    conditions: Any = None
    raw_conditions: Any = None
    scales: list[float] = field(default_factory=list)  # of the criterion blocks
    condition_scales: list[float] = field(default_factory=list)
    objective_fn: Any = None
    user_fn: Any = None


def _variables(p: Any, count: int, name: str) -> Any:
    ca = casadi_module()
    return (ca.MX if isinstance(p, ca.MX) else ca.SX).sym(name, count)


def _factor_bounds(sizes: Sequence[int], floor: float) -> tuple[np.ndarray, np.ndarray]:
    """Variable bounds of column-wise lower factors: diagonals ``>= floor``, the rest free."""
    lo = [np.where(np.arange(m - j) == 0, floor, -np.inf) for m in sizes for j in range(m)]
    lo_all = np.concatenate(lo) if lo else np.zeros(0)
    return lo_all, np.full(lo_all.size, np.inf)


def _cholesky_parts(st: _Setup, center: bool, t: Any):
    """Variables, equality rows, variable bounds and an initializer (Cholesky formulation).

    The diagonal bounds are *variable* bounds, so IPOPT keeps every iterate's diagonal strictly
    above them (``delta`` in the main NLP, ``0`` for the shifted centering blocks).
    """
    ca = casadi_module()
    M, Kd, Kp = st.matrices
    nl = len(_levels(st.method))
    lv = _variables(st.p, nl, "lv")
    blocks = _blocks(st.method, M, Kd, Kp, lv, st.p)
    sizes = [b.shape[0] for b in blocks]
    facs = [_variables(st.p, m * (m + 1) // 2, f"L{k}") for k, m in enumerate(sizes)]
    eqs = []
    for X, v, m, s in zip(blocks, facs, sizes, st.scales, strict=True):
        L = _lower(v, m)
        shift = t * ca.DM.eye(m) if center else 0
        eqs.append(_tril(X / s - shift - ca.mtimes(L, L.T)))
    block_fn = ca.Function("blocks", [st.p, lv], blocks)

    def init(p0: np.ndarray) -> np.ndarray:
        lv0 = _initial_levels(st.method, _try_system(st.par, p0))
        parts = [lv0]
        for X, s in zip(block_fn(p0, lv0), st.scales, strict=True):
            L = _init_factor(np.array(X.full()) / s, st.delta)
            parts.append(np.concatenate([L[j:, j] for j in range(L.shape[0])]))
        return np.concatenate(parts)

    flo, fhi = _factor_bounds(sizes, 0.0 if center else st.delta)
    bounds = (np.concatenate([np.zeros(nl), flo]), np.concatenate([np.full(nl, np.inf), fhi]))
    return ca.vertcat(lv, *facs), ca.vertcat(*eqs), init, bounds


def _block_scales(st: _Setup, starts: np.ndarray) -> list[float]:
    """Magnitude of each criterion block over the start points (positive, finite)."""
    ca = casadi_module()
    M, Kd, Kp = st.matrices
    nl = len(_levels(st.method))
    lv = _variables(st.p, nl, "lv")
    fn = ca.Function("blocks", [st.p, lv], _blocks(st.method, M, Kd, Kp, lv, st.p))
    mags = []
    for p0 in starts:
        lv0 = _initial_levels(st.method, _try_system(st.par, p0))
        mags.append([float(np.max(np.abs(X.full()))) for X in fn(p0, lv0)])
    return [_magnitude(col) for col in np.array(mags).T]


def _magnitude(values: Sequence[float]) -> float:
    """Geometric mean of the finite nonzero ``|values|`` (1 when there are none)."""
    v = np.abs(np.asarray(values, dtype=np.float64))
    v = v[np.isfinite(v) & (v > 1e-300)]
    return float(np.exp(np.mean(np.log(v)))) if v.size else 1.0


def _build(st: _Setup, center: bool) -> _NLP:
    """Compile the main NLP (maximize the objective) or the centering NLP (maximize the
    smallest eigenvalue margin ``t`` of the scaled blocks, ``X/s - t I = L L^T``, whatever the
    formulation: for affine ``Kp`` and fixed ``M``, ``Kd`` the damping-weighted blocks are affine
    in ``(p, a)``, so the underlying problem is a concave maximization)."""
    ca = casadi_module()
    t = _variables(st.p, 1, "t") if center else None
    empty = _variables(st.p, 0, "none")
    blocks = center or st.formulation == "cholesky"
    if blocks:
        extra, eqs, init_extra, (xlo, xhi) = _cholesky_parts(st, center, t)
        rows, lbg = [eqs], [np.zeros(eqs.numel())]
    else:
        extra, xlo, xhi = empty, np.zeros(0), np.zeros(0)
        rows, lbg = [st.conditions], [np.full(st.conditions.numel(), st.delta ** 2)]

        def init_extra(p0: np.ndarray) -> np.ndarray:
            return np.zeros(0)

    ubg = [np.zeros(rows[0].numel()) if blocks else np.full(rows[0].numel(), np.inf)]
    if st.user is not None:
        rows.append(st.user)
        lbg.append(np.full(st.user.numel(), -np.inf))
        ubg.append(np.zeros(st.user.numel()))
    z = ca.vertcat(st.p, extra, t) if center else ca.vertcat(st.p, extra)
    nlp = {"x": z, "f": -t if center else -st.objective, "g": ca.vertcat(*rows)}
    solver = ca.nlpsol("asymdesign_center" if center else "asymdesign", "ipopt", nlp, st.options)
    tail = ([-np.inf], [1.0]) if center else ([], [])
    lbx = np.concatenate([st.lb, xlo, tail[0]])
    ubx = np.concatenate([st.ub, xhi, tail[1]])

    def init(p0: np.ndarray) -> np.ndarray:
        return np.concatenate([p0, init_extra(p0), [0.0] if center else []])

    return _NLP(solver, lbx, ubx, np.concatenate(lbg), np.concatenate(ubg), init, st.par.dim)


def _closed_form_conditions(st: _Setup, starts: np.ndarray
                            ) -> tuple[Any, list[str], list[float]]:
    """Scaled CasADi column of derive()'s conditions and validity minors, and the scales.

    Each condition is divided by its magnitude (geometric mean of ``|c_i|``) over the start
    points where it holds, or over all starts when it holds at none. The design NLP later uses
    the values at a certified point instead (:func:`_rescale_conditions`): a high-degree minor is
    huge far outside the certified set, and dividing by such values would shrink the condition
    below IPOPT's tolerance near the boundary.
    """
    from ..symbolic.derive import derive

    ca = casadi_module()
    psys = st.par.psys
    assert psys is not None
    deriv = derive(psys, st.method, exact=False)
    conds = [*deriv.conditions, *deriv.validity]
    if not conds:
        st.raw_conditions = ca.SX(0, 1)
        return st.raw_conditions, list(deriv.notes), []
    expr = ca.vec(to_casadi_matrix(numeric_roots(sp.Matrix(conds)), psys.params, st.p))
    fn = ca.Function("conditions", [st.p], [expr])
    values = np.array([np.ravel(fn(p0).full()) for p0 in starts])
    scales = [_magnitude(col[col > 0] if np.any(col > 0) else col) for col in values.T]
    st.raw_conditions = expr
    return expr / ca.DM(scales), list(deriv.notes), scales


def _rescale_conditions(st: _Setup, ref: np.ndarray) -> None:
    """Divide the conditions by their values at a certified point (all positive there)."""
    ca = casadi_module()
    values = np.ravel(ca.Function("c", [st.p], [st.raw_conditions])(ref).full())
    st.condition_scales = [_magnitude([v]) for v in values]
    st.conditions = st.raw_conditions / ca.DM(st.condition_scales)


def _closed_form_available(par: Parametrization, method: str) -> tuple[bool, str]:
    if par.psys is None:
        return False, "the closed form needs a ParametricSystem"
    if par.n > 3:
        return False, f"no closed form for n = {par.n} > 3"
    why = design_form(method).closed_form_obstacle(par.n, par.psys)
    return not why, why


def _choose_formulation(par: Parametrization, method: str, formulation: str) -> str:
    if formulation not in FORMULATIONS:
        raise ValueError(f"unknown formulation {formulation!r}; choose one of "
                         f"{', '.join(FORMULATIONS)}")
    ok, why = _closed_form_available(par, method)
    if formulation == "closed_form" and not ok:
        raise ModelError(f"formulation='closed_form' is not available: {why}")
    if formulation == "auto":
        return "closed_form" if ok else "cholesky"
    return formulation


# ---------------------------------------------------------------------------------------------
# starts, runs and verification
# ---------------------------------------------------------------------------------------------
def _try_system(par: Parametrization, x: np.ndarray) -> System | None:
    try:
        return par.system(x)
    except (ModelError, np.linalg.LinAlgError):
        return None


def _refuse_gyroscopic(par: Parametrization, starts: np.ndarray) -> None:
    """``ModelError`` when the damping has a skew (gyroscopic) part at a start point.

    The NLP blocks (:data:`asymdesign.design.forms.DESIGN_FORMS`) are the LMIs of a symmetric
    ``Kd``; with a gyroscopic part they would design while ignoring it (the final
    :func:`asymdesign.certify` would still refuse an uncertified point, but the optimum would
    be meaningless). Points where no valid system exists are skipped here.
    """
    for x in starts:
        system = _try_system(par, x)
        if system is not None and system.gyroscopic:
            raise ModelError("design_nonlinear does not support gyroscopic damping yet: Kd has a "
                             "skew part G at the start point (the nonlinear design forms are "
                             "the LMIs of a symmetric Kd); use max_parameter (conic, fixed G) "
                             "or max_parameter(..., method='lyapunov')")


def _start_points(lb: np.ndarray, ub: np.ndarray, start: Any, n_starts: int,
                  seed: int) -> np.ndarray:
    """The given start (or the box centre) first, then a seeded Latin hypercube in the box.

    Infinite bounds are replaced by a unit-width range next to the finite one (or ``[-1, 1]``).
    """
    from scipy.stats import qmc

    lo = np.where(np.isfinite(lb), lb, np.where(np.isfinite(ub), ub - 1.0, -1.0))
    hi = np.where(np.isfinite(ub), ub, np.where(np.isfinite(lb), lb + 1.0, 1.0))
    if start is None:
        first = 0.5 * (lo + hi)
    else:
        first = np.atleast_1d(np.asarray(start, dtype=np.float64)).ravel()
        if first.shape != lb.shape:
            raise ModelError(f"start needs {lb.size} entries, got {first.size}")
        first = np.clip(first, lb, ub)
    points = [first]
    if n_starts > 1:
        sample = qmc.LatinHypercube(d=lb.size, seed=seed).random(n_starts - 1)
        points += list(lo + sample * (hi - lo))
    return np.array(points)


@dataclass
class _Run:
    """One IPOPT run and its re-verification."""

    start: np.ndarray
    origin: str = "start"
    x: np.ndarray | None = None
    objective: float = math.nan
    status: str = ""
    success: bool = False
    iterations: int = 0
    time: float = 0.0
    certified_x: np.ndarray | None = None
    certificate: Certificate | None = None
    certified_objective: float = math.nan
    step: float = math.nan

    @property
    def verified(self) -> bool:
        return self.success and self.certified_x is not None and self.step <= VERIFY_STEP

    def to_dict(self) -> dict[str, Any]:
        return {
            "start": self.start.tolist(),
            "origin": self.origin,
            "return_status": self.status,
            "success": self.success,
            "iterations": self.iterations,
            "solve_time": self.time,
            "x": None if self.x is None else self.x.tolist(),
            "objective": self.objective,
            "certified": self.certified_x is not None,
            "verified": self.verified,
            "certified_x": None if self.certified_x is None else self.certified_x.tolist(),
            "certified_objective": self.certified_objective,
            "backoff_step": self.step,
        }


def _solve(nlp: _NLP, p0: np.ndarray) -> tuple[np.ndarray, dict[str, Any], float]:
    t0 = time.perf_counter()
    sol = nlp.solver(x0=nlp.init(p0), lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg)
    elapsed = time.perf_counter() - t0
    return np.ravel(sol["x"].full()), nlp.solver.stats(), elapsed


def _feasible(st: _Setup, x: np.ndarray) -> bool:
    """Bounds and user constraints hold at ``x`` (tolerance ``_FEAS_TOL`` relative)."""
    tol = _FEAS_TOL * (1.0 + np.abs(x))
    if np.any(x < st.lb - tol) or np.any(x > st.ub + tol):
        return False
    if st.user_fn is None:
        return True
    g = np.ravel(st.user_fn(x).full())
    return bool(np.all(g <= _FEAS_TOL * (1.0 + np.max(np.abs(g), initial=0.0))))


def _checked_system(st: _Setup) -> Callable[[np.ndarray], System]:
    """``make_system`` for back_off: points violating the constraints are rejected."""

    def feasible(x: np.ndarray) -> bool:
        return _feasible(st, np.asarray(x, dtype=np.float64))

    return constrained(st.par.system, feasible, "the design constraints")


def _certified(st: _Setup, x: np.ndarray) -> Certificate | None:
    from ..criteria import certify

    try:
        cert = certify(_checked_system(st)(x), st.method, input_error=st.par.error(x))
    except ModelError:
        return None
    return cert if cert.certified else None


def _objective_value(st: _Setup, x: np.ndarray | None) -> float:
    return math.nan if x is None else float(st.objective_fn(x))


def _verify(st: _Setup, run: _Run, refs: list[np.ndarray]) -> None:
    """Back off from the run's optimum toward each reference; keep the best certified point."""
    if run.x is None or not np.all(np.isfinite(run.x)):
        return
    make = _checked_system(st)
    best: tuple[float, float, np.ndarray, Certificate] | None = None
    for ref, cx, cert in certified_toward(make, run.x, refs, st.method, st.par.input_error):
        length = float(np.linalg.norm(ref - run.x))
        step = float(np.linalg.norm(cx - run.x)) / length if length > 0 else 0.0
        key = (step <= VERIFY_STEP, _objective_value(st, cx))
        if best is None or key > (best[0] <= VERIFY_STEP, best[1]):
            best = (step, key[1], cx, cert)
    if best is not None:
        run.step, run.certified_objective, run.certified_x, run.certificate = best


def _run(st: _Setup, nlp: _NLP, p0: np.ndarray, origin: str = "start") -> _Run:
    run = _Run(start=p0, origin=origin)
    z, stats, run.time = _solve(nlp, p0)
    run.status = str(stats.get("return_status", "unknown"))
    run.success = bool(stats.get("success", False)) and run.status in IPOPT_SUCCESS
    run.iterations = int(stats.get("iter_count", 0))
    x = z[:nlp.dim]
    if np.all(np.isfinite(x)):
        run.x, run.objective = x, _objective_value(st, x)
    return run


def _center(st: _Setup, starts: np.ndarray) -> tuple[list[np.ndarray], list[_Run]]:
    """Centering runs (maximize the smallest margin) until a certified point is found."""
    nlp = _build(st, center=True)
    found, runs = [], []
    for p0 in starts:
        run = _run(st, nlp, p0, origin="centering")
        runs.append(run)
        if run.x is not None and _certified(st, run.x) is not None:
            found.append(run.x)
            break
    return found, runs


# ---------------------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------------------
def design_nonlinear(param: Any, objective: Any, lb: Any = None, ub: Any = None, *,
                     method: str = "damping_weighted", formulation: str = "auto",
                     constraints: Any = None, start: Any = None, n_starts: int = 5,
                     seed: int = 0, exact: bool = False, delta: float = DEFAULT_DELTA,
                     symbol: Any = None, solver_options: Mapping[str, Any] | None = None,
                     problem: str = "nonlinear") -> DesignResult:
    """Maximize ``objective(p)`` subject to a stability criterion, by IPOPT from several starts.

    Parameters
    ----------
    param : ParametricSystem, AffineFamily or casadi.Function
        ``p -> (M(p), Kd(p), Kp(p))``; a Function has one vector input and three matrix outputs.
    objective : casadi.Function, callable, SymPy expression, str or array_like
        To be maximized: a Function of ``p``; a callable taking the CasADi symbol vector ``p``;
        a SymPy expression in the ParametricSystem's parameters; a parameter name; a vector
        ``c`` for ``c^T p``; or a CasADi expression together with ``symbol=``.
    lb, ub : array_like, optional
        Bounds (``None`` / infinite entries: unbounded; a scalar applies to every entry).
    method : {"damping_weighted", "shapiro"}
        The criterion (docs/theory.md, "Certificates").
    formulation : {"auto", "cholesky", "closed_form"}
        See the module docstring. ``"auto"``: the closed form when available (ParametricSystem,
        ``n <= 3``), else Cholesky factors.
    constraints : item or list of items, optional
        ``g(p) <= 0`` entrywise; items as for ``objective`` (vector-valued allowed) or
        :class:`LinearConstraints` (``A p <= b`` and its bounds).
    start : array_like, optional
        First start (default: the centre of the box); then ``n_starts - 1`` Latin-hypercube
        points drawn with ``seed``.
    exact : bool
        Also compute the exact-stability optimum by
        ``asymdesign.design.exact.exact_optimum_nonlinear(make_system, objective, lb, ub,
        start=certified_x, constraints=g)`` when that function exists (``DesignResult.exact``).
    delta : float
        Strictness: factor diagonals ``>= delta`` (Cholesky) or scaled conditions
        ``>= delta**2`` (closed form).
    symbol : casadi.SX or MX, optional
        The symbol in which CasADi-expression objectives and constraints are written.
    solver_options : mapping, optional
        Passed to ``casadi.nlpsol`` (over the quiet defaults).

    Returns
    -------
    DesignResult
        ``status="optimal"`` with the best objective among starts whose optimum was re-verified
        by the core; ``extra["starts"]`` lists every start's IPOPT status and objective.
    """
    design_method(method, best=False)
    if n_starts < 1:
        raise ValueError(f"n_starts must be at least 1 (got {n_starts})")
    if not delta > 0:
        raise ValueError(f"delta must be positive (got {delta})")
    st, starts, notes = _setup(param, objective, lb, ub, method, formulation, constraints, start,
                               n_starts, seed, delta, symbol, solver_options)
    runs, center_runs, refs = _solve_all(st, starts)
    result = _result(st, runs, center_runs, refs, notes, problem)
    if exact and result.ok:
        result = _attach_exact(result, st)
    return result


def _solve_all(st: _Setup, starts: np.ndarray
               ) -> tuple[list[_Run], list[_Run], list[np.ndarray]]:
    """Design runs from every start (and from the centre when no start is certified), each
    re-verified by back-off toward its own start (if certified) and the best certified points."""
    ok = [_certified(st, p0) is not None for p0 in starts]
    refs = sorted((p0 for p0, c in zip(starts, ok, strict=True) if c),
                  key=lambda p0: -_objective_value(st, p0))
    center_runs: list[_Run] = []
    if not refs:  # phase 1: maximize the margin; phase 2 also starts from the certified centre
        refs, center_runs = _center(st, starts)
    if refs and st.formulation == "closed_form":
        _rescale_conditions(st, refs[0])
    nlp = _build(st, center=False)
    runs = [_run(st, nlp, p0) for p0 in starts]
    if center_runs and refs:
        runs.append(_run(st, nlp, refs[0], origin="centre"))
        ok.append(True)
    for run, own in zip(runs, ok, strict=True):
        if run.success:
            _verify(st, run, ([run.start] if own else []) + refs[:2])
    return runs, center_runs, refs


def _setup(param, objective, lb, ub, method, formulation, constraints, start, n_starts, seed,
           delta, symbol, solver_options) -> tuple[_Setup, np.ndarray, list[str]]:
    ca = casadi_module()
    par = Parametrization.create(param)
    form = _choose_formulation(par, method, formulation)
    lo, hi = design_box(par, lb, ub, constraints)
    p, mats = symbolic_parameters(par)
    obj = casadi_expression(objective, p, par, symbol, "objective")
    if obj.numel() != 1:
        raise ModelError(f"the objective must be scalar (got {obj.numel()} entries)")
    user = user_constraints(constraints, p, par, symbol)
    options = ipopt_options(_NLP_IPOPT, dict(solver_options or {}))
    st = _Setup(par, method, form, p, tuple(mats), obj, user, lo, hi, delta, options)
    st.objective_fn = ca.Function("objective", [p], [obj])
    st.user_fn = None if user is None else ca.Function("g", [p], [user])
    starts = _start_points(lo, hi, start, n_starts, seed)
    _refuse_gyroscopic(par, starts)
    notes: list[str] = []
    st.scales = _block_scales(st, starts)  # the centering NLP always uses the blocks
    if form == "closed_form":
        st.conditions, notes, st.condition_scales = _closed_form_conditions(st, starts)
    return st, starts, notes


def _result(st: _Setup, runs: list[_Run], center_runs: list[_Run], refs: list[np.ndarray],
            notes: list[str], problem: str) -> DesignResult:
    good = [r for r in runs if r.verified]
    extra = {
        "formulation": st.formulation,
        "starts": [r.to_dict() for r in runs],
        "centering": [r.to_dict() for r in center_runs],
        "reference_points": [r.tolist() for r in refs],
        "delta": st.delta,
        "scales": list(st.scales),
        "condition_scales": list(st.condition_scales),
        "notes": notes,
        "total_iterations": sum(r.iterations for r in (*runs, *center_runs)),
    }
    total = sum(r.time for r in (*runs, *center_runs))
    common = {"problem": problem, "method": st.method, "solver": "ipopt",
              "solve_time": total, "names": st.par.names, "extra": extra}
    if good:
        best = max(good, key=lambda r: (r.objective, r.certified_objective))
        msg = (f"{len(good)} of {len(runs)} start(s) re-verified by the core; best objective "
               f"{best.objective:.10g} (certified {best.certified_objective:.10g})")
        return DesignResult(status="optimal", x=best.x, objective=best.objective,
                            certified_x=best.certified_x, certificate=best.certificate,
                            certified_objective=best.certified_objective,
                            solver_status=best.status, iterations=best.iterations,
                            message=msg, **common)
    status, msg = _failure(runs, center_runs, refs)
    last = runs[0]
    return DesignResult(status=status, x=None, objective=math.nan, certified_x=None,
                        certificate=None, certified_objective=math.nan,
                        solver_status=last.status, iterations=last.iterations, message=msg,
                        **common)


def _failure(runs: list[_Run], center_runs: list[_Run],
             refs: list[np.ndarray]) -> tuple[str, str]:
    statuses = ", ".join(sorted({r.status for r in runs}))
    if not refs:
        return "infeasible", (
            "no certified point found: no start point is certified and maximizing the margin "
            f"from every start did not reach a certified point (IPOPT statuses: {statuses}; "
            "IPOPT is local, so this is not a proof that none exists)")
    return "failed", (f"no start's optimum was re-verified by the core within a back-off step "
                      f"of {VERIFY_STEP:g} (IPOPT statuses: {statuses})")


def _attach_exact(result: DesignResult, st: _Setup) -> DesignResult:
    """The exact optimum (:func:`asymdesign.design.exact.exact_optimum_nonlinear`) from the
    certified point, attached by the finish step (:func:`asymdesign.design.finish.attach_exact`).
    """

    def objective(x: np.ndarray) -> float:
        return _objective_value(st, np.asarray(x, dtype=np.float64))

    def constraints(x: np.ndarray) -> np.ndarray:
        return np.ravel(st.user_fn(np.asarray(x, dtype=np.float64)).full())

    def search() -> ExactOptimum:
        return exact_optimum_nonlinear(
            st.par.system, objective, st.lb.copy(), st.ub.copy(), start=result.certified_x,
            constraints=None if st.user_fn is None else constraints)

    return attach_exact(result, search)


def max_parameter_nonlinear(psys: ParametricSystem, parameter: Any, bounds: Any, *,
                            fixed: Mapping[Any, Any] | None = None, **kwargs: Any
                            ) -> DesignResult:
    """Largest value of one parameter such that the criterion certifies the system.

    Parameters
    ----------
    psys : ParametricSystem
    parameter : str or sympy.Symbol
        The parameter to maximize.
    bounds : (lo, hi) or mapping
        ``(lo, hi)`` when ``parameter`` is the only free parameter (after ``fixed``), else a
        mapping from every free parameter's name to its ``(lo, hi)``.
    fixed : mapping, optional
        Values substituted for other parameters first (``ParametricSystem.subs``).
    **kwargs
        Passed to :func:`design_nonlinear` (``method``, ``formulation``, ``n_starts``, ...).

    Returns
    -------
    DesignResult
        ``problem="max_parameter"``; ``x`` is the optimal parameter vector of the free parameters.
    """
    sys_ = psys.subs(fixed) if fixed else psys
    name = sys_.symbol(parameter).name
    names = [p.name for p in sys_.params]
    if isinstance(bounds, Mapping):
        box = {str(k): v for k, v in bounds.items()}
        missing = [nm for nm in names if nm not in box]
        if missing:
            raise ModelError(f"bounds missing for parameter(s): {', '.join(missing)}")
        lo = [float(box[nm][0]) for nm in names]
        hi = [float(box[nm][1]) for nm in names]
    else:
        if len(names) != 1:
            raise ModelError(f"give bounds as a mapping for every parameter ({', '.join(names)})")
        lo, hi = [float(bounds[0])], [float(bounds[1])]
    kwargs.setdefault("problem", "max_parameter")
    return design_nonlinear(sys_, name, lo, hi, **kwargs)

