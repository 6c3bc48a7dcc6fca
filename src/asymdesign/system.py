"""The validated second-order system ``M p'' + Kd p' + Kp p = 0`` (docs/theory.md, "The problem").

``M`` (mass) must be symmetric positive definite. ``Kd`` (damping) is any real square matrix
whose symmetric part ``D = (Kd + Kd^T)/2`` is positive semidefinite (:data:`SEMIDEFINITE_RTOL`;
:attr:`System.damping_definite` tells whether it is definite); its skew part
``G = (Kd - Kd^T)/2`` is gyroscopic (docs/theory.md, "Gyroscopic systems"), and may also be given
apart (``System(M, Kd, Kp, G=G)``). ``Kp`` (stiffness) is any real square matrix with symmetric
part ``Ks = (Kp + Kp^T)/2`` and skew part ``Ka = (Kp - Kp^T)/2``. This is the general class
``M p'' + (D + G) p' + (Ks + N) p = 0`` with ``N = Ka``. Whitening by the Cholesky factor
``M = L L^T`` maps ``X`` to ``X~ = L^{-1} X L^{-T}`` with two triangular solves; no inverse and
no matrix square root is formed.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack

from .errors import ModelError

__all__ = ["SEMIDEFINITE_RTOL", "SYMMETRY_RTOL", "System", "as_dense", "congruence_solve",
           "semidefinite_tolerance"]

#: Default relative tolerance for the symmetry of ``M`` and ``Kd``, entrywise:
#: ``|A_ij - A_ji| <= SYMMETRY_RTOL * sqrt(|A_ii A_jj|)``. Within it the asymmetry is taken as
#: rounding: the matrix is stored symmetrized, and the certificates charge the removed skew
#: part as an input error (:attr:`System.removed_skew`), so they speak of the system as entered.
SYMMETRY_RTOL = 1e-10

#: Relative tolerance, per degree of freedom, of the semidefiniteness of ``Kd``: a ``Kd`` whose
#: Cholesky factorization fails is accepted as positive *semidefinite* when its smallest
#: eigenvalue is at least ``-n * SEMIDEFINITE_RTOL * ||Kd||_2`` (:func:`semidefinite_tolerance`).
#: A backward-stable symmetric eigensolver errs by a small multiple of ``n eps ||Kd||_2``, and
#: ``Kd`` assembled from rank-deficient parts (dampers at a few bearings, ``B D B^T``) rounds to
#: eigenvalues of that size on either side of 0; ``8 eps`` per degree of freedom covers both
#: with room, while a genuinely negative damping (``-1e-12 ||Kd||`` for ``n = 100``) is refused.
SEMIDEFINITE_RTOL = 8.0 * float(np.finfo(np.float64).eps)

_SPARSE_DENSE_PD_LIMIT = 2000  # sparse matrices up to this size are checked by dense Cholesky
#: ``System.to_state_space`` warns when it densifies a sparse system larger than this ...
STATE_SPACE_WARN_N = 1000
#: ... and refuses above this many degrees of freedom.
STATE_SPACE_SPARSE_LIMIT = 5000


def _as_matrix(name: str, value: Any) -> np.ndarray | sp.csr_matrix:
    """Convert user input to a float64 dense array or CSR matrix, checking type and finiteness."""
    if sp.issparse(value):
        if value.dtype.kind not in "iuf":
            raise ModelError(f"{name} must be real (got dtype {value.dtype})")
        mat = sp.csr_matrix(value, dtype=np.float64, copy=True)
        mat.sum_duplicates()
        if mat.ndim != 2:
            raise ModelError(f"{name} must be a 2-D matrix")
        if not np.all(np.isfinite(mat.data)):
            raise ModelError(f"{name} contains NaN or infinite entries")
        return mat
    try:
        arr = np.array(value)
    except (ValueError, TypeError) as exc:
        raise ModelError(f"{name} is not a rectangular numeric array ({exc})") from None
    if arr.dtype.kind == "b" or arr.dtype.kind not in "iuf":
        raise ModelError(f"{name} must contain real numbers (got dtype {arr.dtype})")
    arr = arr.astype(np.float64)
    if arr.ndim != 2:
        raise ModelError(f"{name} must be a 2-D matrix (got {arr.ndim} dimension(s))")
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ModelError(f"{name} contains NaN or infinite entries (first at index {bad})")
    arr.setflags(write=False)
    return arr


def _max_abs(A: np.ndarray | sp.csr_matrix) -> float:
    if sp.issparse(A):
        return float(abs(A).max()) if A.nnz else 0.0
    return float(np.max(np.abs(A))) if A.size else 0.0


def _skew_ratio(A: np.ndarray | sp.csr_matrix) -> float:
    """``max |A_ij - A_ji| / sqrt(|A_ii A_jj|)``: the relative size of the skew part of ``A``.

    The scale ``sqrt(|A_ii A_jj|)`` bounds ``|A_ij|`` for a positive definite matrix and is
    invariant under diagonal scaling, so a stiff, decoupled degree of freedom cannot hide a
    large skew (gyroscopic) part of the other entries. (Non-positive diagonals, e.g. a damping
    matrix with dampers at a few bearings only, are compared against ``max|A|``.)
    """
    diag = np.abs(A.diagonal()) if sp.issparse(A) else np.abs(np.diag(A))
    fallback = _max_abs(A) or 1.0
    d = np.sqrt(np.where(diag > 0, diag, fallback))
    skew = A - A.T
    if sp.issparse(A):
        scaled = sp.diags(1.0 / d) @ skew @ sp.diags(1.0 / d)
        return float(abs(scaled).max()) if scaled.nnz else 0.0
    scaled = skew / np.outer(d, d)
    return float(np.max(np.abs(scaled))) if scaled.size else 0.0


def _symmetrize(name: str, A: np.ndarray | sp.csr_matrix, rtol: float):
    """Check ``A`` symmetric entrywise, ``|A_ij - A_ji| <= rtol sqrt(|A_ii A_jj|)``
    (:func:`_skew_ratio`), and return ``(A + A^T)/2``."""
    worst = _skew_ratio(A)
    if worst > rtol:
        raise ModelError(
            f"{name} is not symmetric (max |{name}_ij - {name}_ji| / sqrt(|{name}_ii {name}_jj|) "
            f"= {worst:.3g} > tolerance {rtol:.3g})"
        )
    return _symmetric_part(A)


def _symmetric_part(A: np.ndarray | sp.csr_matrix):
    """``(A + A^T)/2`` (read-only when dense)."""
    if sp.issparse(A):
        return sp.csr_matrix(_half_sum(A, A.T))
    out = _half_sum(A, A.T)
    out.setflags(write=False)
    return out


def _check_gyroscopic(G: np.ndarray | sp.csr_matrix, rtol: float) -> None:
    """``G`` given apart must be skew-symmetric: ``|G_ij + G_ji| <= rtol max|G|``."""
    scale = _max_abs(G)
    if scale == 0.0:
        return
    sym = G + G.T
    worst = (float(abs(sym).max()) if sym.nnz else 0.0) if sp.issparse(sym) else \
        float(np.max(np.abs(sym)))
    if worst > rtol * scale:
        raise ModelError(f"G (the gyroscopic matrix) is not skew-symmetric (max |G_ij + G_ji| / "
                         f"max |G| = {worst / scale:.3g} > tolerance {rtol:.3g}); a symmetric "
                         "damping part belongs in Kd")


def _add_gyroscopic(Kd: np.ndarray | sp.csr_matrix, G: np.ndarray | sp.csr_matrix):
    """``S = fl(Kd + G)``, the damping matrix of the system, and its rounding ``E`` with
    ``Kd + G = S + E`` exactly (Knuth's TwoSum, exact in IEEE arithmetic with round to nearest
    unless an intermediate overflows; ``None`` when the sum was exact). ``ModelError`` when the
    sum overflows."""
    S = Kd + G
    data = S.data if sp.issparse(S) else S
    if not np.all(np.isfinite(data)):
        raise ModelError("Kd + G overflows the float64 range")
    with np.errstate(all="ignore"):
        bb = S - Kd
        E = (Kd - (S - bb)) + (G - bb)
    if sp.issparse(S):
        S, E = sp.csr_matrix(S), sp.csr_matrix(E)
        E.eliminate_zeros()
        has_error = bool(E.nnz)
        finite = np.all(np.isfinite(E.data))
    else:
        S, E = np.array(S, dtype=np.float64), np.array(E, dtype=np.float64)
        S.setflags(write=False)
        E.setflags(write=False)
        has_error = bool(np.any(E))
        finite = np.all(np.isfinite(E))
    if not finite:
        raise ModelError("Kd + G: the rounding of the sum is not representable (entries near "
                         "the float64 limit)")
    return S, (E if has_error else None)


def _half_sum(A, B):
    """``(A + B)/2`` without overflow: where ``A + B`` overflows, ``A/2 + B/2`` (one more
    rounding, only for entries beyond half the float range)."""
    with np.errstate(over="ignore", invalid="ignore"):
        out = (A + B) * 0.5
    data = out.data if sp.issparse(out) else out
    if np.all(np.isfinite(data)):
        return out
    return A * 0.5 + B * 0.5


def _skew_part(A: np.ndarray | sp.csr_matrix):
    """``(A - A^T)/2`` when it is nonzero (read-only), else ``None``."""
    if sp.issparse(A):
        skew = sp.csr_matrix((A - A.T) * 0.5)
        skew.eliminate_zeros()
        return skew if skew.nnz else None
    skew = 0.5 * (A - A.T)
    if not np.any(skew):
        return None
    skew.setflags(write=False)
    return skew


def _cholesky_lower(name: str, A: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of a dense SPD matrix, or ModelError naming ``name``."""
    try:
        L = la.cholesky(A, lower=True, check_finite=False)
    except la.LinAlgError:
        lam = float(la.eigvalsh(A, subset_by_index=[0, 0], check_finite=False)[0])
        raise ModelError(
            f"{name} is not positive definite (smallest eigenvalue {lam:.3g})"
        ) from None
    L.setflags(write=False)
    return L


