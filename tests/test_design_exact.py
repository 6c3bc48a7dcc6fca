"""Tests of the exact counterparts of design problems (``asymdesign.design.exact``).

References are computed independently of the module under test: ``stability_boundary`` and
``brentq`` for one parameter, the closed form of the isotropic system, dense grids of the exact
stable set evaluated by batched NumPy eigenvalues of the companion matrix (not the QZ pencil the
module uses), and criterion optima from ``asymdesign.certify`` + bisection.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.optimize import brentq

import asymdesign as ad
from asymdesign import examples
from asymdesign.design.exact import (
    METHOD_BRACKET,
    METHOD_DERIVATIVE_FREE,
    METHOD_LIENARD_CHIPART,
    exact_max_scale,
    exact_optimum,
    exact_optimum_nonlinear,
)
from asymdesign.design.family import AffineFamily, LinearConstraints
from asymdesign.design.result import STATUSES
from asymdesign.examples import grasp3, two_dof

J2 = np.array([[0.0, 1.0], [-1.0, 0.0]])
EPS = 1e-9


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def abscissa(system: ad.System) -> float:
    return ad.spectral_abscissa(system)


def grid_abscissa(family: AffineFamily, X: np.ndarray) -> np.ndarray:
    """Spectral abscissa at every row of ``X`` by batched eigenvalues of
    ``[[0, I], [-M^{-1} Kp, -M^{-1} Kd]]`` (an evaluation path independent of the module's QZ)."""
    n = family.n
    Minv = np.linalg.inv(family.M)
    Kp = family.K0[None] + np.einsum("pk,kij->pij", X, np.stack(family.K))
    F = np.zeros((X.shape[0], 2 * n, 2 * n))
    F[:, :n, n:] = np.eye(n)
    F[:, n:, :n] = -Minv @ Kp
    F[:, n:, n:] = -(Minv @ family.Kd)
    return np.linalg.eigvals(F).real.max(axis=1)


def grid_optimum(family: AffineFamily, c: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 n: int, A: np.ndarray | None = None, b: np.ndarray | None = None
                 ) -> tuple[float, float]:
    """Best ``c^T x`` over an ``n x n`` grid of the box that is stable with margin EPS and
    satisfies ``A x <= b``; also returns the grid spacing (max over the axes)."""
    g0, g1 = np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n)
    X = np.stack(np.meshgrid(g0, g1, indexing="ij"), axis=-1).reshape(-1, 2)
    ok = grid_abscissa(family, X) <= -EPS
    if A is not None:
        ok &= np.all(X @ A.T <= b, axis=1)
    assert ok.any()
    h = max(g0[1] - g0[0], g1[1] - g1[0])
    return float(np.max(X[ok] @ c)), float(h)


def criterion_limit(make: Callable[[float], ad.System], hi: float, method: str) -> float:
    """Largest certified ``s`` in ``[0, hi]`` by bisection (``make(0)`` certified)."""
    assert ad.certify(make(0.0), method).certified
    good, bad = 0.0, hi
    assert not ad.certify(make(bad), method).certified
    while bad - good > 1e-12 * max(1.0, bad):
        mid = 0.5 * (good + bad)
        if ad.certify(make(mid), method).certified:
            good = mid
        else:
            bad = mid
    return good


def assert_verified(res, family: AffineFamily, constraints: LinearConstraints | None = None,
                    eps: float = EPS) -> None:
    assert res.x is not None
    assert np.all(np.isfinite(res.x))
    sa = abscissa(family.at(res.x))
    assert sa <= -eps
    assert res.spectral_abscissa == pytest.approx(sa, abs=1e-15)
    if constraints is not None:
        assert constraints.satisfied(np.asarray(res.x))


def two_dof_family() -> AffineFamily:
    """two_dof with x0 the circulatory coefficient and x1 detuning the two stiffnesses."""
    return AffineFamily(examples.TWO_DOF_M, examples.TWO_DOF_KD, examples.TWO_DOF_KS,
                        [J2, np.diag([1.0, -1.0])], names=["t", "detune"])


