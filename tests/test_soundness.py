"""Soundness as a property: no certificate ever claims stability of an unstable system.

Every certified verdict is checked against the exact spectral abscissa (QZ on the first-order
pencil). When the floating-point abscissa is within 1e-9 (relative) of zero, it is recomputed
with a proved sign (Arb's verified eigenvalue balls; 60-digit mpmath where Arb cannot
isolate the eigenvalues) so that a rounding error of the *reference* cannot mask or fake
a failure.
"""

from __future__ import annotations

import math

import flint
import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import asymdesign as ad
from helpers.systems import random_system

systems = st.builds(
    random_system,
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 8),
    log_cond=st.floats(0.0, 6.0),
    skew_factor=st.one_of(
        st.floats(0.0, 3.0),  # anywhere
        st.floats(0.999, 1.001),  # at the damping-weighted boundary
        st.floats(1.0, 1.0 + 1e-8),  # just beyond it
        st.floats(2.0, 30.0),  # far beyond (exact instability is common here)
    ),
    indefinite=st.sampled_from([False, False, False, True]),
)


def _mp_abscissa(system: ad.System, dps: int = 60) -> float:
    """Spectral abscissa in high precision: eigenvalues of the mass-whitened companion."""
    with mpmath.workdps(dps):
        n = system.n
        M = mpmath.matrix(np.asarray(system.M).tolist())
        Kd = mpmath.matrix(np.asarray(system.Kd).tolist())
        Kp = mpmath.matrix(np.asarray(system.Kp).tolist())
        Minv = mpmath.inverse(M)  # exact-enough at 60 digits; only the test oracle does this
        A = mpmath.zeros(2 * n, 2 * n)
        for i in range(n):
            A[i, n + i] = 1
        B = -Minv * Kp
        C = -Minv * Kd
        for i in range(n):
            for j in range(n):
                A[n + i, j] = B[i, j]
                A[n + i, n + j] = C[i, j]
        ev = mpmath.eig(A, left=False, right=False)
        return float(max(mpmath.re(e) for e in ev))


def _arb_abscissa(system: ad.System) -> float | None:
    """The abscissa with a proved sign, or ``None``: Arb's verified eigenvalue balls of the
    companion ``[[0, I], [-M^-1 Kp, -M^-1 Kd]]`` (a ball solve, the input floats exact) at 128,
    256 and 512 bits. A value is returned only once every ball lies strictly on one side of the
    imaginary axis; its sign is then the exact one (the criteria under test use no Arb)."""
    n = system.n
    M, Kd, Kp = (np.asarray(x, dtype=float) for x in (system.M, system.Kd, system.Kp))
    for prec in (128, 256, 512):
        with flint.ctx.workprec(prec):
            try:
                X = flint.arb_mat(M.tolist()).solve(flint.arb_mat(np.hstack([Kp, Kd]).tolist()))
            except ZeroDivisionError:
                continue
            A = flint.acb_mat(2 * n, 2 * n)
            for i in range(n):
                A[i, n + i] = 1
                for j in range(2 * n):
                    A[n + i, j] = -X[i, j]
            try:
                ev = A.eig()
            except ValueError:  # not isolated at this precision
                continue
            if not all(e.real < 0 or e.real > 0 for e in ev):
                continue
            sa = max(float(e.real.mid()) for e in ev)
            # the midpoint's float keeps the proved sign (never rounds to +-0)
            return max(sa, 5e-324) if any(e.real > 0 for e in ev) else min(sa, -5e-324)
    return None


def exact_abscissa(system: ad.System) -> float:
    sa = ad.spectral_abscissa(system)
    lam = ad.eigenvalues(system)
    if abs(sa) <= 1e-9 * max(1.0, float(np.max(np.abs(lam)))):
        # near zero: the float abscissa cannot be trusted; Arb proves the sign (fast), and
        # 60-digit mpmath decides the rare cases Arb cannot isolate (slow: seconds per system)
        arb = _arb_abscissa(system)
        sa = _mp_abscissa(system) if arb is None else arb
    return sa


