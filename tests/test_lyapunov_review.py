"""Adversarial soundness review of the generalized Lyapunov proof (asymdesign.proofs.lyapunov).

Regression tests for the problems found, and a property battery that checks, with an exact
oracle (rational arithmetic, ``fractions.Fraction``), that "certified" implies ``X > 0`` and
``W = -(B^T X A + A^T X B) > 0`` *exactly* for the float ``X`` and the input floats, and, with
python-flint ball arithmetic, that the system is asymptotically stable.
"""

from __future__ import annotations

from fractions import Fraction as Fr

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from asymdesign import System, certify
from asymdesign.criteria import InputUncertainty
from asymdesign.proofs import lyapunov_candidate, lyapunov_proof, prove_lyapunov, residual_matrix
from asymdesign.proofs.lyapunov import diagonal_scaling, symmetrization_errors

flint = pytest.importorskip("flint")

FAST = settings(derandomize=True, deadline=None, max_examples=120,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


# ---------------------------------------------------------------------------------------------
# exact oracle
# ---------------------------------------------------------------------------------------------
def _fr(A):
    return [[Fr(float(x)) for x in row] for row in np.asarray(A, dtype=np.float64)]


def _exact_W(M, Kd, Kp, X):
    """``-(B^T X A + A^T X B)`` in rational arithmetic from the floats."""
    return _exact_W_rational(_fr(M), _fr(Kd), _fr(Kp), _fr(X))


def _exact_pd(S) -> bool:
    """Exact positive definiteness of a symmetric rational matrix (all pivots of Gaussian
    elimination positive: Sylvester's criterion)."""
    S = [list(r) for r in S]
    m = len(S)
    for k in range(m):
        p = S[k][k]
        if p <= 0:
            return False
        for i in range(k + 1, m):
            f = S[i][k] / p
            if f:
                for j in range(k, m):
                    S[i][j] -= f * S[k][j]
    return True


def _fq(x):
    f = Fr(float(x))
    return flint.fmpq(f.numerator, f.denominator)


def _ball_stable(M, Kd, Kp, prec: int = 800) -> str:
    """``"stable"``/``"unstable"``/``"unknown"`` from an arb enclosure of the eigenvalues of
    ``[[0, I], [-M^-1 Kp, -M^-1 Kd]]`` (exact rationals from the floats)."""
    n = np.shape(M)[0]
    old = flint.ctx.prec
    flint.ctx.prec = prec
    try:
        q = lambda A: flint.fmpq_mat([[_fq(x) for x in r] for r in np.asarray(A)])  # noqa: E731
        Minv = q(M).inv()
        b1, b2 = -(Minv * q(Kp)), -(Minv * q(Kd))
        rows = [[0] * n + [1 if i == j else 0 for j in range(n)] for i in range(n)]
        rows += [[b1[i, j] for j in range(n)] + [b2[i, j] for j in range(n)] for i in range(n)]
        F = flint.acb_mat(flint.fmpq_mat(rows))
        try:
            ev = F.eig()
        except Exception:
            return "unknown"
        re = [e.real for e in ev]
        if all(r < 0 for r in re):
            return "stable"
        if any(r > 0 for r in re):
            return "unstable"
        return "unknown"
    finally:
        flint.ctx.prec = old


def _assert_sound(M, Kd, Kp, X, stored=None):
    """``X > 0``, ``W > 0`` exactly, and the system stable (also with the stored matrices)."""
    X = 0.5 * (np.asarray(X) + np.asarray(X).T)
    assert _exact_pd(_fr(X)), "certified, but X is not positive definite"
    assert _exact_pd(_exact_W(M, Kd, Kp, X)), "certified, but the true W is not > 0"
    assert _ball_stable(M, Kd, Kp) != "unstable"
    if stored is not None:
        assert _ball_stable(*stored) != "unstable", "certified, but the stored system is unstable"


# ---------------------------------------------------------------------------------------------
# regressions
# ---------------------------------------------------------------------------------------------
def _unstable_1dof():
    """``p'' + p' - 0.01 p = 0`` (an eigenvalue near +0.0099) and an ``X > 0`` whose ``W`` has
    a positive diagonal but is indefinite."""
    return np.eye(1), np.eye(1), np.array([[-0.01]]), np.array([[1.0, -0.1], [-0.1, 1.0]])


@pytest.mark.parametrize("rtol", [-0.5, -1.0, -2.0, -np.inf, np.nan, np.inf])
def test_negative_or_nonfinite_rtol_is_refused(rtol):
    """Finding 1 (false certificate through the public API): ``rtol <= -1`` made ``need =
    rounding (1 + rtol) <= 0``, so the proof 'certified' whenever ``X > 0`` was proved, e.g.
    this unstable system; ``certify`` validated ``rtol`` but ``lyapunov_proof`` and
    ``prove_lyapunov`` did not."""
    M, Kd, Kp, X = _unstable_1dof()
    with pytest.raises(ValueError, match="rtol"):
        prove_lyapunov(M, Kd, Kp, X, rtol=rtol)
    with pytest.raises(ValueError, match="rtol"):
        lyapunov_proof(System(M, Kd, Kp), rtol=rtol, X=X)


def test_unstable_1dof_not_certified_with_valid_rtol():
    M, Kd, Kp, X = _unstable_1dof()
    assert _ball_stable(M, Kd, Kp) == "unstable"
    for rtol in (0.0, 1e-9, 1.0):
        assert not prove_lyapunov(M, Kd, Kp, X, rtol=rtol).certified
    assert not lyapunov_proof(System(M, Kd, Kp)).certified


@pytest.mark.parametrize("s", [1e3, 1e6, 1e10, 1e100, 1e200])
@pytest.mark.parametrize("n", [2, 3])
def test_diagonal_system_with_large_entries_is_certified(s, n):
    """Finding 2 (robustness): ``M = Kd = s I``, ``Kp = s diag(1..n)`` was 'not certified' with
    the reason 'a diagonal entry of W is not positive (the system may be unstable)': the
    subnormal underflow floors of ``E`` could not be scaled down exactly, and ``diagonal_scaling``
    refused. Inexact scalings are now charged ``2^-1073`` per entry instead."""
    system = System(np.eye(n) * s, np.eye(n) * s, np.diag(np.arange(1.0, n + 1) * s))
    proof = lyapunov_proof(system)
    assert proof.certified, proof.reason
    assert certify(system, method="lyapunov").certified


def test_scaled_charges_underflow():
    """``diagonal_scaling`` returns ``fl(D S D)`` and a bound on its error that holds exactly."""
    S = np.array([[3.0, 5e-320, 1e-310], [5e-320, 1.0, -7e-309], [1e-310, -7e-309, 1e300]])
    k = np.array([-1, 0, -500])
    out, err = diagonal_scaling(S, k)
    for i in range(3):
        for j in range(3):
            exact = Fr(float(S[i, j])) * Fr(2) ** int(k[i] + k[j])
            assert abs(exact - Fr(float(out[i, j]))) <= Fr(float(err[i, j]))
    assert err[0, 0] == 0.0 and err[1, 1] == 0.0  # exact entries are not charged
    assert diagonal_scaling(np.array([[1e300]]), np.array([100])) is None  # overflow: no bound
    assert diagonal_scaling(np.array([[np.nan]]), np.array([0])) is None


def test_inexact_scaling_of_x_is_charged_not_trusted():
    """An ``X`` whose scaled off-diagonal underflows: the proof stays sound (exact oracle)."""
    M, Kd, Kp = np.eye(2) * 1e6, np.eye(2) * 1e6, np.diag([1e6, 2e6])
    X = lyapunov_candidate(M, Kd, Kp)
    X[0, 3] = X[3, 0] = 3e-320  # a subnormal entry that scales down inexactly
    proof = prove_lyapunov(M, Kd, Kp, X)
    assert proof.certified, proof.reason
    _assert_sound(M, Kd, Kp, X)


def _exact_lyapunov_X(M, Kd, Kp):
    """``X = B^-T Y B^-1`` with ``F^T Y + Y F = -I``, ``F = B^-1 A``, at 60 digits (mpmath),
    rounded to floats: the best candidate there is for the system exactly as given."""
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 60
    n = M.shape[0]
    m = 2 * n
    B, A = mp.eye(m), mp.zeros(m, m)
    for i in range(n):
        A[i, n + i] = 1
        for j in range(n):
            B[n + i, n + j] = M[i, j]
            A[n + i, j] = -Kp[i, j]
            A[n + i, n + j] = -Kd[i, j]
    Bi = mp.inverse(B)
    F = Bi * A
    K = mp.zeros(m * m, m * m)
    for i in range(m):
        for j in range(m):
            for k in range(m):
                K[i * m + j, k * m + j] += F[k, i]
                K[i * m + j, i * m + k] += F[k, j]
    y = mp.lu_solve(K, mp.matrix([-1 if i == j else 0 for i in range(m) for j in range(m)]))
    Y = mp.matrix(m, m)
    for i in range(m):
        for j in range(m):
            Y[i, j] = y[i * m + j]
    X = Bi.T * Y * Bi
    return np.array([[float(X[i, j]) for j in range(m)] for i in range(m)])


def test_skew_mass_within_tolerance_is_charged():
    """Finding 3 (a certificate for the entered matrices only): ``M`` entered with a skew part
    ``5e-11`` (within ``SYMMETRY_RTOL``) makes a flutter-boundary system stable, while the
    stored, symmetrized ``M = I`` leaves it unstable (abscissa ``+4e-13``; ``exact.compare``
    says unstable). With the exact Lyapunov ``X`` of the entered system the proof certified;
    the criteria charge the removed skew (``System.removed_skew``), the proof did not. It now
    charges ``|stored - entered|`` as errors of ``M`` and ``Kd``."""
    s, a = 5e-11, 1.0 + 1e-12
    M = np.array([[1.0, s], [-s, 1.0]])
    Kd, Kp = np.eye(2), np.array([[1.0, a], [-a, 1.0]])
    system = System(M, Kd, Kp)
    assert _ball_stable(M, Kd, Kp) == "stable"  # as entered
    assert _ball_stable(np.asarray(system.M), Kd, Kp) == "unstable"  # as stored
    X = _exact_lyapunov_X(M, Kd, Kp)
    # the entered system alone is provable from this X (the bare proof, no skew charge) ...
    assert prove_lyapunov(M, Kd, Kp, X).certified
    # ... but the System's certificate must hold for the stored matrices as well
    assert not lyapunov_proof(system, X=X).certified
    assert not certify(system, method="lyapunov").certified
    assert not certify(system).certified


def test_symmetrization_errors_bound_the_difference():
    rng = np.random.default_rng(3)
    G = rng.standard_normal((3, 3))
    M = G @ G.T + 3 * np.eye(3)
    M[0, 1] += 1e-11
    Kd = np.eye(3) + np.triu(np.full((3, 3), 2e-12), 1)
    system = System(M, Kd, np.eye(3))
    E_M, E_Kd = symmetrization_errors(system)
    for E, key in ((E_M, "M"), (E_Kd, "Kd")):
        stored, entered = np.asarray(getattr(system, key)), np.asarray(system.entered(key))
        for i in range(3):
            for j in range(3):
                assert abs(Fr(float(stored[i, j])) - Fr(float(entered[i, j]))) <= Fr(
                    float(E[i, j]))
    assert symmetrization_errors(System(np.eye(2), np.eye(2), np.eye(2))) == (None, None)


def test_marginal_systems_are_never_certified():
    """``Kp`` singular (an eigenvalue 0), ``Kp = 0``, and a follower force exactly at the
    flutter boundary of ``M = I, Kd = I, Kp = I + J`` (eigenvalues ``+-i``... on the axis)."""
    J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    cases = [(np.eye(2), np.eye(2), np.ones((2, 2))),
             (np.eye(2), np.eye(2), np.zeros((2, 2))),
             (np.eye(2), np.eye(2), np.eye(2) + J),
             (np.eye(1), np.full((1, 1), 1e-300), np.eye(1) * 0.0)]
    for M, Kd, Kp in cases:
        system = System(M, Kd, Kp)
        assert not lyapunov_proof(system).certified
        assert not certify(system, method="lyapunov").certified


# ---------------------------------------------------------------------------------------------
# property battery
# ---------------------------------------------------------------------------------------------
@st.composite
def _systems(draw, max_n: int = 3):
    """Small systems of every kind: stiff/soft, heavily/lightly damped, circulatory near the
    flutter boundary on both sides, skew ``M``/``Kd`` within the symmetry tolerance, wide
    power-of-ten scalings."""
    n = draw(st.integers(1, max_n))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)

    def spd(log_cond):
        Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
        S = (Q * np.logspace(0, -log_cond, n)) @ Q.T
        return 0.5 * (S + S.T)

    # the overall scale is wild; the ratios (which set the spread of the spectrum) mostly mild
    sm = 10.0 ** draw(st.integers(-200, 200))
    wide = draw(st.integers(0, 3)) == 0
    sd, sk = (sm * 10.0 ** draw(st.integers(-20, 20) if wide else st.integers(-2, 2))
              for _ in range(2))
    M = spd(draw(st.integers(0, 12))) * sm
    Kd = spd(draw(st.integers(0, 8))) * sd * draw(st.sampled_from([1.0, 1e-6, 1e6]))
    Ks = spd(draw(st.integers(0, 6))) * sk
    shift = draw(st.sampled_from([0.0, 0.0, -1.0, -1.0 + 1e-12, -1.0 - 1e-12]))
    if shift:
        Ks = Ks + shift * np.linalg.eigvalsh(Ks)[0] * np.eye(n)
    R = rng.standard_normal((n, n))
    Ka = (R - R.T) * sk * draw(st.sampled_from([0.0, 0.1, 1.0, 3.0, 10.0]))
    if draw(st.booleans()) and n > 1:  # skew parts within the symmetry tolerance
        Rm = rng.standard_normal((n, n))
        r = np.sqrt(np.diag(M))
        M = M + 1e-11 * (Rm - Rm.T) * np.outer(r, r)
    return M, Kd, Ks + Ka


