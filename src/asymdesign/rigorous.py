"""Rigorous floating-point bounds for dense symmetric matrices (docs/theory.md, "Rounding").

:func:`lambda_min_lower_bound` proves ``lambda_min(A) >= tau_lo`` for stacks of symmetric
matrices. It factors ``A_tau = fl(A - tau I)`` by Cholesky (LAPACK ``potrf``) at a shift ``tau``
just below an estimate of ``lambda_min``; if the factorization runs to completion, the computed
factor ``R`` satisfies ``R^T R = A_tau + Delta`` with ``|Delta| <= gamma_{n+1} |R^T| |R|``
(Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., Thm 10.3; ``gamma_k =
k u / (1 - k u)``, ``u = 2^-53``), so ``A - tau I = R^T R - Delta - F`` (``F`` the rounding of
the shifted diagonal, ``|F_ii| <= 2 u |A_tau,ii|``) and, ``R^T R`` being positive semidefinite::

    lambda_min(A) >= tau - ||Delta||_2 - ||F||_2,
    ||Delta||_2 <= gamma_{n+1} || |R| ||_2^2 <= gamma_{n+1} ||R||_F^2.

Theorem 10.3 assumes no underflow; gradual underflow adds at most ``2^-1075`` per operation,
which the absolute term ``n^2 2^-1070 max(1, max_i |A_ii|)`` covers. The computed sum of squares
``||R||_F^2`` and the final subtraction are inflated for their own rounding.

:func:`batched_cholesky` is the stack Cholesky used here and by :mod:`asymdesign.batch`: failing
items are reported, not raised.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as la

__all__ = ["UNDERFLOW_FLOOR", "UNIT_ROUNDOFF", "batched_cholesky", "frobenius_upper", "gamma_k",
           "lambda_min_estimate", "lambda_min_estimate_from_factor",
           "lambda_min_lower_bound", "lambda_min_lower_bound_2x2", "lambda_min_lower_bound_one",
           "product_with_error", "sum_error"]

#: Unit roundoff of float64, ``u = 2^-53``.
UNIT_ROUNDOFF = float(np.finfo(np.float64).eps) / 2.0
_UNDERFLOW = 2.0 ** -1070  # >= 32 times the largest absolute rounding of gradual underflow
#: Absolute error floor of the eigenvalue error model per unit of ``||B^{-1}||``: an operation
#: whose result lies below the normal range errs by up to ``2^-1075`` absolutely; the model
#: charges ``SAFETY n 2^-1060 (||B^{-1}|| + 1)``, far above the ``2 n 2^-1075 (||B^{-1}|| + 1)``
#: that whitening and one eigen-solve accumulate.
UNDERFLOW_FLOOR = 2.0 ** -1060
#: Smallest bound returned: below it (far from the normal range's end, 2^-1022) the roundings
#: of the shift and of the final subtraction would be absolute, not relative.
_MIN_BOUND = 2.0 ** -1000
#: Shifts tried, as fractions of the estimate of ``lambda_min``.
_SHIFT_FRACTIONS = (1.0 - 2.0 ** -6, 0.25, 2.0 ** -6)
_ITERATIVE_ESTIMATE_N = 64  # above this size one matrix is estimated by inverse iteration


def gamma_k(k: int | np.ndarray) -> float | np.ndarray:
    """Higham's ``gamma_k = k u / (1 - k u)``."""
    ku = k * UNIT_ROUNDOFF
    return ku / (1.0 - ku)


