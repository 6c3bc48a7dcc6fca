"""Rigorous eigenvalue enclosures (docs/theory.md, "Eigenvalue enclosures").

Known spectra (1-DOF closed forms, the 2-DOF flutter system ``lambda^2 + d lambda + k +- i nu``),
agreement with the float spectral abscissa on random systems, near-boundary systems whose side
of the boundary is decided exactly in rational arithmetic, multiple and defective eigenvalues,
the outward rounding of Arb bounds to floats, the size limit and bad input.
"""

from __future__ import annotations

import math
import sys
from fractions import Fraction

import flint
import mpmath
import numpy as np
import pytest
import scipy.sparse as sp

import asymdesign as ad
from asymdesign.errors import ModelError
from asymdesign.proofs import ENCLOSURE_MAX_N, POLYNOMIAL_MAX_N, Enclosure, enclosure
from asymdesign.proofs.enclosures import arb_lower, arb_upper

mpmath.mp.dps = 50


def system(M, Kd, Kp) -> ad.System:
    return ad.System(np.atleast_2d(M), np.atleast_2d(Kd), np.atleast_2d(Kp))


def contains(enc: Enclosure, z, slack: float = 1e-30) -> bool:
    """Some disc of ``enc`` contains the (mpmath) point ``z``."""
    return any(abs(mpmath.mpc(complex(c)) - z) <= float(r) + slack
               for c, r in zip(enc.midpoints, enc.radii, strict=True))


def quadratic_roots(m: float, d: float, k: float) -> list:
    """Roots of ``m x^2 + d x + k`` for the exact floats, to 50 digits."""
    m, d, k = mpmath.mpf(m), mpmath.mpf(d), mpmath.mpf(k)
    s = mpmath.sqrt(mpmath.mpc(d * d - 4 * m * k))
    return [(-d + s) / (2 * m), (-d - s) / (2 * m)]


# ---------------------------------------------------------------------------------------------
# outward rounding
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("make", [
    lambda: flint.arb(1) / 3,
    lambda: -flint.arb(1) / 3,
    lambda: flint.arb.pi(),
    lambda: flint.arb(0.1),
    lambda: flint.arb(-2.5),
    lambda: flint.arb(0),
    lambda: flint.arb(1, 1e-20),
    lambda: flint.arb(-7, 3),
    lambda: flint.arb(2) ** 2000,
    lambda: -(flint.arb(2) ** 2000),
    lambda: flint.arb(2) ** -2000,
    lambda: -(flint.arb(2) ** -2000),
    lambda: flint.arb(2) ** -1074 / 3,
    lambda: flint.arb(2) ** 1024 - flint.arb(2) ** 970,  # just above the largest float
])
def test_float_bounds_contain_the_ball(make):
    with flint.ctx.workprec(200):
        x = make()
        lo, hi = arb_lower(x), arb_upper(x)
        assert lo <= hi
        assert flint.arb(lo) <= x if math.isfinite(lo) else lo == -math.inf
        assert x <= flint.arb(hi) if math.isfinite(hi) else hi == math.inf
        # and tight: one float step inward is no longer a bound (within the float range)
        if math.isfinite(lo) and abs(lo) < 1e308:
            assert flint.arb(math.nextafter(lo, math.inf)) > x.lower()
        if math.isfinite(hi) and abs(hi) < 1e308:
            assert flint.arb(math.nextafter(hi, -math.inf)) < x.upper()


def test_exact_floats_stay_exact():
    for v in (0.1, -3.75, 1e300, 5e-324, -1e-310):
        assert arb_lower(flint.arb(v)) == v == arb_upper(flint.arb(v))


def test_unbounded_balls_give_infinite_bounds():
    x = flint.arb(0, math.inf)
    assert arb_lower(x) == -math.inf and arb_upper(x) == math.inf
    assert arb_lower(flint.arb("nan")) == -math.inf and arb_upper(flint.arb("nan")) == math.inf


# ---------------------------------------------------------------------------------------------
# known spectra
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("m", "d", "k"), [
    (1.0, 0.5, 2.0),     # underdamped
    (1.0, 3.0, 1.0),     # overdamped
    (1.0, 2.0, 1.0),     # critically damped: a defective double root -1
    (1.0, 1.0, -2.0),    # a positive real root
    (0.1, 0.3, 7.0),     # m not a power of two: the solve rounds
    (3.0, 1e-3, 1e4),    # lightly damped, fast
    (1e-6, 2e3, 1e-3),   # widely separated roots
    (1.0, 0.7, 0.0),     # a root exactly 0: undecided
])
def test_one_dof_closed_form(m, d, k):
    enc = enclosure(system(m, d, k))
    roots = quadratic_roots(m, d, k)
    assert all(contains(enc, r) for r in roots)
    exact = max(mpmath.re(r) for r in roots)
    assert enc.abscissa_lo <= exact <= enc.abscissa_hi
    if k > 0:
        assert enc.stable is True
    elif k < 0:
        assert enc.stable is False
    else:
        assert enc.stable is None
        assert enc.abscissa_lo <= 0.0 <= enc.abscissa_hi


