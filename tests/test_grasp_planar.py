"""Tests of the planar grasp builder and the wedge family
(docs/theory.md, "Grasps and fixtures")."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

import asymdesign as ad
from asymdesign.errors import ModelError
from asymdesign.grasp.planar import (
    Arc,
    FingerContact,
    GraspObject,
    Segment,
    build_grasp,
    force_closure,
)
from asymdesign.grasp.wedge import wedge_grasp, wedge_study


# ---------------------------------------------------------------------------------------------
# contact laws: the real module when present, else tiny local laws with the same protocol
# ---------------------------------------------------------------------------------------------
class _Linear:
    """``fn = kn dn``, ``ft = kt dt`` (floats and CasADi)."""

    def __init__(self, kn: float, kt: float, mu: float) -> None:
        self.kn, self.kt, self.mu = kn, kt, mu

    def forces(self, dn, dt):
        return self.kn * dn, self.kt * dt

    def approach_for_force(self, fn: float) -> float:
        return fn / self.kn

    def tangential_for_ratio(self, dn: float, ratio: float) -> float:
        return ratio * self.kn * dn / self.kt


class _HertzWaltonLike:
    """``fn = c dn^{3/2}``, ``ft = 4 c' dn^{1/2} dt``."""

    def __init__(self, c: float, c_t: float, mu: float) -> None:
        self.c, self.c_t, self.mu = c, c_t, mu

    def forces(self, dn, dt):
        return self.c * dn**1.5, 4 * self.c_t * dn**0.5 * dt

    def approach_for_force(self, fn: float) -> float:
        return (fn / self.c) ** (2 / 3)

    def tangential_for_ratio(self, dn: float, ratio: float) -> float:
        return ratio * self.c * dn / (4 * self.c_t)


class _Frictionless:
    """Hertz normal force, no tangential force (forces along the normals)."""

    mu = 0.0

    def __init__(self, c: float) -> None:
        self.c = c

    def forces(self, dn, dt):
        return self.c * dn**1.5, 0.0 * dt

    def approach_for_force(self, fn: float) -> float:
        return (fn / self.c) ** (2 / 3)

    def tangential_for_ratio(self, dn: float, ratio: float) -> float:
        return 0.0


if importlib.util.find_spec("asymdesign.grasp.contact") is not None:
    from asymdesign.grasp.contact import LinearContact, default_contact

    def linear(kn: float, kt: float, mu: float):
        return LinearContact(kn, kt, mu)

    def hertz_walton():
        return default_contact()
else:  # pragma: no cover - only while contact.py is missing
    def linear(kn: float, kt: float, mu: float):
        return _Linear(kn, kt, mu)

    def hertz_walton():
        return _HertzWaltonLike(3.5e5, 5.9e4, 0.9)


A, B = 0.02, 0.015  # half width, half height of the test box (m)
BOX = (
    Segment((-A, -B), (A, -B), "bottom"),
    Segment((A, -B), (A, B), "right"),
    Segment((A, B), (-A, B), "top"),
    Segment((-A, B), (-A, -B), "left"),
)


def box(mass: float = 0.03, inertia: float = 6e-6) -> GraspObject:
    return GraspObject(mass, inertia, BOX, name="box")


def pinch(law, *, ratio: float = 0.0, offset: float = 0.005, force: float = 5.0, **kw):
    """Two fingers on bottom and top, the top one shifted by ``offset`` (so q* != 0)."""
    contacts = [
        FingerContact("bottom", A, 0.01, law, force=force, ratio=ratio, cn=2.0, ct=2.0),
        FingerContact("top", A + offset, 0.01, law, force=force, ratio=ratio, cn=2.0, ct=2.0),
    ]
    return build_grasp(box(), contacts, **kw)


def _asym(K: np.ndarray, L: float) -> float:
    D = np.diag([L, L, 1.0])
    Ks = D @ K @ D
    return float(np.linalg.norm(Ks - Ks.T) / 2 / np.linalg.norm(Ks))


