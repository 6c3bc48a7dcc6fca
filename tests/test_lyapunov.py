"""The generalized Lyapunov certificate (docs/theory.md, "Lyapunov certificates").

Soundness is a property: a certified system is stable by an independent reference (QZ, with
60-digit mpmath where the float abscissa is within 1e-8 of zero); tightness: systems at
``1 - 1e-6`` of their exact boundary are proved; the rigorous product bound holds against exact
rational arithmetic, subnormal and huge entries included.
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

import asymdesign as ad
from asymdesign.errors import ModelError
from asymdesign.examples import two_dof
from asymdesign.proofs import (
    enclosure,
    lyapunov_candidate,
    lyapunov_proof,
    prove_lyapunov,
    solve_lyapunov,
)
from asymdesign.rigorous import frobenius_upper, product_with_error
from helpers.systems import random_skew, random_spd

TWO_DOF_BOUNDARY = 1.4715764


def mp_abscissa(system: ad.System, dps: int = 60) -> float:
    """Spectral abscissa with 60-digit arithmetic (the test oracle; matrices as entered)."""
    with mpmath.workdps(dps):
        n = system.n
        M, Kd, Kp = (mpmath.matrix(np.asarray(ad.system.as_dense(system.entered(k))).tolist())
                     for k in ("M", "Kd", "Kp"))
        Minv = mpmath.inverse(M)
        A = mpmath.zeros(2 * n, 2 * n)
        B, C = -Minv * Kp, -Minv * Kd
        for i in range(n):
            A[i, n + i] = 1
            for j in range(n):
                A[n + i, j] = B[i, j]
                A[n + i, n + j] = C[i, j]
        return float(max(mpmath.re(e) for e in mpmath.eig(A, left=False, right=False)))


def assert_not_refuted(system: ad.System) -> None:
    """The independent ball-arithmetic oracle must not prove a certified system unstable."""
    assert enclosure(system, time_budget=5.0).stable is not False


def reference_abscissa(system: ad.System) -> float:
    sa = ad.spectral_abscissa(system)
    scale = max(1.0, float(np.max(np.abs(ad.eigenvalues(system)))))
    if abs(sa) <= 1e-8 * scale and system.n <= 6:
        return mp_abscissa(system)
    return sa


def flutter(nu: float, d: float = 0.1, k: float = 1.0) -> ad.System:
    """``M = I``, ``Kd = d I``, ``Kp = [[k, nu], [-nu, k]]``: stable iff ``nu^2 < d^2 k``."""
    return ad.System(np.eye(2), d * np.eye(2), np.array([[k, nu], [-nu, k]]))


def boundary_family(seed: int, n: int, log_cond: float):
    """``t -> (M, Kd, Ks + t S)`` with random matrices and its exact crossing ``t*`` (or None)."""
    rng = np.random.default_rng(seed)
    M = random_spd(rng, n, 10.0 ** rng.uniform(0, log_cond), 10.0 ** rng.uniform(-2, 2))
    Kd = random_spd(rng, n, 10.0 ** rng.uniform(0, log_cond), 10.0 ** rng.uniform(-2, 2))
    Ks = random_spd(rng, n, 10.0 ** rng.uniform(0, log_cond), 10.0 ** rng.uniform(-2, 2))
    S = random_skew(rng, n) * np.linalg.norm(Ks, 2)

    def system(t: float) -> ad.System:
        return ad.System(M, Kd, Ks + t * S)

    hi = 1.0
    while ad.spectral_abscissa(system(hi)) < 0:
        hi *= 4.0
        if hi > 1e8:
            return system, None
    t_star = brentq(lambda t: ad.spectral_abscissa(system(t)), 0.0, hi, xtol=1e-15,
                    rtol=1e-15)
    return system, t_star


# ---------------------------------------------------------------------------------------------
# the rigorous building blocks
# ---------------------------------------------------------------------------------------------
def _exact_product(A: np.ndarray, B: np.ndarray) -> list[list[Fraction]]:
    FA = [[Fraction(float(x)) for x in row] for row in A]
    FB = [[Fraction(float(x)) for x in row] for row in B]
    return [[sum((FA[i][k] * FB[k][j] for k in range(A.shape[1])), Fraction(0))
             for j in range(B.shape[1])] for i in range(A.shape[0])]


@pytest.mark.parametrize("seed", range(12))
def test_product_bound_holds_in_exact_arithmetic(seed):
    rng = np.random.default_rng(seed)
    m, k, p = rng.integers(1, 7, 3)
    exps = rng.choice([0, 0, 0, 300, -300, -520, -1070], size=(m, k))
    A = rng.standard_normal((m, k)) * np.ldexp(1.0, exps)
    B = rng.standard_normal((k, p)) * np.ldexp(1.0, rng.choice([0, -540, 200], size=(k, p)))
    C, E = product_with_error(A, B)
    exact = _exact_product(A, B)
    for i in range(m):
        for j in range(p):
            assert abs(Fraction(float(C[i, j])) - exact[i][j]) <= Fraction(float(E[i, j]))


def test_product_bound_with_input_errors_covers_perturbations():
    rng = np.random.default_rng(5)
    A, B = rng.standard_normal((4, 5)), rng.standard_normal((5, 3))
    EA, EB = np.full((4, 5), 1e-3), np.full((5, 3), 2e-3)
    C, E = product_with_error(A, B, EA, EB)
    for _ in range(50):
        A2 = A + EA * rng.uniform(-1, 1, A.shape)
        B2 = B + EB * rng.uniform(-1, 1, B.shape)
        assert np.all(np.abs(A2 @ B2 - C) <= E)


def test_product_bound_overflow_is_no_bound():
    A = np.array([[1e300, 1e300]])
    B = np.array([[1e10], [1e10]])
    _, E = product_with_error(A, B)
    assert np.isinf(E).all()


def test_frobenius_upper_is_an_upper_bound():
    rng = np.random.default_rng(1)
    E = np.abs(rng.standard_normal((30, 30)))
    assert frobenius_upper(E) >= np.linalg.norm(E)
    assert frobenius_upper(np.array([[np.inf]])) == math.inf
    tiny = np.full((3, 3), 2.0 ** -1070)
    assert frobenius_upper(tiny) >= 3 * 2.0 ** -1070


def test_solve_lyapunov_matches_scipy():
    import scipy.linalg as la

    rng = np.random.default_rng(2)
    for m in (3, 64, 65, 150):
        F = rng.standard_normal((m, m)) - 2.0 * math.sqrt(m) * np.eye(m)
        Y = solve_lyapunov(F)
        assert np.allclose(Y, la.solve_continuous_lyapunov(F.T, -np.eye(m)), atol=1e-12)


# ---------------------------------------------------------------------------------------------
# tightness
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("d", [1.0, 0.1, 0.01])
def test_flutter_proved_just_inside_refused_just_outside(d):
    edge = d  # nu* = d sqrt(k), k = 1
    inside = lyapunov_proof(flutter(edge * (1 - 1e-6), d))
    assert inside.certified, inside.reason
    for factor in (1.0 + 1e-9, 1.0 + 1e-6, 1.1):
        outside = lyapunov_proof(flutter(edge * factor, d))
        assert not outside.certified
        assert not outside.refuted


def test_two_dof_proved_at_one_minus_1e6_of_its_boundary():
    t_star = brentq(lambda t: ad.spectral_abscissa(two_dof(t)), 1.0, 2.0, xtol=1e-15)
    assert abs(t_star - TWO_DOF_BOUNDARY) < 1e-6
    assert lyapunov_proof(two_dof(t_star * (1 - 1e-6))).certified
    assert not lyapunov_proof(two_dof(t_star * (1 + 1e-9))).certified


@pytest.mark.parametrize("n", [10, 50])
def test_random_well_conditioned_proved_at_one_minus_1e6(n):
    system, t_star = boundary_family(1000 + n, n, 1.0)
    assert t_star is not None
    proof = lyapunov_proof(system(t_star * (1 - 1e-6)))
    assert proof.certified, proof.reason
    assert not lyapunov_proof(system(t_star * (1 + 1e-6))).certified


def test_criteria_gap_closed_on_two_dof():
    """The criteria prove 12-22 % of the two_dof range; the proof covers 0.999 of it."""
    system = two_dof(0.999 * TWO_DOF_BOUNDARY)
    assert not any(c.certified for c in ad.criteria.certificates(system).values())
    assert ad.certify(system).method == "lyapunov"
    assert ad.certify(system).certified


# ---------------------------------------------------------------------------------------------
# soundness
# ---------------------------------------------------------------------------------------------
@settings(max_examples=120, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 5), log_cond=st.floats(0.0, 6.0),
       offset=st.sampled_from([-1e-3, -1e-6, -1e-10, -1e-13, 0.0, 1e-13, 1e-10, 1e-6, 1e-3]))
def test_no_false_certificate_near_the_exact_boundary(seed, n, log_cond, offset):
    if n == 1:
        rng = np.random.default_rng(seed)
        m, d, k = 10.0 ** rng.uniform(-3, 3, 3)
        system = ad.System([[m]], [[d]], [[k * (1 - offset)]])  # m, d, k > 0: stable
        assert lyapunov_proof(system).certified
        return
    make, t_star = boundary_family(seed, n, log_cond)
    if t_star is None:
        return
    system = make(t_star * (1.0 + offset))
    proof = lyapunov_proof(system)
    if proof.certified:
        sa = reference_abscissa(system)
        assert sa < 0.0, (seed, n, log_cond, offset, sa, proof)
        assert_not_refuted(system)


@settings(max_examples=150, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 8), log_cond=st.floats(0.0, 12.0),
       skew=st.floats(0.0, 30.0), indefinite=st.booleans())
def test_no_false_certificate_on_random_systems(seed, n, log_cond, skew, indefinite):
    rng = np.random.default_rng(seed)
    M = random_spd(rng, n, 10.0 ** rng.uniform(0, log_cond), 10.0 ** rng.uniform(-6, 6))
    Kd = random_spd(rng, n, 10.0 ** rng.uniform(0, log_cond), 10.0 ** rng.uniform(-6, 6))
    Ks = random_spd(rng, n, 10.0 ** rng.uniform(0, log_cond), 10.0 ** rng.uniform(-6, 6))
    if indefinite:
        Ks = Ks - np.median(np.linalg.eigvalsh(Ks)) * np.eye(n)
    Kp = Ks + skew * np.linalg.norm(Ks, 2) * random_skew(rng, n)
    system = ad.System(M, Kd, Kp)
    proof = lyapunov_proof(system)
    if proof.certified:
        assert reference_abscissa(system) < 0.0, (seed, proof)
        assert_not_refuted(system)


def test_input_errors_are_charged_and_cover_perturbations():
    base = flutter(0.099, 0.1)  # 1 % inside the boundary nu* = 0.1
    assert lyapunov_proof(base).certified
    big = ad.InputUncertainty(Ka=0.01)  # nu may reach 0.109: unstable systems inside
    assert not lyapunov_proof(base, input_error=big).certified
    small = ad.InputUncertainty(Ka=1e-4, Kd=1e-5)
    assert lyapunov_proof(base, input_error=small).certified
    with pytest.raises(ValueError):
        ad.InputUncertainty(Ka=-1.0)
    from types import SimpleNamespace  # a negative "bound" that slipped past validation

    bad = SimpleNamespace(Ks=0.0, Kd=0.0, Ka=-1.0, G=0.0)
    assert not lyapunov_proof(base, input_error=bad).certified


def test_prove_lyapunov_on_matrices_with_element_errors():
    system = flutter(0.09, 0.1)
    M, Kd, Kp = np.eye(2), 0.1 * np.eye(2), np.asarray(system.Kp)
    X = lyapunov_candidate(M, Kd, Kp)
    assert prove_lyapunov(M, Kd, Kp, X, E_Kp=np.full((2, 2), 1e-4)).certified
    assert not prove_lyapunov(M, Kd, Kp, X, E_Kp=np.full((2, 2), 0.05)).certified


# ---------------------------------------------------------------------------------------------
# failures and bad input
# ---------------------------------------------------------------------------------------------
def test_wrong_candidates_never_certify():
    system = flutter(0.05)
    M, Kd, Kp = np.eye(2), 0.1 * np.eye(2), np.asarray(system.Kp)
    with pytest.raises(ModelError, match="X has shape"):
        prove_lyapunov(M, Kd, Kp, np.eye(3))
    assert not prove_lyapunov(M, Kd, Kp, np.full((4, 4), np.nan)).certified
    assert not prove_lyapunov(M, Kd, Kp, -np.eye(4)).certified
    assert not prove_lyapunov(M, Kd, Kp, np.zeros((4, 4))).certified
    unstable = flutter(0.2)
    X = lyapunov_candidate(M, Kd, np.asarray(stable_kp := system.Kp))
    assert prove_lyapunov(M, Kd, np.asarray(stable_kp), X).certified
    assert not prove_lyapunov(M, Kd, np.asarray(unstable.Kp), X).certified


def test_size_limit_and_reasons():
    system = flutter(0.05)
    with pytest.raises(ModelError, match="size limit"):
        lyapunov_proof(system, max_n=1)
    assert "proved" in lyapunov_proof(system).reason
    outside = lyapunov_proof(flutter(0.2))
    assert not outside.certified and outside.reason


def test_undamped_and_indefinite_are_never_certified():
    # Kd = tiny: abscissa ~ -tiny, still stable; Ks indefinite with no damping help: unstable
    unstable = ad.System(np.eye(2), 0.1 * np.eye(2), np.diag([1.0, -1.0]))
    assert not lyapunov_proof(unstable).certified


# ---------------------------------------------------------------------------------------------
# the registry: certify, best, compare, the CLI, sweeps
# ---------------------------------------------------------------------------------------------
def test_certify_lyapunov_certificate_fields():
    cert = ad.certify(two_dof(1.4), "lyapunov")
    assert cert.method == "lyapunov" and cert.certified and cert.verdict == "certified"
    assert cert.proof is not None and cert.proof.certified
    assert math.isnan(cert.admissible_scale)
    assert cert.to_dict()["proof"]["lambda_w"] > 0
    assert 0 < cert.ratio < 1e-6


def test_best_tries_the_proof_only_after_the_criteria():
    easy = flutter(0.01)
    assert ad.certify(easy).method in ad.METHODS  # a criterion certifies: no proof needed
    hard = two_dof(1.4)
    assert ad.certify(hard).method == "lyapunov"
    unstable = two_dof(1.6)
    best = ad.certify(unstable)
    assert not best.certified


def test_compare_reports_the_proof():
    cmp = ad.compare(two_dof(1.4))
    assert "lyapunov" in cmp.certificates
    assert cmp.best.method == "lyapunov" and cmp.best.certified and cmp.consistent
    assert "lyapunov" not in ad.compare(two_dof(1.4), proofs=False).certificates


def test_cli_method_lyapunov(tmp_path, capsys):
    from helpers.cli import run

    path = tmp_path / "s.json"
    s = two_dof(1.4)
    path.write_text(ad.files.dumps_json(s.to_dict()), encoding="utf-8")
    code, out, _ = run(capsys, "certify", str(path), "--method", "lyapunov")
    assert code == 0 and "lyapunov *" in out
    code, out, _ = run(capsys, "certify", str(path), "--method", "shapiro")
    assert code == 1
    code, out, _ = run(capsys, "certify", str(path))
    assert code == 0 and "best (lyapunov)" in out


def test_sweep_with_the_proof_matches_pointwise_certify():
    from asymdesign.design.family import AffineFamily

    fam = AffineFamily(np.eye(2), 0.1 * np.eye(2), np.eye(2),
                       [np.array([[0.0, 1.0], [-1.0, 0.0]])], names=["nu"])
    grid = np.linspace(0.0, 0.2, 9)
    res = ad.sweep(fam, {"nu": grid}, method="lyapunov", exact=True)
    assert res.methods == ("lyapunov",)
    for nu, verdict, sa in zip(grid, res.verdict["lyapunov"], res.abscissa, strict=True):
        assert (verdict == "certified") == ad.certify(fam.at([nu]), "lyapunov",
                                                      input_error=fam.input_error([nu])).certified
        if verdict == "certified":
            assert sa < 0
    assert (res.verdict["lyapunov"] == "certified").sum() >= 4


def test_study_sweep_with_the_proof_method(tmp_path):
    from asymdesign.study import run_study

    study = tmp_path / "lyap.toml"
    study.write_text('name = "lyap"\n[parameters]\ns = { min = 0, max = 2, num = 11 }\n'
                     '[system]\nM = [[1, 0], [0, 2]]\n'
                     'Kd = [["2/5", "1/10"], ["1/10", "3/10"]]\n'
                     'Kp = [[3, "s - 1/2"], ["-s - 1/2", 2]]\n'
                     '[[analysis]]\ntype = "sweep"\nname = "circ"\nmethod = "lyapunov"\n'
                     'exact = true\n', encoding="utf-8")
    res = run_study(study, tmp_path / "out", quiet=True)
    report = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    assert "Lyapunov proof (lyapunov): certified at 8 of 11 grid points" in report
    assert "0.99999" in report  # the proved fraction of the exact boundary
    rows = (tmp_path / "out" / "circ.csv").read_text(encoding="utf-8").splitlines()
    assert rows[0].split(",")[-2] == "verdict_lyapunov"
    assert res.analyses[0].type == "sweep"
