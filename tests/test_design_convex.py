"""Convex designs (cvxpy + Clarabel) and robust polytopes, checked against closed forms, the core
criterion (bisection, ``admissible_scale``, ``min_damping_scale``) and the convexity theorem."""

from __future__ import annotations

import json
import math
import types

import cvxpy as cp
import numpy as np
import pytest
import sympy as sp
from scipy.optimize import minimize_scalar

import asymdesign as ad
from asymdesign.design import (
    AffineFamily,
    DesignResult,
    ExactOptimum,
    LinearConstraints,
    conic,
    convex,
)
from asymdesign.design.convex import max_asymmetry, max_parameter, min_damping
from asymdesign.design.robust import RobustCertificate, certify_polytope
from asymdesign.symbolic.parametric import ParametricSystem
from helpers.systems import random_skew, random_spd, random_system

J = np.array([[0.0, 1.0], [-1.0, 0.0]])
METHODS = ("damping_weighted", "shapiro")
RTOL = 1e-6


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def certified(family: AffineFamily, x, method: str) -> bool:
    return ad.certify(family.at(x), method).certified


def assert_recertified(res: DesignResult, family: AffineFamily, constraints=None) -> None:
    """The optimum was re-verified by the core at a backed-off point inside the constraints."""
    assert res.status == "optimal" and res.x is not None
    assert res.certified_x is not None and res.certificate is not None
    assert res.certificate.certified
    assert ad.certify(family.at(res.certified_x), res.method).certified
    if constraints is not None:
        assert constraints.satisfied(res.certified_x, tol=0.0)
    assert res.certified_objective <= res.objective + 1e-12 * abs(res.objective)
    assert rel(res.certified_objective, res.objective) < 1e-6


def assert_no_optimum(res: DesignResult, status: str) -> None:
    assert res.status == status
    assert res.x is None and res.certified_x is None and res.certificate is None
    assert math.isnan(res.objective) and not res.ok