def check_sound(system: ad.System) -> dict[str, ad.Certificate]:
    """Every criterion and their "best" (the proofs' own property tests are in
    tests/test_lyapunov.py, tests/test_enclosure.py and their reviews)."""
    certs = {m: ad.certify(system, m) for m in ad.METHODS}
    certs["best"] = ad.certify(system, proofs=False)
    if any(c.certified for c in certs.values()):
        sa = exact_abscissa(system)
        for m, c in certs.items():
            assert not (c.certified and sa >= 0.0), (
                f"{m} certified an unstable system (abscissa {sa:.3e}): {c}"
            )
    for c in certs.values():
        assert not (c.certified and c.inconclusive)
        if c.certified:
            assert c.margin > 0.0 and c.applicable
            if c.proof is None:  # a criterion: certified implies ratio < 1
                assert c.ratio < 1.0
    return certs


@settings(max_examples=2000)
@given(systems)
def test_no_certificate_for_unstable_systems(system):
    check_sound(system)


@settings(max_examples=1000)
@given(systems)
def test_damping_weighted_certifies_whatever_shapiro_certifies(system):
    sh = ad.certify(system, "shapiro")
    dw = ad.certify(system, "damping_weighted")
    if sh.certified:
        assert dw.certified
    inv = ad.invariants(system)
    # the theorem behind it: gamma_d <= gamma / beta, up to the estimated rounding errors
    slack = inv.err_gamma_d + (inv.err_gamma + inv.gamma * inv.err_beta / inv.beta) / inv.beta
    assert inv.gamma_d <= inv.gamma / inv.beta + slack


@settings(max_examples=300)
@given(st.integers(0, 2**32 - 1), st.integers(2, 8), st.floats(0.0, 4.0))
def test_certified_fraction_is_not_trivial(seed, n, log_cond):
    """The random families are not degenerate: the certificate and exact verdict vary."""
    sys_in = random_system(seed, n, log_cond, 0.5)
    sys_out = random_system(seed, n, log_cond, 50.0)
    assert ad.certify(sys_in, "damping_weighted").certified
    assert not ad.certify(sys_out, "damping_weighted").certified


def test_both_verdicts_occur_in_the_property_sample():
    """Over a fixed sample, the exact verdict is sometimes 'unstable' and certificates fire."""
    rng = np.random.default_rng(1)
    certified = unstable = uncertified_stable = 0
    for _ in range(400):
        s = random_system(int(rng.integers(2**32)), int(rng.integers(2, 9)),
                          float(rng.uniform(0, 6)), float(rng.choice([0.5, 1.0, 3.0, 20.0])))
        criterion = check_sound(s)["best"]  # the strongest criterion alone
        c = ad.certify(s)  # with the proofs
        stable = ad.is_stable(s)
        certified += criterion.certified
        unstable += not stable
        uncertified_stable += stable and not criterion.certified
        assert c.certified >= criterion.certified  # the proofs only ever add certificates
    assert certified > 50 and unstable > 20 and uncertified_stable > 20


@pytest.mark.parametrize("eps", [1e-15, 1e-13, 1e-11])
def test_near_boundary_is_inconclusive_not_certified(eps):
    """A ratio within the band of 1 is inconclusive; one clearly below 1 is certified."""
    rng = np.random.default_rng(7)
    for seed in rng.integers(0, 2**32, 50):
        for method in ad.METHODS:
            base = random_system(int(seed), 4, 3.0, 1.0)
            unit = base.replace(Kp=base.Ks + base.Ka / np.linalg.norm(base.Ka))
            t_star = ad.certify(unit, method).admissible_scale
            at = unit.replace(Kp=unit.Ks + (1 - eps) * t_star * unit.Ka)
            cert = ad.certify(at, method)
            assert not cert.certified
            assert cert.inconclusive
            inside = unit.replace(Kp=unit.Ks + 0.999 * t_star * unit.Ka)
            assert ad.certify(inside, method).certified


