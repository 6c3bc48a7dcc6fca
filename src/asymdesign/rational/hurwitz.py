"""Exact characteristic polynomial and Routh–Hurwitz stability test (:func:`hurwitz_exact`).

The characteristic polynomial ``det(lambda^2 M + lambda Kd + Kp)`` has rational coefficients; its
Routh array decides asymptotic stability exactly.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from ..system import System
from .matrix import (
    common_denominator,
    determinant_int,
    format_fraction,
    fraction_to_float,
    to_integer_matrix,
)
from .system import ExactSystem, as_exact_system

__all__ = ["DEFAULT_MAX_N", "ExactStability", "characteristic_polynomial_exact", "hurwitz_exact"]

#: ``hurwitz_exact`` refuses systems with more degrees of freedom unless ``max_n`` is raised.
DEFAULT_MAX_N = 10


def characteristic_polynomial_exact(system: System | ExactSystem, *,
                                    max_n: int = DEFAULT_MAX_N) -> tuple[Fraction, ...]:
    """Exact coefficients of ``p(lambda) = det(lambda^2 M + lambda Kd + Kp)``, highest degree first.

    With ``D`` the common denominator of all entries, ``D^n p`` has integer coefficients; it is
    evaluated at the ``2n + 1`` integers ``-n, ..., n`` by fraction-free (Bareiss) determinants and
    interpolated exactly (Newton divided differences). ``p`` has degree ``2n``, leading coefficient
    ``det M > 0`` and constant coefficient ``det Kp``.

    Raises
    ------
    ValueError
        When ``n > max_n``.
    """
    ex = as_exact_system(system)
    n = ex.n
    if n > max_n:
        raise ValueError(f"exact characteristic polynomial for n = {n} > max_n = {max_n} is too "
                         "expensive; raise max_n to force it")
    d = common_denominator(ex.M, ex.Kd, ex.Kp)
    Mi, Ci, Ki = (to_integer_matrix(ex.M, d), to_integer_matrix(ex.Kd, d),
                  to_integer_matrix(ex.Kp, d))
    xs = list(range(-n, n + 1))
    values = []
    for x in xs:
        x2 = x * x
        A = [[x2 * m + x * c + k for m, c, k in zip(rm, rc, rk, strict=True)]
             for rm, rc, rk in zip(Mi, Ci, Ki, strict=True)]
        values.append(determinant_int(A))
    # Newton divided differences, then expansion to the monomial basis (lowest degree first).
    coef = [Fraction(v) for v in values]
    m = len(xs)
    for j in range(1, m):
        for i in range(m - 1, j - 1, -1):
            coef[i] = (coef[i] - coef[i - 1]) / (xs[i] - xs[i - j])
    poly = [coef[m - 1]]
    for i in range(m - 2, -1, -1):
        # poly * (x - xs[i]) + coef[i]
        new = [Fraction(0)] * (len(poly) + 1)
        for k, pk in enumerate(poly):
            new[k + 1] += pk
            new[k] -= xs[i] * pk
        new[0] += coef[i]
        poly = new
    scale = Fraction(d) ** n
    return tuple(c / scale for c in reversed(poly))


@dataclass(frozen=True)
class ExactStability:
    """Exact Routh–Hurwitz verdict on ``det(lambda^2 M + lambda Kd + Kp)``.

    Attributes
    ----------
    n : int
        Degrees of freedom; the polynomial has degree ``2n``.
    coefficients : tuple of Fraction
        ``a_0, ..., a_{2n}``, highest degree first (``a_0 = det M``, ``a_{2n} = det Kp``).
    routh_first_column : tuple of Fraction
        First column of the Routh array (``2n + 1`` entries; shorter in the singular case, ending
        at the first zero).
    stable : bool
        True iff every first-column entry is positive (then all coefficients are positive too):
        asymptotic stability, decided exactly.
    singular : bool
        True when a first-column entry is zero: roots on the imaginary axis or a symmetric root
        pattern; never asymptotically stable.
    sign_changes : int or None
        Sign changes in the first column: the number of roots with positive real part in the
        regular case; ``None`` in the singular case.
    reason : str
    """

    n: int
    coefficients: tuple[Fraction, ...]
    routh_first_column: tuple[Fraction, ...]
    stable: bool
    singular: bool
    sign_changes: int | None
    reason: str

    def to_sympy(self, symbol: Any = None) -> Any:
        """The characteristic polynomial as a SymPy ``Poly`` in ``symbol`` (default ``lambda``)."""
        import sympy

        lam = symbol if symbol is not None else sympy.Symbol("lambda")
        return sympy.Poly([sympy.Rational(c.numerator, c.denominator) for c in self.coefficients],
                          lam)

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly fields; exact numbers as ``"p/q"`` strings beside their float values."""
        return {
            "n": self.n,
            "coefficients": [format_fraction(c) for c in self.coefficients],
            "coefficients_float": [fraction_to_float(c) for c in self.coefficients],
            "routh_first_column": [format_fraction(c) for c in self.routh_first_column],
            "routh_first_column_float": [fraction_to_float(c) for c in self.routh_first_column],
            "stable": self.stable,
            "singular": self.singular,
            "sign_changes": self.sign_changes,
            "reason": self.reason,
        }


