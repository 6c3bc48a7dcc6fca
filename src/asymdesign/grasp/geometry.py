"""Geometry of a planar grasp: the object's faces, the object, the finger contacts, and each
contact resolved against its face (body point, inward normal, finger centre, preload).

The conventions (body frame, faces traversed counter-clockwise with the interior on the left,
``J`` the rotation by +90 degrees, fingers placed so that the description pose ``q = 0`` carries
the prescribed preload: ``c_i = r_i - (rho_i - dn0_i) n_i^b``) are derived in full in
:mod:`asymdesign.grasp.planar`, which builds the wrench map and the equilibrium on these types.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ModelError

__all__ = [
    "Arc",
    "Face",
    "FingerContact",
    "GraspObject",
    "J",
    "ResolvedContact",
    "Segment",
    "finite_number",
    "resolve_contacts",
]

#: ``J``: rotation by +90 degrees (``a x b = (J a) . b``).
J = np.array([[0.0, -1.0], [1.0, 0.0]])


def _vec2(name: str, value: Any) -> tuple[float, float]:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be a pair of numbers (got {value!r})") from None
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ModelError(f"{name} must be a finite pair of numbers (got {value!r})")
    return float(arr[0]), float(arr[1])


def finite_number(name: str, value: Any, *, positive: bool = False,
                  nonneg: bool = False) -> float:
    """``value`` as a finite float (optionally ``> 0`` or ``>= 0``); ``ModelError`` naming
    ``name`` otherwise."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be a real number (got {value!r})") from None
    if not math.isfinite(v):
        raise ModelError(f"{name} must be finite (got {v})")
    if positive and v <= 0:
        raise ModelError(f"{name} must be positive (got {v:g})")
    if nonneg and v < 0:
        raise ModelError(f"{name} must be non-negative (got {v:g})")
    return v


# ---------------------------------------------------------------------------------------------
# geometry
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Segment:
    """A flat face from ``start`` to ``end`` (body frame), interior on the left.

    Point at arc length ``s``: ``p0 + s u`` with ``u = (p1 - p0)/|p1 - p0|``; inward normal
    ``n = J u`` (``u`` rotated by +90 degrees).
    """

    start: tuple[float, float]
    end: tuple[float, float]
    name: str = ""

    def __post_init__(self) -> None:
        label = self.name or "segment"
        object.__setattr__(self, "start", _vec2(f"face {label!r} start", self.start))
        object.__setattr__(self, "end", _vec2(f"face {label!r} end", self.end))
        if self.length <= 0:
            raise ModelError(f"face {label!r} has zero length")

    kind = "segment"

    @property
    def length(self) -> float:
        return float(math.dist(self.start, self.end))

    @property
    def direction(self) -> np.ndarray:
        return (np.array(self.end) - np.array(self.start)) / self.length

    def point(self, s: float) -> np.ndarray:
        """Body-frame point at arc length ``s``."""
        return np.array(self.start) + s * self.direction

    def normal(self, s: float) -> np.ndarray:
        """Inward unit normal ``J u`` (independent of ``s``)."""
        return J @ self.direction

    def locate(self, point: np.ndarray) -> float:
        """Arc length of the projection of a body-frame point onto the face line."""
        return float((np.asarray(point) - np.array(self.start)) @ self.direction)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "start": list(self.start), "end": list(self.end),
                "name": self.name}


