"""Exact rational arithmetic: conversion, exact LDL^T, rounding-free certificates, Routh–Hurwitz."""

from __future__ import annotations

import dataclasses
import json
import math
import time
from decimal import Decimal, getcontext
from fractions import Fraction as F

import numpy as np
import pytest
import scipy.sparse as sparse
import sympy

import asymdesign as ad
from asymdesign.criteria import certificates
from asymdesign.errors import ModelError
from asymdesign.rational import (
    ExactCertificate,
    ExactStability,
    ExactSystem,
    as_exact_system,
    certify_exact,
    characteristic_polynomial_exact,
    hurwitz_exact,
    is_positive_definite_exact,
    to_rational_matrix,
)
from helpers.systems import random_system


def frac_matrix(A) -> list[list[F]]:
    return [[F(int(x)) for x in row] for row in np.asarray(A)]


def isotropic(d, k, t) -> ExactSystem:
    """M = I, Kd = d I, Kp = k I + t J: eigenvalues solve lambda^2 + d lambda + k +- i t = 0."""
    return ExactSystem([[1, 0], [0, 1]], [[d, 0], [0, d]], [[k, t], [-t, k]])


# ---------------------------------------------------------------------------------------------
# conversion
# ---------------------------------------------------------------------------------------------
def test_float_array_is_converted_by_its_exact_binary_value():
    A = np.array([[0.1, 2.0], [-3.5, 1e-300]])
    R = to_rational_matrix(A, "M")
    assert R[0][0] == F(0.1) and R[0][0] != F(1, 10)
    assert R[0][0] == F(3602879701896397, 2**55)
    assert R[0][1] == 2 and R[1][0] == F(-7, 2) and R[1][1] == F(1e-300)
    assert all(type(x) is F for row in R for x in row)
    # float32 and integer arrays, sparse matrices
    assert to_rational_matrix(np.array([[np.float32(0.1)]]))[0][0] == F(np.float32(0.1).item())
    assert to_rational_matrix(np.array([[1, -2]], dtype=np.int64)) == ((F(1), F(-2)),)
    assert to_rational_matrix(sparse.csr_matrix(np.eye(2))) == ((1, 0), (0, 1))


def test_mixed_exact_entries():
    R = to_rational_matrix(
        [["0.3", F(1, 3), sympy.Rational(2, 7)],
         [4, np.int32(5), Decimal("0.25")],
         ["1e-30", " 2/7 ", sympy.Integer(-9)]], "Kp")
    assert R == ((F(3, 10), F(1, 3), F(2, 7)), (F(4), F(5), F(1, 4)),
                 (F(1, 10**30), F(2, 7), F(-9)))
    S = to_rational_matrix(sympy.Matrix([[sympy.Rational(1, 3), 2], [0, sympy.Rational(-5, 4)]]))
    assert S == ((F(1, 3), F(2)), (F(0), F(-5, 4)))
    # a SymPy Float is a binary number: converted exactly, like a Python float
    assert to_rational_matrix([[sympy.Float(0.1)]])[0][0] == F(0.1)


@pytest.mark.parametrize("bad", [sympy.sqrt(2), sympy.Symbol("x"), sympy.pi, float("nan"),
                                 float("inf"), "abc", "sqrt(2)", 1 + 2j, True, None,
                                 sympy.nan, sympy.oo, Decimal("NaN")])
def test_non_rational_entries_are_rejected_naming_the_matrix(bad):
    with pytest.raises(ModelError, match=r"Kd\[1, 0\]"):
        to_rational_matrix([[1, 0], [bad, 1]], "Kd")


def test_bad_shapes_are_rejected():
    with pytest.raises(ModelError, match="ragged"):
        to_rational_matrix([[1, 2], [3]], "M")
    with pytest.raises(ModelError, match="2-D"):
        to_rational_matrix([1, 2], "M")
    with pytest.raises(ModelError, match="2-D"):
        to_rational_matrix(np.ones(3), "M")
    with pytest.raises(ModelError, match="2-D"):
        to_rational_matrix(3.0, "M")
    with pytest.raises(ModelError, match="real"):
        to_rational_matrix(np.eye(2) * 1j, "M")
    with pytest.raises(ModelError, match="boolean"):
        to_rational_matrix(np.eye(2, dtype=bool), "M")


