"""System validation, derived matrices and whitening."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import asymdesign as ad
from helpers.systems import random_spd

M2 = np.diag([1.0, 2.0])
D2 = np.array([[0.4, 0.1], [0.1, 0.3]])
K2 = np.array([[3.0, 0.7], [-1.2, 2.0]])


def test_parts_and_properties():
    s = ad.System(M2, D2, K2, name="x")
    assert s.n == 2 and not s.is_sparse and s.name == "x"
    np.testing.assert_allclose(s.Ks, [[3.0, -0.25], [-0.25, 2.0]])
    np.testing.assert_allclose(s.Ka, [[0.0, 0.95], [-0.95, 0.0]])
    np.testing.assert_allclose(s.Ks + s.Ka, K2)
    np.testing.assert_allclose(s.chol_M @ s.chol_M.T, M2)
    np.testing.assert_allclose(s.chol_Kd @ s.chol_Kd.T, D2)


def test_immutable():
    s = ad.System(M2, D2, K2)
    with pytest.raises(AttributeError):
        s.M = np.eye(2)
    with pytest.raises(ValueError):
        s.M[0, 0] = 5.0  # read-only array
    K = K2.copy()
    s2 = ad.System(M2, D2, K)
    K[0, 0] = 100.0  # the system keeps its own copy
    assert s2.Kp[0, 0] == 3.0


def test_whitening_matches_definition():
    rng = np.random.default_rng(0)
    M = random_spd(rng, 5, 1e3)
    s = ad.System(M, random_spd(rng, 5, 10), rng.standard_normal((5, 5)))
    L = np.linalg.cholesky(M)
    Linv = np.linalg.inv(L)  # the test may invert; the library never does
    np.testing.assert_allclose(s.whiten(s.Kp), Linv @ s.Kp @ Linv.T, rtol=1e-9, atol=1e-12)
    R = np.linalg.cholesky(s.Kd)
    Rinv = np.linalg.inv(R)
    np.testing.assert_allclose(s.whiten_by_damping(s.Ka), Rinv @ s.Ka @ Rinv.T, rtol=1e-9,
                               atol=1e-12)


def test_shifted_moves_the_spectrum():
    s = ad.System(M2, D2, K2)
    sigma = 0.05
    def key(z):
        return (round(z.real, 8), z.imag)

    lam = np.array(sorted(ad.eigenvalues(s), key=key))
    lam_shift = np.array(sorted(ad.eigenvalues(s.shifted(sigma)), key=key))
    np.testing.assert_allclose(lam_shift, lam + sigma, atol=1e-10)
    with pytest.raises(ad.ModelError, match="Kd is not positive semidefinite"):
        s.shifted(10.0)


def test_replace_and_congruence():
    s = ad.System(M2, D2, K2)
    s2 = s.replace(Kp=np.eye(2))
    np.testing.assert_array_equal(s2.Kp, np.eye(2))
    np.testing.assert_array_equal(s2.M, s.M)
    with pytest.raises(TypeError):
        s.replace(K=np.eye(2))
    T = np.array([[1.0, 2.0], [0.0, 1.0]])
    c = s.congruence(T)
    np.testing.assert_allclose(c.Kp, T.T @ K2 @ T)
    with pytest.raises(ad.ModelError, match="T has shape"):
        s.congruence(np.eye(3))


def test_from_dict_roundtrip():
    s = ad.System(M2, D2, K2, name="roundtrip")
    t = ad.System.from_dict(s.to_dict())
    np.testing.assert_array_equal(t.Kp, s.Kp)
    assert t.name == "roundtrip"
    with pytest.raises(ad.ModelError, match="missing key"):
        ad.System.from_dict({"M": M2, "Kd": D2})


def test_symmetrizes_within_tolerance():
    M = M2 + np.array([[0.0, 1e-13], [0.0, 0.0]])
    s = ad.System(M, D2, K2)
    np.testing.assert_array_equal(s.M, s.M.T)


@pytest.mark.parametrize(
    ("M", "Kd", "Kp", "message"),
    [
        (np.ones((2, 3)), D2, K2, "M must be square"),
        (M2, D2, np.eye(3), r"Kp has shape \(3, 3\), but M has shape \(2, 2\)"),
        (M2, np.eye(3), K2, "Kd has shape"),
        (M2, D2, np.array([[1.0, np.nan], [0.0, 1.0]]), "Kp contains NaN or infinite"),
        (np.array([[np.inf, 0.0], [0.0, 1.0]]), D2, K2, "M contains NaN or infinite"),
        (np.array([[1.0, 0.5], [0.0, 1.0]]), D2, K2, "M is not symmetric"),
        (M2, np.array([[1.0, 3.0], [0.0, 1.0]]), K2,
         "the symmetric part D of Kd is not positive semidefinite"),
        (M2, np.diag([1.0, -0.31]), K2,
         r"Kd is not positive semidefinite \(smallest eigenvalue -0.31"),
        (np.diag([0.0, 1.0]), D2, K2, "M is not positive definite"),
        (np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)), "M is empty"),
        (np.array([1.0, 2.0]), D2, K2, "M must be a 2-D matrix"),
        (M2, D2, np.array([[1 + 1j, 0], [0, 1]]), "Kp must contain real numbers"),
        (M2, D2, [["a", "b"], ["c", "d"]], "Kp must contain real numbers"),
        (M2, D2, [[1.0, 2.0], [3.0]], "Kp is not a rectangular numeric array"),
        (M2, D2, np.array([[True, False], [False, True]]), "Kp must contain real numbers"),
    ],
)
def test_bad_input_raises_model_error(M, Kd, Kp, message):
    with pytest.raises(ad.ModelError, match=message):
        ad.System(M, Kd, Kp)


def test_model_error_is_value_error():
    assert issubclass(ad.ModelError, ValueError)


def test_sparse_inputs():
    n = 30
    M = sp.diags([np.full(n, 2.0)], [0])
    Kd = sp.diags([np.full(n - 1, -0.2), np.full(n, 1.0), np.full(n - 1, -0.2)], [-1, 0, 1])
    Kp = sp.diags([np.full(n - 1, -1.3), np.full(n, 3.0), np.full(n - 1, -0.7)], [-1, 0, 1])
    s = ad.System(M, Kd, Kp)
    assert s.is_sparse and sp.issparse(s.Ka)
    d = s.dense()
    assert not d.is_sparse
    for m in ad.METHODS:
        cs, cd = ad.certify(s, m), ad.certify(d, m)
        assert cs.certified == cd.certified
        assert cs.ratio == pytest.approx(cd.ratio, rel=1e-12)
    bad = sp.csr_matrix(np.array([[1.0, 2.0], [0.0, 1.0]]))
    with pytest.raises(ad.ModelError, match="M is not symmetric"):
        ad.System(bad, np.eye(2), np.eye(2))
    with pytest.raises(ad.ModelError, match="Kd is not positive semidefinite"):
        ad.System(np.eye(2), sp.diags([1.0, -1.0]), np.eye(2))


def test_large_sparse_positive_definiteness_check():
    """Above the dense limit the sparse LDL^T pivot test is used."""
    n = 2500
    lap = sp.diags([np.full(n - 1, -1.0), np.full(n, 2.0), np.full(n - 1, -1.0)], [-1, 0, 1])
    ad.System(sp.eye(n), lap + 1e-3 * sp.eye(n), lap)
    with pytest.raises(ad.ModelError, match="Kd is not positive semidefinite"):
        ad.System(sp.eye(n), lap - 1e-2 * sp.eye(n), lap)


def test_symmetry_is_judged_entrywise_against_the_diagonal():
    """A stiff decoupled coordinate must not hide a skew (gyroscopic) part elsewhere: it is
    kept as the gyroscopic part G, not rounded away (and for M it is refused)."""
    Kd = [[1, -4.9e-5, 0], [4.9e-5, 1, 0], [0, 0, 1e6]]
    s = ad.System(np.eye(3), Kd, np.eye(3))
    assert s.gyroscopic and s.G[1, 0] == 4.9e-5 and not s.removed_skew
    with pytest.raises(ad.ModelError, match="M is not symmetric"):
        ad.System(Kd, np.eye(3), np.eye(3))
    ok = np.diag([1.0, 1.0, 1e6])
    ok[0, 1] = 0.5
    ok[1, 0] = 0.5 * (1 + 1e-14)
    s = ad.System(np.eye(3), ok, np.eye(3))  # rounding-level asymmetry is accepted
    assert not s.gyroscopic and "Kd" in s.removed_skew
