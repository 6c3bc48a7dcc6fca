"""``asymdesign grasp``: the wedge study (table, JSON, plot) and grasp description files."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from asymdesign.grasp.study import load_grasp_study, run_grasp_study
from helpers.cli import run, strict_json
from helpers.paths import ROOT

EXAMPLE = ROOT / "examples" / "grasp_three_finger.toml"
EXAMPLE_TEXT = EXAMPLE.read_text(encoding="utf-8")


def one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("asymdesign: error: "), err
    assert "Traceback" not in err
    return lines[0]


# ---------------------------------------------------------------------------------------------
# the wedge study
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def wedge_study():
    from asymdesign.grasp.wedge import wedge_study as study

    return study(n_grid=21)


def test_wedge_table(capsys):
    code, out, err = run(capsys, "grasp", "wedge", "--n", 25)
    assert code == 0, err
    assert err == ""
    for text in ("natural rubber", "aluminium 6061", "tip radius", "friction mu", "0.9",
                 "squeeze force  5 N", "cn = 1.5", "mass", "inertia"):
        assert text in out, text
    header = next(ln for ln in out.splitlines() if ln.startswith("phi [deg]"))
    for col in ("alpha", "beta", "gamma", "gamma_d", "ratio shapiro", "ratio damping_weighted",
                "abscissa"):
        assert col in header
    body = out.split(header)[1].split("\n\n")[0].strip().splitlines()
    rows = [ln for ln in body if ln[:1].isdigit()]
    assert 2 <= len(rows) <= 13  # subsampled to fit
    assert float(rows[0].split()[0]) == 0.0
    assert "Theorem 1 (shapiro)     phi <= 28.1" in out
    assert "damping-weighted bound  phi <= 31.9" in out
    assert "stable up to the friction limit" in out
    assert "atan(mu) = 41.987" in out


def test_wedge_json_and_mu(capsys):
    code, out, err = run(capsys, "grasp", "wedge", "--n", 5, "--mu", 1.2, "--phi-max", 30,
                         "--json")
    assert code == 0, err
    data = strict_json(out)
    assert len(data["phi_rad"]) == 5
    assert math.isclose(math.degrees(data["phi_rad"][-1]), 30.0)
    assert math.isclose(data["phi_friction_rad"], math.atan(1.2))
    assert math.isclose(data["phi_friction_deg"], math.degrees(math.atan(1.2)))
    assert data["params"]["mu"] == 1.2
    for key in ("alpha", "beta", "gamma", "gamma_d", "abscissa", "certified", "phi_shapiro_rad",
                "phi_damping_weighted_rad", "phi_exact_rad", "stable_to_friction_limit"):
        assert key in data
    # --phi-max 30 ends the examined range: every limit lies in it
    assert math.isclose(data["phi_max_deg"], 30.0)
    assert data["phi_shapiro_deg"] <= data["phi_damping_weighted_deg"] <= 30.0
    assert data["phi_limit_deg"] > 30.0
    assert data["stable_to_phi_max"] and not data["stable_to_friction_limit"]


def test_wedge_json_keys_name_their_unit(capsys):
    """Issue 18: JSON ``phi_max`` was the friction limit in radians beside --phi-max in degrees."""
    code, out, err = run(capsys, "grasp", "wedge", "--n", 3, "--phi-max", 20, "--json")
    assert code == 0, err
    data = strict_json(out)
    angles = [k for k in data if k.startswith(("phi", "exact_bracket"))]
    assert angles and all(k.endswith(("_rad", "_deg")) for k in angles), angles
    for key in ("phi_shapiro", "phi_damping_weighted", "phi_max", "phi_limit", "phi_friction"):
        if data[f"{key}_rad"] is not None:
            assert math.isclose(math.degrees(data[f"{key}_rad"]), data[f"{key}_deg"])


def test_wedge_phi_max_limits_the_reported_limits(capsys):
    """Issue 18: --phi-max 30 trimmed the table but still reported the 31.98 deg limit."""
    code, out, err = run(capsys, "grasp", "wedge", "--n", 7, "--phi-max", 30)
    assert code == 0, err
    limits = out.split("limits on the head angle phi")[1]
    assert "31.98" not in limits
    assert "examined on [0, 30.0000 deg]" in limits
    line = next(ln for ln in limits.splitlines() if "damping-weighted bound" in ln)
    assert "phi <= 30.0000 deg" in line and "beyond phi-max" in line
    line = next(ln for ln in limits.splitlines() if ln.strip().startswith("exact"))
    assert "stable up to phi-max 30.0000 deg" in line and "friction limit" not in line
    assert "Theorem 1 (shapiro)     phi <= 28.1" in limits  # inside the range: unchanged
    assert "41.9872 deg (beyond phi-max)" in limits


@pytest.mark.parametrize("argv", [
    ("--mu", "-0.5"), ("--mu", "nan"), ("--mu", "0"), ("--n", "1"), ("--phi-max", "-3"),
    ("--phi-max", "60"),
])
def test_wedge_bad_options(capsys, argv):
    code, _, err = run(capsys, "grasp", "wedge", *argv)
    assert code == 2
    line = one_line_error(err)
    assert argv[0] in line


def test_wedge_option_not_a_number(capsys):
    code, _, err = run(capsys, "grasp", "wedge", "--mu", "abc")
    assert code == 2
    assert "--mu" in err


def test_wedge_plot_file(capsys, tmp_path):
    out_png = tmp_path / "wedge.png"
    code, out, err = run(capsys, "grasp", "wedge", "--n", 9, "--plot", out_png)
    assert code == 0, err
    assert out_png.exists() and out_png.stat().st_size > 1000
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(out_png) in out


def test_wedge_plot_unwritable(capsys, tmp_path):
    code, _, err = run(capsys, "grasp", "wedge", "--n", 3, "--plot",
                       tmp_path / "missing" / "w.png")
    assert code == 2
    assert "w.png" in one_line_error(err)


def _vertical_lines(ax) -> list[float]:
    xs = []
    for line in ax.get_lines():
        x = np.asarray(line.get_xdata(), dtype=float)
        y = np.asarray(line.get_ydata(), dtype=float)
        if x.size == 2 and x[0] == x[1] and y[0] != y[1]:
            xs.append(float(x[0]))
    return xs


def test_plot_wedge_artists(wedge_study):
    from matplotlib.figure import Figure

    from asymdesign.plot import plot_wedge, wedge_margins

    fig = plot_wedge(wedge_study)
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    assert "phi" in ax.get_xlabel() and "[deg]" in ax.get_xlabel()
    assert "margin" in ax.get_ylabel()
    legend = ax.get_legend()
    assert legend is not None
    labels = [t.get_text() for t in legend.get_texts()]
    assert any("Theorem 1" in t for t in labels)
    assert any("damping-weighted" in t for t in labels)
    assert any("friction" in t for t in labels)
    vx = _vertical_lines(ax)
    assert len(vx) >= 3
    expected = [math.degrees(wedge_study.phi_shapiro),
                math.degrees(wedge_study.phi_damping_weighted),
                math.degrees(wedge_study.phi_friction)]
    for e in expected:
        assert any(math.isclose(v, e, rel_tol=1e-12) for v in vx)
    # the margins cross zero at the certified limits
    m = wedge_margins(wedge_study)
    deg = np.degrees(wedge_study.phi)
    for key, lim in (("shapiro", wedge_study.phi_shapiro),
                     ("damping_weighted", wedge_study.phi_damping_weighted)):
        assert np.all(m[key][deg < math.degrees(lim) - 1.0] > 0)
        assert np.all(m[key][deg > math.degrees(lim) + 1.0] < 0)


def test_plot_wedge_into_axes_and_exact_line(wedge_study, tmp_path):
    from dataclasses import replace

    from matplotlib.figure import Figure

    from asymdesign.plot import plot_wedge

    fig = Figure()
    ax = fig.add_subplot()
    lost = replace(wedge_study, phi_exact=0.7, exact_bracket=(0.69, 0.71),
                   stable_to_friction_limit=False, stable_to_phi_max=False)
    out = plot_wedge(lost, tmp_path / "w.svg", ax=ax)
    assert out is fig
    assert len(_vertical_lines(ax)) == 4
    assert (tmp_path / "w.svg").stat().st_size > 0


def test_plot_wedge_clipped_at_phi_max():
    from asymdesign.grasp.wedge import wedge_study as study
    from asymdesign.plot import plot_wedge_margins

    st = study(phi_max=math.radians(20), n_grid=5)
    ax = plot_wedge_margins(st)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("friction" in t and "beyond phi-max" in t for t in labels), labels
    assert sum("clipped at phi-max" in t for t in labels) == 2, labels
    assert any("stable up to phi-max 20.00 deg" in t for t in labels), labels
    assert all(v <= 20.0 + 1e-9 for v in _vertical_lines(ax))


# ---------------------------------------------------------------------------------------------
# grasp description files
# ---------------------------------------------------------------------------------------------
def test_example_grasp_report(capsys):
    code, out, err = run(capsys, "grasp", EXAMPLE)
    assert code == 0, err
    for text in ("M [kg", "Kd [N s/m", "Kp [N/m", "equilibrium q*", "residual",
                 "force closure: yes", "|ft|/(mu fn)", "asymmetry", "shapiro",
                 "damping_weighted", "exact: spectral abscissa"):
        assert text in out, text
    for name in ("top", "left", "right"):
        assert any(ln.startswith(name) for ln in out.splitlines())


def test_example_grasp_json(capsys):
    code, out, err = run(capsys, "grasp", EXAMPLE, "--json")
    assert code == 0, err
    data = strict_json(out)
    g = data["grasp"]
    assert np.asarray(g["Kp"]).shape == (3, 3)
    assert g["force_closure"]["closed"] is True
    assert g["residual"] < 1e-9
    assert set(data["utilization"]) == {"top", "left", "right"}
    assert 0 < data["max_utilization"] < 1
    assert set(data["comparison"]["criteria"]) == {"shapiro", "damping_weighted"}
    assert data["comparison"]["exact"]["stable"] is True


def test_example_matches_library():
    study = load_grasp_study(EXAMPLE)
    a = run_grasp_study(study)
    g = a.grasp
    assert study.name == "three_finger_disk"
    assert len(study.contacts) == 3
    np.testing.assert_allclose(g.M, np.diag([0.0763, 0.0763, 3.43e-5]))
    # gravity sags the disk onto the lower fingers, whose friction carries the weight
    assert g.q[1] < 0
    fy = sum(c.fn * c.normal[1] + c.ft * c.normal[0] for c in g.contacts)  # t = J n
    # fn n + ft t is the contact force to first order in the displacement (the wrench is the
    # virtual-work one; on arcs t turns with the object): the weight to 1e-3, the net wrench to 0
    assert fy == pytest.approx(0.749, rel=1e-3)
    assert g.residual < 1e-9
    fts = {c.name: c.ft for c in g.contacts}
    assert abs(fts["top"]) < 1e-9 and abs(fts["left"]) > 0.05
    assert g.asymmetry > 0
    assert a.comparison.stable
    assert a.comparison.best.certified


def test_wedge_options_refused_with_file(capsys):
    code, _, err = run(capsys, "grasp", EXAMPLE, "--plot", "x.png")
    assert code == 2
    assert "--plot" in one_line_error(err)


def _variant(old: str, new: str) -> str:
    assert old in EXAMPLE_TEXT, old
    return EXAMPLE_TEXT.replace(old, new, 1)


BAD = {
    "unknown_top": (_variant("[object]", "gravity = 9.81\n\n[object]"), "gravity"),
    "unknown_contact": (_variant('name = "top"', 'name = "top"\nsqueeze = 3.0'),
                        "contacts[0].squeeze"),
    "unknown_face_key": (_variant('kind = "arc"', 'kind = "arc"\nthickness = 0.01'),
                         "object.faces[0].thickness"),
    "bad_material": (_variant('tip = "natural_rubber"', 'tip = "rubbr"'), "defaults.tip"),
    "bad_material_contact": (_variant('angle_deg = 210.0',
                                      'angle_deg = 210.0\nsurface = "unobtainium"'),
                             "contacts[1].surface"),
    "off_face": (_variant('angle_deg = 330.0', 's = 0.5'), "contacts[2].s"),
    "negative_approach": (_variant('angle_deg = 90.0', 'angle_deg = 90.0\napproach = -1e-4'),
                          "contacts[0].approach"),
    "approach_and_force": (_variant('angle_deg = 90.0',
                                    'angle_deg = 90.0\napproach = 1e-4\nforce = 2.0'),
                           "contacts[0].approach"),
    "missing_tip_radius": (_variant("tip_radius = 0.01", "# no tip radius"),
                           "contacts[0].tip_radius"),
    "missing_mass": (_variant("mass = 0.0763", "# no mass"), "object.mass"),
    "unknown_face": (_variant('face = "rim"\nangle_deg = 210.0',
                              'face = "edge"\nangle_deg = 210.0'), "contacts[1].face"),
    "bad_law": (_variant('law = "hertz_walton"', 'law = "hertz"'), "defaults.law"),
    "wrong_type": (_variant("mu = 0.9", 'mu = "high"'), "defaults.mu"),
    "ratio_outside_cone": (_variant('name = "left"', 'name = "left"\nratio = 1.5'),
                           "contacts[1].ratio"),
    "law_key_mismatch": (_variant('name = "right"', 'name = "right"\nkn = 1e4'),
                         "contacts[2].kn"),
    "no_contacts": ("\n".join(ln for ln in EXAMPLE_TEXT.split("[[contacts]]")[0].splitlines()),
                    "contacts"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_grasp_files(capsys, tmp_path, case):
    text, key = BAD[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(text, encoding="utf-8")
    code, out, err = run(capsys, "grasp", path)
    assert code == 2, (case, out, err)
    assert out == ""
    line = one_line_error(err)
    assert key in line, line
    assert str(path) in line
    if case != "no_contacts":
        assert "(line " in line, line


def test_contact_preload_overrides_defaults(tmp_path):
    path = tmp_path / "approach.toml"
    path.write_text(_variant('angle_deg = 90.0', 'angle_deg = 90.0\napproach = 4e-4'),
                    encoding="utf-8")
    study = load_grasp_study(path)
    assert (study.contacts[0].approach, study.contacts[0].force) == (4e-4, None)
    assert (study.contacts[1].approach, study.contacts[1].force) == (None, 3.0)


def test_bad_grasp_line_number(capsys, tmp_path):
    text, _ = BAD["off_face"]
    path = tmp_path / "off.toml"
    path.write_text(text, encoding="utf-8")
    _, _, err = run(capsys, "grasp", path)
    lineno = next(i + 1 for i, ln in enumerate(text.splitlines()) if ln.startswith("s = 0.5"))
    assert f"(line {lineno})" in err


def test_builder_error_is_one_line(capsys, tmp_path):
    # a load far beyond what friction can hold: no sticking equilibrium
    path = tmp_path / "heavy.toml"
    path.write_text(_variant("load = [0.0, -0.749, 0.0]", "load = [0.0, -40.0, 0.0]"),
                    encoding="utf-8")
    code, _, err = run(capsys, "grasp", path)
    assert code == 2
    assert str(path) in one_line_error(err)


def test_missing_file_and_bad_suffix(capsys, tmp_path):
    code, _, err = run(capsys, "grasp", tmp_path / "nope.toml")
    assert code == 2
    one_line_error(err)
    other = tmp_path / "grasp.yaml"
    other.write_text("x: 1\n", encoding="utf-8")
    code, _, err = run(capsys, "grasp", other)
    assert code == 2
    one_line_error(err)


def test_linear_and_segment_faces(capsys, tmp_path):
    text = """