# ---------------------------------------------------------------------------------------------
# exact system
# ---------------------------------------------------------------------------------------------
def test_exact_system_validation_messages():
    eye = [[1, 0], [0, 1]]
    with pytest.raises(ModelError, match=r"M is not exactly symmetric \(M\[0, 1\] = 1/3"):
        ExactSystem([[1, F(1, 3)], [F(1, 4), 1]], eye, eye)
    pivot_msg = r"M is not positive definite \(exact pivot -1/3 at row 2\)"
    with pytest.raises(ModelError, match=pivot_msg):
        ExactSystem([[1, 0, 0], [0, 1, 0], [0, 0, F(-1, 3)]], np.eye(3), np.eye(3))
    # singular PSD damping: zero pivot
    with pytest.raises(ModelError, match=r"Kd is not positive definite \(exact pivot 0 at row 1\)"):
        ExactSystem(eye, [[1, 1], [1, 1]], eye)
    with pytest.raises(ModelError, match="Kp has shape"):
        ExactSystem(eye, eye, [[1, 2, 3], [4, 5, 6]])
    with pytest.raises(ModelError, match="empty"):
        ExactSystem([], [], [])
    with pytest.raises(ModelError, match=r"Kp\[0, 1\]"):
        ExactSystem(eye, eye, [[1, sympy.sqrt(3)], [0, 1]])
    # the float System accepts a matrix that is symmetric only to 1e-10; the exact one does not
    with pytest.raises(ModelError, match="not exactly symmetric"):
        ExactSystem([[1, 0.5], [0.5 + 1e-13, 1]], eye, eye)


def test_exact_system_from_float_system_is_exact():
    s = random_system(3, 4, 2.0, 0.5)
    ex = ExactSystem.from_system(s)
    assert ex.n == 4 and ex == as_exact_system(s) and as_exact_system(ex) is ex
    for key in ("M", "Kd", "Kp"):
        A = np.asarray(getattr(s, key))
        R = getattr(ex, key)
        assert all(R[i][j] == F(float(A[i, j])) for i in range(4) for j in range(4))
        np.testing.assert_array_equal(np.asarray(getattr(ex.to_system(), key)), A)
    Kp = ex.Kp
    for i in range(4):
        for j in range(4):
            assert ex.Ks[i][j] + ex.Ka[i][j] == Kp[i][j]
            assert ex.Ks[i][j] == ex.Ks[j][i] and ex.Ka[i][j] == -ex.Ka[j][i]
    sparse_sys = ad.System(sparse.csr_matrix(np.asarray(s.M)), np.asarray(s.Kd), np.asarray(s.Kp))
    assert ExactSystem.from_system(sparse_sys) == ex
    with pytest.raises(TypeError):
        as_exact_system(np.eye(2))


def test_exact_system_to_dict_and_sympy_round_trip():
    ex = ExactSystem([[2, F(1, 3)], [F(1, 3), 1]], [["0.5", 0], [0, 1]], [[1, 2], [F(-7, 9), 3]],
                     name="demo")
    d = ex.to_dict()
    json.dumps(d)
    assert d["M"][0][1] == "1/3" and d["Kd"][0][0] == "1/2" and d["name"] == "demo"
    assert ExactSystem(d["M"], d["Kd"], d["Kp"]) == ex
    M, _, Kp = ex.to_sympy()
    assert M[0, 1] == sympy.Rational(1, 3) and Kp[1, 0] == sympy.Rational(-7, 9)


