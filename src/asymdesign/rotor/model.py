"""A rotor model that does not depend on any rotordynamics library (docs/theory.md, "Rotors").

``M(speed) p'' + (C(speed) + speed G) p' + K(speed) p = 0`` with ``speed`` the spin speed in
rad/s, ``M`` the mass, ``C`` the damping (bearings, seals; symmetric or not), ``K`` the
stiffness (cross-coupled bearings and seals make it nonsymmetric) and ``G = -G^T`` the
gyroscopic matrix per unit speed. The bearing coefficients may depend on the speed: ``mass``,
``damping`` and ``stiffness`` are matrices or functions of the speed. The degrees of freedom are
labelled ``"node<N>.<direction>"`` (``x``, ``y``, ``alpha``, ``beta`` for the lateral motion;
``z`` and ``theta`` for the axial and torsional motion of a 6-dof model), which is how a station
is found for a cross-coupled stiffness (:meth:`RotorModel.cross_coupling`).

Positive speed spins the rotor from ``x`` toward ``y``: a forward whirl goes the same way
(ROSS's convention), and a cross-coupled stiffness ``kxy = q``, ``kyx = -q`` with ``q > 0``
(API 684) destabilizes the forward modes.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..design.family import square_matrix
from ..errors import ModelError
from ..system import System

__all__ = ["LATERAL", "RotorModel", "jeffcott_rotor", "rigid_rotor"]

#: The directions of the lateral motion (kept by ``from_ross(..., dofs="lateral")``).
LATERAL = ("x", "y", "alpha", "beta")
_LABEL = re.compile(r"^node(\d+)\.([A-Za-z_]+)$")

MatrixOrFunction = Any  # an (n, n) array, or speed -> (n, n) array


def check_speed(speed: Any) -> float:
    """The speed as a float; ModelError unless finite and ``>= 0`` (rad/s)."""
    try:
        w = float(speed)
    except (TypeError, ValueError):
        raise ModelError(f"speed must be a number in rad/s (got {speed!r})") from None
    if not math.isfinite(w) or w < 0.0:
        raise ModelError(f"speed must be finite and >= 0 rad/s (got {w:g})")
    return w


@dataclass(frozen=True)
class RotorModel:
    """A rotor: matrices (or functions of the speed) and labelled degrees of freedom.

    Parameters
    ----------
    mass, damping, stiffness : array_like or callable
        ``M``, ``C``, ``K``: an ``(n, n)`` matrix, or a function ``speed -> (n, n)`` matrix
        (speed-dependent bearing coefficients; called with the speed in rad/s).
    gyroscopic : array_like
        ``G``, skew-symmetric, per unit speed: the damping at speed ``w`` is ``C(w) + w G``.
    dofs : sequence of str
        One label ``"node<N>.<direction>"`` per degree of freedom.
    name : str
    source : str
        Where the model came from (``"jeffcott"``, ``"ross:rotor_example"``, ...).
    """

    mass: MatrixOrFunction = field(repr=False)
    damping: MatrixOrFunction = field(repr=False)
    stiffness: MatrixOrFunction = field(repr=False)
    gyroscopic: np.ndarray = field(repr=False)
    dofs: tuple[str, ...]
    name: str = "rotor"
    source: str = "matrices"

    def __post_init__(self) -> None:
        dofs = tuple(str(d) for d in self.dofs)
        n = len(dofs)
        if n == 0:
            raise ModelError("a rotor needs at least one degree of freedom")
        for d in dofs:
            if not _LABEL.match(d):
                raise ModelError(f"dof label {d!r} must read 'node<N>.<direction>', e.g. "
                                 "'node3.x'")
        if len(set(dofs)) != n:
            raise ModelError("dof labels must be distinct")
        G = square_matrix("G (gyroscopic)", self.gyroscopic, n)
        scale = float(np.max(np.abs(G))) if G.size else 0.0
        if np.max(np.abs(G + G.T), initial=0.0) > 1e-12 * scale:
            raise ModelError("G (gyroscopic) must be skew-symmetric (G = -G^T)")
        set_ = object.__setattr__
        set_(self, "dofs", dofs)
        set_(self, "gyroscopic", G)
        for attr, label in (("mass", "M"), ("damping", "C"), ("stiffness", "K")):
            value = getattr(self, attr)
            if not callable(value):
                set_(self, attr, square_matrix(label, value, n))

    # ------------------------------------------------------------------ matrices at a speed
    @property
    def n(self) -> int:
        """Number of degrees of freedom."""
        return len(self.dofs)

    def _at(self, attr: str, label: str, speed: Any) -> np.ndarray:
        w = check_speed(speed)
        value = getattr(self, attr)
        if not callable(value):
            return value
        try:
            out = value(w)
        except ModelError:
            raise
        except Exception as exc:  # a library's error at this speed, named
            raise ModelError(f"{label}({w:g} rad/s) failed: {exc}") from None
        return square_matrix(f"{label}({w:g} rad/s)", out, self.n)

    def M(self, speed: float = 0.0) -> np.ndarray:
        """The mass matrix at ``speed`` (rad/s)."""
        return self._at("mass", "M", speed)

    def C(self, speed: float = 0.0) -> np.ndarray:
        """The damping matrix (without the gyroscopic part) at ``speed``."""
        return self._at("damping", "C", speed)

    def K(self, speed: float = 0.0) -> np.ndarray:
        """The stiffness matrix at ``speed``."""
        return self._at("stiffness", "K", speed)

    @property
    def G(self) -> np.ndarray:
        """The gyroscopic matrix per unit speed."""
        return self.gyroscopic

    def matrices(self, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``M(w)``, ``C(w) + w G``, ``K(w)``: the system's matrices at speed ``w``."""
        w = check_speed(speed)
        return self.M(w), self.C(w) + w * self.gyroscopic, self.K(w)

    def system(self, speed: float, *, q: float = 0.0, node: int | None = None) -> System:
        """The :class:`~asymdesign.System` at ``speed`` (rad/s), with a cross-coupled stiffness
        ``q`` at ``node`` when given (:meth:`cross_coupling`).

        Raises
        ------
        ModelError
            Negative or non-finite speed; an unknown node; a matrix the library refuses.
        """
        M, D, K = self.matrices(speed)
        label = f"{self.name} at {check_speed(speed):g} rad/s"
        if node is not None and q != 0.0:
            K = K + float(q) * self.cross_coupling(node)
            label += f", q = {float(q):g} N/m at node {node}"
        return System(M, D, K, name=label)

    # ------------------------------------------------------------------ degrees of freedom
    @property
    def nodes(self) -> tuple[int, ...]:
        """The node (station) numbers, sorted."""
        return tuple(sorted({int(_LABEL.match(d).group(1)) for d in self.dofs}))

    def index(self, label: str) -> int:
        """Position of the dof ``label``; ModelError naming the known ones otherwise."""
        try:
            return self.dofs.index(label)
        except ValueError:
            raise ModelError(f"unknown dof {label!r} (the rotor has {self.n} dofs: "
                             f"{', '.join(self.dofs[:8])}{', ...' if self.n > 8 else ''})"
                             ) from None

    def node_dofs(self, node: int) -> tuple[int, int]:
        """Positions of ``node<N>.x`` and ``node<N>.y``; ModelError for an unknown node."""
        if isinstance(node, bool) or not isinstance(node, (int, np.integer)):
            raise ModelError(f"node must be an integer (got {node!r})")
        if int(node) not in self.nodes:
            raise ModelError(f"unknown node {node} (the rotor's nodes: "
                             f"{', '.join(map(str, self.nodes))})")
        return self.index(f"node{int(node)}.x"), self.index(f"node{int(node)}.y")

    def cross_coupling(self, node: int) -> np.ndarray:
        """``N_s``: the cross-coupled stiffness pattern of unit ``q`` at ``node``.

        ``N[x, y] = 1``, ``N[y, x] = -1`` on the node's ``x``, ``y`` dofs, zero elsewhere: the
        stiffness ``K + q N_s`` is that of a ROSS bearing with ``kxy = q``, ``kyx = -q`` (the
        API 684 Level I convention), which drives the forward modes (whirl from ``x`` toward
        ``y``) toward instability for ``q > 0``.
        """
        ix, iy = self.node_dofs(node)
        N = np.zeros((self.n, self.n))
        N[ix, iy], N[iy, ix] = 1.0, -1.0
        N.setflags(write=False)
        return N

    def whirl_pairs(self, kind: str = "displacement") -> list[tuple[int, int]]:
        """``(i, j)`` per node for the whirl: the node's ``x``, ``y`` dofs
        (``"displacement"``), or its ``beta``, ``alpha`` dofs (``"slope"``: the slopes
        ``x' = beta``, ``y' = -alpha`` in ROSS's sign convention, so the orbit of
        ``(v_beta, -v_alpha)`` whirls with the shaft's)."""
        a, b = ("x", "y") if kind == "displacement" else ("beta", "alpha")
        pairs = []
        for nd in self.nodes:
            la, lb = f"node{nd}.{a}", f"node{nd}.{b}"
            if la in self.dofs and lb in self.dofs:
                pairs.append((self.dofs.index(la), self.dofs.index(lb)))
        return pairs

    def to_dict(self) -> dict[str, Any]:
        """Name, source, ``n`` and the dof labels (the matrices are not written)."""
        return {"name": self.name, "source": self.source, "n": self.n, "dofs": list(self.dofs),
                "nodes": list(self.nodes), "speed_unit": "rad/s"}


