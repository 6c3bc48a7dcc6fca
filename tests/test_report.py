"""The printers (asymdesign.report), the analysis registry (asymdesign.studies), the hooks."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import sympy as sp

import asymdesign
from asymdesign import display
from asymdesign.cli import main
from asymdesign.report import fmt, method_label, set_text, text_lines
from asymdesign.report.format import columns, degrees, md_table, percent, point_text

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


@pytest.mark.parametrize(("x", "digits", "text"), [
    (None, 6, "-"), (math.nan, 6, "nan"), (math.inf, 6, "inf"), (-math.inf, 6, "-inf"),
    (1.0 / 3.0, 6, "0.333333"), (1.0 / 3.0, 8, "0.33333333"), (3, 6, "3"), (1e-12, 6, "1e-12"),
])
def test_fmt(x: float | None, digits: int, text: str) -> None:
    assert fmt(x, digits) == text


def test_percent_degrees_point() -> None:
    assert percent(0.1234) == "12.3 %"
    assert percent(None) == "-" and percent(math.inf) == "-"
    assert degrees(math.pi / 4) == "45.0000 deg"
    assert degrees(None) == "-"
    assert point_text(["a", "b"], [1.5, 2.0]) == "a = 1.5, b = 2"
    assert point_text(["a"], None) == "-"


def test_method_label_is_one_map() -> None:
    assert method_label("shapiro") == "Theorem 1 (shapiro)"
    assert method_label("damping_weighted") == "damping-weighted"
    assert method_label("exact") == "exact"
    assert method_label("unknown") == "unknown"


def test_set_text_brackets() -> None:
    s = sp.Symbol("s")
    half_open = sp.Interval.Ropen(0, sp.Rational(1, 3))
    assert set_text(half_open, 6) == "[0, 0.333333)"
    both = sp.Union(sp.Interval.open(-1, 0), sp.Interval(2, 3))
    assert set_text(both) == "(-1, 0) U [2, 3]"
    assert set_text(sp.FiniteSet(1, 2)) == "{1, 2}"
    assert set_text(sp.S.EmptySet) == "empty"
    assert set_text(sp.Interval(0, sp.oo)) == "[0, inf)"
    from asymdesign.symbolic.sets import solve_inequalities

    pset = solve_inequalities([1 - s], s, sp.Interval(0, 2))
    assert set_text(pset, 6) == set_text(pset.set, 6)


def test_format_beside_and_bracket() -> None:
    """Issue 18: "ratio 1 < 1" and brackets printed with both ends alike."""
    from asymdesign.files import format_beside, format_bracket

    assert format_beside(0.999999999997, 1.0) == "1 - 3e-12"
    assert format_beside(1.000000000004, 1.0) == "1 + 4e-12"
    assert format_beside(0.9999999, 1.0) == "0.9999999"
    assert format_beside(0.5, 1.0) == "0.5" and format_beside(1.0, 1.0) == "1"
    assert format_beside(-1.00002e-9, -1e-9) == "-1.00002e-09"
    assert format_bracket(0.1800840454, 0.1800840455) == "[0.1800840454, 0.1800840455]"
    assert format_bracket(2.0342620968, 2.0342620972) == "[2.0342620968, 2.0342620972]"
    assert format_bracket(1.46, 1.48) == "[1.46, 1.48]"


def test_criterion_reasons_read_true_near_one() -> None:
    """A certified ratio just below 1 is not printed as "ratio 1 < 1"; an inconclusive reason
    does not repeat the verdict."""
    import re

    from asymdesign import certify
    from asymdesign.examples import two_dof

    t = 0.32144576665014035  # the damping-weighted limit of two_dof
    for s in (t * (1 - 1e-7), t * (1 - 2e-10), t, t * (1 + 2e-10)):
        c = certify(two_dof(s), "damping_weighted")
        m = re.search(r"ratio (\S+(?: [-+] \S+)?) (<|>|is within)", c.reason)
        assert m, c.reason
        shown = m.group(1)
        value = (1 - float(shown[4:]) if shown.startswith("1 - ") else
                 1 + float(shown[4:]) if shown.startswith("1 + ") else float(shown))
        if m.group(2) == "<":
            assert c.certified and value < 1, c.reason
        if m.group(2) == ">":
            assert value > 1, c.reason
        assert not c.reason.endswith(": inconclusive"), c.reason
    assert any(certify(two_dof(s), "damping_weighted").inconclusive
               for s in (t, t * (1 + 2e-10), t * (1 - 2e-10)))


def test_tables() -> None:
    assert columns([["a", "bb"], ["ccc", "d"]]) == ["a    bb", "ccc   d"]
    assert md_table(["x", "y"], [[0.5, "a|b"]]) == ["| x | y |", "|---|---|", "| 0.5 | a\\|b |"]


def test_text_lines_unknown_type() -> None:
    with pytest.raises(TypeError, match="no text printer for int"):
        text_lines(3)


def test_derive_cli_prints_closed_ends(capsys: pytest.CaptureFixture[str]) -> None:
    """The CLI and the study print a parameter set with the same printer: [0, a) for 0 <= s < a."""
    assert main(["derive", str(EXAMPLES / "derive_two_dof.toml")]) == 0
    out = capsys.readouterr().out
    assert "  admissible s: [0, 0.321446)   [exact: Interval.Ropen(0, " in out
    assert "  exactly stable s: [0, 1.47158)   [exact: Interval.Ropen(0, sqrt(26203)/110)]" in out
    # Theorem 1's endpoint is algebraic (issue 18: it was a 50-digit Float labelled exact)
    assert "  admissible s: [0, 0.180084)   [exact: Interval.Ropen(0, CRootOf(" in out
    assert "0.18008404556875522" not in out


def test_derivation_latex_goes_through_the_display_hook() -> None:
    from asymdesign.report.latex import derivation_latex, derivation_latex_inline
    from asymdesign.symbolic.study import load_derive_study, run_derive_study

    d = next(iter(run_derive_study(load_derive_study(EXAMPLES / "derive_two_dof.toml")).values()))
    assert d.to_latex() == derivation_latex(d)
    assert d._repr_latex_() == derivation_latex_inline(d)


def test_display_render_unknown() -> None:
    with pytest.raises(LookupError, match="no printer 'nothing'"):
        display.render("nothing", object())


def test_old_paths_re_export() -> None:
    import asymdesign.html as old_html
    import asymdesign.report.html as new_html
    import asymdesign.report.latex as new_latex
    import asymdesign.symbolic.latex as old_latex

    for name in old_html.__all__:
        assert getattr(old_html, name) is getattr(new_html, name)
    for name in old_latex.__all__:
        assert getattr(old_latex, name) is getattr(new_latex, name)
    assert asymdesign.report.fmt is fmt


def test_analysis_registry() -> None:
    import asymdesign.study as study
    from asymdesign import studies

    assert studies.ANALYSIS_TYPES == study.ANALYSIS_TYPES
    assert studies.ANALYSIS_TYPES == ("certify", "sweep", "derive", "design", "grasp", "loci",
                                      "rotor")
    assert set(studies.RUNNERS) == set(studies.ANALYSIS_TYPES)
    assert study.run_study is studies.run_study
    assert study.StudyResult is studies.StudyResult
    with pytest.raises(ValueError, match="already registered"):
        studies.register("certify", options=lambda ctx, psys: {})(lambda *args: None)


def test_wedge_phi_limit_is_the_friction_or_geometric_limit() -> None:
    from asymdesign.grasp import wedge_params, wedge_phi_limit

    p = wedge_params()
    geo = math.atan(p["height"] / (p["length"] - p["x_c"]))
    assert wedge_phi_limit(p) == min(math.atan(p["mu"]), geo) * (1.0 - 1e-6)
    assert wedge_phi_limit(p, 0.1) == math.atan(0.1) * (1.0 - 1e-6)
    steep = wedge_params(mu=50.0)
    assert wedge_phi_limit(steep) == geo * (1.0 - 1e-6)


def test_html_printers_are_registered() -> None:
    from asymdesign.report.html import certificate_html

    cert = asymdesign.certify(asymdesign.System([[1.0]], [[1.0]], [[1.0]]))
    assert display.render("certificate_html", cert) == certificate_html(cert)
    assert display.render("certificate_html", cert) == cert._repr_html_()