# ---------------------------------------------------------------------------------------------
# exact LDL^T
# ---------------------------------------------------------------------------------------------
def test_ldl_agrees_with_eigvalsh_on_random_symmetric_matrices():
    rng = np.random.default_rng(0)
    compared = {True: 0, False: 0}
    for trial in range(400):
        n = int(rng.integers(1, 7))
        B = rng.integers(-4, 5, (n, n))
        A = B + B.T + np.diag(rng.integers(-2, 12, n))
        if trial % 3 == 0:  # rational scaling of rows and columns (congruence by a diagonal)
            dvec = [F(int(rng.integers(1, 9)), int(rng.integers(1, 9))) for _ in range(n)]
            R = [[dvec[i] * int(A[i, j]) * dvec[j] for j in range(n)] for i in range(n)]
            Af = np.array([[float(x) for x in row] for row in R])
        else:
            R, Af = A.tolist(), A.astype(float)
        lam = np.linalg.eigvalsh(Af)[0]
        if abs(lam) < 1e-8:
            continue
        pd, pivots = is_positive_definite_exact(R)
        assert pd == (lam > 0), (A, lam, pivots)
        compared[pd] += 1
        if pd:
            assert len(pivots) == n and all(p > 0 for p in pivots)
            det = sympy.Matrix(R).det()
            assert sympy.Rational(np.prod([sympy.Rational(p.numerator, p.denominator)
                                           for p in pivots])) == det
        else:
            assert pivots[-1] <= 0 and all(p > 0 for p in pivots[:-1])
    assert compared[True] > 40 and compared[False] > 40


def test_ldl_rejects_singular_psd_matrices():
    rng = np.random.default_rng(1)
    for _ in range(100):
        n = int(rng.integers(2, 7))
        k = int(rng.integers(1, n))
        B = rng.integers(-3, 4, (n, k))
        A = (B @ B.T).tolist()  # positive semidefinite, rank <= k < n
        pd, pivots = is_positive_definite_exact(A)
        assert not pd
        assert pivots[-1] <= 0
    assert is_positive_definite_exact([[0]]) == (False, (F(0),))
    assert is_positive_definite_exact([["1e-40"]]) == (True, (F(1, 10**40),))
    # nearly singular: eigenvalue ~ 1e-30 that floats cannot resolve, but exact arithmetic can
    eps = F(1, 10**30)
    assert is_positive_definite_exact([[1, 1], [1, 1 + eps]])[0]
    assert not is_positive_definite_exact([[1, 1], [1, 1 - eps]])[0]


def test_ldl_requires_exact_symmetry():
    with pytest.raises(ModelError, match=r"A is not exactly symmetric"):
        is_positive_definite_exact([[2, 1], [0, 2]])
    with pytest.raises(ModelError, match="square"):
        is_positive_definite_exact([[2, 1, 0], [1, 2, 0]])


# ---------------------------------------------------------------------------------------------
# exact certificate
# ---------------------------------------------------------------------------------------------
def _random_spd_int(rng, n, lo=1, hi=4):
    B = rng.integers(-2, 3, (n, n))
    return B @ B.T + np.diag(rng.integers(lo, hi, n))


def _random_skew_int(rng, n):
    S = rng.integers(-3, 4, (n, n))
    S = S - S.T
    if n > 1 and not S.any():
        S[0, 1], S[1, 0] = 1, -1
    return S


FACTORS = (F(1, 2), F(9, 10), 1 - F(1, 10**6), 1 - F(1, 10**9), 1 + F(1, 10**9),
           1 + F(1, 10**6), F(3, 2), F(4), F(20), F(200))


def _rational_family(rng, n):
    """Integer M, Kd, Ks (sometimes indefinite) with rational scales, and a skew direction S."""
    M = frac_matrix(_random_spd_int(rng, n))
    dscale = F(int(rng.integers(1, 20)), int(rng.integers(1, 20)))
    Kd = [[dscale * x for x in row] for row in frac_matrix(_random_spd_int(rng, n))]
    Ks = frac_matrix(_random_spd_int(rng, n, 0, 3))
    if rng.random() < 0.1:
        Ks[0][0] -= 8  # usually makes Ks indefinite
    S = frac_matrix(_random_skew_int(rng, n))
    return M, Kd, Ks, S


def _with_skew(M, Kd, Ks, S, t):
    n = len(M)
    return ExactSystem(M, Kd, [[Ks[i][j] + t * S[i][j] for j in range(n)] for i in range(n)])


