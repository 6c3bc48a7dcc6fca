"""Adversarial review of the proofs over parameter sets (asymdesign.proofs.sets).

Regression tests for the problems found and a small derandomized property battery: every
proved piece is checked against dense floating-point sampling and against the exact rational
characteristic polynomial at its ends (sympy + mpmath, independent of the library)."""

from __future__ import annotations

import itertools
from fractions import Fraction

import mpmath as mp
import numpy as np
import pytest
import scipy.linalg as la
import sympy as sp

from asymdesign.design import AffineFamily
from asymdesign.errors import ModelError
from asymdesign.proofs import affine_data, certify_box, certify_interval
from asymdesign.proofs.sets import AffineData, affine_parts_with_error, prove_piece
from asymdesign.symbolic.parametric import ParametricSystem

t = sp.Symbol("t")
_lam = sp.Symbol("lam")


def _float_abscissa(M, Kd, Kp):
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kp, -Kd]])
    B = la.block_diag(np.eye(n), M)
    return float(la.eigvals(A, B).real.max())


def _exact_abscissa(M, Kd, Kp):
    """Spectral abscissa of det(lam^2 M + lam Kd + Kp), entries exact rationals (Fraction)."""
    def Q(A):
        return sp.Matrix([[sp.Rational(x.numerator, x.denominator) for x in row] for row in A])

    poly = sp.Poly((_lam**2 * Q(M) + _lam * Q(Kd) + Q(Kp)).det(), _lam)
    with mp.workdps(60):
        cs = [mp.mpf(int(c.p)) / int(c.q) for c in map(sp.Rational, poly.all_coeffs())]
        return max(mp.re(r) for r in mp.polyroots(cs, maxsteps=500, extraprec=800))


def _exact_point(X0, Xs, v):
    n = X0.shape[0]
    return [[Fraction(float(X0[i, j])) + sum(Fraction(float(vi)) * Fraction(float(X[i, j]))
                                             for vi, X in zip(v, Xs, strict=True))
             for j in range(n)] for i in range(n)]


# ---------------------------------------------------------------------------------------------
# finding: a ParametricSystem's coefficients were rounded to floats and the rounded family was
# proved (not charged, not reported)
# ---------------------------------------------------------------------------------------------
def test_rational_coefficients_are_bounded():
    psys = ParametricSystem(sp.eye(1), sp.eye(1), sp.Matrix([[1 - t / 3]]), [t])
    d = affine_data(psys)
    assert d.err_K is not None and d.err_K[0][0, 0] > 0
    # the bound really bounds |fl(1/3) - 1/3|
    assert Fraction(d.err_K[0][0, 0]) >= abs(Fraction(float(d.K[0][0, 0])) + Fraction(1, 3))
    assert d.err_K0[0, 0] == 0.0 and d.err_Kd is None


def test_dyadic_coefficients_are_exact():
    psys = ParametricSystem(sp.eye(2), sp.eye(2) * sp.Rational(3, 4),
                            sp.Matrix([[2 + t / 4, 1], [0, 2]]), [t])
    d = affine_data(psys)
    assert d.err_K0 is None and d.err_K is None and d.err_Kd is None


def test_underflowing_and_irrational_coefficients_are_bounded():
    X0, X, E0, E = affine_parts_with_error(
        sp.Matrix([[sp.Rational(1, 10**400) + sp.sqrt(2) * t]]), [t], "Kp")
    assert X0[0, 0] == 0.0 and E0[0, 0] > 0.0  # 10^-400 rounds to 0: charged
    assert E[0][0, 0] >= abs(float(sp.N(sp.sqrt(2) - sp.Rational(X[0][0, 0]), 30)))


def test_input_rounding_is_charged_at_the_vertices():
    """The charge reaches prove_lyapunov: a large input error defeats a proof that succeeds
    without it (also at the vertex x = 0, where the formation bound alone is None)."""
    M, Kd, K0, K1 = np.eye(1), np.eye(1), np.eye(1), np.eye(1)
    plain = AffineData(M, Kd, (np.zeros((1, 1)),), K0, (K1,), ("t",))
    assert prove_piece(plain, [0.0], [0.0])[0]
    assert prove_piece(plain, [0.0], [1.0])[0]
    big = AffineData(M, Kd, (np.zeros((1, 1)),), K0, (K1,), ("t",),
                     err_K0=np.full((1, 1), 2.0), err_K=(np.zeros((1, 1)),))
    assert not prove_piece(big, [0.0], [0.0])[0]
    slope = AffineData(M, Kd, (np.zeros((1, 1)),), K0, (K1,), ("t",),
                       err_K0=np.zeros((1, 1)), err_K=(np.full((1, 1), 2.0),))
    assert prove_piece(slope, [0.0], [0.0])[0]
    assert not prove_piece(slope, [0.0], [1.0])[0]


def test_inexact_mass_is_refused():
    psys = ParametricSystem(sp.eye(1) / 3, sp.eye(1), sp.Matrix([[1 + t]]), [t])
    with pytest.raises(ModelError, match="M"):
        affine_data(psys)


def test_complex_coefficient_is_a_model_error():
    psys = ParametricSystem(sp.eye(1), sp.eye(1), sp.Matrix([[1 + sp.I * t]]), [t])
    with pytest.raises(ModelError, match="non-real"):
        certify_interval(psys, 0.0, 1.0)


def test_rational_family_still_proved_inside():
    psys = ParametricSystem(sp.eye(1), sp.eye(1), sp.Matrix([[1 - t / 3]]), [t])
    p = certify_interval(psys, 0.0, 4.0)
    assert p.proved_upto is not None and 2.99 < p.proved_upto < 3.0


