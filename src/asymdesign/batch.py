"""Vectorized certificates for stacks of systems ``M[k] p'' + Kd[k] p' + Kp[k] p = 0``.

:func:`certify_batch` computes, for ``N`` systems at once and without a Python loop over ``N``,
the figures ``alpha, beta, gamma, gamma_d`` (docs/theory.md, "Certificates"), their rounding-error
estimates with the model of :mod:`asymdesign.criteria.rounding` and the verdicts of every
registered criterion. For every item
the result agrees with the per-system :func:`asymdesign.criteria.certify` (figures to rounding,
verdicts identical away from the edges of the inconclusive band, where the batch errs towards
"inconclusive"); ``BatchCertificates[i]`` is an ordinary :class:`~asymdesign.criteria.Certificate`.

Algorithms by size: :mod:`asymdesign.stacked` (closed forms for ``n <= 3``, batched LAPACK
above), the figures of every item in one pass.

Stacks are processed in blocks of ``_BLOCK`` items (the temporaries then stay in cache: measured
2-3x faster than one pass over 10^6 items); every operation is per item, so the results do not
depend on the blocking.

Equilibration (docs/theory.md, "Rounding"). Every item is first scaled exactly by powers of two
(:mod:`asymdesign.scaling`, per item) and its figures are converted back exactly, as in
``criteria``. Items whose closed-form products (``det L``, ``det R``, the ``2 x 2`` determinant)
leave ``[2^-500, 2^500]`` after scaling, and items whose ``M`` or ``Kd`` had a skew part removed
(which ``criteria`` charges), are computed by :func:`asymdesign.criteria.invariants` one by one.

Error model. That of ``criteria._dense_invariants``:
``err = SAFETY n (eps (kappa (||A||_1/||B||_1 + |value|) + ||C||_F) + 2^-1060 (||B^-1||_2 + 1))``
with ``kappa = ||B||_1 / tau`` and ``tau`` a proved lower bound on ``lambda_min(B)``
(:mod:`asymdesign.rigorous`: the ``2 x 2`` closed form ``det/trace`` for ``n = 2``, a shifted
batched Cholesky with Higham's Thm 10.3 above, its shift chosen from ``1/||L^{-1}||_F^2``, which
can make the batch's bound up to ``n`` times weaker than the per-system one, never stronger).
Per-item input errors (``input_error=``) are charged by
:func:`asymdesign.criteria.charge_input_error`.

The verdict logic is the per-system one itself: each registered criterion's ``interval`` and
:func:`asymdesign.criteria.decide` evaluated on arrays (the same IEEE operations in the same
order, on the same balanced figures), including ``damping_weighted``'s
``hi = min(hi, shapiro hi)`` and ``hi = inf`` when ``beta <= err_beta``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .criteria import (
    BEST,
    DEFAULT_RTOL,
    VERDICTS,
    Certificate,
    Criterion,
    CriterionNames,
    InputUncertainty,
    Invariants,
    best_of,
    certificate_from_invariants,
    charge_input_error,
    criteria,
    criterion_interval,
    decide,
    invariants,
)
from .criteria.kernels import one_norm
from .criteria.registry import gyroscopic_admissible_scale
from .criteria.rounding import EPS, damping_formation_error
from .errors import ItemError, ModelError
from .rigorous import batched_cholesky
from .scaling import apply_exponents, equilibration_exponents, unscale
from .stacked import general_figures, small_figures, stacked_abscissa
from .system import SYMMETRY_RTOL, System, semidefinite_tolerance
from .threads import with_blas_limit

__all__ = ["BATCH_METHODS", "VERDICTS", "BatchCertificates", "certify_batch", "stack_systems"]

#: Keys of the per-method dictionaries of :class:`BatchCertificates`: the registered criteria
#: and ``"best"`` (a live view of the registry).
BATCH_METHODS = CriterionNames(with_best=True)

#: Item status codes (``BatchCertificates.status``) and their explanations.
STATUS_OK, STATUS_NONFINITE, STATUS_M, STATUS_KD, STATUS_RANGE = 0, 1, 2, 3, 4
STATUS_TEXT: dict[int, str] = {
    STATUS_OK: "valid",
    STATUS_NONFINITE: "the matrices contain NaN or infinite entries",
    STATUS_M: "M is not positive definite",
    STATUS_KD: "Kd is not positive semidefinite",
    STATUS_RANGE: "the certificate figures are out of float64 range",
}

_BLOCK = 16384  # items per internal block (measured fastest: the temporaries stay in cache)


def _item_error(key: str, index: int, stacked: bool, reason: str) -> ItemError:
    label = f"{key}[{index}]" if stacked else key
    return ItemError(f"{label} {reason}", index if stacked else None, f"{key} {reason}")


# ---------------------------------------------------------------------------------------------
# result
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BatchCertificates:
    """Certificates of ``N`` systems, as arrays (``BatchCertificates[i]`` is a ``Certificate``).

    Attributes
    ----------
    method : str
        The method requested from :func:`certify_batch` (``"best"`` or a registered criterion);
        used by ``__getitem__`` and as the default of ``verdict``.
    rtol : float
        Minimum relative half-width of the inconclusive band.
    n : int
        Degrees of freedom of every system.
    alpha, beta, gamma, gamma_d : ndarray, shape (N,)
        ``lambda_min(Ks, M)``, ``lambda_min(D, M)``, ``||L^{-1} Ka L^{-T}||_2`` and
        ``rho(D^{-1} Ka)`` (NaN for invalid items), ``D`` the symmetric part of ``Kd``.
    err_alpha, err_beta, err_gamma, err_gamma_d : ndarray, shape (N,)
        Absolute rounding-error estimates (model of ``criteria``, see the module docstring).
    delta, err_delta : ndarray, shape (N,)
        ``||L^{-1} G L^{-T}||_2`` of the gyroscopic part ``G = (Kd - Kd^T)/2`` and its error
        (both exactly 0 for items without one; NaN for invalid items); the criteria take
        ``alpha - delta min(gamma / beta, gamma_d)`` for ``alpha`` (docs/theory.md,
        "Gyroscopic systems").
    ratio, margin, certified, inconclusive, applicable, tolerance, admissible_scale : dict
        Keyed by the criteria's names (:attr:`methods`) and ``"best"``; arrays of shape (N,) with
        the meaning of the :class:`~asymdesign.criteria.Certificate` fields. Invalid items have
        NaN figures and are neither certified, applicable nor inconclusive.
    best_code : ndarray of int8, shape (N,)
        Winning method of "best" per item, an index into :attr:`methods` (-1 invalid), as
        ``criteria.best_of``: certified first, then the smallest ratio, ties to the earlier
        criterion; the property ``best`` gives the names.
    status : ndarray of int8, shape (N,)
        0 for valid items; otherwise the reason code of :data:`STATUS_TEXT` (only with
        ``certify_batch(..., invalid="mark")``).
    damping_definite : ndarray of bool, shape (N,)
        False for the valid items whose ``Kd`` is only positive semidefinite (as
        ``System.damping_definite``): ``beta = 0``, ``gamma_d = inf`` and every criterion "not
        applicable" (True for invalid items).
    methods : tuple of str
        The criteria evaluated, in registry order (the keys of the dictionaries but ``"best"``).
    evaluated : tuple of Criterion
        The criteria themselves, so that ``result[i]`` uses the ones the arrays came from even
        if the registry changes afterwards.
    """

    method: str
    rtol: float
    n: int
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    gamma_d: np.ndarray
    err_alpha: np.ndarray
    err_beta: np.ndarray
    err_gamma: np.ndarray
    err_gamma_d: np.ndarray
    ratio: dict[str, np.ndarray]
    margin: dict[str, np.ndarray]
    certified: dict[str, np.ndarray]
    inconclusive: dict[str, np.ndarray]
    applicable: dict[str, np.ndarray]
    tolerance: dict[str, np.ndarray]
    admissible_scale: dict[str, np.ndarray]
    best_code: np.ndarray
    status: np.ndarray
    damping_definite: np.ndarray
    delta: np.ndarray
    err_delta: np.ndarray
    methods: tuple[str, ...] = ()
    evaluated: tuple[Criterion, ...] = field(default=(), repr=False, compare=False)

    def __len__(self) -> int:
        return int(self.alpha.shape[0])

    @property
    def best(self) -> np.ndarray:
        """Per-item winning method of ``"best"`` (``""`` for invalid items), from the compact
        int8 :attr:`best_code` (an index into :attr:`methods`, -1 invalid): the strings are
        built only when asked for, which keeps :func:`certify_batch` fast on 10^6 items."""
        return np.asarray([*self.methods, ""])[self.best_code]

    @property
    def valid(self) -> np.ndarray:
        """Boolean mask of the items whose matrices are valid (``status == 0``)."""
        return self.status == STATUS_OK

    def verdict_codes(self, method: str | None = None) -> np.ndarray:
        """Verdicts as int8 codes into :data:`VERDICTS`."""
        m = self._method(method)
        code = np.where(self.applicable[m], np.int8(1), np.int8(3)).astype(np.int8)
        code[self.inconclusive[m]] = 2
        code[self.certified[m]] = 0
        code[self.status != STATUS_OK] = 4
        return code

    def verdict(self, method: str | None = None) -> np.ndarray:
        """Per-item verdict words: ``"certified"``, ``"not certified"``, ``"inconclusive"``,
        ``"not applicable"`` (as ``Certificate.verdict``) or ``"invalid"``."""
        return np.asarray(VERDICTS)[self.verdict_codes(method)]

    def invariants(self, i: int) -> Invariants:
        """The :class:`~asymdesign.criteria.Invariants` of item ``i``."""
        i = self._index(i)
        return Invariants(*(float(getattr(self, k)[i]) for k in (
            "alpha", "beta", "gamma", "gamma_d", "err_alpha", "err_beta", "err_gamma",
            "err_gamma_d")), damping_definite=bool(self.damping_definite[i]),
            delta=float(self.delta[i]), err_delta=float(self.err_delta[i]))

    def __getitem__(self, i: int) -> Certificate:
        """The ordinary ``Certificate`` of item ``i`` for :attr:`method` (``"best"``: the winner).

        Built by :func:`~asymdesign.criteria.certificate_from_invariants` from the item's
        figures, so reason strings and verdicts are those of the per-system code.
        ``ModelError`` for an invalid item.
        """
        inv = self.invariants(i)
        used = {c.name: c for c in self.evaluated} or {m: m for m in self.methods}
        if self.method == BEST:
            return best_of({m: certificate_from_invariants(inv, c, self.rtol)
                            for m, c in used.items()})
        return certificate_from_invariants(inv, used.get(self.method, self.method), self.rtol)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python lists (floats may be NaN/inf; see ``asymdesign.files.dumps_json``)."""
        out: dict[str, Any] = {"method": self.method, "rtol": self.rtol, "n": self.n}
        for key in ("alpha", "beta", "gamma", "gamma_d", "err_alpha", "err_beta", "err_gamma",
                    "err_gamma_d", "delta", "err_delta"):
            out[key] = getattr(self, key).tolist()
        for key in ("ratio", "margin", "certified", "inconclusive", "applicable", "tolerance",
                    "admissible_scale"):
            out[key] = {m: v.tolist() for m, v in getattr(self, key).items()}
        out["verdict"] = {m: self.verdict(m).tolist() for m in (*self.methods, BEST)}
        out["best"] = self.best.tolist()
        out["status"] = self.status.tolist()
        out["damping_definite"] = self.damping_definite.tolist()
        return out

    def _method(self, method: str | None) -> str:
        m = self.method if method is None else method
        if m not in self.ratio:
            raise ModelError(f"method: unknown method {m!r}; choose one of "
                             f"{', '.join(self.ratio)}")
        return m

    def _index(self, i: Any) -> int:
        if isinstance(i, bool) or not isinstance(i, numbers.Integral):
            raise TypeError(f"BatchCertificates indices must be integers (got {type(i).__name__})")
        size = len(self)
        k = int(i) + size if int(i) < 0 else int(i)
        if not 0 <= k < size:
            raise IndexError(f"index {int(i)} out of range for {size} certificate(s)")
        if self.status[k] != STATUS_OK:
            raise ModelError(f"item {k} is invalid: {STATUS_TEXT[int(self.status[k])]}")
        return k