def _scaled(inv: ad.Invariants, t: float) -> ad.Invariants:
    return dataclasses.replace(inv, gamma=t * inv.gamma, gamma_d=t * inv.gamma_d,
                               err_gamma=t * inv.err_gamma, err_gamma_d=t * inv.err_gamma_d)


def test_exact_certificate_is_sound_and_decides_the_criterion_near_its_boundary():
    """Never certifies an unstable system (exact Hurwitz); decides the criterion near ratio 1.

    300 rational systems, n = 1..5: ``Ka`` scaled to factors of the float admissible scale from
    1/2 to 200, including 1 -+ 1e-6 and 1 -+ 1e-9 (within float rounding of the boundary).
    """
    rng = np.random.default_rng(2024)
    stats = {"certified": 0, "unstable": 0, "refuted": 0, "not applicable": 0, "systems": 0}
    for trial in range(40):
        n = 1 + trial % 5
        M, Kd, Ks, S = _rational_family(rng, n)
        unit = _with_skew(M, Kd, Ks, S, 1)
        best_factors = (FACTORS[trial % len(FACTORS)],)  # where "best" runs with its own floats
        unit_inv = ad.invariants(unit.to_system())
        applicable = unit_inv.alpha > 0 and unit_inv.gamma_d > 0
        # the float admissible scale 1/ratio of the damping-weighted criterion
        # (docs/theory.md, "Reported figures")
        scale = math.sqrt(unit_inv.alpha) / unit_inv.gamma_d if applicable else math.inf
        if not applicable:  # n = 1 (Ka = 0) or Ks indefinite
            stats["systems"] += 1
            stab = hurwitz_exact(unit)
            for method in ("shapiro", "damping_weighted"):
                cert = certify_exact(unit, method)
                assert not cert.certified or stab.stable
                assert cert.applicable == is_positive_definite_exact(unit.Ks)[0]
                assert cert.certified == cert.applicable  # Ka = 0: certified iff Ks > 0
            stats["not applicable"] += not cert.applicable
            continue
        for factor in FACTORS:
            ex = _with_skew(M, Kd, Ks, S, F(scale) * factor)
            stats["systems"] += 1
            stab = hurwitz_exact(ex)
            stats["unstable"] += not stab.stable
            methods = ("damping_weighted", "shapiro", "best") if factor in best_factors else (
                "damping_weighted", "shapiro")
            # float figures of the scaled system from the unit direction (gamma, gamma_d scale by
            # t) except where "best" runs: the floats only choose levels, the verdict is exact
            hint = None if factor in best_factors else _scaled(unit_inv, float(F(scale) * factor))
            certs = {m: certify_exact(ex, m, float_invariants=hint) for m in methods}
            for method, cert in certs.items():
                assert isinstance(cert, ExactCertificate)
                if cert.certified:
                    assert stab.stable, (trial, factor, method, cert)
                    assert all(cert.checks.values())
                # the exact refinement decides the criterion up to ~(3/5)^200
                assert cert.verdict in ("certified", "criterion fails"), cert
            dw, sh = certs["damping_weighted"], certs["shapiro"]
            assert not sh.certified or dw.certified  # Theorem 1 => damping-weighted, exactly
            if "best" in certs:
                assert certs["best"].certified == dw.certified
            if factor <= 1 - F(1, 10**6):
                assert dw.certified
            elif factor >= 1 + F(1, 10**6):
                assert dw.criterion_refuted and not dw.certified
            stats["certified"] += dw.certified
            stats["refuted"] += dw.criterion_refuted
    assert stats["systems"] >= 250
    assert stats["unstable"] >= 20 and stats["certified"] >= 60 and stats["refuted"] >= 60
    assert stats["not applicable"] >= 1


