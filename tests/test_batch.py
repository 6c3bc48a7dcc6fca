"""certify_batch: the vectorized certificates agree with the per-system code and stay sound."""

from __future__ import annotations

import json
import math

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import asymdesign as ad
from asymdesign.batch import (
    BATCH_METHODS,
    STATUS_KD,
    STATUS_M,
    STATUS_NONFINITE,
    stack_systems,
)
from asymdesign.criteria import METHODS, best_of
from asymdesign.criteria import certificate_from_invariants as _certificate
from asymdesign.io import dumps_json
from helpers.systems import random_orthogonal, random_skew, random_spd, random_system

FIGURES = ("alpha", "beta", "gamma", "gamma_d")
FACTORS = (0.0, 0.3, 0.9, 0.999, 1.0 - 1e-6, 1.0 + 1e-6, 1.001, 1.3, 2.0, 30.0)


def family(seed: int, n: int, count: int, log_cond: float) -> list[ad.System]:
    """Random systems, about a third of them near the damping-weighted boundary."""
    rng = np.random.default_rng(seed)
    return [random_system(int(rng.integers(2**32)), n, log_cond,
                          float(FACTORS[k % len(FACTORS)]), indefinite=(k % 7 == 6))
            for k in range(count)]


def near_band_edge(res: ad.BatchCertificates, i: int, inv: ad.Invariants) -> bool:
    """Items whose verdict may legitimately differ between the two codes: a ratio within a few
    band widths of 1 (the error estimates differ by rounding) or alpha zero within rounding
    (its sign decides "not applicable" vs an applicable verdict)."""
    if abs(inv.alpha) <= 2.0 * inv.err_alpha:
        return True
    return any(abs(res.ratio[m][i] - 1.0) <= 4.0 * max(res.tolerance[m][i], res.rtol)
               for m in METHODS)


def assert_matches_certify(systems: list[ad.System], strict: bool) -> None:
    res = ad.certify_batch(*stack_systems(systems))
    assert len(res) == len(systems)
    for i, s in enumerate(systems):
        inv = ad.invariants(s)
        for k in FIGURES:
            got, ref, err = getattr(res, k)[i], getattr(inv, k), getattr(inv, f"err_{k}")
            # both are accurate to their error estimates; well-conditioned ones to 1e-9
            tol = 1e-9 * abs(ref) + (0.0 if strict else 0.05 * err)
            assert abs(got - ref) <= tol + 1e-300, (i, k, got, ref, err)
        if near_band_edge(res, i, inv):
            continue
        for m in METHODS:
            c = ad.certify(s, m)
            assert res.verdict(m)[i] == c.verdict, (i, m, res.ratio[m][i], c)
            # the ratio agrees within the rounding band its figures' errors give it
            rel = 1e-9 if strict else 1e-9 + 2.0 * c.tolerance
            assert math.isclose(res.ratio[m][i], c.ratio, rel_tol=rel), (i, m, c)
        assert res.verdict("best")[i] == ad.certify(s, proofs=False).verdict


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_matches_certify_well_conditioned(n: int) -> None:
    assert_matches_certify(family(100 + n, n, 120, 1.0), strict=True)


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_matches_certify_ill_conditioned(n: int) -> None:
    assert_matches_certify(family(200 + n, n, 120, 6.0), strict=False)


@settings(max_examples=60)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 6), log_cond=st.floats(0.0, 1.0),
       factor=st.one_of(st.floats(0.0, 3.0), st.floats(0.99, 1.01), st.floats(2.0, 30.0)))