# ---------------------------------------------------------------------------------------------
# public entry point
# ---------------------------------------------------------------------------------------------
@with_blas_limit
def certify_batch(M: Any, Kd: Any, Kp: Any, method: str = "best", *,
                  rtol: float = DEFAULT_RTOL, invalid: str = "raise",
                  input_error: Any = None, G: Any = None) -> BatchCertificates:
    """Certify ``N`` systems ``M[k] p'' + Kd[k] p' + Kp[k] p = 0`` at once (vectorized).

    Parameters
    ----------
    M, Kd, Kp : array_like, shape (N, n, n) or (n, n)
        Stacks of matrices; a single ``(n, n)`` matrix (or a stack of one) is shared by every
        item. ``M`` must be symmetric entrywise, ``|M_ij - M_ji| <= 1e-10 sqrt(|M_ii M_jj|)``
        (the rule of ``System``; used symmetrized), and positive definite (Cholesky). ``Kd``
        is any real matrix whose symmetric part ``D = (Kd + Kd^T)/2`` is positive
        semidefinite (the rule of ``System``, :data:`asymdesign.system.SEMIDEFINITE_RTOL`);
        per item as ``System`` decides, a skew part within that symmetry tolerance is rounding
        (used symmetrized, the removed part charged) and a larger one the gyroscopic part
        ``G = (Kd - Kd^T)/2`` (docs/theory.md, "Gyroscopic systems"). Items whose ``D`` is
        only semidefinite are valid, with every criterion "not applicable".
    method : str
        ``"best"`` or a registered criterion (:data:`asymdesign.METHODS`): the method of
        ``result[i]`` and of ``result.verdict()``; all criteria are computed.
    rtol : float
        Minimum relative half-width of the inconclusive band around ``ratio = 1``.
    invalid : {"raise", "mark"}
        What to do with an item whose ``M`` is not positive definite or ``Kd`` not positive
        semidefinite, whose entries are not finite or whose figures overflow: ``"raise"`` a
        ModelError naming the matrix and the first failing index
        (``"Kd[17] is not positive semidefinite (smallest eigenvalue -0.3)"``),
        or ``"mark"`` it (``status != 0``, NaN figures, verdict ``"invalid"``).
    input_error : mapping, optional
        ``{"Ks": ..., "Kd": ..., "Ka": ...}``: per-item (shape ``(N,)`` or scalar) bounds on the
        spectral norms of the errors of those matrices, in the system's units (the fields of
        :class:`~asymdesign.criteria.InputUncertainty`), e.g. the rounding of matrices formed from
        other data; charged as by :func:`asymdesign.certify`. A key ``"G"`` bounds a skew
        (gyroscopic) error of the damping (``InputUncertainty.G``).
    G : array_like, shape (N, n, n) or (n, n), optional
        Gyroscopic matrices given apart (skew-symmetric, ``|G_ij + G_ji| <= 1e-10 max|G|``
        per item, as ``System(..., G=)``): the damping of item ``k`` is then
        ``fl(Kd[k] + G[k])``.

    Returns
    -------
    BatchCertificates

    Raises
    ------
    ModelError
        Bad shapes (naming the matrix), non-symmetric ``M``/``Kd`` (naming the first index),
        and with ``invalid="raise"`` the per-item failures above.

    Notes
    -----
    Formulas: docs/theory.md, "Certificates" (``gamma < beta sqrt(alpha)``,
    ``gamma_d < sqrt(alpha)``, and any registered criterion); closed forms for ``n <= 3``:
    :mod:`asymdesign.stacked`; algorithms and the error model are described in the module
    docstrings. The figures certify the matrices as given in float64 unless ``input_error``
    gives per-item bounds on the errors of ``Ks``, ``Kd``, ``Ka`` (as
    :class:`~asymdesign.criteria.InputUncertainty`).
    """
    if method not in BATCH_METHODS:
        raise ModelError(f"method: unknown method {method!r}; choose one of "
                         f"{', '.join(BATCH_METHODS)}")
    result, _ = evaluate(M, Kd, Kp, rtol=rtol, invalid=invalid, method=method,
                         input_error=input_error, G=G)
    return result


