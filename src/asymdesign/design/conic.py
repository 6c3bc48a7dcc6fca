"""The conic machinery of the convex designs: whitened affine expressions and the one solver call.

Fix ``M = L L^T`` and ``Kd = R R^T`` and let ``Kp(x) = K0 + sum_i x_i K_i``. With
``X~ = L^{-1} X L^{-T}`` and ``X^ = R^{-1} X R^{-T}`` the certificates are DCP constraints in
``x`` (:mod:`asymdesign.design.convex`): :class:`WhitenedFamily` holds the normalized constant
coefficients, :func:`criterion_constraints` and :func:`linear_constraints` build the cvxpy
constraints, :func:`solve_conic` is the only place where a design calls a conic solver (Clarabel)
and maps its status, and :func:`verified_point` backs an optimum off to a certified point inside
the linear constraints (:mod:`asymdesign.design.finish`). Shared by
:mod:`asymdesign.design.convex` (``max_parameter``, ``max_asymmetry``) and
:mod:`asymdesign.design.damping` (``min_damping``).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from ..criteria import invariants
from ..errors import ModelError
from ..system import System, congruence_solve
from .family import AffineFamily, LinearConstraints
from .finish import certified_toward, constrained
from .forms import design_form, design_method
from .result import DesignResult

__all__ = [
    "EXACT_EPS",
    "SOLVER",
    "SOLVER_OPTIONS",
    "STATUS_MAP",
    "ConicSolve",
    "WhitenedFamily",
    "affine_matrix",
    "checked_constraints",
    "checked_vector",
    "clip_to_bounds",
    "criterion_constraints",
    "failed_result",
    "is_solver_panic",
    "linear_constraints",
    "skew",
    "solve_conic",
    "sym",
    "verified_point",
    "whiten_family",
    "within_constraints",
]

#: Clarabel options: tighter than the defaults (1e-8) so optima match closed forms to ~1e-9.
SOLVER_OPTIONS: dict[str, Any] = {
    "tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10, "max_iter": 400,
}
#: Default exact-stability threshold (spectral abscissa ``<= -eps``) of the exact counterpart.
EXACT_EPS = 1e-9
#: The conic solver of the designs.
SOLVER = "CLARABEL"


# ---------------------------------------------------------------------------------------------
# whitened affine expressions
# ---------------------------------------------------------------------------------------------
def sym(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X + X.T)


def skew(X: np.ndarray) -> np.ndarray:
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
        ``lambda_min(D~)`` of the symmetric damping ``D`` (constant: ``M`` and ``Kd`` are
        fixed).
    scale : float
        ``c``.
    gyro : float
        ``delta / c`` with ``delta = ||L^{-1} G L^{-T}||_2`` the mass-whitened norm of a fixed
        gyroscopic part ``G`` of the damping (0 without one; docs/theory.md, "Gyroscopic
        systems"). :func:`criterion_constraints` then asks ``s^2 + gyro s <= lambda_min``
        (``s`` the normalized left-hand side), a convex inner form of the gyroscopic criteria.
    """

    ks: tuple[np.ndarray, ...]
    ka: tuple[np.ndarray, ...]
    ka_d: tuple[np.ndarray, ...]
    beta: float
    scale: float
    gyro: float = 0.0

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
    cone uniformly, so the blocks should be of order one). A gyroscopic damping ``Kd = D + G``
    is whitened by the Cholesky factor of ``D`` (``System.chol_Kd``) and its ``G`` enters as
    :attr:`WhitenedFamily.gyro`.
    """
    family.require_fixed_damping("whiten_family")
    base = family.at(np.zeros(family.dim))
    if not base.damping_definite:
        raise ModelError("Kd is only positive semidefinite (beta = 0): no certificate criterion "
                         "applies at any x, so there is no certified design; add damping (see "
                         "min_damping) or decide stability by the exact references")
    L, R = base.chol_M, base.chol_Kd
    mats = (family.K0, *family.K)
    ks = [sym(congruence_solve(L, sym(K))) for K in mats]
    ka = [skew(congruence_solve(L, skew(K))) for K in mats]
    ka_d = [skew(congruence_solve(R, skew(K))) for K in mats]
    inv = invariants(base)
    beta = inv.beta
    norms = [float(np.linalg.norm(S, 2)) for S in ks]
    c2 = norms[0] if norms[0] > 0 else max(norms)
    if x_ref is not None:
        alpha_ref = float(np.linalg.eigvalsh(ks[0] + np.tensordot(x_ref, ks[1:], axes=1))[0])
        c2 = alpha_ref if alpha_ref > 0 else c2
    c = math.sqrt(c2) if c2 > 0 else 1.0
    # the upper end of delta's interval: the design's convex form is then an inner one
    gyro = (inv.delta + inv.err_delta) / c if base.gyroscopic else 0.0
    if not math.isfinite(gyro):
        raise ModelError("whiten_family: the gyroscopic part of Kd has no finite bound "
                         "(delta out of range): no convex design")
    return WhitenedFamily(tuple(S / c**2 for S in ks), tuple(A / (beta * c) for A in ka),
                          tuple(A / c for A in ka_d), beta, c, gyro)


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
    (docs/theory.md, "Certificates"; docs/theory.md, "Convexity of the certified set"), in the
    normalized form of :class:`WhitenedFamily` with the relative ``margin`` added to the left-hand
    side. ``margin = 0`` gives the closure of the certified set.

    With a fixed gyroscopic part ``G`` of the damping (``wf.gyro = delta / c > 0``) the
    criteria are those of docs/theory.md, "Gyroscopic systems" with ``alpha`` replaced by
    ``alpha - delta r``; taking ``r = gamma_d`` (damping-weighted) or ``r = gamma / beta``
    (Theorem 1), i.e. the upper end of ``r = min(gamma / beta, gamma_d)``, both read
    ``s^2 + g s < lambda`` in normalized terms (``s`` the left-hand side above, ``g = wf.gyro``,
    ``lambda = lambda_min(ks(x))``), i.e. ``s + g/2 < sqrt(lambda + g^2/4)``: still DCP and
    convex in ``x`` (a nondecreasing convex function of the convex ``s`` against a concave
    right-hand side), and an inner form of the certificate's own condition (which uses the
    smaller ``r``). The design's points are certified by :func:`asymdesign.certify` in any case.
    """
    wf = family if isinstance(family, WhitenedFamily) else whiten_family(family)
    ks = affine_matrix(wf.ks, x)
    half = 0.5 * wf.gyro
    if half > 0.0:
        root = cp.sqrt(cp.lambda_min(0.5 * (ks + ks.T)) + half * half) - half
    else:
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
class ConicSolve:
    """One conic solve: mapped status, the solver's own status, wall time and iterations."""

    status: str
    solver_status: str
    time: float
    iterations: int | None
    message: str


