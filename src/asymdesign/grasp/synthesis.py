"""Preload and contact-location synthesis for planar grasps (DESIGN.md sections 5 and 6).

Three problems on a grasp given as an object and its finger contacts (or as a built
:class:`~asymdesign.grasp.planar.PlanarGrasp`, whose description is turned back into them by
:func:`grasp_setup`):

* :func:`max_preload` — the largest scale of the preload that stays certified, per criterion, and
  the largest scale that stays exactly stable. ``kind="force"`` scales every normal preload
  magnitude (``fn0_i -> t fn0_i``, ratios kept), ``kind="tangential"`` scales every
  tangential/normal loading ratio (``ratio_i -> t ratio_i``, forces kept) up to the friction limit
  ``t_friction = min_i mu_i / |ratio_i|``. A callable ``t -> PlanarGrasp`` defines any other
  one-parameter family (``kind="custom"``). Criterion limits: grid scan from ``start`` then
  bisection on ``asymdesign.certify(grasp.system, m).certified`` (the bracket ``(t, t_fail)`` is
  reported, ``t`` verified certified). A grasp that fails to build (slip at the equilibrium, lost
  contact, no equilibrium, not force closure, approach too large for the tip) counts as not
  certified and not exactly stable; :attr:`ScaleLimit.failure` says which. The exact limit is
  :func:`asymdesign.design.exact.exact_max_scale` (grid + Brent on the spectral abscissa).
  The ``validity`` limit is the largest scale for which the grasp builds at all.
  Note that the equilibrium is solved after the fingers are placed: for a two-finger grasp the
  equilibrium forces must be collinear, so a description-pose tangential preload that is not is
  largely absorbed by a small rigid motion of the object (the wedge at ``phi = 0.3`` keeps the
  finger-B utilization between 0.33 and 0.37 over the whole tangential scale range); the force
  scaling is the one that moves the certificates there.
* :func:`best_preload_profile` — per-contact normal forces (within bounds) and tangential ratios
  (within the friction cones, ``|ratio_i| <= (1 - friction_margin) mu_i``) minimizing the core
  certificate's ratio (``gamma_d / sqrt(alpha)`` or ``gamma / (beta sqrt(alpha))``; or
  maximizing its margin). Equilibrium is kept by construction: the fingers are placed from the
  description-pose preload and :func:`~asymdesign.grasp.planar.build_grasp` solves the
  equilibrium, checking the friction cones there.
* :func:`best_contact_locations` — arc-length positions ``s_i`` of the contacts along their (or
  given) faces, within the face bounds, by the same machinery.

Approach of the two optimizations, and why
------------------------------------------
The map ``profile -> (M, Kd, Kp)`` goes through a numerical equilibrium solve (damped Newton in
``build_grasp``), so it has no closed CasADi expression of the profile alone. Two routes:

* ``best_preload_profile(..., solver="ipopt")`` makes the equilibrium configuration ``q`` a
  variable instead: :func:`~asymdesign.grasp.planar.preload_wrench_function` gives the wrench
  ``w(q; dn0, ratio)`` as a CasADi function, ``Kp = -dw/dq`` by AD, and one NLP in ``(profile,
  q, t)`` is handed to :func:`asymdesign.design.design_nonlinear` (Cholesky-factor criterion
  constraints) with ``w = 0`` as two-sided inequalities and the skew part scaled by ``t``
  (maximizing ``t`` minimizes the certificate ratio, ``ratio* = 1/t*``; details in
  ``_ipopt_profile``). Each IPOPT optimum is re-verified by rebuilding the grasp with
  :func:`build_grasp` and :func:`asymdesign.certify`. On the default wedge it reaches the Powell
  optimum (Theorem 1) or a better one (damping-weighted, where Powell stalls with finger B at its
  lowest force although the ratio decreases monotonically in it) with a few grasp builds.
* ``solver="powell"`` (default; also :func:`best_contact_locations`): each evaluation builds
  the grasp (about 7 ms) and computes the core certificate; variables are normalized to the
  unit box and minimized by scipy's bounded Powell method (derivative-free: the certificate
  ratio contains a ``lambda_min`` and a spectral norm, which are only piecewise smooth) from the
  start profile and ``n_starts - 1`` seeded random starts. Profiles that do not build count as a
  large penalty. The reported optimum is the best *evaluated* profile (never worse than the
  start), rebuilt with the Jacobian check and re-certified by :func:`asymdesign.certify`;
  because the objective *is* the core certificate's ratio, a ratio ``< 1`` optimum is certified
  directly (no back-off needed).

Both are local (multistart) optima, not global certificates; ``solver_status`` reports how many
local solves converged (IPOPT: its return statuses, and how many optima the core re-verified).
The exact counterpart (``best_preload_profile(..., exact=True)``) is the profile in the same box
maximizing the exact decay rate ``-spectral_abscissa``, found derivative-free by
:func:`~asymdesign.design.exact.exact_optimum_nonlinear` from the certified optimum; the
spectral abscissa at the certified optimum is always reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.optimize import minimize

from ..criteria import METHODS, Certificate, certify
from ..design.exact import exact_max_scale, exact_optimum_nonlinear
from ..design.result import ExactOptimum
from ..errors import ModelError
from ..exact import spectral_abscissa
from ..scan import ScaleLimit, scan_limit
from ..system import System
from .contact import HertzLinearContact, HertzWaltonContact, LinearContact
from .planar import (
    Arc,
    FingerContact,
    GraspObject,
    PlanarGrasp,
    Segment,
    build_grasp,
    preload_wrench_function,
)

__all__ = [
    "KINDS",
    "OBJECTIVES",
    "SOLVERS",
    "PreloadResult",
    "ScaleLimit",
    "SynthesisResult",
    "best_contact_locations",
    "best_preload_profile",
    "grasp_setup",
    "max_preload",
    "scale_preload",
]

#: Preload scalings of :func:`max_preload`.
KINDS = ("force", "tangential")
#: Objectives of the profile/location searches: minimize the certificate ratio, or maximize the
#: certificate margin (``sqrt(alpha) - gamma_d`` or ``beta sqrt(alpha) - gamma``).
OBJECTIVES = ("ratio", "margin")
#: Objective value of a profile whose grasp does not build (or whose criterion does not apply).
PENALTY = 1e6
#: Solvers of :func:`best_preload_profile`.
SOLVERS = ("powell", "ipopt")
#: Equilibrium tolerance of the IPOPT route: ``|w_j(q; profile)| <= EQ_TOL * F`` (scaled wrench,
#: ``F`` the largest normal force bound), imposed as two inequalities per component.
EQ_TOL = 1e-9
#: Factor-diagonal floor passed to ``design_nonlinear`` by the IPOPT route: larger than its
#: default so the optimum is certified beyond the core's rounding band by itself (a back-off
#: segment toward the start leaves the equilibrium manifold, so it cannot rescue a boundary
#: point); it costs a relative ``O(delta^2) = 1e-6`` in the ratio.
IPOPT_DELTA = 1e-3
#: Bounds of the asymmetry scale ``t`` of the IPOPT route (``Kp -> Ks + t Ka``).
T_BOUNDS = (1e-2, 1e2)
#: Box of the equilibrium configuration in the IPOPT route: ``|x|/L, |y|/L, |theta| <= Q_BOX``.
Q_BOX = 0.2

_LAWS = {cls.kind: cls for cls in (LinearContact, HertzLinearContact, HertzWaltonContact)}

GraspSource = Any  # (GraspObject, contacts) | PlanarGrasp | Callable[[float], PlanarGrasp]


# ---------------------------------------------------------------------------------------------
# set-up
# ---------------------------------------------------------------------------------------------
def _law_from_dict(d: Any) -> Any:
    if not isinstance(d, dict) or d.get("law") not in _LAWS:
        raise ModelError(f"cannot rebuild the contact law from {d!r}; pass (object, contacts)")
    return _LAWS[d["law"]](**{k: v for k, v in d.items() if k != "law"})


def _face_from_dict(d: dict[str, Any]) -> Segment | Arc:
    if d["kind"] == "segment":
        return Segment(tuple(d["start"]), tuple(d["end"]), d.get("name", ""))
    return Arc(tuple(d["center"]), d["radius"], d["start_angle"], d["end_angle"],
               d.get("name", ""))


def grasp_setup(grasp: PlanarGrasp) -> tuple[GraspObject, tuple[FingerContact, ...], dict]:
    """``(object, contacts, build options)`` that rebuild a :class:`PlanarGrasp`.

    Read from ``grasp.description`` (written by ``build_grasp``); the build options hold the
    external ``load``. Contact laws are rebuilt from their ``to_dict`` (the laws of
    :mod:`asymdesign.grasp.contact`); other laws raise ``ModelError``.
    """
    desc = grasp.description
    if "object" not in desc or "contacts" not in desc:
        raise ModelError("grasp has no description to rebuild it from; pass (object, contacts)")
    o = desc["object"]
    obj = GraspObject(o["mass"], o["inertia"], tuple(_face_from_dict(f) for f in o["faces"]),
                      name=o.get("name", ""))
    contacts = tuple(
        FingerContact(c["face"], c["s"], c["tip_radius"], _law_from_dict(c["law"]),
                      approach=c["approach"], force=c["force"], ratio=c["ratio"], cn=c["cn"],
                      ct=c["ct"], name=c["name"])
        for c in desc["contacts"])
    return obj, contacts, {"load": tuple(desc.get("load", (0.0, 0.0, 0.0)))}


def _setup(source: GraspSource) -> tuple[GraspObject, tuple[FingerContact, ...], dict]:
    if isinstance(source, PlanarGrasp):
        return grasp_setup(source)
    if isinstance(source, tuple | list) and len(source) == 2:
        obj, contacts = source
        if not isinstance(obj, GraspObject):
            raise ModelError(f"object must be a GraspObject (got {type(obj).__name__})")
        contacts = tuple(contacts)
        if not contacts or not all(isinstance(c, FingerContact) for c in contacts):
            raise ModelError("contacts must be a non-empty sequence of FingerContact")
        return obj, contacts, {}
    raise ModelError("grasp source must be (GraspObject, contacts), a PlanarGrasp or, for "
                     f"max_preload, a callable t -> PlanarGrasp (got {type(source).__name__})")


def _normal_force(c: FingerContact) -> float:
    if c.force is not None:
        return float(c.force)
    return float(c.law.normal_force(float(c.approach)))


def _check_method(method: str) -> None:
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")


class _Builder:
    """Memoized ``key -> PlanarGrasp | error message`` (build failures are remembered)."""

    def __init__(self, make: Callable[[Any], PlanarGrasp]) -> None:
        self.make = make
        self.cache: dict[Any, PlanarGrasp | str] = {}

    def __call__(self, key: Any) -> PlanarGrasp | str:
        if key not in self.cache:
            try:
                g = self.make(key)
                _ = g.system  # Kd must be SPD
                self.cache[key] = g
            except (ModelError, np.linalg.LinAlgError, ValueError, RuntimeError) as exc:
                self.cache[key] = f"{type(exc).__name__}: {exc}"
        return self.cache[key]

    @property
    def evaluations(self) -> int:
        return len(self.cache)


# ---------------------------------------------------------------------------------------------
# max_preload
# ---------------------------------------------------------------------------------------------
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
        return [replace(c, force=t * _normal_force(c), approach=None) for c in contacts]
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
        _check_method(m)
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
        obj, contacts, base = _setup(source)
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
    build = _Builder(lambda t: make(float(t)))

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


# ---------------------------------------------------------------------------------------------
# shared optimizer
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SynthesisResult:
    """Outcome of :func:`best_preload_profile` / :func:`best_contact_locations`.

    Attributes
    ----------
    problem : str
        ``"preload_profile"`` or ``"contact_locations"``.
    method, objective : str
        Criterion and objective kind (``"ratio"`` minimized, ``"margin"`` maximized).
    status : str
        ``"optimal"``: the best profile is certified by the core and at least one local solve
        converged; ``"certified"``: certified but no local solve reported convergence;
        ``"not certified"``: the best profile found is valid but not certified; ``"failed"``: no
        valid profile (not even the start).
    names : tuple of str
        Variable names, e.g. ``"A.force"``, ``"B.ratio"``, ``"B.s"``.
    lower, upper, x_start, x : numpy.ndarray
        Bounds, start and best profile (physical units).
    objective_start, objective_value : float
        Certificate ratio (or margin) at the start and at ``x`` (``nan`` when the start does not
        build or its criterion does not apply).
    certificate, certificate_start : Certificate or None
        The core's certificate (:func:`asymdesign.certify`, ``method``) at ``x`` and at the start.
    spectral_abscissa : float
        Exact check at ``x``.
    contacts : tuple of FingerContact
        The best contacts (rebuild with ``build_grasp(obj, contacts)``).
    grasp : PlanarGrasp or None
        The best grasp, rebuilt with the Jacobian check.
    within_friction : bool
        Every equilibrium contact sticks (``utilization <= 1``) and every description ratio is in
        its cone.
    solver, solver_status : str
    runs : tuple of dict
        Per local solve: start, end, objective, success, message, nfev.
    evaluations : int
        Grasps built.
    message : str
    exact : ExactOptimum or None
        ``best_preload_profile(..., exact=True)``: the profile maximizing the exact decay rate
        ``-spectral_abscissa`` in the same box (derivative-free,
        :func:`~asymdesign.design.exact.exact_optimum_nonlinear`, started at ``x``).
    """

    problem: str
    method: str
    objective: str
    status: str
    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    x_start: np.ndarray
    x: np.ndarray | None
    objective_start: float
    objective_value: float
    certificate: Certificate | None
    certificate_start: Certificate | None
    spectral_abscissa: float
    contacts: tuple[FingerContact, ...]
    grasp: PlanarGrasp | None = field(repr=False, compare=False)
    within_friction: bool
    solver: str
    solver_status: str
    runs: tuple[dict[str, Any], ...] = field(repr=False)
    evaluations: int
    message: str = ""
    exact: ExactOptimum | None = None

    @property
    def certified(self) -> bool:
        return self.certificate is not None and self.certificate.certified

    @property
    def improvement(self) -> float:
        """Objective gain over the start (``>= 0``; ``start - best`` for ratios)."""
        if self.objective == "ratio":
            return self.objective_start - self.objective_value
        return self.objective_value - self.objective_start

    def to_dict(self) -> dict[str, Any]:
        def arr(a):
            return None if a is None else np.asarray(a).tolist()

        return {
            "problem": self.problem, "method": self.method, "objective": self.objective,
            "status": self.status, "names": list(self.names), "lower": arr(self.lower),
            "upper": arr(self.upper), "x_start": arr(self.x_start), "x": arr(self.x),
            "objective_start": self.objective_start, "objective_value": self.objective_value,
            "improvement": self.improvement,
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
            "certificate_start": (None if self.certificate_start is None
                                  else self.certificate_start.to_dict()),
            "spectral_abscissa": self.spectral_abscissa,
            "contacts": [c.to_dict() for c in self.contacts],
            "grasp": None if self.grasp is None else self.grasp.to_dict(),
            "within_friction": self.within_friction, "solver": self.solver,
            "solver_status": self.solver_status, "runs": list(self.runs),
            "evaluations": self.evaluations, "message": self.message,
            "exact": None if self.exact is None else self.exact.to_dict(),
        }


def _objective_of(cert: Certificate, objective: str) -> float:
    """Value to minimize: the ratio, or minus the margin (``PENALTY`` when not applicable)."""
    if not cert.applicable:
        return PENALTY
    v = cert.ratio if objective == "ratio" else -cert.margin
    return float(v) if math.isfinite(v) else PENALTY


def _optimize(problem: str, obj: GraspObject, contacts_of: Callable[[np.ndarray], list],
              names: Sequence[str], x0: np.ndarray, lower: np.ndarray, upper: np.ndarray,
              in_cones: Callable[[Sequence[FingerContact]], bool], opts: dict[str, Any],
              method: str, objective: str, n_starts: int, seed: int | None,
              maxfev: int) -> SynthesisResult:
    _check_method(method)
    if objective not in OBJECTIVES:
        raise ValueError(f"unknown objective {objective!r}; choose one of {', '.join(OBJECTIVES)}")
    if n_starts < 1:
        raise ValueError(f"n_starts must be at least 1 (got {n_starts})")
    free = upper > lower
    width = np.where(free, upper - lower, 1.0)

    def x_of(u: np.ndarray) -> np.ndarray:
        x = lower + np.clip(u, 0.0, 1.0) * width
        return np.where(free, x, lower)

    build_opts = {**opts, "check_jacobian": False}
    build = _Builder(lambda key: build_grasp(obj, contacts_of(np.array(key)), **build_opts))
    best: dict[str, Any] = {"f": math.inf, "key": None}

    def f(u: np.ndarray) -> float:
        key = tuple(float(v) for v in x_of(u))
        g = build(key)
        val = PENALTY * 10 if isinstance(g, str) else _objective_of(certify(g.system, method),
                                                                    objective)
        if val < best["f"]:
            best.update(f=val, key=key)
        return val

    u0 = np.where(free, (x0 - lower) / width, 0.0)
    f_start = f(u0)
    g_start = build(tuple(float(v) for v in x_of(u0)))
    cert_start = None if isinstance(g_start, str) else certify(g_start.system, method)
    rng = np.random.default_rng(seed)
    starts = [u0] + [rng.uniform(0.0, 1.0, size=u0.size) for _ in range(n_starts - 1)]
    runs = []
    k_free = int(np.sum(free))
    for k, us in enumerate(starts):
        if k_free == 0:
            break
        res = minimize(f, us, method="Powell", bounds=[(0.0, 1.0)] * u0.size,
                       options={"maxfev": maxfev, "xtol": 1e-6, "ftol": 1e-9})
        runs.append({"start": x_of(us).tolist(), "x": x_of(res.x).tolist(),
                     "objective": float(res.fun), "success": bool(res.success),
                     "message": str(res.message), "nfev": int(res.nfev),
                     "origin": "start" if k == 0 else "random"})
    converged = sum(r["success"] for r in runs)
    solver_status = (f"scipy Powell (bounded, derivative-free): {converged}/{len(runs)} local "
                     "solves converged" if runs else "nothing to optimize (all bounds fixed)")
    empty = dict(names=tuple(names), lower=lower, upper=upper, x_start=x0,
                 objective_start=f_start, solver="scipy.optimize.minimize(Powell)",
                 solver_status=solver_status, runs=tuple(runs),
                 certificate_start=cert_start, problem=problem, method=method,
                 objective=objective)

    def reported(v: float) -> float:
        return math.nan if v >= PENALTY else (v if objective == "ratio" else -v)

    empty["objective_start"] = reported(f_start)  # nan when the start is invalid
    if best["key"] is None or best["f"] >= PENALTY:
        why = (f"the start does not build: {g_start}" if isinstance(g_start, str)
               else "no profile where the criterion applies")
        return SynthesisResult(status="failed", x=None, objective_value=math.nan,
                               certificate=None, spectral_abscissa=math.nan, contacts=(),
                               grasp=None, within_friction=False,
                               evaluations=build.evaluations,
                               message=f"no valid profile found ({why})", **empty)
    x = np.array(best["key"])
    contacts = tuple(contacts_of(x))
    grasp = build_grasp(obj, contacts, **{**opts, "check_jacobian": True})
    cert = certify(grasp.system, method)
    sa = spectral_abscissa(grasp.system)
    within = bool(in_cones(contacts) and all(c.utilization <= 1.0 + 1e-9
                                             for c in grasp.contacts))
    if cert.certified:
        status = "optimal" if converged else "certified"
    else:
        status = "not certified"
    msg = (f"best of {len(runs)} local solve(s) and {build.evaluations} grasps; core "
           f"certificate ({method}) at the optimum: {cert.verdict}, {cert.reason}; "
           f"local optimum of a multistart, not a global certificate")
    return SynthesisResult(status=status, x=x, objective_value=reported(best["f"]),
                           certificate=cert, spectral_abscissa=sa, contacts=contacts,
                           grasp=grasp, within_friction=within, evaluations=build.evaluations,
                           message=msg, **empty)


def _per_contact_bounds(spec: Any, n: int, default: Callable[[int], tuple[float, float]],
                        what: str) -> list[tuple[float, float]]:
    if spec is None:
        return [default(i) for i in range(n)]
    arr = np.asarray(spec, dtype=np.float64)
    if arr.shape == (2,):
        arr = np.tile(arr, (n, 1))
    if arr.shape != (n, 2) or not np.all(np.isfinite(arr)) or np.any(arr[:, 0] > arr[:, 1]):
        raise ModelError(f"{what} must be a (lo, hi) pair or one finite pair per contact "
                         f"with lo <= hi (got {spec!r})")
    return [(float(a), float(b)) for a, b in arr]


def _label(c: FingerContact, k: int) -> str:
    return c.name or str(k)


# ---------------------------------------------------------------------------------------------
# best preload profile
# ---------------------------------------------------------------------------------------------
def best_preload_profile(
    source: GraspSource,
    *,
    method: str = "damping_weighted",
    objective: str = "ratio",
    force_bounds: Any = None,
    friction_margin: float = 0.0,
    vary_forces: bool = True,
    vary_ratios: bool = True,
    n_starts: int = 3,
    seed: int | None = 0,
    maxfev: int = 400,
    build_options: dict[str, Any] | None = None,
    solver: str = "powell",
    exact: bool = False,
    solver_options: dict[str, Any] | None = None,
) -> SynthesisResult:
    """Per-contact normal forces and tangential ratios maximizing the certified margin.

    Parameters
    ----------
    source : (GraspObject, contacts) or PlanarGrasp
        The grasp; its preload is the start profile.
    method : {"damping_weighted", "shapiro"}
        The criterion.
    objective : {"ratio", "margin"}
        Minimize the certificate ratio (dimensionless; certified iff ``< 1``) or maximize its
        margin (``sqrt(alpha) - gamma_d`` / ``beta sqrt(alpha) - gamma``, which rewards stiffer
        grasps).
    force_bounds : (lo, hi) or sequence of (lo, hi), optional
        Normal force bounds (N), for all contacts or per contact; default ``(0.5 fn0_i,
        2 fn0_i)``.
    friction_margin : float
        ``|ratio_i| <= (1 - friction_margin) mu_i`` (``0 <= friction_margin < 1``).
    vary_forces, vary_ratios : bool
        Which parts of the profile are free (the others stay at the start).
    n_starts, seed, maxfev :
        Multistart (the start profile plus ``n_starts - 1`` seeded random profiles) and the
        evaluation budget of each local solve.
    build_options : dict, optional
        Passed to :func:`build_grasp` (e.g. ``load``).
    solver : {"powell", "ipopt"}
        ``"powell"`` (default): derivative-free multistart on the rebuilt grasp's certificate
        ratio (module docstring); supports both objectives. ``"ipopt"``: one CasADi NLP per
        start, solved by :func:`asymdesign.design.design_nonlinear` (Cholesky-factor criterion
        constraints), with the equilibrium configuration as a variable and the equilibrium as a
        constraint (see :func:`_ipopt_profile`); ``objective="ratio"`` only. The default stays
        ``"powell"``: it is the established behaviour, handles ``"margin"`` and needs no smooth
        model, while the IPOPT route agrees with it on the wedge (tests) at a fraction of the
        grasp builds.
    exact : bool
        Also search the exact counterpart: the profile in the same box maximizing the exact
        decay rate ``-spectral_abscissa`` (derivative-free,
        :func:`~asymdesign.design.exact.exact_optimum_nonlinear`, started at the optimum;
        profiles that do not build count as unstable), in ``SynthesisResult.exact``.
    solver_options : dict, optional
        ``solver="ipopt"``: passed to ``design_nonlinear`` (``casadi.nlpsol`` options).

    Returns
    -------
    SynthesisResult
        Variables ``"<name>.force"`` then ``"<name>.ratio"`` per contact.
    """
    if solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; choose one of {', '.join(SOLVERS)}")
    if solver == "ipopt" and objective != "ratio":
        raise ValueError("solver='ipopt' supports objective='ratio' only (the margin is not a "
                         "level of the Cholesky formulation); use solver='powell'")
    obj, contacts, base = _setup(source)
    opts = {**base, **(build_options or {})}
    fm = float(friction_margin)
    if not 0.0 <= fm < 1.0:
        raise ValueError(f"friction_margin must lie in [0, 1) (got {friction_margin})")
    n = len(contacts)
    f0 = np.array([_normal_force(c) for c in contacts])
    fb = _per_contact_bounds(force_bounds, n, lambda i: (0.5 * f0[i], 2.0 * f0[i]),
                             "force_bounds")
    if any(lo <= 0 for lo, _ in fb):
        raise ModelError("force bounds must be positive (a contact needs a normal preload)")
    mus = np.array([float(c.law.mu) for c in contacts])
    r0 = np.array([float(c.ratio) for c in contacts])
    rmax = (1.0 - fm) * mus
    names, lower, upper, x0 = [], [], [], []
    for i, c in enumerate(contacts):
        lab = _label(c, i)
        lo, hi = fb[i] if vary_forces else (f0[i], f0[i])
        names.append(f"{lab}.force")
        lower.append(lo)
        upper.append(hi)
        x0.append(min(max(f0[i], lo), hi))
    for i, c in enumerate(contacts):
        lab = _label(c, i)
        lo, hi = (-rmax[i], rmax[i]) if vary_ratios else (r0[i], r0[i])
        names.append(f"{lab}.ratio")
        lower.append(lo)
        upper.append(hi)
        x0.append(min(max(r0[i], lo), hi))

    def contacts_of(x: np.ndarray) -> list[FingerContact]:
        return [replace(c, force=float(x[i]), approach=None, ratio=float(x[n + i]))
                for i, c in enumerate(contacts)]

    def in_cones(cs: Sequence[FingerContact]) -> bool:
        return all(abs(float(c.ratio)) <= float(c.law.mu) * (1 + 1e-12) for c in cs)

    args = (obj, contacts_of, names, np.array(x0), np.array(lower), np.array(upper), in_cones,
            opts, method)
    if solver == "ipopt":
        result = _ipopt_profile(contacts, *args, n_starts, seed, solver_options)
    else:
        result = _optimize("preload_profile", *args, objective, n_starts, seed, maxfev)
    if exact:
        result = _exact_profile(result, obj, contacts_of, opts)
    return result


def _ipopt_profile(contacts: Sequence[FingerContact], obj: GraspObject,
                   contacts_of: Callable[[np.ndarray], list], names: Sequence[str],
                   x0: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                   in_cones: Callable[[Sequence[FingerContact]], bool], opts: dict[str, Any],
                   method: str, n_starts: int, seed: int | None,
                   solver_options: dict[str, Any] | None) -> SynthesisResult:
    """The preload profile by IPOPT: one NLP in (profile, equilibrium, asymmetry scale).

    Variables ``p = (dn0_i / dn0_i^start, ratio_i, x/L, y/L, theta, t)``: the description-pose
    approaches (the normal force ``fn(dn0)`` is monotone, so the force bounds are approach
    bounds), the loading ratios (``|ratio_i| <= (1 - friction_margin) mu_i``), the equilibrium
    configuration ``q`` and a scale ``t`` of the skew part. The parametrization handed to
    :func:`asymdesign.design.design_nonlinear` is ``p -> (M, Kd(q; profile), Ks + t Ka)`` with
    ``Kp = -dw/dq (q; profile)`` by CasADi AD of
    :func:`~asymdesign.grasp.planar.preload_wrench_function` and ``Kd = sum G_i^T diag(cn, ct)
    G_i``. Both criteria are homogeneous of degree one in ``Ka`` (``gamma_d`` and ``gamma`` are
    norms of ``Ka``, ``alpha``, ``beta`` do not involve it), so the certificate of ``Ks + t Ka``
    holds iff ``t * ratio < 1``: maximizing ``t`` under design_nonlinear's Cholesky-factor
    constraints minimizes the certificate ratio, ``ratio* = 1 / t*``. Constraints ``g(p) <= 0``:
    the equilibrium ``|w_j(q; profile)| <= EQ_TOL * F`` (scaled wrench, two inequalities per
    component: design_nonlinear has no equalities), sticking at the equilibrium ``|ft_i| <=
    mu_i fn_i`` and ``dn_i >= 1e-3 dn0_i^start``. Each start (the start profile, then ``n_starts
    - 1`` random profiles drawn as by the Powell route) is a profile whose equilibrium is first
    solved by :func:`build_grasp`, so every NLP starts feasible. Each IPOPT optimum is
    re-verified by rebuilding the grasp at its (back-off) profile with :func:`build_grasp`
    (independent Newton equilibrium, friction, closure checks) and :func:`asymdesign.certify`
    of the real ``Kp`` (``t = 1``); the best re-verified ratio is reported, never worse than the
    start.
    """
    import casadi as ca

    from ..design.nonlinear import design_nonlinear

    _check_method(method)
    if n_starts < 1:
        raise ValueError(f"n_starts must be at least 1 (got {n_starts})")
    k = len(contacts)
    laws = [c.law for c in contacts]
    L = obj.size
    F = preload_wrench_function(obj, contacts, load=opts.get("load", (0.0, 0.0, 0.0)))
    build_opts = {**opts, "check_jacobian": False}
    build = _Builder(lambda key: build_grasp(obj, contacts_of(np.array(key)), **build_opts))
    dref = np.array([float(laws[i].approach_for_force(x0[i])) for i in range(k)])
    dlo = np.array([float(laws[i].approach_for_force(lower[i])) for i in range(k)]) / dref
    dhi = np.array([float(laws[i].approach_for_force(upper[i])) for i in range(k)]) / dref
    dlo = np.where(lower[:k] == upper[:k], dhi, dlo)
    dim = 2 * k + 4
    lb = np.concatenate([dlo, lower[k:], [-Q_BOX] * 3, [T_BOUNDS[0]]])
    ub = np.concatenate([dhi, upper[k:], [Q_BOX] * 3, [T_BOUNDS[1]]])

    p = ca.SX.sym("p", dim)
    dn0 = p[:k] * ca.DM(dref)
    q = ca.vertcat(p[2 * k] * L, p[2 * k + 1] * L, p[2 * k + 2])
    t = p[2 * k + 3]
    w, dn, _, fn, ft, G, dwdq = F(q, dn0, p[k:2 * k])
    Kp = -dwdq
    Ks, Ka = 0.5 * (Kp + Kp.T), 0.5 * (Kp - Kp.T)
    Kd = ca.SX.zeros(3, 3)
    for i, c in enumerate(contacts):
        Gi = ca.vertcat(G[i, :], G[k + i, :])
        Kd = Kd + Gi.T @ ca.diag(ca.DM([float(c.cn), float(c.ct)])) @ Gi
    Kd = 0.5 * (Kd + Kd.T)
    # Mass-normalized coordinates T^-1 q, T = diag(m, m, I)^(-1/2) (M -> I, K -> T K T), and a
    # time unit 1/omega (Kd -> Kd/omega, Kp -> Kp/omega^2). Both criteria are invariant under
    # these changes of units (congruence invariants, homogeneous of degree zero in time), so the
    # certificate is unchanged while the factor blocks become well scaled: omega =
    # sqrt(beta sqrt(alpha)) of the start makes b^2 a ~ 1 in Theorem 1's block [[M, Ka],
    # [Ka^T, b^2 a M]], which is otherwise below the factor-diagonal floor.
    T = ca.DM(np.diag(np.array([obj.mass, obj.mass, obj.inertia]) ** -0.5))
    omega = _time_unit(g_start := build(tuple(float(v) for v in x0)))
    par = ca.Function("preload_profile_system", [p],
                      [ca.DM.eye(3), T @ Kd @ T / omega, T @ (Ks + t * Ka) @ T / omega ** 2],
                      ["p"], ["M", "Kd", "Kp"])
    fscale = float(np.max(upper[:k]))
    ws = ca.vertcat(w[0], w[1], w[2] / L) / fscale
    mu = ca.DM([float(law.mu) for law in laws])
    g = ca.vertcat(ws - EQ_TOL, -ws - EQ_TOL, (ft - mu * fn) / fscale, (-ft - mu * fn) / fscale,
                   1e-3 - dn / ca.DM(dref))
    gfun = ca.Function("preload_profile_constraints", [p], [g])
    c_obj = np.zeros(dim)
    c_obj[-1] = 1.0

    def profile_of(pp: np.ndarray) -> np.ndarray:
        forces = [float(laws[i].normal_force(pp[i] * dref[i])) for i in range(k)]
        return np.clip(np.concatenate([forces, pp[k:2 * k]]), lower, upper)

    def ratio_of(g_: PlanarGrasp | str) -> tuple[float, Certificate | None]:
        if isinstance(g_, str):
            return math.nan, None
        cert = certify(g_.system, method)
        v = _objective_of(cert, "ratio")
        return (math.nan if v >= PENALTY else v), cert

    key0 = tuple(float(v) for v in x0)
    f_start, cert_start = ratio_of(g_start)
    rng = np.random.default_rng(seed)
    free = upper > lower
    width = np.where(free, upper - lower, 0.0)
    profiles = [x0] + [lower + rng.uniform(0.0, 1.0, size=x0.size) * width
                       for _ in range(n_starts - 1)]
    runs: list[dict[str, Any]] = []
    best = {"f": f_start if math.isfinite(f_start) else math.inf, "key": key0, "run": None}
    for j, prof in enumerate(profiles):
        origin = "start" if j == 0 else "random"
        key = tuple(float(v) for v in prof)
        g0 = build(key)
        run: dict[str, Any] = {"start": list(key), "origin": origin}
        runs.append(run)
        if isinstance(g0, str):
            run.update(success=False, message=f"start profile does not build: {g0}")
            continue
        r0, _ = ratio_of(g0)
        t0 = (float(np.clip(0.5 / r0, *T_BOUNDS)) if math.isfinite(r0) and r0 > 0
              else 1.0)
        qs = np.array([g0.q[0] / L, g0.q[1] / L, g0.q[2]])
        if np.any(np.abs(qs) > Q_BOX):
            run.update(success=False, message="start equilibrium outside the configuration box")
            continue
        d0 = np.array([float(laws[i].approach_for_force(prof[i])) for i in range(k)]) / dref
        p0 = np.clip(np.concatenate([d0, prof[k:], qs, [t0]]), lb, ub)
        res = design_nonlinear(par, c_obj, lb, ub, method=method, formulation="cholesky",
                               constraints=gfun, start=p0, n_starts=1, delta=IPOPT_DELTA,
                               solver_options=solver_options, problem="preload_profile")
        run.update(ipopt_status=res.solver_status, design_status=res.status,
                   iterations=res.iterations, t=res.objective, message=res.message)
        if not res.ok or res.certified_x is None:
            run.update(success=False)
            continue
        cx = np.asarray(res.certified_x)
        xk = profile_of(cx)
        kx = tuple(float(v) for v in xk)
        gx = build(kx)
        fx, cert = ratio_of(gx)
        q_nlp = np.array([cx[2 * k] * L, cx[2 * k + 1] * L, cx[2 * k + 2]])
        run.update(success=True, x=list(kx), t_certified=float(cx[-1]),
                   ratio_bound=1.0 / float(cx[-1]), objective=fx,
                   certified=bool(cert is not None and cert.certified),
                   q_nlp=q_nlp.tolist(),
                   q_rebuilt=None if isinstance(gx, str) else gx.q.tolist(),
                   rebuild_error=gx if isinstance(gx, str) else "")
        if math.isfinite(fx) and fx < best["f"]:
            best.update(f=fx, key=kx, run=j)
    statuses = ", ".join(sorted({str(r.get("ipopt_status")) for r in runs
                                 if "ipopt_status" in r})) or "none"
    n_ok = sum(bool(r.get("success")) for r in runs)
    solver_status = (f"IPOPT (casadi.nlpsol via asymdesign.design.design_nonlinear, Cholesky "
                     f"criterion, equilibrium as constraints): {n_ok}/{len(runs)} start(s) "
                     f"re-verified by the core; IPOPT return status(es): {statuses}")
    common = dict(names=tuple(names), lower=lower, upper=upper, x_start=x0,
                  objective_start=f_start, solver="ipopt (design_nonlinear)",
                  solver_status=solver_status, runs=tuple(runs), certificate_start=cert_start,
                  problem="preload_profile", method=method, objective="ratio")
    if not math.isfinite(best["f"]):
        why = (f"the start does not build: {g_start}" if isinstance(g_start, str)
               else "no profile where the criterion applies")
        return SynthesisResult(status="failed", x=None, objective_value=math.nan,
                               certificate=None, spectral_abscissa=math.nan, contacts=(),
                               grasp=None, within_friction=False, evaluations=build.evaluations,
                               message=f"no valid profile found ({why})", **common)
    x = np.array(best["key"])
    cts = tuple(contacts_of(x))
    grasp = build_grasp(obj, cts, **{**opts, "check_jacobian": True})
    cert = certify(grasp.system, method)
    sa = spectral_abscissa(grasp.system)
    within = bool(in_cones(cts) and all(c.utilization <= 1.0 + 1e-9 for c in grasp.contacts))
    if cert.certified:
        status = "optimal" if best["run"] is not None else "certified"
    else:
        status = "not certified"
    origin = ("the start profile (no IPOPT optimum re-verified better)" if best["run"] is None
              else f"IPOPT run {best['run']}")
    msg = (f"best from {origin}; core certificate ({method}) of the rebuilt grasp: "
           f"{cert.verdict}, {cert.reason}; IPOPT is local (multistart of {len(runs)}), not a "
           "global certificate")
    return SynthesisResult(status=status, x=x, objective_value=_objective_of(cert, "ratio"),
                           certificate=cert, spectral_abscissa=sa, contacts=cts, grasp=grasp,
                           within_friction=within, evaluations=build.evaluations, message=msg,
                           **common)


def _time_unit(g: PlanarGrasp | str) -> float:
    """``omega = sqrt(beta sqrt(alpha))`` of a built grasp (1 when unavailable)."""
    if isinstance(g, str):
        return 1.0
    from ..criteria import invariants

    inv = invariants(g.system)
    v = inv.beta * math.sqrt(inv.alpha) if inv.alpha > 0 and inv.beta > 0 else math.nan
    return math.sqrt(v) if math.isfinite(v) and v > 0 else 1.0


def _exact_profile(result: SynthesisResult, obj: GraspObject,
                   contacts_of: Callable[[np.ndarray], list],
                   opts: dict[str, Any]) -> SynthesisResult:
    """Attach the exact counterpart: maximize ``-spectral_abscissa`` over the same box."""
    if result.x is None:
        return result
    build = _Builder(lambda key: build_grasp(obj, contacts_of(np.array(key)),
                                             **{**opts, "check_jacobian": False}))

    def system(x: np.ndarray) -> System:
        g = build(tuple(float(v) for v in x))
        if isinstance(g, str):
            raise ModelError(g)
        return g.system

    def decay(x: np.ndarray) -> float:
        try:
            return -float(spectral_abscissa(system(x)))
        except ModelError:
            return -math.inf

    ex = exact_optimum_nonlinear(system, decay, result.lower, result.upper, start=result.x,
                                 n_starts=2, seed=0)
    msg = (result.message + f"; exact counterpart (max -spectral_abscissa, derivative-free): "
           f"{ex.status}, spectral abscissa {ex.spectral_abscissa:.6g} vs "
           f"{result.spectral_abscissa:.6g} at the certified optimum")
    return replace(result, exact=ex, message=msg,
                   evaluations=result.evaluations + build.evaluations)


# ---------------------------------------------------------------------------------------------
# best contact locations
# ---------------------------------------------------------------------------------------------
def best_contact_locations(
    source: GraspSource,
    *,
    faces: Sequence[int | str] | None = None,
    bounds: Any = None,
    movable: Sequence[int | str] | None = None,
    method: str = "damping_weighted",
    objective: str = "ratio",
    n_starts: int = 3,
    seed: int | None = 0,
    maxfev: int = 400,
    build_options: dict[str, Any] | None = None,
) -> SynthesisResult:
    """Arc-length positions of the contacts along their faces maximizing the certified margin.

    Parameters
    ----------
    source : (GraspObject, contacts) or PlanarGrasp
        The grasp; its positions are the start (preloads are kept).
    faces : sequence of face keys, optional
        A face (index or name) per contact, replacing the contacts' own faces (the start is then
        the middle of the new face unless the old ``s`` fits in it).
    bounds : (lo, hi) or sequence of (lo, hi), optional
        Arc-length bounds per contact, clipped to ``[0, face length]``; default the whole face.
    movable : sequence of int or str, optional
        Contacts (index or name) that may move; default all.
    method, objective, n_starts, seed, maxfev, build_options :
        As in :func:`best_preload_profile`.

    Returns
    -------
    SynthesisResult
        Variables ``"<name>.s"``; a position whose equilibrium contact point leaves its face, or
        that loses force closure or sticking, counts as invalid.
    """
    obj, contacts, base = _setup(source)
    opts = {**base, **(build_options or {})}
    n = len(contacts)
    if faces is not None:
        faces = list(faces)
        if len(faces) != n:
            raise ModelError(f"faces must give one face per contact ({n}), got {len(faces)}")
        contacts = tuple(replace(c, face=fk) for c, fk in zip(contacts, faces, strict=True))
    lengths = [obj.face(c.face)[1].length for c in contacts]
    bb = _per_contact_bounds(bounds, n, lambda i: (0.0, lengths[i]), "bounds")
    bb = [(max(0.0, lo), min(lengths[i], hi)) for i, (lo, hi) in enumerate(bb)]
    if any(lo > hi for lo, hi in bb):
        raise ModelError(f"position bounds do not meet the faces [0, length]: {bb}")
    labels = [_label(c, i) for i, c in enumerate(contacts)]
    if movable is None:
        move = set(range(n))
    else:
        move = set()
        for m in movable:
            if isinstance(m, str):
                if m not in labels:
                    raise ModelError(f"no contact named {m!r} (contacts: {labels})")
                move.add(labels.index(m))
            else:
                move.add(int(m))
    x0, lower, upper = [], [], []
    for i, c in enumerate(contacts):
        lo, hi = bb[i]
        s = float(c.s)
        s = s if lo <= s <= hi else 0.5 * (lo + hi)
        if i not in move:
            lo = hi = s
        x0.append(s)
        lower.append(lo)
        upper.append(hi)

    def contacts_of(x: np.ndarray) -> list[FingerContact]:
        return [replace(c, s=float(x[i])) for i, c in enumerate(contacts)]

    def in_cones(cs: Sequence[FingerContact]) -> bool:
        return all(abs(float(c.ratio)) <= float(c.law.mu) * (1 + 1e-12) for c in cs)

    return _optimize("contact_locations", obj, contacts_of, [f"{lab}.s" for lab in labels],
                     np.array(x0), np.array(lower), np.array(upper), in_cones, opts, method,
                     objective, n_starts, seed, maxfev)

