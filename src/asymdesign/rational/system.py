"""The exact rational system ``M p'' + Kd p' + Kp p = 0`` (:class:`ExactSystem`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from ..criteria import Invariants, invariants
from ..errors import ModelError
from ..system import System
from .matrix import (
    RationalMatrix,
    format_fraction,
    is_rational_matrix,
    ldl_pivots,
    require_exact_symmetry,
    to_rational_matrix,
    transpose,
)

__all__ = ["ExactSystem", "as_exact_system"]


@dataclass(frozen=True)
class ExactSystem:
    """``M p'' + Kd p' + Kp p = 0`` with exact rational matrices.

    Parameters
    ----------
    M, Kd, Kp : matrix
        Anything :func:`to_rational_matrix` accepts; stored as tuples of ``Fraction`` rows.
        ``M`` must be *exactly* symmetric and positive definite (exact ``L D L^T``). ``Kd`` is
        any rational matrix whose exact symmetric part ``D = (Kd + Kd^T)/2`` is positive
        definite; its exact skew part ``G = (Kd - Kd^T)/2`` is the gyroscopic part
        (docs/theory.md, "Gyroscopic systems"; no tolerance: in exact arithmetic any skew part
        is one).
    name : str, optional
        Label carried into reports.

    Raises
    ------
    ModelError
        Naming the matrix: non-rational entries, wrong shapes, ``M`` not exactly symmetric,
        ``M`` or ``D`` not positive definite, e.g. ``"M is not positive definite (exact pivot
        -1/3 at row 2)"`` (rows 0-based).

    Notes
    -----
    ``Ks = (Kp + Kp^T)/2``, ``Ka = (Kp - Kp^T)/2``, ``D`` and ``G`` are exact. :meth:`from_system`
    converts each float of a :class:`~asymdesign.system.System` exactly (the float System's ``M``
    is stored exactly symmetrized, and so is a ``Kd`` whose skew part was within the symmetry
    tolerance; a gyroscopic ``Kd`` is taken as entered, ``D + G``).
    """

    M: RationalMatrix
    Kd: RationalMatrix
    Kp: RationalMatrix
    name: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        mats = {}
        for key in ("M", "Kd", "Kp"):
            val = getattr(self, key)
            mats[key] = val if is_rational_matrix(val) else to_rational_matrix(val, key)
        n = len(mats["M"])
        if n == 0:
            raise ModelError("M is empty: a system needs at least one degree of freedom")
        for key, A in mats.items():
            shape = (len(A), len(A[0]) if A else 0)
            if shape != (n, n):
                raise ModelError(f"{key} has shape {shape}, expected {(n, n)}")
        require_exact_symmetry(mats["M"], "M")
        damping = _part(mats["Kd"], 1)
        gyroscopic = damping != mats["Kd"]
        for key, A in (("M", mats["M"]), ("Kd", damping)):
            pivots = ldl_pivots(A)
            if len(pivots) < n or pivots[-1] <= 0:
                label = "the symmetric part D of Kd" if key == "Kd" and gyroscopic else key
                raise ModelError(f"{label} is not positive definite (exact pivot {pivots[-1]} "
                                 f"at row {len(pivots) - 1})")
        for key, A in mats.items():
            object.__setattr__(self, key, A)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_system(cls, system: System) -> ExactSystem:
        """The exact rational system equal to the float ``system`` (binary values, no rounding).

        A damping given as ``Kd`` and ``G`` apart is ``fl(Kd + G) + E`` exactly
        (:attr:`System.damping_rounding`, TwoSum), so the exact damping is ``Kd + G`` itself."""
        system = system.dense()
        Kd = to_rational_matrix(np.asarray(system.Kd), "Kd")
        E = system.damping_rounding
        if E is not None:
            Kd = tuple(tuple(x + y for x, y in zip(r, e, strict=True))
                       for r, e in zip(Kd, to_rational_matrix(np.asarray(E), "Kd"),
                                       strict=True))
        return cls(to_rational_matrix(np.asarray(system.M), "M"), Kd,
                   to_rational_matrix(np.asarray(system.Kp), "Kp"), name=system.name)

    # ------------------------------------------------------------------ derived matrices
    @property
    def n(self) -> int:
        """Number of degrees of freedom."""
        return len(self.M)

    @cached_property
    def Ks(self) -> RationalMatrix:
        """Exact symmetric part ``(Kp + Kp^T)/2``."""
        return _part(self.Kp, 1)

    @cached_property
    def Ka(self) -> RationalMatrix:
        """Exact skew part ``(Kp - Kp^T)/2``."""
        return _part(self.Kp, -1)

    @cached_property
    def D(self) -> RationalMatrix:
        """Exact symmetric part of the damping, ``(Kd + Kd^T)/2`` (``Kd`` itself when it is
        exactly symmetric)."""
        D = _part(self.Kd, 1)
        return self.Kd if D == self.Kd else D

    @cached_property
    def G(self) -> RationalMatrix:
        """Exact gyroscopic (skew) part of the damping, ``(Kd - Kd^T)/2``."""
        return _part(self.Kd, -1)

    @property
    def gyroscopic(self) -> bool:
        """True when ``Kd`` has a nonzero skew part ``G`` (exactly)."""
        return any(any(row) for row in self.G)

    @cached_property
    def float_invariants(self) -> Invariants | None:
        """Float invariants of the rounded system (used only to choose levels), or None."""
        try:
            return invariants(self.to_system())
        except (ModelError, ValueError, ArithmeticError, np.linalg.LinAlgError, RuntimeError):
            return None

    # ------------------------------------------------------------------ conversion
    def to_system(self) -> System:
        """The float :class:`System` with every entry rounded to the nearest float64."""
        def f(A: RationalMatrix) -> np.ndarray:
            return np.array([[float(x) for x in row] for row in A], dtype=np.float64)

        return System(f(self.M), f(self.Kd), f(self.Kp), name=self.name)

    def to_sympy(self) -> tuple[Any, Any, Any]:
        """``(M, Kd, Kp)`` as SymPy ``ImmutableMatrix`` of ``Rational``."""
        import sympy

        def s(A: RationalMatrix) -> Any:
            return sympy.ImmutableMatrix([[sympy.Rational(x.numerator, x.denominator) for x in row]
                                          for row in A])

        return s(self.M), s(self.Kd), s(self.Kp)

    def to_dict(self) -> dict[str, Any]:
        """Matrices as nested lists of ``"p/q"`` strings (round-trips through the constructor)."""
        out: dict[str, Any] = {k: [[format_fraction(x) for x in row] for row in getattr(self, k)]
                               for k in ("M", "Kd", "Kp")}
        if self.name is not None:
            out["name"] = self.name
        return out


def _part(A: RationalMatrix, sign: int) -> RationalMatrix:
    """``(A + sign A^T)/2`` exactly."""
    return tuple(tuple((x + sign * y) / 2 for x, y in zip(r, c, strict=True))
                 for r, c in zip(A, transpose(A), strict=True))


def as_exact_system(system: System | ExactSystem) -> ExactSystem:
    """``system`` itself if exact, else :meth:`ExactSystem.from_system` (exact binary values)."""
    if isinstance(system, ExactSystem):
        return system
    if isinstance(system, System):
        return ExactSystem.from_system(system)
    raise TypeError(f"expected a System or ExactSystem (got {type(system).__name__})")
