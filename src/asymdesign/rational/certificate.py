"""Rounding-free certificates of the sufficient stability criteria (:func:`certify_exact`).

With rational levels chosen from the float invariants:

``"shapiro"`` (Theorem 1)::

    Ks - a M > 0,   Kd - b M > 0,   [[M, Ka], [Ka^T, c M]] > 0,   c = b^2 a
    =>  a < alpha,  b < beta,  gamma^2 < c   =>  gamma < b sqrt(a) < beta sqrt(alpha).

``"damping_weighted"`` (docs/theory.md, "Certificates"; docs/theory.md, "Definiteness proofs")::

    Ks - a M > 0,   [[Kd, Ka], [Ka^T, a Kd]] > 0
    =>  a < alpha,  gamma_d^2 < a   =>  gamma_d < sqrt(alpha).

Gyroscopic damping ``Kd = D + G`` (docs/theory.md, "Gyroscopic systems"): with the exact parts
``D = (Kd + Kd^T)/2``, ``G = (Kd - Kd^T)/2`` and rational levels ``a <= alpha``, ``b <= beta``,
``c >= gamma^2``, ``c_d >= gamma_d^2`` (the checks above with ``D`` for ``Kd``) and ``e >=
delta^2`` (``[[M, G], [G^T, e M]] > 0``, the block test of ``gamma`` with ``G`` for ``Ka``),
every eigenvector gives ``k + g (nu/d) - (nu/d)^2 >= alpha - delta r - r^2`` with ``r`` any bound
on ``|nu|/d``, so::

    "damping_weighted":  r = sqrt(c_d):   a > c_d  and  (a - c_d)^2 > e c_d
                         =>  gamma_d (gamma_d + delta) < alpha
    "shapiro":           r = sqrt(c)/b:   a b^2 > c  and  (a b^2 - c)^2 > e c b^2
                         =>  alpha beta^2 - delta gamma beta - gamma^2 > 0,
                         or (as the float criterion, alpha - delta min(gamma/beta, gamma_d))
                         r = sqrt(c_d):   a b^2 > c  and  (a b^2 - c)^2 > e c_d b^4

all in exact rationals (``x > y sqrt(z)`` with ``x, y >= 0`` as ``x > 0, x^2 > y^2 z``). Every
condition is monotone (increasing in ``a``, ``b``, decreasing in ``c``, ``c_d``, ``e``), so levels
proved on the safe side of the figures certify, and a condition that fails at levels proved on
the other side refutes the criterion exactly. Without a gyroscopic part (``G = 0`` exactly) the
checks and levels are those above, unchanged.

The block conditions are Schur complements: ``[[A, B], [B^T, C]] > 0`` with ``A > 0`` iff
``C - B^T A^{-1} B > 0``, i.e. ``c M > Ka^T M^{-1} Ka`` (``gamma^2 < c``) resp.
``a Kd > Ka^T Kd^{-1} Ka`` (``gamma_d^2 < a``); no inverse is formed. Every check is an exact
``L D L^T`` positive-definiteness test (:mod:`asymdesign.rational.matrix`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from ..criteria import Invariants
from ..system import System
from .matrix import (
    common_denominator,
    format_fraction,
    fraction_to_float,
    is_positive_definite_int,
    to_integer_matrix,
)
from .system import ExactSystem, as_exact_system

__all__ = [
    "CHECK_ALPHA",
    "CHECK_BETA",
    "CHECK_BETA_G",
    "CHECK_DELTA",
    "CHECK_GAMMA",
    "CHECK_GAMMA_D",
    "CHECK_GAMMA_DG",
    "CHECK_GYRO_DW",
    "CHECK_GYRO_SH",
    "CHECK_KS",
    "DEFAULT_MAX_REFINEMENTS",
    "ExactCertificate",
    "certify_exact",
]

#: Default budget of exact bisection steps in ``certify_exact`` after the float-guided level.
DEFAULT_MAX_REFINEMENTS = 200

_EPS = float(np.finfo(np.float64).eps)

# Names of the exact checks, as reported in ``ExactCertificate.checks``.
CHECK_KS = "Ks > 0"
CHECK_ALPHA = "Ks - a M > 0"
CHECK_BETA = "Kd - b M > 0"
CHECK_GAMMA = "[[M, Ka], [Ka^T, c M]] > 0"
CHECK_GAMMA_D = "[[Kd, Ka], [Ka^T, a Kd]] > 0"
# gyroscopic damping Kd = D + G (levels a, b, c, c_d, e)
CHECK_BETA_G = "D - b M > 0"
CHECK_GAMMA_DG = "[[D, Ka], [Ka^T, c_d D]] > 0"
CHECK_DELTA = "[[M, G], [G^T, e M]] > 0"
CHECK_GYRO_DW = "a > c_d, (a - c_d)^2 > e c_d"
CHECK_GYRO_SH = "a b^2 > c, (a b^2 - c)^2 > e min(c b^2, c_d b^4)"


# =============================================================================================
# exact checks on integer-scaled matrices
# =============================================================================================
class _Checks:
    """The exact matrix inequalities of the certificates for one system, with integer scaling.

    Every check is a positive multiple of the matrix in question (so definiteness is unchanged)
    with integer entries: for a level ``a = p/q``, ``Ks - a M > 0`` iff ``q Ks' - p M' > 0`` where
    ``Ks' = D Ks``, ``M' = D M`` and ``D`` is the common denominator.
    """

    def __init__(self, ex: ExactSystem) -> None:
        n = ex.n
        self.gyroscopic = ex.gyroscopic
        if self.gyroscopic:  # Kd holds the symmetric part D, G the gyroscopic one
            d = common_denominator(ex.M, ex.D, ex.G, ex.Ks, ex.Ka)
            self.Kd, self.G = to_integer_matrix(ex.D, d), to_integer_matrix(ex.G, d)
        else:
            d = common_denominator(ex.M, ex.Kd, ex.Ks, ex.Ka)
            self.Kd, self.G = to_integer_matrix(ex.Kd, d), None
        self.n = n
        self.M = to_integer_matrix(ex.M, d)
        self.Ks, self.Ka = to_integer_matrix(ex.Ks, d), to_integer_matrix(ex.Ka, d)
        self.ka_zero = not any(any(row) for row in self.Ka)

    @staticmethod
    def _comb(p: int, A: list[list[int]], q: int, B: list[list[int]]) -> list[list[int]]:
        return [[p * x - q * y for x, y in zip(ra, rb, strict=True)]
                for ra, rb in zip(A, B, strict=True)]

    def _block(self, A: list[list[int]], level: Fraction,
               S: list[list[int]] | None = None) -> list[list[int]]:
        """``q [[A, S], [S^T, (p/q) A]]`` for ``level = p/q`` (``S = Ka`` unless given)."""
        S = self.Ka if S is None else S
        p, q = level.numerator, level.denominator
        top = [[q * x for x in ra] + [q * y for y in rk] for ra, rk in zip(A, S, strict=True)]
        ka_t = _transpose_int(S)
        bottom = [[q * y for y in rk] + [p * x for x in ra] for rk, ra in zip(ka_t, A, strict=True)]
        return top + bottom

    def ks(self) -> bool:
        return is_positive_definite_int(self.Ks)

    def alpha_above(self, a: Fraction) -> bool:
        """``Ks - a M > 0`` (equivalently ``a < alpha``)."""
        return is_positive_definite_int(self._comb(a.denominator, self.Ks, a.numerator, self.M))

    def beta_above(self, b: Fraction) -> bool:
        """``Kd - b M > 0`` (equivalently ``b < beta``)."""
        return is_positive_definite_int(self._comb(b.denominator, self.Kd, b.numerator, self.M))

    def gamma_below(self, c: Fraction) -> bool:
        """``[[M, Ka], [Ka^T, c M]] > 0`` (equivalently ``gamma^2 < c``)."""
        if c <= 0:
            return False
        return is_positive_definite_int(self._block(self.M, c))

    def gamma_d_below(self, a: Fraction) -> bool:
        """``[[Kd, Ka], [Ka^T, a Kd]] > 0`` (equivalently ``gamma_d^2 < a``)."""
        if a <= 0:
            return False
        return is_positive_definite_int(self._block(self.Kd, a))

    def delta_below(self, e: Fraction) -> bool:
        """``[[M, G], [G^T, e M]] > 0`` (equivalently ``delta^2 < e``; ``G`` the gyroscopic part:
        the Schur complement ``e M - G^T M^{-1} G`` whitened is ``e I - Gw^T Gw``)."""
        if e <= 0 or self.G is None:
            return e > 0
        return is_positive_definite_int(self._block(self.M, e, self.G))

    def diag_bound(self, K: list[list[int]]) -> Fraction:
        """``min_i K_ii / M_ii``: the Rayleigh quotient at ``e_i`` bounds ``lambda_min(K, M)``."""
        return min(Fraction(K[i][i], self.M[i][i]) for i in range(self.n))


def _transpose_int(A: list[list[int]]) -> list[list[int]]:
    return [list(col) for col in zip(*A, strict=True)]


# =============================================================================================
# rational level selection
# =============================================================================================
def _simplest_between(lo: Fraction, hi: Fraction) -> Fraction:
    """The rational with the smallest denominator in ``[lo, hi]`` (``0 < lo <= hi``).

    Continued-fraction descent (Stern–Brocot): if an integer lies in ``[lo, hi]`` take the
    smallest; otherwise ``x = floor(lo) + 1/y`` with ``y`` the simplest rational in
    ``[1/(hi - floor(lo)), 1/(lo - floor(lo))]``.
    """
    terms: list[int] = []
    while True:
        fl = lo.numerator // lo.denominator
        if fl == lo:
            terms.append(fl)
            break
        if fl + 1 <= hi:
            terms.append(fl + 1)
            break
        terms.append(fl)
        lo, hi = 1 / (hi - fl), 1 / (lo - fl)
    x = Fraction(terms[-1])
    for t in reversed(terms[:-1]):
        x = t + 1 / x
    return x


def _round_below(target: float, delta: float) -> Fraction:
    """The simplest rational in ``[target (1 - delta), target]`` (``target > 0``, ``delta < 1``)."""
    t = Fraction(target)
    return _simplest_between(t * (1 - Fraction(delta)), t)


def _split(lo: Fraction, hi: Fraction) -> Fraction:
    """A simple rational in the middle fifth of ``(lo, hi)``: each bisection keeps at most 3/5."""
    w = hi - lo
    return _simplest_between(lo + 2 * w / 5, lo + 3 * w / 5)


class _Threshold:
    """Exact bracket ``lo < theta <= hi`` of a threshold ``theta`` with ``pred(x) <=> x < theta``.

    ``pred(lo)`` is true and ``pred(hi)`` false; ``refine`` bisects at a simple rational.
    """

    def __init__(self, pred: Callable[[Fraction], bool], lo: Fraction, hi: Fraction) -> None:
        self.pred, self.lo, self.hi = pred, lo, hi

    def probe(self, x: Fraction) -> None:
        if self.lo < x < self.hi:
            if self.pred(x):
                self.lo = x
            else:
                self.hi = x

    def seed(self, value: float, err: float) -> None:
        """Tighten with float guesses ``value -+ err`` (each verified exactly)."""
        if not (math.isfinite(value) and math.isfinite(err)) or value <= 0:
            return
        err = max(err, 4.0 * _EPS * abs(value))
        for k in (8.0, 1.0):
            self.probe(Fraction(value - k * err) if value > k * err else self.lo)
            self.probe(Fraction(value + k * err))

    def refine(self) -> None:
        self.probe(_split(self.lo, self.hi))


# =============================================================================================
# exact certificate
# =============================================================================================
@dataclass(frozen=True)
class ExactCertificate:
    """Rounding-free verdict of a sufficient stability criterion.

    Attributes
    ----------
    method : str
        ``"shapiro"`` or ``"damping_weighted"``.
    certified : bool
        True iff every exact check in ``checks`` holds at ``levels``: asymptotic stability is
        *proven* (no rounding anywhere in the verdict).
    applicable : bool
        False iff ``Ks`` is exactly not positive definite (``alpha <= 0``).
    criterion_refuted : bool
        True when the criterion's inequality is proven false exactly (``gamma_d >= sqrt(alpha)``
        resp. ``gamma >= beta sqrt(alpha)``): the checks at ``levels`` all fail with levels at or
        above ``alpha`` (and ``beta``). Not a claim of instability.
    levels : dict of str to Fraction
        ``a`` (and ``b``, ``c = b^2 a`` for shapiro) at which ``checks`` were evaluated.
    checks : dict of str to bool
        Exact positive-definiteness checks, e.g. ``"Ks - a M > 0"``.
    float_ratio : float or None
        The float ratio ``gamma_d/sqrt(alpha)`` (resp. ``gamma/(beta sqrt(alpha))``) used to
        choose the levels; ``None`` when the float invariants were unavailable or not applicable.
        For a gyroscopic damping ``(delta r + q^2) / alpha`` with ``r = min(gamma/beta,
        gamma_d)`` and ``q = gamma_d`` (resp. ``gamma/beta``): below 1 iff the float condition
        holds.
    refinements : int
        Exact bisection steps used after the float-guided level (0: the first level worked).
    reason : str
        One sentence explaining the verdict.
    """

    method: str
    certified: bool
    applicable: bool
    criterion_refuted: bool
    levels: Mapping[str, Fraction]
    checks: Mapping[str, bool]
    float_ratio: float | None
    refinements: int
    reason: str

    @property
    def verdict(self) -> str:
        """``"certified"``, ``"criterion fails"``, ``"not applicable"`` or ``"undecided"``."""
        if self.certified:
            return "certified"
        if not self.applicable:
            return "not applicable"
        return "criterion fails" if self.criterion_refuted else "undecided"

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly fields; each level as ``{"exact": "p/q", "value": float}``."""
        return {
            "method": self.method,
            "certified": self.certified,
            "applicable": self.applicable,
            "criterion_refuted": self.criterion_refuted,
            "verdict": self.verdict,
            "levels": {k: {"exact": format_fraction(v), "value": fraction_to_float(v)}
                       for k, v in self.levels.items()},
            "checks": dict(self.checks),
            "float_ratio": self.float_ratio,
            "refinements": self.refinements,
            "reason": self.reason,
        }


