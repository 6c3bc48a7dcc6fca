"""One-variable designs by Lyapunov proofs over a segment (docs/theory.md, "Proofs over parameter
sets").

:func:`max_parameter_proved` is ``max_parameter(..., method="lyapunov")``: for an affine family of
one variable it returns the largest ``x`` such that the whole segment from the start ``x_ref`` to
``x`` (in the objective's direction) is proved asymptotically stable, piece by piece, by
:func:`asymdesign.proofs.certify_interval`. The segment proved is bounded by the exact crossing
(bracketed with the spectral abscissa, refined by Brent's method) or by the constraint, whichever
is nearer; the proved end approaches the exact crossing from inside and never passes it.

Unlike the conic designs, the damping may vary with the variable (``AffineFamily.D``): the vertex
theorem holds for any affine ``Kd(x)``, ``Kp(x)`` with a fixed ``M``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.optimize import brentq

from ..criteria import certify
from ..errors import ModelError
from ..exact import spectral_abscissa
from ..proofs import IntervalProof, certify_interval
from .conic import checked_constraints, checked_vector
from .exact import exact_optimum
from .family import AffineFamily, LinearConstraints
from .finish import attach_exact
from .result import DesignResult

__all__ = ["PROOF_SOLVER", "feasible_interval", "max_parameter_proved"]

#: The ``solver`` of a proved design.
PROOF_SOLVER = "certify_interval"
#: Doublings of the first step when no constraint bounds the search for the exact crossing.
_MAX_DOUBLINGS = 64


def feasible_interval(constraints: LinearConstraints | None) -> tuple[float, float]:
    """``[lo, hi]`` of one variable allowed by bounds and rows ``a x <= b``.

    Returns
    -------
    (lo, hi) : tuple of float
        Infinite ends where unbounded; ``lo > hi`` when the constraints are infeasible.
    """
    lo, hi = -math.inf, math.inf
    if constraints is None:
        return lo, hi
    if constraints.lower is not None:
        lo = float(constraints.lower[0])
    if constraints.upper is not None:
        hi = float(constraints.upper[0])
    if constraints.A is not None:
        for a, b in zip(np.asarray(constraints.A)[:, 0], np.asarray(constraints.b), strict=True):
            if a > 0:
                hi = min(hi, float(b) / float(a))
            elif a < 0:
                lo = max(lo, float(b) / float(a))
            elif b < 0:
                return math.inf, -math.inf  # 0 <= b fails: no point satisfies the row
    return lo, hi


def _oriented(family: AffineFamily, sign: float) -> AffineFamily:
    """The family in ``u = sign x`` (``K``, ``D`` negated for ``sign < 0``)."""
    if sign > 0:
        return family
    return AffineFamily(family.M, family.Kd, family.K0, [-family.K[0]], names=family.names,
                        D=[-family.D[0]])


def _abscissa(family: AffineFamily, u: float) -> float:
    """Spectral abscissa of ``family.at(u)``; ``inf`` where no valid system exists there."""
    try:
        return spectral_abscissa(family.at([u]))
    except ModelError:
        return math.inf


def _crossing(fam: AffineFamily, u0: float, u_max: float) -> tuple[float | None, str]:
    """The first exact crossing after ``u0`` (stable) up to ``u_max``, and a note.

    Steps double from ``max(1, |u0|) 2^-10``, capped at ``u_max``; the first unstable point
    brackets the crossing with the previous one, refined by Brent's method. ``None`` when every
    tested point up to ``u_max`` (or the last doubling) is stable. As on any grid, a crossing
    that comes back before the next point is not seen (the proof still stops at it).
    """
    h = max(1.0, abs(u0)) * 2.0 ** -10
    pts = [min(u0 + h * 2.0 ** k, u_max) for k in range(_MAX_DOUBLINGS)]
    pts = [u for i, u in enumerate(pts) if u > u0 and (i == 0 or u > pts[i - 1])]
    prev = u0
    for u in pts:
        if _abscissa(fam, float(u)) >= 0.0:
            a, b = prev, float(u)
            if not math.isfinite(_abscissa(fam, b)):
                return b, f"no valid system at {b:.10g}"
            xtol = 1e-13 * max(1.0, abs(b))
            return float(brentq(lambda t: _abscissa(fam, t), a, b, xtol=xtol)), "Brent"
        prev = float(u)
    return None, f"stable at every tested point up to {prev:.6g}"


def _result(status: str, c: float, x: float | None, proof: IntervalProof | None,
            message: str, names: Sequence[str], extra: dict[str, Any],
            certificate: Any = None) -> DesignResult:
    xv = None if x is None else np.array([x])
    obj = math.nan if x is None else float(c * x)
    if proof is None:
        solver_status, seconds, examined = status, 0.0, None
    else:
        solver_status = ("complete" if proof.complete else proof.stopped
                         or "proved up to a failed piece")
        seconds, examined = proof.seconds, proof.n_examined
    return DesignResult("max_parameter", "lyapunov", status, xv, obj, xv, certificate, obj,
                        PROOF_SOLVER, solver_status, seconds, examined, message=message,
                        names=tuple(names), extra=extra)


def max_parameter_proved(family: AffineFamily, objective: Sequence[float],
                         constraints: LinearConstraints | None = None, *,
                         x_ref: Sequence[float] | float | None = None, exact: bool = True,
                         eps: float = 1e-9, time_budget: float | None = None) -> DesignResult:
    """``max c x`` over the segments from ``x_ref`` proved stable by Lyapunov certificates.

    Parameters
    ----------
    family : AffineFamily
        One variable; ``M`` fixed, ``Kd`` and ``Kp`` affine in it (the damping may vary).
    objective : sequence of float
        ``c`` (one nonzero entry): the direction of the segment.
    constraints : LinearConstraints, optional
        Bounds and rows ``a x <= b``.
    x_ref : float or sequence of one float, optional
        The start of the segment, inside the constraints. Default: the end of the feasible
        interval opposite the objective's direction when it is finite (the lower bound for
        ``c > 0``), else ``0`` when feasible, else the nearest finite end.
    exact : bool
        Attach the exact optimum (:func:`asymdesign.design.exact_optimum`, fixed damping only).
    eps : float
        Its stability margin.
    time_budget : float, optional
        Seconds allowed to :func:`asymdesign.proofs.certify_interval`.

    Returns
    -------
    DesignResult
        ``method = "lyapunov"``, ``solver = "certify_interval"``. ``x`` and ``certified_x``: the
        proved end (every point between ``x_ref`` and it is proved); ``certificate``:
        ``certify(family.at(x), "lyapunov")`` with the rounding of forming ``Kp(x)`` charged.
        ``extra``: ``x_ref``, the ``segment`` tried, the ``exact_crossing`` (or ``None``),
        ``proved_fraction`` of the segment from ``x_ref`` to the crossing, and the
        ``IntervalProof`` as ``proof`` (in the coordinate ``proof_coordinate``, ``"x"`` or
        ``"-x"`` for a negative objective). Status ``"infeasible"`` when the start is unstable
        or not proved, ``"unbounded"`` when no crossing nor constraint bounds the segment.

    Raises
    ------
    ModelError
        More than one variable (use :func:`asymdesign.proofs.certify_box`), a zero objective,
        bad constraints or an ``x_ref`` outside them.
    """
    if family.dim != 1:
        raise ModelError(f"method='lyapunov': max_parameter proves a segment of one variable "
                         f"(the family has {family.dim}: {', '.join(family.names)}); use "
                         "asymdesign.proofs.certify_box to prove a box of several variables")
    c = float(checked_vector("objective", objective, 1)[0])
    if c == 0.0:
        raise ModelError("objective: must be nonzero (it gives the direction of the segment)")
    constraints = checked_constraints(constraints, 1)
    names = family.names
    lo, hi = feasible_interval(constraints)
    if not lo <= hi:
        return _result("infeasible", c, None, None, "the constraints admit no point", names,
                       {"x_ref": None})
    sign = 1.0 if c > 0 else -1.0
    u_lo, u_hi = (lo, hi) if sign > 0 else (-hi, -lo)
    if x_ref is None:
        u0 = (u_lo if math.isfinite(u_lo) else 0.0 if u_lo <= 0.0 <= u_hi else u_hi)
    else:
        x0 = float(checked_vector("x_ref", x_ref, 1)[0])
        if not lo <= x0 <= hi:
            raise ModelError(f"x_ref = {x0:g} violates the constraints (feasible interval "
                             f"[{lo:g}, {hi:g}])")
        u0 = sign * x0
    x_start = sign * u0 + 0.0  # no -0.0
    fam = _oriented(family, sign)
    extra: dict[str, Any] = {"x_ref": [x_start], "proof_coordinate": "x" if sign > 0 else "-x"}
    a0 = _abscissa(fam, u0)
    if not a0 < 0.0:
        return _result("infeasible", c, None, None,
                       f"the start {names[0]} = {x_start:g} is not exactly stable (spectral "
                       f"abscissa {a0:.3g}): nothing to prove", names, extra)
    t_star, note = _crossing(fam, u0, u_hi)
    extra["exact_crossing"] = None if t_star is None else sign * t_star
    if t_star is None and not math.isfinite(u_hi):
        return _result("unbounded", c, None, None,
                       f"no exact crossing found ({note}) and no constraint bounds the segment: "
                       "a proof needs a bounded segment (give a bound)", names, extra)
    u_end = u_hi if t_star is None else min(t_star, u_hi)
    extra["segment"] = sorted([x_start, sign * u_end])
    if u_end <= u0:
        cert = certify(family.at([x_start]), "lyapunov",
                       input_error=family.input_error([x_start]))
        status = "optimal" if cert.certified else "infeasible"
        return _result(status, c, x_start if cert.certified else None, None,
                       f"the segment is the start point alone: {cert.reason}", names, extra,
                       cert if cert.certified else None)
    proof = certify_interval(fam, u0, u_end, time_budget=time_budget)
    extra["proof"] = proof.to_dict()
    if proof.proved_upto is None:
        return _result("infeasible", c, None, proof, proof.reason, names, extra)
    x_end = sign * proof.proved_upto
    if t_star is not None:
        extra["proved_fraction"] = (proof.proved_upto - u0) / (t_star - u0)
    cert = certify(family.at([x_end]), "lyapunov", input_error=family.input_error([x_end]))
    bound = ("the exact crossing" if t_star is not None and t_star <= u_hi else "the constraint")
    message = (f"[{min(x_start, x_end):.10g}, {max(x_start, x_end):.10g}] proved with "
               f"{proof.n_pieces} piece(s) toward {bound} at {names[0]} = {sign * u_end:.10g}")
    if not cert.certified:
        message += (f"; the end point alone is not certified by certify(..., 'lyapunov') "
                    f"({cert.reason}), the interval proof covers it")
    res = _result("optimal", c, x_end, proof, message, names, extra, cert)
    if not exact:
        return res
    if family.varying_damping:
        return attach_exact(res, None)
    cons = constraints if constraints is not None else LinearConstraints()
    return attach_exact(res, lambda: exact_optimum(family, [c], cons, start=[x_start], eps=eps))
