"""A damping matrix that is only positive semidefinite (docs/theory.md, "The problem").

``System`` accepts it (``damping_definite`` False), every criterion is "not applicable" with
one reason on every path (dense, sparse, batch, sweep, CLI), and the exact references decide.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

import asymdesign as ad
from asymdesign.criteria import SEMIDEFINITE_REASON, certificates, invariants, min_damping_scale
from asymdesign.system import SEMIDEFINITE_RTOL, semidefinite_tolerance

REASON = "Kd is only positive semidefinite (beta = 0): criterion not applicable"
SRC = Path(__file__).resolve().parents[1] / "src"

# M = I, Kd = diag(1, 0), Kp = [[2, 1], [1, 2]]: the undamped coordinate is coupled to the damped
# one, so every mode is damped (closed form below)
COUPLED = (np.eye(2), np.diag([1.0, 0.0]), np.array([[2.0, 1.0], [1.0, 2.0]]))


def companion(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray) -> np.ndarray:
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ Kp, -Mi @ Kd]])


def assert_not_applicable(system: ad.System, **kw) -> None:
    certs = certificates(system, **kw)
    assert set(certs) == set(ad.METHODS)
    for cert in (*certs.values(), ad.certify(system, proofs=False, **kw)):
        assert not cert.applicable and not cert.certified and not cert.inconclusive
        assert cert.verdict == "not applicable"
        assert cert.reason == REASON
        assert cert.beta == 0.0 and cert.gamma_d == math.inf
        assert cert.ratio == math.inf and cert.margin == -math.inf
        assert cert.admissible_scale == 0.0


# ---------------------------------------------------------------------------------------------
# construction
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("Kd", [np.zeros((3, 3)), np.diag([2.0, 0.0, 0.0]),
                                np.outer([1.0, 1.0 / 3.0, 0.5], [1.0, 1.0 / 3.0, 0.5])])
def test_semidefinite_damping_is_accepted(Kd: np.ndarray) -> None:
    s = ad.System(np.diag([1.0, 2.0, 3.0]), Kd, np.diag([1.0, 2.0, 3.0]))
    assert not s.damping_definite
    with pytest.raises(ad.ModelError, match=r"^Kd is only positive semidefinite: "):
        _ = s.chol_Kd
    with pytest.raises(ad.ModelError, match=r"^Kd is only positive semidefinite: "):
        s.whiten_by_damping(s.Ka)
    assert s.chol_M.shape == (3, 3)  # M still has its factor


def test_definite_damping_is_flagged_definite() -> None:
    s = ad.System(np.eye(2), np.diag([1.0, 1e-12]), np.eye(2))
    assert s.damping_definite
    np.testing.assert_allclose(s.chol_Kd @ s.chol_Kd.T, np.diag([1.0, 1e-12]))


def test_tolerance_is_relative_and_documented() -> None:
    assert SEMIDEFINITE_RTOL == 8.0 * np.finfo(np.float64).eps
    assert semidefinite_tolerance(10, 2.0) == 10 * SEMIDEFINITE_RTOL * 2.0
    n, tol = 2, semidefinite_tolerance(2, 1.0)
    for scale in (1e-8, 1.0, 1e8):  # scale invariant: no absolute floor
        ok = scale * np.diag([1.0, -0.5 * tol])
        assert not ad.System(np.eye(n), ok, np.eye(n)).damping_definite
        bad = scale * np.diag([1.0, -4.0 * tol])
        with pytest.raises(ad.ModelError, match=r"^Kd is not positive semidefinite \(smallest "
                           r"eigenvalue -"):
            ad.System(np.eye(n), bad, np.eye(n))


@pytest.mark.parametrize("Kd", [np.diag([1.0, -0.31]), np.array([[0.0, 1.0], [1.0, 0.0]]),
                                -np.eye(2)])
def test_indefinite_damping_is_rejected_naming_kd(Kd: np.ndarray) -> None:
    with pytest.raises(ad.ModelError, match=r"^Kd is not positive semidefinite \(smallest "
                       r"eigenvalue -"):
        ad.System(np.eye(2), Kd, np.eye(2))


def test_mass_must_still_be_definite() -> None:
    with pytest.raises(ad.ModelError, match=r"^M is not positive definite"):
        ad.System(np.diag([1.0, 0.0]), np.eye(2), np.eye(2))


def test_sparse_small_and_large() -> None:
    small = ad.System(sp.eye(4, format="csr"), sp.diags([1.0, 0.0, 0.0, 2.0]), sp.eye(4))
    assert small.is_sparse and not small.damping_definite
    with pytest.raises(ad.ModelError, match=r"^Kd is not positive semidefinite"):
        ad.System(sp.eye(4, format="csr"), sp.diags([1.0, -1.0, 0.0, 2.0]), sp.eye(4))
    n = 2500  # above the dense check: the shifted sparse pivot test
    lap = sp.diags([-np.ones(n - 1), 2.0 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tolil()
    lap[0, 0] = lap[n - 1, n - 1] = 1.0  # free-free chain: singular, null vector (1, ..., 1)
    lap = lap.tocsr()
    for Kd in (lap, sp.csr_matrix((n, n))):
        assert not ad.System(sp.eye(n, format="csr"), Kd, lap + sp.eye(n)).damping_definite
    assert ad.System(sp.eye(n, format="csr"), lap + 1e-3 * sp.eye(n), lap).damping_definite
    with pytest.raises(ad.ModelError, match=r"^Kd is not positive semidefinite"):
        ad.System(sp.eye(n, format="csr"), lap - 1e-2 * sp.eye(n), lap)


# ---------------------------------------------------------------------------------------------
# criteria: not applicable everywhere
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("Kd", [np.diag([1.0, 0.0]), np.zeros((2, 2))])
@pytest.mark.parametrize("Kp", [[[2.0, 1.0], [1.0, 2.0]], [[2.0, 1.5], [0.5, 2.0]]])
def test_every_criterion_not_applicable(Kd: np.ndarray, Kp: list) -> None:
    s = ad.System(np.eye(2), Kd, Kp)
    assert_not_applicable(s)
    assert SEMIDEFINITE_REASON == REASON
    inv = invariants(s)
    assert not inv.damping_definite and inv.beta == 0.0 and inv.gamma_d == math.inf
    assert inv.alpha == pytest.approx(np.linalg.eigvalsh(s.Ks)[0])  # M-only figures stay
    assert min_damping_scale(s, "shapiro") == math.inf


def test_indefinite_ks_and_semidefinite_kd_still_not_applicable() -> None:
    s = ad.System(np.eye(2), np.diag([1.0, 0.0]), np.diag([1.0, -1.0]))
    assert_not_applicable(s)


def test_definite_kd_with_indefinite_ks_keeps_its_reason() -> None:
    cert = ad.certify(ad.System(np.eye(2), np.eye(2), np.diag([1.0, -1.0])), "shapiro")
    assert cert.verdict == "not applicable" and "Ks is not positive definite" in cert.reason


def test_sparse_path_not_applicable() -> None:
    n = 600
    lap = sp.diags([-np.ones(n - 1), 2.0 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tolil()
    lap[0, 0] = lap[n - 1, n - 1] = 1.0
    Kp = lap.tocsr() + sp.eye(n) + sp.diags([0.05 * np.ones(n - 1)], [1])
    s = ad.System(sp.eye(n, format="csr"), lap.tocsr(), Kp)
    assert_not_applicable(s, path="sparse")
    inv = invariants(s, path="sparse")
    assert inv.alpha > 0 and inv.gamma > 0 and not inv.damping_definite


def test_congruence_and_removed_skew_keep_the_verdict() -> None:
    s = ad.System(*COUPLED)
    T = np.array([[2.0, 1.0], [0.5, 3.0]])
    assert not s.congruence(T).damping_definite
    assert_not_applicable(s.congruence(T))
    tiny_skew = np.diag([1.0, 0.0]) + np.array([[0.0, 1e-12], [-1e-12, 0.0]])
    assert_not_applicable(ad.System(np.eye(2), tiny_skew, COUPLED[2]))


# ---------------------------------------------------------------------------------------------
# batch and sweep: "not applicable", not "invalid"
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 3, 5, 14])
def test_batch_not_applicable_not_invalid(n: int) -> None:
    N = 6
    M = np.broadcast_to(np.eye(n), (N, n, n)).copy()
    Kd = M.copy()
    Kd[1] = 0.0
    Kd[2, 0, 0] = 0.0
    Kd[3, -1, -1] = -0.5  # indefinite: invalid
    Kp = 2.0 * M
    if n > 1:
        Kp[:, 0, 1] += 0.3
    res = ad.certify_batch(M, Kd, Kp, invalid="mark")
    assert list(res.verdict()) == ["certified", "not applicable", "not applicable", "invalid",
                                   "certified", "certified"]
    assert list(res.valid) == [True, True, True, False, True, True]
    assert list(res.damping_definite) == [True, False, False, True, True, True]
    for i in (1, 2):
        assert res.beta[i] == 0.0 and res.gamma_d[i] == math.inf
        for m in (*ad.METHODS, "best"):
            assert not res.applicable[m][i] and not res.inconclusive[m][i]
            assert res.ratio[m][i] == math.inf
        single = ad.certify(ad.System(M[i], Kd[i], Kp[i]), proofs=False)  # figures to rounding
        cert = res[i]
        assert (cert.verdict, cert.reason, cert.method) == (single.verdict, REASON, single.method)
        assert cert.alpha == pytest.approx(single.alpha, rel=1e-14)
    with pytest.raises(ad.ModelError, match=r"^Kd\[3\] is not positive semidefinite"):
        ad.certify_batch(M, Kd, Kp)


def test_batch_abscissa_of_undamped_items_is_never_negative() -> None:
    from asymdesign.batch import evaluate

    rng = np.random.default_rng(3)
    N, n = 40, 3
    A = rng.standard_normal((N, n, n))
    M = A @ np.swapaxes(A, 1, 2) + n * np.eye(n)
    B = rng.standard_normal((N, n, n))
    Kp = B @ np.swapaxes(B, 1, 2) + 0.1 * np.eye(n)
    res, absc = evaluate(M, np.zeros((n, n)), Kp, abscissa=True)
    assert np.all(absc >= 0.0) and np.all(res.verdict() == "not applicable")


def test_sweep_over_damping_scale_reaches_zero() -> None:
    from asymdesign.sweep import sweep

    def model(d):
        k = len(d)
        Kd = np.zeros((k, 2, 2))
        Kd[:, 0, 0] = d
        return np.eye(2), Kd, np.array([[2.0, 1.0], [1.0, 2.0]])

    res = sweep(model, {"d": np.array([-1.0, 0.0, 1.0])}, parameters=["d"], exact=True)
    assert list(res.verdict["best"]) == ["invalid", "not applicable", "not applicable"]
    assert res.n_invalid == 1
    assert res.abscissa[1] == 0.0 and res.abscissa[2] < 0  # d = 0: undamped; d = 1: stable


# ---------------------------------------------------------------------------------------------
# exact references
# ---------------------------------------------------------------------------------------------
def test_decoupled_undamped_mode_is_never_stable() -> None:
    """``M = I, Kd = diag(d, 0), Kp = diag(k1, k2)``: the second mode is ``+-i sqrt(k2)``."""
    d, k1, k2 = 0.4, 3.0, 2.0
    s = ad.System(np.eye(2), np.diag([d, 0.0]), np.diag([k1, k2]))
    lam = ad.eigenvalues(s)
    expected = np.array([complex(-d / 2, math.sqrt(k1 - d * d / 4)),
                         complex(-d / 2, -math.sqrt(k1 - d * d / 4)),
                         complex(0.0, math.sqrt(k2)), complex(0.0, -math.sqrt(k2))])
    np.testing.assert_allclose(np.sort_complex(lam), np.sort_complex(expected), atol=1e-12)
    for algorithm in ("pencil", "whitened"):
        assert ad.spectral_abscissa(s, algorithm) == pytest.approx(0.0, abs=1e-12)
        assert not ad.is_stable(s, algorithm)
    comparison = ad.compare(s)
    assert not comparison.stable and comparison.consistent
    assert not any(c.certified for c in comparison.certificates.values())
    assert_not_applicable(s)


def test_coupled_singular_damping_is_stable_against_the_companion() -> None:
    s = ad.System(*COUPLED)
    reference = np.linalg.eigvals(companion(*COUPLED))
    np.testing.assert_allclose(np.sort_complex(ad.eigenvalues(s)), np.sort_complex(reference),
                               atol=1e-12)
    sa = float(np.max(reference.real))
    assert sa < -0.2
    for algorithm in ("pencil", "whitened"):
        assert ad.spectral_abscissa(s, algorithm) == pytest.approx(sa, abs=1e-12)
    comparison = ad.compare(s)
    assert comparison.stable and comparison.spectral_abscissa == pytest.approx(sa, abs=1e-12)
    for m in ad.METHODS:  # the criteria cannot say it; the proofs do
        assert comparison.certificates[m].verdict == "not applicable"
    assert comparison.best.certified and comparison.best.method == "lyapunov"
    assert comparison.certificates["enclosure"].certified


def test_undamped_abscissa_is_at_least_zero() -> None:
    rng = np.random.default_rng(7)
    for n in (2, 3, 5):
        A = rng.standard_normal((n, n))
        B = rng.standard_normal((n, n))
        Kp = B @ B.T + 0.1 * np.eye(n) + 0.1 * (B - B.T)  # circulatory part too
        s = ad.System(A @ A.T + n * np.eye(n), np.zeros((n, n)), Kp)
        for algorithm in ("pencil", "whitened"):
            assert ad.spectral_abscissa(s, algorithm) >= 0.0
        assert not ad.compare(s).stable
        assert_not_applicable(s)


# ---------------------------------------------------------------------------------------------
# files and the command line
# ---------------------------------------------------------------------------------------------
def _cli(*args: str) -> subprocess.CompletedProcess:
    env = {"PYTHONPATH": str(SRC), "OPENBLAS_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
    return subprocess.run([sys.executable, "-m", "asymdesign", *args], capture_output=True,
                          text=True, env=env, timeout=120, check=False)


def test_files_load(tmp_path: Path) -> None:
    from asymdesign.files import load_system

    M, Kd, Kp = COUPLED
    js = tmp_path / "rotor.json"
    js.write_text(json.dumps({"M": M.tolist(), "Kd": Kd.tolist(), "Kp": Kp.tolist()}),
                  encoding="utf-8")
    toml = tmp_path / "rotor.toml"
    toml.write_text("M = [[1.0, 0.0], [0.0, 1.0]]\nKd = [[1.0, 0.0], [0.0, 0.0]]\n"
                    "Kp = [[2.0, 1.0], [1.0, 2.0]]\n", encoding="utf-8")
    npz = tmp_path / "rotor.npz"
    np.savez(npz, M=M, Kd=Kd, Kp=Kp)
    for path in (js, toml, npz):
        s = load_system(path)
        assert not s.damping_definite
        np.testing.assert_array_equal(s.Kd, Kd)


def test_cli_certify_prints_not_applicable_and_exits_1(tmp_path: Path) -> None:
    M, Kd, Kp = COUPLED
    path = tmp_path / "rotor.json"
    path.write_text(json.dumps({"name": "rotor", "M": M.tolist(), "Kd": Kd.tolist(),
                                "Kp": Kp.tolist()}), encoding="utf-8")
    proc = _cli("certify", str(path))
    assert proc.returncode == 0, proc.stderr  # the Lyapunov proof certifies it
    assert proc.stderr == ""
    lines = proc.stdout.splitlines()
    rows = [ln for ln in lines if ln.split() and ln.split()[0] in ad.METHODS]
    assert len(rows) == len(ad.METHODS) and all(ln.endswith("not applicable") for ln in rows)
    sa = float(np.max(np.linalg.eigvals(companion(*COUPLED)).real))
    exact = [ln for ln in lines if ln.startswith("exact: spectral abscissa")]
    assert len(exact) == 1 and float(exact[0].split()[3]) == pytest.approx(sa, rel=1e-5)
    assert exact[0].endswith("-> stable")
    verdict = [ln for ln in lines if ln.startswith("method best")]
    assert len(verdict) == 1 and verdict[0].startswith("method best (lyapunov): certified")
    proc = _cli("certify", str(path), "--json", "--method", "shapiro")
    assert proc.returncode == 1
    data = json.loads(proc.stdout)
    assert data["certified"] is False and data["criteria"]["shapiro"]["reason"] == REASON
    assert data["best"]["method"] == "lyapunov" and data["best"]["certified"] is True
    assert data["exact"]["stable"] is True


def test_cli_indefinite_kd_is_one_line_error(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("M = [[1.0, 0.0], [0.0, 1.0]]\nKd = [[1.0, 0.0], [0.0, -1.0]]\n"
                    "Kp = [[1.0, 0.0], [0.0, 1.0]]\n", encoding="utf-8")
    proc = _cli("certify", str(path))
    assert proc.returncode == 2 and proc.stdout == ""
    assert "Kd is not positive semidefinite" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


# ---------------------------------------------------------------------------------------------
# other users of the damping factor
# ---------------------------------------------------------------------------------------------
def test_decay_rate_and_convex_design_speak_of_kd() -> None:
    from asymdesign.criteria import decay_rate
    from asymdesign.design.conic import whiten_family
    from asymdesign.design.family import AffineFamily

    s = ad.System(*COUPLED)
    assert not decay_rate(s, "damping_weighted").certified
    # the proof certifies stability, but a shifted system's damping Kd - 2 sigma M is indefinite
    # for every sigma > 0 (not a System), so the proved decay rate is 0
    rate = decay_rate(s)
    assert rate.certified and rate.method == "lyapunov" and rate.sigma == 0.0
    fam = AffineFamily(np.eye(2), np.diag([1.0, 0.0]), COUPLED[2],
                       [[[0.0, 1.0], [-1.0, 0.0]]])
    with pytest.raises(ad.ModelError, match=r"^Kd is only positive semidefinite"):
        whiten_family(fam)


def test_from_first_order_and_state_space() -> None:
    s = ad.System(*COUPLED)
    back = ad.System.from_first_order(s.to_state_space())
    assert not back.damping_definite
    np.testing.assert_allclose(back.Kd, COUPLED[1])
    negative = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.eye(2), np.eye(2)]])
    with pytest.raises(ad.ModelError, match="Kd is not positive semidefinite"):
        ad.System.from_first_order(negative)
