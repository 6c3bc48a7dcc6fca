"""Parametric systems ``M(s), Kd(s), Kp(s)`` with SymPy entries (docs/theory.md, "Closed forms").

A :class:`ParametricSystem` holds SymPy matrices whose entries are expressions in declared
parameter symbols. ``Kd`` may have a skew (gyroscopic) part, e.g. ``Kd = [[d, Omega g],
[-Omega g, d]]`` with a speed parameter ``Omega``: it is split into ``D = (Kd + Kd^T)/2`` and
``G = (Kd - Kd^T)/2`` by simplification (docs/theory.md, "Gyroscopic systems"). It evaluates to
a numeric :class:`~asymdesign.system.System` (``.at``; the gyroscopic ``Kd`` as it is),
compiles to NumPy functions vectorized over parameter arrays (``.lambdify``) and to CasADi
functions for the design module (``.to_casadi``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from ..errors import ModelError
from ..system import System

__all__ = ["NumericFunctions", "ParametricSystem"]

_MATRICES = ("M", "Kd", "Kp")


def _as_symbols(params: Iterable[Any]) -> tuple[sp.Symbol, ...]:
    out = []
    for p in params:
        if isinstance(p, sp.Symbol):
            out.append(p)
        elif isinstance(p, str) and p.isidentifier():
            out.append(sp.Symbol(p, real=True))
        else:
            raise ModelError(f"parameter {p!r} must be a SymPy Symbol or an identifier string")
    names = [p.name for p in out]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ModelError(f"parameter(s) declared twice: {', '.join(sorted(dup))}")
    return tuple(out)


def exact_number(value: Any) -> sp.Expr:
    """A SymPy value: a Python float becomes the exact decimal of its shortest repr
    (``0.3 -> 3/10``), an int an Integer; SymPy expressions pass through. Strings are refused
    (they must go through the whitelist parser ``asymdesign.io.parse_expression``)."""
    if isinstance(value, sp.Basic):
        return value
    if isinstance(value, bool) or isinstance(value, str):
        raise ModelError(f"{value!r} is not a number or SymPy expression")
    if isinstance(value, (int, np.integer)):
        return sp.Integer(int(value))
    if isinstance(value, (float, np.floating)):
        if not np.isfinite(value):
            raise ModelError(f"{value!r} is not a finite number")
        return sp.Rational(repr(float(value)))
    raise ModelError(f"{value!r} is not a number or SymPy expression")


def _as_sympy_matrix(name: str, value: Any) -> sp.ImmutableMatrix:
    if isinstance(value, sp.MatrixBase):
        mat = sp.ImmutableMatrix(value)
        mat = mat.xreplace({f: sp.Rational(str(f)) for f in mat.atoms(sp.Float)})
    else:
        try:
            rows = [list(r) for r in value]
        except TypeError:
            raise ModelError(f"{name} must be a matrix (list of rows)") from None
        for i, row in enumerate(rows):
            for j, entry in enumerate(row):
                if isinstance(entry, str):
                    raise ModelError(
                        f"{name}[{i}][{j}] is a string: parse expressions with "
                        "asymdesign.io.parse_expression first"
                    )
                if isinstance(entry, bool) or not isinstance(entry, (int, float, sp.Expr)):
                    raise ModelError(f"{name}[{i}][{j}] must be a number or SymPy expression")
        if len({len(r) for r in rows}) > 1:
            raise ModelError(f"{name} has rows of unequal length")
        mat = sp.ImmutableMatrix([[exact_number(e) for e in row] for row in rows])
    if mat.rows == 0:
        raise ModelError(f"{name} is empty")
    if mat.rows != mat.cols:
        raise ModelError(f"{name} must be square (got shape {mat.shape})")
    return mat


class ParametricSystem:
    """``M(s) p'' + Kd(s) p' + Kp(s) p = 0`` with SymPy matrices in declared parameters.

    Parameters
    ----------
    M, Kd, Kp : sympy.Matrix or nested lists of numbers / SymPy expressions
        ``M`` must be symmetric as expressions (checked by simplification). ``Kd`` is any
        square matrix: its symmetric part :attr:`D` is the damping, its skew part :attr:`G`
        (simplified; :attr:`gyroscopic` when not identically zero) the gyroscopic forces, e.g.
        ``Omega g [[0, 1], [-1, 0]]`` with a speed parameter ``Omega``. A constant ``M`` or
        ``D`` must be positive definite (Sylvester's criterion, exactly); otherwise positive
        (semi)definiteness is checked where the system is evaluated (``.at``).
    params : sequence of sympy.Symbol or str
        The parameters, in order. Strings become real symbols. Every free symbol of the matrices
        must be declared.
    name : str, optional

    Raises
    ------
    ModelError
        Undeclared symbols, shapes, non-symmetric ``M``, a constant ``M`` or ``D`` that is not
        positive definite.
    """

    def __init__(self, M: Any, Kd: Any, Kp: Any, params: Sequence[Any], *,
                 name: str | None = None) -> None:
        self.params: tuple[sp.Symbol, ...] = _as_symbols(params)
        mats = {k: _as_sympy_matrix(k, v) for k, v in zip(_MATRICES, (M, Kd, Kp), strict=True)}
        n = mats["M"].rows
        for key, mat in mats.items():
            if mat.shape != (n, n):
                raise ModelError(f"{key} has shape {mat.shape}, but M has shape {(n, n)}")
        declared = set(self.params)
        for key, mat in mats.items():
            extra = mat.free_symbols - declared
            if extra:
                raise ModelError(f"{key} uses undeclared symbol(s): "
                                 f"{', '.join(sorted(str(x) for x in extra))}")
        diff = (mats["M"] - mats["M"].T).applyfunc(sp.simplify)
        if any(e != 0 for e in diff):
            raise ModelError("M is not symmetric")
        Kd = mats["Kd"]
        G = ((Kd - Kd.T) / 2).applyfunc(sp.simplify)
        self._gyroscopic = any(e != 0 for e in G)
        D = ((Kd + Kd.T) / 2).applyfunc(sp.simplify) if self._gyroscopic else Kd
        self._D: sp.ImmutableMatrix = sp.ImmutableMatrix(D)
        self._G: sp.ImmutableMatrix = (sp.ImmutableMatrix(G) if self._gyroscopic
                                       else sp.ImmutableMatrix.zeros(n, n))
        what = {"M": "M is", "Kd": "Kd has a symmetric part D that is" if self._gyroscopic
                else "Kd is"}
        for key, mat in (("M", mats["M"]), ("Kd", self._D)):
            if not mat.free_symbols:  # constant: positive definite by Sylvester's criterion
                for k in range(1, n + 1):
                    minor = sp.nsimplify(mat[:k, :k].det())
                    if not bool(minor > 0):
                        raise ModelError(f"{what[key]} not positive definite (leading minor of "
                                         f"order {k} is {minor})")
        self.M: sp.ImmutableMatrix = mats["M"]
        self.Kd: sp.ImmutableMatrix = mats["Kd"]
        self.Kp: sp.ImmutableMatrix = mats["Kp"]
        self.n: int = n
        self.name = name
        self._numeric: NumericFunctions | None = None

    # --------------------------------------------------------------- parts
    @property
    def Ks(self) -> sp.ImmutableMatrix:
        """Symmetric part ``(Kp + Kp^T)/2``."""
        return sp.ImmutableMatrix((self.Kp + self.Kp.T) / 2)

    @property
    def Ka(self) -> sp.ImmutableMatrix:
        """Skew part ``(Kp - Kp^T)/2``."""
        return sp.ImmutableMatrix((self.Kp - self.Kp.T) / 2)

    @property
    def D(self) -> sp.ImmutableMatrix:
        """Symmetric part ``(Kd + Kd^T)/2`` of the damping (simplified; ``Kd`` itself when
        there is no gyroscopic part)."""
        return self._D

    @property
    def G(self) -> sp.ImmutableMatrix:
        """Gyroscopic (skew) part ``(Kd - Kd^T)/2`` of the damping, simplified (zero when
        there is none)."""
        return self._G

    @property
    def gyroscopic(self) -> bool:
        """True when the skew part :attr:`G` of ``Kd`` is not identically zero."""
        return self._gyroscopic

    @property
    def constant_M_Kd(self) -> bool:
        """True when neither ``M`` nor ``Kd`` depends on the parameters."""
        return not (self.M.free_symbols | self.Kd.free_symbols)

    def symbol(self, name: str | sp.Symbol) -> sp.Symbol:
        """The declared parameter called ``name``."""
        for p in self.params:
            if p == name or p.name == name:
                return p
        raise ModelError(f"unknown parameter {name!s}; declared: "
                         f"{', '.join(p.name for p in self.params) or 'none'}")

    def subs(self, values: Mapping[Any, Any]) -> ParametricSystem:
        """Substitute some parameters (exact values or expressions); the rest stay symbolic."""
        mapping = {self.symbol(k): exact_number(v) for k, v in values.items()}
        for sym, val in mapping.items():
            for flag, test in (("positive", lambda x: x > 0), ("nonnegative", lambda x: x >= 0)):
                if getattr(sym, f"is_{flag}") and val.is_number and not bool(test(val)):
                    raise ModelError(f"parameter {sym} is declared {flag} but fixed to {val}")
        rest = [p for p in self.params if p not in mapping]
        mats = [m.subs(mapping) for m in (self.M, self.Kd, self.Kp)]
        return ParametricSystem(*mats, rest, name=self.name)

    # --------------------------------------------------------------- numeric evaluation
    def _values(self, values: Mapping[Any, Any] | Sequence[float] | float) -> list[Any]:
        if isinstance(values, Mapping):
            given = {self.symbol(k): v for k, v in values.items()}
            missing = [p.name for p in self.params if p not in given]
            if missing:
                raise ModelError(f"missing value(s) for parameter(s): {', '.join(missing)}")
            return [given[p] for p in self.params]
        seq = list(values) if isinstance(values, (list, tuple, np.ndarray)) else [values]
        if len(seq) != len(self.params):
            raise ModelError(f"expected {len(self.params)} parameter value(s), got {len(seq)}")
        return seq

    def at(self, values: Mapping[Any, Any] | Sequence[float] | float) -> System:
        """The numeric :class:`System` at the given parameter values (validated there)."""
        vals = [float(v) for v in self._values(values)]
        f = self.lambdify()
        label = ", ".join(f"{p.name}={v:g}" for p, v in zip(self.params, vals, strict=True))
        return System(f.M(*vals), f.Kd(*vals), f.Kp(*vals),
                      name=f"{self.name or 'system'}({label})")

    def lambdify(self) -> NumericFunctions:
        """NumPy functions ``M(*params)``, ``Kd(*params)``, ``Kp(*params)``.

        Each accepts scalars or broadcastable arrays and returns shape ``(*batch, n, n)``.
        """
        if self._numeric is None:
            self._numeric = NumericFunctions(
                params=self.params,
                M=matrix_function(self.M, self.params),
                Kd=matrix_function(self.Kd, self.params),
                Kp=matrix_function(self.Kp, self.params),
            )
        return self._numeric

    def to_casadi(self, name: str = "system"):
        """A ``casadi.Function`` mapping the parameter vector to ``(M, Kd, Kp)`` (SX graph)."""
        import casadi as ca

        x = ca.SX.sym("p", len(self.params))
        outs = [to_casadi_matrix(m, self.params, x) for m in (self.M, self.Kd, self.Kp)]
        return ca.Function(name, [x], outs, ["p"], list(_MATRICES))

    def __repr__(self) -> str:
        ps = ", ".join(p.name for p in self.params)
        return f"<ParametricSystem{' ' + repr(self.name) if self.name else ''} n={self.n} ({ps})>"


@dataclass(frozen=True)
class NumericFunctions:
    """Vectorized NumPy evaluators of a parametric system's matrices."""

    params: tuple[sp.Symbol, ...]
    M: Callable[..., np.ndarray]
    Kd: Callable[..., np.ndarray]
    Kp: Callable[..., np.ndarray]


def expression_function(expr: sp.Expr, params: Sequence[sp.Symbol]) -> Callable[..., np.ndarray]:
    """Vectorized NumPy function of one expression, broadcasting constants to the input shape."""
    f = sp.lambdify(params, expr, modules="numpy", cse=True)

    def call(*args: Any) -> np.ndarray:
        arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args)) if args else []
        shape = arrays[0].shape if arrays else ()
        return np.broadcast_to(np.asarray(f(*arrays), dtype=float), shape).copy()

    return call


def matrix_function(mat: sp.MatrixBase, params: Sequence[sp.Symbol]) -> Callable[..., np.ndarray]:
    """Vectorized NumPy function of a matrix: returns shape ``(*batch, rows, cols)``."""
    entries = [[expression_function(e, params) for e in row] for row in mat.tolist()]

    def call(*args: Any) -> np.ndarray:
        cols = [np.stack([f(*args) for f in row], axis=-1) for row in entries]
        return np.stack(cols, axis=-2)

    return call


_CASADI_FUNCS = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh",
                 "exp", "log", "sqrt")


def to_casadi_matrix(mat: sp.MatrixBase, params: Sequence[sp.Symbol], x):
    """Translate a SymPy matrix into a CasADi ``SX`` matrix of the symbol vector ``x``."""
    import casadi as ca

    modules = [{name: getattr(ca, name) for name in _CASADI_FUNCS} | {"Abs": ca.fabs,
               "pi": np.pi, "E": np.e}, "math"]
    args = [x[i] for i in range(len(params))]
    out = ca.SX(mat.rows, mat.cols)
    for i in range(mat.rows):
        for j in range(mat.cols):
            fn = sp.lambdify(params, mat[i, j], modules=modules)
            out[i, j] = fn(*args)
    return out
