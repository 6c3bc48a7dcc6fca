"""Sparse linear algebra for large systems: verified definiteness, extreme eigenvalues, and the
sparse certificate figures (docs/theory.md, "Certificates"; docs/theory.md, "Definiteness proofs";
issue 6).

The certificate on a sparse system never trusts an iterative eigenvalue estimate. Lanczos
(ARPACK, shift-invert with a sparse LU) only *chooses* levels ``a < alpha``, ``b < beta``,
``g > gamma`` and ``t > gamma_d``; each level is then *proved* by a sparse ``LDL^T``
factorization of a matrix that is positive definite exactly when the level is right:

=================  =========================================  ===============================
figure             matrix proved positive definite             consequence
=================  =========================================  ===============================
``alpha > a``      ``Ks - a M``                                 Courant–Fischer
``beta > b``       ``Kd - b M``
``gamma < g``      ``[[g M, Ka], [Ka^T, g M]]``                 Schur complement
                                                                ``g^2 M - Ka^T M^{-1} Ka > 0``
``gamma_d < t``    ``[[t Kd, Ka], [Ka^T, t Kd]]``               Schur complement
=================  =========================================  ===============================

Proof of definiteness in floating point (:func:`verify_positive_definite`). For symmetric ``S``
with positive diagonal ``Dg = diag(S)`` and a scaled shift ``tau``, SuperLU factors the computed
``B = fl(S - tau Dg)`` with a symmetric fill-reducing permutation and no pivoting,
``P B P^T = L U`` (``L`` unit lower). If every pivot ``u_i`` is positive, write
``L U = L D L^T + L (U - D L^T)`` with ``D = diag(u)``; the LU backward error is
``|Delta| <= gamma_w |L||U|`` (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed.,
Thm 9.3; ``gamma_w = w u / (1 - w u)``, ``w`` the longest inner product, here bounded by the
largest column count of ``L``). Hence ``S = P^T (L D L^T + Z) P + tau Dg - F`` with
``|Z| <= |L||U - D L^T| + gamma_w |L||U|`` and ``F`` the error of forming ``B``, and::

    lambda_min(Dg^{-1/2} S Dg^{-1/2}) >= tau - ||Dg^{-1/2} (P^T Z P - F) Dg^{-1/2}||_inf  > 0

proves ``S`` positive definite (``L D L^T`` is positive semidefinite; the scaled matrices are
symmetric, so their 2-norm is at most their inf-norm, bounded with nonnegative row sums). The
diagonal scaling makes the test independent of badly scaled degrees of freedom, and the short
inner products of banded and FE matrices keep ``gamma_w`` near ``eps``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import ModelError

__all__ = [
    "PDProof",
    "SparseSpectrumEstimate",
    "lambda_min_lower",
    "prove_level",
    "rightmost_eigenvalues",
    "sparse_figures",
    "verify_positive_definite",
]

_U = float(np.finfo(np.float64).eps) / 2.0  # unit roundoff
#: Entries, pivots and shifts must lie in this range for the rounding bound (no under/overflow).
_SAFE_MIN, _SAFE_MAX = 2.0 ** -960, 2.0 ** 960
#: Relative gaps tried, in turn, between a Lanczos estimate and the level that is proved.
LEVEL_GAPS = (1e-10, 1e-8, 1e-6, 1e-4, 1e-2)
#: Below this size the estimates use dense symmetric eigensolvers (ARPACK needs k < n).
_DENSE_ESTIMATE_LIMIT = 64


def _gamma(w: int) -> float:
    """Higham's ``gamma_w = w u / (1 - w u)``."""
    wu = w * _U
    return wu / (1.0 - wu)


@dataclass(frozen=True)
class PDProof:
    """Outcome of :func:`verify_positive_definite`.

    Attributes
    ----------
    proved : bool
        True when ``S`` is proven positive definite.
    tau : float
        Scaled shift used.
    bound : float
        Upper bound on ``||Dg^{-1/2} (P^T Z P - F) Dg^{-1/2}||`` (``inf`` when not factored).
    reason : str
    """

    proved: bool
    tau: float
    bound: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _row_sums_scaled(X: sp.spmatrix, s: np.ndarray) -> np.ndarray:
    """``s * (|X| s)``: row sums of ``diag(s) |X| diag(s)``."""
    return s * (abs(X) @ s)