# ---------------------------------------------------------------------------------------------
# implementation
# ---------------------------------------------------------------------------------------------
def evaluate(M: Any, Kd: Any, Kp: Any, *, rtol: float = DEFAULT_RTOL, invalid: str = "raise",
             method: str = "best", abscissa: bool = False, size: int | None = None,
             input_error: Any = None, G: Any = None
             ) -> tuple[BatchCertificates, np.ndarray | None]:
    """:func:`certify_batch` plus, with ``abscissa=True``, the spectral abscissa of every item.

    The abscissa is the largest real part of the eigenvalues of the mass-whitened first-order
    matrix ``[[0, I], [-Kp~, -Kd~]]`` (``np.linalg.eigvals`` on the stack), i.e.
    ``exact.spectral_abscissa(system, algorithm="whitened")``; NaN for invalid items. ``size``
    forces ``N`` (every stack must then hold 1 or ``size`` matrices). ``G``: gyroscopic
    matrices given apart, as in :func:`certify_batch`.
    """
    if invalid not in ("raise", "mark"):
        raise ModelError(f"invalid: must be 'raise' or 'mark' (got {invalid!r})")
    if not (isinstance(rtol, numbers.Real) and math.isfinite(rtol) and rtol >= 0):
        raise ModelError(f"rtol must be a finite non-negative number (got {rtol!r})")
    rtol = float(rtol)
    raw = {"M": _as_stack("M", M), "Kd": _as_stack("Kd", Kd), "Kp": _as_stack("Kp", Kp)}
    if G is not None:
        raw["G"] = _as_stack("G", G)
    n = raw["M"].shape[-1]
    if n == 0:
        raise ModelError("M is empty: a system needs at least one degree of freedom")
    for key, A in raw.items():
        if A.shape[-1] != n:
            raise ModelError(f"{key} has matrices of shape {A.shape[1:]}, but M has {(n, n)}")
    N = _batch_size(raw, size)
    ierr = _input_errors(input_error, N)
    stacked = {key: A.ndim == 3 and A.shape[0] == N for key, A in raw.items()}
    parts = []
    for a in range(0, N, _BLOCK) if N else [0]:  # blocks: cache-friendly, identical results
        b = min(a + _BLOCK, N)
        block = {key: (A[a:b] if stacked[key] else A) for key, A in raw.items()}
        errors = None if ierr is None else {key: v[a:b] for key, v in ierr.items()}
        parts.append(_block(block, stacked, b - a, a, invalid, abscissa, errors))
    fig = {k: np.concatenate([p[0][k] for p in parts]) for k in parts[0][0]}
    status = np.concatenate([p[1] for p in parts])
    definite = np.concatenate([p[3] for p in parts])
    result = _assemble(fig, status, n, rtol, method, definite)
    absc = np.concatenate([p[2] for p in parts]) if abscissa else None
    return result, absc