def batched_cholesky(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower Cholesky factors of a ``(B, n, n)`` stack and a mask of the items that succeeded.

    Failing items (not positive definite in floating point, or non-finite) get ``L = I``.
    """
    B, n = A.shape[0], A.shape[-1]
    finite = np.isfinite(A).reshape(B, -1).all(axis=1)
    A = np.where(finite[:, None, None], A, np.eye(n))
    try:
        return np.linalg.cholesky(A), finite
    except np.linalg.LinAlgError:
        pass
    gufunc = getattr(getattr(np.linalg, "_umath_linalg", None), "cholesky_lo", None)
    if gufunc is not None:  # the kernel behind np.linalg.cholesky: NaN factors for failures
        with np.errstate(invalid="ignore"):
            L = gufunc(A, signature="d->d")
        ok = finite & np.isfinite(L).reshape(B, -1).all(axis=1)
    else:  # pragma: no cover - one item at a time
        ok = finite.copy()
        for i in range(B):
            try:
                np.linalg.cholesky(A[i])
            except np.linalg.LinAlgError:
                ok[i] = False
    A = A.copy()
    A[~ok] = np.eye(n)
    return np.linalg.cholesky(A), ok


def lambda_min_estimate(A: np.ndarray) -> np.ndarray:
    """Estimates of ``lambda_min`` of a ``(B, n, n)`` stack of symmetric matrices (not bounds).

    Batched ``eigvalsh`` for small matrices; for one large matrix, inverse iteration with its
    Cholesky factor (a Rayleigh quotient, accurate in the relative sense for positive definite
    matrices, which a dense eigensolver is not for tiny eigenvalues).
    """
    B, n = A.shape[0], A.shape[-1]
    if n <= _ITERATIVE_ESTIMATE_N or B > 1:
        with np.errstate(all="ignore"):
            return np.linalg.eigvalsh(A)[:, 0]
    out = np.empty(B)
    for i in range(B):
        out[i] = _inverse_iteration(A[i])
    return out


def _inverse_iteration(A: np.ndarray, steps: int = 6) -> float:
    """Rayleigh quotient after ``steps`` of inverse iteration (``nan`` when ``A`` is not SPD)."""
    try:
        L = la.cholesky(A, lower=True, check_finite=False)
    except la.LinAlgError:
        return float("nan")
    return lambda_min_estimate_from_factor(A, L, steps)


def lambda_min_estimate_from_factor(A: np.ndarray, L: np.ndarray, steps: int = 6) -> float:
    """Estimate of ``lambda_min(A)`` from its Cholesky factor ``A = L L^T``: the Rayleigh
    quotient after ``steps`` of inverse iteration (two triangular solves each; not a bound)."""
    x = np.cos(np.arange(A.shape[0]) * 1.618033988749895)  # deterministic, generic start
    for _ in range(steps):
        x = la.solve_triangular(L, x, lower=True, check_finite=False)
        x = la.solve_triangular(L, x, lower=True, trans="T", check_finite=False)
        norm = float(np.linalg.norm(x))
        if not np.isfinite(norm) or norm == 0.0:
            return float("nan")
        x = x / norm
    return float(x @ (A @ x))


def lambda_min_lower_bound(A: np.ndarray, estimate: np.ndarray | None = None, *,
                           fractions: tuple[float, ...] = _SHIFT_FRACTIONS) -> np.ndarray:
    """Proved lower bounds ``tau_lo`` on ``lambda_min`` of a ``(B, n, n)`` symmetric stack.

    Parameters
    ----------
    A : ndarray, shape (B, n, n)
        Exactly symmetric matrices (the bound is about these floating-point matrices).
    estimate : ndarray, shape (B,), optional
        Estimates of ``lambda_min`` (default :func:`lambda_min_estimate`).

    Returns
    -------
    ndarray, shape (B,)
        ``tau_lo >= 2^-1000`` with ``lambda_min(A) >= tau_lo`` proved (module docstring), or
        ``0.0`` where no such bound was proved (the matrix is not positive definite, too badly
        conditioned for float64, or its smallest eigenvalue is below ``2^-1000``). The shifts
        ``fractions`` times the estimate (default ``(1 - 2^-6, 1/4, 2^-6)``) are tried in turn.
    """
    A = np.asarray(A, dtype=np.float64)
    B, n = A.shape[0], A.shape[-1]
    est = lambda_min_estimate(A) if estimate is None else np.asarray(estimate, dtype=np.float64)
    result = np.zeros(B)
    todo = np.isfinite(est) & (est > 0)
    eye = np.eye(n)
    for fraction in fractions:
        if not np.any(todo):
            break
        idx = np.flatnonzero(todo)
        tau = est[idx] * fraction
        shifted = A[idx] - tau[:, None, None] * eye
        R, ok = batched_cholesky(shifted)
        with np.errstate(all="ignore"):
            lo = tau - _cholesky_error(shifted, R, n)
            lo = lo * (1.0 - 4.0 * UNIT_ROUNDOFF)  # the subtraction's own rounding
        proved = ok & np.isfinite(lo) & (lo >= _MIN_BOUND)
        result[idx[proved]] = lo[proved]
        todo[idx[proved]] = False
    return result


def lambda_min_lower_bound_one(A: np.ndarray, estimate: float,
                               fractions: tuple[float, ...] = _SHIFT_FRACTIONS) -> float:
    """:func:`lambda_min_lower_bound` for one matrix (same proof, without stack overhead)."""
    n = A.shape[0]
    if not (math.isfinite(estimate) and estimate > 0):
        return 0.0
    eye = np.eye(n)
    for fraction in fractions:
        tau = estimate * fraction
        shifted = A - tau * eye
        try:
            R = la.cholesky(shifted, lower=True, check_finite=True)
        except (la.LinAlgError, ValueError):
            continue
        with np.errstate(all="ignore"):
            lo = (tau - float(_cholesky_error(shifted[None], R[None], n)[0])) * (
                1.0 - 4.0 * UNIT_ROUNDOFF)
        if math.isfinite(lo) and lo >= _MIN_BOUND:
            return lo
    return 0.0


def _cholesky_error(shifted: np.ndarray, R: np.ndarray, n: int) -> np.ndarray:
    """``gamma_{n+1} ||R||_F^2 + ||F||_2 +`` the underflow term, rounded upwards (module
    docstring)."""
    B = shifted.shape[0]
    fro_sq = np.sum((R * R).reshape(B, -1), axis=1) * (1.0 + gamma_k(n * n + 2))
    diag = np.abs(np.diagonal(shifted, axis1=1, axis2=2)).max(axis=1)
    err = (gamma_k(n + 1) * fro_sq + 2.0 * UNIT_ROUNDOFF * diag
           + n * n * _UNDERFLOW * np.maximum(1.0, diag))
    return err * (1.0 + 8.0 * UNIT_ROUNDOFF)


def lambda_min_lower_bound_2x2(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Proved lower bounds on ``lambda_min([[a, b], [b, c]])`` (vectorized; 0 where none).

    ``lambda_min = det / lambda_max >= det / (a + c)`` for a positive definite matrix
    (``lambda_max <= trace``). ``fl(a c - b^2)`` errs by at most ``2 u (|a c| + b^2)`` plus the
    underflow term, the quotient and the sum by one rounding each; the bound is within a factor
    2 of ``lambda_min``.
    """
    with np.errstate(all="ignore"):
        ac, bb = a * c, b * b
        det_lo = (ac - bb) - (3.0 * UNIT_ROUNDOFF * (np.abs(ac) + bb) + _UNDERFLOW)
        trace_hi = (a + c) * (1.0 + 2.0 * UNIT_ROUNDOFF)
        tau = det_lo / trace_hi * (1.0 - 2.0 * UNIT_ROUNDOFF)
        # below the normal range the quotient's rounding is absolute: no bound there
        ok = (a > 0) & (c > 0) & np.isfinite(tau) & (tau >= _MIN_BOUND)
    return np.where(ok, tau, 0.0)


def product_with_error(A: np.ndarray, B: np.ndarray, E_A: np.ndarray | None = None,
                       E_B: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``C = fl(A B)`` and a componentwise bound ``E >= |C - A' B'|`` for every ``A'``, ``B'``
    with ``|A' - A| <= E_A``, ``|B' - B| <= E_B`` (default zero).

    Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., eq. (3.13): a computed
    product with inner dimension ``k`` satisfies ``|fl(A B) - A B| <= gamma_k |A| |B|`` in any
    order of summation (fused multiply-adds only make it smaller). With gradual underflow each
    product adds at most ``2^-1075`` absolutely, which ``k 2^-1070`` covers. The perturbation
    terms are ``|A| E_B + E_A (|B| + E_B)``. The non-negative products ``|A| |B|`` etc. are
    computed in floating point too: a computed ``S`` of a true ``T`` satisfies
    ``T <= (S + k 2^-1070) / (1 - gamma_k)``; the final operations (at most ten roundings on
    the longest path, counting those of ``gamma_k`` and ``1 - gamma_k`` themselves) are
    covered by a factor ``1 + 16u``. Overflow gives ``inf`` entries (no bound), never a finite
    wrong one.
    """
    k = A.shape[1]
    floor = k * _UNDERFLOW
    g = gamma_k(k)
    with np.errstate(all="ignore"):
        C = A @ B
        absA, absB = np.abs(A), np.abs(B)
        S = absA @ absB
        err = g * (S + floor)
        if E_B is not None:
            err = err + (absA @ E_B + floor)
        if E_A is not None:
            err = err + (E_A @ (absB if E_B is None else absB + E_B) + floor)
        E = (err / (1.0 - g) + floor) * (1.0 + 16.0 * UNIT_ROUNDOFF)
    E[np.isnan(E)] = np.inf
    return C, E


def sum_error(S: np.ndarray) -> np.ndarray:
    """Bound on the rounding of a computed sum or difference ``S = fl(a +- b)``: ``u |S| /
    (1 - u)`` rounded up (``|fl(x) - x| <= u |x|``, no underflow error in an addition)."""
    with np.errstate(all="ignore"):
        return np.abs(S) * (UNIT_ROUNDOFF * (1.0 + 4.0 * UNIT_ROUNDOFF))


def frobenius_upper(E: np.ndarray) -> float:
    """An upper bound on ``||E||_F`` (hence on ``||E||_2``) of a non-negative matrix, rounded up:
    the computed sum of ``m`` squares is inflated by ``1 + gamma_{m+1}``, the square root by
    ``1 + 2u``; ``inf`` for non-finite input. Squares below ``2^-1022`` are covered by adding
    ``m 2^-1070`` before the root."""
    m = E.size
    with np.errstate(all="ignore"):
        sq = float(np.sum(E * E)) * (1.0 + gamma_k(m + 1)) + m * _UNDERFLOW
        out = math.sqrt(sq) * (1.0 + 2.0 * UNIT_ROUNDOFF) if math.isfinite(sq) else math.inf
    return out if math.isfinite(out) else math.inf