@pytest.mark.parametrize(("m", "d", "k"), [
    (1e-150, 1.0, 1e150),   # eigenvalues near 1e150: the companion is scaled by 2^-s exactly
    (1.0, 1e-30, 1e-60),    # eigenvalues near 1e-30
    (1e-300, 1.0, 1e300),   # M^{-1} Kp overflows floats: no balancing, still proved
    (1.0, 1e-200, 1.0),     # Re = -5e-201 beside Im = +-1: needs many more bits
])
def test_extreme_scales(m, d, k):
    enc = enclosure(system(m, d, k))
    assert enc.stable is True
    roots = quadratic_roots(m, d, k)
    exact = max(mpmath.re(r) for r in roots)
    assert enc.abscissa_lo <= exact <= enc.abscissa_hi
    assert all(contains(enc, r, slack=0.0) for r in roots)


def test_flutter_closed_form():
    """M = I, Kd = d I, Kp = [[k, nu], [-nu, k]]: lambda^2 + d lambda + k +- i nu = 0."""
    for d, k, nu in [(0.4, 2.0, 0.3), (0.4, 2.0, 1.0), (2.0, 0.5, 3.0)]:
        enc = enclosure(system(np.eye(2), d * np.eye(2), [[k, nu], [-nu, k]]))
        roots = []
        for c in (mpmath.mpc(k, nu), mpmath.mpc(k, -nu)):
            s = mpmath.sqrt(mpmath.mpf(d) ** 2 - 4 * c)
            roots += [(-d + s) / 2, (-d - s) / 2]
        assert all(contains(enc, r) for r in roots)
        exact = max(mpmath.re(r) for r in roots)
        assert enc.abscissa_lo <= exact <= enc.abscissa_hi
        assert enc.stable is (nu * nu < d * d * k)


# ---------------------------------------------------------------------------------------------
# agreement with the float reference
# ---------------------------------------------------------------------------------------------
def random_system(rng: np.random.Generator, n: int) -> ad.System:
    R = rng.standard_normal((n, n))
    M = R @ R.T + np.eye(n)
    R = rng.standard_normal((n, n))
    Kd = R @ R.T + 0.2 * np.eye(n)
    Ks = rng.standard_normal((n, n))
    Ks = Ks @ Ks.T * rng.uniform(0.1, 2.0)
    S = rng.standard_normal((n, n))
    Kp = Ks + (S - S.T) * rng.uniform(0.0, 3.0) + rng.standard_normal((n, n)) * 0.3
    return ad.System(M, Kd, Kp)


def test_agrees_with_the_float_abscissa_on_random_systems():
    rng = np.random.default_rng(20260101)
    verdicts = {True: 0, False: 0, None: 0}
    for n in range(1, 9):
        for _ in range(30):
            s = random_system(rng, n)
            enc = enclosure(s)
            sa = ad.spectral_abscissa(s)
            scale = max(1.0, float(np.max(np.abs(np.linalg.eigvals(s.to_state_space())))))
            tol = 1e-9 * scale
            assert enc.abscissa_lo - tol <= sa <= enc.abscissa_hi + tol, (n, sa, enc)
            if enc.stable is not None and abs(sa) > 1e-6 * scale:
                assert enc.stable is (sa < 0), (n, sa, enc)
            assert enc.midpoints.shape == enc.radii.shape == (2 * n,)
            if n <= 4:  # every float eigenvalue lies in (or within rounding of) a disc
                for lam in ad.eigenvalues(s):
                    assert contains(enc, mpmath.mpc(complex(lam)), slack=tol)
            verdicts[enc.stable] += 1
    assert sum(verdicts.values()) == 240
    assert verdicts[True] >= 30 and verdicts[False] >= 30
    assert verdicts[None] <= 2