def grasp_family(n_vars: int = 3) -> AffineFamily:
    """grasp3 with one coupling variable per contact (the first ``n_vars`` contacts; the others
    fixed at coupling 0.1). ``x = (t, t, t)`` reproduces ``grasp3(t)``."""
    M = np.diag([examples.GRASP3_MASS, examples.GRASP3_MASS, examples.GRASP3_INERTIA])
    Kd, K0, dirs = np.zeros((3, 3)), np.zeros((3, 3)), []
    for i, (angle, kn, kt, cn, ct) in enumerate(examples.GRASP3_CONTACTS):
        G = examples.contact_rows(np.deg2rad(angle))
        K0 += G.T @ np.diag([kn, kt]) @ G
        Kd += G.T @ np.diag([cn, ct]) @ G
        coupling = G.T @ np.array([[0.0, 0.0], [kn, 0.0]]) @ G
        if i < n_vars:
            dirs.append(coupling)
        else:
            K0 += 0.1 * coupling
    return AffineFamily(M, Kd, K0, dirs)


def chain4_family() -> AffineFamily:
    """4-DOF chain: x0 circulatory coupling of neighbours, x1 alternating stiffness detuning."""
    M = np.diag([1.0, 2.0, 1.5, 1.0])
    Kd = 0.2 * np.eye(4) + 0.05 * np.ones((4, 4))
    K0 = np.diag([3.0, 2.5, 2.0, 4.0]) - 0.5 * (np.eye(4, k=1) + np.eye(4, k=-1))
    return AffineFamily(M, Kd, K0, [np.eye(4, k=1) - np.eye(4, k=-1), np.diag([1.0, -1, 1, -1])])


# ---------------------------------------------------------------------------------------------
# exact_max_scale
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("family", [two_dof, grasp3], ids=["two_dof", "grasp3"])
def test_max_scale_matches_stability_boundary(family):
    ref = ad.stability_boundary(family, 0.0, 4.0, methods=(), n_grid=201, xtol=1e-13).exact
    assert ref.found and ref.direction == "loses stability"
    res = exact_max_scale(family, 0.0, 4.0, eps=1e-15, xtol=1e-13)
    assert res.status == "optimal" and res.method == METHOD_BRACKET
    assert res.objective == pytest.approx(ref.t, rel=1e-9)
    # with the default margin: the crossing of abscissa = -eps, by an independent brentq
    res = exact_max_scale(family, 0.0, 4.0)
    t_eps = brentq(lambda t: abscissa(family(t)) + EPS, ref.bracket[0], ref.t, xtol=1e-14)
    assert res.objective == pytest.approx(t_eps, rel=1e-9)
    assert res.objective <= ref.t
    s, u = res.bracket
    assert s == res.objective == res.x[0] and 0.0 < u - s < 1e-10
    assert abscissa(family(s)) <= -EPS < abscissa(family(u))
    assert res.spectral_abscissa == abscissa(family(s))
    assert res.to_dict()["bracket"] == [s, u]


@pytest.mark.parametrize(("d", "k"), [(0.3, 2.0), (1.0, 1.0), (2.5, 0.4)])
@pytest.mark.parametrize("eps", [1e-12, 1e-3])
def test_max_scale_isotropic_closed_form(d, k, eps):
    """M = I, Kd = d I, Ks = k I, Ka = t J: lambda^2 + d lambda + k +- i t = 0. Shifting
    lambda = mu - eps gives mu^2 + (d - 2 eps) mu + (k - d eps + eps^2) +- i t, whose Hurwitz
    boundary is t = d' sqrt(k'): abscissa <= -eps iff t <= (d - 2 eps) sqrt(k - d eps + eps^2)."""
    def family(t: float) -> ad.System:
        return ad.System(np.eye(2), d * np.eye(2), k * np.eye(2) + t * J2)

    t_exact = (d - 2 * eps) * math.sqrt(k - d * eps + eps**2)
    res = exact_max_scale(family, 0.0, 3.0 * d * math.sqrt(k), eps=eps)
    assert res.status == "optimal"
    assert res.objective == pytest.approx(t_exact, rel=1e-9)
    if eps == 1e-12:
        assert res.objective == pytest.approx(d * math.sqrt(k), rel=1e-9)


def test_max_scale_start_and_no_crossing():
    t_star = exact_max_scale(two_dof, 0.0, 4.0).objective
    # start inside the stable range gives the same crossing
    assert exact_max_scale(two_dof, 0.0, 4.0, start=1.0).objective == pytest.approx(
        t_star, rel=1e-12)
    res = exact_max_scale(two_dof, 0.0, 1.2)
    assert res.status == "optimal" and res.objective == 1.2 and res.bracket is None
    assert res.message == "stable up to hi (grid)"
    assert res.spectral_abscissa == abscissa(two_dof(1.2))