def test_matches_certify_hypothesis(seed: int, n: int, log_cond: float, factor: float) -> None:
    systems = [random_system(seed + k, n, log_cond, factor * (1.0 + 0.1 * k)) for k in range(6)]
    assert_matches_certify(systems, strict=True)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_matches_certify_gyroscopic(n: int) -> None:
    """Gyroscopic items (a nonsymmetric Kd, tests/test_gyroscopic.py) beside symmetric ones:
    figures (delta too) and verdicts as certify, the verdicts of the batch's own figures bit for
    bit (tests/test_gyroscopic_batch.py has more)."""
    from helpers.systems import random_mdgkn

    rng = np.random.default_rng(400 + n)
    systems = [random_mdgkn(rng, n, scale=10 ** rng.uniform(-1, 1)) for _ in range(60)]
    systems += family(500 + n, n, 20, 1.0)
    assert_matches_certify(systems, strict=True)
    res = ad.certify_batch(*stack_systems(systems))
    for i, s in enumerate(systems):
        assert math.isclose(res.delta[i], ad.invariants(s).delta, rel_tol=1e-9)
        certs = {m: _certificate(res.invariants(i), m, res.rtol) for m in METHODS}
        for m in METHODS:
            assert res.ratio[m][i] == certs[m].ratio and res.margin[m][i] == certs[m].margin
            assert bool(res.certified[m][i]) is certs[m].certified


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6])
def test_vectorized_verdicts_are_criteria_certificate(n: int) -> None:
    """Given the same figures, the vectorized logic is ``criteria._certificate`` bit for bit."""
    systems = family(300 + n, n, 150, 4.0)
    systems += [random_system(7 + k, n, 1.0, f) for k, f in
                enumerate((1 - 1e-13, 1 + 1e-13, 1 - 1e-10, 1 - 3e-9, 1 + 3e-9))]
    res = ad.certify_batch(*stack_systems(systems))
    for i in range(len(res)):
        inv = res.invariants(i)
        certs = {m: _certificate(inv, m, res.rtol) for m in METHODS}
        certs["best"] = best_of(certs)
        assert res.best[i] == certs["best"].method
        for m in BATCH_METHODS:
            c = certs[m]
            for f in ("ratio", "margin", "tolerance", "admissible_scale"):
                assert getattr(res, f)[m][i] == getattr(c, f), (i, m, f)
            for f in ("certified", "inconclusive", "applicable"):
                assert bool(getattr(res, f)[m][i]) is getattr(c, f), (i, m, f)
            assert res.verdict(m)[i] == c.verdict


def test_error_estimates_cover_the_per_system_estimates() -> None:
    """Batch errors use proved ``||M^{-1}||`` bounds (n = 2: within a factor 2 of criteria's),
    never much less than the per-system errors, also for badly scaled matrices."""
    rng = np.random.default_rng(5)
    for n in (2, 3, 4, 6):
        systems = []
        for k in range(150):
            M, Kd, Ks = (random_spd(rng, n, 10 ** rng.uniform(0, 7), 10 ** rng.uniform(-3, 3))
                         for _ in range(3))
            if k % 2:  # diagonal scaling: eigvalsh would not resolve lambda_min(M) here
                D = np.diag(10 ** rng.uniform(-3, 3, n))
                M, Kd = D @ M @ D, D @ Kd @ D
            systems.append(ad.System(M, Kd, Ks + 1e-3 * random_skew(rng, n)))
        res = ad.certify_batch(*stack_systems(systems))
        for i, s in enumerate(systems):
            inv = ad.invariants(s)
            for k in FIGURES:
                ref = getattr(inv, f"err_{k}")
                assert getattr(res, f"err_{k}")[i] >= 0.5 * ref, (n, i, k)
            if not near_band_edge(res, i, inv):
                assert res.verdict("best")[i] == ad.certify(s, proofs=False).verdict


def _mp_figures(s: ad.System, dps: int = 50) -> tuple[float, float, float, float]:
    """alpha, beta, gamma, gamma_d in high precision (test oracle)."""
    with mpmath.workdps(dps):
        def mat(X):
            return mpmath.matrix(np.asarray(X).tolist())

        def whiten(L, X):
            Li = mpmath.inverse(L)  # fine in 50 digits, for the oracle only
            return Li * X * Li.T

        L, R = mpmath.cholesky(mat(s.M)), mpmath.cholesky(mat(s.Kd))
        ks, kd, ka = mat(s.Ks), mat(s.Kd), mat(s.Ka)
        alpha = min(mpmath.eigsy(whiten(L, ks), eigvals_only=True))
        beta = min(mpmath.eigsy(whiten(L, kd), eigvals_only=True))

        def skew_norm(S):
            return mpmath.sqrt(max(mpmath.eigsy(S.T * S, eigvals_only=True)))

        return (float(alpha), float(beta), float(skew_norm(whiten(L, ka))),
                float(skew_norm(whiten(R, ka))))