# ---------------------------------------------------------------------------------------------
# near the boundary: never the wrong side
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("d", "k"), [(1.0, 2.0), (0.1, 0.5), (3.0, 100.0), (0.01, 1e-4)])
@pytest.mark.parametrize("delta", [-1e-12, 1e-12, -1e-14, 1e-14])
def test_flutter_near_the_boundary(d, k, delta):
    """``nu = d sqrt(k) (1 + delta)``; the exact floats are stable iff ``nu^2 < d^2 k``
    (decided in rational arithmetic), with an abscissa of relative size ``delta``."""
    nu = d * math.sqrt(k) * (1.0 + delta)
    truth_stable = Fraction(nu) ** 2 < Fraction(d) ** 2 * Fraction(k)
    enc = enclosure(system(np.eye(2), d * np.eye(2), [[k, nu], [-nu, k]]))
    if enc.stable is not None:
        assert enc.stable is truth_stable, enc
    assert (enc.abscissa_hi >= 0.0) if not truth_stable else (enc.abscissa_lo < 0.0)
    if abs(delta) >= 1e-12:
        assert enc.stable is not None, enc  # 106 bits resolve a relative 1e-12


def mp_abscissa(s: ad.System):
    """Spectral abscissa of the exact floats of ``s``, by mpmath at 50 digits (a reference)."""
    n = s.n
    M, Kd, Kp = (mpmath.matrix(np.asarray(X).tolist())
                 for X in (s.entered("M"), s.entered("Kd"), s.Kp))
    Minv = mpmath.inverse(M)  # 50 digits: a reference, not a proof
    X = Minv * Kp, Minv * Kd
    F = mpmath.zeros(2 * n, 2 * n)
    for i in range(n):
        F[i, n + i] = 1
        for j in range(n):
            F[n + i, j], F[n + i, n + j] = -X[0][i, j], -X[1][i, j]
    return max(mpmath.re(v) for v in mpmath.eig(F, left=False, right=False))


@pytest.mark.parametrize(("seed", "n"), [(1, 3), (2, 3), (3, 4), (4, 5)])
def test_circulatory_scale_at_a_bisected_crossing(seed, n):
    """``Kp = Ks + c S``: ``c`` bisected (in floats) to the stability boundary, then moved by
    ``+-1e-12`` relative; the side is judged by a 50-digit reference, and the enclosure must
    never claim the other side."""
    rng = np.random.default_rng(seed)
    R = rng.standard_normal((n, n))
    M, Kd = R @ R.T + np.eye(n), np.eye(n) + 0.1 * np.diag(rng.uniform(size=n))
    Ks = rng.standard_normal((n, n))
    Ks = Ks @ Ks.T + np.eye(n)
    S = rng.standard_normal((n, n))
    S = S - S.T

    def make(c):
        return ad.System(M, Kd, Ks + c * S)

    lo, hi = 0.0, 1.0
    while ad.spectral_abscissa(make(hi)) < 0:
        hi *= 2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ad.spectral_abscissa(make(mid)) < 0 else (lo, mid)
    for c in (lo * (1 - 1e-12), hi * (1 + 1e-12)):
        sys_c = make(c)
        ref = mp_abscissa(sys_c)
        enc = enclosure(sys_c)
        assert enc.abscissa_lo <= ref <= enc.abscissa_hi, (c, ref, enc)
        assert abs(ref) > 1e-20  # the reference is far from ambiguous
        if enc.stable is not None:
            assert enc.stable is (ref < 0), (c, ref, enc)
        assert enc.stable is not None, enc


def test_eigenvalue_exactly_on_the_axis_is_undecided():
    # d = 1, k = 4, nu = 2: nu^2 = d^2 k exactly, lambda = -2i is an eigenvalue
    enc = enclosure(system(np.eye(2), np.eye(2), [[4.0, 2.0], [-2.0, 4.0]]), max_prec=212)
    assert enc.stable is None
    assert enc.abscissa_lo <= 0.0 <= enc.abscissa_hi
    assert enc.abscissa_hi - enc.abscissa_lo < 1e-30
    assert contains(enc, mpmath.mpc(0, -2))
    assert "undecided" in enc.reason and "212 bits" in enc.reason


# ---------------------------------------------------------------------------------------------
# multiple eigenvalues
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 3, 6])
def test_defective_double_root(n):
    """M = I, Kd = 2I, Kp = I: every eigenvalue is -1, with n Jordan blocks of size 2."""
    enc = enclosure(system(np.eye(n), 2 * np.eye(n), np.eye(n)))
    assert enc.stable in (True, None)
    assert enc.stable is True  # the exact polynomial fallback decides it
    assert enc.method == "polynomial"
    assert enc.abscissa_lo <= -1.0 <= enc.abscissa_hi
    assert contains(enc, mpmath.mpf(-1))


