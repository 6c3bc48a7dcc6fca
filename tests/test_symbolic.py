"""Symbolic derivations agree with the numeric core."""

from __future__ import annotations

import math
import re
import shutil
import subprocess

import numpy as np
import pytest
import sympy as sp

import asymdesign as ad
from asymdesign.examples import grasp3
from asymdesign.symbolic import (
    ParametricSystem,
    characteristic_polynomial,
    derive,
    exact_region,
    solve_inequalities,
)

s, k = sp.symbols("s k", real=True)
R = sp.Rational


def two_dof_family() -> ParametricSystem:
    M = [[1, 0], [0, 2]]
    Kd = [[R(2, 5), R(1, 10)], [R(1, 10), R(3, 10)]]
    Kp = sp.Matrix([[3, -R(1, 2) + s], [-R(1, 2) - s, 2]])
    return ParametricSystem(M, Kd, Kp, [s], name="two_dof")


def parametric_mass_family() -> ParametricSystem:
    """M and Ks depend on the parameter too: beta(s) is a genuine closed form."""
    M = sp.Matrix([[1 + s / 4, 0], [0, 2]])
    Kd = sp.Matrix([[R(1, 2) + s / 10, R(1, 10)], [R(1, 10), R(3, 10)]])
    Kp = sp.Matrix([[3 + s, s], [-s, 2]])
    return ParametricSystem(M, Kd, Kp, [s])


def grasp3_family() -> ParametricSystem:
    """The 3-DOF grasp-like example as an exact rational affine family in t."""
    t = sp.Symbol("t", real=True)
    a, b = grasp3(0.0), grasp3(1.0)

    def rat(X):
        return sp.Matrix(np.asarray(X).shape[0], np.asarray(X).shape[1],
                         lambda i, j: R(repr(float(np.asarray(X)[i, j]))))

    K0, K1 = rat(a.Kp), rat(b.Kp)
    return ParametricSystem(rat(a.M), rat(a.Kd), K0 + t * (K1 - K0), [t], name="grasp3")


FAMILIES = [two_dof_family, parametric_mass_family, grasp3_family]


@pytest.mark.parametrize("make", FAMILIES)
def test_closed_forms_match_numeric(make):
    ps = make()
    rng = np.random.default_rng(0)
    for method in ad.METHODS:
        d = derive(ps, method, exact=False)
        for val in rng.uniform(0.0, 0.5, 8):
            inv = ad.invariants(ps.at([val]))
            sub = {ps.params[0]: R(repr(float(val)))}
            for name in ("alpha", "beta", "gamma", "gamma_d"):
                expr = getattr(d, name)
                if expr is None:
                    continue
                got = float(sp.N(sp.sympify(expr).subs(sub), 30))
                assert got == pytest.approx(getattr(inv, name), rel=1e-9, abs=1e-12), name


@pytest.mark.parametrize("make", FAMILIES)
@pytest.mark.parametrize("method", ad.METHODS)
def test_conditions_match_certificate(make, method):
    ps = make()
    d = derive(ps, method, exact=False)
    if not d.conditions:
        pytest.skip("no closed-form condition for this family/method")
    for val in np.linspace(0.0, 1.0, 41):
        sub = {ps.params[0]: R(repr(float(val)))}
        holds = all(float(sp.N(c.subs(sub), 40)) > 0 for c in d.conditions)
        cert = ad.certify(ps.at([val]), method)
        if cert.inconclusive or abs(cert.ratio - 1) < 1e-6:
            continue
        assert holds == cert.certified, (val, cert)


@pytest.mark.parametrize("make", FAMILIES)
@pytest.mark.parametrize("method", ad.METHODS)
def test_interval_endpoints_match_numeric_boundary(make, method):
    ps = make()
    d = derive(ps, method, domain=(0, 4))
    if d.admissible is None:
        pytest.skip("no closed-form condition for this family/method")
    num = ad.stability_boundary(lambda t: ps.at([t]), 0.0, 4.0, methods=[method], n_grid=401,
                                xtol=1e-13, rtol=0.0)
    lo, hi = d.admissible.component(0.0)
    assert lo == 0.0
    assert hi == pytest.approx(num.criteria[method].t, rel=1e-9)
    _, ex_hi = d.exact.set.component(0.0)
    assert ex_hi == pytest.approx(num.exact.t, rel=1e-9)
    assert hi <= ex_hi


@pytest.mark.parametrize("make", FAMILIES)
def test_exact_region_agrees_with_spectral_abscissa_on_grid(make):
    ps = make()
    region = exact_region(ps, domain=sp.Interval(-3, 3))
    ends = [e for iv in region.set.intervals() for e in iv]
    checked = 0
    for val in np.linspace(-3.0, 3.0, 301):
        if any(abs(val - e) < 1e-7 for e in ends if math.isfinite(e)):
            continue
        assert region.set.contains(val) == ad.is_stable(ps.at([val])), val
        checked += 1
    assert checked > 250