# ---------------------------------------------------------------------------------------------
# builder checks
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("law_name", ["linear", "hertz_walton", "local_linear", "local_hw"])
@pytest.mark.parametrize("ratio", [0.0, 0.3])
def test_ad_jacobian_matches_finite_differences(law_name: str, ratio: float) -> None:
    law = {"linear": linear(3e4, 2e4, 0.9), "hertz_walton": hertz_walton(),
           "local_linear": _Linear(3e4, 2e4, 0.9),
           "local_hw": _HertzWaltonLike(3.5e5, 5.9e4, 0.9)}[law_name]
    g = pinch(law, ratio=ratio)
    assert g.jacobian_error < 1e-6
    # independent plain central differences on the unscaled map, column by column
    q, L = g.q, g.length
    for j, h in enumerate((1e-8, 1e-8, 1e-8 / L)):
        e = np.zeros(3)
        e[j] = h
        col = -(g.wrench(q + e) - g.wrench(q - e)) / (2 * h)
        scale = np.array([1.0, 1.0, 1.0 / L]) * (L if j < 2 else 1.0)
        err = np.max(np.abs((col - g.Kp[:, j]) * scale)) / np.max(np.abs(g.Kp * _scales(L)))
        assert err < 1e-6


def _scales(L: float) -> np.ndarray:
    return np.outer([1.0, 1.0, 1.0 / L], [L, L, 1.0])


def test_equilibrium_solved_with_zero_net_wrench_and_nonzero_shift() -> None:
    g = pinch(hertz_walton(), offset=0.005)
    assert g.newton_iterations >= 1
    assert np.linalg.norm(g.q) > 1e-6  # the offset fingers turn the box: not the description pose
    w = g.wrench(g.q)
    fmax = max(c.fn for c in g.contacts)
    assert np.max(np.abs(w[:2])) < 1e-9 * fmax and abs(w[2]) < 1e-9 * fmax * g.length
    assert g.residual < 1e-9 * fmax
    # with an external load (gravity) the equilibrium moves down and still balances
    gl = pinch(hertz_walton(), load=(0.0, -0.03 * 9.81, 0.0))
    assert gl.q[1] < g.q[1]
    assert np.max(np.abs(gl.wrench(gl.q)[:2])) < 1e-9 * fmax


def test_matrices_and_system() -> None:
    g = pinch(hertz_walton())
    np.testing.assert_array_equal(g.M, np.diag([0.03, 0.03, 6e-6]))
    np.testing.assert_allclose(g.Kd, g.Kd.T, atol=0)
    assert np.linalg.eigvalsh(g.Kd).min() > 0
    sys_ = g.system
    assert isinstance(sys_, ad.System) and sys_.n == 3
    assert g.force_closure.closed and g.force_closure.rank == 3
    assert all(0 <= c.utilization <= 1 for c in g.contacts)
    d = g.to_dict()
    assert set(d) >= {"q", "M", "Kd", "Kp", "contacts", "force_closure", "jacobian_error"}
    assert d["contacts"][0]["utilization"] == g.contacts[0].utilization


def test_forces_along_normals_give_symmetric_kp() -> None:
    """Frictionless tips: Kp is a Hessian even away from the description pose, with curvature."""
    law = _Frictionless(3.5e5)
    faces = (*BOX[:1], Arc((0.0, 0.0), 0.02, 0.2, 1.2, "round"), *BOX[2:])
    obj = GraspObject(0.03, 6e-6, faces)
    contacts = [FingerContact("bottom", 0.012, 0.01, law, force=5.0, cn=1, ct=1),
                FingerContact("round", 0.008, 0.005, law, force=4.0, cn=1, ct=1),
                FingerContact("top", 0.025, 0.01, law, force=3.0, cn=1, ct=1),
                FingerContact("left", 0.01, 0.01, law, force=4.0, cn=1, ct=1)]
    g = build_grasp(obj, contacts, require_force_closure=False)
    assert np.linalg.norm(g.q) > 1e-5
    assert g.jacobian_error < 1e-6
    assert g.asymmetry < 1e-12
    assert g.force_closure.closed  # four frictionless contacts can close a planar grasp


def test_zero_tangential_preload_symmetric_any_law() -> None:
    """ft = 0 at an equilibrium in the description pose: symmetric Kp (linear and Hertz–Walton)."""
    for law in (linear(3e4, 3e4, 0.9), linear(3e4, 1e4, 0.9), hertz_walton()):
        g = pinch(law, offset=0.0)
        assert np.allclose(g.q, 0, atol=1e-12)
        assert g.asymmetry < 1e-12