def _check_sparse_pd(name: str, A: sp.csr_matrix) -> None:
    """Positive definiteness of a sparse symmetric matrix.

    Up to ``_SPARSE_DENSE_PD_LIMIT`` rows this is a dense Cholesky factorization. Above, a sparse
    LU with a symmetric fill-reducing permutation and no pivoting (SuperLU ``SymmetricMode``,
    ``diag_pivot_thresh=0``) computes ``P^T A P = L D L^T`` up to scaling; ``A`` is positive
    definite iff every pivot is positive (Sylvester's criterion on the leading minors of
    ``P^T A P``).
    """
    n = A.shape[0]
    if n <= _SPARSE_DENSE_PD_LIMIT:
        _cholesky_lower(name, A.toarray())
        return
    try:
        lu = spla.splu(
            sp.csc_matrix(A),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
    except RuntimeError:
        raise ModelError(f"{name} is not positive definite (singular factorization)") from None
    if not np.array_equal(lu.perm_r, lu.perm_c):
        raise ModelError(f"{name}: sparse positive-definiteness check failed (pivoting occurred)")
    pivots = lu.U.diagonal()
    if np.min(pivots) <= 0.0:
        worst = float(np.min(pivots))
        raise ModelError(f"{name} is not positive definite (non-positive pivot {worst:.3g})")


def semidefinite_tolerance(n: int, norm: float) -> float:
    """``n * SEMIDEFINITE_RTOL * norm``: how negative the smallest eigenvalue of an ``n x n``
    positive semidefinite matrix of 2-norm ``norm`` may come out in floating point."""
    return n * SEMIDEFINITE_RTOL * norm


def _damping_definite(A: np.ndarray | sp.csr_matrix,
                      label: str = "Kd") -> tuple[bool, np.ndarray | None]:
    """Whether the symmetric damping matrix ``A`` is positive definite (Cholesky, or the sparse
    pivot test above ``_SPARSE_DENSE_PD_LIMIT`` rows), ``False`` when it is only positive
    semidefinite (:data:`SEMIDEFINITE_RTOL`); ``ModelError`` naming ``Kd`` when it is neither.
    Also returns the (read-only) lower Cholesky factor of a dense definite ``A``, else ``None``.

    Dense (and sparse up to ``_SPARSE_DENSE_PD_LIMIT`` rows): ``A`` is semidefinite when its
    smallest eigenvalue (LAPACK ``syevd``) is ``>= -semidefinite_tolerance(n, ||A||_2)``. Larger
    sparse ``A``: when the pivots of ``A + tau I`` are positive (the ``L D L^T`` test of
    ``_check_sparse_pd``, Sylvester's criterion) with ``tau = semidefinite_tolerance(n,
    ||A||_1)`` (the 1-norm bounds ``||A||_2`` and is free), i.e. ``lambda_min(A) > -tau`` up to
    the rounding of the factorization.
    """
    n = A.shape[0]
    if not sp.issparse(A) or n <= _SPARSE_DENSE_PD_LIMIT:
        dense = as_dense(A)
        try:
            L = la.cholesky(dense, lower=True, check_finite=False)
        except la.LinAlgError:
            pass
        else:
            L.setflags(write=False)
            return True, (None if sp.issparse(A) else L)
        lam = la.eigvalsh(dense, check_finite=False)
        norm = float(np.max(np.abs(lam)))
        if float(lam[0]) >= -semidefinite_tolerance(n, norm):
            return False, None
        raise ModelError(f"{label} is not positive semidefinite (smallest eigenvalue "
                         f"{float(lam[0]):.3g}, below the tolerance "
                         f"-{semidefinite_tolerance(n, norm):.3g} of SEMIDEFINITE_RTOL)")
    try:
        _check_sparse_pd(label, A)
        return True, None
    except ModelError:
        pass
    norm = float(abs(A).sum(axis=0).max()) if A.nnz else 0.0
    if norm == 0.0:
        return False, None  # Kd = 0: no damping at all
    tau = semidefinite_tolerance(n, norm)
    try:
        _check_sparse_pd(label, sp.csr_matrix(A + tau * sp.eye(n, format="csr")))
    except ModelError as exc:
        detail = str(exc).partition("(")[2].rstrip(")") or "factorization failed"
        raise ModelError(f"{label} is not positive semidefinite ({label} + {tau:.3g} I, shifted "
                         f"by the tolerance of SEMIDEFINITE_RTOL, is not positive definite: "
                         f"{detail})") from None
    return False, None


class System:
    """An immutable second-order system ``M p'' + Kd p' + Kp p = 0``.

    Parameters
    ----------
    M : array_like or scipy.sparse matrix, shape (n, n)
        Mass matrix: symmetric (to relative tolerance ``symmetry_rtol``) and positive definite
        (checked by Cholesky). Stored exactly symmetrized.
    Kd : array_like or scipy.sparse matrix, shape (n, n)
        Damping matrix, any real square matrix whose symmetric part ``D = (Kd + Kd^T)/2`` is
        positive *semidefinite*: positive definite by Cholesky (:attr:`damping_definite`), or
        else with smallest eigenvalue ``>= -n SEMIDEFINITE_RTOL ||D||_2`` (damping at a few
        bearings only, or none). Its skew part ``G = (Kd - Kd^T)/2`` is gyroscopic
        (:attr:`G`). A skew part within the symmetry tolerance ``symmetry_rtol`` (entrywise,
        relative to ``sqrt(|Kd_ii Kd_jj|)``) is taken as rounding instead: ``Kd`` is then stored
        symmetrized and the certificates charge the removed part (:attr:`removed_skew`).
    Kp : array_like or scipy.sparse matrix, shape (n, n)
        Stiffness matrix, any real square matrix (``Ks`` need not be positive definite).
    G : array_like or scipy.sparse matrix, shape (n, n), optional
        A gyroscopic matrix given apart (skew-symmetric to ``symmetry_rtol`` relative to
        ``max|G|``); the damping matrix of the system is then ``fl(Kd + G)``, and
        :meth:`entered` returns that sum for ``"Kd"``. Its rounding is kept
        (:attr:`damping_rounding`) and charged by every certificate, so that they speak of
        ``Kd + G`` exactly.
    name : str, optional
        A label carried into reports.
    symmetry_rtol : float
        Relative symmetry tolerance for ``M`` and ``Kd``.

    Raises
    ------
    ModelError
        Naming the matrix and the reason: wrong shape, non-finite entries, non-symmetric ``M``,
        ``M`` not positive definite, the symmetric part of ``Kd`` not positive semidefinite,
        ``G`` not skew-symmetric. An indefinite ``Ks`` or a semidefinite damping is *not* an
        error: the criteria then report ``applicable = False`` (the exact references and the
        proofs still decide).

    Notes
    -----
    Dense inputs become read-only float64 arrays, sparse inputs CSR matrices (``is_sparse``).
    Derived quantities (``Ks``, ``Ka``, ``D``, ``G``, Cholesky factors) are computed once on
    first use.
    """

    __slots__ = ("_Kd", "_Kp", "_M", "_cache", "_n", "_sparse", "name")

    def __init__(
        self,
        M: Any,
        Kd: Any,
        Kp: Any,
        *,
        G: Any = None,
        name: str | None = None,
        symmetry_rtol: float = SYMMETRY_RTOL,
    ) -> None:
        given = (("M", M), ("Kd", Kd), ("Kp", Kp)) + ((("G", G),) if G is not None else ())
        mats = {key: _as_matrix(key, val) for key, val in given}
        n = mats["M"].shape[0]
        if n == 0:
            raise ModelError("M is empty: a system needs at least one degree of freedom")
        for key, mat in mats.items():
            if mat.shape[0] != mat.shape[1]:
                raise ModelError(f"{key} must be square (got shape {mat.shape})")
            if mat.shape != (n, n):
                raise ModelError(f"{key} has shape {mat.shape}, but M has shape {(n, n)}")
        sparse = any(sp.issparse(m) for m in mats.values())
        if sparse:
            mats = {k: (m if sp.issparse(m) else sp.csr_matrix(m)) for k, m in mats.items()}
        if "G" in mats:
            _check_gyroscopic(mats["G"], symmetry_rtol)
            mats["Kd"], sum_error = _add_gyroscopic(mats["Kd"], mats.pop("G"))
        else:
            sum_error = None
        cache: dict[str, Any] = {}
        if sum_error is not None:
            cache["damping_rounding"] = sum_error
        mats["M"] = self._store_symmetric(cache, "M", mats["M"], symmetry_rtol)
        entered_kd = mats["Kd"]
        if _skew_ratio(entered_kd) <= symmetry_rtol:
            mats["Kd"] = self._store_symmetric(cache, "Kd", entered_kd, symmetry_rtol)
            damping = mats["Kd"]
        else:  # a gyroscopic part: Kd is kept as entered, D = (Kd + Kd^T)/2, G = (Kd - Kd^T)/2
            damping = _symmetric_part(entered_kd)
            cache["D"] = damping
            cache["G"] = _skew_part(entered_kd)
        if sparse:
            _check_sparse_pd("M", mats["M"])
        else:
            cache["chol_M"] = _cholesky_lower("M", mats["M"])
        label = "Kd" if "G" not in cache else "the symmetric part D of Kd"
        definite, factor = _damping_definite(damping, label)
        cache["damping_definite"] = definite
        if factor is not None:
            cache["chol_Kd"] = factor
        set_ = object.__setattr__
        set_(self, "_M", mats["M"])
        set_(self, "_Kd", mats["Kd"])
        set_(self, "_Kp", mats["Kp"])
        set_(self, "_n", n)
        set_(self, "_sparse", sparse)
        set_(self, "_cache", cache)
        set_(self, "name", name)

    @staticmethod
    def _store_symmetric(cache: dict[str, Any], key: str, entered: Any, rtol: float) -> Any:
        """``(A + A^T)/2`` of a matrix that must be symmetric to ``rtol``; its removed skew part
        (if any) and the entered matrix are kept in ``cache``."""
        stored = _symmetrize(key, entered, rtol)
        skew = _skew_part(entered)
        if skew is not None:
            cache[f"removed_skew_{key}"] = skew
            cache[f"entered_{key}"] = entered
        return stored

    def __setattr__(self, key: str, value: Any) -> None:
        raise AttributeError("System is immutable; use System.replace(...) for a modified copy")

    # ------------------------------------------------------------------ matrices
    @property
    def M(self):
        """Mass matrix (symmetric positive definite)."""
        return self._M

    @property
    def Kd(self):
        """Damping matrix ``D + G`` (any real matrix; symmetrized on input when its skew part is
        within the symmetry tolerance, see :attr:`removed_skew`)."""
        return self._Kd

    @property
    def D(self):
        """Symmetric part of the damping, ``(Kd + Kd^T)/2`` (positive semidefinite; see
        :attr:`damping_definite`). ``Kd`` itself when there is no gyroscopic part."""
        return self._cache.get("D", self._Kd)

    @property
    def G(self):
        """Gyroscopic (skew) part of the damping, ``(Kd - Kd^T)/2``: a zero matrix (dense, or
        an empty sparse matrix) when there is none (:attr:`gyroscopic`)."""
        if "G" in self._cache:
            return self._cache["G"]
        return self._cached("G_zero", lambda: (sp.csr_matrix((self._n, self._n))
                                                if self._sparse else _readonly(
                                                    np.zeros((self._n, self._n)))))

    @property
    def gyroscopic(self) -> bool:
        """True when the damping has a skew (gyroscopic) part ``G != 0`` beyond the symmetry
        tolerance (docs/theory.md, "Gyroscopic systems")."""
        return "G" in self._cache

    @property
    def damping_definite(self) -> bool:
        """True when the symmetric damping ``D`` is positive definite (its Cholesky
        factorization succeeded, or the sparse pivot test above 2000 rows), False when it is
        only positive semidefinite.

        A semidefinite ``D`` (``beta = lambda_min(D, M) = 0``: damping at a few bearings, or
        none) has no Cholesky factor: :attr:`chol_Kd` and :meth:`whiten_by_damping` raise
        ``ModelError``, and every certificate criterion is "not applicable" (docs/theory.md,
        "The problem"); :func:`asymdesign.spectral_abscissa` and the proofs decide stability.
        """
        return self._cache["damping_definite"]

    @property
    def Kp(self):
        """Stiffness matrix (any real square matrix)."""
        return self._Kp

    @property
    def n(self) -> int:
        """Number of degrees of freedom."""
        return self._n

    @property
    def is_sparse(self) -> bool:
        """True when the matrices are stored as ``scipy.sparse`` CSR matrices."""
        return self._sparse

    @property
    def removed_skew(self) -> dict[str, Any]:
        """The skew parts ``(A - A^T)/2`` removed from ``M`` and ``Kd`` when they were stored
        symmetrized (only the nonzero ones, keyed ``"M"``/``"Kd"``).

        The certificates speak of the system *as entered*: they charge these parts as input
        errors (a skew part of ``Kd`` is a gyroscopic term, one of ``M`` is moved into the
        damping and stiffness by premultiplying with ``M_s M^{-1}``; docs/theory.md,
        "Matrices symmetrized on input"). The exact references use the stored matrices.
        """
        return {key: self._cache[f"removed_skew_{key}"] for key in ("M", "Kd")
                if f"removed_skew_{key}" in self._cache}

    @property
    def damping_rounding(self):
        """The rounding ``E`` of the damping when ``G`` was given apart: ``Kd + G = fl(Kd + G)
        + E`` exactly (TwoSum), ``None`` when the sum was exact or no ``G`` was given. The
        criteria charge it as an input error (symmetric and gyroscopic, each of 2-norm at most
        ``max(||E||_1, ||E||_inf)``), the Lyapunov proof componentwise; an eigenvalue enclosure
        leaves such a system undecided (docs/theory.md, "Gyroscopic systems")."""
        return self._cache.get("damping_rounding")

    def entered(self, key: str):
        """``M``, ``Kd`` or ``Kp`` as entered (before ``M`` and ``Kd`` were symmetrized)."""
        stored = {"M": self._M, "Kd": self._Kd, "Kp": self._Kp}[key]
        return self._cache.get(f"entered_{key}", stored)

    def _cached(self, key: str, make):
        cache = self._cache
        if key not in cache:
            cache[key] = make()
        return cache[key]

    @property
    def Ks(self):
        """Symmetric part of the stiffness, ``(Kp + Kp^T)/2``."""
        return self._cached("Ks", lambda: _readonly(_half_sum(self._Kp, self._Kp.T)))

    @property
    def Ka(self):
        """Skew part of the stiffness (circulatory forces), ``(Kp - Kp^T)/2``."""
        return self._cached("Ka", lambda: _readonly(_half_sum(self._Kp, -self._Kp.T)))

    # ------------------------------------------------------------------ factors and whitening
    @property
    def chol_M(self) -> np.ndarray:
        """Lower Cholesky factor ``L`` of ``M = L L^T`` (dense)."""
        return self._cached("chol_M", lambda: _cholesky_lower("M", as_dense(self._M)))

    @property
    def chol_Kd(self) -> np.ndarray:
        """Lower Cholesky factor ``R`` of the symmetric damping ``D = R R^T`` (dense; ``D`` is
        ``Kd`` when there is no gyroscopic part).

        ``ModelError`` when ``D`` is only positive semidefinite (:attr:`damping_definite`).
        """
        if not self._cache["damping_definite"]:
            raise ModelError("Kd is only positive semidefinite: it has no Cholesky factor "
                             "(System.damping_definite is False)")
        return self._cached("chol_Kd", lambda: _cholesky_lower("Kd", as_dense(self.D)))

    def whiten(self, X: Any) -> np.ndarray:
        """Mass-whitened matrix ``L^{-1} X L^{-T}`` with ``M = L L^T`` (two triangular solves)."""
        return congruence_solve(self.chol_M, as_dense(X))

    def whiten_by_damping(self, X: Any) -> np.ndarray:
        """Damping-whitened matrix ``R^{-1} X R^{-T}`` with ``D = R R^T`` (:attr:`chol_Kd`).

        ``ModelError`` when ``Kd`` is only positive semidefinite (:attr:`damping_definite`).
        """
        return congruence_solve(self.chol_Kd, as_dense(X))

    # ------------------------------------------------------------------ derived systems
    def replace(self, **changes: Any) -> System:
        """A new System with some of ``M``, ``Kd``, ``Kp``, ``name`` replaced."""
        unknown = set(changes) - {"M", "Kd", "Kp", "name"}
        if unknown:
            raise TypeError(f"replace() got unknown field(s): {sorted(unknown)}")
        args = {"M": self.entered("M"), "Kd": self.entered("Kd"), "Kp": self._Kp,
                "name": self.name}
        args.update(changes)
        out = System(args["M"], args["Kd"], args["Kp"], name=args["name"])
        if "Kd" not in changes:
            out._carry_damping_rounding(self, dense=False)
        return out

    def _carry_damping_rounding(self, source: System, *, dense: bool) -> None:
        """Keep ``source``'s :attr:`damping_rounding` on this system of the same damping."""
        E = source.damping_rounding
        if E is not None:
            self._cache["damping_rounding"] = _readonly(as_dense(E)) if dense else E

    def _refuse_damping_rounding(self, what: str) -> None:
        if self.damping_rounding is not None:
            raise ModelError(f"{what}: the damping Kd + G was rounded on input "
                             "(System.damping_rounding), which this transformation cannot "
                             "carry; pass the damping whole (Kd = D + G) instead")

    def congruence(self, T: Any) -> System:
        """The system in coordinates ``p = T q``, premultiplied by ``T^T``: ``T^T X T`` each.

        ``T`` must be square and nonsingular; every certificate figure is invariant
        (docs/theory.md, "The problem").
        ``Ks`` and ``Ka`` are transformed separately, so a symmetric ``Kp`` stays symmetric.
        """
        self._refuse_damping_rounding("congruence")
        T = as_dense(_as_matrix("T", T))
        if T.shape != (self._n, self._n):
            raise ModelError(f"T has shape {T.shape}, expected {(self._n, self._n)}")
        def congr(X):
            return T.T @ as_dense(X) @ T

        # Ks and Ka are transformed separately and re-symmetrized, so that rounding does not
        # move stiffness between the symmetric and the skew part.
        Ks, Ka = congr(self.Ks), congr(self.Ka)
        Kp = 0.5 * (Ks + Ks.T) + 0.5 * (Ka - Ka.T)
        if self.gyroscopic:  # the same for the damping's symmetric and gyroscopic parts
            D, G = congr(self.D), congr(self.G)
            Kd = 0.5 * (D + D.T) + 0.5 * (G - G.T)
        else:
            Kd = congr(self.entered("Kd"))
        return System(congr(self.entered("M")), Kd, Kp, name=self.name)

    def shifted(self, sigma: float) -> System:
        """The system for ``lambda = mu - sigma``.

        Matrices ``M``, ``Kd - 2 sigma M``, ``Kp - sigma Kd + sigma^2 M``.

        Its eigenvalues are those of ``self`` shifted right by ``sigma``
        (docs/theory.md, "Decay rate"); raises ``ModelError`` when the symmetric part of
        ``Kd - 2 sigma M`` is not positive semidefinite. A gyroscopic ``G`` moves
        ``-sigma G`` into the skew part of the stiffness.
        """
        self._refuse_damping_rounding("shifted")
        s = float(sigma)
        M, Kd = self.entered("M"), self.entered("Kd")
        return System(M, Kd - 2.0 * s * M, self._Kp - s * Kd + (s * s) * M, name=self.name)

    def dense(self) -> System:
        """This system with dense matrices (itself when already dense)."""
        if not self._sparse:
            return self
        out = System(as_dense(self.entered("M")), as_dense(self.entered("Kd")),
                     as_dense(self._Kp), name=self.name)
        out._carry_damping_rounding(self, dense=True)
        return out

    # ------------------------------------------------------------------ first-order form
    def to_state_space(self, *, output: str = "A", whiten: bool = False) -> Any:
        """The first-order (state-space) form of ``M p'' + Kd p' + Kp p = f``.

        Parameters
        ----------
        output : {"A", "control"}
            ``"A"``: the state matrix as an ndarray of shape ``(2n, 2n)``. ``"control"``: a
            ``control.StateSpace(A, B, C, D)`` of python-control with the force ``f`` as input
            (``n`` inputs) and the positions as output (``n`` outputs).
        whiten : bool
            ``False``: state ``x = (p, p')`` and::

                A = [[0, I], [-M^{-1} Kp, -M^{-1} Kd]],  B = [[0], [M^{-1}]],  C = [I, 0],  D = 0.

            ``True``: mass-whitened state ``x = (q, q')`` with ``q = L^T p``, ``M = L L^T``::

                A = [[0, I], [-Kp~, -Kd~]],  B = [[0], [L^{-1}]],  C = [L^{-T}, 0],  D = 0,

            ``X~ = L^{-1} X L^{-T}`` (similar to the unwhitened ``A`` through
            ``diag(L^T, L^T)``, with the same transfer function from ``f`` to ``p``; better
            scaled when the masses span decades).

        Returns
        -------
        numpy.ndarray or control.StateSpace

        Raises
        ------
        ModelError
            For an unknown ``output``, or a sparse system with ``n > 5000``
            (``A`` would be a dense ``2n x 2n`` matrix of at least 800 MB).
        ImportError
            For ``output="control"`` without python-control installed (the optional extra
            ``asymdesign[control]``).

        Notes
        -----
        Sign convention: ``x' = A x + B f``, so ``Kp`` and ``Kd`` enter ``A`` with a minus sign;
        ``Kp`` is used as given (``Ks + Ka``), no symmetrization. ``M^{-1} X`` is computed by
        Cholesky solves (``scipy.linalg.cho_solve``), never by an explicit inverse. The
        eigenvalues of ``A`` are the roots of ``det(lambda^2 M + lambda Kd + Kp) = 0``, i.e.
        :func:`asymdesign.exact.eigenvalues` of this system (``A = B^{-1} A_pencil`` with the
        pencil of docs/theory.md, "Exact references"). Sparse systems are densified; above
        ``n = 1000`` with a ``RuntimeWarning`` (32 MB or more). :meth:`from_first_order` is the
        inverse.
        """
        if output not in ("A", "control"):
            raise ModelError(f"output must be 'A' or 'control' (got {output!r})")
        n = self._n
        if self._sparse:
            if n > STATE_SPACE_SPARSE_LIMIT:
                raise ModelError(
                    f"to_state_space: the sparse system has n = {n} > "
                    f"{STATE_SPACE_SPARSE_LIMIT} degrees of freedom; the dense first-order "
                    f"matrix would have {2 * n} x {2 * n} entries. Use the sparse matrices "
                    "directly (e.g. scipy.sparse.bmat) instead")
            if n > STATE_SPACE_WARN_N:
                warnings.warn(f"to_state_space densifies a sparse system with n = {n} "
                              f"(a {2 * n} x {2 * n} dense matrix)", RuntimeWarning,
                              stacklevel=2)
        L = self.chol_M
        Kp, Kd = as_dense(self._Kp), as_dense(self._Kd)
        eye, zero = np.eye(n), np.zeros((n, n))
        if whiten:
            X, Y = congruence_solve(L, Kp), congruence_solve(L, Kd)
        else:
            X = la.cho_solve((L, True), Kp, check_finite=False)
            Y = la.cho_solve((L, True), Kd, check_finite=False)
        A = np.block([[zero, eye], [-X, -Y]])
        if output == "A":
            return A
        try:
            import control
        except ImportError as exc:
            raise ImportError("System.to_state_space(output='control') needs python-control: "
                              "pip install 'asymdesign[control]' (output='A' returns the plain "
                              "matrix without it)") from exc
        if whiten:
            B_low = _solve_lower(L, eye)                          # L^{-1}
            C_pos = np.ascontiguousarray(B_low.T)                 # L^{-T}
        else:
            B_low = la.cho_solve((L, True), eye, check_finite=False)  # M^{-1}
            C_pos = eye
        B = np.vstack([zero, B_low])
        C = np.hstack([C_pos, zero])
        return control.StateSpace(A, B, C, np.zeros((n, n)))

    @classmethod
    def from_first_order(cls, A: Any, *, M: Any = None, name: str | None = None,
                         rtol: float = 1e-12) -> System:
        """The second-order system behind a first-order matrix ``A = [[0, I], [X, Y]]``.

        Parameters
        ----------
        A : array_like of shape (2n, 2n), or an object with an ``.A`` attribute
            The state matrix of ``x' = A x`` with state ``x = (p, p')``, e.g. a
            ``control.StateSpace`` (its ``B``, ``C``, ``D`` are ignored).
        M : array_like, optional
            Mass matrix (symmetric positive definite); default the identity.
        name : str, optional
        rtol : float
            Tolerance of the structure check: every entry of the top-left block must satisfy
            ``|A_11| <= rtol * s`` and of the top-right block ``|A_12 - I| <= rtol * s``, with
            ``s = max(1, max |A|)``.

        Returns
        -------
        System
            ``M``, ``Kd = -M Y`` and ``Kp = -M X``, so that ``M p'' + Kd p' + Kp p = 0``
            is ``p'' = X p + Y p'``. With ``M`` given it inverts
            ``to_state_space(output="A")`` up to rounding.

        Raises
        ------
        ModelError
            When ``A`` is not square of even size, when the top blocks are not ``0`` and ``I``
            (the message names the block and the worst entry), when ``M`` has the wrong shape or
            is not SPD, or when the symmetric part of ``Kd = -M Y`` is not positive
            semidefinite (negative damping, or the wrong ``M``). A skew part of ``-M Y`` is a
            gyroscopic term (:attr:`G`).
        """
        if not (math.isfinite(rtol) and rtol >= 0.0):
            raise ModelError(f"rtol must be finite and >= 0 (got {rtol})")
        if not sp.issparse(A) and not isinstance(A, np.ndarray) and hasattr(A, "A"):
            A = A.A  # control.StateSpace and similar
        A = as_dense(_as_matrix("A", A))
        m = A.shape[0]
        if A.shape[1] != m or m % 2 or m == 0:
            raise ModelError(f"A must be square with an even number of rows, shape (2n, 2n) "
                             f"(got shape {A.shape})")
        n = m // 2
        tol = rtol * max(1.0, float(np.max(np.abs(A))))
        for block, target, what in ((A[:n, :n], np.zeros((n, n)), "zero"),
                                    (A[:n, n:], np.eye(n), "the identity")):
            dev = np.abs(block - target)
            worst = float(np.max(dev))
            if worst > tol:
                i, j = (int(k) for k in np.unravel_index(int(np.argmax(dev)), dev.shape))
                where = "top-left block A[:n, :n]" if what == "zero" else \
                    "top-right block A[:n, n:]"
                raise ModelError(
                    f"A does not have the second-order structure [[0, I], [X, Y]] with n = {n}: "
                    f"the {where} should be {what}, but entry ({i}, {j}) deviates by "
                    f"{worst:.3g} > tolerance {tol:.3g} (the state must be x = (p, p'))")
        if M is None:
            M_d = np.eye(n)
        else:
            M_d = as_dense(_as_matrix("M", M))
            if M_d.shape != (n, n):
                raise ModelError(f"M has shape {M_d.shape}, but A of shape {A.shape} "
                                 f"implies n = {n}")
            M_d = _symmetrize("M", M_d, SYMMETRY_RTOL)  # M's own errors first, naming M
            _cholesky_lower("M", M_d)
        X, Y = A[n:, :n], A[n:, n:]
        Kd, Kp = -(M_d @ Y), -(M_d @ X)
        try:
            return cls(M_d, Kd, Kp, name=name)
        except ModelError as exc:
            if not str(exc).startswith(("Kd", "the symmetric part D of Kd")):
                raise
            hint = ("" if M is not None else " If A came from a system with a non-identity "
                    "mass matrix, pass it as M.")
            raise ModelError(
                f"Kd = -M Y (from the velocity block Y = A[n:, n:]) must have a positive "
                f"semidefinite symmetric part, but {exc}.{hint}") from None

    # ------------------------------------------------------------------ reporting
    def to_dict(self) -> dict[str, Any]:
        """Plain-Python description (nested lists), the inverse of ``System.from_dict``."""
        out: dict[str, Any] = {k: as_dense(self.entered(k)).tolist() for k in ("M", "Kd", "Kp")}
        if self.name is not None:
            out["name"] = self.name
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> System:
        """Build a System from a mapping with keys ``M``, ``Kd``, ``Kp`` (and optional ``G``,
        summed into the damping, and ``name``)."""
        missing = [k for k in ("M", "Kd", "Kp") if k not in data]
        if missing:
            raise ModelError(f"missing key(s) {', '.join(missing)}: a system needs M, Kd and Kp")
        return cls(data["M"], data["Kd"], data["Kp"], G=data.get("G"), name=data.get("name"))

    def __repr__(self) -> str:
        kind = "sparse" if self._sparse else "dense"
        label = f" {self.name!r}" if self.name else ""
        gyro = " gyroscopic" if self.gyroscopic else ""
        return f"<System{label} n={self._n} {kind}{gyro}>"


def _solve_lower(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``L^{-1} B`` for lower-triangular nonsingular ``L`` (LAPACK ``dtrtrs``).

    Called directly: ``scipy.linalg.solve_triangular`` adds per-call overhead that dominates for
    the small systems of parametric studies (measured 10 us vs 1 us at n = 5).
    """
    X, info = lapack.dtrtrs(L, B, lower=1)
    if info != 0:
        raise la.LinAlgError(f"triangular solve failed (LAPACK dtrtrs info={info})")
    return X


def congruence_solve(L: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``L^{-1} X L^{-T}`` for lower-triangular ``L`` by two triangular solves."""
    Y = _solve_lower(L, np.asarray(X, dtype=np.float64))
    return _solve_lower(L, np.ascontiguousarray(Y.T)).T


def as_dense(X: Any) -> np.ndarray:
    """A float64 dense array of a dense or ``scipy.sparse`` matrix."""
    return X.toarray() if sp.issparse(X) else np.asarray(X, dtype=np.float64)


def _readonly(X):
    if isinstance(X, np.ndarray):
        X.setflags(write=False)
    return X
