"""Grasp sources of the planar syntheses: ``(object, contacts)``, rebuilt grasps, memoized builds.

:func:`grasp_setup` turns a built :class:`~asymdesign.grasp.planar.PlanarGrasp` back into its
object, contacts and build options; :func:`grasp_source` accepts either form;
:class:`GraspBuilder` memoizes grasp builds (a failure is remembered as its message). Shared by
:mod:`asymdesign.grasp.preload` and :mod:`asymdesign.grasp.synthesis`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..criteria import check_method as check_criterion
from ..errors import ModelError
from .contact import HertzLinearContact, HertzWaltonContact, LinearContact
from .geometry import Arc, FingerContact, GraspObject, Segment
from .planar import PlanarGrasp

__all__ = ["GraspBuilder", "GraspSource", "check_method", "grasp_setup", "grasp_source",
           "normal_force"]

_LAWS = {cls.kind: cls for cls in (LinearContact, HertzLinearContact, HertzWaltonContact)}

GraspSource = Any  # (GraspObject, contacts) | PlanarGrasp | Callable[[float], PlanarGrasp]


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


def grasp_source(source: GraspSource) -> tuple[GraspObject, tuple[FingerContact, ...], dict]:
    """``(object, contacts, build options)`` of ``(GraspObject, contacts)`` or a built grasp."""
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


def normal_force(c: FingerContact) -> float:
    """The contact's normal preload: ``force``, or the law's force at its ``approach``."""
    if c.force is not None:
        return float(c.force)
    return float(c.law.normal_force(float(c.approach)))


def check_method(method: str) -> None:
    """``ValueError`` unless ``method`` is a registered criterion (not ``"best"``)."""
    check_criterion(method, allow_best=False)


class GraspBuilder:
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
