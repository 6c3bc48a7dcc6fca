"""Lyapunov proofs over parameter intervals and boxes (asymdesign.proofs.sets): soundness against
exact boundaries, the vertex rounding bound, and bad input."""

from __future__ import annotations

import itertools
import json
import math
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from scipy.optimize import brentq

import asymdesign as ad
from asymdesign.design import AffineFamily, LinearConstraints, max_parameter
from asymdesign.examples import TWO_DOF_KD, TWO_DOF_KS, TWO_DOF_M, two_dof
from asymdesign.proofs import certify_box, certify_interval, formation_bound
from asymdesign.symbolic import ParametricSystem

J = np.array([[0.0, 1.0], [-1.0, 0.0]])
TWO_DOF_BOUNDARY = 1.4715764  # README, to 8 digits


def two_dof_family() -> AffineFamily:
    return AffineFamily(TWO_DOF_M, TWO_DOF_KD, TWO_DOF_KS, [J], names=["t"])


def flutter_nu(d: float, k: float) -> AffineFamily:
    """M = I, Kd = d I, Kp = [[k, nu], [-nu, k]]: stable iff nu^2 < d^2 k."""
    return AffineFamily(np.eye(2), d * np.eye(2), k * np.eye(2), [J], names=["nu"])


def flutter_box(k: float) -> AffineFamily:
    """Variables (nu, d): Kd = d I varies too."""
    return AffineFamily(np.eye(2), np.zeros((2, 2)), k * np.eye(2), [J, np.zeros((2, 2))],
                        names=["nu", "d"], D=[np.zeros((2, 2)), np.eye(2)])


def abscissa(M, Kd, Kp) -> float:
    return ad.spectral_abscissa(ad.System(M, Kd, Kp))


def assert_sampled_stable(fam: AffineFamily, pieces, per_piece: int = 20) -> None:
    """Dense exact sampling: every proved piece (ends included) is stable."""
    for a, b in pieces:
        for t in np.linspace(a, b, per_piece):
            assert abscissa(fam.M, fam.damping([t]), fam.Kp([t])) < 0.0, (a, b, t)


def test_two_dof_reaches_the_issue_target_and_never_passes_the_boundary():
    fam = two_dof_family()
    exact = brentq(lambda t: ad.spectral_abscissa(two_dof(t)), 1.4, 1.5, xtol=1e-14)
    assert exact == pytest.approx(TWO_DOF_BOUNDARY, abs=1e-7)
    for hi in (TWO_DOF_BOUNDARY, 2.0):
        res = certify_interval(fam, 0.0, hi)
        assert res.proved_upto is not None
        assert 0.99 * TWO_DOF_BOUNDARY <= res.proved_upto < min(exact, hi)
        assert not res.complete and res.pieces[0][0] == 0.0
        assert all(b <= exact for _, b in res.pieces)
        # contiguous from lo up to proved_upto
        ends = [p for p in res.pieces if p[1] <= res.proved_upto]
        assert all(e0[1] == e1[0] for e0, e1 in itertools.pairwise(ends))
        json.dumps(res.to_dict())
    assert_sampled_stable(fam, res.pieces)  # the pieces of hi = 2


def test_two_dof_inside_is_proved_completely():
    res = certify_interval(two_dof_family(), -1.0, 1.2)
    assert res.complete and res.fraction == pytest.approx(1.0) and res.proved_upto == 1.2
    assert not res.failed and not res.unexplored and res.n_pieces >= 1


@pytest.mark.parametrize(("d", "k"), [(0.5, 2.0), (0.1, 1.0)])
def test_flutter_interval_lies_inside_the_exact_set(d, k):
    fam = flutter_nu(d, k)
    edge = d * math.sqrt(k)
    res = certify_interval(fam, 0.0, 2.0 * edge)
    assert res.proved_upto is not None and 0.99 * edge <= res.proved_upto < edge
    for a, b in res.pieces:
        assert max(a * a, b * b) < d * d * k  # the stable set |nu| < d sqrt(k) is an interval
    assert_sampled_stable(fam, res.pieces)


def test_flutter_box_with_varying_damping_lies_inside_the_exact_set():
    k = 2.0
    fam = flutter_box(k)
    res = certify_box(fam, [(-1.0, 1.0), (0.2, 1.0)], min_width=[1 / 16, 1 / 32],
                      max_pieces=3000)
    assert res.pieces and not res.whole
    for (na, nb), (da, db) in res.pieces:
        assert da > 0 and max(na * na, nb * nb) < da * da * k  # the box is in nu^2 < d^2 k
        for nu in np.linspace(na, nb, 5):
            for d in np.linspace(da, db, 4):
                assert abscissa(fam.M, fam.damping([nu, d]), fam.Kp([nu, d])) < 0.0
    # exact stable area: int_{0.2}^{1} min(2, 2 sqrt(k) d) dd over the box area 1.6
    edge = 1.0 / math.sqrt(k)
    stable = math.sqrt(k) * (edge**2 - 0.04) + 2.0 * (1.0 - edge)
    assert 0.6 * stable / 1.6 < res.fraction < stable / 1.6
    json.dumps(res.to_dict())


def test_box_inside_the_stable_set_is_proved_whole():
    res = certify_box(flutter_box(2.0), [(-0.3, 0.3), (0.5, 1.0)])
    assert res.whole and res.fraction == pytest.approx(1.0)