def isotropic_family(n: int, d: float, k: float) -> AffineFamily:
    """``M = I``, ``Kd = d I``, ``Kp(x) = k I + x S`` with ``S`` skew, ``||S|| = 1``."""
    S = np.kron(np.eye(n // 2), J)
    return AffineFamily(np.eye(n), d * np.eye(n), k * np.eye(n), [S], names=["t"])


def bisect(f, lo: float, hi: float, tol: float = 1e-12) -> float:
    """Boundary of ``f`` (True at ``lo``, False at ``hi``) by bisection."""
    while hi - lo > tol * max(abs(hi), 1.0):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) else (lo, mid)
    return 0.5 * (lo + hi)


# ---------------------------------------------------------------------------------------------
# max_parameter / max_asymmetry against closed forms and the core criterion
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(("n", "d", "k"), [(2, 0.7, 2.0), (4, 3.0, 0.05)])
def test_isotropic_limit_is_d_sqrt_k(method, n, d, k):
    fam = isotropic_family(n, d, k)
    res = max_parameter(fam, [1.0], method=method, exact=False)
    assert rel(res.objective, d * math.sqrt(k)) < RTOL
    assert res.solver == "CLARABEL" and res.solver_status in ("optimal", "optimal_inaccurate")
    assert res.iterations is not None and res.iterations > 0 and res.solve_time > 0
    assert_recertified(res, fam)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed", range(6))
def test_max_asymmetry_equals_admissible_scale(method, seed):
    system = random_system(seed, 3 + seed % 3, 2.0, 0.5)
    res = max_asymmetry(system, method=method, exact=False)
    assert res.problem == "max_asymmetry" and res.names == ("t",)
    assert rel(res.objective, ad.certify(system, method).admissible_scale) < RTOL
    fam = AffineFamily(system.M, system.Kd, system.Ks, [system.Ka])
    assert_recertified(res, fam)


def test_max_asymmetry_best_is_damping_weighted():
    system = random_system(11, 4, 2.0, 0.3)
    res = max_asymmetry(system, method="best", exact=False)
    assert res.method == "damping_weighted"
    assert rel(res.objective, ad.certify(system, "best").admissible_scale) < RTOL


def test_max_asymmetry_general_direction_matches_bisection():
    """A direction with a symmetric part changes alpha too; compare with core bisection."""
    rng = np.random.default_rng(5)
    system = random_system(5, 3, 1.0, 0.0)
    D = random_skew(rng, 3) - 0.2 * random_spd(rng, 3, 3.0)
    res = max_asymmetry(system, D, exact=False)

    def ok(t: float) -> bool:
        return ad.certify(system.replace(Kp=system.Ks + t * D), "damping_weighted").certified

    assert rel(res.objective, bisect(ok, 0.0, 10 * res.objective)) < RTOL


@pytest.mark.parametrize("method", METHODS)
def test_two_variable_closed_form_and_bisection(method):
    """``Ks = diag(k1 + x0, k2 - x0)``, ``Ka = x1 J``, ``Kd = d I``: max x1 = d sqrt((k1+k2)/2)."""
    d, k1, k2 = 1.3, 1.0, 2.0
    fam = AffineFamily(np.eye(2), d * np.eye(2), np.diag([k1, k2]), [np.diag([1.0, -1.0]), J])
    box = LinearConstraints.box([-1.0, -np.inf], [1.0, np.inf])
    res = max_parameter(fam, [0.0, 1.0], box, method=method, exact=False)
    assert rel(res.objective, d * math.sqrt((k1 + k2) / 2)) < RTOL
    assert abs(res.x[0] - (k2 - k1) / 2) < 1e-4
    along = bisect(lambda s: certified(fam, [res.x[0], s], method), 0.0, 10.0)
    assert rel(res.objective, along) < RTOL
    assert_recertified(res, fam, box)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed", [1, 2])
def test_random_two_variable_family_against_core(method, seed):
    """``Kp = K0 + x0 K1 + x1 K2`` (K1 symmetric, K2 skew): max x1 at fixed x0 is the core's
    admissible scale; its maximum over x0 (concave) must equal the conic optimum."""
    rng = np.random.default_rng(seed)
    n = 3
    M, Kd = random_spd(rng, n, 10.0), random_spd(rng, n, 10.0)
    K0, K1, K2 = random_spd(rng, n, 5.0), random_spd(rng, n, 5.0) - np.eye(n), random_skew(rng, n)
    fam = AffineFamily(M, Kd, K0, [K1, K2])
    box = LinearConstraints.box([-0.3, 0.0], [0.3, np.inf])
    res = max_parameter(fam, [0.0, 1.0], box, method=method, exact=False)

    def limit(x0: float) -> float:
        return ad.certify(ad.System(M, Kd, K0 + x0 * K1 + K2), method).admissible_scale

    best = minimize_scalar(lambda x0: -limit(x0), bounds=(-0.3, 0.3), method="bounded",
                           options={"xatol": 1e-10})
    assert rel(res.objective, max(-best.fun, limit(-0.3), limit(0.3))) < RTOL
    # bisection of the core criterion along the ray from x_ref through the optimum
    x_ref = np.array(res.extra["x_ref"])
    theta = bisect(lambda s: certified(fam, x_ref + s * (res.x - x_ref), method), 0.0, 2.0)
    assert abs(theta - 1.0) < 1e-5
    assert_recertified(res, fam, box)


def test_general_linear_constraints_are_respected():
    d, k = 1.0, 1.0
    fam = AffineFamily(np.eye(2), d * np.eye(2), k * np.eye(2), [np.eye(2), J])
    cons = LinearConstraints(A=np.array([[1.0, 1.0]]), b=np.array([1.5]))
    res = max_parameter(fam, [0.0, 1.0], cons, exact=False)
    # max x1 with x1 <= sqrt(1 + x0), x0 + x1 <= 1.5: x1 = sqrt(1 + x0) = 1.5 - x0
    x0 = (4.0 - math.sqrt(11.0)) / 2.0  # root of (1.5 - x0)^2 = 1 + x0
    assert rel(res.objective, 1.5 - x0) < RTOL
    assert_recertified(res, fam, cons)


def test_fixed_variable_and_equality_rows():
    """Constraints without strict interior: a fixed variable (lower = upper) and x0 = x1."""
    fam = AffineFamily(np.eye(2), np.eye(2), np.eye(2), [np.eye(2), J])
    fixed = LinearConstraints.box([0.44, -np.inf], [0.44, np.inf])
    res = max_parameter(fam, [0.0, 1.0], fixed, exact=False)
    assert rel(res.objective, 1.2) < RTOL  # x1 < sqrt(1 + 0.44)
    assert_recertified(res, fam, fixed)
    equal = LinearConstraints(A=np.array([[1.0, -1.0], [-1.0, 1.0]]), b=np.zeros(2))
    res = max_parameter(fam, [1.0, 1.0], equal, exact=False)
    golden = (1 + math.sqrt(5.0)) / 2  # x = sqrt(1 + x)
    assert rel(res.objective, 2 * golden) < RTOL
    assert res.certificate.certified and equal.satisfied(res.certified_x)


def test_constraints_with_none_bounds_and_lists():
    fam = AffineFamily(np.eye(2), np.eye(2), np.eye(2), [np.eye(2), J])
    for cons in (LinearConstraints.box([None, None], [0.44, None]),
                 LinearConstraints(lower=[-1.0, 0.0], upper=[0.44, 5.0])):
        res = max_parameter(fam, [0.0, 1.0], cons, exact=False)
        assert rel(res.objective, 1.2) < RTOL and res.certificate.certified
        assert res.certified_x[0] <= 0.44


def test_user_reference_point():
    fam = isotropic_family(2, 1.0, 1.0)
    res = max_parameter(fam, [1.0], x_ref=[0.2], exact=False)
    assert res.extra["x_ref"] == [0.2] and rel(res.objective, 1.0) < RTOL
    assert_recertified(res, fam)
    with pytest.raises(ValueError, match="certified"):
        max_parameter(fam, [1.0], x_ref=[3.0], exact=False)
    with pytest.raises(ValueError, match="constraints"):
        max_parameter(fam, [1.0], LinearConstraints.box([0.5], None), x_ref=[0.2], exact=False)


@pytest.mark.parametrize("method", METHODS)
def test_certified_set_is_convex_on_segments(method):
    rng = np.random.default_rng(7)
    n = 3
    M, Kd = random_spd(rng, n, 10.0), random_spd(rng, n, 10.0)
    K = [random_spd(rng, n, 3.0) - np.eye(n), random_skew(rng, n) + 0.2 * random_spd(rng, n, 2)]
    fam = AffineFamily(M, Kd, random_spd(rng, n, 5.0), K)
    points = [x for x in rng.uniform(-2.0, 2.0, (400, 2)) if certified(fam, x, method)]
    assert len(points) >= 20
    for _ in range(40):
        i, j = rng.choice(len(points), 2, replace=False)
        for s in np.linspace(0.0, 1.0, 9):
            assert certified(fam, (1 - s) * points[i] + s * points[j], method)


# ---------------------------------------------------------------------------------------------
# statuses
# ---------------------------------------------------------------------------------------------
def test_infeasible_when_constraints_exclude_the_certified_set():
    fam = isotropic_family(2, 0.7, 2.0)
    res = max_parameter(fam, [1.0], LinearConstraints.box([2 * 0.7 * math.sqrt(2.0)], None),
                        exact=False)
    assert_no_optimum(res, "infeasible")


def test_infeasible_when_ks_is_indefinite_everywhere():
    fam = AffineFamily(np.eye(2), np.eye(2), np.diag([-1.0, 1.0]), [J])
    assert_no_optimum(max_parameter(fam, [1.0], exact=False), "infeasible")
    system = ad.System(np.eye(2), np.eye(2), np.diag([-1.0, 1.0]) + J)
    assert_no_optimum(max_asymmetry(system, exact=False), "infeasible")


def test_infeasible_when_the_closure_is_a_single_point():
    """``Ks = diag(x, -x)``: alpha <= 0 everywhere, 0 only at x = 0: nothing strictly certified."""
    fam = AffineFamily(np.eye(2), np.eye(2), np.zeros((2, 2)), [np.diag([1.0, -1.0])])
    res = max_parameter(fam, [1.0], exact=False)
    assert_no_optimum(res, "infeasible")


def test_unbounded_when_stiffness_grows_without_asymmetry():
    fam = AffineFamily(np.eye(2), np.eye(2), np.eye(2) + J, [np.eye(2)])
    assert_no_optimum(max_parameter(fam, [1.0], exact=False), "unbounded")
    symmetric = ad.System(np.eye(2), np.eye(2), np.diag([1.0, 2.0]))
    assert_no_optimum(max_asymmetry(symmetric, exact=False), "unbounded")
    zero = max_asymmetry(random_system(3, 3, 1.0, 0.5), np.zeros((3, 3)), exact=False)
    assert_no_optimum(zero, "unbounded")


class _FakeProblem:
    """Stands in for a cvxpy Problem whose solve ends in a given way."""

    def __init__(self, status=None, error=False):
        self.status, self.error = status, error
        self.solver_stats = types.SimpleNamespace(num_iters=7)

    def solve(self, **_):
        if self.error:
            raise cp.error.SolverError("numerical trouble")


@pytest.mark.parametrize(("status", "mapped"), [
    (cp.OPTIMAL, "optimal"), (cp.OPTIMAL_INACCURATE, "optimal"), (cp.INFEASIBLE, "infeasible"),
    (cp.UNBOUNDED, "unbounded"), (cp.INFEASIBLE_INACCURATE, "failed"),
    (cp.UNBOUNDED_INACCURATE, "failed"), (cp.USER_LIMIT, "failed")])
def test_status_mapping(status, mapped):
    solve = conic.solve_conic(_FakeProblem(status))
    assert solve.status == mapped and solve.solver_status == status and solve.iterations == 7
    assert (solve.message != "") == (mapped == "failed")


def test_solver_error_gives_failed_result(monkeypatch):
    fam = isotropic_family(2, 1.0, 1.0)

    def broken(self, *args, **kwargs):
        raise cp.error.SolverError("numerical trouble")

    monkeypatch.setattr(cp.Problem, "solve", broken)
    res = max_parameter(fam, [1.0], exact=False)
    assert_no_optimum(res, "failed")
    assert "numerical trouble" in res.message and res.solver_status == "solver_error"
    json.dumps(res.to_dict())


def test_bad_inputs():
    fam = isotropic_family(2, 1.0, 1.0)
    with pytest.raises(ad.ModelError):
        max_parameter(fam, [1.0, 2.0], exact=False)
    with pytest.raises(ValueError, match="unknown method"):
        max_parameter(fam, [1.0], method="exact", exact=False)
    with pytest.raises(ad.ModelError):
        max_parameter(fam, [1.0], LinearConstraints.box([0.0, 0.0], None), exact=False)


# ---------------------------------------------------------------------------------------------
# the exact counterpart hook
# ---------------------------------------------------------------------------------------------
def test_exact_counterpart_is_attached_when_available(monkeypatch):
    calls = {}

    def exact_optimum(family, objective, constraints, *, start, eps):
        calls.update(objective=objective, start=start, eps=eps, cons=constraints)
        return ExactOptimum(np.array([2.0]), 2.0, "bracket + brent", "optimal", -eps, eps)

    monkeypatch.setattr(convex, "exact_optimum", exact_optimum)
    fam = isotropic_family(2, 1.0, 1.0)
    res = max_parameter(fam, [1.0], eps=1e-5)
    assert res.exact is not None and res.exact.objective == 2.0
    assert calls["eps"] == 1e-5 and isinstance(calls["cons"], LinearConstraints)
    assert certified(fam, calls["start"], "damping_weighted")
    assert rel(res.exact_ratio, 0.5) < RTOL
    json.dumps(res.to_dict())


def test_exact_counterpart_integration_isotropic():
    """For isotropic systems the criterion is exact: t^2 < d^2 k is also the exact boundary."""
    res = max_parameter(isotropic_family(2, 0.7, 2.0), [1.0])
    assert res.exact is not None and res.exact.status == "optimal"
    assert abs(res.exact_ratio - 1.0) < 1e-6


def test_exact_counterpart_errors_are_not_swallowed(monkeypatch):
    """The exact counterpart is a plain import: an error inside it propagates (an
    AttributeError used to be taken for a missing module and the exact optimum was dropped)."""

    def broken(*args, **kwargs):
        raise AttributeError("a real bug inside the exact search")

    monkeypatch.setattr(convex, "exact_optimum", broken)
    with pytest.raises(AttributeError, match="a real bug"):
        max_parameter(isotropic_family(2, 1.0, 1.0), [1.0])
    res = max_parameter(isotropic_family(2, 1.0, 1.0), [1.0], exact=False)
    assert res.ok and res.exact is None


# ---------------------------------------------------------------------------------------------
# min_damping
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed", range(4))
def test_min_damping_scaling_equals_min_damping_scale(method, seed):
    system = random_system(seed, 3 + seed % 2, 2.0, 0.8)
    n = system.n
    res = min_damping(system.M, system.Kp, np.zeros((n, n)), [system.Kd], [1.0], method=method)
    assert rel(res.objective, ad.min_damping_scale(system, method)) < RTOL
    assert res.objective >= ad.min_damping_scale(system, method)  # strict margin
    assert res.certificate.certified and res.extra["level"] == pytest.approx(
        ad.invariants(system).alpha)
    assert ad.certify(system.replace(Kd=res.certified_x[0] * system.Kd), method).certified


@pytest.mark.parametrize("method", METHODS)
def test_min_damping_two_directions_closed_form(method):
    """Kd = diag(y0, y1), Ks = k I, Ka = t J: y0 y1 > t^2/k (2.2), min(y) > t/sqrt(k) (Theorem 1);
    both give min y0 + y1 = 2 t / sqrt(k)."""
    k, t = 2.0, 0.6
    res = min_damping(np.eye(2), k * np.eye(2) + t * J, np.zeros((2, 2)),
                      [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])], [1.0, 1.0], method=method)
    assert rel(res.objective, 2 * t / math.sqrt(k)) < RTOL
    assert np.allclose(res.x, t / math.sqrt(k), rtol=1e-4)
    assert res.certificate.certified and res.names == ("y0", "y1")