STATUS_MAP = {cp.OPTIMAL: "optimal", cp.OPTIMAL_INACCURATE: "optimal",
               cp.INFEASIBLE: "infeasible", cp.UNBOUNDED: "unbounded"}


def is_solver_panic(exc: BaseException) -> bool:
    """Whether ``exc`` is a Rust panic raised through pyo3 (``pyo3_runtime.PanicException``).

    pyo3 derives ``PanicException`` from :class:`BaseException` (so that ``except Exception``
    does not swallow it) and creates the class at run time, so it cannot be imported: it is
    recognized by name and module anywhere in the exception's MRO. ``KeyboardInterrupt``,
    ``SystemExit`` and every other ``BaseException`` are not panics.
    """
    return any(cls.__name__ == "PanicException" and cls.__module__ == "pyo3_runtime"
               for cls in type(exc).__mro__)


def solve_conic(problem: cp.Problem) -> ConicSolve:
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
            problem.solve(solver=SOLVER, **SOLVER_OPTIONS)
    except cp.error.SolverError as exc:
        return ConicSolve("failed", "solver_error", time.perf_counter() - start, None,
                          f"Clarabel failed: {exc}")
    except BaseException as exc:  # a pyo3 panic is no Exception; everything else propagates
        if not is_solver_panic(exc):
            raise
        return ConicSolve("failed", "solver_panic", time.perf_counter() - start, None,
                          f"Clarabel panicked: {exc}")
    elapsed = time.perf_counter() - start
    stats = problem.solver_stats
    iters = None if stats is None or stats.num_iters is None else int(stats.num_iters)
    status = STATUS_MAP.get(problem.status, "failed")
    msg = "" if status != "failed" else f"solver status {problem.status!r}"
    return ConicSolve(status, str(problem.status), elapsed, iters, msg)


def checked_vector(name: str, value: Any, dim: int) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=np.float64))
    if arr.shape != (dim,) or not np.all(np.isfinite(arr)):
        raise ModelError(f"{name} must be {dim} finite number(s) (got shape {arr.shape})")
    return arr


def failed_result(problem: str, method: str, solve: ConicSolve, names: Sequence[str],
                  message: str = "", extra: dict[str, Any] | None = None) -> DesignResult:
    """A result without optimum (status infeasible, unbounded or failed): ``x = None``."""
    return DesignResult(problem, method, solve.status, None, math.nan, None, None, math.nan,
                        SOLVER, solve.solver_status, solve.time, solve.iterations,
                        message=message or solve.message, names=tuple(names),
                        extra=extra or {})


def within_constraints(make: Callable[[np.ndarray], System],
                       constraints: LinearConstraints | None,
                       tol: float = 0.0) -> Callable[[np.ndarray], System]:
    """``make`` that refuses points violating the linear constraints (for :func:`back_off`)."""
    def feasible(z: np.ndarray) -> bool:
        return constraints is None or constraints.satisfied(z, tol=tol)

    return constrained(make, feasible, "the linear constraints")


def checked_constraints(constraints: LinearConstraints | None, dim: int
                        ) -> LinearConstraints | None:
    """Shapes checked against ``dim`` (``LinearConstraints`` normalizes its arrays itself)."""
    if constraints is not None:
        constraints.check(dim)
    return constraints


def clip_to_bounds(constraints: LinearConstraints | None, x: np.ndarray) -> np.ndarray:
    """``x`` clipped into the bounds (the solver may overshoot them by its tolerance)."""
    x = np.asarray(x, dtype=np.float64)
    if constraints is None:
        return x
    lo = -np.inf if constraints.lower is None else np.asarray(constraints.lower, np.float64)
    hi = np.inf if constraints.upper is None else np.asarray(constraints.upper, np.float64)
    return np.clip(x, lo, hi)


def verified_point(make: Callable[[np.ndarray], System], constraints: LinearConstraints | None,
                   x_opt: np.ndarray, x_ref: np.ndarray | None, method: str,
                   input_error: Callable[[np.ndarray], Any] | None = None):
    """:func:`back_off` inside the constraints: exactly, else to ``LinearConstraints`` tolerance.

    Returns ``(point, certificate, note)``; the second pass only matters for constraints
    without strict interior (equalities written as two inequalities).
    """
    for tol, note in ((0.0, ""), (1e-9, "certified point satisfies A x <= b to 1e-9 only")):
        found = certified_toward(within_constraints(make, constraints, tol), x_opt, [x_ref], method,
                                 input_error)
        if found:
            _, cx, cert = found[0]
            return cx, cert, note
        if constraints is None:
            break
    return None, None, ""
