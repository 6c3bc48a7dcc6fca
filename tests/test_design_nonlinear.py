"""Nonlinear designs (CasADi + IPOPT): optima against closed forms, bisection and grid searches of
the core certificate; every optimum re-certified; honest statuses."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest
import sympy as sp

import asymdesign as ad
from asymdesign.design import AffineFamily, ExactOptimum, LinearConstraints, convex
from asymdesign.design.nonlinear import (
    Parametrization,
    design_nonlinear,
    max_parameter_nonlinear,
)
from asymdesign.errors import ModelError
from asymdesign.io import dumps_json
from asymdesign.symbolic import ParametricSystem

ca = pytest.importorskip("casadi")

METHODS = ("damping_weighted", "shapiro")
FORMS = ("cholesky", "closed_form")
HALF = sp.Rational(1, 2)
S, PHI, MASS = sp.symbols("s phi m", real=True)

# 3-DOF affine family: Kp(s) = K0 + s (S3 + T3), fixed M3, D3 (convex certified interval in s)
M3 = np.array([[2.0, 0.5, 0.0], [0.5, 1.0, 0.2], [0.0, 0.2, 1.5]])
D3 = np.array([[1.0, 0.2, 0.0], [0.2, 0.8, 0.1], [0.0, 0.1, 1.2]])
K03 = np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 0.5], [0.0, 0.5, 2.0]])
S3 = np.array([[0.0, 1.0, -0.5], [-1.0, 0.0, 2.0], [0.5, -2.0, 0.0]])
T3 = -np.diag([1.0, 0.5, 0.0])


def preload_system() -> ParametricSystem:
    """M = I, Kd = diag(1/2, 1), Kp = [[2, s], [-s, 1]]: limits sqrt(1/2) (2.2) and 1/2 (Thm 1)."""
    return ParametricSystem(sp.eye(2), [[HALF, 0], [0, 1]], [[2, S], [-S, 1]], [S])


def angle_system() -> ParametricSystem:
    """Kp depends on cos/sin of an angle; the certified set in [0, pi] has two components."""
    Kp = [[2 + sp.cos(PHI), 2 * sp.sin(PHI)], [0, 1 + sp.sin(PHI) ** 2]]
    return ParametricSystem(sp.eye(2), [[HALF, 0], [0, 1]], Kp, [PHI])


def mass_angle_system() -> ParametricSystem:
    """M depends on m (trading mass between the coordinates), Kp on the angle phi."""
    fifth = sp.Rational(1, 5)
    M = [[MASS, fifth], [fifth, sp.Rational(3, 2) - MASS]]
    Kp = [[2 + sp.cos(PHI), 2 * sp.sin(PHI)], [0, 1 + sp.sin(PHI) ** 2]]
    return ParametricSystem(M, [[HALF, 0], [0, 1]], Kp, [PHI, MASS])


def three_dof_system() -> ParametricSystem:
    def rat(A):
        return sp.Matrix(A).applyfunc(sp.nsimplify)

    return ParametricSystem(rat(M3), rat(D3), rat(K03) + S * rat(S3 + T3), [S])


def three_dof_function():
    """The same family as a hand-written casadi.Function (an MX graph, expanded internally)."""
    p = ca.MX.sym("p", 1)
    Kp = ca.DM(K03) + p[0] * ca.DM(S3 + T3)
    return ca.Function("three_dof", [p], [ca.DM(M3), ca.DM(D3), Kp])


def three_dof_at(s: float) -> ad.System:
    return ad.System(M3, D3, K03 + s * (S3 + T3))


def assert_recertified(result, make, method: str) -> None:
    """The result is optimal and its certified point is certified by the core, independently."""
    assert result.status == "optimal", result.message
    assert result.solver == "ipopt"
    assert result.x is not None and result.certified_x is not None
    assert result.certificate is not None and result.certificate.certified
    cert = ad.certify(make(np.asarray(result.certified_x)), method)
    assert cert.certified, cert.reason
    assert result.solve_time > 0 and result.iterations is not None
    assert result.extra["starts"], "every start is recorded"


def bisect_limit(certified, lo: float, hi: float, tol: float = 1e-12) -> float:
    """Boundary of a certified interval: ``certified(lo)`` and not ``certified(hi)``."""
    assert certified(lo) and not certified(hi)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if certified(mid) else (lo, mid)
    return lo


@functools.cache
def angle_grid(method: str, hi: float, n: int = 1201) -> tuple[np.ndarray, np.ndarray]:
    psys = angle_system()
    grid = np.linspace(0.0, hi, n)
    ok = np.array([ad.certify(psys.at([v]), method).certified for v in grid])
    return grid, ok


# ------------------------------------------------------------------------- closed-form limits
@pytest.mark.parametrize("formulation", FORMS)
@pytest.mark.parametrize("method", METHODS)
def test_one_parameter_limit_matches_closed_form(method, formulation):
    psys = preload_system()
    # damping-weighted: gamma_d = |s| / sqrt(det Kd) < sqrt(alpha) = 1; Theorem 1: |s| < beta = 1/2
    limit = math.sqrt(0.5) if method == "damping_weighted" else 0.5
    res = max_parameter_nonlinear(psys, "s", (0.0, 2.0), method=method,
                                  formulation=formulation, n_starts=4)
    assert_recertified(res, psys.at, method)
    assert res.problem == "max_parameter" and res.names == ("s",)
    assert res.extra["formulation"] == formulation
    assert abs(res.x[0] - limit) < 1e-6
    assert abs(res.objective - limit) < 1e-6
    assert res.certified_x[0] <= limit
    assert res.certified_objective == pytest.approx(limit, abs=1e-6)
    assert res.solver_status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def test_auto_formulation_picks_closed_form_for_small_parametric_systems():
    res = max_parameter_nonlinear(preload_system(), "s", (0.0, 2.0), n_starts=2)
    assert res.extra["formulation"] == "closed_form"
    res = design_nonlinear(three_dof_function(), [1.0], 0.0, 3.0, n_starts=2)
    assert res.extra["formulation"] == "cholesky"


# ------------------------------------------------------------------------- 3-DOF
@pytest.mark.parametrize("method", METHODS)
def test_three_dof_cholesky_matches_bisection_of_certify(method):
    limit = bisect_limit(lambda s: ad.certify(three_dof_at(s), method).certified, 0.0, 3.0)
    res = design_nonlinear(three_dof_function(), [1.0], [0.0], [3.0], method=method,
                           formulation="cholesky", n_starts=4, seed=1)
    assert_recertified(res, lambda x: three_dof_at(float(x[0])), method)
    assert res.x[0] == pytest.approx(limit, abs=1e-6)
    assert res.certified_x[0] <= limit + 1e-12
    assert len(res.extra["scales"]) == (2 if method == "damping_weighted" else 3)  # blocks


@pytest.mark.parametrize("method", METHODS)
def test_three_dof_closed_form_agrees_with_cholesky(method):
    psys = three_dof_system()
    limit = bisect_limit(lambda s: ad.certify(psys.at([s]), method).certified, 0.0, 3.0)
    res = max_parameter_nonlinear(psys, "s", (0.0, 3.0), method=method,
                                  formulation="closed_form", n_starts=3)
    assert_recertified(res, psys.at, method)
    assert res.x[0] == pytest.approx(limit, abs=1e-6)


# ------------------------------------------------------------------------- nonlinear families
@pytest.mark.parametrize("formulation", FORMS)
@pytest.mark.parametrize("method", METHODS)
def test_angle_parametrization_against_grid_search(method, formulation):
    hi = 2.3  # excludes the second certified component near pi
    grid, ok = angle_grid(method, hi)
    h = grid[1] - grid[0]
    assert ok[0] and not ok[-1]
    best = grid[ok].max()
    assert np.all(ok[grid <= best])  # one interval [0, best] on this grid
    limit = bisect_limit(lambda v: ad.certify(angle_system().at([v]), method).certified,
                         best, best + h)
    res = max_parameter_nonlinear(angle_system(), "phi", (0.0, hi), method=method,
                                  formulation=formulation, n_starts=4)
    assert_recertified(res, angle_system().at, method)
    assert best - 1e-9 <= res.x[0] <= best + h  # within the grid resolution
    assert res.x[0] <= limit + 1e-7  # never above the true criterion limit
    assert res.certified_x[0] <= limit


def test_multiple_starts_find_the_global_component():
    psys = angle_system()
    _, ok = angle_grid("damping_weighted", math.pi)
    assert ok[-1] and not np.all(ok)  # two components: [0, ~0.88] and [~2.52, pi]
    local = max_parameter_nonlinear(psys, "phi", (0.0, math.pi), start=[0.3], n_starts=1,
                                    formulation="cholesky")
    assert_recertified(local, psys.at, "damping_weighted")
    assert len(local.extra["starts"]) == 1
    assert local.x[0] < 1.0  # IPOPT is local: the first component's boundary
    multi = max_parameter_nonlinear(psys, "phi", (0.0, math.pi), start=[0.3], n_starts=6,
                                    formulation="cholesky")
    assert_recertified(multi, psys.at, "damping_weighted")
    assert multi.x[0] == pytest.approx(math.pi, abs=1e-6)
    objectives = [s["objective"] for s in multi.extra["starts"] if s["verified"]]
    assert min(objectives) < 1.0 < max(objectives)  # both components were reached


@pytest.mark.parametrize("formulation", FORMS)
def test_parameter_dependent_mass_against_grid_search(formulation):
    psys = mass_angle_system()
    phis, masses = np.linspace(0.0, 2.0, 41), np.linspace(0.3, 1.2, 31)
    best = max((p for p in phis for m in masses
                if ad.certify(psys.at([p, m]), "damping_weighted").certified), default=None)
    assert best is not None
    res = design_nonlinear(psys, "phi", [0.0, 0.3], [2.0, 1.2], formulation=formulation,
                           n_starts=5)
    assert_recertified(res, psys.at, "damping_weighted")
    assert res.x[0] >= best - 1e-9  # at least the grid's best
    assert 0.3 < res.x[1] < 1.2  # an interior trade-off in the mass
    assert res.x[0] == pytest.approx(1.42, abs=0.01)
    # the solver's optimum lies on the criterion boundary, not beyond it
    assert ad.certify(psys.at(res.x), "damping_weighted").ratio == pytest.approx(1.0, abs=1e-6)


# ------------------------------------------------------------------------- honest statuses
@pytest.mark.parametrize("formulation", FORMS)
def test_infeasible_box_is_reported(formulation):
    res = max_parameter_nonlinear(preload_system(), "s", (2.0, 3.0), formulation=formulation,
                                  n_starts=3)
    assert res.status == "infeasible" and not res.ok
    assert res.x is None and res.certified_x is None and res.certificate is None
    assert math.isnan(res.objective)
    assert len(res.extra["starts"]) == 3
    assert res.extra["centering"], "a margin-maximizing phase was tried"
    assert all(not s["verified"] for s in res.extra["starts"])
    assert "no certified point" in res.message


def test_starts_are_recorded_and_seeded():
    psys = preload_system()
    runs = [max_parameter_nonlinear(psys, "s", (0.0, 2.0), start=[0.1], n_starts=4, seed=seed,
                                    formulation="cholesky") for seed in (3, 3, 4)]
    starts = [[s["start"][0] for s in r.extra["starts"]] for r in runs]
    assert all(st[0] == 0.1 for st in starts)
    assert starts[0] == starts[1] and starts[0] != starts[2]
    assert all(0.0 <= v <= 2.0 for v in starts[0])
    for entry in runs[0].extra["starts"]:
        assert isinstance(entry["return_status"], str) and entry["return_status"]
        assert {"objective", "iterations", "verified", "certified_x"} <= set(entry)
    total = sum(s["solve_time"] for s in runs[0].extra["starts"])
    assert runs[0].solve_time >= total - 1e-12
    json.loads(dumps_json(runs[0].to_dict()))


# ------------------------------------------------------------------------- objectives, constraints
def test_objective_forms_agree():
    psys = preload_system()
    x = ca.SX.sym("x", 1)
    forms = [[1.0], "s", S, ca.Function("f", [x], [x[0]]), lambda p: p[0]]
    values = [design_nonlinear(psys, f, 0.0, 2.0, n_starts=2).x[0] for f in forms]
    assert np.allclose(values, math.sqrt(0.5), atol=1e-6)
    res = design_nonlinear(psys, x[0], 0.0, 2.0, symbol=x, n_starts=2)
    assert res.x[0] == pytest.approx(math.sqrt(0.5), abs=1e-6)
    # a nonlinear objective, -(s - 1)^2, is largest at the criterion limit too
    res = design_nonlinear(psys, -((S - 1) ** 2), -2.0, 2.0, n_starts=3)
    assert res.x[0] == pytest.approx(math.sqrt(0.5), abs=1e-6)


@pytest.mark.parametrize("formulation", FORMS)
def test_user_constraints_bind(formulation):
    psys = preload_system()
    for constraint in (S - sp.Rational(3, 5), lambda p: p[0] - 0.6,
                       LinearConstraints(np.array([[1.0]]), np.array([0.6]))):
        res = design_nonlinear(psys, "s", 0.0, 2.0, constraints=[constraint],
                               formulation=formulation, n_starts=3)
        assert_recertified(res, psys.at, "damping_weighted")
        assert res.x[0] == pytest.approx(0.6, abs=1e-7)
        assert res.certified_x[0] <= 0.6 + 1e-9


def test_affine_family_input_and_cvxpy_agreement():
    fam = AffineFamily(M3, D3, K03, [S3 + T3], ["s"])
    res = design_nonlinear(fam, [1.0], 0.0, 3.0, n_starts=3)
    assert_recertified(res, fam.at, "damping_weighted")
    assert res.names == ("s",)
    for method in METHODS:
        nl = design_nonlinear(fam, [1.0], 0.0, 3.0, method=method, n_starts=3)
        cv = convex.max_parameter(fam, [1.0], LinearConstraints.box([0.0], [3.0]),
                                  method=method, exact=False)
        assert cv.status == "optimal"
        assert nl.x[0] == pytest.approx(cv.x[0], abs=1e-6)


def test_exact_counterpart_when_available():
    res = max_parameter_nonlinear(preload_system(), "s", (0.0, 2.0), n_starts=2, exact=True)
    assert res.ok
    assert isinstance(res.exact, ExactOptimum)
    assert res.exact.objective >= res.certified_objective - 1e-9


# ------------------------------------------------------------------------- errors
def test_invalid_input_is_refused():
    psys = preload_system()
    with pytest.raises(ValueError, match="formulation"):
        design_nonlinear(psys, "s", 0, 1, formulation="magic")
    with pytest.raises(ValueError, match="method"):
        design_nonlinear(psys, "s", 0, 1, method="best-guess")
    with pytest.raises(ValueError, match="n_starts"):
        design_nonlinear(psys, "s", 0, 1, n_starts=0)
    with pytest.raises(ModelError, match="closed_form"):
        design_nonlinear(three_dof_function(), [1.0], 0, 1, formulation="closed_form")
    with pytest.raises(ModelError, match="coefficient"):
        design_nonlinear(psys, [1.0, 2.0], 0, 1)
    with pytest.raises(ModelError, match="unknown parameter"):
        design_nonlinear(psys, "q", 0, 1)
    with pytest.raises(ModelError, match="empty"):
        design_nonlinear(psys, "s", 1, 0)
    with pytest.raises(ModelError, match="mapping"):
        max_parameter_nonlinear(mass_angle_system(), "phi", (0, 1))
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    with pytest.raises(ModelError, match="one vector"):
        Parametrization.create(ca.Function("f", [a, b], [a + b]))
    with pytest.raises(ModelError, match="must be a ParametricSystem"):
        Parametrization.create("M, Kd, Kp")