_EXACT_METHODS = ("shapiro", "damping_weighted")


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _certify_damping(chk: _Checks, inv: Invariants | None,
                     max_refinements: int) -> ExactCertificate:
    method = "damping_weighted"
    ratio = None
    if inv is not None and inv.alpha > 0:
        ratio = _finite_or_none(inv.gamma_d / math.sqrt(inv.alpha))
    # Float-guided level: ratio r = gamma_d/sqrt(alpha) = sqrt(a/alpha) * (gamma_d/sqrt(a)); give
    # each factor the share sqrt(r): a = alpha r, the geometric midpoint of (gamma_d^2, alpha), so
    # a/alpha = gamma_d^2/a = r. Rounded down to the simplest rational within (1 - r)/8.
    if ratio is not None and ratio < 1.0:
        share = ratio if ratio > 0 else 0.5
        a = _round_below(inv.alpha * share, (1.0 - ratio) / 8.0)
        if a > 0:
            ok_a, ok_g = chk.alpha_above(a), chk.gamma_d_below(a)
            if ok_a and ok_g:
                return ExactCertificate(
                    method, True, True, False, {"a": a},
                    {CHECK_KS: True, CHECK_ALPHA: True, CHECK_GAMMA_D: True}, ratio, 0,
                    f"exact: Ks - a M > 0 and gamma_d^2 < a for a = {a}, so gamma_d < sqrt(a) < "
                    "sqrt(alpha)")
    # Exact refinement: bracket alpha, then bisect it until gamma_d^2 < a_lo (certified) or
    # a_hi <= gamma_d^2 (refuted: gamma_d^2 >= a_hi >= alpha).
    th = _Threshold(chk.alpha_above, Fraction(0), chk.diag_bound(chk.Ks))
    if inv is not None:
        th.seed(inv.alpha, inv.err_alpha)
    for step in range(max_refinements + 1):
        if chk.gamma_d_below(th.lo):
            return ExactCertificate(
                method, True, True, False, {"a": th.lo},
                {CHECK_KS: True, CHECK_ALPHA: True, CHECK_GAMMA_D: True}, ratio, step,
                f"exact (after {step} refinement step(s)): Ks - a M > 0 and gamma_d^2 < a for "
                f"a = {th.lo}")
        if not chk.gamma_d_below(th.hi):
            return ExactCertificate(
                method, False, True, True, {"a": th.hi},
                {CHECK_KS: True, CHECK_ALPHA: False, CHECK_GAMMA_D: False}, ratio, step,
                f"criterion fails exactly: gamma_d^2 >= a >= alpha for a = {th.hi}; "
                "stability is not decided by this criterion")
        if step < max_refinements:
            th.refine()
    return ExactCertificate(
        method, False, True, False, {"a": th.lo},
        {CHECK_KS: True, CHECK_ALPHA: True, CHECK_GAMMA_D: False}, ratio, max_refinements,
        f"undecided after {max_refinements} exact refinement steps: gamma_d/sqrt(alpha) is within "
        f"a relative {fraction_to_float((th.hi - th.lo) / th.hi):.2g} of 1 (or exactly 1)")


