"""Sufficient stability certificates for ``M p'' + Kd p' + Kp p = 0`` (DESIGN.md section 2).

Two certificates, both sound (a ``certified`` verdict proves asymptotic stability):

``"shapiro"`` — Theorem 1 / Corollary 2.1 of the seed paper::

    alpha = lambda_min(Ks, M),  beta = lambda_min(Kd, M),
    gamma = ||L^{-1} Ka L^{-T}||_2  (M = L L^T)
    gamma < beta * sqrt(alpha)   =>   asymptotically stable.

``"damping_weighted"`` — DESIGN.md 2.2, never weaker than Theorem 1::

    gamma_d = rho(Kd^{-1} Ka) = ||R^{-1} Ka R^{-T}||_2  (Kd = R R^T)
    gamma_d < sqrt(alpha)   =>   asymptotically stable.

Rounding. Every computed figure carries an a-posteriori error estimate modelled on the LAPACK
Users' Guide bound for the symmetric-definite eigenproblem ``A z = lambda B z`` (section 4.10,
``EERRBD = eps / RCONDB^2 * (ANORM/BNORM + |lambda|)``, RCONDB the reciprocal condition number of
the Cholesky factor of ``B``), inflated by ``SAFETY * n``. The worst case of those errors gives an
interval for the ratio; a verdict is ``certified`` only when the whole interval, widened by the
relative band ``rtol``, lies below 1. A ratio whose interval touches 1 is ``inconclusive``, never
``certified``.

Sparse systems (``solver="sparse"``, chosen automatically for large sparse inputs) never
densify: Lanczos estimates choose levels that are then *proved* by sparse ``LDL^T``
factorizations with a rigorous rounding bound (:mod:`asymdesign.sparse`); the reported errors
are the distances to the proved levels, so a level that cannot be proved makes the verdict
inconclusive.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
from scipy.linalg import lapack

from .errors import ModelError
from .system import System, congruence_solve

__all__ = [
    "DEFAULT_RTOL",
    "METHODS",
    "SOLVERS",
    "Certificate",
    "DecayRate",
    "InputError",
    "Invariants",
    "certify",
    "decay_rate",
    "invariants",
    "min_damping_scale",
]

#: The sound certificates, weakest first.
METHODS: tuple[str, ...] = ("shapiro", "damping_weighted")
#: Default relative half-width of the inconclusive band around ratio = 1.
DEFAULT_RTOL = 1e-9
#: Linear-algebra paths of the certificate figures.
SOLVERS: tuple[str, ...] = ("auto", "dense", "sparse")
#: ``solver="auto"`` takes the sparse path for sparse systems at least this large ...
SPARSE_AUTO_MIN_N = 500
#: ... whose matrices are at most this dense (stored entries / n^2).
SPARSE_AUTO_MAX_DENSITY = 0.05
#: Safety factor on the LAPACK-style error estimates.
SAFETY = 8.0
_EPS = float(np.finfo(np.float64).eps)
_TINY = float(np.finfo(np.float64).tiny)  # absolute floor of the sparse intervals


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
    """

    alpha: float
    beta: float
    gamma: float
    gamma_d: float
    err_alpha: float
    err_beta: float
    err_gamma: float
    err_gamma_d: float

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def _cond_factor_sq(L: np.ndarray) -> float:
    """``1/RCONDB^2``: squared 1-norm condition estimate of a triangular factor (LAPACK trcon)."""
    rcond, info = lapack.dtrcon(L, norm="1", uplo="L", diag="N")
    if info != 0:
        raise RuntimeError(f"LAPACK dtrcon failed (info={info})")
    rcond = max(float(rcond), _EPS)
    return 1.0 / (rcond * rcond)


def _one_norm(A: np.ndarray) -> float:
    return float(np.max(np.sum(np.abs(A), axis=0))) if A.size else 0.0


def _err(n: int, cond_sq: float, a_norm: float, b_norm: float, value: float,
         c_norm: float) -> float:
    """Error estimate ``SAFETY n eps (cond^2 (||A||/||B|| + |value|) + ||C||_F)``.

    The first term is LAPACK's bound for whitening and the eigen-solve; ``||C||_F`` (the whitened
    matrix) covers the spread of the spectrum when a single extreme eigenvalue is asked for.
    """
    return float(SAFETY * n * _EPS * (cond_sq * (a_norm / b_norm + abs(value)) + c_norm))


