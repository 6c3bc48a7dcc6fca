"""Every layer on the general class ``M p'' + (D + G) p' + (Ks + N) p = 0`` (issue 14, item 1).

The oracles are independent of the code under test: ``numpy.linalg.eigvals`` of the companion
matrix ``[[0, I], [-M^{-1} Kp, -M^{-1} Kd]]`` (formed with ``numpy.linalg.solve``) and, where it
decides, the python-flint enclosure. A certificate or proof that says "stable" for a system
that is unstable is the failure these tests look for; near the boundary only "not certified"
or "inconclusive" are acceptable.
"""

from __future__ import annotations

import numpy as np
import pytest

from asymdesign import System, certify
from asymdesign.criteria import METHODS, min_damping_scale
from asymdesign.criteria.decay import decay_rate
from asymdesign.design import (
    AffineFamily,
    LinearConstraints,
    certify_polytope,
    design_nonlinear,
    exact_optimum,
    max_asymmetry,
    max_parameter,
    min_damping,
)
from asymdesign.errors import ModelError
from asymdesign.exact import (
    abscissa_with_error,
    eigenvalues,
    lyapunov_check,
    spectral_abscissa,
    stability_boundary,
)
from asymdesign.proofs import certify_box, certify_interval, lyapunov_proof
from asymdesign.spectrum import undamped
from asymdesign.sweep import sweep

J = np.array([[0.0, 1.0], [-1.0, 0.0]])


# ---------------------------------------------------------------------------------------------
# oracles and random systems
# ---------------------------------------------------------------------------------------------
def companion_eigs(M, Kd, Kp) -> np.ndarray:
    n = M.shape[0]
    return np.linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)],
                                       [-np.linalg.solve(M, Kp), -np.linalg.solve(M, Kd)]]))


def companion_abscissa(M, Kd, Kp) -> float:
    return float(np.max(companion_eigs(M, Kd, Kp).real))


def spectral_distance(a, b) -> float:
    """Largest distance of a point of either set to the other set (Hausdorff)."""
    d = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def _skew(rng, n, scale=1.0):
    A = rng.standard_normal((n, n)) * scale
    return A - A.T


def _spd(rng, n, shift=0.5):
    A = rng.standard_normal((n, n))
    return A @ A.T / n + shift * np.eye(n)


def random_parts(rng, n, *, semidefinite=False):
    """``M, D, G, Ks, N`` of a random gyroscopic system (``D`` of rank ``n - 1`` when
    ``semidefinite``)."""
    M = _spd(rng, n)
    if semidefinite:
        B = rng.standard_normal((n, n - 1))
        D = B @ B.T / n
    else:
        D = _spd(rng, n, 0.05)
    G = _skew(rng, n, rng.uniform(0.1, 3.0))
    Ks = _spd(rng, n, 1.0)
    N = _skew(rng, n, rng.uniform(0.0, 0.6))
    return M, D, G, Ks, N


def boundary_scale(abscissa, hi=64.0):
    """Smallest ``t`` in ``(0, hi]`` with ``abscissa(t) >= 0`` (bisection), ``None`` if none."""
    grid = np.linspace(0.0, hi, 65)
    vals = [abscissa(t) for t in grid]
    if vals[0] >= 0:
        return None
    for a, b, vb in zip(grid[:-1], grid[1:], vals[1:], strict=True):
        if vb >= 0:
            for _ in range(60):
                m = 0.5 * (a + b)
                a, b = (m, b) if abscissa(m) < 0 else (a, m)
            return b
    return None


