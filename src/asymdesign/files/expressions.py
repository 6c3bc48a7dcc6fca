"""The whitelist expression parser: user text becomes SymPy, and is never evaluated.

:func:`parse_expression` reads one expression string through :mod:`ast` and a whitelist of
numbers, declared symbols, ``pi``, ``E``, ``+ - * / **``, parentheses and elementary functions.
:func:`parse_entry` accepts a number or such a string at a key of a file, and
:func:`parse_matrix` a matrix of them, naming the key and its line on error. Nothing read from a
file is ever passed to ``eval``, ``exec`` or ``sympify``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import sympy as sp

from ..errors import ModelError
from .locate import Located
from .systems import describe

__all__ = [
    "EXPRESSION_CONSTANTS",
    "EXPRESSION_FUNCTIONS",
    "parse_entry",
    "parse_expression",
    "parse_matrix",
]

#: Elementary functions allowed in expression strings, with their arity.
EXPRESSION_FUNCTIONS: dict[str, tuple[str, int]] = {
    "sin": ("sin", 1), "cos": ("cos", 1), "tan": ("tan", 1),
    "asin": ("asin", 1), "acos": ("acos", 1), "atan": ("atan", 1), "atan2": ("atan2", 2),
    "sinh": ("sinh", 1), "cosh": ("cosh", 1), "tanh": ("tanh", 1),
    "exp": ("exp", 1), "log": ("log", 1), "sqrt": ("sqrt", 1), "abs": ("Abs", 1),
}
#: Named constants allowed in expression strings.
EXPRESSION_CONSTANTS = ("pi", "E")
_MAX_EXPRESSION_LENGTH = 2000
_MAX_NUMERIC_EXPONENT = 64


def parse_expression(text: str, symbols: Mapping[str, Any], *,
                     where: str = "expression") -> sp.Expr:
    """Parse an expression string into SymPy through a whitelist; nothing is evaluated.

    Allowed: numbers (decimal literals become exact rationals, ``0.3 -> 3/10``), the declared
    ``symbols``, the constants ``pi`` and ``E``, the operators ``+ - * / **`` and parentheses,
    and calls of the elementary functions in :data:`EXPRESSION_FUNCTIONS`. Everything else —
    attribute access, subscripts, other names or calls, keywords, lambdas, comparisons, strings,
    dunder names — is refused.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"k*cos(phi)**2 - s/2"``.
    symbols : mapping of str to sympy.Symbol
        The declared parameters.
    where : str
        Where the text comes from (a key path such as ``system.Kp[0][1]``), for messages.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ModelError
        Naming ``where`` and the reason.
    """
    import ast

    if not isinstance(text, str):
        raise ModelError(f"{where}: expected an expression string (got {describe(text)})")
    if len(text) > _MAX_EXPRESSION_LENGTH:
        raise ModelError(f"{where}: expression longer than {_MAX_EXPRESSION_LENGTH} characters")
    if "__" in text:
        raise ModelError(f"{where}: names with '__' are not allowed in {text!r}")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ModelError(f"{where}: invalid expression {text!r} ({exc.msg})") from None
    except (RecursionError, MemoryError):
        raise ModelError(f"{where}: expression nested too deeply") from None
    source = text.strip()

    def fail(node: ast.AST, why: str):
        return ModelError(f"{where}: {why} in {text!r}")

    def build(node: ast.AST):
        if isinstance(node, ast.Constant):
            value = node.value
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise fail(node, f"literal {value!r} is not a number")
            if isinstance(value, int):
                return sp.Integer(value)
            literal = ast.get_source_segment(source, node) or repr(value)
            try:
                return sp.Rational(literal.replace("_", ""))
            except (TypeError, ValueError):
                return sp.Rational(repr(value))
        if isinstance(node, ast.Name):
            if node.id in symbols:
                return symbols[node.id]
            if node.id in EXPRESSION_CONSTANTS:
                return getattr(sp, node.id)
            if node.id in EXPRESSION_FUNCTIONS:
                raise fail(node, f"function {node.id!r} used without arguments")
            declared = ", ".join(sorted(symbols)) or "none"
            raise fail(node, f"unknown symbol {node.id!r} (declared: {declared})")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
            operand = build(node.operand)
            return -operand if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.BinOp):
            left, right = build(node.left), build(node.right)
            op = node.op
            if isinstance(op, ast.Add):
                return left + right
            if isinstance(op, ast.Sub):
                return left - right
            if isinstance(op, ast.Mult):
                return left * right
            if isinstance(op, ast.Div):
                if right == 0:
                    raise fail(node, "division by zero")
                return left / right
            if isinstance(op, ast.Pow):
                if right.is_number and (not right.is_real or
                                        abs(float(right)) > _MAX_NUMERIC_EXPONENT):
                    raise fail(node, f"exponent {right} is too large (|exponent| <= "
                               f"{_MAX_NUMERIC_EXPONENT})")
                if left == 0 and right.is_number and right.is_negative:
                    raise fail(node, "division by zero")
                if left.is_number and right.is_number and left != 0:
                    digits = abs(float(right)) * math.log10(max(abs(complex(left)), 1e-300))
                    if abs(digits) > 300:
                        raise fail(node, "numeric power out of range")
                return left**right
            raise fail(node, f"operator {type(op).__name__} is not allowed")
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name):
                raise fail(node, "only calls of named elementary functions are allowed")
            name = node.func.id
            if name not in EXPRESSION_FUNCTIONS:
                allowed = ", ".join(sorted(EXPRESSION_FUNCTIONS))
                raise fail(node, f"function {name!r} is not allowed (allowed: {allowed})")
            if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
                raise fail(node, f"{name}() takes positional arguments only")
            sympy_name, arity = EXPRESSION_FUNCTIONS[name]
            if len(node.args) != arity:
                raise fail(node, f"{name}() takes {arity} argument(s)")
            return getattr(sp, sympy_name)(*(build(a) for a in node.args))
        kinds = {ast.Attribute: "attribute access", ast.Subscript: "subscripts",
                 ast.Lambda: "lambda", ast.Compare: "comparisons", ast.BoolOp: "and/or",
                 ast.IfExp: "conditional expressions", ast.JoinedStr: "f-strings"}
        what = next((v for k, v in kinds.items() if isinstance(node, k)),
                    type(node).__name__)
        raise fail(node, f"{what} not allowed")

    try:
        expr = build(tree.body)
    except RecursionError:
        raise ModelError(f"{where}: expression nested too deeply") from None
    if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        raise ModelError(f"{where}: expression {text!r} is not finite")
    if expr.is_number and expr.is_real is False:
        raise ModelError(f"{where}: expression {text!r} is not a real number")
    return expr


def parse_entry(loc: Located, value: Any, symbols: Mapping[str, sp.Symbol], where: str,
                key: str, section: str | None) -> sp.Expr:
    """A number (exact) or an expression string (whitelist parser) at ``where``.

    Parameters
    ----------
    loc : Located
        The file's text, for the line of ``key`` in ``section``.
    value : Any
        The decoded value: an integer, a float (read exactly, ``0.1 -> 1/10``) or a string.
    symbols : mapping of str to sympy.Symbol
        The symbols the expression may use.
    where : str
        The key path, for messages (``system.Kp[0][1]``).
    key, section : str
        Where the line is looked up.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ModelError
        ``"<where> (line N): <why>"`` (booleans, non-finite floats, other types, and every
        error of :func:`parse_expression`).
    """
    if isinstance(value, bool):
        raise loc.error(where, "must be a number or an expression string (got bool)", key,
                        section)
    if isinstance(value, int):
        return sp.Integer(value)
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise loc.error(where, "must be finite", key, section)
        return sp.Rational(repr(value))
    if isinstance(value, str):
        try:
            return parse_expression(value, symbols, where=where)
        except ModelError as exc:
            line = loc.line(key, section)
            raise ModelError(f"{exc}" + (f" (line {line})" if line else "")) from None
    raise loc.error(where, f"must be a number or an expression string "
                    f"(got {type(value).__name__})", key, section)


def parse_matrix(loc: Located, value: Any, symbols: Mapping[str, sp.Symbol],
                 key: str) -> sp.Matrix:
    """A matrix of numbers / expression strings at ``system.<key>``.

    Raises
    ------
    ModelError
        ``"system.<key> (line N): ..."``: not a non-empty list of rows, ragged rows, or an
        invalid entry (:func:`parse_entry`).
    """
    where = f"system.{key}"
    if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
        raise loc.error(where, "must be a non-empty list of rows", key, "system")
    width = len(value[0])
    for i, row in enumerate(value):
        if len(row) != width:
            raise loc.error(where, f"row {i + 1} has {len(row)} entries, expected {width}",
                            key, "system")
    return sp.Matrix([[parse_entry(loc, e, symbols, f"{where}[{i}][{j}]", key, "system")
                       for j, e in enumerate(row)] for i, row in enumerate(value)])