@pytest.mark.parametrize("n", [2, 3])
def test_closed_forms_within_their_error_estimates(n: int) -> None:
    """n = 2 closed forms and n = 3 axial-vector forms against 50-digit references, on
    ill-conditioned systems and nearly singular Ks (cancellation in the small root)."""
    rng = np.random.default_rng(11 + n)
    systems = []
    for k in range(40):
        M, Kd = (random_spd(rng, n, 10 ** rng.uniform(0, 8), 10 ** rng.uniform(-2, 2))
                 for _ in range(2))
        Ks = random_spd(rng, n, 10 ** rng.uniform(0, 12 if k % 2 else 3), 1.0)
        systems.append(ad.System(M, Kd, Ks + 10 ** rng.uniform(-6, 0) * random_skew(rng, n)))
    res = ad.certify_batch(*stack_systems(systems))
    for i, s in enumerate(systems):
        ref = _mp_figures(s)
        for k, r in zip(FIGURES, ref, strict=True):
            got, err = getattr(res, k)[i], getattr(res, f"err_{k}")[i]
            assert abs(got - r) <= err, (i, k, got, r, err)


# ------------------------------------------------------------------------------- soundness
def _tight(seed: int, n: int, factor: float) -> ad.System:
    """``M = T^T T``, ``Kd = d M``, ``Ks = k M``, ``Ka = t T^T S T``: the damping-weighted
    bound is exact here (every mode sees ``lambda^2 + d lambda + k + i y``), so ``factor``
    times the admissible scale is stable iff ``factor < 1``."""
    rng = np.random.default_rng(seed)
    T = random_orthogonal(rng, n) * 10 ** rng.uniform(-1, 1, n)
    M = T.T @ T
    d, k = 10 ** rng.uniform(-1, 1), 10 ** rng.uniform(-1, 1)
    Ka = T.T @ random_skew(rng, n) @ T
    unit = ad.System(M, d * M, k * M + Ka)
    t = factor * ad.certify(unit, "damping_weighted").admissible_scale
    return ad.System(M, d * M, k * M + t * Ka)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_soundness_random_and_near_boundary(n: int) -> None:
    rng = np.random.default_rng(1000 + n)
    systems: list[ad.System] = []
    for _ in range(700):
        factor = float(rng.choice([0.5, 0.99, 1.0 - 1e-9, 1.0, 1.0 + 1e-9, 1.01, 3.0, 20.0]))
        systems.append(random_system(int(rng.integers(2**32)), n, float(rng.uniform(0, 6)),
                                     factor * (1.0 + float(rng.uniform(-1e-6, 1e-6)))))
    for _ in range(300):
        factor = float(rng.choice([1.0 - 1e-6, 1.0 - 1e-9, 1.0 - 1e-13, 1.0, 1.0 + 1e-13,
                                   1.0 + 1e-9, 1.0 + 1e-6]))
        systems.append(_tight(int(rng.integers(2**32)), n, factor))
    res = ad.certify_batch(*stack_systems(systems))
    certified = np.zeros(len(systems), dtype=bool)
    for m in BATCH_METHODS:
        certified |= res.certified[m]
    assert 0 < np.count_nonzero(certified) < len(systems)  # not vacuous
    abscissa = np.array([ad.spectral_abscissa(s) if certified[i] else np.nan
                         for i, s in enumerate(systems)])
    bad = np.flatnonzero(certified & ~(abscissa < 0))
    assert bad.size == 0, [(i, abscissa[i], res[int(i)]) for i in bad[:3]]


@pytest.mark.parametrize("n", [2, 3, 5])
def test_near_boundary_scalings_are_not_certified(n: int) -> None:
    systems = [random_system(40 * n + k, n, 2.0 * (k % 4), 1.0 - 1e-13) for k in range(40)]
    systems += [_tight(90 * n + k, n, f) for k in range(20) for f in (1.0 - 1e-13, 1.0 + 1e-13)]
    res = ad.certify_batch(*stack_systems(systems))
    assert not np.any(res.certified["best"])
    assert np.all(res.verdict("damping_weighted") == "inconclusive")
    below = [_tight(90 * n + k, n, 1.0 - 1e-6) for k in range(20)]  # just inside: certified
    assert np.all(ad.certify_batch(*stack_systems(below)).certified["damping_weighted"])


# ------------------------------------------------------------------------------- results
def test_getitem_is_an_ordinary_certificate() -> None:
    systems = family(9, 3, 12, 2.0)
    stacks = stack_systems(systems)
    for method in BATCH_METHODS:
        res = ad.certify_batch(*stacks, method=method)
        for i, s in enumerate(systems):
            c, ref = res[i], ad.certify(s, method, proofs=False)
            assert isinstance(c, ad.Certificate)
            assert (c.method, c.verdict) == (ref.method, ref.verdict)
            assert math.isclose(c.ratio, ref.ratio, rel_tol=1e-9)
        assert res[-1] == res[len(res) - 1]
        assert list(res.verdict()) == [res[i].verdict for i in range(len(res))]
    with pytest.raises(IndexError):
        res[len(res)]
    with pytest.raises(TypeError):
        res[1.0]  # type: ignore[index]


