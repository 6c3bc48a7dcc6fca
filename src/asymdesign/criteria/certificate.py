"""Certificates: the verdict of a registered criterion on a system's figures.

:func:`certify` computes the figures once (:mod:`asymdesign.criteria.invariants`), evaluates
the criterion's rounding interval (:mod:`asymdesign.criteria.registry`) and applies the one
verdict rule :func:`~asymdesign.criteria.registry.decide`: ``certified`` only when the whole
interval of the ratio, widened by the relative band ``rtol``, lies below 1; a ratio whose
interval touches 1 is ``inconclusive``, never ``certified``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from ..deprecation import renamed_keyword
from ..display import render
from ..errors import ModelError
from ..files.values import format_beside
from ..system import System
from ..threads import with_blas_limit
from .invariants import InputUncertainty, Invariants, invariants
from .registry import (
    BEST,
    Criterion,
    CriterionNames,
    ProofMethod,
    check_method,
    criterion_interval,
    decide,
    get,
    get_proof,
    gyroscopic_admissible_scale,
    names,
    proof_names,
    proofs,
)

__all__ = ["DEFAULT_RTOL", "METHODS", "SEMIDEFINITE_REASON", "Certificate", "best_certificate",
           "best_of", "certificate_from_invariants", "certificate_from_proof", "certificates",
           "certify", "min_damping_scale", "proofs_for", "strongest"]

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
        ``Ka = 0``, ``0`` when not applicable). Near ``t*`` the verdict is inconclusive. For a
        gyroscopic system (``delta > 0``) ``t*`` solves ``q^2 t^2 + delta r t = alpha``
        (:func:`~asymdesign.criteria.registry.gyroscopic_admissible_scale`; ``nan`` when the
        criterion fails with ``alpha - delta r <= 0``).
    tolerance : float
        Relative half-width of the band actually used (at least ``rtol``).
    reason : str
        One sentence explaining the verdict.
    proof : object, optional
        For a proof method (:class:`~asymdesign.criteria.registry.ProofMethod`, e.g.
        ``"lyapunov"``): its full outcome (``to_dict()`` gives the proved figures). Then
        ``ratio`` and ``margin`` are the proof's own (see its documentation),
        ``admissible_scale`` is ``nan`` (a proof is about this system only) and the figures
        ``alpha`` ... ``gamma_d`` are reported for reference (``nan`` when they could not be
        formed, e.g. for a semidefinite ``Kd``). ``None`` for a criterion.
    refuted : bool
        True when a proof method proved the system *unstable* (e.g. an eigenvalue enclosure in
        ``Re > 0``); always False for criteria, which only ever fail to certify.
    delta : float
        The mass-whitened norm of the gyroscopic part ``G`` of the damping (0 without one).
        With ``G != 0``, ``beta`` and ``gamma_d`` are those of the symmetric damping ``D``, and
        ``ratio`` and ``margin`` are evaluated with ``alpha - delta min(gamma / beta,
        gamma_d)`` in place of ``alpha`` (docs/theory.md, "Gyroscopic systems").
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
    proof: Any = None
    refuted: bool = False
    delta: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python fields (floats may be ``inf``; see ``asymdesign.files.dumps_json``);
        ``proof`` is the proof outcome's own ``to_dict()``."""
        out = asdict(replace(self, proof=None))
        out["proof"] = None if self.proof is None else self.proof.to_dict()
        return out

    def _repr_html_(self) -> str:
        """HTML table for notebooks (:func:`asymdesign.report.html.certificate_html`, registered
        with :mod:`asymdesign.display`)."""
        return render("certificate_html", self)

    @property
    def verdict(self) -> str:
        """``"certified"``, ``"not certified"``, ``"inconclusive"`` or ``"not applicable"``
        (a proved instability is ``"not certified"``, with ``refuted`` set)."""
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
    figures = {"alpha": inv.alpha, "beta": inv.beta, "gamma": inv.gamma, "gamma_d": inv.gamma_d,
               "delta": inv.delta}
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
                                    inv.err_gamma, inv.gamma_d, inv.err_gamma_d, inv.delta,
                                    inv.err_delta))
    with np.errstate(all="ignore"):
        ratio, lo, hi, margin = criterion_interval(criterion, *args)
        v = decide(np.float64(inv.alpha), inv.err_alpha, ratio, lo, hi, margin, rtol)
    ratio, band, hi = float(v["ratio"]), float(v["tolerance"]), float(hi)
    scale = float(v["admissible_scale"])
    if inv.delta > 0.0:  # alpha - delta r shrinks as the circulatory part grows
        with np.errstate(all="ignore"):
            scale = float(gyroscopic_admissible_scale(
                np.float64(inv.alpha), np.float64(inv.beta), np.float64(inv.gamma),
                np.float64(inv.gamma_d), np.float64(inv.delta), np.float64(ratio)))
    certified, refuted = bool(v["certified"]), bool(v["refuted"])
    name = criterion.condition
    shown = format_beside(ratio, 1.0)  # "1 - 3e-12 < 1", never "1 < 1"
    if certified:
        reason = f"{name} holds: ratio {shown} < 1 (band {band:.2g})"
    elif refuted:
        reason = f"{name} fails: ratio {shown} > 1; stability is not decided by this criterion"
    elif not math.isfinite(hi):
        reason = ("no finite rounding bound (alpha or beta zero within rounding, or figures out of "
                  "float range)")
    else:  # the verdict says "inconclusive"; the reason says why
        reason = f"ratio {shown} is within the rounding band {band:.2g} of 1"
    return Certificate(method, **figures, margin=float(v["margin"]), ratio=ratio,
                       certified=certified, applicable=True,
                       inconclusive=bool(v["inconclusive"]),
                       admissible_scale=scale, tolerance=band, reason=reason)