@dataclass(frozen=True)
class Arc:
    """A convex circular face: centre, radius, and counter-clockwise angles ``[start, end]``.

    Point at arc length ``s``: ``C + Rf (cos a, sin a)``, ``a = start_angle + s / Rf``; inward
    normal ``-(cos a, sin a)`` (towards the centre).
    """

    center: tuple[float, float]
    radius: float
    start_angle: float
    end_angle: float
    name: str = ""

    kind = "arc"

    def __post_init__(self) -> None:
        label = self.name or "arc"
        object.__setattr__(self, "center", _vec2(f"face {label!r} center", self.center))
        object.__setattr__(self, "radius", finite_number(f"face {label!r} radius", self.radius,
                                                   positive=True))
        a0 = finite_number(f"face {label!r} start_angle", self.start_angle)
        a1 = finite_number(f"face {label!r} end_angle", self.end_angle)
        if not a0 < a1 <= a0 + 2 * math.pi:
            raise ModelError(f"face {label!r} needs start_angle < end_angle <= start_angle + 2 pi"
                             f" (got {a0:g}, {a1:g})")
        object.__setattr__(self, "start_angle", a0)
        object.__setattr__(self, "end_angle", a1)

    @property
    def length(self) -> float:
        return self.radius * (self.end_angle - self.start_angle)

    def _radial(self, s: float) -> np.ndarray:
        a = self.start_angle + s / self.radius
        return np.array([math.cos(a), math.sin(a)])

    def point(self, s: float) -> np.ndarray:
        return np.array(self.center) + self.radius * self._radial(s)

    def normal(self, s: float) -> np.ndarray:
        return -self._radial(s)

    def locate(self, point: np.ndarray) -> float:
        d = np.asarray(point) - np.array(self.center)
        a = math.atan2(d[1], d[0])
        a = self.start_angle + (a - self.start_angle) % (2 * math.pi)
        return self.radius * (a - self.start_angle)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "center": list(self.center), "radius": self.radius,
                "start_angle": self.start_angle, "end_angle": self.end_angle, "name": self.name}


Face = Segment | Arc


@dataclass(frozen=True)
class GraspObject:
    """The grasped rigid body.

    Attributes
    ----------
    mass : float
        ``m`` (kg), ``> 0``.
    inertia : float
        ``I`` (kg m^2) about the reference point (the centre of mass), ``> 0``.
    faces : tuple of Segment or Arc
        Boundary faces in the body frame (reference point at the origin), interior on the left.
    name : str
    """

    mass: float
    inertia: float
    faces: tuple[Face, ...]
    name: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", finite_number("object mass", self.mass, positive=True))
        object.__setattr__(self, "inertia", finite_number("object inertia", self.inertia,
                                                    positive=True))
        faces = tuple(self.faces)
        if not faces:
            raise ModelError("object has no faces")
        for k, f in enumerate(faces):
            if not isinstance(f, Segment | Arc):
                raise ModelError(f"face {k} must be a Segment or an Arc (got {type(f).__name__})")
        object.__setattr__(self, "faces", faces)

    def face(self, key: int | str) -> tuple[int, Face]:
        """The face by index or name (``ModelError`` if unknown)."""
        if isinstance(key, str):
            for k, f in enumerate(self.faces):
                if f.name == key:
                    return k, f
            raise ModelError(f"object has no face named {key!r}")
        if not isinstance(key, int | np.integer) or not 0 <= int(key) < len(self.faces):
            raise ModelError(f"face index {key!r} out of range (object has {len(self.faces)})")
        return int(key), self.faces[int(key)]

    @property
    def size(self) -> float:
        """Characteristic length ``L``: largest distance of a face point from the origin
        (segments by their ends, arcs sampled at 65 points)."""
        pts = []
        for f in self.faces:
            if isinstance(f, Arc):
                pts.extend(f.point(s) for s in np.linspace(0.0, f.length, 65))
            else:
                pts.extend([f.point(0.0), f.point(f.length)])
        return float(max(np.linalg.norm(p) for p in pts))

    def to_dict(self) -> dict[str, Any]:
        return {"mass": self.mass, "inertia": self.inertia, "name": self.name,
                "faces": [f.to_dict() for f in self.faces]}


@dataclass(frozen=True)
class FingerContact:
    """One fingertip contact and its preload, given in the description pose ``q = 0``.

    Attributes
    ----------
    face : int or str
        Face index or name.
    s : float
        Arc length along the face (``0 <= s <= length``).
    tip_radius : float
        Radius ``rho`` of the circular fingertip (m).
    law : contact law
        Object with ``mu``, ``forces(dn, dt)`` (floats and CasADi), ``approach_for_force(fn)``,
        ``tangential_for_ratio(dn, ratio)`` (see :mod:`asymdesign.grasp.contact`).
    approach, force : float
        Preload: the normal approach ``dn0`` (m, ``> 0``) or the normal force ``fn0`` (N, ``> 0``,
        converted by ``law.approach_for_force``); exactly one must be given.
    ratio : float
        Tangential/normal loading ratio ``ft0/fn0`` of the preload (signed along ``t = J n``);
        ``dt0 = law.tangential_for_ratio(dn0, ratio)``.
    cn, ct : float
        Normal and tangential viscous damping (N s/m), ``>= 0``.
    name : str
    """

    face: int | str
    s: float
    tip_radius: float
    law: Any
    approach: float | None = None
    force: float | None = None
    ratio: float = 0.0
    cn: float = 0.0
    ct: float = 0.0
    name: str = ""

    def label(self, k: int) -> str:
        return f"contact {self.name!r}" if self.name else f"contact {k}"

    def to_dict(self) -> dict[str, Any]:
        law = self.law.to_dict() if hasattr(self.law, "to_dict") else repr(self.law)
        return {"face": self.face, "s": self.s, "tip_radius": self.tip_radius, "law": law,
                "approach": self.approach, "force": self.force, "ratio": self.ratio,
                "cn": self.cn, "ct": self.ct, "name": self.name}


