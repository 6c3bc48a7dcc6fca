"""Exact rational matrices: conversion from floats and other number types, and exact linear algebra.

Every matrix is held as a tuple of rows of :class:`fractions.Fraction` (:data:`RationalMatrix`); a
float is converted as its exact binary value, so nothing is rounded. Positive definiteness is
decided by symmetric Gaussian elimination without pivoting (``A = L D L^T``; Sylvester: ``A > 0``
iff every pivot ``D_k = Delta_k / Delta_{k-1} > 0``, ``Delta_k`` the leading principal minors),
carried out fraction-free (Bareiss) on the integer matrix ``q A`` (``q`` the common denominator),
so no floating-point number and no gcd enters a verdict.
"""

from __future__ import annotations

import math
import numbers
from decimal import Decimal
from fractions import Fraction
from typing import Any

import numpy as np

from ..errors import ModelError

__all__ = [
    "RationalMatrix",
    "common_denominator",
    "determinant_int",
    "format_fraction",
    "fraction_to_float",
    "is_positive_definite_exact",
    "is_positive_definite_int",
    "is_rational_matrix",
    "ldl_pivots",
    "require_exact_symmetry",
    "to_integer_matrix",
    "to_rational_matrix",
    "transpose",
]

#: An exact matrix: a tuple of rows, each a tuple of ``Fraction``.
RationalMatrix = tuple[tuple[Fraction, ...], ...]


# =============================================================================================
# conversion
# =============================================================================================
def _is_sympy(x: Any) -> bool:
    return type(x).__module__.split(".", 1)[0] == "sympy"


def _entry_to_fraction(x: Any, name: str, index: tuple[int, int]) -> Fraction:
    """One matrix entry as an exact ``Fraction`` (floats by their binary value), else ModelError."""

    def bad(why: str) -> ModelError:
        return ModelError(f"{name}[{index[0]}, {index[1]}] {why} (got {x!r})")

    if isinstance(x, bool | np.bool_):
        return _raise(bad("is a boolean, not a number"))
    if isinstance(x, Fraction):
        return x
    if isinstance(x, int | np.integer):
        return Fraction(int(x))
    if isinstance(x, float | np.floating):
        if not math.isfinite(float(x)):
            return _raise(bad("is NaN or infinite"))
        num, den = x.as_integer_ratio()  # exact binary value (also for float32 / longdouble)
        return Fraction(int(num), int(den))
    if isinstance(x, Decimal):
        if not x.is_finite():
            return _raise(bad("is NaN or infinite"))
        return Fraction(x)
    if isinstance(x, str):
        try:
            return Fraction(x.strip())
        except (ValueError, ZeroDivisionError):
            return _raise(bad("is not a rational literal such as '3', '0.3', '1e-30' or '2/7'"))
    if _is_sympy(x):
        if getattr(x, "is_Rational", False):
            return Fraction(int(x.p), int(x.q))
        if getattr(x, "is_Float", False):
            import sympy

            if not x.is_finite:
                return _raise(bad("is NaN or infinite"))
            r = sympy.Rational(x)  # exact binary value of the Float
            return Fraction(int(r.p), int(r.q))
        if getattr(x, "is_number", False):
            return _raise(bad("is not an explicit rational number (irrational or unevaluated)"))
        return _raise(bad("is symbolic, not a number"))
    if isinstance(x, numbers.Rational):
        return Fraction(int(x.numerator), int(x.denominator))
    if isinstance(x, complex | np.complexfloating):
        return _raise(bad("is complex"))
    return _raise(bad(f"has unsupported type {type(x).__name__}"))


def _raise(exc: Exception) -> Any:
    raise exc


