"""Design parametrizations for the nonlinear (CasADi + IPOPT) designs.

:class:`Parametrization` is ``p -> (M(p), Kd(p), Kp(p))`` as a CasADi function (from a
``ParametricSystem``, an ``AffineFamily`` or a CasADi function), with the rounding bound of the
matrices it forms. The user's objective and constraints (strings, SymPy expressions, callables or
CasADi expressions) become CasADi expressions of the design variables here
(:func:`casadi_expression`, :func:`user_constraints`), and bounds a box (:func:`design_box`).
Used by :mod:`asymdesign.design.nonlinear`, which re-exports :class:`Parametrization`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from ..criteria import InputUncertainty
from ..errors import ModelError
from ..symbolic.parametric import ParametricSystem, to_casadi_matrix
from ..system import System
from .family import AffineFamily, LinearConstraints
from .ipopt_options import casadi_module

__all__ = ["Parametrization", "casadi_expression", "design_box", "numeric_roots",
           "symbolic_parameters", "sympy_to_casadi", "user_constraints"]


@dataclass(frozen=True)
class Parametrization:
    """``p -> (M(p), Kd(p), Kp(p))`` as a CasADi function, with its symbolic origin if any.

    Attributes
    ----------
    function : casadi.Function
        One vector input of length ``dim``, three ``n x n`` outputs.
    dim, n : int
    names : tuple of str
    psys : ParametricSystem or None
    input_error : callable or None
        ``x -> InputUncertainty``, the rounding bound of the matrices :meth:`system` forms at ``x``
        (:meth:`AffineFamily.input_error` for an affine family: ``K0 + sum_i x_i K_i`` can
        cancel); charged to every certificate of the design. ``None``: no bound is known and
        the evaluated float matrices are certified as they are.
    """

    function: Any
    dim: int
    n: int
    names: tuple[str, ...]
    psys: ParametricSystem | None = None
    input_error: Callable[[np.ndarray], InputUncertainty] | None = None

    @classmethod
    def create(cls, param: Any) -> Parametrization:
        """From a ``ParametricSystem`` (via ``to_casadi``), an ``AffineFamily`` or a
        ``casadi.Function``."""
        ca = casadi_module()
        if isinstance(param, Parametrization):
            return param
        if isinstance(param, AffineFamily):
            return cls._from_family(param)
        psys = param if isinstance(param, ParametricSystem) else None
        F = param.to_casadi() if psys is not None else param
        if not isinstance(F, ca.Function):
            raise ModelError("the parametrization must be a ParametricSystem, an AffineFamily or a "
                             "casadi.Function")
        if F.n_in() != 1 or F.n_out() != 3:
            raise ModelError(f"the casadi.Function must map one vector to (M, Kd, Kp); it has "
                             f"{F.n_in()} input(s) and {F.n_out()} output(s)")
        shapes = [F.size_out(i) for i in range(3)]
        n = shapes[0][0]
        if any(s != (n, n) for s in shapes):
            raise ModelError(f"M, Kd, Kp must be square of one size (got shapes {shapes})")
        dim = F.numel_in(0)
        names = (tuple(p.name for p in psys.params) if psys is not None
                 else tuple(f"p{i}" for i in range(dim)))
        return cls(F, dim, n, names, psys)

    @classmethod
    def _from_family(cls, fam: AffineFamily) -> Parametrization:
        ca = casadi_module()
        x = ca.SX.sym("x", fam.dim)
        Kp = ca.SX(ca.DM(fam.K0))
        for i, K in enumerate(fam.K):
            Kp = Kp + x[i] * ca.DM(K)
        Kd = ca.SX(ca.DM(fam.Kd))
        if fam.varying_damping:  # Kd(x) = Kd + sum_i x_i D_i (input_error charges its rounding)
            for i, Di in enumerate(fam.D):
                Kd = Kd + x[i] * ca.DM(Di)
        F = ca.Function("family", [x], [ca.DM(fam.M), Kd, Kp], ["p"], ["M", "Kd", "Kp"])
        return cls(F, fam.dim, fam.n, tuple(fam.names), input_error=fam.input_error)

    def error(self, x: Sequence[float]) -> InputUncertainty | None:
        """:attr:`input_error` at ``x`` (``None`` when no bound is known)."""
        return None if self.input_error is None else self.input_error(np.ravel(x))

    def matrices(self, x: Sequence[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Numeric ``M, Kd, Kp`` at ``x``."""
        out = self.function(np.asarray(x, dtype=np.float64))
        return tuple(np.array(m.full(), dtype=np.float64) for m in out)  # type: ignore[return-value]

    def system(self, x: Sequence[float]) -> System:
        """The validated :class:`System` at ``x`` (``ModelError`` where ``M`` or ``Kd`` is not
        positive definite)."""
        M, Kd, Kp = self.matrices(x)
        label = ", ".join(f"{nm}={v:g}" for nm, v in zip(self.names, np.ravel(x), strict=True))
        return System(M, Kd, Kp, name=f"design({label})")


