"""Adversarial review of the gyroscopic class M p'' + (D + G) p' + (Ks + N) p = 0 (abe39db).

(a) Regression tests of the three findings of the review (each failed before its fix).
(b) Stress properties that held: a certificate never says "certified" for a system that the
    exact oracle (Routh-Hurwitz in rational arithmetic on the float entries, 2 x 2) proves
    not asymptotically stable.

The sharp family used throughout: ``M = T^T T``, ``D = d M``, ``G = g det(T) J``,
``Ks = k M``, ``N = nu det(T) J`` (``J = [[0, 1], [-1, 0]]``) is congruent to the isotropic
system whose eigenvalues are the roots of ``l^2 + (d +- i g) l + k +- i nu``; with ``g nu < 0``
both criteria are *exact* on it: stable iff ``d^2 k - d |g nu| - nu^2 > 0``.
"""

from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest
import scipy.sparse as sp

import asymdesign as ad

J = np.array([[0.0, 1.0], [-1.0, 0.0]])
CRITERIA = ("shapiro", "damping_weighted")


# ----------------------------------------------------------------------------- exact oracle
def _rational(A) -> list[list[F]]:
    return [[F(float(x)) for x in row] for row in np.asarray(A, dtype=np.float64)]


def rh_stable(M, Kd, Kp) -> bool:
    """Exact: all roots of det(l^2 M + l Kd + Kp) (2 x 2, rational entries) in Re < 0."""
    P = [[[Kp[i][j], Kd[i][j], M[i][j]] for j in range(2)] for i in range(2)]

    def mul(a, b):
        out = [F(0)] * 5
        for i, x in enumerate(a):
            for j, y in enumerate(b):
                out[i + j] += x * y
        return out

    a0, a1, a2, a3, a4 = [x - y for x, y in zip(mul(P[0][0], P[1][1]),
                                                 mul(P[0][1], P[1][0]), strict=True)][::-1]
    return (all(x > 0 for x in (a0, a1, a2, a3, a4))
            and a1 * a2 * a3 - a0 * a3 * a3 - a1 * a1 * a4 > 0)


def float_stable(M, Kd, Kp) -> bool:
    return rh_stable(_rational(M), _rational(Kd), _rational(Kp))


def sharp(d, k, g, nu, T):
    TT = T.T @ T
    det = float(np.linalg.det(T))
    return TT, d * TT + g * det * J, k * TT + nu * det * J


def boundary_nu(d, k, g):
    """nu > 0 on the exact boundary d^2 k - d |g| nu - nu^2 = 0 (criteria exact for g nu < 0)."""
    ag = abs(g)
    return d * (-ag + np.sqrt(ag * ag + 4 * k)) / 2


def never_wrong(system, stable, paths=("dense", "sparse"), methods=CRITERIA, **kw):
    for p in paths:
        for m in methods:
            c = ad.certify(system, method=m, path=p, **kw)
            assert stable or not c.certified, (m, p, c)


# ======================================================================== (a) findings
def test_finding1_G_apart_absorbed_by_rounding_is_not_certified() -> None:
    """Fixed: the rounding of fl(Kd + G) is recovered (TwoSum) and charged."""
    T = np.array([[1.0, 0.5], [0.0, 1.0]])
    TT = T.T @ T
    d, k, g = 1e10, 1.0, -4e-7          # g below half an ulp of Kd[0, 1] = 5e9
    nu = d * np.sqrt(k) * np.sqrt(1 - 2e-7)
    M, Kd, Kp, G = TT, d * TT, k * TT + nu * J, g * J
    # the system as entered, Kd + G in exact arithmetic: unstable
    kd_exact = [[F(float(Kd[i, j])) + F(float(G[i, j])) for j in range(2)] for i in range(2)]
    assert not rh_stable(_rational(M), kd_exact, _rational(Kp))
    s = ad.System(M, Kd, Kp, G=G)
    assert not s.gyroscopic             # G has vanished in fl(Kd + G)
    for method in (*CRITERIA, "best"):
        assert not ad.certify(s, method=method).certified, method


