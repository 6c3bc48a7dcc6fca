"""Certificates: closed forms, invariance, scales, decay rate, API behaviour."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import asymdesign as ad
from helpers.systems import random_orthogonal, random_system


def two_dof(m1, m2, d1, d2, k1, k2, ks, ka):
    M = np.diag([m1, m2])
    Kd = np.diag([d1, d2])
    Kp = np.array([[k1, ks + ka], [ks - ka, k2]])
    return ad.System(M, Kd, Kp)


@settings(max_examples=200)
@given(
    st.tuples(*[st.floats(0.1, 10.0)] * 6),
    st.floats(-1.0, 1.0),
    st.floats(-5.0, 5.0),
)
def test_two_dof_closed_forms(pos, ks_frac, ka):
    m1, m2, d1, d2, k1, k2 = pos
    ks = ks_frac * math.sqrt(k1 * k2) * 0.99
    s = two_dof(m1, m2, d1, d2, k1, k2, ks, ka)
    # alpha: smallest root of det(Ks - l M) = m1 m2 l^2 - (k1 m2 + k2 m1) l + (k1 k2 - ks^2)
    # alpha: small root of l^2 - (k1/m1 + k2/m2) l + (k1 k2 - ks^2)/(m1 m2), without cancellation
    half_sum = 0.5 * (k1 / m1 + k2 / m2)
    disc = 0.25 * (k1 / m1 - k2 / m2) ** 2 + ks**2 / (m1 * m2)
    alpha = ((k1 * k2 - ks**2) / (m1 * m2)) / (half_sum + math.sqrt(disc))
    beta = min(d1 / m1, d2 / m2)
    ka = 0.5 * (s.Kp[0, 1] - s.Kp[1, 0])  # the skew part as stored (ks +- ka rounds ka)
    gamma = abs(ka) / math.sqrt(m1 * m2)  # docs/theory.md, "Closed forms": |k_a| / sqrt(det M)
    gamma_d = abs(ka) / math.sqrt(d1 * d2)  # rho(Kd^{-1} Ka) for a 2x2 skew part
    inv = ad.invariants(s)
    assert inv.alpha == pytest.approx(alpha, rel=1e-9, abs=1e-12)
    assert inv.beta == pytest.approx(beta, rel=1e-12)
    assert inv.gamma == pytest.approx(gamma, rel=1e-12, abs=1e-15)
    assert inv.gamma_d == pytest.approx(gamma_d, rel=1e-12, abs=1e-15)
    sh = ad.certify(s, "shapiro")
    assert sh.ratio == pytest.approx(gamma / (beta * math.sqrt(alpha)), rel=1e-8, abs=1e-14)
    assert sh.margin == pytest.approx(beta * math.sqrt(alpha) - gamma, rel=1e-8, abs=1e-12)
    dw = ad.certify(s, "damping_weighted")
    assert dw.ratio == pytest.approx(gamma_d / math.sqrt(alpha), rel=1e-8, abs=1e-14)


@settings(max_examples=300)
@given(st.integers(0, 2**32 - 1), st.integers(1, 8), st.floats(0.0, 4.0),
       st.floats(0.0, 3.0), st.floats(0.0, 2.0))
def test_invariance_under_congruence(seed, n, log_cond, skew, log_cond_T):
    s = random_system(seed, n, log_cond, skew)
    rng = np.random.default_rng(seed + 1)
    d = 10.0 ** rng.uniform(0.0, log_cond_T, n)
    T = random_orthogonal(rng, n) @ np.diag(d) @ random_orthogonal(rng, n)
    s_T = s.congruence(T)
    a, b = ad.invariants(s), ad.invariants(s_T)
    # Storing Kp' = Ks' + Ka' as one matrix rounds Ka' by eps*||Kp'||: an input error that the
    # library's estimates (which trust the input) do not cover; the tolerance adds it.
    eps = np.finfo(float).eps
    kp_norm = np.linalg.norm(s_T.Kp, 2)
    input_err = {
        "gamma": 10 * n * eps * kp_norm / np.linalg.eigvalsh(s_T.M)[0],
        "gamma_d": 10 * n * eps * kp_norm / np.linalg.eigvalsh(s_T.Kd)[0],
    }
    for key in ("alpha", "beta", "gamma", "gamma_d"):
        va, vb = getattr(a, key), getattr(b, key)
        tol = 1e3 * (getattr(a, "err_" + key) + getattr(b, "err_" + key)) + 1e-12 * abs(va)
        tol += 1e3 * input_err.get(key, 0.0)
        assert abs(va - vb) <= tol, (key, va, vb, tol)


def test_invariants_known_values():
    s = ad.System(np.eye(3), np.diag([1.0, 2.0, 4.0]), np.diag([5.0, 6.0, 7.0]))
    inv = ad.invariants(s)
    assert (inv.alpha, inv.beta, inv.gamma, inv.gamma_d) == (5.0, 1.0, 0.0, 0.0)
    c = ad.certify(s)
    assert c.certified and c.admissible_scale == math.inf and c.ratio == 0.0


@pytest.mark.parametrize("method", ad.METHODS)
def test_admissible_scale_is_the_limit(method):
    rng = np.random.default_rng(3)
    for seed in rng.integers(0, 2**32, 20):
        s = random_system(int(seed), 5, 3.0, 1.0)
        t_star = ad.certify(s, method).admissible_scale
        assert math.isfinite(t_star) and t_star > 0
        cases = ((0.0, True), (0.5, True), (1 - 1e-6, True), (1 + 1e-6, False), (2, False))
        for t, expect in cases:
            c = ad.certify(s.replace(Kp=s.Ks + t * t_star * s.Ka), method)
            assert c.certified is expect, (t, c)
            c_neg = ad.certify(s.replace(Kp=s.Ks - t * t_star * s.Ka), method)
            assert c_neg.certified is expect


@pytest.mark.parametrize("method", ad.METHODS)
def test_min_damping_scale(method):
    rng = np.random.default_rng(4)
    for seed in rng.integers(0, 2**32, 20):
        s = random_system(int(seed), 4, 3.0, 2.5)
        d_star = ad.min_damping_scale(s, method)
        assert d_star == pytest.approx(ad.certify(s, method).ratio)
        assert ad.certify(s.replace(Kd=s.Kd * d_star * (1 + 1e-6)), method).certified
        assert not ad.certify(s.replace(Kd=s.Kd * d_star * (1 - 1e-6)), method).certified
    sym = ad.System(np.eye(2), np.eye(2), np.diag([1.0, 2.0]))
    assert ad.min_damping_scale(sym, method) == 0.0
    indef = ad.System(np.eye(2), np.eye(2), np.array([[1.0, 1.0], [-1.0, -1.0]]))
    assert ad.min_damping_scale(indef, method) == math.inf


def test_damping_weighted_sharper_on_random_systems():
    """docs/theory.md, "Certificates": the damping-weighted bound certifies noticeably more stable
    systems."""
    rng = np.random.default_rng(5)
    n_sh = n_dw = 0
    for _ in range(500):
        s = random_system(int(rng.integers(2**32)), int(rng.integers(2, 7)),
                          float(rng.uniform(0, 3)), float(rng.uniform(0.0, 3.0)))
        n_sh += ad.certify(s, "shapiro").certified
        n_dw += ad.certify(s, "damping_weighted").certified
    assert n_dw > n_sh > 0


def test_best_reports_the_strongest():
    s = random_system(11, 4, 2.0, 0.9)
    best = ad.certify(s, "best")
    ratios = {m: ad.certify(s, m).ratio for m in ad.METHODS}
    assert best.method == min(ratios, key=ratios.get)
    assert best.ratio == min(ratios.values())


@pytest.mark.parametrize("seed", range(10))
def test_decay_rate_bounds_the_abscissa(seed):
    s0 = random_system(seed, 4, 2.0, 1.0)
    s = s0.replace(Kp=s0.Ks + 0.5 * ad.certify(s0, "shapiro").admissible_scale * s0.Ka)
    for method in (*ad.METHODS, "best"):
        dr = ad.decay_rate(s, method)
        assert dr.certified and dr.sigma > 0
        sa = ad.spectral_abscissa(s)
        assert sa <= dr.abscissa_bound
        assert dr.certificate.certified
        lo, hi = dr.bracket
        assert lo == dr.sigma and hi >= lo


def test_decay_rate_isotropic_is_tight():
    """M = I, Kd = d I, Ks = k I, Ka = 0: the criteria are exact, sigma = -abscissa = d/2
    (underdamped) is approached from below."""
    d, k = 0.4, 2.0
    s = ad.System(np.eye(2), d * np.eye(2), k * np.eye(2))
    dr = ad.decay_rate(s, "shapiro")
    assert dr.sigma == pytest.approx(-ad.spectral_abscissa(s), rel=1e-5)
    assert dr.sigma <= -ad.spectral_abscissa(s)


def test_decay_rate_uncertified():
    s = random_system(1, 3, 1.0, 5.0)
    dr = ad.decay_rate(s, "shapiro")
    assert not dr.certified and math.isnan(dr.sigma) and dr.certificate is None


def test_certificate_is_frozen_and_serializable():
    c = ad.certify(random_system(2, 3, 1.0, 0.5))
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.certified = False
    d = c.to_dict()
    assert set(d) == {"method", "alpha", "beta", "gamma", "gamma_d", "margin", "ratio",
                      "certified", "applicable", "inconclusive", "admissible_scale",
                      "tolerance", "reason", "proof", "refuted", "delta"}
    assert d["proof"] is None and d["refuted"] is False  # a criterion's certificate
    json.dumps(d)
    assert c.verdict == "certified"


def test_bad_arguments():
    s = random_system(2, 3, 1.0, 0.5)
    with pytest.raises(ValueError, match="unknown method"):
        ad.certify(s, "theorem3")
    with pytest.raises(ValueError, match="rtol"):
        ad.certify(s, rtol=-1.0)
    with pytest.raises(ValueError, match="unknown method"):
        ad.decay_rate(s, "nope")


def test_rtol_widens_the_band():
    s = random_system(3, 4, 1.0, 1.0)
    unit_ratio = ad.certify(s, "damping_weighted").ratio
    t = (1 - 1e-4) / unit_ratio
    near = s.replace(Kp=s.Ks + t * s.Ka)
    assert ad.certify(near, "damping_weighted").certified
    wide = ad.certify(near, "damping_weighted", rtol=1e-3)
    assert not wide.certified and wide.inconclusive and wide.tolerance >= 1e-3


@pytest.mark.parametrize("big", [1e150, 1e200, 1e300])
def test_out_of_range_entries_never_crash_or_certify(big):
    """Huge skew entries overflow S^T S unless scaled: the certificate must be a verdict (not
    certified) or a ModelError, never a LinAlgError."""
    s = ad.System(np.eye(2), np.eye(2), np.array([[1.0, big], [-big, 1.0]]))
    try:
        c = ad.certify(s)
    except ad.ModelError:
        return
    assert not c.certified