def symbolic_parameters(par: Parametrization):
    """A symbol vector ``p`` (SX when the function expands, else MX) and ``M, Kd, Kp`` of it."""
    ca = casadi_module()
    F = par.function
    if not F.is_a("SXFunction"):
        try:
            F = F.expand()
        except RuntimeError:
            p = ca.MX.sym("p", par.dim)
            return p, F(p)
    p = ca.SX.sym("p", par.dim)
    return p, F(p)


# ---------------------------------------------------------------------------------------------
# objectives and constraints
# ---------------------------------------------------------------------------------------------
def casadi_expression(spec: Any, p: Any, par: Parametrization, symbol: Any, what: str) -> Any:
    """A CasADi column expression of ``p`` from a user specification (see design_nonlinear)."""
    ca = casadi_module()
    if isinstance(spec, ca.Function):
        if spec.n_in() != 1 or spec.numel_in(0) != par.dim:
            raise ModelError(f"{what}: the casadi.Function must take one vector of length "
                             f"{par.dim}")
        return ca.vec(spec(p))
    if isinstance(spec, (ca.SX, ca.MX)):
        if symbol is None:
            raise ModelError(f"{what}: a CasADi expression needs its parameter symbol "
                             "(pass symbol=...) or use a casadi.Function / callable")
        return ca.vec(ca.Function("spec", [symbol], [spec])(p))
    if isinstance(spec, str):
        if spec not in par.names:
            raise ModelError(f"{what}: unknown parameter {spec!r}; parameters: "
                             f"{', '.join(par.names)}")
        return p[par.names.index(spec)]
    if isinstance(spec, sp.Basic):
        return sympy_to_casadi(spec, p, par, what)
    if callable(spec):
        return ca.vec(spec(p))
    vec = np.asarray(spec, dtype=np.float64).ravel()
    if vec.shape != (par.dim,):
        raise ModelError(f"{what}: a linear objective needs {par.dim} coefficient(s), got "
                         f"{vec.size}")
    return ca.dot(ca.DM(vec), p)


def sympy_to_casadi(expr: sp.Basic, p: Any, par: Parametrization, what: str) -> Any:
    ca = casadi_module()
    if par.psys is None:
        raise ModelError(f"{what}: SymPy expressions need a ParametricSystem parametrization")
    params = par.psys.params
    extra = sp.Matrix([expr]).free_symbols - set(params)
    if extra:
        raise ModelError(f"{what}: undeclared symbol(s) {', '.join(sorted(map(str, extra)))}")
    if isinstance(p, ca.MX):
        raise ModelError(f"{what}: SymPy expressions need an SX parametrization")
    mat = expr if isinstance(expr, sp.MatrixBase) else sp.Matrix([expr])
    return ca.vec(to_casadi_matrix(numeric_roots(sp.Matrix(mat)), params, p))


def numeric_roots(mat: sp.MatrixBase) -> sp.MatrixBase:
    """Replace algebraic numbers (``CRootOf``) by 30-digit floats (lambdify cannot translate)."""
    roots = set().union(*(e.atoms(sp.CRootOf) for e in mat))
    if not roots:
        return mat
    return mat.xreplace({r: sp.Float(r.evalf(30), 30) for r in roots})


def user_constraints(constraints: Any, p: Any, par: Parametrization, symbol: Any) -> Any:
    """``g(p)`` (all entries must be ``<= 0``) stacked into one column, or None."""
    ca = casadi_module()
    if constraints is None:
        return None
    items = constraints if isinstance(constraints, (list, tuple)) else [constraints]
    rows = []
    for k, item in enumerate(items):
        if isinstance(item, LinearConstraints):
            item.check(par.dim)
            if item.A is not None:
                rows.append(ca.mtimes(ca.DM(np.atleast_2d(item.A)), p)
                            - ca.DM(np.atleast_1d(item.b)))
            continue
        rows.append(casadi_expression(item, p, par, symbol, f"constraint {k}"))
    return ca.vertcat(*rows) if rows else None


def design_box(par: Parametrization, lb: Any, ub: Any, constraints: Any) -> tuple[np.ndarray, ...]:
    def vec(v: Any, fill: float) -> np.ndarray:
        if v is None:
            return np.full(par.dim, fill)
        out = np.atleast_1d(np.asarray(v, dtype=np.float64)).ravel()
        if out.shape == (1,) and par.dim > 1:
            out = np.full(par.dim, out[0])
        if out.shape != (par.dim,):
            raise ModelError(f"bounds need {par.dim} entries, got {out.size}")
        return out

    lo, hi = vec(lb, -np.inf), vec(ub, np.inf)
    items = constraints if isinstance(constraints, (list, tuple)) else [constraints]
    for item in items:
        if isinstance(item, LinearConstraints):
            if item.lower is not None:
                lo = np.maximum(lo, item.lower)
            if item.upper is not None:
                hi = np.minimum(hi, item.upper)
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
        raise ModelError("lower bounds exceed upper bounds (or are NaN): the box is empty")
    return lo, hi
