"""Design study files and the ``asymdesign design`` command."""

from __future__ import annotations

import json
import math
import re

import pytest

import asymdesign as ad
from asymdesign.cli import main
from asymdesign.design.study import load_design_study, run_design_study
from helpers.paths import EXAMPLES

STUDY = """
name = "t"
[parameters]
s = {}
[system]
M = [[1, 0], [0, 1]]
Kd = [["1/2", 0], [0, 1]]
Kp = [[2, "s"], ["-s", 1]]
[design]
problem = "max_parameter"
method = "damping_weighted"
objective = "s"
bounds = { s = [0, 10] }
"""


def _write(tmp_path, text, name="study.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("method, limit", [("damping_weighted", math.sqrt(0.5)),
                                           ("shapiro", 0.5)])
def test_max_parameter_study_closed_form(tmp_path, method, limit):
    # M = I, Kd = diag(1/2, 1), Ks = diag(2, 1): alpha = 1, beta = 1/2, gamma = s,
    # gamma_d = s / sqrt(1/2): Theorem 1 s < 1/2, damping-weighted s < sqrt(1/2)
    p = _write(tmp_path, STUDY.replace('"damping_weighted"', f'"{method}"'))
    res = run_design_study(load_design_study(p))
    assert res.ok and res.x[0] == pytest.approx(limit, rel=1e-6)
    assert res.certificate.certified and res.certified_x[0] <= limit
    assert res.exact is not None and res.exact.objective >= res.objective
    assert ad.is_stable(ad.System([[1, 0], [0, 1]], [[0.5, 0], [0, 1]],
                                  [[2, res.exact.x[0]], [-res.exact.x[0], 1]]))


def test_constraints_bind(tmp_path):
    p = _write(tmp_path, STUDY.replace('bounds = { s = [0, 10] }',
                                       'bounds = { s = [0, 10] }\nconstraints = ["2*s <= 1/2"]'))
    res = run_design_study(load_design_study(p))
    assert res.ok and res.x[0] == pytest.approx(0.25, rel=1e-6)


def test_one_file_serves_derive_design_and_sweep(tmp_path, capsys):
    """A file with [derive], [design] and [sweep] tables is read by all three commands."""
    text = (STUDY + '[derive]\nmethods = ["shapiro"]\ndomain = [0, 4]\n'
            + "[sweep]\ns = { min = 0, max = 1, num = 3 }\n")
    p = _write(tmp_path, text)
    assert main(["design", str(p)]) == 0
    assert main(["derive", str(p)]) == 0
    assert main(["sweep", str(p)]) in (0, 1)
    out = capsys.readouterr().out
    assert "max_parameter" in out and "alpha" in out and "s" in out


def test_example_studies_run_through_cli(capsys):
    for name in ("design_two_dof.toml", "design_min_damping.toml", "design_angle.toml"):
        assert main(["design", str(EXAMPLES / name), "--json"]) == 0, name
        data = json.loads(capsys.readouterr().out)
        assert data["status"] == "optimal"
        assert data["certificate"]["certified"] is True
        assert data["exact"] is not None


def test_min_damping_example_closed_form():
    # Ks = I, Ka = 0.3 J, Kd = diag(y1, y2): gamma_d = 0.3/sqrt(y1 y2) < 1; min y1 + 2 y2
    res = run_design_study(load_design_study(EXAMPLES / "design_min_damping.toml"))
    y1, y2 = res.x
    assert y1 * y2 == pytest.approx(0.09, rel=1e-5)
    assert res.objective == pytest.approx(2 * math.sqrt(2 * 0.09), rel=1e-5)
    assert res.names == ("y1", "y2")


def test_max_asymmetry_study(tmp_path, capsys):
    text = """
[system]
M = [[1, 0], [0, 2]]
Kd = [[0.4, 0.1], [0.1, 0.3]]
Kp = [[3.0, -0.25], [-0.75, 2.0]]
[design]
problem = "max_asymmetry"
"""
    p = _write(tmp_path, text)
    assert main(["design", str(p)]) == 0
    out = capsys.readouterr().out
    sys_ = ad.System([[1, 0], [0, 2]], [[0.4, 0.1], [0.1, 0.3]], [[3.0, -0.25], [-0.75, 2.0]])
    t_star = ad.certify(sys_, "damping_weighted").admissible_scale
    assert f"{t_star:.6g}"[:6] in out
    assert "criterion / exact" in out


def test_infeasible_study_exit_1(tmp_path, capsys):
    # bounds s in [2, 3] lie outside the certified set |s| < sqrt(1/2)
    p = _write(tmp_path, STUDY.replace("s = [0, 10]", "s = [2, 3]"))
    assert main(["design", str(p), "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "infeasible" and data["x"] is None


@pytest.mark.parametrize(
    ("replace", "by", "message"),
    [
        ('problem = "max_parameter"', 'problem = "max_everything"', "design.problem .*must be one"),
        ('method = "damping_weighted"', 'method = "theorem9"', "design.method"),
        ('objective = "s"', 'objective = "s**2"', "must be linear"),
        ('objective = "s"', "objective = \"__import__('os').system('true')\"", "not allowed"),
        ('objective = "s"', 'objective = "s.real"', "attribute access not allowed"),
        ('objective = "s"', "", "design.objective: is required"),
        ("s = [0, 10]", "s = [10, 0]", "is empty"),
        ("s = [0, 10]", "q = [0, 1]", "unknown parameter"),
        ('bounds = { s = [0, 10] }', 'bounds = { s = [0, 10] }\nconstraints = ["s < 1"]',
         "one inequality"),
        ('bounds = { s = [0, 10] }', 'bounds = { s = [0, 10] }\nbogus = 3',
         "design.bogus .*unknown key"),
        ('Kd = [["1/2", 0], [0, 1]]', 'Kd = [["1/2", "s"], ["s", 1]]', "M or Kd depend"),
        ('[design]', '[nodesign]', "unknown key"),
    ],
)
def test_bad_design_studies_exit_2(tmp_path, capsys, replace, by, message):
    assert replace in STUDY
    p = _write(tmp_path, STUDY.replace(replace, by, 1))
    assert main(["design", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("asymdesign: error: ")
    assert re.search(message, err), err


def test_objective_constant_is_reported_and_constant_objective_refused(tmp_path):
    p = _write(tmp_path, STUDY.replace('objective = "s"', 'objective = "s + 5"'))
    res = run_design_study(load_design_study(p))
    assert res.objective == pytest.approx(5 + math.sqrt(0.5), rel=1e-6)
    p2 = _write(tmp_path, STUDY.replace('objective = "s"', 'objective = "1"'), "c.toml")
    with pytest.raises(ad.ModelError, match="does not depend on the parameters"):
        run_design_study(load_design_study(p2))


def test_max_asymmetry_with_indefinite_ks_says_why(tmp_path, capsys):
    text = """
[system]
M = [[1, 0], [0, 1]]
Kd = [[1, 0], [0, 1]]
Kp = [[1, 0.2], [-0.2, -1]]
[design]
problem = "max_asymmetry"
"""
    assert main(["design", str(_write(tmp_path, text))]) == 1
    assert "Ks is not positive definite" in capsys.readouterr().out
