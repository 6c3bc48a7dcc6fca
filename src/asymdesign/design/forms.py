"""The design forms of each criterion: one dispatch table for the design problems.

A criterion enters the design problems through its *design forms*:

* the conic (cvxpy) form of :mod:`asymdesign.design.convex`: which normalized skew coefficients
  of the whitened affine family make up its left-hand side
  ``sigma_max(skew(x)) <= sqrt(lambda_min(Ks~(x)))``, and its LMIs at a fixed stiffness level
  ``a`` in :func:`asymdesign.design.convex.min_damping`;
* the nonlinear (CasADi) form of :mod:`asymdesign.design.nonlinear`: its level variables, the
  matrices that must be positive definite, the starting levels and when the closed-form
  conditions of :func:`asymdesign.symbolic.derive` are unavailable.

:func:`design_form` looks a criterion up; a criterion without design forms is refused with a
:class:`~asymdesign.errors.ModelError`. Adding a criterion to the design problems is one more
:class:`DesignForm` in :data:`DESIGN_FORMS`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from ..criteria import METHODS, Invariants
from ..errors import ModelError
from .ipopt_options import casadi_module

__all__ = ["BEST_DESIGN_CRITERION", "DESIGN_FORMS", "PROOF_DESIGN_METHODS", "DesignForm",
           "design_form", "design_method"]

#: Proof methods that a design may use in place of a criterion's conic form: the segment from
#: the start proved piecewise (:func:`asymdesign.proofs.certify_interval`), one variable only.
PROOF_DESIGN_METHODS = ("lyapunov",)

#: The criterion that ``method="best"`` designs with: the damping-weighted certified set contains
#: Theorem 1's, also under rounding (docs/theory.md, "Certificates").
BEST_DESIGN_CRITERION = "damping_weighted"


def _symmetric_block(X: Any, S: Any) -> Any:
    """``[[X, S], [S^T, X]]`` symmetrized for cvxpy (exactly symmetric data)."""
    B = cp.bmat([[X, S], [S.T, X]])
    return 0.5 * (B + B.T)


@dataclass(frozen=True)
class DesignForm:
    """How one criterion enters the convex and nonlinear design problems.

    Attributes
    ----------
    name : str
        The criterion (a name of ``asymdesign.criteria.METHODS``).
    skew_terms : callable
        ``WhitenedFamily -> tuple of ndarray``: the normalized skew coefficients of the
        left-hand side ``sigma_max(skew(x))``.
    level_constraints : callable
        ``(Kd~(y), Ka~(x), s, I) -> list of cvxpy constraints``: the criterion at the fixed level
        ``a`` (``s = sqrt(a) / (1 + margin)``) of ``min_damping``.
    nlp_levels : tuple of str
        Names of the level variables of the nonlinear formulation.
    nlp_blocks : callable
        ``(M, Kd, Kp, levels, p) -> list`` of CasADi matrices that must be positive definite.
    initial_levels : callable
        ``Invariants -> ndarray``: starting levels at a start point (between the bounds they
        certify when the start is certified).
    closed_form_obstacle : callable
        ``(n, psys) -> str``: why derive()'s closed form is unavailable for the
        ``ParametricSystem`` ``psys`` with ``n`` degrees of freedom (``""`` when it is available;
        the caller checks ``n <= 3``).
    """

    name: str
    skew_terms: Callable[[Any], tuple[np.ndarray, ...]]
    level_constraints: Callable[[Any, Any, Any, np.ndarray], list[Any]]
    nlp_levels: tuple[str, ...]
    nlp_blocks: Callable[[Any, Any, Any, Any, Any], list[Any]]
    initial_levels: Callable[[Invariants], np.ndarray]
    closed_form_obstacle: Callable[[int, Any], str]


# ---------------------------------------------------------------------------------------------
# Theorem 1: gamma < beta sqrt(alpha)
# ---------------------------------------------------------------------------------------------
def _shapiro_level(kd: Any, ka: Any, s: Any, eye: np.ndarray) -> list[Any]:
    b = cp.Variable(nonneg=True)
    return [kd - b * eye >> 0, cp.sigma_max(ka) <= s * b]


def _shapiro_blocks(M: Any, Kd: Any, Kp: Any, lv: Any, p: Any) -> list[Any]:
    ca = casadi_module()
    Ks, Ka = 0.5 * (Kp + Kp.T), 0.5 * (Kp - Kp.T)
    a, b = lv[0], lv[1]
    return [Ks - a * M, Kd - b * M,
            ca.vertcat(ca.horzcat(M, Ka), ca.horzcat(Ka.T, b * b * a * M))]


def _shapiro_levels(inv: Invariants) -> np.ndarray:
    alpha, beta = inv.alpha, inv.beta
    ratio = inv.gamma / (beta * math.sqrt(alpha)) if alpha > 0 else math.inf
    t = 0.5 * (1.0 + ratio ** (2.0 / 3.0)) if ratio < 1 else 0.9
    return np.array([max(t * alpha, 1e-6), max(t * beta, 1e-6)])


def _shapiro_obstacle(n: int, psys: Any) -> str:
    if n == 3 and not psys.constant_M_Kd:
        return ("Theorem 1 with n = 3 and parametric M or Kd has no closed-form beta; "
                "use the Cholesky formulation or method='damping_weighted'")
    return ""


# ---------------------------------------------------------------------------------------------
# damping-weighted: rho(Kd^{-1} Ka) < sqrt(alpha)
# ---------------------------------------------------------------------------------------------
def _damping_level(kd: Any, ka: Any, s: Any, eye: np.ndarray) -> list[Any]:
    return [_symmetric_block(s * kd, ka) >> 0]


def _damping_blocks(M: Any, Kd: Any, Kp: Any, lv: Any, p: Any) -> list[Any]:
    ca = casadi_module()
    Ks, Ka = 0.5 * (Kp + Kp.T), 0.5 * (Kp - Kp.T)
    a = lv[0]
    out = [Ks - a * M, ca.vertcat(ca.horzcat(Kd, Ka), ca.horzcat(Ka.T, a * Kd))]
    if ca.depends_on(M, p):
        out.append(M)
    return out


def _damping_levels(inv: Invariants) -> np.ndarray:
    alpha = inv.alpha
    g2 = inv.gamma_d ** 2
    a = 0.5 * (g2 + alpha) if alpha > g2 else max(0.5 * (max(alpha, 0.0) + g2), 1e-6)
    return np.array([a])


def _no_obstacle(n: int, psys: Any) -> str:
    return ""


#: The design forms by criterion name.
DESIGN_FORMS: dict[str, DesignForm] = {
    "shapiro": DesignForm("shapiro", lambda wf: wf.ka, _shapiro_level, ("a", "b"),
                          _shapiro_blocks, _shapiro_levels, _shapiro_obstacle),
    "damping_weighted": DesignForm("damping_weighted", lambda wf: wf.ka_d, _damping_level,
                                   ("a",), _damping_blocks, _damping_levels, _no_obstacle),
}


def design_form(method: str) -> DesignForm:
    """The design forms of the criterion ``method``.

    Raises
    ------
    ModelError
        When ``method`` is a criterion without design forms.
    ValueError
        When ``method`` names no criterion.
    """
    form = DESIGN_FORMS.get(method)
    if form is not None:
        return form
    if method in METHODS:
        raise ModelError(f"the criterion {method!r} has no design form: it certifies systems but "
                         f"cannot constrain a design (criteria with design forms: "
                         f"{', '.join(DESIGN_FORMS)})")
    raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")


def design_method(method: str, *, best: bool = True, proofs: bool = False) -> str:
    """``method`` checked for a design form; ``"best"`` (when allowed) means
    :data:`BEST_DESIGN_CRITERION`; with ``proofs=True`` a name of :data:`PROOF_DESIGN_METHODS`
    is accepted as it is (the caller designs with the proof instead of a conic form).

    Raises
    ------
    ValueError
        For an unknown name (``"best"`` and the proof methods listed as choices when allowed).
    ModelError
        For a criterion without design forms.
    """
    if best and method == "best":
        return BEST_DESIGN_CRITERION
    if proofs and method in PROOF_DESIGN_METHODS:
        return method
    if method not in METHODS:
        extra = (", best" if best else "") + ("".join(f", {m}" for m in PROOF_DESIGN_METHODS)
                                               if proofs else "")
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}{extra}")
    return design_form(method).name
