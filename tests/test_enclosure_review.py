"""Adversarial review of asymdesign.proofs.enclosures: regressions and a derandomized battery
against an independent oracle (exact rational det(lam^2 M + lam Kd + Kp) with sympy, roots by
mpmath at 60+ digits; note: mpmath.eig on the unscaled companion is NOT a reliable oracle at
2^+-300 scales)."""

from __future__ import annotations

from fractions import Fraction

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

pytest.importorskip("flint")
import flint

from asymdesign import System
from asymdesign.proofs import enclosure
from asymdesign.proofs.enclosures import arb_lower, arb_upper

_lam = sp.Symbol("lam")


def _exact_abscissa(M, Kd, Kp):
    def Q(A):
        return sp.Matrix([[sp.Rational(Fraction(float(x))) for x in row]
                          for row in np.atleast_2d(A)])

    poly = sp.Poly((_lam**2 * Q(M) + _lam * Q(Kd) + Q(Kp)).det(), _lam)
    with mp.workdps(60):
        cs = [mp.mpf(int(c.p)) / int(c.q) for c in map(sp.Rational, poly.all_coeffs())]
        return max(mp.re(r) for r in mp.polyroots(cs, maxsteps=800, extraprec=3000))


# finding: _balance_exponents computed log2(r / c), which overflows for a subnormal column sum
@pytest.mark.parametrize("kp", [5e-324, 1e-310, 2.0**-1060])
def test_subnormal_stiffness_does_not_crash(kp):
    e = enclosure(System([[1.0]], [[1.0]], [[kp]]))
    assert e.stable is not False  # the true abscissa is about -kp < 0
    assert e.abscissa_lo <= -kp * (1 - 1e-9)


def test_outward_rounding_of_arb_points():
    rng = np.random.default_rng(5)
    two = flint.arb(2)
    for _ in range(400):
        man = int(rng.integers(1, 2**62)) * int(rng.choice([-1, 1]))
        exp = int(rng.choice([rng.integers(-1200, 1100), rng.integers(-1090, -1060),
                              rng.integers(1015, 1030)]))
        with flint.ctx.workprec(200):
            x = flint.arb(man) * two**exp  # exact
        q = Fraction(man) * Fraction(2) ** exp
        lo, hi = arb_lower(x), arb_upper(x)
        assert lo <= hi
        assert (lo == -np.inf or Fraction(lo) <= q) and (hi == np.inf or Fraction(hi) >= q)


_SCALES = [1.0, 2.0**-200, 2.0**150]


@pytest.mark.parametrize("seed", range(12))
def test_verdicts_against_exact_polynomial(seed):
    rng = np.random.default_rng(300 + seed)
    n = 1 + seed % 2
    A = rng.standard_normal((n, n))
    M = A @ A.T + 0.1 * np.eye(n)
    B = rng.standard_normal((n, n))
    Kd = B @ B.T * [1e-8, 1e-3, 1.0][seed % 3]
    Kp = rng.standard_normal((n, n)) + [0, 2, 5][seed % 3] * np.eye(n)
    sc = _SCALES[seed % 3]
    Kd, Kp = Kd * sc, Kp * sc * sc  # eigenvalues times sc, exactly
    try:
        s = System(M, Kd, Kp)
    except Exception:
        pytest.skip("not a valid System")
    e = enclosure(s, time_budget=3.0)
    a = _exact_abscissa(M, Kd / sc, Kp / (sc * sc)) * mp.mpf(sc)  # exact power-of-two scaling
    slack = abs(a) * mp.mpf(10) ** -40
    assert e.abscissa_lo - slack <= a <= e.abscissa_hi + slack
    if e.stable is True:
        assert a < 0
    if e.stable is False:
        assert a > 0


def test_defective_cluster_on_both_sides_of_the_axis_is_not_refuted():
    """A nearly defective pair straddling Re = 0 by 1e-30: neither a false 'stable' nor a
    false 'unstable'."""
    # M = I, Kd = 0, Kp = [[1, c], [-c, 1]]: lam^2 = -1 -+ i c, one root in Re > 0 (flutter)
    c = 1e-30
    e = enclosure(System(np.eye(2), np.zeros((2, 2)), np.array([[1.0, c], [-c, 1.0]])))
    assert e.stable is not True
    if e.stable is False:
        assert e.abscissa_lo > 0 and e.abscissa_lo <= 1e-30