def test_float_certified_with_margin_implies_exact_certified_at_the_first_level():
    rng = np.random.default_rng(7)
    checked = {"shapiro": 0, "damping_weighted": 0}
    for seed in range(32):
        n = 2 + seed % 5
        s = random_system(seed, n, 1.0 + seed % 2, float(rng.uniform(0.01, 0.99)))
        float_certs = certificates(s)
        for method in checked:
            fc = float_certs[method]
            if not (fc.certified and fc.ratio < 0.99):
                continue
            ec = certify_exact(s, method)
            assert ec.certified, (seed, fc, ec)
            assert ec.refinements == 0  # the float-guided levels worked directly
            assert ec.float_ratio == pytest.approx(fc.ratio, rel=1e-9)
            levels = ec.levels
            assert levels["a"] < F(fc.alpha)
            if method == "shapiro":
                assert levels["b"] < F(fc.beta) and levels["c"] == levels["b"] ** 2 * levels["a"]
                assert levels["c"] > F(fc.gamma) ** 2 * (1 - F(1, 10**6))
                simple = (levels["a"], levels["b"])
            else:
                assert levels["a"] > F(fc.gamma_d) ** 2 * (1 - F(1, 10**6))
                simple = (levels["a"],)
            # levels are simple rationals, not float binary expansions
            assert all(v.denominator < 10**8 for v in simple)
            checked[method] += 1
    assert checked["shapiro"] >= 10 and checked["damping_weighted"] >= 20


def test_exact_certificate_proves_a_float_inconclusive_case():
    """M = I, Kd = 3/2 I, Ks = 4 I, Ka = t J: stable iff t < d sqrt(k) = 3 (both criteria too)."""
    d, k = F(3, 2), F(4)
    below = isotropic(d, k, 3 - F(1, 10**30))
    fc = ad.certify(below.to_system())
    assert not fc.certified and fc.inconclusive
    for method in ("best", "damping_weighted", "shapiro"):
        ec = certify_exact(below, method)
        assert ec.certified and ec.refinements > 0
        assert all(ec.checks.values())
    assert certify_exact(below).method == "damping_weighted"
    assert hurwitz_exact(below).stable

    above = isotropic(d, k, 3 + F(1, 10**30))
    assert not ad.certify(above.to_system()).certified
    for method in ("damping_weighted", "shapiro", "best"):
        ec = certify_exact(above, method)
        assert not ec.certified and ec.criterion_refuted and ec.verdict == "criterion fails"
        assert not any(ec.checks[name] for name in ec.checks if name != "Ks > 0")
    h = hurwitz_exact(above)
    assert not h.stable and not h.singular and h.sign_changes == 2

    # exactly on the boundary: the strict criterion fails; two roots on the imaginary axis
    on = isotropic(d, k, 3)
    assert certify_exact(on).criterion_refuted
    h = hurwitz_exact(on)
    assert not h.stable and h.singular and h.sign_changes is None


def test_exact_certificate_with_an_irrational_boundary():
    """k = 2, d = 1: boundary t = sqrt(2); t a rational 1e-40 below it is certified exactly."""
    getcontext().prec = 80
    root2 = F(Decimal(2).sqrt())  # 80 digits, within 1e-79 of sqrt(2)
    t = root2 - F(1, 10**40)
    assert t * t < 2 < (t + F(2, 10**40)) ** 2
    ex = isotropic(1, 2, t)
    assert not ad.certify(ex.to_system()).certified
    ec = certify_exact(ex)
    assert ec.certified and ec.refinements > 50
    assert t * t < ec.levels["a"] < 2
    ec = certify_exact(ex, "shapiro")
    assert ec.certified and t * t < ec.levels["c"] < 2
    assert hurwitz_exact(ex).stable
    # a small budget is not enough: undecided, which is neither a proof nor a refutation
    few = certify_exact(ex, max_refinements=5)
    assert not few.certified and not few.criterion_refuted and few.verdict == "undecided"
    assert "undecided" in few.reason
    assert not hurwitz_exact(isotropic(1, 2, root2 + F(1, 10**40))).stable


def test_damping_weighted_certifies_where_theorem_1_fails():
    # gamma = 5 > beta sqrt(alpha) = 1, but gamma_d = 5/10 < sqrt(alpha) = 1
    ex = ExactSystem([[1, 0], [0, 1]], [[1, 0], [0, 100]], [[1, 5], [-5, 1]])
    sh = certify_exact(ex, "shapiro")
    assert not sh.certified and sh.criterion_refuted
    dw = certify_exact(ex, "damping_weighted")
    assert dw.certified and dw.refinements == 0
    assert F(1, 4) < dw.levels["a"] < 1  # gamma_d^2 = 1/4 < a < alpha = 1
    best = certify_exact(ex)
    assert best.certified and best.method == "damping_weighted"
    assert hurwitz_exact(ex).stable