def test_two_dof_exact_closed_form():
    d = derive(two_dof_family(), "damping_weighted", domain=(0, 10))
    # exact region: s^2 < 26203/12100
    assert d.exact.set.set == sp.Interval.Ropen(0, sp.sqrt(26203) / 110)
    assert d.admissible.exact and d.admissible.method == "exact roots"
    assert 0 < d.measure_ratio < 1


def test_characteristic_polynomial_n2():
    ps = ParametricSystem(sp.eye(2), sp.diag(R(1, 2), 1), sp.Matrix([[2, s], [-s, 1]]), [s])
    p = characteristic_polynomial(ps).as_expr()
    lam = sp.Symbol("lambda")
    expected = sp.expand((lam**2 + lam / 2 + 2) * (lam**2 + lam + 1) + s**2)
    assert sp.expand(p - expected) == 0


def test_two_parameters_boundary_and_fixed():
    M = sp.eye(2)
    Kd = sp.diag(R(1, 2), 1)
    Kp = sp.Matrix([[k, s], [-s, 1]])
    ps = ParametricSystem(M, Kd, Kp, [s, k])
    d = derive(ps, "damping_weighted")
    assert d.admissible is None
    eqs = d.boundary()
    assert eqs and all(isinstance(e, sp.Eq) for e in eqs)
    assert {s, k} <= set().union(*(e.free_symbols for e in eqs))
    d2 = derive(ps, "damping_weighted", parameter="s", fixed={"k": 2}, domain=(0, 5))
    # gamma_d = |s| / sqrt(1/2), alpha = 1 for k = 2: s < sqrt(1/2)
    _, hi = d2.admissible.component(0.0)
    assert hi == pytest.approx(math.sqrt(0.5), rel=1e-12)
    with pytest.raises(ValueError, match="fix the other parameter"):
        derive(ps, "damping_weighted", parameter="s")


def test_larger_n_says_no_closed_form():
    ps = ParametricSystem(sp.eye(4), sp.eye(4), sp.eye(4) + s * sp.Matrix(4, 4, lambda i, j:
                          1 if j == i + 1 else (-1 if i == j + 1 else 0)), [s])
    d = derive(ps, "damping_weighted")
    assert d.alpha is None and d.gamma is None and not d.conditions
    assert any("no closed form" in note for note in d.notes)


def test_shapiro_n3_parametric_mass_is_not_closed():
    t = sp.Symbol("t", real=True)
    ps = ParametricSystem(sp.diag(1 + t, 1, 2), sp.diag(1, 2, 3), sp.eye(3) * 3, [t])
    d = derive(ps, "shapiro")
    assert not d.conditions and any("no" in note and "closed-form" in note for note in d.notes)


def test_lambdify_matches_certify():
    for make in FAMILIES:
        ps = make()
        for method in ad.METHODS:
            f = derive(ps, method, exact=False).lambdify()
            vals = np.linspace(0.0, 1.0, 57)
            out = f(vals)
            for i, v in enumerate(vals):
                c = ad.certify(ps.at([v]), method)
                assert out["ratio"][i] == pytest.approx(c.ratio, rel=1e-8, abs=1e-12)
                if abs(c.ratio - 1) > 1e-6:
                    assert bool(out["certified"][i]) == c.certified


def test_to_casadi_matches_at():
    ps = parametric_mass_family()
    f = ps.to_casadi()
    M, Kd, Kp = f(0.7)
    sys_ = ps.at([0.7])
    np.testing.assert_allclose(np.array(M), sys_.M, rtol=1e-14)
    np.testing.assert_allclose(np.array(Kd), sys_.Kd, rtol=1e-14)
    np.testing.assert_allclose(np.array(Kp), sys_.Kp, rtol=1e-14)


def test_parametric_system_errors():
    with pytest.raises(ad.ModelError, match="undeclared symbol"):
        ParametricSystem(sp.eye(2), sp.eye(2), sp.Matrix([[1, k], [0, 1]]), [s])
    with pytest.raises(ad.ModelError, match="M is not symmetric"):
        ParametricSystem(sp.Matrix([[1, s], [0, 1]]), sp.eye(2), sp.eye(2), [s])
    with pytest.raises(ad.ModelError, match="string"):
        ParametricSystem(sp.eye(2), sp.eye(2), [["1", "s"], ["0", "1"]], [s])
    with pytest.raises(ad.ModelError, match="declared twice"):
        ParametricSystem(sp.eye(2), sp.eye(2), sp.eye(2), ["s", "s"])
    ps = two_dof_family()
    with pytest.raises(ad.ModelError, match="missing value"):
        ps.at({})
    with pytest.raises(ad.ModelError, match="Kd is not positive semidefinite"):
        ParametricSystem(sp.eye(2), sp.diag(1, s), sp.eye(2), [s]).at([-1.0])


