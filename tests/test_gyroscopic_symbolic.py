"""Symbolic closed forms of gyroscopic systems ``M p'' + (D + G) p' + (Ks + N) p = 0`` with a
speed parameter (docs/theory.md, "Closed forms"), checked against the float certificates and the
spectral abscissa; the gyroscopic example study end to end; the CLI on a gyroscopic file."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import asymdesign as ad
from asymdesign.cli import main
from asymdesign.criteria import damping_weighted, register, unregister
from asymdesign.report import text_lines
from asymdesign.symbolic import ParametricSystem, derive, exact_region
from helpers.cli import assert_one_line_error, run, strict_json
from helpers.paths import EXAMPLES

R = sp.Rational
W, k = sp.symbols("Omega k", real=True)
J = sp.Matrix([[0, 1], [-1, 0]])
EXAMPLE = EXAMPLES / "study_gyroscopic.toml"


def _rational(rng: np.random.Generator, lo: float, hi: float) -> sp.Rational:
    return R(int(rng.integers(round(lo * 20), round(hi * 20) + 1)), 20)


def _family(seed: int) -> ParametricSystem:
    """A random 2-DOF family in ``(Omega, k)``: ``M``, ``D`` constant SPD (non-diagonal),
    ``G = Omega g J``, ``Ks = Ks0 + k I``, ``N = (nu0 + Omega nu1) J``."""
    rng = np.random.default_rng(seed)
    m12, d12 = _rational(rng, -0.3, 0.3), _rational(rng, -0.1, 0.1)
    M = sp.Matrix([[_rational(rng, 1, 2), m12], [m12, _rational(rng, 1, 2)]])
    D = sp.Matrix([[_rational(rng, 0.3, 1), d12], [d12, _rational(rng, 0.3, 1)]])
    ks12 = _rational(rng, -0.5, 0.5)
    Ks = sp.Matrix([[_rational(rng, 1, 4), ks12], [ks12, _rational(rng, 1, 4)]]) + k * sp.eye(2)
    g, nu0, nu1 = _rational(rng, 0.5, 2), _rational(rng, 0.1, 0.8), _rational(rng, -0.6, 0.6)
    return ParametricSystem(M, D + W * g * J, Ks + (nu0 + W * nu1) * J, [W, k],
                            name=f"random{seed}")


def _rotor() -> ParametricSystem:
    """The system of examples/study_gyroscopic.toml."""
    Om = sp.Symbol("Omega", real=True, nonnegative=True)
    return ParametricSystem(sp.eye(2), sp.Matrix([[R(1, 10), Om / 2], [-Om / 2, R(3, 20)]]),
                            sp.Matrix([[4, 2 * Om / 25], [-2 * Om / 25, 5]]), [Om], name="rotor")


def _holds(exprs, params, point) -> bool:
    """Every expression ``> 0`` at the point (float evaluation: used away from boundaries)."""
    f = sp.lambdify(params, list(exprs), modules="numpy")
    with np.errstate(all="ignore"):
        return bool(all(np.real_if_close(v) > 0 for v in f(*point)))


# --------------------------------------------------------------------------- parametric system
def test_kd_splits_into_d_and_g_and_evaluates_gyroscopic():
    psys = _family(0)
    assert psys.gyroscopic
    assert (psys.D - psys.D.T).is_zero_matrix and (psys.G + psys.G.T).is_zero_matrix
    assert (psys.D + psys.G - psys.Kd).applyfunc(sp.simplify).is_zero_matrix
    assert psys.G[0, 0] == 0 and psys.G[0, 1].free_symbols == {W}
    sysn = psys.at({"Omega": 1.5, "k": 0.0})
    assert sysn.gyroscopic
    np.testing.assert_allclose(sysn.Kd, np.array(psys.Kd.subs({W: 1.5, k: 0}), dtype=float))
    Kd = psys.lambdify().Kd(np.array([0.0, 2.0]), 0.0)
    assert Kd.shape == (2, 2, 2) and np.allclose(Kd[0], Kd[0].T) and not np.allclose(Kd[1],
                                                                                      Kd[1].T)
    assert not psys.at({"Omega": 0.0, "k": 0.0}).gyroscopic  # G = 0 at rest
    sym = ParametricSystem(sp.eye(2), sp.eye(2), sp.eye(2), [])
    assert not sym.gyroscopic and sym.G.is_zero_matrix and sym.D == sym.Kd


def test_indefinite_symmetric_damping_is_a_model_error():
    with pytest.raises(ad.ModelError, match="Kd has a symmetric part D that is not positive "
                                            "definite"):
        ParametricSystem(sp.eye(2), [[1, 2 + W], [2 - W, 1]], sp.eye(2), [W])
    with pytest.raises(ad.ModelError, match="M is not symmetric"):
        ParametricSystem([[1, W], [-W, 1]], sp.eye(2), sp.eye(2), [W])
    psys = ParametricSystem(sp.eye(2), [[1, W], [-W, k]], sp.eye(2), [W, k])  # D(k) PSD iff k>=0
    with pytest.raises(ad.ModelError, match="symmetric part D of Kd is not positive semidef"):
        psys.at({"Omega": 1.0, "k": -1.0})


def test_n2_characteristic_polynomial_is_p0_plus_square():
    """det(lambda^2 M + lambda (D + g J) + Ks + nu J) = p0(lambda) + (g lambda + nu)^2."""
    lam, g, nu = sp.symbols("lambda g nu")
    m = sp.symbols("m0:3")
    d = sp.symbols("d0:3")
    s = sp.symbols("s0:3")
    sym = [sp.Matrix([[a[0], a[1]], [a[1], a[2]]]) for a in (m, d, s)]
    Mm, Dm, Sm = sym
    full = (lam**2 * Mm + lam * (Dm + g * J) + Sm + nu * J).det()
    p0 = (lam**2 * Mm + lam * Dm + Sm).det()
    assert sp.expand(full - p0 - (g * lam + nu) ** 2) == 0


# --------------------------------------------------------------------------- closed forms
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_delta_closed_form_is_g_over_sqrt_det_m(seed):
    psys = _family(seed)
    d = derive(psys, "damping_weighted", exact=False)
    g = psys.G[0, 1]
    assert sp.simplify(d.delta - sp.Abs(g) / sp.sqrt(psys.M.det())) == 0
    rng = np.random.default_rng(seed)
    for Om in rng.uniform(-3, 3, 5):
        inv = ad.invariants(psys.at({"Omega": Om, "k": 0.0}))
        assert float(d.delta.subs(W, Om)) == pytest.approx(inv.delta, rel=1e-12)


@pytest.mark.parametrize("method", ["damping_weighted", "shapiro"])
@pytest.mark.parametrize("seed", [4, 5, 6])
def test_closed_forms_agree_with_certify_and_abscissa(method, seed):
    """At random (Omega, k): the closed-form figures are the float figures; the closed-form
    condition holds exactly where the float certificate certifies (damping-weighted; away from
    the boundary) or implies it (Theorem 1, whose closed form takes r = gamma/beta >= gamma_d);
    wherever it holds, the system is stable."""
    psys = _family(seed)
    d = derive(psys, method, exact=False)
    assert d.delta is not None and d.conditions
    assert any("gyroscopic condition" in note for note in d.notes)
    rng = np.random.default_rng(100 + seed)
    held = 0
    for Om, kk in zip(rng.uniform(-5, 5, 40), rng.uniform(-1, 2, 40), strict=True):
        sysn = psys.at({"Omega": Om, "k": kk})
        c = ad.certify(sysn, method)
        point = {W: Om, k: kk}
        for name in ("alpha", "beta", "gamma", "gamma_d", "delta"):
            exact = float(sp.N(getattr(d, name).subs(point), 30))
            assert exact == pytest.approx(getattr(c, name), rel=1e-9, abs=1e-12), name
        holds = _holds([*d.conditions, *d.validity], (W, k), (Om, kk))
        a, b, gm, gd, dl = (getattr(c, x) for x in ("alpha", "beta", "gamma", "gamma_d",
                                                    "delta"))
        # the closed-form margin: alpha - gamma_d (gamma_d + delta), resp. with gamma / beta
        r = gd if method == "damping_weighted" else gm / b
        margin = a - r * (r + dl)
        if abs(margin) < 1e-6 * (abs(a) + 1):
            continue
        assert holds == (margin > 0)
        if holds:
            held += 1
            assert ad.spectral_abscissa(sysn) < 0
            assert c.certified
        if method == "damping_weighted":
            assert holds == c.certified
    assert 3 <= held <= 37  # the test sees both sides


def test_theorem1_closed_form_is_the_positive_root_bound():
    """Theorem 1's gyroscopic condition is beta > gamma (delta + sqrt(delta^2 + 4 alpha)) /
    (2 alpha), checked on the rotor over Omega."""
    d = derive(_rotor(), "shapiro", domain=(0, 12))
    Om = d.parameter
    bound = d.gamma * (d.delta + sp.sqrt(d.delta**2 + 4 * d.alpha)) / (2 * d.alpha)
    for t in np.linspace(0.05, 11.95, 60):
        lhs = float(d.beta - bound.subs(Om, t))
        if abs(lhs) > 1e-9:
            assert (lhs > 0) == d.admissible.contains(t)
    # the exact endpoint: beta = bound at Omega = 5 sqrt(26) / 13
    assert sp.simplify(d.admissible.set.sup - 5 * sp.sqrt(26) / 13) == 0


def test_rotor_sets_against_certify_and_abscissa():
    psys = _rotor()
    dw = derive(psys, "damping_weighted", domain=(0, 12))
    th = derive(psys, "shapiro", domain=(0, 12))
    crit = float(dw.exact.set.set.sup)
    assert crit == pytest.approx(7.2218268834850, rel=1e-12)
    assert sp.Poly(dw.exact.conditions[-1], dw.parameter).degree() == 4
    assert float(dw.admissible.set.sup) == pytest.approx(2.304390176181388, rel=1e-12)
    assert float(th.admissible.set.sup) == pytest.approx(1.9611613513818402, rel=1e-12)
    for d in (dw, th):
        assert d.admissible.set.is_subset(d.exact.set.set)
        f = d.lambdify()
        grid = np.linspace(0, 12, 97)
        out = f(grid)
        assert np.all(out["delta"] == pytest.approx(grid / 2, rel=1e-12))
        for t, cert in zip(grid, out["certified"], strict=True):
            sysn = psys.at({"Omega": float(t)})
            assert cert == ad.certify(sysn, d.method).certified
            stable = ad.spectral_abscissa(sysn) < 0
            if abs(t - crit) > 1e-6:
                assert stable == d.exact.set.contains(t)
            if cert:
                assert stable
            if abs(t - float(d.admissible.set.sup)) > 1e-6 and d.method == "damping_weighted":
                assert cert == d.admissible.contains(t)


def test_exact_conditions_use_the_full_kd():
    """The Liénard–Chipart conditions of a 2-parameter family decide stability like the
    spectral abscissa (they include G: with D alone every point here would be stable)."""
    psys = _family(7)
    region = exact_region(psys)
    rng = np.random.default_rng(7)
    unstable = 0
    for Om, kk in zip(rng.uniform(-6, 6, 40), rng.uniform(-1, 2, 40), strict=True):
        sa = ad.spectral_abscissa(psys.at({"Omega": Om, "k": kk}))
        if abs(sa) < 1e-7:
            continue
        assert _holds(region.conditions, (W, k), (Om, kk)) == (sa < 0)
        unstable += sa >= 0
    assert unstable >= 3


def test_n3_gyroscopic_closed_forms():
    """n = 3: delta^2 = v^T M v / det M (v the axial vector of G); the damping-weighted
    condition (Sylvester minors of S - sqrt(P) M) matches the float certificate."""
    M = sp.Matrix([[2, R(1, 5), 0], [R(1, 5), 1, R(1, 10)], [0, R(1, 10), R(3, 2)]])
    D = sp.Matrix([[R(1, 2), 0, R(1, 10)], [0, R(2, 5), 0], [R(1, 10), 0, R(3, 5)]])
    v = sp.Matrix([1, R(-1, 2), R(1, 3)])  # G = Omega [v]_x
    G = W * sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    Ks = sp.diag(3, 2, 4) + k * sp.eye(3)
    N = R(3, 10) * sp.Matrix([[0, 1, 0], [-1, 0, R(1, 2)], [0, R(-1, 2), 0]])
    psys = ParametricSystem(M, D + G, Ks + N, [W, k])
    d = derive(psys, "damping_weighted", exact=False)
    assert sp.simplify(d.delta**2 - W**2 * (v.T * M * v)[0, 0] / M.det()) == 0
    rng = np.random.default_rng(3)
    agree = held = 0
    for Om, kk in zip(rng.uniform(-2, 2, 25), rng.uniform(-1, 1, 25), strict=True):
        c = ad.certify(psys.at({"Omega": Om, "k": kk}), "damping_weighted")
        assert float(d.delta.subs(W, Om)) == pytest.approx(c.delta, rel=1e-9)
        margin = c.alpha - c.gamma_d * (c.gamma_d + c.delta)
        if abs(margin) < 1e-6:
            continue
        holds = _holds([*d.conditions, *d.validity], (W, k), (Om, kk))
        assert holds == c.certified == (margin > 0)
        agree += 1
        held += holds
    assert agree > 20 and 0 < held < agree


def test_criterion_without_gyroscopic_closed_form_is_refused():
    plain = dataclasses.replace(damping_weighted.CRITERION, name="plain_closed_form",
                                closed_form_gyroscopic=False)
    register(plain)
    try:
        with pytest.raises(ValueError, match="no closed form for a gyroscopic damping"):
            derive(_rotor(), "plain_closed_form")
        d = derive(ParametricSystem(sp.eye(2), sp.eye(2), [[2, W], [-W, 2]], [W]),
                   "plain_closed_form", exact=False)  # without G it is used
        assert d.delta is None and d.conditions
    finally:
        unregister("plain_closed_form")


def test_derivation_printers_show_delta_and_the_parts():
    d = derive(_rotor(), "damping_weighted", domain=(0, 12))
    text = "\n".join(text_lines(d))
    assert "delta   = Omega/2" in text and "gyroscopic condition" in text
    tex = d.to_latex()
    assert r"\delta &= \frac{\Omega}{2}" in tex and "K_d = D + G" in tex
    assert d.to_dict()["delta"] == "Omega/2"
    assert r"\delta" in d._repr_latex_()


# --------------------------------------------------------------------------- study files
def test_gyroscopic_example_study_with_sweep(tmp_path):
    """The example's sweep over the speed (certify_batch takes a gyroscopic Kd;
    tests/test_study.py runs the example too)."""
    assert '[[analysis]]\ntype = "sweep"\nname = "speed"' in EXAMPLE.read_text(encoding="utf-8")
    out = tmp_path / "out"
    assert main(["study", str(EXAMPLE), "-o", str(out), "--quiet"]) == 0
    results = strict_json((out / "results.json").read_text(encoding="utf-8"))
    sweep = next(a for a in results["analyses"] if a["name"] == "speed")["result"]
    assert all(v == 0 for v in sweep["certified_but_unstable"].values())


def test_derive_cli_of_a_gyroscopic_study(tmp_path, capsys):
    text = EXAMPLE.read_text(encoding="utf-8")
    body = text[:text.index("\n# Margins")]
    body = body.replace('Omega = { min = 0, max = 12, num = 241, unit = "rad/s", value = 1, '
                        'nonnegative = true }', "Omega = { nonnegative = true }")
    path = tmp_path / "derive.toml"
    path.write_text(body + '\n[derive]\nmethods = ["damping_weighted"]\ndomain = [0, 12]\n',
                    encoding="utf-8")
    code, out, err = run(capsys, "derive", path, "--json")
    assert code == 0, err
    d = json.loads(out)["derivations"]["damping_weighted"]
    assert d["delta"] == "Omega/2" and d["exact"]["set"]["intervals"][0][1] == pytest.approx(
        7.2218268834850)
    bad = path.read_text(encoding="utf-8").replace('Kd = [["1/10", "Omega/2"], ["-Omega/2", '
                                                   '"3/20"]]',
                                                   'Kd = [["1/10", "1 + Omega/2"], '
                                                   '["1 - Omega/2", "3/20"]]')
    assert bad != path.read_text(encoding="utf-8")
    path.write_text(bad, encoding="utf-8")
    code, out, err = run(capsys, "derive", path)
    assert code == 2
    assert_one_line_error(err, "system.Kd", "symmetric part D that is not positive definite")


# --------------------------------------------------------------------------- CLI certify
GYRO_FILE = """name = "rotor"
M = [[1.0, 0.0], [0.0, 1.0]]
Kd = [[0.1, {g}], [-{g}, 0.15]]
Kp = [[4.0, {nu}], [-{nu}, 5.0]]
"""


@pytest.mark.parametrize(("g", "nu", "code"), [(0.5, 0.08, 0), (5.0, 0.8, 1)])
def test_cli_certify_gyroscopic_file(tmp_path, capsys, g, nu, code):
    path = tmp_path / "rotor.toml"
    path.write_text(GYRO_FILE.format(g=g, nu=nu), encoding="utf-8")
    rc, out, err = run(capsys, "certify", path)
    assert rc == code, err
    header = out.splitlines()[2].split()
    assert header[header.index("gamma_d") + 1] == "delta"
    assert re.search(rf"note: gyroscopic \(delta = {g:g} 1/s\): alpha reduced to alpha_G", out)
    rc, out, _ = run(capsys, "certify", path, "--json")
    data = strict_json(out)
    assert rc == code and data["certified"] is (code == 0)
    assert all(c["delta"] == pytest.approx(g) for c in data["criteria"].values())


def test_cli_certify_json_system_file_and_indefinite_d(tmp_path, capsys):
    path = tmp_path / "rotor.json"
    path.write_text(json.dumps({"M": [[1, 0], [0, 1]], "Kd": [[0.1, 0.5], [-0.5, 0.15]],
                                "Kp": [[4, 0.08], [-0.08, 5]]}), encoding="utf-8")
    assert run(capsys, "certify", path)[0] == 0
    path.write_text(json.dumps({"M": [[1, 0], [0, 1]], "Kd": [[0.1, 1.5], [0.5, 0.15]],
                                "Kp": [[4, 0.08], [-0.08, 5]]}), encoding="utf-8")
    rc, _, err = run(capsys, "certify", path)
    assert rc == 2
    assert_one_line_error(err, "symmetric part D of Kd is not positive semidefinite")


def test_example_file_header_matches_its_system():
    from asymdesign.files import Located, parse_header, read_table
    from asymdesign.symbolic.study import parametric_system

    data, text = read_table(Path(EXAMPLE))
    loc = Located(text)
    data = {k: v for k, v in data.items() if k != "analysis"}
    params = {"Omega": {"nonnegative": True}}
    psys = parametric_system(parse_header(loc, data, (), parameters=params), loc)
    ref = _rotor()
    for key in ("M", "Kd", "Kp"):
        assert (getattr(psys, key) - getattr(ref, key)).is_zero_matrix
