"""The exact reference spectrum of ``M p'' + Kd p' + Kp p = 0``
(docs/theory.md, "Exact references").

* ``eigenvalues`` / ``spectral_abscissa``: the 2n roots of ``det(lambda^2 M + lambda Kd + Kp)``
  from the linearization as the generalized pencil ``(A, B)``,
  ``A = [[0, I], [-Kp, -Kd]]``, ``B = [[I, 0], [0, M]]`` (QZ, ``scipy.linalg.eigvals``), or from the
  mass-whitened companion matrix (standard QR, faster; ``algorithm="whitened"``), after the exact
  power-of-two scalings of :mod:`asymdesign.scaling`; either path falls back to the other when
  LAPACK does not converge. The rightmost eigenvalue is recomputed accurately when its error
  estimate is large (badly conditioned ``M``, real parts tiny beside ``|lambda|``).
* ``abscissa_with_error``: the spectral abscissa refined (whitening in double-double arithmetic,
  :mod:`asymdesign.doubledouble`; Newton's method on the quadratic) with an error estimate
  (backward error times condition number, Tisseur 2000).

:mod:`asymdesign.exact` re-exports these names beside its comparisons and boundary searches.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import scipy.linalg as la

from .deprecation import renamed_keyword
from .doubledouble import dd_add, dd_add_vec, dd_matmul, dd_sum, two_prod, two_sum
from .errors import ModelError
from .scaling import apply_exponents, equilibration_exponents
from .system import System, as_dense, congruence_solve

__all__ = [
    "ACCURATE_WHITENING_MAX_N",
    "REFERENCE_RTOL",
    "AbscissaEstimate",
    "Equilibrated",
    "abscissa_with_error",
    "eigenvalues",
    "equilibrate",
    "first_order_pencil",
    "scaled_spectrum",
    "spectral_abscissa",
    "undamped",
]


def first_order_pencil(system: System) -> tuple[np.ndarray, np.ndarray]:
    """``A = [[0, I], [-Kp, -Kd]]`` and ``B = [[I, 0], [0, M]]`` with ``A z = lambda B z``."""
    return _pencil(as_dense(system.M), as_dense(system.Kd), as_dense(system.Kp))


def _pencil(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = M.shape[0]
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Kp
    A[n:, n:] = -Kd
    B = np.eye(2 * n)
    B[n:, n:] = M
    return A, B


# ---------------------------------------------------------------------------------------------
# the spectrum: equilibration, two eigen paths, refinement of the rightmost eigenvalues
# ---------------------------------------------------------------------------------------------
_U = 2.0 ** -53  # unit roundoff of float64
#: Relative accuracy asked of the rightmost eigenvalue's real part by :func:`eigenvalues` and
#: :func:`spectral_abscissa`: when the first-order error estimate of the plain computation
#: exceeds ``REFERENCE_RTOL * |Re lambda|``, the spectrum is recomputed by the accurate path
#: (:func:`abscissa_with_error`).
REFERENCE_RTOL = 1e-8
#: Largest ``n`` for which the accurate path refines the whitening in double-double arithmetic
#: (``O(n^3)`` work in elementwise NumPy operations); above it only the Newton refinement of the
#: rightmost eigenvalues (``O(n^3)`` in LAPACK) is done.
ACCURATE_WHITENING_MAX_N = 128
_NEWTON_STEPS = 12
_MAX_CANDIDATES = 8  # eigenvalues refined at most (those reaching furthest right)
_WHITENING_STEPS = 6
(_POTRF,) = la.get_lapack_funcs(("potrf",), (np.zeros(1),))


@dataclass(frozen=True)
class Equilibrated:
    """The system after the exact scalings of :mod:`asymdesign.scaling`: ``M, Kd, Kp`` here are
    ``D M D``, ``2^s D Kd D``, ``4^s D Kp D`` with ``D = diag(2^k)``; eigenvalues ``2^s`` times
    the original ones."""

    M: np.ndarray
    Kd: np.ndarray
    Kp: np.ndarray
    k: np.ndarray
    s: int

    @property
    def n(self) -> int:
        return self.M.shape[0]

    def chol(self) -> np.ndarray:
        """Lower Cholesky factor ``L`` of the scaled ``M = L L^T`` (LAPACK ``potrf``).

        Factored anew rather than ``D`` times the system's factor: with ``M`` near the
        subnormal range the factor in the user's units has lost accuracy to underflow.
        """
        if "_chol" not in self.__dict__:
            c, info = _POTRF(self.M, lower=1, clean=1)
            if info != 0:
                raise la.LinAlgError(f"the scaled M is not positive definite (potrf info={info})")
            self.__dict__["_chol"] = c
        return self.__dict__["_chol"]

    def unscale(self, lam: np.ndarray) -> np.ndarray:
        """Eigenvalues of the scaled system to the original ones: ``lambda 2^-s`` (exact)."""
        lam = np.asarray(lam, dtype=complex)
        if self.s == 0:
            return lam
        return np.ldexp(lam.real, -self.s) + 1j * np.ldexp(lam.imag, -self.s)


def equilibrate(system: System) -> Equilibrated:
    """The congruence and time scaling of :func:`asymdesign.scaling.equilibration_exponents`.

    Both change the eigenvalues of ``det(lambda^2 M + lambda Kd + Kp)`` exactly: a congruence
    not at all, the time scaling ``t = 2^s tau`` multiplies each by ``2^s``. Without them, QZ on a
    pencil whose masses span many decades returns spurious infinite eigenvalues, and LAPACK's
    ``ggev`` can fail to converge (issue 11).
    """
    M, Kd, Kp = (as_dense(X) for X in (system.M, system.Kd, system.Kp))
    k, s = equilibration_exponents(M[None], Kd[None], Kp[None])
    Ms, Kds, Kps = (X[0] for X in apply_exponents(M[None], Kd[None], Kp[None], k, s))
    # the scaled M has its diagonal in [1/2, 2) and cannot overflow; Kd and Kp could only if
    # the balance of scaling.py were extreme (then the unscaled system is used)
    if not (np.isfinite(Kds).all() and np.isfinite(Kps).all()):  # pragma: no cover
        return Equilibrated(M, Kd, Kp, np.zeros(system.n, dtype=np.int64), 0)
    return Equilibrated(Ms, Kds, Kps, k[0], int(s[0]))


def _whitened_companion(eq: Equilibrated) -> np.ndarray:
    """``F = [[0, I], [-Kp~, -Kd~]]`` with ``X~ = L^{-1} X L^{-T}``, ``M = L L^T``."""
    n, L = eq.n, eq.chol()
    F = np.zeros((2 * n, 2 * n))
    F[:n, n:] = np.eye(n)
    F[n:, :n] = -congruence_solve(L, eq.Kp)
    F[n:, n:] = -congruence_solve(L, eq.Kd)
    return F


def _eig_path(eq: Equilibrated, method: str) -> np.ndarray:
    """Eigenvalues of the scaled system by one path; ``LinAlgError`` when it fails."""
    if method == "pencil":
        A, B = _pencil(eq.M, eq.Kd, eq.Kp)
        lam = la.eigvals(A, B, check_finite=False, overwrite_a=True)
    else:
        lam = la.eigvals(_whitened_companion(eq), check_finite=False, overwrite_a=True)
    if not np.isfinite(lam).all():  # M is SPD: every eigenvalue is finite
        raise la.LinAlgError(f"{method} path returned non-finite eigenvalues")
    return lam


def scaled_spectrum(eq: Equilibrated, method: str) -> np.ndarray:
    """Eigenvalues of the scaled system by ``method``, falling back to the other path.

    Raises
    ------
    ModelError
        When both QZ on the pencil and QR on the whitened companion matrix fail.
    """
    other = "whitened" if method == "pencil" else "pencil"
    try:
        return _eig_path(eq, method)
    except (la.LinAlgError, ValueError) as first:
        try:
            return _eig_path(eq, other)
        except (la.LinAlgError, ValueError) as second:
            raise ModelError(
                f"the exact eigenvalues could not be computed: the {method} path failed ({first}) "
                f"and so did the {other} path ({second})") from None


_GETRF, _GETRS = la.get_lapack_funcs(("getrf", "getrs"), (np.zeros(1, dtype=complex),))


def _fro(X: np.ndarray) -> float:
    """Frobenius norm of a real matrix."""
    return math.sqrt(float(np.vdot(X, X)))


@functools.lru_cache(maxsize=64)
def _probe(n: int) -> np.ndarray:
    """A fixed generic unit vector (start of the inverse iteration; read-only)."""
    v = np.exp(1j * np.arange(1, n + 1) * 0.6180339887498949) * (1.0 + 0.1 * np.arange(n))
    v /= np.linalg.norm(v)
    v.setflags(write=False)
    return v


def _rightmost_estimate(eq: Equilibrated, lam: complex) -> float:
    """First-order error estimate of one computed eigenvalue of the scaled system (cheap).

    One step of inverse iteration with ``Q(lam) = lam^2 M + lam Kd + Kp`` from a generic unit
    vector ``b`` gives unit vectors ``x = Q^{-1} b / ||Q^{-1} b||`` and
    ``y = Q^{-*} b / ||Q^{-*} b||`` (right and left approximate null vectors) with
    ``||Q(lam) x|| = 1 / ||Q^{-1} b||``. The estimate is
    ``e = (||Q(lam) x|| + 4 n u nu) / |y^* Q'(lam) x|`` to first order,
    ``nu = |lam|^2 ||M|| + |lam| ||Kd|| + ||Kp||`` (Frobenius norms): the backward error
    ``||Q x|| / nu`` (plus the level ``4 n u`` below which a residual computed in floating point
    says nothing) times the absolute condition number ``nu / |y^* Q' x|`` (Tisseur 2000,
    Theorems 1 and 5); with the second-order term of :func:`_root_estimate` when
    ``y^* Q' x`` is small. ``inf`` when it cannot be formed (e.g. ``Q(lam)`` exactly singular).

    LAPACK is called through scipy, as everywhere in this module: alternating with NumPy's own
    OpenBLAS (a second thread pool) made these small calls 100 times slower on a loaded
    machine.
    """
    M, Kd, Kp, n = eq.M, eq.Kd, eq.Kp, eq.n
    Q = (lam * lam) * M + lam * Kd + Kp
    lu, piv, info = _GETRF(Q, overwrite_a=1)
    if info != 0:
        return math.inf
    b = _probe(n)
    x, info1 = _GETRS(lu, piv, b)
    y, info2 = _GETRS(lu, piv, b, trans=2)
    nx, ny = math.sqrt(np.vdot(x, x).real), math.sqrt(np.vdot(y, y).real)
    if info1 != 0 or info2 != 0 or not (math.isfinite(nx) and math.isfinite(ny)):
        return math.inf
    Mx = M @ x
    deriv = abs(np.vdot(y, (2.0 * lam) * Mx + Kd @ x)) / (nx * ny)
    curv = abs(np.vdot(y, Mx)) / (nx * ny)
    a = abs(lam)
    nu = a * a * _fro(M) + a * _fro(Kd) + _fro(Kp)
    return float(_root_estimate(1.0 / nx + 4 * n * _U * nu, deriv, curv))


def eigenvalues(system: System, algorithm: str = "pencil", *,
                method: str | None = None) -> np.ndarray:
    """The 2n eigenvalues of ``lambda^2 M + lambda Kd + Kp``, sorted by decreasing real part.

    The system is first scaled exactly (:mod:`asymdesign.scaling`): the diagonal congruence
    ``D M D``, ``D Kd D``, ``D Kp D`` with ``D = diag(2^k)`` leaves the eigenvalues unchanged and
    the time scaling ``M``, ``2^s Kd``, ``4^s Kp`` multiplies each by ``2^s``; the eigenvalues of
    the scaled system are mapped back by ``lambda 2^-s`` (exact, ``numpy.ldexp``).

    Parameters
    ----------
    system : System
    algorithm : {"pencil", "whitened"}
        ``"pencil"``: QZ on ``(A, B)`` of docs/theory.md, "Exact references" (no factorization of
        ``M`` involved).
        ``"whitened"``: QR on ``[[0, I], [-Kp~, -Kd~]]`` with ``X~ = L^{-1} X L^{-T}``,
        ``M = L L^T`` (a congruence of the same problem; measured 2x faster at n = 100 and 30x
        at n = 1000). When the chosen path fails (LAPACK ``ggev`` or ``geev`` does not
        converge) the other one is used.

    Returns
    -------
    ndarray of complex, shape (2n,)

    Raises
    ------
    ModelError
        When neither path converges.

    Notes
    -----
    The rightmost eigenvalue is checked: when its error estimate (backward error times
    condition number, Tisseur 2000; :func:`_rightmost_estimate`) exceeds
    ``REFERENCE_RTOL * |Re lambda|``, the whole spectrum is recomputed by the accurate path of
    :func:`abscissa_with_error` (whitening refined in double-double arithmetic, Newton
    refinement of the rightmost eigenvalues), so that ``spectral_abscissa`` stays accurate for
    badly conditioned ``M`` and for real parts tiny beside ``|lambda|``. The check costs one
    ``n x n`` LU factorization; it looks at the rightmost eigenvalue only, while
    :func:`abscissa_with_error` weighs every eigenvalue that may be the rightmost one.
    """
    method = renamed_keyword("eigenvalues", "method", "algorithm", method, algorithm)
    if method not in ("pencil", "whitened"):
        raise ValueError(f"unknown algorithm {method!r}; choose 'pencil' or 'whitened'")
    eq = equilibrate(system)
    lam = scaled_spectrum(eq, method)
    i = int(np.argmax(lam.real))
    top = lam[i] if lam[i].imag >= 0 else np.conj(lam[i])
    if _rightmost_estimate(eq, complex(top)) > REFERENCE_RTOL * abs(top.real):
        try:
            lam = _accurate(eq, method).lam
        except ModelError:
            pass  # keep the plain spectrum
    lam = eq.unscale(lam)
    return lam[np.argsort(-lam.real, kind="stable")]


def spectral_abscissa(system: System, algorithm: str = "pencil", *,
                      method: str | None = None) -> float:
    """Largest real part of the eigenvalues; the system is asymptotically stable iff it is < 0.

    ``max Re`` of :func:`eigenvalues` (same ``algorithm``); :func:`abscissa_with_error` also
    estimates its error.

    Without damping (``Kd = 0``, a valid positive semidefinite ``Kd``) the characteristic
    polynomial ``det(lambda^2 M + Kp)`` is a polynomial in ``lambda^2``, so with every root
    ``lambda`` also ``-lambda`` is one and the abscissa is ``>= 0``: a computed value below 0 is
    rounding and is returned as ``0.0`` (never asymptotically stable; docs/theory.md,
    "The problem"). The same holds for a purely gyroscopic damping ``Kd = G`` (symmetric part
    ``D = 0``; :func:`undamped`: the eigenvalues sum to ``-trace(M^{-1} D) = 0``). A singular
    ``D != 0`` needs no such rule: its undamped modes, if any, come out with real parts at the
    rounding level on either side of 0.
    """
    method = renamed_keyword("spectral_abscissa", "method", "algorithm", method, algorithm)
    value = float(np.max(eigenvalues(system, method).real))
    return max(value, 0.0) if undamped(system) else value


def undamped(system: System) -> bool:
    """Whether the symmetric damping ``D = (Kd + Kd^T)/2`` is exactly zero (no dissipation).

    ``Kd = 0``, or a purely gyroscopic ``Kd = G``: the eigenvalues of
    ``F = [[0, I], [-M^{-1} Kp, -M^{-1} Kd]]`` sum to ``-trace(M^{-1} Kd) = -trace(M^{-1} D)``
    (``trace(M^{-1} G) = 0`` for symmetric ``M^{-1}`` and skew ``G``), which is 0, so their
    real parts cannot all be negative: the spectral abscissa is ``>= 0`` whatever ``Kp`` is.
    """
    D = system.D
    return not (D.nnz and np.any(D.data)) if hasattr(D, "nnz") else not np.any(D)


def _accurate_congruence(L: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, bool]:
    """``W = L^{-1} X L^{-T}`` correct to about ``u ||W||`` however ill conditioned ``L`` is.

    Iterative refinement with residuals in double-double arithmetic: ``W <- W + L^{-1} R L^{-T}``
    with ``R = X - L W L^T`` evaluated to ``O(u^2)``. Each step reduces the error by about
    ``u cond(L)^2``; the second value is False when the corrections did not fall below
    ``2 u max|W|`` (``cond(M) = cond(L)^2`` near ``1/u``).
    """
    W = congruence_solve(L, X)
    LT = np.ascontiguousarray(L.T)
    with np.errstate(all="ignore"):
        for _ in range(_WHITENING_STEPS):
            Th, Tl = dd_matmul(L, None, W)
            Rh, Rl = dd_matmul(Th, Tl, LT)
            R, _ = dd_sum(np.stack([X, -Rh, -Rl], axis=-1))
            if not np.all(np.isfinite(R)):
                return W, False
            C = congruence_solve(L, R)
            W = W + C
            if np.max(np.abs(C)) <= 2 * _U * np.max(np.abs(W)):
                return W, True
    return W, False


def _dd_residual(lam: complex, lam_lo: complex, M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray,
                 x: np.ndarray, x_lo: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``Q(lambda)`` (rounded) and ``r = Q(lambda) x`` accurate to about
    ``u^2 (|lambda|^2 |M| + |lambda| |Kd| + |Kp|) |x| + u |r|``, for the double-doubles
    ``lambda = lam + lam_lo`` and ``x = x + x_lo`` (``x_lo`` enters through the rounded
    ``Q``: its contribution is ``O(u)`` of an ``O(u)`` term).

    The entries of ``Q(lambda) = lambda^2 M + lambda Kd + Kp`` are formed as double-doubles from
    exact products (``lambda^2`` itself a double-double), then multiplied by ``x`` with exact
    products and summed as double-doubles. This resolves the cancellation a badly conditioned
    ``M`` causes in ``Q(lambda) x``, which no double-precision evaluation can; ``lambda`` and
    ``x`` in double-double keep their own rounding (``u |lambda|``, ``u |x|``) out of the
    residual, whose size then measures the distance to the eigenpair.
    """
    a, b, al, bl = lam.real, lam.imag, lam_lo.real, lam_lo.imag
    p1, e1 = two_prod(a, a)
    p2, e2 = two_prod(b, b)
    p3, e3 = two_prod(a, b)
    c_hi, c_lo = two_sum(p1, -p2)  # Re lambda^2 = a^2 - b^2, a double-double
    c_hi, c_lo = two_sum(c_hi, c_lo + (e1 - e2) + 2.0 * (a * al - b * bl))
    d_hi, d_lo = two_sum(2.0 * p3, 2.0 * e3 + 2.0 * (a * bl + al * b))  # Im lambda^2 = 2ab
    t1, f1 = two_prod(c_hi, M)
    t2, f2 = two_prod(a, Kd)
    re_h, re_l = dd_sum(np.stack([t1, t2, Kp, f1, c_lo * M, f2, al * Kd], axis=-1))
    t3, f3 = two_prod(d_hi, M)
    t4, f4 = two_prod(b, Kd)
    im_h, im_l = dd_sum(np.stack([t3, t4, f3, d_lo * M, f4, bl * Kd], axis=-1))
    u, v = x.real[None, :], x.imag[None, :]

    def times(h, lo, w):
        p, e = two_prod(h, w)
        return [p, e, lo * w]

    rr = dd_sum(np.concatenate(times(re_h, re_l, u) + [-t for t in times(im_h, im_l, v)],
                                axis=1))
    ri = dd_sum(np.concatenate(times(re_h, re_l, v) + times(im_h, im_l, u), axis=1))
    Q = (re_h + re_l) + 1j * (im_h + im_l)
    r = (rr[0] + rr[1]) + 1j * (ri[0] + ri[1])
    if x_lo is not None:
        r = r + Q @ x_lo
    return Q, r


