"""The whitelist expression parser and derivation study files (CLI ``derive``)."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest
import sympy as sp

import asymdesign as ad
from asymdesign.cli import main
from asymdesign.io import parse_expression
from asymdesign.symbolic.study import load_derive_study, run_derive_study
from helpers.paths import EXAMPLES

S = {"s": sp.Symbol("s", real=True), "phi": sp.Symbol("phi", real=True)}


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("s - 1/2", S["s"] - sp.Rational(1, 2)),
        ("0.3*s**2", sp.Rational(3, 10) * S["s"] ** 2),
        ("1e-3", sp.Rational(1, 1000)),
        ("-(s + 1)**2 / 3", -((S["s"] + 1) ** 2) / 3),
        ("2*cos(phi)**2 + sqrt(2)*pi", 2 * sp.cos(S["phi"]) ** 2 + sp.sqrt(2) * sp.pi),
        ("atan2(s, 1) + abs(s) + exp(E)", sp.atan2(S["s"], 1) + sp.Abs(S["s"]) + sp.exp(sp.E)),
        ("2**-3", sp.Rational(1, 8)),
    ],
)
def test_parser_accepts_whitelisted(text, expected):
    assert sp.simplify(parse_expression(text, S) - expected) == 0


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("__import__('os').system('true')", "'__' are not allowed"),
        ("s.__class__", "'__' are not allowed"),
        ("open('x')", "function 'open' is not allowed"),
        ("eval('1')", "function 'eval' is not allowed"),
        ("(lambda: 1)()", "only calls of named elementary functions"),
        ("lambda x: x", "lambda not allowed"),
        ("s.real", "attribute access not allowed"),
        ("(1).real", "attribute access not allowed"),
        ("s[0]", "subscripts not allowed"),
        ("x + 1", "unknown symbol 'x'"),
        ("sin(s, 2)", "takes 1 argument"),
        ("sin(x=s)", "positional arguments only"),
        ("sin(*[s])", "positional arguments only"),
        ("'abc'", "is not a number"),
        ("True", "is not a number"),
        ("1/0", "division by zero"),
        ("s < 1", "comparisons not allowed"),
        ("s and 1", "and/or not allowed"),
        ("s if s else 1", "conditional expressions not allowed"),
        ("2**1000", "too large"),
        ("((9**64)**64)**64", "out of range"),
        ("(-8)**(1/2)", "not a real number"),
        ("s +", "invalid expression"),
        ("", "invalid expression"),
        ("-" * 3000 + "s", "longer than"),
        ("s % 2", "operator Mod is not allowed"),
        ("[s]", "List not allowed"),
    ],
)
def test_parser_refuses(text, message):
    with pytest.raises(ad.ModelError, match=message) as info:
        parse_expression(text, S, where="system.Kp[0][1]")
    assert str(info.value).startswith("system.Kp[0][1]: ")


def test_parser_never_evaluates(tmp_path, monkeypatch):
    """A payload that would create a file if evaluated leaves no trace."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ad.ModelError):
        parse_expression("open('pwned', 'w')", S)
    with pytest.raises(ad.ModelError):
        parse_expression("__import__('pathlib').Path('pwned').touch()", S)
    assert not (tmp_path / "pwned").exists()


def test_example_studies_run():
    for name in ("derive_two_dof.toml", "derive_follower.toml"):
        study = load_derive_study(EXAMPLES / name)
        out = run_derive_study(study)
        assert set(out) == {"damping_weighted", "shapiro"}
        for d in out.values():
            assert d.admissible is not None and d.exact is not None
            assert 0 < d.measure_ratio < 1


def test_follower_study_closed_forms():
    out = run_derive_study(load_derive_study(EXAMPLES / "derive_follower.toml"))
    # M = I, Kd = diag(c, c/2), c = 3/10: Theorem 1 s < beta sqrt(alpha) = c/2;
    # damping-weighted s < sqrt(det Kd) = c/sqrt(2)
    assert out["shapiro"].admissible.set == sp.Interval.Ropen(0, sp.Rational(3, 20))
    assert out["damping_weighted"].admissible.set == sp.Interval.Ropen(0, 3 * sp.sqrt(2) / 20)


STUDY = """
name = "t"
[parameters]
s = {}
[system]
M = [[1, 0], [0, 1]]
Kd = [[1, 0], [0, 1]]
Kp = [[2, "s"], ["-s", 1]]
[derive]
domain = [0, 3]
"""


def _write(tmp_path, text, name="study.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_cli_derive_json_and_latex(tmp_path, capsys):
    p = _write(tmp_path, STUDY)
    tex = tmp_path / "out.tex"
    assert main(["derive", str(p), "--json", "--latex", str(tex)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["derivations"]) == {"shapiro", "damping_weighted"}
    dw = data["derivations"]["damping_weighted"]
    assert dw["admissible"]["intervals"][0][1] == pytest.approx(1.0)  # gamma_d = s < 1
    text = tex.read_text()
    assert text.startswith(r"\documentclass") and r"\end{document}" in text


@pytest.mark.parametrize(
    ("replace", "by", "message"),
    [
        ('"s"]', "\"__import__('os').system('true')\"]", "not allowed"),
        ('"s"]', '"s.__class__"]', "not allowed"),
        ('"s"]', "\"open('x')\"]", "function 'open' is not allowed"),
        ('"s"]', '"q"]', "unknown symbol 'q'"),
        ("[derive]", "[derive]\nbogus = 1", "derive.bogus .*unknown key"),
        ("name = \"t\"", "name = \"t\"\nextra = 3", "extra .*unknown key"),
        ("s = {}", "s = { positive = 1 }", "must be true or false"),
        ("s = {}", "s = []", "must be a table of assumptions"),
        ("domain = [0, 3]", "domain = [3, 0]", "is empty"),
        ("domain = [0, 3]", "domain = [0]", "must be \\[lo, hi\\]"),
        ("Kd = [[1, 0], [0, 1]]", "Kd = [[1, 0], [0]]", "row 2 has 1 entries"),
        ("Kd = [[1, 0], [0, 1]]", "Kd = [[1, 3], [-1, 1]]",
         "Kd has a symmetric part D that is not positive definite"),
        ("Kd = [[1, 0], [0, 1]]", "", "missing Kd"),
        ("M = [[1, 0], [0, 1]]", "M = [[1, 0], [0, true]]", "got bool"),
    ],
)
def test_cli_derive_bad_studies(tmp_path, capsys, replace, by, message):
    assert replace in STUDY
    p = _write(tmp_path, STUDY.replace(replace, by, 1))
    assert main(["derive", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("asymdesign: error: ")
    assert re.search(message, err), err


def test_cli_derive_names_the_line(tmp_path, capsys):
    p = _write(tmp_path, STUDY.replace("[derive]", "[derive]\nbogus = 1", 1))
    assert main(["derive", str(p)]) == 2
    err = capsys.readouterr().err
    line = STUDY.replace("[derive]", "[derive]\nbogus = 1", 1).splitlines().index("bogus = 1") + 1
    assert f"line {line}" in err


def test_cli_derive_subprocess_refuses_injection(tmp_path):
    marker = tmp_path / "pwned"
    payload = f"\"__import__('pathlib').Path(r'{marker}').touch()\"]"
    p = _write(tmp_path, STUDY.replace('"s"]', payload, 1))
    proc = subprocess.run([sys.executable, "-m", "asymdesign", "derive", str(p)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and not marker.exists()