def test_symmetry_with_tangential_preload() -> None:
    """Antipodal preloaded pinch: linear isotropic stays symmetric, Hertz–Walton does not."""
    g_lin = pinch(linear(3e4, 3e4, 0.9), ratio=0.3, offset=0.0)
    assert g_lin.asymmetry < 1e-12  # sum_i ft_i n_i = 0: the geometric terms cancel
    g_hw = pinch(hertz_walton(), ratio=0.3, offset=0.0)
    assert g_hw.asymmetry > 1e-3
    # docs/theory.md, "Grasps and fixtures", sanity law: a linear isotropic law is conservative, so
    # even a single preloaded contact (the wedge) gives a symmetric Kp; the Hertz-Walton coupling
    # does not
    g_w = wedge_grasp(0.4, law=linear(1.3e4, 1.3e4, 0.9))
    assert g_w.asymmetry < 1e-12
    assert wedge_grasp(0.4).asymmetry > 1e-3


def test_linear_law_does_no_work_around_a_closed_loop() -> None:
    """Constant-kt laws are hyperelastic: the wrench map is minus a gradient, so the work
    around a small closed loop in (x, theta) vanishes to integration accuracy."""
    g = wedge_grasp(0.3, law=linear(2e4, 2e4, 0.9))
    r, n_pts = 1e-5, 400
    angles = np.linspace(0.0, 2 * np.pi, n_pts + 1)
    path = np.array([[r * np.cos(a), 0.0, r * np.sin(a) / g.length] for a in angles]) + g.q
    work = sum(float(np.dot(0.5 * (g.wrench(path[k]) + g.wrench(path[k + 1])),
                            path[k + 1] - path[k])) for k in range(n_pts))
    scale = float(np.abs(g.Kp).max()) * r * r
    assert abs(work) < 1e-6 * scale


# ---------------------------------------------------------------------------------------------
# force closure and bad descriptions
# ---------------------------------------------------------------------------------------------
def test_force_closure_lp() -> None:
    pts = np.array([[0.0, -1.0], [0.0, 1.0]])
    nrm = np.array([[0.0, 1.0], [0.0, -1.0]])
    assert force_closure(pts, nrm, [0.5, 0.5]).closed
    assert not force_closure(pts, nrm, [0.0, 0.0]).closed
    # both fingers on the same side: never force closure
    assert not force_closure(pts, np.array([[0.0, 1.0], [0.0, 1.0]]), [0.9, 0.9]).closed


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"s": 0.05}, "off its face"),
        ({"s": -0.001}, "off its face"),
        ({"approach": -1e-4, "force": None}, "negative or zero approach"),
        ({"ratio": 1.2}, "outside the friction cone"),
        ({"face": "nowhere"}, "no face named"),
        ({"force": None}, "exactly one"),
    ],
)
def test_bad_contact_raises(change: dict, match: str) -> None:
    base = {"face": "bottom", "s": A, "tip_radius": 0.01, "law": linear(3e4, 2e4, 0.9),
            "force": 5.0, "ratio": 0.0}
    base.update(change)
    good = FingerContact("top", A, 0.01, linear(3e4, 2e4, 0.9), force=5.0)
    with pytest.raises(ModelError, match=match):
        build_grasp(box(), [FingerContact(**base), good])


def test_not_force_closure_raises() -> None:
    law = linear(3e4, 2e4, 0.9)
    # two fingers pressing the same face from one side: no equilibrium / no closure
    with pytest.raises(ModelError):
        build_grasp(box(), [FingerContact("bottom", 0.01, 0.01, law, force=5.0),
                            FingerContact("bottom", 0.03, 0.01, law, force=5.0)])
    # antipodal but frictionless: equilibrium exists, yet not force closure
    fr = _Frictionless(3.5e5)
    with pytest.raises(ModelError, match="not force closure"):
        build_grasp(box(), [FingerContact("bottom", A, 0.01, fr, force=5.0),
                            FingerContact("top", A, 0.01, fr, force=5.0)])


def test_slip_at_equilibrium_raises() -> None:
    with pytest.raises(ModelError, match="friction cone"):
        wedge_grasp(math.atan(0.9) + 0.01)


def test_bad_object_raises() -> None:
    with pytest.raises(ModelError, match="mass"):
        GraspObject(-1.0, 1e-6, BOX)
    with pytest.raises(ModelError, match="zero length"):
        Segment((0, 0), (0, 0), "dot")


# ---------------------------------------------------------------------------------------------
# the wedge family
# ---------------------------------------------------------------------------------------------
def test_wedge_phi_zero_symmetric() -> None:
    g = wedge_grasp(0.0)
    assert np.max(np.abs(g.Ka)) <= 1e-12 * np.max(np.abs(g.Kp))
    assert g.jacobian_error < 1e-6
    assert np.allclose(g.q, 0.0, atol=1e-12)  # collinear forces: the description pose balances


