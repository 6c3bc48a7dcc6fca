"""LaTeX rendering of derivations (needs only ``amsmath``)."""

from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING

import sympy as sp

from ..criteria import get
from ..symbolic.sets import ParameterSet, interval_list

if TYPE_CHECKING:
    from ..symbolic.derive import Derivation

__all__ = ["derivation_latex", "derivation_latex_inline", "set_latex", "study_latex", "tex"]

_NAMES = {"M": "M", "Kd": "K_d", "Kp": "K_p"}


def _num(x: sp.Expr, digits: int = 12) -> str:
    if x == sp.oo:
        return r"\infty"
    if x == -sp.oo:
        return r"-\infty"
    if x.is_Rational:
        return sp.latex(x)
    return f"{float(sp.N(x, 30)):.{digits}g}"


_MAX_EXACT_CHARS = 240  # longer exact forms are shown with rounded coefficients
_SHOW_DIGITS = 8


def tex(expr: sp.Basic) -> str:
    """LaTeX of an expression; exact when short, else with coefficients rounded to 8 digits
    (the exact form stays in ``to_dict()``/JSON). Keeps a paper-ready fragment readable and
    within TeX's dimension limits."""
    exact = sp.latex(expr)
    if len(exact) <= _MAX_EXACT_CHARS:
        return exact
    rounded = expr.applyfunc(lambda e: sp.N(e, _SHOW_DIGITS)) if isinstance(
        expr, sp.MatrixBase) else sp.N(expr, _SHOW_DIGITS)
    out = sp.latex(rounded, mat_delim="(", mat_str="matrix") if isinstance(
        expr, sp.MatrixBase) else sp.latex(rounded)
    return out + r"\ {\scriptstyle(\approx)}"


def set_latex(pset: ParameterSet) -> str:
    """``s \\in (a, b) \\cup ...`` with numeric endpoints (12 significant digits)."""
    var = sp.latex(pset.parameter)
    ivs = interval_list(pset.set)
    if not ivs:
        return rf"\text{{no }} {var} \text{{ in the domain}}"
    parts = []
    for iv in ivs:
        if iv.start == iv.end:
            parts.append(rf"\{{{_num(iv.start)}\}}")
            continue
        left = "(" if iv.left_open else "["
        right = ")" if iv.right_open else "]"
        parts.append(f"{left}{_num(iv.start)},\\ {_num(iv.end)}{right}")
    return f"{var} \\in " + r" \cup ".join(parts)


def _roots_note(pset: ParameterSet) -> list[str]:
    """Exact endpoint descriptions: polynomials whose real roots the endpoints are."""
    lines = []
    seen = set()
    for iv in interval_list(pset.set):
        for end in (iv.start, iv.end):
            if isinstance(end, sp.CRootOf) and (end.expr, end.index) not in seen:
                seen.add((end.expr, end.index))
                poly = end.expr.subs(end.poly.gen, pset.parameter)
                lines.append(rf"{_num(end)} &\text{{ is real root \#{end.index + 1} of }} "
                             rf"{tex(poly)} = 0")
    return lines


def _matrix(mat: sp.MatrixBase) -> str:
    exact = sp.latex(mat, mat_delim="(", mat_str="matrix")
    return exact if len(exact) <= 4 * _MAX_EXACT_CHARS else tex(mat)


def _figures(d: Derivation) -> list[str]:
    rows = []
    for name, sym in (("alpha", r"\alpha"), ("beta", r"\beta"), ("gamma", r"\gamma"),
                      ("gamma_d", r"\gamma_d"), ("delta", r"\delta")):
        val = getattr(d, name)
        if val is None:
            continue
        if isinstance(val, sp.CRootOf):
            rows.append(rf"{sym} &= {_num(val)} \quad(\text{{smallest root of }}"
                        rf" {tex(val.expr)} = 0)")
        else:
            rows.append(rf"{sym} &= {tex(val)}")
    if d.alpha is None:
        rows.append(r"\alpha &= \lambda_{\min}\text{ of } " + tex(d.alpha_polynomial)
                    + " = 0")
    return rows


