"""First-order (state-space) form: ``System.to_state_space`` and ``System.from_first_order``."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import linear_sum_assignment

import asymdesign.system as system_mod
from asymdesign import ModelError, System, eigenvalues
from asymdesign.examples import grasp3, two_dof
from helpers.systems import random_system

SYSTEMS = {
    "two_dof": two_dof(0.7),
    "grasp3": grasp3(1.5),
    "random5": random_system(3, 5, 2.0, 1.3),
    "random8": random_system(11, 8, 3.0, 0.8),
}


def assert_same_spectrum(a: np.ndarray, b: np.ndarray, rtol: float = 1e-9) -> None:
    """Equal multisets of eigenvalues to ``rtol * max|b|``, paired by an optimal matching
    (sorting alone can interleave conjugate pairs whose real parts differ by rounding)."""
    a, b = np.asarray(a, dtype=complex), np.asarray(b, dtype=complex)
    assert a.shape == b.shape
    rows, cols = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    np.testing.assert_allclose(a[rows], b[cols], rtol=0, atol=rtol * np.max(np.abs(b)))


@pytest.mark.parametrize("name", sorted(SYSTEMS))
@pytest.mark.parametrize("whiten", [False, True])
def test_eigenvalues_of_A_are_the_system_eigenvalues(name, whiten):
    s = SYSTEMS[name]
    A = s.to_state_space(whiten=whiten)
    assert A.shape == (2 * s.n, 2 * s.n)
    assert_same_spectrum(np.linalg.eigvals(A), eigenvalues(s))


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_state_matrix_blocks_and_sign_convention(name):
    s = SYSTEMS[name]
    n = s.n
    A = s.to_state_space()
    np.testing.assert_array_equal(A[:n, :n], 0.0)
    np.testing.assert_array_equal(A[:n, n:], np.eye(n))
    # x = (p, p'), x' = A x  <=>  M p'' + Kd p' + Kp p = 0
    rng = np.random.default_rng(0)
    p, v = rng.standard_normal(n), rng.standard_normal(n)
    acc = (A @ np.r_[p, v])[n:]
    M, Kd, Kp = (np.asarray(X) for X in (s.M, s.Kd, s.Kp))
    residual = M @ acc + Kd @ v + Kp @ p
    scale = np.linalg.norm(Kd @ v) + np.linalg.norm(Kp @ p)
    assert np.linalg.norm(residual) <= 1e-12 * scale


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_round_trip_with_mass_matrix(name):
    s = SYSTEMS[name]
    back = System.from_first_order(s.to_state_space(), M=s.M, name="back")
    assert back.name == "back"
    for key in ("M", "Kd", "Kp"):
        X, Y = np.asarray(getattr(back, key)), np.asarray(getattr(s, key))
        np.testing.assert_allclose(X, Y, rtol=0, atol=1e-11 * np.max(np.abs(Y)), err_msg=key)


def test_round_trip_identity_mass_default():
    s = System(np.eye(2), [[0.4, 0.1], [0.1, 0.3]], [[3.0, 0.2], [-1.2, 2.0]])
    back = System.from_first_order(s.to_state_space())
    for key in ("M", "Kd", "Kp"):
        np.testing.assert_allclose(np.asarray(getattr(back, key)), np.asarray(getattr(s, key)),
                                   atol=1e-15)


def test_sparse_system_is_densified():
    s = SYSTEMS["grasp3"]
    sparse = System(sp.csr_matrix(np.asarray(s.M)), sp.csr_matrix(np.asarray(s.Kd)),
                    sp.csr_matrix(np.asarray(s.Kp)))
    np.testing.assert_allclose(sparse.to_state_space(), s.to_state_space(), rtol=1e-14)


def test_large_sparse_systems_warn_then_refuse(monkeypatch):
    monkeypatch.setattr(system_mod, "STATE_SPACE_WARN_N", 2)
    monkeypatch.setattr(system_mod, "STATE_SPACE_SPARSE_LIMIT", 3)
    eye3, eye4 = sp.identity(3, format="csr"), sp.identity(4, format="csr")
    with pytest.warns(RuntimeWarning, match="densifies a sparse system with n = 3"):
        A = System(eye3, eye3, eye3).to_state_space()
    assert A.shape == (6, 6)
    with pytest.raises(ModelError, match="n = 4 > 3"):
        System(eye4, eye4, eye4).to_state_space()
    # dense systems are not limited
    assert System(np.eye(4), np.eye(4), np.eye(4)).to_state_space().shape == (8, 8)


def test_unknown_output():
    with pytest.raises(ModelError, match="output must be 'A' or 'control'"):
        two_dof(0.5).to_state_space(output="ss")


# ---------------------------------------------------------------------------------------------
# python-control
# ---------------------------------------------------------------------------------------------
def test_control_output_without_python_control_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)  # `import control` raises ImportError
    with pytest.raises(ImportError, match=r"pip install 'asymdesign\[control\]'"):
        two_dof(0.5).to_state_space(output="control")
    assert two_dof(0.5).to_state_space(output="A").shape == (4, 4)  # needs no extra


@pytest.mark.parametrize("name", sorted(SYSTEMS))
@pytest.mark.parametrize("whiten", [False, True])
def test_control_state_space_poles_and_io(name, whiten):
    control = pytest.importorskip("control")
    s = SYSTEMS[name]
    n = s.n
    ss = s.to_state_space(output="control", whiten=whiten)
    assert isinstance(ss, control.StateSpace)
    assert (ss.ninputs, ss.noutputs, ss.nstates) == (n, n, 2 * n)
    assert_same_spectrum(ss.poles(), eigenvalues(s))
    np.testing.assert_array_equal(np.asarray(ss.D), 0.0)
    if not whiten:
        B, C = np.asarray(ss.B), np.asarray(ss.C)
        np.testing.assert_array_equal(B[:n], 0.0)
        np.testing.assert_allclose(np.asarray(s.M) @ B[n:], np.eye(n), atol=1e-12)  # M^{-1}
        np.testing.assert_array_equal(C, np.hstack([np.eye(n), np.zeros((n, n))]))


@pytest.mark.parametrize("name", ["two_dof", "random5"])
def test_control_transfer_function_is_the_second_order_one(name):
    control = pytest.importorskip("control")
    s = SYSTEMS[name]
    M, Kd, Kp = (np.asarray(X) for X in (s.M, s.Kd, s.Kp))
    for whiten in (False, True):
        ss = s.to_state_space(output="control", whiten=whiten)
        for w in (0.3, 1.7):
            lam = 1j * w
            G = np.asarray(control.evalfr(ss, lam))
            expected = np.linalg.solve(lam * lam * M + lam * Kd + Kp, np.eye(s.n))
            np.testing.assert_allclose(G, expected, rtol=1e-8,
                                       atol=1e-10 * np.max(np.abs(expected)))


def test_from_control_state_space_duck_typed():
    pytest.importorskip("control")
    s = SYSTEMS["random5"]
    back = System.from_first_order(s.to_state_space(output="control"), M=s.M)
    np.testing.assert_allclose(np.asarray(back.Kp), np.asarray(s.Kp),
                               atol=1e-11 * np.max(np.abs(np.asarray(s.Kp))))


def test_control_missing_gives_clear_import_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)  # import control -> ImportError
    with pytest.raises(ImportError, match="needs python-control"):
        two_dof(0.5).to_state_space(output="control")
    assert two_dof(0.5).to_state_space().shape == (4, 4)  # output="A" does not need it


# ---------------------------------------------------------------------------------------------
# structure violations
# ---------------------------------------------------------------------------------------------
def _good_A() -> np.ndarray:
    return two_dof(0.7).to_state_space()


def test_shape_errors():
    with pytest.raises(ModelError, match=r"shape \(2n, 2n\) \(got shape \(3, 3\)\)"):
        System.from_first_order(np.eye(3))
    with pytest.raises(ModelError, match=r"got shape \(4, 2\)"):
        System.from_first_order(np.zeros((4, 2)))
    with pytest.raises(ModelError, match="A contains NaN"):
        System.from_first_order(np.full((4, 4), np.nan))
    with pytest.raises(ModelError, match="A must be a 2-D matrix"):
        System.from_first_order(np.zeros(4))


def test_top_left_block_must_be_zero():
    A = _good_A()
    A[1, 0] = 1e-3
    with pytest.raises(ModelError, match=r"top-left block A\[:n, :n\] should be zero, but "
                                         r"entry \(1, 0\) deviates by 0.001"):
        System.from_first_order(A)
    A[1, 0] = 1e-14  # within the relative tolerance
    assert System.from_first_order(A, M=np.diag([1.0, 2.0])).n == 2


def test_top_right_block_must_be_identity():
    A = _good_A()
    A[0, 2] = 2.0
    with pytest.raises(ModelError, match=r"top-right block A\[:n, n:\] should be the identity, "
                                         r"but entry \(0, 0\) deviates by 1"):
        System.from_first_order(A)


def test_velocity_block_must_give_positive_semidefinite_damping():
    A = _good_A()  # from M = diag(1, 2): with the default M = I, Kd = -Y is not symmetric
    s = System.from_first_order(A)  # ... which is a gyroscopic system with A's spectrum
    assert s.gyroscopic
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(s.to_state_space())),
                               np.sort_complex(np.linalg.eigvals(A)), rtol=1e-12)
    # negative damping: D not positive semidefinite; without M, the hint to pass it
    B = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.eye(2), np.eye(2)]])
    with pytest.raises(ModelError, match="Kd is not positive semidefinite") as info:
        System.from_first_order(B, M=np.eye(2))
    assert "pass it as M" not in str(info.value)
    with pytest.raises(ModelError, match=r"Kd = -M Y .* pass it as M"):
        System.from_first_order(B)


def test_mass_matrix_errors():
    A = _good_A()
    with pytest.raises(ModelError, match=r"M has shape \(3, 3\), but A of shape \(4, 4\) "
                                         r"implies n = 2"):
        System.from_first_order(A, M=np.eye(3))
    with pytest.raises(ModelError, match=r"^M is not positive definite"):
        System.from_first_order(A, M=-np.eye(2))
    with pytest.raises(ModelError, match="rtol"):
        System.from_first_order(A, rtol=-1.0)