def near_boundary_systems(seed, count, n=3, semidefinite=False):
    """Systems ``Ks + t N`` at ``t = t* (1 +- eps)`` around the first crossing ``t*``."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        M, D, G, Ks, N = random_parts(rng, n, semidefinite=semidefinite)
        if not np.any(N):
            continue
        Kd = D + G

        def absc(t, M=M, Kd=Kd, Ks=Ks, N=N):
            return companion_abscissa(M, Kd, Ks + t * N)

        t_star = boundary_scale(absc)
        if t_star is None:
            continue
        for f in (1 - 1e-2, 1 - 1e-6, 1 + 1e-6, 1 + 1e-2):
            out.append((M, Kd, Ks + f * t_star * N))
    return out


def flint_or_skip():
    return pytest.importorskip("flint")


# ---------------------------------------------------------------------------------------------
# exact references
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("semidefinite", [False, True])
def test_exact_references_use_the_full_damping(semidefinite):
    rng = np.random.default_rng(1401 + semidefinite)
    for _ in range(40):
        n = int(rng.integers(2, 6))
        M, D, G, Ks, N = random_parts(rng, n, semidefinite=semidefinite)
        Kd, Kp = D + G, Ks + N
        s = System(M, Kd, Kp)
        assert s.gyroscopic
        ref = companion_eigs(M, Kd, Kp)
        scale = max(1.0, float(np.max(np.abs(ref))))
        for algorithm in ("pencil", "whitened"):
            lam = eigenvalues(s, algorithm)
            assert lam.size == ref.size
            assert spectral_distance(lam, ref) <= 1e-8 * scale
            assert abs(spectral_abscissa(s, algorithm) - np.max(ref.real)) <= 1e-8 * scale
            est = abscissa_with_error(s, algorithm)
            assert abs(est.abscissa - np.max(ref.real)) <= 1e-8 * scale
        assert lyapunov_check(s).stable == (np.max(ref.real) < 0) or \
            abs(np.max(ref.real)) < 1e-6


def test_accurate_path_keeps_the_gyroscopic_part():
    # regression: the double-double whitening symmetrized Kd~, dropping G (-0.05 for -0.00144)
    M, Kd, Kp = np.eye(2), 0.1 * np.eye(2) + 10.0 * J, np.diag([1.0, 2.0])
    s = System(M, Kd, Kp)
    exact = companion_abscissa(M, Kd, Kp)
    est = abscissa_with_error(s)
    assert abs(est.abscissa - exact) <= 1e-12
    assert est.verdict == "stable"
    # an ill-conditioned M sends eigenvalues() through the accurate path too
    rng = np.random.default_rng(7)
    Q, _ = np.linalg.qr(rng.standard_normal((4, 4)))
    M4 = Q @ np.diag([1.0, 1e-3, 1e-6, 1e-9]) @ Q.T
    M4 = 0.5 * (M4 + M4.T)
    D4, G4 = 1e-4 * np.eye(4), _skew(rng, 4, 1e-3)
    K4 = np.diag([1.0, 2.0, 3.0, 4.0])
    s4 = System(M4, D4 + G4, K4)
    a = spectral_abscissa(s4)
    b = abscissa_with_error(s4).abscissa
    assert abs(a - b) <= 1e-6 * max(1.0, abs(b)) + 1e-9


def test_purely_gyroscopic_damping_is_never_asymptotically_stable():
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = int(rng.integers(2, 5))
        M, _, G, Ks, N = random_parts(rng, n)
        s = System(M, G, Ks + N)
        assert s.gyroscopic and undamped(s)
        assert spectral_abscissa(s) >= 0.0
        for m in ("best", "lyapunov"):
            assert not certify(s, m).certified
    assert not undamped(System(np.eye(2), 0.1 * np.eye(2) + J, np.eye(2)))


def test_enclosure_contains_the_reference_abscissa():
    flint_or_skip()
    from asymdesign.proofs import enclosure

    rng = np.random.default_rng(11)
    for k in range(16):
        n = int(rng.integers(2, 5))
        M, D, G, Ks, N = random_parts(rng, n, semidefinite=k % 2 == 1)
        s = System(M, D + G, Ks + N)
        ref = companion_abscissa(M, D + G, Ks + N)
        enc = enclosure(s, time_budget=5.0)
        tol = 1e-9 * max(1.0, abs(ref))
        assert enc.abscissa_lo - tol <= ref <= enc.abscissa_hi + tol
        if enc.stable is not None:
            assert enc.stable == (ref < 0)


# ---------------------------------------------------------------------------------------------
# certificates and proofs never certify an unstable system
# ---------------------------------------------------------------------------------------------
def _check_sound(system, M, Kd, Kp, methods):
    ref = companion_abscissa(M, Kd, Kp)
    scale = max(1.0, float(np.max(np.abs(companion_eigs(M, Kd, Kp)))))
    for m in methods:
        c = certify(system, m)
        if c.certified:
            assert ref < 1e-9 * scale, (m, ref)
            assert not c.refuted
    return ref


@pytest.mark.parametrize("semidefinite", [False, True])
def test_certificates_sound_near_the_boundary(semidefinite):
    cases = near_boundary_systems(20 + semidefinite, 6, semidefinite=semidefinite)
    for M, Kd, Kp in cases:
        s = System(M, Kd, Kp)
        _check_sound(s, M, Kd, Kp, (*METHODS, "lyapunov"))


def test_lyapunov_and_enclosure_agree_on_random_gyroscopic_systems():
    flint_or_skip()
    from asymdesign.proofs import enclosure

    cases = near_boundary_systems(31, 4, n=2) + near_boundary_systems(32, 3, n=3,
                                                                       semidefinite=True)
    rng = np.random.default_rng(33)
    for _ in range(10):  # and systems far from it
        M, D, G, Ks, N = random_parts(rng, 3, semidefinite=bool(rng.integers(2)))
        cases.append((M, D + G, Ks + N))
    certified = 0
    for M, Kd, Kp in cases:
        s = System(M, Kd, Kp)
        proof = lyapunov_proof(s)
        enc = enclosure(s, time_budget=5.0)
        if proof.certified:
            certified += 1
            assert enc.stable is not False, enc.reason
            assert companion_abscissa(M, Kd, Kp) < 0.0
    assert certified >= 5


def test_decay_rate_bounds_the_abscissa():
    rng = np.random.default_rng(41)
    found = 0
    for _ in range(6):
        M, D, G, Ks, N = random_parts(rng, 3)
        s = System(M, D + G, Ks + N)
        dr = decay_rate(s)
        if not dr.certified:
            continue
        found += 1
        assert dr.sigma >= 0.0
        assert dr.sigma <= -companion_abscissa(M, D + G, Ks + N)
        assert dr.certificate.delta > 0.0  # the shifted system keeps G
    assert found >= 2


def test_shifted_moves_the_gyroscopic_part_into_the_stiffness():
    M, D, G = np.eye(2), np.diag([1.0, 1.5]), 0.7 * J
    Kp = np.diag([4.0, 6.0]) + 0.5 * J
    s = System(M, D + G, Kp)
    sigma = 0.2
    sh = s.shifted(sigma)
    assert np.array_equal(np.asarray(sh.G), np.asarray(s.G))
    np.testing.assert_allclose(np.asarray(sh.Ka), 0.5 * J - sigma * G, atol=1e-15)
    assert spectral_distance(eigenvalues(sh), eigenvalues(s) + sigma) <= 1e-12


def test_min_damping_scale_scales_the_whole_damping():
    M = np.eye(2)
    Kd = np.diag([1.0, 1.5]) + 0.7 * J
    Kp = np.diag([4.0, 6.0]) + 1.5 * J
    s = System(M, Kd, Kp)
    for m in ("damping_weighted", "shapiro"):
        d = min_damping_scale(s, m)
        assert 0.0 < d < np.inf
        assert certify(System(M, 1.01 * d * Kd, Kp), m).certified
        assert not certify(System(M, 0.99 * d * Kd, Kp), m).certified
        # the reduced alpha - delta r is invariant: the ratio scales like 1/d
        c1, c3 = certify(s, m), certify(System(M, 3.0 * Kd, Kp), m)
        assert c3.ratio == pytest.approx(c1.ratio / 3.0, rel=1e-9)
        assert c3.delta == pytest.approx(3.0 * c1.delta, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# System operations
# ---------------------------------------------------------------------------------------------
def test_system_round_trips_keep_the_gyroscopic_part():
    import scipy.sparse as sps

    rng = np.random.default_rng(51)
    M, D, G, Ks, N = random_parts(rng, 4)
    Kd, Kp = D + G, Ks + N
    s = System(M, Kd, Kp, name="rotor")
    back = System.from_dict(s.to_dict())
    for key in ("M", "Kd", "Kp"):
        assert np.array_equal(np.asarray(back.entered(key)), np.asarray(s.entered(key)))
    assert back.gyroscopic and back.name == "rotor"
    assert np.array_equal(np.asarray(s.replace(name="x").Kd), np.asarray(s.Kd))
    sp_ = System(sps.csr_matrix(M), sps.csr_matrix(Kd), sps.csr_matrix(Kp))
    assert sp_.gyroscopic
    assert np.array_equal(np.asarray(sp_.dense().Kd), Kd)
    A = s.to_state_space()
    s2 = System.from_first_order(A, M=M)
    assert s2.gyroscopic
    np.testing.assert_allclose(np.asarray(s2.Kd), Kd, rtol=1e-12, atol=1e-12)
    Aw = s.to_state_space(whiten=True)
    assert spectral_distance(np.linalg.eigvals(Aw), eigenvalues(s)) <= 1e-10
    # a skew part given apart is the same system
    s3 = System(M, D, Kp, G=G)
    assert np.array_equal(np.asarray(s3.Kd), np.asarray(System(M, D + G, Kp).Kd))


def test_from_first_order_hint_for_a_bad_gyroscopic_velocity_block():
    Y = -(-np.eye(2) + 3.0 * J)  # Kd = -Y: symmetric part -I, not semidefinite
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.eye(2), Y]])
    with pytest.raises(ModelError, match="velocity block"):
        System.from_first_order(A)


def test_certificates_invariant_under_congruence():
    rng = np.random.default_rng(61)
    for _ in range(6):
        M, D, G, Ks, N = random_parts(rng, 3)
        s = System(M, D + G, Ks + 0.3 * N)
        T = rng.standard_normal((3, 3)) + 3.0 * np.eye(3)
        t = s.congruence(T)
        assert t.gyroscopic
        assert spectral_abscissa(t) == pytest.approx(spectral_abscissa(s), rel=1e-8, abs=1e-10)
        for m in ("shapiro", "damping_weighted"):
            a, b = certify(s, m), certify(t, m)
            assert b.delta == pytest.approx(a.delta, rel=1e-8)
            assert b.ratio == pytest.approx(a.ratio, rel=1e-7)
            if abs(a.ratio - 1.0) > 1e-3:
                assert a.certified == b.certified


# ---------------------------------------------------------------------------------------------
# proofs over parameter sets (the rotor threshold Q0 and speed families)
# ---------------------------------------------------------------------------------------------
def _rotor(omega):
    """``M = I``, bearing damping ``C = diag(0.2, 0)`` (semidefinite), ``Kd = C + omega J``,
    ``Kp(q) = diag(1, 1.5) + q J`` (cross-coupled stiffness ``q``)."""
    return AffineFamily(np.eye(2), np.diag([0.2, 0.0]) + omega * J, np.diag([1.0, 1.5]), [J],
                        names=["q"])


def _check_pieces(family, pieces, samples=7):
    """Every sampled point of every proved piece is stable by the companion oracle."""
    for a, b in pieces:
        for x in np.linspace(a, b, samples):
            s = family.at([x])
            assert companion_abscissa(np.asarray(s.M), np.asarray(s.Kd), np.asarray(s.Kp)) < 0


def test_certify_interval_cross_coupled_threshold_with_semidefinite_gyroscopic_damping():
    fam = _rotor(0.5)
    assert not fam.at([0.0]).damping_definite and fam.at([0.0]).gyroscopic
    proof = certify_interval(fam, 0.0, 0.3)
    boundary = stability_boundary(fam, 0.0, 0.3, n_grid=31, methods=())
    q0 = boundary.exact.t
    assert boundary.exact.direction == "loses stability"
    assert proof.proved_upto is not None
    assert proof.proved_upto <= q0
    assert proof.proved_upto > 0.99 * q0  # the proof reaches close to the exact threshold
    _check_pieces(fam, proof.pieces)
    assert boundary.proved_upto == proof.proved_upto
    # no speed: the system is not stable at all (the second mode is undamped)
    assert certify_interval(_rotor(0.0), 0.0, 0.1).proved_upto is None


def test_certify_interval_in_the_speed():
    # Kd(Omega) = C + Omega J varies: the damping direction D = [J]
    fam = AffineFamily(np.eye(2), np.diag([0.2, 0.0]), np.diag([1.0, 1.5]) + 0.02 * J,
                       [np.zeros((2, 2))], names=["Omega"], D=[J])
    assert fam.varying_damping and fam.skew_damping
    assert fam.input_error([1.0]).G > 0.0
    proof = certify_interval(fam, 0.1, 3.0, time_budget=30.0)
    assert proof.pieces
    _check_pieces(fam, proof.pieces)


def test_certify_box_speed_and_cross_coupling():
    fam = AffineFamily(np.eye(2), np.diag([0.2, 0.0]), np.diag([1.0, 1.5]),
                       [J, np.zeros((2, 2))], names=["q", "Omega"],
                       D=[np.zeros((2, 2)), J])
    box = certify_box(fam, [(0.0, 0.1), (0.2, 2.0)], max_pieces=60)
    assert box.pieces
    for piece in box.pieces:
        for q in np.linspace(*piece[0], 4):
            for om in np.linspace(*piece[1], 4):
                s = fam.at([q, om])
                assert companion_abscissa(np.asarray(s.M), np.asarray(s.Kd),
                                          np.asarray(s.Kp)) < 0


@pytest.mark.parametrize("seed", [71, 72, 73])
def test_random_gyroscopic_families_proved_pieces_are_stable(seed):
    rng = np.random.default_rng(seed)
    n = 2 + seed % 2
    M, D, G, Ks, N = random_parts(rng, n, semidefinite=seed == 72)
    if not np.any(N):
        N = _skew(rng, n, 0.3)
    fam = AffineFamily(M, D + G, Ks, [N], names=["t"])
    t_star = boundary_scale(lambda t: companion_abscissa(M, D + G, Ks + t * N), hi=16.0)
    hi = 1.5 * t_star if t_star is not None else 4.0
    proof = certify_interval(fam, 0.0, hi, max_pieces=400, time_budget=20.0)
    if t_star is not None and proof.proved_upto is not None:
        assert proof.proved_upto <= t_star * (1 + 1e-9)
    _check_pieces(fam, proof.pieces, samples=5)


# ---------------------------------------------------------------------------------------------
# designs
# ---------------------------------------------------------------------------------------------
def _gyro_family(omega):
    return AffineFamily(np.eye(2), np.diag([1.0, 1.5]) + omega * J, np.diag([4.0, 6.0]), [J],
                        names=["q"])


@pytest.mark.parametrize("method", ["damping_weighted", "shapiro"])
def test_max_parameter_designs_with_the_gyroscopic_part(method):
    box = LinearConstraints.box([0.0], None)
    plain = max_parameter(_gyro_family(0.0), [1.0], box, method=method, exact=False)
    gyro = max_parameter(_gyro_family(0.5), [1.0], box, method=method, exact=False)
    assert gyro.status == "optimal" and gyro.certificate.certified
    assert gyro.certificate.delta == pytest.approx(0.5)
    # G lowers the certified bound (alpha - delta r): the design did not ignore it
    assert gyro.certified_x[0] < plain.certified_x[0]
    # the convex inner forms in closed form (beta = 1, gamma = q, gamma_d = q / sqrt(1.5),
    # alpha = 4, delta = 0.5): s^2 + delta s = alpha with s = gamma_d, resp. gamma / beta
    g = 1.0 / np.sqrt(1.5) if method == "damping_weighted" else 1.0
    q = (-0.5 * g + np.sqrt((0.5 * g) ** 2 + 16.0 * g * g)) / (2 * g * g)
    assert gyro.x[0] == pytest.approx(q, rel=1e-6)
    fam = _gyro_family(0.5)
    assert spectral_abscissa(fam.at(gyro.certified_x)) < 0
    if method == "damping_weighted":  # here r = min(gamma / beta, gamma_d) = gamma_d: exact
        assert not certify(fam.at(1.01 * gyro.x), method).certified


def test_max_parameter_lyapunov_and_exact_with_gyroscopic_damping():
    fam = _rotor(0.5)
    res = max_parameter(fam, [1.0], LinearConstraints.box([0.0], [0.3]), method="lyapunov",
                        exact=False)
    assert res.certificate is not None and res.certificate.certified
    assert spectral_abscissa(fam.at(res.certified_x)) < 0
    crossing = stability_boundary(fam, 0.0, 0.3, n_grid=31, methods=(), proof=False).exact.t
    assert res.certified_x[0] <= crossing
    with pytest.raises(ModelError, match="semidefinite"):
        max_parameter(fam, [1.0], LinearConstraints.box([0.0], [0.3]))
    ex = exact_optimum(_gyro_family(0.5), [1.0], LinearConstraints.box([0.0], [20.0]),
                       start=[0.0])
    assert ex.x is not None
    assert spectral_abscissa(_gyro_family(0.5).at(ex.x)) <= -1e-9 * 0.5


def test_max_asymmetry_of_a_gyroscopic_system():
    s = System(np.eye(2), np.diag([1.0, 1.5]) + 0.5 * J, np.diag([4.0, 6.0]) + 1.0 * J)
    res = max_asymmetry(s, exact=False)
    assert res.status == "optimal" and res.certificate.certified
    assert res.certificate.delta > 0.0
    t = res.certified_x[0]
    assert certify(s.replace(Kp=np.asarray(s.Ks) + t * np.asarray(s.Ka)),
                   "damping_weighted").certified
    assert t <= certify(s, "damping_weighted").admissible_scale * (1 + 1e-6)


def test_designs_refuse_gyroscopic_damping_they_do_not_support():
    fam = _gyro_family(0.5)
    with pytest.raises(ModelError, match="gyroscopic"):
        certify_polytope(fam, [[0.0], [1.0]])
    with pytest.raises(ModelError, match="gyroscopic"):
        min_damping(np.eye(2), np.diag([4.0, 6.0]) + J, 0.1 * np.eye(2) + 0.5 * J,
                    [np.eye(2)], [1.0])
    with pytest.raises(ModelError, match="gyroscopic"):
        design_nonlinear(fam, "q", [0.0], [5.0], n_starts=1, exact=False)


# ---------------------------------------------------------------------------------------------
# sweeps
# ---------------------------------------------------------------------------------------------
def test_sweep_of_a_varying_damping_uses_it():
    # a symmetric damping that varies with the parameter (was dropped by the sweep adapter)
    fam = AffineFamily(np.eye(2), 0.1 * np.eye(2), np.diag([4.0, 6.0]) + 0.5 * J,
                       [np.zeros((2, 2))], names=["c"], D=[np.eye(2)])
    values = np.linspace(0.0, 2.0, 9)
    res = sweep(fam, {"c": values}, exact=True)
    for i, c in enumerate(values):
        ref = spectral_abscissa(fam.at([c]))
        assert res.abscissa[i] == pytest.approx(ref, rel=1e-9, abs=1e-12)
        if res.certified["best"][i]:
            assert ref < 0


@pytest.mark.parametrize("speed", [False, True])
def test_sweep_of_a_gyroscopic_family_is_sound(speed):
    if speed:  # Kd(Omega) = C + Omega J
        fam = AffineFamily(np.eye(2), np.diag([1.0, 1.5]), np.diag([4.0, 6.0]) + 2.0 * J,
                           [np.zeros((2, 2))], names=["q"], D=[J])
    else:
        fam = _gyro_family(0.5)
    values = np.linspace(0.0, 4.0, 9)
    for method in ("best", "lyapunov"):
        res = sweep(fam, {"q": values}, method=method, exact=True)
        key = "best" if method == "best" else method
        for i, q in enumerate(values):
            if res.certified[key][i]:
                assert spectral_abscissa(fam.at([q])) < 0