def _body(d: Derivation) -> list[str]:
    mats = r",\quad ".join(f"{_NAMES[k]} = {_matrix(getattr(d.system, k))}"
                           for k in ("M", "Kd", "Kp"))
    out = [rf"\[ {mats} \]"]
    if d.system.gyroscopic:  # beta, gamma_d of D; delta of G ("Gyroscopic systems")
        parts = r",\quad ".join(f"{k} = {_matrix(getattr(d.system, k))}" for k in ("D", "G"))
        out += [r"\noindent Gyroscopic damping $K_d = D + G$ ($\beta$, $\gamma_d$ of $D$, "
                r"$\delta = \|L^{-1} G L^{-T}\|_2$):", rf"\[ {parts} \]"]
    figs = _figures(d)
    if figs:
        out += [r"\begin{align*}", (r" \\" + "\n").join(figs), r"\end{align*}"]
    out.append(rf"\noindent Criterion ({get(d.method).title_tex}), eigenvalue-free form:")
    if d.conditions:
        out += [r"\begin{align*}",
                (r" \\" + "\n").join(f"{tex(c)} &> 0" for c in d.conditions),
                r"\end{align*}"]
    else:
        out.append(r"\par\noindent\emph{no closed-form condition is available.}")
    for note in d.notes:
        out.append(r"\par\noindent\emph{" + _escape(note) + "}")
    if d.admissible is not None:
        out += [r"\par\noindent Admissible set (criterion holds):",
                rf"\[ {set_latex(d.admissible)} \]"]
        roots = _roots_note(d.admissible)
        if roots:
            out += [r"\begin{align*}", (r" \\" + "\n").join(roots), r"\end{align*}"]
    if d.exact is not None:
        out += [r"\par\noindent Exact stability (Li\'enard--Chipart) of "
                r"$\det(\lambda^2 M + \lambda K_d + K_p)$:",
                r"\begin{align*}",
                (r" \\" + "\n").join(f"{tex(c)} &> 0" for c in d.exact.conditions)
                or r"&\text{(all conditions hold identically)}",
                r"\end{align*}"]
        if d.exact.set is not None:
            out.append(rf"\[ \text{{exactly stable: }} {set_latex(d.exact.set)} \]")
            roots = _roots_note(d.exact.set)
            if roots:
                out += [r"\begin{align*}", (r" \\" + "\n").join(roots), r"\end{align*}"]
        ratio = d.measure_ratio
        if ratio is not None and math.isfinite(ratio):
            out.append(rf"\par\noindent Certified fraction of the exact set: {ratio:.4f}.")
    return out


_ESCAPES = {"\\": r"\textbackslash{}", "_": r"\_", "^": r"\^{}", "&": r"\&", "%": r"\%",
            "#": r"\#", "$": r"\$", "{": r"\{", "}": r"\}", "~": r"\~{}", "<": r"$<$",
            ">": r"$>$"}


def _escape(text: str) -> str:
    """Escape LaTeX special characters of plain text in one pass."""
    return re.sub(r"[\\_^&%#${}~<>]", lambda m: _ESCAPES[m.group(0)], text)


def derivation_latex(d: Derivation, *, standalone: bool = False) -> str:
    """LaTeX of a derivation; ``standalone=True`` wraps it in a compilable article."""
    body = "\n".join([f"% asymdesign derivation ({d.method}); requires amsmath", *_body(d)])
    if not standalone:
        return body + "\n"
    return ("\\documentclass{article}\n\\usepackage{amsmath}\n\\begin{document}\n"
            + body + "\n\\end{document}\n")


def derivation_latex_inline(d: Derivation) -> str:
    """Compact math-mode summary for Jupyter (``_repr_latex_``)."""
    parts = []
    for name, sym in (("alpha", r"\alpha"), ("gamma", r"\gamma"), ("gamma_d", r"\gamma_d"),
                      ("delta", r"\delta")):
        val = getattr(d, name)
        if val is not None and not isinstance(val, sp.CRootOf):
            parts.append(f"{sym} = {tex(val)}")
    if d.admissible is not None:
        parts.append(set_latex(d.admissible))
    return "$" + r",\quad ".join(parts or [r"\text{derivation}"]) + "$"


def study_latex(name: str | None, derivations: list[Derivation]) -> str:
    """A compilable article with one section per derivation."""
    title = _escape(name) if name else "asymdesign derivation"
    parts = ["\\documentclass{article}", "\\usepackage{amsmath}", "\\begin{document}",
             f"\\section*{{{title}}}"]
    for d in derivations:
        parts.append(f"\\subsection*{{{_escape(d.method)}}}")
        parts.append(derivation_latex(d))
    parts.append("\\end{document}")
    return "\n".join(parts) + "\n"