@pytest.mark.parametrize("method", METHODS)
def test_min_damping_with_stiffness_directions_level_search(method):
    """Kp(x) = (1 - x) I + (1.5 - x) J, Kd = y I: need y > (1.5 - x)/sqrt(1 - x), minimal at
    x = 0.5 (alpha = 0.5), y* = sqrt(2); the level search must find the interior level."""
    box = LinearConstraints.box([-np.inf, 0.0], [np.inf, 0.99])
    res = min_damping(np.eye(2), np.eye(2) + 1.5 * J, np.zeros((2, 2)), [np.eye(2)], [1.0], box,
                      method=method, Kp_directions=[-np.eye(2) - J])
    assert rel(res.objective, math.sqrt(2.0)) < RTOL
    assert abs(res.extra["level"] - 0.5) < 1e-3 and abs(res.x[1] - 0.5) < 1e-3
    assert len(res.extra["level_search"]) > 5
    assert res.certificate.certified and box.satisfied(res.certified_x, tol=0.0)
    Kd, Kp = res.certified_x[0] * np.eye(2), (1 - res.certified_x[1]) * np.eye(2) + (
        1.5 - res.certified_x[1]) * J
    assert ad.certify(ad.System(np.eye(2), Kd, Kp), method).certified


def test_min_damping_level_at_the_boundary():
    """Kp(x) = (1 + x) I + J: more stiffness always helps, the best level is max alpha = 2."""
    box = LinearConstraints.box([-np.inf, 0.0], [np.inf, 1.0])
    res = min_damping(np.eye(2), np.eye(2) + J, np.zeros((2, 2)), [np.eye(2)], [1.0], box,
                      Kp_directions=[np.eye(2)])
    assert rel(res.objective, 1 / math.sqrt(2.0)) < RTOL
    assert rel(res.extra["level"], 2.0) < 1e-6


