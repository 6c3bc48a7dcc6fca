"""Exact counterparts of design problems (docs/theory.md, "Exact references" and
docs/theory.md, "Design by optimization").

The *exact counterpart* of a design problem is the same problem with exact stability,
``spectral_abscissa <= -eps``, in place of the sufficient criterion. Every returned point is
re-verified by :func:`asymdesign.spectral_abscissa` (QZ on the first-order pencil), independent of
the solver that proposed it, and is never worse than the exactly stable ``start``.

* :func:`exact_max_scale`: one parameter; grid scan for the first crossing of
  ``spectral_abscissa + eps``, refined by Brent's method (the pattern of
  :func:`asymdesign.stability_boundary`).
* :func:`exact_optimum`: affine families ``Kp(x) = K0 + sum_i x_i K_i`` with fixed ``M``, ``Kd``,
  a linear objective and linear constraints. One variable: bracket + Brent along the variable.
  Several variables and ``n <= 3`` degrees of freedom: the Liénard–Chipart conditions of the
  characteristic polynomial (exact polynomial inequalities in ``x``) as CasADi constraints,
  IPOPT from ``start`` and random feasible starts. Otherwise, or when that fails: COBYLA on the
  spectral abscissa.
* :func:`exact_optimum_nonlinear`: a general parametrization ``p -> System``, derivative-free.

Every local solve's end point is repaired into a verified point next to it (projection onto the
linear constraints, then a pull-back toward verified anchors next to it,
:meth:`~asymdesign.design.exact_problem.ExactProblem.repair`): the exact stable set is not convex
in general, so the segment back to ``start`` may leave it.

What the multi-variable results guarantee: the returned point is verified (feasible and
``spectral_abscissa <= -eps``) and never worse than ``start``. Status ``"optimal"`` means in
addition that it attains, to ``CONFIRM_RTOL``, the best objective any converged local solve
reached: the best verified *local* optimum of a multistart, not a global certificate.
``"feasible"``: a local solve converged to a better point that could not be verified, so only
the verified point is claimed. ``"failed"``: no local solve converged.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp
from scipy.optimize import Bounds, minimize

from ..deprecation import renamed_keyword
from ..scan import Limit, scan_limit
from ..system import System
from .exact_problem import ExactProblem, stability_margin
from .family import AffineFamily, LinearConstraints
from .ipopt_options import IPOPT_SUCCESS, ipopt_options
from .result import ExactOptimum

__all__ = [
    "CONFIRM_RTOL",
    "METHOD_BRACKET",
    "METHOD_DERIVATIVE_FREE",
    "METHOD_LIENARD_CHIPART",
    "METHOD_LOWER_BOUND",
    "NEAR_RTOL",
    "exact_max_scale",
    "exact_optimum",
    "exact_optimum_nonlinear",
]

#: ``ExactOptimum.method`` of the one-parameter search.
METHOD_BRACKET = "bracket + brent"
#: ``ExactOptimum.method`` of the Liénard–Chipart + IPOPT search.
METHOD_LIENARD_CHIPART = "lienard-chipart + ipopt"
#: ``ExactOptimum.method`` of the COBYLA / Nelder–Mead search on the spectral abscissa.
METHOD_DERIVATIVE_FREE = "derivative-free"
#: ``ExactOptimum.method`` of a minimization decided at the constraints' own lower bound (the
#: cheapest point of a linear program, then a segment from it; ``min_damping``).
METHOD_LOWER_BOUND = "linear bound + segment"

_METHODS = ("auto", "bracket", "lienard-chipart", "derivative-free")
#: Largest number of degrees of freedom for which ``method="auto"`` uses Liénard–Chipart.
LIENARD_CHIPART_MAX_N = 3
#: Default artificial bound: ``radius = RADIUS_FACTOR * max(1, max|start|, max scale)``.
RADIUS_FACTOR = 1e6
#: Normalized Liénard–Chipart conditions are constrained to ``>= LC_MARGIN`` (value 1 at start).
LC_MARGIN = 1e-10
#: Relative tolerance (of ``|objective| + sum_i |c_i| scale_i``) within which the best verified
#: point must attain the best converged local solve's objective for status ``"optimal"``.
CONFIRM_RTOL = 1e-6
#: A converged local solve's end point counts (for the status) when it lies this close to the
#: feasible stable set (relative; see ``_Search``); farther, it is a wrong answer and ignored.
NEAR_RTOL = 1e-6
#: IPOPT options of the Liénard–Chipart search beyond the shared ones.
_LC_IPOPT = {"ipopt.acceptable_tol": 1e-7}


# ---------------------------------------------------------------------------------------------
# shared machinery
# ---------------------------------------------------------------------------------------------
def _check_eps(eps: float) -> float:
    eps = float(eps)
    if not (math.isfinite(eps) and eps >= 0.0):
        raise ValueError(f"eps must be a finite number >= 0 (got {eps})")
    return eps


def _march(value: Callable[[float], float], start: float, end: float, n_grid: int,
           xtol: float) -> Limit:
    """Scan ``linspace(start, end, n_grid)`` (``start`` known good) for the first point with
    ``value > 0`` and refine it by Brent's method (:func:`asymdesign.scan.scan_limit`).

    ``t`` is verified good; ``bracket = (t, bad)`` with ``bad`` evaluated, or ``None`` when the
    whole grid is good (then ``t = end``).
    """
    if end == start:
        return Limit("exact", start, None, True)

    def test(t: float) -> str:
        return "" if value(t) <= 0.0 else "unstable"

    return scan_limit(test, np.linspace(start, end, n_grid), xtol=xtol, method="exact",
                      refine="brent", value=value, test_start=False, explain=False)


def _fmt_bracket(br: tuple[float, float]) -> str:
    return f"[{br[0]:.15g}, {br[1]:.15g}]"


# ---------------------------------------------------------------------------------------------
# one parameter
# ---------------------------------------------------------------------------------------------
def exact_max_scale(
    make_system: Callable[[float], System],
    lo: float,
    hi: float,
    *,
    start: float | None = None,
    eps: float = 1e-9,
    n_grid: int = 201,
    xtol: float = 1e-12,
) -> ExactOptimum:
    """Largest ``t`` in ``[lo, hi]`` with ``spectral_abscissa <= -eps`` on ``[start, t]``.

    The grid ``linspace(start, hi, n_grid)`` is scanned up from ``start`` for the first point
    where ``spectral_abscissa + eps > 0`` (a system that fails validation counts as unstable);
    the crossing is refined by Brent's method between the last stable and the first unstable grid
    point. "Stable on ``[start, t]``" is a grid statement: a dip into instability between two grid
    points is not seen (refine ``n_grid`` when in doubt).

    Parameters
    ----------
    make_system : callable
        Maps a float ``t`` to a :class:`~asymdesign.system.System`.
    lo, hi : float
        Finite range, ``lo < hi``.
    start : float, optional
        Where the scan begins (default ``lo``); must itself be stable with the margin ``eps``.
    eps : float
        Required stability margin: ``spectral_abscissa <= -eps``.
    n_grid : int
        Grid points from ``start`` to ``hi`` (at least 2).
    xtol : float
        Absolute Brent tolerance on ``t`` (plus ``4 eps_mach |t|``).

    Returns
    -------
    ExactOptimum
        ``x = [t]``, ``objective = t``, ``method = "bracket + brent"``. Status ``"optimal"``;
        ``bracket = (t, t_unstable)`` (both evaluated, ``t`` verified stable) when a crossing
        was found, ``None`` with message ``"stable up to hi (grid)"`` otherwise.
        ``"infeasible"`` (``x = None``) when ``start`` itself is not stable with margin ``eps``.
    """
    lo, hi = float(lo), float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"need finite lo < hi (got lo={lo}, hi={hi})")
    if n_grid < 2:
        raise ValueError(f"n_grid must be at least 2 (got {n_grid})")
    eps = _check_eps(eps)
    t0 = lo if start is None else float(start)
    if not lo <= t0 <= hi:
        raise ValueError(f"start = {t0} is outside [lo, hi] = [{lo}, {hi}]")
    value = stability_margin(lambda t: make_system(float(t)), eps)
    v0 = value(t0)
    if not v0 <= 0.0:
        return ExactOptimum(
            None, math.nan, METHOD_BRACKET, "infeasible", v0 - eps, eps, None,
            f"start t = {t0:g} is not exactly stable with margin eps = {eps:g} "
            f"(spectral abscissa {v0 - eps:.6g})")
    res = _march(value, t0, hi, n_grid, xtol)
    sa = value(res.t) - eps
    if res.bracket is None:
        return ExactOptimum(np.array([res.t]), res.t, METHOD_BRACKET, "optimal", sa, eps, None,
                            "stable up to hi (grid)")
    assert res.grid_bracket is not None
    msg = (f"first crossing of spectral abscissa = -eps on the {n_grid}-point grid from "
           f"{t0:g} in {_fmt_bracket(res.grid_bracket)}, refined by Brent (xtol {xtol:g}) to "
           f"{_fmt_bracket(res.bracket)}")
    if not math.isfinite(value(res.bracket[1])):
        msg += "; the system is invalid (ModelError) beyond"
    return ExactOptimum(np.array([res.t]), res.t, METHOD_BRACKET, "optimal", sa, eps,
                        res.bracket, msg)


def _random_starts(prob: ExactProblem, k: int, rng: np.random.Generator,
                   max_tries: int = 40) -> list[np.ndarray]:
    """Up to ``k`` random verified points: uniform in the (finite-ized) box around ``start``,
    shrinking toward ``start`` after repeated rejections."""
    lo = np.where(np.isfinite(prob.lower), prob.lower, prob.start - prob.scale)
    hi = np.where(np.isfinite(prob.upper), prob.upper, prob.start + prob.scale)
    out: list[np.ndarray] = []
    shrink, fails = 1.0, 0
    for _ in range(max_tries * max(k, 0)):
        if len(out) >= k:
            break
        u = rng.uniform(lo, hi)
        x = prob.start + shrink * (u - prob.start)
        if prob.verified(x):
            out.append(x)
            fails = 0
        else:
            fails += 1
            if fails % 8 == 0:
                shrink *= 0.5
    return out


def _result(prob: ExactProblem, x: np.ndarray | None, method: str, status: str, message: str,
            bracket: tuple[float, float] | None = None) -> ExactOptimum:
    if x is None:
        sa = prob.value(prob.start) - prob.eps
        return ExactOptimum(None, math.nan, method, status, sa, prob.eps, bracket, message)
    return ExactOptimum(np.array(x, dtype=np.float64), prob.sense * float(prob.objective(x)),
                        method, status, float(prob.value(x) - prob.eps), prob.eps, bracket,
                        message)


def _artificial_active(prob: ExactProblem, x: np.ndarray) -> np.ndarray:
    """Mask of the variables at their artificial bound ``|x_i - start_i| = radius``."""
    d = x - prob.start
    up = ~np.isfinite(prob.upper) & (d >= 0.99 * prob.radius)
    down = ~np.isfinite(prob.lower) & (d <= -0.99 * prob.radius)
    return up | down


@dataclass
class _Search:
    """What the local solves of a multistart found.

    ``cands``: verified points (each end point repaired, :meth:`ExactProblem.repair`, and
    polished); ``converged``: some local solve reported success. ``solver_best``: the best
    objective at the (unverified) end point ``x_c`` of a converged local solve that counts:
    confirmed (its repair is a verified point within ``CONFIRM_RTOL`` of ``f(x_c)``) or next to
    the feasible stable set (after projection onto the linear constraints, within
    ``NEAR_RTOL`` variable scales of ``x_c``, spectral abscissa ``<= -eps + NEAR_RTOL *
    vscale``, ``vscale`` the largest ``|abscissa|`` at the starts); ``-inf`` if none.
    ``wrong``: converged solves that ended elsewhere (a wrong answer of the solver, e.g. an
    acceptable-level IPOPT stop), with the largest abscissa there. An end point within
    ``1e-9`` scales of an earlier one is not repaired again.
    """

    vscale: float = 0.0
    cands: list[np.ndarray] = field(default_factory=list)
    converged: bool = False
    solver_best: float = -math.inf
    wrong: int = 0
    wrong_abscissa: float = -math.inf
    notes: list[str] = field(default_factory=list)
    ends: list[tuple[np.ndarray, np.ndarray | None]] = field(default_factory=list)

    @classmethod
    def of(cls, prob: ExactProblem, starts: list[np.ndarray]) -> _Search:
        """An empty record; ``vscale`` from the (verified) starts."""
        v = [abs(prob.value(x) - prob.eps) for x in starts]
        return cls(vscale=max([prob.eps, *[a for a in v if math.isfinite(a)]]))

    def add(self, prob: ExactProblem, x_c: np.ndarray, origin: np.ndarray, ok: bool) -> None:
        """Record a local solve from ``origin`` ending at ``x_c`` (``ok``: it converged)."""
        x_c = np.asarray(x_c, dtype=np.float64)
        if not np.all(np.isfinite(x_c)):
            return
        seen = [v for e, v in self.ends if np.all(np.abs(x_c - e) <= 1e-9 * prob.scale)]
        if seen:
            x_v = seen[0]
        else:
            x_v = prob.repair(x_c, anchors=(origin,))
            self.ends.append((x_c, x_v))
            if x_v is not None:
                self.cands += [x_v, prob.polish(x_v)]
        if not ok:
            return
        self.converged = True
        f_c = prob.objective(x_c)
        tol = CONFIRM_RTOL * (abs(f_c) + _objective_scale(prob))
        if x_v is not None and prob.objective(x_v) >= f_c - tol:
            self.solver_best = max(self.solver_best, f_c)
            return
        x_p = prob.project(x_c)
        v = prob.value(x_c if x_p is None else x_p)
        if (x_p is not None and np.all(np.abs(x_p - x_c) <= NEAR_RTOL * prob.scale)
                and v <= NEAR_RTOL * self.vscale):
            self.solver_best = max(self.solver_best, f_c)
        else:
            self.wrong += 1
            self.wrong_abscissa = max(self.wrong_abscissa, v - prob.eps)


def _objective_scale(prob: ExactProblem) -> float:
    """Typical objective change: ``sum_i |c_i| scale_i`` (linear), else ``max(|f(start)|, 1)``."""
    if prob.linear is not None:
        return float(np.sum(np.abs(prob.linear) * prob.scale)) or 1.0
    return max(abs(prob.objective(prob.start)), 1.0)


def _finish(prob: ExactProblem, found: _Search, method: str) -> ExactOptimum:
    """Best verified point, unboundedness check and status of a multi-variable search.

    Status ``"optimal"`` only when the best verified point attains, to ``CONFIRM_RTOL``, the
    best objective of the converged local solves that end next to the exactly stable feasible
    set (``_Search``; a verified local optimum of the multistart, not a global one);
    ``"feasible"`` when such a solve ended at a better point that could not be verified, or
    none ended next to the set; ``"failed"`` when no local solve converged.
    """
    verified = [x for x in found.cands if prob.verified(x)]
    best = max([prob.start, *verified], key=prob.objective)
    f_best, f_start = prob.objective(best), prob.objective(prob.start)
    sense = prob.sense
    active = _artificial_active(prob, best)
    if np.any(active):
        dist = float(np.max(np.abs(best - prob.start)))
        step = best - prob.start
        # 10x the step in the variables at the artificial bound, then along the whole ray
        far_vars = np.where(active, prob.start + 10.0 * step, best)
        tries = (("the variables at the artificial bound", far_vars),
                 ("the ray from start", prob.start + 10.0 * step))
        for what, far in tries:
            if prob.verified(far) and prob.objective(far) > f_best:
                return _result(prob, far, method, "unbounded", (
                    f"unbounded: the search reached the artificial bound |x_i - start_i| <= "
                    f"{prob.radius:.3g} (objective {sense * f_best:.6g} at distance "
                    f"{dist:.3g}); exact stability (abscissa <= -eps) and the constraints were "
                    f"verified there and at 10x the step in {what}, objective "
                    f"{sense * prob.objective(far):.6g}"))
        return _result(prob, best, method, "failed", (
            f"the artificial bound |x_i - start_i| <= {prob.radius:.3g} is active at the best "
            "verified point but 10x the step (in the bound variables, or along the ray from "
            "start) is not exactly stable or not feasible: optimum not determined (raise "
            "radius)"))
    # a cheap big-step check along the objective's ascent direction (linear objectives)
    if prob.linear is not None:
        c = prob.linear
        d = prob.scale * np.sign(c) * (np.abs(c) * prob.scale > 0)
        if np.any(d):
            d = d / np.max(np.abs(d))
            free_dir = np.all(np.where(d > 0, ~np.isfinite(prob.upper), True)
                              & np.where(d < 0, ~np.isfinite(prob.lower), True))
            if free_dir:
                near, far = prob.start + prob.radius * d, prob.start + 10 * prob.radius * d
                if prob.verified(near) and prob.verified(far):
                    return _result(prob, far, method, "unbounded", (
                        f"unbounded: exact stability (abscissa <= -eps) and the constraints "
                        f"hold at start + s*d, s = {prob.radius:.3g} and {10 * prob.radius:.3g}, "
                        f"d the scaled sign pattern of the objective; objective "
                        f"{sense * prob.objective(far):.6g}"))
    if found.wrong:
        found.notes.append(
            f"{found.wrong} converged local solve(s) ended far outside the exactly stable "
            f"feasible set (spectral abscissa up to {found.wrong_abscissa:.3g}) and were "
            f"discarded as wrong answers")
    notes = "; ".join(found.notes)
    if f_best > f_start:
        head = (f"best verified point improves the objective from {sense * f_start:.12g} to "
                f"{sense * f_best:.12g}")
    else:
        head = "no verified point better than start was found; start returned"
    if not found.converged:
        return _result(prob, best, method, "failed",
                       f"no local solve converged; {head}" + (f" ({notes})" if notes else ""))
    if not math.isfinite(found.solver_best):
        return _result(prob, best, method, "feasible", (
            f"{head}; no converged local solve ended next to the exactly stable feasible set: "
            f"the point returned is verified, its local optimality is not"
            + (f"; {notes}" if notes else "")))
    tol = CONFIRM_RTOL * (abs(found.solver_best) + _objective_scale(prob))
    f_sol = sense * found.solver_best
    if f_best >= found.solver_best - tol:
        what = ("it attains" if f_best > f_start else "start attains")
        return _result(prob, best, method, "optimal", (
            f"{head}; {what} the best converged local solve's objective {f_sol:.12g} "
            f"(rtol {CONFIRM_RTOL:g}): a verified local optimum of the multistart, not a "
            f"global certificate" + (f"; {notes}" if notes else "")))
    return _result(prob, best, method, "feasible", (
        f"{head}; a converged local solve ends at objective {f_sol:.12g}, but no verified "
        f"(exactly stable, feasible) point was found next to it: the point returned is "
        f"verified, its local optimality is not" + (f"; {notes}" if notes else "")))


# ---------------------------------------------------------------------------------------------
# Liénard–Chipart + IPOPT
# ---------------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=8)
def _generic_lienard_chipart(m: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Expr, ...]]:
    """Liénard–Chipart conditions of a generic degree-``m`` polynomial ``a0 l^m + ... + am``."""
    from ..symbolic.region import lienard_chipart

    a = sp.symbols(f"a0:{m + 1}", real=True)
    return tuple(a), tuple(lienard_chipart(list(a)))


def _shift_scale_matrix(m: int, eps: float) -> np.ndarray:
    """``T`` with ``q = T a``: coefficients (highest power first) of ``p(mu - eps)``."""
    T = np.zeros((m + 1, m + 1))
    for i in range(m + 1):
        for k in range(i + 1):
            T[i, k] = math.comb(m - k, i - k) * (-eps) ** (i - k)
    return T


def _lc_constraints(family: AffineFamily, start: np.ndarray, eps: float):
    """CasADi function ``x -> g(x)`` of normalized Liénard–Chipart conditions (``1`` at start).

    ``p(lambda) = det(lambda^2 M + lambda Kd + Kp(x))`` (SymPy, exact rational entries), shifted
    ``mu = lambda + eps`` (roots with ``Re < -eps`` iff the shifted polynomial is Hurwitz),
    frequency-scaled ``mu = omega nu`` with ``omega = (q_m / q_0)^(1/m)`` at ``start`` and divided
    by the leading coefficient; the generic Liénard–Chipart conditions are evaluated on those
    coefficients and each is divided by its (positive) value at ``start``. Constant conditions
    are dropped (positive at ``start``, hence everywhere).
    """
    import casadi as ca

    from ..symbolic.parametric import ParametricSystem, exact_number, to_casadi_matrix
    from ..symbolic.region import characteristic_polynomial

    dim, n = family.dim, family.n
    xs = sp.symbols(f"x0:{dim}", real=True)
    Kp = sp.ImmutableMatrix(n, n, lambda i, j: exact_number(float(family.K0[i, j])) + sum(
        exact_number(float(family.K[k][i, j])) * xs[k] for k in range(dim)))
    psys = ParametricSystem(family.M.tolist(), family.Kd.tolist(), Kp, xs)
    coeffs = characteristic_polynomial(psys).all_coeffs()
    m = len(coeffs) - 1
    x = ca.SX.sym("x", dim)
    a = to_casadi_matrix(sp.Matrix(coeffs), xs, x)
    q = ca.mtimes(ca.DM(_shift_scale_matrix(m, eps)), a)
    q_start = np.array(ca.Function("q", [x], [q])(start)).ravel()
    if not (q_start[0] > 0 and q_start[m] > 0):
        raise ArithmeticError("shifted characteristic polynomial not positive at start")
    omega = (q_start[m] / q_start[0]) ** (1.0 / m)
    w = ca.DM([omega ** (-i) / q_start[0] for i in range(m + 1)])
    bcoef = q * w
    asyms, conds = _generic_lienard_chipart(m)
    g = to_casadi_matrix(sp.Matrix(conds), asyms, bcoef)
    g0 = np.array(ca.Function("g", [x], [g])(start)).ravel()
    keep = [j for j in range(g.shape[0]) if ca.depends_on(g[j], x)]
    if any(not g0[j] > 0 for j in keep):
        raise ArithmeticError("a Liénard–Chipart condition is not positive at the (stable) start "
                              "(rounding near the boundary)")
    g_norm = ca.vertcat(*[g[j] / g0[j] for j in keep]) if keep else ca.SX(0, 1)
    return ca.Function("lc", [x], [g_norm]), len(keep)


def _lc_search(prob: ExactProblem, family: AffineFamily, starts: list[np.ndarray]) -> _Search:
    """IPOPT from each start; every end point repaired into a verified point next to it
    (:meth:`ExactProblem.repair`)."""
    import casadi as ca

    lc, n_cond = _lc_constraints(family, prob.start, prob.eps)
    c = np.asarray(prob.linear, dtype=np.float64)
    s = prob.scale
    z = ca.SX.sym("z", prob.dim)
    xz = ca.DM(prob.start) + ca.DM(s) * z
    cs = c * s
    f = -ca.dot(ca.DM(cs / np.sum(np.abs(cs))), z)
    g_parts, lbg, ubg = [], [], []
    if n_cond:
        g_parts.append(lc(xz))
        lbg += [LC_MARGIN] * n_cond
        ubg += [math.inf] * n_cond
    if prob.A.shape[0]:
        As = prob.A * s
        nrm = np.linalg.norm(As, axis=1)
        nrm[nrm == 0] = 1.0
        g_parts.append(ca.mtimes(ca.DM(As / nrm[:, None]), z))
        ubg += list((prob.b - prob.A @ prob.start) / nrm)
        lbg += [-math.inf] * prob.A.shape[0]
    g = ca.vertcat(*g_parts) if g_parts else ca.SX(0, 1)
    solver = ca.nlpsol("exact_lc", "ipopt", {"x": z, "f": f, "g": g}, ipopt_options(_LC_IPOPT))
    lbz = (prob.art_lower - prob.start) / s
    ubz = (prob.art_upper - prob.start) / s
    out = _Search.of(prob, starts)
    statuses = []
    for x0 in starts:
        z0 = np.clip((x0 - prob.start) / s, lbz, ubz)
        try:
            sol = solver(x0=z0, lbx=lbz, ubx=ubz, lbg=lbg, ubg=ubg)
        except RuntimeError as exc:  # pragma: no cover - IPOPT internal errors
            statuses.append(f"error: {exc}")
            continue
        status = solver.stats().get("return_status", "?")
        statuses.append(status)
        out.add(prob, prob.start + s * np.array(sol["x"]).ravel(), x0, status in IPOPT_SUCCESS)
    out.notes.append(f"{n_cond} Liénard–Chipart condition(s) >= {LC_MARGIN:g} (normalized), "
                     f"IPOPT from {len(starts)} start(s): {', '.join(sorted(set(statuses)))}")
    return out


# ---------------------------------------------------------------------------------------------
# derivative-free search on the spectral abscissa
# ---------------------------------------------------------------------------------------------
def _df_search(prob: ExactProblem, starts: list[np.ndarray], maxiter: int | None = None
               ) -> _Search:
    """COBYLA (``-(abscissa + eps) >= 0`` and linear constraints), Nelder–Mead with a penalty
    when COBYLA fails; every end point repaired into a verified point next to it
    (:meth:`ExactProblem.repair`)."""
    s = prob.scale
    v0 = prob.value(prob.start)
    vscale = max(abs(v0 - prob.eps), abs(v0), prob.eps, 1e-12)
    f0 = prob.objective(prob.start)
    fscale = max(abs(f0), 1.0) if prob.linear is None else float(np.sum(np.abs(prob.linear) * s))
    fscale = fscale or 1.0
    lbz = (prob.art_lower - prob.start) / s
    ubz = (prob.art_upper - prob.start) / s
    maxiter = maxiter or 400 * (prob.dim + 1)

    def x_of(z: np.ndarray) -> np.ndarray:
        return prob.start + s * np.asarray(z, dtype=np.float64)

    def fobj(z: np.ndarray) -> float:
        return -prob.objective(x_of(z)) / fscale

    def stab(z: np.ndarray) -> float:
        v = prob.value(x_of(z))
        return -(v / vscale) if math.isfinite(v) else -1e6

    cons: list[dict[str, Any]] = [{"type": "ineq", "fun": stab}]
    if prob.A.shape[0]:
        As = prob.A * s
        nrm = np.linalg.norm(As, axis=1)
        nrm[nrm == 0] = 1.0
        rhs = (prob.b - prob.A @ prob.start) / nrm
        An = As / nrm[:, None]
        cons.append({"type": "ineq", "fun": lambda z: rhs - An @ z})
    if prob.nonlinear is not None:
        g_scale = np.maximum(np.abs(prob.constraint_values(prob.start)), 1e-8)
        g_scale[~np.isfinite(g_scale)] = 1.0

        def g_user(z: np.ndarray) -> np.ndarray:
            g = prob.constraint_values(x_of(z))
            g = np.where(np.isfinite(g), g, 1e6)
            return -(g / g_scale) if g.shape == g_scale.shape else -g

        cons.append({"type": "ineq", "fun": g_user})
    bounds = Bounds(lbz, ubz)

    def penalized(z: np.ndarray) -> float:
        x = x_of(z)
        viol = max(0.0, -stab(z))
        if prob.A.shape[0]:
            viol += float(np.sum(np.maximum(prob.A @ x - prob.b, 0.0)))
        if prob.nonlinear is not None:
            g = prob.constraint_values(x)
            viol += float(np.sum(np.where(np.isfinite(g), np.maximum(g, 0.0), 1e6)))
        return fobj(z) + 1e3 * viol

    out, statuses = _Search.of(prob, starts), []
    for x0 in starts:
        z0 = np.clip((x0 - prob.start) / s, lbz, ubz)
        res = None
        try:
            res = minimize(fobj, z0, method="COBYLA", constraints=cons, bounds=bounds,
                           options={"rhobeg": 0.1, "tol": 1e-10, "maxiter": maxiter})
            ok = bool(res.success)
            statuses.append("cobyla: " + ("success" if ok else str(res.message)))
        except (ValueError, RuntimeError) as exc:  # pragma: no cover - defensive
            ok = False
            statuses.append(f"cobyla error: {exc}")
        if not ok:
            res = minimize(penalized, z0 if res is None else res.x, method="Nelder-Mead",
                           bounds=bounds, options={"xatol": 1e-10, "fatol": 1e-12,
                                                   "maxiter": maxiter})
            ok = bool(res.success)
            statuses.append("nelder-mead: " + ("success" if ok else str(res.message)))
        if res is None:
            continue
        out.add(prob, x_of(res.x), x0, ok)
    out.notes.append(f"derivative-free from {len(starts)} start(s): "
                     + ", ".join(sorted(set(statuses))))
    return out


# ---------------------------------------------------------------------------------------------
# affine families
# ---------------------------------------------------------------------------------------------
def _variable_scale(family: AffineFamily, start: np.ndarray, lower: np.ndarray,
                    upper: np.ndarray) -> np.ndarray:
    """Typical change of ``x_i``: ``||Kp(start)|| / ||K_i||``, capped by a finite box width."""
    ref = float(np.linalg.norm(family.Kp(start))) or float(np.linalg.norm(family.Kd)) or 1.0
    s = np.array([ref / (float(np.linalg.norm(Ki)) or 1.0) for Ki in family.K])
    width = upper - lower
    s = np.where(np.isfinite(width) & (width > 0), np.minimum(s, width), s)
    return np.where(s > 0, s, 1.0)


def _linear_rows(constraints: LinearConstraints, dim: int) -> tuple[np.ndarray, np.ndarray]:
    if constraints.A is None:
        return np.zeros((0, dim)), np.zeros(0)
    return (np.atleast_2d(np.asarray(constraints.A, dtype=np.float64)),
            np.atleast_1d(np.asarray(constraints.b, dtype=np.float64)))


def _bounds_arrays(lower: Any, upper: Any, dim: int) -> tuple[np.ndarray, np.ndarray]:
    lo = np.full(dim, -np.inf) if lower is None else np.asarray(lower, dtype=np.float64).copy()
    hi = np.full(dim, np.inf) if upper is None else np.asarray(upper, dtype=np.float64).copy()
    if lo.shape != (dim,) or hi.shape != (dim,):
        raise ValueError(f"bounds must have shape ({dim},)")
    lo[np.isnan(lo)] = -np.inf
    hi[np.isnan(hi)] = np.inf
    return lo, hi


def _exact_1d(prob: ExactProblem, n_grid: int, xtol: float) -> ExactOptimum:
    """One variable: bracket + Brent along ``x`` in the objective's ascent direction."""
    c = float(prob.linear[0])
    x0 = float(prob.start[0])
    # the feasible interval from the box and A x <= b
    lo, hi = float(prob.lower[0]), float(prob.upper[0])
    for a_j, b_j in zip(prob.A[:, 0], prob.b, strict=True):
        if a_j > 0:
            hi = min(hi, b_j / a_j)
        elif a_j < 0:
            lo = max(lo, b_j / a_j)
    end = hi if c > 0 else lo
    sgn = 1.0 if c > 0 else -1.0

    def value(t: float) -> float:
        return prob.value(np.array([t]))

    if math.isfinite(end):
        res = _march(value, x0, end, n_grid, xtol)
        if res.bracket is None:
            return _result(prob, np.array([res.t]), METHOD_BRACKET, "optimal",
                           f"stable up to the bound x = {end:.15g} ({n_grid}-point grid)")
    else:
        # decades: [x0, x0 + s], [x0 + s, x0 + 10 s], ... up to 10 * radius
        reach, step, res = x0, float(prob.scale[0]), None
        limit = 10.0 * prob.radius
        while True:
            nxt = x0 + sgn * min(step, limit)
            res = _march(value, reach, nxt, n_grid, xtol)
            if res.bracket is not None or step >= limit:
                break
            reach, step = nxt, step * 10.0
        if res.bracket is None:
            return _result(prob, np.array([res.t]), METHOD_BRACKET, "unbounded", (
                f"unbounded: exactly stable (abscissa <= -eps) on decade grids of {n_grid} "
                f"points from {x0:g} to {res.t:.6g} (10x the bound {prob.radius:.3g}); "
                f"objective {c * res.t:.6g}"))
    assert res.grid_bracket is not None and res.bracket is not None
    msg = (f"first crossing of spectral abscissa = -eps on the grid in "
           f"{_fmt_bracket(res.grid_bracket)}, refined by Brent (xtol {xtol:g}) to "
           f"{_fmt_bracket(res.bracket)}")
    return _result(prob, np.array([res.t]), METHOD_BRACKET, "optimal", msg, res.bracket)