def _block(raw: dict[str, np.ndarray], stacked: dict[str, bool], N: int, offset: int,
           invalid: str, abscissa: bool, input_error: dict[str, np.ndarray] | None = None):
    """Figures, status and abscissa of ``N`` items (item ``i`` is ``offset + i`` overall).

    Every item is equilibrated exactly (:mod:`asymdesign.scaling`) before the closed forms or
    the batched LAPACK kernels run, and its figures are converted back exactly. Items whose
    closed forms leave the normal range, and items whose ``M`` or ``Kd`` had a skew part
    removed, are computed by :func:`asymdesign.criteria.invariants` one by one (the per-system
    path, which charges the removed skew part).
    """
    n = raw["M"].shape[-1]
    status = np.zeros(N, dtype=np.int8)
    mats, skew = {}, {}
    stacked = dict(stacked)
    for key, A in raw.items():
        mats[key] = _finite(key, A, N, stacked[key], offset, status, invalid)
    if "G" in mats:  # given apart: the damping is fl(Kd + G), as System(..., G=G), whose
        # rounding is charged as a symmetric and a gyroscopic input error (as criteria does)
        rounding = _check_skew(mats.pop("G"), mats, stacked, offset)
        if rounding is not None:
            rounding = np.broadcast_to(rounding, (N,))
            base = input_error or {k: np.zeros(N) for k in ("Ks", "Kd", "Ka", "G")}
            input_error = {**base, "Kd": base["Kd"] + rounding, "G": base["G"] + rounding}
    entered = dict(mats)
    mats["M"], skew["M"] = _symmetrize("M", mats["M"], stacked["M"], offset)
    mats["Kd"], skew["Kd"], G = _split_damping(mats["Kd"])
    gyro = np.zeros(N, dtype=bool) if G is None else np.broadcast_to(
        np.any(G != 0, axis=(1, 2)), (N,)).copy()
    with np.errstate(all="ignore"):
        if N == 0:
            fig = {k: np.zeros(0, dtype=bool if k.startswith("ok_") else np.float64)
                   for k in _FIGURES}
            fig["s"] = fig["k_max"] = np.zeros(0, dtype=np.int64)
            fig["delta"] = fig["err_delta"] = np.zeros(0)
            kp_w = kd_w = None
            d_form = None
        else:
            scaled = _equilibrate(mats, N, entered["Kd"], G)
            if n <= 2:
                fig, kp_w, kd_w = small_figures(scaled, n, abscissa)
            else:
                fig, kp_w, kd_w = general_figures(scaled, n, abscissa)
            fig["s"], fig["k_max"] = scaled["s"], scaled["k_max"]
            d_form = None
            if G is not None:  # the formation error of D = fl((Kd + Kd^T)/2), as criteria
                d_form = np.where(gyro, damping_formation_error(one_norm(scaled["Kd"])), 0.0)
                for key in ("delta", "err_delta"):
                    fig[key] = np.where(gyro, fig[key], 0.0)
            else:
                fig["delta"] = fig["err_delta"] = np.zeros(N)
    ok = {key: np.broadcast_to(fig.pop(f"ok_{key}"), (N,)).copy() for key in ("M", "Kd")}
    redo = np.broadcast_to(fig.pop("redo", False), (N,)).copy()
    s, k_max = fig.pop("s"), fig.pop("k_max")
    m_inv, d_inv = (np.broadcast_to(fig.pop(key, np.inf), (N,)) for key in ("m_inv", "d_inv"))
    fig = {k: np.broadcast_to(np.asarray(v, dtype=np.float64), (N,)).copy()
           for k, v in fig.items()}
    for key in ("M", "Kd"):  # a factorization that fails only after scaling: out of range
        failed = np.flatnonzero(~ok[key])
        if failed.size:
            A = mats[key]
            unscaled_ok = batched_cholesky(A[failed if A.shape[0] > 1 else np.zeros_like(
                failed)])[1]
            ok[key][failed[unscaled_ok]] = True
            for name in _FIGURES[:4]:
                fig[name][failed[unscaled_ok]] = np.inf
    bad = {key: ~ok[key] & (status == STATUS_OK) for key in ("M", "Kd")}
    # Kd without a Cholesky factor may still be positive semidefinite (as System decides)
    semi = _semidefinite(mats["Kd"], bad["Kd"])
    bad["Kd"] &= ~semi
    either = bad["M"] | bad["Kd"]
    if invalid == "raise" and np.any(either):  # the first failing item; at it, M before Kd
        i = int(np.argmax(either))
        key = "M" if bad["M"][i] else "Kd"
        A = mats[key][i if mats[key].shape[0] > 1 else 0]
        lam = float(np.linalg.eigvalsh(A)[0])
        what = "positive definite" if key == "M" else "positive semidefinite"
        raise _item_error(key, offset + i, stacked[key],
                          f"is not {what} (smallest eigenvalue {lam:.3g})")
    status[bad["Kd"]] = STATUS_KD
    status[bad["M"]] = STATUS_M
    if (input_error is not None or d_form is not None) and N:
        _charge(fig, input_error, s, k_max, m_inv, d_inv, d_form, gyro)
    _unscale_figures(fig, s)
    definite = ~semi
    _semidefinite_figures(fig, semi & ~bad["M"])
    for key in ("M", "Kd"):
        if skew[key] is not None:
            redo |= np.broadcast_to(np.any(skew[key] != 0, axis=(1, 2)), (N,))
    redo &= status == STATUS_OK
    for i in np.flatnonzero(redo):
        _per_system(fig, entered, i, input_error, definite)
    figures = ("alpha", "beta", "gamma", "gamma_d", "delta")
    finite = [np.isfinite(fig[k]) | ((k == "gamma_d") & ~definite) for k in figures]
    nonfinite = ~np.all(finite, axis=0) & (status == STATUS_OK)
    if invalid == "raise" and np.any(nonfinite):
        i = int(np.argmax(nonfinite))
        vals = ", ".join(f"{k}={fig[k][i]:.3g}" for k in figures)
        why = (f"in float64 ({vals}); are the matrices' entries within a few hundred decades "
               "of each other?")
        raise ItemError(f"cannot compute the certificate figures of item {offset + i} {why}",
                        offset + i, f"cannot compute the certificate figures {why}")
    status[nonfinite] = STATUS_RANGE
    absc = None
    if abscissa:
        absc = np.full(N, np.nan)
        if N:
            with np.errstate(all="ignore"):
                absc = np.ldexp(stacked_abscissa(kp_w, kd_w, n, N), -s)
            for i in np.flatnonzero(redo & (status == STATUS_OK)):
                absc[i] = _item_abscissa(entered, i)
            # D = 0 (no damping, or a purely gyroscopic one): the eigenvalues sum to
            # -trace(M^{-1} D) = 0, abscissa >= 0 (as asymdesign.spectrum.undamped)
            undamped = np.broadcast_to(~np.any(mats["Kd"] != 0, axis=(1, 2)), (N,))
            absc = np.where(undamped, np.maximum(absc, 0.0), absc)
            absc[status != STATUS_OK] = np.nan
    definite[status != STATUS_OK] = True
    return fig, status, absc, definite