def _newton(lam: complex, x: np.ndarray, M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray
            ) -> tuple[complex, complex, np.ndarray, np.ndarray, bool]:
    """Newton's method on ``Q(lambda) x = 0``, ``v^* x = 1`` with double-double residuals.

    The step solves ``[[Q(lambda), Q'(lambda) x], [v^*, 0]] [dx; dlambda] =
    -[Q(lambda) x; v^* x - 1]`` (``Q' = 2 lambda M + Kd``, ``v`` the normalized starting
    vector; Ruhe 1973, Tisseur 2000 section 4.2); ``lambda`` and ``x`` are kept as
    double-doubles. Only the residual needs the extra precision: an inaccurate Jacobian slows
    the convergence from quadratic to linear. Returns ``(lambda_hi, lambda_lo, x_hi, x_lo,
    converged)``, converged when a step fell below the rounding level of ``lambda_hi`` (the
    iteration goes on to the double-double level or to stagnation).
    """
    n = M.shape[0]
    x = x / np.linalg.norm(x)
    v = x.conj()
    lo, x_lo = 0j, np.zeros(n, dtype=complex)
    J = np.zeros((n + 1, n + 1), dtype=complex)
    J[n, :n] = v
    last, converged = math.inf, False
    with np.errstate(all="ignore"):
        for _ in range(_NEWTON_STEPS):
            Q, r = _dd_residual(lam, lo, M, Kd, Kp, x, x_lo)
            J[:n, :n] = Q
            J[:n, n] = (2.0 * lam) * (M @ x) + Kd @ x
            rhs = np.concatenate([-r, [1.0 - v @ x]])
            try:
                d = np.linalg.solve(J, rhs)
            except np.linalg.LinAlgError:
                break
            if not np.all(np.isfinite(d)):
                break
            step = abs(d[n])
            if step >= last and converged:  # stagnation below the double rounding level
                break
            lam, lo = dd_add(lam, lo, complex(d[n]))
            x, x_lo = dd_add_vec(x, x_lo, d[:n])
            a = abs(lam)
            converged = converged or step <= 4 * _U * a
            if step <= 16 * n * _U * _U * a:
                break
            last = step
    return lam, lo, x, x_lo, converged