def test_to_dict_is_json_and_arrays_are_read_only() -> None:
    res = ad.certify_batch(*stack_systems(family(3, 2, 6, 1.0)))
    payload = json.loads(dumps_json(res.to_dict()))
    assert payload["alpha"] == pytest.approx(res.alpha.tolist())
    assert set(payload["verdict"]) == set(BATCH_METHODS)
    assert len(payload["best"]) == 6
    with pytest.raises(ValueError):
        res.alpha[0] = 1.0
    with pytest.raises(AttributeError):
        res.method = "shapiro"  # type: ignore[misc]


def test_broadcast_shared_matrices_give_identical_results() -> None:
    rng = np.random.default_rng(2)
    for n in (2, 3, 5, 14):
        M, Kd = random_spd(rng, n, 50.0), random_spd(rng, n, 20.0)
        Kp = np.stack([random_spd(rng, n, 10.0) + t * random_skew(rng, n)
                       for t in np.linspace(0, 2, 9)])
        full = ad.certify_batch(np.broadcast_to(M, Kp.shape).copy(),
                                np.broadcast_to(Kd, Kp.shape).copy(), Kp)
        for args in ((M, Kd, Kp), (M[None], Kd, Kp), (M, Kd[None], Kp)):
            shared = ad.certify_batch(*args)
            for k in (*FIGURES, "err_alpha", "err_gamma_d"):
                assert np.array_equal(getattr(shared, k), getattr(full, k)), (n, k)
            assert np.array_equal(shared.verdict(), full.verdict())
        one = ad.certify_batch(M, Kd, Kp[3])
        ref = ad.certify(ad.System(M, Kd, Kp[3]), proofs=False)
        assert len(one) == 1 and one[0].verdict == ref.verdict


def test_large_n_path_matches_certify() -> None:
    systems = family(21, 14, 10, 2.0)  # beyond the structure-of-arrays size: LAPACK solves
    assert_matches_certify(systems, strict=False)


def test_empty_batch() -> None:
    res = ad.certify_batch(np.eye(2), np.eye(2), np.zeros((0, 2, 2)))
    assert len(res) == 0 and res.n == 2
    assert res.verdict().shape == (0,) and res.to_dict()["alpha"] == []


# ------------------------------------------------------------------------------- bad input
def _stack(n: int = 2, N: int = 30) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    M = np.broadcast_to(np.eye(n), (N, n, n)).copy()
    Kd = 0.5 * M
    Kp = 2.0 * M
    Kp[:, 0, 1] += 0.1
    return M, Kd, Kp


@pytest.mark.parametrize("n", [2, 4])
def test_not_positive_definite_names_matrix_and_first_index(n: int) -> None:
    M, Kd, Kp = _stack(n)
    Kd[17, 1, 1] = -0.3
    Kd[23, 0, 0] = -1e-3
    Kd[24, 0, 0] = 0.0  # positive semidefinite: valid, every criterion not applicable
    with pytest.raises(ad.ModelError, match=r"^Kd\[17\] is not positive semidefinite"):
        ad.certify_batch(M, Kd, Kp)
    M[20, 0, 1] = M[20, 1, 0] = 5.0  # indefinite mass, symmetric
    with pytest.raises(ad.ModelError, match=r"^Kd\[17\] is not positive semidefinite"):
        ad.certify_batch(M, Kd, Kp)
    M[5] = -np.eye(n)
    with pytest.raises(ad.ModelError, match=r"^M\[5\] is not positive definite \(smallest "
                       r"eigenvalue -1\)"):
        ad.certify_batch(M, Kd, Kp)
    with pytest.raises(ad.ModelError, match=r"^M is not positive definite"):
        ad.certify_batch(-np.eye(n), Kd, Kp)
    res = ad.certify_batch(M, Kd, Kp, invalid="mark")
    assert res.status[5] == STATUS_M and res.status[17] == STATUS_KD
    assert res.status[20] == STATUS_M and res.status[23] == STATUS_KD
    assert np.count_nonzero(res.valid) == len(res) - 4
    assert res.valid[24] and not res.damping_definite[24] and res.verdict()[24] == "not applicable"
    assert res.verdict()[17] == "invalid" and math.isnan(res.alpha[17])
    assert not res.certified["best"][17] and res.best[17] == ""
    with pytest.raises(ad.ModelError, match="item 17 is invalid: Kd is not positive semidefinite"):
        res[17]
    ok = ad.certify_batch(M[:5], Kd[:5], Kp[:5])
    assert np.array_equal(res.ratio["best"][:5], ok.ratio["best"])


