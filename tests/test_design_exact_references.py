"""The exact references attached to design results (``DesignResult.exact``): regressions.

1. ``max_parameter`` with general constraints ``A x <= b``: the exact stable set of the
   follower system below is not convex, and the exact search used to pull IPOPT's (correct)
   end point back along the segment to its start, which leaves the stable set; it then returned
   the start labelled ``"optimal"`` (``exact_ratio = 1``).
2. ``min_damping`` when any damping suffices: the exact cost was an artefact of ``eps``
   (``4e-9``) and ``exact_ratio`` about ``1.5e8``.

Every returned exact point is checked against :func:`asymdesign.spectral_abscissa`, against an
independent evaluation (NumPy eigenvalues of the companion matrix, not the QZ pencil the
package uses) and against the constraints at the exact search's own tolerance (``1e-12``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import asymdesign as ad
from asymdesign.cli import main
from asymdesign.design import (
    EXACT_STATUSES,
    AffineFamily,
    DesignResult,
    ExactOptimum,
    LinearConstraints,
    max_parameter,
    min_damping,
)
from asymdesign.design import damping as damping_module
from asymdesign.design.exact import (
    METHOD_DERIVATIVE_FREE,
    METHOD_LIENARD_CHIPART,
    METHOD_LOWER_BOUND,
    exact_max_scale,
    exact_optimum,
    exact_optimum_nonlinear,
)
from asymdesign.design.exact_problem import ExactProblem, stability_margin
from asymdesign.examples import two_dof

EPS = 1e-9
J = np.array([[0.0, 1.0], [-1.0, 0.0]])
E = np.diag([0.0, 1.0])
KS = np.diag([2.0, 1.0])
#: Follower system of the design tutorial: Kp = diag(2, 1 + k) + s J, Kd = diag(0.3, 0.15).
FAMILY = AffineFamily(np.eye(2), np.diag([0.3, 0.15]), KS, [J, E], names=["s", "k"])
BOX = LinearConstraints.box([0.0, 0.0], [10.0, 1.0])
POLYTOPE = LinearConstraints(A=[[1.0, 1.0]], b=[1.0], lower=[0, 0], upper=[10, 1])
#: The exact flutter boundary at k = 0 (docs/tutorials/design_by_optimization.md).
S_EXACT = exact_max_scale(lambda t: FAMILY.at([t, 0.0]), 0.0, 2.0).objective


def companion_abscissa(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray) -> float:
    """Spectral abscissa from ``eig([[0, I], [-M^-1 Kp, -M^-1 Kd]])`` (not the package's QZ)."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    F = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Kp, -Minv @ Kd]])
    return float(np.max(np.linalg.eigvals(F).real))


def assert_exact_point(ex: ExactOptimum, system: ad.System, cons: LinearConstraints | None
                       ) -> None:
    """``ex.x`` is verified: exactly stable with margin ``eps`` (two evaluations) and inside
    the constraints to ``1e-12`` relative; ``ex.spectral_abscissa`` is the one at ``ex.x``."""
    assert ex.status in EXACT_STATUSES
    assert ex.x is not None and np.all(np.isfinite(ex.x))
    sa = ad.spectral_abscissa(system)
    assert sa <= -ex.eps
    assert ex.spectral_abscissa == pytest.approx(sa, abs=1e-15)
    assert companion_abscissa(np.asarray(system.M), np.asarray(system.Kd),
                              np.asarray(system.Kp)) < -0.5 * ex.eps
    if cons is not None:
        assert cons.satisfied(np.asarray(ex.x), tol=1e-12)


# ---------------------------------------------------------------------------------------------
# 1. max_parameter with general constraints
# ---------------------------------------------------------------------------------------------
def test_stable_set_is_not_convex_so_pulling_back_to_start_fails():
    """The mechanism of the bug: from the criterion's certified point (on s + k = 1) the
    segment to the exact optimum (S_EXACT, 0) leaves the exact stable set (at k = 0 the
    boundary falls faster in k than the segment does), so a pull-back toward the start finds
    nothing; the repair (anchors next to the candidate) finds the boundary point next to it."""
    start = np.array([0.27834256526094975, 0.7216574328987211])  # max_parameter's certified_x
    x_c = np.array([0.5312459173545121, -9.956029112245801e-09])  # IPOPT's end point from it
    mid = 0.5 * (start + np.array([S_EXACT, 0.0]))
    assert ad.spectral_abscissa(FAMILY.at(start)) < -0.01
    assert ad.spectral_abscissa(FAMILY.at(mid)) > 0.0  # the segment leaves the stable set
    prob = ExactProblem(2, start, EPS, stability_margin(FAMILY.at, EPS), lambda x: float(x[0]),
                        np.array([0.0, 0.0]), np.array([10.0, 1.0]), np.array([[1.0, 1.0]]),
                        np.array([1.0]), np.array([1.9, 1.0]), 1e6, np.array([1.0, 0.0]))
    assert prob.verified(start) and not prob.verified(x_c)
    assert prob.pull_back(x_c) is None
    x_v = prob.repair(x_c)
    assert x_v is not None and prob.verified(x_v)
    assert x_v[0] == pytest.approx(S_EXACT, rel=1e-8) and x_v[1] == 0.0


def test_reproducer_general_constraints():
    """The user's reproducer: s + k <= 1 does not bind at the exact optimum (S_EXACT, 0), which
    is better than both the certified point and the user's exactly stable (0.5, 0)."""
    r = max_parameter(FAMILY, [1.0, 0.0], POLYTOPE)
    assert r.ok and r.objective == pytest.approx(0.2783425668, rel=1e-7)
    ex = r.exact
    assert ex.status == "optimal" and ex.method == METHOD_LIENARD_CHIPART
    assert_exact_point(ex, FAMILY.at(ex.x), POLYTOPE)
    assert ad.spectral_abscissa(FAMILY.at([0.5, 0.0])) < -EPS  # the user's point
    assert ex.objective > 0.5
    assert ex.x[0] == pytest.approx(S_EXACT, rel=1e-7) and ex.x[1] == pytest.approx(0, abs=1e-9)
    assert r.exact_ratio == pytest.approx(r.objective / S_EXACT, rel=1e-7)
    assert r.exact_ratio == pytest.approx(0.52394, abs=1e-5)
    assert "verified local optimum" in ex.message


def test_bounds_only_case_unchanged():
    r = max_parameter(FAMILY, [1.0, 0.0], BOX)
    ex = r.exact
    assert ex.status == "optimal" and ex.method == METHOD_LIENARD_CHIPART
    assert_exact_point(ex, FAMILY.at(ex.x), BOX)
    assert ex.x[0] == pytest.approx(S_EXACT, rel=1e-7) and ex.x[1] == pytest.approx(0, abs=1e-9)
    assert r.exact_ratio == pytest.approx(0.5647102, abs=1e-6)


@pytest.mark.parametrize("algorithm", ["lienard-chipart", "derivative-free"])
@pytest.mark.parametrize("A, b", [([[1.0, 1.0]], [1.0]),           # does not bind at the optimum
                                  ([[1.0, 1.0]], [0.45]),          # binds: s + k <= 0.45
                                  ([[1.0, 0.0], [-1.0, 2.0]], [0.4, 0.5])])
def test_exact_points_inside_polytopes_match_a_dense_grid(algorithm, A, b):
    """Every returned point is verified, and no exactly stable point of a dense grid of the
    polytope beats it by more than the grid spacing."""
    cons = LinearConstraints(A=A, b=b, lower=[0, 0], upper=[10, 1])
    start = np.array([0.05, 0.2])
    assert cons.satisfied(start) and ad.spectral_abscissa(FAMILY.at(start)) < -EPS
    ex = exact_optimum(FAMILY, [1.0, 0.0], cons, start=start, algorithm=algorithm)
    assert ex.status == "optimal"
    assert ex.method == (METHOD_LIENARD_CHIPART if algorithm == "lienard-chipart"
                         else METHOD_DERIVATIVE_FREE)
    assert_exact_point(ex, FAMILY.at(ex.x), cons)
    g = np.linspace(0.0, 1.0, 101)  # s and k on [0, 1] (s > 0.54 is unstable for every k)
    best = -math.inf
    for s in g:
        for k in g:
            x = np.array([s, k])
            if s > best and cons.satisfied(x, tol=0.0) and companion_abscissa(
                    FAMILY.M, FAMILY.Kd, FAMILY.Kp(x)) <= -EPS:
                best = s
    assert ex.objective >= best - 1e-9
    assert ex.objective <= best + 0.01 + 1e-9


def test_unverifiable_solver_optimum_is_not_labelled_optimal(monkeypatch):
    """When the local solves converge to a better point that cannot be verified, the start
    comes back as a verified feasible point, status "feasible" (never "optimal"), and the
    design carries no exact_ratio."""
    monkeypatch.setattr(ExactProblem, "repair", lambda self, x_c, anchors=(): None)
    start = np.array([0.27834257, 0.72165743])
    ex = exact_optimum(FAMILY, [1.0, 0.0], POLYTOPE, start=start)
    assert ex.status == "feasible" and np.array_equal(ex.x, start)
    assert "no verified point better than start" in ex.message
    assert "local optimality is not" in ex.message
    assert_exact_point(ex, FAMILY.at(ex.x), POLYTOPE)
    monkeypatch.undo()
    r = max_parameter(FAMILY, [1.0, 0.0], POLYTOPE, exact=False)
    assert r.exact_ratio is None
    assert replace(r, exact=ex).exact_ratio is None
    # the same point labelled optimal would give criterion / start = 1
    assert replace(r, exact=replace(ex, status="optimal")).exact_ratio == pytest.approx(1.0)


def test_design_command_with_constraints(tmp_path, capsys):
    """``asymdesign design`` with constraints = ["s + k <= 1"] used to print
    "criterion / exact: 1.0000"."""
    p = tmp_path / "follower.toml"
    p.write_text('''name = "follower"
[parameters]
s = {}
k = {}
[system]
M  = [[1, 0], [0, 1]]
Kd = [["3/10", 0], [0, "3/20"]]
Kp = [[2, "s"], ["-s", "1 + k"]]
[design]
problem = "max_parameter"
method = "damping_weighted"
objective = "s"
bounds = { s = [0, 10], k = [0, 1] }
constraints = ["s + k <= 1"]
''')
    assert main(["design", str(p)]) == 0
    out = capsys.readouterr().out
    assert "criterion / exact: 0.5239" in out
    assert "(lienard-chipart + ipopt, optimal" in out
    assert "criterion / exact: 1.0000" not in out


# ---------------------------------------------------------------------------------------------
# exact_ratio
# ---------------------------------------------------------------------------------------------
def _result(objective: float, exact: ExactOptimum | None) -> DesignResult:
    return DesignResult("max_parameter", "damping_weighted", "optimal", np.array([objective]),
                        objective, np.array([objective]), None, objective, "CLARABEL",
                        "solved", 0.0, 1, exact)


@pytest.mark.parametrize("status, crit, ex_obj, expected", [
    ("optimal", 1.0, 2.0, 0.5),
    ("optimal", -1.0, -2.0, None),       # objectives of either sign: no ratio
    ("optimal", 1.0, 0.0, None),
    ("optimal", 1.0, math.inf, None),
    ("feasible", 1.0, 2.0, None),        # a lower bound of the exact optimum only
    ("failed", 1.0, 2.0, None),
    ("unbounded", 1.0, 1e7, None),
    ("not_attained", 0.6, 6e-9, None),   # a cost of the order of eps
])
def test_exact_ratio_only_for_optimal_positive_finite(status, crit, ex_obj, expected):
    ex = ExactOptimum(np.array([ex_obj]), ex_obj, "derivative-free", status, -1e-9, 1e-9)
    ratio = _result(crit, ex).exact_ratio
    assert ratio == expected
    assert _result(crit, ex).to_dict()["exact_ratio"] == expected


# ---------------------------------------------------------------------------------------------
# 2. min_damping when any damping suffices
# ---------------------------------------------------------------------------------------------
DIAG = [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])]
DAMPER_BOX = LinearConstraints.box([0, 0], [10, 10])


