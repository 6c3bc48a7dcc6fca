"""Tests of the exact references in ``asymdesign.exact`` (docs/theory.md, "Exact references").

Everything here is checked against an independent computation: closed forms, python-control's
state-space poles, the residual of the quadratic eigenproblem, or the Lyapunov oracle.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
import scipy.linalg as la
from scipy.optimize import linear_sum_assignment

import asymdesign as ad
from asymdesign.criteria import METHODS
from asymdesign.examples import EXAMPLES, grasp3, two_dof

# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
J2 = np.array([[0.0, 1.0], [-1.0, 0.0]])


def _orthogonal(rng: np.random.Generator, n: int) -> np.ndarray:
    Q, R = np.linalg.qr(rng.standard_normal((n, n)))
    return Q * np.sign(np.diag(R))


def _spd(rng: np.random.Generator, n: int, cond: float, scale: float) -> np.ndarray:
    """SPD matrix with 2-norm condition number exactly ``cond`` (for n > 1) and norm ``scale``."""
    d = np.geomspace(1.0 / cond, 1.0, n) if n > 1 else np.ones(1)
    rng.shuffle(d)
    Q = _orthogonal(rng, n)
    A = (Q * (scale * d)) @ Q.T
    return 0.5 * (A + A.T)


def _skew(rng: np.random.Generator, n: int) -> np.ndarray:
    A = rng.standard_normal((n, n))
    return A - A.T


def random_system(seed: int, n: int, cond_m: float) -> ad.System:
    """A random system with ``cond(M) = cond_m`` and a skew part around the certified limit.

    ``Ks`` is SPD in four cases out of five and indefinite otherwise; the skew scale is drawn
    log-uniformly between 0.3 and 30 times the damping-weighted admissible scale, so stable and
    unstable systems, certified and uncertified ones, all occur.
    """
    rng = np.random.default_rng(seed)
    M = _spd(rng, n, cond_m, 10.0 ** rng.uniform(-1.0, 1.0))
    Kd = _spd(rng, n, 10.0 ** rng.uniform(0.0, 2.0), 10.0 ** rng.uniform(-1.0, 1.0))
    Ks = _spd(rng, n, 10.0 ** rng.uniform(0.0, 2.0), 10.0 ** rng.uniform(-1.0, 1.0))
    if rng.uniform() < 0.2:
        Ks = Ks - rng.uniform(0.2, 1.5) * np.linalg.eigvalsh(Ks)[-1] * np.eye(n)
    S = _skew(rng, n)
    cert = ad.certify(ad.System(M, Kd, Ks + S), "damping_weighted")
    finite = cert.applicable and math.isfinite(cert.admissible_scale)
    base = cert.admissible_scale if finite else 1.0
    t = base * 10.0 ** rng.uniform(-0.5, 1.5)
    return ad.System(M, Kd, Ks + t * S)


def first_order_matrix(system: ad.System) -> np.ndarray:
    """``F = [[0, I], [-M^{-1} Kp, -M^{-1} Kd]]`` by Cholesky solves, independent of the library."""
    n = system.n
    M, Kd, Kp = (np.asarray(X, dtype=float) for X in (system.M, system.Kd, system.Kp))
    factor = la.cho_factor(M, lower=True)
    return np.block([
        [np.zeros((n, n)), np.eye(n)],
        [-la.cho_solve(factor, Kp), -la.cho_solve(factor, Kd)],
    ])


def assert_same_multiset(a: np.ndarray, b: np.ndarray, rtol: float) -> None:
    """``a`` and ``b`` are equal as multisets up to ``rtol * max|lambda|``.

    The elements are paired by an optimal assignment on ``|a_i - b_j|`` (no fragile sort of
    complex numbers with nearly equal real parts).
    """
    a, b = np.asarray(a, dtype=complex), np.asarray(b, dtype=complex)
    assert a.shape == b.shape, f"{a.size} vs {b.size} values"
    if a.size == 0:
        return
    cost = np.abs(a[:, None] - b[None, :])
    rows, cols = linear_sum_assignment(cost)
    scale = max(np.abs(a).max(), np.abs(b).max(), np.finfo(float).tiny)
    worst = cost[rows, cols].max()
    assert worst <= rtol * scale, f"multisets differ by {worst:.3g} (scale {scale:.3g})\n{a}\n{b}"


def quadratic_backward_error(system: ad.System, lam: complex) -> float:
    """``sigma_min(lam^2 M + lam Kd + Kp) / (|lam|^2 ||M|| + |lam| ||Kd|| + ||Kp||)``.

    The normwise backward error of ``lam`` as an eigenvalue of the quadratic (Tisseur 2000);
    it is tiny iff ``det(lam^2 M + lam Kd + Kp) ~ 0`` relative to the size of the matrix.
    """
    M, Kd, Kp = (np.asarray(X, dtype=float) for X in (system.M, system.Kd, system.Kp))
    Q = lam * lam * M + lam * Kd + Kp
    smin = np.linalg.svd(Q, compute_uv=False)[-1]
    nrm = abs(lam) ** 2 * np.linalg.norm(M, 2) + abs(lam) * np.linalg.norm(Kd, 2)
    return float(smin / (nrm + np.linalg.norm(Kp, 2)))


def isotropic(d: float, k: float) -> Callable[[float], ad.System]:
    """``M = I``, ``Kd = d I``, ``Ks = k I``, ``Ka = t J``: roots of ``l^2 + d l + k ± i t``."""

    def family(t: float) -> ad.System:
        return ad.System(np.eye(2), d * np.eye(2), k * np.eye(2) + t * J2)

    return family


CASES = [(n, c) for n in range(1, 9) for c in (1.0, 1e3, 1e6)]


# ---------------------------------------------------------------------------------------------
# the helpers themselves can fail
# ---------------------------------------------------------------------------------------------
def test_multiset_helper_detects_differences():
    a = np.array([1 + 2j, 1 - 2j, -3.0])
    assert_same_multiset(a, a[::-1], 1e-12)
    with pytest.raises(AssertionError):
        assert_same_multiset(a, np.array([1 + 2j, 1 + 2j, -3.0]), 1e-6)
    with pytest.raises(AssertionError):
        assert_same_multiset(a, a[:2], 1e-6)


def test_random_systems_have_requested_mass_condition():
    for n, c in [(5, 1e6), (8, 1e3)]:
        s = random_system(7, n, c)
        assert np.linalg.cond(np.asarray(s.M)) == pytest.approx(c, rel=1e-6)


# ---------------------------------------------------------------------------------------------
# eigenvalues: pencil vs whitened, residual, count
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("n", "cond_m"), CASES)
def test_pencil_and_whitened_eigenvalues_agree(n, cond_m):
    for seed in range(4):
        s = random_system(1000 * n + seed, n, cond_m)
        pencil = ad.eigenvalues(s, "pencil")
        whitened = ad.eigenvalues(s, "whitened")
        assert pencil.shape == whitened.shape == (2 * n,)
        assert np.all(np.isfinite(pencil)) and np.all(np.isfinite(whitened))
        assert_same_multiset(pencil, whitened, 1e-8)
        # sorted by decreasing real part, as documented
        assert np.all(np.diff(pencil.real) <= 0.0)
        assert np.all(np.diff(whitened.real) <= 0.0)
        for lam in np.concatenate([pencil, whitened]):
            assert quadratic_backward_error(s, lam) < 1e-10, (seed, lam)
        scale = np.abs(pencil).max()
        assert ad.spectral_abscissa(s, "pencil") == pencil.real.max()
        assert abs(ad.spectral_abscissa(s, "whitened") - pencil.real.max()) <= 1e-8 * scale


def test_eigenvalues_are_congruence_invariant():
    rng = np.random.default_rng(3)
    for n in (2, 5):
        s = random_system(11 + n, n, 1e3)
        T = rng.standard_normal((n, n)) + 3.0 * np.eye(n)
        assert_same_multiset(ad.eigenvalues(s), ad.eigenvalues(s.congruence(T)), 1e-9)


def test_eigenvalues_unknown_algorithm():
    with pytest.raises(ValueError, match="unknown algorithm"):
        ad.eigenvalues(two_dof(0.0), "qr")
    with pytest.raises(ValueError):
        ad.spectral_abscissa(two_dof(0.0), "companion")


def test_sparse_system_gives_same_eigenvalues():
    import scipy.sparse as sp

    s = random_system(5, 6, 1e2)
    sparse = ad.System(sp.csr_matrix(np.asarray(s.M)), sp.csr_matrix(np.asarray(s.Kd)),
                       sp.csr_matrix(np.asarray(s.Kp)))
    assert sparse.is_sparse
    for method in ("pencil", "whitened"):
        assert_same_multiset(ad.eigenvalues(sparse, method), ad.eigenvalues(s, method), 1e-12)


# ---------------------------------------------------------------------------------------------
# python-control as the "usual tool"
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("n", "cond_m"), CASES[::2])
def test_agrees_with_python_control(n, cond_m):
    control = pytest.importorskip("control")
    for seed in range(3):
        s = random_system(77 + 100 * n + seed, n, cond_m)
        A = first_order_matrix(s)
        B, C, D = np.ones((2 * n, 1)), np.ones((1, 2 * n)), np.zeros((1, 1))
        poles = np.asarray(control.ss(A, B, C, D).poles())
        poles_sp = np.asarray(control.StateSpace(A, B, C, D).poles())
        assert poles.shape == (2 * n,)
        lam = ad.eigenvalues(s)
        scale = np.abs(lam).max()
        assert_same_multiset(lam, poles, 1e-7)
        assert_same_multiset(lam, poles_sp, 1e-7)
        assert abs(ad.spectral_abscissa(s) - poles.real.max()) <= 1e-7 * scale
        assert abs(ad.spectral_abscissa(s, "whitened") - poles.real.max()) <= 1e-7 * scale


# ---------------------------------------------------------------------------------------------
# Lyapunov oracle
# ---------------------------------------------------------------------------------------------
def test_lyapunov_agrees_with_spectral_abscissa():
    seen = {True: 0, False: 0}
    for seed in range(120):
        n = 1 + seed % 8
        s = random_system(5000 + seed, n, 10.0 ** (seed % 7))
        sa = ad.spectral_abscissa(s)
        if abs(sa) <= 1e-6:
            continue
        stable = ad.is_stable(s)
        assert stable == (sa < 0.0)
        res = ad.lyapunov_check(s)
        assert res.stable == stable, (seed, sa, res)
        seen[stable] += 1
        # P solves F^T P + P F = -I: check the reported residual and recompute it independently
        F = first_order_matrix(s)
        assert res.residual <= 1e-12, (seed, res)
        P = la.solve_continuous_lyapunov(F.T, -np.eye(2 * n))
        P = 0.5 * (P + P.T)
        eig = np.linalg.eigvalsh(P)
        assert (eig[0] > 0) == stable
        # the documented rescaling: F' = [[0, I], [-M^-1 Kp / w^2, -M^-1 Kd / w]]
        w = np.sqrt(np.linalg.norm(F[n:, :n], 1))
        Fs = np.block([[np.zeros((n, n)), np.eye(n)], [F[n:, :n] / w**2, F[n:, n:] / w]])
        Ps = la.solve_continuous_lyapunov(Fs.T, -np.eye(2 * n))
        eig_s = np.linalg.eigvalsh(0.5 * (Ps + Ps.T))
        p_norm = max(abs(eig_s[0]), abs(eig_s[-1]))
        assert res.min_eig_P == pytest.approx(eig_s[0], rel=1e-6, abs=1e-9 * p_norm)
        assert res.max_eig_P == pytest.approx(eig_s[-1], rel=1e-6)
        assert res.min_eig_P <= res.max_eig_P
        assert set(res.to_dict()) == {"stable", "min_eig_P", "max_eig_P", "residual"}
    assert seen[True] >= 20 and seen[False] >= 20, seen


def test_lyapunov_is_invariant_under_time_scaling():
    # lambda -> c * lambda: M p'' + c Kd p' + c^2 Kp p has the eigenvalues of the base system
    # times c, so the same stability verdict for every c > 0.
    rng = np.random.default_rng(12)
    Kp0 = np.diag([1.0, 2.0, 3.0, 4.0]) + 0.3 * rng.standard_normal((4, 4))
    base = ad.System(np.eye(4), np.eye(4), Kp0)
    for c in (1e-6, 1.0, 1e3, 1e5, 1e6):
        s = ad.System([[1.0]], [[c]], [[c * c]])  # eigenvalues c * (-1/2 ± i sqrt(3)/2)
        assert ad.is_stable(s)
        assert ad.lyapunov_check(s).stable, c
        scaled = ad.System(np.eye(4), c * np.eye(4), c * c * Kp0)
        assert ad.lyapunov_check(scaled).stable == ad.is_stable(base), c


def test_lyapunov_examples():
    assert ad.lyapunov_check(two_dof(0.0)).stable
    assert not ad.lyapunov_check(two_dof(3.0)).stable
    assert ad.lyapunov_check(grasp3(0.0)).stable
    assert not ad.lyapunov_check(grasp3(1.0)).stable


# ---------------------------------------------------------------------------------------------
# closed forms
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("m", "c", "k"),
    [(1.0, 0.2, 4.0), (2.0, 5.0, 0.5), (0.5, 3.0, 0.5), (3.0, 0.1, -2.0), (1e-3, 0.5, 1e3),
     (1.0, 2.0, 1.0)],  # the last one is critically damped: a double root -1
)
def test_scalar_oscillator(m, c, k):
    s = ad.System([[m]], [[c]], [[k]])
    roots = np.roots([m, c, k])
    # a double root is only determined to about sqrt(eps)
    rtol = 1e-7 if c * c == 4 * m * k else 1e-12
    for method in ("pencil", "whitened"):
        lam = ad.eigenvalues(s, method)
        assert lam.shape == (2,)
        assert_same_multiset(lam, roots, rtol)
    assert ad.spectral_abscissa(s) == pytest.approx(roots.real.max(), rel=rtol, abs=1e-12)
    assert ad.is_stable(s) == (k > 0)  # m, c > 0: stable iff k > 0


@pytest.mark.parametrize(("d", "k", "t"), [(0.7, 2.5, 0.4), (0.7, 2.5, 1.5), (2.0, 0.3, 0.1),
                                           (0.1, 9.0, 0.0), (1.0, 1.0, 1.0)])
def test_isotropic_two_dof_closed_form(d, k, t):
    s = isotropic(d, k)(t)
    roots = np.concatenate([np.roots([1.0, d, k + 1j * t]), np.roots([1.0, d, k - 1j * t])])
    for method in ("pencil", "whitened"):
        assert_same_multiset(ad.eigenvalues(s, method), roots, 1e-10)
    # Re lambda < 0 for all roots <=> t^2 < d^2 k
    if t != d * math.sqrt(k):
        assert ad.is_stable(s) == (t < d * math.sqrt(k))


@pytest.mark.parametrize(("d", "k"), [(0.7, 2.5), (2.0, 0.3), (0.2, 10.0)])
def test_isotropic_boundary_is_exact_and_criteria_are_tight(d, k):
    t_exact = d * math.sqrt(k)
    hi = 3.17 * t_exact  # t_exact is not a grid point
    res = ad.stability_boundary(isotropic(d, k), 0.0, hi, n_grid=31)
    ex = res.exact
    assert ex.found and ex.direction == "loses stability" and ex.stable_at_lo
    assert ex.t == pytest.approx(t_exact, abs=1e-8)
    a, b = ex.bracket
    assert a < t_exact < b and a <= ex.t <= b
    assert np.isclose(b - a, hi / 30)
    assert ad.spectral_abscissa(isotropic(d, k)(a)) < 0 < ad.spectral_abscissa(isotropic(d, k)(b))
    # M, Kd, Ks multiples of I: both criteria are necessary and sufficient
    for m in METHODS:
        lim = res.criteria[m]
        assert not lim.reached_hi
        assert lim.t == pytest.approx(t_exact, rel=1e-8)
        assert lim.t <= ex.t + ex.xtol
        lo_b, hi_b = lim.bracket
        assert lo_b == lim.t and lo_b < hi_b <= lo_b + 1e-9 * max(1.0, lo_b)
        assert ad.certify(isotropic(d, k)(lo_b), m).certified
        assert not ad.certify(isotropic(d, k)(hi_b), m).certified
        assert res.fraction(m) == pytest.approx(1.0, rel=1e-8)


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_criteria_never_exceed_exact_boundary_on_examples(name):
    ex = EXAMPLES[name]
    res = ad.stability_boundary(ex.family, ex.lo, ex.hi)
    crossing = res.exact
    assert crossing.found and crossing.direction == "loses stability"
    a, b = crossing.bracket
    assert a <= crossing.t <= b
    assert ad.spectral_abscissa(ex.family(a)) < 0 < ad.spectral_abscissa(ex.family(b))
    scale = np.abs(ad.eigenvalues(ex.family(crossing.t))).max()
    assert abs(ad.spectral_abscissa(ex.family(crossing.t))) <= 1e-8 * scale
    limits = {m: res.criteria[m] for m in METHODS}
    for m, lim in limits.items():
        assert lim.t is not None, m
        assert ex.lo <= lim.t <= crossing.t, (m, lim.t, crossing.t)
        assert ad.certify(ex.family(lim.t), m).certified
        assert 0.0 < res.fraction(m) <= 1.0
    # the damping-weighted bound is never weaker than Theorem 1 (docs/theory.md, "Certificates")
    assert limits["shapiro"].t <= limits["damping_weighted"].t + 1e-9
    # the serialized form carries the same numbers
    out = res.to_dict()
    assert out["exact"]["t"] == crossing.t and out["exact"]["bracket"] == [a, b]
    assert set(out["criteria"]) == set(METHODS)
    assert out["criteria"]["shapiro"]["fraction_of_exact"] == res.fraction("shapiro")


# ---------------------------------------------------------------------------------------------
# stability_boundary: the other branches and the argument checks
# ---------------------------------------------------------------------------------------------
def test_boundary_when_nothing_crosses():
    d, k = 0.7, 2.5
    hi = 0.5 * d * math.sqrt(k)
    res = ad.stability_boundary(isotropic(d, k), 0.0, hi, n_grid=11)
    assert not res.exact.found
    assert res.exact.direction == "none"
    assert res.exact.t is None and res.exact.bracket is None
    assert res.exact.stable_at_lo
    assert np.all(res.abscissa < 0) and res.grid.shape == (11,) == res.abscissa.shape
    for m in METHODS:
        lim = res.criteria[m]
        assert lim.reached_hi and lim.t == pytest.approx(hi) and lim.bracket is None
        assert res.fraction(m) is None


def _scalar_family(c: float, k0: float):
    return lambda t: ad.System([[1.0]], [[c]], [[k0 + t]])


def test_boundary_gains_stability():
    # x'' + 0.5 x' + (t - 1) x: unstable for t < 1, stable for t > 1
    fam = _scalar_family(0.5, -1.0)
    res = ad.stability_boundary(fam, 0.0, 3.0, n_grid=20)
    ex = res.exact
    assert ex.found and ex.direction == "gains stability" and not ex.stable_at_lo
    assert ex.t == pytest.approx(1.0, abs=1e-9)
    a, b = ex.bracket
    assert a < 1.0 < b
    for m in METHODS:  # not certified at lo: no limit
        assert res.criteria[m].t is None and res.criteria[m].bracket is None
        assert not res.criteria[m].reached_hi
        assert res.fraction(m) is None


def test_boundary_crossing_on_a_grid_point():
    # the grid 0, 1, 2 hits the marginal point t = 1 (Kp = 0) exactly
    res = ad.stability_boundary(_scalar_family(0.5, -1.0), 0.0, 2.0, n_grid=3)
    assert res.exact.found and res.exact.direction == "gains stability"
    assert res.exact.t == pytest.approx(1.0, abs=1e-12)


def test_boundary_stays_unstable():
    res = ad.stability_boundary(_scalar_family(0.5, -1.0), -3.0, 0.5, n_grid=15)
    assert not res.exact.found and res.exact.direction == "none"
    assert not res.exact.stable_at_lo and res.exact.t is None
    assert np.all(res.abscissa > 0)
    assert all(res.criteria[m].t is None for m in METHODS)


def test_boundary_methods_subset():
    res = ad.stability_boundary(two_dof, 0.0, 4.0, methods=("damping_weighted",), n_grid=21)
    assert set(res.criteria) == {"damping_weighted"}
    with pytest.raises(KeyError):
        res.fraction("shapiro")


@pytest.mark.parametrize(
    "kwargs",
    [
        {"lo": 1.0, "hi": 1.0},
        {"lo": 2.0, "hi": 1.0},
        {"lo": 0.0, "hi": math.inf},
        {"lo": math.nan, "hi": 1.0},
        {"lo": 0.0, "hi": 1.0, "n_grid": 1},
        {"lo": 0.0, "hi": 1.0, "n_grid": 0},
        {"lo": 0.0, "hi": 1.0, "methods": ("best",)},
        {"lo": 0.0, "hi": 1.0, "methods": ("shapiro", "nonsense")},
    ],
)
def test_boundary_bad_arguments(kwargs):
    calls = []

    def family(t):
        calls.append(t)
        return two_dof(t)

    with pytest.raises(ValueError):
        ad.stability_boundary(family, **kwargs)
    assert calls == []  # arguments are checked before any work


# ---------------------------------------------------------------------------------------------
# compare
# ---------------------------------------------------------------------------------------------
def test_compare_to_dict_structure():
    cmp = ad.compare(two_dof(0.2))
    out = cmp.to_dict()
    assert set(out) == {"n", "criteria", "proofs", "best", "exact"}
    assert set(out["proofs"]) == {"lyapunov", "enclosure"}
    assert out["n"] == 2
    assert set(out["criteria"]) == {"shapiro", "damping_weighted"}
    assert set(out["exact"]) == {"spectral_abscissa", "stable"}
    assert out["exact"]["spectral_abscissa"] == ad.spectral_abscissa(two_dof(0.2))
    assert out["exact"]["stable"] is True
    for m in METHODS:
        assert out["criteria"][m]["method"] == m
        assert out["criteria"][m] == ad.certify(two_dof(0.2), m).to_dict()
    assert out["best"] == cmp.best.to_dict()
    # at t = 0.2 only the damping-weighted bound certifies (limits 0.18 and 0.32)
    assert not cmp.certificates["shapiro"].certified
    assert cmp.certificates["damping_weighted"].certified
    assert out["best"]["method"] == "damping_weighted"


def test_compare_consistent_on_random_systems():
    counts = {"stable": 0, "unstable": 0, "certified": 0, "uncertified stable": 0}
    for seed in range(150):
        n = 1 + seed % 8
        s = random_system(9000 + seed, n, 10.0 ** (seed % 7))
        cmp = ad.compare(s)
        assert cmp.consistent, (seed, cmp)
        assert cmp.n == n
        assert cmp.spectral_abscissa == ad.spectral_abscissa(s)
        assert cmp.stable == (cmp.spectral_abscissa < 0)
        if any(c.certified for c in cmp.certificates.values()):
            assert cmp.best.certified and cmp.stable
        if any(c.certified for m, c in cmp.certificates.items() if m in ad.METHODS):
            counts["certified"] += 1
        elif cmp.stable:
            counts["uncertified stable"] += 1  # by the criteria (a proof may certify it)
        counts["stable" if cmp.stable else "unstable"] += 1
        # best = a certifying criterion with the smallest ratio, else the first deciding proof
        criteria = [c for m, c in cmp.certificates.items() if m in ad.METHODS]
        if any(c.certified for c in criteria):
            assert cmp.best.method in ad.METHODS
            assert cmp.best.ratio == min(c.ratio for c in criteria if c.certified)
        elif cmp.best.method not in ad.METHODS:
            assert cmp.best.certified or cmp.best.refuted or cmp.best.inconclusive
    # the sample exercises every branch of `consistent`
    assert min(counts.values()) >= 10, counts


def test_consistent_flags_a_false_certificate():
    cmp = ad.compare(two_dof(0.0))
    assert cmp.stable and cmp.consistent
    fake = ad.Comparison(cmp.n, cmp.certificates, cmp.best, 0.1, False)
    assert any(c.certified for c in cmp.certificates.values())
    assert not fake.consistent


def test_pencil_with_badly_scaled_masses_matches_the_whitened_reference():
    """Masses spanning 16 decades: QZ on the raw pencil returned an infinite eigenvalue; the
    equilibrated pencil agrees with the whitened companion and the Lyapunov oracle."""
    s = ad.System(np.diag([1.0, 1e16]), np.diag([1.0, 1e16]),
                  np.array([[1.0, 0.1], [-0.1, 1e16]]))
    lam = ad.eigenvalues(s)
    assert np.all(np.isfinite(lam))
    assert ad.spectral_abscissa(s) == pytest.approx(ad.spectral_abscissa(s, "whitened"),
                                                    rel=1e-9)
    assert ad.is_stable(s) and ad.lyapunov_check(s).stable
