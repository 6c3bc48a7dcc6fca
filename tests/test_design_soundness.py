"""Soundness of the design paths (review issue 11).

* Every certificate a design returns covers the matrices the user builds: ``K0 + sum x_i K_i``
  and ``Kd0 + sum y_j D_j`` formed in floating point, with the rounding of that formation charged
  as an :class:`asymdesign.InputUncertainty`. Checked in exact rational arithmetic on isotropic
  systems, where the damping-weighted criterion is exact (certified iff exactly stable).
* A Rust panic of Clarabel (``pyo3_runtime.PanicException``, a ``BaseException``) becomes a
  ``"failed"`` design status instead of escaping every ``except Exception``.
"""

from __future__ import annotations

from fractions import Fraction

import cvxpy as cp
import numpy as np
import pytest

import asymdesign as ad
from asymdesign.criteria import InputUncertainty
from asymdesign.design import (
    AffineFamily,
    LinearConstraints,
    back_off,
    conic,
    convex,
    damping,
    verify,
)
from asymdesign.design.convex import max_asymmetry, max_parameter, min_damping
from asymdesign.design.family import formation_error
from asymdesign.rational import ExactSystem, hurwitz_exact

I2 = np.eye(2)
J = np.array([[0.0, 1.0], [-1.0, 0.0]])
ONE, ZERO = Fraction(1), Fraction(0)

# The reproducer of issue 11 (5): a huge offset cancelled by a large multiple of a direction,
# so that forming Kd0 + y D rounds by ~1e-3 of a result of ~1.29.
KD0, DIR, ASYM = 8.28e12, -0.5349, 1.29194


def exact_isotropic(kd: Fraction, k: Fraction, asym: Fraction) -> ExactSystem:
    """``M = I``, ``Kd = kd I``, ``Kp = k I + asym J`` with exact rational entries."""
    return ExactSystem([[ONE, ZERO], [ZERO, ONE]], [[kd, ZERO], [ZERO, kd]],
                       [[k, asym], [-asym, k]])


def exact_ratio(kd: Fraction, k: Fraction, asym: Fraction) -> float:
    """Damping-weighted ratio ``gamma_d/sqrt(alpha) = |asym|/(kd sqrt(k))`` (exact for k = 1)."""
    assert k == 1
    return float(abs(asym) / kd)


def assert_exactly_stable(kd: Fraction, k: Fraction, asym: Fraction) -> None:
    assert exact_ratio(kd, k, asym) < 1.0
    assert hurwitz_exact(exact_isotropic(kd, k, asym)).stable


# ------------------------------------------------------------------------- formation error
def exact_formation_error_norm(K0: np.ndarray, K: list[np.ndarray], x: list[float],
                               formed: np.ndarray | None = None) -> Fraction:
    """``max(||sym E||_1, ||skew E||_1)`` of ``E = formed - (K0 + sum x_i K_i)`` (exact).

    ``formed`` defaults to :meth:`AffineFamily.Kp`, the float matrix the family certifies.
    """
    if formed is None:
        formed = AffineFamily(np.eye(K0.shape[0]), np.eye(K0.shape[0]), K0, K).Kp(x)
    n = K0.shape[0]
    terms = list(zip(x, K, strict=True))
    E = [[Fraction(float(formed[i, j])) - Fraction(float(K0[i, j]))
          - sum((Fraction(float(xt)) * Fraction(float(Kt[i, j])) for xt, Kt in terms), ZERO)
          for j in range(n)] for i in range(n)]
    sym = max(sum(abs(E[i][j] + E[j][i]) / 2 for i in range(n)) for j in range(n))
    skew = max(sum(abs(E[i][j] - E[j][i]) / 2 for i in range(n)) for j in range(n))
    return max(sym, skew)


def test_formation_error_bounds_the_symmetric_part_of_a_row_heavy_matrix():
    """``||sym E||_1`` involves row sums of ``E``: a bound by column sums alone is too small."""
    n = 64
    u = float(np.finfo(np.float64).eps) / 2
    K0 = np.zeros((n, n))
    K0[0, :] = 1.0
    K1 = np.zeros((n, n))
    K1[0, :] = 1.5 * u  # 1 + 1.5u rounds to 1 + 2u: error u/2 in every entry of row 0
    fam = AffineFamily(np.eye(n), np.eye(n), K0, [K1])
    actual = exact_formation_error_norm(K0, [K1], [1.0])
    err = fam.input_error([1.0])
    assert actual > 4 * float(np.finfo(np.float64).eps) * (1.0 + 1.5 * u)  # old bound
    assert err.Ks >= actual and err.Ka >= actual and err.Kd == 0.0


