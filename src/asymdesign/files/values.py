"""Value validators for input files: reals, integers, booleans, strings, names.

Two families, by what a file may write:

* :func:`real`, :func:`integer`, :func:`boolean` read values of study-like files (a number or an
  expression string such as ``"pi/4"``, exact), naming the key path and the line of ``key`` in
  ``section``;
* :func:`number`, :func:`numbers` and :func:`string` read plain numbers (grasp descriptions:
  no expressions) at a key path whose line the caller already knows.

Every error is a :class:`~asymdesign.errors.ModelError` ``"<key path> (line N): <why>"``.
"""

from __future__ import annotations

import math
from typing import Any

import sympy as sp

from .expressions import parse_entry
from .locate import Located, line_error, type_name

__all__ = [
    "boolean",
    "format_beside",
    "format_bracket",
    "format_number",
    "integer",
    "name_list",
    "number",
    "numbers",
    "real",
    "string",
]


def format_number(x: Any, digits: int = 6) -> str:
    """``f"{x:.6g}"`` for messages (``-`` for ``None``, ``nan``, ``inf``, ``-inf``)."""
    if x is None:
        return "-"
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.{digits}g}"


def format_beside(x: Any, ref: float, digits: int = 6) -> str:
    """``x`` written so that a comparison with ``ref`` reads true: ``format_number(x, digits)``
    unless that equals ``ref``'s text while ``x != ref``; then more digits (up to 10), else
    ``ref - d`` / ``ref + d`` (``1 - 3e-12``).

    Examples: ``format_beside(0.999999999997, 1)`` is ``"1 - 3e-12"`` (not ``"1"``), so a reason
    says "ratio 1 - 3e-12 < 1"; ``format_beside(-1.00002e-9, -1e-9)`` is ``"-1.00002e-09"``.
    """
    if x is None:
        return "-"
    x, ref = float(x), float(ref)
    text = format_number(x, digits)
    if x == ref or not (math.isfinite(x) and math.isfinite(ref)) or \
            text != format_number(ref, digits):
        return text
    for d in range(digits + 1, 11):
        text = format_number(x, d)
        if text != format_number(ref, d):
            return text
    diff = x - ref
    return f"{format_number(ref, digits)} {'-' if diff < 0 else '+'} {abs(diff):.2g}"


def format_bracket(lo: Any, hi: Any, digits: int = 10) -> str:
    """``[lo, hi]`` with at least ``digits`` significant digits, more (up to 17) when the two
    ends would otherwise print alike (a narrow bisection bracket)."""
    d = digits
    if lo is not None and hi is not None and float(lo) != float(hi):
        while d < 17 and format_number(lo, d) == format_number(hi, d):
            d += 1
    return f"[{format_number(lo, d)}, {format_number(hi, d)}]"


def real(loc: Located, value: Any, where: str, key: str,
         section: str | None) -> tuple[sp.Expr, float]:
    """An exact number or expression without symbols, and its float value.

    Parameters
    ----------
    loc : Located
    value : Any
        A number or an expression string (:func:`~asymdesign.files.parse_entry`).
    where : str
        The key path, for messages.
    key, section : str
        Where the line is looked up.

    Returns
    -------
    (sympy.Expr, float)

    Raises
    ------
    ModelError
        Not a real number, not finite, or an invalid expression.
    """
    expr = parse_entry(loc, value, {}, where, key, section)
    try:
        x = float(expr)
    except (TypeError, ValueError):
        raise loc.error(where, f"must be a real number (got {expr})", key, section) from None
    if not math.isfinite(x):
        raise loc.error(where, "must be finite", key, section)
    return expr, x


def integer(loc: Located, value: Any, where: str, key: str, section: str | None,
            lo: int) -> int:
    """An integer ``>= lo`` (booleans refused)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise loc.error(where, f"must be an integer (got {type_name(value)})", key, section)
    if value < lo:
        raise loc.error(where, f"must be an integer >= {lo} (got {value})", key, section)
    return value


def boolean(loc: Located, value: Any, where: str, key: str, section: str | None) -> bool:
    """``true`` or ``false``."""
    if not isinstance(value, bool):
        raise loc.error(where, f"must be true or false (got {type_name(value)})", key, section)
    return value


def name_list(value: Any) -> list[str] | None:
    """``"s"`` or ``["s", "d"]`` as a non-empty list of strings; ``None`` for anything else."""
    names = [value] if isinstance(value, str) else value
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        return None
    return names


def number(value: Any, where: str, line: int | None, *, positive: bool = False,
           nonneg: bool = False, allow_inf: bool = False) -> float:
    """A plain number (no expression strings) as a float.

    Parameters
    ----------
    value : Any
    where : str
        The key path.
    line : int or None
        Its line.
    positive, nonneg : bool
        Require ``> 0`` / ``>= 0``.
    allow_inf : bool
        Accept ``+inf``.

    Raises
    ------
    ModelError
        Not a number, not finite, or of the wrong sign.
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise line_error(where, f"must be a number (got {type_name(value)})", line)
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
        raise line_error(where, f"must be finite (got {v})", line)
    if positive and v <= 0:
        raise line_error(where, f"must be positive (got {v:g})", line)
    if nonneg and v < 0:
        raise line_error(where, f"must be non-negative (got {v:g})", line)
    return v


def numbers(value: Any, where: str, line: int | None, size: int = 2) -> tuple[float, ...]:
    """An array of ``size`` plain numbers (:func:`number`)."""
    if not isinstance(value, list) or len(value) != size:
        raise line_error(where, f"must be an array of {size} numbers", line)
    return tuple(number(v, f"{where}[{i}]", line) for i, v in enumerate(value))


def string(value: Any, where: str, line: int | None) -> str:
    """A string."""
    if not isinstance(value, str):
        raise line_error(where, f"must be a string (got {type_name(value)})", line)
    return value