# ---------------------------------------------------------------------------------------------
# finding: the default min_width overflowed (hi - lo > float max) or underflowed to 0
# ---------------------------------------------------------------------------------------------
def test_default_min_width_extreme_ranges():
    fam = AffineFamily(np.eye(1), np.eye(1), np.eye(1), [np.eye(1)])
    p = certify_interval(fam, -1e308, 1e308, max_pieces=50)
    assert p.proved_upto is None  # the start -1e308 is unstable
    q = certify_interval(fam, 0.0, 1e-320)
    assert q.complete and q.min_width > 0
    b = certify_box(AffineFamily(np.eye(1), np.eye(1), np.eye(1), [np.eye(1), np.eye(1)]),
                    [(-1e308, 1e308), (0.0, 1.0)], max_pieces=20)
    assert not b.whole


# ---------------------------------------------------------------------------------------------
# property battery
# ---------------------------------------------------------------------------------------------
def _random_family(rng, n, varying):
    A = rng.standard_normal((n, n))
    M = A @ A.T + 0.5 * np.eye(n)
    B = rng.standard_normal((n, n))
    Kd = 0.3 * B @ B.T + 0.05 * np.eye(n)
    K0 = 2 * np.eye(n) + 0.3 * rng.standard_normal((n, n))
    K1 = rng.standard_normal((n, n))
    D1 = 0.2 * rng.standard_normal((n, n))
    D1 = D1 + D1.T if varying else np.zeros((n, n))
    return M, Kd, K0, K1, D1


def _check_interval_bookkeeping(p):
    pieces = list(p.pieces)
    assert pieces == sorted(pieces)
    for a, b in pieces:
        assert p.lo <= a <= b <= p.hi
    for (_, b1), (a2, _) in itertools.pairwise(pieces):
        assert b1 <= a2  # no overlap
    if p.proved_upto is not None:
        run = p.lo
        for a, b in pieces:
            if a == run:
                run = b
        assert run == p.proved_upto
    assert 0.0 <= p.fraction <= 1.0


@pytest.mark.parametrize("seed", range(6))
def test_interval_battery(seed):
    rng = np.random.default_rng(1000 + seed)
    n = 1 + seed % 3
    M, Kd, K0, K1, D1 = _random_family(rng, n, varying=seed % 2 == 1)
    fam = AffineFamily(M, Kd, K0, [K1], D=[D1])
    if _float_abscissa(M, Kd, K0) >= -1e-6:
        pytest.skip("start not stable")
    p = certify_interval(fam, 0.0, 4.0, min_width=4.0 * 2.0**-30, time_budget=8.0)
    _check_interval_bookkeeping(p)
    assert p.proved_upto is not None
    # dense floating-point sampling of every proved piece
    for a, b in p.pieces:
        for s in np.linspace(a, b, 7):
            assert _float_abscissa(M, Kd + s * D1, K0 + s * K1) < 0.0
    # the exact rational system at the proved end and at the ends of the last pieces
    ends = sorted({b for _, b in p.pieces[-3:]} | {p.proved_upto})
    for s in ends:
        a_exact = _exact_abscissa(_exact_point(M, [], []), _exact_point(Kd, [D1], [s]),
                                  _exact_point(K0, [K1], [s]))
        assert a_exact < 0, (s, a_exact)


@pytest.mark.parametrize("seed", range(3))
def test_box_battery(seed):
    rng = np.random.default_rng(2000 + seed)
    n = 2
    M, Kd, K0, K1, D1 = _random_family(rng, n, varying=True)
    K2 = 0.5 * rng.standard_normal((n, n))
    fam = AffineFamily(M, Kd, K0, [K1, K2], D=[D1, np.zeros((n, n))])
    box = [(0.0, 2.0), (-1.0, 1.0)]
    b = certify_box(fam, box, max_pieces=150, time_budget=6.0)
    vol = 0.0
    for group in (b.pieces, b.failed, b.unexplored):
        for piece in group:
            vol += np.prod([(hi - lo) / (B - A)
                            for (lo, hi), (A, B) in zip(piece, box, strict=True)])
    assert vol == pytest.approx(1.0, rel=1e-12)  # the pieces tile the box
    if b.stopped:
        assert not b.whole
    for piece in b.pieces:
        for _x in [(lo, hi) for lo, hi in piece]:
            assert box[0][0] <= piece[0][0] <= piece[0][1] <= box[0][1]
        corners = [np.array(c) for c in np.array(np.meshgrid(*piece)).reshape(2, -1).T]
        corners.append(np.array([np.mean(s) for s in piece]))
        for v in corners:
            Kdv, Kpv = Kd + v[0] * D1, K0 + v[0] * K1 + v[1] * K2
            assert _float_abscissa(M, Kdv, Kpv) < 0.0


def test_indefinite_damping_inside_a_proved_piece_is_really_stable():
    """Kd(x) may become indefinite inside a proved piece; the claim (asymptotic stability of
    the equation) must still hold there: checked exactly."""
    M, Kd, D1 = np.eye(2), np.diag([1.0, 1.0]), np.diag([-1.0, 0.0])
    K0, K1 = np.array([[2.0, 0.5], [0.5, 2.0]]), np.zeros((2, 2))
    fam = AffineFamily(M, Kd, K0, [K1], D=[D1])
    p = certify_interval(fam, 0.0, 3.0)
    assert p.proved_upto is not None and p.proved_upto > 1.0  # Kd(1.0 + ...) is indefinite
    for s in [*np.linspace(1.0, p.proved_upto, 7), *(b for _, b in p.pieces[-3:])]:
        a = _exact_abscissa(_exact_point(M, [], []), _exact_point(Kd, [D1], [s]),
                            _exact_point(K0, [K1], [s]))
        assert a < 0