def _ldlt(B: sp.csc_matrix):
    """SuperLU ``P B P^T = L U`` with symmetric ordering and no pivoting, or ``None``."""
    try:
        lu = spla.splu(B, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True})
    except RuntimeError:  # exactly singular pivot
        return None
    if not np.array_equal(lu.perm_r, lu.perm_c):
        return None
    return lu


def verify_positive_definite(S: sp.spmatrix, *, formation: np.ndarray | None = None,
                             extra: float = 0.0, tau: float | None = None) -> PDProof:
    """Prove that the symmetric sparse matrix ``S`` is positive definite (module docstring).

    Parameters
    ----------
    S : scipy.sparse matrix
        Symmetric, as computed; its exact value is ``S - E`` with ``|E| <= formation``.
    formation : ndarray, optional
        Row sums of ``Dg^{-1/2} |E| Dg^{-1/2}`` for the rounding made while forming ``S``
        (see :func:`_formation_rows`); zero when ``S`` is exact.
    extra : float
        A further bound on the scaled 2-norm of errors to absorb (known input errors).
    tau : float, optional
        Scaled shift; default ``16 gamma_w (w + 1)`` with ``w`` the largest row count of ``S``.

    Returns
    -------
    PDProof
    """
    S = sp.csc_matrix(S)
    n = S.shape[0]
    dg = S.diagonal()
    if not np.all(dg > 0.0) or not np.all(np.isfinite(dg)):
        return PDProof(False, 0.0, math.inf, "a diagonal entry is not positive")
    mags = np.abs(S.data[S.data != 0.0])
    if mags.size and (mags.min() < _SAFE_MIN or mags.max() > _SAFE_MAX):
        # Higham's bound assumes no underflow or overflow: refuse rather than guess
        return PDProof(False, 0.0, math.inf, "entries outside the range where the rounding "
                       "bound holds (|x| in [2^-960, 2^960])")
    s = 1.0 / np.sqrt(dg)
    w0 = int(np.max(np.diff(S.indptr))) if n else 1
    taus = [tau] if tau is not None else [16.0 * _gamma(w0 + 1) * (w0 + 1)]
    last = PDProof(False, taus[0], math.inf, "not attempted")
    for attempt in range(3):
        t = taus[attempt]
        B = sp.csc_matrix(S - sp.diags(t * dg))
        lu = _ldlt(B)
        if lu is None:
            return PDProof(False, t, math.inf, "the LDL^T factorization broke down (zero pivot "
                           "or pivoting)")
        u = lu.U.diagonal()
        if not np.all(u > 0.0):
            return PDProof(False, t, math.inf,
                           f"non-positive pivot {float(np.min(u)):.3g} in LDL^T")
        if np.min(u) < _SAFE_MIN or np.max(u) > _SAFE_MAX:
            return PDProof(False, t, math.inf, "a pivot is outside the range where the "
                           "rounding bound holds")
        bound = _residual_bound(lu, B, s, dg, t, formation, extra)
        if bound < t:
            return PDProof(True, t, bound, "all pivots positive and the rounding bound "
                           f"{bound:.3g} < shift {t:.3g}")
        last = PDProof(False, t, bound, f"rounding bound {bound:.3g} >= shift {t:.3g}")
        if attempt < 2 and tau is None and bound < 1e-3:
            taus.append(4.0 * bound)  # the bound barely depends on the shift: retry above it
        else:
            break
    return last


def _residual_bound(lu, B: sp.csc_matrix, s: np.ndarray, dg: np.ndarray, tau: float,
                    formation: np.ndarray | None, extra: float) -> float:
    """Bound on ``||Dg^{-1/2} (P^T Z P - F) Dg^{-1/2}||_inf`` (module docstring)."""
    L, U = lu.L.tocsr(), lu.U.tocsr()
    sp_ = np.empty_like(s)
    sp_[lu.perm_r] = s  # scaling in the permuted ordering
    D = sp.diags(U.diagonal())
    W = U - D @ L.T.tocsr()
    # inner products behind l_ij, u_ij run over a row or a column of L: take the longer
    w = int(max(np.max(np.diff(L.tocsc().indptr)), np.max(np.diff(L.indptr))))
    absL, absU, absW = abs(L), abs(U), abs(W)
    absD = abs(D)
    rows_z = (sp_ * (absL @ (absW @ sp_)) + _gamma(w + 1) * sp_ * (absL @ (absU @ sp_))
              # forming W = U - D L^T rounds each d_k l_jk and the difference once more
              + _gamma(2) * sp_ * (absL @ (absU @ sp_) + absL @ (absD @ (abs(L.T) @ sp_))))
    # forming B = S - tau Dg rounds once more per entry
    rows_b = _U * (_row_sums_scaled(B, s) + tau)
    total = np.max(rows_z) + np.max(rows_b)
    if formation is not None:
        total += float(np.max(formation))
    # the sums above are themselves rounded (nonnegative terms): inflate generously
    return float(total * (1.0 + _gamma(4 * (w + 2))) * 1.01 + extra)