name = "square"
[object]
mass = 0.1
inertia = 2e-5
[[object.faces]]
name = "bottom"
kind = "segment"
start = [-0.02, -0.02]
end = [0.02, -0.02]
[[object.faces]]
name = "right"
kind = "segment"
start = [0.02, -0.02]
end = [0.02, 0.02]
[[object.faces]]
name = "top"
kind = "segment"
start = [0.02, 0.02]
end = [-0.02, 0.02]
[[object.faces]]
name = "left"
kind = "segment"
start = [-0.02, 0.02]
end = [-0.02, -0.02]
[defaults]
tip_radius = 0.005
law = "linear"
kn = 2e4
kt = 1e4
mu = 0.5
cn = 2.0
ct = 2.0
[[contacts]]
face = "bottom"
s = 0.02
approach = 1e-4
[[contacts]]
face = "top"
s = 0.02
approach = 1e-4
[[contacts]]
face = 1
s = 0.01
force = 1.0
law = "hertz_linear"
E_star = 2.6e6
[[contacts]]
face = "left"
s = 0.03
force = 1.0
law = "hertz_walton"
tip = "silicone"
surface = "pla"
"""
    path = tmp_path / "square.toml"
    path.write_text(text, encoding="utf-8")
    study = load_grasp_study(path)
    kinds = [type(c.law).__name__ for c in study.contacts]
    assert kinds == ["LinearContact", "LinearContact", "HertzLinearContact",
                     "HertzWaltonContact"]
    code, out, err = run(capsys, "grasp", path, "--json")
    assert code == 0, err
    assert strict_json(out)["grasp"]["force_closure"]["closed"] is True


def test_subprocess_bad_file_no_traceback(tmp_path):
    text, _ = BAD["bad_material"]
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.run([sys.executable, "-m", "asymdesign", "grasp", str(path)],
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert "Traceback" not in proc.stderr
    assert "defaults.tip" in one_line_error(proc.stderr)