def _lambda_min(C: np.ndarray) -> float:
    C = 0.5 * (C + C.T)
    return float(la.eigvalsh(C, subset_by_index=[0, 0], check_finite=False)[0])


def _skew_norm(S: np.ndarray) -> float:
    """Spectral norm of a real skew matrix: ``s sqrt(lambda_max((S/s)^T (S/s)))``, ``s = max|S|``
    (the scaling keeps ``S^T S`` in range)."""
    S = 0.5 * (S - S.T)
    if not np.any(S):
        return 0.0
    scale = float(np.max(np.abs(S)))
    S = S / scale
    G = S.T @ S
    G = 0.5 * (G + G.T)
    n = G.shape[0]
    top = float(la.eigvalsh(G, subset_by_index=[n - 1, n - 1], check_finite=False)[0])
    return scale * math.sqrt(max(top, 0.0))


@dataclass(frozen=True)
class InputError:
    """Known absolute errors (1-norm bounds) of the input matrices ``Ks``, ``Kd`` and ``Ka``.

    For matrices that were *computed* before they reached the certificate (a shifted system,
    a vertex ``K0 + sum x_i K_i`` of an affine family, measured data): the perturbation ``E`` of
    ``Ks`` moves ``alpha`` by at most ``||E|| ||M^{-1}||`` (Weyl's inequality on the whitened
    matrix), and likewise for the other figures. These bounds are added to the rounding
    estimates. ``InputError()`` (all zero) trusts the input.
    """

    Ks: float = 0.0
    Kd: float = 0.0
    Ka: float = 0.0

    def __post_init__(self) -> None:
        for name in ("Ks", "Kd", "Ka"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"InputError.{name} must be finite and >= 0 (got {v})")

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def use_sparse_path(system: System, solver: str = "auto") -> bool:
    """Whether the figures of ``system`` are computed on the sparse path.

    ``"auto"``: sparse systems with ``n >= SPARSE_AUTO_MIN_N`` and every matrix at most
    ``SPARSE_AUTO_MAX_DENSITY`` dense; dense inputs always keep the dense path.
    """
    if solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; choose one of {', '.join(SOLVERS)}")
    if solver != "auto":
        return solver == "sparse"
    if not system.is_sparse or system.n < SPARSE_AUTO_MIN_N:
        return False
    nnz = max(X.nnz for X in (system.M, system.Kd, system.Kp))
    return nnz <= SPARSE_AUTO_MAX_DENSITY * system.n * system.n


def invariants(system: System, input_error: InputError | None = None, *,
               solver: str = "auto") -> Invariants:
    """Compute ``alpha, beta, gamma, gamma_d`` and their rounding-error estimates.

    Parameters
    ----------
    system : System
    input_error : InputError, optional
        Known errors of the input matrices, added to the estimates.
    solver : {"auto", "dense", "sparse"}
        Linear-algebra path (:func:`use_sparse_path`); the sparse path never densifies.

    Returns
    -------
    Invariants

    Notes
    -----
    ``Ks`` and ``Ka`` are whitened separately, ``X~ = L^{-1} X L^{-T}`` (so that a symmetric ``Kp``
    gives exactly ``gamma = 0``). ``alpha = lambda_min(Ks~)``,
    ``beta = lambda_min(L^{-1} Kd L^{-T})``, ``gamma = ||Ka~||_2`` and
    ``gamma_d = ||R^{-1} Ka R^{-T}||_2`` with ``Kd = R R^T`` (DESIGN.md 2.1, 2.2).

    On the sparse path the figures are Lanczos estimates and each error is the distance to a
    level proved by a sparse factorization (:func:`asymdesign.sparse.sparse_figures`), so
    ``alpha - err_alpha``, ``beta - err_beta`` are proven lower and ``gamma + err_gamma``,
    ``gamma_d + err_gamma_d`` proven upper bounds; unproved levels give infinite errors.
    """
    if use_sparse_path(system, solver):
        return _sparse_invariants(system, input_error)
    system = system.dense()
    n = system.n
    L, R = system.chol_M, system.chol_Kd
    cond_L, cond_R = _cond_factor_sq(L), _cond_factor_sq(R)
    m_norm, d_norm = _one_norm(np.asarray(system.M)), _one_norm(np.asarray(system.Kd))

    with np.errstate(over="ignore", invalid="ignore"):
        try:
            return _invariants(system, n, L, R, cond_L, cond_R, m_norm, d_norm, input_error)
        except (la.LinAlgError, ValueError, OverflowError) as exc:
            raise ModelError(
                f"cannot compute the certificate figures in float64 ({exc}); are the matrices' "
                "entries within a few hundred decades of each other?") from None


