"""The two-finger wedge family (docs/theory.md, "Grasps and fixtures"): head angle ``phi``, base
angle 90 degrees.

Geometry (body frame before centring, metres)::

    V0 = (0, 0),  V1 = (length, 0),  V2 = (length, height - (length - x_c) tan phi),
    V3 = (0, height + x_c tan phi)

a uniform plate (thickness ``thickness``, density ``density``): the bottom flank ``V0 V1`` and the
base ``V3 V0`` meet at 90 degrees, the top flank ``V2 V3`` is inclined by the head angle ``phi``
and pivots about the point ``(x_c, height)`` so that the grasp line stays put. The reference point
is the centroid; ``m`` and ``I`` (about the centroid) follow from the plate unless given.

Two fingers (same tip radius and contact law) squeeze along the vertical line ``x = x_c``: finger
A pushes the bottom flank up, finger B the top flank down, both with force ``F``
(``squeeze``), collinear and opposite, so the description pose is an equilibrium (the builder
still solves for it). At the bottom flank the force is normal; at the inclined flank it leans
``phi`` from the normal ``n_B = (-sin phi, -cos phi)``, i.e.::

    fn_A = F, ft_A = 0;     fn_B = F cos phi,  ft_B = F sin phi  (ratio ft/fn = tan phi <= mu)

Friction limit ``phi_friction = atan(mu)``; beyond it finger B slips (and force closure is lost).
At ``phi = 0`` there is no tangential preload and ``Kp`` is symmetric; for ``phi > 0`` the
Hertz–Walton term ``d ft_B/d dn_B = ft_B / (2 dn_B)`` makes it asymmetric (a linear law keeps it
symmetric: its wrench is a gradient), ``||Ka||`` growing monotonically with ``phi`` (tested).

Defaults: rubber-padded fingertips (natural rubber, E = 2 MPa, nu = 0.49, tip radius 10 mm) on an
aluminium 6061 part, ``mu = 0.9`` (``asymdesign.grasp.contact.default_contact``); part 40 mm x
30 mm x 10 mm (about 32 g at phi = 0), squeeze 5 N, dampers ``cn = ct = 1.5 N s/m`` per contact
(damping ratio about 5 % of the translational modes, a rubber loss factor of about 0.1).

Findings (:func:`wedge_study`, computed with the defaults and the scans listed)
---------------------------------------------------------------------------------
* Defaults (``mu = 0.9``, friction limit ``atan(mu) = 41.99 deg``): Theorem 1 ("shapiro")
  certifies ``phi <= 28.12 deg``, the damping-weighted bound ``phi <= 31.98 deg``; the exact
  analysis is stable on the whole range up to the friction limit (spectral abscissa about
  ``-46 s^-1`` at ``phi = 0``, ``-40 s^-1`` at 41.98 deg).
* No regime was found in which exact stability is lost inside the friction limit. Scanned:
  dampers ``x 1, 0.1, 0.01`` of the default, ``mu = 0.9, 1.4``, inertia ``3e-6 .. 1.5e-5 kg m^2``,
  part height 30 and 40 mm, Hertz–Walton with ``G*/E* = 0.169`` (rubber) up to ``0.8`` (beyond any
  material with ``nu >= 0``, whose ratio is at most 1/4), linear laws ``kt/kn = 0.5 .. 1.5``. The
  spectral abscissa stays negative and scales with the damping (``-0.32 .. -0.35 s^-1`` at 1 %
  damping); ``M^{-1} Kp`` keeps real positive eigenvalues and ``Ks`` stays positive definite.
  (Re-checked with the virtual-work tangential wrench: default, dampers x 0.01, ``mu = 1.4``,
  linear ``kt/kn = 0.5`` — certified up to the friction limit, ``Kp`` symmetric —, and
  ``G*/E* = 0.8``: all stable up to the friction limit.)
* Why: the contact stiffness is lower triangular (``d fn/d dt = 0``), so a single preloaded
  contact adds a circulatory term ``(d ft/d dn) t n^T`` whose products of mirrored entries
  ``Kp_ij Kp_ji`` remain positive for every pair of coordinates (measured at 10, 30, 41 deg):
  no pair of modes is coupled in the flutter sense (that needs ``Kp_ij Kp_ji < 0`` and close
  frequencies), and divergence is excluded because flat faces on round tips have a stabilizing
  geometric stiffness (``+fn (h + rho)`` per contact for rotation). The only limit of the family is
  therefore the friction limit (slip of finger B), and the certificates' gap to it is their
  conservatism (67 % and 76 % of the exact range).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..criteria import certificates
from ..errors import ModelError
from ..exact import spectral_abscissa, stability_boundary
from ..system import System
from .geometry import FingerContact, GraspObject, Segment
from .planar import PlanarGrasp, build_grasp

__all__ = [
    "DEFAULTS",
    "WedgeStudy",
    "wedge_grasp",
    "wedge_params",
    "wedge_phi_limit",
    "wedge_study",
]

#: Default wedge parameters (SI units); ``law=None`` means ``default_contact(tip_radius, mu)``.
DEFAULTS: dict[str, Any] = {
    "length": 0.040,
    "height": 0.030,
    "x_c": 0.020,
    "thickness": 0.010,
    "density": 2700.0,
    "mass": None,
    "inertia": None,
    "tip_radius": 0.010,
    "mu": 0.9,
    "squeeze": 5.0,
    "cn": 1.5,
    "ct": 1.5,
    "law": None,
}

def wedge_params(**params: Any) -> dict[str, Any]:
    """The defaults updated by ``params`` (unknown names raise ``ModelError``)."""
    unknown = set(params) - set(DEFAULTS)
    if unknown:
        raise ModelError(f"unknown wedge parameter(s) {sorted(unknown)}; known: {sorted(DEFAULTS)}")
    out = dict(DEFAULTS)
    out.update(params)
    return out


def _law(p: dict[str, Any]):
    if p["law"] is not None:
        return p["law"]
    from .contact import default_contact

    return default_contact(tip_radius=p["tip_radius"], mu=p["mu"])


def _polygon_props(V: np.ndarray) -> tuple[float, np.ndarray, float]:
    """Area, centroid and polar second moment about the centroid of a CCW polygon.

    ``A = 1/2 sum c_i``, ``C = sum (v_i + v_{i+1}) c_i / (6A)``,
    ``J_O = sum (|v_i|^2 + v_i . v_{i+1} + |v_{i+1}|^2) c_i / 12``, ``c_i = v_i x v_{i+1}``.
    """
    v0, v1 = V, np.roll(V, -1, axis=0)
    c = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    A = 0.5 * float(np.sum(c))
    C = np.sum((v0 + v1) * c[:, None], axis=0) / (6 * A)
    JO = float(np.sum((np.sum(v0 * v0, 1) + np.sum(v0 * v1, 1) + np.sum(v1 * v1, 1)) * c)) / 12
    return A, C, JO - A * float(C @ C)


def wedge_grasp(phi: float, *, check_jacobian: bool = True, **params: Any) -> PlanarGrasp:
    """The two-finger wedge grasp at head angle ``phi`` (radians), at its equilibrium.

    Parameters
    ----------
    phi : float
        Head angle in **radians** (``math.radians(25)`` for 25 degrees), ``0 <= phi < pi/2``
        and small enough for the part (else ``ModelError``); beyond ``atan(mu)`` the builder's
        friction check fails (finger B slips).
    check_jacobian : bool
        Passed to :func:`~asymdesign.grasp.planar.build_grasp`.
    **params
        Overrides of :data:`DEFAULTS`.

    Returns
    -------
    PlanarGrasp
        ``.system`` is the linearized ``System``; ``description["wedge"]`` holds the parameters.
    """
    p = wedge_params(**params)
    phi = float(phi)
    if not math.isfinite(phi) or phi < 0 or phi >= math.pi / 2:
        raise ModelError(f"wedge head angle phi = {phi!r} must lie in [0, pi/2)")
    law = _law(p)
    L, h, xc = float(p["length"]), float(p["height"]), float(p["x_c"])
    if not 0 < xc < L or h <= 0:
        raise ModelError(f"wedge: need 0 < x_c < length and height > 0 (got x_c={xc}, "
                         f"length={L}, height={h})")
    tan = math.tan(phi)
    y_tip = h - (L - xc) * tan
    if y_tip <= 0:
        raise ModelError(f"wedge: head angle phi = {phi:.6g} too large for the part "
                         f"(tip height {y_tip:.3g} <= 0)")
    V = np.array([[0.0, 0.0], [L, 0.0], [L, y_tip], [0.0, h + xc * tan]])
    area, C, Jc = _polygon_props(V)
    mass = p["mass"] if p["mass"] is not None else p["density"] * p["thickness"] * area
    inertia = p["inertia"] if p["inertia"] is not None else p["density"] * p["thickness"] * Jc
    Vc = V - C
    names = ("bottom", "head", "top", "base")
    faces = tuple(Segment(tuple(Vc[i]), tuple(Vc[(i + 1) % 4]), names[i]) for i in range(4))
    obj = GraspObject(mass, inertia, faces, name=f"wedge phi={phi:.6g}")
    F = float(p["squeeze"])
    contacts = [
        FingerContact("bottom", xc, p["tip_radius"], law, force=F, ratio=0.0,
                      cn=p["cn"], ct=p["ct"], name="A"),
        FingerContact("top", (L - xc) / math.cos(phi), p["tip_radius"], law,
                      force=F * math.cos(phi), ratio=tan, cn=p["cn"], ct=p["ct"], name="B"),
    ]
    g = build_grasp(obj, contacts, check_jacobian=check_jacobian, name=f"wedge phi={phi:.6g}")
    g.description["wedge"] = _describe(p, law, phi, mass, inertia)
    return g


def _describe(p: dict[str, Any], law: Any, phi: float, mass: float, inertia: float):
    out = {k: v for k, v in p.items() if k != "law"}
    out["law"] = law.to_dict() if hasattr(law, "to_dict") else repr(law)
    out.update({"phi": phi, "mass_used": mass, "inertia_used": inertia})
    return out


# ---------------------------------------------------------------------------------------------
# the study
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WedgeStudy:
    """Certificates and the exact stability over the head angle ``phi``.

    Every angle is in **radians** (the unit of the Python API); the ``*_deg`` properties give the
    limits in degrees, and :meth:`to_dict` names the unit in each key (``phi_shapiro_rad``,
    ``phi_shapiro_deg``, ...).

    Attributes
    ----------
    params : dict
        Parameters used (defaults updated; the contact law as a dict).
    phi : numpy.ndarray
        Sample angles (radians).
    alpha, beta, gamma, gamma_d, ka_norm, abscissa : numpy.ndarray
        Invariants (docs/theory.md, "Certificates"), ``||Ka||_2`` and the spectral abscissa at each
        ``phi``.
    certified : dict of str to numpy.ndarray of bool
        Per criterion (``"shapiro"``, ``"damping_weighted"``).
    phi_shapiro, phi_damping_weighted : float or None
        Largest ``phi`` (radians) certified on ``[0, phi]`` (grid scan on ``[0, phi_max]`` then
        bisection; ``None`` if ``phi = 0`` is not certified). When the criterion certifies every
        grid point (``reached_max[name]``) this is ``phi_max``: the limit is clipped there and
        lies beyond it.
    phi_exact : float or None
        First loss of exact stability in ``[0, phi_max]`` (radians; bracketed sign change of the
        spectral abscissa, Brent); ``None`` when stable on the whole range.
    exact_bracket : tuple of float or None
        Grid bracket of ``phi_exact`` (radians).
    phi_friction : float
        Friction limit ``atan(mu)`` (radians).
    phi_max : float
        Upper end of the examined range (radians): the requested ``phi_max`` of
        :func:`wedge_study`, else ``phi_limit``. Nothing beyond it is examined.
    stable_to_friction_limit : bool
        True when exact stability holds on every grid point of ``[0, phi_max]`` and the range
        reaches the wedge's own limit (``phi_max = phi_limit``).
    phi_limit : float
        The wedge's own limit (radians, :func:`wedge_phi_limit`): just below the friction limit
        or the geometric limit of the part.
    reached_max : dict of str to bool
        Per criterion: True when it certifies every grid point up to ``phi_max`` (its limit is
        then reported as ``phi_max``, clipped: beyond ``phi_max``).
    stable_to_phi_max : bool
        True when exact stability holds on every grid point of ``[0, phi_max]``.
    """

    params: dict[str, Any]
    phi: np.ndarray = field(repr=False)
    alpha: np.ndarray = field(repr=False)
    beta: np.ndarray = field(repr=False)
    gamma: np.ndarray = field(repr=False)
    gamma_d: np.ndarray = field(repr=False)
    ka_norm: np.ndarray = field(repr=False)
    abscissa: np.ndarray = field(repr=False)
    certified: dict[str, np.ndarray] = field(repr=False)
    phi_shapiro: float | None
    phi_damping_weighted: float | None
    phi_exact: float | None
    exact_bracket: tuple[float, float] | None
    phi_friction: float
    phi_max: float
    stable_to_friction_limit: bool
    phi_limit: float
    reached_max: dict[str, bool]
    stable_to_phi_max: bool

    @property
    def phi_shapiro_deg(self) -> float | None:
        """:attr:`phi_shapiro` in degrees (``None`` when ``phi = 0`` is not certified)."""
        return _deg(self.phi_shapiro)

    @property
    def phi_damping_weighted_deg(self) -> float | None:
        """:attr:`phi_damping_weighted` in degrees."""
        return _deg(self.phi_damping_weighted)

    @property
    def phi_exact_deg(self) -> float | None:
        """:attr:`phi_exact` in degrees (``None`` when stable on ``[0, phi_max]``)."""
        return _deg(self.phi_exact)

    @property
    def phi_friction_deg(self) -> float:
        """:attr:`phi_friction` (``atan(mu)``) in degrees."""
        return math.degrees(self.phi_friction)

    @property
    def phi_max_deg(self) -> float:
        """:attr:`phi_max` (end of the examined range) in degrees."""
        return math.degrees(self.phi_max)

    @property
    def phi_limit_deg(self) -> float:
        """:attr:`phi_limit` (the wedge's own limit) in degrees."""
        return math.degrees(self.phi_limit)

    def to_dict(self) -> dict[str, Any]:
        """The study with the unit in every angle's key: ``phi_rad`` (the samples),
        ``phi_shapiro_rad``/``_deg``, ``phi_damping_weighted_rad``/``_deg``,
        ``phi_exact_rad``/``_deg``, ``exact_bracket_rad``, ``phi_friction_rad``/``_deg``,
        ``phi_max_rad``/``_deg`` (end of the examined range), ``phi_limit_rad``/``_deg``,
        with the invariants, ``certified``, ``reached_max``, ``stable_to_phi_max`` and
        ``stable_to_friction_limit``."""
        arr = {k: getattr(self, k).tolist()
               for k in ("alpha", "beta", "gamma", "gamma_d", "ka_norm", "abscissa")}
        out: dict[str, Any] = {"params": self.params, "phi_rad": self.phi.tolist(), **arr,
                               "certified": {k: v.tolist() for k, v in self.certified.items()}}
        for key in ("phi_shapiro", "phi_damping_weighted", "phi_exact", "phi_friction",
                    "phi_max", "phi_limit"):
            out[f"{key}_rad"] = getattr(self, key)
            out[f"{key}_deg"] = getattr(self, f"{key}_deg")
        out["exact_bracket_rad"] = (None if self.exact_bracket is None
                                    else list(self.exact_bracket))
        out["reached_max"] = dict(self.reached_max)
        out["stable_to_phi_max"] = self.stable_to_phi_max
        out["stable_to_friction_limit"] = self.stable_to_friction_limit
        return out


def _deg(x: float | None) -> float | None:
    return None if x is None else math.degrees(x)


def wedge_phi_limit(p: dict[str, Any], mu: float | None = None) -> float:
    """The largest head angle the wedge family samples, just below its two limits.

    Parameters
    ----------
    p : dict
        Wedge parameters (:func:`wedge_params`): ``height``, ``length``, ``x_c`` and ``mu``.
    mu : float, optional
        Friction coefficient; default ``p["mu"]`` (the contact law's ``mu`` when one is given).

    Returns
    -------
    float
        ``min(atan(mu), atan(height / (length - x_c))) * (1 - 1e-6)`` in radians: the friction
        limit or the geometric limit of the part (the top flank must not fold over the grasp
        line), whichever comes first.
    """
    geo = math.atan(p["height"] / (p["length"] - p["x_c"]))
    return min(math.atan(float(p["mu"] if mu is None else mu)), geo) * (1.0 - 1e-6)


def wedge_study(phis: Sequence[float] | None = None, *, phi_max: float | None = None,
                n_grid: int = 41, xtol: float = 1e-8, **params: Any) -> WedgeStudy:
    """Largest head angle by Theorem 1, by the damping-weighted bound, and exactly.

    All angles are in radians (:class:`WedgeStudy` has ``*_deg`` properties for degrees).

    Parameters
    ----------
    phis : sequence of float, optional
        Sample angles (radians) for the reported curves; default ``n_grid`` points on
        ``[0, phi_max]``.
    phi_max : float, optional
        End of the examined range (radians), ``0 < phi_max <= wedge_phi_limit(...)``; default the
        wedge's own limit (:func:`wedge_phi_limit`). The limits are searched on ``[0, phi_max]``
        only: a criterion certifying the whole range reports ``phi_max`` with
        ``reached_max[name] = True`` (its limit lies beyond).
    n_grid : int
        Grid of the boundary search (:func:`asymdesign.exact.stability_boundary`).
    xtol : float
        Tolerance of the limits (radians).
    **params
        Overrides of :data:`DEFAULTS`.

    Returns
    -------
    WedgeStudy

    Raises
    ------
    ModelError
        Unknown parameters; ``phi_max`` not positive or beyond the wedge's limit.
    """
    p = wedge_params(**params)
    law = _law(p)
    p["law"] = law
    limit = wedge_phi_limit(p, law.mu)
    hi = limit
    if phi_max is not None:
        phi_max = float(phi_max)
        if not math.isfinite(phi_max) or phi_max <= 0:
            raise ModelError(f"phi_max = {phi_max!r} rad must be positive")
        if phi_max > limit:
            raise ModelError(f"phi_max = {phi_max:.6g} rad ({math.degrees(phi_max):.4f} deg) is "
                             f"beyond the wedge's limit {limit:.6g} rad "
                             f"({math.degrees(limit):.4f} deg: friction limit atan(mu) or "
                             "geometry)")
        hi = phi_max

    def family(t: float) -> System:
        return wedge_grasp(t, check_jacobian=False, **p).system

    boundary = stability_boundary(family, 0.0, hi, n_grid=n_grid, xtol=xtol)
    grid = np.linspace(0.0, hi, n_grid) if phis is None else np.asarray(phis, dtype=float)
    cols: dict[str, list] = {k: [] for k in ("alpha", "beta", "gamma", "gamma_d", "ka", "abs")}
    cert: dict[str, list] = {"shapiro": [], "damping_weighted": []}
    for t in grid:
        sysm = family(float(t))
        certs = certificates(sysm)
        c0 = certs["shapiro"]
        for k, v in (("alpha", c0.alpha), ("beta", c0.beta), ("gamma", c0.gamma),
                     ("gamma_d", c0.gamma_d)):
            cols[k].append(v)
        cols["ka"].append(float(np.linalg.norm(sysm.Ka, 2)))
        cols["abs"].append(spectral_abscissa(sysm))
        for m in cert:
            cert[m].append(certs[m].certified)
    ex = boundary.exact
    lost = ex.found and ex.direction == "loses stability"
    stable = bool(ex.stable_at_lo and not ex.found)
    return WedgeStudy(
        params={k: v for k, v in p.items() if k != "law"}
        | {"law": law.to_dict() if hasattr(law, "to_dict") else repr(law)},
        phi=grid,
        alpha=np.array(cols["alpha"]),
        beta=np.array(cols["beta"]),
        gamma=np.array(cols["gamma"]),
        gamma_d=np.array(cols["gamma_d"]),
        ka_norm=np.array(cols["ka"]),
        abscissa=np.array(cols["abs"]),
        certified={m: np.array(v, dtype=bool) for m, v in cert.items()},
        phi_shapiro=boundary.criteria["shapiro"].t,
        phi_damping_weighted=boundary.criteria["damping_weighted"].t,
        phi_exact=ex.t if lost else None,
        exact_bracket=ex.bracket if lost else None,
        phi_friction=math.atan(float(law.mu)),
        phi_max=hi,
        stable_to_friction_limit=stable and hi == limit,
        phi_limit=limit,
        reached_max={m: bool(boundary.criteria[m].reached_hi) for m in cert},
        stable_to_phi_max=stable,
    )
