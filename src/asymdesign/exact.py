"""Exact (necessary and sufficient) stability references (docs/theory.md, "Exact references").

* ``eigenvalues`` / ``spectral_abscissa`` / ``abscissa_with_error``: the reference spectrum
  (QZ on the first-order pencil or QR on the mass-whitened companion matrix, refined in
  double-double arithmetic when needed), computed in :mod:`asymdesign.spectrum` and re-exported
  here.
* ``lyapunov_check``: an independent oracle, ``F^T P + P F = -I`` with
  ``F = [[0, I], [-M^{-1} Kp, -M^{-1} Kd]]``; stable iff ``P`` is positive definite.
* ``compare``: every certificate beside the exact verdict.
* ``stability_boundary``: for a one-parameter family ``t -> System``, the largest ``t`` certified
  by each criterion (grid scan, then bisection) and the exact first crossing (grid scan, then
  Brent's method), both by :func:`asymdesign.scan.scan_limit`; for a family affine in its one
  parameter also the largest ``t`` *proved* by Lyapunov certificates over pieces of the range
  (:func:`asymdesign.proofs.certify_interval`, docs/theory.md, "Proofs over parameter sets").
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg as la

from .criteria import DEFAULT_RTOL, METHODS, Certificate, certificates, certify, strongest
from .deprecation import renamed_keyword
from .errors import ModelError
from .scan import CriterionLimit, scan_limit
from .sparse import SparseSpectrumEstimate
from .sparse import rightmost_eigenvalues as sparse_rightmost_eigenvalues
from .spectrum import (
    ACCURATE_WHITENING_MAX_N,
    REFERENCE_RTOL,
    AbscissaEstimate,
    abscissa_with_error,
    eigenvalues,
    first_order_pencil,
    spectral_abscissa,
)
from .system import System, as_dense
from .threads import with_blas_limit

if TYPE_CHECKING:
    from .proofs import IntervalProof

__all__ = [
    "ACCURATE_WHITENING_MAX_N",
    "COMPARE_EXACT_MAX_N",
    "REFERENCE_RTOL",
    "AbscissaEstimate",
    "Comparison",
    "CriterionLimit",
    "ExactCrossing",
    "LyapunovResult",
    "StabilityBoundary",
    "abscissa_with_error",
    "compare",
    "eigenvalues",
    "first_order_pencil",
    "is_stable",
    "lyapunov_check",
    "rightmost_eigenvalues",
    "spectral_abscissa",
    "stability_boundary",
]


def rightmost_eigenvalues(system: System, *, k: int = 6, shifts: Any = None,
                          num_shifts: int = 8, tol: float = 1e-10) -> SparseSpectrumEstimate:
    """Eigenvalues of a (large, sparse) system near shifts on the imaginary axis.

    Shift-invert Arnoldi on the sparse pencil of docs/theory.md, "Exact references" without
    densifying (:func:`asymdesign.sparse.rightmost_eigenvalues`). This is an *estimate* of the
    rightmost part of the spectrum for comparison with a certificate: Arnoldi can miss eigenvalues
    far from every shift, so it is never used to certify.
    """
    return sparse_rightmost_eigenvalues(system.M, system.Kd, system.Kp, k=k, shifts=shifts,
                                        num_shifts=num_shifts, tol=tol)


def is_stable(system: System, algorithm: str = "pencil", *, method: str | None = None) -> bool:
    """Exact asymptotic stability: ``spectral_abscissa(system) < 0`` (in floating point);
    ``method=`` is the deprecated former name of ``algorithm``."""
    algorithm = renamed_keyword("is_stable", "method", "algorithm", method, algorithm)
    return spectral_abscissa(system, algorithm) < 0.0


@dataclass(frozen=True)
class LyapunovResult:
    """Outcome of the Lyapunov test ``F^T P + P F = -I``.

    Attributes
    ----------
    stable : bool
        True iff the solution ``P`` exists and is positive definite.
    min_eig_P, max_eig_P : float
        Extreme eigenvalues of ``P`` (``nan`` when the equation is singular).
    residual : float
        Relative residual ``||F'^T P + P F' + I|| / (2 ||F'|| ||P|| + 1)`` of the rescaled
        ``F'`` (see :func:`lyapunov_check`).
    """

    stable: bool
    min_eig_P: float
    max_eig_P: float
    residual: float

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def lyapunov_check(system: System) -> LyapunovResult:
    """Independent stability oracle by the Lyapunov equation (docs/theory.md, "Exact references").

    ``F = [[0, I], [-M^{-1} Kp, -M^{-1} Kd]]`` is formed with Cholesky solves (no inverse) and
    rescaled before solving: the similarity ``diag(I, w I)`` and the time scale ``t' = w t`` with
    ``w = sqrt(||M^{-1} Kp||)`` (or ``||M^{-1} Kd||`` when ``Kp = 0``) give
    ``F' = [[0, I], [-M^{-1} Kp / w^2, -M^{-1} Kd / w]]``, whose eigenvalues are those of ``F``
    divided by ``w`` — same stability, unit frequency scale. ``P`` solves ``F'^T P + P F' = -I``
    (Bartels–Stewart, ``scipy.linalg.solve_continuous_lyapunov``); ``F`` is Hurwitz iff ``P`` is
    positive definite. The residual is relative, ``||F'^T P + P F' + I|| / (2 ||F'|| ||P|| + 1)``.
    """
    n, L = system.n, system.chol_M
    MinvKp = la.cho_solve((L, True), as_dense(system.Kp), check_finite=False)
    MinvKd = la.cho_solve((L, True), as_dense(system.Kd), check_finite=False)
    w2 = float(np.linalg.norm(MinvKp, 1))
    w = math.sqrt(w2) if w2 > 0 else float(np.linalg.norm(MinvKd, 1)) or 1.0
    F = np.block([[np.zeros((n, n)), np.eye(n)], [-MinvKp / (w * w), -MinvKd / w]])
    Q = -np.eye(2 * n)
    P = la.solve_continuous_lyapunov(F.T, Q)
    if not np.all(np.isfinite(P)):
        return LyapunovResult(False, math.nan, math.nan, math.inf)
    P = 0.5 * (P + P.T)
    eig = la.eigvalsh(P)
    scale = 2.0 * float(np.linalg.norm(F, 2)) * float(np.linalg.norm(P, 2)) + 1.0
    residual = float(np.linalg.norm(F.T @ P + P @ F - Q)) / scale
    stable = bool(eig[0] > 0.0 and residual <= 1e-8)
    return LyapunovResult(stable, float(eig[0]), float(eig[-1]), residual)


@dataclass(frozen=True)
class Comparison:
    """Every certificate of a system beside its exact verdict.

    Attributes
    ----------
    n : int
    certificates : dict of str to Certificate
        One per criterion of ``asymdesign.criteria.METHODS``, then one per proof method that
        ran (``compare(..., proofs=True)``).
    best : Certificate
        The strongest of them.
    spectral_abscissa : float
        ``nan`` when not computed (``n > COMPARE_EXACT_MAX_N``).
    stable : bool or None
        Exact verdict ``spectral_abscissa < 0``; ``None`` when not computed.
    """

    n: int
    certificates: dict[str, Certificate]
    best: Certificate
    spectral_abscissa: float
    stable: bool | None

    @property
    def consistent(self) -> bool:
        """False if a certificate claims stability of an exactly unstable system (a bug);
        True when the exact reference was not computed."""
        return self.stable is None or self.stable or not any(
            c.certified for c in self.certificates.values())

    def to_dict(self) -> dict[str, Any]:
        """``criteria`` (keyed by criterion), ``proofs`` (keyed by proof method; each
        certificate with the proof's own figures under ``proof``), ``best``, ``exact``."""
        return {
            "n": self.n,
            "criteria": {m: c.to_dict() for m, c in self.certificates.items() if m in METHODS},
            "proofs": {m: c.to_dict() for m, c in self.certificates.items()
                       if m not in METHODS},
            "best": self.best.to_dict(),
            "exact": {"spectral_abscissa": self.spectral_abscissa, "stable": self.stable},
        }


@with_blas_limit
def compare(system: System, *, rtol: float = DEFAULT_RTOL, proofs: bool = True) -> Comparison:
    """Run every certificate and the exact spectral abscissa on ``system``.

    The criteria, then (``proofs=True``, default) the proof methods whose size limit admits
    ``system`` (``asymdesign.criteria.proofs_for``); ``best`` is chosen by the rule of
    ``certify(..., "best")`` (``asymdesign.criteria.strongest``).
    """
    certs = certificates(system, rtol=rtol, proofs=proofs)
    crit = [c for m, c in certs.items() if m in METHODS]
    proved = [c for m, c in certs.items() if m not in METHODS]
    if system.n > COMPARE_EXACT_MAX_N:  # the dense reference would need (2n)^2 entries
        return Comparison(system.n, certs, strongest(crit, proved), math.nan, None)
    sa = spectral_abscissa(system)
    return Comparison(system.n, certs, strongest(crit, proved), sa, sa < 0.0)


#: :func:`compare` computes the dense exact spectral abscissa only up to this many degrees of
#: freedom (QZ on the ``2n x 2n`` pencil: about 40 s and 1 GB at ``n = 4000``); above it the
#: comparison reports ``spectral_abscissa = nan`` and ``stable = None`` (not computed), and
#: the certificates (on the sparse path for large sparse systems) stand alone.
COMPARE_EXACT_MAX_N = 2000


# ---------------------------------------------------------------------------------------------
# one-parameter boundaries
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ExactCrossing:
    """First sign change of the spectral abscissa on the grid, refined by Brent's method.

    Attributes
    ----------
    found : bool
        False when the abscissa keeps its sign on every grid point.
    t : float or None
        The crossing (a root of the spectral abscissa within ``xtol``).
    bracket : tuple of float or None
        Grid points enclosing the crossing, with opposite signs of the abscissa.
    xtol : float
        Brent tolerance on ``t``.
    direction : str
        ``"loses stability"``, ``"gains stability"`` or ``"none"``.
    stable_at_lo : bool
    """

    found: bool
    t: float | None
    bracket: tuple[float, float] | None
    xtol: float
    direction: str
    stable_at_lo: bool

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["bracket"] = None if self.bracket is None else list(self.bracket)
        return out


@dataclass(frozen=True)
class StabilityBoundary:
    """Criterion limits, the proved range and the exact crossing of a one-parameter family on
    ``[lo, hi]``.

    Attributes
    ----------
    lo, hi : float
    n_grid : int
    criteria : dict of str to CriterionLimit
        The largest ``t`` certified by each criterion (scanning up from ``lo``).
    exact : ExactCrossing
    grid, abscissa : ndarray
        The grid and the spectral abscissa on it.
    proved : IntervalProof or None
        Lyapunov proofs over pieces of ``[lo, hi]`` (:func:`asymdesign.proofs.certify_interval`);
        ``proved.proved_upto`` is the largest ``t`` with the whole ``[lo, t]`` proved. ``None``
        when the family is not affine in its parameter or the proof was not asked for.
    """

    lo: float
    hi: float
    n_grid: int
    criteria: dict[str, CriterionLimit]
    exact: ExactCrossing
    grid: np.ndarray = field(repr=False, compare=False)
    abscissa: np.ndarray = field(repr=False, compare=False)
    proved: IntervalProof | None = field(default=None, repr=False, compare=False)

    @property
    def proved_upto(self) -> float | None:
        """The largest ``t`` with ``[lo, t]`` proved (``None``: no proof, or nothing proved)."""
        return None if self.proved is None else self.proved.proved_upto

    @property
    def proved_fraction(self) -> float | None:
        """``(proved_upto - lo) / (t_exact - lo)``: how much of the exact stable range is proved.

        ``None`` unless the exact crossing loses stability and a proof ran; ``0.0`` when the
        proof ran but did not prove the start point.
        """
        ex = self.exact
        if (self.proved is None or not ex.found or ex.direction != "loses stability"
                or ex.t == self.lo):
            return None
        upto = self.proved.proved_upto
        return 0.0 if upto is None else (upto - self.lo) / (ex.t - self.lo)

    def fraction(self, method: str) -> float | None:
        """``(t_method - lo) / (t_exact - lo)``: how much of the exact stable range is certified."""
        lim, ex = self.criteria[method], self.exact
        if lim.t is None or not ex.found or ex.direction != "loses stability" or ex.t == self.lo:
            return None
        return (lim.t - self.lo) / (ex.t - self.lo)

    def to_dict(self) -> dict[str, Any]:
        return {
            "lo": self.lo,
            "hi": self.hi,
            "n_grid": self.n_grid,
            "criteria": {m: lim.to_dict() | {"fraction_of_exact": self.fraction(m)}
                         for m, lim in self.criteria.items()},
            "exact": self.exact.to_dict(),
            "proved": None if self.proved is None else self.proved.to_dict(),
            "proved_fraction": self.proved_fraction,
        }


def _criterion_limit(family: Callable[[float], System], grid: np.ndarray, method: str,
                     rtol: float, xtol: float) -> CriterionLimit:
    def test(t: float) -> str:
        return "" if certify(family(t), method, rtol=rtol).certified else "not certified"

    return scan_limit(test, grid, xtol=xtol, method=method, explain=False)


def _exact_crossing(abscissa: Callable[[float], float], grid: np.ndarray, values: np.ndarray,
                    xtol: float) -> ExactCrossing:
    stable = values < 0.0
    stable_at_lo = bool(stable[0])
    side = dict(zip(grid.tolist(), stable.tolist(), strict=True))

    def same_side(t: float) -> str:
        return "" if side[t] == stable_at_lo else "sign change"

    lim = scan_limit(same_side, grid, xtol=xtol, refine="root", value=abscissa,
                     test_start=False, explain=False)
    if lim.reached_hi:
        return ExactCrossing(False, None, None, xtol, "none", stable_at_lo)
    direction = "loses stability" if stable_at_lo else "gains stability"
    return ExactCrossing(True, lim.t, lim.bracket, xtol, direction, stable_at_lo)


def _family_callable(family: Any) -> Callable[[float], System]:
    """``t -> System`` of a callable, an ``AffineFamily`` or a one-parameter
    ``ParametricSystem`` (through its ``at``)."""
    if callable(family):
        return family
    at = getattr(family, "at", None)
    if callable(at):
        return at
    raise ModelError(f"family must map a float t to a System (a callable, an AffineFamily or a "
                     f"ParametricSystem; got {type(family).__name__})")


def _boundary_proof(family: Any, lo: float, hi: float, proof: Any,
                    time_budget: float | None) -> IntervalProof | None:
    """:func:`asymdesign.proofs.certify_interval` on ``[lo, hi]`` as ``proof`` asks."""
    if proof not in ("auto", True, False):
        raise ModelError(f"proof must be 'auto', True or False (got {proof!r})")
    if proof is False:
        return None
    from .proofs import affine_data, certify_interval

    try:
        data = affine_data(family)
        if data.dim != 1:
            raise ModelError(f"the family has {data.dim} parameters "
                             f"({', '.join(data.names)}); a boundary needs one")
    except ModelError as exc:
        if proof == "auto":
            return None
        raise ModelError(f"proof=True needs a family affine in its one parameter (an AffineFamily "
                         f"of one variable or an affine ParametricSystem): {exc}") from None
    return certify_interval(family, lo, hi, time_budget=time_budget)


def stability_boundary(
    family: Any,
    lo: float,
    hi: float,
    *,
    methods: Sequence[str] = METHODS,
    n_grid: int = 101,
    xtol: float = 1e-10,
    rtol: float = DEFAULT_RTOL,
    proof: bool | str = "auto",
    proof_time_budget: float | None = None,
) -> StabilityBoundary:
    """Criterion limits, the proved range and the exact stability boundary of
    ``t -> family(t)`` on ``[lo, hi]``.

    Parameters
    ----------
    family : callable, AffineFamily or ParametricSystem
        Maps a float ``t`` to a ``System``; an object with an ``at`` method (a one-variable
        ``AffineFamily``, a one-parameter ``ParametricSystem``) is called through it.
    lo, hi : float
        The parameter range, ``lo < hi``.
    methods : sequence of str
        Criteria whose largest certified ``t`` (scanning up from ``lo``) is reported.
    n_grid : int
        Number of grid points (at least 2). A crossing between two grid points that comes back
        before the next one is not seen: refine the grid when in doubt.
    xtol : float
        Tolerance on the refined parameters (bisection for criteria, Brent for the exact crossing).
    rtol : float
        Relative band of the criteria.
    proof : {"auto", True, False}
        Lyapunov proofs over pieces of ``[lo, hi]`` (:func:`asymdesign.proofs.certify_interval`,
        docs/theory.md, "Proofs over parameter sets"), stored as ``proved``. ``"auto"``: when
        the family is affine in its one parameter (:func:`asymdesign.proofs.affine_data`
        succeeds), else ``proved = None``; ``True``: required; ``False``: skipped.
    proof_time_budget : float, optional
        Seconds allowed to the proof (default: no limit).

    Returns
    -------
    StabilityBoundary
        Only bracketed boundaries are reported; ``exact.found`` is False when the spectral
        abscissa keeps its sign on every grid point.

    Raises
    ------
    ValueError
        Bad range, grid or method names.
    ModelError
        ``proof=True`` for a family that is not affine in one parameter (a general callable,
        a nonlinear or several-parameter ``ParametricSystem``); a bad ``proof`` value.
    """
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"need finite lo < hi (got lo={lo}, hi={hi})")
    if n_grid < 2:
        raise ValueError(f"n_grid must be at least 2 (got {n_grid})")
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"unknown method {m!r}; choose from {', '.join(METHODS)}")
    make = _family_callable(family)
    proved = _boundary_proof(family, float(lo), float(hi), proof, proof_time_budget)
    grid = np.linspace(lo, hi, n_grid)

    def abscissa(t: float) -> float:
        return spectral_abscissa(make(float(t)))

    values = np.array([abscissa(t) for t in grid])
    exact = _exact_crossing(abscissa, grid, values, xtol)
    limits = {m: _criterion_limit(make, grid, m, rtol, xtol) for m in methods}
    return StabilityBoundary(float(lo), float(hi), int(n_grid), limits, exact, grid, values,
                             proved)