def test_max_scale_infeasible_start():
    res = exact_max_scale(two_dof, 0.0, 4.0, start=2.0)
    assert res.status == "infeasible" and res.x is None and math.isnan(res.objective)
    assert res.spectral_abscissa > 0
    # lo itself unstable
    assert exact_max_scale(lambda t: two_dof(t + 2.0), 0.0, 1.0).status == "infeasible"


def test_max_scale_invalid_system_counts_as_unstable():
    """M = diag(1, 1.5 - t) stays stable while positive definite; beyond t = 1.5 the System is
    invalid (ModelError), which the scan treats as unstable."""
    def family(t: float) -> ad.System:
        return ad.System(np.diag([1.0, 1.5 - t]), np.eye(2), np.eye(2))

    res = exact_max_scale(family, 0.0, 2.0)
    assert res.status == "optimal"
    assert res.objective == pytest.approx(1.5, abs=1e-10) and res.objective < 1.5
    assert "invalid" in res.message


def test_max_scale_argument_checks():
    with pytest.raises(ValueError, match="lo < hi"):
        exact_max_scale(two_dof, 1.0, 1.0)
    with pytest.raises(ValueError, match="outside"):
        exact_max_scale(two_dof, 0.0, 1.0, start=2.0)
    with pytest.raises(ValueError, match="n_grid"):
        exact_max_scale(two_dof, 0.0, 1.0, n_grid=1)
    with pytest.raises(ValueError, match="eps"):
        exact_max_scale(two_dof, 0.0, 1.0, eps=-1.0)


def test_max_scale_never_below_criteria():
    for family in (two_dof, grasp3):
        b = ad.stability_boundary(family, 0.0, 4.0, n_grid=81, xtol=1e-10)
        t = exact_max_scale(family, 0.0, 4.0).objective
        for lim in b.criteria.values():
            assert lim.t is not None and lim.t <= t


# ---------------------------------------------------------------------------------------------
# exact_optimum, one variable
# ---------------------------------------------------------------------------------------------
def test_one_variable_both_directions_and_constraints():
    fam = AffineFamily(examples.TWO_DOF_M, examples.TWO_DOF_KD, examples.TWO_DOF_KS, [J2])
    t_star = exact_max_scale(two_dof, 0.0, 4.0).objective
    up = exact_optimum(fam, [2.0], None, start=[0.0])
    assert up.status == "optimal" and up.method == METHOD_BRACKET
    assert up.x[0] == pytest.approx(t_star, rel=1e-10) and up.objective == 2.0 * up.x[0]
    assert up.bracket[0] == up.x[0] < up.bracket[1]
    assert_verified(up, fam)
    # decreasing x: the one-parameter search on s -> two_dof(-s)
    t_neg = exact_max_scale(lambda s: two_dof(-s), 0.0, 4.0).objective
    down = exact_optimum(fam, [-1.0], None, start=[0.5])
    assert down.status == "optimal"
    assert down.x[0] == pytest.approx(-t_neg, rel=1e-10) and down.objective == -down.x[0]
    assert_verified(down, fam)
    # an active bound: x <= 1 (as A x <= b) and as a box
    for cons in (LinearConstraints(np.array([[2.0]]), np.array([2.0])),
                 LinearConstraints.box([-1.0], [1.0])):
        res = exact_optimum(fam, [1.0], cons, start=[0.0])
        assert res.status == "optimal" and res.x[0] == pytest.approx(1.0, abs=1e-15)
        assert res.bracket is None and "bound" in res.message
    # the bound does not bind
    res = exact_optimum(fam, [1.0], LinearConstraints.box([-1.0], [3.0]), start=[0.0])
    assert res.x[0] == pytest.approx(t_star, rel=1e-10)


def test_one_variable_unbounded():
    """Kp = (1 + x) I with Kd = 0.5 I: stable for every x > -1, unbounded above."""
    fam = AffineFamily(np.eye(2), 0.5 * np.eye(2), np.eye(2), [np.eye(2)])
    res = exact_optimum(fam, [1.0], None, start=[0.0], radius=1e3)
    assert res.status == "unbounded" and res.x[0] >= 1e4
    assert "unbounded" in res.message
    assert_verified(res, fam)
    low = exact_optimum(fam, [-1.0], None, start=[0.0])
    assert low.status == "optimal"
    assert low.x[0] == pytest.approx(-1.0, abs=1e-8) and low.x[0] > -1.0