@pytest.mark.parametrize("seed", range(5))
def test_formation_error_bounds_many_directions(seed):
    rng = np.random.default_rng(seed)
    n, k = 4, 40
    K0 = rng.standard_normal((n, n)) * 1e3
    K = [rng.standard_normal((n, n)) for _ in range(k)]
    x = list(rng.standard_normal(k) * 1e2)
    fam = AffineFamily(np.eye(n), np.eye(n), K0, K)
    err = fam.input_error(x)
    assert err.Ks >= exact_formation_error_norm(K0, K, x)
    # gamma_{k+1} = (k+1) u / (1 - (k+1) u) of the inner-product error bound
    u = float(np.finfo(np.float64).eps) / 2
    scale = np.abs(K0).sum(0).max() + sum(abs(xi) * np.abs(Ki).sum(0).max()
                                          for xi, Ki in zip(x, K, strict=True))
    assert err.Ks >= (k + 1) * u * scale


def test_formation_error_of_a_given_matrix_is_zero():
    assert formation_error(np.eye(3), (), ()) == 0.0


# ------------------------------------------------------------------------- min_damping (Kd)
@pytest.mark.parametrize("method", ["damping_weighted", "shapiro"])
def test_min_damping_charges_the_formation_of_kd(method):
    """Issue 11 (5): Kd = Kd0 + y D with Kd0 = 8.28e12 I, D = -0.5349 I, Kp = I + 1.29194 J.

    Before the fix the returned design had certificate ratio 0.99996 for the float matrix
    ``fl(Kd0 + y D) = 1.29199 I`` while the exact design ``Kd0 + y D = 1.29176 I`` has ratio
    1.00014 and is unstable.
    """
    res = min_damping(I2, I2 + ASYM * J, KD0 * I2, [DIR * I2], [-1.0], method=method,
                      exact=False)
    assert res.status == "optimal", res.message
    assert res.certified_x is not None and res.certificate.certified, res.message
    y = Fraction(float(res.certified_x[0]))
    kd = Fraction(KD0) + y * Fraction(DIR)
    assert_exactly_stable(kd, ONE, Fraction(ASYM))
    # the certificate is the one of the float matrix with the formation charged
    cz = np.asarray(res.certified_x)
    err = InputUncertainty(Kd=formation_error(KD0 * I2, [DIR * I2], cz[:1]))
    again = ad.certify(ad.System(I2, KD0 * I2 + cz[0] * (DIR * I2), I2 + ASYM * J), method,
                       input_error=err)
    assert again.certified
    assert res.certified_objective >= res.objective  # backed off toward more damping


@pytest.mark.parametrize("method", ["damping_weighted", "shapiro"])
def test_min_damping_with_a_cancelling_stiffness_direction_is_exactly_stable(method):
    """Kp(x) = I + (1e6 + x (-0.5349)) J, Kd = y I: the certified (y, x) is exactly stable."""
    C = 1e6
    x_hi = (C - ASYM) / -DIR
    box = LinearConstraints.box([0.0, 0.0], [None, x_hi])
    res = min_damping(I2, I2 + C * J, np.zeros((2, 2)), [I2], [1.0], box, method=method,
                      Kp_directions=[DIR * J], exact=False)
    assert res.status == "optimal", res.message
    assert res.certified_x is not None and res.certificate.certified, res.message
    y, x = (Fraction(float(v)) for v in res.certified_x)
    assert_exactly_stable(y, ONE, Fraction(C) + x * Fraction(DIR))


def test_damping_problem_input_error_bounds_both_formations():
    """``_DampingProblem.input_error`` bounds the exact errors of forming Kd(y) and Kp(x)."""
    rng = np.random.default_rng(3)
    Kd0, D = KD0 * I2, [DIR * I2, 0.25 * I2]
    Kp0, K = I2 + 1e9 * J, [DIR * J, rng.standard_normal((2, 2))]
    dp = damping.damping_problem(I2, Kp0, Kd0, D, [1.0, 1.0], None, "damping_weighted", K)
    z = np.array([1.5479528883905e13, 3.3e5, 1.869508e9, -7.25])
    err, system = dp.input_error(z), dp.system(z)
    assert err.Kd >= exact_formation_error_norm(Kd0, D, list(z[:2]), np.asarray(system.Kd))
    assert err.Ks >= exact_formation_error_norm(Kp0, K, list(z[2:]), np.asarray(system.Kp))
    assert err.Ka == err.Ks
    fixed = damping.damping_problem(I2, Kp0, Kd0, D, [1.0, 1.0], None, "damping_weighted", None)
    assert fixed.input_error(z[:2]).Ks == 0.0  # Kp is the given matrix: nothing is formed


# ------------------------------------------------------------------------- max_parameter (Kp)
def test_max_parameter_charges_the_formation_of_kp():
    """Kp(x) = I + (1e6 + x (-0.5349)) J, Kd = 1.29194 I: the certified x is exactly stable."""
    C = 1e6
    fam = AffineFamily(I2, ASYM * I2, I2 + C * J, [DIR * J], names=["x"])
    res = max_parameter(fam, [1.0], LinearConstraints.box([C / -DIR], None), exact=False)
    assert res.status == "optimal", res.message
    assert res.certified_x is not None
    x = Fraction(float(res.certified_x[0]))
    assert_exactly_stable(Fraction(ASYM), ONE, Fraction(C) + x * Fraction(DIR))


