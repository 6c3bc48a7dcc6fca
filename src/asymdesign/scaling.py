"""Exact power-of-two equilibration of ``M p'' + Kd p' + Kp p = 0`` (docs/theory.md, "Rounding").

Two changes of variables leave every verdict unchanged and are exact in binary floating point
when their factors are powers of two:

* a diagonal congruence ``p = D q`` with ``D = diag(2^k_i)``: ``D M D``, ``D Kd D``, ``D Kp D``.
  The figures ``alpha, beta, gamma, gamma_d`` are congruence invariant;
* a time scaling ``t = 2^s tau`` (``s`` even): ``M``, ``2^s Kd``, ``4^s Kp``. Then
  ``alpha, gamma`` scale by ``4^s`` and ``beta, gamma_d`` by ``2^s``; the ratios
  ``gamma / (beta sqrt(alpha))`` and ``gamma_d / sqrt(alpha)`` are invariant, and eigenvalues
  scale by ``2^s``.

:func:`equilibration_exponents` chooses ``k_i`` so that the scaled mass matrix has its
diagonal in ``[1/2, 2)`` (units such as millimetres beside radians, grams beside tonnes then no
longer enter the condition numbers of the error model) and ``s`` so that the largest entries of
the scaled ``Kp`` and ``Kd`` are reciprocal (``max|Kp'| ~ 1 / max|Kd'|``), which keeps every
product the closed forms and the factorizations form far from overflow and underflow. The
exponents are computed from the binary exponents of the entries (integer arithmetic), so that
choosing them never overflows; applying them (:func:`apply_exponents`, ``numpy.ldexp``) is exact
except where a scaled entry lands below the normal range, whose rounding (at most ``2^-1075``
absolute) the error model's absolute floor covers.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["apply_exponents", "equilibration_exponents", "scale_sparse", "sparse_exponents",
           "unscale"]

_TINY = float(np.finfo(np.float64).tiny)  # smallest normal float
_SUBNORMAL = 2.0 ** -1074  # smallest subnormal: the largest rounding of a scaling into that range


def _exponent(X: np.ndarray) -> np.ndarray:
    """Binary exponents ``e`` with ``|x| = f 2^e``, ``f`` in ``[1/2, 1)`` (``frexp``)."""
    return np.frexp(X)[1].astype(np.int64)


def _time_exponent(p_exp: np.ndarray, d_exp: np.ndarray, has_kp: np.ndarray,
                   a_exp: np.ndarray | None = None, has_ka: np.ndarray | None = None,
                   has_kd: np.ndarray | None = None) -> np.ndarray:
    """The even ``s`` that keeps the scaled figures' magnitudes nearest 1.

    With ``P``, ``D``, ``A`` the largest binary exponents of the diagonally scaled ``Kp``,
    ``Kd`` and skew part of ``Kp``, the whitened stiffness (``alpha``, ``gamma``) is about
    ``2^(2s + P)``, the whitened damping (``beta``) ``2^(s + D)`` and the damping-whitened skew
    part (``gamma_d``) ``2^(s + A - D)``; ``s`` minimizes the largest of ``|2s + P|``,
    ``|s + D|`` and (when ``Kp`` is not symmetric) ``|s + A - D|`` (the minimum of absolute
    linear functions lies where two of them meet or one vanishes, so those points, rounded to
    even numbers both ways, are the candidates). ``s = -D`` when ``Kp = 0``.

    ``s`` is even so that ``2^s Kd`` is scaled by a power of four: its Cholesky factor (square
    roots of the pivots) is then exactly ``2^(s/2)`` times the unscaled one, and every
    computation on the scaled system is the unscaled one times powers of two.

    ``Kd = 0`` (``has_kd`` False; no damping, a positive semidefinite ``Kd``) leaves only
    ``|2s + P|``: ``s`` is the even number nearest ``-P/2`` (``0`` when ``Kp = 0`` too).
    """
    p, d = p_exp.astype(np.float64)[:, None], d_exp.astype(np.float64)[:, None]
    if a_exp is None:
        a_exp, has_ka = p_exp, has_kp
    a = np.where(has_ka, a_exp, p_exp).astype(np.float64)[:, None]
    ka = np.asarray(has_ka, dtype=bool)[:, None]
    points = np.concatenate([-p / 2, -d, d - a, d - p, -(p + d) / 3, a - d - p,
                             -(p + a - d) / 3, -a / 2], axis=1)
    even = np.concatenate([2 * np.floor(points / 2), 2 * np.ceil(points / 2)], axis=1)
    worst = np.maximum(np.abs(2 * even + p), np.abs(even + d))
    worst = np.where(ka, np.maximum(worst, np.abs(even + a - d)), worst)
    best = even[np.arange(even.shape[0]), np.argmin(worst, axis=1)]
    no_kp = 2 * np.floor(-d[:, 0] / 2)
    out = np.where(has_kp, best, no_kp)
    if has_kd is not None:  # Kd = 0: the damping exponent is meaningless
        no_kd = np.where(has_kp, 2 * np.round(-p[:, 0] / 4), 0.0)
        out = np.where(has_kd, out, no_kd)
    return out.astype(np.int64)


def equilibration_exponents(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray
                            ) -> tuple[np.ndarray, np.ndarray]:
    """Exponents ``k`` (shape ``(B, n)``) and ``s`` (shape ``(B,)``) for stacks ``(B, n, n)``.

    ``k_i = -floor(e_i / 2)`` with ``M_ii = f 2^{e_i}`` puts ``M'_ii = 4^{k_i} M_ii`` in
    ``[1/2, 2)``; ``s`` balances the scaled ``Kp`` against the scaled ``Kd`` (module
    docstring). A non-positive diagonal entry of ``M`` (an invalid item) gets ``k_i = 0``.
    """
    dM = np.diagonal(M, axis1=-2, axis2=-1)
    k = np.where(dM > 0, -np.floor_divide(_exponent(dM), 2), 0).astype(np.int64)
    pair = k[:, :, None] + k[:, None, :]
    p_exp, has_kp = _scaled_max_exponent(Kp, pair)
    d_exp, has_kd = _scaled_max_exponent(Kd, pair)
    skew = np.where(Kp != np.swapaxes(Kp, -1, -2), Kp, 0.0)  # |Ka_ij| <= max(|Kp_ij|, |Kp_ji|)
    a_exp, has_ka = _scaled_max_exponent(skew, pair)
    return k, _time_exponent(p_exp, d_exp, has_kp, a_exp, has_ka, has_kd)


def _scaled_max_exponent(X: np.ndarray, pair: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest binary exponent of the nonzero entries of ``2^pair X`` per item (and whether
    any entry is nonzero), without forming the scaled matrix."""
    nonzero = X != 0
    e = np.where(nonzero, _exponent(X) + pair, np.iinfo(np.int64).min // 4)
    B = X.shape[0]
    return e.reshape(B, -1).max(axis=1), nonzero.reshape(B, -1).any(axis=1)


def apply_exponents(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray, k: np.ndarray,
                    s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``D M D``, ``2^s D Kd D``, ``4^s D Kp D`` with ``D = diag(2^k)``, for ``(B, n, n)``
    stacks (exact by ``numpy.ldexp`` unless a result leaves the normal range)."""
    pair = k[:, :, None] + k[:, None, :]
    sb = s[:, None, None]
    return (np.ldexp(M, pair), np.ldexp(Kd, pair + sb), np.ldexp(Kp, pair + 2 * sb))


def sparse_exponents(M: sp.csr_matrix, Kd: sp.csr_matrix, Kp: sp.csr_matrix
                     ) -> tuple[np.ndarray, int]:
    """:func:`equilibration_exponents` for one sparse system: ``(k, s)``."""
    dM = M.diagonal()
    k = np.where(dM > 0, -np.floor_divide(_exponent(dM), 2), 0).astype(np.int64)

    def max_exp(X: sp.csr_matrix) -> tuple[int, bool]:
        X = sp.coo_matrix(X)
        nz = X.data != 0
        if not np.any(nz):
            return 0, False
        e = _exponent(X.data[nz]) + k[X.row[nz]] + k[X.col[nz]]
        return int(e.max()), True

    p_exp, has_kp = max_exp(Kp)
    d_exp, has_kd = max_exp(Kd)
    a_exp, has_ka = max_exp(sp.csr_matrix(Kp - Kp.T))  # the skew part's exponent (+1 at most)
    s = _time_exponent(np.array([p_exp]), np.array([d_exp]), np.array([has_kp]),
                       np.array([a_exp]), np.array([has_ka]), np.array([has_kd]))
    return k, int(s[0])


def scale_sparse(X: sp.csr_matrix, k: np.ndarray, extra: int) -> sp.csr_matrix:
    """``2^extra D X D`` for a sparse ``X`` (entrywise ``ldexp``, exact in the normal range)."""
    X = sp.coo_matrix(X)
    data = np.ldexp(X.data, k[X.row] + k[X.col] + extra)
    return sp.csr_matrix((data, (X.row, X.col)), shape=X.shape)


def unscale(value: np.ndarray, err: np.ndarray, power: int, s: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """A figure of the time-scaled system and its error in the original units.

    ``value 2^(-power s)`` (``power = 2`` for ``alpha``, ``gamma``; 1 for ``beta``,
    ``gamma_d``), exact by ``ldexp`` unless the result leaves the normal range: below it the
    rounding is at most ``2^-1075``, so the error grows by ``2^-1074``; above it the result is
    infinite (the caller reports the figure out of range).
    """
    v = np.ldexp(value, -power * np.asarray(s))
    d = np.ldexp(err, -power * np.asarray(s))
    low = (np.abs(v) < _TINY) | (d < _TINY)
    return v, np.where(low, d + _SUBNORMAL, d)
