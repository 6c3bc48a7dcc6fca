"""Notebook HTML summaries (``asymdesign.html``): escaping, well-formedness, contents."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from html.parser import HTMLParser

import numpy as np
import pytest

from asymdesign import METHODS, certify, spectral_abscissa
from asymdesign.design.result import DesignResult, ExactOptimum
from asymdesign.examples import two_dof
from asymdesign.html import (
    VERDICT_COLOURS,
    certificate_html,
    design_result_html,
    sweep_html,
    table_html,
    verdict_badge,
)

EVIL = "<script>alert('x')</script>"


class _Checker(HTMLParser):
    """Records the tags and text, checking that every element is closed in order."""

    VOID = frozenset({"br", "hr", "img", "meta", "link", "input", "col", "wbr"})

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.tags: list[str] = []
        self.text: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        assert self.stack, f"</{tag}> without an open element"
        top = self.stack.pop()
        assert top == tag, f"</{tag}> closes <{top}>"

    def handle_data(self, data):
        self.text.append(data)


def parse(markup: str) -> _Checker:
    """Parse ``markup``; assert well-formed and free of script/style elements."""
    checker = _Checker()
    checker.feed(markup)
    checker.close()
    assert checker.stack == [], f"unclosed elements {checker.stack}"
    assert "script" not in checker.tags and "style" not in checker.tags
    return checker


def text_of(markup: str) -> str:
    return " ".join(parse(markup).text)


# ---------------------------------------------------------------------------------------------
# table_html and badges
# ---------------------------------------------------------------------------------------------
def test_table_html_formats_and_escapes():
    rows = {"alpha": 2.0 / 3.0, "flag": True, "none": None, "big": math.inf, "bad": math.nan,
            "vec": np.arange(12.0), EVIL: EVIL, "n": np.int64(3)}
    markup = table_html(rows, caption="a & b")
    assert "<script" not in markup and "&lt;script&gt;" in markup
    text = text_of(markup)
    for piece in ("0.666667", "yes", "inf", "nan", "[0, 1, 2, 3, 4, 5, 6, 7, ... (12 entries)]",
                  "a & b", EVIL):
        assert piece in text
    checker = parse(markup)
    assert checker.tags.count("tr") == len(rows) and checker.tags.count("td") == 2 * len(rows)


def test_table_html_rows_with_header():
    markup = table_html([(1, "x"), (2.5, "<b>")], header=("k", "v <i>"))
    checker = parse(markup)
    assert checker.tags.count("th") == 2 and checker.tags.count("tr") == 3
    assert "b" not in checker.tags and "i" not in checker.tags  # escaped, not markup
    assert "v <i>" in " ".join(checker.text)


def test_verdict_badges_are_colour_coded():
    for verdict, (fg, bg) in VERDICT_COLOURS.items():
        badge = verdict_badge(verdict)
        assert f"color:{fg}" in badge and f"background:{bg}" in badge
        assert text_of(badge) == verdict
    assert VERDICT_COLOURS["certified"] != VERDICT_COLOURS["not certified"]
    assert "&lt;script&gt;" in verdict_badge(EVIL)


# ---------------------------------------------------------------------------------------------
# certificates
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("t", "verdict"), [(0.1, "certified"), (1.0, "not certified")])
def test_certificate_html_contents(t, verdict):
    cert = certify(two_dof(t), "damping_weighted")
    assert cert.verdict == verdict
    markup = certificate_html(cert)
    text = text_of(markup)
    assert f"background:{VERDICT_COLOURS[verdict][1]}" in markup
    for label in ("alpha", "beta", "gamma", "gamma_d", "ratio", "margin", "admissible_scale",
                  "tolerance", "reason", "gamma_d < sqrt(alpha)", "damping-weighted"):
        assert label in text
    for value in (cert.alpha, cert.beta, cert.gamma, cert.gamma_d, cert.ratio, cert.margin,
                  cert.admissible_scale, cert.tolerance):
        assert f"{value:.6g}" in text
    assert cert.reason in text


def test_certificate_html_not_applicable_and_escaping():
    cert = replace(certify(two_dof(0.3), "shapiro"), reason=EVIL)
    markup = certificate_html(cert, title=f"sys {EVIL}")
    assert "<script" not in markup
    assert markup.count("&lt;script&gt;") == 2
    text = text_of(markup)
    assert f"sys {EVIL}" in text and "gamma < beta*sqrt(alpha)" in text
    na = replace(cert, certified=False, applicable=False, inconclusive=False, ratio=math.inf,
                 margin=-math.inf, admissible_scale=0.0)
    markup = certificate_html(na)
    assert "not applicable" in text_of(markup) and "-inf" in text_of(markup)
    assert f"background:{VERDICT_COLOURS['not applicable'][1]}" in markup


# ---------------------------------------------------------------------------------------------
# design results
# ---------------------------------------------------------------------------------------------
def _design_result(**changes) -> DesignResult:
    cert = certify(two_dof(0.3), "damping_weighted")
    base = DesignResult(
        problem="max_asymmetry", method="damping_weighted", status="optimal",
        x=np.array([0.3214]), objective=0.3214, certified_x=np.array([0.3213]),
        certificate=cert, certified_objective=0.3213, solver="CLARABEL",
        solver_status="solved", solve_time=0.0123, iterations=9,
        exact=ExactOptimum(x=np.array([1.4716]), objective=1.4716, method="bracket + brent",
                           status="optimal", spectral_abscissa=-1e-9, eps=1e-9,
                           bracket=(1.4715, 1.4717)),
        message="ok", names=("t",), extra={"note": "<b>bold</b>", "grid": list(range(20))})
    return replace(base, **changes)


def test_design_result_html_contents():
    result = _design_result()
    markup = design_result_html(result)
    text = text_of(markup)
    assert f"background:{VERDICT_COLOURS['optimal'][1]}" in markup
    for piece in ("max_asymmetry", "damping-weighted", "t = 0.3214", "t = 0.3213",
                  "CLARABEL (solved)", "0.0123", "9", "t = 1.4716", "bracket + brent / optimal",
                  "[1.4715, 1.4717]", "Re-verified certificate at certified_x",
                  "gamma_d < sqrt(alpha)", "extra: note", "<b>bold</b>"):
        assert piece in text, piece
    assert f"{result.exact_ratio:.6g}" in text
    assert "<b>" not in markup  # extra values are escaped


def test_design_result_html_failed_and_escaping():
    result = _design_result(status="infeasible", x=None, certified_x=None, certificate=None,
                            objective=math.nan, exact=None, message=EVIL,
                            problem=f"p{EVIL}", names=())
    markup = design_result_html(result)
    assert "<script" not in markup and "&lt;script&gt;" in markup
    text = text_of(markup)
    assert f"background:{VERDICT_COLOURS['infeasible'][1]}" in markup
    assert "Re-verified certificate" not in text and "exact objective" not in text
    assert "nan" in text and EVIL in text


# ---------------------------------------------------------------------------------------------
# sweeps (a stand-in with the attributes of asymdesign.sweep.SweepResult)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StandInSweep:
    parameters: tuple
    axes: tuple
    shape: tuple
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    gamma_d: np.ndarray
    ratio: dict
    margin: dict
    certified: dict
    verdict: dict
    abscissa: np.ndarray | None


def _sweep(values) -> StandInSweep:
    values = np.asarray(values, dtype=float)
    certs = [{m: certify(two_dof(float(t)), m) for m in METHODS} for t in values]

    def per(attr):
        return {m: np.array([getattr(c[m], attr) for c in certs]) for m in METHODS}

    figs = {k: np.array([getattr(c["shapiro"], k) for c in certs])
            for k in ("alpha", "beta", "gamma", "gamma_d")}
    return StandInSweep(("t",), (values,), values.shape, **figs, ratio=per("ratio"),
                        margin=per("margin"), certified=per("certified"),
                        verdict={m: v.astype(str) for m, v in per("verdict").items()},
                        abscissa=np.array([spectral_abscissa(two_dof(float(t)))
                                           for t in values]))


def test_sweep_html_counts_and_rows():
    sw = _sweep(np.linspace(0.0, 2.0, 21))
    markup = sweep_html(sw, max_rows=5)
    text = text_of(markup)
    assert "Sweep over t" in text and "grid 21 = 21 points" in text
    n_cert = {m: int(sw.certified[m].sum()) for m in METHODS}
    n_stable = int((sw.abscissa < 0).sum())
    checker = parse(markup)
    cells = [c.strip() for c in checker.text if c.strip()]
    # the method rows: name, then the counts of the five verdicts, then the fraction
    for m, label in (("shapiro", "Theorem 1 (shapiro)"), ("damping_weighted",
                                                           "damping-weighted")):
        k = cells.index(label)
        assert cells[k + 1:k + 6] == [str(n_cert[m]), "0", str(21 - n_cert[m]), "0", "0"]
        assert cells[k + 6] == f"{n_cert[m] / 21:.6g}"
    k = cells.index("exactly stable points")
    assert cells[k + 1] == str(n_stable)
    k = cells.index("certified but unstable (must be 0)")
    assert cells[k + 1] == "0"
    assert "first 5 of 21 points" in text
    # per-point rows: parameter, 4 invariants, (ratio, verdict) x 2, abscissa
    assert f"{sw.alpha[1]:.6g}" in cells and f"{sw.abscissa[4]:.6g}" in cells
    assert f"{sw.abscissa[5]:.6g}" not in cells


def test_sweep_html_flags_certified_but_unstable_and_escapes():
    sw = _sweep([0.1, 0.2, 2.0])
    verdict = {m: v.copy() for m, v in sw.verdict.items()}
    verdict["shapiro"][2] = "certified"  # the exact abscissa is positive at t = 2
    assert sw.abscissa[2] > 0
    markup = sweep_html(replace(sw, verdict=verdict, parameters=(EVIL,)))
    assert "<script" not in markup and "&lt;script&gt;" in markup
    text = text_of(markup)
    assert "1 CERTIFIED BUT UNSTABLE (bug)" in text and "all 3 points" in text


def test_sweep_html_two_parameters_without_exact():
    axes = (np.array([0.0, 0.5]), np.array([1.0, 2.0, 3.0]))
    verdict = {"damping_weighted": np.array([["certified"] * 3, ["not certified"] * 3])}
    markup = sweep_html({"parameters": ("t", "d"), "axes": axes, "verdict": verdict,
                         "name": "study <1>"}, title=None)
    text = text_of(markup)
    assert "Sweep over t, d (study <1>)" in text and "grid 2 x 3 = 6 points" in text
    assert "exactly stable points" not in text and "first" not in text
    cells = [c.strip() for c in parse(markup).text if c.strip()]
    k = cells.index("damping-weighted")
    assert cells[k + 1:k + 7] == ["3", "0", "3", "0", "0", "0.5"]


def test_sweep_html_of_the_real_sweep_result():
    sweep_mod = pytest.importorskip("asymdesign.sweep")
    if not hasattr(sweep_mod, "sweep"):
        pytest.skip("asymdesign.sweep.sweep not available")
    values = np.linspace(0.0, 2.0, 9)
    ref = _sweep(values)
    M = np.diag([1.0, 2.0])
    Kd = np.array([[0.4, 0.1], [0.1, 0.3]])
    Ks = np.array([[3.0, -0.5], [-0.5, 2.0]])

    def model(t):
        return M, Kd, Ks + t[:, None, None] * np.array([[0.0, 1.0], [-1.0, 0.0]])

    res = sweep_mod.sweep(model, {"t": values}, exact=True, parameters=["t"])
    cells = [c.strip() for c in parse(sweep_html(res)).text if c.strip()]
    for m, label in (("shapiro", "Theorem 1 (shapiro)"), ("damping_weighted",
                                                           "damping-weighted")):
        k = cells.index(label)
        assert cells[k + 1] == str(int(ref.certified[m].sum()))
    assert cells[cells.index("best") + 1] == str(int(ref.certified["damping_weighted"].sum()))
    assert cells[cells.index("exactly stable points") + 1] == str(int((ref.abscissa < 0).sum()))


def test_repr_html_hooks_use_the_html_module():
    """Certificate, SweepResult and DesignResult render in notebooks through asymdesign.html."""
    import numpy as np

    import asymdesign as ad
    from asymdesign import html as H
    from asymdesign.examples import two_dof

    cert = ad.certify(two_dof(0.2))
    assert cert._repr_html_() == H.certificate_html(cert)
    import sympy as sp

    from asymdesign.symbolic import ParametricSystem

    s = sp.Symbol("s")
    model = ParametricSystem([[1, 0], [0, 2]], [[0.4, 0.1], [0.1, 0.3]],
                             [[3, s - 0.5], [-s - 0.5, 2]], [s])
    result = ad.sweep(model, {"s": np.linspace(0, 2, 5)})
    assert result._repr_html_() == H.sweep_html(result)
    assert "<table" in result._repr_html_()
