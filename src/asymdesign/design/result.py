"""Design results: the solver's claim, re-verified by the core, beside the exact optimum."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..criteria import Certificate

__all__ = ["EXACT_STATUSES", "STATUSES", "DesignResult", "ExactOptimum"]

#: Result statuses. Only ``"optimal"`` carries an optimum.
STATUSES = ("optimal", "infeasible", "unbounded", "failed")
#: Statuses of an :class:`ExactOptimum`: :data:`STATUSES` and ``"feasible"`` (a verified point,
#: local optimality not established) and ``"not_attained"`` (the exact infimum is the
#: constraints' own bound, approached but not attained with the margin ``eps``).
EXACT_STATUSES = (*STATUSES, "feasible", "not_attained")


@dataclass(frozen=True)
class ExactOptimum:
    """The same design problem under exact stability (spectral abscissa ``<= -eps``).

    Attributes
    ----------
    x : ndarray or None
        Best exactly-stable point found (verified: feasible, spectral abscissa ``<= -eps``).
    objective : float
        Objective at ``x``.
    method : str
        ``"bracket + brent"``, ``"lienard-chipart + ipopt"``, ``"derivative-free"`` or
        ``"linear bound + segment"``.
    status : str
        One of :data:`EXACT_STATUSES`. ``"optimal"``: the optimum (one parameter), or the best
        verified local optimum of a multistart (several; not a global certificate).
        ``"feasible"``: a verified point, no claim of optimality (a local solve reached a
        better point that could not be verified). ``"not_attained"``: a minimization whose
        exact infimum is the constraints' own lower bound, not attained with the margin
        ``eps`` at the constraints' minimizer; ``x`` is a verified point within a relative
        ``1e-6`` of it (the message gives the bound). ``"unbounded"``, ``"infeasible"``,
        ``"failed"``: as the messages say.
    spectral_abscissa : float
        At ``x`` (``<= -eps``), or at the start point when ``x`` is None.
    eps : float
    bracket : tuple of float or None
        For one-parameter problems: ``(stable, unstable)`` parameter values.
    message : str
    """

    x: np.ndarray | None
    objective: float
    method: str
    status: str
    spectral_abscissa: float
    eps: float
    bracket: tuple[float, float] | None = None
    message: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "x": None if self.x is None else np.asarray(self.x).tolist(),
            "objective": self.objective,
            "method": self.method,
            "status": self.status,
            "spectral_abscissa": self.spectral_abscissa,
            "eps": self.eps,
            "bracket": None if self.bracket is None else list(self.bracket),
            "message": self.message,
        }


@dataclass(frozen=True)
class DesignResult:
    """Outcome of a design problem.

    Attributes
    ----------
    problem : str
        ``"max_asymmetry"``, ``"max_parameter"``, ``"min_damping"``, ``"nonlinear"``, ...
    method : str
        The criterion constraining the design (``"shapiro"`` or ``"damping_weighted"``).
    status : str
        One of :data:`STATUSES`; anything but ``"optimal"`` has ``x = None``.
    x : ndarray or None
        The solver's optimum (on the criterion boundary, where the certificate is inconclusive).
    objective : float
        Objective at ``x`` (``nan`` unless optimal).
    certified_x : ndarray or None
        A point backed off from ``x`` into the certified set, certified by the core
        (:func:`asymdesign.certify`), independent of the solver's claim.
    certificate : Certificate or None
        The core's certificate at ``certified_x``.
    certified_objective : float
    solver : str
    solver_status : str
        The solver's own status string.
    solve_time : float
        Seconds.
    iterations : int or None
    exact : ExactOptimum or None
        The same problem under exact stability.
    message : str
    names : tuple of str
    """

    problem: str
    method: str
    status: str
    x: np.ndarray | None
    objective: float
    certified_x: np.ndarray | None
    certificate: Certificate | None
    certified_objective: float
    solver: str
    solver_status: str
    solve_time: float
    iterations: int | None
    exact: ExactOptimum | None = None
    message: str = ""
    names: tuple[str, ...] = field(default=())
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "optimal"

    @property
    def exact_ratio(self) -> float | None:
        """Criterion objective over exact objective (both measured from 0).

        Only when the design is optimal, the exact status is ``"optimal"`` and both objectives
        are positive and finite; ``None`` otherwise (a ratio to a lower bound, an unbounded or
        not attained exact optimum, or an objective of either sign, would mean nothing).
        """
        if self.exact is None or not self.ok or self.exact.x is None:
            return None
        if self.exact.status != "optimal":
            return None
        a, b = float(self.objective), float(self.exact.objective)
        if not (math.isfinite(a) and math.isfinite(b) and a > 0.0 and b > 0.0):
            return None
        return a / b

    def _repr_html_(self) -> str:
        """HTML table for notebooks (:func:`asymdesign.report.html.design_result_html`,
        registered with :mod:`asymdesign.display`)."""
        from ..display import render

        return render("design_result_html", self)

    def to_dict(self) -> dict[str, Any]:
        def arr(a):
            return None if a is None else np.asarray(a).tolist()

        return {
            "problem": self.problem,
            "method": self.method,
            "status": self.status,
            "names": list(self.names),
            "x": arr(self.x),
            "objective": self.objective,
            "certified_x": arr(self.certified_x),
            "certified_objective": self.certified_objective,
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
            "solver": self.solver,
            "solver_status": self.solver_status,
            "solve_time": self.solve_time,
            "iterations": self.iterations,
            "exact": None if self.exact is None else self.exact.to_dict(),
            "exact_ratio": self.exact_ratio,
            "message": self.message,
            "extra": self.extra,
        }
