"""Contact laws ``(dn, dt) -> (fn, ft)`` for planar grasps and fixtures
(docs/theory.md, "Grasps and fixtures").

At one contact, ``dn`` is the normal approach (mutual interpenetration of the undeformed bodies,
``> 0`` in contact) and ``dt`` the tangential stick displacement; ``fn`` is the compressive normal
force (``> 0`` in contact) and ``ft`` the tangential force, of the same sign as ``dt``. Every law
here has the separable form::

    fn = fn(dn),      ft = kt(dn) * dt

so its Jacobian ("contact stiffness") is::

    K = [[dfn/ddn, dfn/ddt],  =  [[fn'(dn),      0     ],
         [dft/ddn, dft/ddt]]      [kt'(dn) * dt, kt(dn)]]

which is symmetric exactly when ``kt'(dn) * dt = 0``. Laws:

``LinearContact`` — ``fn = kn dn``, ``ft = kt dt``: symmetric stiffness (a sanity law).

``HertzLinearContact`` — Hertz normal law (Hertz 1882), constant tangential stiffness ``kt``:
symmetric stiffness.

``HertzWaltonContact`` (the default) — the lumped Hertz–Walton law::

    fn = (4/3) E* sqrt(R) dn^{3/2}                       (Hertz 1882)
    ft = (16/3) G* sqrt(R) dn^{1/2} dt                   (Walton 1978)

    1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2
    1/G* = (2 - nu1)/G1 + (2 - nu2)/G2,    G = E / (2 (1 + nu))
    1/R  = 1/R1 + 1/R2                                    (flat surface: R2 = inf)

``ft`` is Mindlin's (1949) no-slip tangential stiffness ``8 G* a`` (contact radius
``a = sqrt(R dn)``) integrated along a proportional loading path ``dt = c dn`` (Walton 1978), so
``d ft/d dn != 0 = d fn/d dt``: the stiffness is asymmetric, and the asymmetry grows with the
tangential preload ``dt``.

Each law is valid only while the contact is closed and sticks, ``dn > 0`` and
``|ft| <= mu fn`` (Coulomb); :meth:`ContactLaw.check` refuses other states with a
:class:`~asymdesign.errors.ModelError`. ``forces`` accepts floats, NumPy arrays and CasADi
``SX``/``MX``/``DM`` expressions (for automatic differentiation of grasp wrench maps).

References
----------
H. Hertz, "Über die Berührung fester elastischer Körper", J. reine angew. Math. 92 (1882) 156–171.
R. D. Mindlin, "Compliance of elastic bodies in contact", J. Appl. Mech. 16 (1949) 259–268.
K. Walton, "The oblique compression of two elastic spheres", J. Mech. Phys. Solids 26 (1978)
139–150.
K. L. Johnson, *Contact Mechanics*, Cambridge University Press (1985), sections 4.2 and 7.2.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from ..errors import ModelError
from .geometry import finite_number

__all__ = [
    "ABS",
    "ALUMINIUM_6061",
    "MATERIALS",
    "NATURAL_RUBBER",
    "PLA",
    "SILICONE",
    "STEEL",
    "STICK_RTOL",
    "ContactLaw",
    "ContactValidity",
    "HertzLinearContact",
    "HertzWaltonContact",
    "LinearContact",
    "Material",
    "default_contact",
    "effective_modulus",
    "effective_radius",
    "effective_shear_modulus",
]

#: Relative slack of the stick test ``|ft| <= mu fn (1 + STICK_RTOL)``, so that a state built
#: exactly at the friction limit (``tangential_for_ratio(dn, mu)``) is not refused for rounding.
STICK_RTOL = 1e-10


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def _is_casadi(x: Any) -> bool:
    return type(x).__module__.split(".")[0] == "casadi"


def _sqrt(x: Any) -> Any:
    """``sqrt`` for CasADi expressions (``casadi.sqrt``) and numbers/arrays (``numpy.sqrt``)."""
    if _is_casadi(x):
        import casadi as ca

        return ca.sqrt(x)
    with np.errstate(invalid="ignore"):
        return np.sqrt(x)


def _positive(name: str, value: Any, *, allow_inf: bool = False) -> float:
    """A finite (or, if allowed, ``+inf``) positive float, else ``ModelError`` naming it."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be a real number (got {value!r})") from None
    if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
        raise ModelError(f"{name} must be finite (got {v})")
    if v <= 0:
        hint = " (use inf for a flat surface)" if allow_inf else ""
        raise ModelError(f"{name} must be positive (got {v:g}){hint}")
    return v


