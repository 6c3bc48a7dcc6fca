"""Contact laws (docs/theory.md, "Grasps and fixtures"): Hertz–Walton stiffness against closed-form
derivatives, CasADi AD and finite differences; symmetry of the sanity laws; validity and
refusals."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from asymdesign.errors import ModelError
from asymdesign.grasp.contact import (
    ALUMINIUM_6061,
    MATERIALS,
    NATURAL_RUBBER,
    STEEL,
    ContactValidity,
    HertzLinearContact,
    HertzWaltonContact,
    LinearContact,
    Material,
    default_contact,
    effective_modulus,
    effective_radius,
    effective_shear_modulus,
)

# A steel ball (R = 5 mm) on an aluminium flat, and the default rubber fingertip.
HW = HertzWaltonContact.from_materials(STEEL, ALUMINIUM_6061, 0.005, math.inf, mu=0.5)
SOFT = default_contact()


def _state(law: HertzWaltonContact, fn: float, ratio: float) -> tuple[float, float]:
    dn = law.approach_for_force(fn)
    return dn, law.tangential_for_ratio(dn, ratio)


def _closed_form(law: HertzWaltonContact, dn: float, dt: float) -> tuple[float, float, np.ndarray]:
    Es, Gs, R = law.E_star, law.G_star, law.R
    fn = 4 / 3 * Es * math.sqrt(R) * dn**1.5
    ft = 16 / 3 * Gs * math.sqrt(R) * dn**0.5 * dt
    K = np.array(
        [
            [2 * Es * math.sqrt(R) * dn**0.5, 0.0],
            [8 / 3 * Gs * math.sqrt(R) * dn**-0.5 * dt, 16 / 3 * Gs * math.sqrt(R) * dn**0.5],
        ]
    )
    return fn, ft, K


def _ad_jacobian(law, dn: float, dt: float, sym=ca.SX) -> np.ndarray:
    x = sym.sym("x", 2)
    fn, ft = law.forces(x[0], x[1])
    J = ca.Function("J", [x], [ca.jacobian(ca.vertcat(fn, ft), x)])
    return np.array(J(ca.DM([dn, dt])))


def _fd_jacobian(law, dn: float, dt: float) -> np.ndarray:
    J = np.zeros((2, 2))
    for j, (h_n, h_t) in enumerate([(1, 0), (0, 1)]):
        h = 1e-6 * (dn if j == 0 else max(abs(dt), dn))
        fp = np.array(law.forces(dn + h * h_n, dt + h * h_t, check=False))
        fm = np.array(law.forces(dn - h * h_n, dt - h * h_t, check=False))
        J[:, j] = (fp - fm) / (2 * h)
    return J


LAWS = [
    LinearContact(kn=2e4, kt=1e4, mu=0.7),
    HertzLinearContact.from_materials(NATURAL_RUBBER, ALUMINIUM_6061, 0.01, kt=3e3, mu=0.9),
    HW,
    SOFT,
]
LAW_IDS = ["linear", "hertz_linear", "hertz_walton_steel", "hertz_walton_rubber"]


# ---------------------------------------------------------------------------------------------
# materials and effective quantities
# ---------------------------------------------------------------------------------------------
def test_material_shear_modulus_and_dict():
    m = Material(100e9, 0.25, "x")
    assert m.G == pytest.approx(40e9)
    assert m.to_dict() == {"E": 100e9, "nu": 0.25, "name": "x", "G": pytest.approx(40e9)}
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.E = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("E", "nu", "fragment"),
    [
        (0.0, 0.3, "Young's modulus E of pad must be positive"),
        (-5e6, 0.3, "Young's modulus E of pad must be positive"),
        (math.nan, 0.3, "Young's modulus E of pad must be finite"),
        (math.inf, 0.3, "Young's modulus E of pad must be finite"),
        ("soft", 0.3, "Young's modulus E of pad must be a real number"),
        (1e6, 0.5, "Poisson's ratio nu of pad must satisfy -1 < nu < 0.5"),
        (1e6, 0.7, "Poisson's ratio nu of pad must satisfy -1 < nu < 0.5"),
        (1e6, -1.0, "Poisson's ratio nu of pad must satisfy -1 < nu < 0.5"),
        (1e6, math.nan, "Poisson's ratio nu of pad must be finite"),
    ],
)
def test_bad_materials_refused(E, nu, fragment):
    with pytest.raises(ModelError, match=fragment.replace("(", r"\(")):
        Material(E, nu, "pad")


def test_presets_are_valid_and_named():
    assert set(MATERIALS) >= {"aluminium_6061", "steel", "pla", "abs", "natural_rubber",
                              "silicone"}
    assert MATERIALS["aluminium_6061"].E == pytest.approx(69e9, rel=0.01)
    assert MATERIALS["aluminium_6061"].nu == pytest.approx(0.33)
    assert 1e6 <= MATERIALS["natural_rubber"].E <= 5e6
    assert 0.48 <= MATERIALS["silicone"].nu < 0.5
    for m in MATERIALS.values():
        assert m.name and m.E > 0 and -1 < m.nu < 0.5
    with pytest.raises(TypeError):
        MATERIALS["x"] = STEEL  # type: ignore[index]


@pytest.mark.parametrize("m", list(MATERIALS.values()), ids=list(MATERIALS))
def test_effective_moduli_identical_materials(m):
    assert effective_modulus(m, m) == pytest.approx(m.E / (2 * (1 - m.nu**2)), rel=1e-14)
    assert effective_shear_modulus(m, m) == pytest.approx(m.G / (2 * (2 - m.nu)), rel=1e-14)


def test_effective_moduli_two_materials():
    a, b = Material(200e9, 0.3), Material(70e9, 0.35)
    Ga, Gb = 200e9 / 2.6, 70e9 / 2.7
    assert effective_modulus(a, b) == pytest.approx(1 / (0.91 / 200e9 + (1 - 0.35**2) / 70e9))
    assert effective_shear_modulus(a, b) == pytest.approx(1 / (1.7 / Ga + 1.65 / Gb))
    assert effective_modulus(a, b) == pytest.approx(effective_modulus(b, a))
    # a soft pad on a metal: the pad dominates
    Es = effective_modulus(NATURAL_RUBBER, ALUMINIUM_6061)
    assert Es == pytest.approx(NATURAL_RUBBER.E / (1 - NATURAL_RUBBER.nu**2), rel=1e-4)


def test_effective_radius():
    assert effective_radius(0.01) == 0.01
    assert effective_radius(0.01, math.inf) == 0.01
    assert effective_radius(math.inf, 0.02) == 0.02
    assert effective_radius(0.01, 0.01) == pytest.approx(0.005)
    assert effective_radius(0.01, 0.03) == pytest.approx(0.0075)
    with pytest.raises(ModelError, match="both surfaces are flat"):
        effective_radius(math.inf, math.inf)
    with pytest.raises(ModelError, match=r"tip radius R1 must be positive \(got -0.01\)"):
        effective_radius(-0.01)
    with pytest.raises(ModelError, match="surface radius R2 must be positive"):
        effective_radius(0.01, 0.0)
    with pytest.raises(ModelError, match="tip radius R1 must be finite"):
        effective_radius(math.nan)


# ---------------------------------------------------------------------------------------------
# Hertz–Walton forces and stiffness
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("law", [HW, SOFT], ids=["steel", "rubber"])
@pytest.mark.parametrize(("fn", "ratio"), [(1.0, 0.0), (1.0, 0.3), (5.0, -0.4), (0.2, 0.45)])
def test_hertz_walton_forces_and_stiffness_closed_form(law, fn, ratio):
    dn, dt = _state(law, fn, ratio)
    fn_ref, ft_ref, K_ref = _closed_form(law, dn, dt)
    fn_got, ft_got = law.forces(dn, dt)
    assert isinstance(fn_got, float) and isinstance(ft_got, float)
    assert fn_got == pytest.approx(fn_ref, rel=1e-13) and fn_got == pytest.approx(fn, rel=1e-12)
    assert ft_got == pytest.approx(ft_ref, rel=1e-13, abs=1e-300)
    assert ft_got == pytest.approx(ratio * fn, rel=1e-12, abs=1e-300)
    K = law.stiffness(dn, dt)
    assert K.shape == (2, 2)
    np.testing.assert_allclose(K, K_ref, rtol=1e-13, atol=0)
    assert K[0, 1] == 0.0


@pytest.mark.parametrize("sym", [ca.SX, ca.MX], ids=["SX", "MX"])
@pytest.mark.parametrize(("fn", "ratio"), [(1.0, 0.3), (3.0, -0.49), (0.5, 0.1)])
def test_hertz_walton_stiffness_matches_casadi_ad(sym, fn, ratio):
    for law in (HW, SOFT):
        dn, dt = _state(law, fn, ratio)
        np.testing.assert_allclose(law.stiffness(dn, dt), _ad_jacobian(law, dn, dt, sym),
                                   rtol=1e-12, atol=0)


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_stiffness_matches_finite_differences_and_ad(law):
    dn = law.approach_for_force(2.0)
    dt = law.tangential_for_ratio(dn, 0.6 * law.mu)
    K = law.stiffness(dn, dt)
    scale = np.abs(K).max()
    np.testing.assert_allclose(_fd_jacobian(law, dn, dt), K, rtol=1e-6, atol=1e-8 * scale)
    np.testing.assert_allclose(_ad_jacobian(law, dn, dt), K, rtol=1e-12, atol=1e-14 * scale)


@given(
    fn=st.floats(1e-3, 1e3),
    ratio=st.floats(-0.5, 0.5),
)
def test_hertz_walton_ad_property(fn, ratio):
    dn, dt = _state(HW, fn, ratio)
    K = HW.stiffness(dn, dt)
    np.testing.assert_allclose(_ad_jacobian(HW, dn, dt), K, rtol=1e-11,
                               atol=1e-13 * np.abs(K).max())


def test_linear_and_hertz_linear_symmetric_hertz_walton_not():
    for law in LAWS[:2]:
        assert law.symmetric
        for ratio in (0.0, 0.3, -0.6):
            dn = law.approach_for_force(1.5)
            K = law.stiffness(dn, law.tangential_for_ratio(dn, ratio))
            np.testing.assert_array_equal(K, K.T)
            assert K[0, 1] == 0.0 and K[1, 0] == 0.0
    lin = LAWS[0]
    np.testing.assert_array_equal(lin.stiffness(1e-4, 1e-5), np.diag([2e4, 1e4]))
    hl = LAWS[1]
    dn = 3e-4
    assert hl.stiffness(dn, 0.0)[0, 0] == pytest.approx(2 * hl.E_star * math.sqrt(hl.R * dn))
    assert not HW.symmetric


def test_hertz_walton_asymmetry_grows_with_tangential_preload():
    dn = HW.approach_for_force(10.0)
    assert HW.stiffness(dn, 0.0)[1, 0] == 0.0  # no preload: symmetric (diagonal)
    ratios = [0.1, 0.2, 0.3, 0.4, 0.5]
    off = []
    for r in ratios:
        dt = HW.tangential_for_ratio(dn, r)
        K = HW.stiffness(dn, dt)
        assert K[0, 1] == 0.0 and K[1, 0] > 0.0
        off.append(K[1, 0])
        # the diagonal does not depend on dt
        np.testing.assert_allclose(np.diag(K), np.diag(HW.stiffness(dn, 0.0)), rtol=1e-15)
    assert all(b > a for a, b in itertools.pairwise(off))
    # linear in the preload: d ft/d dn = (8/3) G* sqrt(R/dn) dt
    np.testing.assert_allclose(np.array(off) / ratios, off[0] / ratios[0], rtol=1e-12)
    dt = HW.tangential_for_ratio(dn, -0.3)
    assert HW.stiffness(dn, dt)[1, 0] < 0  # sign follows the preload


def test_hertz_walton_proportional_path_recovers_mindlin_increment():
    # along dt = c dn the Jacobian gives d ft = 8 G* a c d(dn), a = sqrt(R dn) (Mindlin 1949)
    dn = HW.approach_for_force(4.0)
    c = HW.tangential_for_ratio(dn, 0.4) / dn
    K = HW.stiffness(dn, c * dn)
    dft = K[1] @ np.array([1.0, c])
    assert dft == pytest.approx(8 * HW.G_star * math.sqrt(HW.R * dn) * c, rel=1e-13)
    # and the force ratio is 4 G* dt / (E* dn)
    fn, ft = HW.forces(dn, c * dn)
    assert ft / fn == pytest.approx(4 * HW.G_star * c / HW.E_star, rel=1e-13)


def test_forces_casadi_symbols_and_function():
    dn, dt = ca.SX.sym("dn"), ca.SX.sym("dt")
    fn, ft = HW.forces(dn, dt)
    assert isinstance(fn, ca.SX) and isinstance(ft, ca.SX)
    assert ca.jacobian(fn, dt).is_zero()
    F = HW.to_casadi()
    assert F.name_in() == ["dn", "dt"] and F.name_out() == ["fn", "ft"]
    dn0, dt0 = _state(HW, 2.0, 0.25)
    fnv, ftv = F(dn0, dt0)
    assert float(fnv) == pytest.approx(2.0, rel=1e-12)
    assert float(ftv) == pytest.approx(0.5, rel=1e-12)
    # mixed numeric/symbolic and MX also work
    fn_m, ft_m = HW.forces(ca.MX.sym("dn"), 1e-6)
    assert isinstance(fn_m, ca.MX) and isinstance(ft_m, ca.MX)
    fn_l, ft_l = LAWS[0].forces(dn, dt)
    assert ca.jacobian(ca.vertcat(fn_l, ft_l), ca.vertcat(dn, dt)).is_constant()


def test_forces_on_arrays_broadcast_and_refuse_with_index():
    dn = HW.approach_for_force(1.0) * np.array([1.0, 2.0, 4.0])
    fn, ft = HW.forces(dn, 0.0)
    assert isinstance(fn, np.ndarray) and fn.shape == (3,)
    np.testing.assert_allclose(fn, 2.0 ** (1.5 * np.arange(3)), rtol=1e-12)
    np.testing.assert_array_equal(ft, np.zeros(3))
    with pytest.raises(ModelError, match=r"no contact: normal approach dn = -1e-06 .*index \(1,\)"):
        HW.forces(np.array([1e-6, -1e-6]), 0.0)
    big = HW.tangential_for_ratio(dn[0], 0.5) * 1.5
    with pytest.raises(ModelError, match=r"slip: .*\(at index \(0,\)\)"):
        HW.forces(dn, big)


# ---------------------------------------------------------------------------------------------
# validity and refusals
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
@pytest.mark.parametrize("dn", [-1e-5, 0.0])
def test_no_contact_refused(law, dn):
    msg = f"no contact: normal approach dn = {dn:.6g} must be positive"
    for call in (law.check, law.stiffness, law.forces):
        with pytest.raises(ModelError, match=msg):
            call(dn, 0.0)
    with pytest.raises(ModelError, match="no contact"):
        law.stiffness(dn, 0.0, check=False)
    with pytest.raises(ModelError, match="no contact"):
        law.tangential_for_ratio(dn, 0.1)
    v = law.validity(dn, 0.0)
    assert not v.in_contact and not v.sticking and not v.valid and math.isnan(v.utilization)
    assert (v.fn, v.ft) == (0.0, 0.0)


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_slip_refused_with_forces_in_message(law):
    dn = law.approach_for_force(2.0)
    dt = law.tangential_for_ratio(dn, law.mu) * 1.2  # 20 % beyond the friction limit
    fn, ft = law.forces(dn, dt, check=False)
    assert abs(ft) == pytest.approx(1.2 * law.mu * fn, rel=1e-12)
    msg = (rf"slip: \|ft\| = {abs(ft):.6g} exceeds mu fn = {law.mu * fn:.6g} "
           rf"\(mu = {law.mu:g}")
    for call in (law.check, law.stiffness, law.forces):
        with pytest.raises(ModelError, match=msg):
            call(dn, dt)
        with pytest.raises(ModelError, match="slip"):
            call(dn, -dt)
    # without the check the state is evaluated (e.g. to plot through the friction limit)
    assert law.stiffness(dn, dt, check=False).shape == (2, 2)
    v = law.validity(dn, dt)
    assert v.in_contact and not v.sticking and not v.valid
    assert v.utilization == pytest.approx(1.2, rel=1e-12)


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_validity_utilization_and_friction_limit(law):
    dn = law.approach_for_force(1.0)
    for ratio in (0.0, 0.25 * law.mu, -0.5 * law.mu, law.mu, -law.mu):
        dt = law.tangential_for_ratio(dn, ratio)
        v = law.validity(dn, dt)
        assert isinstance(v, ContactValidity)
        assert v.valid and v.in_contact and v.sticking
        assert v.utilization == pytest.approx(abs(ratio) / law.mu, rel=1e-12, abs=1e-15)
        assert v.fn == pytest.approx(1.0, rel=1e-12) and v.mu == law.mu
        law.check(dn, dt)  # exactly at the limit is accepted
        d = v.to_dict()
        assert d["valid"] is True and json.loads(json.dumps(d))["dn"] == pytest.approx(dn)


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_tangential_for_ratio(law):
    dn = law.approach_for_force(3.0)
    dt = law.tangential_for_ratio(dn, 0.4)
    fn, ft = law.forces(dn, dt)
    assert ft == pytest.approx(0.4 * fn, rel=1e-13)
    with pytest.raises(ModelError, match=rf"force ratio \|ft/fn\| = {1.01 * law.mu:.6g} exceeds"
                                          rf" the friction coefficient mu = {law.mu:g}"):
        law.tangential_for_ratio(dn, -1.01 * law.mu)


def test_hertz_walton_tangential_for_ratio_closed_form():
    dn = 1e-5
    assert HW.tangential_for_ratio(dn, 0.3) == pytest.approx(
        0.3 * HW.E_star * dn / (4 * HW.G_star), rel=1e-13)


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
@pytest.mark.parametrize("fn", [1e-3, 0.7, 25.0])
def test_approach_for_force_round_trip(law, fn):
    dn = law.approach_for_force(fn)
    assert dn > 0
    assert law.forces(dn, 0.0)[0] == pytest.approx(fn, rel=1e-13)
    assert law.approach_for_force(law.forces(2 * dn, 0.0)[0]) == pytest.approx(2 * dn, rel=1e-13)


def test_approach_for_force_closed_forms_and_refusal():
    assert LAWS[0].approach_for_force(4.0) == pytest.approx(4.0 / 2e4)
    assert HW.approach_for_force(4.0) == pytest.approx(
        (3 * 4.0 / (4 * HW.E_star * math.sqrt(HW.R))) ** (2 / 3), rel=1e-14)
    for law in LAWS:
        for bad in (0.0, -1.0):
            with pytest.raises(ModelError, match="normal force fn must be positive"):
                law.approach_for_force(bad)
        with pytest.raises(ModelError, match="normal force fn must be finite"):
            law.approach_for_force(math.nan)


@pytest.mark.parametrize(
    ("factory", "fragment"),
    [
        (lambda: LinearContact(-1.0, 1.0, 0.5), "normal stiffness kn must be positive"),
        (lambda: LinearContact(1.0, 0.0, 0.5), "tangential stiffness kt must be positive"),
        (lambda: LinearContact(1.0, 1.0, -0.1), "friction coefficient mu must be finite and "
                                                "non-negative"),
        (lambda: LinearContact(1.0, 1.0, math.inf), "friction coefficient mu"),
        (lambda: HertzLinearContact(1e6, math.inf, 1e3, 0.5), "effective radius R must be finite"),
        (lambda: HertzLinearContact(0.0, 0.01, 1e3, 0.5), "contact modulus E\\* must be positive"),
        (lambda: HertzWaltonContact(1e6, -1.0, 0.01, 0.5),
         "tangential contact modulus G\\* must be positive"),
        (lambda: HertzWaltonContact(1e6, 1e5, math.nan, 0.5), "effective radius R must be finite"),
        (lambda: HertzWaltonContact.from_materials(STEEL, STEEL, math.inf, math.inf, mu=0.3),
         "both surfaces are flat"),
    ],
)
def test_bad_law_parameters_refused(factory, fragment):
    with pytest.raises(ModelError, match=fragment):
        factory()


def test_non_finite_states_refused():
    with pytest.raises(ModelError, match="normal approach dn must be finite"):
        HW.check(math.nan, 0.0)
    with pytest.raises(ModelError, match="tangential displacement dt contains NaN"):
        HW.forces(1e-5, np.array([0.0, math.inf]))
    with pytest.raises(ModelError, match="tangential displacement dt must be finite"):
        HW.stiffness(1e-5, math.inf)


def test_frictionless_contact():
    law = LinearContact(1e3, 1e3, 0.0)
    v = law.validity(1e-3, 0.0)
    assert v.valid and v.utilization == 0.0
    assert law.validity(1e-3, 1e-9).utilization == math.inf
    with pytest.raises(ModelError, match=r"slip: .*\(mu = 0;"):
        law.check(1e-3, 1e-9)


# ---------------------------------------------------------------------------------------------
# construction, serialization, default
# ---------------------------------------------------------------------------------------------
def test_from_materials_and_to_dict():
    hw = HertzWaltonContact.from_materials(STEEL, ALUMINIUM_6061, 0.005, 0.02, mu=0.4)
    assert hw.E_star == pytest.approx(effective_modulus(STEEL, ALUMINIUM_6061))
    assert hw.G_star == pytest.approx(effective_shear_modulus(STEEL, ALUMINIUM_6061))
    assert hw.R == pytest.approx(0.004)
    d = hw.to_dict()
    assert d["law"] == "hertz_walton" and set(d) == {"law", "E_star", "G_star", "R", "mu"}
    assert HertzWaltonContact(**{k: v for k, v in d.items() if k != "law"}) == hw
    hl = HertzLinearContact.from_materials(STEEL, ALUMINIUM_6061, 0.005, kt=1e5, mu=0.4)
    assert hl.E_star == hw.E_star and hl.R == pytest.approx(0.005)
    assert hl.to_dict() == {"law": "hertz_linear", "E_star": hw.E_star, "R": 0.005, "kt": 1e5,
                            "mu": 0.4}
    assert LinearContact(1.0, 2.0, 0.3).to_dict() == {"law": "linear", "kn": 1.0, "kt": 2.0,
                                                      "mu": 0.3}
    for law in LAWS:
        json.dumps(law.to_dict())
        with pytest.raises(dataclasses.FrozenInstanceError):
            law.mu = 2.0  # type: ignore[misc]


def test_default_contact_is_rubber_fingertip_on_aluminium():
    c = default_contact()
    assert isinstance(c, HertzWaltonContact)
    assert c.R == pytest.approx(0.010)
    assert 0.8 <= c.mu <= 1.0
    assert c.E_star == pytest.approx(effective_modulus(NATURAL_RUBBER, ALUMINIUM_6061))
    assert c.G_star == pytest.approx(effective_shear_modulus(NATURAL_RUBBER, ALUMINIUM_6061))
    assert c.E_star == pytest.approx(2.63e6, rel=1e-3)
    assert c.G_star == pytest.approx(0.4445e6, rel=1e-3)
    dn = c.approach_for_force(1.0)
    assert 1.5e-4 < dn < 2.5e-4  # about 0.2 mm for a 1 N grip, as documented
    assert default_contact(tip_radius=0.02, mu=0.8).R == pytest.approx(0.02)
