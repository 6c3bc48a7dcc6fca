"""Grasp description files: a planar grasp in TOML (or JSON), for ``asymdesign grasp FILE``.

Schema (SI units; every key other than these is an error naming the key and its line)::

    name = "three_finger_disk"        # optional
    description = "..."               # optional
    load = [0.0, -0.75, 0.0]          # optional external wrench (fx [N], fy [N], tau [N m])
    require_force_closure = true      # optional (default true)

    [object]                          # the grasped rigid body
    mass = 0.0763                     # kg, > 0
    inertia = 3.43e-5                 # kg m^2 about the centre of mass, > 0

    [[object.faces]]                  # one or more; body frame with the centre of mass at the
    name = "rim"                      #   origin, counter-clockwise (interior on the left);
    kind = "arc"                      #   "arc" or "segment"; names must be unique
    center = [0.0, 0.0]               # arc: centre [m]
    radius = 0.03                     # arc: radius [m]
    start_deg = 0.0                   # arc: angles in degrees, 0 < end_deg - start_deg <= 360
    end_deg = 360.0
    # kind = "segment": start = [x, y], end = [x, y]  [m]

    [defaults]                        # optional: any contact key except name, s and angle_deg,
    law = "hertz_walton"              #   used by every contact that does not give it (a
    mu = 0.9                          #   contact's approach or force replaces both defaults)

    [[contacts]]                      # one or more fingertip contacts (description pose)
    name = "A"                        # optional label
    face = "rim"                      # face name (or 0-based index)
    s = 0.0                           # arc length along the face [m], 0 <= s <= face length
    # angle_deg = 90.0                # arc faces only, instead of s: polar angle of the point
    tip_radius = 0.01                 # fingertip radius [m], > 0
    law = "hertz_walton"              # "linear" | "hertz_linear" | "hertz_walton"
    tip = "natural_rubber"            # hertz laws: tip and surface materials by preset name
    surface = "aluminium_6061"        #   (asymdesign.grasp.contact.MATERIALS), or numbers:
    # E_star = 2.6e6                  #   E* [Pa] (both hertz laws), G_star [Pa] (hertz_walton)
    # surface_radius = 0.03           # hertz laws, optional [m]: default the arc radius on an
                                      #   arc face, flat (inf) on a segment
    # kn = 2e4                        # linear: normal stiffness [N/m] (required)
    # kt = 1e4                        # linear, hertz_linear: tangential stiffness [N/m]
    mu = 0.9                          # friction coefficient, >= 0 (required)
    force = 3.0                       # normal preload [N], > 0 ... or approach = dn0 [m], > 0
    ratio = 0.0                       # optional tangential/normal preload ratio, |ratio| <= mu
    cn = 1.5                          # optional normal / tangential dampers [N s/m], >= 0
    ct = 1.5                          #   (default 0)

Material presets: ``aluminium_6061``, ``steel``, ``pla``, ``abs``, ``natural_rubber``,
``silicone`` (:data:`asymdesign.grasp.contact.MATERIALS`). The laws are those of
:mod:`asymdesign.grasp.contact`: ``linear`` (``kn``, ``kt``), ``hertz_linear`` (Hertz normal law,
constant ``kt``), ``hertz_walton`` (Hertz normal law, Walton tangential law; asymmetric stiffness).
Hertz radii: ``1/R = 1/tip_radius + 1/surface_radius``.

:func:`load_grasp_study` parses and validates the file (unknown keys, wrong types, unknown
materials or faces, contacts off their face, non-positive preloads, ``|ratio| > mu``, missing keys:
:class:`~asymdesign.errors.ModelError` ``"<file>: <key path> (line N): <why>"``);
:func:`run_grasp_study` builds the grasp with :func:`~asymdesign.grasp.planar.build_grasp`
(equilibrium, ``M``, ``Kd``, ``Kp``, checks) and compares the certificates with the exact
spectral abscissa (:func:`asymdesign.exact.compare`).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

from ..errors import ModelError
from ..exact import Comparison, compare
from ..files import Located, check_keys, line_error, load_file, number, numbers, string, type_name
from .contact import (
    MATERIALS,
    HertzLinearContact,
    HertzWaltonContact,
    LinearContact,
    effective_modulus,
    effective_radius,
    effective_shear_modulus,
)
from .geometry import Arc, FingerContact, GraspObject, Segment
from .planar import PlanarGrasp, build_grasp

__all__ = ["GraspAnalysis", "GraspStudy", "load_grasp_study", "run_grasp_study"]

_TOP = {"name", "description", "load", "require_force_closure", "object", "defaults", "contacts"}
_OBJECT = {"mass", "inertia", "faces"}
_FACE = {"name", "kind", "center", "radius", "start_deg", "end_deg", "start", "end"}
_FACE_KEYS = {"arc": {"center", "radius", "start_deg", "end_deg"}, "segment": {"start", "end"}}
_CONTACT = {"name", "face", "s", "angle_deg", "tip_radius", "law", "tip", "surface",
            "surface_radius", "E_star", "G_star", "kn", "kt", "mu", "approach", "force", "ratio",
            "cn", "ct"}
_DEFAULTS = _CONTACT - {"name", "s", "angle_deg"}
_LAWS = ("linear", "hertz_linear", "hertz_walton")
_LAW_KEYS = {
    "linear": {"kn", "kt"},
    "hertz_linear": {"tip", "surface", "surface_radius", "E_star", "kt"},
    "hertz_walton": {"tip", "surface", "surface_radius", "E_star", "G_star"},
}
_LAW_SPECIFIC = set().union(*_LAW_KEYS.values())


# ---------------------------------------------------------------------------------------------
# the study
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GraspStudy:
    """A parsed grasp description.

    Attributes
    ----------
    name, description : str or None
    object : GraspObject
    contacts : tuple of FingerContact
    load : tuple of float
        External wrench ``(fx, fy, tau)``.
    require_force_closure : bool
    source : str
        The file it was read from ("" when built in memory).
    """

    name: str | None
    description: str | None
    object: GraspObject
    contacts: tuple[FingerContact, ...]
    load: tuple[float, float, float] = (0.0, 0.0, 0.0)
    require_force_closure: bool = True
    source: str = ""

    def build(self, *, check_jacobian: bool = True) -> PlanarGrasp:
        """:func:`~asymdesign.grasp.planar.build_grasp` on the description."""
        return build_grasp(self.object, self.contacts, load=self.load,
                           require_force_closure=self.require_force_closure,
                           check_jacobian=check_jacobian, name=self.name or "")


@dataclass(frozen=True)
class GraspAnalysis:
    """A built grasp with its certificates and exact verdict."""

    study: GraspStudy
    grasp: PlanarGrasp
    comparison: Comparison = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        g = self.grasp
        return {
            "name": self.study.name,
            "description": self.study.description,
            "file": self.study.source,
            "grasp": g.to_dict(),
            "utilization": {c.name: c.utilization for c in g.contacts},
            "max_utilization": g.max_utilization,
            "comparison": self.comparison.to_dict(),
        }


def load_grasp_study(path: str | os.PathLike[str]) -> GraspStudy:
    """Parse a grasp description file (schema in the module docstring).

    Raises
    ------
    ModelError
        ``"<file>: <key path> (line N): <why>"`` for an invalid file.
    """
    where = os.fspath(path)
    return load_file(path, lambda loc, data: _build(loc, data, where))


def run_grasp_study(study: GraspStudy, *, check_jacobian: bool = True) -> GraspAnalysis:
    """Build the grasp and compare the certificates with the exact spectral abscissa.

    Raises
    ------
    ModelError
        From the builder (no equilibrium, contact lost or slipping at the equilibrium, not force
        closure), prefixed with the file name.
    """
    try:
        grasp = study.build(check_jacobian=check_jacobian)
        comparison = compare(grasp.system)
    except ModelError as exc:
        raise ModelError(f"{study.source}: {exc}" if study.source else str(exc)) from None
    return GraspAnalysis(study, grasp, comparison)


def _build(lines: Located, data: dict[str, Any], source: str) -> GraspStudy:
    if {"M", "Kd", "Kp"} <= set(data):
        raise ModelError("this is a system file (keys M, Kd, Kp), not a grasp description: "
                         "use `asymdesign certify` on it")
    check_keys(lines, data, _TOP, "", line_of=lines.line)
    for key in ("name", "description"):
        if key in data:
            string(data[key], key, lines.line(key))
    load = (0.0, 0.0, 0.0)
    if "load" in data:
        load = numbers(data["load"], "load", lines.line("load"), 3)
    rfc = data.get("require_force_closure", True)
    if not isinstance(rfc, bool):
        raise line_error("require_force_closure", "must be true or false",
                           lines.line("require_force_closure"))
    obj = _object(lines, data)
    defaults = data.get("defaults", {})
    if not isinstance(defaults, dict):
        raise line_error("defaults", "must be a table", lines.line("defaults"))
    check_keys(lines, defaults, _DEFAULTS, "defaults", line_of=lambda k: lines.line(k, "defaults"))
    contacts = data.get("contacts")
    if contacts is None:
        raise ModelError("contacts: missing (give one or more [[contacts]] tables)")
    if not isinstance(contacts, list) or not contacts or \
            not all(isinstance(c, dict) for c in contacts):
        raise line_error("contacts", "must be one or more [[contacts]] tables",
                           lines.line("contacts"))
    parsed = tuple(_contact(lines, obj, k, spec, defaults) for k, spec in enumerate(contacts))
    return GraspStudy(data.get("name"), data.get("description"), obj, parsed, load, rfc, source)


def _object(lines: Located, data: dict[str, Any]) -> GraspObject:
    spec = data.get("object")
    if spec is None:
        raise ModelError("object: missing table [object]")
    if not isinstance(spec, dict):
        raise line_error("object", "must be a table", lines.line("object"))

    def line(k):
        return lines.line(k, "object")

    check_keys(lines, spec, _OBJECT, "object", line_of=line)
    for key in ("mass", "inertia"):
        if key not in spec:
            raise line_error(f"object.{key}", "missing required key", lines.line("object"))
    mass = number(spec["mass"], "object.mass", line("mass"), positive=True)
    inertia = number(spec["inertia"], "object.inertia", line("inertia"), positive=True)
    faces_spec = spec.get("faces")
    if not isinstance(faces_spec, list) or not faces_spec or \
            not all(isinstance(f, dict) for f in faces_spec):
        raise line_error("object.faces", "missing or invalid: give one or more "
                           "[[object.faces]] tables", lines.line("object"))
    faces = []
    names: set[str] = set()
    for k, f in enumerate(faces_spec):
        faces.append(_face(lines, k, f, names))
    return GraspObject(mass, inertia, tuple(faces), name=str(data.get("name") or ""))


def _face(lines: Located, k: int, spec: dict[str, Any], names: set[str]) -> Segment | Arc:
    base = f"object.faces[{k}]"

    def line(key=None):
        return lines.block_line("object.faces", k, key)

    check_keys(lines, spec, _FACE, base, line_of=line)
    name = string(spec.get("name", ""), f"{base}.name", line("name"))
    if name:
        if name in names:
            raise line_error(f"{base}.name", f"duplicate face name {name!r}", line("name"))
        names.add(name)
    if "kind" not in spec:
        raise line_error(f"{base}.kind", 'missing required key ("arc" or "segment")', line())
    kind = spec["kind"]
    if kind not in _FACE_KEYS:
        raise line_error(f"{base}.kind", f'must be "arc" or "segment" (got {kind!r})',
                           line("kind"))
    for key in spec:
        if key not in _FACE_KEYS[kind] | {"name", "kind"}:
            raise line_error(f"{base}.{key}", f"not a key of a {kind} face (allowed: "
                               f"{', '.join(sorted(_FACE_KEYS[kind]))})", line(key))
    for key in sorted(_FACE_KEYS[kind]):
        if key not in spec:
            raise line_error(f"{base}.{key}", f"missing required key of a {kind} face",
                               line())
    try:
        if kind == "segment":
            return Segment(numbers(spec["start"], f"{base}.start", line("start")),
                           numbers(spec["end"], f"{base}.end", line("end")), name)
        a0 = number(spec["start_deg"], f"{base}.start_deg", line("start_deg"))
        a1 = number(spec["end_deg"], f"{base}.end_deg", line("end_deg"))
        if not a0 < a1 <= a0 + 360.0:
            raise line_error(f"{base}.end_deg", f"need start_deg < end_deg <= start_deg + 360 "
                               f"(got {a0:g}, {a1:g})", line("end_deg"))
        return Arc(numbers(spec["center"], f"{base}.center", line("center")),
                   number(spec["radius"], f"{base}.radius", line("radius"), positive=True),
                   math.radians(a0), math.radians(a1), name)
    except ModelError as exc:
        if str(exc).startswith(base):
            raise
        raise line_error(base, str(exc), line()) from None


class _ContactSource:
    """Values of one contact, each from the contact's table or from ``[defaults]``."""

    def __init__(self, lines: Located, k: int, spec: dict[str, Any], defaults: dict[str, Any]):
        self.lines, self.k, self.spec, self.defaults = lines, k, spec, defaults
        self.base = f"contacts[{k}]"

    def __contains__(self, key: str) -> bool:
        return key in self.spec or key in self.defaults

    def where(self, key: str) -> tuple[str, int | None]:
        if key in self.spec or key not in self.defaults:
            return f"{self.base}.{key}", self.lines.block_line("contacts", self.k, key)
        return f"defaults.{key}", self.lines.line(key, "defaults")

    def error(self, key: str, why: str) -> ModelError:
        path, line = self.where(key)
        return line_error(path, why, line)

    def raw(self, key: str) -> Any:
        if key in self.spec:
            return self.spec[key]
        if key in self.defaults:
            return self.defaults[key]
        raise self.error(key, "missing required key")

    def number(self, key: str, **kw: Any) -> float:
        return number(self.raw(key), *self.where(key), **kw)

    def material(self, key: str):
        name = self.raw(key)
        if not isinstance(name, str):
            raise self.error(key, f"must be a material name (got {type_name(name)})")
        if name not in MATERIALS:
            raise self.error(key, f"unknown material {name!r} (known: "
                             f"{', '.join(sorted(MATERIALS))})")
        return MATERIALS[name]


