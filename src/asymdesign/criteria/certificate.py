"""Certificates: the verdict of a registered criterion on a system's figures.

:func:`certify` computes the figures once (:mod:`asymdesign.criteria.invariants`), evaluates
the criterion's rounding interval (:mod:`asymdesign.criteria.registry`) and applies the one
verdict rule :func:`~asymdesign.criteria.registry.decide`: ``certified`` only when the whole
interval of the ratio, widened by the relative band ``rtol``, lies below 1; a ratio whose
interval touches 1 is ``inconclusive``, never ``certified``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..deprecation import renamed_keyword
from ..display import render
from ..errors import ModelError
from ..system import System
from .invariants import InputUncertainty, Invariants, invariants
from .registry import (
    BEST,
    Criterion,
    CriterionNames,
    check_method,
    criterion_interval,
    decide,
    get,
    names,
)

__all__ = ["DEFAULT_RTOL", "METHODS", "SEMIDEFINITE_REASON", "Certificate", "best_of",
           "certificate_from_invariants", "certificates", "certify", "min_damping_scale"]

#: The registered criteria, weakest first (a live view of the registry).
METHODS = CriterionNames()
#: Default relative half-width of the inconclusive band around ratio = 1.
DEFAULT_RTOL = 1e-9
#: The reason of every certificate of a system whose ``Kd`` is only positive semidefinite
#: (``Invariants.damping_definite`` False; docs/theory.md, "The problem").
SEMIDEFINITE_REASON = "Kd is only positive semidefinite (beta = 0): criterion not applicable"


@dataclass(frozen=True)
class Certificate:
    """Verdict of one sufficient stability criterion.

    Attributes
    ----------
    method : str
        The criterion's registered name, e.g. ``"shapiro"`` or ``"damping_weighted"`` (for
        ``certify(..., method="best")``, the winner).
    alpha, beta, gamma, gamma_d : float
        The invariants (all four are reported whatever the method).
    margin : float
        ``beta*sqrt(alpha) - gamma`` (shapiro) or ``sqrt(alpha) - gamma_d`` (damping_weighted);
        ``-inf`` when not applicable.
    ratio : float
        ``gamma/(beta*sqrt(alpha))`` or ``gamma_d/sqrt(alpha)``; certified iff ``ratio < 1``
        outside the band; ``inf`` when not applicable.
    certified : bool
        True only when asymptotic stability is proven despite rounding.
    applicable : bool
        False when ``Ks`` is not positive definite (``alpha <= 0``) or ``Kd`` only positive
        semidefinite (``beta = 0``): the criterion says nothing.
    inconclusive : bool
        True when rounding errors (or ``rtol``) do not allow a verdict: ratio within the band of 1,
        or ``alpha``/``beta`` indistinguishable from 0.
    admissible_scale : float
        ``t* = 1/ratio``: ``Ka`` scaled by any ``|t| < t*`` stays certified (``inf`` for
        ``Ka = 0``, ``0`` when not applicable). Near ``t*`` the verdict is inconclusive.
    tolerance : float
        Relative half-width of the band actually used (at least ``rtol``).
    reason : str
        One sentence explaining the verdict.
    """

    method: str
    alpha: float
    beta: float
    gamma: float
    gamma_d: float
    margin: float
    ratio: float
    certified: bool
    applicable: bool
    inconclusive: bool
    admissible_scale: float
    tolerance: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python fields (floats may be ``inf``; see ``asymdesign.files.dumps_json``)."""
        return asdict(self)

    def _repr_html_(self) -> str:
        """HTML table for notebooks (:func:`asymdesign.report.html.certificate_html`, registered
        with :mod:`asymdesign.display`)."""
        return render("certificate_html", self)

    @property
    def verdict(self) -> str:
        """``"certified"``, ``"not certified"``, ``"inconclusive"`` or ``"not applicable"``."""
        if self.certified:
            return "certified"
        if self.inconclusive:
            return "inconclusive"
        return "not certified" if self.applicable else "not applicable"




def certificate_from_invariants(inv: Invariants, method: str | Criterion,
                                rtol: float) -> Certificate:
    """The :class:`Certificate` of criterion ``method`` (a name or a :class:`Criterion`) on the
    figures ``inv``.

    The same computation as the batched path (:func:`asymdesign.certify_batch`): the
    criterion's ``interval`` and :func:`~asymdesign.criteria.registry.decide` on the figures,
    so the batch's ``result[i]`` equals this bit for bit.
    """
    criterion = method if isinstance(method, Criterion) else get(method)
    method = criterion.name
    figures = {"alpha": inv.alpha, "beta": inv.beta, "gamma": inv.gamma, "gamma_d": inv.gamma_d}
    if not inv.damping_definite:  # every criterion needs Kd > 0 (as the batch says)
        return Certificate(method, **figures, margin=-math.inf, ratio=math.inf, certified=False,
                           applicable=False, inconclusive=False, admissible_scale=0.0,
                           tolerance=rtol, reason=SEMIDEFINITE_REASON)
    if not inv.alpha > 0.0:  # NaN too: as decide (and the batch) say
        zero = inv.alpha + inv.err_alpha > 0.0
        reason = (f"alpha = {inv.alpha:.3g} is zero within rounding (Ks may be singular)" if zero
                  else f"Ks is not positive definite (alpha = {inv.alpha:.3g})")
        reason += ": criterion not applicable"
        return Certificate(method, **figures, margin=-math.inf, ratio=math.inf, certified=False,
                           applicable=False, inconclusive=zero,
                           admissible_scale=0.0, tolerance=rtol, reason=reason)
    args = (np.float64(x) for x in (inv.alpha, inv.err_alpha, inv.beta, inv.err_beta, inv.gamma,
                                    inv.err_gamma, inv.gamma_d, inv.err_gamma_d))
    with np.errstate(all="ignore"):
        ratio, lo, hi, margin = criterion_interval(criterion, *args)
        v = decide(np.float64(inv.alpha), inv.err_alpha, ratio, lo, hi, margin, rtol)
    ratio, band, hi = float(v["ratio"]), float(v["tolerance"]), float(hi)
    certified, refuted = bool(v["certified"]), bool(v["refuted"])
    name = criterion.condition
    if certified:
        reason = f"{name} holds: ratio {ratio:.6g} < 1 (band {band:.2g})"
    elif refuted:
        reason = f"{name} fails: ratio {ratio:.6g} > 1; stability is not decided by this criterion"
    elif not math.isfinite(hi):
        reason = ("no finite rounding bound (alpha or beta zero within rounding, or figures out of "
                  "float range): inconclusive")
    else:
        reason = f"ratio {ratio:.6g} is within the rounding band {band:.2g} of 1: inconclusive"
    return Certificate(method, **figures, margin=float(v["margin"]), ratio=ratio,
                       certified=certified, applicable=True,
                       inconclusive=bool(v["inconclusive"]),
                       admissible_scale=float(v["admissible_scale"]), tolerance=band,
                       reason=reason)