def _semidefinite(Kd: np.ndarray, failed: np.ndarray) -> np.ndarray:
    """Of the items whose ``Kd`` has no Cholesky factor (``failed``), those that are positive
    semidefinite by the rule of ``System`` (smallest eigenvalue ``>= -semidefinite_tolerance(n,
    ||Kd||_2)``), as a mask of shape ``failed.shape``."""
    out = np.zeros(failed.shape, dtype=bool)
    rows = np.flatnonzero(failed)
    if rows.size == 0:
        return out
    n = Kd.shape[-1]
    lam = np.linalg.eigvalsh(Kd[rows if Kd.shape[0] > 1 else np.zeros_like(rows)])
    norm = np.max(np.abs(lam), axis=1)
    out[rows] = lam[:, 0] >= -semidefinite_tolerance(n, 1.0) * norm
    return out


def _semidefinite_figures(fig: dict[str, np.ndarray], rows: np.ndarray) -> None:
    """:func:`asymdesign.criteria.semidefinite_damping` on the items ``rows`` (a mask), in
    place: ``beta = 0`` covering the computed value and its error, ``gamma_d = inf``."""
    if not np.any(rows):
        return
    with np.errstate(over="ignore", invalid="ignore"):
        err = (np.abs(fig["beta"][rows]) + fig["err_beta"][rows]) * (1.0 + 4.0 * EPS)
    fig["err_beta"][rows] = np.where(np.isfinite(err), err, np.inf)
    fig["beta"][rows] = 0.0
    fig["gamma_d"][rows] = np.inf
    fig["err_gamma_d"][rows] = np.inf