def _contact(lines: Located, obj: GraspObject, k: int, spec: dict[str, Any],
             defaults: dict[str, Any]) -> FingerContact:
    src = _ContactSource(lines, k, spec, defaults)
    check_keys(lines, spec, _CONTACT, src.base,
               line_of=lambda key: lines.block_line("contacts", k, key))
    name = string(spec.get("name", ""), f"{src.base}.name", src.where("name")[1])

    # face and position
    face_key = src.raw("face")
    if isinstance(face_key, bool) or not isinstance(face_key, str | int):
        raise src.error("face", "must be a face name or a 0-based index")
    try:
        _, face = obj.face(face_key)
    except ModelError:
        known = ", ".join(repr(f.name) for f in obj.faces if f.name) or "none"
        raise src.error("face", f"unknown face {face_key!r} (named faces: {known}; or an "
                        f"index 0..{len(obj.faces) - 1})") from None
    if ("s" in spec) == ("angle_deg" in spec):
        raise src.error("s" if "s" in spec else "face",
                        "give exactly one of s (arc length) and angle_deg (arc faces)")
    if "s" in spec:
        s = src.number("s")
        if not 0.0 <= s <= face.length:
            raise src.error("s", f"contact is off its face {face.name or face_key!r}: s = {s:g} "
                            f"outside [0, {face.length:g}]")
    else:
        if not isinstance(face, Arc):
            raise src.error("angle_deg", "only for arc faces (use s on a segment)")
        a = math.radians(src.number("angle_deg"))
        off = (a - face.start_angle) % (2 * math.pi)
        if off > face.end_angle - face.start_angle + 1e-12:
            raise src.error("angle_deg", f"contact is off its face {face.name or face_key!r}: "
                            "the angle is outside [start_deg, end_deg]")
        s = face.radius * min(off, face.end_angle - face.start_angle)
    tip_radius = src.number("tip_radius", positive=True)

    # law
    law_name = src.raw("law")
    if law_name not in _LAWS:
        raise src.error("law", f"unknown law {law_name!r} (known: {', '.join(_LAWS)})")
    for key in sorted(_LAW_SPECIFIC - _LAW_KEYS[law_name]):
        if key in spec:  # defaults may hold keys of other laws
            raise src.error(key, f"not used by law {law_name!r} (its keys: "
                            f"{', '.join(sorted(_LAW_KEYS[law_name]))})")
    mu = src.number("mu", nonneg=True)
    law = _law(src, law_name, mu, tip_radius, face)

    # preload (a contact's own approach or force replaces the defaults' preload) and dampers
    if "approach" in spec or "force" in spec:
        src = _ContactSource(lines, k, spec, {key: v for key, v in defaults.items()
                                              if key not in ("approach", "force")})
    if ("approach" in src) == ("force" in src):
        key = "approach" if "approach" in src else "force"
        raise src.error(key, "give exactly one of approach (dn0 [m]) and force (fn0 [N])")
    approach = force = None
    if "approach" in src:
        approach = src.number("approach", positive=True)
        if approach >= tip_radius:
            raise src.error("approach", f"approach {approach:g} m is not small against the tip "
                            f"radius {tip_radius:g} m")
    else:
        force = src.number("force", positive=True)
    ratio = src.number("ratio") if "ratio" in src else 0.0
    if abs(ratio) > mu:
        raise src.error("ratio", f"outside the friction cone: |ratio| = {abs(ratio):g} > "
                        f"mu = {mu:g}")
    cn = src.number("cn", nonneg=True) if "cn" in src else 0.0
    ct = src.number("ct", nonneg=True) if "ct" in src else 0.0
    return FingerContact(face_key, s, tip_radius, law, approach=approach, force=force,
                         ratio=ratio, cn=cn, ct=ct, name=name or f"{k}")