@FAST
@given(_systems())
def test_certified_implies_exact_definiteness_and_stability(mats):
    M, Kd, Kp = mats
    try:
        system = System(M, Kd, Kp)
    except Exception:
        return
    Me, Kde, Kpe = (np.asarray(system.entered(k)) for k in ("M", "Kd", "Kp"))
    X = lyapunov_candidate(Me, Kde, Kpe) if np.all(np.isfinite(Me)) else None
    proof = lyapunov_proof(system, X=X)
    if proof.certified:
        stored = (np.asarray(system.M), np.asarray(system.Kd), np.asarray(system.Kp))
        _assert_sound(Me, Kde, Kpe, X, stored=stored)
        assert _exact_pd(_exact_W(*stored, 0.5 * (X + X.T)))


@FAST
@given(_systems(max_n=2), st.integers(0, 2**32 - 1),
       st.sampled_from(["perturbed", "random", "scaled", "wrong_system"]))
def test_adversarial_candidates(mats, seed, kind):
    """User-supplied ``X``: a candidate of a nearby (perhaps stable) system, a random SPD
    matrix, a badly scaled one, one for another system. Certified implies exact soundness."""
    M, Kd, Kp = mats
    rng = np.random.default_rng(seed)
    m = 2 * M.shape[0]
    try:
        if kind == "perturbed":
            X = lyapunov_candidate(0.5 * (M + M.T), Kd, Kp * (1.0 + 1e-8 * rng.standard_normal()))
        elif kind == "random":
            G = rng.standard_normal((m, m))
            X = G @ G.T + 1e-3 * np.eye(m)
        elif kind == "scaled":
            d = 2.0 ** rng.integers(-200, 200, m)
            with np.errstate(all="ignore"):
                X = lyapunov_candidate(0.5 * (M + M.T), Kd, Kp) * np.outer(d, d)
        else:
            X = lyapunov_candidate(0.5 * (M + M.T), Kd, -Kp)
    except Exception:
        return
    if not np.all(np.isfinite(X)):
        return
    proof = prove_lyapunov(M, Kd, Kp, X)
    if proof.certified:
        _assert_sound(M, Kd, Kp, X)