def _friction(mu: Any) -> float:
    try:
        v = float(mu)
    except (TypeError, ValueError):
        raise ModelError(f"friction coefficient mu must be a real number (got {mu!r})") from None
    if not math.isfinite(v) or v < 0:
        raise ModelError(f"friction coefficient mu must be finite and non-negative (got {v})")
    return v


def _numeric(name: str, value: Any) -> float | np.ndarray:
    """A finite float (scalar input) or float array, else ``ModelError``."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be real numbers (got {value!r})") from None
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"{name} contains NaN or infinite entries")
    return float(arr) if arr.ndim == 0 else arr


# ---------------------------------------------------------------------------------------------
# materials
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Material:
    """An isotropic linear-elastic material.

    Attributes
    ----------
    E : float
        Young's modulus (Pa), ``> 0``.
    nu : float
        Poisson's ratio, ``-1 < nu < 0.5`` (the range for which the bulk and shear moduli are
        positive and finite; ``nu -> 0.5`` is incompressible).
    name : str
        Free-form label.
    """

    E: float
    nu: float
    name: str = ""

    def __post_init__(self) -> None:
        label = f" of {self.name}" if self.name else ""
        object.__setattr__(self, "E", _positive(f"Young's modulus E{label}", self.E))
        nu = finite_number(f"Poisson's ratio nu{label}", self.nu)
        if not -1.0 < nu < 0.5:
            raise ModelError(f"Poisson's ratio nu{label} must satisfy -1 < nu < 0.5 (got {nu:g})")
        object.__setattr__(self, "nu", nu)
        object.__setattr__(self, "name", str(self.name))

    @property
    def G(self) -> float:
        """Shear modulus ``G = E / (2 (1 + nu))``."""
        return self.E / (2.0 * (1.0 + self.nu))

    def to_dict(self) -> dict[str, Any]:
        """``{"E", "nu", "name", "G"}`` as plain Python values."""
        return {**asdict(self), "G": self.G}


#: Aluminium 6061-T6: E = 68.9 GPa, nu = 0.33 (ASM Aerospace Specification Metals / MatWeb
#: datasheet values).
ALUMINIUM_6061 = Material(68.9e9, 0.33, "aluminium 6061-T6")
#: Carbon steel (e.g. AISI 1020): E = 200 GPa, nu = 0.29 (typical handbook values; 190–210 GPa).
STEEL = Material(200e9, 0.29, "steel")
#: PLA (bulk/injection moulded): E = 3.5 GPa, nu = 0.36 (typical; 3-D printed parts are softer and
#: anisotropic, depending on infill and raster direction).
PLA = Material(3.5e9, 0.36, "PLA")
#: ABS: E = 2.2 GPa, nu = 0.35 (typical datasheet range 1.9–2.6 GPa).
ABS = Material(2.2e9, 0.35, "ABS")
#: Natural rubber / soft fingertip pad: small-strain E = 2 MPa (typical range 1–5 MPa, depending on
#: compound and hardness), nu = 0.49. Rubber is nearly incompressible (nu -> 0.5); 0.49 is the
#: conventional finite value, and the Hertz moduli barely depend on it near 0.5.
NATURAL_RUBBER = Material(2.0e6, 0.49, "natural rubber")
#: Silicone elastomer pad (e.g. Shore 20–40 A casting silicone): E = 1 MPa (typical range
#: 0.3–3 MPa), nu = 0.49 (nearly incompressible).
SILICONE = Material(1.0e6, 0.49, "silicone")

#: Named presets (typical values; use measured data for real designs).
MATERIALS: MappingProxyType[str, Material] = MappingProxyType(
    {
        "aluminium_6061": ALUMINIUM_6061,
        "steel": STEEL,
        "pla": PLA,
        "abs": ABS,
        "natural_rubber": NATURAL_RUBBER,
        "silicone": SILICONE,
    }
)


def effective_modulus(body1: Material, body2: Material) -> float:
    """Hertz contact modulus ``E*``.

    ``1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2`` (Hertz 1882; Johnson 1985, section 4.2). For two
    identical materials ``E* = E / (2 (1 - nu^2))``.
    """
    return 1.0 / ((1.0 - body1.nu**2) / body1.E + (1.0 - body2.nu**2) / body2.E)


def effective_shear_modulus(body1: Material, body2: Material) -> float:
    """Tangential contact modulus ``G*`` of Mindlin's no-slip stiffness ``8 G* a``.

    ``1/G* = (2 - nu1)/G1 + (2 - nu2)/G2`` with ``G = E / (2 (1 + nu))`` (Mindlin 1949; Johnson
    1985, section 7.2). For two identical materials ``G* = G / (2 (2 - nu))``.
    """
    return 1.0 / ((2.0 - body1.nu) / body1.G + (2.0 - body2.nu) / body2.G)


def effective_radius(radius1: float, radius2: float = math.inf) -> float:
    """Relative radius of curvature ``R``: ``1/R = 1/R1 + 1/R2``.

    Both radii are positive (convex bodies); ``inf`` stands for a flat surface. Two flats have no
    Hertz contact and are refused.
    """
    r1 = _positive("tip radius R1", radius1, allow_inf=True)
    r2 = _positive("surface radius R2", radius2, allow_inf=True)
    if math.isinf(r1) and math.isinf(r2):
        raise ModelError("effective radius R is infinite: both surfaces are flat (R1 = R2 = inf); "
                         "Hertz contact needs at least one curved body")
    return 1.0 / (1.0 / r1 + 1.0 / r2)


# ---------------------------------------------------------------------------------------------
# validity result
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ContactValidity:
    """Where a state ``(dn, dt)`` lies relative to a law's validity domain.

    Attributes
    ----------
    dn, dt : float
        The state.
    fn, ft : float
        The law's forces there (``0, 0`` when not in contact).
    mu : float
    in_contact : bool
        ``dn > 0``.
    sticking : bool
        In contact and ``|ft| <= mu fn`` (within ``STICK_RTOL``); ``False`` out of contact.
    utilization : float
        ``|ft| / (mu fn)``: ``<= 1`` sticks, ``> 1`` slips (``nan`` out of contact; with
        ``mu = 0``, ``0`` if ``ft = 0`` else ``inf``).
    """

    dn: float
    dt: float
    fn: float
    ft: float
    mu: float
    in_contact: bool
    sticking: bool
    utilization: float

    @property
    def valid(self) -> bool:
        """In contact and sticking: the law applies."""
        return self.in_contact and self.sticking

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python fields plus ``valid``."""
        return {**asdict(self), "valid": self.valid}


