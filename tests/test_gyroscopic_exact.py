"""Exact-arithmetic gyroscopic criteria (asymdesign.rational): ExactSystem with a nonsymmetric
Kd, the exact Theorem 1 / damping-weighted forms with G, exact Routh–Hurwitz on gyroscopic
systems; unchanged results for G = 0."""

from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest

import asymdesign as ad
from asymdesign.errors import ModelError
from asymdesign.rational import ExactSystem, certify_exact, hurwitz_exact
from asymdesign.rational.certificate import (
    CHECK_DELTA,
)
from helpers.paths import load_benchmark
from helpers.systems import random_mdgkn

J = [[0, 1], [-1, 0]]
METHODS = ("damping_weighted", "shapiro")


def _bench():
    return load_benchmark("bench_gyroscopic")


def _iso(d: F, g: F, k: F, nu: F) -> ExactSystem:
    """M = I, D = d I, G = g J, Ks = k I, N = nu J (exact)."""
    return ExactSystem([[1, 0], [0, 1]], [[d, g], [-g, d]], [[k, nu], [-nu, k]])


def test_exact_system_takes_a_gyroscopic_damping() -> None:
    ex = ExactSystem([[2, 0], [0, 1]], [[1, F(1, 3)], [-F(1, 3), 2]], [[1, 0], [0, 1]])
    assert ex.gyroscopic
    assert ex.D == ((1, 0), (0, 2)) and ex.G == ((0, F(1, 3)), (-F(1, 3), 0))
    sym = ExactSystem([[1, 0], [0, 1]], [[1, F(1, 2)], [F(1, 2), 1]], [[1, 0], [0, 1]])
    assert not sym.gyroscopic and sym.D is sym.Kd
    with pytest.raises(ModelError, match=r"the symmetric part D of Kd is not positive definite"):
        ExactSystem([[1, 0], [0, 1]], [[1, 5], [-1, 0]], [[1, 0], [0, 1]])
    s = random_mdgkn(np.random.default_rng(0), 3)
    ex = ExactSystem.from_system(s)
    assert ex.gyroscopic
    assert ex.Kd == tuple(tuple(F(float(x)) for x in row) for row in np.asarray(s.Kd))
    assert ex.to_system().gyroscopic
    # G given apart: the exact damping is Kd + G itself, not its float sum
    D, G = np.array([[1.0, 1 / 3], [1 / 3, 1.0]]), np.array([[0.0, 0.1], [-0.1, 0.0]])
    item = ad.System(np.eye(2), D, np.eye(2), G=G)
    assert item.damping_rounding is not None
    ex = ExactSystem.from_system(item)
    assert ex.Kd == tuple(tuple(F(float(a)) + F(float(b)) for a, b in zip(r, g, strict=True))
                          for r, g in zip(D, G, strict=True))


def test_exact_routh_hurwitz_on_gyroscopic_systems_agrees_with_the_enclosures() -> None:
    from asymdesign.proofs.enclosures import enclosure

    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(40):
        s = random_mdgkn(rng, int(rng.integers(2, 4)), scale=10 ** rng.uniform(-1, 1))
        enc = enclosure(s)
        if enc.stable is None:
            continue
        assert hurwitz_exact(s).stable == enc.stable
        checked += 1
    assert checked > 30


def test_closed_forms_at_and_beside_the_exact_boundary() -> None:
    """Isotropic systems: gamma_d = nu/d, delta = g; damping-weighted gyroscopic form
    ``gamma_d (gamma_d + delta) < alpha`` decided exactly, also at equality."""
    d, g, nu = F(2), F(1, 2), F(1)
    k_edge = (nu / d) * (nu / d + g)  # = 1/2: exactly on the damping-weighted boundary
    on = certify_exact(_iso(d, g, k_edge, nu), "damping_weighted")
    assert not on.certified
    inside = certify_exact(_iso(d, g, k_edge * (1 + F(1, 10**6)), nu), "damping_weighted")
    assert inside.certified and inside.checks[CHECK_DELTA]
    outside = certify_exact(_iso(d, g, k_edge * (1 - F(1, 10**6)), nu), "damping_weighted")
    assert not outside.certified and outside.criterion_refuted
    # Theorem 1 form: alpha beta^2 - delta gamma beta - gamma^2 > 0 (here equal to the above:
    # gamma / beta = gamma_d for isotropic D)
    assert certify_exact(_iso(d, g, k_edge * (1 + F(1, 10**6)), nu), "shapiro").certified
    assert not certify_exact(_iso(d, g, k_edge, nu), "shapiro").certified


def test_no_gyroscopic_part_gives_the_symmetric_exact_certificates() -> None:
    """G = 0 given apart is no gyroscopic part; the exact verdicts then agree with the float
    criteria wherever these decide."""
    rng = np.random.default_rng(2)
    decided = 0
    for _ in range(12):
        s = random_mdgkn(rng, 3)
        plain = ad.System(s.M, s.D, s.Kp)
        zero = ExactSystem.from_system(ad.System(s.M, s.D, s.Kp, G=np.zeros((3, 3))))
        ex = ExactSystem.from_system(plain)
        assert not ex.gyroscopic and not zero.gyroscopic
        for method in ("damping_weighted", "shapiro"):
            exact = certify_exact(ex, method)
            assert exact == certify_exact(zero, method)
            fl = ad.certify(plain, method=method)
            if not fl.inconclusive:
                decided += 1
                assert exact.certified == fl.certified, (method, exact, fl)
    assert decided > 12


def test_exact_certificates_never_certify_an_unstable_system() -> None:
    """Random MDGKN systems and N scaled to 1 +- 1e-9 .. 1e-3 of the exact boundary (batched
    bisection of benchmarks/bench_gyroscopic.py); the oracle is the exact Routh–Hurwitz test."""
    bench = _bench()
    rng = np.random.default_rng(3)
    systems = []
    for n in (2, 3):
        s = bench.draw(rng, 24, n)
        systems += [ad.System(s["M"][i], s["D"][i] + s["G"][i], s["Ks"][i] + s["N"][i])
                    for i in range(8)]
        t, ok = bench.to_boundary(s, "N")
        for i in np.flatnonzero(ok)[:8]:
            for sgn in (-1.0, 1.0):
                f = 1.0 + sgn * 10.0 ** -int(rng.integers(3, 10))
                systems.append(ad.System(s["M"][i], s["D"][i] + s["G"][i],
                                         s["Ks"][i] + t[i] * f * s["N"][i]))
    assert len(systems) > 40
    certified = 0
    for k, sys_ in enumerate(systems):
        stable = None
        for method in (*METHODS, "best"):
            c = certify_exact(sys_, method, max_refinements=40)
            if c.certified:
                if stable is None:
                    stable = hurwitz_exact(sys_).stable
                assert stable, (k, method, c.reason)
                certified += 1
    assert certified > 10


def test_exact_agrees_with_the_float_criteria_away_from_the_boundary() -> None:
    rng = np.random.default_rng(4)
    agree = 0
    for _ in range(40):
        s = random_mdgkn(rng, int(rng.integers(2, 4)), scale=10 ** rng.uniform(-1, 1))
        for method in METHODS:
            f = ad.certify(s, method)
            ex = certify_exact(s, method)
            if f.certified:
                assert ex.certified, (method, f, ex.reason)
            if ex.certified and abs(f.ratio - 1) > 0.01:
                assert f.certified, (method, f, ex.reason)
            if ex.criterion_refuted:
                assert not f.certified
            agree += 1
    assert agree == 80