def _certify_shapiro(chk: _Checks, inv: Invariants | None,
                     max_refinements: int) -> ExactCertificate:
    method = "shapiro"
    names = (CHECK_KS, CHECK_ALPHA, CHECK_BETA, CHECK_GAMMA)
    ratio = None
    if inv is not None and inv.alpha > 0 and inv.beta > 0:
        ratio = _finite_or_none(inv.gamma / (inv.beta * math.sqrt(inv.alpha)))
    # Float-guided levels: r = gamma/(beta sqrt(alpha)) = (b/beta) sqrt(a/alpha) (gamma/(b sqrt a));
    # each of the three factors gets the share r^(1/3): b = beta r^(1/3), a = alpha r^(2/3), so
    # gamma/(b sqrt(a)) = r^(1/3) too. Each is rounded down within (1 - r)/8 (then c = b^2 a is
    # exact and gamma^2/c <= r^(2/3)/(1 - (1 - r)/8)^3 < 1).
    if ratio is not None and ratio < 1.0:
        s = ratio ** (1.0 / 3.0) if ratio > 0 else 0.5
        delta = (1.0 - ratio) / 8.0
        a = _round_below(inv.alpha * s * s if ratio > 0 else inv.alpha * s, delta)
        b = _round_below(inv.beta * s, delta)
        c = b * b * a
        if a > 0 and b > 0:
            ok = (chk.alpha_above(a), chk.beta_above(b), chk.gamma_below(c))
            if all(ok):
                return ExactCertificate(
                    method, True, True, False, {"a": a, "b": b, "c": c},
                    dict(zip(names, (True, *ok), strict=True)), ratio, 0,
                    f"exact: Ks - a M > 0, Kd - b M > 0 and gamma^2 < c = b^2 a for a = {a}, "
                    f"b = {b}, so gamma < b sqrt(a) < beta sqrt(alpha)")
    # Exact refinement of both brackets until gamma^2 < b_lo^2 a_lo (certified) or
    # gamma^2 >= b_hi^2 a_hi >= beta^2 alpha (refuted).
    ta = _Threshold(chk.alpha_above, Fraction(0), chk.diag_bound(chk.Ks))
    tb = _Threshold(chk.beta_above, Fraction(0), chk.diag_bound(chk.Kd))
    if inv is not None:
        ta.seed(inv.alpha, inv.err_alpha)
        tb.seed(inv.beta, inv.err_beta)
    for step in range(max_refinements + 1):
        c = tb.lo * tb.lo * ta.lo
        if chk.gamma_below(c):
            return ExactCertificate(
                method, True, True, False, {"a": ta.lo, "b": tb.lo, "c": c},
                dict.fromkeys(names, True), ratio, step,
                f"exact (after {step} refinement step(s)): Ks - a M > 0, Kd - b M > 0 and "
                f"gamma^2 < c = b^2 a for a = {ta.lo}, b = {tb.lo}")
        c_hi = tb.hi * tb.hi * ta.hi
        if not chk.gamma_below(c_hi):
            return ExactCertificate(
                method, False, True, True, {"a": ta.hi, "b": tb.hi, "c": c_hi},
                {CHECK_KS: True, CHECK_ALPHA: False, CHECK_BETA: False, CHECK_GAMMA: False},
                ratio, step,
                f"criterion fails exactly: gamma^2 >= c = b^2 a >= beta^2 alpha for a = {ta.hi}, "
                f"b = {tb.hi}; stability is not decided by this criterion")
        if step < max_refinements:
            ta.refine()
            tb.refine()
    c = tb.lo * tb.lo * ta.lo
    return ExactCertificate(
        method, False, True, False, {"a": ta.lo, "b": tb.lo, "c": c},
        {CHECK_KS: True, CHECK_ALPHA: True, CHECK_BETA: True, CHECK_GAMMA: False}, ratio,
        max_refinements,
        f"undecided after {max_refinements} exact refinement steps: gamma/(beta sqrt(alpha)) is "
        "too close to 1 (or exactly 1)")