@dataclass(frozen=True)
class ResolvedContact:
    """A contact resolved against its face: body point, normal, finger centre, preload."""

    label: str
    face: Face
    r: np.ndarray
    n: np.ndarray
    c: np.ndarray
    rho: float
    dn0: float
    dt0: float
    law: Any
    cn: float
    ct: float


def _resolve(obj: GraspObject, k: int, con: FingerContact) -> ResolvedContact:
    label = con.label(k)
    if not isinstance(con, FingerContact):
        raise ModelError(f"contact {k} must be a FingerContact (got {type(con).__name__})")
    _, face = obj.face(con.face)
    s = finite_number(f"{label}: position s", con.s)
    tol = 1e-12 * max(face.length, 1.0)
    if not -tol <= s <= face.length + tol:
        raise ModelError(f"{label} is off its face: s = {s:g} outside [0, {face.length:g}]")
    rho = finite_number(f"{label}: tip radius", con.tip_radius, positive=True)
    law = con.law
    for attr in ("mu", "forces", "approach_for_force", "tangential_for_ratio"):
        if not hasattr(law, attr):
            raise ModelError(f"{label}: contact law lacks {attr!r}")
    if (con.approach is None) == (con.force is None):
        raise ModelError(f"{label}: give exactly one of approach (dn0) and force (fn0)")
    if con.approach is not None:
        dn0 = finite_number(f"{label}: approach", con.approach)
        if dn0 <= 0:
            raise ModelError(f"{label}: negative or zero approach dn0 = {dn0:g} (no contact)")
    else:
        fn0 = finite_number(f"{label}: normal force", con.force)
        if fn0 <= 0:
            raise ModelError(f"{label}: normal force fn0 = {fn0:g} must be positive")
        dn0 = float(law.approach_for_force(fn0))
    if dn0 >= rho:
        raise ModelError(f"{label}: approach dn0 = {dn0:g} is not small against the tip "
                         f"radius {rho:g}")
    ratio = finite_number(f"{label}: loading ratio", con.ratio)
    if abs(ratio) > float(law.mu) * (1 + 1e-12):
        raise ModelError(f"{label} is outside the friction cone: |ft/fn| = {abs(ratio):.6g} > "
                         f"mu = {float(law.mu):g}")
    try:
        dt0 = float(law.tangential_for_ratio(dn0, ratio))
    except ModelError as exc:
        raise ModelError(f"{label}: {exc}") from None
    r = face.point(s)
    n = face.normal(s)
    c = r - (rho - dn0) * n
    cn = finite_number(f"{label}: damping cn", con.cn, nonneg=True)
    ct = finite_number(f"{label}: damping ct", con.ct, nonneg=True)
    return ResolvedContact(label, face, r, n, c, rho, dn0, dt0, law, cn, ct)


def resolve_contacts(obj: GraspObject, contacts: Sequence[FingerContact],
                     load: Sequence[float]) -> tuple[tuple, list, np.ndarray]:
    """Contacts as a tuple, resolved on their faces, and the external wrench (validated)."""
    contacts = tuple(contacts)
    if not contacts:
        raise ModelError("grasp has no contacts")
    resolved = [_resolve(obj, k, c) for k, c in enumerate(contacts)]
    w_ext = np.array([finite_number(f"load[{k}]", v) for k, v in enumerate(load)])
    if w_ext.shape != (3,):
        raise ModelError(f"load must have 3 components (fx, fy, tau), got {w_ext.size}")
    return contacts, resolved, w_ext