def test_semisimple_multiple_roots():
    """M = I, Kd = 3I, Kp = 2I: -1 and -2, each n times, with full eigenspaces."""
    enc = enclosure(system(np.eye(3), 3 * np.eye(3), 2 * np.eye(3)))
    assert enc.stable is True
    assert enc.abscissa_lo <= -1.0 <= enc.abscissa_hi
    assert contains(enc, mpmath.mpf(-1)) and contains(enc, mpmath.mpf(-2))


def test_defective_root_above_the_polynomial_limit_does_not_crash():
    n = POLYNOMIAL_MAX_N + 1
    enc = enclosure(system(np.eye(n), 2 * np.eye(n), np.eye(n)), max_prec=106)
    assert enc.stable in (True, None)
    if enc.stable is None:
        assert enc.method == "none" and enc.midpoints.size == 0


def test_unstable_repeated_root():
    """M = I, Kd = 2I, Kp = -3I (n = 2): lambda^2 + 2 lambda - 3 = (lambda - 1)(lambda + 3), the
    roots 1 and -3 each twice; the repeated root 1 must still prove instability."""
    enc = enclosure(system(np.eye(2), 2 * np.eye(2), -3 * np.eye(2)))
    assert enc.stable is False
    assert enc.abscissa_lo <= 1.0 <= enc.abscissa_hi


# ---------------------------------------------------------------------------------------------
# the result object, the precision, the limits, bad input
# ---------------------------------------------------------------------------------------------
def test_result_fields_and_to_dict():
    s = system([[2.0, 0.3], [0.3, 1.0]], [[1.0, 0.1], [0.1, 0.5]], [[3.0, 1.0], [-0.5, 2.0]])
    enc = enclosure(s)
    d = enc.to_dict()
    assert set(d) == {"abscissa_lo", "abscissa_hi", "stable", "n", "prec", "reason",
                      "method", "eigenvalues", "clusters", "max_radius"}
    assert d["n"] == 2 and d["eigenvalues"] == 4 and d["prec"] == 53
    assert d["method"] == "isolated" and d["clusters"] == 4
    assert isinstance(d["abscissa_lo"], float) and isinstance(d["abscissa_hi"], float)
    assert enc.midpoints.dtype == complex and enc.radii.dtype == float
    assert np.all(np.diff(enc.midpoints.real) <= 0)
    assert enc.decided and enc.stable is True
    with pytest.raises(AttributeError):
        enc.stable = False  # frozen
    with pytest.raises(ValueError):
        enc.radii[0] = 0.0  # read-only


def test_global_precision_is_restored():
    old = flint.ctx.prec
    try:
        flint.ctx.prec = 77
        enclosure(system(np.eye(2), np.eye(2), [[4.0, 2.0], [-2.0, 4.0]]), max_prec=424)
        assert flint.ctx.prec == 77
        enclosure(system(1.0, 0.5, 2.0), prec=300)
        assert flint.ctx.prec == 77
    finally:
        flint.ctx.prec = old


def test_starting_precision_and_time_budget():
    s = system(np.eye(2), np.eye(2), [[4.0, 2.0], [-2.0, 4.0]])
    enc = enclosure(s, time_budget=0.0)  # one attempt only
    assert enc.stable is None and enc.prec == 53
    assert "time budget" in enc.reason
    assert enclosure(system(1.0, 0.5, 2.0), prec=128).prec == 128
    with pytest.raises(ValueError, match="prec"):
        enclosure(s, prec=1)


def test_size_limit():
    n = ENCLOSURE_MAX_N + 1
    big = ad.System(sp.identity(n, format="csr"), sp.identity(n, format="csr"),
                    sp.identity(n, format="csr"))
    with pytest.raises(ModelError, match=rf"n = {n}.*ENCLOSURE_MAX_N = {ENCLOSURE_MAX_N}"):
        enclosure(big)
    small = system(np.eye(3), np.eye(3), np.eye(3) * 2)
    with pytest.raises(ModelError, match="n = 3"):
        enclosure(small, max_n=2)
    assert enclosure(small, max_n=3).stable is True


def test_sparse_system_is_densified():
    Kp = sp.csr_matrix(np.array([[2.0, 0.5, 0.0], [-0.5, 2.0, 0.1], [0.0, 0.0, 1.0]]))
    s = ad.System(sp.identity(3, format="csr"), 0.5 * sp.identity(3, format="csr"), Kp)
    dense = enclosure(s.dense())
    enc = enclosure(s)
    assert (enc.abscissa_lo, enc.abscissa_hi, enc.stable) == (
        dense.abscissa_lo, dense.abscissa_hi, dense.stable)


def test_missing_flint_gives_an_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "flint", None)
    with pytest.raises(ImportError, match="pip install python-flint"):
        enclosure(system(1.0, 1.0, 1.0))