def test_symmetric_stiffness_and_not_applicable_cases():
    eye = [[1, 0], [0, 1]]
    sym = ExactSystem([[2, 1], [1, 2]], eye, [[3, 1], [1, 2]])  # Ka = 0
    for method in ("shapiro", "damping_weighted", "best"):
        c = certify_exact(sym, method)
        assert c.certified and c.float_ratio == 0.0
    indefinite = ExactSystem(eye, eye, [[1, 3], [1, 1]])  # Ks = [[1, 2], [2, 1]]
    c = certify_exact(indefinite)
    assert not c.applicable and not c.certified and c.verdict == "not applicable"
    assert c.checks == {"Ks > 0": False}
    singular = ExactSystem(eye, eye, [[1, 1], [1, 1]])
    assert not certify_exact(singular, "shapiro").applicable
    one = ExactSystem([[2]], [[F(1, 3)]], [["0.5"]])
    assert certify_exact(one).certified
    with pytest.raises(ValueError, match="unknown method"):
        certify_exact(sym, "lyapunov")
    with pytest.raises(ValueError, match="max_refinements"):
        certify_exact(sym, max_refinements=-1)


def test_exact_certificate_to_dict_is_json_friendly():
    ex = ExactSystem([[2, 1], [1, 3]], [[1, 0], [0, 2]], [[4, "0.3"], ["-0.2", 5]])
    for method in ("shapiro", "damping_weighted"):
        c = certify_exact(ex, method)
        d = c.to_dict()
        text = json.dumps(d, allow_nan=False)
        back = json.loads(text)
        assert back["certified"] is True and back["method"] == method
        for name, lev in back["levels"].items():
            assert F(lev["exact"]) == c.levels[name]
            assert "/" in lev["exact"] and lev["value"] == pytest.approx(float(c.levels[name]))
        assert set(back["checks"]) == set(c.checks)


# ---------------------------------------------------------------------------------------------
# exact characteristic polynomial and Routh–Hurwitz
# ---------------------------------------------------------------------------------------------
def test_one_dof_coefficients():
    for m, c, k, stable, changes in ((2, 3, 5, True, 0), (F(1, 3), F(1, 7), F(-2, 5), False, 1)):
        h = hurwitz_exact(ExactSystem([[m]], [[c]], [[k]]))
        assert h.coefficients == (m, c, k)
        assert h.stable is stable and h.sign_changes == changes
    zero = hurwitz_exact(ExactSystem([[1]], [[1]], [[0]]))
    assert zero.singular and not zero.stable and "zero root" in zero.reason


def test_two_dof_coefficients_by_hand():
    # (m1 l^2 + c1 l + k1)(m2 l^2 + c2 l + k2) + t^2 for M, Kd diagonal and Kp = [[k1, t], [-t, k2]]
    m1, m2, c1, c2, k1, k2, t = F(1), F(2), F(1, 2), F(3), F(2), F(5, 3), F(7, 4)
    ex = ExactSystem([[m1, 0], [0, m2]], [[c1, 0], [0, c2]], [[k1, t], [-t, k2]])
    a = characteristic_polynomial_exact(ex)
    expected = (m1 * m2, m1 * c2 + m2 * c1, m1 * k2 + m2 * k1 + c1 * c2, c1 * k2 + c2 * k1,
                k1 * k2 + t * t)
    assert a == expected
    h = hurwitz_exact(ex)
    a0, a1, a2, a3, a4 = expected  # docs/theory.md, "Exact references"
    assert h.stable == (all(x > 0 for x in expected) and a1 * a2 * a3 - a0 * a3**2 - a1**2 * a4 > 0)
    # a non-diagonal case: M = [[2, 1], [1, 1]], Kd = I, Kp = [[1, 1], [0, 1]]
    ex = ExactSystem([[2, 1], [1, 1]], [[1, 0], [0, 1]], [[1, 1], [0, 1]])
    # det [[2l^2 + l + 1, l^2 + 1], [l^2, l^2 + l + 1]]
    #   = (2 l^4 + 3 l^3 + 4 l^2 + 2 l + 1) - (l^4 + l^2) = l^4 + 3 l^3 + 3 l^2 + 2 l + 1
    assert characteristic_polynomial_exact(ex) == (1, 3, 3, 2, 1)
    # Routh rows (1, 3, 1), (3, 2), (7/3, 1), (5/7), (1)
    h = hurwitz_exact(ex)
    assert h.routh_first_column == (1, 3, F(7, 3), F(5, 7), 1) and h.stable


