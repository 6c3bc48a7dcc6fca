"""The damping-weighted bound (``"damping_weighted"``): ``gamma_d < sqrt(alpha)``.

docs/theory.md, "Certificates"::

    gamma_d = rho(Kd^{-1} Ka) = ||R^{-1} Ka R^{-T}||_2   (Kd = R R^T)
    ratio = gamma_d / sqrt(alpha) < 1   =>   asymptotically stable.

Never weaker than Theorem 1, since ``gamma_d <= gamma / beta``. Units: ``gamma_d`` is 1/s and
``sqrt(alpha)`` 1/s, so the ratio is dimensionless. The proof needs ``Kd`` positive definite.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import shapiro
from .registry import Criterion, Interval, register
from .rounding import (
    balance_exponent,
    balanced_pair,
    ldexp,
    maximum,
    minimum,
    safe_quotient,
    sqrt,
    where,
)

INF = np.float64(np.inf)

__all__ = ["CRITERION", "closed_form", "interval", "ratio"]


def ratio(alpha: Any, beta: Any, gamma: Any, gamma_d: Any) -> Any:
    """``gamma_d / sqrt(alpha)`` (0 where ``gamma_d = 0``; ``inf`` where ``alpha <= 0``)."""
    alpha, gamma_d = (np.asarray(x, dtype=np.float64) for x in (alpha, gamma_d))
    with np.errstate(all="ignore"):
        root = np.sqrt(np.where(alpha > 0, alpha, np.nan))
        r = np.where(gamma_d == 0, 0.0, gamma_d / root)
    return np.where(alpha > 0, r, np.inf)


def interval(a: Any, da: Any, b: Any, db: Any, g: Any, dg: Any, gd: Any, dgd: Any) -> Interval:
    """Ratio, worst-case lower and upper values and the margin ``sqrt(alpha) - gamma_d``
    (system units), on figures balanced so that ``sqrt(alpha) ~ 1``.

    Since ``gamma_d <= gamma / beta``, Theorem 1's upper value is an upper value here too;
    taking the smaller keeps "damping_weighted certifies whatever shapiro certifies" true under
    rounding as well. When ``beta`` is zero within its error (a Cholesky factorization can
    succeed on an exactly indefinite float matrix) the upper value is infinite. Arrays, under
    ``np.errstate(all="ignore")``.
    """
    hi_theorem1 = shapiro.interval(a, da, b, db, g, dg, gd, dgd)[2]
    kd_definite = b > db
    t = balance_exponent(a)
    a, da = balanced_pair(a, da, 2, t)
    gd, dgd = balanced_pair(gd, dgd, 1, t)
    root = sqrt(a)
    den_lo = where(a > da, sqrt(a - da), 0.0)
    hi = where(kd_definite, minimum(safe_quotient(gd + dgd, den_lo), hi_theorem1), INF)
    margin = ldexp(root - gd, -t)
    return gd / root, maximum(gd - dgd, 0.0) / sqrt(a + da), hi, margin


def closed_form(f: Any) -> tuple[Any, str]:
    """The condition as a matrix inequality for SymPy derivations (docs/theory.md,
    "Certificates"): ``det(Kd) Ks - (w^T Kd w) M > 0``. With a gyroscopic damping
    (``f.gyroscopic``; ``Kd`` is then its symmetric part ``D``) the condition ``gamma_d
    (gamma_d + delta) < alpha`` ("Gyroscopic systems"), i.e. ``lambda_min(S, M) > sqrt(P)``
    with ``S = det(D) Ks - (w^T D w) M`` and ``P = det(D) (w^T D w) (v^T M v) / det M``
    (``S / det D = Ks - gamma_d^2 M``, ``sqrt(P) / det D = delta gamma_d``), as the conditions
    of ``f.exceeds``."""
    S = f.detKd * f.Ks - f.wDw * f.M
    if not f.gyroscopic:
        return S, "condition: det(Kd) Ks - (w^T Kd w) M > 0, i.e. gamma_d^2 < alpha"
    P = f.detKd * f.wDw * f.gMg / f.detM
    return f.exceeds(S, P), (
        "gyroscopic condition: gamma_d (gamma_d + delta) < alpha, i.e. lambda_min(S, M) > "
        "sqrt(P) with S = det(D) Ks - (w^T D w) M, P = det(D) (w^T D w) (v^T M v) / det(M) "
        "(D, G the symmetric and skew parts of Kd, v the axial vector of G; w^T D w = k_a^2, "
        "v^T M v = g^2 for n = 2)")


CRITERION = register(Criterion(
    name="damping_weighted",
    label="damping-weighted",
    short_label="damping-weighted",
    condition="gamma_d < sqrt(alpha)",
    ratio_text="gamma_d / sqrt(alpha)",
    title_tex=r"damping-weighted bound: $\gamma_d = \rho(K_d^{-1}K_a) < \sqrt{\alpha}$",
    ratio=ratio,
    interval=interval,
    closed_form=closed_form,
    closed_form_gyroscopic=True,
    inverse_in_damping=True,  # beta grows like d, gamma_d shrinks like 1/d
    source='docs/theory.md, "Certificates"',
    color="tab:orange",
))