def to_rational_matrix(X: Any, name: str = "matrix") -> RationalMatrix:
    """Convert a matrix to exact rationals.

    Parameters
    ----------
    X : array_like, scipy.sparse matrix or sympy Matrix
        Accepted: NumPy arrays of integers or floats (each float ``x`` becomes its exact binary
        value ``m 2^e``, as ``Fraction(x)``; ``0.1`` is *not* ``1/10``), SciPy sparse matrices,
        nested lists/tuples whose entries are ``int``, ``float``, ``Fraction``, ``Decimal``,
        SymPy ``Rational``/``Integer``/``Float``, or strings parsed exactly by ``Fraction``
        (``"0.3"`` is exactly ``3/10``, ``"1e-30"``, ``"2/7"``), and SymPy matrices with such
        entries.
    name : str
        Matrix name used in error messages.

    Returns
    -------
    RationalMatrix
        Tuple of rows, each a tuple of ``Fraction`` (rectangular, 2-D).

    Raises
    ------
    ModelError
        Naming ``name`` and the entry: NaN/infinite, complex, boolean, irrational or symbolic
        entries, unparsable strings, ragged rows, or a shape that is not 2-D.
    """
    if hasattr(X, "toarray") and not _is_sympy(X):  # scipy.sparse
        X = X.toarray()
    if _is_sympy(X) and hasattr(X, "tolist") and hasattr(X, "shape"):
        rows: Any = X.tolist()
    elif isinstance(X, np.ndarray):
        X = np.asarray(X)  # np.matrix rows would stay 2-D
        if X.dtype.kind == "b":
            raise ModelError(f"{name} must contain numbers (got a boolean array)")
        if X.dtype.kind == "c":
            raise ModelError(f"{name} must be real (got dtype {X.dtype})")
        if X.ndim != 2:
            raise ModelError(f"{name} must be a 2-D matrix (got {X.ndim} dimension(s))")
        rows = list(X) if X.dtype.kind in "fO" else X.tolist()  # keep numpy floats (exact)
    elif isinstance(X, list | tuple):
        rows = X
    else:
        raise ModelError(f"{name} must be a 2-D matrix (got {type(X).__name__})")
    out: list[tuple[Fraction, ...]] = []
    width: int | None = None
    for i, row in enumerate(rows):
        if isinstance(row, np.ndarray):
            if row.ndim != 1:
                raise ModelError(f"{name} must be a 2-D matrix")
            row = list(row)
        elif not isinstance(row, list | tuple):
            raise ModelError(f"{name} must be a 2-D matrix (row {i} is not a sequence)")
        if width is None:
            width = len(row)
        elif len(row) != width:
            raise ModelError(f"{name} is ragged: row {i} has {len(row)} entries, row 0 has {width}")
        out.append(tuple(_entry_to_fraction(x, name, (i, j)) for j, x in enumerate(row)))
    return tuple(out)


# =============================================================================================
# exact linear algebra (integers and Fractions)
# =============================================================================================
def common_denominator(*mats: RationalMatrix) -> int:
    return math.lcm(1, *(x.denominator for A in mats for row in A for x in row))