def test_finding2_admissible_scale_of_gyroscopic_system() -> None:
    """Fixed: t* solves q^2 t^2 + delta r t = alpha (alpha_G shrinks as Ka grows)."""
    M, Kd = np.eye(2), np.eye(2) - J     # D = I, G = -J (delta = 1)
    s = ad.System(M, Kd, np.eye(2) + 0.5 * J)
    for method in CRITERIA:
        c = ad.certify(s, method=method)
        assert c.certified
        assert c.admissible_scale == pytest.approx((np.sqrt(5) - 1) / 2 / 0.5, rel=1e-9)
        inside = ad.System(M, Kd, np.eye(2) + 0.95 * c.admissible_scale * 0.5 * J)
        assert float_stable(M, Kd, inside.Kp) and ad.certify(inside, method=method).certified
        beyond = ad.System(M, Kd, np.eye(2) + 1.05 * c.admissible_scale * 0.5 * J)
        assert not ad.certify(beyond, method=method).certified


def test_finding3_max_asymmetry_includes_the_gyroscopic_part() -> None:
    """Fixed on main by the conic form s^2 + delta s < alpha."""
    from asymdesign.design.convex import max_asymmetry

    s = ad.System(np.eye(2), np.eye(2) - J, np.eye(2) + 0.5 * J)
    res = max_asymmetry(s, method="damping_weighted", exact=True)
    t_exact = (np.sqrt(5) - 1) / 2 / 0.5   # 1.2360...
    assert res.exact.x[0] == pytest.approx(t_exact, rel=1e-5)
    assert res.x[0] <= t_exact * (1 + 1e-5), res.x   # a sufficient criterion cannot exceed it


# ========================================================== (b) properties that held
def test_boundary_nudges_random_congruences() -> None:
    """Exact boundary (g nu < 0) nudged by 1e-12..1e-5 relative, random T (cond(M) to 1e12)."""
    rng = np.random.default_rng(20261222)
    n_cert = 0
    for _ in range(25):
        d, k = 10 ** rng.uniform(-4, 4), 10 ** rng.uniform(-4, 4)
        g = -(10 ** rng.uniform(-4, 4)) * np.sqrt(k)
        nu = boundary_nu(d, k, g) * (1 + rng.choice([-1, 1]) * 10 ** rng.uniform(-12, -5))
        if rng.random() < 0.5:
            g, nu = -g, -nu
        T = rng.standard_normal((2, 2)) * 10 ** rng.uniform(-3, 3, (2, 1))
        M, Kd, Kp = sharp(d, k, g, nu, T)
        try:
            s = ad.System(M, Kd, Kp)
        except ad.ModelError:
            continue
        stable = float_stable(M, Kd, Kp)
        for p in ("dense", "sparse"):
            for m in CRITERIA:
                c = ad.certify(s, method=m, path=p)
                assert stable or not c.certified, (m, p, M, Kd, Kp)
                n_cert += c.certified
    assert n_cert > 0


def test_boundary_nudges_extreme_scales() -> None:
    """The same near the boundary, with M scaled by 1e+-300 and time by 1e+-140."""
    rng = np.random.default_rng(7)
    for _ in range(30):
        d, k = 10 ** rng.uniform(-3, 3), 10 ** rng.uniform(-3, 3)
        g = -(10 ** rng.uniform(-3, 3)) * np.sqrt(k)
        nu = boundary_nu(d, k, g) * (1 + rng.choice([-1, 1]) * 10 ** rng.uniform(-12, -6))
        c, t = 10 ** rng.uniform(-300, 300), 10 ** rng.uniform(-140, 140)
        if rng.random() < 0.5:
            c, t = 2.0 ** round(np.log2(c)), 2.0 ** round(np.log2(t))
        M, Kd, Kp = sharp(d, k, g, nu, rng.standard_normal((2, 2)))
        with np.errstate(all="ignore"):
            M, Kd, Kp = M * c, Kd * c * t, Kp * c * t * t
        if not all(np.all(np.isfinite(X)) for X in (M, Kd, Kp)):
            continue
        try:
            s = ad.System(M, Kd, Kp)
        except ad.ModelError:
            continue
        never_wrong(s, float_stable(M, Kd, Kp))


