"""Study files end to end (``asymdesign study``): shipped examples, outputs, errors, scripts."""

from __future__ import annotations

import argparse
import csv
import json
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from asymdesign.errors import ModelError
from asymdesign.files import dumps_json
from asymdesign.study import (
    StudyResult,
    add_study_parser,
    load_study_file,
    run_study,
    run_study_command,
)
from helpers.cli import subprocess_env
from helpers.paths import EXAMPLES, load_example

STUDIES = ("study_two_dof.toml", "study_two_param.toml", "study_grasp.toml",
           "study_gyroscopic.toml")
PNG = b"\x89PNG\r\n\x1a\n"

SMALL = """\
name = "small"

[parameters]
s = { min = 0, max = 2, num = 11, unit = "N/m", value = 0.25 }

[system]
M  = [[1, 0], [0, 2]]
Kd = [["2/5", "1/10"], ["1/10", "3/10"]]
Kp = [[3, "s - 1/2"], ["-s - 1/2", 2]]

[[analysis]]
type = "sweep"
title = "margins"
exact = true

[[analysis]]
type = "certify"
at = { s = 0.25 }
"""


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="asymdesign")
    sub = p.add_subparsers(dest="command", required=True)
    add_study_parser(sub)
    return p


def cli(capsys: pytest.CaptureFixture[str], *argv: Any) -> tuple[int, str, str]:
    args = parser().parse_args(["study", *map(str, argv)])
    code = run_study_command(args)
    out, err = capsys.readouterr()
    return code, out, err


def env() -> dict[str, str]:
    e = subprocess_env()
    e.setdefault("MPLBACKEND", "Agg")
    e.setdefault("OPENBLAS_NUM_THREADS", "1")
    return e


def check_outputs(outdir: Path) -> dict[str, Any]:
    """Every output exists and parses; report links resolve; returns results.json."""
    results = json.loads((outdir / "results.json").read_text(encoding="utf-8"))
    assert results["outputs"][-2:] == ["results.json", "report.md"]
    for name in results["outputs"]:
        path = outdir / name
        assert path.is_file() and path.stat().st_size > 0, name
        if name.endswith(".csv"):
            with open(path, encoding="utf-8", newline="") as fh:
                rows = list(csv.reader(fh))
            assert rows and all(len(r) == len(rows[0]) for r in rows), name
        elif name.endswith(".png"):
            assert path.read_bytes()[:8] == PNG, name
        elif name.endswith(".svg"):
            head = path.read_bytes()[:400]
            assert head.startswith(b"<?xml") and b"<svg" in path.read_bytes(), name
    report = (outdir / "report.md").read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)]+)\)", report)
    assert links
    for link in links:
        assert not link.startswith(("/", "http")), link
        assert (outdir / link).is_file(), link
    embedded = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    pngs = [n for n in results["outputs"] if n.endswith(".png")]
    assert sorted(embedded) == sorted(pngs)
    for a in results["analyses"]:
        assert a["summary"], a["name"]
        # the section names the analysis and its type (once when the name is the type)
        assert (f"(`{a['name']}`)" if a["name"] == a["type"] else
                f"(`{a['name']}`, {a['type']})") in report
    return results


# ---------------------------------------------------------------------------------------------
# the shipped example studies
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def example_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[int, Path, str]]:
    out = {}
    for name in STUDIES:
        outdir = tmp_path_factory.mktemp(Path(name).stem)
        args = parser().parse_args(["study", str(EXAMPLES / name), "-o", str(outdir)])
        code = run_study_command(args)
        out[name] = (code, outdir, "")
    return out


@pytest.mark.parametrize("name", STUDIES)
def test_example_study_runs_and_outputs_parse(example_runs, name: str) -> None:
    code, outdir, _ = example_runs[name]
    assert code == 0
    results = check_outputs(outdir)
    assert results["name"] == load_study_file(EXAMPLES / name).name
    assert len(results["analyses"]) == len(load_study_file(EXAMPLES / name).analyses)