def _equilibrate(mats: dict[str, np.ndarray], N: int, damping: np.ndarray,
                 G: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The exactly equilibrated stacks (:func:`asymdesign.scaling.equilibration_exponents`),
    broadcast to ``N`` items, and the time exponents ``s``. The exponents come from the whole
    damping ``damping`` (``D + G`` as entered, as ``criteria``); ``mats["Kd"]`` (its symmetric
    part) and ``G`` are scaled alike."""
    n = mats["M"].shape[-1]
    full = {key: np.broadcast_to(A, (N, n, n)) for key, A in mats.items()}
    k, s = equilibration_exponents(full["M"], np.broadcast_to(damping, (N, n, n)), full["Kp"])
    M, Kd, Kp = apply_exponents(full["M"], full["Kd"], full["Kp"], k, s)
    out = {"M": M, "Kd": Kd, "Kp": Kp, "s": s, "k_max": k.max(axis=1)}
    if G is not None:
        zero = np.zeros((1, 1, 1))
        out["G"] = apply_exponents(zero, np.broadcast_to(G, (N, n, n)), zero, k, s)[1]
    return out


def _charge(fig: dict[str, np.ndarray], input_error: dict[str, np.ndarray] | None,
            s: np.ndarray, k_max: np.ndarray, m_inv: np.ndarray, d_inv: np.ndarray,
            d_form: np.ndarray | None = None, gyro: np.ndarray | None = None) -> None:
    """Charge per-item input errors (system units) to the scaled figures' errors, in place
    (:func:`asymdesign.criteria.charge_input_error`; ``||D E D|| <= 4^k_max ||E||``), with
    ``d_form`` (scaled units) the formation error of the symmetric damping of gyroscopic items
    added to the ``Kd`` error. Only the items with a nonzero error or a gyroscopic part are
    charged (as ``criteria``, which charges nothing when every input error is zero)."""
    k2 = 2 * k_max
    zero = np.zeros(len(s))
    with np.errstate(over="ignore"):
        if input_error is None:
            e = {"Ks": zero, "Kd": zero, "Ka": zero, "G": zero}
        else:
            e = {"Ks": np.ldexp(input_error["Ks"], 2 * s + k2),
                 "Kd": np.ldexp(input_error["Kd"], s + k2),
                 "Ka": np.ldexp(input_error["Ka"], 2 * s + k2),
                 "G": np.ldexp(input_error["G"], s + k2)}
    if d_form is not None:
        e["Kd"] = e["Kd"] + d_form
    charged = np.zeros(len(s), dtype=bool) if gyro is None else gyro
    if input_error is not None:
        charged = charged | np.any([input_error[k] != 0 for k in ("Ks", "Kd", "Ka", "G")],
                                   axis=0)
    errs = charge_input_error(fig["alpha"], fig["beta"], fig["gamma"], fig["gamma_d"],
                              fig["err_alpha"], fig["err_beta"], fig["err_gamma"],
                              fig["err_gamma_d"], e["Ks"], e["Kd"], e["Ka"], e["G"], m_inv,
                              d_inv)
    for key, err in zip(("err_alpha", "err_beta", "err_gamma", "err_gamma_d"), errs,
                        strict=True):
        fig[key] = np.where(charged, np.asarray(err, dtype=np.float64), fig[key])


def _input_errors(input_error: Any, N: int) -> dict[str, np.ndarray] | None:
    """``{"Ks", "Kd", "Ka", "G"}`` arrays of shape ``(N,)`` (finite, >= 0) or ``None``."""
    if input_error is None:
        return None
    if not isinstance(input_error, dict) or set(input_error) - {"Ks", "Kd", "Ka", "G"}:
        raise ModelError("input_error: a mapping with keys 'Ks', 'Kd', 'Ka', 'G' (arrays of "
                         "spectral-norm bounds, one per item)")
    out = {}
    for key in ("Ks", "Kd", "Ka", "G"):
        v = np.broadcast_to(np.asarray(input_error.get(key, 0.0), dtype=np.float64), (N,))
        if not np.all(np.isfinite(v) & (v >= 0)):
            raise ModelError(f"input_error[{key!r}] must be finite and >= 0")
        out[key] = v
    return out


def _unscale_figures(fig: dict[str, np.ndarray], s: np.ndarray) -> None:
    """Figures of the equilibrated items in the system's units, in place
    (:func:`asymdesign.scaling.unscale`; a figure out of range becomes infinite)."""
    for key, power in (("alpha", 2), ("beta", 1), ("gamma", 2), ("gamma_d", 1)):
        fig[key], fig[f"err_{key}"] = unscale(fig[key], fig[f"err_{key}"], power, s)
    none = (fig["delta"] == 0.0) & (fig["err_delta"] == 0.0)  # no gyroscopic part: none in
    dl, ddl = unscale(fig["delta"], fig["err_delta"], 1, s)    # any units (unscale_invariants)
    fig["delta"], fig["err_delta"] = np.where(none, 0.0, dl), np.where(none, 0.0, ddl)


def _item(entered: dict[str, np.ndarray], i: int) -> System:
    """Item ``i`` as a :class:`System` (``M`` and ``Kd`` as entered)."""
    return System(*(A[i if A.shape[0] > 1 else 0] for A in
                    (entered["M"], entered["Kd"], entered["Kp"])))


def _per_system(fig: dict[str, np.ndarray], entered: dict[str, np.ndarray], i: int,
                input_error: dict[str, np.ndarray] | None = None,
                definite: np.ndarray | None = None) -> None:
    """Item ``i``'s figures by the per-system path (infinite figures if out of range), and
    whether its ``Kd`` is definite into ``definite[i]``."""
    e = None
    if input_error is not None:
        e = InputUncertainty(**{key: float(v[i]) for key, v in input_error.items()})
    try:
        inv = invariants(_item(entered, i), e, path="dense")
    except ModelError:
        for key in (*_FIGURES[:8], "delta", "err_delta"):
            fig[key][i] = np.inf
        return
    for key, value in inv.to_dict().items():
        if key == "damping_definite":
            if definite is not None:
                definite[i] = value
        else:
            fig[key][i] = value


def _item_abscissa(entered: dict[str, np.ndarray], i: int) -> float:
    """Spectral abscissa of item ``i`` from its whitened first-order matrix."""
    system = _item(entered, i)
    kp_w = system.whiten(system.Kp)
    kd_w = system.whiten(system.Kd)
    return float(stacked_abscissa(kp_w[None], kd_w[None], system.n, 1)[0])


_FIGURES = ("alpha", "beta", "gamma", "gamma_d", "err_alpha", "err_beta", "err_gamma",
            "err_gamma_d", "ok_M", "ok_Kd")


def _as_stack(name: str, value: Any) -> np.ndarray:
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:
        raise ModelError(f"{name} is not a rectangular numeric array ({exc})") from None
    if arr.dtype.kind not in "iuf":
        raise ModelError(f"{name} must contain real numbers (got dtype {arr.dtype})")
    if arr.ndim not in (2, 3):
        raise ModelError(f"{name} must be an (n, n) matrix or an (N, n, n) stack "
                         f"(got shape {arr.shape})")
    if arr.shape[-1] != arr.shape[-2]:
        raise ModelError(f"{name} must hold square matrices (got shape {arr.shape})")
    return arr.astype(np.float64, copy=False)


def _batch_size(raw: dict[str, np.ndarray], size: int | None) -> int:
    lengths = {k: (A.shape[0] if A.ndim == 3 else 1) for k, A in raw.items()}
    sizes = {v for v in lengths.values() if v != 1}
    if size is not None:
        for key, v in lengths.items():
            if v not in (1, size):
                raise ModelError(f"{key} holds {v} matrices for {size} point(s)")
        return int(size)
    if len(sizes) > 1:
        desc = ", ".join(f"{k}: {v}" for k, v in lengths.items())
        raise ModelError(f"stacks of different lengths ({desc}); each must hold N matrices or "
                         "a single shared one")
    if sizes:
        return sizes.pop()
    # every input a single matrix: one system (or a stack of 0 if any has length 0)
    return 1


def _finite(key: str, A: np.ndarray, N: int, stacked: bool, offset: int, status: np.ndarray,
            invalid: str) -> np.ndarray:
    """A (B, n, n) stack (B = N, or 1 shared); non-finite items raise or are marked and
    replaced (``M``, ``Kd`` by ``I``, ``Kp`` by 0)."""
    A = A if A.ndim == 3 else A[None]
    bad = ~np.isfinite(A).all(axis=(1, 2))
    if not np.any(bad):
        return A
    i = int(np.argmax(bad))
    if invalid == "raise" or not stacked:  # a shared matrix is the model's, not an item's
        entry = tuple(int(k) for k in np.argwhere(~np.isfinite(A[i]))[0])
        raise _item_error(key, offset + i, stacked,
                          f"contains NaN or infinite entries (first at entry {entry})")
    status[np.broadcast_to(bad, status.shape) & (status == STATUS_OK)] = STATUS_NONFINITE
    A = A.copy()
    A[bad] = np.eye(A.shape[-1]) if key not in ("Kp", "G") else 0.0
    return A


def _skew_ratios(A: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``max |A_ij - A_ji| / sqrt(|A_ii A_jj|)`` of the items ``rows`` (the rule of
    ``system._skew_ratio``: non-positive diagonals compared against ``max|A|``, or 1 for a zero
    matrix)."""
    n = A.shape[-1]
    X = A[rows]
    S = X - np.swapaxes(X, 1, 2)
    diag = np.abs(np.diagonal(X, axis1=1, axis2=2))
    fallback = np.abs(X).reshape(rows.size, n * n).max(axis=1)
    fallback = np.where(fallback > 0, fallback, 1.0)
    d = np.sqrt(np.where(diag > 0, diag, fallback[:, None]))
    return np.abs(S / (d[:, :, None] * d[:, None, :])).reshape(rows.size, n * n).max(axis=1)


def _split_damping(A: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """``(D, removed, G)`` of a damping stack, item by item as ``System`` decides: a skew part
    within ``SYMMETRY_RTOL`` (:func:`_skew_ratios`) is rounding (``removed``, charged by the
    per-system path), a larger one the gyroscopic part ``G = (Kd - Kd^T)/2``; ``D = (Kd +
    Kd^T)/2`` either way (the operations of ``System``). ``None`` for an all-zero part."""
    At = np.swapaxes(A, 1, 2)
    skew = A - At
    B = A.shape[0]
    rows = np.flatnonzero(np.any(skew != 0, axis=(1, 2))) if B else np.zeros(0, dtype=int)
    if not rows.size:
        return A, None, None
    gyro = np.zeros(B, dtype=bool)
    gyro[rows] = _skew_ratios(A, rows) > SYMMETRY_RTOL
    half = 0.5 * skew
    removed = np.where(gyro[:, None, None], 0.0, half)
    G = np.where(gyro[:, None, None], half, 0.0)
    return (0.5 * (A + At), removed if np.any(removed) else None,
            G if np.any(gyro) else None)


def _check_skew(G: np.ndarray, mats: dict[str, np.ndarray], stacked: dict[str, bool],
                offset: int) -> None:
    """``G`` given apart must be skew per item, ``|G_ij + G_ji| <= SYMMETRY_RTOL max|G|``
    (the rule of ``System``); ``mats["Kd"]`` becomes ``fl(Kd + G)`` (in place). Returns the
    per-item bound ``max(||E||_1, ||E||_inf) (1 + 2 n eps)`` on the 2-norms of the symmetric and
    skew parts of its rounding ``E`` (``Kd + G = fl(Kd + G) + E`` exactly, Knuth's TwoSum; the
    bound of ``criteria.with_damping_rounding``), or ``None`` when every sum was exact."""
    B, n = G.shape[0], G.shape[-1]
    scale = np.abs(G).reshape(B, n * n).max(axis=1) if B else np.zeros(0)
    worst = np.abs(G + np.swapaxes(G, 1, 2)).reshape(B, n * n).max(axis=1) if B else scale
    bad = worst > SYMMETRY_RTOL * scale
    if np.any(bad):
        k = int(np.argmax(bad))
        raise _item_error("G", offset + k, stacked["G"],
                          f"(the gyroscopic matrix) is not skew-symmetric (max |G_ij + G_ji| / "
                          f"max |G| = {worst[k] / scale[k]:.3g} > tolerance "
                          f"{SYMMETRY_RTOL:.3g}); a symmetric damping part belongs in Kd")
    with np.errstate(over="ignore", invalid="ignore"):
        total = mats["Kd"] + G
    if not np.all(np.isfinite(total)):
        k = int(np.argmax(~np.isfinite(total).reshape(total.shape[0], -1).all(axis=1)))
        raise _item_error("Kd", offset + k, stacked["Kd"] or stacked["G"],
                          "+ G overflows the float64 range")
    with np.errstate(all="ignore"):
        bb = total - mats["Kd"]
        E = (mats["Kd"] - (total - bb)) + (G - bb)
    if not np.all(np.isfinite(E)):
        k = int(np.argmax(~np.isfinite(E).reshape(E.shape[0], -1).all(axis=1)))
        raise _item_error("Kd", offset + k, stacked["Kd"] or stacked["G"],
                          "+ G: the rounding of the sum is not representable (entries near the "
                          "float64 limit)")
    mats["Kd"] = total
    stacked["Kd"] = stacked["Kd"] or stacked["G"]
    if not np.any(E):
        return None
    norm = np.maximum(one_norm(E), one_norm(np.swapaxes(E, 1, 2)))
    return norm * (1.0 + 2.0 * n * EPS)


def _symmetrize(key: str, A: np.ndarray, stacked: bool, offset: int = 0
                ) -> tuple[np.ndarray, np.ndarray | None]:
    """Check ``|A_ij - A_ji| <= 1e-10 sqrt(|A_ii A_jj|)`` per item; return ``(A + A^T)/2`` and
    the removed skew part ``(A - A^T)/2`` (``None`` when every item is exactly symmetric).

    The rule and fallback of ``system._symmetrize``: non-positive diagonals are compared against
    ``max|A|`` (or 1 for a zero matrix). Only items with a nonzero skew part are examined.
    """
    At = np.swapaxes(A, 1, 2)
    skew = A - At
    B = A.shape[0]
    rows = np.flatnonzero(np.any(skew != 0, axis=(1, 2))) if B else np.zeros(0, dtype=int)
    if rows.size:
        worst = _skew_ratios(A, rows)
        bad = worst > SYMMETRY_RTOL
        if np.any(bad):
            k = int(np.argmax(bad))
            raise _item_error(key, offset + int(rows[k]), stacked,
                              f"is not symmetric (max |{key}_ij - {key}_ji| / sqrt(|{key}_ii "
                              f"{key}_jj|) = {worst[k]:.3g} > tolerance {SYMMETRY_RTOL:.3g})")
        return 0.5 * (A + At), 0.5 * skew
    return A, None


# ----------------------------------------------------------------------------- verdicts
def batch_verdicts(a, da, b, db, g, dg, gd, dgd, rtol: float, dl=0.0, ddl=0.0
                   ) -> dict[str, dict[str, np.ndarray]]:
    """Every registered criterion's interval (:func:`asymdesign.criteria.evaluate`) and the one
    verdict rule (:func:`asymdesign.criteria.decide`) for every item: the per-system computation
    on arrays, with ``alpha`` reduced by the gyroscopic figure ``dl +- ddl`` where it is nonzero
    (:func:`asymdesign.criteria.criterion_interval`). Under ``np.errstate(all="ignore")``."""
    out = {}
    if not (np.any(np.asarray(dl) != 0.0) or np.any(np.asarray(ddl) != 0.0)):
        dl = ddl = 0.0  # no gyroscopic item: exactly the symmetric-damping computation
    for criterion in criteria():
        ratio, lo, hi, margin = criterion_interval(criterion, a, da, b, db, g, dg, gd, dgd,
                                                   dl, ddl)
        out[criterion.name] = decide(a, da, ratio, lo, hi, margin, rtol)
    return out


def best_index(per: dict[str, dict[str, np.ndarray]], names: tuple[str, ...]) -> np.ndarray:
    """Index of the winner of ``"best"`` per item, as :func:`asymdesign.criteria.best_of`:
    certified before not, then the smallest ratio, ties to the earlier criterion."""
    certified = np.stack([per[m]["certified"] for m in names])
    ratio = np.stack([per[m]["ratio"] for m in names])
    group = certified == certified.any(axis=0)[None]  # the members of the better class
    key = np.where(group, np.where(np.isnan(ratio), np.inf, ratio), np.inf)
    first_member = np.argmax(group, axis=0)
    pick = np.argmin(key, axis=0)
    # argmin of all-inf keys is 0: take the first member of the class instead
    return np.where(key.min(axis=0) == np.inf, first_member, pick)


_FIELDS = ("ratio", "margin", "certified", "inconclusive", "applicable", "tolerance",
           "admissible_scale")


def _assemble(fig: dict[str, np.ndarray], status: np.ndarray, n: int, rtol: float,
              method: str, definite: np.ndarray | None = None) -> BatchCertificates:
    bad = status != STATUS_OK
    definite = np.ones(len(status), dtype=bool) if definite is None else definite | bad
    for k in fig:
        fig[k][bad] = np.nan
    N = len(status)
    blocks = []
    with np.errstate(all="ignore"):
        for a in range(0, N, _BLOCK) if N else [0]:  # in blocks: cache-friendly
            f = {k: v[a:a + _BLOCK] for k, v in fig.items()}
            blocks.append(batch_verdicts(f["alpha"], f["err_alpha"], f["beta"], f["err_beta"],
                                    f["gamma"], f["err_gamma"], f["gamma_d"], f["err_gamma_d"],
                                    rtol, f["delta"], f["err_delta"]))
    names = tuple(per_name for per_name in blocks[0])
    evaluated = tuple(c for c in criteria() if c.name in names)
    per = {m: {k: np.concatenate([blk[m][k] for blk in blocks]) for k in _FIELDS}
           for m in names}
    semi = ~definite
    if np.any(semi):  # Kd only semidefinite: not applicable, as certificate_from_invariants
        for m in names:
            for k, value in (("ratio", np.inf), ("margin", -np.inf), ("certified", False),
                             ("inconclusive", False), ("applicable", False),
                             ("admissible_scale", 0.0), ("tolerance", rtol)):
                per[m][k] = np.array(per[m][k])
                per[m][k][semi] = value
    gyro = fig["delta"] > 0.0
    if np.any(gyro):  # the admissible scale of a gyroscopic item, as certificate_from_invariants
        with np.errstate(all="ignore"):
            for m in names:
                scale = gyroscopic_admissible_scale(fig["alpha"], fig["beta"], fig["gamma"],
                                                    fig["gamma_d"], fig["delta"],
                                                    per[m]["ratio"])
                per[m]["admissible_scale"] = np.where(gyro & per[m]["applicable"], scale,
                                                      per[m]["admissible_scale"])
    pick = best_index(per, names)
    per[BEST] = {k: np.take_along_axis(np.stack([per[m][k] for m in names]), pick[None], 0)[0]
                 for k in _FIELDS}
    best = pick.astype(np.int8)
    best[bad] = -1
    for m in (*names, BEST):
        d = per[m]
        for k in ("ratio", "margin", "tolerance", "admissible_scale"):
            d[k] = np.asarray(d[k], dtype=np.float64)
            d[k][bad] = np.nan
        for k in ("certified", "inconclusive", "applicable"):
            d[k] = np.asarray(d[k], dtype=bool)
            d[k][bad] = False
    definite = np.array(definite, dtype=bool)
    arrays = [best, status, definite, *fig.values(),
              *(v for d in per.values() for v in d.values())]
    for arr in arrays:
        arr.setflags(write=False)
    return BatchCertificates(
        method=method, rtol=rtol, n=n,
        **{k: fig[k] for k in ("alpha", "beta", "gamma", "gamma_d", "err_alpha", "err_beta",
                               "err_gamma", "err_gamma_d", "delta", "err_delta")},
        **{k: {m: per[m][k] for m in (*names, BEST)} for k in _FIELDS},
        best_code=best, status=status, damping_definite=definite, methods=names,
        evaluated=evaluated,
    )


def stack_systems(systems: Sequence[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(M, Kd, Kp)`` stacks of a sequence of dense :class:`~asymdesign.system.System` s (as
    entered: a gyroscopic system's ``Kd`` is its whole damping ``D + G``, which
    :func:`certify_batch` splits as ``System`` does)."""
    from .system import as_dense

    if not systems:
        raise ModelError("systems: need at least one system to stack")
    return tuple(np.stack([as_dense(s.entered(k)) for s in systems])  # type: ignore[return-value]
                 for k in ("M", "Kd", "Kp"))