def _routh_first_column(coeffs: Sequence[Fraction]) -> tuple[list[Fraction], bool]:
    """First column of the Routh array of ``coeffs`` (highest first); stops at a zero entry."""
    deg = len(coeffs) - 1
    w = deg // 2 + 1
    r0 = list(coeffs[0::2]) + [Fraction(0)] * (w - len(coeffs[0::2]))
    r1 = list(coeffs[1::2]) + [Fraction(0)] * (w - len(coeffs[1::2]))
    first = [r0[0]]
    if deg == 0:
        return first, first[0] == 0
    first.append(r1[0])
    prev2, prev1 = r0, r1
    for _ in range(2, deg + 1):
        if prev1[0] == 0:
            return first, True
        p = prev1[0]
        new = [(p * prev2[j + 1] - prev2[0] * prev1[j + 1]) / p for j in range(w - 1)]
        new.append(Fraction(0))
        first.append(new[0])
        prev2, prev1 = prev1, new
    return first, any(x == 0 for x in first)


def _sign_changes(xs: Iterable[Fraction]) -> int:
    signs = [x > 0 for x in xs]
    return sum(1 for s, t in itertools.pairwise(signs) if s != t)


def hurwitz_exact(system: System | ExactSystem, *, max_n: int = DEFAULT_MAX_N) -> ExactStability:
    """Exact asymptotic-stability test by Routh–Hurwitz on the characteristic polynomial.

    ``p(lambda) = det(lambda^2 M + lambda Kd + Kp) = a_0 lambda^{2n} + ... + a_{2n}`` (exact
    rationals, :func:`characteristic_polynomial_exact`). Routh array: rows
    ``(a_0, a_2, ...)``, ``(a_1, a_3, ...)`` and
    ``r_{k,j} = (r_{k-1,0} r_{k-2,j+1} - r_{k-2,0} r_{k-1,j+1}) / r_{k-1,0}``. With
    ``a_0 = det M > 0``, ``p`` is Hurwitz (every root in the open left half-plane) iff every
    first-column entry is positive. In the regular case (no zero entry) the number of sign changes
    is the number of roots with positive real part; a zero entry (singular case, e.g. a zero root
    when ``det Kp = 0``) means the system is not asymptotically stable.

    Parameters
    ----------
    system : System or ExactSystem
        A float ``System`` is converted exactly (binary values).
    max_n : int
        Refuse (``ValueError``) systems with ``n > max_n`` (default 10).

    Returns
    -------
    ExactStability
    """
    ex = as_exact_system(system)
    coeffs = characteristic_polynomial_exact(ex, max_n=max_n)
    first, singular = _routh_first_column(coeffs)
    if singular:
        row = next(i for i, x in enumerate(first) if x == 0)
        why = " (zero root: det Kp = 0)" if coeffs[-1] == 0 else ""
        reason = (f"singular case: zero in the Routh first column at row {row}{why}; "
                  "not asymptotically stable")
        return ExactStability(ex.n, coeffs, tuple(first), False, True, None, reason)
    changes = _sign_changes(first)
    stable = changes == 0 and first[0] > 0
    if stable:
        reason = f"all {len(first)} Routh first-column entries positive: asymptotically stable"
    else:
        reason = (f"{changes} sign change(s) in the Routh first column: {changes} root(s) with "
                  "positive real part")
    return ExactStability(ex.n, coeffs, tuple(first), stable, False, changes, reason)