# ---------------------------------------------------------------------------------------------
# the law interface
# ---------------------------------------------------------------------------------------------
class ContactLaw(ABC):
    """A contact law ``fn = fn(dn)``, ``ft = kt(dn) dt``, valid for ``dn > 0``, ``|ft| <= mu fn``.

    Subclasses supply the normal law and the tangential (secant) stiffness ``kt(dn)`` with their
    ``dn``-derivatives; this class builds forces, the analytic Jacobian, the validity checks and
    the inversions from them.
    """

    mu: float
    #: Short identifier written by ``to_dict`` (``"law"`` key).
    kind: str = "contact"

    # --- to be supplied by subclasses ---------------------------------------------------------
    @abstractmethod
    def normal_force(self, dn: Any) -> Any:
        """``fn(dn)``; CasADi-aware."""

    @abstractmethod
    def normal_stiffness(self, dn: float) -> float:
        """``dfn/ddn`` at ``dn`` (numeric)."""

    @abstractmethod
    def tangential_stiffness(self, dn: Any) -> Any:
        """``kt(dn) = ft / dt = dft/ddt``; CasADi-aware."""

    @abstractmethod
    def tangential_stiffness_slope(self, dn: float) -> float:
        """``d kt / d dn`` at ``dn`` (numeric); ``dft/ddn = kt'(dn) dt``."""

    @abstractmethod
    def approach_for_force(self, fn: float) -> float:
        """The normal approach ``dn > 0`` with ``fn(dn) = fn`` (closed form)."""

    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """Plain-Python parameters with the law's name under ``"law"``."""

    # --- shared -------------------------------------------------------------------------------
    @property
    def symmetric(self) -> bool:
        """Whether the stiffness is symmetric at every valid state (``kt`` independent of dn)."""
        return False

    def forces(self, dn: Any, dt: Any, *, check: bool = True) -> tuple[Any, Any]:
        """The contact forces ``(fn, ft)``.

        Parameters
        ----------
        dn, dt : float, array_like or casadi SX/MX/DM
            Normal approach and tangential displacement (broadcast together for arrays).
        check : bool
            For numeric input, refuse (``ModelError``) any state outside the validity domain
            (see :meth:`check`). CasADi input is never checked: the expressions are the stick law's
            formulas, meaningful only where ``dn > 0`` and ``|ft| <= mu fn``. With
            ``check=False`` numeric input is evaluated as is (Hertz laws give ``nan`` for
            ``dn < 0``).

        Returns
        -------
        fn, ft
            Floats for scalar input, arrays for array input, CasADi expressions for CasADi input.
        """
        if _is_casadi(dn) or _is_casadi(dt):
            return self.normal_force(dn), self.tangential_stiffness(dn) * dt
        dn_v = _numeric("normal approach dn", dn)
        dt_v = _numeric("tangential displacement dt", dt)
        if np.ndim(dn_v) == 0 and np.ndim(dt_v) == 0:
            if check:
                self.check(dn_v, dt_v)
            return float(self.normal_force(dn_v)), float(self.tangential_stiffness(dn_v) * dt_v)
        dn_a, dt_a = np.broadcast_arrays(np.asarray(dn_v), np.asarray(dt_v))
        if check:
            bad = dn_a <= 0
            if np.any(bad):
                idx = tuple(int(i) for i in np.argwhere(bad)[0])
                raise ModelError(f"{self._no_contact_message(float(dn_a[idx]))} (at index {idx})")
        fn = np.asarray(self.normal_force(dn_a), dtype=np.float64)
        ft = np.asarray(self.tangential_stiffness(dn_a), dtype=np.float64) * dt_a
        if check:
            slip = np.abs(ft) > self.mu * fn * (1.0 + STICK_RTOL)
            if np.any(slip):
                idx = tuple(int(i) for i in np.argwhere(slip)[0])
                msg = self._slip_message(float(dn_a[idx]), float(dt_a[idx]), float(fn[idx]),
                                         float(ft[idx]))
                raise ModelError(f"{msg} (at index {idx})")
        return fn, ft

    def stiffness(self, dn: float, dt: float, *, check: bool = True) -> np.ndarray:
        """The analytic contact stiffness (Jacobian of ``forces``) at a scalar state.

        ::

            [[dfn/ddn, dfn/ddt],    [[fn'(dn),      0     ],
             [dft/ddn, dft/ddt]]  =  [kt'(dn) * dt, kt(dn)]]

        Parameters
        ----------
        dn, dt : float
        check : bool
            Refuse states outside the validity domain (:meth:`check`).

        Returns
        -------
        numpy.ndarray, shape (2, 2)
        """
        dn_f = finite_number("normal approach dn", dn)
        dt_f = finite_number("tangential displacement dt", dt)
        if check:
            self.check(dn_f, dt_f)
        elif dn_f <= 0:
            raise ModelError(self._no_contact_message(dn_f) + " (the stiffness is undefined)")
        return np.array(
            [
                [self.normal_stiffness(dn_f), 0.0],
                [self.tangential_stiffness_slope(dn_f) * dt_f,
                 float(self.tangential_stiffness(dn_f))],
            ]
        )

    def validity(self, dn: float, dt: float) -> ContactValidity:
        """Classify a scalar state: in contact, sticking, and the friction utilization."""
        dn_f = finite_number("normal approach dn", dn)
        dt_f = finite_number("tangential displacement dt", dt)
        if dn_f <= 0:
            return ContactValidity(dn_f, dt_f, 0.0, 0.0, self.mu, False, False, math.nan)
        fn = float(self.normal_force(dn_f))
        ft = float(self.tangential_stiffness(dn_f) * dt_f)
        cap = self.mu * fn
        if cap > 0:
            util = abs(ft) / cap
        else:
            util = 0.0 if ft == 0 else math.inf
        sticking = abs(ft) <= cap * (1.0 + STICK_RTOL)
        return ContactValidity(dn_f, dt_f, fn, ft, self.mu, True, bool(sticking), util)

    def check(self, dn: float, dt: float) -> None:
        """Raise ``ModelError`` unless ``dn > 0`` (contact) and ``|ft| <= mu fn`` (stick).

        Messages: ``"no contact: normal approach dn = ... must be positive"`` and
        ``"slip: |ft| = ... exceeds mu fn = ... (mu = ...)"``.
        """
        v = self.validity(dn, dt)
        if not v.in_contact:
            raise ModelError(self._no_contact_message(v.dn))
        if not v.sticking:
            raise ModelError(self._slip_message(v.dn, v.dt, v.fn, v.ft))

    def tangential_for_ratio(self, dn: float, ratio: float) -> float:
        """The displacement ``dt`` with ``ft(dn, dt) = ratio * fn(dn)``.

        ``dt = ratio * fn(dn) / kt(dn)``; ``|ratio| <= mu`` is required (else the contact slips).
        """
        dn_f = finite_number("normal approach dn", dn)
        r = finite_number("force ratio ft/fn", ratio)
        if dn_f <= 0:
            raise ModelError(self._no_contact_message(dn_f))
        if abs(r) > self.mu:
            raise ModelError(f"slip: force ratio |ft/fn| = {abs(r):.6g} exceeds the friction "
                             f"coefficient mu = {self.mu:g}")
        return r * float(self.normal_force(dn_f)) / float(self.tangential_stiffness(dn_f))

    def to_casadi(self, name: str = "contact") -> Any:
        """``casadi.Function`` ``(dn, dt) -> (fn, ft)`` on scalar SX inputs."""
        import casadi as ca

        dn = ca.SX.sym("dn")
        dt = ca.SX.sym("dt")
        fn, ft = self.forces(dn, dt)
        return ca.Function(name, [dn, dt], [fn, ft], ["dn", "dt"], ["fn", "ft"])

    # --- messages -----------------------------------------------------------------------------
    @staticmethod
    def _no_contact_message(dn: float) -> str:
        return f"no contact: normal approach dn = {dn:.6g} must be positive"

    def _slip_message(self, dn: float, dt: float, fn: float, ft: float) -> str:
        return (f"slip: |ft| = {abs(ft):.6g} exceeds mu fn = {self.mu * fn:.6g} "
                f"(mu = {self.mu:g}; dn = {dn:.6g}, dt = {dt:.6g})")

    @staticmethod
    def _force_target(fn: float) -> float:
        v = finite_number("normal force fn", fn)
        if v <= 0:
            raise ModelError(f"normal force fn must be positive for a closed contact (got {v:g})")
        return v


