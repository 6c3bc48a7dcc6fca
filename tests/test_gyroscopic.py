"""Gyroscopic systems M p'' + (D + G) p' + (Ks + N) p = 0 (docs/theory.md, "Gyroscopic systems").

The criteria with ``alpha`` replaced by ``alpha - delta min(gamma/beta, gamma_d)`` are tested as
properties against the exact spectral abscissa and the eigenvalue enclosures; with ``G = 0``
they give exactly the figures of the symmetric-damping criteria.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

import asymdesign as ad
from asymdesign.criteria.rounding import gyroscopic_alpha
from helpers.systems import random_mdgkn

J = np.array([[0.0, 1.0], [-1.0, 0.0]])
CRITERIA = ("shapiro", "damping_weighted")


def test_complex_routh_hurwitz_conditions_match_numpy_roots() -> None:
    """Roots of l^2 + (d + i g) l + k + i nu in Re < 0 iff d > 0 and d^2 k + d g nu - nu^2 > 0."""
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(20000):
        d, g, k, nu = rng.standard_normal(4) * 10 ** rng.uniform(-1, 1, 4)
        roots = np.roots([1.0, d + 1j * g, k + 1j * nu])
        hurwitz = d > 0 and d * d * k + d * g * nu - nu * nu > 0
        rightmost = float(np.max(roots.real))
        if abs(rightmost) < 1e-9 * (1 + abs(d) + abs(g)):
            continue  # on the boundary within rounding of np.roots
        assert hurwitz == (rightmost < 0), (d, g, k, nu, roots)
        checked += 1
    assert checked > 19000


def test_units_counterexample_is_not_certified() -> None:
    """The unstable system that a damping-weighted G would wrongly certify (docs/theory.md)."""
    s = ad.System(np.eye(2), 10 * np.eye(2) - 10 * J, np.eye(2) + 3 * J)
    assert s.gyroscopic and ad.spectral_abscissa(s) == pytest.approx(0.0995, abs=1e-4)
    for method in (*CRITERIA, "best"):
        assert not ad.certify(s, method=method).certified
    assert ad.certify(s, method="enclosure").refuted


def test_closed_forms_of_the_gyroscopic_criteria() -> None:
    """With isotropic M, D, Ks the reduced alpha gives the issue's closed forms exactly."""
    for dval, gval, nuval in ((10.0, 1.0, 3.0), (2.0, 0.5, 1.0), (1.0, 2.0, 0.3)):
        s = ad.System(np.eye(2), dval * np.eye(2) + gval * J, 2.0 * np.eye(2) + nuval * J)
        c = ad.certify(s, method="shapiro")
        alpha, beta, gamma, delta = 2.0, dval, nuval, gval
        assert (c.alpha, c.beta, c.gamma, c.delta) == pytest.approx((alpha, beta, gamma, delta))
        expected = beta > gamma * (delta + math.sqrt(delta ** 2 + 4 * alpha)) / (2 * alpha)
        assert c.certified == expected
        gd = gamma / beta
        assert ad.certify(s, method="damping_weighted").certified == (gd * (gd + delta) < alpha)


def test_zero_gyroscopic_part_gives_exactly_the_symmetric_figures() -> None:
    rng = np.random.default_rng(2)
    for _ in range(20):
        s = random_mdgkn(rng, 4)
        plain = ad.System(s.M, s.D, s.Kp)
        with_zero = ad.System(s.M, s.D, s.Kp, G=np.zeros((4, 4)))
        assert not with_zero.gyroscopic
        for method in CRITERIA:
            a, b = ad.certify(plain, method=method), ad.certify(with_zero, method=method)
            assert a == b and a.delta == 0.0


def test_g_given_apart_equals_g_inside_kd() -> None:
    rng = np.random.default_rng(3)
    s = random_mdgkn(rng, 3)
    apart = ad.System(s.M, s.D, s.Kp, G=s.G)
    assert apart.gyroscopic
    np.testing.assert_array_equal(apart.G, s.G)
    assert ad.certify(apart).to_dict() == ad.certify(s).to_dict()


def test_g_must_be_skew() -> None:
    with pytest.raises(ad.ModelError, match=r"G .*not skew-symmetric"):
        ad.System(np.eye(2), np.eye(2), np.eye(2), G=np.eye(2))
    with pytest.raises(ad.ModelError, match="symmetric part D of Kd is not positive semidefinite"):
        ad.System(np.eye(2), [[1.0, 5.0], [-1.0, 1.0]], np.eye(2))


