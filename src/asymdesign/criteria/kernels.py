"""Linear-algebra kernels of the certificate figures, for one matrix ``(n, n)`` or a stack
``(N, n, n)``: the dense per-system path and the batched path call the same functions."""

from __future__ import annotations

import numpy as np
import scipy.linalg as la

__all__ = ["eigvalsh", "frobenius_norm", "lambda_min", "one_norm", "skew_norm"]

_SUBSET_MIN_N = 65  # from this size one extreme eigenvalue by LAPACK's subset driver


def one_norm(A: np.ndarray, *, soa: bool = False) -> np.ndarray:
    """1-norm (largest column sum) of a matrix or of each matrix of a stack: ``(..., n, n)``,
    or with ``soa=True`` a structure-of-arrays stack ``(n, n, N)`` (reduced in its own layout,
    which is several times faster than through a strided view)."""
    A = np.asarray(A)
    if soa:
        return np.abs(A).sum(axis=0).max(axis=0)
    if A.size == 0:
        return np.zeros(A.shape[:-2])
    return np.abs(A).sum(axis=-2).max(axis=-1)


def frobenius_norm(A: np.ndarray, *, soa: bool = False) -> np.ndarray:
    """Frobenius norm of a matrix or of each matrix of a stack (``soa`` as for
    :func:`one_norm`)."""
    return np.sqrt(np.sum(A * A, axis=(0, 1) if soa else (-2, -1)))


def eigvalsh(A: np.ndarray) -> np.ndarray:
    """Ascending eigenvalues of each symmetric matrix of a stack (batched LAPACK ``syevd``);
    items with non-finite entries get NaN eigenvalues instead of a ``LinAlgError`` for the
    whole stack."""
    finite = np.isfinite(A).reshape(A.shape[0], -1).all(axis=1)
    if np.all(finite):
        return np.linalg.eigvalsh(A)
    vals = np.linalg.eigvalsh(np.where(finite[:, None, None], A, np.eye(A.shape[-1])))
    vals[~finite] = np.nan
    return vals


def lambda_min(C: np.ndarray) -> float:
    """Smallest eigenvalue of the symmetric part of one matrix."""
    C = 0.5 * (C + C.T)
    if C.shape[0] < _SUBSET_MIN_N:  # the batched path's LAPACK driver; less call overhead
        return float(np.linalg.eigvalsh(C)[0])
    return float(la.eigvalsh(C, subset_by_index=[0, 0], check_finite=False)[0])


def skew_norm(S: np.ndarray) -> np.ndarray:
    """Spectral norm of the skew part of a matrix or of each matrix of a stack.

    ``s sqrt(lambda_max((S/s)^T (S/s)))`` with ``s = max|S|`` (the scaling keeps ``S^T S`` in
    range); exactly 0 for a zero skew part.
    """
    S = 0.5 * (S - np.swapaxes(S, -1, -2))
    n = S.shape[-1]
    if S.ndim == 2:
        if not np.any(S):
            return np.float64(0.0)
        scale = float(np.max(np.abs(S)))
        S = S / scale
        G = S.T @ S
        G = 0.5 * (G + G.T)
        if n < _SUBSET_MIN_N:
            top = float(np.linalg.eigvalsh(G)[-1])
        else:
            top = float(la.eigvalsh(G, subset_by_index=[n - 1, n - 1], check_finite=False)[0])
        return np.float64(scale * np.sqrt(max(top, 0.0)))
    scale = np.abs(S).reshape(S.shape[0], n * n).max(axis=1)
    safe = np.where(scale > 0, scale, 1.0)
    S = S / safe[:, None, None]
    G = np.swapaxes(S, 1, 2) @ S
    G = 0.5 * (G + np.swapaxes(G, 1, 2))
    top = eigvalsh(G)[:, -1]
    return np.where(scale > 0, safe * np.sqrt(np.maximum(top, 0.0)), 0.0)
