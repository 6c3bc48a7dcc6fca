"""Robust certificates on parameter polytopes (docs/theory.md, "Convexity of the certified set").

Convexity theorem: with ``M`` and ``Kd`` fixed and ``Kp(x) = K0 + sum_i x_i K_i`` affine, the
margins::

    Theorem 1:         m(x) = beta * sqrt(alpha(x)) - gamma(x)
    damping-weighted:  m(x) = sqrt(alpha(x)) - gamma_d(x)

are concave in ``x`` (``alpha = lambda_min(Ks~(x))`` is concave, ``sqrt`` concave and
nondecreasing, ``gamma``/``gamma_d`` are norms of affine matrices). A concave function attains its
minimum over a polytope ``conv{v_1, ..., v_N}`` at a vertex, so ``m(v_j) > 0`` for every vertex
proves ``m(x) > 0`` — asymptotic stability — on the whole polytope.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..criteria import Certificate, certify
from ..errors import ModelError
from ..symbolic.parametric import ParametricSystem
from .family import AffineFamily
from .forms import BEST_DESIGN_CRITERION

__all__ = ["RobustCertificate", "certify_polytope"]


@dataclass(frozen=True)
class RobustCertificate:
    """Verdict on every parameter of a polytope, from its vertices.

    Attributes
    ----------
    certified : bool
        True only when every vertex certificate is ``certified`` (then the whole convex hull is).
    method : str
        The single criterion used at every vertex.
    vertices : ndarray, shape (N, k)
    certificates : tuple of Certificate
        One per vertex, in order.
    worst_vertex : int
        Index of the vertex with the largest ratio (the first uncertified one when some fail).
    min_margin : float
        Smallest vertex margin: a lower bound of the margin on the whole polytope.
    max_ratio : float
        Largest vertex ratio.
    reason : str
    """

    certified: bool
    method: str
    vertices: np.ndarray
    certificates: tuple[Certificate, ...]
    worst_vertex: int
    min_margin: float
    max_ratio: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python fields (floats may be ``inf``; see ``asymdesign.files.dumps_json``)."""
        return {
            "certified": self.certified,
            "method": self.method,
            "vertices": np.asarray(self.vertices).tolist(),
            "certificates": [c.to_dict() for c in self.certificates],
            "worst_vertex": self.worst_vertex,
            "min_margin": self.min_margin,
            "max_ratio": self.max_ratio,
            "reason": self.reason,
        }


def _as_family(family: Any) -> AffineFamily:
    """An :class:`AffineFamily`, converting a ``ParametricSystem``; ``ModelError`` otherwise."""
    if isinstance(family, AffineFamily):
        return family
    if isinstance(family, ParametricSystem):
        return AffineFamily.from_parametric(family)  # ModelError: M/Kd vary, Kp not affine
    raise ModelError(
        f"certify_polytope needs an AffineFamily or a ParametricSystem (got "
        f"{type(family).__name__}): the vertex theorem needs fixed M and Kd and a stiffness Kp "
        "affine in the parameters; a general callable gives no such guarantee"
    )


def _vertices(vertices: Any, dim: int) -> np.ndarray:
    V = np.atleast_2d(np.asarray(vertices, dtype=np.float64))
    if dim == 1 and V.shape[0] == 1 and V.shape[1] != 1:
        V = V.T  # a flat list of scalar vertices
    if V.ndim != 2 or V.shape[1] != dim or V.shape[0] == 0:
        raise ModelError(f"vertices must have shape (N, {dim}) (got {np.shape(vertices)})")
    if not np.all(np.isfinite(V)):
        raise ModelError("vertices contain NaN or infinite entries")
    return V


def _reason(certs: Sequence[Certificate], worst: int, method: str) -> str:
    bad = [i for i, c in enumerate(certs) if not c.certified]
    if not bad:
        return (f"{method} certifies all {len(certs)} vertices (largest ratio "
                f"{certs[worst].ratio:.6g} at vertex {worst}); by concavity of the margin every "
                "point of their convex hull is certified")
    c = certs[bad[0]]
    kind = "inconclusive" if c.inconclusive else c.verdict
    return (f"vertex {bad[0]} is {kind} ({c.reason}); {len(bad)} of {len(certs)} vertices are "
            "not certified, so the polytope is not certified")


def certify_polytope(family: AffineFamily | ParametricSystem, vertices: Sequence[Sequence[float]],
                     *, method: str = "best") -> RobustCertificate:
    """Certify every parameter in ``conv(vertices)`` by certifying the vertices.

    Parameters
    ----------
    family : AffineFamily or ParametricSystem
        Fixed ``M``, ``Kd``; ``Kp`` affine in the parameters. A ``ParametricSystem`` is converted
        by :meth:`AffineFamily.from_parametric` (``ModelError`` when ``M`` or ``Kd`` depend on the
        parameters or ``Kp`` is not affine); anything else is refused with ``ModelError``.
    vertices : array_like, shape (N, k)
        Points whose convex hull is the polytope (extra interior points are harmless).
    method : {"best", "damping_weighted", "shapiro"}
        One criterion is used at every vertex (the argument needs a single concave margin).
        ``"best"`` uses ``"damping_weighted"``, which certifies whatever Theorem 1 certifies,
        also under rounding (docs/theory.md, "Certificates").

    Returns
    -------
    RobustCertificate
        ``certified`` only when every vertex is certified; an inconclusive vertex (within the
        rounding band) leaves the polytope not certified, and the reason says so.
    """
    fam = _as_family(family)
    fam.require_fixed_damping("certify_polytope")
    if fam.at(np.zeros(fam.dim)).gyroscopic:
        raise ModelError(
            "certify_polytope does not support gyroscopic damping yet: with a skew part G of Kd "
            "the criteria use alpha - delta min(gamma/beta, gamma_d), whose certified set need "
            "not be convex (the minimum of two convex functions), so certified vertices prove "
            "nothing about the polytope; use asymdesign.proofs.certify_box (Lyapunov proofs, "
            "any real Kd) instead")
    V = _vertices(vertices, fam.dim)
    used = BEST_DESIGN_CRITERION if method == "best" else method
    certs = tuple(certify(fam.at(v), used, input_error=fam.input_error(v)) for v in V)
    ratios = np.array([c.ratio for c in certs])
    failed = [i for i, c in enumerate(certs) if not c.certified]
    worst = failed[0] if failed else int(np.argmax(ratios))
    margin = min(c.margin for c in certs)
    return RobustCertificate(
        certified=not failed, method=used, vertices=V, certificates=certs, worst_vertex=worst,
        min_margin=float(margin), max_ratio=float(np.max(ratios)) if ratios.size else math.nan,
        reason=_reason(certs, worst, used))
