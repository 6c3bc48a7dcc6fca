"""The sparse certification path: proved levels, agreement with the dense path, soundness."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

import asymdesign as ad
from asymdesign.criteria import InputUncertainty, invariants, use_sparse_path
from asymdesign.exact import rightmost_eigenvalues
from asymdesign.examples import friction_chain
from asymdesign.sparse import verify_positive_definite


# ---------------------------------------------------------------------------------------------
# random sparse systems
# ---------------------------------------------------------------------------------------------
def banded_spd(rng: np.random.Generator, n: int, band: int, log_cond: float) -> sp.csr_matrix:
    """``D (B B^T + c I) D`` with a random banded ``B`` and a random positive diagonal ``D``."""
    diags = [rng.standard_normal(n - k) for k in range(band + 1)]
    B = sp.diags(diags, [-k for k in range(band + 1)], shape=(n, n))
    A = B @ B.T
    lam_max = float(abs(A).sum(axis=1).max())
    A = A + sp.identity(n) * lam_max * 10.0 ** (-rng.uniform(0.0, log_cond))
    d = sp.diags(10.0 ** rng.uniform(-1.0, 1.0, n))
    A = d @ A @ d
    return sp.csr_matrix(0.5 * (A + A.T))


def banded_skew(rng: np.random.Generator, n: int, band: int) -> sp.csr_matrix:
    U = sp.diags([rng.standard_normal(n - k) for k in range(1, band + 1)],
                 list(range(1, band + 1)), shape=(n, n))
    return sp.csr_matrix(U - U.T)


def random_sparse_system(seed: int, n: int, skew_factor: float,
                         log_cond: float = 3.0) -> ad.System:
    """Skew part scaled to ``skew_factor`` times the (dense) damping-weighted limit."""
    rng = np.random.default_rng(seed)
    M = banded_spd(rng, n, 1, log_cond)
    Kd = banded_spd(rng, n, 2, log_cond)
    Ks = banded_spd(rng, n, 2, log_cond)
    S = banded_skew(rng, n, 2)
    unit = ad.System(M, Kd, Ks + S)
    t = skew_factor * ad.certify(unit, "damping_weighted", path="dense").admissible_scale
    return ad.System(M, Kd, Ks + t * S)


# ---------------------------------------------------------------------------------------------
# verified positive definiteness
# ---------------------------------------------------------------------------------------------
def tridiagonal(n: int, lam_min: float) -> sp.csr_matrix:
    """``tridiag(-1, 2 + s, -1)`` with smallest eigenvalue exactly ``lam_min`` (in reals)."""
    s = lam_min - (2.0 - 2.0 * math.cos(math.pi / (n + 1)))
    return sp.csr_matrix(sp.diags([-np.ones(n - 1), (2.0 + s) * np.ones(n), -np.ones(n - 1)],
                                  [-1, 0, 1]))


@pytest.mark.parametrize("n", [5, 100, 3000])
@pytest.mark.parametrize("lam", [-1e-3, -1e-9, -1e-13, 0.0])
def test_indefinite_or_singular_is_never_proved(n, lam):
    assert not verify_positive_definite(tridiagonal(n, lam)).proved


@pytest.mark.parametrize("n", [5, 100, 3000])
def test_clearly_definite_is_proved(n):
    proof = verify_positive_definite(tridiagonal(n, 1e-3))
    assert proof.proved and proof.bound < proof.tau


def test_badly_scaled_definite_matrix_is_proved():
    rng = np.random.default_rng(1)
    d = sp.diags(10.0 ** rng.uniform(-8, 8, 400))
    A = d @ tridiagonal(400, 1e-2) @ d
    assert verify_positive_definite(A).proved
    assert not verify_positive_definite(d @ tridiagonal(400, -1e-10) @ d).proved


def test_non_positive_diagonal_and_random_indefinite_are_refused():
    A = tridiagonal(50, 1.0).tolil()
    A[3, 3] = 0.0
    assert not verify_positive_definite(A.tocsr()).proved
    rng = np.random.default_rng(2)
    for seed in range(20):
        S = banded_spd(rng, 80, 2, 2.0)
        lam = float(np.linalg.eigvalsh(S.toarray())[0])
        shifted = S - sp.identity(80) * lam * (1.0 + 1e-6)  # smallest eigenvalue < 0
        assert not verify_positive_definite(shifted).proved, seed
        assert verify_positive_definite(S - sp.identity(80) * lam * 0.5).proved, seed


# ---------------------------------------------------------------------------------------------
# agreement with the dense path
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("n", [12, 90])
def test_sparse_and_dense_figures_agree(seed, n):
    system = random_sparse_system(seed, n, 0.7)
    s = invariants(system, path="sparse")
    d = invariants(system, path="dense")
    for key in ("alpha", "beta", "gamma", "gamma_d"):
        a, b = getattr(s, key), getattr(d, key)
        # both carry error bounds and agree within them (checked with 40-digit arithmetic on
        # seed 3, n = 90: the sparse beta was right to 1e-9, the dense one off by 1e-7,
        # inside its own estimate; diagonal scaling makes the sparse proof sharper there)
        assert abs(a - b) <= getattr(s, f"err_{key}") + getattr(d, f"err_{key}"), key
        assert a == pytest.approx(b, rel=1e-3), key
    cs, cd = ad.certify(system, path="sparse"), ad.certify(system, path="dense")
    assert cs.verdict == cd.verdict == "certified"
    assert cs.ratio == pytest.approx(cd.ratio, rel=1e-3)
    assert abs(cs.ratio - cd.ratio) <= (cs.tolerance + cd.tolerance) * cd.ratio


def test_chain_sparse_equals_dense():
    system = friction_chain(300)
    cs, cd = ad.certify(system, path="sparse"), ad.certify(system, path="dense")
    assert cs.verdict == cd.verdict == "certified"
    for key in ("alpha", "beta", "gamma", "gamma_d", "ratio"):
        assert getattr(cs, key) == pytest.approx(getattr(cd, key), rel=1e-8), key


def test_auto_solver_selection():
    big = friction_chain(300)  # n = 600, sparse
    assert use_sparse_path(big)
    assert not use_sparse_path(big, "dense")
    assert not use_sparse_path(friction_chain(20))  # small
    assert not use_sparse_path(friction_chain(300, sparse=False))  # dense input stays dense
    assert use_sparse_path(friction_chain(20, sparse=False), "sparse")
    with pytest.raises(ValueError, match="unknown path"):
        ad.certify(big, path="magic")
    with pytest.warns(DeprecationWarning, match="use path="):  # the former keyword
        assert ad.certify(big, solver="dense") == ad.certify(big, path="dense")


def test_dense_input_on_the_sparse_path():
    dense = friction_chain(40, sparse=False)
    assert ad.certify(dense, path="sparse").ratio == pytest.approx(
        ad.certify(dense, path="dense").ratio, rel=1e-8)


# ---------------------------------------------------------------------------------------------
# soundness
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(150))
def test_sparse_certificate_is_sound(seed):
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.choice([8, 30, 80, 120]))
    factor = float(rng.uniform(0.5, 3.0))
    system = random_sparse_system(seed, n, factor, log_cond=float(rng.uniform(0.0, 5.0)))
    cert = ad.certify(system, path="sparse")
    if cert.certified:
        assert ad.spectral_abscissa(system.dense()) < 0.0
    dense = ad.certify(system, path="dense")
    if dense.ratio > 1.0 + 1e-9:  # the criterion fails: the sparse path must not pass it
        assert not cert.certified


@pytest.mark.parametrize("seed", range(20))
@pytest.mark.parametrize("method", ["shapiro", "damping_weighted"])
@pytest.mark.parametrize("offset", [-1e-13, 0.0, 1e-13, 1e-10])
def test_near_the_boundary_is_never_certified(seed, method, offset):
    """Well-conditioned systems (the dense ratio is accurate to ~1e-14) with Ka scaled so that
    the ratio is 1 + offset: the sparse path must not certify (its band is >= rtol)."""
    rng = np.random.default_rng(seed)
    n = 80 if seed % 2 else 10
    M = sp.csr_matrix(sp.identity(n) * 2.0 + 0.3 * banded_skew(rng, n, 1).multiply(0))
    Kd, Ks = (sp.identity(n) * 3.0 + 0.2 * abs(banded_skew(rng, n, b)) for b in (1, 2))
    Kd, Ks = (sp.csr_matrix(0.5 * (X + X.T)) for X in (Kd, Ks))
    S = banded_skew(rng, n, 2)
    unit = ad.System(M, Kd, Ks + S)
    assert ad.certify(unit, method, path="dense").tolerance < 1e-8
    t = ad.certify(unit, method, path="dense").admissible_scale * (1.0 + offset)
    cert = ad.certify(ad.System(M, Kd, Ks + t * S), method, path="sparse")
    assert not cert.certified
    assert cert.inconclusive or offset > 1e-12


def high_precision_definite(A: np.ndarray) -> bool:
    import mpmath as mp

    with mp.workdps(40):
        try:
            mp.cholesky(mp.matrix(A.tolist()))
        except ValueError:
            return False
    return True


@pytest.mark.parametrize("seed", [3, 7])
def test_proved_levels_hold_in_40_digit_arithmetic(seed):
    """Ill-conditioned systems where the sparse figures are sharper than the dense ones:
    every proved level is checked by an exact-enough Cholesky factorization (mpmath)."""
    from asymdesign.sparse import sparse_figures

    rng = np.random.default_rng(seed)
    n = 40
    M, Kd, Ks = (banded_spd(rng, n, b, 2.0) for b in (1, 2, 2))
    system = ad.System(M, Kd, Ks + 1e-3 * banded_skew(rng, n, 2))
    f = sparse_figures(system.M, system.Kd, sp.csr_matrix(system.Ks), sp.csr_matrix(system.Ka))
    Md, Kdd = M.toarray(), Kd.toarray()
    Kp = system.Kp.toarray()
    Ks_exact, Ka_exact = 0.5 * (Kp + Kp.T), 0.5 * (Kp - Kp.T)  # exact in binary (halving)
    assert high_precision_definite(Ks_exact - f.alpha_level * Md)
    assert high_precision_definite(Kdd - f.beta_level * Md)
    for level, B in ((f.gamma_level, Md), (f.gamma_d_level, Kdd)):
        block = np.block([[level * B, Ka_exact], [Ka_exact.T, level * B]])
        assert high_precision_definite(block)
    # and the opposite sides are not definite: the levels are sharp
    assert not high_precision_definite(Ks_exact - f.alpha_upper * (1 + 1e-9) * Md)
    assert not high_precision_definite(Kdd - f.beta_upper * (1 + 1e-9) * Md)


def test_slightly_inside_is_certified_on_the_sparse_path():
    system = random_sparse_system(5, 90, 1.0 - 1e-5)
    assert ad.certify(system, "damping_weighted", path="sparse").certified


def test_input_error_widens_the_band():
    system = random_sparse_system(3, 90, 0.9)
    assert ad.certify(system, path="sparse").certified
    huge = InputUncertainty(Ks=1e6, Kd=1e6, Ka=1e6)
    cert = ad.certify(system, path="sparse", input_error=huge)
    assert not cert.certified and cert.inconclusive


def test_indefinite_ks_is_not_applicable_on_the_sparse_path():
    rng = np.random.default_rng(9)
    n = 100
    M, Kd = banded_spd(rng, n, 1, 1.0), banded_spd(rng, n, 2, 1.0)
    Ks = banded_spd(rng, n, 2, 1.0)
    lam = np.linalg.eigvalsh(Ks.toarray())
    Ks = Ks - sp.identity(n) * float(np.median(lam))
    system = ad.System(M, Kd, Ks + banded_skew(rng, n, 1))
    cert = ad.certify(system, path="sparse", proofs=False)
    assert not cert.applicable and not cert.certified
    assert cert.alpha < 0 and ad.certify(system, "shapiro", path="dense").alpha < 0


def test_symmetric_stiffness_has_zero_gamma():
    system = friction_chain(200, mu=0.0)
    cert = ad.certify(system, path="sparse")
    assert cert.gamma == 0.0 and cert.gamma_d == 0.0 and cert.certified


# ---------------------------------------------------------------------------------------------
# structure errors
# ---------------------------------------------------------------------------------------------
def test_sparse_structure_errors():
    n = 2500  # above the dense positive-definiteness limit
    good = tridiagonal(n, 1.0)
    bad = good.tolil()
    bad[0, 1] = 5.0
    with pytest.raises(ad.ModelError, match="M is not symmetric"):
        ad.System(bad.tocsr(), good, good)
    singular = tridiagonal(n, 0.0).tolil()
    singular[:, 7] = 0.0
    singular[7, :] = 0.0
    # positive semidefinite and singular: a valid damping matrix without a Cholesky factor
    assert not ad.System(good, singular.tocsr(), good).damping_definite
    with pytest.raises(ad.ModelError, match="Kd is not positive semidefinite"):
        ad.System(good, tridiagonal(n, -1e-3), good)


# ---------------------------------------------------------------------------------------------
# rightmost eigenvalues (an estimate)
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("mu,c_ground", [(0.3, 20.0), (3.0, 0.5)])
def test_rightmost_eigenvalues_match_the_dense_spectrum(mu, c_ground):
    system = friction_chain(150, mu=mu, c_ground=c_ground)
    est = rightmost_eigenvalues(system)
    exact = ad.eigenvalues(system.dense())
    assert est.abscissa == pytest.approx(float(exact.real.max()), rel=1e-8, abs=1e-8)
    assert np.all(est.residuals[:6] < 1e-10)
    for z in est.eigenvalues[:6]:  # every reported eigenvalue is a true eigenvalue
        assert np.min(np.abs(exact - z)) <= 1e-7 * max(1.0, abs(z))
    assert "estimate" in est.note
    assert est.to_dict()["abscissa"] == est.abscissa


def test_rightmost_eigenvalues_with_given_shifts_and_tiny_systems():
    system = ad.examples.two_dof(1.0)
    est = rightmost_eigenvalues(system, shifts=[0.5j])
    assert est.abscissa == pytest.approx(ad.spectral_abscissa(system), abs=1e-10)


def test_decay_rate_on_a_sparse_system_matches_dense():
    # 250 nodes: n = 500, the smallest size that "auto" sends down the sparse path (the dense
    # reference dominates the cost; 300 nodes took twice as long)
    chain = friction_chain(250)
    assert use_sparse_path(chain)
    sparse_rate = ad.decay_rate(chain, "damping_weighted", n_grid=4, xtol=1e-3)
    dense_rate = ad.decay_rate(friction_chain(250, sparse=False), "damping_weighted", n_grid=4,
                               xtol=1e-3)
    assert sparse_rate.certified and dense_rate.certified
    assert sparse_rate.sigma == pytest.approx(dense_rate.sigma, rel=2e-3)
    # the certified rate bounds the exact abscissa
    assert ad.spectral_abscissa(chain.dense()) <= -sparse_rate.sigma


# ---------------------------------------------------------------------------------------------
# regressions found in review (each certified an unstable system or proved an indefinite matrix)
# ---------------------------------------------------------------------------------------------
def test_underflowing_skew_part_is_not_treated_as_zero():
    """Ka^T M^-1 Ka underflows; the exact eigenvalues have Re = +2.5e-171 (unstable)."""
    I2 = sp.identity(2, format="csr")
    system = ad.System(I2, 1e-170 * I2, sp.csr_matrix([[1.0, 1.5e-170], [-1.5e-170, 1.0]]))
    for method in ("shapiro", "damping_weighted", "best"):
        assert not ad.certify(system, method, path="sparse").certified, method


def test_mass_matrix_definiteness_is_proved_on_the_sparse_path():
    """A 3x3 M with an eigenvalue -8.8e-18 that LAPACK's Cholesky accepts (exact abscissa of the
    system is +1e17): the sparse path must not certify (it did when Ka = 0)."""
    Mb = np.array([[1.7505581171442917, -3.785873405117797, 0.2944512986424273],
                   [-3.785873405117797, 8.363895834380816, -1.42788002830004],
                   [0.2944512986424273, -1.42788002830004, 3.5989163276026614]])
    n = 70
    M = sp.block_diag([sp.csr_matrix(Mb), sp.identity(n - 3)], format="csr")
    I = sp.identity(n, format="csr")
    cert = ad.certify(ad.System(M, I, I), path="sparse")
    assert not cert.certified
    assert not verify_positive_definite(sp.csr_matrix(Mb)).proved


def test_huge_entries_do_not_overflow_into_a_certificate():
    I2 = sp.identity(2, format="csr")
    Kp = sp.csr_matrix([[0.85e308, 2e144], [-2e144, 0.85e308]])  # true ratio 1.53
    system = ad.System(0.5 * I2, 1e-10 * I2, Kp)
    for method in ("shapiro", "damping_weighted"):
        assert not ad.certify(system, method, path="sparse").certified


def test_subnormal_schur_complement_is_not_proved():
    """Indefinite (hub Schur complement -0.35 eta) but rounded to a positive pivot."""
    eta = float(np.nextafter(0.0, 1.0))
    a = 2.0 ** -1000
    b = 8.17670816405e-313
    S = np.array([[a, 0, 0, b], [0, a, 0, b], [0, 0, a, b], [b, b, b, 4 * eta]])
    assert not verify_positive_definite(sp.csr_matrix(S)).proved
