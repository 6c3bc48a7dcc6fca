"""Proved ranges beside the criteria and the exact boundary: ``stability_boundary(proof=...)``,
``max_parameter`` / ``max_asymmetry`` with ``method="lyapunov"``, the proved band of the charts
and the proved fraction in study reports (docs/theory.md, "Proofs over parameter sets")."""

from __future__ import annotations

import json
import math

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
import sympy as sp

from asymdesign import System
from asymdesign.design import (
    AffineFamily,
    LinearConstraints,
    max_asymmetry,
    max_parameter,
)
from asymdesign.design.forms import design_method
from asymdesign.errors import ModelError
from asymdesign.exact import stability_boundary
from asymdesign.examples import TWO_DOF_KD, TWO_DOF_KS, TWO_DOF_M, two_dof
from asymdesign.plot import plot_boundary, plot_margin
from asymdesign.study import load_study_file, run_study
from asymdesign.symbolic import ParametricSystem

J = np.array([[0.0, 1.0], [-1.0, 0.0]])
#: The exact boundary of two_dof: sqrt(26203) / 110.
TWO_DOF_EXACT = math.sqrt(26203) / 110


def two_dof_family() -> AffineFamily:
    """``asymdesign.examples.two_dof`` as ``Kp(t) = Ks + t J``."""
    return AffineFamily(TWO_DOF_M, TWO_DOF_KD, TWO_DOF_KS, [J], names=["t"])


@pytest.fixture(scope="module")
def boundary():
    return stability_boundary(two_dof_family(), 0.0, 2.0, n_grid=21, xtol=1e-10)


def test_family_matches_the_example():
    fam = two_dof_family()
    for t in (0.0, 0.7, 1.9):
        assert np.array_equal(fam.at([t]).Kp, two_dof(t).Kp)


def test_boundary_of_affine_family_is_proved_below_the_exact_crossing(boundary):
    ex = boundary.exact
    assert ex.found and ex.direction == "loses stability"
    assert ex.t == pytest.approx(TWO_DOF_EXACT, abs=1e-8)
    assert boundary.proved is not None
    upto = boundary.proved_upto
    assert upto is not None and upto <= ex.t and upto < TWO_DOF_EXACT
    assert boundary.proved_fraction >= 0.99
    # the proof goes much farther than either criterion
    assert all(upto > lim.t for lim in boundary.criteria.values())
    d = boundary.to_dict()
    assert d["proved"]["proved_upto"] == upto
    assert d["proved_fraction"] == boundary.proved_fraction
    json.dumps(d)


def test_boundary_proof_options():
    fam = two_dof_family()
    assert stability_boundary(fam, 0.0, 2.0, n_grid=5, methods=(), proof=False).proved is None
    # a general callable: no vertex theorem; "auto" skips the proof, True refuses
    plain = stability_boundary(two_dof, 0.0, 2.0, n_grid=5, methods=())
    assert plain.proved is None and plain.proved_fraction is None
    assert "proved" in plain.to_dict() and plain.to_dict()["proved"] is None
    with pytest.raises(ModelError, match="proof=True needs a family affine"):
        stability_boundary(two_dof, 0.0, 2.0, n_grid=5, methods=(), proof=True)
    with pytest.raises(ModelError, match="proof must be"):
        stability_boundary(fam, 0.0, 2.0, n_grid=5, methods=(), proof="yes")
    two = AffineFamily(TWO_DOF_M, TWO_DOF_KD, TWO_DOF_KS, [J, np.eye(2)], names=["t", "k"])
    with pytest.raises(ModelError, match="2 parameters"):
        stability_boundary(two, 0.0, 1.0, n_grid=5, methods=(), proof=True)


def test_boundary_of_parametric_systems():
    t = sp.Symbol("t", real=True)
    lin = ParametricSystem(TWO_DOF_M.tolist(), TWO_DOF_KD.tolist(),
                           sp.Matrix(TWO_DOF_KS) + t * sp.Matrix(J), [t])
    b = stability_boundary(lin, 0.0, 2.0, n_grid=11, methods=())
    assert b.proved is not None and b.proved_fraction >= 0.99
    quad = ParametricSystem(TWO_DOF_M.tolist(), TWO_DOF_KD.tolist(),
                            sp.Matrix(TWO_DOF_KS) + t**2 * sp.Matrix(J), [t])
    assert stability_boundary(quad, 0.0, 1.5, n_grid=5, methods=()).proved is None
    with pytest.raises(ModelError, match=r"Kp\[0\]\[1\].*not affine"):
        stability_boundary(quad, 0.0, 1.5, n_grid=5, methods=(), proof=True)


def test_max_parameter_lyapunov_two_dof():
    res = max_parameter(two_dof_family(), [1.0], method="lyapunov")
    assert res.ok and res.method == "lyapunov" and res.solver == "certify_interval"
    x = float(res.certified_x[0])
    assert 0.99 * TWO_DOF_EXACT <= x <= TWO_DOF_EXACT
    assert res.certificate is not None and res.certificate.certified
    assert res.extra["proof"]["proved_upto"] == pytest.approx(x)
    assert res.extra["proved_fraction"] >= 0.99
    assert res.exact is not None and res.exact.x[0] == pytest.approx(TWO_DOF_EXACT, rel=1e-6)
    json.dumps(res.to_dict())