def test_overdamped_skew_within_tolerance_is_charged() -> None:
    """A skew part of Kd just below the symmetry tolerance, amplified by d / sqrt(k) = 1e10."""
    T = np.array([[1.0, 0.5], [0.0, 1.0]])
    TT = T.T @ T
    for d, k, g, marg in ((1e10, 1.0, -0.5, 0.1), (1e10, 1.0, -0.05, 0.01),
                          (1e6, 1.0, -4e-5, 1e-5), (1.0, 1e-12, -4e-11, 1e-5)):
        nu = d * np.sqrt(k) * np.sqrt(1 - marg)
        M, Kd, Kp = TT, d * TT + g * J, k * TT + nu * J
        s = ad.System(M, Kd, Kp)
        assert not s.gyroscopic and s.removed_skew
        assert not float_stable(M, Kd, Kp)
        never_wrong(s, False, methods=(*CRITERIA, "best"))


def test_skew_mass_skew_damping_and_G_apart() -> None:
    """Skew M at the tolerance beside G; Kd skew within tolerance; G given apart (not absorbed)."""
    rng = np.random.default_rng(11)
    for it in range(24):
        d, k = 10 ** rng.uniform(-3, 3), 10 ** rng.uniform(-3, 3)
        g = -(10 ** rng.uniform(-3, 3)) * np.sqrt(k)
        nud = rng.choice([-1, 1]) * 10 ** rng.uniform(-12, -4)
        U, _ = np.linalg.qr(rng.standard_normal((2, 2)))
        V, _ = np.linalg.qr(rng.standard_normal((2, 2)))
        T = U @ np.diag([1.0, 10 ** -rng.uniform(0, 6)]) @ V
        kind = it % 3
        if kind == 1:  # a skew part of Kd within tolerance instead of a G
            M, Kd, Kp = sharp(d, k, 0.0, d * np.sqrt(k) * (1 + nud), T)
            Kd = Kd + 0.99e-10 * np.sqrt(Kd[0, 0] * Kd[1, 1]) * J / 2 * rng.choice([-1, 1])
        else:
            M, Kd, Kp = sharp(d, k, g, boundary_nu(d, k, g) * (1 + nud), T)
        if kind == 0:
            M = M + 0.99e-10 * np.sqrt(M[0, 0] * M[1, 1]) * rng.choice([-1, 1]) * J / 2
        try:
            if kind == 2:
                G = Kd - d * (T.T @ T)
                s = ad.System(M, d * (T.T @ T), Kp, G=G)
                kd_exact = [[F(float((d * (T.T @ T))[i, j])) + F(float(G[i, j]))
                             for j in range(2)] for i in range(2)]
                stable = rh_stable(_rational(M), kd_exact, _rational(Kp))
            else:
                s = ad.System(M, Kd, Kp)
                stable = float_stable(M, Kd, Kp)
        except ad.ModelError:
            continue
        never_wrong(s, stable)


def test_kelvin_tait_chetaev_with_barely_indefinite_stiffness() -> None:
    """N = 0 and G up to 1e300: certified only with D > 0 and Ks > 0 (a Ks indefinite by
    1e-16 relative is never certified, however large G)."""
    rng = np.random.default_rng(5)
    for _ in range(30):
        Q, _ = np.linalg.qr(rng.standard_normal((2, 2)))
        lam = np.array([1.0, rng.choice([-1, 1]) * 10 ** rng.uniform(-16, -2)])
        Ks = (Q * lam) @ Q.T * 10 ** rng.uniform(-5, 5)
        A = rng.standard_normal((2, 2))
        D = A @ A.T + 1e-3 * np.eye(2)
        if rng.random() < 0.3:
            D = D * 10 ** rng.uniform(-8, -3)
        Kd = D + 10 ** rng.uniform(-3, 300) * J
        Kp = Ks + (10 ** rng.uniform(-20, -8) * J if rng.random() < 0.5 else 0 * J)
        try:
            s = ad.System(np.eye(2), Kd, Kp)
        except ad.ModelError:
            continue
        stable = float_stable(np.eye(2), Kd, Kp)
        for p in ("dense", "sparse"):
            for m in CRITERIA:
                try:
                    c = ad.certify(s, method=m, path=p)
                except ad.ModelError:
                    continue
                assert stable or not c.certified, (m, p, Kd, Kp)