def test_min_damping_statuses():
    M, Kp = np.eye(2), np.eye(2) + J
    D = [np.eye(2)]
    indefinite = min_damping(M, np.diag([-1.0, 1.0]) + J, np.zeros((2, 2)), D, [1.0])
    assert_no_optimum(indefinite, "infeasible")
    assert "not positive definite" in indefinite.message
    capped = min_damping(M, Kp, np.zeros((2, 2)), D, [1.0], LinearConstraints.box(None, [0.5]))
    assert_no_optimum(capped, "infeasible")
    assert_no_optimum(min_damping(M, Kp, np.zeros((2, 2)), D, [-1.0]), "unbounded")
    box = LinearConstraints.box([-np.inf, 0.0], [np.inf, 0.5])
    searched = min_damping(M, Kp, np.zeros((2, 2)), D, [-1.0], box, Kp_directions=[np.eye(2)])
    assert_no_optimum(searched, "unbounded")
    nowhere = min_damping(M, np.diag([-1.0, 1.0]), np.zeros((2, 2)), D, [1.0], box,
                          Kp_directions=[J])
    assert_no_optimum(nowhere, "infeasible")
    assert "nowhere" in nowhere.message


def test_min_damping_without_asymmetry_needs_almost_no_damping():
    res = min_damping(np.eye(2), np.diag([1.0, 3.0]), np.zeros((2, 2)), [np.eye(2)], [1.0])
    assert res.ok and 0 < res.objective < 1e-6 and res.certificate.certified