def exact_optimum(
    family: AffineFamily,
    objective: Sequence[float],
    constraints: LinearConstraints | None = None,
    *,
    start: Sequence[float],
    eps: float = 1e-9,
    algorithm: str = "auto",
    method: str | None = None,
    n_starts: int = 5,
    seed: int = 0,
    radius: float | None = None,
    n_grid: int = 201,
    xtol: float = 1e-12,
) -> ExactOptimum:
    """Maximize ``objective^T x`` subject to the constraints and exact stability of ``family(x)``.

    Parameters
    ----------
    family : AffineFamily
        ``Kp(x) = K0 + sum_i x_i K_i`` with fixed ``M``, ``Kd``.
    objective : array_like, shape (dim,)
        ``c`` of the linear objective ``c^T x`` (maximized).
    constraints : LinearConstraints, optional
        Box and/or ``A x <= b`` (default: none).
    start : array_like, shape (dim,)
        A feasible, exactly stable point (``spectral_abscissa <= -eps``); in practice the
        criterion optimum's certified point (criterion-certified implies stable). The result is
        never worse than ``start``.
    eps : float
        Stability margin: ``spectral_abscissa <= -eps``.
    algorithm : {"auto", "bracket", "lienard-chipart", "derivative-free"}
        ``"auto"``: ``"bracket"`` for one variable, ``"lienard-chipart"`` for
        ``n <= LIENARD_CHIPART_MAX_N`` degrees of freedom, ``"derivative-free"`` otherwise or
        when the Liénard–Chipart search fails (raises, e.g. on rounding at a start near the
        boundary, or no IPOPT run converges).
    method : str, optional
        Deprecated former name of ``algorithm``.
    n_starts : int
        Local searches: ``start`` plus ``n_starts - 1`` random verified feasible points (drawn in
        the box, or ``start +- scale`` where unbounded).
    seed : int
        Seed of the random starts.
    radius : float, optional
        Artificial bound ``|x_i - start_i| <= radius`` on the variables without a finite box
        (default ``1e6 * max(1, max|start|, max scale)``). A verified point at ten times the
        step to that bound gives status ``"unbounded"``.
    n_grid, xtol : int, float
        Grid and Brent tolerance of the one-variable search (as in :func:`exact_max_scale`).

    Returns
    -------
    ExactOptimum
        Every returned ``x`` is verified: within the constraints (to ``1e-12`` relative) and
        ``spectral_abscissa(family.at(x)) <= -eps``. ``"optimal"``: one variable, the first
        crossing of ``-eps`` from ``start`` (grid + Brent); several variables, the best verified
        point attains the best converged local solve's objective (to ``CONFIRM_RTOL``): a
        verified local optimum of the multistart, not a global one. ``"feasible"``: a local
        solve converged to a better point that could not be verified; the best verified point
        is returned, without a claim of optimality. ``"unbounded"``: a verified feasible point
        far along a ray (the message says which points were checked). ``"failed"``: ``start``
        is infeasible or not exactly stable (``x = None``), or no local solve converged (``x``
        = the best verified point, at least ``start``).
    """
    method = renamed_keyword("exact_optimum", "method", "algorithm", method, algorithm)
    if method not in _METHODS:
        raise ValueError(f"unknown algorithm {method!r}; choose from {', '.join(_METHODS)}")
    eps = _check_eps(eps)
    family.require_fixed_damping("exact_optimum")  # the loss constraints use family.Kd
    dim = family.dim
    c = np.asarray(objective, dtype=np.float64).reshape(-1)
    if c.shape != (dim,) or not np.all(np.isfinite(c)):
        raise ValueError(f"objective must be {dim} finite number(s) (got {objective!r})")
    x0 = np.asarray(start, dtype=np.float64).reshape(-1)
    if x0.shape != (dim,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"start must be {dim} finite number(s) (got {start!r})")
    constraints = LinearConstraints() if constraints is None else constraints
    constraints.check(dim)
    lower, upper = _bounds_arrays(constraints.lower, constraints.upper, dim)
    A, b = _linear_rows(constraints, dim)
    scale = _variable_scale(family, x0, lower, upper)
    if radius is None:
        radius = RADIUS_FACTOR * max(1.0, float(np.max(np.abs(x0))), float(np.max(scale)))
    prob = ExactProblem(dim, x0, eps, stability_margin(family.at, eps), lambda x: float(c @ x),
                        lower, upper, A, b, scale, float(radius), c)
    name = {"bracket": METHOD_BRACKET, "lienard-chipart": METHOD_LIENARD_CHIPART,
            "derivative-free": METHOD_DERIVATIVE_FREE}
    chosen = method
    if method == "auto":
        chosen = ("bracket" if dim == 1 else "lienard-chipart"
                  if family.n <= LIENARD_CHIPART_MAX_N else "derivative-free")
    if chosen == "bracket" and dim != 1:
        raise ValueError(f"algorithm 'bracket' needs one design variable (got {dim})")
    if not prob.feasible(x0):
        return _result(prob, None, name[chosen], "failed",
                       "start violates the constraints; no search done")
    v0 = prob.value(x0)
    if not v0 <= 0.0:
        return _result(prob, None, name[chosen], "failed", (
            f"start is not exactly stable with margin eps = {eps:g} (spectral abscissa "
            f"{v0 - eps:.6g}); no search done"))
    if not np.any(c):
        return _result(prob, x0, name[chosen], "optimal", "zero objective: start returned")
    if chosen == "bracket":
        return _exact_1d(prob, n_grid, xtol)

    rng = np.random.default_rng(seed)
    starts = [x0, *_random_starts(prob, max(n_starts - 1, 0), rng)]
    notes: list[str] = []
    if chosen == "lienard-chipart":
        try:
            found = _lc_search(prob, family, starts)
        except Exception as exc:  # any failure of the symbolic / IPOPT path
            found = _Search(notes=[f"Liénard–Chipart search failed "
                                   f"({type(exc).__name__}: {exc})"])
        if found.converged or method != "auto":
            return _finish(prob, found, METHOD_LIENARD_CHIPART)
        notes = [*found.notes, "falling back to the derivative-free search"]
    found = _df_search(prob, starts)
    found.notes[:0] = notes
    return _finish(prob, found, METHOD_DERIVATIVE_FREE)