def test_semidefinite_gyroscopic_damping_is_not_applicable_but_proved() -> None:
    s = ad.System(np.eye(2), np.diag([1.0, 0.0]) + 0.5 * J, np.diag([1.0, 2.0]))
    assert s.gyroscopic and not s.damping_definite
    for method in CRITERIA:
        assert not ad.certify(s, method=method).applicable
    assert ad.spectral_abscissa(s) < 0
    assert ad.certify(s, method="best").certified  # by a proof


def test_kelvin_tait_chetaev_no_circulatory_part_is_certified() -> None:
    s = ad.System(np.eye(2), np.eye(2) + 100 * J, np.diag([1.0, 3.0]))
    assert ad.certify(s).certified and ad.spectral_abscissa(s) < 0


@pytest.mark.parametrize("path", ["dense", "sparse"])
def test_no_false_certificates_on_random_mdgkn_systems(path: str) -> None:
    """Property: a certified system has spectral abscissa < 0 (a margin covers its rounding)."""
    rng = np.random.default_rng(4 if path == "dense" else 5)
    certified = 0
    total = 400 if path == "dense" else 120
    for i in range(total):
        s = random_mdgkn(rng, int(rng.integers(2, 6)), scale=10 ** rng.uniform(-1, 1))
        if path == "sparse":
            s = ad.System(sp.csr_matrix(s.M), sp.csr_matrix(s.Kd), sp.csr_matrix(s.Kp))
        abscissa = ad.spectral_abscissa(s.dense())
        for method in CRITERIA:
            c = ad.certify(s, method=method, path=path)
            if c.certified:
                certified += 1
                assert abscissa < 0, (i, method, c)
    assert certified > total // 10  # the property is not vacuous


def test_near_boundary_systems_are_never_certified_when_unstable() -> None:
    """N scaled to just beyond and just below the exact stability boundary."""
    rng = np.random.default_rng(6)
    seen = 0
    for _ in range(60):
        s = random_mdgkn(rng, 3)
        M, D, G, Ks, N = s.M, s.D, s.G, s.Ks, s.Ka

        def abscissa(t: float, M=M, Kd=D + G, Ks=Ks, N=N) -> float:
            return ad.spectral_abscissa(ad.System(M, Kd, Ks + t * N))

        if abscissa(0.0) >= 0 or abscissa(64.0) < 0:
            continue
        lo, hi = 0.0, 64.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if abscissa(mid) < 0 else (lo, mid)
        for t in (hi * (1 + 1e-9), hi * (1 + 1e-6), hi * 1.01):
            for method in CRITERIA:
                assert not ad.certify(ad.System(M, D + G, Ks + t * N), method=method).certified
        seen += 1
    assert seen > 20


def test_gyroscopic_alpha_bounds_cover_the_error_boxes() -> None:
    """alpha_G - err <= alpha - da - (delta + ddelta) r_hi for random figures."""
    rng = np.random.default_rng(7)
    for _ in range(2000):
        a, b, g, gd, dl = (np.float64(x) for x in 10 ** rng.uniform(-3, 3, 5))
        da, db, dg, dgd, ddl = (x * np.float64(10 ** rng.uniform(-12, -1))
                                for x in (a, b, g, gd, dl))
        with np.errstate(all="ignore"):
            a_g, err = gyroscopic_alpha(a, da, b, db, g, dg, gd, dgd, dl, ddl)
        r_hi = min((g + dg) / (b - db) if b > db else math.inf, gd + dgd)
        lower = float(a - da) - float(dl + ddl) * r_hi
        if float(a_g + err) <= 0.0:
            continue  # alpha_G <= 0 over the whole box: the criteria fail (no lower bound used)
        assert float(a_g - err) <= lower * (1 + 1e-15) + 1e-300 or float(a_g - err) <= lower


def test_repr_and_state_space_include_the_gyroscopic_part() -> None:
    s = ad.System(np.eye(2), np.eye(2) + 2 * J, np.eye(2))
    assert "gyroscopic" in repr(s)
    A = s.to_state_space()
    np.testing.assert_array_equal(A[2:, 2:], -(np.eye(2) + 2 * J))
    back = ad.System.from_first_order(A)
    assert back.gyroscopic
    np.testing.assert_allclose(back.G, 2 * J)