def _root_estimate(rho, d, c):
    """The positive root of ``d e + c e^2 = rho``: ``2 rho / (d + sqrt(d^2 + 4 c rho))``.

    The displacement of a root of the scalar ``f(mu) = y^* Q(mu) x`` (``f' = y^* Q' x``,
    ``f''/2 = y^* M x``) by a perturbation of size ``rho``: ``rho / |f'|`` to first order, and
    ``sqrt(rho / |y^* M x|)`` when ``f'`` vanishes (a double eigenvalue, e.g. critical damping,
    where the first-order estimate is infinite).
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        e = 2.0 * rho / (d + np.sqrt(d * d + 4.0 * c * rho))
    return np.where(np.isfinite(e), e, math.inf)


def _estimates(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray, lam: np.ndarray, X: np.ndarray,
               Y: np.ndarray, R: np.ndarray, floor: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Backward errors, condition numbers and error estimates of eigentriples (columns).

    Tisseur (2000), Theorems 1 and 5, with Frobenius norms of the coefficients:

        eta   = ||r|| / (nu ||x||),          r = Q(lam) x,
        kappa = nu ||x|| ||y|| / (|lam| |y^* Q'(lam) x|),
        nu    = |lam|^2 ||M|| + |lam| ||Kd|| + ||Kp||,

    and the error estimate ``e`` with ``|y^* Q' x| e + |y^* M x| e^2 = rho``,
    ``rho = nu ||x|| ||y|| (eta + floor)`` (:func:`_root_estimate`): to first order
    ``e = kappa |lam| (eta + floor)``. ``floor`` is the relative accuracy of the computed
    residual.
    """
    a = np.abs(lam)
    nu = a * a * _fro(M) + a * _fro(Kd) + _fro(Kp)
    nx, ny = np.linalg.norm(X, axis=0), np.linalg.norm(Y, axis=0)
    MX = M @ X
    deriv = np.abs(np.sum(Y.conj() * ((2.0 * lam) * MX + Kd @ X), axis=0))
    curv = np.abs(np.sum(Y.conj() * MX, axis=0))
    nr = np.linalg.norm(R, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(nr > 0, nr / (nu * nx), 0.0)
        kappa = np.where(a > 0, nu * nx * ny / (a * deriv), math.inf)
        err = _root_estimate(ny * (nr + floor * nu * nx), deriv, curv)
    return eta, kappa, err


def _refined_estimate(lam: complex, lam_lo: complex, x: np.ndarray, x_lo: np.ndarray,
                      M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray
                      ) -> tuple[complex, float, float, float]:
    """Error estimate of ``Re lambda`` for a Newton-refined eigenpair, and a last correction.

    ``lambda`` and ``x`` are double-doubles (:func:`_newton`) and ``r = Q(lambda) x`` is
    computed in double-double (:func:`_dd_residual`). The first-order correction
    ``delta = -y^* r / (y^* Q'(lambda) x)`` (``y`` the left singular vector of the smallest
    singular value of ``Q(lambda)``) is applied, and the real part of the result has the
    estimated error

        e = |Re delta| + u |Re lambda| + (eps_y + 2 n u) ||r|| ||y|| / d + eps_d |delta|
            + 16 n u^2 nu ||x|| ||y|| / d + ||M|| ||x|| ||y|| |delta|^2 / d,

    ``d = |y^* Q'(lambda) x|``. ``||r|| ||y|| / d = kappa |lambda| eta`` is Tisseur's (2000)
    first-order bound on ``|delta|``; ``eps_y = (4 n u ||Q|| + sigma_n) / sigma_{n-1}`` bounds
    the relative error of the singular vector ``y`` (Wedin), ``2 n u`` the rounding of
    ``y^* r``, ``eps_d = 4 n u (2 |lambda| ||M|| + ||Kd||) ||x|| ||y|| / d`` the relative error
    of ``d`` (both at most 1), ``16 n u^2 nu`` the error of the double-double residual, and the
    last term the second-order remainder of Newton's method on ``y^* Q(lambda) x``. ``u |Re
    lambda|`` is the rounding of the result to a double. Returns ``(lambda, e, eta, kappa)``
    with the backward error ``eta`` and relative condition number ``kappa`` of Tisseur (2000).
    """
    n = M.shape[0]
    Q, r = _dd_residual(lam, lam_lo, M, Kd, Kp, x, x_lo)
    try:
        Uq, sig, _ = la.svd(Q, check_finite=False)
    except (la.LinAlgError, ValueError):
        return lam, math.inf, math.nan, math.nan
    y = Uq[:, -1]  # unit vector
    nx = float(np.linalg.norm(x))
    a = abs(lam)
    nM, nD, nK = _fro(M), _fro(Kd), _fro(Kp)
    nu = a * a * nM + a * nD + nK
    with np.errstate(all="ignore"):
        deriv = np.vdot(y, (2.0 * lam) * (M @ x) + Kd @ x)
        dmod = abs(deriv)
        delta = -np.vdot(y, r) / deriv
        nr = np.linalg.norm(r)
        ke = nr / dmod
        eps_y = min(1.0, (4 * n * _U * _fro(np.abs(Q)) + sig[-1]) / sig[-2]) if n > 1 else 0.0
        eps_d = min(1.0, 4 * n * _U * (2 * a * nM + nD) * nx / dmod)
        lam = complex(sum(dd_add(lam, lam_lo, complex(delta))))
        e = (abs(delta.real) + _U * abs(lam.real) + (eps_y + 2 * n * _U) * ke
             + eps_d * abs(delta) + (16 * n * _U * _U * nu + nM * abs(delta) ** 2) * nx / dmod)
        eta = np.float64(nr) / (nu * nx)
        kappa = np.float64(nu) * nx / (a * dmod)
    e = float(e)
    return lam, (e if math.isfinite(e) else math.inf), float(eta), float(kappa)


@dataclass(frozen=True)
class _Accurate:
    lam: np.ndarray  # scaled spectrum
    err: np.ndarray  # error estimates, scaled units
    eta: np.ndarray
    kappa: np.ndarray
    refined: np.ndarray  # bool
    unrefined: np.ndarray  # the spectrum before the Newton refinement


def _eigvecs(A: np.ndarray, B: np.ndarray | None, n: int
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues, quadratic right (``x``) and left (``y``) eigenvectors of a linearization.

    For ``A = [[0, I], [-K, -D]]``, ``B = diag(I, M)``: a right eigenvector is ``(x, lam x)``
    and a left one ``(w1, y)`` with ``y^* Q(lam) = 0`` (``B = None``: ``M = I``).
    """
    lam, WL, VR = la.eig(A, B, left=True, right=True, check_finite=False)
    if not np.all(np.isfinite(lam)):
        raise la.LinAlgError("non-finite eigenvalues")
    big = np.abs(lam) > 1.0
    X = np.where(big[None, :], VR[n:, :], VR[:n, :])
    return lam, X, WL[n:, :]


def _accurate(eq: Equilibrated, method: str = "pencil") -> _Accurate:
    """The accurate path on the scaled system (see :func:`abscissa_with_error`).

    Raises
    ------
    ModelError
        When no eigen path converges (never a ``LinAlgError``).
    """
    try:
        return _accurate_unchecked(eq, method)
    except (la.LinAlgError, ValueError) as exc:
        if isinstance(exc, ModelError):
            raise
        raise ModelError(f"the exact eigenvalues could not be computed ({exc})") from None


def _accurate_unchecked(eq: Equilibrated, method: str) -> _Accurate:
    n, M, Kd, Kp = eq.n, eq.M, eq.Kd, eq.Kp
    L = eq.chol()
    if n <= ACCURATE_WHITENING_MAX_N:
        parts = [_accurate_congruence(L, X) for X in (M, Kd, Kp)]
        exact_whitening = all(ok for _, ok in parts)
        Mw, Kdw, Kpw = (W for W, _ in parts)
        Mw = 0.5 * (Mw + Mw.T)
        if np.array_equal(Kd, Kd.T):  # a gyroscopic (skew) part of Kd must be kept
            Kdw = 0.5 * (Kdw + Kdw.T)
    else:
        exact_whitening = False
        Mw, Kdw, Kpw = np.eye(n), congruence_solve(L, Kd), congruence_solve(L, Kp)
    order = ("pencil", "whitened") if method == "pencil" else ("whitened", "pencil")
    failures = []
    for path in order:
        try:
            if path == "pencil":
                A, B = _pencil(Mw, Kdw, Kpw)
                lam, Xw, Yw = _eigvecs(A, B, n)
            else:
                Lw = la.cholesky(Mw, lower=True, check_finite=False)
                A = np.zeros((2 * n, 2 * n))
                A[:n, n:] = np.eye(n)
                A[n:, :n] = -congruence_solve(Lw, Kpw)
                A[n:, n:] = -congruence_solve(Lw, Kdw)
                lam, Xw, Yw = _eigvecs(A, None, n)
                Xw = la.solve_triangular(Lw.T, Xw, lower=False, check_finite=False)
                Yw = la.solve_triangular(Lw.T, Yw, lower=False, check_finite=False)
            break
        except (la.LinAlgError, ValueError) as exc:
            failures.append(f"the {path} path failed ({exc})")
    else:
        raise ModelError("the exact eigenvalues could not be computed: " + " and ".join(failures))
    # estimates in whitened coordinates when the whitening is exact to rounding, else in the
    # original ones (the eigenvectors map back by x = L^{-T} x~)
    X = la.solve_triangular(L.T, Xw, lower=False, check_finite=False)
    Y = la.solve_triangular(L.T, Yw, lower=False, check_finite=False)
    floor = 4 * n * _U
    if exact_whitening:
        Rw = (Mw @ Xw) * lam * lam + (Kdw @ Xw) * lam + Kpw @ Xw
        eta, kappa, err = _estimates(Mw, Kdw, Kpw, lam, Xw, Yw, Rw, floor)
    else:
        R = (M @ X) * lam * lam + (Kd @ X) * lam + Kp @ X
        eta, kappa, err = _estimates(M, Kd, Kp, lam, X, Y, R, floor)
    unrefined = lam.copy()
    lam = lam.copy()
    refined = np.zeros(lam.size, dtype=bool)
    # candidates for the rightmost eigenvalue: intervals reaching the best lower bound
    low = np.max(lam.real - err)
    cand = np.nonzero((lam.real + err >= low) & (lam.imag >= 0))[0]
    cand = cand[np.argsort(-(lam.real + err)[cand], kind="stable")][:_MAX_CANDIDATES]
    for i in cand:
        lam0 = complex(lam[i])
        lam1, lam1_lo, x1, x1_lo, ok = _newton(lam0, X[:, i], M, Kd, Kp)
        if not ok:
            continue
        lam1, err1, eta1, kappa1 = _refined_estimate(lam1, lam1_lo, x1, x1_lo, M, Kd, Kp)
        # keep only a refinement that stays where the first estimate put the eigenvalue
        if not (math.isfinite(err1) and err1 <= err[i]
                and abs(lam1 - lam0) <= max(8 * err[i], 64 * _U * abs(lam0))):
            continue
        if lam0.imag > 0:
            j = int(np.argmin(np.abs(lam - np.conj(lam0))))
            lam[j], err[j], eta[j], kappa[j] = np.conj(lam1), err1, eta1, kappa1
            refined[j] = True
        lam[i], err[i], eta[i], kappa[i] = lam1, err1, eta1, kappa1
        refined[i] = True
    return _Accurate(lam, err, eta, kappa, refined, unrefined)


@dataclass(frozen=True)
class AbscissaEstimate:
    """The spectral abscissa with an estimate of its error.

    Iterating gives ``(abscissa, error)``, so ``a, err = abscissa_with_error(system)`` works.

    Attributes
    ----------
    abscissa : float
        Largest real part of the (refined) eigenvalues.
    error : float
        First-order estimate of ``|abscissa - exact abscissa|`` for the given floating-point
        matrices (:func:`abscissa_with_error`); ``inf`` when it cannot be formed (an eigenvalue
        with a singular ``y^* Q'(lambda) x``, e.g. a defective one).
    eigenvalue : complex
        The rightmost eigenvalue (of a conjugate pair, the one with ``Im >= 0``).
    backward_error : float
        Its normwise backward error ``eta`` (Tisseur 2000), of the equilibrated problem.
    condition : float
        Its relative condition number ``kappa`` (Tisseur 2000), of the equilibrated problem.
    refined : bool
        Whether Newton's method refined it (else it is the QZ or QR value).
    unrefined : float
        The abscissa before the Newton refinement.
    """

    abscissa: float
    error: float
    eigenvalue: complex
    backward_error: float
    condition: float
    refined: bool
    unrefined: float

    def __iter__(self):
        return iter((self.abscissa, self.error))

    @property
    def verdict(self) -> str:
        """``"stable"``, ``"unstable"`` or ``"undecided"`` (``|abscissa| <= error``)."""
        if self.abscissa + self.error < 0.0:
            return "stable"
        if self.abscissa - self.error > 0.0:
            return "unstable"
        return "undecided"

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["eigenvalue"] = [self.eigenvalue.real, self.eigenvalue.imag]
        out["verdict"] = self.verdict
        return out


def abscissa_with_error(system: System, algorithm: str = "pencil", *,
                        method: str | None = None) -> AbscissaEstimate:
    """The spectral abscissa, refined, and an estimate of its error.

    1. The exact scalings of :mod:`asymdesign.scaling` (as in :func:`eigenvalues`).
    2. The whitened matrices ``X~ = L^{-1} X L^{-T}`` (``M = L L^T`` in floating point; any
       ``L`` is an exact congruence) for ``X = M, Kd, Kp`` by iterative refinement with residuals
       ``X - L X~ L^T`` in double-double arithmetic (for ``n <= ACCURATE_WHITENING_MAX_N``).
       A badly conditioned ``M`` makes the eigenvalues sensitive to the rounding of *any*
       double-precision product with ``M`` (with ``cond(M) = 2e12`` one ulp of an entry moves
       an eigenvalue by ``1e-4``), so QZ on the original pencil and QR on the whitened companion
       matrix formed in floating point are both in error by about ``u cond(M)``; the refined
       whitened problem is well conditioned and QZ on it is accurate.
    3. All eigentriples of the whitened pencil (QZ; QR on its whitened form if QZ fails), with
       the error estimate of each (below).
    4. Each eigenvalue that may be the rightmost one given these estimates (``Im >= 0`` of a
       conjugate pair) is refined by Newton's method on ``Q(lambda) x = 0`` for the scaled
       original matrices, with ``lambda``, ``x`` and the residual ``Q(lambda) x`` in
       double-double arithmetic (:func:`_newton`; at most 8 of them, those reaching furthest
       right); a refinement is kept only if it stays within 8 error estimates of its start and
       its own estimate (:func:`_refined_estimate`) is smaller.

    The error estimate of an unrefined eigenvalue is ``e`` with
    ``|y^* Q'(lambda) x| e + |y^* M x| e^2 = rho``, ``rho = nu ||x|| ||y|| (eta + 4 n u)``, to
    first order ``e = kappa |lambda| (eta + 4 n u)`` with (Tisseur 2000, "Backward error and
    condition of polynomial eigenvalue problems", Linear Algebra Appl. 309, Theorems 1 and 5;
    Frobenius norms)::

        eta   = ||Q(lambda) x|| / (nu ||x||),      nu = |lambda|^2 ||M|| + |lambda| ||Kd|| + ||Kp||,
        kappa = nu ||y|| ||x|| / (|lambda| |y^* Q'(lambda) x|),      Q'(lambda) = 2 lambda M + Kd,

    ``4 n u`` the level below which a residual computed in double says nothing; the
    second-order term keeps ``e`` finite at a double eigenvalue (critical damping). A refined
    eigenvalue's estimate bounds the error of its real part from the double-double residual
    (:func:`_refined_estimate`). The abscissa's error estimate is
    ``max(max_i(Re lambda_i + e_i) - a, a - max_i(Re lambda_i - e_i))``. It is an estimate, not a
    bound: it rests on perturbation theory to first (or second) order and on approximate
    eigenvectors; it is large, not wrong, for nearly defective eigenvalues.

    Parameters
    ----------
    system : System
    algorithm : {"pencil", "whitened"}
        The path tried first in step 3.

    Returns
    -------
    AbscissaEstimate
        In the units of ``system`` (scaled back by ``2^-s``, exact).

    Raises
    ------
    ModelError
        When no eigen path converges.
    """
    method = renamed_keyword("abscissa_with_error", "method", "algorithm", method, algorithm)
    if method not in ("pencil", "whitened"):
        raise ValueError(f"unknown algorithm {method!r}; choose 'pencil' or 'whitened'")
    eq = equilibrate(system)
    res = _accurate(eq, method)
    lam = eq.unscale(res.lam)
    err = np.ldexp(res.err, -eq.s)
    i = int(np.argmax(lam.real))
    a = float(lam.real[i])
    with np.errstate(invalid="ignore"):
        error = float(max(np.max(lam.real + err) - a, a - np.max(lam.real - err)))
    if not math.isfinite(error):
        error = math.inf
    top = lam[i] if lam[i].imag >= 0 else np.conj(lam[i])
    return AbscissaEstimate(
        abscissa=a,
        error=error,
        eigenvalue=complex(top),
        backward_error=float(res.eta[i]),
        condition=float(res.kappa[i]),
        refined=bool(res.refined[i]),
        unrefined=float(np.max(eq.unscale(res.unrefined).real)),
    )