class _Above:
    """Exact bracket ``lo <= theta < hi`` of a threshold with ``pred(x) <=> x > theta``
    (``pred(hi)`` true, ``pred(lo)`` false or ``lo = 0 <= theta``): upper levels of ``gamma^2``,
    ``gamma_d^2``, ``delta^2``. ``hi`` is found from the float guess by exact checks, growing
    by 16 up to ``2^256`` times; ``None`` if no check held (the criterion then stays undecided)."""

    def __init__(self, pred: Callable[[Fraction], bool], value: float, err: float,
                 zero: bool = False) -> None:
        self.pred, self.lo = pred, Fraction(0)
        self.hi: Fraction | None = Fraction(0) if zero else None  # theta = 0 exactly
        if zero:
            return
        guess = value + 8.0 * err if math.isfinite(value + 8.0 * err) and value > 0 else 1.0
        err = max(err, 4.0 * _EPS * abs(value)) if math.isfinite(err) else 0.0
        for x in (value + err, value + 8.0 * err):  # tight first: the cheapest verdicts
            if math.isfinite(x) and x > 0 and pred(Fraction(x)):
                self.hi = Fraction(x)
                break
            if math.isfinite(x) and x > 0:
                self.lo = max(self.lo, Fraction(x))
        x = Fraction(max(guess, 2.0 ** -1000))
        for _ in range(64):
            if self.hi is not None:
                break
            x *= 16
            if pred(x):
                self.hi = x
            else:
                self.lo = x

    def refine(self) -> None:
        if self.hi is not None and self.hi > 0:
            x = _split(self.lo, self.hi)
            if self.pred(x):
                self.hi = x
            else:
                self.lo = x


