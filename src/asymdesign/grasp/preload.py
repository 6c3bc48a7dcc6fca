"""Largest preload scales of a planar grasp: certified, exactly stable, valid (max_preload).

:func:`max_preload` scans a one-parameter preload family (``kind="force"`` scales the normal
preloads, ``"tangential"`` the tangential/normal ratios, a callable is any family) for the largest
scale certified by each criterion and for which the grasp builds, by the one scan-then-refine
search of :mod:`asymdesign.scan`, and the largest exactly stable scale by
:func:`asymdesign.design.exact.exact_max_scale`. Re-exported by
:mod:`asymdesign.grasp.synthesis`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..criteria import METHODS, certify
from ..design.exact import exact_max_scale
from ..design.result import ExactOptimum
from ..errors import ModelError
from ..exact import spectral_abscissa
from ..scan import ScaleLimit, scan_limit
from ..system import System
from .geometry import FingerContact
from .planar import PlanarGrasp, build_grasp
from .source import GraspBuilder, GraspSource, check_method, grasp_source, normal_force

__all__ = ["KINDS", "PreloadResult", "ScaleLimit", "max_preload", "scale_preload"]

#: Preload scalings of :func:`max_preload`.
KINDS = ("force", "tangential")


@dataclass(frozen=True)
class PreloadResult:
    """Outcome of :func:`max_preload`.

    Attributes
    ----------
    kind : str
        ``"force"``, ``"tangential"`` or ``"custom"``.
    lo, hi, start : float
        Scale range and the scan's start.
    criteria : dict of str to ScaleLimit
        Largest certified scale per criterion.
    validity : ScaleLimit
        Largest scale for which the grasp builds (equilibrium, sticking, contact, closure).
    exact : ExactOptimum
        :func:`~asymdesign.design.exact.exact_max_scale` (invalid grasps count as unstable).
    exact_limit : float or None
        ``exact.objective`` when ``exact`` is optimal.
    exact_failure : str
        Why the exact bracket's upper end fails (``"unstable ..."`` or ``"invalid grasp: ..."``).
    friction_limit : float or None
        Nominal friction-cone limit of the description preload: ``min_i mu_i / |ratio_i|`` for
        ``kind="tangential"`` (``inf`` without tangential preload); ``None`` otherwise (the
        ratios are not scaled).
    evaluations : int
        Grasps built.
    """

    kind: str
    lo: float
    hi: float
    start: float
    criteria: dict[str, ScaleLimit]
    validity: ScaleLimit
    exact: ExactOptimum
    exact_limit: float | None
    exact_failure: str
    friction_limit: float | None
    evaluations: int

    def limit(self, method: str) -> float | None:
        """The criterion limit ``t`` of ``method`` (or ``"exact"``, ``"valid"``)."""
        if method == "exact":
            return self.exact_limit
        if method == "valid":
            return self.validity.t
        return self.criteria[method].t

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind, "lo": self.lo, "hi": self.hi, "start": self.start,
            "criteria": {m: c.to_dict() for m, c in self.criteria.items()},
            "validity": self.validity.to_dict(),
            "exact": self.exact.to_dict(),
            "exact_limit": self.exact_limit,
            "exact_failure": self.exact_failure,
            "friction_limit": self.friction_limit,
            "evaluations": self.evaluations,
        }


def scale_preload(contacts: Sequence[FingerContact], kind: str, t: float
                  ) -> list[FingerContact]:
    """The contacts with the preload scaled by ``t`` (see :func:`max_preload` for ``kind``)."""
    if kind not in KINDS:
        raise ValueError(f"unknown kind {kind!r}; choose one of {', '.join(KINDS)}")
    if kind == "force":
        return [replace(c, force=t * normal_force(c), approach=None) for c in contacts]
    return [replace(c, ratio=t * float(c.ratio)) for c in contacts]


def max_preload(
    source: GraspSource,
    *,
    kind: str = "force",
    scale: tuple[float, float] | None = None,
    start: float | None = None,
    methods: Sequence[str] = METHODS,
    n_grid: int = 41,
    xtol: float = 1e-8,
    eps: float = 1e-9,
    build_options: dict[str, Any] | None = None,
) -> PreloadResult:
    """Largest preload scale certified by each criterion, exactly stable, and valid.

    Parameters
    ----------
    source : (GraspObject, contacts), PlanarGrasp, or callable
        The grasp; a callable ``t -> PlanarGrasp`` is itself the family (``kind`` ignored,
        reported as ``"custom"``; ``scale`` is then required).
    kind : {"force", "tangential"}
        ``"force"``: ``fn0_i -> t fn0_i`` at every contact (approach-given contacts are converted
        to their force), ratios kept. ``"tangential"``: ``ratio_i -> t ratio_i``, forces kept.
    scale : (lo, hi), optional
        Range of ``t``. Default ``(0.1, 10)`` for ``"force"`` and ``(0, t_friction)`` for
        ``"tangential"`` (``t_friction = min_i mu_i/|ratio_i|``, the cone edge in the description).
        ``t = 1`` is the given preload.
    start : float, optional
        Where the scans begin (default ``lo``).
    methods : sequence of str
        Criteria reported.
    n_grid, xtol :
        Grid points from ``start`` to ``hi`` and the bisection/Brent tolerance on ``t``
        (relative to ``max(1, |t|)`` for the bisection).
    eps : float
        Exact stability margin: ``spectral_abscissa <= -eps``.
    build_options : dict, optional
        Passed to :func:`build_grasp` (e.g. ``load``); ``check_jacobian`` defaults to False.

    Returns
    -------
    PreloadResult
    """
    for m in methods:
        check_method(m)
    opts = {"check_jacobian": False}
    friction_limit: float | None = None
    if callable(source) and not isinstance(source, PlanarGrasp):
        if scale is None:
            raise ValueError("scale=(lo, hi) is required for a callable grasp family")
        kind = "custom"
        make = source
    else:
        if kind not in KINDS:
            raise ValueError(f"unknown kind {kind!r}; choose one of {', '.join(KINDS)}")
        obj, contacts, base = grasp_source(source)
        opts.update(base)
        opts.update(build_options or {})
        if kind == "tangential":
            lims = [float(c.law.mu) / abs(float(c.ratio)) for c in contacts if c.ratio != 0]
            if not lims:
                raise ModelError("kind='tangential': no contact has a tangential preload "
                                 "(every ratio is 0), there is nothing to scale")
            friction_limit = min(lims)
        if scale is None:
            scale = (0.1, 10.0) if kind == "force" else (0.0, friction_limit)

        def make(t: float) -> PlanarGrasp:
            return build_grasp(obj, scale_preload(contacts, kind, t), **opts)

    lo, hi = (float(v) for v in scale)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"need a finite scale range lo < hi (got {scale})")
    if n_grid < 2:
        raise ValueError(f"n_grid must be at least 2 (got {n_grid})")
    t0 = lo if start is None else float(start)
    if not lo <= t0 <= hi:
        raise ValueError(f"start = {t0} is outside [{lo}, {hi}]")
    build = GraspBuilder(lambda t: make(float(t)))

    def system(t: float) -> System:
        g = build(float(t))
        if isinstance(g, str):
            raise ModelError(g)
        return g.system

    def valid(t: float) -> str:
        g = build(float(t))
        return f"invalid grasp: {g}" if isinstance(g, str) else ""

    def certified(method: str) -> Callable[[float], str]:
        def test(t: float) -> str:
            g = build(float(t))
            if isinstance(g, str):
                return f"invalid grasp: {g}"
            c = certify(g.system, method)
            return "" if c.certified else f"{c.verdict} ({c.reason})"
        return test

    grid = np.linspace(t0, hi, n_grid)
    limits = {m: scan_limit(certified(m), grid, xtol=xtol, method=m) for m in methods}
    validity = scan_limit(valid, grid, xtol=xtol, method="valid")
    ex = exact_max_scale(system, lo, hi, start=t0, eps=eps, n_grid=n_grid, xtol=xtol)
    exact_failure = ""
    if ex.bracket is not None:
        g = build(float(ex.bracket[1]))
        exact_failure = (f"invalid grasp: {g}" if isinstance(g, str) else
                         f"unstable (spectral abscissa {spectral_abscissa(g.system):.6g})")
    elif ex.status != "optimal":
        exact_failure = ex.message
    return PreloadResult(
        kind=kind, lo=lo, hi=hi, start=t0, criteria=limits, validity=validity, exact=ex,
        exact_limit=float(ex.objective) if ex.status == "optimal" else None,
        exact_failure=exact_failure, friction_limit=friction_limit,
        evaluations=build.evaluations)