# ---------------------------------------------------------------------------------------------
# general parametrizations
# ---------------------------------------------------------------------------------------------
def exact_optimum_nonlinear(
    make_system: Callable[[np.ndarray], System],
    objective_fn: Callable[[np.ndarray], float],
    lb: Sequence[float],
    ub: Sequence[float],
    *,
    start: Sequence[float] | None,
    constraints: Callable[[np.ndarray], Any] | None = None,
    eps: float = 1e-9,
    n_starts: int = 5,
    seed: int = 0,
    radius: float | None = None,
    minimize: bool = False,
) -> ExactOptimum:
    """Maximize (``minimize=True``: minimize) ``objective_fn(p)`` within ``lb <= p <= ub``
    subject to exact stability.

    Derivative-free: COBYLA with the constraint ``-(spectral_abscissa + eps) >= 0`` (scaled) and
    the bounds, falling back to Nelder–Mead on a penalized objective when COBYLA does not report
    success; from ``start`` and ``n_starts - 1`` random verified points in the bounds. Each
    candidate is verified (``spectral_abscissa <= -eps``, bounds) or pulled back along the
    segment toward ``start`` to the nearest verified point; the best verified point is returned,
    never worse than ``start``. Systems that fail validation (``ModelError``) count as unstable.

    Parameters
    ----------
    make_system : callable
        ``p (ndarray) -> System``.
    objective_fn : callable
        ``p -> float``, maximized.
    lb, ub : array_like
        Bounds (``-inf`` / ``inf`` allowed; then the artificial bound ``radius`` applies).
    start : array_like or None
        An exactly stable point within the bounds and constraints (``None``: status
        ``"failed"``, nothing to start from).
    constraints : callable, optional
        ``p -> g(p)`` (array), feasible where every ``g_i(p) <= 0``; COBYLA constraints (scaled
        by ``|g(start)|``), enforced on every returned point (``g <= 1e-12``).
    eps, n_starts, seed, radius
        As in :func:`exact_optimum`.
    minimize : bool
        Minimize ``objective_fn`` instead (``objective`` and the messages in its own sign).

    Returns
    -------
    ExactOptimum
        ``method = "derivative-free"``; statuses as in :func:`exact_optimum` (``"unbounded"``
        only when the best point sits on an artificial bound and 10x the step is verified too).
    """
    eps = _check_eps(eps)
    if start is None:
        return ExactOptimum(None, math.nan, METHOD_DERIVATIVE_FREE, "failed", math.nan, eps,
                            None, "no start point given; no search done")
    x0 = np.asarray(start, dtype=np.float64).reshape(-1)
    dim = x0.size
    lower, upper = _bounds_arrays(lb, ub, dim)
    if np.any(lower > upper):
        raise ValueError("lb exceeds ub: the box is empty")
    width = upper - lower
    scale = np.where(np.isfinite(width) & (width > 0), 0.5 * width, np.maximum(np.abs(x0), 1.0))
    if radius is None:
        radius = RADIUS_FACTOR * max(1.0, float(np.max(np.abs(x0))), float(np.max(scale)))

    sense = -1.0 if minimize else 1.0

    def objective(x: np.ndarray) -> float:  # maximized
        return sense * float(objective_fn(np.asarray(x, dtype=np.float64)))

    value = stability_margin(lambda p: make_system(np.asarray(p, dtype=float)), eps)
    prob = ExactProblem(dim, x0, eps, value, objective, lower, upper, np.zeros((0, dim)),
                        np.zeros(0), scale, float(radius), None, constraints, sense)
    if not prob.feasible(x0):
        return _result(prob, None, METHOD_DERIVATIVE_FREE, "failed",
                       "start is outside the bounds or violates the constraints; no search done")
    v0 = prob.value(x0)
    if not v0 <= 0.0:
        return _result(prob, None, METHOD_DERIVATIVE_FREE, "failed", (
            f"start is not exactly stable with margin eps = {eps:g} (spectral abscissa "
            f"{v0 - eps:.6g}); no search done"))
    rng = np.random.default_rng(seed)
    starts = [x0, *_random_starts(prob, max(n_starts - 1, 0), rng)]
    return _finish(prob, _df_search(prob, starts), METHOD_DERIVATIVE_FREE)
