"""The generalized Lyapunov certificate, proved in floating point (docs/theory.md,
"Lyapunov certificates").

With ``z = (p, p')`` the system is ``B z' = A z``, ``A = [[0, I], [-Kp, -Kd]]``,
``B = [[I, 0], [0, M]]``. If a symmetric ``X`` satisfies

    X > 0   and   W = -(B^T X A + A^T X B) > 0,

then ``V = (B z)^T X (B z)`` decreases strictly along every solution: for an eigenpair
``A v = lambda B v``, ``v^* W v = -2 Re(lambda) (B v)^* X (B v)``; ``W > 0`` forces ``B v != 0``
(so ``B`` is nonsingular) and then ``Re(lambda) < 0``. Conversely every asymptotically stable
system has such an ``X`` for any ``W > 0``, so the certificate is necessary and sufficient up to
rounding.

The candidate ``X`` (:func:`lyapunov_candidate`) may be computed any way: here by
Bartels-Stewart (``scipy.linalg.solve_continuous_lyapunov``) in mass-whitened, time-scaled
coordinates, so that ``W`` is about ``diag(omega^2 M, M)``. Only the proof is rigorous
(:func:`prove_lyapunov`): ``A``, ``B`` are the input floats (negation is exact); the products
carry Higham's componentwise bound (:func:`asymdesign.rigorous.product_with_error`), and
``X > 0``, ``W - E > 0`` are proved by shifted Cholesky factorizations with Higham's
Theorem 10.3 bound (:func:`asymdesign.rigorous.lambda_min_lower_bound_one`), after an exact
power-of-two diagonal scaling. Near the stability boundary ``||X||`` grows like
``1 / |spectral abscissa|`` and the rounding bound eventually exceeds ``lambda_min(W)``: the
verdict is then ``inconclusive``, never ``certified``.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
import scipy.linalg as la
from scipy.linalg import lapack

from ..criteria.registry import ProofMethod, register_proof
from ..errors import ModelError
from ..rigorous import (
    frobenius_upper,
    lambda_min_estimate,
    lambda_min_lower_bound_one,
    product_with_error,
    sum_error,
)
from ..system import System, as_dense

__all__ = ["LYAPUNOV", "LYAPUNOV_BEST_N", "LYAPUNOV_MAX_N", "LyapunovProof", "componentwise_errors",
           "diagonal_scaling", "lyapunov_candidate", "lyapunov_proof", "prove_lyapunov",
           "residual_matrix", "solve_lyapunov", "symmetrization_errors"]

#: Largest ``n`` that :func:`lyapunov_proof` accepts by default: the candidate solves a dense
#: ``2n x 2n`` Lyapunov equation (Schur decomposition, about ``25 (2n)^3`` flops).
LYAPUNOV_MAX_N = 2000
#: Largest ``n`` on which ``method="best"`` and ``compare`` try the proof (about 3 s at
#: ``n = 500`` on one core, ``n = 1000`` about 20 s).
LYAPUNOV_BEST_N = 500
#: Shifts tried for each definiteness proof, as fractions of the estimate of ``lambda_min``.
_FRACTIONS = (1.0 - 2.0 ** -5, 0.5, 2.0 ** -4)


@dataclass(frozen=True)
class LyapunovProof:
    """The outcome of a generalized Lyapunov proof.

    All matrix figures refer to the exactly scaled matrices ``D X D`` and ``D_W W D_W``
    (``D``, ``D_W`` diagonal powers of two that bring their diagonals near 1), so they are
    dimensionless.

    Attributes
    ----------
    certified : bool
        ``X > 0`` and ``W > 0`` are proved: asymptotically stable.
    inconclusive : bool
        The candidate looks right (both estimates positive) but the rounding bound is not
        below the proved margin.
    lambda_x : float
        Proved lower bound on ``lambda_min`` of the scaled ``X`` (0 when none was proved).
    lambda_w : float
        Proved lower bound on ``lambda_min`` of the computed scaled ``W`` (0 when none).
    rounding_w : float
        Proved upper bound on ``||D_W W D_W - fl(D_W fl(W) D_W)||_2`` (rounding of the
        products, of the scaling where it underflows, and the input's own errors, when given).
    margin : float
        ``lambda_w - rounding_w``: positive when ``W > 0`` is proved.
    ratio : float
        ``rounding_w / estimate(lambda_min(D_W fl(W) D_W))``: the share of the margin that
        rounding takes (``< 1`` needed; ``inf`` when the estimate is not positive).
    estimate_x, estimate_w : float
        Floating-point estimates of ``lambda_min`` of the scaled ``X`` and ``W``.
    norm_x : float
        ``||D X D||_F``: the figure that grows like ``1 / |spectral abscissa|`` near the boundary.
    reason : str
        One sentence: what was proved, or which step failed and why.
    seconds : float
        Wall time of the proof (and of the candidate, when it was computed here).
    """

    certified: bool
    inconclusive: bool
    lambda_x: float
    lambda_w: float
    rounding_w: float
    margin: float
    ratio: float
    estimate_x: float
    estimate_w: float
    norm_x: float
    reason: str
    seconds: float = 0.0

    @property
    def refuted(self) -> bool:
        """Always False: a failed Lyapunov proof does not prove instability."""
        return False

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python fields, without ``seconds`` (so that the same input gives the same
        output, e.g. in JSON files; the time is on the object)."""
        out = asdict(self)
        del out["seconds"]
        return out


# ---------------------------------------------------------------------------------------------
# the candidate
# ---------------------------------------------------------------------------------------------
def lyapunov_candidate(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray) -> np.ndarray:
    """A candidate ``X`` for :func:`prove_lyapunov` (not itself a proof).

    With ``M = L L^T``, ``K~ = L^{-1} K L^{-T}`` and ``omega^2`` the mean of ``|diag(Kp~)|``
    (1 when it is zero), the whitened, time-scaled state ``w = (omega L^T p, L^T p')`` obeys
    ``w' = F w`` with ``F = [[0, omega I], [-Kp~ / omega, -Kd~]]``. ``Y`` solves
    ``F^T Y + Y F = -I`` (Bartels-Stewart), and ``X = T^T Y T`` with
    ``T = diag(omega L^T, L^{-1})``, so that in exact arithmetic
    ``W = -(B^T X A + A^T X B) = diag(omega^2 M, M)``.

    Raises
    ------
    ModelError
        When ``M`` is not positive definite in floating point.
    """
    n = M.shape[0]
    Ms = 0.5 * (M + M.T)
    try:
        L = la.cholesky(Ms, lower=True, check_finite=True)
    except (la.LinAlgError, ValueError):
        raise ModelError("M is not positive definite: no Lyapunov candidate") from None

    def whiten(K: np.ndarray) -> np.ndarray:
        Y = la.solve_triangular(L, K, lower=True, check_finite=False)
        return la.solve_triangular(L, Y.T, lower=True, check_finite=False).T

    Kp_w, Kd_w = whiten(Kp), whiten(Kd)
    scale = float(np.mean(np.abs(np.diag(Kp_w))))
    omega = math.sqrt(scale) if scale > 0 and math.isfinite(scale) else 1.0
    F = np.zeros((2 * n, 2 * n))
    F[:n, n:] = omega * np.eye(n)
    F[n:, :n] = -Kp_w / omega
    F[n:, n:] = -Kd_w
    Y = solve_lyapunov(F)
    Linv = la.solve_triangular(L, np.eye(n), lower=True, check_finite=False)
    T = np.zeros((2 * n, 2 * n))
    T[:n, :n] = omega * L.T
    T[n:, n:] = Linv
    with np.errstate(all="ignore"):
        X = T.T @ Y @ T
    return 0.5 * (X + X.T)


def solve_lyapunov(F: np.ndarray) -> np.ndarray:
    """``Y`` with ``F^T Y + Y F = -I`` (a candidate: accuracy is not needed for soundness).

    Bartels-Stewart: the real Schur form ``F = Z T Z^T`` turns the equation into
    ``T^T Y' + Y' T = -I`` with ``Y = Z Y' Z^T``; the quasi-triangular Sylvester equation is
    solved by recursive splitting (Jonsson and Kagstrom's recursive blocked algorithm), so that
    the work is in matrix products, with LAPACK ``dtrsyl`` on blocks of at most
    ``_SYLVESTER_BLOCK`` rows. ``scipy.linalg.solve_continuous_lyapunov`` calls the unblocked
    ``dtrsyl`` on the whole matrix, 5 to 10 times slower from ``2n = 600`` on.
    """
    m = F.shape[0]
    with np.errstate(all="ignore"):
        T, Z = la.schur(F, output="real", check_finite=False)
        Yp = _sylvester_tt(T, T, -np.eye(m))
        Y = Z @ Yp @ Z.T
    return 0.5 * (Y + Y.T)


_SYLVESTER_BLOCK = 64


def _split(T: np.ndarray) -> int:
    """A split point near the middle of a quasi-triangular ``T`` that does not cut a 2x2
    block."""
    k = T.shape[0] // 2
    return k + 1 if T[k, k - 1] != 0.0 else k


def _sylvester_tt(A: np.ndarray, D: np.ndarray, C: np.ndarray) -> np.ndarray:
    """``Z`` with ``A^T Z + Z D = C`` for quasi-upper-triangular ``A`` (m x m), ``D`` (p x p)."""
    m, p = A.shape[0], D.shape[0]
    if max(m, p) <= _SYLVESTER_BLOCK:
        Z, scale, info = lapack.dtrsyl(A, D, C, trana="T", tranb="N", isgn=1)
        if info < 0:
            raise la.LinAlgError(f"dtrsyl failed (info={info})")
        return Z / scale if scale != 1.0 else Z
    if m >= p:
        k = _split(A)
        Z1 = _sylvester_tt(A[:k, :k], D, C[:k])
        Z2 = _sylvester_tt(A[k:, k:], D, C[k:] - A[:k, k:].T @ Z1)
        return np.vstack([Z1, Z2])
    k = _split(D)
    Z1 = _sylvester_tt(A, D[:k, :k], C[:, :k])
    Z2 = _sylvester_tt(A, D[k:, k:], C[:, k:] - Z1 @ D[:k, k:])
    return np.hstack([Z1, Z2])


# ---------------------------------------------------------------------------------------------
# the proof
# ---------------------------------------------------------------------------------------------
def residual_matrix(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray, X: np.ndarray,
                    E_Kd: np.ndarray | None = None, E_Kp: np.ndarray | None = None,
                    E_M: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``fl(W)`` with ``W = -(B^T X A + A^T X B)`` and a componentwise bound ``E >= |W - fl(W)|``.

    ``P = A^T X B`` is formed blockwise: ``G = X B = [X_:1, X_:2 M]``, ``P_1: = -Kp^T G_2:``,
    ``P_2: = G_1: - Kd^T G_2:``; ``W = -(P + P^T)`` is exactly symmetric. ``E_Kd``, ``E_Kp``,
    ``E_M`` (componentwise bounds on errors of ``Kd``, ``Kp``, ``M``, e.g. of forming a vertex
    of a family, or the skew parts removed on input) are carried through, so the bound holds
    for every ``Kd'``, ``Kp'``, ``M'`` within them.

    Each computed non-negative bound below is a sum of at most five rounded operations on
    bounds that are themselves rounded up; the final factor ``1 + 16u`` covers them with
    room (``(1 + u)^5 < 1 + 6u``).
    """
    n = M.shape[0]
    G2, E_G2 = product_with_error(X[:, n:], M, None, E_M)
    G_bot = np.hstack([X[n:, :n], G2[n:]])
    E_bot = np.hstack([np.zeros((n, n)), E_G2[n:]])
    E_top = np.hstack([np.zeros((n, n)), E_G2[:n]])
    H1, E_H1 = product_with_error(Kp.T, G_bot, None if E_Kp is None else E_Kp.T, E_bot)
    H2, E_H2 = product_with_error(Kd.T, G_bot, None if E_Kd is None else E_Kd.T, E_bot)
    G_top = np.hstack([X[:n, :n], G2[:n]])
    with np.errstate(all="ignore"):
        P_bot = G_top - H2
        E_P = np.vstack([E_H1, E_top + E_H2 + sum_error(P_bot)])
        P = np.vstack([-H1, P_bot])
        W = -(P + P.T)
        E_W = (E_P + E_P.T + sum_error(W)) * (1.0 + 16.0 * 2.0 ** -53)
    E_W[np.isnan(E_W)] = np.inf
    return W, E_W


def _diagonal_exponents(S: np.ndarray) -> np.ndarray | None:
    """``k`` with ``2^{2k_i} S_ii`` in ``[1/2, 2)``, or ``None`` when a diagonal entry is not
    positive and finite (then ``S`` is not positive definite)."""
    d = np.diag(S)
    if not np.all(np.isfinite(d)) or np.any(d <= 0):
        return None
    return -np.floor_divide(np.frexp(d)[1].astype(np.int64), 2)


#: Bound on the error of one power-of-two scaling whose result falls below the normal range
#: (rounding to nearest errs by at most half the subnormal spacing ``2^-1074``; charged twice
#: that). Above the normal range's end the scaling is exact.
_SCALING_ERROR = 2.0 ** -1073


def diagonal_scaling(S: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``fl(D S D)`` with ``D = diag(2^k)`` and a componentwise bound on its error, or ``None``
    when an entry is NaN or overflows.

    A scaling by a power of two is exact unless its result is subnormal (then it errs by at
    most ``2^-1075``) or overflows. Entries whose scaling is not exact (checked by scaling
    back) are charged :data:`_SCALING_ERROR`; the others 0. (Refusing such entries instead
    refused many stable systems: the underflow floors of the rounding bound ``E`` are
    subnormal, and a ``W`` with a diagonal above 2 scales them down inexactly.)
    """
    pair = k[:, None] + k[None, :]
    with np.errstate(all="ignore"):
        out = np.ldexp(S, pair)
        back = np.ldexp(out, -pair)
    if np.any(np.isnan(S)) or np.any(np.isinf(out) & np.isfinite(S)):
        return None
    return out, np.where(back == S, 0.0, _SCALING_ERROR)


def _proved_lambda_min(S: np.ndarray, need: float) -> tuple[float, float]:
    """``(estimate, proved lower bound)`` of ``lambda_min(S)``; the bound is 0 when no shift
    proved more than ``need``. The shifts are fractions of the estimate and, last, ``2 need``."""
    est = float(lambda_min_estimate(S[None])[0])
    if not (math.isfinite(est) and est > 0.0):
        return est, 0.0
    best = 0.0
    for fraction in _FRACTIONS:
        lo = lambda_min_lower_bound_one(S, est, (fraction,))
        best = max(best, lo)
        if lo > need:
            return est, lo
    if 0.0 < need < est:
        lo = lambda_min_lower_bound_one(S, 2.0 * need, (1.0,))
        best = max(best, lo)
    return est, best


def prove_lyapunov(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray, X: np.ndarray, *,
                   rtol: float = 0.0, E_Kd: np.ndarray | None = None,
                   E_Kp: np.ndarray | None = None,
                   E_M: np.ndarray | None = None) -> LyapunovProof:
    """Prove ``X > 0`` and ``W = -(B^T X A + A^T X B) > 0`` rigorously (module docstring).

    Parameters
    ----------
    M, Kd, Kp : ndarray, shape (n, n)
        The matrices exactly as the statement is about (``M`` need not be exactly symmetric:
        ``B = diag(I, M)`` as given).
    X : ndarray, shape (2n, 2n)
        Candidate; symmetrized exactly (``(X + X^T)/2`` in floating point is symmetric, and
        the proof is about that matrix).
    rtol : float
        Relative band, finite and ``>= 0`` (else ``ValueError``): ``W > 0`` counts as proved
        only when ``rounding_w (1 + rtol) < lambda_w``.
    E_Kd, E_Kp, E_M : ndarray, optional
        Componentwise bounds on errors of ``Kd``, ``Kp``, ``M``: the proof then holds for
        every system within them.

    Returns
    -------
    LyapunovProof
    """
    t0 = time.perf_counter()
    rtol = _check_rtol(rtol)
    n = M.shape[0]
    if X.shape != (2 * n, 2 * n):
        raise ModelError(f"X has shape {X.shape}, expected {(2 * n, 2 * n)}")
    if not np.all(np.isfinite(X)):
        return _failed("the candidate X has non-finite entries (the solver failed)", t0)
    X = 0.5 * (X + X.T)
    kx = _diagonal_exponents(X)
    scaled_x = None if kx is None or not np.all(np.isfinite(X)) else diagonal_scaling(X, kx)
    if scaled_x is None:
        return _failed("X is not positive definite (a diagonal entry is not positive), or "
                       "its entries are out of float range", t0)
    Xs, dX = scaled_x
    # lambda_min(D X D) >= lambda_min(Xs) - ||D X D - Xs||_2 (Weyl); 0 when the scaling is exact
    need_x = frobenius_upper(dX) if np.any(dX) else 0.0
    est_x, lam_x = _proved_lambda_min(Xs, need_x)
    norm_x = frobenius_upper(np.abs(Xs))
    W, E_W = residual_matrix(M, Kd, Kp, X, E_Kd, E_Kp, E_M)
    kw = _diagonal_exponents(W)
    scaled_w = None if kw is None else diagonal_scaling(W, kw)
    scaled_e = None if kw is None else diagonal_scaling(E_W, kw)
    if scaled_w is None or scaled_e is None:
        return LyapunovProof(False, False, lam_x, 0.0, math.inf, -math.inf, math.inf, est_x,
                             math.nan, norm_x, "W is not positive definite: a diagonal entry "
                             "of W is not positive (the system may be unstable), or W is out "
                             "of float range", time.perf_counter() - t0)
    (Ws, dW), (Es, dE) = scaled_w, scaled_e
    extra = dW + dE  # exact: each entry is 0, 2^-1073 or 2^-1072
    if np.any(extra):
        with np.errstate(all="ignore"):  # round the sum up: one step above the rounded sum
            Es = np.where(extra > 0, np.nextafter(Es + extra, np.inf), Es)
    rounding = frobenius_upper(Es)
    need = rounding * (1.0 + rtol) if math.isfinite(rounding) else math.inf
    est_w, lam_w = _proved_lambda_min(Ws, need)
    ratio = rounding / est_w if est_w > 0 else math.inf
    margin = lam_w - rounding if lam_w > 0 else -math.inf
    x_ok, w_ok = lam_x > need_x, lam_w > need
    certified = x_ok and w_ok
    candidate_fails = not (est_x > 0) or not (est_w > 0)
    reason = _reason(certified, candidate_fails, x_ok, est_x, est_w, lam_w, rounding)
    return LyapunovProof(certified, not certified and not candidate_fails, lam_x, lam_w,
                         rounding, margin, ratio, est_x, est_w, norm_x, reason,
                         time.perf_counter() - t0)


def _check_rtol(rtol: float) -> float:
    """``rtol`` as a float, or ``ValueError`` unless it is finite and non-negative: a negative
    band would lower the requirement below the rounding bound (``rtol <= -1`` drops it),
    which is no proof."""
    try:
        value = float(rtol)
    except (TypeError, ValueError):
        raise ValueError(f"rtol must be a finite non-negative number (got {rtol!r})") from None
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"rtol must be a finite non-negative number (got {rtol!r})")
    return value


def _reason(certified: bool, candidate_fails: bool, x_ok: bool, est_x: float, est_w: float,
            lam_w: float, rounding: float) -> str:
    if certified:
        return (f"X > 0 and W > 0 proved: lambda_min(W) >= {lam_w:.3g} exceeds the rounding "
                f"bound {rounding:.3g}")
    if candidate_fails:
        which = "X" if not est_x > 0 else "W"
        return (f"the candidate fails: {which} is not positive definite in floating point "
                "(the system may be unstable, or too close to the boundary for float64)")
    if not x_ok:
        return "X > 0 could not be proved (too badly conditioned): inconclusive"
    if not math.isfinite(rounding):
        return "the rounding bound of W is not finite (figures out of float range): inconclusive"
    return (f"the rounding bound {rounding:.3g} of W is not below its proved smallest "
            f"eigenvalue (estimate {est_w:.3g}): inconclusive, too close to the boundary")


def _failed(reason: str, t0: float) -> LyapunovProof:
    return LyapunovProof(False, False, 0.0, 0.0, math.inf, -math.inf, math.inf, math.nan,
                         math.nan, math.inf, reason, time.perf_counter() - t0)


def lyapunov_proof(system: System, *, rtol: float = 0.0, max_n: int = LYAPUNOV_MAX_N,
                   X: np.ndarray | None = None, input_error: Any = None) -> LyapunovProof:
    """The generalized Lyapunov certificate of ``system`` as entered (module docstring).

    Parameters
    ----------
    system : System
        Its matrices as entered (``System.entered``) are the statement's ``M``, ``Kd``,
        ``Kp``; any real ``Kd`` and ``Kp`` work. The skew parts removed from ``M`` and ``Kd``
        on input are charged as errors (:func:`symmetrization_errors`), so a certificate holds
        for the stored, symmetrized matrices too, as the criteria's do.
    rtol : float
        Relative band of :func:`prove_lyapunov`.
    max_n : int
        Size limit (default :data:`LYAPUNOV_MAX_N`).
    X : ndarray, optional
        A candidate from elsewhere (default :func:`lyapunov_candidate`).
    input_error : InputUncertainty, optional
        Spectral-norm bounds on errors of ``Ks``, ``Ka``, ``Kd`` and ``G``; each entry of an
        error matrix is at most its spectral norm, so ``E_Kp = (Ks + Ka) 1 1^T`` and
        ``E_Kd = (Kd + G) 1 1^T`` bound them componentwise (:func:`prove_lyapunov`).

    Raises
    ------
    ModelError
        When ``n > max_n``.
    ValueError
        When ``rtol`` is negative or not finite.
    """
    _check_rtol(rtol)
    if system.n > max_n:
        raise ModelError(f"lyapunov: n = {system.n} exceeds the dense size limit {max_n} "
                         "(the candidate is a dense 2n x 2n Lyapunov solve); pass max_n= to "
                         "raise it")
    t0 = time.perf_counter()
    M, Kd, Kp = (as_dense(system.entered(k)) for k in ("M", "Kd", "Kp"))
    if X is None:
        try:
            X = lyapunov_candidate(M, Kd, Kp)
        except (la.LinAlgError, ValueError) as exc:
            return _failed(f"no candidate X: the Lyapunov solver failed ({exc})", t0)
    E_Kd, E_Kp = componentwise_errors(input_error, system.n)
    E_M, S_Kd = symmetrization_errors(system)
    E_Kd = _add_up(E_Kd, S_Kd)
    if system.damping_rounding is not None:  # Kd + G = fl(Kd + G) + E exactly: |E| bounds it
        E_Kd = _add_up(E_Kd, np.abs(as_dense(system.damping_rounding)))
    proof = prove_lyapunov(M, Kd, Kp, np.asarray(X, dtype=np.float64), rtol=rtol, E_Kd=E_Kd,
                           E_Kp=E_Kp, E_M=E_M)
    return replace(proof, seconds=time.perf_counter() - t0)


def symmetrization_errors(system: System) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Componentwise bounds ``(E_M, E_Kd)`` on ``|stored - entered|`` for ``M`` and ``Kd``
    (``None`` where the matrix was not symmetrized on input).

    The criteria charge the skew parts removed on input (:attr:`System.removed_skew`), so a
    certificate holds for the matrices as entered *and* as stored; charging them here gives the
    Lyapunov proof the same meaning (else it could certify an entered ``M`` whose stored,
    symmetrized ``M`` makes the system unstable, within ``1e-10`` of the boundary).
    ``fl(a - b)`` errs by at most ``u |a - b|``, so ``|a - b| <= |fl(a - b)| (1 + 2u)``; the
    product's own rounding is covered by ``1 + 4u``.
    """
    out: list[np.ndarray | None] = []
    for key, stored in (("M", system.M), ("Kd", system.Kd)):
        if key not in system.removed_skew:
            out.append(None)
            continue
        with np.errstate(all="ignore"):
            E = np.abs(as_dense(stored) - as_dense(system.entered(key))) * (
                1.0 + 4.0 * 2.0 ** -53)
        E[np.isnan(E)] = np.inf
        out.append(E)
    return out[0], out[1]


def _add_up(A: np.ndarray | None, B: np.ndarray | None) -> np.ndarray | None:
    """``A + B`` of non-negative bounds, rounded up (``None`` stands for zero)."""
    if A is None or B is None:
        return B if A is None else A
    with np.errstate(all="ignore"):
        return (A + B) * (1.0 + 4.0 * 2.0 ** -53)


def componentwise_errors(input_error: Any, n: int
                         ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Componentwise bounds ``(E_Kd, E_Kp)`` from an ``InputUncertainty`` (``None`` for none):
    ``|E_ij| <= ||E||_2``, so a spectral-norm bound ``e`` is the matrix ``e 1 1^T``; the
    symmetric and skew parts add (rounded up)."""
    if input_error is None:
        return None, None
    up = 1.0 + 4.0 * 2.0 ** -53
    e_kp = (float(input_error.Ks) + float(input_error.Ka)) * up
    e_kd = (float(input_error.Kd) + float(input_error.G)) * up
    # a negative or NaN "bound" is no bound: charge infinity (no proof), never less
    e_kp = e_kp if e_kp >= 0.0 and min(input_error.Ks, input_error.Ka) >= 0.0 else math.inf
    e_kd = e_kd if e_kd >= 0.0 and min(input_error.Kd, input_error.G) >= 0.0 else math.inf
    ones = np.ones((n, n))
    return (e_kd * ones if e_kd else None), (e_kp * ones if e_kp else None)


def _run(system: System, rtol: float, input_error: Any = None) -> LyapunovProof:
    return lyapunov_proof(system, rtol=rtol, input_error=input_error)


#: The registry entry (``certify(system, method="lyapunov")``).
LYAPUNOV = register_proof(ProofMethod(
    name="lyapunov",
    label="Lyapunov proof (lyapunov)",
    short_label="Lyapunov proof",
    condition="X > 0 and -(B^T X A + A^T X B) > 0, proved in floating point",
    run=_run,
    max_n=LYAPUNOV_BEST_N,
    source='docs/theory.md, "Lyapunov certificates"',
    color="tab:green",
))
