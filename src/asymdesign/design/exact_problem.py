"""The multi-variable exact design problem: its data and the moves that keep points verified.

:class:`ExactProblem` holds a design problem ``maximize f(x)`` subject to linear (and optional
nonlinear) constraints and exact stability ``spectral_abscissa <= -eps``
(:func:`stability_margin`), with the verification of a point and the line searches the exact
searches of :mod:`asymdesign.design.exact` use: repairing a solver's candidate into a verified
point next to it (:meth:`ExactProblem.repair`: projection onto the linear constraints, then
:meth:`ExactProblem.pull_back` toward verified anchors), pushing a verified point out to the
stability boundary (:meth:`ExactProblem.push_out`, :meth:`ExactProblem.polish`), all refined by
the Brent refinement of :mod:`asymdesign.scan`.

The exact stable set is not convex in general: the segment from ``start`` to a solver's
candidate may leave it, and a pull-back toward ``start`` alone then finds nothing near the
candidate; :meth:`ExactProblem.repair` therefore tries anchors next to the candidate first.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as la

from ..errors import ModelError
from ..exact import spectral_abscissa
from ..scan import brent_refine
from ..system import System

__all__ = ["PULL_BACK_STEPS", "REPAIR_STEPS", "ExactProblem", "stability_margin"]

#: Steps ``delta`` tried from a candidate back toward ``start``: ``theta = 1 - delta``.
PULL_BACK_STEPS = (1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-3, 1e-2, 0.1, 0.5, 1.0)
#: Steps (in scaled variables) against the objective's ascent direction that give
#: :meth:`ExactProblem.repair` an anchor next to a solver's candidate.
REPAIR_STEPS = (1e-8, 1e-6, 1e-4, 1e-2)


def stability_margin(system_of: Callable[[Any], System], eps: float) -> Callable[[Any], float]:
    """``p -> spectral_abscissa(system_of(p)) + eps``; ``inf`` when the system is invalid."""

    def value(p: Any) -> float:
        try:
            sa = spectral_abscissa(system_of(p))
        except (ModelError, la.LinAlgError, ValueError):
            return math.inf
        return sa + eps if math.isfinite(sa) else math.inf

    return value


@dataclass
class ExactProblem:
    """A design problem ``maximize f(x)`` s.t. linear constraints and exact stability.

    ``objective`` is always maximized; a minimization passes ``-f`` and ``sense = -1``, the
    sign in which results and messages report the objective.
    """

    dim: int
    start: np.ndarray
    eps: float
    value: Callable[[np.ndarray], float]      # spectral abscissa + eps (<= 0: stable)
    objective: Callable[[np.ndarray], float]
    lower: np.ndarray                          # user bounds, +-inf where absent
    upper: np.ndarray
    A: np.ndarray                              # (m, dim), possibly m = 0
    b: np.ndarray
    scale: np.ndarray                          # typical variable scales (> 0)
    radius: float                              # artificial bound on |x_i - start_i|
    linear: np.ndarray | None = None           # c for linear objectives
    nonlinear: Callable[[np.ndarray], np.ndarray] | None = None  # g(x) <= 0 feasible
    sense: float = 1.0                         # reported objective = sense * objective(x)

    @property
    def art_lower(self) -> np.ndarray:
        return np.where(np.isfinite(self.lower), self.lower, self.start - self.radius)

    @property
    def art_upper(self) -> np.ndarray:
        return np.where(np.isfinite(self.upper), self.upper, self.start + self.radius)

    def feasible(self, x: np.ndarray) -> bool:
        """Linear constraints to the relative rounding tolerance ``1e-12``; nonlinear
        constraints ``g(x) <= 1e-12``."""
        tol = 1e-12
        if np.any(x < self.lower - tol * (1.0 + np.abs(self.lower))):
            return False
        if np.any(x > self.upper + tol * (1.0 + np.abs(self.upper))):
            return False
        if self.A.shape[0] and np.any(self.A @ x > self.b + tol * (1.0 + np.abs(self.b))):
            return False
        if self.nonlinear is not None:
            g = self.constraint_values(x)
            if g.size and not bool(np.all(g <= tol)):  # NaN counts as violated
                return False
        return True

    def constraint_values(self, x: np.ndarray) -> np.ndarray:
        """``g(x)`` of the nonlinear constraints (``[inf]`` where it cannot be evaluated)."""
        assert self.nonlinear is not None
        try:
            return np.atleast_1d(np.asarray(self.nonlinear(np.asarray(x, dtype=np.float64)),
                                            dtype=np.float64)).ravel()
        except (ModelError, ValueError, ArithmeticError):
            return np.array([math.inf])

    def verified(self, x: np.ndarray) -> bool:
        return bool(np.all(np.isfinite(x))) and self.feasible(x) and self.value(x) <= 0.0

    def theta_linear(self, x0: np.ndarray, d: np.ndarray, cap: float = 1.0) -> float:
        """Largest ``theta`` in ``[0, cap]`` with ``x0 + theta d`` satisfying the linear
        constraints (``x0`` feasible)."""
        theta = cap
        rows = [(self.A, self.b)] if self.A.shape[0] else []
        eye = np.eye(self.dim)
        rows += [(eye, self.upper), (-eye, -self.lower)]
        for A, b in rows:
            ad_ = A @ d
            slack = b - A @ x0
            with np.errstate(divide="ignore", invalid="ignore"):
                lim = np.where(ad_ > 0, slack / ad_, np.inf)
            lim = lim[np.isfinite(lim)]
            if lim.size:
                theta = min(theta, float(np.min(lim)))
        return max(theta, 0.0)

    def project(self, x: np.ndarray, iters: int = 200) -> np.ndarray | None:
        """A point satisfying the linear constraints without tolerance next to ``x``: clipped to
        the box, then alternating projections onto the most violated half-space
        ``a_j^T x <= b_j`` (aimed a hair inside) and the box.

        Meant for a solver's candidate, which violates the constraints by its tolerance only.
        Returns ``None`` when no such point is reached, the point fails :meth:`feasible` (the
        nonlinear constraints) or ``x`` is not finite.
        """
        x = np.asarray(x, dtype=np.float64)
        if not np.all(np.isfinite(x)):
            return None
        x = np.clip(x, self.lower, self.upper)
        if self.A.shape[0]:
            nrm2 = np.sum(self.A ** 2, axis=1)
            for _ in range(iters):
                r = np.where(nrm2 > 0, self.A @ x - self.b, -np.inf)
                j = int(np.argmax(r))
                if not r[j] > 0.0:
                    break
                x = np.clip(x - (r[j] + 1e-15 * (1.0 + abs(self.b[j]))) / nrm2[j] * self.A[j],
                            self.lower, self.upper)
            else:
                return None
        return x if self.feasible(x) else None

    def pull_back(self, x_c: np.ndarray, xtol: float = 1e-13,
                  origin: np.ndarray | None = None) -> np.ndarray | None:
        """The verified point nearest ``x_c`` on the segment from ``origin`` toward ``x_c``.

        ``origin`` (default ``start``) must be verified. Linear constraints are enforced exactly
        (largest feasible ``theta``); stability by the steps :data:`PULL_BACK_STEPS` from the
        candidate toward ``origin`` and Brent's method between the last unstable and the first
        stable step. ``None`` when only ``origin`` is verified (or the candidate is not finite).
        The segment may leave the (non-convex) stable set: then the result is ``None`` although
        verified points next to ``x_c`` may exist (:meth:`repair` tries other origins).
        """
        x_c = np.asarray(x_c, dtype=np.float64)
        o = self.start if origin is None else np.asarray(origin, dtype=np.float64)
        if not np.all(np.isfinite(x_c)):
            return None
        d = x_c - o
        if not np.any(d):
            return None
        th_max = self.theta_linear(o, d)
        if th_max <= 0.0:
            return None

        def point(theta: float) -> np.ndarray:
            return np.clip(o + theta * d, self.lower, self.upper)

        def g(theta: float) -> float:
            x = point(theta)
            return self.value(x) if self.feasible(x) else math.inf

        prev_bad = None
        for delta in (0.0, *PULL_BACK_STEPS):
            theta = th_max * (1.0 - delta)
            if theta <= 0.0:
                break
            if g(theta) <= 0.0:
                if prev_bad is not None:
                    theta, _ = brent_refine(g, theta, prev_bad, xtol)
                return point(theta)
            prev_bad = theta
        return None

    def repair(self, x_c: np.ndarray, anchors: tuple[np.ndarray, ...] = ()
               ) -> np.ndarray | None:
        """The best verified point found next to a solver's candidate ``x_c``.

        ``x_c`` is projected onto the linear constraints (:meth:`project`). When that point is
        not verified (a solver ends on the stability boundary up to its tolerance, and IPOPT
        may leave the box by its bound relaxation), it is pulled back (:meth:`pull_back`)
        toward verified origins, nearest first, until one gives a verified point: a point a
        little against the objective's ascent direction from it (the first verified of the
        steps :data:`REPAIR_STEPS`), the given ``anchors`` (e.g. the local solve's own start)
        and ``start``. Returns that point, ``None`` when none is found; every point returned
        satisfies :meth:`verified`.
        """
        x_c = np.asarray(x_c, dtype=np.float64)
        if not np.all(np.isfinite(x_c)):
            return None
        x_p = self.project(x_c)
        if x_p is None:
            x_p = x_c
        elif self.verified(x_p):
            return x_p
        origins: list[np.ndarray] = []
        u = self.ascent_direction(x_p, 1.0)
        if np.any(u):
            for step in REPAIR_STEPS:
                near = self.project(x_p - step * u)
                if near is not None and self.verified(near):
                    origins.append(near)
                    break
        origins += [np.asarray(a, dtype=np.float64) for a in anchors]
        origins.append(self.start)
        for o in origins:
            if not self.verified(o):
                continue
            x_v = self.pull_back(x_p, origin=o)
            if x_v is not None and self.verified(x_v):
                return x_v
        return None

    def push_out(self, x_v: np.ndarray, u: np.ndarray, xtol: float = 1e-13) -> np.ndarray:
        """Move the verified ``x_v`` along ``x_v + theta u``, ``theta`` in ``[0, 1]`` (within the
        linear constraints), to the crossing of ``spectral_abscissa = -eps``: recovers the safety
        margin a solver leaves. Returns a verified point (``x_v`` when no step verifies)."""
        if not np.any(u):
            return x_v
        th_cap = self.theta_linear(x_v, u)
        if th_cap <= 0.0:
            return x_v

        def point(theta: float) -> np.ndarray:
            return np.clip(x_v + theta * u, self.lower, self.upper)

        def g(theta: float) -> float:
            x = point(theta)
            return self.value(x) if self.feasible(x) else math.inf

        good = 0.0
        for rel in (1e-10, 1e-8, 1e-6, 1e-4, 1e-2, 1.0):
            theta = th_cap * rel
            if g(theta) <= 0.0:
                good = theta
            else:
                good, _ = brent_refine(g, good, theta, xtol)
                break
        x = point(good)
        return x if good > 0.0 and self.verified(x) else x_v

    def ascent_direction(self, x: np.ndarray, step: float = 1e-3) -> np.ndarray:
        """``step`` (in scaled variables) along the linear objective, projected off the
        constraints active at ``x``; zero for nonlinear objectives."""
        if self.linear is None:
            return np.zeros(self.dim)
        s = self.scale
        u = self.linear * s  # ascent in z = (x - start) / s
        tol = 1e-9
        with np.errstate(invalid="ignore"):
            near_hi = x >= self.upper - tol * (1.0 + np.abs(self.upper))
            near_lo = x <= self.lower + tol * (1.0 + np.abs(self.lower))
        for _ in range(2):
            at_hi = near_hi & (u > 0)
            at_lo = near_lo & (u < 0)
            u = np.where(at_hi | at_lo, 0.0, u)
            if self.A.shape[0]:
                act = self.A @ x >= self.b - tol * (1.0 + np.abs(self.b))
                if np.any(act):
                    As = self.A[act] * s
                    u = u - As.T @ np.linalg.lstsq(As @ As.T, As @ u, rcond=None)[0]
        nrm = float(np.max(np.abs(u)))
        if nrm == 0.0 or float(self.linear @ (s * u)) <= 0.0:
            return np.zeros(self.dim)
        return s * (step * u / nrm)

    def polish(self, x_v: np.ndarray) -> np.ndarray:
        """:meth:`push_out` along the ray from ``start`` and along :meth:`ascent_direction`."""
        best = x_v
        for _ in range(2):
            for u in (1e-3 * (best - self.start), self.ascent_direction(best)):
                x = self.push_out(best, u)
                if self.objective(x) > self.objective(best):
                    best = x
        return best