def certificates(system: System, *, rtol: float = DEFAULT_RTOL,
                 input_error: InputUncertainty | None = None,
                 path: str = "auto", solver: str | None = None) -> dict[str, Certificate]:
    """Every sound certificate of ``system``, keyed by method (invariants computed once);
    ``path`` as for :func:`certify` (``solver=`` is its deprecated former name)."""
    path = renamed_keyword("certificates", "solver", "path", solver, path)
    inv = invariants(system, input_error, path=path)
    return {m: certificate_from_invariants(inv, m, rtol) for m in names()}


def best_of(certs: dict[str, Certificate]) -> Certificate:
    """The strongest certificate: certified before not, then the smallest ratio (a NaN ratio
    counts as ``inf``); ties go to the earlier criterion (as ``certify_batch``)."""
    return min(certs.values(),
               key=lambda c: (not c.certified, math.inf if math.isnan(c.ratio) else c.ratio))


def certify(system: System, method: str = "best", *, rtol: float = DEFAULT_RTOL,
            input_error: InputUncertainty | None = None, path: str = "auto",
            solver: str | None = None) -> Certificate:
    """Certify asymptotic stability of ``M p'' + Kd p' + Kp p = 0`` by a sufficient criterion.

    Parameters
    ----------
    system : System
    method : str
        A registered criterion (:data:`METHODS`): ``"shapiro"``, ``gamma < beta*sqrt(alpha)``
        (Theorem 1 / Corollary 2.1); ``"damping_weighted"``, ``rho(Kd^{-1} Ka) < sqrt(alpha)``
        (docs/theory.md, "Certificates"); or ``"best"`` (default): every criterion, the
        strongest reported.
    rtol : float
        Minimum relative half-width of the inconclusive band around ``ratio = 1``.
    input_error : InputUncertainty, optional
        Known absolute errors of the input matrices (e.g. computed from other data), added to
        the rounding estimates.
    path : {"auto", "dense", "sparse"}
        The linear-algebra path of the figures. ``"dense"``: LAPACK on dense matrices;
        ``"sparse"``: Lanczos estimates and levels proved by sparse factorizations, never
        densifying (:mod:`asymdesign.sparse`); ``"auto"``: sparse for large sparse systems
        (:func:`use_sparse_path`).
    solver : str, optional
        Deprecated former name of ``path`` (``DeprecationWarning``).

    Returns
    -------
    Certificate
        ``certified`` is True only when stability is proven beyond the rounding band.
    """
    check_method(method)
    path = renamed_keyword("certify", "solver", "path", solver, path)
    if rtol < 0 or not math.isfinite(rtol):
        raise ValueError(f"rtol must be a finite non-negative number (got {rtol})")
    if method == BEST:
        return best_of(certificates(system, rtol=rtol, input_error=input_error, path=path))
    return certificate_from_invariants(invariants(system, input_error, path=path), method, rtol)




def min_damping_scale(system: System, method: str = "damping_weighted",
                      *, rtol: float = DEFAULT_RTOL) -> float:
    """Smallest factor ``d*`` such that ``Kd = d * system.Kd`` is certified for every ``d > d*``.

    Both criteria scale as ``ratio(d) = ratio(1)/d`` (``beta`` grows like ``d``,
    ``gamma_d`` shrinks like ``1/d``), so ``d* = ratio``: Theorem 1 needs
    ``d > gamma/(beta0 sqrt(alpha))``, the damping-weighted bound ``d > gamma_d0/sqrt(alpha)``
    (docs/theory.md, "Certificates"). Returns ``inf`` when the criterion is not applicable
    (``Ks`` not positive definite: no damping suffices; ``Kd`` only semidefinite: no multiple of
    it is covered by the criteria) and ``0.0`` when ``Ka = 0``. Just above
    ``d*`` the verdict is inconclusive (rounding band). ``ModelError`` for a criterion whose
    ratio does not scale like ``1/d`` (:attr:`Criterion.inverse_in_damping`).
    """
    if not get(method).inverse_in_damping:
        raise ModelError(f"method: criterion {method!r} does not scale like 1/d with the "
                         "damping; min_damping_scale needs one that does")
    cert = certify(system, method, rtol=rtol)
    if not cert.applicable:
        return math.inf
    return cert.ratio