def to_integer_matrix(A: RationalMatrix, q: int) -> list[list[int]]:
    """The integer matrix ``q A`` (``q`` a multiple of every denominator)."""
    return [[x.numerator * (q // x.denominator) for x in row] for row in A]


def _bareiss_spd_minors(A: list[list[int]]) -> list[int]:
    """Leading principal minors ``Delta_1, Delta_2, ...`` of a symmetric integer matrix.

    Fraction-free symmetric elimination without pivoting (Bareiss):
    ``a_ij <- (a_kk a_ij - a_ik a_kj) / a_{k-1,k-1}`` (exact integer division by Sylvester's
    identity), updating the upper triangle only. After step ``k`` the diagonal entry ``a_kk`` is
    ``Delta_{k+1}``.
    Stops after the first minor that is not positive (the matrix is then not positive definite).
    """
    n = len(A)
    a = [list(row) for row in A]
    prev = 1
    minors: list[int] = []
    for k in range(n):
        p = a[k][k]
        minors.append(p)
        if p <= 0:
            break
        row_k = a[k]
        for i in range(k + 1, n):
            aki = row_k[i]
            row_i = a[i]
            for j in range(i, n):
                row_i[j] = (p * row_i[j] - aki * row_k[j]) // prev
        prev = p
    return minors


def is_positive_definite_int(A: list[list[int]]) -> bool:
    """Exact positive definiteness of a symmetric integer matrix (every leading minor > 0)."""
    if not A:
        return True
    minors = _bareiss_spd_minors(A)
    return len(minors) == len(A) and minors[-1] > 0


def ldl_pivots(A: RationalMatrix) -> tuple[Fraction, ...]:
    """LDL^T pivots ``D_k = Delta_k / Delta_{k-1}`` of symmetric ``A`` up to the first ``<= 0``."""
    q = common_denominator(A)
    minors = _bareiss_spd_minors(to_integer_matrix(A, q))
    pivots = []
    prev = 1
    for d in minors:
        pivots.append(Fraction(d, prev * q))  # pivot of q A is d / prev; divide by q
        prev = d
    return tuple(pivots)


def require_exact_symmetry(A: RationalMatrix, name: str) -> None:
    """Raise a ModelError naming the first pair ``A[i, j] != A[j, i]`` (``i < j``, row-major).

    Parameters
    ----------
    A : RationalMatrix
        A square exact matrix.
    name : str
        Matrix name used in the message.

    Raises
    ------
    ModelError
        ``"<name> is not exactly symmetric (<name>[i, j] = x but <name>[j, i] = y)"``.
    """
    n = len(A)
    for i in range(n):
        for j in range(i + 1, n):
            if A[i][j] != A[j][i]:
                raise ModelError(f"{name} is not exactly symmetric ({name}[{i}, {j}] = {A[i][j]} "
                                 f"but {name}[{j}, {i}] = {A[j][i]})")


def format_fraction(x: Fraction) -> str:
    """``"p/q"`` for every rational (also integers: ``"3/1"``), parseable by ``Fraction``."""
    return f"{x.numerator}/{x.denominator}"


def fraction_to_float(x: Fraction) -> float:
    """Nearest float, ``+-inf`` on overflow."""
    try:
        return float(x)
    except OverflowError:
        return math.inf if x > 0 else -math.inf


def is_positive_definite_exact(A: Any, name: str = "A") -> tuple[bool, tuple[Fraction, ...]]:
    """Exact positive-definiteness test by ``L D L^T`` in rational arithmetic.

    Symmetric Gaussian elimination without pivoting, ``A = L D L^T`` with ``L`` unit lower
    triangular. It runs to completion iff the leading principal minors ``Delta_k`` are non-zero, and
    ``D_k = Delta_k / Delta_{k-1}``; by Sylvester's criterion ``A > 0`` iff every ``D_k > 0``. The
    elimination is done fraction-free (Bareiss) on ``q A`` with integer entries, then rescaled.

    Parameters
    ----------
    A : matrix
        Anything :func:`to_rational_matrix` accepts; must be square and *exactly* symmetric.
    name : str
        Name used in error messages.

    Returns
    -------
    positive_definite : bool
    pivots : tuple of Fraction
        ``D_0, D_1, ...`` (0-based) up to and including the first pivot ``<= 0`` (all ``n`` pivots
        when ``A > 0``). A singular positive semidefinite matrix gives a zero pivot and ``False``.

    Raises
    ------
    ModelError
        When ``A`` is not square or not exactly symmetric, or has non-rational entries.
    """
    R = A if is_rational_matrix(A) else to_rational_matrix(A, name)
    n = len(R)
    if any(len(row) != n for row in R):
        raise ModelError(f"{name} must be square (got {n} rows of length {len(R[0]) if R else 0})")
    require_exact_symmetry(R, name)
    pivots = ldl_pivots(R)
    return (len(pivots) == n and all(p > 0 for p in pivots)), pivots


def is_rational_matrix(A: Any) -> bool:
    return (isinstance(A, tuple) and all(isinstance(r, tuple) for r in A)
            and all(type(x) is Fraction for r in A for x in r))


def determinant_int(A: list[list[int]]) -> int:
    """Determinant of a square integer matrix by Bareiss elimination with row exchanges."""
    n = len(A)
    if n == 0:
        return 1
    a = [list(row) for row in A]
    sign, prev = 1, 1
    for k in range(n - 1):
        if a[k][k] == 0:
            swap = next((r for r in range(k + 1, n) if a[r][k] != 0), None)
            if swap is None:
                return 0
            a[k], a[swap] = a[swap], a[k]
            sign = -sign
        p = a[k][k]
        row_k = a[k]
        for i in range(k + 1, n):
            row_i = a[i]
            aik = row_i[k]
            for j in range(k + 1, n):
                row_i[j] = (p * row_i[j] - aik * row_k[j]) // prev
        prev = p
    return sign * a[n - 1][n - 1]


def transpose(A: RationalMatrix) -> RationalMatrix:
    return tuple(zip(*A, strict=True)) if A else ()
