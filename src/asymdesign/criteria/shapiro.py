"""Theorem 1 of the seed paper (``"shapiro"``): ``gamma < beta sqrt(alpha)`` proves stability.

A. Shapiro, "Stability of second-order asymmetric linear mechanical systems with application to
robot grasping" (Theorem 1, Corollary 2.1); docs/theory.md, "Certificates"::

    alpha = lambda_min(Ks, M),  beta = lambda_min(Kd, M),  gamma = ||L^{-1} Ka L^{-T}||_2
    ratio = gamma / (beta sqrt(alpha)) < 1   =>   asymptotically stable.

Units: ``alpha`` is 1/s^2, ``beta`` 1/s, ``gamma`` 1/s^2, so the ratio is dimensionless.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .registry import Criterion, Interval, register
from .rounding import (
    balance_exponent,
    balanced_pair,
    ldexp,
    maximum,
    safe_quotient,
    sqrt,
    where,
)

INF = np.float64(np.inf)

__all__ = ["CRITERION", "closed_form", "interval", "ratio"]


def ratio(alpha: Any, beta: Any, gamma: Any, gamma_d: Any) -> Any:
    """``gamma / (beta sqrt(alpha))`` (0 where ``gamma = 0``; ``inf`` where ``alpha <= 0``)."""
    alpha, beta, gamma = (np.asarray(x, dtype=np.float64) for x in (alpha, beta, gamma))
    with np.errstate(all="ignore"):
        root = np.sqrt(np.where(alpha > 0, alpha, np.nan))
        r = np.where(gamma == 0, 0.0, gamma / (beta * root))
    return np.where(alpha > 0, r, np.inf)


def interval(a: Any, da: Any, b: Any, db: Any, g: Any, dg: Any, gd: Any, dgd: Any) -> Interval:
    """Ratio, its worst-case lower and upper values over the error boxes, and the margin
    ``beta sqrt(alpha) - gamma`` (system units), on figures balanced so that ``beta sqrt(alpha)
    ~ 1``. Where ``beta sqrt(alpha)`` underflows there is no ratio and no proof. Arrays, under
    ``np.errstate(all="ignore")``."""
    t = balance_exponent(a, b)
    a, da = balanced_pair(a, da, 2, t)
    b, db = balanced_pair(b, db, 1, t)
    g, dg = balanced_pair(g, dg, 2, t)
    den_lo = where((b > db) & (a > da), (b - db) * sqrt(a - da), 0.0)
    den_hi = (b + db) * sqrt(a + da)
    den = b * sqrt(a)
    margin = ldexp(den - g, -2 * t)
    degenerate = (den == 0.0) | (den_hi == 0.0)
    ratio_ = where(degenerate, INF, g / den)
    lo = where(degenerate, where(g > 0, INF, 0.0), maximum(g - dg, 0.0) / den_hi)
    hi = where(degenerate, INF, safe_quotient(g + dg, den_lo))
    return ratio_, lo, hi, margin


def closed_form(f: Any) -> tuple[Any, str]:
    """The condition as a matrix inequality for SymPy derivations (docs/theory.md,
    "Certificates"): ``beta^2 det(M) Ks - (w^T M w) M > 0`` with ``w`` the axial vector of ``Ka``
    (``n <= 3``), or ``None`` when ``beta`` has no closed form. With a gyroscopic damping
    (``f.gyroscopic``) the condition ``beta > gamma (delta + sqrt(delta^2 + 4 alpha)) /
    (2 alpha)``, i.e. ``gamma^2 / beta^2 + delta gamma / beta < alpha`` ("Gyroscopic
    systems", with ``r = gamma / beta``), i.e. ``lambda_min(S, M) > sqrt(P)`` with
    ``S = beta^2 det(M) Ks - (w^T M w) M`` and ``P = beta^2 (v^T M v) (w^T M w)``, as the
    conditions of ``f.exceeds``."""
    if f.beta is None:
        return None, ("beta = lambda_min(Kd, M) is a cubic root depending on the parameters: no "
                      "closed-form Theorem 1 condition; use method='damping_weighted'")
    S = f.beta**2 * f.detM * f.Ks - f.wMw * f.M
    if not f.gyroscopic:
        return S, "condition: beta^2 det(M) Ks - (w^T M w) M > 0, i.e. gamma^2/beta^2 < alpha"
    P = f.beta**2 * f.gMg * f.wMw
    return f.exceeds(S, P), (
        "gyroscopic condition: beta > gamma (delta + sqrt(delta^2 + 4 alpha)) / (2 alpha), i.e. "
        "lambda_min(S, M) > sqrt(P) with S = beta^2 det(M) Ks - (w^T M w) M, "
        "P = beta^2 (v^T M v) (w^T M w) (beta of the symmetric part D of Kd, v the axial vector "
        "of its skew part G; v^T M v = g^2 for n = 2). The numeric certificate reduces alpha by "
        "delta min(gamma/beta, gamma_d) and may certify more")


CRITERION = register(Criterion(
    name="shapiro",
    label="Theorem 1 (shapiro)",
    short_label="Theorem 1",
    condition="gamma < beta*sqrt(alpha)",
    ratio_text="gamma / (beta sqrt(alpha))",
    title_tex=r"Theorem~1: $\gamma < \beta\sqrt{\alpha}$",
    ratio=ratio,
    interval=interval,
    closed_form=closed_form,
    closed_form_gyroscopic=True,
    inverse_in_damping=True,  # beta grows like d, gamma_d shrinks like 1/d
    source='docs/theory.md, "Certificates"',
    color="tab:blue",
))