# ---------------------------------------------------------------------------------------------
# laws
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinearContact(ContactLaw):
    """Linear springs: ``fn = kn dn``, ``ft = kt dt``; symmetric stiffness ``diag(kn, kt)``.

    Attributes
    ----------
    kn, kt : float
        Normal and tangential stiffness (N/m), ``> 0``.
    mu : float
        Friction coefficient, ``>= 0``.
    """

    kn: float
    kt: float
    mu: float
    kind = "linear"

    def __post_init__(self) -> None:
        object.__setattr__(self, "kn", _positive("normal stiffness kn", self.kn))
        object.__setattr__(self, "kt", _positive("tangential stiffness kt", self.kt))
        object.__setattr__(self, "mu", _friction(self.mu))

    @property
    def symmetric(self) -> bool:
        return True

    def normal_force(self, dn: Any) -> Any:
        return self.kn * dn

    def normal_stiffness(self, dn: float) -> float:
        return self.kn

    def tangential_stiffness(self, dn: Any) -> Any:
        return self.kt

    def tangential_stiffness_slope(self, dn: float) -> float:
        return 0.0

    def approach_for_force(self, fn: float) -> float:
        """``dn = fn / kn``."""
        return self._force_target(fn) / self.kn

    def to_dict(self) -> dict[str, Any]:
        return {"law": self.kind, **asdict(self)}