def test_max_parameter_lyapunov_direction_and_bounds():
    fam = two_dof_family()
    down = max_parameter(fam, [-1.0], method="lyapunov", exact=False)
    assert down.ok and -TWO_DOF_EXACT <= down.x[0] <= -0.99 * TWO_DOF_EXACT
    assert down.extra["proof_coordinate"] == "-x"
    capped = max_parameter(fam, [1.0], LinearConstraints.box([0.0], [1.0]), method="lyapunov",
                           exact=False)
    assert capped.ok and capped.x[0] == 1.0 and capped.extra["proof"]["complete"]
    with pytest.raises(ModelError, match="certify_box"):
        max_parameter(AffineFamily(TWO_DOF_M, TWO_DOF_KD, TWO_DOF_KS, [J, np.eye(2)]),
                      [1.0, 0.0], method="lyapunov")
    with pytest.raises(ModelError, match="x_ref"):
        max_parameter(fam, [1.0], LinearConstraints.box([0.0], [1.0]), method="lyapunov",
                      x_ref=[2.0])
    unstable = max_parameter(fam, [1.0], method="lyapunov", x_ref=[1.6], exact=False)
    assert unstable.status == "infeasible" and "not exactly stable" in unstable.message


def test_design_method_names():
    assert design_method("lyapunov", proofs=True) == "lyapunov"
    assert design_method("best") == "damping_weighted"
    with pytest.raises(ValueError, match="unknown method 'lyapunov'"):
        design_method("lyapunov")


def test_max_asymmetry_lyapunov_flutter():
    system = System(np.eye(2), 0.1 * np.eye(2), np.eye(2) + J)
    res = max_asymmetry(system, method="lyapunov")
    assert res.problem == "max_asymmetry" and res.ok
    assert 0.099 <= res.certified_x[0] <= 0.1
    assert res.extra["exact_crossing"] == pytest.approx(0.1, rel=1e-9)


def proved_artists(ax):
    return [a for a in ax.get_children() if a.get_gid() == "proved-range"]


def test_charts_mark_the_proved_range(boundary):
    ax = plot_boundary(boundary)
    (band,) = proved_artists(ax)
    assert band.get_label().startswith("Lyapunov proof")
    if hasattr(band, "get_width"):  # a Rectangle (matplotlib >= 3.9)
        x0, x1 = band.get_x(), band.get_x() + band.get_width()
    else:  # a Polygon
        xy = np.asarray(band.get_xy())
        x0, x1 = xy[:, 0].min(), xy[:, 0].max()
    assert x0 == 0.0 and x1 == pytest.approx(boundary.proved_upto)
    ax.figure.canvas.draw()
    values = np.linspace(0.0, 2.0, 9)
    ax = plot_margin(values, {"shapiro": values / 0.3}, proved=boundary.proved)
    assert len(proved_artists(ax)) == 1
    assert not proved_artists(plot_margin(values, {"shapiro": values / 0.3}))


STUDY = """\
name = "proved"

[parameters]
s = { min = 0, max = 2, num = 11, unit = "N/m" }

[system]
M  = [[1, 0], [0, 2]]
Kd = [["2/5", "1/10"], ["1/10", "3/10"]]
Kp = [[3, "s - 1/2"], ["-s - 1/2", 2]]

[[analysis]]
type = "sweep"
name = "sweep"
"""


def test_study_report_states_the_proved_fraction(tmp_path):
    path = tmp_path / "proved.toml"
    path.write_text(STUDY, encoding="utf-8")
    run_study(path, tmp_path / "out", quiet=True)
    report = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    (line,) = [ln for ln in report.splitlines() if "proved: s in [0, " in ln]
    assert "of the exact boundary" in line and "pieces" in line
    frac = float(line.split("N/m, ")[1].split(" of the exact")[0])
    assert 0.99 <= frac <= 1.0
    results = json.loads((tmp_path / "out" / "results.json").read_text(encoding="utf-8"))
    limits = results["analyses"][0]["result"]["limits"]
    assert limits["proved_fraction"] == pytest.approx(frac, abs=1e-6)
    rows = (tmp_path / "out" / "sweep_limits.csv").read_text(encoding="utf-8").splitlines()
    assert rows[-1].startswith("lyapunov_proof,")


def test_study_proof_option(tmp_path):
    off = tmp_path / "off.toml"
    off.write_text(STUDY + "proof = false\n", encoding="utf-8")
    run_study(off, tmp_path / "off", quiet=True)
    assert "proved: " not in (tmp_path / "off" / "report.md").read_text(encoding="utf-8")
    bad = tmp_path / "bad.toml"
    bad.write_text(STUDY.replace('"s - 1/2"', '"s**2 - 1/2"') + "proof = true\n",
                   encoding="utf-8")
    with pytest.raises(ModelError, match=r"proof.*not affine"):
        load_study_file(bad)