def _formation_rows(parts: list[tuple[float, sp.spmatrix]], s: np.ndarray) -> np.ndarray:
    """Row sums of ``diag(s) |E| diag(s)`` for ``S = sum c_k X_k`` formed in floating point.

    Each entry of ``S`` sums at most ``len(parts)`` products (each product and sum rounds once),
    and every ``X_k`` itself carries a relative error ``u`` (``Ks``, ``Ka`` are formed from
    ``Kp`` by one rounded addition), so ``|E| <= gamma_{2 len(parts) + 1} sum |c_k| |X_k|``.
    """
    g = _gamma(2 * len(parts) + 1)
    rows = np.zeros_like(s)
    for c, X in parts:
        if X.nnz:
            rows += abs(c) * _row_sums_scaled(X, s)
    return g * rows


@dataclass(frozen=True)
class LevelProof:
    """A proved level: ``value`` and the gap used (``math.inf`` gap when none was proved)."""

    value: float
    gap: float
    proof: PDProof


def prove_level(build, estimate: float, direction: int, *, extra: float = 0.0) -> LevelProof:
    """Prove ``level = estimate (1 - direction gap)`` for the first gap in ``LEVEL_GAPS``.

    ``build(level)`` returns ``(S, formation_parts, s)``-style data through a callable:
    ``build(level) -> (S, parts)`` with ``S = sum c_k X_k`` the matrix whose definiteness
    proves the level. ``direction = +1`` proves a lower bound (``alpha``, ``beta``), ``-1`` an
    upper bound (``gamma``, ``gamma_d``).
    """
    last = PDProof(False, 0.0, math.inf, "no level tried")
    for gap in LEVEL_GAPS:
        level = estimate * (1.0 - direction * gap)
        S, parts = build(level)
        dg = S.diagonal()
        if not np.all(dg > 0.0):
            last = PDProof(False, 0.0, math.inf, "a diagonal entry is not positive")
            continue
        s = 1.0 / np.sqrt(dg)
        extra_s = extra * float(np.max(s)) ** 2
        last = verify_positive_definite(S, formation=_formation_rows(parts, s), extra=extra_s)
        if last.proved:
            return LevelProof(level, gap, last)
    return LevelProof(math.nan, math.inf, last)


def lambda_min_lower(A: sp.spmatrix, tol: float = 1e-8) -> float:
    """A proved lower bound on ``lambda_min(A)`` of a sparse symmetric matrix (0 if none).

    A shift-invert Lanczos estimate chooses the level; :func:`prove_level` proves
    ``A - a I`` positive definite (module docstring), so ``lambda_min(A) > a``.
    """
    A = sp.csr_matrix(A)
    eye = sp.identity(A.shape[0], format="csr")
    try:
        estimate = _smallest(A, eye, tol)
    except (ModelError, RuntimeError, spla.ArpackError):
        return 0.0
    if not (math.isfinite(estimate) and estimate > 0.0):
        return 0.0
    proof = prove_level(lambda a: (A - a * eye, [(1.0, A), (a, eye)]), estimate, +1)
    return float(proof.value) if math.isfinite(proof.value) and proof.value > 0 else 0.0


# ---------------------------------------------------------------------------------------------
# Lanczos estimates
# ---------------------------------------------------------------------------------------------
def _splu_solver(A: sp.spmatrix, name: str):
    try:
        lu = spla.splu(sp.csc_matrix(A))
    except RuntimeError:
        raise ModelError(f"{name} is singular (sparse LU failed)") from None
    return lu.solve


def _smallest(A: sp.spmatrix, M: sp.spmatrix, tol: float) -> float:
    """Generalized eigenvalue of ``(A, M)`` nearest zero (the smallest when ``A`` is PD)."""
    n = A.shape[0]
    if n <= _DENSE_ESTIMATE_LIMIT:
        import scipy.linalg as la

        return float(la.eigh(A.toarray(), M.toarray(), eigvals_only=True)[0])
    solve = _splu_solver(A, "the stiffness pencil")
    op = spla.LinearOperator((n, n), matvec=solve, dtype=np.float64)
    vals = _eigsh(A, k=1, M=M, sigma=0.0, which="LM", OPinv=op, tol=tol)
    return float(vals[0])