def _hertz_normal(E_star: float, R: float, dn: Any) -> Any:
    return (4.0 / 3.0) * E_star * math.sqrt(R) * dn * _sqrt(dn)


def _hertz_approach(E_star: float, R: float, fn: float) -> float:
    """``dn = (3 fn / (4 E* sqrt(R)))^{2/3}``: inverse of the Hertz normal law."""
    return (3.0 * fn / (4.0 * E_star * math.sqrt(R))) ** (2.0 / 3.0)


@dataclass(frozen=True)
class HertzLinearContact(ContactLaw):
    """Hertz normal law with a constant tangential stiffness; symmetric stiffness.

    ``fn = (4/3) E* sqrt(R) dn^{3/2}`` (Hertz 1882), ``ft = kt dt``; the stiffness is
    ``diag(2 E* sqrt(R) dn^{1/2}, kt)``.

    Attributes
    ----------
    E_star : float
        Contact modulus ``E*`` (Pa), see :func:`effective_modulus`.
    R : float
        Relative radius (m), see :func:`effective_radius`.
    kt : float
        Tangential stiffness (N/m).
    mu : float
        Friction coefficient.
    """

    E_star: float
    R: float
    kt: float
    mu: float
    kind = "hertz_linear"

    def __post_init__(self) -> None:
        object.__setattr__(self, "E_star", _positive("contact modulus E*", self.E_star))
        object.__setattr__(self, "R", _positive("effective radius R", self.R))
        object.__setattr__(self, "kt", _positive("tangential stiffness kt", self.kt))
        object.__setattr__(self, "mu", _friction(self.mu))

    @classmethod
    def from_materials(cls, tip: Material, surface: Material, tip_radius: float,
                       surface_radius: float = math.inf, *, kt: float,
                       mu: float) -> HertzLinearContact:
        """From the two materials and radii (``E*``, ``R`` as in the module docstring)."""
        return cls(effective_modulus(tip, surface), effective_radius(tip_radius, surface_radius),
                   kt, mu)

    @property
    def symmetric(self) -> bool:
        return True

    def normal_force(self, dn: Any) -> Any:
        return _hertz_normal(self.E_star, self.R, dn)

    def normal_stiffness(self, dn: float) -> float:
        """``dfn/ddn = 2 E* sqrt(R) dn^{1/2}``."""
        return 2.0 * self.E_star * math.sqrt(self.R * dn)

    def tangential_stiffness(self, dn: Any) -> Any:
        return self.kt

    def tangential_stiffness_slope(self, dn: float) -> float:
        return 0.0

    def approach_for_force(self, fn: float) -> float:
        """``dn = (3 fn / (4 E* sqrt(R)))^{2/3}``."""
        return _hertz_approach(self.E_star, self.R, self._force_target(fn))

    def to_dict(self) -> dict[str, Any]:
        return {"law": self.kind, **asdict(self)}


