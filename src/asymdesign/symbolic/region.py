"""Exact stability regions: characteristic polynomial and Liénard–Chipart conditions
(docs/theory.md, "Exact references").

``p(lambda) = det(lambda^2 M + lambda Kd + Kp) = a_0 lambda^m + a_1 lambda^(m-1) + ... + a_m``,
``m = 2n``, ``a_0 = det M > 0``. Liénard–Chipart: ``p`` is Hurwitz iff every ``a_i > 0`` and the
Hurwitz determinants ``Delta_{m-1}, Delta_{m-3}, ..., Delta_3`` are positive (``Delta_1 = a_1`` is
already among the coefficients). For ``n = 2``: ``a_i > 0`` and
``a_1 a_2 a_3 - a_0 a_3^2 - a_1^2 a_4 > 0``. These are polynomial inequalities in the parameters:
exact stability regions.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import sympy as sp

from .parametric import ParametricSystem
from .sets import ParameterSet, solve_inequalities

__all__ = ["LAMBDA", "ExactRegion", "characteristic_polynomial", "exact_region",
           "hurwitz_determinants", "lienard_chipart"]

#: The eigenvalue symbol of characteristic polynomials.
LAMBDA = sp.Symbol("lambda")

_MAX_N = 4


def characteristic_polynomial(psys: ParametricSystem) -> sp.Poly:
    """``det(lambda^2 M + lambda Kd + Kp)`` as a polynomial in ``LAMBDA`` (degree ``2n``)."""
    if psys.n > _MAX_N:
        raise ValueError(f"symbolic characteristic polynomial limited to n <= {_MAX_N} "
                         f"(got n = {psys.n}); use asymdesign.spectral_abscissa numerically")
    P = LAMBDA**2 * psys.M + LAMBDA * psys.Kd + psys.Kp
    det = sp.expand(P.det(method="berkowitz"))
    return sp.Poly(det, LAMBDA)


def hurwitz_determinants(coeffs: list[sp.Expr]) -> list[sp.Expr]:
    """Leading principal minors ``Delta_1..Delta_m`` of the Hurwitz matrix of ``a_0..a_m``.

    ``H[i, j] = a_{2j - i + 1}`` (0-based ``i, j``; ``a_k = 0`` outside ``0..m``).
    """
    m = len(coeffs) - 1

    def a(k: int) -> sp.Expr:
        return coeffs[k] if 0 <= k <= m else sp.Integer(0)

    H = sp.Matrix(m, m, lambda i, j: a(2 * j - i + 1))
    return [sp.expand(H[:k, :k].det(method="berkowitz")) for k in range(1, m + 1)]


def lienard_chipart(coeffs: list[sp.Expr]) -> list[sp.Expr]:
    """Conditions ``c > 0`` equivalent to the Hurwitz property (with ``a_0 > 0`` assumed).

    Every coefficient ``a_1..a_m`` and the Hurwitz determinants of odd order ``3..m-1``.
    """
    m = len(coeffs) - 1
    delta = hurwitz_determinants(coeffs)
    conds = [sp.factor(c) for c in coeffs[1:]]
    conds += [sp.factor(delta[k - 1]) for k in range(3, m, 2)]
    return [c for c in conds if not (c.is_number and c > 0)]


@dataclass(frozen=True)
class ExactRegion:
    """Exact stability conditions of a parametric system and, for one parameter, the set."""

    charpoly: sp.Poly
    coefficients: tuple[sp.Expr, ...]
    conditions: tuple[sp.Expr, ...]
    set: ParameterSet | None

    def to_dict(self) -> dict[str, Any]:
        return {
            "charpoly": str(self.charpoly.as_expr()),
            "coefficients": [str(c) for c in self.coefficients],
            "conditions": [f"{c} > 0" for c in self.conditions],
            "set": None if self.set is None else self.set.to_dict(),
        }


def exact_region(psys: ParametricSystem, parameter: Any = None, *,
                 domain: sp.Interval | None = None,
                 fixed: Mapping[Any, Any] | None = None) -> ExactRegion:
    """Exact (Liénard–Chipart) stability conditions, and the stable set of one parameter.

    Parameters
    ----------
    psys : ParametricSystem
    parameter : Symbol or str, optional
        The parameter to solve for; the others must be given in ``fixed``. Default: the only
        parameter when there is one.
    domain : sympy.Interval, optional
    fixed : mapping, optional
        Values of the other parameters (substituted exactly).
    """
    sys1 = psys.subs(fixed) if fixed else psys
    poly = characteristic_polynomial(sys1)
    coeffs = [sp.factor(c) for c in poly.all_coeffs()]
    conds = lienard_chipart(coeffs)
    param = _pick_parameter(sys1, parameter)
    pset = None
    if param is not None:
        pset = solve_inequalities(conds, param, domain)
    return ExactRegion(poly, tuple(coeffs), tuple(conds), pset)


def _pick_parameter(psys: ParametricSystem, parameter: Any) -> sp.Symbol | None:
    if parameter is not None:
        sym = psys.symbol(parameter)
        others = [p.name for p in psys.params if p != sym]
        if others:
            raise ValueError(f"fix the other parameter(s) {', '.join(others)} to solve for {sym}")
        return sym
    return psys.params[0] if len(psys.params) == 1 else None
