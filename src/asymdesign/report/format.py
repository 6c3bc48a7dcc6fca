"""The formatting primitives every printer shares: numbers, method labels, sets and tables.

One home for each: :func:`fmt` is the number formatter of the command line, the study report and
the CSV-free summaries (:func:`percent` and :func:`degrees` are its two unit variants),
:func:`method_label` the one map from a criterion's name to its readable label,
:func:`set_text` the one printer of a parameter set (open and closed ends as brackets),
:func:`columns` / :func:`md_table` the aligned text and Markdown tables, and
:func:`gyroscopic_note` the one sentence on a gyroscopic system's reduced ``alpha``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from ..criteria import labels
from ..files import format_number

__all__ = [
    "columns",
    "degrees",
    "fmt",
    "gyroscopic",
    "gyroscopic_note",
    "md_table",
    "method_label",
    "percent",
    "point_text",
    "set_text",
    "wedge_limit_texts",
]



def method_label(method: str) -> str:
    """The readable label of a criterion name (the name itself when it has none).

    Parameters
    ----------
    method : str
        ``"shapiro"``, ``"damping_weighted"``, ``"best"``, ``"exact"`` or another name.

    Returns
    -------
    str
    """
    return {**labels(), "exact": "exact"}.get(method, method)


#: A number with ``digits`` significant digits; ``-`` for None, ``nan``, ``inf``, ``-inf``
#: (:func:`asymdesign.files.format_number`, the one number formatter).
fmt = format_number


def percent(x: float | None) -> str:
    """A fraction as a percentage with one decimal (``-`` for None or non-finite)."""
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.1f} %"


def degrees(x: float | None) -> str:
    """An angle in radians shown in degrees with four decimals (``-`` for None)."""
    return "-" if x is None else f"{math.degrees(x):.4f} deg"


def wedge_limit_texts(st: Any, max_option: str = "phi_max") -> dict[str, str]:
    """The limits of a :class:`~asymdesign.grasp.wedge.WedgeStudy` in words, in degrees.

    Parameters
    ----------
    st : WedgeStudy
    max_option : str
        How the reader set the end of the range (``"--phi-max"`` on the command line,
        ``"phi_max_deg"`` in a study file): named in ``"range"`` when the range ends before the
        wedge's own limit (then a limit beyond it reads "beyond phi-max").

    Returns
    -------
    dict of str to str
        ``"shapiro"``, ``"damping_weighted"``: ``phi <= X deg``, clipped at ``phi_max`` when
        the criterion certifies the whole range (then said so); ``"exact"``: the first loss of
        stability, or how far it holds; ``"friction"``: ``atan(mu) = X deg``, flagged beyond
        phi-max when the range ends before it; ``"range"``: the examined range.
    """
    clipped = st.phi_max < st.phi_limit
    end = ("the friction limit" if st.phi_limit >= st.phi_friction * (1 - 1e-5) else
           f"{degrees(st.phi_limit)} (the geometric limit of the part)")
    out: dict[str, str] = {}
    for m in ("shapiro", "damping_weighted"):
        phi = getattr(st, f"phi_{m}")
        if phi is None:
            out[m] = "- (phi = 0 not certified)"
        elif st.reached_max.get(m, False):
            out[m] = (f"phi <= {degrees(phi)} (certified on the whole range: clipped, the limit "
                      "is beyond phi-max)" if clipped else
                      f"phi <= {degrees(phi)} (certified up to {end})")
        else:
            out[m] = f"phi <= {degrees(phi)}"
    if st.phi_exact is not None:
        lo, hi = st.exact_bracket or (st.phi_exact, st.phi_exact)
        out["exact"] = (f"phi <  {degrees(st.phi_exact)} (stability lost in the grid bracket "
                        f"[{math.degrees(lo):.4f}, {math.degrees(hi):.4f}] deg)")
    elif st.stable_to_phi_max:
        out["exact"] = (f"stable up to phi-max {degrees(st.phi_max)} (beyond phi-max not "
                        "examined)" if clipped else f"stable up to {end}")
    else:
        out["exact"] = "not stable at phi = 0"
    out["friction"] = f"atan(mu) = {degrees(st.phi_friction)}" + (
        " (beyond phi-max)" if clipped else "")
    out["range"] = (f"[0, {degrees(st.phi_max)}]"
                    + (f" (phi-max, set by {max_option}; the wedge's own limit is "
                       f"{degrees(st.phi_limit)})"
                       if clipped else ""))
    return out


def point_text(names: Sequence[str], x: Any) -> str:
    """``a = 1.5, b = 2`` with 10 significant digits (``-`` for None)."""
    if x is None:
        return "-"
    return ", ".join(f"{n} = {float(v):.10g}" for n, v in zip(names, x, strict=False))


def set_text(sset: Any, digits: int = 8) -> str:
    """A SymPy set of intervals as ``[0, 0.321446) U (2, 3]`` (numeric endpoints).

    Parameters
    ----------
    sset : sympy.Set or ParameterSet
        A union of intervals and finite sets (a :class:`~asymdesign.symbolic.sets.ParameterSet`
        is read through its ``set``).
    digits : int
        Significant digits of the endpoints.

    Returns
    -------
    str
        Open ends as ``(``/``)``, closed ends as ``[``/``]``, points as ``{a, b}``; ``empty``
        for the empty set.
    """
    import sympy as sp

    if not isinstance(sset, sp.Set):
        sset = sset.set
    parts = list(sset.args) if isinstance(sset, sp.Union) else [sset]
    out = []
    for iv in parts:
        if isinstance(iv, sp.Interval):
            lo, hi = (float(sp.N(e, 15)) for e in (iv.start, iv.end))
            out.append(f"{'(' if iv.left_open else '['}{fmt(lo, digits)}, {fmt(hi, digits)}"
                       f"{')' if iv.right_open else ']'}")
        elif isinstance(iv, sp.FiniteSet):
            out.append("{" + ", ".join(fmt(float(sp.N(e, 15)), digits) for e in iv.args) + "}")
        elif iv is sp.S.EmptySet:
            continue
        else:
            out.append(str(iv))
    return " U ".join(out) or "empty"


def columns(rows: Sequence[Sequence[str]]) -> list[str]:
    """Aligned text columns: the first left-aligned, the others right-aligned."""
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    return ["  ".join([r[0].ljust(widths[0])] + [r[k].rjust(widths[k])
                                                for k in range(1, len(r))]).rstrip()
            for r in rows]


def md_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    """A Markdown table; floats through :func:`fmt`, ``|`` escaped."""
    def cell(v: Any) -> str:
        text = fmt(v) if isinstance(v, float) else str(v)
        return text.replace("|", "\\|")

    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(cell(v) for v in r) + " |" for r in rows)]


def gyroscopic(cert: Any) -> bool:
    """Whether a certificate is of a system with a gyroscopic damping (``delta > 0``)."""
    delta = getattr(cert, "delta", 0.0)
    return isinstance(delta, (int, float)) and delta > 0


def gyroscopic_note(cert: Any) -> str | None:
    """``gyroscopic (delta = ...): alpha reduced to alpha_G = ...`` for a certificate whose
    system has a gyroscopic damping, else ``None``.

    ``alpha_G = alpha - delta min(gamma / beta, gamma_d)`` is the ``alpha`` every criterion
    takes (docs/theory.md, "Gyroscopic systems"); shown with the nominal figures (the verdict
    charges their errors).
    """
    if not gyroscopic(cert):
        return None
    a, b, g, gd, dl = (float(getattr(cert, k)) for k in ("alpha", "beta", "gamma", "gamma_d",
                                                          "delta"))
    with_r = [x for x in (g / b if b > 0 else math.inf, gd) if not math.isnan(x)]
    r = min(with_r) if with_r else math.nan
    alpha_g = a if r == 0 else a - dl * r
    return (f"gyroscopic (delta = {fmt(dl)} 1/s): alpha reduced to alpha_G = alpha - delta "
            f"min(gamma/beta, gamma_d) = {fmt(alpha_g)}")