@dataclass(frozen=True)
class HertzWaltonContact(ContactLaw):
    """The lumped Hertz–Walton law (the default); asymmetric stiffness.

    ::

        fn = (4/3) E* sqrt(R) dn^{3/2}                  (Hertz 1882)
        ft = (16/3) G* sqrt(R) dn^{1/2} dt              (Walton 1978)

        dfn/ddn = 2 E* sqrt(R) dn^{1/2}                 dfn/ddt = 0
        dft/ddn = (8/3) G* sqrt(R) dn^{-1/2} dt         dft/ddt = (16/3) G* sqrt(R) dn^{1/2}

    ``ft`` integrates Mindlin's (1949) no-slip stiffness ``8 G* a``, ``a = sqrt(R dn)``, along a
    proportional path ``dt = c dn`` (``ft = int_0^dn 8 G* sqrt(R s) c ds``). Along that path the
    Jacobian reproduces Mindlin's increment, ``d ft = 8 G* a c d(dn)``; off the path it is the
    Jacobian of the lumped (path-independent) surrogate, not the history-dependent
    Mindlin–Deresiewicz response. The force ratio is ``ft/fn = 4 G* dt / (E* dn)``, so the
    stick condition is ``|dt| <= mu E* dn / (4 G*)``.

    Hertz theory assumes small strains and a contact radius ``a << R``; for soft pads this is an
    approximation.

    Attributes
    ----------
    E_star : float
        Contact modulus ``E*`` (Pa), see :func:`effective_modulus`.
    G_star : float
        Tangential contact modulus ``G*`` (Pa), see :func:`effective_shear_modulus`.
    R : float
        Relative radius (m), see :func:`effective_radius`.
    mu : float
        Friction coefficient.
    """

    E_star: float
    G_star: float
    R: float
    mu: float
    kind = "hertz_walton"

    def __post_init__(self) -> None:
        object.__setattr__(self, "E_star", _positive("contact modulus E*", self.E_star))
        object.__setattr__(self, "G_star", _positive("tangential contact modulus G*", self.G_star))
        object.__setattr__(self, "R", _positive("effective radius R", self.R))
        object.__setattr__(self, "mu", _friction(self.mu))

    @classmethod
    def from_materials(cls, tip: Material, surface: Material, tip_radius: float,
                       surface_radius: float = math.inf, *, mu: float) -> HertzWaltonContact:
        """From the materials of both bodies, their radii (``inf``: flat) and ``mu``."""
        return cls(effective_modulus(tip, surface), effective_shear_modulus(tip, surface),
                   effective_radius(tip_radius, surface_radius), mu)

    def normal_force(self, dn: Any) -> Any:
        return _hertz_normal(self.E_star, self.R, dn)

    def normal_stiffness(self, dn: float) -> float:
        """``dfn/ddn = 2 E* sqrt(R) dn^{1/2}``."""
        return 2.0 * self.E_star * math.sqrt(self.R * dn)

    def tangential_stiffness(self, dn: Any) -> Any:
        """``kt(dn) = (16/3) G* sqrt(R) dn^{1/2}``."""
        return (16.0 / 3.0) * self.G_star * math.sqrt(self.R) * _sqrt(dn)

    def tangential_stiffness_slope(self, dn: float) -> float:
        """``d kt/d dn = (8/3) G* sqrt(R) dn^{-1/2}``."""
        return (8.0 / 3.0) * self.G_star * math.sqrt(self.R / dn)

    def approach_for_force(self, fn: float) -> float:
        """``dn = (3 fn / (4 E* sqrt(R)))^{2/3}``."""
        return _hertz_approach(self.E_star, self.R, self._force_target(fn))

    def to_dict(self) -> dict[str, Any]:
        return {"law": self.kind, **asdict(self)}


def default_contact(*, tip_radius: float = 0.010, mu: float = 0.9) -> HertzWaltonContact:
    """A rubber-padded fingertip on an aluminium flat (the library's default contact).

    Tip: :data:`NATURAL_RUBBER` (E = 2 MPa, nu = 0.49), radius 10 mm; surface:
    :data:`ALUMINIUM_6061` (E = 68.9 GPa, nu = 0.33), flat; ``mu = 0.9`` (typical dry rubber on
    metal, roughly 0.6–1.2). This gives ``E* ~ 2.63 MPa``, ``G* ~ 0.444 MPa``, ``R = 10 mm``; a
    1 N grip compresses the pad by about 0.2 mm (contact radius about 1.4 mm).
    """
    return HertzWaltonContact.from_materials(NATURAL_RUBBER, ALUMINIUM_6061, tip_radius, math.inf,
                                             mu=mu)
