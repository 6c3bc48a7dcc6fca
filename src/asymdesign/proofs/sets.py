"""Lyapunov proofs over parameter intervals and boxes (docs/theory.md, "Proofs over parameter
sets").

The family is ``M p'' + Kd(x) p' + Kp(x) p = 0`` with a fixed ``M`` and

    Kd(x) = Kd + sum_i x_i D_i,     Kp(x) = K0 + sum_i x_i K_i.

For a FIXED symmetric ``X``, ``W(x) = -(B^T X A(x) + A(x)^T X B)`` is affine in ``x`` (``A`` is
linear in ``Kd``, ``Kp``; ``B = diag(I, M)`` does not depend on ``x``). The positive definite
cone is convex, so ``W > 0`` at the ``2^d`` vertices of a box gives ``W(x) > 0`` on the whole
box; with ``X > 0`` that proves every system of the box asymptotically stable (the
certificate of :mod:`asymdesign.proofs.lyapunov`). One ``X`` is computed per piece, at its centre
(:func:`asymdesign.proofs.lyapunov.lyapunov_candidate`); the vertex proofs are rigorous
(:func:`asymdesign.proofs.lyapunov.prove_lyapunov`), with the rounding of forming
``Kd(v)``, ``Kp(v)`` in floating point charged componentwise (:func:`formation_bound`).
A piece whose vertices are not all proved is bisected along its longest side (measured in
units of ``min_width``) until the sides reach ``min_width``.

Duck typing keeps this layer below :mod:`asymdesign.design`: a family is any object with numeric
attributes ``M``, ``Kd``, ``K0``, ``K`` (and optionally ``D`` and ``names``), such as
``asymdesign.design.AffineFamily``, or a ``ParametricSystem``-like object (attributes ``M``,
``Kd``, ``Kp`` as SymPy matrices and ``params``) whose ``M`` is constant and whose ``Kd``,
``Kp`` are affine in the parameters (:func:`affine_parts`).
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
import scipy.linalg as la

from ..errors import ModelError
from ..rigorous import UNIT_ROUNDOFF
from .lyapunov import lyapunov_candidate, prove_lyapunov

__all__ = ["AffineData", "BoxProof", "IntervalProof", "affine_data", "affine_parts",
           "affine_parts_with_error",
           "certify_box", "certify_interval", "formation_bound", "prove_piece"]

_EPS = 2.0 * UNIT_ROUNDOFF
#: Absolute floor per term: at least 32 times the ``2^-1075`` that an underflowing product can
#: lose (additions whose result is subnormal are exact).
_FLOOR = 2.0 ** -1070
#: Default number of halvings of the range that ``min_width`` allows (interval, box).
_INTERVAL_DEPTH, _BOX_DEPTH = 24, 8


# ---------------------------------------------------------------------------------------------
# family data
# ---------------------------------------------------------------------------------------------
def affine_parts(mat: Any, params: Sequence[Any], name: str) -> tuple[np.ndarray, list[np.ndarray]]:
    """``X0`` and ``[X_i]`` with ``mat(x) = X0 + sum_i x_i X_i`` for a SymPy matrix ``mat``
    (each coefficient rounded to the nearest float; :func:`affine_parts_with_error` also bounds
    that rounding).

    Raises
    ------
    ModelError
        Naming ``name[i][j]`` when an entry is not affine in ``params`` (a polynomial of total
        degree at most 1 with real numeric coefficients).
    """
    X0, X, _, _ = affine_parts_with_error(mat, params, name)
    return X0, X


def _rounding_error(c: Any, f: float) -> float:
    """A float ``>= |c - f|`` for the exact SymPy number ``c`` and its float ``f``."""
    import sympy as sp

    if not math.isfinite(f):
        return math.inf
    if c.is_Rational or c.is_Float:
        d = abs(Fraction(int(sp.Rational(c).p), int(sp.Rational(c).q)) - Fraction(f))
        if d == 0:
            return 0.0
    else:  # irrational (sqrt(2), pi, ...): 40 digits of |c - f|, doubled for safety
        d = Fraction(str(sp.N(abs(c - sp.Rational(f)), 40))) * 2
    try:
        e = float(d)
    except OverflowError:
        return math.inf
    return math.nextafter(e, math.inf) if Fraction(e) < d else e


def affine_parts_with_error(mat: Any, params: Sequence[Any], name: str
                            ) -> tuple[np.ndarray, list[np.ndarray], np.ndarray | None,
                                       list[np.ndarray] | None]:
    """:func:`affine_parts` and componentwise bounds ``E0 >= |X0 - X0_exact|``,
    ``E_i >= |X_i - X_i_exact|`` on the rounding of the exact SymPy coefficients to floats
    (``None, None`` when every coefficient is a float exactly, e.g. integers and dyadic
    rationals such as ``1/4``; ``1/3``, ``sqrt(2)`` or ``10^-400`` are not).

    Raises
    ------
    ModelError
        Naming ``name[i][j]`` when an entry is not affine in ``params`` or has a non-real
        coefficient.
    """
    import sympy as sp

    entries = np.array(mat.tolist(), dtype=object)
    for (i, j), e in np.ndenumerate(entries):
        try:
            poly = sp.Poly(sp.expand(e), *params) if params else None
        except sp.PolynomialError:
            poly = None
        if params and (poly is None or poly.total_degree() > 1
                       or not all(c.is_number for c in poly.coeffs())):
            raise ModelError(f"{name}[{i}][{j}] = {e} is not affine in the parameters")
    zero = dict.fromkeys(params, 0)
    parts = [mat.subs(zero)] + [mat.diff(p).subs(zero) for p in params]
    values, errors, exact = [], [], True
    for part in parts:
        V = np.zeros(entries.shape)
        E = np.zeros(entries.shape)
        for (i, j), c in np.ndenumerate(np.array(part.tolist(), dtype=object)):
            c = sp.sympify(c)
            if not (c.is_number and c.is_real is not False and sp.im(c.evalf(30)) == 0):
                raise ModelError(f"{name}[{i}][{j}] has a non-real or non-numeric coefficient "
                                 f"({c})")
            try:
                V[i, j] = float(c.evalf(30))
            except (TypeError, ValueError):
                raise ModelError(f"{name}[{i}][{j}]: the coefficient {c} is not a real number"
                                 ) from None
            E[i, j] = _rounding_error(c, V[i, j])
        exact = exact and not np.any(E)
        values.append(V)
        errors.append(E)
    if exact:
        return values[0], values[1:], None, None
    return values[0], values[1:], errors[0], errors[1:]


@dataclass(frozen=True)
class AffineData:
    """The numeric data of an affine family (see the module docstring): ``M``, ``Kd``, ``D``,
    ``K0``, ``K`` and the variable ``names``; ``D`` and ``K`` have one matrix per variable.

    ``err_Kd``, ``err_D``, ``err_K0``, ``err_K`` (``None``: the floats are the family) bound
    componentwise the rounding of a ``ParametricSystem``'s exact coefficients to these floats;
    the vertex proofs charge them (:func:`prove_piece`), so that the proof is about the exact
    family the user entered, not its rounded copy."""

    M: np.ndarray
    Kd: np.ndarray
    D: tuple[np.ndarray, ...]
    K0: np.ndarray
    K: tuple[np.ndarray, ...]
    names: tuple[str, ...]
    err_Kd: np.ndarray | None = None
    err_D: tuple[np.ndarray, ...] | None = None
    err_K0: np.ndarray | None = None
    err_K: tuple[np.ndarray, ...] | None = None

    @property
    def dim(self) -> int:
        return len(self.K)

    @property
    def n(self) -> int:
        return self.M.shape[0]


def _square(name: str, X: Any, n: int | None) -> np.ndarray:
    try:
        A = np.array(X, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{name} is not a numeric matrix ({exc})") from None
    if A.ndim != 2 or A.shape[0] != A.shape[1] or (n is not None and A.shape[0] != n):
        raise ModelError(f"{name} has shape {A.shape}, expected a square matrix"
                         + ("" if n is None else f" of size {n}"))
    if not np.all(np.isfinite(A)):
        raise ModelError(f"{name} contains NaN or infinite entries")
    return A


def affine_data(family: Any) -> AffineData:
    """:class:`AffineData` of an affine family or of a ``ParametricSystem``-like object.

    Raises
    ------
    ModelError
        When ``M`` depends on the parameters, when an entry of ``Kd`` or ``Kp`` is not affine
        in them (naming the matrix and the entry), or when ``family`` is neither kind.
    """
    if all(hasattr(family, a) for a in ("M", "Kd", "K0", "K")):
        M = _square("M", family.M, None)
        n = M.shape[0]
        K = tuple(_square(f"K[{i}]", Ki, n) for i, Ki in enumerate(family.K))
        D_in = getattr(family, "D", None) or ()
        D = tuple(_square(f"D[{i}]", Di, n) for i, Di in enumerate(D_in))
        if not D:
            D = tuple(np.zeros((n, n)) for _ in K)
        if len(D) != len(K):
            raise ModelError(f"{len(D)} damping direction(s) D for {len(K)} stiffness "
                             "direction(s) K")
        names = tuple(getattr(family, "names", ()) or (f"x{i}" for i in range(len(K))))
        return AffineData(M, _square("Kd", family.Kd, n), D, _square("K0", family.K0, n), K,
                          names)
    if all(hasattr(family, a) for a in ("M", "Kd", "Kp", "params")):
        params = list(family.params)
        free = getattr(family.M, "free_symbols", set())
        if free:
            raise ModelError(f"M depends on the parameters ({', '.join(sorted(map(str, free)))})"
                             ": a proof over a parameter set needs a fixed M")
        M_exact, _, E_M, _ = affine_parts_with_error(family.M, [], "M")
        if E_M is not None:
            # the proof's B = diag(I, M) is taken exactly: a rounded M is another system
            raise ModelError("M has coefficients that are not floats exactly (e.g. 1/3 or "
                             "sqrt(2)): a proof over a parameter set takes M exactly; enter M "
                             "with float (dyadic) entries, or scale the equation")
        M = _square("M", M_exact, None)
        Kd0, D, eKd, eD = affine_parts_with_error(family.Kd, params, "Kd")
        K0, K, eK0, eK = affine_parts_with_error(family.Kp, params, "Kp")
        n = M.shape[0]
        return AffineData(M, _square("Kd", Kd0, n), tuple(D), _square("K0", K0, n), tuple(K),
                          tuple(str(getattr(p, "name", p)) for p in params),
                          err_Kd=None if eKd is None else eKd,
                          err_D=None if eKd is None else tuple(eD),
                          err_K0=None if eK0 is None else eK0,
                          err_K=None if eK0 is None else tuple(eK))
    raise ModelError(f"a proof over a parameter set needs an affine family (M, Kd, K0, K, D) or "
                     f"a ParametricSystem (got {type(family).__name__}): a general callable "
                     "gives no vertex theorem")


# ---------------------------------------------------------------------------------------------
# vertices
# ---------------------------------------------------------------------------------------------
def formation_bound(X0: np.ndarray, X: Sequence[np.ndarray], v: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray | None]:
    """``fl(X0 + sum_i v_i X_i)`` and a componentwise bound on its rounding error.

    Terms with ``v_i = 0`` or ``X_i = 0`` are skipped (they add an exact zero); with ``k``
    remaining terms, each entry is a sum of ``k + 1`` terms, ``k`` of them products, formed
    left to right: every term passes through at most ``k + 1`` roundings, so (Higham, eq. 3.4
    and Lemma 3.1, with gradual underflow adding at most ``2^-1075`` per product and nothing to
    an addition) ``|fl(S) - S| <= gamma_{k+1} T + k 2^-1075 (1 + u)^k`` with
    ``T = |X0| + sum_i |v_i| |X_i|``. The computed ``fl(T)`` obeys
    ``T <= (fl(T) + k 2^-1075) / (1 - gamma_{k+1})``, and for ``(k + 1) u <= 1/4``,
    ``gamma_{k+1} / (1 - gamma_{k+1}) <= 2 (k + 1) u``. The returned bound is
    ``fl(fl(c fl(T)) + (k + 1) 2^-1070)`` with ``c = max(4, k + 2) eps = 2 max(4, k + 2) u``:
    ``c (1 - u)`` exceeds ``2 (k + 1) u`` by ``2u (1 - (k + 2) u)``, which pays for the two
    roundings of the bound, and the floor covers every underflow term. The coordinates ``v_i``
    are floats taken exactly.

    Returns
    -------
    S : ndarray
        The computed matrix.
    E : ndarray or None
        The bound (``None`` when no term was added: ``S = X0`` exactly).
    """
    terms = [(float(vi), Xi) for vi, Xi in zip(v, X, strict=True)
             if vi != 0.0 and np.any(Xi != 0.0)]
    if not terms:
        return X0, None
    k = len(terms)
    if (k + 1) * UNIT_ROUNDOFF > 0.25:
        raise ModelError(f"{k} terms: too many for the rounding bound")
    S = X0.copy()
    T = np.abs(X0)
    with np.errstate(over="ignore", invalid="ignore"):
        for vi, Xi in terms:
            S = S + vi * Xi
            T = T + abs(vi) * np.abs(Xi)
        E = max(4.0, k + 2.0) * _EPS * T + (k + 1) * _FLOOR
    E[~np.isfinite(E)] = np.inf
    return S, E


def _charge_input(E: np.ndarray | None, E0: np.ndarray | None,
                  Es: Sequence[np.ndarray] | None, v: np.ndarray) -> np.ndarray | None:
    """``E`` plus a bound on ``|X0 - X0_exact| + sum_i |v_i| |X_i - X_i_exact|`` (the input
    rounding of :class:`AffineData`), rounded up: ``k + 1`` non-negative terms summed with at
    most ``k + 1`` roundings each (``gamma_{k+1} <= (k + 2) eps``), one more addition to ``E``,
    and a floor for products that underflow. ``E`` itself when there is no input rounding."""
    if E0 is None:
        return E
    k = len(Es)
    with np.errstate(over="ignore", invalid="ignore"):
        extra = np.array(E0, dtype=np.float64)
        for vi, Ei in zip(v, Es, strict=True):
            extra = extra + abs(float(vi)) * Ei
        extra = extra * (1.0 + (k + 2.0) * _EPS) + (k + 1) * _FLOOR
        out = extra if E is None else (E + extra) * (1.0 + _EPS)
    out[~np.isfinite(out)] = np.inf
    return out


def _point(data: AffineData, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``fl(Kd(v))``, ``fl(Kp(v))`` without bounds (for candidates and estimates)."""
    return formation_bound(data.Kd, data.D, v)[0], formation_bound(data.K0, data.K, v)[0]