def test_min_damping_any_damping_suffices(monkeypatch):
    """Kp = Ks + 0.3 J has real eigenvalues: undamped it is marginally stable and any damping
    c I gives abscissa -c/2. The exact infimum is 0, not attained with the margin eps: status
    "not_attained", no exact_ratio (it was 1.5e8), decided without the derivative-free search."""
    def no_search(*args, **kwargs):
        raise AssertionError("the derivative-free search should not run")

    monkeypatch.setattr(damping_module, "exact_optimum_nonlinear", no_search)
    Kp = KS + 0.3 * J
    md = min_damping(np.eye(2), Kp, np.zeros((2, 2)), DIAG, [1.0, 1.0], DAMPER_BOX,
                     names=["c1", "c2"])
    assert md.ok and md.objective == pytest.approx(0.6, rel=1e-6)
    ex = md.exact
    assert ex.status == "not_attained" and ex.method == METHOD_LOWER_BOUND
    assert md.exact_ratio is None and md.to_dict()["exact_ratio"] is None
    assert "exact infimum 0" in ex.message and "no criterion / exact ratio" in ex.message
    assert 0.0 < ex.objective <= 1e-6 * md.objective
    Kd = np.diag(ex.x)
    assert_exact_point(ex, ad.System(np.eye(2), Kd, Kp), DAMPER_BOX)
    assert ad.spectral_abscissa(ad.System(np.eye(2), np.zeros((2, 2)), Kp)) > -EPS


