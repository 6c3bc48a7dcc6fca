"""Preload and contact-location synthesis for planar grasps
(docs/theory.md, "Design by optimization" and docs/theory.md, "Grasps and fixtures").

Three problems on a grasp given as an object and its finger contacts (or as a built
:class:`~asymdesign.grasp.planar.PlanarGrasp`, whose description is turned back into them by
:func:`grasp_setup`; both in :mod:`asymdesign.grasp.source`). :func:`max_preload` lives in
:mod:`asymdesign.grasp.preload` and is re-exported here with its names:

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

from ..criteria import Certificate, certify
from ..design.exact import exact_optimum_nonlinear
from ..design.result import ExactOptimum
from ..errors import ModelError
from ..exact import spectral_abscissa
from ..scan import ScaleLimit
from ..system import System
from .geometry import FingerContact, GraspObject
from .planar import PlanarGrasp, build_grasp, preload_wrench_function
from .preload import KINDS, PreloadResult, max_preload, scale_preload
from .source import GraspBuilder, GraspSource, check_method, grasp_setup, grasp_source, normal_force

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


def _no_profile(g_start: PlanarGrasp | str, evaluations: int,
                fields: dict[str, Any]) -> SynthesisResult:
    """The failed result of a search that found no valid profile."""
    why = (f"the start does not build: {g_start}" if isinstance(g_start, str)
           else "no profile where the criterion applies")
    return SynthesisResult(status="failed", x=None, objective_value=math.nan,
                           certificate=None, spectral_abscissa=math.nan, contacts=(),
                           grasp=None, within_friction=False, evaluations=evaluations,
                           message=f"no valid profile found ({why})", **fields)


def _recertified(obj: GraspObject, contacts: tuple[FingerContact, ...], opts: dict[str, Any],
                 method: str, in_cones: Callable[[Sequence[FingerContact]], bool]
                 ) -> tuple[PlanarGrasp, Certificate, float, bool]:
    """The optimum rebuilt with the Jacobian check and re-certified by the core:
    ``(grasp, certificate, spectral abscissa, within the friction cones)``."""
    grasp = build_grasp(obj, contacts, **{**opts, "check_jacobian": True})
    cert = certify(grasp.system, method)
    sa = spectral_abscissa(grasp.system)
    within = bool(in_cones(contacts) and all(c.utilization <= 1.0 + 1e-9
                                             for c in grasp.contacts))
    return grasp, cert, sa, within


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
    check_method(method)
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
    build = GraspBuilder(lambda key: build_grasp(obj, contacts_of(np.array(key)), **build_opts))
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
        return _no_profile(g_start, build.evaluations, empty)
    x = np.array(best["key"])
    contacts = tuple(contacts_of(x))
    grasp, cert, sa, within = _recertified(obj, contacts, opts, method, in_cones)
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
    obj, contacts, base = grasp_source(source)
    opts = {**base, **(build_options or {})}
    fm = float(friction_margin)
    if not 0.0 <= fm < 1.0:
        raise ValueError(f"friction_margin must lie in [0, 1) (got {friction_margin})")
    n = len(contacts)
    f0 = np.array([normal_force(c) for c in contacts])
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

    check_method(method)
    if n_starts < 1:
        raise ValueError(f"n_starts must be at least 1 (got {n_starts})")
    k = len(contacts)
    laws = [c.law for c in contacts]
    L = obj.size
    F = preload_wrench_function(obj, contacts, load=opts.get("load", (0.0, 0.0, 0.0)))
    build_opts = {**opts, "check_jacobian": False}
    build = GraspBuilder(lambda key: build_grasp(obj, contacts_of(np.array(key)), **build_opts))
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
        return _no_profile(g_start, build.evaluations, common)
    x = np.array(best["key"])
    cts = tuple(contacts_of(x))
    grasp, cert, sa, within = _recertified(obj, cts, opts, method, in_cones)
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
    build = GraspBuilder(lambda key: build_grasp(obj, contacts_of(np.array(key)),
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
    obj, contacts, base = grasp_source(source)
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