def _nearest(A: sp.spmatrix, M: sp.spmatrix, sigma: float, tol: float) -> float:
    """Generalized eigenvalue of ``(A, M)`` nearest ``sigma`` (shift-invert Lanczos)."""
    n = A.shape[0]
    if n <= _DENSE_ESTIMATE_LIMIT:
        import scipy.linalg as la

        lam = la.eigh(A.toarray(), M.toarray(), eigvals_only=True)
        return float(lam[np.argmin(np.abs(lam - sigma))])
    solve = _splu_solver(A - sigma * M, "the shifted pencil")
    op = spla.LinearOperator((n, n), matvec=solve, dtype=np.float64)
    return float(_eigsh(A, k=1, M=M, sigma=sigma, which="LM", OPinv=op, tol=tol)[0])


def _start(n: int) -> np.ndarray:
    """Deterministic ARPACK start vector (reproducible figures, also across Dask workers)."""
    return 1.0 + 0.5 * np.sin(np.arange(n) * 0.618034)


def _eigsh(A, **kw) -> np.ndarray:
    """``eigsh`` eigenvalues with a deterministic start and an iteration cap.

    On no convergence the converged Ritz values are used if there are any; otherwise a short
    power iteration gives the estimate. Either way the estimate only chooses a level: the
    level is proved separately, so a poor estimate costs sharpness, never soundness.
    """
    n = A.shape[0]
    try:
        return spla.eigsh(A, v0=_start(n), maxiter=max(300, n // 10),
                          return_eigenvectors=False, **kw)
    except spla.ArpackNoConvergence as exc:
        if len(exc.eigenvalues):
            return np.asarray(exc.eigenvalues)
    return np.array([_power(A, kw)])


def _power(A, kw: dict) -> float:
    """Rayleigh quotient after 50 (shift-inverted) power steps, the fallback estimate."""
    op, M = kw.get("OPinv"), kw.get("M")
    x = _start(A.shape[0])
    for _ in range(50):
        y = op @ (M @ x) if op is not None else kw["Minv"] @ (A @ x)
        x = y / np.linalg.norm(y)
    num, den = float(x @ (A @ x)), float(x @ (M @ x))
    return num / den


def _skew_pencil_max(Ka: sp.spmatrix, B: sp.spmatrix, tol: float) -> float:
    """Estimate ``||R^{-1} Ka R^{-T}||_2`` (``B = R R^T``): ``gamma`` for ``B = M``, ``gamma_d``
    for ``B = Kd``.

    It is the largest eigenvalue of the sparse symmetric pencil ``(H, blockdiag(B, B))`` with
    ``H = [[0, Ka], [Ka^T, 0]]`` (eigenvalues ``+-`` the singular values of the whitened
    ``Ka``). A rough Lanczos value on ``Ka^T B^{-1} Ka`` (tolerance 1e-3) gives a shift
    ``sigma`` that is raised until ``sigma blockdiag(B, B) + H`` is proved positive definite
    (``sigma`` is then above the spectrum); shift-invert Lanczos at ``sigma`` then converges
    fast to the top eigenvalue even when the spectrum's top is a dense cluster (long
    friction-coupled chains), where plain Lanczos needs thousands of restarts.
    """
    if Ka.nnz == 0:
        return 0.0
    scale = float(abs(Ka).max())  # estimate on Ka / max|Ka| (no underflow of Ka^T B^-1 Ka)
    if not (math.isfinite(scale) and scale > 0.0):
        return math.nan
    return scale * _skew_pencil_max_scaled(Ka / scale, B, tol)


def _skew_pencil_max_scaled(Ka: sp.spmatrix, B: sp.spmatrix, tol: float) -> float:
    n = Ka.shape[0]
    if n <= _DENSE_ESTIMATE_LIMIT:
        import scipy.linalg as la

        Kd_ = Ka.toarray()
        G = Kd_.T @ la.solve(B.toarray(), Kd_, assume_a="pos")
        top = la.eigh(0.5 * (G + G.T), B.toarray(), eigvals_only=True)[-1]
        return math.sqrt(max(float(top), 0.0))
    solve = _splu_solver(B, "the whitening matrix")
    KaT = sp.csr_matrix(Ka.T)
    A = spla.LinearOperator((n, n), matvec=lambda x: KaT @ solve(Ka @ x), dtype=np.float64)
    Minv = spla.LinearOperator((n, n), matvec=solve, dtype=np.float64)
    rough = math.sqrt(max(float(np.max(_eigsh(A, k=1, M=B, Minv=Minv, which="LA", tol=1e-3,
                                               ncv=min(n, 24)))), 0.0))
    if rough == 0.0:
        return 0.0
    Bb, H = _block_parts(B, Ka)
    sigma = rough * (1.0 + 1e-3)
    for _ in range(8):
        if verify_positive_definite(sigma * Bb + H).proved:
            break
        sigma *= 1.25
    else:
        return rough
    Hs = sp.csc_matrix(H - sigma * Bb)
    solve_s = _splu_solver(Hs, "the shifted skew pencil")
    op = spla.LinearOperator(Hs.shape, matvec=solve_s, dtype=np.float64)
    vals = _eigsh(sp.csr_matrix(H), k=1, M=Bb, sigma=sigma, which="LM", OPinv=op, tol=tol)
    top = float(np.max(vals))
    return min(max(top, rough), sigma)


# ---------------------------------------------------------------------------------------------
# certificate figures
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SparseFigures:
    """Estimates and bounds of ``alpha, beta, gamma, gamma_d`` on a sparse system.

    ``alpha_level <= alpha <= alpha_upper`` (likewise ``beta``) and
    ``gamma_lower <= gamma <= gamma_level`` (likewise ``gamma_d``): the ``*_level`` sides are
    proved by factorizations (``nan`` when none could be proved: the certificate is then
    inconclusive), the other sides are Rayleigh quotients (they only serve refutation).
    """

    alpha: float
    beta: float
    gamma: float
    gamma_d: float
    alpha_level: float
    beta_level: float
    gamma_level: float
    gamma_d_level: float
    alpha_upper: float
    beta_upper: float
    gamma_lower: float
    gamma_d_lower: float
    notes: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["notes"] = list(self.notes)
        return out


def _block(scale: float, B: sp.spmatrix, Ka: sp.spmatrix) -> sp.csc_matrix:
    """``[[scale B, Ka], [Ka^T, scale B]]``: positive definite iff ``||R^{-1} Ka R^{-T}|| <
    scale`` (``B = R R^T``; Schur complement ``scale B - Ka^T (scale B)^{-1} Ka``)."""
    return sp.bmat([[scale * B, Ka], [Ka.T, scale * B]], format="csc")


def _block_parts(B: sp.spmatrix, Ka: sp.spmatrix) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """``blockdiag(B, B)`` and ``[[0, Ka], [Ka^T, 0]]`` (for the formation-error bound)."""
    return (sp.block_diag([B, B], format="csr"),
            sp.bmat([[None, Ka], [Ka.T, None]], format="csr"))


def sparse_figures(M: sp.spmatrix, Kd: sp.spmatrix, Ks: sp.spmatrix, Ka: sp.spmatrix, *,
                   input_error: Any = None, tol: float = 1e-8,
                   damping_definite: bool = True) -> SparseFigures:
    """Lanczos estimates of the four figures and the levels proved around them.

    Parameters
    ----------
    M, Kd, Ks, Ka : scipy.sparse matrices
        Mass, damping, symmetric and skew stiffness (``M`` symmetric positive definite, ``Kd``
        symmetric positive semidefinite).
    input_error : criteria.InputUncertainty, optional
        Known 2-norm bounds of the errors of ``Ks``, ``Kd``, ``Ka``; absorbed in the proofs.
    tol : float
        ARPACK relative tolerance of the estimates.
    damping_definite : bool
        False for a ``Kd`` that is only positive semidefinite (``System.damping_definite``):
        ``beta`` and ``gamma_d`` are then not estimated (``beta = 0``, ``gamma_d = inf``, their
        levels NaN: nothing proved), since shift-invert on a singular ``Kd`` cannot work.

    Returns
    -------
    SparseFigures
    """
    M, Kd, Ks = (sp.csr_matrix(X) for X in (M, Kd, Ks))
    Ka = sp.csr_matrix(Ka)
    Ka.eliminate_zeros()
    e_ks, e_kd, e_ka = ((input_error.Ks, input_error.Kd, input_error.Ka) if input_error
                        else (0.0, 0.0, 0.0))
    notes: list[str] = []
    m_proof = verify_positive_definite(M)  # Courant-Fischer and both theorems need M > 0
    if not m_proof.proved:
        nan = math.nan
        return SparseFigures(nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan,
                             (f"M: positive definiteness not proved ({m_proof.reason})",))
    beta = _smallest(Kd, M, tol) if damping_definite else 0.0
    alpha = _smallest(Ks, M, tol) if _is_pd(Ks) else _indefinite_alpha(Ks, M, tol)
    gamma = _skew_pencil_max(Ka, M, tol)
    gamma_d = _skew_pencil_max(Ka, Kd, tol) if damping_definite else math.inf

    def lower(name: str, X: sp.spmatrix, value: float, extra: float) -> tuple[float, float]:
        if not value > 0.0:
            return value, math.nan, value

        def build(a: float):
            return X - a * M, [(1.0, X), (a, M)]

        proof = prove_level(build, value, +1, extra=extra)
        if math.isfinite(proof.value) and proof.gap > LEVEL_GAPS[0]:
            # refine: shift-invert at the proved level (below the spectrum) converges fast
            refined = min(_nearest(X, M, proof.value, 1e-12), value)
            better = prove_level(build, refined, +1, extra=extra)
            if better.value > proof.value:
                value, proof = refined, better
        if not math.isfinite(proof.value):
            notes.append(f"{name}: no level proved ({proof.proof.reason})")
            return value, proof.value, value
        return value, proof.value, _rayleigh_bound(X, M, proof.value, +1, value)

    def upper(name: str, B: sp.spmatrix, value: float, extra: float) -> tuple[float, float]:
        if Ka.nnz == 0:  # structurally zero: exactly 0, nothing to prove
            return 0.0, 0.0
        if not (math.isfinite(value) and value > 0.0):  # no estimate: no level
            notes.append(f"{name}: no usable estimate ({value!r}); not proved")
            return math.nan, 0.0
        diag_part, skew_part = _block_parts(B, Ka)
        proof = prove_level(lambda g: (_block(g, B, Ka), [(g, diag_part), (1.0, skew_part)]),
                            value, -1, extra=extra)
        if not math.isfinite(proof.value):
            notes.append(f"{name}: no level proved ({proof.proof.reason})")
            return proof.value, value
        return proof.value, _rayleigh_bound(skew_part, diag_part, proof.value, -1, value)

    if damping_definite:
        beta, beta_level, beta_upper = lower("beta", Kd, beta, e_kd)
    else:
        beta_level = beta_upper = gamma_d_level = gamma_d_lower = math.nan
        notes.append("Kd is only positive semidefinite: beta = 0, gamma_d undefined")
    alpha, alpha_level, alpha_upper = lower("alpha", Ks, alpha, e_ks)
    gamma_level, gamma_lower = upper("gamma", M, gamma, e_ka)
    if damping_definite:
        # the block's input error is e_ka + t e_kd at the level t <= gamma_d (1 + largest gap)
        gamma_d_level, gamma_d_lower = upper("gamma_d", Kd, gamma_d,
                                             e_ka + gamma_d * (1.0 + LEVEL_GAPS[-1]) * e_kd)
    return SparseFigures(alpha, beta, gamma, gamma_d, alpha_level, beta_level, gamma_level,
                         gamma_d_level, alpha_upper, beta_upper, gamma_lower, gamma_d_lower,
                         tuple(notes))


def _rayleigh_bound(X: sp.spmatrix, B: sp.spmatrix, level: float, direction: int,
                    fallback: float) -> float:
    """The other side of a proved level: a Rayleigh quotient of ``(X, B)``.

    Three steps of inverse iteration at the proved ``level`` (just outside the spectrum's end,
    so they converge to the extreme eigenvector) give ``z``; ``z^T X z / z^T B z`` is ``>=
    lambda_min`` (``direction = +1``) or ``<= lambda_max`` (``-1``) by Courant–Fischer, and the
    rounding of both inner products (``gamma_n |z|^T |X| |z|``) is added on the safe side.
    ``fallback`` (the Lanczos value) is returned when the iteration breaks down.
    """
    n = X.shape[0]
    try:
        lu = spla.splu(sp.csc_matrix(X - level * B))
    except RuntimeError:
        return fallback
    z = _start(n)
    for _ in range(3):
        z = lu.solve(B @ z)
        nz = np.linalg.norm(z)
        if not (math.isfinite(nz) and nz > 0):
            return fallback
        z = z / nz
    az = np.abs(z)
    g = _gamma(n + 2)
    num, num_err = float(z @ (X @ z)), g * float(az @ (abs(X) @ az))
    den, den_err = float(z @ (B @ z)), g * float(az @ (abs(B) @ az))
    if den - den_err <= 0:
        return fallback
    if direction > 0:
        hi = num + num_err
        return hi / (den - den_err) if hi >= 0 else hi / (den + den_err)
    lo = num - num_err
    return lo / (den + den_err) if lo >= 0 else lo / (den - den_err)


def _is_pd(X: sp.spmatrix) -> bool:
    """Heuristic definiteness test used only to choose the estimator (never to certify)."""
    if np.any(X.diagonal() <= 0.0):
        return False
    lu = _ldlt(sp.csc_matrix(X))
    return lu is not None and bool(np.all(lu.U.diagonal() > 0.0))


def _indefinite_alpha(Ks: sp.spmatrix, M: sp.spmatrix, tol: float) -> float:
    """An estimate of ``alpha <= 0`` for an indefinite (or singular) ``Ks``.

    The smallest of the eigenvalues of ``(Ks, M)`` nearest a shift below the spectrum's
    negative part found by shift-invert Lanczos; reported, never used to certify.
    """
    n = Ks.shape[0]
    if n <= _DENSE_ESTIMATE_LIMIT:
        import scipy.linalg as la

        return float(la.eigh(Ks.toarray(), M.toarray(), eigvals_only=True)[0])
    m_min = _smallest(M, sp.identity(n, format="csr"), 1e-6)
    shift = -float(abs(Ks).sum(axis=1).max()) / max(m_min, 1e-300)  # below the spectrum
    try:
        vals = _eigsh(Ks, k=1, M=M, sigma=shift, which="LM", tol=tol)
        return float(np.min(vals))
    except (RuntimeError, spla.ArpackError):
        vals = _eigsh(Ks, k=min(6, n - 2), M=M, sigma=0.0, which="LM", tol=tol)
        return float(min(np.min(vals), 0.0))


# ---------------------------------------------------------------------------------------------
# rightmost eigenvalues (exact reference estimate)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SparseSpectrumEstimate:
    """Rightmost eigenvalues found by shift-invert Arnoldi on the sparse pencil.

    An *estimate*: Arnoldi returns the eigenvalues nearest each shift and can miss others, so
    ``abscissa`` is a lower bound on the true spectral abscissa only if the found eigenvalues
    are accurate, and never proves stability. Use it to compare with a certificate.

    Attributes
    ----------
    eigenvalues : ndarray of complex
        Distinct eigenvalues found (sorted by decreasing real part).
    abscissa : float
        Largest real part among them.
    shifts : ndarray of complex
        Shifts used.
    residuals : ndarray
        Relative residuals ``||(lambda^2 M + lambda Kd + Kp) v|| / (|lambda|^2 ||M|| + ...)``.
    note : str
    """

    eigenvalues: np.ndarray
    abscissa: float
    shifts: np.ndarray
    residuals: np.ndarray
    note: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "eigenvalues_real": self.eigenvalues.real.tolist(),
            "eigenvalues_imag": self.eigenvalues.imag.tolist(),
            "abscissa": self.abscissa,
            "shifts_imag": self.shifts.imag.tolist(),
            "shifts_real": self.shifts.real.tolist(),
            "residuals": self.residuals.tolist(),
            "note": self.note,
        }


