"""The one rounding model of the certificate figures, shared by the dense, sparse and batched
paths (docs/theory.md, "Rounding").

Every function takes NumPy arrays (one value per system of a batch) or scalars; the per-system
code calls them with scalars, the batched code with arrays, so both evaluate the same IEEE
operations in the same order.

Figure errors (:func:`figure_error`) follow the LAPACK Users' Guide bound for the
symmetric-definite eigenproblem ``A z = lambda B z`` (section 4.10, ``EERRBD = eps / RCONDB^2
* (ANORM/BNORM + |lambda|)``), inflated by ``SAFETY n``, with the condition number
``||B||_1 ||B^{-1}||_2`` from a *proved* bound on ``||B^{-1}||_2`` (:mod:`asymdesign.rigorous`,
Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., Thm 10.3), plus an absolute
floor for gradual underflow. Input errors are charged by :func:`charge_input_error`. Ratios are
evaluated on figures balanced by a power of two (:func:`balance_exponent`,
:func:`balance_figures`), which leaves every ratio unchanged and keeps its products in range.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..rigorous import UNDERFLOW_FLOOR

__all__ = ["EPS", "FORMATION", "RATIO_ROUNDING", "SAFETY", "SUBNORMAL", "TINY",
           "balance_exponent", "balance_figures", "balanced_pair", "charge_input_error",
           "damping_formation_error", "delta_error", "figure_error", "figure_errors", "fmax",
           "gyroscopic_alpha", "ldexp", "maximum", "minimum", "proved_figures", "safe_quotient",
           "sqrt", "where"]

#: Safety factor on the LAPACK-style error estimates.
SAFETY = 8.0
#: Machine epsilon of float64 (``2^-52``).
EPS = float(np.finfo(np.float64).eps)
#: Smallest normal float64.
TINY = float(np.finfo(np.float64).tiny)
#: Smallest subnormal float64: the largest rounding of an exact scaling into that range.
SUBNORMAL = 2.0 ** -1074
#: Relative rounding of the few operations that form a ratio bound from the figures.
RATIO_ROUNDING = 16.0 * EPS
INF = np.float64(np.inf)
#: Relative error bound of ``fl((A +- A^T)/2)`` entrywise: ``u (1 + u)`` with ``u = 2^-53``,
#: rounded up (the halving is exact above the subnormal range; below it the figure errors'
#: underflow floor covers it). The formation of the symmetric damping ``D`` and of the
#: gyroscopic part ``G`` of a nonsymmetric ``Kd``.
FORMATION = 2.0 ** -53 * (1.0 + 2.0 ** -50)


def figure_error(n: int, cond: Any, a_norm: Any, b_norm: Any, value: Any, c_norm: Any,
                 b_inv: Any) -> Any:
    """Error bound of one figure ``lambda(A, B)`` computed by whitening with ``B``.

    ``SAFETY n (eps (cond (||A||/||B|| + |value|) + ||C||_F) + 2^-1060 (||B^-1|| + 1))``: the
    first term is LAPACK's bound for whitening and the eigen-solve (``cond`` a proved upper
    bound on ``kappa_2(B)``); ``||C||_F`` (the whitened matrix) covers the spread of the spectrum
    when a single extreme eigenvalue is asked for; the last term is an absolute floor for gradual
    underflow (each operation below the normal range errs by up to ``2^-1075`` absolutely, which
    the whitening amplifies by at most ``||B^{-1}||``). ``inf`` where the bound cannot be formed
    (``B`` underflowed or is not proved positive definite).
    """
    with np.errstate(all="ignore"):
        err = SAFETY * n * (EPS * (cond * (a_norm / b_norm + np.abs(value)) + c_norm)
                            + UNDERFLOW_FLOOR * (b_inv + 1.0))
        return np.where(np.isfinite(err) & (b_norm > 0.0), err, np.inf)


def delta_error(n: int, cond_m: Any, g_norm: Any, m_norm: Any, delta: Any, fro_g: Any,
                m_inv: Any) -> Any:
    """Error bound of ``delta = ||L^{-1} G L^{-T}||_2`` (the gyroscopic figure; one home for
    the dense per-system and the batched paths).

    The whitening bound of :func:`figure_error` (as for ``gamma``: ``G`` in place of ``Ka``)
    plus the formation error of ``G = fl((Kd - Kd^T)/2)``, at most ``FORMATION ||G||_1`` in
    norm (entrywise ``u (1 + u) |G|``, and ``|| |G| ||_2 <= ||G||_1`` for the skew ``G``),
    whitened by ``||M^{-1}||_2 <= m_inv`` (Weyl), the sum rounded up by ``1 + 4 eps``.
    ``cond_m = ||M||_1 m_inv``, ``g_norm = ||G||_1``, ``fro_g`` the Frobenius norm of the
    whitened ``G``. Arrays or scalars.
    """
    with np.errstate(all="ignore"):
        err = figure_error(n, cond_m, g_norm, m_norm, delta, fro_g, m_inv)
        return (err + FORMATION * g_norm * m_inv) * (1.0 + 4.0 * EPS)


def damping_formation_error(d_norm: Any) -> Any:
    """Spectral-norm bound of the error of ``D = fl((Kd + Kd^T)/2)``, charged as a symmetric
    damping error (``InputUncertainty(Kd=...)``): entrywise at most ``u (1 + u) |D|``, so in
    norm at most ``FORMATION || |D| ||_2 <= FORMATION ||D||_1`` (symmetric ``|D|``), rounded up
    by ``1 + 4 eps``. ``d_norm = ||D||_1``; arrays or scalars."""
    return FORMATION * d_norm * (1 + 4 * EPS)


def figure_errors(n: int, alpha: Any, beta: Any, gamma: Any, gamma_d: Any, m_inv: Any,
                  d_inv: Any, m_norm: Any, d_norm: Any, ks_norm: Any, ka_norm: Any, fro_s: Any,
                  fro_d: Any, fro_a: Any, fro_ar: Any) -> dict[str, Any]:
    """The four figures and their errors (:func:`figure_error`), without input errors.

    ``m_inv``, ``d_inv`` are proved bounds on ``||M^{-1}||_2``, ``||Kd^{-1}||_2``; norms are
    1-norms of ``M``, ``Kd``, ``Ks``, ``Ka`` and Frobenius norms of the whitened ``Ks``, ``Kd``,
    ``Ka`` (by ``M``) and ``Ka`` (by ``Kd``); ``kappa_2 <= ||.||_1 ||.^{-1}||_2``.
    """
    cond_m, cond_d = m_norm * m_inv, d_norm * d_inv
    return {
        "alpha": alpha, "beta": beta, "gamma": gamma, "gamma_d": gamma_d,
        "err_alpha": figure_error(n, cond_m, ks_norm, m_norm, alpha, fro_s, m_inv),
        "err_beta": figure_error(n, cond_m, d_norm, m_norm, beta, fro_d, m_inv),
        "err_gamma": figure_error(n, cond_m, ka_norm, m_norm, gamma, fro_a, m_inv),
        "err_gamma_d": figure_error(n, cond_d, ka_norm, d_norm, gamma_d, fro_ar, d_inv),
        "m_inv": m_inv, "d_inv": d_inv,
    }


def charge_input_error(alpha: Any, beta: Any, gamma: Any, gamma_d: Any, err_alpha: Any,
                       err_beta: Any, err_gamma: Any, err_gamma_d: Any, e_ks: Any, e_kd: Any,
                       e_ka: Any, e_g: Any, m_inv: Any, d_inv: Any) -> tuple[Any, Any, Any, Any]:
    """Errors of the four figures with input errors charged (docs/theory.md, "Rounding" and
    docs/theory.md, "Gyroscopic perturbations").

    ``alpha``, ``beta``, ``gamma`` move by at most ``||E|| ||M^{-1}||``; ``gamma_d`` is at most
    ``(gamma_d + err + ||E_a|| ||Kd^{-1}||) / (1 - ||E_d|| ||Kd^{-1}||)``; a gyroscopic error
    ``G`` adds ``delta min(gamma / beta, gamma_d)`` to ``err_alpha`` (``delta = ||G||
    ||M^{-1}||``). ``m_inv``, ``d_inv`` are proved bounds on ``||M^{-1}||_2``,
    ``||Kd^{-1}||_2``; every input is in the same (scaled) units. Returns the four errors
    (``inf`` where a bound cannot be formed).
    """
    with np.errstate(all="ignore"):
        da = err_alpha + m_inv * e_ks
        db = err_beta + m_inv * e_kd
        dg = err_gamma + m_inv * e_ka
        shrink = d_inv * e_kd  # Kd + F >= (1 - shrink) Kd
        gd_hi = np.where(shrink < 1.0, (gamma_d + err_gamma_d + d_inv * e_ka) / (1.0 - shrink),
                         np.inf)
        dgd = np.maximum(gd_hi - gamma_d, err_gamma_d) * (1.0 + 4.0 * EPS)
        nu_over_d = np.minimum(np.where(beta > db, (gamma + dg) / (beta - db), np.inf),
                               gamma_d + dgd)
        da = da + np.where(e_g > 0.0, m_inv * e_g * nu_over_d, 0.0)
        out = tuple(np.where(np.isfinite(x), x, np.inf) for x in (da, db, dg, dgd))
    return out


# Elementwise operations for arrays and for the scalars of one system. NumPy's functions on
# scalars go through 0-d arrays (about a microsecond each); for ``np.float64`` scalars these
# take the ``math`` route, with the same IEEE results (``sqrt`` and ``ldexp`` are correctly
# rounded in both; NaN propagates as in ``np.maximum``/``np.minimum``). The interval of a
# criterion written with them serves the per-system and the batched path alike.
_SCALARS = (float, np.floating)
_BOOLS = (bool, np.bool_)
_VALUES = (float, np.floating, bool, np.bool_)


def where(cond: Any, a: Any, b: Any) -> Any:
    """``np.where`` (a scalar condition picks one of two scalars)."""
    if isinstance(cond, _BOOLS) and isinstance(a, _VALUES) and isinstance(b, _VALUES):
        return a if cond else b
    return np.where(cond, a, b)


def sqrt(x: Any) -> Any:
    """``np.sqrt`` (NaN for a negative scalar)."""
    if isinstance(x, _SCALARS):
        return np.float64(math.sqrt(x)) if x >= 0.0 else np.float64(math.nan)
    return np.sqrt(x)


def ldexp(x: Any, e: Any) -> Any:
    """``np.ldexp`` (``+-inf`` on overflow)."""
    if isinstance(x, _SCALARS) and isinstance(e, (int, np.integer)):
        try:
            return np.float64(math.ldexp(x, int(e)))
        except OverflowError:
            return np.float64(math.copysign(math.inf, x))
    return np.ldexp(x, e)


def fmax(x: Any, y: Any) -> Any:
    """``np.fmax``: the larger, ignoring a NaN (NaN only if both are NaN)."""
    if isinstance(x, _SCALARS) and isinstance(y, _SCALARS):
        if y != y:
            return x
        return x if (x >= y or y != y) else y
    return np.fmax(x, y)


def proved_figures(a: Any, da: Any, b: Any, db: Any, g: Any, dg: Any, gd: Any,
                   dgd: Any) -> tuple[Any, ...]:
    """The figures as a criterion's ``interval`` may take them: an error that is negative or
    NaN is no bound (``inf``), and so is a norm ``gamma``/``gamma_d`` that is negative or NaN
    (the norm becomes ``inf``). The error model never produces these; this keeps a verdict
    from hand-made or corrupted figures sound."""
    def err(e: Any) -> Any:
        return where(e >= 0.0, e, INF)

    def norm(x: Any) -> Any:
        return where(x >= 0.0, x, INF)

    return a, err(da), b, err(db), norm(g), err(dg), norm(gd), err(dgd)


def maximum(x: Any, y: Any) -> Any:
    """``np.maximum`` (NaN if either is NaN)."""
    if isinstance(x, _SCALARS) and isinstance(y, _SCALARS):
        return x if (x >= y or x != x) else y
    return np.maximum(x, y)


def minimum(x: Any, y: Any) -> Any:
    """``np.minimum`` (NaN if either is NaN)."""
    if isinstance(x, _SCALARS) and isinstance(y, _SCALARS):
        return x if (x <= y or x != x) else y
    return np.minimum(x, y)


def binary_exponent(x: Any) -> Any:
    """The exponent ``e`` of ``x = m 2^e``, ``0.5 <= |m| < 1`` (``np.frexp(x)[1]``; 0 for
    zero, infinities and NaN)."""
    if isinstance(x, _SCALARS):
        return math.frexp(x)[1] if math.isfinite(x) else 0
    return np.frexp(x)[1]


def balance_exponent(alpha: Any, beta: Any = None) -> Any:
    """Time-scaling exponent ``t`` that brings a criterion's denominator near 1.

    The ratios of the criteria are invariant under ``alpha -> 4^t alpha``, ``gamma -> 4^t
    gamma``, ``beta -> 2^t beta``, ``gamma_d -> 2^t gamma_d`` (the time scaling of
    :mod:`asymdesign.scaling`); evaluating them on balanced figures keeps the products and
    quotients in range whatever the system's units (a denominator that overflows would
    otherwise make a ratio 0). With ``beta``: ``beta sqrt(alpha) ~ 1`` (Theorem 1); without:
    ``sqrt(alpha) ~ 1`` (damping-weighted). Arrays or scalars; ``t = 0`` where a figure is not
    positive and finite.
    """
    ok = (alpha > 0.0) & (alpha < np.inf)  # False for NaN too
    ea = binary_exponent(alpha)
    if beta is None:
        return _where_int(ok, -(ea // 4))
    ok = ok & (beta > 0.0) & (beta < np.inf)
    return _where_int(ok, -((2 * binary_exponent(beta) + ea) // 4))


def _where_int(ok: Any, t: Any) -> Any:
    if isinstance(ok, _BOOLS):
        return int(t) if ok else 0
    return np.where(ok, t, 0)


def balanced_pair(value: Any, err: Any, power: int, t: Any) -> tuple[Any, Any]:
    """A figure and its error time-scaled by ``2^(power t)`` (exact ``ldexp``; ``power`` 2
    for ``alpha``, ``gamma``, 1 for ``beta``, ``gamma_d``), the error grown by the smallest
    subnormal to cover a result that lands below the normal range. Call under
    ``np.errstate(all="ignore")`` (a scaling may overflow to ``inf``)."""
    e = power * t
    return ldexp(value, e), ldexp(err, e) + SUBNORMAL


def balance_figures(t: Any, alpha: Any, err_alpha: Any, beta: Any, err_beta: Any, gamma: Any,
                    err_gamma: Any, gamma_d: Any, err_gamma_d: Any) -> tuple[Any, ...]:
    """All four figures and errors balanced by :func:`balanced_pair`, in argument order."""
    with np.errstate(all="ignore"):
        return (*balanced_pair(alpha, err_alpha, 2, t), *balanced_pair(beta, err_beta, 1, t),
                *balanced_pair(gamma, err_gamma, 2, t),
                *balanced_pair(gamma_d, err_gamma_d, 1, t))


def safe_quotient(num: Any, den: Any) -> Any:
    """``num / den`` as an upper bound: infinite unless ``num`` is finite and ``den`` finite
    and positive (a NaN or infinite numerator is no bound). Call under
    ``np.errstate(all="ignore")``."""
    ok = (den > 0.0) & (den < np.inf) & (num > -np.inf) & (num < np.inf)
    if isinstance(ok, _BOOLS):
        return num / den if ok else np.float64(np.inf)
    return np.where(ok, num / den, np.inf)


def gyroscopic_alpha(a: Any, da: Any, b: Any, db: Any, g: Any, dg: Any, gd: Any, dgd: Any,
                     dl: Any, ddl: Any) -> tuple[Any, Any]:
    """``alpha`` of a gyroscopic system as every criterion takes it, with its error:
    ``alpha_G = alpha - delta r``, ``r = min(gamma / beta, gamma_d)`` (docs/theory.md,
    "Gyroscopic systems").

    For an eigenvector ``x`` (``x* M x = 1``) the scalars ``d = x* D x >= beta``,
    ``k = x* Ks x >= alpha``, ``i g = x* G x`` (``|g| <= delta``) and ``i nu = x* N x``
    (``|nu| <= min(gamma, gamma_d d)``, so ``|nu| / d <= r``) give
    ``d^2 k + d g nu - nu^2 >= d^2 (alpha_G - (nu/d)^2)``; the criteria bound ``(nu/d)^2`` by
    ``gamma^2 / beta^2`` (Theorem 1) or ``gamma_d^2`` (damping-weighted), so
    ``gamma < beta sqrt(alpha_G)`` is ``beta > gamma (delta + sqrt(delta^2 + 4 alpha)) /
    (2 alpha)`` and ``gamma_d < sqrt(alpha_G)`` is ``gamma_d (gamma_d + delta) < alpha``
    when ``r`` is attained by the criterion's own bound (the other makes them sharper).

    The returned error ``e`` bounds both sides: ``alpha_G - e`` is at most ``alpha - da -
    (delta + ddl) r_hi`` and ``alpha_G + e`` at least ``alpha + da - (delta - ddl) r_lo``, with
    ``r_hi``, ``r_lo`` the extreme values of ``r`` over the error boxes, plus ``8 eps`` of the
    magnitudes for the few roundings here (each relative ``u``; fewer than eight in a chain)
    and the smallest subnormal. Where ``alpha_G`` is not positive it is returned as 0 (every
    criterion then fails: ratio ``inf``), with error 0 where even its upper bound is not
    positive (the criterion then fails over the whole box: "not certified", not
    "inconclusive"). Without a gyroscopic part (``dl = ddl = 0``) this is
    ``(a, da)`` unchanged. Arrays or scalars, under ``np.errstate(all="ignore")``.
    """
    gyro = (dl > 0.0) | (ddl > 0.0)
    r = minimum(where(b > 0.0, g / b, INF), gd)
    r_hi = minimum(where(b > db, (g + dg) / (b - db), INF), gd + dgd)
    r_lo = minimum(maximum(g - dg, 0.0) / (b + db), maximum(gd - dgd, 0.0))
    up = where(r_hi > 0.0, (dl + ddl) * r_hi, 0.0)           # >= delta r over the boxes
    down = where(r_lo > 0.0, maximum(dl - ddl, 0.0) * r_lo, 0.0)  # <= delta r over the boxes
    shift = where(r > 0.0, dl * r, 0.0)
    a_g = maximum(a - shift, 0.0)  # where it is not positive the criterion fails: ratio inf
    lo, hi = a - da - up, a + da - down
    slack = 8.0 * EPS * (np.abs(a) + da + up + shift) + SUBNORMAL
    err = maximum(a_g - lo, hi - a_g) + slack
    err = where(err >= 0.0, err, INF)  # NaN (an infinite r against 0) is no bound
    # alpha_G <= 0 over the whole box: every criterion fails there (not merely inconclusive)
    err = where(hi + slack + down * 8.0 * EPS <= 0.0, 0.0, err)
    return where(gyro, a_g, a), where(gyro, err, da)