def _gyro_dw(a: Fraction, cd: Fraction, e: Fraction) -> bool:
    """``a > c_d`` and ``(a - c_d)^2 > e c_d``: ``alpha - delta gamma_d - gamma_d^2 > 0`` at
    the levels."""
    return a > cd and (a - cd) ** 2 > e * cd


def _gyro_sh(a: Fraction, b: Fraction, c: Fraction, cd: Fraction | None, e: Fraction) -> bool:
    """``a b^2 > c`` and ``(a b^2 - c)^2 > e min(c b^2, c_d b^4)``: ``alpha - delta r -
    (gamma / beta)^2 > 0`` with ``r = min(gamma / beta, gamma_d)`` at the levels (``c_d``
    ``None``: only ``r = gamma / beta``)."""
    x = a * b * b - c
    if x <= 0:
        return False
    bound = e * c * b * b
    if cd is not None:
        bound = min(bound, e * cd * b ** 4)
    return x * x > bound


def _gyro_levels(value: float, err: float, slack: float, below: bool) -> Fraction | None:
    """A simple rational on the safe side of a float figure by the relative ``slack`` (beyond
    its error): in ``[v (1 - 2s), v (1 - s)]`` below or ``[v (1 + s), v (1 + 2s)]`` above."""
    if not (math.isfinite(value) and math.isfinite(err)) or value < 0:
        return None
    if below:
        v = value - err
        if v <= 0:
            return None
        return _simplest_between(Fraction(v) * (1 - 2 * Fraction(slack)),
                                 Fraction(v) * (1 - Fraction(slack)))
    v = value + err
    if v <= 0:
        return Fraction(0) if value == 0 and err == 0 else None
    return _simplest_between(Fraction(v) * (1 + Fraction(slack)),
                             Fraction(v) * (1 + 2 * Fraction(slack)))