def test_nonfinite_and_asymmetric_entries() -> None:
    M, Kd, Kp = _stack()
    Kp[3, 1, 0] = np.nan
    with pytest.raises(ad.ModelError, match=r"^Kp\[3\] contains NaN or infinite entries "
                       r"\(first at entry \(1, 0\)\)"):
        ad.certify_batch(M, Kd, Kp)
    res = ad.certify_batch(M, Kd, Kp, invalid="mark")
    assert res.status[3] == STATUS_NONFINITE and np.count_nonzero(~res.valid) == 1
    Kp[3, 1, 0] = 0.0
    M[2, 0, 1] += 1e-6
    with pytest.raises(ad.ModelError, match=r"^M\[2\] is not symmetric"):
        ad.certify_batch(M, Kd, Kp, invalid="mark")  # a model error, whatever `invalid`
    M[2, 0, 1] -= 1e-6 - 1e-12  # within the System rule: accepted, used symmetrized
    res = ad.certify_batch(M, Kd, Kp)
    ref = ad.certify(ad.System(M[2], Kd[2], Kp[2]), proofs=False)
    assert res[2].verdict == ref.verdict and math.isclose(res[2].ratio, ref.ratio)
    with pytest.raises(ad.ModelError, match=r"^Kd contains NaN"):
        ad.certify_batch(M, np.full((2, 2), np.inf), Kp, invalid="mark")  # shared: model error


@pytest.mark.parametrize(("args", "pattern"), [
    ((np.eye(2), np.eye(2), np.zeros((2, 2, 2, 2))), r"^Kp must be an \(n, n\) matrix"),
    ((np.ones((3, 2)), np.eye(2), np.eye(2)), r"^M must hold square matrices"),
    ((np.eye(2), np.eye(3), np.eye(2)), r"^Kd has matrices of shape"),
    ((np.eye(2), np.ones((3, 2, 2)), np.ones((4, 2, 2))), r"stacks of different lengths"),
    ((np.eye(2) > 0, np.eye(2), np.eye(2)), r"^M must contain real numbers"),
    ((np.eye(2), np.eye(2), np.eye(2) * 1j), r"^Kp must contain real numbers"),
    ((np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0))), r"^M is empty"),
    ((np.eye(2), [[1, 0], [0]], np.eye(2)), r"^Kd is not a rectangular numeric array"),
])
def test_bad_shapes_and_types(args, pattern: str) -> None:
    with pytest.raises(ad.ModelError, match=pattern):
        ad.certify_batch(*args)


def test_bad_options() -> None:
    with pytest.raises(ad.ModelError, match="method: unknown method 'fastest'"):
        ad.certify_batch(np.eye(2), np.eye(2), np.eye(2), "fastest")
    for rtol in (-1.0, math.inf, math.nan):
        with pytest.raises(ad.ModelError, match="rtol"):
            ad.certify_batch(np.eye(2), np.eye(2), np.eye(2), rtol=rtol)
    with pytest.raises(ad.ModelError, match="invalid: must be 'raise' or 'mark'"):
        ad.certify_batch(np.eye(2), np.eye(2), np.eye(2), invalid="skip")
    res = ad.certify_batch(np.eye(2), np.eye(2), np.eye(2))
    with pytest.raises(ad.ModelError, match="method"):
        res.verdict("exact")


def test_out_of_range_entries_are_marked_or_raise() -> None:
    M, Kd, Kp = _stack(3, 4)
    Kp[1] *= 1e300
    Kp[1, 0, 1] = -Kp[1, 0, 1]
    Kd[1] *= 1e-300
    with pytest.raises(ad.ModelError, match="item 1"):
        ad.certify_batch(M, Kd, Kp)
    res = ad.certify_batch(M, Kd, Kp, invalid="mark")
    assert not res.valid[1] and np.all(res.valid[[0, 2, 3]])
    assert not np.any(res.certified["best"][1])