def test_min_damping_cheapest_point_already_stable(monkeypatch):
    """With Kd0 = 0.1 I the system is exactly stable without added damping (abscissa -0.05)
    although the criterion asks for some: the exact optimum is y = 0, attained (status
    "optimal", a global optimum), and the ratio to a zero cost is not given."""
    monkeypatch.setattr(damping_module, "exact_optimum_nonlinear",
                        lambda *a, **k: pytest.fail("the search should not run"))
    Kp = KS + 0.3 * J
    md = min_damping(np.eye(2), Kp, 0.1 * np.eye(2), DIAG, [1.0, 1.0], DAMPER_BOX)
    assert md.ok and md.objective > 0.1
    ex = md.exact
    assert ex.status == "optimal" and ex.method == METHOD_LOWER_BOUND
    assert np.array_equal(ex.x, [0.0, 0.0]) and ex.objective == 0.0
    assert md.exact_ratio is None
    assert_exact_point(ex, ad.System(np.eye(2), 0.1 * np.eye(2), Kp), DAMPER_BOX)


def test_min_damping_stability_binds():
    """Kp = I + 0.3 J flutters undamped (examples/design_min_damping.toml): the exact minimum
    needs damping, is found by the search and gives a meaningful ratio >= 1."""
    Kp = np.eye(2) + 0.3 * J
    md = min_damping(np.eye(2), Kp, np.zeros((2, 2)), DIAG, [1.0, 2.0], DAMPER_BOX)
    ex = md.exact
    assert ex.status == "optimal" and ex.method == METHOD_DERIVATIVE_FREE
    assert_exact_point(ex, ad.System(np.eye(2), np.diag(ex.x), Kp), DAMPER_BOX)
    assert ex.objective > 1e-3
    assert md.exact_ratio is not None and md.exact_ratio >= 1.0 - 1e-6
    # no cheaper exactly stable damper pair on a grid
    g = np.linspace(0.0, 1.0, 41)
    cheapest = min(c1 + 2 * c2 for c1 in g for c2 in g
                   if companion_abscissa(np.eye(2), np.diag([c1, c2]), Kp) <= -EPS)
    assert ex.objective <= cheapest + 1e-9


def test_exact_optimum_nonlinear_minimize_reports_its_own_sign():
    """minimize=True: ``objective`` and the message are in the user's sign."""
    t_star = exact_max_scale(two_dof, 0.0, 4.0).objective
    ex = exact_optimum_nonlinear(lambda p: two_dof(4.0 - p[0]), lambda p: p[0], [0.0], [4.0],
                                 start=[3.9], minimize=True)
    assert ex.status == "optimal"
    assert ex.objective == pytest.approx(4.0 - t_star, rel=1e-7)
    assert ex.objective == pytest.approx(ex.x[0])
    assert "from 3.9 to" in ex.message
    assert ad.spectral_abscissa(two_dof(4.0 - ex.x[0])) <= -EPS