def _certify_gyroscopic(chk: _Checks, inv: Invariants | None, max_refinements: int,
                        method: str) -> ExactCertificate:
    """The exact gyroscopic criteria (module docstring): float-guided levels first, then exact
    bisection of every bracket until the condition holds at the proved levels (certified) or
    fails at the levels proved on the other side (criterion refuted)."""
    shapiro = method == "shapiro"
    names = ((CHECK_KS, CHECK_ALPHA, CHECK_BETA_G, CHECK_GAMMA, CHECK_GAMMA_DG, CHECK_DELTA,
              CHECK_GYRO_SH) if shapiro else
             (CHECK_KS, CHECK_ALPHA, CHECK_GAMMA_DG, CHECK_DELTA, CHECK_GYRO_DW))

    def gd_below(x: Fraction) -> bool:
        return chk.gamma_d_below(x) if x > 0 else chk.ka_zero and x == 0

    def gamma_below(x: Fraction) -> bool:
        return chk.gamma_below(x) if x > 0 else chk.ka_zero and x == 0

    def holds(lv: Mapping[str, Fraction]) -> bool:
        if shapiro:
            return _gyro_sh(lv["a"], lv["b"], lv["c"], lv.get("c_d"), lv["e"])
        return _gyro_dw(lv["a"], lv["c_d"], lv["e"])

    ratio = None
    r = math.nan
    if inv is not None and inv.alpha > 0 and inv.beta > 0:
        rr = min(inv.gamma / inv.beta, inv.gamma_d)
        q = inv.gamma / inv.beta if shapiro else inv.gamma_d
        r = (inv.delta * rr + q * q) / inv.alpha  # < 1 iff the float condition holds
        ratio = _finite_or_none(r)
    # float-guided levels: each figure moved to its safe side by the slack (1 - r)/16
    if ratio is not None and ratio < 1.0:
        slack = min((1.0 - ratio) / 16.0, 0.125)
        lv = {"a": _gyro_levels(inv.alpha, inv.err_alpha, slack, True),
              "c_d": _gyro_levels(inv.gamma_d ** 2, 2 * inv.gamma_d * inv.err_gamma_d
                                  + inv.err_gamma_d ** 2, slack, False),
              "e": _gyro_levels(inv.delta ** 2, 2 * inv.delta * inv.err_delta
                                + inv.err_delta ** 2, slack, False)}
        if shapiro:
            lv["b"] = _gyro_levels(inv.beta, inv.err_beta, slack, True)
            lv["c"] = (Fraction(0) if chk.ka_zero else _gyro_levels(
                inv.gamma ** 2, 2 * inv.gamma * inv.err_gamma + inv.err_gamma ** 2, slack,
                False))
        if chk.ka_zero:
            lv["c_d"] = Fraction(0)
        if all(v is not None for v in lv.values()) and holds(lv):
            proved = [chk.alpha_above(lv["a"]), gd_below(lv["c_d"]), chk.delta_below(lv["e"])]
            if shapiro:
                proved += [chk.beta_above(lv["b"]), gamma_below(lv["c"])]
            if all(proved):
                return ExactCertificate(
                    method, True, True, False, dict(lv), dict.fromkeys(names, True), ratio, 0,
                    f"exact (gyroscopic): the levels {_levels_text(lv)} are proved and satisfy "
                    f"{names[-1]}")
    # exact refinement of every bracket
    ta = _Threshold(chk.alpha_above, Fraction(0), chk.diag_bound(chk.Ks))
    value = (lambda k: getattr(inv, k)) if inv is not None else (lambda k: math.nan)
    if inv is not None:
        ta.seed(inv.alpha, inv.err_alpha)
    tgd = _Above(gd_below, value("gamma_d") ** 2, 2 * value("gamma_d") * value("err_gamma_d"),
                 zero=chk.ka_zero)
    te = _Above(chk.delta_below, value("delta") ** 2, 2 * value("delta") * value("err_delta"))
    above = [tgd, te]
    tb = tg = None
    if shapiro:
        tb = _Threshold(chk.beta_above, Fraction(0), chk.diag_bound(chk.Kd))
        if inv is not None:
            tb.seed(inv.beta, inv.err_beta)
        tg = _Above(gamma_below, value("gamma") ** 2, 2 * value("gamma") * value("err_gamma"),
                    zero=chk.ka_zero)
        above.append(tg)
    for step in range(max_refinements + 1):
        if all(t.hi is not None for t in above):
            lo = {"a": ta.lo, "c_d": tgd.hi, "e": te.hi}
            hi = {"a": ta.hi, "c_d": tgd.lo, "e": te.lo}
            if shapiro:
                lo.update(b=tb.lo, c=tg.hi)
                hi.update(b=tb.hi, c=tg.lo)
            if lo["a"] > 0 and (not shapiro or lo["b"] > 0) and holds(lo):
                return ExactCertificate(
                    method, True, True, False, lo, dict.fromkeys(names, True), ratio, step,
                    f"exact (gyroscopic, after {step} refinement step(s)): the levels "
                    f"{_levels_text(lo)} are proved and satisfy {names[-1]}")
            if not holds(hi):
                return ExactCertificate(
                    method, False, True, True, hi,
                    {**dict.fromkeys(names, False), CHECK_KS: True}, ratio, step,
                    f"criterion fails exactly (gyroscopic): {names[-1]} fails at the levels "
                    f"{_levels_text(hi)}, on the far side of the figures; stability is not "
                    "decided by this criterion")
        if step < max_refinements:
            ta.refine()
            if tb is not None:
                tb.refine()
            for t in above:
                t.refine()
    return ExactCertificate(
        method, False, True, False, {"a": ta.lo},
        {CHECK_KS: True, CHECK_ALPHA: True, names[-1]: False}, ratio, max_refinements,
        f"undecided after {max_refinements} exact refinement steps (gyroscopic): the condition "
        "is too close to its boundary (or exactly on it)")