def test_wedge_asymmetry_grows_with_phi() -> None:
    phis = np.radians([0.0, 5.0, 15.0, 25.0, 35.0, 41.0])
    ka = []
    for phi in phis:
        g = wedge_grasp(phi)
        assert g.jacobian_error < 1e-6
        assert g.residual < 1e-9 * 5.0
        util = {c.name: c.utilization for c in g.contacts}
        assert util["A"] == pytest.approx(0.0, abs=1e-12)
        assert util["B"] == pytest.approx(math.tan(phi) / 0.9, rel=1e-9, abs=1e-12)
        ka.append(np.linalg.norm(g.Ka, 2))
    assert ka[0] < 1e-12 * ka[-1]
    assert np.all(np.diff(ka) > 0)


def test_wedge_study_certified_are_exactly_stable() -> None:
    s = wedge_study(n_grid=13, xtol=1e-6)
    assert s.phi_friction == pytest.approx(math.atan(0.9))
    assert s.phi_shapiro is not None and s.phi_damping_weighted is not None
    assert 0 < s.phi_shapiro <= s.phi_damping_weighted < s.phi_max
    # every certified angle is exactly stable (grid points and the reported limits)
    for method, flags in s.certified.items():
        for phi, ok in zip(s.phi, flags, strict=True):
            if ok:
                assert ad.spectral_abscissa(wedge_grasp(phi, check_jacobian=False).system) < 0
        lim = s.phi_shapiro if method == "shapiro" else s.phi_damping_weighted
        sys_lim = wedge_grasp(lim, check_jacobian=False).system
        assert ad.certify(sys_lim, method).certified
        assert ad.spectral_abscissa(sys_lim) < 0
    assert np.all(s.certified["shapiro"] <= s.certified["damping_weighted"])
    # the defaults are exactly stable up to the friction limit (see wedge.py "Findings")
    assert s.stable_to_friction_limit and s.phi_exact is None
    assert np.all(s.abscissa < 0)
    d = s.to_dict()
    assert d["params"]["mu"] == 0.9 and d["params"]["squeeze"] == 5.0
    assert len(d["alpha"]) == 13
    # radians in the API, degrees through the *_deg helpers (issue 18)
    assert s.phi_shapiro_deg == pytest.approx(math.degrees(s.phi_shapiro))
    assert s.phi_friction_deg == pytest.approx(math.degrees(math.atan(0.9)))
    assert s.phi_max == s.phi_limit and not any(s.reached_max.values())
    assert d["phi_shapiro_rad"] == s.phi_shapiro and d["phi_shapiro_deg"] == s.phi_shapiro_deg


def test_wedge_study_phi_max_bounds_the_search() -> None:
    """Issue 18: the limits were searched up to the friction limit whatever the range asked."""
    top = math.radians(20.0)
    s = wedge_study(phi_max=top, n_grid=5, xtol=1e-6)
    assert s.phi_max == top and s.phi[-1] == top and s.phi_limit > top
    # both criteria certify all of [0, 20 deg]: clipped there, flagged as reaching phi_max
    assert s.phi_shapiro == top and s.phi_damping_weighted == top
    assert s.reached_max == {"shapiro": True, "damping_weighted": True}
    assert s.stable_to_phi_max and not s.stable_to_friction_limit and s.phi_exact is None
    mid = wedge_study(phi_max=math.radians(30.0), n_grid=9, xtol=1e-6)
    assert mid.reached_max == {"shapiro": False, "damping_weighted": True}
    assert mid.phi_shapiro_deg == pytest.approx(28.119, abs=1e-3)


@pytest.mark.parametrize("phi_max", [0.0, -0.1, math.nan, 1.0])
def test_wedge_study_bad_phi_max(phi_max) -> None:
    with pytest.raises(ModelError, match="phi_max"):
        wedge_study(phi_max=phi_max, n_grid=3)


def test_wedge_less_damping_shrinks_certified_range_not_exact() -> None:
    """Both criteria scale with the damping; the exact stability here does not depend on it."""
    s = wedge_study(n_grid=7, xtol=1e-5, cn=0.5, ct=0.5)
    ref = wedge_study(n_grid=7, xtol=1e-5)
    assert s.phi_damping_weighted is not None and ref.phi_damping_weighted is not None
    assert s.phi_damping_weighted < ref.phi_damping_weighted
    assert s.stable_to_friction_limit and np.all(s.abscissa < 0)
    assert np.all(s.abscissa > ref.abscissa)  # less damping: slower decay