def test_solve_inequalities_exact_and_fallback():
    x = sp.Symbol("x", real=True)
    res = solve_inequalities([x * (2 - x), 1 / (x - R(1, 2))], x)
    assert res.set == sp.Interval.open(R(1, 2), 2)
    trig = solve_inequalities([sp.cos(x)], x, sp.Interval(0, 3))
    assert not trig.exact
    (lo, hi), = trig.intervals()
    assert lo == 0.0 and hi == pytest.approx(math.pi / 2, abs=1e-12)


def test_theorem1_endpoint_is_algebraic_not_a_float():
    """Issue 18: Theorem 1's endpoint (coefficients in QQ(sqrt(33))) was a 50-digit Float
    labelled exact; it is the exact root of the norm polynomial (a CRootOf)."""
    d = derive(two_dof_family(), "shapiro", domain=(0, 4))
    adm = d.admissible
    assert adm.exact and adm.method == "algebraic roots" and adm.tolerance == 0.0
    (iv,) = [adm.set] if isinstance(adm.set, sp.Interval) else adm.set.args
    assert iv.start == 0 and not iv.left_open and iv.right_open
    end = iv.end
    assert isinstance(end, sp.CRootOf) and not end.atoms(sp.Float)
    # it is a root of the criterion's condition (which has sqrt(33) in its coefficients)
    for cond in d.conditions:
        num = sp.fraction(sp.together(cond))[0]
        if sp.Poly(num, s).degree() == 4:
            assert abs(sp.N(num.subs(s, end), 60)) < 1e-45
    assert float(end) == pytest.approx(0.18008404556875522, rel=1e-15)


def test_algebraic_coefficients_conjugate_roots_are_not_cut_points():
    x = sp.Symbol("x", real=True)
    # x + sqrt(2) > 0: the norm x^2 - 2 also has the root +sqrt(2), which must not split the set
    res = solve_inequalities([x + sp.sqrt(2)], x, sp.Interval(-3, 3))
    assert res.exact and res.method == "algebraic roots"
    assert res.set == sp.Interval.Lopen(-sp.sqrt(2), 3)
    assert res.contains(math.sqrt(2))


def test_non_algebraic_coefficients_are_numeric():
    x = sp.Symbol("x", real=True)
    res = solve_inequalities([x - sp.pi], x, sp.Interval(0, 4))
    assert not res.exact and res.method == "numeric roots (50 digits)" and res.tolerance > 0
    (lo, hi), = res.intervals()
    assert lo == pytest.approx(math.pi, abs=1e-15) and hi == 4.0


def _balanced(tex: str) -> bool:
    depth = 0
    for i, ch in enumerate(tex):
        if ch in "{}" and i > 0 and tex[i - 1] == "\\":
            continue
        depth += {"{": 1, "}": -1}.get(ch, 0)
        if depth < 0:
            return False
    return depth == 0


def test_latex_well_formed():
    for make in FAMILIES:
        for method in ad.METHODS:
            d = derive(make(), method, domain=(0, 4))
            tex = d.to_latex()
            assert _balanced(tex)
            begins = re.findall(r"\\begin\{(\w+\*?)\}", tex)
            ends = re.findall(r"\\end\{(\w+\*?)\}", tex)
            assert begins == ends
            assert tex.count(r"\[") == tex.count(r"\]")
            assert r"\alpha" in tex and "Admissible set" in tex and "Exact stability" in tex
            full = derivation_standalone(d)
            assert full.startswith(r"\documentclass") and full.rstrip().endswith(r"\end{document}")
            assert d._repr_latex_().startswith("$")


def derivation_standalone(d):
    from asymdesign.symbolic.latex import derivation_latex

    return derivation_latex(d, standalone=True)


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex not installed")
def test_latex_compiles(tmp_path):
    from asymdesign.symbolic.latex import study_latex

    derivs = [derive(make(), m, domain=(0, 4)) for make in FAMILIES for m in ad.METHODS]
    tex = tmp_path / "d.tex"
    tex.write_text(study_latex("all families", derivs))
    proc = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", tex.name],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:]
    assert (tmp_path / "d.pdf").stat().st_size > 1000


def test_constant_mass_must_be_positive_definite_and_fixed_values_respect_assumptions():
    with pytest.raises(ad.ModelError, match="M is not positive definite"):
        ParametricSystem(sp.diag(1, -1), sp.eye(2), sp.Matrix([[2, s], [-s, 1]]), [s])
    c = sp.Symbol("c", positive=True)
    ps = ParametricSystem(sp.eye(2), sp.diag(c, c / 2), sp.Matrix([[2, s], [-s, 1]]), [s, c])
    with pytest.raises(ad.ModelError, match="declared positive but fixed to -3/10"):
        ps.subs({"c": R(-3, 10)})


def test_solve_inequalities_refuses_strings():
    x = sp.Symbol("x", real=True)
    with pytest.raises(TypeError, match="not strings"):
        solve_inequalities(["__import__('os').system('true') + x"], x)
