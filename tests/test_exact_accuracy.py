"""Accuracy and robustness of the exact reference (issue 11 "Also found", issue 19 item 1).

The truth is computed independently of the library: the characteristic polynomial
``det(lambda^2 M + lambda Kd + Kp)`` (degree ``2n``) with exact rational coefficients (every float
is an exact binary rational; Leibniz expansion in ``fractions.Fraction``), and its roots by
``mpmath.polyroots`` at 60 or more digits, repeated at twice the precision until the abscissa
settles.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import scipy.linalg as la

import asymdesign as ad
from asymdesign import spectrum
from asymdesign.exact import REFERENCE_RTOL, AbscissaEstimate, abscissa_with_error
from helpers.systems import random_orthogonal, random_skew

J2 = np.array([[0.0, 1.0], [-1.0, 0.0]])


# ---------------------------------------------------------------------------------------------
# independent reference
# ---------------------------------------------------------------------------------------------
def _poly_mul(p: list[Fraction], q: list[Fraction]) -> list[Fraction]:
    out = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] += a * b
    return out


def charpoly(M, Kd, Kp) -> list[Fraction]:
    """Exact coefficients (constant term first) of ``det(l^2 M + l Kd + Kp)``."""
    M, Kd, Kp = (np.asarray(X, dtype=np.float64) for X in (M, Kd, Kp))
    n = M.shape[0]
    entry = [[[Fraction(float(Kp[i, j])), Fraction(float(Kd[i, j])), Fraction(float(M[i, j]))]
              for j in range(n)] for i in range(n)]
    total = [Fraction(0)] * (2 * n + 1)
    for perm in itertools.permutations(range(n)):
        inversions = sum(perm[a] > perm[b] for a in range(n) for b in range(a + 1, n))
        term = [Fraction(-1) ** inversions]
        for i in range(n):
            term = _poly_mul(term, entry[i][perm[i]])
        term = term + [Fraction(0)] * (len(total) - len(term))
        total = [t + c for t, c in zip(total, term, strict=True)]
    return total


def mp_abscissa(M, Kd, Kp, dps: int = 60) -> float:
    """Largest real part of the roots of the exact characteristic polynomial (mpmath)."""
    coeffs = charpoly(M, Kd, Kp)[::-1]
    previous = None
    while True:
        with mpmath.workdps(dps):
            c = [mpmath.mpf(x.numerator) / x.denominator for x in coeffs]
            roots = mpmath.polyroots(c, maxsteps=4000, extraprec=4 * dps)
            value = max(mpmath.re(z) for z in roots)
            if previous is not None and abs(value - previous) <= mpmath.mpf(10) ** (
                    -dps // 3) * abs(value):
                return float(value)
            previous = value
        dps *= 2
        assert dps <= 1000, "mpmath reference did not settle"


def test_reference_on_a_closed_form():
    # M = I, Kd = d I, Kp = k I + t J: roots of l^2 + d l + k +- i t
    d, k, t = 0.3, 2.0, 0.7
    truth = max(((-d + s * np.sqrt(complex(d * d - 4 * (k + 1j * t)))) / 2).real
                for s in (1, -1))
    assert mp_abscissa(np.eye(2), d * np.eye(2), k * np.eye(2) + t * J2) == pytest.approx(
        truth, rel=1e-13)


# ---------------------------------------------------------------------------------------------
# badly conditioned M (issue 19 item 1)
# ---------------------------------------------------------------------------------------------
M_S = np.array([[1.0, 1.0 - 1e-12], [1.0 - 1e-12, 1.0]])  # cond 2e12


def reviewer_system(t: float) -> ad.System:
    """``M_s`` of condition ``2e12``, ``Kd = 1e-4 M_s``, ``Kp = M_s + t J``: a small skew part
    near the stability boundary (``t ~ 1.5e-10``)."""
    return ad.System(M_S, 1e-4 * M_S, M_S + t * J2)


@pytest.mark.parametrize("t", [1.0e-10, 1.2e-10, 1.4e-10, 1.6e-10])
def test_badly_conditioned_mass_matches_mpmath(t):
    """Before: QZ on the pencil returned -5.00e-05 and QR on the whitened companion matrix
    -1.79e-05 for t = 1.2e-10, whose abscissa is -9.909e-06 (both paths err by ``u cond(M)``,
    ~1e-4 relative, because one ulp of an entry of M moves the eigenvalues that much). The
    whitening refined in double-double arithmetic and Newton's method give the abscissa to
    about 1e-16 relative, with an error estimate that covers the actual error."""
    s = reviewer_system(t)
    truth = mp_abscissa(s.M, s.Kd, s.Kp)
    assert abs(truth) > 1e-7  # near the boundary, but its sign is well determined
    for method in ("pencil", "whitened"):
        assert ad.spectral_abscissa(s, method) == pytest.approx(truth, rel=1e-12, abs=0)
        assert ad.is_stable(s, method) == (truth < 0)
    est = abscissa_with_error(s)
    assert est.refined
    assert abs(est.abscissa - truth) <= est.error <= 1e-12 * abs(truth)
    assert est.verdict == ("stable" if truth < 0 else "unstable")
    assert est.condition > 1e10  # the rightmost eigenvalue of the original problem is that
    assert est.unrefined == pytest.approx(truth, rel=1e-8)  # QZ on the refined whitening


def _ill_conditioned(seed: int, n: int, cond: float) -> ad.System:
    """``M`` with condition ``cond``, ``Kd`` proportional to ``M`` or not, a skew part near the
    boundary (found by bisection on the library's verdict; the truth is then independent)."""
    rng = np.random.default_rng(seed)
    d = np.geomspace(1.0, 1.0 / cond, n)
    Q = random_orthogonal(rng, n)
    M = (Q * d) @ Q.T
    M = 0.5 * (M + M.T)
    Kd = 10.0 ** rng.uniform(-4, 0) * (M if seed % 2 else np.eye(n))
    Ks = np.eye(n) + 0.2 * np.diag(rng.uniform(0, 1, n))
    S = random_skew(rng, n)
    lo, hi = 0.0, 1e-3
    while ad.spectral_abscissa(ad.System(M, Kd, Ks + hi * S)) < 0:
        hi *= 4.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if ad.spectral_abscissa(ad.System(M, Kd, Ks + mid * S)) < 0:
            lo = mid
        else:
            hi = mid
    return ad.System(M, Kd, Ks + lo * (1.0 + rng.choice([-1, 1]) * 10.0 ** rng.uniform(-6, -2)) * S)


@pytest.mark.parametrize("cond", [1e4, 1e8, 1e12])
@pytest.mark.parametrize("n", [2, 3])
def test_random_ill_conditioned_systems_match_mpmath(n, cond):
    for seed in range(3):
        s = _ill_conditioned(seed + 10 * n, n, cond)
        truth = mp_abscissa(s.M, s.Kd, s.Kp)
        est = abscissa_with_error(s)
        assert abs(est.abscissa - truth) <= est.error, (seed, est, truth)
        # the double-double floor u^2 kappa |lambda| reaches ~4e-9 relative at cond(M) = 1e12
        assert est.error <= 1e-7 * abs(truth), (seed, est, truth)
        # the fast path is either accurate to REFERENCE_RTOL by its own estimate, or refined
        for method in ("pencil", "whitened"):
            value = ad.spectral_abscissa(s, method)
            assert abs(value - truth) <= 10 * REFERENCE_RTOL * abs(truth), (seed, method)


# ---------------------------------------------------------------------------------------------
# the QZ failure of issue 11 and the fallback
# ---------------------------------------------------------------------------------------------
GGEV_M = np.array([[1.2546119138336545e20, 3.3646229343604163e19],
                   [3.3646229343604163e19, 1.463493336251539e20]])
GGEV_KD = np.array([[5.5547550483491316e-09, -1.1480518451363423e-09],
                    [-1.1480518451363423e-09, 4.6562825964424074e-09]])
GGEV_KP = np.array([[106131822.23491248, 27012122.421544403],
                    [-48441535.791685686, 116136688.43772835]])


def test_ggev_reproducer_is_answered_correctly():
    """``scipy.linalg.eigvals(A, B)`` on this pencil, equilibrated by the diagonal of M only,
    raised "generalized eig algorithm (ggev) did not converge"; the full equilibration of
    scaling.py cures it. The abscissa 1.0126e-29 (|lambda| ~ 9e-7) is found to all digits."""
    s = ad.System(GGEV_M, GGEV_KD, GGEV_KP)
    truth = mp_abscissa(GGEV_M, GGEV_KD, GGEV_KP, dps=80)
    assert truth == pytest.approx(1.0126182188952546e-29, rel=1e-14)
    for method in ("pencil", "whitened"):
        assert ad.spectral_abscissa(s, method) == pytest.approx(truth, rel=1e-12)
    est = abscissa_with_error(s)
    # |Re lambda| / |lambda| ~ 1e-23: the double-double residual resolves it to ~1e-7 relative
    assert abs(est.abscissa - truth) <= est.error <= 1e-6 * truth
    assert est.verdict == "unstable"
    cmp = ad.compare(s)  # must not raise
    assert not cmp.stable and cmp.consistent
    for method in ("shapiro", "damping_weighted"):
        assert not ad.certify(s, method).certified


def _failing_eigvals(real, fail_pencil: bool, fail_standard: bool):
    def fake(a, b=None, *args, **kwargs):
        if (b is not None and fail_pencil) or (b is None and fail_standard):
            raise la.LinAlgError("generalized eig algorithm (ggev) did not converge (info=4)")
        return real(a, b, *args, **kwargs)

    return fake


@pytest.mark.parametrize("system", [ad.System(np.eye(2), 0.1 * np.eye(2), np.eye(2) + 0.02 * J2),
                                    ad.System(GGEV_M, GGEV_KD, GGEV_KP), reviewer_system(1.2e-10)])
def test_failing_qz_falls_back_to_the_whitened_path(monkeypatch, system):
    expected = ad.spectral_abscissa(system, "whitened")
    monkeypatch.setattr(spectrum.la, "eigvals", _failing_eigvals(la.eigvals, True, False))
    assert ad.spectral_abscissa(system, "pencil") == expected
    lam = ad.eigenvalues(system)
    assert lam.shape == (4,) and np.all(np.isfinite(lam))


def test_failing_qr_falls_back_to_the_pencil(monkeypatch):
    s = ad.System(np.eye(2), 0.1 * np.eye(2), np.eye(2) + 0.02 * J2)
    expected = ad.spectral_abscissa(s, "pencil")
    monkeypatch.setattr(spectrum.la, "eigvals", _failing_eigvals(la.eigvals, False, True))
    assert ad.spectral_abscissa(s, "whitened") == expected


def test_both_paths_failing_raise_model_error(monkeypatch):
    s = ad.System(np.eye(2), 0.1 * np.eye(2), np.eye(2) + 0.02 * J2)
    monkeypatch.setattr(spectrum.la, "eigvals", _failing_eigvals(la.eigvals, True, True))
    for method in ("pencil", "whitened"):
        with pytest.raises(ad.ModelError, match=r"could not be computed.*ggev"):
            ad.spectral_abscissa(s, method)
    with pytest.raises(ad.ModelError):
        ad.compare(s)


def test_failing_accurate_path(monkeypatch):
    """QZ and QR with eigenvectors failing: abscissa_with_error raises ModelError, and
    eigenvalues keeps the plain spectrum when its refinement cannot run."""
    s = reviewer_system(1.2e-10)
    plain = spectrum.scaled_spectrum(spectrum.equilibrate(s), "pencil")

    def fail(*args, **kwargs):
        raise la.LinAlgError("eig algorithm (geev) did not converge")

    monkeypatch.setattr(spectrum.la, "eig", fail)
    with pytest.raises(ad.ModelError, match="could not be computed"):
        abscissa_with_error(s)
    assert ad.spectral_abscissa(s) == plain.real.max()  # unrefined, but an answer


# ---------------------------------------------------------------------------------------------
# exact scalings
# ---------------------------------------------------------------------------------------------
def _scaled(s: ad.System, k: np.ndarray, t: int) -> ad.System:
    pair = k[:, None] + k[None, :]
    M, Kd, Kp = (np.asarray(X) for X in (s.M, s.Kd, s.Kp))
    return ad.System(np.ldexp(M, pair), np.ldexp(Kd, pair + t), np.ldexp(Kp, pair + 2 * t))


@pytest.mark.parametrize("system", [
    ad.System(np.array([[2.0, 0.3, 0.1], [0.3, 1.0, 0.2], [0.1, 0.2, 0.5]]),
              np.array([[0.4, 0.1, 0.0], [0.1, 0.3, 0.05], [0.0, 0.05, 0.2]]),
              np.array([[1.0, 0.4, -0.2], [-0.3, 2.0, 0.5], [0.6, -0.5, 1.5]])),
    reviewer_system(1.2e-10),  # the accurate path
    ad.System(GGEV_M, GGEV_KD, GGEV_KP),
])
def test_abscissa_is_invariant_under_exact_scalings(system):
    """``p = D q`` with ``D = diag(2^k)`` (k spanning 60 binary decades) and ``t = 2^s tau``:
    the eigenvalues scale by exactly ``2^s``. With an even ``s`` the equilibrated matrices are
    the same floats, so the results agree to the last bit; with an odd ``s`` to rounding."""
    n = system.n
    rng = np.random.default_rng(n)
    for trial in range(4):
        k = rng.integers(-30, 31, n)
        k[0], k[-1] = -30, 30
        t = int(2 * rng.integers(-20, 21))
        scaled = _scaled(system, k, t)
        for method in ("pencil", "whitened"):
            a, b = ad.spectral_abscissa(system, method), ad.spectral_abscissa(scaled, method)
            assert math.ldexp(a, t) == b, (trial, method)
            lam, mu = ad.eigenvalues(system, method), ad.eigenvalues(scaled, method)
            assert np.array_equal(np.ldexp(lam.real, t), mu.real)
            assert np.array_equal(np.ldexp(lam.imag, t), mu.imag)
        e1, e2 = abscissa_with_error(system), abscissa_with_error(scaled)
        assert (math.ldexp(e1.abscissa, t), math.ldexp(e1.error, t)) == (e2.abscissa, e2.error)
        odd = _scaled(system, k, 7)
        scale = float(np.abs(ad.eigenvalues(system)).max())
        assert math.ldexp(ad.spectral_abscissa(odd), -7) == pytest.approx(
            ad.spectral_abscissa(system), abs=1e-12 * scale)


@pytest.mark.parametrize("e", [-1050, -1040, 1000])
def test_uniform_scaling_to_the_edges_of_the_float_range(e):
    """``2^e (M, Kd, Kp)`` (``D = 2^(e/2) I``; with ``e = -1050`` every entry is subnormal, but
    exact): the same equilibrated matrices, hence the same floats."""
    M = np.array([[4.0, 2.0], [2.0, 3.0]])
    Kd = np.array([[1.0, 0.25], [0.25, 0.5]])
    Kp = np.array([[2.0, 1.0], [-1.0, 2.0]])
    s = ad.System(M, Kd, Kp)
    t = ad.System(np.ldexp(M, e), np.ldexp(Kd, e), np.ldexp(Kp, e))
    for method in ("pencil", "whitened"):
        assert ad.spectral_abscissa(t, method) == ad.spectral_abscissa(s, method)
    assert tuple(abscissa_with_error(t)) == tuple(abscissa_with_error(s))
    assert ad.spectral_abscissa(s) == pytest.approx(mp_abscissa(M, Kd, Kp), rel=1e-14)


def test_masses_spanning_many_decades():
    """``M = diag(1, 2^-120, 2^120)``: the whitened and pencil paths agree with the closed form
    (decoupled oscillators, roots of ``m l^2 + c l + k``)."""
    m = np.array([1.0, 2.0 ** -120, 2.0 ** 120])
    c = 0.1 * m
    k = 4.0 * m
    s = ad.System(np.diag(m), np.diag(c), np.diag(k))
    truth = -0.05  # l^2 + 0.1 l + 4 = 0
    for method in ("pencil", "whitened"):
        assert ad.spectral_abscissa(s, method) == pytest.approx(truth, rel=1e-14)
    est = abscissa_with_error(s)
    assert abs(est.abscissa - truth) <= est.error <= 1e-14


# ---------------------------------------------------------------------------------------------
# the estimate itself
# ---------------------------------------------------------------------------------------------
def test_estimate_fields_and_unpacking():
    s = ad.System(np.eye(2), 0.1 * np.eye(2), np.eye(2) + 0.02 * J2)
    est = abscissa_with_error(s)
    assert isinstance(est, AbscissaEstimate)
    a, err = est
    assert (a, err) == (est.abscissa, est.error)
    assert a == pytest.approx(ad.spectral_abscissa(s), rel=1e-13)
    truth = mp_abscissa(s.M, s.Kd, s.Kp)
    assert abs(a - truth) <= err <= 1e-15
    assert est.eigenvalue.imag >= 0 and est.eigenvalue.real == a
    assert 0 < est.backward_error < 1e-15 and 0.5 < est.condition < 100
    d = est.to_dict()
    assert d["verdict"] == "stable" and d["eigenvalue"] == [a, est.eigenvalue.imag]
    with pytest.raises(ValueError, match="unknown algorithm"):
        abscissa_with_error(s, "qr")


def test_double_eigenvalue_has_a_finite_estimate():
    """Critical damping, ``(l + 1)^2``: the first-order condition number is infinite, the
    second-order estimate ``sqrt(rho / |y^* M x|)`` is ~1e-8 and covers the actual error."""
    for n in (1, 2):
        s = ad.System(np.eye(n), 2.0 * np.eye(n), np.eye(n))
        est = abscissa_with_error(s)
        assert abs(est.abscissa + 1.0) <= est.error <= 1e-6
        assert est.verdict == "stable" and math.isinf(est.condition)
        assert ad.spectral_abscissa(s) == pytest.approx(-1.0, abs=1e-7)


def test_zero_eigenvalue():
    # Kp = 0: lambda = 0 is an exact eigenvalue, the system is not asymptotically stable
    s = ad.System(np.eye(2), np.eye(2), np.zeros((2, 2)))
    est = abscissa_with_error(s)
    assert est.abscissa == 0.0 and est.verdict == "undecided"
    assert not ad.is_stable(s)
    singular = ad.System(np.eye(2), np.eye(2), np.diag([1.0, 0.0]))
    est = abscissa_with_error(singular)
    assert abs(est.abscissa) <= est.error <= 1e-20