def _invariants(system: System, n: int, L: np.ndarray, R: np.ndarray, cond_L: float,
                cond_R: float, m_norm: float, d_norm: float,
                input_error: InputError | None) -> Invariants:
    Kd, Ks, Ka = system.Kd, system.Ks, system.Ka
    Ks_w = congruence_solve(L, np.asarray(Ks))
    Ka_w = congruence_solve(L, np.asarray(Ka))  # whitened separately: Ka = 0 gives gamma = 0
    Kd_w = congruence_solve(L, np.asarray(Kd))
    Ka_r = congruence_solve(R, np.asarray(Ka))

    alpha = _lambda_min(Ks_w)
    beta = _lambda_min(Kd_w)
    gamma = _skew_norm(Ka_w)
    gamma_d = _skew_norm(Ka_r)
    if not all(math.isfinite(v) for v in (alpha, beta, gamma, gamma_d)):
        raise ValueError(f"non-finite figures alpha={alpha}, beta={beta}, gamma={gamma}, "
                         f"gamma_d={gamma_d}")
    fro = np.linalg.norm
    e = input_error or InputError()
    # ||L^{-1} E L^{-T}|| <= ||E|| ||M^{-1}||, ||M^{-1}|| ~ cond(L)^2 / ||M|| (same for Kd)
    in_m, in_d = SAFETY * n * cond_L / m_norm, SAFETY * n * cond_R / d_norm
    return Invariants(
        alpha=alpha,
        beta=beta,
        gamma=gamma,
        gamma_d=gamma_d,
        err_alpha=_err(n, cond_L, _one_norm(Ks), m_norm, alpha, fro(Ks_w)) + in_m * e.Ks,
        err_beta=_err(n, cond_L, d_norm, m_norm, beta, fro(Kd_w)) + in_m * e.Kd,
        err_gamma=_err(n, cond_L, _one_norm(Ka), m_norm, gamma, fro(Ka_w)) + in_m * e.Ka,
        err_gamma_d=_err(n, cond_R, _one_norm(Ka), d_norm, gamma_d, fro(Ka_r))
        + in_d * (e.Ka + gamma_d * e.Kd),
    )


def _sparse_invariants(system: System, input_error: InputError | None) -> Invariants:
    """Invariants from :func:`asymdesign.sparse.sparse_figures` (proved levels as errors)."""
    from .sparse import sparse_figures

    def csr(X):
        return sp.csr_matrix(X) if sp.issparse(X) else sp.csr_matrix(np.asarray(X))

    try:
        f = sparse_figures(csr(system.M), csr(system.Kd), csr(system.Ks), csr(system.Ka),
                           input_error=input_error)
    except (RuntimeError, ArithmeticError) as exc:
        raise ModelError(f"sparse certificate figures failed ({exc})") from None

    def interval(value: float, lo: float, hi: float) -> tuple[float, float]:
        """Midpoint and half-width of ``[lo, hi]`` (``value`` +- inf when ``lo``/``hi`` is nan),
        widened by rounding so that ``mid - err <= lo`` and ``mid + err >= hi``."""
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return value, math.inf
        lo, hi = min(lo, hi), max(lo, hi)
        mid = lo + 0.5 * (hi - lo)  # no overflow of lo + hi
        err = 0.5 * (hi - lo) + 4.0 * _EPS * max(abs(lo), abs(hi)) + _TINY
        if not all(math.isfinite(x) for x in (mid, err, mid - err, mid + err)):
            return value, math.inf
        return mid, err

    if math.isnan(f.alpha):  # M not proved positive definite: nothing is proved
        alpha, err_alpha = 0.0, math.inf
    elif f.alpha <= 0.0:  # not applicable: an estimate of a non-positive figure
        alpha, err_alpha = f.alpha, 1e-6 * abs(f.alpha)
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