def test_gamma_d_never_exceeds_gamma_over_beta() -> None:
    """||R^{-1} N R^{-T}|| <= ||R^{-1} L||^2 ||L^{-1} N L^{-T}|| = gamma / beta: r is gamma_d."""
    rng = np.random.default_rng(3)
    for _ in range(100):
        n = int(rng.integers(2, 6))
        A, B, C = (rng.standard_normal((n, n)) for _ in range(3))
        M = A @ A.T + 0.1 * np.eye(n)
        D = (B @ B.T + 0.01 * np.eye(n)) * 10 ** rng.uniform(-3, 3)
        N = (C - C.T) / 2
        inv = ad.invariants(ad.System(M, D + (C.T - C), np.eye(n) * 5 + N))
        assert inv.gamma_d <= inv.gamma / inv.beta * (1 + 1e-8) + inv.err_gamma_d


def test_batch_takes_gyroscopic_damping_and_does_not_certify_the_counterexample() -> None:
    """The units counterexample (unstable) through certify_batch (it refused a gyroscopic Kd
    before; tests/test_gyroscopic_batch.py has the rest)."""
    Kd = 10 * np.eye(2) - 10 * J
    ref = ad.invariants(ad.System(np.eye(2), Kd, np.eye(2) + 3 * J))
    for stack in (Kd, np.stack([Kd, Kd])):
        for invalid in ("raise", "mark"):
            res = ad.certify_batch(np.eye(2), stack, np.eye(2) + 3 * J, invalid=invalid)
            assert not np.any(res.certified["best"])
            assert res.delta[0] == pytest.approx(ref.delta) and ref.delta == pytest.approx(10)


def test_large_sparse_block_system_near_boundary() -> None:
    """n = 600 (auto path sparse): identical isotropic blocks, nudged 1e-7 / 1e-10 beyond the
    exact boundary: never certified; 1e-4 inside: certified."""
    nb = 300
    d, k, g = 1.3, 0.7, -0.9
    nu0 = boundary_nu(d, k, g)
    for marg, expect in ((-1e-7, False), (-1e-10, False), (1e-4, True)):
        nu = nu0 * (1 - marg)
        blk = (np.eye(2), d * np.eye(2) + g * J, k * np.eye(2) + nu * J)
        M, Kd, Kp = (sp.block_diag([X] * nb, format="csr") for X in blk)
        s = ad.System(M, Kd, Kp)
        stable = float_stable(*blk)
        assert stable == (marg > 0)
        for m in CRITERIA:
            c = ad.certify(s, method=m, proofs=False)
            assert c.certified == expect, (marg, m, c)


def test_decay_rate_of_gyroscopic_system_is_below_exact() -> None:
    """decay_rate (System.shifted moves -sigma G into Kp) never exceeds -spectral abscissa."""
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 50
    T = np.array([[1.0, 0.5], [0.0, 1.0]])
    for d, k, g, marg in ((10.0, 1.0, -3.0, 0.05), (1e3, 1.0, -1e-2, 1e-3)):
        M, Kd, Kp = sharp(d, k, g, boundary_nu(d, k, g) * (1 - marg), T)
        P = [[[F(float(Kp[i, j])), F(float(Kd[i, j])), F(float(M[i, j]))] for j in range(2)]
             for i in range(2)]
        prod = [[F(0)] * 5 for _ in range(2)]
        for (a, b), out in (((P[0][0], P[1][1]), prod[0]), ((P[0][1], P[1][0]), prod[1])):
            for i, x in enumerate(a):
                for j, y in enumerate(b):
                    out[i + j] += x * y
        coef = [mp.mpf(x.numerator) / x.denominator
                for x in [p - q for p, q in zip(*prod, strict=True)][::-1]]
        abscissa = max(mp.re(z) for z in mp.polyroots(coef, maxsteps=400, extraprec=300))
        r = ad.decay_rate(ad.System(M, Kd, Kp), method="best", xtol=1e-12)
        assert r.certified and abscissa <= -r.sigma
