"""The one scan-then-refine search of the package, and its result type.

Every one-parameter limit in the package is found the same way: a grid is scanned from its first
point for the first point where a test fails, then the bracket between that point and the last
passing one is refined to a tolerance. :func:`scan_limit` does both; :class:`Limit` is its
result (``CriterionLimit`` of :func:`asymdesign.exact.stability_boundary` and ``ScaleLimit`` of
:func:`asymdesign.grasp.preload.max_preload` are this class).

A *test* maps a parameter ``t`` to ``""`` when ``t`` passes and to the reason it fails otherwise.
Three refinements of the first failing grid bracket are offered:

* ``"bisect"``: bisection on the test; the limit ``t`` passes, ``t_fail`` fails, both evaluated.
* ``"brent"``: Brent's method on a numerical ``value`` (pass iff ``value(t) <= 0``) with the
  bracket tracked through every evaluated point (:func:`brent_refine`); ``t`` and ``t_fail``
  are evaluated, ``t`` passes.
* ``"root"``: the root of ``value`` in the grid bracket by Brent's method (``t`` a root within
  ``xtol``, evaluated on neither side).

The search is a grid statement: a failure between two grid points that passes again before the
next one is not seen.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "REFINEMENTS",
    "CriterionLimit",
    "Limit",
    "ScaleLimit",
    "brent_refine",
    "relative_width",
    "scan_limit",
]

#: The refinements of :func:`scan_limit`.
REFINEMENTS: tuple[str, ...] = ("bisect", "brent", "root")
_MACHINE_EPS = float(np.finfo(np.float64).eps)


@dataclass(frozen=True)
class Limit:
    """Largest ``t`` of a grid scan with the test passing on every grid point of ``[start, t]``.

    Attributes
    ----------
    method : str
        What was tested: a criterion (``"shapiro"``, ``"damping_weighted"``) or another property
        (``"valid"``: the grasp builds).
    t : float or None
        The limit; passing and evaluated for the ``"bisect"`` and ``"brent"`` refinements, a
        root of the value within the tolerance for ``"root"``. ``None`` when ``start`` itself
        fails.
    bracket : tuple of float or None
        ``(t, t_fail)``, ``t_fail`` the nearest failing parameter found (for ``"root"``: the
        grid bracket). ``None`` when the whole range passes or ``start`` fails.
    reached_hi : bool
        True when every grid point passes.
    failure : str or None
        Why ``t_fail`` (or ``start``) fails (for ``"root"``: why the failing grid point fails);
        ``""`` when nothing failed. ``None`` when the search was asked not to keep reasons (then
        ``to_dict`` has no ``"failure"`` key).
    grid_bracket : tuple of float or None
        The grid points enclosing the first failure (before refinement); not in ``to_dict``.
    """

    method: str
    t: float | None
    bracket: tuple[float, float] | None
    reached_hi: bool
    failure: str | None = None
    grid_bracket: tuple[float, float] | None = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """``method``, ``t``, ``bracket`` (a list or None), ``reached_hi`` and, when kept,
        ``failure``."""
        out: dict[str, Any] = {"method": self.method, "t": self.t,
                               "bracket": None if self.bracket is None else list(self.bracket),
                               "reached_hi": self.reached_hi}
        if self.failure is not None:
            out["failure"] = self.failure
        return out


#: The largest parameter certified by one criterion (:func:`asymdesign.stability_boundary`).
CriterionLimit = Limit
#: The largest preload scale with a property (:func:`asymdesign.grasp.max_preload`).
ScaleLimit = Limit


def relative_width(xtol: float) -> Callable[[float, float], bool]:
    """The default stopping rule of the bisection: ``|bad - good| <= xtol max(1, |good|)``."""

    def converged(good: float, bad: float) -> bool:
        return not bad - good > xtol * max(1.0, abs(good))

    return converged


def brent_refine(value: Callable[[float], float], good: float, bad: float,
                 xtol: float) -> tuple[float, float]:
    """Shrink ``[good, bad]`` (``value(good) <= 0 < value(bad)``, either order) by Brent's method.

    Returns ``(s, u)`` with ``value(s) <= 0`` and ``value(u) > 0`` evaluated, ``s`` the last good
    point before the first bad one seen from ``good``, ``|u - s|`` within ``xtol`` (plus
    ``4 eps_mach |s|``) unless the sign changes more than once inside. A non-finite value counts
    as bad.
    """
    evals: dict[float, float] = {}

    def f(t: float) -> float:
        v = value(t)
        v = v if math.isfinite(v) else 1.0  # invalid systems count as unstable
        evals[t] = v
        return v

    for _ in range(50):
        if abs(bad - good) <= 2.0 * (xtol + 4.0 * _MACHINE_EPS * max(abs(good), abs(bad))):
            break
        lo, hi = (good, bad) if good < bad else (bad, good)
        try:
            brentq(f, lo, hi, xtol=xtol, rtol=4.0 * _MACHINE_EPS, maxiter=200)
        except (ValueError, RuntimeError):
            pass
        sgn = 1.0 if bad > good else -1.0
        inside = sorted((t for t in evals if sgn * (t - good) > 0 and sgn * (bad - t) > 0),
                        key=lambda t: sgn * (t - good))
        new_good, new_bad = good, bad
        for t in inside:
            if evals[t] > 0.0:
                new_bad = t
                break
            new_good = t
        if (new_good, new_bad) == (good, bad):
            break
        good, bad = new_good, new_bad
    return good, bad


def _bisect(test: Callable[[float], str], good: float, bad: float, why: str,
            converged: Callable[[float, float], bool]) -> tuple[float, float, str]:
    while not converged(good, bad):
        mid = 0.5 * (good + bad)
        reason = test(mid)
        if reason:
            bad, why = mid, reason
        else:
            good = mid
    return good, bad, why


def scan_limit(
    test: Callable[[float], str],
    grid: Sequence[float] | np.ndarray,
    *,
    xtol: float,
    method: str = "",
    refine: str = "bisect",
    value: Callable[[float], float] | None = None,
    converged: Callable[[float, float], bool] | None = None,
    test_start: bool = True,
    explain: bool = True,
) -> Limit:
    """Scan ``grid`` for the first point where ``test`` fails, then refine that bracket.

    Parameters
    ----------
    test : callable
        ``t -> ""`` when ``t`` passes, else the reason it fails.
    grid : sequence of float
        Scanned in order from ``grid[0]``, the start.
    xtol : float
        Tolerance of the refinement (see ``converged`` for ``"bisect"``; Brent's ``xtol``,
        absolute, for ``"brent"`` and ``"root"``).
    method : str
        Copied to the result.
    refine : {"bisect", "brent", "root"}
        The refinement (module docstring). ``"brent"`` and ``"root"`` need ``value``.
    value : callable, optional
        ``t -> float`` whose sign the test follows (pass iff ``value(t) <= 0`` for ``"brent"``;
        a sign change for ``"root"``).
    converged : callable, optional
        ``(good, bad) -> bool``, when the bisection stops; default :func:`relative_width`.
    test_start : bool
        When False, ``grid[0]`` is taken as passing without evaluating the test there.
    explain : bool
        When False, the result's ``failure`` is ``None`` (no reason kept).

    Returns
    -------
    Limit
        ``t = None`` when the start fails; ``reached_hi`` when every grid point passes (then
        ``t`` is the last grid point); otherwise the refined bracket.
    """
    if refine not in REFINEMENTS:
        raise ValueError(f"unknown refinement {refine!r}; choose from {', '.join(REFINEMENTS)}")
    if refine != "bisect" and value is None:
        raise ValueError(f"refine={refine!r} needs a value function")

    def kept(reason: str) -> str | None:
        return reason if explain else None

    if test_start:
        why = test(float(grid[0]))
        if why:
            return Limit(method, None, None, False, kept(why))
    good, bad, why = float(grid[0]), None, ""
    for t in grid[1:]:
        reason = test(float(t))
        if reason:
            bad, why = float(t), reason
            break
        good = float(t)
    if bad is None:
        return Limit(method, good, None, True, kept(""))
    grid_bracket = (good, bad)
    if refine == "bisect":
        good, bad, why = _bisect(test, good, bad, why, converged or relative_width(xtol))
    elif refine == "brent":
        assert value is not None
        good, bad = brent_refine(value, good, bad, xtol)
        why = test(bad) if explain else ""  # the reason at the refined end (one more test)
    else:
        assert value is not None
        root = float(brentq(value, good, bad, xtol=xtol, rtol=4 * _MACHINE_EPS))
        return Limit(method, root, grid_bracket, False, kept(why), grid_bracket)
    return Limit(method, good, (good, bad), False, kept(why), grid_bracket)