def test_two_dof_study_limits_and_derivation(example_runs) -> None:
    _, outdir, _ = example_runs["study_two_dof.toml"]
    results = json.loads((outdir / "results.json").read_text(encoding="utf-8"))
    by_name = {a["name"]: a for a in results["analyses"]}
    assert {a["type"] for a in results["analyses"]} == {"sweep", "derive", "certify", "loci"}
    limits = by_name["circulatory"]["result"]["limits"]
    assert limits["exact"]["found"] and limits["exact"]["direction"] == "loses stability"
    assert limits["exact"]["t"] == pytest.approx(26203**0.5 / 110, abs=1e-8)
    lo, hi = limits["exact"]["bracket"]
    assert lo < limits["exact"]["t"] < hi
    dw, sh = limits["criteria"]["damping_weighted"]["t"], limits["criteria"]["shapiro"]["t"]
    assert 0 < sh < dw < limits["exact"]["t"]  # the damping-weighted bound is never weaker
    assert dw == pytest.approx(0.3214457666, abs=1e-8)
    assert by_name["circulatory"]["result"]["certified_but_unstable"] == {
        "shapiro": 0, "damping_weighted": 0}
    tex = (outdir / "derivation.tex").read_text(encoding="utf-8")
    assert "\\begin{document}" in tex and "\\end{document}" in tex
    assert "derivation.tex" in results["outputs"]
    report = (outdir / "report.md").read_text(encoding="utf-8")
    assert "loses stability at s = 1.4715764 N/m" in report
    assert "xtol 1e-10" in report
    # issue 18: each thing said once, each bracket named for what it is
    assert "- 201 points, s in [0, 4] N/m; 0 invalid" in report
    assert "(201 points)" not in report
    assert "(bisection bracket [0.1800840454, 0.1800840455], xtol 1e-10)" in report
    assert "(Brent in the grid bracket [1.46, 1.48], xtol 1e-10)" in report
    assert "loci.png" in results["outputs"] and "loci_loci.png" not in results["outputs"]
    assert "(`loci`, loci)" not in report
    points = by_name["points"]["result"]["points"]
    assert [p["at"] for p in points] == [{"s": 0.25}, {"s": 1.0}]
    assert points[0]["comparison"]["criteria"]["damping_weighted"]["certified"] is True
    assert points[0]["comparison"]["criteria"]["shapiro"]["certified"] is False
    with open(outdir / "circulatory.csv", encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 201 and float(rows[-1]["s"]) == 4.0


def test_closed_form_sets_exact_only_when_exact(example_runs) -> None:
    """Issue 18: Theorem 1's endpoint was a 50-digit Float in a row marked exact=true."""
    _, outdir, _ = example_runs["study_two_dof.toml"]
    with open(outdir / "closed_forms_sets.csv", encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {(r["method"], r["set"]) for r in rows} == {
        (m, k) for m in ("shapiro", "damping_weighted") for k in ("admissible", "exact")}
    for row in rows:
        assert row["exact"] == "true", row
        assert not re.search(r"\d\.\d{12,}", row["sympy"]), row  # no long Float endpoint
    shapiro = next(r for r in rows if (r["method"], r["set"]) == ("shapiro", "admissible"))
    assert "CRootOf(" in shapiro["sympy"]
    assert float(shapiro["hi"]) == pytest.approx(0.18008404556875522, rel=1e-15)


def test_gyroscopic_study(example_runs) -> None:
    """A speed parameter in a gyroscopic Kd: delta in the closed forms, the tables and the
    report; the closed-form and exact speed ranges; the whirl crossing at the exact boundary."""
    _, outdir, _ = example_runs["study_gyroscopic.toml"]
    results = json.loads((outdir / "results.json").read_text(encoding="utf-8"))
    by_name = {a["name"]: a for a in results["analyses"]}
    dw = by_name["closed_forms"]["result"]["derivations"]["damping_weighted"]
    assert dw["delta"] == "Omega/2"
    assert dw["admissible"]["intervals"][0][1] == pytest.approx(2.304390176181388)
    assert dw["exact"]["set"]["intervals"][0][1] == pytest.approx(7.2218268834850)
    points = by_name["points"]["result"]["points"]
    assert [p["comparison"]["exact"]["stable"] for p in points] == [True, True, False]
    assert points[0]["comparison"]["criteria"]["damping_weighted"]["delta"] == 0.5
    header = (outdir / "points.csv").read_text(encoding="utf-8").splitlines()[0].split(",")
    assert header[header.index("gamma_d") + 1] == "delta"
    report = (outdir / "report.md").read_text(encoding="utf-8")
    assert "gyroscopic (delta = 0.5 1/s): alpha reduced to alpha_G" in report
    assert "| gamma_d | delta |" in report
    assert "K_d = D + G" in (outdir / "derivation.tex").read_text(encoding="utf-8")
    crossings = by_name["whirl"]["result"]["crossings"]
    assert len(crossings) == 1 and crossings[0][0] < 7.2218 < crossings[0][1]
    speed = by_name["speed"]["result"]  # the batched sweep over the gyroscopic speed
    assert all(v == 0 for v in speed["certified_but_unstable"].values())


def test_two_param_study_chart_and_design(example_runs) -> None:
    _, outdir, _ = example_runs["study_two_param.toml"]
    results = json.loads((outdir / "results.json").read_text(encoding="utf-8"))
    by_name = {a["name"]: a for a in results["analyses"]}
    chart = by_name["chart"]
    assert chart["result"]["shape"] == [81, 61]
    assert "chart.png" in chart["outputs"]  # an analysis named chart: no chart_chart.png
    assert chart["result"]["certified_but_unstable"] == {"shapiro": 0, "damping_weighted": 0}
    design = by_name["min_damping"]["result"]
    assert design["fixed"] == {"s": 1.6}
    assert design["design"]["status"] == "optimal"
    exact = design["design"]["exact"]["objective"]
    assert 0 < exact < design["design"]["objective"]  # exact needs less damping
    assert by_name["nominal_damping"]["result"]["fixed"] == {"d": 1.0}


def test_grasp_study(example_runs) -> None:
    _, outdir, _ = example_runs["study_grasp.toml"]
    results = json.loads((outdir / "results.json").read_text(encoding="utf-8"))
    wedge = results["analyses"][0]["result"]
    w = wedge["wedge"]
    assert 0 < w["phi_shapiro_rad"] < w["phi_damping_weighted_rad"] <= w["phi_friction_rad"]
    assert w["phi_shapiro_deg"] == pytest.approx(math.degrees(w["phi_shapiro_rad"]))
    pre = wedge["preload"]
    assert pre["kind"] == "force" and pre["phi_deg"] == 25
    assert pre["criteria"]["shapiro"]["t"] < pre["criteria"]["damping_weighted"]["t"]
    grasp = results["analyses"][1]["result"]
    assert grasp["grasp"]["comparison"]["exact"]["stable"] is True


# ---------------------------------------------------------------------------------------------
# the API: StudyResult, quiet, default outdir, other analyses
# ---------------------------------------------------------------------------------------------
def test_run_study_result_quiet_and_html(tmp_path: Path, capsys) -> None:
    study = tmp_path / "small.toml"
    study.write_text(SMALL, encoding="utf-8")
    res = run_study(study, tmp_path / "out", quiet=True)
    out, err = capsys.readouterr()
    assert out == "" and err == ""
    assert isinstance(res, StudyResult)
    assert [a.type for a in res.analyses] == ["sweep", "certify"]
    assert all(res.path(f).is_file() for f in res.outputs)
    d = res.to_dict()  # floats may be inf or nan (proofs have no admissible scale): as written
    assert json.loads(dumps_json(d))["analyses"][1]["type"] == "certify"
    page = res._repr_html_()
    assert page.startswith("<div>") and "<table" in page and "sweep" in page
    check_outputs(tmp_path / "out")
    res2 = run_study(load_study_file(study), tmp_path / "out2", progress=False)
    out, _ = capsys.readouterr()
    assert "[1/2] sweep:" in out  # name = type: said once and "wrote" in out
    assert res2.outputs == res.outputs


def test_default_outdir_is_stem_results_in_cwd(tmp_path: Path, monkeypatch, capsys) -> None:
    src = tmp_path / "in"
    src.mkdir()
    (src / "small.toml").write_text(SMALL, encoding="utf-8")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    code, out, err = cli(capsys, src / "small.toml", "--quiet")
    assert (code, out, err) == (0, "", "")
    assert (work / "small_results" / "report.md").is_file()


def test_more_analyses(tmp_path: Path) -> None:
    """2-parameter sweep without exact (hierarchy map), design with every parameter fixed,
    derive with fixed values, JSON study files."""
    text = """\
{"name": "more",
 "parameters": {"s": {"min": 0, "max": 1, "num": 6, "value": 0.25},
                "d": {"min": 0.5, "max": 2, "num": 5, "value": 1, "positive": true}},
 "system": {"M": [[1, 0], [0, 2]], "Kd": [["2*d/5", "d/10"], ["d/10", "3*d/10"]],
            "Kp": [[3, "s - 1/2"], ["-s - 1/2", 2]]},
 "analysis": [
   {"type": "sweep", "exact": false},
   {"type": "design", "problem": "max_asymmetry", "method": "damping_weighted",
    "fixed": {"s": 0.25}},
   {"type": "derive", "parameter": "s", "methods": ["damping_weighted"], "exact": false},
   {"type": "loci", "parameter": "d", "num": 4}
 ]}
"""
    path = tmp_path / "more.json"
    path.write_text(text, encoding="utf-8")
    res = run_study(path, tmp_path / "out", quiet=True)
    results = check_outputs(tmp_path / "out")
    assert "sweep_hierarchy.png" in results["outputs"]
    design = res.analyses[1].data["design"]
    assert design["status"] == "optimal"
    assert res.analyses[1].data["fixed"] == {"s": 0.25, "d": 1.0}
    assert design["x"][0] == pytest.approx(1.2857, rel=1e-3)  # admissible scale at s = 0.25
    assert res.analyses[2].data["fixed"] == {"d": "1"}
    assert res.analyses[3].data["values"] == pytest.approx([0.5, 1.0, 1.5, 2.0])


# ---------------------------------------------------------------------------------------------
# malformed studies
# ---------------------------------------------------------------------------------------------
def _line_of(text: str, needle: str, occurrence: int = 1) -> int:
    lines = [i + 1 for i, ln in enumerate(text.splitlines()) if needle in ln]
    return lines[occurrence - 1]


BAD = [
    # (label, old, new, key path, line needle (in the modified text), occurrence)
    ("unknown top key", 'name = "small"', 'name = "small"\ncolour = 1', "colour", "colour", 1),
    ("unknown parameter key", 'value = 0.25 }', 'value = 0.25, step = 2 }',
     "parameters.s.step", "s = {", 1),
    ("unknown analysis key", "at = { s = 0.25 }", "at = { s = 0.25 }\nbogus = true",
     "analysis[1].bogus", "bogus", 1),
    ("wrong type: num", "num = 11", 'num = "eleven"', "parameters.s.num", "s = {", 1),
    ("wrong type: exact", "exact = true", 'exact = "yes"', "analysis[0].exact", "exact", 1),
    ("wrong type: second block", "at = { s = 0.25 }", 'at = { s = 0.25 }\nrtol = "big"',
     "analysis[1].rtol", "rtol", 1),
    ("wrong type: key of both blocks", "at = { s = 0.25 }", "at = { s = 0.25 }\ntitle = 3",
     "analysis[1].title", "title", 2),
    ("unknown symbol", '"s - 1/2"]', '"q - 1/2"]', "system.Kp[0][1]", "Kp =", 1),
    ("unknown symbol in a value", "at = { s = 0.25 }", 'at = { s = "1/4 + k" }',
     "analysis[1].at.s", "at = {", 1),
    ("unknown parameter", "at = { s = 0.25 }", "at = { r = 0.25 }", "analysis[1].at.r",
     "at = {", 1),
    ("empty range: num", "num = 11", "num = 0", "parameters.s.num", "s = {", 1),
    ("empty range: min > max", "min = 0, max = 2", "min = 3, max = 2", "parameters.s.min",
     "s = {", 1),
    ("unknown analysis type", 'type = "certify"', 'type = "bode"', "analysis[1].type",
     'type = "bode"', 1),
    ("design key", 'type = "certify"\nat = { s = 0.25 }',
     'type = "design"\nproblem = "max_parameter"\nobjective = "s + z"', "analysis[1].objective",
     "objective", 1),
    ("derive key", 'type = "certify"\nat = { s = 0.25 }', 'type = "derive"\nmethods = ["x"]',
     "analysis[1].methods", "methods", 1),
    ("no eval", '"s - 1/2"]', "\"__import__('os').system('true')\"]", "system.Kp[0][1]",
     "Kp =", 1),
]


@pytest.mark.parametrize("label, old, new, key, needle, occurrence", BAD,
                         ids=[b[0] for b in BAD])
def test_malformed_study_exits_2_naming_key_and_line(tmp_path: Path, capsys, label: str,
                                                     old: str, new: str, key: str, needle: str,
                                                     occurrence: int) -> None:
    assert old in SMALL
    text = SMALL.replace(old, new, 1)
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    code, out, err = cli(capsys, path, "-o", tmp_path / "out")
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("asymdesign: error: ")
    assert str(path) in err
    assert key in err, err
    line = _line_of(text, needle, occurrence)
    assert f"line {line}" in err, err
    assert not (tmp_path / "out" / "results.json").exists()


def test_malformed_other(tmp_path: Path, capsys) -> None:
    code, _, err = cli(capsys, tmp_path / "missing.toml")
    assert code == 2 and "file not found" in err
    grasp = tmp_path / "g.toml"
    grasp.write_text('[[analysis]]\ntype = "grasp"\nfile = "nope.toml"\n', encoding="utf-8")
    code, _, err = cli(capsys, grasp)
    assert code == 2 and "analysis[0].file (line 3)" in err and "file not found" in err
    no_system = tmp_path / "n.toml"
    no_system.write_text('[[analysis]]\ntype = "certify"\n', encoding="utf-8")
    code, _, err = cli(capsys, no_system)
    assert code == 2 and "analysis[0] (line 1)" in err and "[system]" in err
    with pytest.raises(ModelError, match=r"parameters\.d\.min .*declared positive"):
        bad = tmp_path / "p.toml"
        bad.write_text(SMALL.replace("[system]", "d = { min = 0, max = 1, positive = true }\n"
                                     "\n[system]"), encoding="utf-8")
        load_study_file(bad)


def test_subprocess_main(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.replace("num = 11", "num = -1"), encoding="utf-8")
    code = ("import sys; from asymdesign.study import main; "
            f"sys.exit(main([{str(bad)!r}, '-o', {str(tmp_path / 'o')!r}]))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env(), timeout=120, check=False)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.startswith("asymdesign: error: ") and proc.stderr.count("\n") == 1
    assert "parameters.s.num (line 4)" in proc.stderr and "Traceback" not in proc.stderr


# ---------------------------------------------------------------------------------------------
# example scripts
# ---------------------------------------------------------------------------------------------
SCRIPTS = {
    "paper_two_dof.py": ("exact", "Theorem 1", "damping-weighted", "margin chart written"),
    "grasp_wedge.py": ("Theorem 1", "damping-weighted", "exact", "friction limit"),
    "friction_chain.py": ("n = 4000 DOF", "sparse path: yes", "certified",
                          "estimated spectral abscissa"),
}


@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_example_script_runs(tmp_path: Path, script: str) -> None:
    # the chain at 2000 nodes: the sparse path starts at n = 500, and the default 10 000 nodes
    # took 28 s of the suite (measured on the project's idle 2-core machine)
    argv = {"paper_two_dof.py": ["-o", "out"], "friction_chain.py": ["--nodes", "2000"]}.get(
        script, [])
    proc = subprocess.run([sys.executable, str(EXAMPLES / script), *argv], capture_output=True,
                          text=True, env=env(), timeout=180, check=False, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    for fragment in SCRIPTS[script]:
        assert fragment in proc.stdout, (fragment, proc.stdout)
    if script == "paper_two_dof.py":  # the chart in the named directory, nothing else
        assert (tmp_path / "out" / "paper_two_dof_margin.png").read_bytes()[:8] == PNG
        assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == [
            "out", "out/paper_two_dof_margin.png"]


def test_paper_two_dof_writes_where_it_is_told(tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """No temporary directory: CHART, else OUTDIR/paper_two_dof_margin.png, OUTDIR by default
    paper_two_dof_results in the current directory (created)."""
    script = load_example("paper_two_dof")
    monkeypatch.chdir(tmp_path)
    default = script.chart_path([])
    assert default == Path("paper_two_dof_results") / "paper_two_dof_margin.png"
    assert (tmp_path / "paper_two_dof_results").is_dir()
    assert script.chart_path(["-o", "a/b"]) == Path("a/b/paper_two_dof_margin.png")
    assert (tmp_path / "a" / "b").is_dir()
    assert script.chart_path(["c/chart.svg"]) == Path("c/chart.svg")
    assert (tmp_path / "c").is_dir()


def test_study_subcommand_of_the_main_cli(tmp_path):
    """`asymdesign study` is wired into the main command (exit 0, outputs; exit 2 on errors)."""
    from asymdesign.cli import main

    examples = Path(__file__).resolve().parents[1] / "examples"
    out = tmp_path / "out"
    assert main(["study", str(examples / "study_two_dof.toml"), "-o", str(out), "--quiet"]) == 0
    assert (out / "report.md").is_file() and (out / "results.json").is_file()
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nbogus = 1\n', encoding="utf-8")
    assert main(["study", str(bad), "-o", str(tmp_path / "o2")]) == 2