# ---------------------------------------------------------------------------------------------
# certificates
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Certificate:
    """Verdict of one sufficient stability criterion.

    Attributes
    ----------
    method : str
        ``"shapiro"`` or ``"damping_weighted"`` (for ``certify(..., method="best")``, the winner).
    alpha, beta, gamma, gamma_d : float
        The invariants (all four are reported whatever the method).
    margin : float
        ``beta*sqrt(alpha) - gamma`` (shapiro) or ``sqrt(alpha) - gamma_d`` (damping_weighted);
        ``-inf`` when not applicable.
    ratio : float
        ``gamma/(beta*sqrt(alpha))`` or ``gamma_d/sqrt(alpha)``; certified iff ``ratio < 1``
        outside the band; ``inf`` when not applicable.
    certified : bool
        True only when asymptotic stability is proven despite rounding.
    applicable : bool
        False when ``Ks`` is not positive definite (``alpha <= 0``): the criterion says nothing.
    inconclusive : bool
        True when rounding errors (or ``rtol``) do not allow a verdict: ratio within the band of 1,
        or ``alpha``/``beta`` indistinguishable from 0.
    admissible_scale : float
        ``t* = 1/ratio``: ``Ka`` scaled by any ``|t| < t*`` stays certified (``inf`` for
        ``Ka = 0``, ``0`` when not applicable). Near ``t*`` the verdict is inconclusive.
    tolerance : float
        Relative half-width of the band actually used (at least ``rtol``).
    reason : str
        One sentence explaining the verdict.
    """

    method: str
    alpha: float
    beta: float
    gamma: float
    gamma_d: float
    margin: float
    ratio: float
    certified: bool
    applicable: bool
    inconclusive: bool
    admissible_scale: float
    tolerance: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python fields (floats may be ``inf``; see ``asymdesign.io.dumps_json``)."""
        return asdict(self)

    def _repr_html_(self) -> str:
        """HTML table for notebooks (:func:`asymdesign.html.certificate_html`)."""
        from .html import certificate_html

        return certificate_html(self)

    @property
    def verdict(self) -> str:
        """``"certified"``, ``"not certified"``, ``"inconclusive"`` or ``"not applicable"``."""
        if self.certified:
            return "certified"
        if self.inconclusive:
            return "inconclusive"
        return "not certified" if self.applicable else "not applicable"


def _shapiro_interval(inv: Invariants) -> tuple[float, float, float]:
    """``gamma/(beta sqrt(alpha))`` and its worst-case lower and upper values."""
    a, da, b, db, g, dg = (inv.alpha, inv.err_alpha, inv.beta, inv.err_beta,
                           inv.gamma, inv.err_gamma)
    den_lo = (b - db) * math.sqrt(a - da) if b > db and a > da else 0.0
    den_hi = (b + db) * math.sqrt(a + da)
    hi = (g + dg) / den_lo if den_lo > 0 else math.inf
    den = b * math.sqrt(a)
    if den == 0.0 or den_hi == 0.0:  # beta or alpha underflows: no ratio, no proof
        return math.inf, math.inf if g > 0 else 0.0, math.inf
    return g / den, max(g - dg, 0.0) / den_hi, hi


def _damping_weighted_interval(inv: Invariants) -> tuple[float, float, float]:
    """``gamma_d/sqrt(alpha)`` and its worst-case lower and upper values.

    Since ``gamma_d <= gamma/beta`` (DESIGN.md 2.2), Theorem 1's upper value is an upper value
    here too; taking the smaller keeps "damping_weighted certifies whatever shapiro certifies"
    true under rounding as well. The proof needs ``Kd`` positive definite: when ``beta`` is zero
    within its error (a Cholesky factorization can succeed on an exactly indefinite float
    matrix), the upper value is infinite.
    """
    a, da, g, dg = inv.alpha, inv.err_alpha, inv.gamma_d, inv.err_gamma_d
    den_lo = math.sqrt(a - da) if a > da else 0.0
    hi = (g + dg) / den_lo if den_lo > 0 else math.inf
    hi = min(hi, _shapiro_interval(inv)[2])
    if inv.beta <= inv.err_beta:  # Kd not positive definite beyond rounding: no proof
        hi = math.inf
    return g / math.sqrt(a), max(g - dg, 0.0) / math.sqrt(a + da), hi


_INTERVALS = {"shapiro": _shapiro_interval, "damping_weighted": _damping_weighted_interval}


def _certificate(inv: Invariants, method: str, rtol: float) -> Certificate:
    figures = {"alpha": inv.alpha, "beta": inv.beta, "gamma": inv.gamma, "gamma_d": inv.gamma_d}
    if inv.alpha <= 0.0:
        zero = inv.alpha + inv.err_alpha > 0.0
        reason = (f"alpha = {inv.alpha:.3g} is zero within rounding (Ks may be singular)" if zero
                  else f"Ks is not positive definite (alpha = {inv.alpha:.3g})")
        reason += ": criterion not applicable"
        return Certificate(method, **figures, margin=-math.inf, ratio=math.inf, certified=False,
                           applicable=False, inconclusive=zero,
                           admissible_scale=0.0, tolerance=rtol, reason=reason)
    ratio, lo, hi = _INTERVALS[method](inv)
    if ratio > 0 and math.isfinite(hi):
        band = max(rtol, hi / ratio - 1.0, 1.0 - lo / ratio)
    else:  # Ka == 0 (no relative width) or alpha/beta indistinguishable from 0
        band = rtol if math.isfinite(hi) else math.inf
    if method == "shapiro":
        margin = inv.beta * math.sqrt(inv.alpha) - inv.gamma
        name = "gamma < beta*sqrt(alpha)"
    else:
        margin = math.sqrt(inv.alpha) - inv.gamma_d
        name = "gamma_d < sqrt(alpha)"
    certified = bool(hi * (1.0 + rtol) < 1.0)
    refuted = bool(lo * (1.0 - rtol) > 1.0)
    inconclusive = not certified and not refuted
    if certified:
        reason = f"{name} holds: ratio {ratio:.6g} < 1 (band {band:.2g})"
    elif refuted:
        reason = f"{name} fails: ratio {ratio:.6g} > 1; stability is not decided by this criterion"
    elif not math.isfinite(hi):
        reason = ("no finite rounding bound (alpha or beta zero within rounding, or figures out of "
                  "float range): inconclusive")
    else:
        reason = f"ratio {ratio:.6g} is within the rounding band {band:.2g} of 1: inconclusive"
    scale = math.inf if ratio == 0.0 else 1.0 / ratio
    return Certificate(method, **figures, margin=margin, ratio=ratio, certified=certified,
                       applicable=True, inconclusive=inconclusive, admissible_scale=scale,
                       tolerance=band, reason=reason)


def _check_method(method: str, allow_best: bool = True) -> None:
    allowed = (*METHODS, "best") if allow_best else METHODS
    if method not in allowed:
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(allowed)}")


def certificates(system: System, *, rtol: float = DEFAULT_RTOL,
                 input_error: InputError | None = None,
                 solver: str = "auto") -> dict[str, Certificate]:
    """Every sound certificate of ``system``, keyed by method (invariants computed once)."""
    inv = invariants(system, input_error, solver=solver)
    return {m: _certificate(inv, m, rtol) for m in METHODS}


def best_of(certs: dict[str, Certificate]) -> Certificate:
    """The strongest certificate: certified before not, then the smallest ratio."""
    return min(certs.values(), key=lambda c: (not c.certified, c.ratio))


def certify(system: System, method: str = "best", *, rtol: float = DEFAULT_RTOL,
            input_error: InputError | None = None, solver: str = "auto") -> Certificate:
    """Certify asymptotic stability of ``M p'' + Kd p' + Kp p = 0`` by a sufficient criterion.

    Parameters
    ----------
    system : System
    method : {"best", "shapiro", "damping_weighted"}
        ``"shapiro"``: ``gamma < beta*sqrt(alpha)`` (Theorem 1 / Corollary 2.1).
        ``"damping_weighted"``: ``rho(Kd^{-1} Ka) < sqrt(alpha)`` (DESIGN.md 2.2).
        ``"best"``: every sound certificate, the strongest reported.
    rtol : float
        Minimum relative half-width of the inconclusive band around ``ratio = 1``.
    input_error : InputError, optional
        Known absolute errors of the input matrices (e.g. computed from other data), added to
        the rounding estimates.
    solver : {"auto", "dense", "sparse"}
        ``"dense"``: LAPACK on dense matrices; ``"sparse"``: Lanczos estimates and levels proved
        by sparse factorizations, never densifying (:mod:`asymdesign.sparse`); ``"auto"``:
        sparse for large sparse systems (:func:`use_sparse_path`).

    Returns
    -------
    Certificate
        ``certified`` is True only when stability is proven beyond the rounding band.
    """
    _check_method(method)
    if rtol < 0 or not math.isfinite(rtol):
        raise ValueError(f"rtol must be a finite non-negative number (got {rtol})")
    if method == "best":
        return best_of(certificates(system, rtol=rtol, input_error=input_error, solver=solver))
    return _certificate(invariants(system, input_error, solver=solver), method, rtol)


def min_damping_scale(system: System, method: str = "damping_weighted",
                      *, rtol: float = DEFAULT_RTOL) -> float:
    """Smallest factor ``d*`` such that ``Kd = d * system.Kd`` is certified for every ``d > d*``.

    Both criteria scale as ``ratio(d) = ratio(1)/d`` (``beta`` grows like ``d``, ``gamma_d`` shrinks
    like ``1/d``), so ``d* = ratio``: Theorem 1 needs ``d > gamma/(beta0 sqrt(alpha))``, the
    damping-weighted bound ``d > gamma_d0/sqrt(alpha)`` (DESIGN.md 2.3). Returns ``inf`` when the
    criterion is not applicable (``Ks`` not positive definite: no damping suffices) and ``0.0`` when
    ``Ka = 0``. Just above ``d*`` the verdict is inconclusive (rounding band).
    """
    cert = certify(system, method, rtol=rtol)
    if not cert.applicable:
        return math.inf
    return cert.ratio


@dataclass(frozen=True)
class DecayRate:
    """A certified exponential decay rate.

    Attributes
    ----------
    method : str
    sigma : float
        Certified rate: every eigenvalue has real part ``<= -sigma`` (``nan`` if none certified).
    certified : bool
        False when the system itself is not certified (no rate can be given).
    abscissa_bound : float
        ``-sigma``, an upper bound on the spectral abscissa.
    bracket : tuple of float
        ``(sigma, sigma_fail)``: ``sigma`` certified; ``sigma_fail`` the smallest tried shift that
        was not (``beta/2`` is the largest shift with ``Kd - 2 sigma M`` positive definite).
    certificate : Certificate or None
        The certificate of the shifted system at ``sigma``.
    """

    method: str
    sigma: float
    certified: bool
    abscissa_bound: float
    bracket: tuple[float, float]
    certificate: Certificate | None

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["bracket"] = list(self.bracket)
        return out


def decay_rate(system: System, method: str = "best", *, rtol: float = DEFAULT_RTOL,
               n_grid: int = 32, xtol: float = 1e-6) -> DecayRate:
    """Largest shift ``sigma`` found for which the shifted system is certified.

    With ``lambda = mu - sigma`` the system becomes ``M``, ``Kd - 2 sigma M``,
    ``Kp - sigma Kd + sigma^2 M`` (DESIGN.md 2.3); a certificate for it bounds the spectral
    abscissa by ``-sigma``. The search scans ``n_grid`` shifts in ``[0, (beta - err_beta)/2)``
    and bisects the first failure to relative width ``xtol``; the returned ``sigma`` is itself
    certified (the certified set need not be an interval, so this is the first boundary from
    ``sigma = 0``). The rounding of the shifted matrices (``Kp - sigma Kd + sigma^2 M`` cancels)
    enters each shifted certificate as an :class:`InputError`.
    """
    _check_method(method)
    base = certify(system, method, rtol=rtol)
    if not base.certified:
        return DecayRate(method, math.nan, False, math.nan, (math.nan, 0.0), None)
    inv = invariants(system)
    sigma_max = 0.5 * (inv.beta - inv.err_beta)  # Kd - 2 sigma M > 0 beyond rounding
    norms = [float(abs(X).sum(axis=0).max()) if sp.issparse(X) else _one_norm(np.asarray(X))
             for X in (system.M, system.Kd, system.Kp)]  # sparse systems stay sparse

    def cert_at(s: float) -> Certificate | None:
        # forming the shifted matrices rounds (with cancellation): their error is input error
        m1, d1, k1 = norms
        e_k = 4.0 * _EPS * (k1 + s * d1 + s * s * m1)
        err = InputError(Ks=e_k, Kd=4.0 * _EPS * (d1 + 2.0 * s * m1), Ka=e_k)
        try:
            c = certify(system.shifted(s), method, rtol=rtol, input_error=err)
        except ModelError:  # Kd - 2 sigma M no longer positive definite
            return None
        return c if c.certified else None

    good, good_cert, bad = 0.0, base, sigma_max
    for s in np.linspace(0.0, sigma_max, n_grid + 1)[1:]:
        c = cert_at(float(s)) if s < sigma_max else None
        if c is None:
            bad = float(s)
            break
        good, good_cert = float(s), c
    while bad - good > xtol * max(bad, 1e-300):
        mid = 0.5 * (good + bad)
        c = cert_at(mid)
        if c is None:
            bad = mid
        else:
            good, good_cert = mid, c
    return DecayRate(good_cert.method if method == "best" else method, good, True, -good,
                     (good, bad), good_cert)
