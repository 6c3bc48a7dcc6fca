"""Solution sets of strict inequalities ``f_i(s) > 0`` in one real parameter.

Conditions from the criteria (Sylvester minors) and from Hurwitz / Liénard–Chipart are rational
functions of the parameter for polynomial parametrizations. For those the set is computed
*exactly* by sign analysis: every numerator and denominator is a polynomial; the real roots of
their product (exact algebraic numbers, ``sympy.Poly.real_roots`` — isolated, not approximated)
cut the line into open intervals on which every ``f_i`` has constant sign; one rational test point
per interval decides it exactly. The roots themselves are excluded (some ``f_i`` vanishes or is
undefined there). Polynomials whose coefficients are algebraic constants (e.g. ``beta**2`` of a
constant pencil, with ``sqrt(33)``) are handled the same way with exact endpoints too: each
polynomial over the algebraic field ``QQ<theta>`` is multiplied by its conjugates
(``sympy.Poly.norm``), a polynomial with rational coefficients whose real roots (``CRootOf``)
include every real root of the original; the roots of the conjugates only are dropped (the
original polynomial evaluates to a clearly nonzero number there, at 50 digits), and each sign at a
rational test point (where no numerator or denominator vanishes) is decided by 50-digit
evaluation. Coefficients that are not algebraic (``pi``, floats) have their roots isolated
numerically to 50 digits: that set is reported ``exact = False`` with its tolerance. Anything else
(trigonometric parametrizations) uses a grid scan with bracketing and Brent refinement, also
``exact = False`` with its tolerance.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import mpmath
import numpy as np
import sympy as sp
from scipy.optimize import brentq

from ..errors import NonPolynomialError

__all__ = ["NonPolynomialError", "ParameterSet", "interval_list", "solve_inequalities"]

_DPS = 50


@dataclass(frozen=True)
class ParameterSet:
    """The set of one parameter where every condition ``f_i > 0`` holds.

    Attributes
    ----------
    parameter : sympy.Symbol
    set : sympy.Set
        Union of open intervals (exact endpoints: rationals or algebraic numbers such as
        ``sqrt(26203)/110`` or ``CRootOf``), intersected with ``domain``; Float endpoints when
        the set is numeric (``exact = False``).
    domain : sympy.Interval
    exact : bool
        True only when every endpoint is an exact rational or algebraic number; False for
        numeric endpoints (Floats, with ``tolerance``).
    method : str
        ``"exact roots"`` (rational coefficients), ``"algebraic roots"`` (algebraic
        coefficients, exact ``CRootOf`` endpoints), ``"numeric roots (50 digits)"``
        (non-algebraic coefficients) or ``"grid + Brent"`` (non-polynomial conditions).
    tolerance : float
        Absolute tolerance of the endpoints (0 when exact).
    """

    parameter: sp.Symbol
    set: sp.Set
    domain: sp.Interval
    exact: bool
    method: str
    tolerance: float = 0.0
    conditions: tuple[sp.Expr, ...] = field(default=(), repr=False)

    def intervals(self) -> list[tuple[float, float]]:
        """The set as a list of ``(lo, hi)`` floats (``-inf``/``inf`` for unbounded ends)."""
        return [(_num(iv.start), _num(iv.end)) for iv in interval_list(self.set)]

    def contains(self, value: float) -> bool:
        """Exact membership of the float ``value`` (taken as its exact binary rational)."""
        return bool(self.set.contains(sp.Rational(float(value))) == sp.true)

    def measure(self) -> float:
        """Total length (``inf`` when unbounded)."""
        return float(sum(hi - lo for lo, hi in self.intervals()))

    def component(self, value: float) -> tuple[float, float] | None:
        """The interval containing ``value`` (closure allowed at domain ends), or None."""
        for iv in interval_list(self.set):
            lo, hi = _num(iv.start), _num(iv.end)
            if lo <= value <= hi and iv.measure > 0:
                return lo, hi
        return None

    def to_dict(self) -> dict[str, Any]:
        return {
            "parameter": str(self.parameter),
            "set": str(self.set),
            "intervals": [list(x) for x in self.intervals()],
            "domain": [_num(self.domain.start), _num(self.domain.end)],
            "exact": self.exact,
            "method": self.method,
            "tolerance": self.tolerance,
        }


def _num(x: sp.Expr) -> float:
    if x in (sp.oo, -sp.oo):
        return math.inf if x == sp.oo else -math.inf
    return float(sp.N(x, 20))


def interval_list(s: sp.Set) -> list[sp.Interval]:
    """The intervals of a union of intervals and points (a point ``p`` as ``[p, p]``).

    Parameters
    ----------
    s : sympy.Set
        Empty, an ``Interval``, a ``Union`` of intervals or a ``FiniteSet``.

    Returns
    -------
    list of sympy.Interval
        In the order SymPy keeps them (increasing for a ``Union``).

    Raises
    ------
    TypeError
        For any other kind of set.
    """
    if s.is_empty:
        return []
    if isinstance(s, sp.Interval):
        return [s]
    if isinstance(s, sp.Union):
        return [a for a in s.args if isinstance(a, sp.Interval)]
    if isinstance(s, sp.FiniteSet):
        return [sp.Interval(p, p) for p in s]
    raise TypeError(f"unexpected set {s}")


class _NotPolynomial(Exception):
    pass


def _num_den(expr: sp.Expr, x: sp.Symbol) -> tuple[sp.Poly, sp.Poly]:
    num, den = sp.fraction(sp.together(expr))
    try:
        return sp.Poly(sp.expand(num), x), sp.Poly(sp.expand(den), x)
    except sp.PolynomialError:
        raise _NotPolynomial from None


def solve_inequalities(conditions: Sequence[sp.Expr], x: sp.Symbol,
                       domain: sp.Interval | None = None, *,
                       n_grid: int = 2001, xtol: float = 1e-13) -> ParameterSet:
    """The set of ``x`` in ``domain`` where every ``conditions[i] > 0``.

    Parameters
    ----------
    conditions : sequence of sympy.Expr
        Expressions in ``x`` alone.
    x : sympy.Symbol
    domain : sympy.Interval, optional
        Defaults to the real line; a finite domain is required for non-polynomial conditions.
    n_grid, xtol : int, float
        Grid size and Brent tolerance for the non-polynomial fallback.
    """
    domain = sp.Interval(-sp.oo, sp.oo) if domain is None else domain
    if any(isinstance(c, str) for c in conditions):
        raise TypeError("conditions must be SymPy expressions, not strings (parse user text with "
                        "asymdesign.io.parse_expression)")
    conds = [sp.sympify(c) for c in conditions]  # numbers and SymPy objects only
    extra = set().union(*(c.free_symbols for c in conds)) - {x} if conds else set()
    if extra:
        raise ValueError(f"conditions depend on other symbols: {sorted(map(str, extra))}")
    if not conds:
        return ParameterSet(x, domain, domain, True, "exact roots", 0.0, ())
    try:
        polys = [_num_den(c, x) for c in conds]
    except _NotPolynomial:
        return _grid_solve(conds, x, domain, n_grid, xtol)
    rational = all(p.domain.is_QQ or p.domain.is_ZZ for pair in polys for p in pair)
    exact, tolerance = True, 0.0
    if rational:
        roots = _rational_roots(polys)
        method = "exact roots"
    else:
        algebraic = _algebraic_roots(polys, x)
        if algebraic is not None:
            roots, method = algebraic, "algebraic roots"
        else:
            roots, method = _numeric_roots(polys), "numeric roots (50 digits)"
            exact, tolerance = False, _NUMERIC_TOL
    result = _sign_analysis(conds, x, roots, domain)
    return ParameterSet(x, result, domain, exact, method, tolerance, tuple(conds))


def _rational_roots(polys: list[tuple[sp.Poly, sp.Poly]]) -> list[sp.Expr]:
    prod = sp.Poly(1, polys[0][0].gen)
    for num, den in polys:
        for p in (num, den):
            if p.degree() > 0:
                prod = prod * p
    if prod.degree() <= 0:
        return []
    sqf = sp.Poly(sp.sqf_part(prod.as_expr()), prod.gen)
    return sorted(set(sqf.real_roots()), key=lambda r: sp.N(r, _DPS))


#: Tolerance reported for the endpoints of numeric roots (isolated to 50 digits).
_NUMERIC_TOL = 1e-25
#: Digits of a root of a norm polynomial when testing whether the original polynomial vanishes
#: there, and the relative size (to ``max |coeff| max(1, |r|)^deg``) above which it does not: at
#: a true root the value is about ``deg 10^-30`` of that scale, far below.
_ROOT_DPS = 30
_ZERO_REL = 1e-12


def _algebraic_roots(polys: list[tuple[sp.Poly, sp.Poly]], x: sp.Symbol
                     ) -> list[sp.Expr] | None:
    """Exact real roots (``CRootOf`` or radicals) of polynomials with algebraic coefficients.

    Each polynomial over ``QQ<theta>`` is multiplied by its conjugates (:meth:`sympy.Poly.norm`):
    the product has rational coefficients and every root of the original among its roots. A
    real root of the product is kept unless the original polynomial is clearly nonzero there (a
    root of a conjugate only: above ``_ZERO_REL`` of its scale, evaluated at 30 digits); an
    extra cut point kept by doubt only splits an interval (the point itself is then excluded:
    the set errs small). ``None`` when a coefficient is not
    algebraic (``pi``, a Float).
    """
    roots: list[sp.Expr] = []
    for pair in polys:
        for p in pair:
            if p.degree() <= 0:
                continue
            try:
                pe = sp.Poly(p.as_expr(), x, extension=True)
            except (sp.PolynomialError, NotImplementedError, sp.CoercionFailed):
                return None
            if pe.domain.is_QQ or pe.domain.is_ZZ:
                rational = pe
            elif pe.domain.is_AlgebraicField:
                rational = pe.norm()
            else:
                return None
            with mpmath.workdps(_ROOT_DPS + 10):
                coeffs = [mpmath.mpf(str(sp.N(c, _ROOT_DPS + 10))) for c in pe.all_coeffs()]
                coef = max(abs(c) for c in coeffs)
                for r in rational.real_roots():
                    t = mpmath.mpf(str(sp.N(r, _ROOT_DPS)))
                    scale = coef * max(mpmath.mpf(1), abs(t)) ** pe.degree()
                    if abs(mpmath.polyval(coeffs, t)) > _ZERO_REL * scale:
                        continue  # a root of a conjugate: the original does not vanish there
                    roots.append(r)
    unique: list[tuple[sp.Expr, sp.Float]] = []  # a root of two polynomials is one cut point
    for r, v in sorted(((r, sp.N(r, _DPS)) for r in roots), key=lambda rv: rv[1]):
        if not unique or (r != unique[-1][0] and abs(v - unique[-1][1]) > 1e-40):
            unique.append((r, v))
    return [r for r, _ in unique]


def _numeric_roots(polys: list[tuple[sp.Poly, sp.Poly]]) -> list[sp.Expr]:
    """Real roots of polynomials with non-algebraic coefficients, to 50 digits (Floats)."""
    roots: list[sp.Float] = []
    with mpmath.workdps(_DPS):
        for pair in polys:
            for p in pair:
                if p.degree() <= 0:
                    continue
                coeffs = [mpmath.mpf(str(sp.N(c, _DPS + 10))) for c in p.all_coeffs()]
                for r in mpmath.polyroots(coeffs, maxsteps=400, extraprec=4 * _DPS):
                    if abs(mpmath.im(r)) <= mpmath.mpf(10) ** (-_DPS // 2) * max(1, abs(r)):
                        roots.append(sp.Float(mpmath.nstr(mpmath.re(r), _DPS), _DPS))
    roots.sort()
    merged: list[sp.Float] = []
    for r in roots:
        if not merged or abs(r - merged[-1]) > sp.Float(10) ** (-_DPS // 2) * max(1, abs(r)):
            merged.append(r)
    return merged


def _test_points(roots: list[sp.Expr], domain: sp.Interval) -> list[tuple[sp.Expr, sp.Expr, Any]]:
    """Open intervals between consecutive cut points with a rational point inside each."""
    lo, hi = domain.start, domain.end
    cuts = [r for r in roots if (sp.N(r, _DPS) > sp.N(lo, _DPS) if lo != -sp.oo else True)
            and (sp.N(r, _DPS) < sp.N(hi, _DPS) if hi != sp.oo else True)]
    edges = [lo, *cuts, hi]
    out = []
    for a, b in itertools.pairwise(edges):
        if a == -sp.oo and b == sp.oo:
            t = sp.Integer(0)
        elif a == -sp.oo:
            t = sp.floor(sp.N(b, _DPS)) - 1
        elif b == sp.oo:
            t = sp.ceiling(sp.N(a, _DPS)) + 1
        else:
            t = sp.Rational(str(sp.N((a + b) / 2, _DPS)))
        out.append((a, b, t))
    return out


def _positive(expr: sp.Expr) -> bool:
    val = sp.N(expr, _DPS)
    if not val.is_real:
        return False
    return bool(val > 0)


def _sign_analysis(conds: list[sp.Expr], x: sp.Symbol, roots: list[sp.Expr],
                   domain: sp.Interval) -> sp.Set:
    pieces = []
    for a, b, t in _test_points(roots, domain):
        if all(_positive(c.subs(x, t)) for c in conds):
            pieces.append(sp.Interval.open(a, b))
    result = sp.Union(*pieces) if pieces else sp.EmptySet
    # closed domain ends where every condition holds strictly
    for end in (domain.start, domain.end):
        if end.is_finite and domain.contains(end) == sp.true:
            try:
                ok = all(_positive(c.subs(x, end)) for c in conds)
            except (ZeroDivisionError, TypeError):
                ok = False
            if ok:
                result = sp.Union(result, sp.FiniteSet(end))
    return sp.Intersection(result, domain).simplify() if result != sp.EmptySet else result


def _grid_solve(conds: list[sp.Expr], x: sp.Symbol, domain: sp.Interval, n_grid: int,
                xtol: float) -> ParameterSet:
    if not (domain.start.is_finite and domain.end.is_finite):
        raise NonPolynomialError("non-polynomial conditions need a finite parameter domain")
    fs = [sp.lambdify(x, c, modules="numpy") for c in conds]

    def g(t: float) -> float:
        with np.errstate(all="ignore"):
            vals = [float(np.real_if_close(f(t))) for f in fs]
        return min(v if np.isfinite(v) else -np.inf for v in vals)

    lo, hi = float(domain.start), float(domain.end)
    grid = np.linspace(lo, hi, n_grid)
    vals = np.array([g(t) for t in grid])
    inside = vals > 0
    step = (hi - lo) / (n_grid - 1)
    jumps: list[bool] = []
    pieces = []
    k = 0
    while k < n_grid:
        if not inside[k]:
            k += 1
            continue
        j = k
        while j + 1 < n_grid and inside[j + 1]:
            j += 1
        a = lo if k == 0 else _refine(g, grid[k - 1], grid[k], xtol, jumps)
        b = hi if j == n_grid - 1 else _refine(g, grid[j], grid[j + 1], xtol, jumps)
        pieces.append(sp.Interval(sp.Float(a, 17), sp.Float(b, 17),
                                  left_open=k > 0, right_open=j < n_grid - 1))
        k = j + 1
    result = sp.Union(*pieces) if pieces else sp.EmptySet
    tol = step if any(jumps) else xtol
    return ParameterSet(x, result, domain, False, "grid + Brent", tol, tuple(conds))


def _refine(g, a: float, b: float, xtol: float, jumps: list[bool]) -> float:
    ga, gb = g(a), g(b)
    if np.isfinite(ga) and np.isfinite(gb) and ga * gb < 0:
        return float(brentq(g, a, b, xtol=xtol))
    jumps.append(True)  # a jump (pole or undefined point): only the grid cell is known
    return 0.5 * (a + b)