# ---------------------------------------------------------------------------------------------
# built-in models (no rotordynamics library needed)
# ---------------------------------------------------------------------------------------------
_J = np.array([[0.0, 1.0], [-1.0, 0.0]])


def jeffcott_rotor(m: float = 1.0, k: float = 1.0, c_ext: float = 0.0, c_int: float = 0.0, *,
                   g: float = 0.0, name: str = "jeffcott") -> RotorModel:
    """The Jeffcott rotor: a point mass ``m`` on a massless isotropic shaft of stiffness ``k``,
    damping ``c_ext`` (non-rotating) and ``c_int`` (rotating, internal), one node with dofs
    ``node0.x``, ``node0.y``.

    Internal damping acts on the velocity seen from the shaft, ``-c_int (z' - i w z)`` in
    complex notation ``z = x + i y``, so the stiffness carries the circulatory term
    ``w c_int [[0, 1], [-1, 0]]``: ``K(w) = k I + w c_int J``, ``C = (c_ext + c_int) I``.
    Classically stable iff ``w < (1 + c_ext / c_int) sqrt(k / m)`` (docs/theory.md, "Rotors").
    ``g`` adds a gyroscopic matrix ``g J`` per unit speed (not physical for a point mass: a test
    of the closed forms with ``G != 0``).
    """
    for nm, v, pos in (("m", m, True), ("k", k, True), ("c_ext", c_ext, False),
                       ("c_int", c_int, False)):
        if not math.isfinite(v) or (v <= 0 if pos else v < 0):
            raise ModelError(f"{nm} must be {'positive' if pos else '>= 0'} (got {v!r})")
    I2 = np.eye(2)

    def stiffness(w: float) -> np.ndarray:
        return k * I2 + w * c_int * _J

    return RotorModel(m * I2, (c_ext + c_int) * I2, stiffness if c_int else k * I2,
                      g * _J, ("node0.x", "node0.y"), name=name, source="jeffcott")