def _abscissa(data: AffineData, v: np.ndarray) -> float:
    """Floating-point spectral abscissa at ``v`` (an estimate; used to skip hopeless pieces)."""
    n = data.n
    Kd, Kp = _point(data, v)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kp, -Kd]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), data.M]])
    try:
        ev = la.eigvals(A, B, check_finite=True)
    except (la.LinAlgError, ValueError):
        return math.inf
    ev = ev[np.isfinite(ev)]
    return float(np.max(ev.real)) if ev.size == 2 * n else math.inf


def _centre(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.minimum(np.maximum(lo + 0.5 * (hi - lo), lo), hi)


def prove_piece(data: AffineData, lo: Sequence[float], hi: Sequence[float], *,
                rtol: float = 0.0) -> tuple[bool, int, str]:
    """Prove every system of the box ``[lo, hi]`` asymptotically stable (module docstring).

    One candidate ``X`` at the centre; ``prove_lyapunov(M, fl(Kd(v)), fl(Kp(v)), X,
    E_Kd=..., E_Kp=...)`` at every vertex ``v`` (:func:`formation_bound`), stopping at the first
    failure. Sides with ``lo_i = hi_i`` contribute one coordinate.

    Returns
    -------
    (proved, number of vertex proofs run, reason)
    """
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    c = _centre(lo, hi)
    Kd_c, Kp_c = _point(data, c)
    try:
        X = lyapunov_candidate(data.M, Kd_c, Kp_c)
    except (la.LinAlgError, ValueError) as exc:
        return False, 0, f"no candidate X at the centre ({exc})"
    X = 0.5 * (X + X.T)
    sides = [(a,) if a == b else (a, b) for a, b in zip(lo, hi, strict=True)]
    count = 0
    for v in itertools.product(*sides):
        v = np.array(v)
        Kd_v, E_Kd = formation_bound(data.Kd, data.D, v)
        Kp_v, E_Kp = formation_bound(data.K0, data.K, v)
        E_Kd = _charge_input(E_Kd, data.err_Kd, data.err_D, v)
        E_Kp = _charge_input(E_Kp, data.err_K0, data.err_K, v)
        proof = prove_lyapunov(data.M, Kd_v, Kp_v, X, rtol=rtol, E_Kd=E_Kd, E_Kp=E_Kp)
        count += 1
        if not proof.certified:
            where = ", ".join(f"{nm}={x:.17g}" for nm, x in zip(data.names, v, strict=True))
            return False, count, f"vertex ({where}): {proof.reason}"
    return True, count, "X > 0 and W > 0 proved at every vertex"


# ---------------------------------------------------------------------------------------------
# adaptive covering
# ---------------------------------------------------------------------------------------------
Box = tuple[tuple[float, float], ...]


@dataclass
class _Cover:
    proved: list[Box]
    failed: list[Box]
    unexplored: list[Box]
    examined: int
    proofs: int
    stopped: str
    last_reason: str


def _cover(data: AffineData, lo: np.ndarray, hi: np.ndarray, min_width: np.ndarray,
           max_pieces: int, time_budget: float | None, rtol: float, depth_first: bool,
           t0: float) -> _Cover:
    """Adaptive bisection of ``[lo, hi]``: depth first, lowest piece first (``depth_first``),
    or largest piece first. A failed piece is split along the side with the largest
    ``width / min_width`` while that ratio exceeds 1; a piece whose centre and vertices all
    have a nonnegative floating-point spectral abscissa is not refined (recorded as failed):
    that only costs completeness, never soundness."""
    span = hi - lo
    out = _Cover([], [], [], 0, 0, "", "")
    counter = itertools.count()

    def key(a: np.ndarray, b: np.ndarray) -> tuple:
        if depth_first:
            return ()
        return (-float(np.prod((b - a) / span)), next(counter))

    todo: list[tuple[Any, np.ndarray, np.ndarray]] = [(key(lo, hi), lo, hi)]
    while todo:
        if depth_first:
            _, a, b = todo.pop()
        else:
            _, a, b = heapq.heappop(todo)
        if out.examined >= max_pieces:
            out.stopped = f"max_pieces={max_pieces} reached"
        elif time_budget is not None and time.perf_counter() - t0 > time_budget:
            out.stopped = f"time_budget={time_budget:g} s reached"
        if out.stopped:
            out.unexplored.append(_as_box(a, b))
            out.unexplored.extend(_as_box(x, y) for _, x, y in todo)
            break
        out.examined += 1
        c = _centre(a, b)
        if _abscissa(data, c) < 0.0:
            ok, count, reason = prove_piece(data, a, b, rtol=rtol)
            out.proofs += count
            if ok:
                out.proved.append(_as_box(a, b))
                continue
        else:
            reason = "unstable at the centre (floating-point eigenvalues)"
            corners = itertools.product(*zip(a, b, strict=True))
            if all(_abscissa(data, np.array(v)) >= 0.0 for v in corners):
                out.failed.append(_as_box(a, b))
                out.last_reason = reason + " and at every vertex: not refined"
                continue
        out.last_reason = reason
        ratio = (b - a) / min_width
        i = int(np.argmax(ratio))
        m = a[i] + 0.5 * (b[i] - a[i])
        if ratio[i] <= 1.0 or not (a[i] < m < b[i]):
            out.failed.append(_as_box(a, b))
            continue
        b1, a2 = b.copy(), a.copy()
        b1[i] = a2[i] = m  # the same float ends one piece and starts the next: an exact cover
        halves = [(a, b1), (a2, b)]
        if depth_first:
            todo.extend((key(x, y), x, y) for x, y in reversed(halves))
        else:
            for x, y in halves:
                heapq.heappush(todo, (key(x, y), x, y))
    return out


def _as_box(a: np.ndarray, b: np.ndarray) -> Box:
    return tuple((float(x), float(y)) for x, y in zip(a, b, strict=True))


def _check_limits(name: str, lo: Any, hi: Any) -> tuple[float, float]:
    try:
        lo, hi = float(lo), float(hi)
    except (TypeError, ValueError):
        raise ModelError(f"{name}: bounds must be numbers (got {lo!r}, {hi!r})") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ModelError(f"{name}: bounds must be finite (got lo={lo}, hi={hi})")
    if not lo < hi:
        raise ModelError(f"{name}: need lo < hi (got lo={lo}, hi={hi})")
    return lo, hi


def _default_width(lo: float, hi: float, depth: int) -> float:
    """``(hi - lo) 2^-depth`` without overflow (``hi - lo`` may exceed the float range) and at
    least the smallest subnormal (it may underflow to 0 for a tiny interval)."""
    w = hi * 2.0 ** -depth - lo * 2.0 ** -depth
    return max(w, math.ulp(0.0))


def _check_options(max_pieces: int, time_budget: float | None, rtol: float) -> None:
    if int(max_pieces) < 1:
        raise ModelError(f"max_pieces must be at least 1 (got {max_pieces})")
    if time_budget is not None and not (time_budget > 0):
        raise ModelError(f"time_budget must be positive (got {time_budget})")
    if not (math.isfinite(rtol) and rtol >= 0):
        raise ModelError(f"rtol must be finite and nonnegative (got {rtol})")


class _PieceCounts:
    """``n_pieces`` and ``n_failed`` of a result with ``pieces`` and ``failed``."""

    pieces: tuple
    failed: tuple

    @property
    def n_pieces(self) -> int:
        """Number of proved pieces."""
        return len(self.pieces)

    @property
    def n_failed(self) -> int:
        """Number of pieces that failed at the smallest width."""
        return len(self.failed)


@dataclass(frozen=True)
class IntervalProof(_PieceCounts):
    """The outcome of :func:`certify_interval`.

    Attributes
    ----------
    name : str
        The parameter.
    lo, hi : float
        The requested interval.
    proved_upto : float or None
        The largest ``t`` with ``[lo, t]`` proved (contiguous pieces from ``lo``; ``t = lo``
        when only the start point is proved); ``None`` when the start point is not proved.
    pieces : tuple of (float, float)
        Every proved piece, sorted; each is proved with its own ``X``.
    failed : tuple of (float, float)
        Pieces not proved down to ``min_width`` (or not refined: unstable at the centre and both
        ends in floating point).
    unexplored : tuple of (float, float)
        Pieces left when ``max_pieces`` or ``time_budget`` stopped the search.
    complete : bool
        The whole ``[lo, hi]`` is proved.
    fraction : float
        Proved length over ``hi - lo``.
    n_examined, n_proofs : int
        Pieces examined; vertex proofs run (``prove_lyapunov`` calls).
    min_width : float
    seconds : float
    reason : str
        What was proved, or why nothing was.
    stopped : str
        Empty, or which budget stopped the search.
    """

    name: str
    lo: float
    hi: float
    proved_upto: float | None
    pieces: tuple[tuple[float, float], ...]
    failed: tuple[tuple[float, float], ...]
    unexplored: tuple[tuple[float, float], ...]
    complete: bool
    fraction: float
    n_examined: int
    n_proofs: int
    min_width: float
    seconds: float
    reason: str
    stopped: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python fields (pieces as lists)."""
        return {
            "name": self.name, "lo": self.lo, "hi": self.hi, "proved_upto": self.proved_upto,
            "pieces": [list(p) for p in self.pieces], "failed": [list(p) for p in self.failed],
            "unexplored": [list(p) for p in self.unexplored], "complete": self.complete,
            "fraction": self.fraction, "n_pieces": self.n_pieces, "n_failed": self.n_failed,
            "n_examined": self.n_examined, "n_proofs": self.n_proofs,
            "min_width": self.min_width, "seconds": self.seconds, "reason": self.reason,
            "stopped": self.stopped,
        }


def certify_interval(family: Any, lo: float, hi: float, *, min_width: float | None = None,
                     max_pieces: int = 20000, time_budget: float | None = None,
                     rtol: float = 0.0) -> IntervalProof:
    """Prove asymptotic stability for every parameter of ``[lo, hi]`` that it can, piecewise.

    On each piece ``[a, b]``: ``X`` at the centre, ``X > 0`` and ``W > 0`` proved rigorously at
    ``a`` and ``b``; since ``W(t)`` is affine in ``t`` for a fixed ``X``, ``W(t) > 0`` on
    ``[a, b]`` (docs/theory.md, "Proofs over parameter sets"). Failed pieces are bisected down to
    ``min_width``; pieces are searched left to right, so :attr:`IntervalProof.proved_upto` is
    the end of the proved run from ``lo``. The start point ``lo`` is proved first, alone: if that
    fails nothing is proved and the search stops.

    Parameters
    ----------
    family : AffineFamily or ParametricSystem
        One parameter; ``M`` fixed, ``Kd`` and ``Kp`` affine in it (:func:`affine_data`).
    lo, hi : float
        Finite, ``lo < hi``.
    min_width : float, optional
        Smallest piece (default ``(hi - lo) 2^-24``).
    max_pieces : int
        Largest number of pieces examined.
    time_budget : float, optional
        Seconds; the search stops after the first piece past it.
    rtol : float
        Relative band of :func:`prove_lyapunov`.

    Returns
    -------
    IntervalProof

    Raises
    ------
    ModelError
        Bad bounds or options, more than one parameter, or a family that is not affine.
    """
    t0 = time.perf_counter()
    data = affine_data(family)
    if data.dim != 1:
        raise ModelError(f"certify_interval needs a one-parameter family (got {data.dim} "
                         f"parameters: {', '.join(data.names)}); use certify_box")
    lo, hi = _check_limits("certify_interval", lo, hi)
    _check_options(max_pieces, time_budget, rtol)
    width = _default_width(lo, hi, _INTERVAL_DEPTH) if min_width is None else float(min_width)
    if not (math.isfinite(width) and width > 0):
        raise ModelError(f"min_width must be positive and finite (got {min_width})")
    name = data.names[0]

    def result(**kw: Any) -> IntervalProof:
        return IntervalProof(name=name, lo=lo, hi=hi, min_width=width,
                             seconds=time.perf_counter() - t0, **kw)

    start = np.array([lo])
    ok, count, why = prove_piece(data, start, start, rtol=rtol)
    if not ok:
        a = _abscissa(data, start)
        what = (f"the start point {name}={lo:g} is not stable (floating-point spectral abscissa "
                f"{a:.3g})" if a >= 0 else f"the start point {name}={lo:g} is not proved ({why})")
        return result(proved_upto=None, pieces=(), failed=((lo, lo),), unexplored=(),
                      complete=False, fraction=0.0, n_examined=1, n_proofs=count,
                      reason=f"nothing proved: {what}")
    cov = _cover(data, np.array([lo]), np.array([hi]), np.array([width]), int(max_pieces),
                 time_budget, rtol, True, t0)
    pieces = sorted(p[0] for p in cov.proved)
    upto = lo
    for a, b in pieces:
        if a == upto:
            upto = b
    proved_len = sum(b - a for a, b in pieces)
    complete = upto == hi
    if complete:
        reason = f"[{lo:g}, {hi:g}] proved with {len(pieces)} piece(s)"
    else:
        reason = (f"[{lo:g}, {upto:.10g}] proved with {len(pieces)} piece(s); beyond it: "
                  f"{cov.stopped or cov.last_reason}")
    return result(proved_upto=upto, pieces=tuple(pieces),
                  failed=tuple(sorted(p[0] for p in cov.failed)),
                  unexplored=tuple(sorted(p[0] for p in cov.unexplored)), complete=complete,
                  fraction=proved_len / (hi - lo), n_examined=cov.examined + 1,
                  n_proofs=cov.proofs + count, reason=reason, stopped=cov.stopped)


@dataclass(frozen=True)
class BoxProof(_PieceCounts):
    """The outcome of :func:`certify_box`.

    Attributes
    ----------
    names : tuple of str
    box : tuple of (float, float)
        The requested box, one ``(lo, hi)`` per variable.
    pieces : tuple of boxes
        Every proved sub-box (each a tuple of ``(lo, hi)``), each with its own ``X``.
    failed, unexplored : tuple of boxes
        Sub-boxes not proved down to ``min_width`` (or not refined: unstable at the centre and
        every vertex in floating point); sub-boxes left when a budget stopped the search.
    fraction : float
        Proved volume over the box's volume.
    whole : bool
        The whole box is proved.
    n_examined, n_proofs : int
    seconds : float
    reason : str
    stopped : str
    """

    names: tuple[str, ...]
    box: tuple[tuple[float, float], ...]
    pieces: tuple[Box, ...]
    failed: tuple[Box, ...]
    unexplored: tuple[Box, ...]
    fraction: float
    whole: bool
    n_examined: int
    n_proofs: int
    seconds: float
    reason: str
    stopped: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python fields (boxes as nested lists)."""
        def boxes(bs: Sequence[Box]) -> list:
            return [[list(s) for s in b] for b in bs]

        return {
            "names": list(self.names), "box": [list(s) for s in self.box],
            "pieces": boxes(self.pieces), "failed": boxes(self.failed),
            "unexplored": boxes(self.unexplored), "fraction": self.fraction,
            "whole": self.whole, "n_pieces": self.n_pieces, "n_failed": self.n_failed,
            "n_examined": self.n_examined, "n_proofs": self.n_proofs, "seconds": self.seconds,
            "reason": self.reason, "stopped": self.stopped,
        }


def certify_box(family: Any, box: Sequence[Sequence[float]], *,
                min_width: float | Sequence[float] | None = None, max_pieces: int = 4000,
                time_budget: float | None = None, rtol: float = 0.0) -> BoxProof:
    """Prove asymptotic stability on as much of a parameter box as it can, by sub-boxes.

    Each sub-box gets one ``X`` (at its centre) and ``2^d`` rigorous vertex proofs; ``W(x)`` is
    affine in ``x`` for a fixed ``X``, so the vertices prove the sub-box (docs/theory.md,
    "Proofs over parameter sets"). Failed sub-boxes are bisected along the side with the
    largest ``width / min_width``; the largest sub-boxes are examined first.

    Parameters
    ----------
    family : AffineFamily or ParametricSystem
        ``M`` fixed, ``Kd`` and ``Kp`` affine in the ``d`` variables (:func:`affine_data`).
    box : sequence of (lo, hi)
        One finite pair with ``lo < hi`` per variable.
    min_width : float or sequence of float, optional
        Smallest side per variable (default ``(hi - lo) 2^-8``).
    max_pieces : int
        Largest number of sub-boxes examined.
    time_budget : float, optional
        Seconds.
    rtol : float
        Relative band of :func:`prove_lyapunov`.

    Returns
    -------
    BoxProof

    Raises
    ------
    ModelError
        Bad box or options, or a family that is not affine.
    """
    t0 = time.perf_counter()
    data = affine_data(family)
    try:
        pairs = [tuple(p) for p in box]
    except TypeError:
        raise ModelError("box must be a sequence of (lo, hi) pairs") from None
    if len(pairs) != data.dim or any(len(p) != 2 for p in pairs):
        raise ModelError(f"box needs {data.dim} (lo, hi) pair(s), one per variable "
                         f"({', '.join(data.names)}); got {box!r}")
    lims = [_check_limits(f"certify_box, variable {nm}", a, b)
            for nm, (a, b) in zip(data.names, pairs, strict=True)]
    _check_options(max_pieces, time_budget, rtol)
    lo = np.array([a for a, _ in lims])
    hi = np.array([b for _, b in lims])
    if min_width is None:
        width = np.array([_default_width(a, b, _BOX_DEPTH) for a, b in zip(lo, hi, strict=True)])
    else:
        width = np.broadcast_to(np.asarray(min_width, dtype=np.float64), lo.shape).copy()
    if not (np.all(np.isfinite(width)) and np.all(width > 0)):
        raise ModelError(f"min_width must be positive and finite (got {min_width})")
    cov = _cover(data, lo, hi, width, int(max_pieces), time_budget, rtol, False, t0)
    span = hi - lo
    frac = float(sum(np.prod([(b - a) / s for (a, b), s in zip(p, span, strict=True)])
                     for p in cov.proved))
    whole = bool(cov.proved) and not cov.failed and not cov.unexplored  # the pieces tile the box
    if whole:
        reason = f"the whole box is proved with {len(cov.proved)} sub-box(es)"
    elif cov.proved:
        reason = (f"{100 * frac:.4g} % of the box volume proved with {len(cov.proved)} "
                  f"sub-box(es); {cov.stopped or 'the rest failed: ' + cov.last_reason}")
    else:
        reason = f"nothing proved: {cov.stopped or cov.last_reason}"
    return BoxProof(names=data.names, box=tuple(lims), pieces=tuple(cov.proved),
                    failed=tuple(cov.failed), unexplored=tuple(cov.unexplored), fraction=frac,
                    whole=whole, n_examined=cov.examined, n_proofs=cov.proofs,
                    seconds=time.perf_counter() - t0, reason=reason, stopped=cov.stopped)