def test_characteristic_polynomial_matches_sympy():
    rng = np.random.default_rng(5)
    lam = sympy.Symbol("lambda")
    for n in (1, 2, 3):
        M = frac_matrix(_random_spd_int(rng, n))
        Kd = [[x / 3 for x in row] for row in frac_matrix(_random_spd_int(rng, n))]
        Kp = [[F(int(rng.integers(-5, 6)), int(rng.integers(1, 5))) for _ in range(n)]
              for _ in range(n)]
        ex = ExactSystem(M, Kd, Kp)
        Ms, Kds, Kps = ex.to_sympy()
        ref = sympy.Poly((lam**2 * Ms + lam * Kds + Kps).det(method="berkowitz"), lam)
        h = hurwitz_exact(ex)
        assert h.to_sympy(lam) == ref
        assert len(h.coefficients) == 2 * n + 1 and h.coefficients[0] == Ms.det()
        assert h.coefficients[-1] == Kps.det()


def test_hurwitz_agrees_with_the_spectral_abscissa():
    rng = np.random.default_rng(11)
    seen = {True: 0, False: 0}
    for seed in range(48):
        n = 1 + seed % 6
        s = random_system(seed, n, 1.5, float(rng.choice([0.5, 2.0, 5.0, 20.0, 100.0])),
                          indefinite=seed % 7 == 0)
        ev = ad.eigenvalues(s)
        if np.min(np.abs(ev.real)) < 1e-8:
            continue
        h = hurwitz_exact(s)
        assert h.stable == (ad.spectral_abscissa(s) < 0)
        assert not h.singular and h.sign_changes == int(np.sum(ev.real > 0))
        seen[h.stable] += 1
    assert seen[True] >= 8 and seen[False] >= 8


def test_marginal_symmetric_singular_stiffness():
    # Kp symmetric positive semidefinite and singular: a zero root, never asymptotically stable
    ex = ExactSystem([[2, 1], [1, 3]], [[1, 0], [0, 1]], [[1, 2], [2, 4]])
    h = hurwitz_exact(ex)
    assert h.coefficients[-1] == 0
    assert h.singular and not h.stable and h.sign_changes is None
    assert "zero root" in h.reason
    assert not certify_exact(ex).certified
    # damping 1e-40: roots -5e-41 +- i, asymptotically stable; floats would see a marginal case
    assert hurwitz_exact(isotropic(F(1, 10**40), 1, 0)).stable
    assert not hurwitz_exact(ExactSystem([[1]], [[F(1, 10**40)]], [[F(-1, 10**40)]])).stable


def test_hurwitz_size_limits_and_speed():
    s6 = random_system(4, 6, 2.0, 0.8)
    start = time.perf_counter()
    h = hurwitz_exact(s6)
    assert time.perf_counter() - start < 1.0
    assert h.stable == (ad.spectral_abscissa(s6) < 0)
    big = ExactSystem(np.eye(11), np.eye(11), np.eye(11))
    with pytest.raises(ValueError, match="max_n"):
        hurwitz_exact(big)
    with pytest.raises(ValueError, match="max_n"):
        hurwitz_exact(isotropic(1, 1, 0), max_n=1)
    assert hurwitz_exact(big, max_n=11).stable
    assert isinstance(h, ExactStability)
    d = h.to_dict()
    json.dumps(d, allow_nan=False)
    assert [F(c) for c in d["coefficients"]] == list(h.coefficients)