def _default_shifts(M: sp.spmatrix, Ks: sp.spmatrix, num: int) -> np.ndarray:
    """Shifts ``i omega`` spread geometrically over the undamped frequencies' range."""
    n = M.shape[0]
    dm = M.diagonal()
    ratios = np.abs(Ks.diagonal()) / dm
    hi = float(np.max(abs(Ks).sum(axis=1).A.ravel() / dm)) if n else 1.0
    lo = float(np.min(ratios[ratios > 0])) if np.any(ratios > 0) else hi
    lo = max(lo * 1e-4, hi * 1e-12)
    return 1j * np.geomspace(math.sqrt(lo), math.sqrt(hi), num)


def rightmost_eigenvalues(M: Any, Kd: Any, Kp: Any, *, k: int = 6,
                          shifts: Any = None, num_shifts: int = 8,
                          tol: float = 1e-10) -> SparseSpectrumEstimate:
    """Eigenvalues of ``lambda^2 M + lambda Kd + Kp`` near shifts, by shift-invert Arnoldi.

    The pencil ``A = [[0, I], [-Kp, -Kd]]``, ``B = [[I, 0], [0, M]]``
    (docs/theory.md, "Exact references") is factored once per shift ``sigma`` (complex sparse LU of
    ``A - sigma B``); ARPACK finds the ``k`` eigenvalues ``nu`` of largest modulus of
    ``(A - sigma B)^{-1} B``, i.e. ``lambda = sigma + 1/nu`` nearest ``sigma``. Default shifts:
    ``num_shifts`` points on the positive imaginary axis spanning the undamped frequencies
    (eigenvalues come in conjugate pairs).

    Returns
    -------
    SparseSpectrumEstimate
        An estimate that can miss eigenvalues; never used to certify.
    """
    M, Kd, Kp = (sp.csr_matrix(X, dtype=np.float64) for X in (M, Kd, Kp))
    n = M.shape[0]
    I = sp.identity(n, format="csr")
    Z = sp.csr_matrix((n, n))
    A = sp.bmat([[Z, I], [-Kp, -Kd]], format="csc")
    B = sp.bmat([[I, Z], [Z, M]], format="csc")
    Ks = 0.5 * (Kp + Kp.T)
    sig = (np.asarray(shifts, dtype=complex).ravel() if shifts is not None
           else _default_shifts(M, Ks, num_shifts))
    kk = max(1, min(k, 2 * n - 2))
    found: list[complex] = []
    vectors: list[np.ndarray] = []
    if 2 * n <= _DENSE_ESTIMATE_LIMIT // 4:  # tiny: ARPACK needs k < 2n - 1
        import scipy.linalg as la

        found = la.eigvals(A.toarray(), B.toarray()).tolist()
        sig = np.zeros(0, dtype=complex)
    for s in sig:
        try:
            lu = spla.splu(sp.csc_matrix(A - s * B, dtype=complex))
        except RuntimeError:  # the shift is an eigenvalue
            found.append(complex(s))
            continue
        op = spla.LinearOperator((2 * n, 2 * n), matvec=lambda x, lu=lu: lu.solve(B @ x),
                                 dtype=complex)
        try:
            nu, Z = spla.eigs(op, k=kk, which="LM", tol=tol, maxiter=50,
                              ncv=min(2 * n - 1, max(2 * kk + 1, 24)),
                              v0=_start(2 * n).astype(complex))
        except spla.ArpackNoConvergence as exc:
            nu, Z = exc.eigenvalues, exc.eigenvectors
        keep = np.abs(nu) > 0
        found.extend((s + 1.0 / nu[keep]).tolist())
        vectors.extend(Z[:n, keep].T)  # position parts
    lam = np.array(found, dtype=complex)
    res = (_residuals(M, Kd, Kp, lam, vectors) if vectors
           else np.zeros(lam.size))
    lam, res = _distinct(np.concatenate([lam, lam.conj()]), np.concatenate([res, res]))
    note = ("estimate by shift-invert Arnoldi near the given shifts: eigenvalues far from every "
            "shift can be missed; not a certificate")
    return SparseSpectrumEstimate(lam, float(lam.real.max()) if lam.size else math.nan,
                                  sig, res, note)