# ---------------------------------------------------------------------------------------------
# exact_optimum, several variables
# ---------------------------------------------------------------------------------------------
TWO_DOF_BOX = LinearConstraints(np.array([[1.0, 2.0]]), np.array([3.0]),
                                np.array([0.0, -1.0]), np.array([4.0, 1.0]))


@pytest.fixture(scope="module")
def two_dof_grid() -> float:
    fam = two_dof_family()
    best, h = grid_optimum(fam, np.array([1.0, 0.0]), TWO_DOF_BOX.lower, TWO_DOF_BOX.upper, 601,
                           TWO_DOF_BOX.A, TWO_DOF_BOX.b)
    return best, h


@pytest.mark.parametrize("method", ["lienard-chipart", "derivative-free"])
def test_two_variables_match_dense_grid(method, two_dof_grid):
    """maximize t s.t. t + 2 detune <= 3, box: the optimum is where the exact boundary meets the
    linear constraint (neither at a box vertex nor on a grid point)."""
    fam = two_dof_family()
    res = exact_optimum(fam, [1.0, 0.0], TWO_DOF_BOX, start=[0.5, 0.0], algorithm=method)
    assert res.status == "optimal"
    assert res.method == {"lienard-chipart": METHOD_LIENARD_CHIPART,
                          "derivative-free": METHOD_DERIVATIVE_FREE}[method]
    assert_verified(res, fam, TWO_DOF_BOX)
    best, h = two_dof_grid
    assert best - 1e-9 <= res.objective <= best + 3 * h
    assert res.x[0] + 2 * res.x[1] == pytest.approx(3.0, abs=1e-6)  # the linear row is active
    assert 0.0 < res.x[1] < 1.0


def test_auto_uses_lienard_chipart_for_small_n_and_agrees_with_cobyla():
    fam = two_dof_family()
    auto = exact_optimum(fam, [1.0, 0.0], TWO_DOF_BOX, start=[0.5, 0.0])
    df = exact_optimum(fam, [1.0, 0.0], TWO_DOF_BOX, start=[0.5, 0.0], algorithm="derivative-free")
    assert auto.method == METHOD_LIENARD_CHIPART
    assert auto.objective == pytest.approx(df.objective, rel=1e-7)


def test_exact_never_below_criterion_optimum():
    """Start from a criterion optimum (certify + bisection along a ray): the exact optimum of
    the same problem is verified, at least as good, and independent of the start."""
    fam = two_dof_family()
    c = np.array([1.0, 0.0])
    ray = np.array([1.0, 0.25])
    results = []
    for method in ad.METHODS:
        s = criterion_limit(lambda s: fam.at(s * ray), 4.0, method)
        x_c = s * ray
        assert TWO_DOF_BOX.satisfied(x_c)
        res = exact_optimum(fam, c, TWO_DOF_BOX, start=x_c)
        assert res.status == "optimal"
        assert_verified(res, fam, TWO_DOF_BOX)
        assert res.objective >= c @ x_c
        results.append(res.objective)
        # along the ray alone, the exact limit is beyond the criterion's
        t_ray = exact_max_scale(lambda s: fam.at(s * ray), 0.0, 4.0).objective
        assert t_ray >= s
    assert results[0] == pytest.approx(results[1], rel=1e-7)


def test_three_variables_grasp():
    """n = 3, three coupling variables: Liénard–Chipart + IPOPT and COBYLA agree; the result
    beats the criterion optimum and the exact limit along the diagonal (grasp3)."""
    fam = grasp_family(3)
    assert np.allclose(fam.Kp([0.3] * 3), grasp3(0.3).Kp, rtol=1e-12, atol=1e-9)
    cons = LinearConstraints.box([0.0] * 3, [2.0] * 3)
    ones = np.ones(3)
    t_c = criterion_limit(lambda t: grasp3(t), 4.0, "damping_weighted")
    t_ray = exact_max_scale(grasp3, 0.0, 4.0).objective
    lc = exact_optimum(fam, ones, cons, start=t_c * ones)
    assert lc.method == METHOD_LIENARD_CHIPART and lc.status == "optimal"
    assert_verified(lc, fam, cons)
    assert lc.objective >= 3 * t_ray >= 3 * t_c
    df = exact_optimum(fam, ones, cons, start=t_c * ones, algorithm="derivative-free")
    assert df.status == "optimal"
    assert_verified(df, fam, cons)
    assert lc.objective == pytest.approx(df.objective, rel=1e-6)