def _law(src: _ContactSource, law_name: str, mu: float, tip_radius: float, face):
    if law_name == "linear":
        return LinearContact(src.number("kn", positive=True), src.number("kt", positive=True), mu)
    has_mat = "tip" in src or "surface" in src
    moduli = ("E_star",) if law_name == "hertz_linear" else ("E_star", "G_star")
    has_num = any(m in src for m in moduli)
    if has_mat and has_num:
        key = next(m for m in moduli if m in src)
        raise src.error(key, "give either the materials (tip, surface) or the moduli "
                        f"({', '.join(moduli)}), not both")
    if "surface_radius" in src:
        R2 = src.number("surface_radius", positive=True, allow_inf=True)
    else:
        R2 = face.radius if isinstance(face, Arc) else math.inf
    R = effective_radius(tip_radius, R2)
    if has_num:
        E_star = src.number("E_star", positive=True)
        G_star = src.number("G_star", positive=True) if law_name == "hertz_walton" else None
    else:
        tip, surface = src.material("tip"), src.material("surface")
        E_star = effective_modulus(tip, surface)
        G_star = effective_shear_modulus(tip, surface)
    if law_name == "hertz_linear":
        return HertzLinearContact(E_star, R, src.number("kt", positive=True), mu)
    return HertzWaltonContact(E_star, G_star, R, mu)