@FAST
@given(st.integers(1, 3), st.integers(0, 2**32 - 1), st.sampled_from([0, 1, 2, 3]),
       st.booleans())
def test_residual_bound_is_exact_upper_bound(n, seed, mode, with_errors):
    """``|W_true - fl(W)| <= E`` entrywise, exactly, for every vertex of the error box
    (``E_M``, ``E_Kd``, ``E_Kp``): wild magnitudes, subnormals, cancellation."""
    rng = np.random.default_rng(seed)

    def rnd(shape):
        a = rng.standard_normal(shape)
        if mode == 1:
            a = a * 10.0 ** rng.integers(-150, 150, size=shape)
        elif mode == 2:
            a = a * 10.0 ** rng.integers(-320, -300, size=shape)
        elif mode == 3:
            a = np.round(a * 2**20) / 2**20 * (1 + 2.0**-52 * rng.integers(-4, 5, size=shape))
        return a

    M, Kd, Kp, X = rnd((n, n)), rnd((n, n)), rnd((n, n)), rnd((2 * n, 2 * n))
    X = 0.5 * (X + X.T)
    errs = [np.abs(rnd((n, n))) * 1e-8 if with_errors else None for _ in range(3)]
    W, E = residual_matrix(M, Kd, Kp, X, *errs)
    sign = lambda: rng.choice([-1.0, 1.0], size=(n, n))  # noqa: E731
    vertex = [None if e is None else [[Fr(float(x)) for x in r] for r in e * sign()]
              for e in errs]

    def plus(A, D):
        Af = _fr(A)
        return Af if D is None else [[Af[i][j] + D[i][j] for j in range(n)] for i in range(n)]

    Kd_v, Kp_v, M_v = plus(Kd, vertex[0]), plus(Kp, vertex[1]), plus(M, vertex[2])
    We = _exact_W_rational(M_v, Kd_v, Kp_v, _fr(X))  # exact W at the vertex
    for i in range(2 * n):
        for j in range(2 * n):
            if np.isfinite(E[i, j]):
                assert np.isfinite(W[i, j])
                assert abs(We[i][j] - Fr(float(W[i, j]))) <= Fr(float(E[i, j])), (i, j)