def _levels_text(lv: Mapping[str, Fraction]) -> str:
    return ", ".join(f"{k} = {v}" for k, v in lv.items())


def _not_applicable(method: str) -> ExactCertificate:
    return ExactCertificate(method, False, False, False, {}, {CHECK_KS: False}, None, 0,
                            "Ks is not positive definite (exact LDL^T): criterion not applicable")


def certify_exact(system: System | ExactSystem, method: str = "best", *,
                  max_refinements: int = DEFAULT_MAX_REFINEMENTS,
                  float_invariants: Invariants | None = None) -> ExactCertificate:
    """Certify asymptotic stability with exact rational checks.

    Floats (:func:`asymdesign.criteria.invariants` of the rounded system) only *choose* rational
    levels; the verdict is the conjunction of exact ``L D L^T`` positive-definiteness checks:

    ``"shapiro"``: ``Ks - a M > 0``, ``Kd - b M > 0``, ``[[M, Ka], [Ka^T, c M]] > 0`` with
    ``c = b^2 a``. Then ``a < alpha``, ``b < beta`` and (Schur complement
    ``c M - Ka^T M^{-1} Ka > 0``) ``gamma^2 < b^2 a``, so ``gamma < b sqrt(a) < beta sqrt(alpha)``.

    ``"damping_weighted"``: ``Ks - a M > 0`` and ``[[Kd, Ka], [Ka^T, a Kd]] > 0``, i.e.
    ``Ka^T Kd^{-1} Ka < a Kd``: ``gamma_d^2 < a < alpha``.

    ``"best"``: damping-weighted first (it certifies whatever Theorem 1 does); Theorem 1 is tried
    only when the former is undecided.

    A gyroscopic damping (``Kd`` not exactly symmetric) is certified by the exact gyroscopic
    forms of the module docstring: levels ``a``, ``b``, ``c``, ``c_d``, ``e`` proved by the same
    definiteness tests (``D`` for ``Kd``, ``G`` for ``Ka`` in the ``delta`` test) and the
    conditions ``gamma_d (gamma_d + delta) < alpha`` resp. ``alpha - delta min(gamma / beta,
    gamma_d) > (gamma / beta)^2`` checked in exact rationals.

    Parameters
    ----------
    system : System or ExactSystem
        A float ``System`` is converted exactly (binary values).
    method : {"best", "shapiro", "damping_weighted"}
    max_refinements : int
        Budget of exact bisection steps when the float-guided levels fail (near the boundary
        ``ratio = 1``, where floats cannot separate). Each step shrinks the brackets of ``alpha``
        (and ``beta``) to at most 3/5.
    float_invariants : Invariants, optional
        Precomputed float invariants (e.g. from a sweep, or scaled from a known direction) to use
        instead of ``invariants(system)``. They only choose levels: wrong values can cost
        refinement steps or an undecided verdict, never soundness.

    Returns
    -------
    ExactCertificate

    Notes
    -----
    Level choice. With the float ratio ``r < 1`` the ratio is split into equal shares of the
    proof's factors: damping-weighted ``r = sqrt(a/alpha) * (gamma_d/sqrt(a))`` gives
    ``a = alpha r`` (the geometric midpoint of ``(gamma_d^2, alpha)``); Theorem 1
    ``r = (b/beta) sqrt(a/alpha) (gamma/(b sqrt a))`` gives ``b = beta r^{1/3}``,
    ``a = alpha r^{2/3}``. Each level is rounded *down* to the simplest rational (smallest
    denominator) in ``[x (1 - (1 - r)/8), x]``, which leaves most of the relative slack ``1 - r``
    to every check. If those checks fail (float error, or ``r`` within rounding of 1) the exact
    refinement brackets ``alpha`` (and ``beta``) by exact checks — starting from
    ``0 < alpha <= min_i Ks_ii/M_ii`` and the float estimates — and bisects at simple rationals
    until the block check holds at the lower ends (certified) or fails at the upper ends (the
    criterion is exactly refuted). Failing to certify is never a claim of instability.
    """
    if method not in (*_EXACT_METHODS, "best"):
        raise ValueError(
            f"unknown method {method!r}; choose one of shapiro, damping_weighted, best")
    if max_refinements < 0:
        raise ValueError(f"max_refinements must be >= 0 (got {max_refinements})")
    ex = as_exact_system(system)
    chk = _Checks(ex)
    if not chk.ks():
        return _not_applicable("damping_weighted" if method == "best" else method)
    # cached on the (immutable) exact system
    inv = float_invariants if float_invariants is not None else ex.float_invariants
    if chk.gyroscopic:
        if method != "best":
            return _certify_gyroscopic(chk, inv, max_refinements, method)
        dw = _certify_gyroscopic(chk, inv, max_refinements, "damping_weighted")
        if dw.certified or dw.criterion_refuted:
            return dw  # gamma_d <= gamma / beta: refuted damping-weighted refutes Theorem 1
        sh = _certify_gyroscopic(chk, inv, max_refinements, "shapiro")
        return sh if sh.certified else dw
    if method == "shapiro":
        return _certify_shapiro(chk, inv, max_refinements)
    dw = _certify_damping(chk, inv, max_refinements)
    if method == "damping_weighted" or dw.certified or dw.criterion_refuted:
        return dw  # refuted damping-weighted => Theorem 1 refuted too (gamma_d <= gamma/beta)
    sh = _certify_shapiro(chk, inv, max_refinements)
    return sh if sh.certified else dw