def test_three_dof_two_variables_match_dense_grid():
    fam = grasp_family(2)
    c = np.array([1.0, 1.0])
    lo, hi = np.array([0.0, 0.0]), np.array([2.0, 2.0])
    cons = LinearConstraints.box(lo, hi)
    res = exact_optimum(fam, c, cons, start=[0.1, 0.1])
    assert res.method == METHOD_LIENARD_CHIPART and res.status == "optimal"
    assert_verified(res, fam, cons)
    best, h = grid_optimum(fam, c, lo, hi, 301)
    assert best - 1e-9 <= res.objective <= best + 3 * h


def test_four_dof_derivative_free_matches_dense_grid():
    fam = chain4_family()
    c = np.array([1.0, 0.0])
    cons = LinearConstraints.box([-5.0, -1.0], [5.0, 1.0])
    res = exact_optimum(fam, c, cons, start=[0.0, 0.0])
    assert res.method == METHOD_DERIVATIVE_FREE and res.status == "optimal"
    assert_verified(res, fam, cons)
    assert -1.0 < res.x[1] < 1.0  # interior optimum in the detuning
    best, h = grid_optimum(fam, c, cons.lower, cons.upper, 241)
    assert best - 1e-9 <= res.objective <= best + 3 * h


def test_multivariable_unbounded():
    """Kp = (1 + x0) I + x1 J, Kd = 0.5 I, |x1| <= 0.1: stable for every large x0."""
    fam = AffineFamily(np.eye(2), 0.5 * np.eye(2), np.eye(2), [np.eye(2), J2])
    cons = LinearConstraints.box([-0.5, -0.1], [np.inf, 0.1])
    for method in ("lienard-chipart", "derivative-free"):
        res = exact_optimum(fam, [1.0, 0.0], cons, start=[0.0, 0.0], algorithm=method,
                            radius=1e4)
        assert res.status == "unbounded" and res.objective >= 1e4
        assert "unbounded" in res.message
        assert_verified(res, fam, cons)


def test_bad_starts_and_arguments():
    fam = two_dof_family()
    res = exact_optimum(fam, [1.0, 0.0], TWO_DOF_BOX, start=[3.0, 0.0])  # unstable
    assert res.status != "optimal" and res.status in STATUSES and res.x is None
    assert res.spectral_abscissa > 0
    res = exact_optimum(fam, [1.0, 0.0], TWO_DOF_BOX, start=[0.5, -2.0])  # outside the box
    assert res.status != "optimal" and res.x is None
    zero = exact_optimum(fam, [0.0, 0.0], TWO_DOF_BOX, start=[0.5, 0.0])
    assert zero.status == "optimal" and np.array_equal(zero.x, [0.5, 0.0])
    with pytest.raises(ValueError, match="unknown algorithm"):
        exact_optimum(fam, [1.0, 0.0], None, start=[0.0, 0.0], algorithm="simplex")
    with pytest.raises(ValueError, match="bracket"):
        exact_optimum(fam, [1.0, 0.0], None, start=[0.0, 0.0], algorithm="bracket")
    with pytest.raises(ValueError, match="objective"):
        exact_optimum(fam, [1.0], None, start=[0.0, 0.0])


def test_never_worse_than_an_optimal_start():
    """Started at the optimum itself (a vertex of box and stability boundary), the search
    cannot improve: the start (or a verified point at least as good) comes back."""
    fam = two_dof_family()
    cons = LinearConstraints.box([0.0, -1.0], [4.0, 1.0])
    t1 = exact_max_scale(lambda t: fam.at([t, 1.0]), 0.0, 4.0).objective
    res = exact_optimum(fam, [1.0, 0.0], cons, start=[t1, 1.0])
    assert res.status == "optimal"
    assert res.objective >= t1
    assert res.objective == pytest.approx(t1, rel=1e-9)
    assert_verified(res, fam, cons)