def test_min_damping_rejects_asymmetric_directions():
    with pytest.raises(ad.ModelError, match="symmetric"):
        min_damping(np.eye(2), np.eye(2) + J, np.zeros((2, 2)), [J], [1.0])


# ---------------------------------------------------------------------------------------------
# robust polytopes
# ---------------------------------------------------------------------------------------------
def _polytope_family() -> AffineFamily:
    rng = np.random.default_rng(3)
    n = 3
    M, Kd = random_spd(rng, n, 5.0), random_spd(rng, n, 5.0)
    return AffineFamily(M, Kd, random_spd(rng, n, 3.0),
                        [random_spd(rng, n, 2.0) - np.eye(n), random_skew(rng, n)])


@pytest.mark.parametrize("method", ["best", *METHODS])
def test_certified_polytope_certifies_its_interior(method):
    fam = _polytope_family()
    used = "damping_weighted" if method == "best" else method
    limit = max_parameter(fam, [0.0, 1.0], LinearConstraints.box([-0.2, -1.0], [0.2, 1.0]),
                          method=used, exact=False).objective
    V = np.array([[-0.2, 0.0], [0.2, 0.0], [0.2, 0.5 * limit], [-0.2, 0.5 * limit]])
    rc = certify_polytope(fam, V, method=method)
    assert isinstance(rc, RobustCertificate) and rc.certified and rc.method == used
    assert len(rc.certificates) == 4 and 0 < rc.max_ratio < 1 and rc.min_margin > 0
    rng = np.random.default_rng(0)
    for w in rng.dirichlet(np.ones(4), 60):
        assert certified(fam, w @ V, used)
    json.dumps(rc.to_dict())


