"""Error-free transformations and double-double arithmetic (Dekker 1971; Ogita, Rump, Oishi 2005).

The kernels of the accurate spectral abscissa (:mod:`asymdesign.spectrum`): a double-double is an
unevaluated sum ``hi + lo`` of two doubles with ``|lo| <= u |hi|``. Every function works
elementwise on NumPy arrays (and on Python floats / complex numbers where noted).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CHUNK", "dd_add", "dd_add_vec", "dd_matmul", "dd_sum", "split", "two_prod", "two_sum"]

#: Elements per block of the double-double matrix products.
CHUNK = 1 << 16


def two_sum(a, b):
    """``s + e = a + b`` exactly, ``s = fl(a + b)`` (Knuth's TwoSum)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def split(a):
    """``a = hi + lo`` with 26-bit halves (Veltkamp; ``|a| < 2^996``)."""
    c = 134217729.0 * a  # 2^27 + 1
    hi = c - (c - a)
    return hi, a - hi


def two_prod(a, b):
    """``p + e = a b`` exactly, ``p = fl(a b)`` (Dekker's TwoProduct, no underflow)."""
    p = a * b
    ah, al = split(a)
    bh, bl = split(b)
    return p, al * bl - (((p - ah * bh) - al * bh) - ah * bl)


def dd_sum(T: np.ndarray, axis: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """``(hi, lo)``: ``hi + lo = sum(T)`` to about ``m log2(m) u^2 sum|T|`` (``m`` terms).

    Pairwise TwoSum tree; the rounding errors of every level are added in plain floating point
    (the "cascaded" summation of Ogita, Rump and Oishi, Sum2, in tree order).
    """
    if axis not in (-1, T.ndim - 1):
        T = np.moveaxis(T, axis, -1)
    err = np.zeros(T.shape[:-1])
    while T.shape[-1] > 1:
        if T.shape[-1] % 2:
            T = np.concatenate([T, np.zeros((*T.shape[:-1], 1))], axis=-1)
        T, e = two_sum(T[..., 0::2], T[..., 1::2])
        err = err + e.sum(axis=-1)
    return two_sum(T[..., 0], err)


def dd_matmul(Ah: np.ndarray, Al: np.ndarray | None, B: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """``(Ah + Al) @ B`` as a double-double ``(hi, lo)`` (``B`` and each part real)."""
    n, K = Ah.shape
    m = B.shape[1]
    step = max(1, CHUNK // max(1, n * m))
    s = np.zeros((n, m))
    err = np.zeros((n, m))
    for k0 in range(0, K, step):
        b = B[None, k0:k0 + step, :]
        p, e = two_prod(Ah[:, k0:k0 + step, None], b)
        parts = [p, e] if Al is None else [p, e, Al[:, k0:k0 + step, None] * b]
        hi, lo = dd_sum(np.concatenate(parts, axis=1), axis=1)
        s, e2 = two_sum(s, hi)
        err = err + (lo + e2)
    return two_sum(s, err)


def dd_add(hi: complex, lo: complex, d: complex) -> tuple[complex, complex]:
    """``(hi + lo) + d`` as a complex double-double (real and imaginary parts separately)."""
    sr, er = two_sum(hi.real, d.real)
    si, ei = two_sum(hi.imag, d.imag)
    sr, lr = two_sum(sr, er + lo.real)
    si, li = two_sum(si, ei + lo.imag)
    return complex(sr, si), complex(lr, li)


def dd_add_vec(hi: np.ndarray, lo: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`dd_add` for complex vectors."""
    sr, er = two_sum(hi.real, d.real)
    si, ei = two_sum(hi.imag, d.imag)
    sr, lr = two_sum(sr, er + lo.real)
    si, li = two_sum(si, ei + lo.imag)
    return sr + 1j * si, lr + 1j * li
