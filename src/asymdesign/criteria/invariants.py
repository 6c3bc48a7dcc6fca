"""The certificate figures ``alpha, beta, gamma, gamma_d`` of a system with proved error bounds.

``alpha = lambda_min(Ks, M)``, ``beta = lambda_min(Kd, M)``, ``gamma = ||L^{-1} Ka L^{-T}||_2``
(``M = L L^T``) and ``gamma_d = rho(Kd^{-1} Ka) = ||R^{-1} Ka R^{-T}||_2`` (``Kd = R R^T``);
docs/theory.md, "Certificates".

Rounding (docs/theory.md, "Rounding"). Every system is first equilibrated exactly by powers of
two (:mod:`asymdesign.scaling`), so that units do not enter the error model. Every computed
figure then carries the error bound of :mod:`asymdesign.criteria.rounding` (the LAPACK-style
model with a *proved* condition number, shared with the batched path), plus an absolute floor
for gradual underflow. Input errors (:class:`InputUncertainty`) and the skew parts removed from
``M`` and ``Kd`` on input are charged with proved norms.

A damping matrix that is only positive semidefinite (``System.damping_definite`` False) has
``beta = 0`` and no ``gamma_d`` (no ``Kd^{-1}``): the figures say so with
``damping_definite = False``, ``beta = 0`` and ``gamma_d = inf``, and every criterion is then
not applicable (docs/theory.md, "The problem").

Sparse systems (``path="sparse"``, chosen automatically for large sparse inputs) never
densify: Lanczos estimates choose levels that are then *proved* by sparse ``LDL^T``
factorizations with a rigorous rounding bound (:mod:`asymdesign.sparse`); the reported errors
are the distances to the proved levels, so a level that cannot be proved makes the verdict
inconclusive.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp

from ..deprecation import renamed_keyword
from ..errors import ModelError
from ..rigorous import lambda_min_estimate_from_factor, lambda_min_lower_bound_one
from ..scaling import (
    apply_exponents,
    equilibration_exponents,
    scale_sparse,
    sparse_exponents,
    unscale,
)
from ..sparse import lambda_min_lower, sparse_figures
from ..system import System, as_dense, congruence_solve
from .kernels import frobenius_norm, lambda_min, one_norm, skew_norm
from .rounding import (
    EPS,
    FORMATION,
    SAFETY,
    TINY,
    balance_figures,
    balanced_pair,
    charge_input_error,
    damping_formation_error,
    delta_error,
    figure_errors,
)

__all__ = [
    "PATHS",
    "SOLVERS",
    "SPARSE_AUTO_MAX_DENSITY",
    "SPARSE_AUTO_MIN_N",
    "InputUncertainty",
    "Invariants",
    "balanced",
    "invariants",
    "semidefinite_damping",
    "unscale_invariants",
    "use_sparse_path",
    "with_damping_rounding",
]

#: Linear-algebra paths of the certificate figures (``path=`` of :func:`invariants`).
PATHS: tuple[str, ...] = ("auto", "dense", "sparse")
#: Former name of :data:`PATHS`.
SOLVERS = PATHS
#: ``path="auto"`` takes the sparse path for sparse systems at least this large ...
SPARSE_AUTO_MIN_N = 500
#: ... whose matrices are at most this dense (stored entries / n^2).
SPARSE_AUTO_MAX_DENSITY = 0.05


# ---------------------------------------------------------------------------------------------
# invariants with error estimates
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Invariants:
    """The congruence-invariant figures of a system with absolute error estimates.

    Attributes
    ----------
    alpha, beta : float
        ``lambda_min(Ks, M)`` and ``lambda_min(Kd, M)``.
    gamma : float
        ``||L^{-1} Ka L^{-T}||_2`` (mass-whitened skew norm).
    gamma_d : float
        ``rho(Kd^{-1} Ka) = ||R^{-1} Ka R^{-T}||_2`` (damping-whitened skew norm).
    err_alpha, err_beta, err_gamma, err_gamma_d : float
        Estimated absolute rounding errors of the four figures.
    damping_definite : bool
        False when ``Kd`` is only positive semidefinite (``System.damping_definite``): then
        ``beta = 0`` (``err_beta`` bounds the distance to the computed ``lambda_min(Kd, M)``
        on the dense path, ``inf`` on the sparse path), ``gamma_d = inf`` with
        ``err_gamma_d = inf`` (``Kd^{-1}`` does not exist), and no criterion is applicable.
    delta, err_delta : float
        ``delta = ||L^{-1} G L^{-T}||_2``, the mass-whitened norm of the gyroscopic part
        ``G = (Kd - Kd^T)/2`` of the damping (units 1/s, like ``beta``), and its error; both 0
        without one. With a gyroscopic part ``Kd``, ``beta`` and ``gamma_d`` above are those of
        the symmetric damping ``D = (Kd + Kd^T)/2``, and every criterion is evaluated with
        ``alpha`` replaced by ``alpha - delta min(gamma / beta, gamma_d)``
        (:func:`~asymdesign.criteria.rounding.gyroscopic_alpha`; docs/theory.md,
        "Gyroscopic systems").
    """

    alpha: float
    beta: float
    gamma: float
    gamma_d: float
    err_alpha: float
    err_beta: float
    err_gamma: float
    err_gamma_d: float
    damping_definite: bool = True
    delta: float = 0.0
    err_delta: float = 0.0

    def to_dict(self) -> dict[str, float | bool]:
        return asdict(self)


@dataclass(frozen=True)
class InputUncertainty:
    """Known bounds on the errors of the input matrices, in the system's own units.

    Each field bounds the spectral norm ``||E||_2`` of the error ``E`` of one matrix (a 1-norm
    bound of a symmetric or skew ``E`` is such a bound, since then ``||E||_2 <= ||E||_1``):

    ``Ks``, ``Kd``
        symmetric errors of ``Ks`` and ``Kd``: they move ``alpha`` and ``beta`` by at most
        ``||E||_2 ||M^{-1}||_2`` (Weyl's inequality on the whitened matrices);
    ``Ka``
        a skew error of ``Ka``: ``gamma`` moves by at most ``||E||_2 ||M^{-1}||_2``, ``gamma_d``
        by ``||E||_2 ||Kd^{-1}||_2`` (and a ``Kd`` error ``F`` scales ``gamma_d`` by at most
        ``1 / (1 - ||F||_2 ||Kd^{-1}||_2)``);
    ``G``
        a skew (gyroscopic) error of the damping matrix. With ``delta = ||G||_2 ||M^{-1}||_2``
        the eigen-direction condition ``d^2 k - d |g| |nu| - nu^2 > 0`` of
        docs/theory.md, "Gyroscopic perturbations" holds when ``alpha`` is replaced by
        ``alpha - delta r`` with ``r = min(gamma / beta, gamma_d)``, so ``delta r`` is charged
        to ``alpha``.

    ``||M^{-1}||_2`` and ``||Kd^{-1}||_2`` are proved bounds
    (:func:`asymdesign.rigorous.lambda_min_lower_bound`), never condition estimates. For
    matrices that were *computed* before they reached the certificate (a shifted system, a
    vertex ``K0 + sum x_i K_i`` of an affine family, measured data). ``InputUncertainty()`` (all
    zero) trusts the input.
    """

    Ks: float = 0.0
    Kd: float = 0.0
    Ka: float = 0.0
    G: float = 0.0

    def __post_init__(self) -> None:
        for name in ("Ks", "Kd", "Ka", "G"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"InputUncertainty.{name} must be finite and >= 0 (got {v})")

    def __add__(self, other: InputUncertainty) -> InputUncertainty:
        return InputUncertainty(*(getattr(self, k) + getattr(other, k)
                            for k in ("Ks", "Kd", "Ka", "G")))

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def with_damping_rounding(system: System,
                          input_error: InputUncertainty | None) -> InputUncertainty | None:
    """``input_error`` plus the rounding ``E`` of a damping given as ``Kd`` and ``G`` apart
    (:attr:`System.damping_rounding`): its symmetric and its skew part each have 2-norm at
    most ``||E||_2 <= sqrt(||E||_1 ||E||_inf) <= max(||E||_1, ||E||_inf)``, charged as a
    symmetric damping error and a gyroscopic error (the norms rounded up by ``2 n eps``)."""
    E = system.damping_rounding
    if E is None:
        return input_error
    if sp.issparse(E):
        norm = max(one_norm_sparse(E), one_norm_sparse(sp.csr_matrix(E.T)))
    else:
        norm = float(max(one_norm(E), one_norm(E.T)))
    bound = norm * (1.0 + 2.0 * system.n * EPS)
    return (input_error or InputUncertainty()) + InputUncertainty(Kd=bound, G=bound)


def use_sparse_path(system: System, path: str = "auto", solver: str | None = None) -> bool:
    """Whether the figures of ``system`` are computed on the sparse path.

    ``"auto"``: sparse systems with ``n >= SPARSE_AUTO_MIN_N`` and every matrix at most
    ``SPARSE_AUTO_MAX_DENSITY`` dense; dense inputs always keep the dense path. ``solver=`` is
    the deprecated former name of ``path``.
    """
    path = renamed_keyword("use_sparse_path", "solver", "path", solver, path)
    if path not in PATHS:
        raise ValueError(f"unknown path {path!r}; choose one of {', '.join(PATHS)}")
    if path != "auto":
        return path == "sparse"
    if not system.is_sparse or system.n < SPARSE_AUTO_MIN_N:
        return False
    nnz = max(X.nnz for X in (system.M, system.Kd, system.Kp))
    return nnz <= SPARSE_AUTO_MAX_DENSITY * system.n * system.n


def invariants(system: System, input_error: InputUncertainty | None = None, *,
               path: str = "auto", solver: str | None = None) -> Invariants:
    """Compute ``alpha, beta, gamma, gamma_d`` and their rounding-error estimates.

    Parameters
    ----------
    system : System
    input_error : InputUncertainty, optional
        Known errors of the input matrices, added to the estimates.
    path : {"auto", "dense", "sparse"}
        Linear-algebra path (:func:`use_sparse_path`); the sparse path never densifies.
    solver : str, optional
        Deprecated former name of ``path``.

    Returns
    -------
    Invariants

    Notes
    -----
    ``Ks`` and ``Ka`` are whitened separately, ``X~ = L^{-1} X L^{-T}`` (so that a symmetric ``Kp``
    gives exactly ``gamma = 0``). ``alpha = lambda_min(Ks~)``,
    ``beta = lambda_min(L^{-1} Kd L^{-T})``, ``gamma = ||Ka~||_2`` and
    ``gamma_d = ||R^{-1} Ka R^{-T}||_2`` with ``Kd = R R^T`` (docs/theory.md, "Certificates").

    On the sparse path the figures are Lanczos estimates and each error is the distance to a
    level proved by a sparse factorization (:func:`asymdesign.sparse.sparse_figures`), so
    ``alpha - err_alpha``, ``beta - err_beta`` are proven lower and ``gamma + err_gamma``,
    ``gamma_d + err_gamma_d`` proven upper bounds; unproved levels give infinite errors.
    """
    path = renamed_keyword("invariants", "solver", "path", solver, path)
    input_error = with_damping_rounding(system, input_error)
    if use_sparse_path(system, path):
        return _sparse_invariants(system, input_error)
    system = system.dense()
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        try:
            inv = _dense_invariants(system, input_error or InputUncertainty())
        except (la.LinAlgError, ValueError, OverflowError) as exc:
            raise ModelError(
                f"cannot compute the certificate figures in float64 ({exc}); are the matrices' "
                "entries within a few hundred decades of each other?") from None
    return inv


@dataclass(frozen=True)
class _Scaled:
    """A system after exact equilibration (:mod:`asymdesign.scaling`): ``D M D``,
    ``2^s D Kd D``, ``4^s D Kp D`` with ``D = diag(2^k)`` (``Kd`` the symmetric damping, ``G``
    its gyroscopic part scaled alike, zero when none); skew parts removed from ``M`` and
    ``Kd`` on input, scaled alike (zero when none)."""

    M: np.ndarray
    Kd: np.ndarray
    Kp: np.ndarray
    M_skew: np.ndarray
    Kd_skew: np.ndarray
    k: np.ndarray
    k_max: int
    s: int
    G: np.ndarray


def _equilibrate(system: System) -> _Scaled:
    M, Kd, Kp = (np.asarray(X, dtype=np.float64)[None] for X in (system.M, system.Kd, system.Kp))
    k, s = equilibration_exponents(M, Kd, Kp)  # the whole damping D + G sets the time scale
    D = np.asarray(system.D, dtype=np.float64)[None]
    Ms, Kds, Kps = (X[0] for X in apply_exponents(M, D, Kp, k, s))
    zero = np.zeros_like(Ms)
    Gs = (apply_exponents(zero[None], np.asarray(system.G, dtype=np.float64)[None], zero[None],
                          k, s)[1][0] if system.gyroscopic else zero)
    skew = system.removed_skew
    if skew:
        Ma, Kda, _ = apply_exponents(np.asarray(as_dense(skew.get("M", zero)))[None],
                                     np.asarray(as_dense(skew.get("Kd", zero)))[None],
                                     zero[None], k, s)
        Ma, Kda = Ma[0], Kda[0]
    else:
        Ma = Kda = zero
    return _Scaled(Ms, Kds, Kps, Ma, Kda, k[0], int(k.max()), int(s[0]), Gs)


def _input_error_scaled(e: InputUncertainty, k_max: int, s: int) -> InputUncertainty:
    """The user's input errors in the scaled units: ``||D E D||_2 <= 4^k_max ||E||_2``, times
    ``4^s`` (stiffness) or ``2^s`` (damping)."""
    k2 = 2 * k_max
    return InputUncertainty(Ks=float(np.ldexp(e.Ks, 2 * s + k2)), Kd=float(np.ldexp(e.Kd, s + k2)),
                      Ka=float(np.ldexp(e.Ka, 2 * s + k2)), G=float(np.ldexp(e.G, s + k2)))


def _charge_removed_skew(inv: Invariants, sc: _Scaled, L: np.ndarray, whitened: dict[str, float],
                         m_inv: float, d_inv: float, cond_m: float) -> Invariants:
    """Charge the skew parts removed from ``M`` and ``Kd`` on input (scaled units).

    With ``M = M_s + M_a`` as entered, premultiplying by ``M_s M^{-1} = I - M_a M^{-1}`` gives
    the system ``M_s``, ``Kd - M_a M^{-1} Kd``, ``Kp - M_a M^{-1} Kp``. Whitened by ``M_s =
    L L^T`` the changes are ``M_a~ Kd~`` and ``M_a~ Kp~`` (``X~ = L^{-1} X L^{-T}``), so
    ``alpha`` and ``gamma`` move by at most ``||M_a~|| ||Kp~||`` and ``beta`` by
    ``||M_a~|| ||Kd~||``; for ``gamma_d`` the unwhitened bound ``||M_a|| ||M^{-1}|| ||X||``
    (``||M^{-1}||_2 <= 1/lambda_min(M_s)`` since ``x^T M x = x^T M_s x``) enters as for an
    :class:`InputUncertainty`. The skew part of the new damping, ``Kd_a`` plus that of ``M_a M^{-1}
    Kd``, is gyroscopic with ``delta <= ||Kd_a~|| + ||M_a~|| ||Kd~||`` (the ``G`` charge of
    :class:`InputUncertainty`). Whitened norms are twice the computed Frobenius norms plus their
    rounding estimate.
    """
    has_m, has_d = bool(np.any(sc.M_skew)), bool(np.any(sc.Kd_skew))
    if not (has_m or has_d):
        return inv
    n = sc.M.shape[0]

    def whitened_norm(X: np.ndarray) -> float:
        Xw = congruence_solve(L, X)
        return float(2.0 * np.linalg.norm(Xw) + SAFETY * n * EPS * cond_m * one_norm(X) * m_inv)

    ma_w = whitened_norm(sc.M_skew) if has_m else 0.0
    kda_w = whitened_norm(sc.Kd_skew) if has_d else 0.0
    kd_w = whitened["Kd"] + kda_w
    moved_p = ma_w * (whitened["Ks"] + whitened["Ka"])
    ma, kda = one_norm(sc.M_skew), one_norm(sc.Kd_skew)
    kd_norm = one_norm(sc.Kd) + one_norm(sc.G) + kda
    kp_norm = math.sqrt(one_norm(sc.Kp) * one_norm(sc.Kp.T))
    with np.errstate(all="ignore"):
        da = inv.err_alpha + moved_p
        dg = inv.err_gamma + moved_p
        db = inv.err_beta + ma_w * kd_w
        shrink = d_inv * ma * m_inv * kd_norm
        gd_hi = ((inv.gamma_d + inv.err_gamma_d + d_inv * ma * m_inv * kp_norm) / (1.0 - shrink)
                 if shrink < 1.0 else math.inf)
        dgd = max(gd_hi - inv.gamma_d, inv.err_gamma_d)
        delta = kda_w + ma_w * kd_w
        nu_over_d = min((inv.gamma + dg) / (inv.beta - db) if inv.beta > db else math.inf,
                        inv.gamma_d + dgd)
        da += delta * nu_over_d if delta > 0 else 0.0
    inflate = 1.0 + 16.0 * EPS
    da, db, dg, dgd = (float(x) * inflate if math.isfinite(x) else math.inf
                       for x in (da, db, dg, dgd))
    return replace(inv, err_alpha=da, err_beta=db, err_gamma=dg, err_gamma_d=dgd)


def _dense_invariants(system: System, e: InputUncertainty) -> Invariants:
    """Figures of the equilibrated system with proved conditioning, converted back exactly."""
    sc = _equilibrate(system)
    n = system.n
    # Cholesky commutes with the power-of-four scalings: the factors of the scaled matrices are
    # the system's factors scaled by D (and 2^(s/2)), exactly unless an entry underflows
    L = _scaled_factor(system.chol_M, sc.M, sc.k)
    definite = system.damping_definite  # else no R, no gamma_d: docs/theory.md, "The problem"
    R = _scaled_factor(system.chol_Kd, sc.Kd, sc.k + sc.s // 2) if definite else None
    tau_m = _proved_lambda_min(sc.M, L)
    tau_d = _proved_lambda_min(sc.Kd, R) if definite else 0.0
    m_inv = 1.0 / tau_m if tau_m > 0 else math.inf  # proved ||M'^{-1}||_2 bounds
    d_inv = 1.0 / tau_d if tau_d > 0 else math.inf
    m_norm, d_norm = one_norm(sc.M), one_norm(sc.Kd)
    cond_m = m_norm * m_inv  # >= kappa_2(M')
    Ks = 0.5 * (sc.Kp + sc.Kp.T)
    Ka = 0.5 * (sc.Kp - sc.Kp.T)
    Ks_w, Ka_w = congruence_solve(L, Ks), congruence_solve(L, Ka)  # Ka = 0 gives gamma = 0
    Kd_w = congruence_solve(L, sc.Kd)
    Ka_r = congruence_solve(R, Ka) if definite else None
    alpha, beta = lambda_min(Ks_w), lambda_min(Kd_w)
    gamma = float(skew_norm(Ka_w))
    gamma_d = float(skew_norm(Ka_r)) if definite else math.inf
    if not all(math.isfinite(v) for v in (alpha, beta, gamma, gamma_d if definite else 0.0)):
        raise ValueError(f"non-finite figures alpha={alpha}, beta={beta}, gamma={gamma}, "
                         f"gamma_d={gamma_d}")
    fro = frobenius_norm
    fig = figure_errors(n, alpha, beta, gamma, gamma_d, m_inv, d_inv, m_norm, d_norm,
                        one_norm(Ks), one_norm(Ka), fro(Ks_w), fro(Kd_w), fro(Ka_w),
                        fro(Ka_r) if definite else math.inf)
    err_alpha, err_beta, err_gamma, err_gamma_d = (
        float(fig[k]) for k in ("err_alpha", "err_beta", "err_gamma", "err_gamma_d"))
    delta, err_delta, fro_g = 0.0, 0.0, 0.0
    e_scaled = _input_error_scaled(e, sc.k_max, sc.s)
    if system.gyroscopic:
        delta, err_delta, fro_g = _gyroscopic_figure(sc, L, m_inv, m_norm, cond_m)
        # D = fl((Kd + Kd^T)/2) errs by at most u (1 + u) |D| entrywise (scaled exactly), a
        # symmetric damping error of 2-norm at most u (1 + u) || |D| ||_2 <= u (1 + u) ||D||_1
        e_scaled = e_scaled + InputUncertainty(Kd=damping_formation_error(one_norm(sc.Kd)))
    scaled = _charge_input_error(
        Invariants(alpha, beta, gamma, gamma_d, err_alpha, err_beta, err_gamma, err_gamma_d,
                   delta=delta, err_delta=err_delta), e_scaled, m_inv, d_inv)
    whitened = {"Ks": float(fro(Ks_w)), "Ka": float(fro(Ka_w)), "Kd": float(fro(Kd_w)) + fro_g}
    scaled = _charge_removed_skew(scaled, sc, L, whitened, m_inv, d_inv, cond_m)
    out = unscale_invariants(scaled, sc.s)
    return out if definite else semidefinite_damping(out)


def _gyroscopic_figure(sc: _Scaled, L: np.ndarray, m_inv: float, m_norm: float,
                       cond_m: float) -> tuple[float, float, float]:
    """``delta = ||L^{-1} G L^{-T}||_2`` of the scaled gyroscopic part, its error and the
    Frobenius norm of the whitened ``G``.

    The error is :func:`~asymdesign.criteria.rounding.delta_error`: the whitening bound of
    ``figure_error`` (as for ``gamma``) plus the formation error of ``G = fl((Kd - Kd^T)/2)``,
    at most ``u (1 + u) ||G||_1`` in norm, whitened by ``||M^{-1}||_2 <= m_inv`` (Weyl).
    """
    n = sc.M.shape[0]
    G_w = congruence_solve(L, sc.G)
    delta = float(skew_norm(G_w))
    g_norm = one_norm(sc.G)
    fro_g = float(frobenius_norm(G_w))
    err = float(delta_error(n, cond_m, g_norm, m_norm, delta, fro_g, m_inv))
    if not (math.isfinite(delta) and math.isfinite(err)):
        raise ValueError(f"non-finite gyroscopic figure delta={delta} (error {err})")
    return delta, err, fro_g


def semidefinite_damping(inv: Invariants) -> Invariants:
    """``inv`` of a system whose ``Kd`` is only positive semidefinite: ``beta = 0`` with
    ``err_beta >= |beta - 0| + err_beta`` (covering the computed ``lambda_min(Kd, M)`` and its
    error), ``gamma_d = err_gamma_d = inf`` and ``damping_definite = False``."""
    err_beta = (abs(inv.beta) + inv.err_beta) * (1.0 + 4.0 * EPS)
    return replace(inv, beta=0.0, err_beta=err_beta if math.isfinite(err_beta) else math.inf,
                   gamma_d=math.inf, err_gamma_d=math.inf, damping_definite=False)


def _proved_lambda_min(A: np.ndarray, factor: np.ndarray) -> float:
    """A proved lower bound on ``lambda_min(A)`` (:mod:`asymdesign.rigorous`), the estimate
    that chooses the shift by ``eigvalsh`` for small ``A``, else inverse iteration with the
    factor ``A = factor factor^T``."""
    if A.shape[0] <= 64:
        return lambda_min_lower_bound_one(A, float(np.linalg.eigvalsh(A)[0]))
    # inverse iteration approaches lambda_min from above: shift at half of it first
    estimate = lambda_min_estimate_from_factor(A, factor)
    return lambda_min_lower_bound_one(A, estimate, fractions=(0.5, 2.0 ** -4, 2.0 ** -10))


def _scaled_factor(factor: np.ndarray, scaled: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``diag(2^rows) factor``, the Cholesky factor of ``scaled``.

    Reused only when the factor was computed without underflow in the system's units (every
    nonzero entry of the factor at least ``2^-500``, so every product it formed is normal) and
    its scaling stays normal; otherwise the scaled matrix is factored anew (a factor computed
    near the subnormal range has lost accuracy that no relative error model covers).
    """
    safe = 2.0 ** -500
    mags = np.abs(factor[factor != 0])
    if mags.size and float(mags.min()) >= safe and float(mags.max()) <= 1.0 / safe:
        out = np.ldexp(factor, rows[:, None])
        mags_out = np.abs(out[factor != 0])
        if float(mags_out.min()) >= TINY and np.all(np.isfinite(mags_out)):
            return out
    return la.cholesky(scaled, lower=True, check_finite=False)


def _charge_input_error(inv: Invariants, e: InputUncertainty, m_inv: float,
                        d_inv: float) -> Invariants:
    """:func:`charge_input_error` for one system (``e`` in the units of ``inv``)."""
    if e == InputUncertainty():
        return inv
    da, db, dg, dgd = (float(x) for x in charge_input_error(
        inv.alpha, inv.beta, inv.gamma, inv.gamma_d, inv.err_alpha, inv.err_beta, inv.err_gamma,
        inv.err_gamma_d, e.Ks, e.Kd, e.Ka, e.G, m_inv, d_inv))
    return replace(inv, err_alpha=da, err_beta=db, err_gamma=dg, err_gamma_d=dgd)


def unscale_invariants(inv: Invariants, s: int) -> Invariants:
    """Figures of a system time-scaled by ``2^s`` (``2^s Kd``, ``4^s Kp``) in the original units.

    ``alpha``, ``gamma`` scale by ``4^s``, ``beta``, ``gamma_d``, ``delta`` by ``2^s`` (exact
    ``ldexp``).
    A result below the normal range is rounded by up to ``2^-1075``, so each error grows by
    ``2^-1074``; a figure beyond the float range raises ``ValueError``.
    """
    out = []
    for value, err, power in ((inv.alpha, inv.err_alpha, 2), (inv.beta, inv.err_beta, 1),
                              (inv.gamma, inv.err_gamma, 2), (inv.gamma_d, inv.err_gamma_d, 1),
                              (inv.delta, inv.err_delta, 1)):
        v, d = (float(x) for x in unscale(value, err, power, s))
        if math.isfinite(value) and not math.isfinite(v):
            raise ValueError(f"a figure is beyond the float64 range in the system's units "
                             f"({value!r} * 2^{-power * s})")
        out.append((v, d))
    (a, da), (b, db), (g, dg), (gd, dgd), (dl, ddl) = out
    if inv.delta == 0.0 and inv.err_delta == 0.0:
        dl, ddl = 0.0, 0.0  # no gyroscopic part: exactly none in any units
    return replace(inv, alpha=a, beta=b, gamma=g, gamma_d=gd, err_alpha=da, err_beta=db,
                   err_gamma=dg, err_gamma_d=dgd, delta=dl, err_delta=ddl)


def _sparse_invariants(system: System, input_error: InputUncertainty | None) -> Invariants:
    """Invariants from :func:`asymdesign.sparse.sparse_figures` (proved levels as errors), on
    the exactly equilibrated system (:mod:`asymdesign.scaling`), in the system's units."""
    def csr(X):
        return sp.csr_matrix(X) if sp.issparse(X) else sp.csr_matrix(np.asarray(X))

    definite = system.damping_definite
    unproved = _UNPROVED if definite else semidefinite_damping(_UNPROVED)
    M, Kd, Kp = csr(system.M), csr(system.Kd), csr(system.Kp)
    k, s = sparse_exponents(M, Kd, Kp)  # the whole damping D + G sets the time scale
    Ms, Kds, Kps = scale_sparse(M, k, 0), scale_sparse(csr(system.D), k, s), \
        scale_sparse(Kp, k, 2 * s)
    gyro = system.gyroscopic
    Gs = scale_sparse(csr(system.G), k, s) if gyro else None
    if any(X.nnz and float(abs(X).data.min()) < _SPARSE_SAFE_MIN
           for X in (Ms, Kds, Kps, *((Gs,) if gyro else ()))):
        # an entry below the range of the sparse rounding bound even after equilibration
        # (forming Ks and Ka would round it absolutely): nothing is proved
        return unproved
    Ks, Ka = sp.csr_matrix((Kps + Kps.T) * 0.5), sp.csr_matrix((Kps - Kps.T) * 0.5)
    e = input_error or InputUncertainty()
    skew = system.removed_skew
    k_max = int(k.max())
    m_inv = math.inf
    if skew or e.G > 0.0 or gyro:
        tau = lambda_min_lower(Ms)
        m_inv = 1.0 / tau if tau > 0 else math.inf
    g_norm = one_norm_sparse(Gs) if gyro else 0.0
    e_scaled = _sparse_input_error(e, skew, k, k_max, s, Ms, Kds, Kps, m_inv, g_norm)
    if e_scaled is None:
        return unproved
    if gyro:  # the formation error of D = fl((Kd + Kd^T)/2), as on the dense path
        e_scaled = e_scaled + InputUncertainty(
            Kd=damping_formation_error(one_norm_sparse(Kds)))
    try:
        f = sparse_figures(Ms, Kds, Ks, Ka, input_error=e_scaled, damping_definite=definite)
    except (RuntimeError, ArithmeticError) as exc:
        raise ModelError(f"sparse certificate figures failed ({exc})") from None
    except (ValueError, la.LinAlgError):  # an estimator failed on extreme entries: unproved
        return unproved
    inv = _sparse_intervals(f, Ks, m_inv)
    if gyro:
        inv = _sparse_gyroscopic(inv, g_norm, m_inv)
    if e_scaled.G > 0.0:
        inv = _charge_input_error(inv, InputUncertainty(G=e_scaled.G), m_inv, 0.0)
    try:
        out = unscale_invariants(inv, s)
    except ValueError as exc:
        raise ModelError(f"cannot express the certificate figures in float64 ({exc})") from None
    return out if definite else semidefinite_damping(out)


def _sparse_gyroscopic(inv: Invariants, g_norm: float, m_inv: float) -> Invariants:
    """``delta`` on the sparse path: the proved upper bound ``||G||_1 ||M^{-1}||_2``
    (``||L^{-1} G L^{-T}||_2 <= ||G||_2 ||M^{-1}||_2`` and ``||G||_2 <= ||G||_1`` for a skew
    ``G``, which with the formation error of ``G = fl((Kd - Kd^T)/2)`` gives the factor
    ``1 + u (1 + u)``). The sparse path's criteria are evaluated with this bound in place of
    ``delta`` (error 0): its ratio, margin and admissible scale are never optimistic."""
    bound = g_norm * m_inv * (1.0 + FORMATION) * (1.0 + 4.0 * EPS)
    if not math.isfinite(bound):
        return replace(inv, delta=0.0, err_delta=math.inf)
    return replace(inv, delta=bound, err_delta=0.0)


_SPARSE_SAFE_MIN = 2.0 ** -960  # asymdesign.sparse refuses entries below this in its proofs
_UNPROVED = Invariants(0.0, 0.0, 0.0, 0.0, math.inf, math.inf, math.inf, math.inf)


def _sparse_input_error(e: InputUncertainty, skew: dict[str, Any], k: np.ndarray, k_max: int,
                        s: int, Ms: sp.csr_matrix, Kds: sp.csr_matrix, Kps: sp.csr_matrix,
                        m_inv: float, g_norm: float = 0.0) -> InputUncertainty | None:
    """:func:`_input_error_scaled` for the sparse path (``None`` when the charge is infinite)."""
    out = _input_error_scaled(e, k_max, s)
    if not skew:
        return out if all(math.isfinite(v) for v in out.to_dict().values()) else None

    ma = one_norm_sparse(scale_sparse(skew["M"], k, 0)) if "M" in skew else 0.0
    kda = one_norm_sparse(scale_sparse(skew["Kd"], k, s)) if "Kd" in skew else 0.0
    inflate = 1.0 + 16.0 * EPS
    kd_norm = one_norm_sparse(Kds) + g_norm + kda
    kp_norm = math.sqrt(one_norm_sparse(Kps) * one_norm_sparse(Kps.T))
    moved_d = ma * m_inv * kd_norm * inflate if ma else 0.0
    moved_p = ma * m_inv * kp_norm * inflate if ma else 0.0
    if not all(math.isfinite(v) for v in (moved_d, moved_p, kda)):
        return None
    total = out + InputUncertainty(Ks=moved_p, Kd=moved_d, Ka=moved_p, G=(kda + moved_d) * inflate)
    return total if all(math.isfinite(v) for v in total.to_dict().values()) else None


def _sparse_intervals(f: Any, Ks: sp.csr_matrix, m_inv: float) -> Invariants:
    """Midpoints and half-widths of the proved intervals of :class:`SparseFigures`."""
    def interval(value: float, lo: float, hi: float) -> tuple[float, float]:
        """Midpoint and half-width of ``[lo, hi]`` (``value`` +- inf when ``lo``/``hi`` is nan),
        widened by rounding so that ``mid - err <= lo`` and ``mid + err >= hi``."""
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return value, math.inf
        lo, hi = min(lo, hi), max(lo, hi)
        mid = lo + 0.5 * (hi - lo)  # no overflow of lo + hi
        err = 0.5 * (hi - lo) + 4.0 * EPS * max(abs(lo), abs(hi)) + TINY
        if not all(math.isfinite(x) for x in (mid, err, mid - err, mid + err)):
            return value, math.inf
        return mid, err

    if math.isnan(f.alpha):  # M not proved positive definite: nothing is proved
        alpha, err_alpha = 0.0, math.inf
    elif f.alpha <= 0.0:
        # not applicable only when clearly negative: the Lanczos estimate of a figure near 0
        # errs by about its tolerance times the spectrum's scale (||Ks||_1 ||M^{-1}|| bounds it)
        scale = one_norm_sparse(Ks) * (m_inv if math.isfinite(m_inv) else 1.0)
        alpha, err_alpha = f.alpha, max(1e-6 * abs(f.alpha), 1e-6 * scale)
    else:
        alpha, err_alpha = interval(f.alpha, f.alpha_level, f.alpha_upper)
    beta, err_beta = interval(f.beta, f.beta_level, f.beta_upper)
    # a structurally zero Ka has level 0 = lower 0 (err 0); an unproved level gives err inf
    gamma, err_gamma = interval(f.gamma, f.gamma_lower, f.gamma_level)
    gamma_d, err_gamma_d = interval(f.gamma_d, f.gamma_d_lower, f.gamma_d_level)
    if math.isnan(beta):
        beta, err_beta = 0.0, math.inf
    return Invariants(alpha=alpha, beta=beta, gamma=gamma, gamma_d=gamma_d, err_alpha=err_alpha,
                      err_beta=err_beta, err_gamma=err_gamma, err_gamma_d=err_gamma_d)


def one_norm_sparse(X: sp.spmatrix) -> float:
    return float(abs(X).sum(axis=0).max()) if X.nnz else 0.0


def balanced(inv: Invariants, t: int) -> Invariants:
    """``inv`` time-scaled by ``2^t`` (:func:`~asymdesign.criteria.rounding.balance_figures`)."""
    out = balance_figures(t, inv.alpha, inv.err_alpha, inv.beta, inv.err_beta, inv.gamma,
                          inv.err_gamma, inv.gamma_d, inv.err_gamma_d)
    a, da, b, db, g, dg, gd, dgd = (float(x) for x in out)
    dl, ddl = inv.delta, inv.err_delta
    if dl or ddl:
        with np.errstate(all="ignore"):
            dl, ddl = (float(x) for x in balanced_pair(np.float64(dl), np.float64(ddl), 1, t))
    return replace(inv, alpha=a, beta=b, gamma=g, gamma_d=gd, err_alpha=da, err_beta=db,
                   err_gamma=dg, err_gamma_d=dgd, delta=dl, err_delta=ddl)