def _exact_W_rational(Mf, Kdf, Kpf, Xf):
    n, m = len(Mf), 2 * len(Mf)
    A = [[Fr(0)] * m for _ in range(m)]
    B = [[Fr(0)] * m for _ in range(m)]
    for i in range(n):
        A[i][n + i] = Fr(1)
        B[i][i] = Fr(1)
        for j in range(n):
            A[n + i][j] = -Kpf[i][j]
            A[n + i][n + j] = -Kdf[i][j]
            B[n + i][n + j] = Mf[i][j]
    XB = [[sum((Xf[i][k] * B[k][j] for k in range(m)), Fr(0)) for j in range(m)]
          for i in range(m)]
    P = [[sum((A[k][i] * XB[k][j] for k in range(m)), Fr(0)) for j in range(m)]
         for i in range(m)]
    return [[-(P[i][j] + P[j][i]) for j in range(m)] for i in range(m)]


@FAST
@given(_systems(max_n=2), st.floats(0.0, 1e-6), st.floats(0.0, 1e-6))
def test_input_error_certificate_holds_at_the_vertices(mats, eks, ekd):
    """A certificate with ``input_error`` must hold for systems within it: check the exact
    ``W`` of the same ``X`` at random sign vertices of the componentwise box."""
    M, Kd, Kp = mats
    try:
        system = System(M, Kd, Kp)
    except Exception:
        return
    scale_k = float(np.max(np.abs(Kp))) or 1.0
    scale_d = float(np.max(np.abs(Kd)))
    err = InputUncertainty(Ks=eks * scale_k, Kd=ekd * scale_d)
    Me, Kde, Kpe = (np.asarray(system.entered(k)) for k in ("M", "Kd", "Kp"))
    X = lyapunov_candidate(Me, Kde, Kpe)
    proof = lyapunov_proof(system, X=X, input_error=err)
    if not proof.certified:
        return
    rng = np.random.default_rng(0)
    n = M.shape[0]
    for _ in range(2):
        dKp = rng.choice([-1.0, 1.0], (n, n)) * err.Ks
        dKd = rng.choice([-1.0, 1.0], (n, n)) * err.Kd
        Kp_v = [[Fr(float(Kpe[i, j])) + Fr(float(dKp[i, j])) for j in range(n)]
                for i in range(n)]
        Kd_v = [[Fr(float(Kde[i, j])) + Fr(float(dKd[i, j])) for j in range(n)]
                for i in range(n)]
        assert _exact_pd(_exact_W_rational(_fr(Me), Kd_v, Kp_v, _fr(0.5 * (X + X.T))))
