"""Affine design families ``Kp(x) = K0 + sum_i x_i K_i`` with fixed ``M`` and, optionally, an
affine damping ``Kd(x) = Kd + sum_i x_i D_i`` (docs/theory.md, "Convexity of the certified set";
docs/theory.md, "Proofs over parameter sets").

Convexity theorem: with ``M`` and ``Kd`` fixed and ``Kp`` affine in ``x``, the margins
``beta*sqrt(alpha(x)) - gamma(x)`` and ``sqrt(alpha(x)) - gamma_d(x)`` are concave in ``x``
(``sqrt`` of the concave ``lambda_min`` minus a convex norm), so the certified set of ``x`` is
convex and a polytope is certified once its vertices are. That theorem needs a fixed ``Kd``: the
conic designs, ``exact_optimum`` and ``certify_polytope`` refuse a family whose damping directions
``D_i`` are not all zero (:meth:`AffineFamily.require_fixed_damping`). The Lyapunov proofs over
parameter sets (:mod:`asymdesign.proofs.sets`) accept them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..criteria import InputUncertainty
from ..errors import ModelError
from ..proofs.sets import affine_parts
from ..symbolic.parametric import ParametricSystem
from ..system import System

__all__ = ["AffineFamily", "LinearConstraints", "affine_parts", "damping_formation_errors",
           "formation_error", "square_matrix"]

_EPS = float(np.finfo(np.float64).eps)
_TINY = float(np.finfo(np.float64).smallest_subnormal)


def _abs_norm(X: np.ndarray) -> float:
    """``(||X||_1 + ||X||_inf) / 2`` (column and row sums of ``|X|``)."""
    A = np.abs(np.asarray(X, dtype=np.float64))
    return 0.5 * (float(A.sum(axis=0).max(initial=0.0)) + float(A.sum(axis=1).max(initial=0.0)))


def formation_error(X0: np.ndarray, X: Sequence[np.ndarray], coef: Sequence[float]) -> float:
    """Rounding bound of ``X0 + sum_i c_i X_i`` formed in float64 (``0`` without terms).

    Every entry is an inner product of ``(1, c_1, ..., c_k)`` with ``k + 1`` entries; formed in
    any order, with or without fused multiply-adds, its error is at most
    ``gamma_{k+1} (|X0| + sum_i |c_i| |X_i|)`` entrywise (``gamma_m = m u / (1 - m u)``,
    ``u = eps/2``), plus ``k`` halves of the smallest subnormal for products that underflow.
    An error ``E`` dominated entrywise by ``G >= 0`` has ``||sym E||_1``, ``||skew E||_1`` and
    ``||E||_2`` all at most ``(||G||_1 + ||G||_inf) / 2`` (the symmetric and skew parts of a
    nonsymmetric ``E`` take row sums as well as column sums).

    Parameters
    ----------
    X0 : ndarray
        The offset (exact: it is the user's matrix).
    X : sequence of ndarray
        The directions.
    coef : sequence of float
        The coefficients ``c_i``.

    Returns
    -------
    float
        ``max(4, k + 2) eps (a(X0) + sum_i |c_i| a(X_i)) + n k tiny`` with
        ``a(X) = (||X||_1 + ||X||_inf) / 2``: ``max(4, k + 2) eps`` is at least twice
        ``gamma_{k+1}``, which also covers the rounding of the bound itself. ``0.0`` when there
        are no terms (``X0`` is used as given).
    """
    coef = [float(c) for c in np.atleast_1d(np.asarray(coef, dtype=np.float64))]
    if len(coef) != len(X):
        raise ModelError(f"{len(coef)} coefficient(s) for {len(X)} direction(s)")
    k = len(coef)
    if k == 0:
        return 0.0
    bound = _abs_norm(X0) + sum(abs(c) * _abs_norm(Xi) for c, Xi in zip(coef, X, strict=True))
    n = np.shape(X0)[0]
    return max(4.0, k + 2.0) * _EPS * bound + n * k * _TINY


def damping_formation_errors(family: Any, X: Any) -> np.ndarray:
    """:func:`formation_error` of ``Kd + sum_i x_i D_i`` at many points (rows of ``X``) at once:
    the same bound, ``max(4, k + 2) eps (a(Kd) + sum_i |x_i| a(D_i)) + n k tiny``."""
    X = np.asarray(X, dtype=np.float64).reshape(-1, len(family.D))
    k = X.shape[1]
    if k == 0:
        return np.zeros(X.shape[0])
    a = np.array([_abs_norm(Di) for Di in family.D])
    return (max(4.0, k + 2.0) * _EPS * (_abs_norm(family.Kd) + np.abs(X) @ a)
            + np.shape(family.Kd)[0] * k * _TINY)


def square_matrix(name: str, X: Any, n: int | None = None) -> np.ndarray:
    """``X`` as a read-only float64 square matrix (of shape ``(n, n)`` when ``n`` is given),
    or ``ModelError`` naming ``name``: not numeric, not square, wrong shape, not finite."""
    try:
        A = np.array(X, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{name} is not a numeric matrix ({exc})") from None
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ModelError(f"{name} must be a square matrix (got shape {A.shape})")
    if n is not None and A.shape != (n, n):
        raise ModelError(f"{name} has shape {A.shape}, expected {(n, n)}")
    if not np.all(np.isfinite(A)):
        raise ModelError(f"{name} contains NaN or infinite entries")
    A.setflags(write=False)
    return A


@dataclass(frozen=True)
class AffineFamily:
    """``M p'' + (Kd + sum_i x_i D_i) p' + (K0 + sum_i x_i K_i) p = 0`` with fixed ``M``.

    Parameters
    ----------
    M, Kd : array_like
        Fixed mass and the damping at ``x = 0`` (validated as a :class:`System` with
        ``Kp = K0``; when the damping varies, ``Kd`` need only be a finite square matrix, and
        ``Kd(x)`` is validated where a :class:`System` is built, :meth:`at`).
    K0 : array_like
        Stiffness at ``x = 0``.
    K : sequence of array_like
        Directions ``K_i``, one per design variable.
    names : sequence of str, optional
        Variable names (default ``x0, x1, ...``).
    D : sequence of array_like, optional
        Damping directions ``D_i``, one per design variable (default all zero: fixed ``Kd``).
        Only the Lyapunov proofs over parameter sets use them; the convexity-based designs
        refuse a varying damping (:meth:`require_fixed_damping`).
    """

    M: np.ndarray
    Kd: np.ndarray
    K0: np.ndarray
    K: tuple[np.ndarray, ...]
    names: tuple[str, ...] = field(default=())
    D: tuple[np.ndarray, ...] = field(default=())

    def __init__(self, M: Any, Kd: Any, K0: Any, K: Sequence[Any],
                 names: Sequence[str] | None = None, D: Sequence[Any] | None = None) -> None:
        try:
            fixed = D is None or not any(np.any(np.asarray(Di, dtype=np.float64) != 0.0)
                                         for Di in D)
        except (TypeError, ValueError):
            fixed = False  # _matrix names the bad D_i below
        if fixed:
            base = System(M, Kd, K0)  # validates M (SPD), Kd (PSD symmetric part), shapes
        else:
            # a varying damping: Kd is Kd(0), which need not be a point of the family's domain
            # (Kd = d I with d > 0 in a box): M and the shapes are validated, Kd(x) at each
            # System built by at(x)
            base = System(M, M, K0)
        n = base.n
        dirs = tuple(square_matrix(f"K[{i}]", Ki, n) for i, Ki in enumerate(K))
        if not dirs:
            raise ModelError("an affine family needs at least one direction K_i")
        names = tuple(names) if names is not None else tuple(f"x{i}" for i in range(len(dirs)))
        if len(names) != len(dirs):
            raise ModelError(f"{len(names)} name(s) for {len(dirs)} direction(s)")
        if D is None:
            zero = np.zeros((n, n))
            zero.setflags(write=False)
            damp = (zero,) * len(dirs)
        else:
            damp = tuple(square_matrix(f"D[{i}]", Di, n) for i, Di in enumerate(D))
            if len(damp) != len(dirs):
                raise ModelError(f"{len(damp)} damping direction(s) D for {len(dirs)} "
                                 "design variable(s): give one D_i per variable")
        set_ = object.__setattr__
        # M and Kd as entered (a skew part within the symmetry tolerance is charged by every
        # certificate of the family's systems, not dropped)
        set_(self, "M", np.asarray(base.entered("M")))
        set_(self, "Kd", np.asarray(base.entered("Kd")) if fixed else square_matrix("Kd", Kd, n))
        set_(self, "K0", np.asarray(base.Kp))
        set_(self, "K", dirs)
        set_(self, "names", names)
        set_(self, "D", damp)

    @property
    def n(self) -> int:
        return self.M.shape[0]

    @property
    def dim(self) -> int:
        """Number of design variables."""
        return len(self.K)

    @property
    def varying_damping(self) -> bool:
        """Some damping direction ``D_i`` is nonzero."""
        return any(bool(np.any(Di != 0.0)) for Di in self.D)

    def require_fixed_damping(self, what: str) -> None:
        """ModelError when ``Kd`` varies: ``what`` relies on the convexity theorem.

        The margins of the criteria are concave in ``x`` only for a fixed ``Kd``
        (docs/theory.md, "Convexity of the certified set"), so a varying damping must not be
        silently dropped.
        """
        if self.varying_damping:
            bad = [nm for nm, Di in zip(self.names, self.D, strict=True) if np.any(Di != 0.0)]
            raise ModelError(
                f"{what}: Kd depends on the design variable(s) {', '.join(bad)} (nonzero damping "
                "directions D), but the convexity theorem needs fixed M and Kd; use "
                "asymdesign.proofs.certify_interval or certify_box for such a family")

    def damping(self, x: Sequence[float]) -> np.ndarray:
        """``Kd + sum_i x_i D_i`` (``Kd`` itself when the damping is fixed)."""
        x = self._x(x)
        if not self.varying_damping:
            return self.Kd
        return self.Kd + sum((xi * Di for xi, Di in zip(x, self.D, strict=True)),
                             np.zeros_like(self.Kd))

    def Kp(self, x: Sequence[float]) -> np.ndarray:
        """``K0 + sum_i x_i K_i``."""
        x = self._x(x)
        return self.K0 + sum((xi * Ki for xi, Ki in zip(x, self.K, strict=True)),
                             np.zeros_like(self.K0))

    def at(self, x: Sequence[float]) -> System:
        """The numeric system at ``x``."""
        x = self._x(x)
        label = ", ".join(f"{nm}={v:g}" for nm, v in zip(self.names, x, strict=True))
        return System(self.M, self.damping(x), self.Kp(x), name=f"family({label})")

    __call__ = at

    def input_error(self, x: Sequence[float]) -> InputUncertainty:
        """Rounding bound of ``Kp(x) = K0 + sum_i x_i K_i`` formed in floating point.

        :func:`formation_error` for ``Ks`` and ``Ka``: the sum can cancel, so its rounding is an
        error of the certified matrix that the certificate must cover. ``M`` is used as given;
        ``Kd`` too when the damping is fixed, else ``Kd + sum_i x_i D_i`` is charged the same
        way (its skew part as a gyroscopic error when the damping is not exactly symmetric,
        :attr:`skew_damping`).
        """
        x = self._x(x)
        e = formation_error(self.K0, self.K, x)
        e_d = formation_error(self.Kd, self.D, x) if self.varying_damping else 0.0
        return InputUncertainty(Ks=e, Kd=e_d, Ka=e, G=e_d if self.skew_damping else 0.0)

    @property
    def skew_damping(self) -> bool:
        """``Kd`` or some ``D_i`` is not exactly symmetric (a gyroscopic part, or a skew part
        within the symmetry tolerance): the rounding of forming ``Kd(x)`` then has a skew part
        too, which :meth:`input_error` charges as a gyroscopic error ``G`` (an exactly
        symmetric sum has an exactly symmetric rounding error: the same operations on the same
        operands)."""
        return any(not np.array_equal(X, X.T) for X in (self.Kd, *self.D))

    def formation_errors(self, X: Any) -> np.ndarray:
        """:meth:`input_error`'s ``Ks``/``Ka`` bound at many points at once (the stiffness
        only: a varying damping's bound is :meth:`input_error`'s ``Kd``).

        Parameters
        ----------
        X : array_like, shape (k, dim)
            One point per row.

        Returns
        -------
        ndarray, shape (k,)
            :func:`formation_error` of ``K0 + sum_i x_i K_i`` at each point (the bound on the
            errors of ``Ks`` and ``Ka``).
        """
        X = np.asarray(X, dtype=np.float64).reshape(-1, self.dim)
        a0 = _abs_norm(self.K0)
        a = np.array([_abs_norm(Ki) for Ki in self.K])
        k = self.dim
        return max(4.0, k + 2.0) * _EPS * (a0 + np.abs(X) @ a) + self.n * k * _TINY

    def _x(self, x: Sequence[float]) -> np.ndarray:
        arr = np.atleast_1d(np.asarray(x, dtype=np.float64))
        if arr.shape != (self.dim,):
            raise ModelError(f"expected {self.dim} design variable(s), got shape {arr.shape}")
        return arr

    @classmethod
    def from_parametric(cls, psys: ParametricSystem) -> AffineFamily:
        """The affine family of a parametric system whose ``M`` is constant and whose ``Kd``,
        ``Kp`` are affine in the parameters; ``ModelError`` naming the matrix (and the entry)
        otherwise. A ``Kd`` that depends on the parameters gives nonzero damping directions
        ``D``, which the convexity-based designs refuse (:meth:`require_fixed_damping`)."""
        if psys.M.free_symbols:
            dep = sorted(str(s) for s in psys.M.free_symbols)
            raise ModelError(
                f"M depends on the parameters ({', '.join(dep)}): an affine family needs a "
                "fixed M (and the convexity theorem needs fixed M and Kd)"
            )
        K0, K = affine_parts(psys.Kp, psys.params, "Kp")
        Kd0, D = affine_parts(psys.Kd, psys.params, "Kd")
        M = np.array(psys.M.evalf(), dtype=np.float64)
        return cls(M, Kd0, K0, K, [p.name for p in psys.params], D=D)


def _bound(v: Any, fill: float) -> np.ndarray | None:
    """Float bounds with ``None``/``nan`` entries read as unbounded (``fill = -inf/+inf``)."""
    if v is None:
        return None
    arr = np.array([fill if e is None else e for e in np.atleast_1d(np.asarray(v, dtype=object))],
                   dtype=np.float64)
    return np.where(np.isnan(arr), fill, arr)


@dataclass(frozen=True)
class LinearConstraints:
    """``A x <= b`` and bounds ``lower <= x <= upper`` (``None``/``nan``/``inf``: unbounded).

    Inputs are normalized to float arrays on construction.
    """

    A: np.ndarray | None = None
    b: np.ndarray | None = None
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.A is not None:
            set_(self, "A", np.atleast_2d(np.asarray(self.A, dtype=np.float64)))
        if self.b is not None:
            set_(self, "b", np.atleast_1d(np.asarray(self.b, dtype=np.float64)))
        set_(self, "lower", _bound(self.lower, -np.inf))
        set_(self, "upper", _bound(self.upper, np.inf))

    @classmethod
    def box(cls, lower: Sequence[float | None] | None,
            upper: Sequence[float | None] | None) -> LinearConstraints:
        """Bounds only; ``None`` entries are unbounded."""
        return cls(None, None, lower, upper)

    def check(self, dim: int) -> None:
        """Validate shapes against ``dim`` variables (ModelError otherwise)."""
        if (self.A is None) != (self.b is None):
            raise ModelError("constraints need both A and b (A x <= b)")
        if self.A is not None:
            A, b = np.atleast_2d(self.A), np.atleast_1d(self.b)
            if A.shape[1] != dim or A.shape[0] != b.shape[0]:
                raise ModelError(
                    f"A has shape {A.shape} and b {b.shape}; expected (m, {dim}) and (m,)")
        for name, v in (("lower", self.lower), ("upper", self.upper)):
            if v is not None and np.shape(v) != (dim,):
                raise ModelError(f"{name} bounds have shape {np.shape(v)}, expected ({dim},)")
        if self.lower is not None and self.upper is not None and np.any(self.lower > self.upper):
            raise ModelError("lower bounds exceed upper bounds: the box is empty")

    def satisfied(self, x: np.ndarray, tol: float = 1e-9) -> bool:
        """All constraints hold to the tolerance ``tol`` relative to ``max(1, |rhs|)``."""
        x = np.asarray(x, dtype=np.float64)
        ok = True
        if self.A is not None:
            ok &= bool(np.all(self.A @ x <= self.b + tol * np.maximum(1.0, np.abs(self.b))))
        if self.lower is not None:
            lo = self.lower
            ok &= bool(np.all(x >= lo - tol * np.maximum(1.0, np.abs(np.nan_to_num(lo)))))
        if self.upper is not None:
            hi = self.upper
            ok &= bool(np.all(x <= hi + tol * np.maximum(1.0, np.abs(np.nan_to_num(hi)))))
        return ok