def rigid_rotor(m: float, Id: float, Ip: float, bearings: Sequence[tuple[float, float, float]],
                *, name: str = "rigid rotor") -> RotorModel:
    """A rigid rotor (a disk: mass ``m``, diametral and polar moments ``Id``, ``Ip``) on
    isotropic bearings ``(a, k, c)`` at axial positions ``a`` from its centre: dofs
    ``node0.x``, ``node0.y``, ``node0.alpha``, ``node0.beta`` (rotations about ``x``, ``y``).

    The gyroscopic matrix follows ROSS's disk element: ``G[alpha, beta] = Ip``,
    ``G[beta, alpha] = -Ip``. A bearing at ``a`` moves the shaft by ``x + a beta`` and
    ``y - a alpha`` (ROSS's sign of the rotations).
    """
    if not (m > 0 and Id > 0 and Ip >= 0):
        raise ModelError("need m > 0, Id > 0 and Ip >= 0")
    K, C = np.zeros((4, 4)), np.zeros((4, 4))
    for a, kb, cb in bearings:
        Tx = np.array([1.0, 0.0, 0.0, a])      # x + a beta
        Ty = np.array([0.0, 1.0, -a, 0.0])     # y - a alpha
        K += kb * (np.outer(Tx, Tx) + np.outer(Ty, Ty))
        C += cb * (np.outer(Tx, Tx) + np.outer(Ty, Ty))
    G = np.zeros((4, 4))
    G[2, 3], G[3, 2] = Ip, -Ip
    return RotorModel(np.diag([m, m, Id, Id]), C, K, G,
                      ("node0.x", "node0.y", "node0.alpha", "node0.beta"), name=name,
                      source="rigid")

