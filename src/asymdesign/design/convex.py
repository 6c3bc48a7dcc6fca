"""Convex stability design with cvxpy and Clarabel
(docs/theory.md, "Convexity of the certified set").

Convexity theorem. Fix ``M = L L^T`` and ``Kd = R R^T`` and let ``Kp(x) = K0 + sum_i x_i K_i``.
With ``X~ = L^{-1} X L^{-T}`` and ``X^ = R^{-1} X R^{-T}`` the two certificates of
docs/theory.md, "Certificates" are::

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
    ``min cost^T y`` with ``Kd(y) = Kd0 + sum_j y_j D_j`` through the LMI forms of
    docs/theory.md, "Design by optimization";
    with design directions in ``Kp`` too the problem is bilinear and is solved by a level search
    (:mod:`asymdesign.design.damping`, re-exported here).

The whitened expressions and the solver call are shared with ``min_damping`` in
:mod:`asymdesign.design.conic` (re-exported here).

The solver's optimum lies on the criterion boundary, where the core certificate is (rightly)
inconclusive: every result is re-verified by :func:`asymdesign.certify` at a point backed off
toward a certified interior point (:func:`asymdesign.design.verify.back_off`), independent of the
solver's claim.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import cvxpy as cp
import numpy as np

from ..criteria import certify
from ..exact import spectral_abscissa
from ..system import System
from .conic import (
    EXACT_EPS,
    SOLVER,
    SOLVER_OPTIONS,
    ConicSolve,
    WhitenedFamily,
    affine_matrix,
    checked_constraints,
    checked_vector,
    clip_to_bounds,
    criterion_constraints,
    failed_result,
    linear_constraints,
    solve_conic,
    verified_point,
    whiten_family,
)
from .damping import (
    LEVEL_CAP,
    LEVEL_GRID,
    LMI_MARGIN,
    PD_FLOOR,
    REF_MARGIN,
    REF_MARGINS,
    min_damping,
)
from .exact import exact_optimum
from .family import AffineFamily, LinearConstraints
from .finish import attach_exact
from .forms import PROOF_DESIGN_METHODS, design_method
from .proved import max_parameter_proved
from .result import DesignResult, ExactOptimum

__all__ = [
    "EMPTY_TOL",
    "EXACT_EPS",
    "LEVEL_CAP",
    "LEVEL_GRID",
    "LMI_MARGIN",
    "PD_FLOOR",
    "REF_MARGIN",
    "REF_MARGINS",
    "SOLVER_OPTIONS",
    "WhitenedFamily",
    "affine_matrix",
    "criterion_constraints",
    "linear_constraints",
    "max_asymmetry",
    "max_parameter",
    "min_damping",
    "whiten_family",
]
#: A maximal relative criterion margin below ``EMPTY_TOL`` means "certified nowhere".
EMPTY_TOL = 1e-9


# ---------------------------------------------------------------------------------------------
# max_parameter
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Reference:
    x: np.ndarray | None
    margin: float
    solve: ConicSolve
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
    solve = solve_conic(prob)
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
    solve = solve_conic(prob)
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
    x = clip_to_bounds(cons, _interior(wf, cons, method, ref))
    cert = certify(family.at(x), method, input_error=family.input_error(x))
    if cert.certified and (cons is None or cons.satisfied(x)):
        return replace(ref, x=x)
    empty = replace(ref.solve, status="infeasible")
    return _Reference(None, ref.margin, empty, "the largest criterion margin is at rounding level"
                      f" ({ref.margin:.3g}) and its point is not certified ({cert.reason}): "
                      "the criterion certifies no point of the constraints")


def _check_reference(family: AffineFamily, x_ref: Any, cons: LinearConstraints | None,
                     method: str) -> np.ndarray:
    x_ref = checked_vector("x_ref", x_ref, family.dim)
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
                  exact: bool = True, eps: float = EXACT_EPS,
                  time_budget: float | None = None) -> DesignResult:
    """Maximize ``c^T x`` over the certified set of an affine family (one conic program), or
    over the segments proved by Lyapunov certificates (``method="lyapunov"``).

    .. math::

        \\max_x\\; c^T x \\quad \\text{s.t.}\\quad
        \\sigma_{\\max}(K_a^\\wedge(x)) \\le \\sqrt{\\lambda_{\\min}(\\tilde K_s(x))}
        \\;(\\text{damping-weighted}),\\qquad A x \\le b,\\; l \\le x \\le u

    (Theorem 1: ``sigma_max(Ka~(x)) <= beta sqrt(lambda_min(Ks~(x)))``),
    docs/theory.md, "Convexity of the certified set".

    Parameters
    ----------
    family : AffineFamily
        Fixed ``M``, ``Kd``; ``Kp(x) = K0 + sum_i x_i K_i``.
    objective : sequence of float
        ``c``, one entry per design variable.
    constraints : LinearConstraints, optional
    method : {"damping_weighted", "shapiro", "best", "lyapunov"}
        ``"best"`` is ``"damping_weighted"`` (its certified set contains Theorem 1's).
        ``"lyapunov"`` (one variable only; the damping may vary): the largest value such that
        the whole segment from ``x_ref`` is proved, piece by piece, by
        :func:`asymdesign.proofs.certify_interval` up to the exact crossing or the constraint
        (:func:`asymdesign.design.proved.max_parameter_proved`; docs/theory.md, "Proofs over
        parameter sets").
    x_ref : sequence of float, optional
        A certified point inside the constraints to back off toward; by default the
        max-margin point (:func:`_max_margin`), moved strictly inside the linear constraints.
        For ``"lyapunov"``: the start of the proved segment (default the end of the feasible
        interval opposite the objective when finite, else 0).
    exact : bool
        Also solve the problem under exact stability (``asymdesign.design.exact``), if present.
    eps : float
        Exact-stability threshold: spectral abscissa ``<= -eps``.
    time_budget : float, optional
        Seconds allowed to the interval proof (``"lyapunov"`` only).

    Returns
    -------
    DesignResult
        ``x``: the solver's optimum (on the criterion boundary); ``certified_x``: a point backed
        off toward ``x_ref`` that the core certifies and that satisfies the constraints exactly.
        ``status`` ``"infeasible"`` when the strict criterion holds nowhere in the constraints,
        ``"unbounded"`` when ``c^T x`` is unbounded on the certified set. For ``"lyapunov"``
        see :func:`asymdesign.design.proved.max_parameter_proved`.

    Raises
    ------
    ModelError
        ``"lyapunov"`` with several variables (use :func:`asymdesign.proofs.certify_box`); a
        varying damping with a criterion; bad shapes.
    """
    method = design_method(method, proofs=True)
    if method in PROOF_DESIGN_METHODS:
        return max_parameter_proved(family, objective, constraints, x_ref=x_ref, exact=exact,
                                    eps=eps, time_budget=time_budget)
    family.require_fixed_damping("max_parameter")
    c = checked_vector("objective", objective, family.dim)
    constraints = checked_constraints(constraints, family.dim)
    if x_ref is None:
        ref = _reference(family, whiten_family(family), constraints, method)
        if ref.x is None:
            return failed_result("max_parameter", method, ref.solve, family.names, ref.message)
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
    solve = solve_conic(prob)
    if solve.status != "optimal":
        return failed_result("max_parameter", method, solve, family.names, extra=extra)
    x_opt = clip_to_bounds(constraints, x.value)
    cx, cert, message = verified_point(family.at, constraints, x_opt, x_ref, method,
                                       family.input_error)
    message = message if cx is not None else "no certified point found between x and x_ref"
    return DesignResult(
        "max_parameter", method, "optimal", x_opt, float(c @ x_opt), cx, cert,
        math.nan if cx is None else float(c @ cx), SOLVER, solve.solver_status, solve.time,
        solve.iterations, message=message, names=tuple(family.names), extra=extra)


# ---------------------------------------------------------------------------------------------
# max_asymmetry
# ---------------------------------------------------------------------------------------------
def max_asymmetry(system: System, direction: Any = None, *, method: str = "damping_weighted",
                  exact: bool = True, eps: float = EXACT_EPS) -> DesignResult:
    """Largest ``t >= 0`` such that ``Kp(t) = Ks + t D`` is certified.

    For ``D = Ka`` (the default) both criteria scale as ``ratio(t) = t ratio(1)``, so the optimum
    is ``Certificate.admissible_scale = 1/ratio`` (docs/theory.md, "Reported figures"); ``D`` may be
    any matrix (a symmetric part changes ``alpha`` too, the family stays affine). ``Ka = 0`` or
    ``D = 0``: status ``"unbounded"``; ``Ks`` not positive definite on ``t >= 0``: ``"infeasible"``.
    ``exact=True`` also computes the exact-stability counterpart (``asymdesign.design.exact``).
    ``method="lyapunov"``: the largest ``t`` with the whole ``[0, t]`` proved by Lyapunov
    certificates over pieces (:func:`max_parameter`).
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
