"""Planar grasps and fixtures: equilibrium, ``M``, ``Kd`` and ``Kp``
(docs/theory.md, "Grasps and fixtures").

A rigid object B (mass ``m``, inertia ``I`` about its reference point, which is its centre of
mass, so that ``M = diag(m, m, I)``) is held by fingers with circular tips fixed in space. The
configuration is ``q = (x, y, theta)``: position of the reference point and rotation angle;
``q = 0`` is the *description pose* in which faces, contacts and preloads are given.
The faces, the object, the finger contacts and their resolution on the faces live in
:mod:`asymdesign.grasp.geometry`; this module builds the wrench map, the equilibrium and its
linearization on them (and re-exports the geometry types).

Kinematics
----------
With ``R(theta)`` the rotation matrix, ``J = [[0, -1], [1, 0]]`` (rotation by +90 degrees) and
``a x b = a1 b2 - a2 b1 = (J a) . b``:

* Faces are described in the body frame and traversed counter-clockwise, so the interior is on
  the left: a flat :class:`Segment` from ``p0`` to ``p1`` (unit direction ``u``) has inward normal
  ``n^b = J u``; a convex circular :class:`Arc` (centre ``C^b``, radius ``Rf``) has inward normal
  pointing to its centre. A contact sits at arc length ``s`` from the face's start, body point
  ``r_i`` with inward normal ``n_i^b``.
* Current frame: ``P_i(q) = x + R(theta) r_i`` (material contact point). Flat face:
  ``n_i(q) = R(theta) n_i^b``. Arc face: ``n_i(q) = (C(q) - c_i)/|C(q) - c_i|`` (line of centres,
  ``C(q) = x + R(theta) C^b``), which equals ``R(theta) n_i^b`` in the description pose.
  Tangent ``t_i(q) = J n_i(q)``.
* Finger ``i`` is a fixed circle, centre ``c_i``, radius ``rho_i``. It is placed so that the
  description pose has the prescribed preload: ``c_i = r_i - (rho_i - dn0_i) n_i^b``.
* Normal approach (penetration of the tip circle into the face along the current normal)::

      flat:  dn_i(q) = rho_i - (P_i(q) - c_i) . n_i(q)
      arc:   dn_i(q) = rho_i + Rf - |C(q) - c_i|

* Tangential stick displacement (finger relative to the material point, quasi-rigid bodies:
  deformation only near the contact)::

      dt_i(q) = dt0_i - (P_i(q) - P_i(0)) . t_i(q)

  with the preload's stick offset ``dt0_i = tangential_for_ratio(dn0_i, ratio_i)``.
* Forces by virtual work on the contact deformations: with ``(fn_i, ft_i) =
  law.forces(dn_i, dt_i)`` the generalized force conjugate to ``q`` is::

      w(q) = - sum_i ( fn_i grad dn_i(q) + ft_i grad dt_i(q) ) + w_ext

  The normal part is the wrench of the force ``fn_i n_i`` at the geometric contact point
  ``X_i(q)`` (the point of the undeformed face nearest to the tip centre:
  ``c_i + (rho_i - dn_i) n_i`` for a flat face, ``C(q) - Rf n_i`` for an arc), since
  ``-grad dn_i = (n_i, (X_i - x) x n_i)``. The tangential part is consistent with the energy
  stored in the stuck tangential compliance (docs/theory.md, "Grasps and fixtures": a linear
  isotropic law must give a symmetric ``Kp``); applying ``ft_i t_i`` at ``X_i`` instead would miss
  the moment ``ft_i (D_i . n_i)``, ``D_i = P_i(q) - P_i(0)``, and create energy around closed paths.

The equilibrium ``q*`` solves ``w(q*) = 0`` (damped Newton on the CasADi Jacobian, never
assumed); then ``Kp = -dw/dq (q*)`` by CasADi automatic differentiation, ``M = diag(m, m, I)`` and

    Kd = sum_i G_i^T diag(cn_i, ct_i) G_i,      G_i = d(dn_i, dt_i)/dq (q*)   (2 x 3)

(per-contact viscous dampers on the approach rates; symmetric positive semidefinite by
construction, positive definite iff the stacked ``G_i`` have rank 3, which a force-closure grasp
has).

Symmetry (proved below and verified numerically in the tests)
-------------------------------------------------------------
* **Normal forces are conservative.** For both face types ``-d dn_i/dq = (n_i, (X_i - x) x n_i)``
  is exactly the wrench of a unit normal force at ``X_i``, so ``fn(dn)`` contributes the Hessian of
  ``sum_i int fn(dn_i)``: a *symmetric* ``Kp``, including every geometric (preload, curvature,
  rolling) term. Hence forces along the normals (``ft = 0`` at every contact, e.g. frictionless
  tips) always give a symmetric ``Kp``, whatever the normal law and preload.
* **Laws with constant ``kt``** (``LinearContact``, ``HertzLinearContact``): ``w = -grad V``
  with ``V(q) = sum_i (int fn(dn_i) + kt_i dt_i^2 / 2)``, so ``Kp = hess V`` is symmetric for any
  preload, tangential loading ratio, geometry and ``kn/kt`` (the closed-loop work vanishes;
  tested).
* **Hertz–Walton** adds the contact-level asymmetry ``d ft/d dn = ft/(2 dn) != 0 = d fn/d dt``:
  ``w`` is no longer a gradient and ``Kp`` is asymmetric (``asymmetry`` 0.037 for the default
  wedge at ``phi = 0.3`` rad). With no tangential force at the equilibrium it vanishes (wedge at
  ``phi = 0``: ``Ka = 0`` exactly).

Checks (fields of :class:`PlanarGrasp`, computed at build time)
---------------------------------------------------------------
``jacobian_error`` (AD vs Richardson-extrapolated central differences, relative, in the scaled
units ``(x/L, y/L, theta)``, ``(fx, fy, tau/L)``), ``residual`` (net wrench at ``q*``),
``force_closure`` (positive spanning of the friction-cone edge wrenches by a linear program),
per-contact friction-cone utilization ``|ft|/(mu fn)``. Contacts off their face, a non-positive
approach, a state outside the friction cone and (by default) a grasp that is not force closure
raise :class:`~asymdesign.errors.ModelError` naming the contact or grasp.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import linprog

from ..errors import ModelError
from ..system import System
from .geometry import (
    Arc,
    FingerContact,
    GraspObject,
    J,
    ResolvedContact,
    Segment,
    finite_number,
    resolve_contacts,
)
from .geometry import Face as Face

__all__ = [
    "Arc",
    "ContactState",
    "FingerContact",
    "ForceClosure",
    "GraspObject",
    "PlanarGrasp",
    "Segment",
    "build_grasp",
    "force_closure",
    "preload_wrench_function",
]


# ---------------------------------------------------------------------------------------------
# the wrench map (CasADi)
# ---------------------------------------------------------------------------------------------
def _wrench_function(resolved: Sequence[ResolvedContact], load: np.ndarray):
    """CasADi function ``q -> (w, dn, dt, fn, ft, X, n, G, dw/dq)`` (see module docstring)."""
    import casadi as ca

    q = ca.SX.sym("q", 3)
    outs = _wrench_terms(resolved, load, q, [ca.DM(res.c) for res in resolved],
                         [res.dt0 for res in resolved])
    return ca.Function(
        "grasp_wrench",
        [q],
        outs,
        ["q"],
        ["w", "dn", "dt", "fn", "ft", "X", "n", "G", "dwdq"],
    )


def _wrench_terms(resolved: Sequence[ResolvedContact], load: np.ndarray, q: Any,
                  centers: Sequence[Any], dt0s: Sequence[Any]) -> list[Any]:
    """``[w, dn, dt, fn, ft, X, n, G, dw/dq]`` as CasADi expressions of ``q`` (and of the finger
    centres ``centers`` and stick offsets ``dt0s`` when those are symbolic)."""
    import casadi as ca

    pos = q[0:2]
    cth, sth = ca.cos(q[2]), ca.sin(q[2])
    Rm = ca.vertcat(ca.horzcat(cth, -sth), ca.horzcat(sth, cth))
    Jm = ca.DM(J)

    def cross(a, b):
        return a[0] * b[1] - a[1] * b[0]

    w = ca.DM(load)
    dns, dts, fns, fts, Xs, ns = [], [], [], [], [], []
    for res, c, dt0 in zip(resolved, centers, dt0s, strict=True):
        P = pos + Rm @ ca.DM(res.r)
        if isinstance(res.face, Arc):
            C = pos + Rm @ ca.DM(res.face.center)
            d = C - c
            dist = ca.sqrt(ca.dot(d, d))
            n = d / dist
            dn = res.rho + res.face.radius - dist
            X = C - res.face.radius * n
        else:
            n = Rm @ ca.DM(res.n)
            dn = res.rho - ca.dot(P - c, n)
            X = c + (res.rho - dn) * n
        t = Jm @ n
        dt = dt0 - ca.dot(P - ca.DM(res.r), t)
        fn, ft = res.law.forces(dn, dt)
        # virtual work of the contact deformations: w = -(fn grad dn + ft grad dt). The normal
        # part is the wrench of fn n at X (-grad dn = (n, (X - x) x n)); the tangential part is
        # consistent with the stored tangential energy, so constant-kt laws are conservative.
        w = w + fn * ca.vertcat(n, cross(X - pos, n)) - ft * ca.jacobian(dt, q).T
        dns.append(dn)
        dts.append(dt)
        fns.append(fn)
        fts.append(ft)
        Xs.append(X)
        ns.append(n)
    dn_v, dt_v = ca.vertcat(*dns), ca.vertcat(*dts)
    G = ca.jacobian(ca.vertcat(dn_v, dt_v), q)
    return [w, dn_v, dt_v, ca.vertcat(*fns), ca.vertcat(*fts), ca.horzcat(*Xs), ca.horzcat(*ns),
            G, ca.jacobian(w, q)]


def preload_wrench_function(obj: GraspObject, contacts: Sequence[FingerContact], *,
                            load: Sequence[float] = (0.0, 0.0, 0.0)):
    """The wrench map as a CasADi function of the configuration *and* the preload profile.

    ``(q, dn0, ratio) -> (w, dn, dt, fn, ft, G, dwdq)`` with ``dn0`` (length ``k``) the
    description-pose normal approaches and ``ratio`` (length ``k``) the tangential/normal
    loading ratios: the fingers are placed as in :func:`build_grasp` (``c_i = r_i - (rho_i -
    dn0_i) n_i``, ``dt0_i = ratio_i fn(dn0_i) / kt(dn0_i)``, i.e. ``law.tangential_for_ratio``),
    so at the contacts' own preload it equals the map :func:`build_grasp` solves. The preload
    fields of ``contacts`` are only used to validate them; faces, positions, tips, laws and
    dampers are kept. No equilibrium is solved and no state is checked (the expressions are the
    stick laws' formulas, meaningful where ``dn > 0`` and ``|ft| <= mu fn``).
    """
    import casadi as ca

    contacts, resolved, w_ext = resolve_contacts(obj, contacts, load)
    k = len(resolved)
    q = ca.SX.sym("q", 3)
    dn0 = ca.SX.sym("dn0", k)
    ratio = ca.SX.sym("ratio", k)
    centers = [ca.DM(res.r) - (res.rho - dn0[i]) * ca.DM(res.n) for i, res in enumerate(resolved)]
    dt0s = [ratio[i] * res.law.normal_force(dn0[i]) / res.law.tangential_stiffness(dn0[i])
            for i, res in enumerate(resolved)]
    w, dn, dt, fn, ft, _, _, G, dwdq = _wrench_terms(resolved, w_ext, q, centers, dt0s)
    return ca.Function("grasp_wrench_preload", [q, dn0, ratio], [w, dn, dt, fn, ft, G, dwdq],
                       ["q", "dn0", "ratio"], ["w", "dn", "dt", "fn", "ft", "G", "dwdq"])


# ---------------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ContactState:
    """One contact at the equilibrium.

    Attributes
    ----------
    name : str
    dn, dt : float
        Normal approach and tangential stick displacement (m).
    fn, ft : float
        Normal and tangential force on the object (N), along ``n`` and ``t = J n``.
    mu : float
    utilization : float
        Friction-cone utilization ``|ft| / (mu fn)`` (``<= 1`` sticks).
    point : tuple of float
        Geometric contact point ``X`` (world frame).
    normal : tuple of float
        Inward normal ``n`` (world frame).
    s : float
        Arc length of ``X`` along the face (body frame).
    """

    name: str
    dn: float
    dt: float
    fn: float
    ft: float
    mu: float
    utilization: float
    point: tuple[float, float]
    normal: tuple[float, float]
    s: float

    def to_dict(self) -> dict[str, Any]:
        out = dict(self.__dict__)
        out["point"], out["normal"] = list(self.point), list(self.normal)
        return out


@dataclass(frozen=True)
class ForceClosure:
    """Force closure by positive spanning of the friction-cone edge wrenches.

    The edge wrenches ``W = [(d, (X - x) x d / L)]``, ``d = n +- mu t`` (``d = n`` if ``mu = 0``),
    span ``R^3`` positively iff ``rank W = 3`` and some ``lambda > 0`` has ``W lambda = 0``. The LP
    ``max s  s.t.  W lambda = 0, sum lambda = 1, lambda_j >= s`` gives ``margin = s*``; the grasp is
    force closure iff ``rank = 3`` and ``margin > tol``.
    """

    closed: bool
    rank: int
    margin: float
    n_wrenches: int

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def force_closure(points: np.ndarray, normals: np.ndarray, mus: Sequence[float], *,
                  origin: Sequence[float] = (0.0, 0.0), length: float = 1.0,
                  tol: float = 1e-9) -> ForceClosure:
    """Planar force-closure test for point contacts with Coulomb friction cones.

    Parameters
    ----------
    points, normals : array_like, shape (k, 2)
        Contact points and inward unit normals (world frame).
    mus : sequence of float
        Friction coefficients.
    origin : pair of float
        Moment reference point.
    length : float
        Length scaling the moments (``tau / L``), for a unit-consistent margin.
    tol : float
        Smallest margin counted as force closure.
    """
    pts, nrm = np.atleast_2d(points), np.atleast_2d(normals)
    o = np.asarray(origin, dtype=np.float64)
    cols = []
    for X, n, mu in zip(pts, nrm, mus, strict=True):
        t = J @ n
        dirs = [n] if mu == 0 else [n + mu * t, n - mu * t]
        for d in dirs:
            r = X - o
            cols.append([d[0], d[1], (r[0] * d[1] - r[1] * d[0]) / length])
    W = np.array(cols).T
    rank = int(np.linalg.matrix_rank(W, tol=1e-10 * max(1.0, np.abs(W).max())))
    m = W.shape[1]
    # variables (lambda_1..lambda_m, s); maximize s
    cost = np.zeros(m + 1)
    cost[-1] = -1.0
    A_eq = np.zeros((4, m + 1))
    A_eq[:3, :m] = W
    A_eq[3, :m] = 1.0
    b_eq = np.array([0.0, 0.0, 0.0, 1.0])
    A_ub = np.hstack([-np.eye(m), np.ones((m, 1))])  # s - lambda_j <= 0
    res = linprog(cost, A_ub=A_ub, b_ub=np.zeros(m), A_eq=A_eq, b_eq=b_eq,
                  bounds=[(0, None)] * m + [(None, 1.0)], method="highs")
    margin = float(-res.fun) if res.status == 0 else -math.inf
    return ForceClosure(bool(rank == 3 and margin > tol), rank, margin, m)


@dataclass(frozen=True)
class PlanarGrasp:
    """A planar grasp at its equilibrium, with its linearization and built-in checks.

    Attributes
    ----------
    q : numpy.ndarray, shape (3,)
        Equilibrium ``q* = (x, y, theta)`` (solved, relative to the description pose).
    M, Kd, Kp : numpy.ndarray, shape (3, 3)
        ``diag(m, m, I)``, ``sum G_i^T diag(cn_i, ct_i) G_i`` and ``-dw/dq (q*)`` (CasADi AD).
    contacts : tuple of ContactState
    residual : float
        Net wrench at ``q*`` in scaled units, ``||(fx, fy, tau/L)||_inf`` (N).
    newton_iterations : int
    jacobian_error : float
        ``max|Kp_AD - Kp_FD| / max|Kp_AD|`` in scaled units (``nan`` when not checked).
    force_closure : ForceClosure
    length : float
        The characteristic length ``L`` used for scaling.
    name : str
    """

    q: np.ndarray
    M: np.ndarray
    Kd: np.ndarray
    Kp: np.ndarray
    contacts: tuple[ContactState, ...]
    residual: float
    newton_iterations: int
    jacobian_error: float
    force_closure: ForceClosure
    length: float
    name: str = ""
    description: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)
    function: Any = field(default=None, repr=False, compare=False)

    @property
    def system(self) -> System:
        """The linearized ``System(M, Kd, Kp)``; a singular ``Kd`` (stacked ``G_i`` of rank below
        3) is only positive semidefinite: valid, with every criterion not applicable."""
        return System(self.M, self.Kd, self.Kp, name=self.name or "planar grasp")

    def wrench(self, q: Sequence[float]) -> np.ndarray:
        """The net wrench ``w(q) = (fx, fy, tau)`` (including the external load)."""
        return np.asarray(self.function(np.asarray(q, dtype=np.float64))[0]).reshape(-1)

    @property
    def Ks(self) -> np.ndarray:
        return 0.5 * (self.Kp + self.Kp.T)

    @property
    def Ka(self) -> np.ndarray:
        return 0.5 * (self.Kp - self.Kp.T)

    @property
    def asymmetry(self) -> float:
        """``||Ka||_F / ||Kp||_F`` in the scaled units ``(x/L, y/L, theta)`` (independent of the
        length unit; it depends on the choice of ``L = GraspObject.size``)."""
        D = np.diag([self.length, self.length, 1.0])
        K = D @ self.Kp @ D
        return float(np.linalg.norm(K - K.T) / 2 / np.linalg.norm(K))

    @property
    def max_utilization(self) -> float:
        return max(c.utilization for c in self.contacts)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "q": self.q.tolist(),
            "M": self.M.tolist(),
            "Kd": self.Kd.tolist(),
            "Kp": self.Kp.tolist(),
            "contacts": [c.to_dict() for c in self.contacts],
            "residual": self.residual,
            "newton_iterations": self.newton_iterations,
            "jacobian_error": self.jacobian_error,
            "force_closure": self.force_closure.to_dict(),
            "asymmetry": self.asymmetry,
            "length": self.length,
            "description": self.description,
        }


# ---------------------------------------------------------------------------------------------
# builder
# ---------------------------------------------------------------------------------------------
def _scaled(v: np.ndarray, L: float) -> np.ndarray:
    return np.array([v[0], v[1], v[2] / L])


def _newton(fun, q0: np.ndarray, L: float, fscale: float, tol: float,
            max_iter: int) -> tuple[np.ndarray, float, int]:
    """Damped Newton on ``w(q) = 0`` with backtracking on the scaled residual."""
    q = q0.copy()

    def resid(qq):
        out = fun(qq)
        w = np.asarray(out[0]).reshape(-1)
        dn = np.asarray(out[1]).reshape(-1)
        if not np.all(np.isfinite(w)) or np.any(dn <= 0):
            return math.inf, w, out
        return float(np.max(np.abs(_scaled(w, L)))), w, out

    r, w, out = resid(q)
    if not math.isfinite(r):
        raise ModelError("grasp: the description pose has a lost contact or a non-finite wrench")
    it = 0
    while r > tol * fscale and it < max_iter:
        Jw = np.asarray(out[8])
        try:
            step = -np.linalg.solve(Jw, w)
        except np.linalg.LinAlgError:
            raise ModelError("grasp: singular wrench Jacobian, no isolated equilibrium") from None
        lam = 1.0
        while lam > 1e-8:
            r_new, w_new, out_new = resid(q + lam * step)
            if r_new < r:
                break
            lam *= 0.5
        else:
            break
        q, r, w, out = q + lam * step, r_new, w_new, out_new
        it += 1
    if r > tol * fscale * 1e3:
        raise ModelError(f"grasp: no equilibrium found (net wrench {r:.3g} N after {it} "
                         "Newton steps)")
    return q, r, it


def _fd_jacobian(fun, q: np.ndarray, L: float, h: float) -> np.ndarray:
    """Richardson-extrapolated central differences of the scaled wrench in scaled coordinates."""
    def ws(qs):
        qq = np.array([qs[0] * L, qs[1] * L, qs[2]])
        return _scaled(np.asarray(fun(qq)[0]).reshape(-1), L)

    qs0 = np.array([q[0] / L, q[1] / L, q[2]])
    Jfd = np.zeros((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = 1.0

        def d(hh, e=e):
            return (ws(qs0 + hh * e) - ws(qs0 - hh * e)) / (2 * hh)

        Jfd[:, j] = (4 * d(h / 2) - d(h)) / 3
    return Jfd


def build_grasp(
    obj: GraspObject,
    contacts: Sequence[FingerContact],
    *,
    load: Sequence[float] = (0.0, 0.0, 0.0),
    q0: Sequence[float] = (0.0, 0.0, 0.0),
    require_force_closure: bool = True,
    check_jacobian: bool = True,
    tol: float = 1e-12,
    max_iter: int = 50,
    name: str = "",
) -> PlanarGrasp:
    """Build a planar grasp: equilibrium, ``M``, ``Kd``, ``Kp`` and the checks.

    Parameters
    ----------
    obj : GraspObject
    contacts : sequence of FingerContact
        Contacts and preloads in the description pose ``q = 0`` (fingers are placed from them).
    load : triple of float
        External wrench ``w_ext = (fx, fy, tau)`` on the object (e.g. gravity ``(0, -m g, 0)``).
    q0 : triple of float
        Starting guess of the Newton solve.
    require_force_closure : bool
        Raise ``ModelError`` when the equilibrium grasp is not force closure.
    check_jacobian : bool
        Compare the AD Jacobian with finite differences (``jacobian_error``); ``nan`` if False.
    tol : float
        Newton tolerance on the scaled net wrench, relative to the largest contact force.
    max_iter : int
        Newton iteration limit.
    name : str

    Returns
    -------
    PlanarGrasp

    Raises
    ------
    ModelError
        Naming the contact: off its face (in the description or at equilibrium), non-positive
        approach, outside the friction cone; or the grasp: no equilibrium, not force closure.
    """
    if not isinstance(obj, GraspObject):
        raise ModelError(f"object must be a GraspObject (got {type(obj).__name__})")
    contacts, resolved, w_ext = resolve_contacts(obj, contacts, load)
    L = obj.size
    fun = _wrench_function(resolved, w_ext)
    fn0 = np.asarray(fun(np.zeros(3))[3]).reshape(-1)
    fscale = max(float(np.max(np.abs(fn0))), float(np.max(np.abs(_scaled(w_ext, L)))), 1e-300)
    q_start = np.array([finite_number(f"q0[{k}]", v) for k, v in enumerate(q0)])
    q, resid, iters = _newton(fun, q_start, L, fscale, tol, max_iter)
    out = fun(q)
    dn, dt, fn, ft = (np.asarray(out[k]).reshape(-1) for k in range(1, 5))
    X, nrm = np.asarray(out[5]), np.asarray(out[6])
    G = np.asarray(out[7])
    Kp = -np.asarray(out[8])
    k = len(resolved)

    cth, sth = math.cos(q[2]), math.sin(q[2])
    Rm = np.array([[cth, -sth], [sth, cth]])
    states = []
    for i, res in enumerate(resolved):
        mu = float(res.law.mu)
        if dn[i] <= 0:
            raise ModelError(f"{res.label}: contact lost at the equilibrium "
                             f"(negative approach dn = {dn[i]:.3g})")
        cap = mu * fn[i]
        util = abs(ft[i]) / cap if cap > 0 else (0.0 if ft[i] == 0 else math.inf)
        if util > 1 + 1e-9:
            raise ModelError(f"{res.label} is outside the friction cone at the equilibrium: "
                             f"|ft|/(mu fn) = {util:.6g} > 1")
        if hasattr(res.law, "check"):
            try:
                res.law.check(float(dn[i]), float(dt[i]))
            except ModelError as exc:
                raise ModelError(f"{res.label}: {exc}") from None
        s_eq = res.face.locate(Rm.T @ (X[:, i] - q[:2]))
        tol_s = 1e-9 * max(res.face.length, 1.0)
        if not -tol_s <= s_eq <= res.face.length + tol_s:
            raise ModelError(f"{res.label} is off its face at the equilibrium: s = {s_eq:.6g} "
                             f"outside [0, {res.face.length:g}]")
        states.append(ContactState(res.label.removeprefix("contact ").strip("'"),
                                   float(dn[i]), float(dt[i]), float(fn[i]), float(ft[i]), mu,
                                   float(util), (float(X[0, i]), float(X[1, i])),
                                   (float(nrm[0, i]), float(nrm[1, i])), float(s_eq)))

    fc = force_closure(X.T, nrm.T, [float(r.law.mu) for r in resolved], origin=q[:2], length=L)
    if require_force_closure and not fc.closed:
        raise ModelError(f"grasp {name or ''} is not force closure (rank {fc.rank}, "
                         f"LP margin {fc.margin:.3g})".replace("grasp  ", "grasp "))

    Kd = np.zeros((3, 3))
    for i, res in enumerate(resolved):
        Gi = G[[i, k + i], :]
        Kd += Gi.T @ np.diag([res.cn, res.ct]) @ Gi
    Kd = 0.5 * (Kd + Kd.T)
    M = np.diag([obj.mass, obj.mass, obj.inertia])

    if check_jacobian:
        h = 1e-3 * float(np.min(dn)) / L
        Jfd = _fd_jacobian(fun, q, L, h)
        D = np.diag([L, L, 1.0])
        Dinv = np.diag([1.0, 1.0, 1.0 / L])
        Jad = Dinv @ (-Kp) @ D
        jac_err = float(np.max(np.abs(Jad - Jfd)) / np.max(np.abs(Jad)))
    else:
        jac_err = math.nan
    description = {"object": obj.to_dict(), "contacts": [c.to_dict() for c in contacts],
                   "load": w_ext.tolist()}
    return PlanarGrasp(q=q, M=M, Kd=Kd, Kp=Kp, contacts=tuple(states), residual=resid,
                       newton_iterations=iters, jacobian_error=jac_err, force_closure=fc,
                       length=L, name=name, description=description, function=fun)