# ------------------------------------------------------------------------- every path charges
class _Spy:
    """Wraps ``certify`` and records the ``input_error`` of every call."""

    def __init__(self, monkeypatch) -> None:
        self.calls: list[InputUncertainty | None] = []
        original = ad.criteria.certify

        def spy(system, method="best", *args, input_error=None, **kwargs):
            self.calls.append(input_error)
            return original(system, method, *args, input_error=input_error, **kwargs)

        for module in (ad.criteria, verify, convex):
            monkeypatch.setattr(module, "certify", spy)


def test_every_certificate_of_a_convex_design_charges_the_formation(monkeypatch):
    spy = _Spy(monkeypatch)
    fam = AffineFamily(I2, 0.5 * I2, I2, [J], names=["t"])
    assert max_parameter(fam, [1.0], LinearConstraints.box([0.0], None), exact=False).ok
    res = min_damping(I2, I2 + J, np.zeros((2, 2)), [I2], [1.0],
                      LinearConstraints.box([0.0, 0.0], [None, 1.0]), Kp_directions=[I2],
                      exact=False)
    assert res.ok
    assert spy.calls and all(e is not None for e in spy.calls)


def test_every_certificate_of_a_nonlinear_affine_design_charges_the_formation(monkeypatch):
    pytest.importorskip("casadi")
    from asymdesign.design.nonlinear import design_nonlinear

    spy = _Spy(monkeypatch)
    fam = AffineFamily(I2, 0.5 * I2, I2, [J], names=["t"])
    res = design_nonlinear(fam, [1.0], 0.0, 2.0, n_starts=2)
    assert res.ok, res.message
    assert spy.calls and all(e is not None for e in spy.calls)


def test_back_off_passes_the_input_error():
    fam = AffineFamily(I2, I2, I2, [J], names=["t"])
    seen = []

    def err(x):
        seen.append(np.array(x))
        return fam.input_error(x)

    cx, cert = back_off(fam.at, np.array([0.5]), None, "damping_weighted", err)
    assert cx is not None and cert.certified and len(seen) == 1


# ------------------------------------------------------------------------- solver panics
class PanicException(BaseException):
    """Stand-in for ``pyo3_runtime.PanicException`` (pyo3 derives it from BaseException)."""


PanicException.__module__ = "pyo3_runtime"


def _raise(exc_type):
    def solve(self, *args, **kwargs):
        raise exc_type("Eigval error")
    return solve


def test_a_clarabel_panic_is_a_failed_status(monkeypatch):
    monkeypatch.setattr(cp.Problem, "solve", _raise(PanicException))
    fam = AffineFamily(I2, I2, I2, [J], names=["t"])
    res = max_parameter(fam, [1.0], LinearConstraints.box([0.0], None), exact=False)
    assert res.status == "failed" and not res.ok and res.x is None
    assert "panic" in res.message.lower() and "Eigval error" in res.message
    res = min_damping(I2, I2 + J, np.zeros((2, 2)), [I2], [1.0], exact=False)
    assert res.status == "failed" and res.x is None
    assert "Eigval error" in res.message
    res = max_asymmetry(ad.System(I2, I2, I2 + J), exact=False)
    assert res.status == "failed"


def test_a_clarabel_panic_after_the_reference_is_a_failed_status(monkeypatch):
    """The panic may hit any of the conic programs, here the design after the reference."""
    fam = AffineFamily(I2, I2, I2, [J], names=["t"])
    original, count = cp.Problem.solve, []

    def solve(self, *args, **kwargs):
        count.append(1)
        if len(count) >= 3:  # reference, interior point, then the design itself
            raise PanicException("Eigval error")
        return original(self, *args, **kwargs)

    monkeypatch.setattr(cp.Problem, "solve", solve)
    res = max_parameter(fam, [1.0], LinearConstraints.box([0.0], None), exact=False)
    assert res.status == "failed" and res.solver_status == "solver_panic"


@pytest.mark.parametrize("exc_type", [KeyboardInterrupt, SystemExit])
def test_interrupts_are_not_swallowed(monkeypatch, exc_type):
    monkeypatch.setattr(cp.Problem, "solve", _raise(exc_type))
    fam = AffineFamily(I2, I2, I2, [J], names=["t"])
    with pytest.raises(exc_type):
        max_parameter(fam, [1.0], LinearConstraints.box([0.0], None), exact=False)


def test_other_base_exceptions_are_not_swallowed(monkeypatch):
    class PanicLike(BaseException):  # right name, wrong module: not a pyo3 panic
        pass

    PanicLike.__name__ = "PanicException"
    monkeypatch.setattr(cp.Problem, "solve", _raise(PanicLike))
    fam = AffineFamily(I2, I2, I2, [J], names=["t"])
    with pytest.raises(PanicLike):
        max_parameter(fam, [1.0], LinearConstraints.box([0.0], None), exact=False)


def test_a_subclass_of_the_pyo3_panic_is_a_panic():
    class Derived(PanicException):
        pass

    assert conic.is_solver_panic(Derived("x"))
    assert conic.is_solver_panic(PanicException("x"))
    assert not conic.is_solver_panic(KeyboardInterrupt())
    assert not conic.is_solver_panic(ValueError("x"))
