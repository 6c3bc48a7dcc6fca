"""Batched certificates of gyroscopic systems (certify_batch, sweeps): the per-system figures
and verdicts, the splitting rule of ``System``, and zero false certificates on a few thousand
random MDGKN systems (the small version of ``benchmarks/bench_gyroscopic.py``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import asymdesign as ad
from asymdesign.batch import evaluate, stack_systems
from asymdesign.criteria import METHODS, best_of
from asymdesign.criteria import certificate_from_invariants as _certificate
from asymdesign.design import AffineFamily
from asymdesign.proofs.enclosures import enclosure
from asymdesign.sweep import sweep
from helpers.paths import load_benchmark
from helpers.systems import random_mdgkn

J = np.array([[0.0, 1.0], [-1.0, 0.0]])
FIGURES = ("alpha", "beta", "gamma", "gamma_d", "delta")


def _same(a, b) -> bool:
    """Equal, NaN equal to NaN (a gyroscopic admissible scale may be NaN)."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def _same_certificate(a: ad.Certificate, b: ad.Certificate) -> bool:
    return all(_same(getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__)


def _bench():
    return load_benchmark("bench_gyroscopic")


def _systems(seed: int, n: int, count: int) -> list[ad.System]:
    rng = np.random.default_rng(seed)
    out = [random_mdgkn(rng, n, scale=10 ** rng.uniform(-1, 1)) for _ in range(count)]
    # items without a gyroscopic part in the same stack
    return out + [ad.System(s.M, s.D, s.Kp) for s in out[: count // 4]]


@pytest.mark.parametrize("n", [2, 3, 4, 6, 13])
def test_batch_matches_certify_on_gyroscopic_items(n: int) -> None:
    systems = _systems(10 + n, n, 40)
    res, absc = evaluate(*stack_systems(systems), abscissa=True)
    for i, s in enumerate(systems):
        inv = ad.invariants(s)
        for k in FIGURES:
            got, ref = getattr(res, k)[i], getattr(inv, k)
            assert abs(got - ref) <= 1e-9 * abs(ref) + 1e-300, (i, k, got, ref)
            # both errors are bounds of the same model (the batch's proved ||M^-1|| may be up to
            # n times weaker, never stronger)
            assert getattr(res, f"err_{k}")[i] >= 0.5 * getattr(inv, f"err_{k}"), (i, k)
        assert (res.delta[i] == 0.0 and res.err_delta[i] == 0.0) == (not s.gyroscopic)
        assert math.isclose(absc[i], ad.spectral_abscissa(s, algorithm="whitened"),
                            rel_tol=1e-6, abs_tol=1e-9)
        ratios_far = all(abs(res.ratio[m][i] - 1.0) > 4 * max(res.tolerance[m][i], res.rtol)
                         for m in METHODS)
        if abs(inv.alpha) > 2 * inv.err_alpha and ratios_far:
            for m in METHODS:
                assert res.verdict(m)[i] == ad.certify(s, m).verdict, (i, m)
        # the batch's own figures give the per-system verdicts bit for bit
        certs = {m: _certificate(res.invariants(i), m, res.rtol) for m in METHODS}
        certs["best"] = best_of(certs)
        assert _same_certificate(res[i], certs["best"])
        for m in (*METHODS, "best"):
            c = certs[m]
            for f in ("ratio", "margin", "tolerance", "admissible_scale"):
                assert _same(float(getattr(res, f)[m][i]), getattr(c, f)), (i, m, f)
            assert bool(res.certified[m][i]) is c.certified


def test_items_on_the_per_system_path_keep_their_gyroscopic_figure() -> None:
    """An M with a removed skew part sends the item to the per-system path (``_per_system``),
    which must carry ``delta`` too."""
    s = random_mdgkn(np.random.default_rng(3), 3)
    M = np.array(s.M)
    M[0, 1] += 1e-14 * abs(M[0, 1])  # within the symmetry tolerance: rounding, charged
    item = ad.System(M, s.Kd, s.Kp)
    assert item.removed_skew and item.gyroscopic
    res = ad.certify_batch(*stack_systems([item, s]))
    inv = ad.invariants(item)
    assert res.delta[0] == inv.delta and res.err_delta[0] == inv.err_delta
    assert res.invariants(0) == inv
    assert _same_certificate(res[0], ad.certify(item, proofs=False))


def test_g_given_apart_and_the_splitting_rule_of_system() -> None:
    rng = np.random.default_rng(4)
    systems = [random_mdgkn(rng, 3) for _ in range(6)]
    M, Kd, Kp = stack_systems(systems)
    D = np.stack([s.D for s in systems])
    G = np.stack([s.G for s in systems])
    apart = ad.certify_batch(M, D, Kp, G=G)
    inside = ad.certify_batch(M, D + G, Kp)  # the damping is fl(D + G), as System(..., G=G)
    for k in (*FIGURES, "err_delta"):
        np.testing.assert_array_equal(getattr(apart, k), getattr(inside, k))
    for i in range(6):
        assert apart.invariants(i).delta == pytest.approx(ad.invariants(
            ad.System(M[i], D[i], Kp[i], G=G[i])).delta, rel=1e-12)
        np.testing.assert_allclose(apart.delta[i], inside.delta[i], rtol=1e-12)
    np.testing.assert_allclose(apart.delta, ad.certify_batch(M, Kd, Kp).delta, rtol=1e-12)
    # a skew part within the symmetry tolerance is rounding (as System): no gyroscopic figure
    tiny = D.copy()
    tiny[:, 0, 1] *= 1 + 1e-14
    res = ad.certify_batch(M, tiny, Kp)
    assert np.all(res.delta == 0.0)
    assert _same_certificate(res[2], ad.certify(ad.System(M[2], tiny[2], Kp[2]), proofs=False))
    with pytest.raises(ad.ModelError, match=r"^G\[1\] \(the gyroscopic matrix\) is not skew"):
        ad.certify_batch(M, D, Kp, G=G + np.eye(3)[None] * (np.arange(6) == 1)[:, None, None])
    with pytest.raises(ad.ModelError, match=r"^Kd\[0\] is not positive semidefinite"):
        ad.certify_batch(M, -D, Kp, G=G)


def test_shared_gyroscopic_matrix_broadcasts() -> None:
    M, D, Kp = np.eye(2), np.diag([1.0, 2.0]), np.diag([1.0, 3.0]) + 0.2 * J
    omega = np.linspace(0.0, 5.0, 11)
    res = ad.certify_batch(M, D, Kp, G=omega[:, None, None] * J)
    assert len(res) == 11 and res.delta[0] == 0.0
    for k, w in enumerate(omega):
        ref = ad.certify(ad.System(M, D + w * J, Kp), proofs=False)
        assert res[k].certified == ref.certified
        assert math.isclose(res.delta[k], ref.delta, rel_tol=1e-12)


def test_semidefinite_gyroscopic_damping_is_not_applicable_in_the_batch() -> None:
    Kd = np.diag([1.0, 0.0]) + 0.5 * J
    res = ad.certify_batch(np.eye(2), Kd, np.diag([1.0, 2.0]))
    assert not res.damping_definite[0]
    assert all(not res.applicable[m][0] for m in METHODS)


def test_kelvin_tait_chetaev_items_are_certified() -> None:
    """No circulatory part: gamma = 0 and any gyroscopic part is harmless."""
    res = ad.certify_batch(np.eye(2), np.eye(2) + np.array([1.0, 10.0, 100.0])[:, None, None] * J,
                           np.diag([1.0, 3.0]))
    assert np.all(res.certified["best"])


def test_sweep_over_a_rotor_speed() -> None:
    """An AffineFamily whose damping direction is the gyroscopic matrix: Kd(Omega) = D + Omega J."""
    M, D, Ks, N = np.diag([1.0, 2.0]), np.diag([0.5, 0.3]), np.diag([3.0, 5.0]), 0.4 * J
    fam = AffineFamily(M, D, Ks + N, [np.zeros((2, 2))], names=["Omega"], D=[J])
    om = np.linspace(0.0, 20.0, 41)
    res = sweep(fam, {"Omega": om}, exact=True)
    assert res.n_invalid == 0
    cert = res.certified["best"]
    assert cert[0] and not cert[-1]
    assert np.all(res.abscissa[cert] < 0)
    assert res.delta[0] == 0.0 and res.delta[-1] == pytest.approx(20.0 / math.sqrt(2.0))
    for k in range(0, 41, 5):
        s = fam.at([om[k]])
        assert s.gyroscopic == (om[k] != 0)
        assert math.isclose(res.abscissa[k], ad.spectral_abscissa(s), rel_tol=1e-9)
        assert cert[k] == ad.certify(s, input_error=fam.input_error([om[k]]),
                                     proofs=False).certified


def test_sweep_uses_the_varying_damping_of_an_affine_family() -> None:
    """Regression: the sweep took Kd(0) at every point of a family with damping directions."""
    fam = AffineFamily(np.eye(2), np.eye(2), np.diag([1.0, 2.0]) + 0.9 * J,
                       [np.zeros((2, 2))], names=["x"], D=[np.eye(2)])
    res = sweep(fam, {"x": [-0.9, 0.0, 3.0]}, exact=True)
    for k, x in enumerate((-0.9, 0.0, 3.0)):
        assert math.isclose(res.abscissa[k], ad.spectral_abscissa(fam.at([x])), rel_tol=1e-9)
        assert res.beta[k] == pytest.approx(1.0 + x)


def test_spectral_abscissa_keeps_the_gyroscopic_part_on_its_accurate_path() -> None:
    """Regression: the accurate path of ``spectral_abscissa`` symmetrized the whitened damping,
    dropping G (found by comparing with the eigenvalue enclosures)."""
    rng = np.random.default_rng(0)
    systems = [random_mdgkn(rng, 2, scale=10 ** rng.uniform(-1, 1)) for _ in range(200)]
    s = systems[166]
    enc = enclosure(s)
    assert enc.abscissa_lo <= ad.spectral_abscissa(s) <= enc.abscissa_hi


def test_no_false_certificates_on_random_and_near_boundary_systems() -> None:
    """A few thousand MDGKN systems, a quarter at 1 +- 1e-2 .. 1e-9 of the exact boundary."""
    out = _bench().run(seed=7, total=2500, proofs=10, loop=0)
    assert out["false"] == 0 and out["unresolved"] == 0, out["failures"]
    assert out["proof_false"] == 0
    assert out["near"] > 400
    assert out["certified_best"] > 0.2 * out["stable"]  # not vacuous


def test_g_given_apart_charges_the_rounding_of_the_sum_as_certify_does() -> None:
    """``Kd + G`` rounded on input (System.damping_rounding): the batch charges the same bound,
    so its figures' errors and verdicts are those of ``System(M, Kd, Kp, G=G)``."""
    rng = np.random.default_rng(8)
    systems = [random_mdgkn(rng, n) for n in (2, 3, 3, 4)]
    for s in systems:
        D = np.array(s.D) * (1 + 1e-3)  # entries whose sum with G rounds
        G = np.array(s.G) / 3.0
        item = ad.System(s.M, D, s.Kp, G=G)
        assert item.damping_rounding is not None
        res = ad.certify_batch(s.M, D, s.Kp, G=G)
        inv = ad.invariants(item)
        assert res.invariants(0).err_alpha >= inv.err_alpha * (1 - 1e-9)
        plain = ad.certify_batch(s.M, np.asarray(item.Kd), s.Kp)  # fl(Kd + G) taken as exact
        assert res.err_alpha[0] > plain.err_alpha[0]
        for m in METHODS:
            c = ad.certify(item, m)
            if abs(c.ratio - 1) > 1e-6:
                assert res.verdict(m)[0] == c.verdict


def test_gyroscopic_admissible_scale_as_the_per_system_certificate() -> None:
    rng = np.random.default_rng(9)
    systems = [random_mdgkn(rng, 3) for _ in range(20)]
    res = ad.certify_batch(*stack_systems(systems))
    for i in range(len(systems)):
        for m in METHODS:
            ref = _certificate(res.invariants(i), m, res.rtol).admissible_scale
            assert _same(float(res.admissible_scale[m][i]), ref), (i, m)