# ---------------------------------------------------------------------------------------------
# general parametrizations
# ---------------------------------------------------------------------------------------------
def test_nonlinear_reparametrized_one_parameter():
    """p -> two_dof(p^3): the optimum is the cube root of the exact boundary."""
    ref = exact_max_scale(two_dof, 0.0, 4.0)
    t_star = ref.objective
    res = exact_optimum_nonlinear(lambda p: two_dof(p[0] ** 3), lambda p: p[0], [0.0], [3.0],
                                  start=[0.1])
    assert res.status == "optimal" and res.method == METHOD_DERIVATIVE_FREE
    assert res.x[0] ** 3 < ref.bracket[1]  # below the first unstable point found
    assert res.x[0] == pytest.approx(t_star ** (1.0 / 3.0), rel=1e-7)
    assert abscissa(two_dof(res.x[0] ** 3)) <= -EPS


def _rotated(p: np.ndarray) -> ad.System:
    c, s = math.cos(p[1]), math.sin(p[1])
    R = np.array([[c, -s], [s, c]])
    return ad.System(examples.TWO_DOF_M, examples.TWO_DOF_KD,
                     R @ examples.TWO_DOF_KS @ R.T + p[0] * J2)


def test_nonlinear_two_parameters_match_grid():
    """Stiffness principal axes rotated by phi (nonlinear in phi), circulatory t: max t."""
    lb, ub = np.array([0.0, -math.pi / 2]), np.array([5.0, math.pi / 2])
    res = exact_optimum_nonlinear(_rotated, lambda p: p[0], lb, ub, start=[0.5, 0.0])
    assert res.status == "optimal"
    assert abscissa(_rotated(res.x)) <= -EPS
    assert np.all(res.x >= lb) and np.all(res.x <= ub)
    # reference: for each phi on a grid, the exact one-parameter limit in t
    phis = np.linspace(lb[1], ub[1], 121)
    limits = [exact_max_scale(lambda t, ph=ph: _rotated(np.array([t, ph])), 0.0, 5.0,
                              n_grid=51).objective for ph in phis]
    k = int(np.argmax(limits))
    assert 0 < k < len(phis) - 1  # an interior optimum in phi
    assert res.objective >= limits[k] - 1e-9
    assert res.objective <= limits[k] + 0.05 * (ub[0] - lb[0])


def test_nonlinear_bad_start_and_invalid_systems():
    res = exact_optimum_nonlinear(_rotated, lambda p: p[0], [0.0, -1.0], [5.0, 1.0],
                                  start=[4.0, 0.0])
    assert res.status != "optimal" and res.x is None

    def make(p: np.ndarray) -> ad.System:  # invalid (M not positive definite) beyond p = 1.5
        return ad.System(np.diag([1.0, 1.5 - p[0]]), np.eye(2), np.eye(2))

    res = exact_optimum_nonlinear(make, lambda p: p[0], [0.0], [2.0], start=[0.0])
    assert res.status == "optimal"
    assert res.x[0] < 1.5 and res.x[0] == pytest.approx(1.5, abs=1e-6)


def test_nonlinear_constraints():
    """The nonlinear constraint phi^2 <= 0.01 cuts off the unconstrained optimum (phi ~ 0.26):
    the optimum moves to phi = 0.1, where the exact one-parameter limit in t applies."""
    lb, ub = np.array([0.0, -math.pi / 2]), np.array([5.0, math.pi / 2])
    res = exact_optimum_nonlinear(_rotated, lambda p: p[0], lb, ub, start=[0.5, 0.0],
                                  constraints=lambda p: np.array([p[1] ** 2 - 0.01]))
    assert res.status == "optimal"
    assert res.x[1] ** 2 <= 0.01 + 1e-12
    assert abscissa(_rotated(res.x)) <= -EPS
    t_ref = exact_max_scale(lambda t: _rotated(np.array([t, 0.1])), 0.0, 5.0).objective
    assert res.objective == pytest.approx(t_ref, rel=1e-6)
    # a start violating the constraints, and no start at all
    bad = exact_optimum_nonlinear(_rotated, lambda p: p[0], lb, ub, start=[0.5, 0.5],
                                  constraints=lambda p: np.array([p[1] ** 2 - 0.01]))
    assert bad.status == "failed" and bad.x is None
    none = exact_optimum_nonlinear(_rotated, lambda p: p[0], lb, ub, start=None)
    assert none.status == "failed" and none.x is None