def test_polytope_with_one_bad_vertex_is_not_certified():
    fam = isotropic_family(2, 1.0, 1.0)  # certified iff |t| < 1
    rc = certify_polytope(fam, [[-0.5], [0.9], [1.2]])
    assert not rc.certified and rc.worst_vertex == 2
    assert "vertex 2" in rc.reason and "not certified" in rc.reason


def test_inconclusive_vertex_leaves_the_polytope_uncertified():
    fam = isotropic_family(2, 1.0, 1.0)
    rc = certify_polytope(fam, [[0.0], [1.0]])  # t = 1 is on the boundary: inconclusive
    assert rc.certificates[1].inconclusive
    assert not rc.certified and rc.worst_vertex == 1 and "inconclusive" in rc.reason


def test_polytope_from_parametric_system():
    s = sp.Symbol("s", real=True)
    psys = ParametricSystem([[1, 0], [0, 1]], [[1, 0], [0, 1]], [[2, s], [-s, 2]], [s])
    rc = certify_polytope(psys, [[-1.0], [1.0]])
    assert rc.certified  # gamma_d = |s| < sqrt(2)
    assert not certify_polytope(psys, [[-1.0], [1.5]]).certified


def test_polytope_refuses_non_affine_models():
    s = sp.Symbol("s", positive=True)
    varying_kd = ParametricSystem([[1, 0], [0, 1]], [[1 + s, 0], [0, 1]], [[2, s], [-s, 2]], [s])
    with pytest.raises(ad.ModelError, match="fixed M and Kd"):
        certify_polytope(varying_kd, [[0.0], [1.0]])
    quadratic = ParametricSystem(np.eye(2).tolist(), np.eye(2).tolist(),
                                 [[2, s**2], [-s, 2]], [s])
    with pytest.raises(ad.ModelError, match="affine"):
        certify_polytope(quadratic, [[0.0], [1.0]])
    fam = isotropic_family(2, 1.0, 1.0)
    with pytest.raises(ad.ModelError, match="affine"):
        certify_polytope(fam.at, [[0.0], [1.0]])
    with pytest.raises(ad.ModelError, match="shape"):
        certify_polytope(fam, [[0.0, 1.0, 2.0], [1.0, 2.0, 3.0]])