def test_tight_isotropic_boundary_exact_and_criterion_agree():
    """M, Kd, Ks multiples of I: the criteria are exact, so just inside the criterion limit the
    system is barely stable and just outside it is unstable; the verdicts never overlap."""
    d, k = 0.3, 2.0
    t_exact = d * math.sqrt(k)
    for factor in (1 - 1e-6, 1 - 1e-10, 1 - 1e-14, 1.0, 1 + 1e-14, 1 + 1e-10, 1 + 1e-6):
        t = factor * t_exact
        s = ad.System(np.eye(2), d * np.eye(2), np.array([[k, t], [-t, k]]))
        certs = check_sound(s)
        if factor <= 1 - 1e-6:
            assert certs["shapiro"].certified and certs["damping_weighted"].certified
        if abs(factor - 1) < 1e-9:  # the criteria cannot tell; a proof may (check_sound judges)
            assert not any(c.certified for c in certs.values() if c.proof is None)
        if factor >= 1 + 1e-6:
            assert not ad.is_stable(s)


def test_not_applicable_when_ks_indefinite():
    s = ad.System(np.eye(2), np.eye(2), np.array([[1.0, 0.2], [-0.2, -0.5]]))
    for method in ad.METHODS:
        c = ad.certify(s, method)
        assert not c.applicable and not c.certified and not c.inconclusive
        assert c.ratio == math.inf and c.admissible_scale == 0.0
        assert "not positive definite" in c.reason
    best = ad.certify(s)  # the enclosure proves the saddle unstable
    assert not best.certified and best.refuted and best.method == "enclosure"
    # Ks positive semidefinite and singular with Ka = 0: a zero eigenvalue, never certified
    s0 = ad.System(np.eye(2), np.eye(2), np.diag([1.0, 0.0]))
    c0 = ad.certify(s0)
    assert not c0.certified
    assert ad.spectral_abscissa(s0) >= -1e-12


# ------------------------------------------------------------------ regressions from review
def test_kd_indefinite_by_rounding_is_not_certified():
    """Cholesky succeeds on this float Kd, yet its exact LDL^T pivot is negative: the system is
    (barely) unstable. No certificate may rely on Kd > 0 here."""
    Kd = np.array([[7.0, 1.0], [1.0, 1 / 7]])
    s = ad.System(np.eye(2), Kd, np.eye(2))
    for method in (*ad.METHODS, "best"):
        assert not ad.certify(s, method).certified
    s4 = ad.System(np.eye(4), np.block([[np.eye(2), np.zeros((2, 2))], [np.zeros((2, 2)), Kd]]),
                   np.eye(4) + 1e-6 * np.array([[0, 1, 0, 0], [-1, 0, 0, 0], [0] * 4, [0] * 4]))
    assert not ad.certify(s4, "damping_weighted").certified


def test_decay_rate_bound_holds_exactly_after_cancellation():
    """Overdamped scalar mode: Kp - sigma Kd + sigma^2 M cancels; the certified sigma must stay
    below the exact decay rate (roots of m l^2 + d l + k in 50 digits)."""
    d, k = 4.359974389781797, 4.752344169888288
    s = ad.System([[1.0]], [[d]], [[k]])
    dr = ad.decay_rate(s, "best", xtol=1e-12)
    with mpmath.workdps(50):
        md, mk = mpmath.mpf(d), mpmath.mpf(k)
        exact = (-md + mpmath.sqrt(md * md - 4 * mk)) / 2
    assert dr.certified and dr.sigma <= -float(exact)


def test_polytope_vertices_cover_the_rounding_of_k0_plus_x_k():
    from asymdesign.design import AffineFamily, certify_polytope

    J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    c = 0.9994498448071669
    fam = AffineFamily(np.eye(2), np.eye(2), 1e8 * np.eye(2) + c * J, [-1.1 * np.eye(2)])
    # at x = 90909090.001 the exact Kp has a root with Re = +5.2e-10
    assert not certify_polytope(fam, [[0.0], [90909090.001]]).certified