def _distinct(lam: np.ndarray, res: np.ndarray,
              rtol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Distinct eigenvalues (sorted by decreasing real part) with their best residuals."""
    out: list[complex] = []
    best: list[float] = []
    for i in np.argsort(-lam.real, kind="stable"):
        z = lam[i]
        for j, y in enumerate(out):
            if abs(z - y) <= rtol * max(1.0, abs(z)):
                best[j] = min(best[j], float(res[i]))
                break
        else:
            out.append(complex(z))
            best.append(float(res[i]))
    return np.array(out, dtype=complex), np.array(best)


def _residuals(M, Kd, Kp, lam: np.ndarray, vectors: list[np.ndarray]) -> np.ndarray:
    """Relative residuals ``||Q(lambda) v|| / ((|lambda|^2 ||M|| + |lambda| ||Kd|| + ||Kp||)
    ||v||)`` of ``Q(lambda) = lambda^2 M + lambda Kd + Kp`` at the Arnoldi vectors."""
    norms = [float(abs(X).sum(axis=0).max()) for X in (M, Kd, Kp)]
    out = np.empty(lam.size)
    for i, (z, v) in enumerate(zip(lam, vectors, strict=True)):
        r = z * z * (M @ v) + z * (Kd @ v) + Kp @ v
        scale = (abs(z) ** 2 * norms[0] + abs(z) * norms[1] + norms[2]) * np.linalg.norm(v)
        out[i] = float(np.linalg.norm(r) / scale) if scale else 0.0
    return out