def test_parametric_system_with_affine_damping():
    nu, d = sp.symbols("nu d", real=True)
    psys = ParametricSystem(np.eye(2).tolist(), [[d, 0], [0, d]], [[2, nu], [-nu, 2]], [nu, d])
    fam = AffineFamily.from_parametric(psys)
    assert fam.varying_damping and np.array_equal(fam.D[1], np.eye(2))
    assert np.array_equal(fam.damping([0.3, 0.7]), 0.7 * np.eye(2))
    assert np.array_equal(fam.at([0.3, 0.7]).Kd, 0.7 * np.eye(2))
    assert fam.input_error([0.3, 0.7]).Kd > 0
    res = certify_box(psys, [(-0.3, 0.3), (0.5, 1.0)])
    assert res.whole and res.names == ("nu", "d")
    one = ParametricSystem(np.eye(2).tolist(), np.eye(2).tolist(), [[2, nu], [-nu, 2]], [nu])
    r1 = certify_interval(one, 0.0, 2.0)  # stable iff nu^2 < 2
    assert r1.proved_upto is not None and 0.99 * math.sqrt(2) <= r1.proved_upto < math.sqrt(2)


def test_convexity_designs_refuse_a_varying_damping():
    fam = flutter_box(2.0)
    with pytest.raises(ad.ModelError, match="fixed M and Kd"):
        max_parameter(fam, [1.0, 0.0], LinearConstraints.box([0.0, 0.5], [None, 1.0]))
    with pytest.raises(ad.ModelError, match="D"):
        AffineFamily(np.eye(2), np.eye(2), np.eye(2), [J], D=[J, J])
    fixed = AffineFamily(np.eye(2), np.eye(2), np.eye(2), [J], D=[np.zeros((2, 2))])
    assert not fixed.varying_damping and fixed.input_error([1.0]).Kd == 0.0


def test_formation_bound_covers_the_exact_rounding():
    rng = np.random.default_rng(1)
    for trial in range(30):
        k = 1 + trial % 3
        scale = 2.0 ** rng.integers(-1074, -1000) if trial % 5 == 0 else 1.0
        X0 = rng.standard_normal((3, 3)) * scale
        X = [rng.standard_normal((3, 3)) * scale for _ in range(k)]
        v = rng.standard_normal(k) * 10.0 ** rng.integers(-3, 3, size=k)
        S, E = formation_bound(X0, X, v)
        for i in range(3):
            for j in range(3):
                exact = Fraction(X0[i, j]) + sum(Fraction(vi) * Fraction(Xi[i, j])
                                                 for vi, Xi in zip(v, X, strict=True))
                assert abs(Fraction(S[i, j]) - exact) <= Fraction(E[i, j])
    S, E = formation_bound(X0, X, np.zeros(len(X)))
    assert S is X0 and E is None


@pytest.mark.parametrize(("lo", "hi"), [(1.0, 1.0), (2.0, 1.0), (math.nan, 1.0),
                                        (0.0, math.inf)])
def test_bad_bounds_raise(lo, hi):
    with pytest.raises(ad.ModelError, match=r"lo|finite"):
        certify_interval(two_dof_family(), lo, hi)


def test_bad_families_raise():
    s = sp.Symbol("s", real=True)
    quad = ParametricSystem(np.eye(2).tolist(), np.eye(2).tolist(), [[2, s**2], [-s, 2]], [s])
    with pytest.raises(ad.ModelError, match=r"Kp\[0\]\[1\].*not affine"):
        certify_interval(quad, 0.0, 1.0)
    kd_sq = ParametricSystem(np.eye(2).tolist(), [[1 + s**2, 0], [0, 1]], [[2, s], [-s, 2]], [s])
    with pytest.raises(ad.ModelError, match=r"Kd\[0\]\[0\].*not affine"):
        certify_interval(kd_sq, 0.0, 1.0)
    varying_m = ParametricSystem([[1 + s, 0], [0, 1]], np.eye(2).tolist(),
                                 [[2, s], [-s, 2]], [s])
    with pytest.raises(ad.ModelError, match=r"^M depends"):
        certify_interval(varying_m, 0.0, 1.0)
    with pytest.raises(ad.ModelError, match=r"^M depends"):
        AffineFamily.from_parametric(varying_m)
    with pytest.raises(ad.ModelError, match="affine family"):
        certify_interval(two_dof, 0.0, 1.0)
    with pytest.raises(ad.ModelError, match="one-parameter"):
        certify_interval(flutter_box(2.0), 0.0, 1.0)
    with pytest.raises(ad.ModelError, match="pair"):
        certify_box(flutter_box(2.0), [(0.0, 1.0)])
    with pytest.raises(ad.ModelError, match="min_width"):
        certify_interval(two_dof_family(), 0.0, 1.0, min_width=0.0)


def test_unstable_start_proves_nothing():
    res = certify_interval(two_dof_family(), 1.6, 2.0)
    assert res.proved_upto is None and not res.pieces and res.fraction == 0.0
    assert "nothing proved" in res.reason and "not stable" in res.reason
    box = certify_box(flutter_box(2.0), [(1.5, 2.0), (0.2, 0.5)])
    assert not box.pieces and box.fraction == 0.0 and "nothing proved" in box.reason


def test_budget_stops_and_reports_unexplored():
    res = certify_interval(two_dof_family(), 0.0, 2.0, max_pieces=3)
    assert res.stopped.startswith("max_pieces") and res.unexplored
    assert res.proved_upto is not None and res.proved_upto < TWO_DOF_BOUNDARY
    covered = sorted([*res.pieces, *res.failed, *res.unexplored])
    assert covered[0][0] == 0.0 and covered[-1][1] == 2.0