def certificates(system: System, *, rtol: float = DEFAULT_RTOL,
                 input_error: InputUncertainty | None = None,
                 path: str = "auto", solver: str | None = None,
                 proofs: bool = False) -> dict[str, Certificate]:
    """Every sound certificate of ``system``, keyed by method (invariants computed once);
    ``path`` as for :func:`certify` (``solver=`` is its deprecated former name). With
    ``proofs=True`` the proof methods that the size admits (:func:`proofs_for`) follow the
    criteria (a proof that refuses the system, ``ModelError``, is left out)."""
    path = renamed_keyword("certificates", "solver", "path", solver, path)
    inv = invariants(system, input_error, path=path)
    out = {m: certificate_from_invariants(inv, m, rtol) for m in names()}
    if proofs:
        for proof in proofs_for(system):
            try:
                out[proof.name] = certificate_from_proof(system, proof, rtol, inv, input_error)
            except ModelError:
                continue
    return out


def best_of(certs: dict[str, Certificate]) -> Certificate:
    """The strongest certificate: certified before not, then the smallest ratio (a NaN ratio
    counts as ``inf``); ties go to the earlier criterion (as ``certify_batch``)."""
    return min(certs.values(),
               key=lambda c: (not c.certified, math.inf if math.isnan(c.ratio) else c.ratio))


def certificate_from_proof(system: System, method: str | ProofMethod, rtol: float,
                           inv: Invariants | None = None,
                           input_error: InputUncertainty | None = None) -> Certificate:
    """The :class:`Certificate` of proof method ``method`` on ``system`` (the figures ``inv``
    reported beside it, computed here when not given and formable); ``input_error`` is passed
    to the proof (:class:`~asymdesign.criteria.registry.ProofMethod`)."""
    proof = method if isinstance(method, ProofMethod) else get_proof(method)
    outcome = proof.run(system, rtol, input_error)
    if inv is None:
        try:
            inv = invariants(system)
        except (ModelError, ArithmeticError, np.linalg.LinAlgError):
            inv = None
    nan = math.nan
    figures = ({"alpha": inv.alpha, "beta": inv.beta, "gamma": inv.gamma, "gamma_d": inv.gamma_d,
                "delta": inv.delta} if inv is not None
               else dict.fromkeys(("alpha", "beta", "gamma", "gamma_d", "delta"), nan))
    return Certificate(proof.name, **figures, margin=float(outcome.margin),
                       ratio=float(outcome.ratio), certified=bool(outcome.certified),
                       applicable=True, inconclusive=bool(outcome.inconclusive),
                       admissible_scale=nan, tolerance=rtol, reason=outcome.reason,
                       proof=outcome, refuted=bool(outcome.refuted))


def proofs_for(system: System) -> tuple[ProofMethod, ...]:
    """The proof methods that ``"best"`` and ``compare`` try on ``system``: those whose
    :attr:`~asymdesign.criteria.registry.ProofMethod.max_n` admits its size."""
    return tuple(p for p in proofs() if system.n <= p.max_n)


def _strength(cert: Certificate) -> tuple[int, float]:
    order = {"certified": 0, "inconclusive": 1, "not certified": 2, "not applicable": 3}
    refuted_first = 0 if cert.refuted else 1  # a proved instability is the most informative
    return (order[cert.verdict] * 2 + (refuted_first if not cert.certified else 0),
            math.inf if math.isnan(cert.ratio) else cert.ratio)


def strongest(criteria_certs: Sequence[Certificate],
              proof_certs: Sequence[Certificate] = ()) -> Certificate:
    """The one rule of ``"best"``: a certifying criterion (:func:`best_of` among the
    criteria), else the first proof that decides (certified, or proved unstable), else the
    strongest verdict (``inconclusive`` before ``not certified`` before ``not applicable``;
    criteria first on ties)."""
    crit = best_of({c.method: c for c in criteria_certs})
    if crit.certified:
        return crit
    for cert in proof_certs:
        if cert.certified or cert.refuted:
            return cert
    return min([crit, *proof_certs], key=_strength)


