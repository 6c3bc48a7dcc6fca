"""Certified exponential decay rates: the largest shift of the spectrum a criterion proves."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import ModelError
from ..scan import scan_limit
from ..system import System
from .certificate import DEFAULT_RTOL, Certificate, certify
from .invariants import InputUncertainty, invariants, one_norm_sparse
from .kernels import one_norm
from .registry import BEST, check_method
from .rounding import EPS

__all__ = ["DecayRate", "decay_rate"]


@dataclass(frozen=True)
class DecayRate:
    """A certified exponential decay rate.

    Attributes
    ----------
    method : str
    sigma : float
        Certified rate: every eigenvalue has real part ``<= -sigma`` (``nan`` if none certified).
    certified : bool
        False when the system itself is not certified (no rate can be given).
    abscissa_bound : float
        ``-sigma``, an upper bound on the spectral abscissa.
    bracket : tuple of float
        ``(sigma, sigma_fail)``: ``sigma`` certified; ``sigma_fail`` the smallest tried shift that
        was not (``beta/2`` is the largest shift with ``Kd - 2 sigma M`` positive definite).
    certificate : Certificate or None
        The certificate of the shifted system at ``sigma``.
    """

    method: str
    sigma: float
    certified: bool
    abscissa_bound: float
    bracket: tuple[float, float]
    certificate: Certificate | None

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["bracket"] = list(self.bracket)
        return out


def decay_rate(system: System, method: str = "best", *, rtol: float = DEFAULT_RTOL,
               n_grid: int = 32, xtol: float = 1e-6) -> DecayRate:
    """Largest shift ``sigma`` found for which the shifted system is certified.

    With ``lambda = mu - sigma`` the system becomes ``M``, ``Kd - 2 sigma M``,
    ``Kp - sigma Kd + sigma^2 M`` (docs/theory.md, "Decay rate"); a certificate for it
    bounds the spectral abscissa by ``-sigma``. The search scans ``n_grid`` shifts in
    ``[0, (beta - err_beta)/2)``
    and bisects the first failure to relative width ``xtol``; the returned ``sigma`` is itself
    certified (the certified set need not be an interval, so this is the first boundary from
    ``sigma = 0``). The rounding of the shifted matrices (``Kp - sigma Kd + sigma^2 M`` cancels)
    enters each shifted certificate as an :class:`InputUncertainty`.

    A gyroscopic damping ``Kd = D + G`` shifts to ``D - 2 sigma M`` and ``G``, and moves
    ``-sigma G`` into the skew part of the stiffness (:meth:`System.shifted`); the search range
    is set by ``beta = lambda_min(D, M)``, and the skew part of the shifted damping's rounding is
    charged as a gyroscopic error.
    """
    check_method(method)
    base = certify(system, method, rtol=rtol)
    if not base.certified:
        return DecayRate(method, math.nan, False, math.nan, (math.nan, 0.0), None)
    inv = invariants(system)
    sigma_max = 0.5 * (inv.beta - inv.err_beta)  # Kd - 2 sigma M > 0 beyond rounding

    def norm(X: Any) -> float:  # max of the 1- and inf-norms (bounds ||X||_2); stays sparse
        if sp.issparse(X):
            return max(one_norm_sparse(X), one_norm_sparse(X.T))
        X = np.asarray(X)
        return max(one_norm(X), one_norm(X.T))

    norms = [norm(system.entered(key)) for key in ("M", "Kd", "Kp")]
    skew_damping = system.gyroscopic or bool(system.removed_skew)

    def cert_at(s: float) -> Certificate | None:
        # forming the shifted matrices rounds (with cancellation): their error is input error,
        # relative to the terms plus n * 2^-1072 for products and sums that land below the
        # normal range (each errs by up to 2^-1075 absolutely)
        m1, d1, k1 = norms
        floor = system.n * 2.0 ** -1072
        e_k = 4.0 * EPS * (k1 + s * d1 + s * s * m1) + floor
        e_d = 4.0 * EPS * (d1 + 2.0 * s * m1) + floor
        if not (math.isfinite(e_k) and math.isfinite(e_d)):
            return None  # the shifted matrices' rounding is beyond the float range
        # the rounding error E of fl(Kd - 2 sigma M) has a skew part (||skew E||_2 <= ||E||_2)
        # unless Kd and M are exactly symmetric (then E is: the same operations on the same
        # operands); with a gyroscopic G it is charged as a gyroscopic error
        err = InputUncertainty(Ks=e_k, Kd=e_d, Ka=e_k, G=e_d if skew_damping else 0.0)
        try:
            c = certify(system.shifted(s), method, rtol=rtol, input_error=err)
        except ModelError:  # Kd - 2 sigma M no longer positive definite
            return None
        return c if c.certified else None

    certified: dict[float, Certificate] = {}

    def test(s: float) -> str:
        c = cert_at(s) if s < sigma_max else None
        if c is None:
            return "not certified"
        certified[s] = c
        return ""

    grid = np.linspace(0.0, sigma_max, max(n_grid, 1) + 1)  # n_grid = 0: bisect [0, sigma_max]
    limit = scan_limit(test, grid, xtol=xtol, method=method,
                       test_start=False, explain=False,
                       converged=lambda g, b: not b - g > xtol * max(b, 1e-300))
    good = float(limit.t)
    bad = limit.bracket[1] if limit.bracket is not None else sigma_max
    good_cert = certified.get(good, base)
    return DecayRate(good_cert.method if method == BEST else method, good, True, -good,
                     (good, bad), good_cert)