def best_certificate(system: System, *, rtol: float = DEFAULT_RTOL,
                     input_error: InputUncertainty | None = None,
                     path: str = "auto", proofs: bool = True) -> Certificate:
    """``method="best"``: the criteria first (cheap); when none certifies, the proof methods
    that the size admits (:func:`proofs_for`), in registration order, until one decides
    (:func:`strongest`). Every method charges ``input_error``; a proof that cannot is
    skipped. ``proofs=False``: the criteria only (what the batched ``"best"`` computes)."""
    inv = invariants(system, input_error, path=path)
    certs = [certificate_from_invariants(inv, m, rtol) for m in names()]
    if not proofs or best_of({c.method: c for c in certs}).certified:
        return strongest(certs)
    tried: list[Certificate] = []
    for proof in proofs_for(system):
        try:
            cert = certificate_from_proof(system, proof, rtol, inv, input_error)
        except ModelError:
            continue
        tried.append(cert)
        if cert.certified or cert.refuted:
            break
    return strongest(certs, tried)


@with_blas_limit
def certify(system: System, method: str = "best", *, rtol: float = DEFAULT_RTOL,
            input_error: InputUncertainty | None = None, path: str = "auto",
            solver: str | None = None, proofs: bool = True) -> Certificate:
    """Certify asymptotic stability of ``M p'' + Kd p' + Kp p = 0`` by a sufficient criterion.

    Parameters
    ----------
    system : System
    method : str
        A registered criterion (:data:`METHODS`): ``"shapiro"``, ``gamma < beta*sqrt(alpha)``
        (Theorem 1 / Corollary 2.1); ``"damping_weighted"``, ``rho(Kd^{-1} Ka) < sqrt(alpha)``
        (docs/theory.md, "Certificates"); a registered proof method
        (``asymdesign.criteria.proof_names()``): ``"lyapunov"``, the generalized Lyapunov
        certificate proved in floating point (docs/theory.md, "Lyapunov certificates"), or
        ``"enclosure"``, ball-arithmetic eigenvalue enclosures (docs/theory.md, "Eigenvalue
        enclosures"); or ``"best"`` (default): every criterion and, when none certifies, the
        proofs that the size admits (:func:`best_certificate`).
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
    proofs : bool
        For ``method="best"``: whether the proof methods may follow the criteria (default
        True). ``False`` gives the strongest *criterion*, which is what the batched and swept
        ``"best"`` (``certify_batch``, ``sweep``) compute.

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
        return best_certificate(system, rtol=rtol, input_error=input_error, path=path,
                                proofs=proofs)
    if method in proof_names():
        return certificate_from_proof(system, method, rtol, input_error=input_error)
    return certificate_from_invariants(invariants(system, input_error, path=path), method, rtol)




def min_damping_scale(system: System, method: str = "damping_weighted",
                      *, rtol: float = DEFAULT_RTOL) -> float:
    """Smallest factor ``d*`` such that ``Kd = d * system.Kd`` is certified for every ``d > d*``
    (the whole damping ``D + G`` scaled, see below).

    Both criteria scale as ``ratio(d) = ratio(1)/d`` (``beta`` grows like ``d``,
    ``gamma_d`` shrinks like ``1/d``), so ``d* = ratio``: Theorem 1 needs
    ``d > gamma/(beta0 sqrt(alpha))``, the damping-weighted bound ``d > gamma_d0/sqrt(alpha)``
    (docs/theory.md, "Certificates"). Returns ``inf`` when the criterion is not applicable
    (``Ks`` not positive definite: no damping suffices; ``Kd`` only semidefinite: no multiple of
    it is covered by the criteria) and ``0.0`` when ``Ka = 0``. Just above
    ``d*`` the verdict is inconclusive (rounding band). ``ModelError`` for a criterion whose
    ratio does not scale like ``1/d`` (:attr:`Criterion.inverse_in_damping`).

    With a gyroscopic part (``Kd = D + G``) the *whole* damping is scaled, ``d D + d G``: a
    rotor's gyroscopic matrix is part of its velocity-proportional forces, and the scaled
    system is ``System(M, d * Kd, Kp)``. Then ``delta`` grows like ``d`` and
    ``r = min(gamma / beta, gamma_d)`` shrinks like ``1/d``, so ``alpha - delta r`` is
    invariant and both ratios still scale like ``1/d``: ``d* = ratio`` as without ``G``
    (docs/theory.md, "Gyroscopic systems"). (Scaling ``D`` alone, with ``G`` fixed, is a
    different question, not answered here.)
    """
    if not get(method).inverse_in_damping:
        raise ModelError(f"method: criterion {method!r} does not scale like 1/d with the "
                         "damping; min_damping_scale needs one that does")
    cert = certify(system, method, rtol=rtol)
    if not cert.applicable:
        return math.inf
    return cert.ratio
