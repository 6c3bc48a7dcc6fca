"""Soundness at the edges of float64: no path certifies a system that is not asymptotically stable.

The systems are drawn on purpose from the regimes where a rounding-error model can fail:

* **tight** systems, where Theorem 1 and the damping-weighted bound are *exact*: ``M = m I``,
  ``Kd = d I``, ``Kp = k I + c J`` (``J`` skew with all nonzero singular values 1). Each
  eigen-direction of ``J`` gives ``m l^2 + d l + (k + i c nu) = 0``, which has a root on the
  imaginary axis exactly when ``|c nu| = d sqrt(k/m)``; so ``c* = d sqrt(k/m)`` is the exact
  stability boundary and both criteria have ratio ``c/c*``. ``c = c* (1 + delta)`` with
  ``|delta|`` in ``1e-12 .. 1e-6`` (mostly) puts the system within ``delta`` of the boundary;
  congruences ``T^T X T`` (diagonal powers of two over hundreds of binary orders, arbitrary
  decimal factors, dense ``T``) and the scalings ``M u, Kd u a, Kp u a^2`` (an overall factor
  and a time scale, which keep every eigenvalue's sign) then hide the structure. Variants: a
  tight 2x2 block *embedded* beside stiffer, better damped blocks (the criteria stay exact);
* **subnormal** and **overflow-adjacent** figures (the scalings push the largest entry of one
  matrix below ``2^-1022`` or above ``2^1000``, or the whole mass matrix into the subnormal
  range), huge dynamic range inside one matrix;
* ``M``/``Kd`` **asymmetric** within the ``1e-10`` symmetry tolerance (the truth is the system
  *as entered*), nearly singular ``Kd``, ill-conditioned ``M``, and random systems at the
  library's own boundary.

Every path is run: dense ``certify`` (all methods), ``certify_batch`` (mixed regimes in one
stack, so per-item equilibration matters), ``sweep`` (callable models, chunked), ``decay_rate``
(the certified ``sigma`` must satisfy: every eigenvalue has ``Re < -sigma``),
``certify_polytope`` (every vertex and interior points, exact ``K0 + sum x_i K_i``),
``certify(..., input_error=...)`` (adversarial perturbations inside the error ball), the sparse
path (``n >= 500``, block diagonal with hidden structure) and the proved bounds of
:mod:`asymdesign.rigorous`.

The judge of every *certified* case is an exact rational Routh–Hurwitz test of
``det(l^2 M + l Kd + Kp)`` written here (floats are exact dyadic rationals; any real ``M``, so
an asymmetric mass is judged as entered), cross-checked against
``asymdesign.rational.hurwitz_exact`` and against mpmath eigenvalues (exactly
equilibrated, two precisions that must agree). Only certified cases are judged (that is where
soundness matters); each test also asserts it is not vacuous (enough certified cases, and
near-boundary cases on both sides). A ``ModelError`` or an item marked invalid counts as "not
certified"; any other exception is counted and must not occur.

Bugs found by this suite are reproduced at the end: ``xfail(strict=True)`` while open (the
property tests avoid exactly those inputs; each exclusion names its reproducer), plain
``test_fixed_*`` regression tests for those fixed in the working tree during the review.
``python -m pytest tests/test_soundness_edges.py -q -s`` prints the counts;
``benchmarks/bench_soundness_edges.py`` runs the same generators at scale.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import mpmath
import numpy as np
import pytest
import scipy.sparse as sp

import asymdesign as ad
from asymdesign.criteria import InputUncertainty, decay_rate
from asymdesign.design import AffineFamily, certify_polytope
from asymdesign.rational import hurwitz_exact
from asymdesign.rigorous import lambda_min_lower_bound, lambda_min_lower_bound_2x2

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning",
                                        "ignore::scipy.linalg.LinAlgWarning")

METHODS = ("shapiro", "damping_weighted", "best")
J2 = np.array([[0.0, 1.0], [-1.0, 0.0]])
U = 2.0**-1074  # smallest positive subnormal
TINY = 2.0**-1022  # smallest positive normal
SYM_TOL = 1e-10  # asymdesign.system.SYMMETRY_RTOL


# =============================================================================================
# exact judge: Routh–Hurwitz on the exact characteristic polynomial
# =============================================================================================
def _fr(x: Any) -> Fraction:
    return x if isinstance(x, Fraction) else Fraction(float(x))


def _rational(X: Any) -> list[list[Fraction]]:
    if sp.issparse(X):
        X = X.toarray()
    if isinstance(X, np.ndarray):
        return [[Fraction(float(v)) for v in row] for row in X]
    return [[_fr(v) for v in row] for row in X]


def _det_int(A: list[list[int]]) -> int:
    """Fraction-free (Bareiss) determinant with row pivoting."""
    A = [row[:] for row in A]
    n = len(A)
    sign, prev = 1, 1
    for k in range(n - 1):
        if A[k][k] == 0:
            for i in range(k + 1, n):
                if A[i][k] != 0:
                    A[k], A[i] = A[i], A[k]
                    sign = -sign
                    break
            else:
                return 0
        akk, row_k = A[k][k], A[k]
        for i in range(k + 1, n):
            row_i, aik = A[i], A[i][k]
            for j in range(k + 1, n):
                row_i[j] = (row_i[j] * akk - aik * row_k[j]) // prev
        prev = akk
    return sign * A[n - 1][n - 1]


def _integer_matrices(mats: list[list[list[Fraction]]]) -> list[list[list[int]]]:
    """The matrices times their common denominator (a positive factor)."""
    den = 1
    for X in mats:
        for row in X:
            for v in row:
                den = den * v.denominator // math.gcd(den, v.denominator)
    return [[[int(v * den) for v in row] for row in X] for X in mats]


def charpoly_int(Mi: list[list[int]], Di: list[list[int]], Ki: list[list[int]]) -> list[int]:
    """Integer coefficients (highest degree first) of ``(2n)! det(l^2 M + l Kd + Kp)`` for
    integer matrices: values at ``x = -n .. n`` (Bareiss), forward differences, Newton form
    ``sum_j D^j v_0 / j! prod_{i<j} (x - x_i)`` times ``(2n)!`` (all integer)."""
    n = len(Mi)
    xs = list(range(-n, n + 1))
    vals = [_det_int([[x * x * m + x * d + k for m, d, k in zip(rm, rd, rk, strict=True)]
                      for rm, rd, rk in zip(Mi, Di, Ki, strict=True)]) for x in xs]
    deg = len(xs) - 1
    diffs, cur = [vals[0]], vals
    for _ in range(deg):
        cur = [cur[i + 1] - cur[i] for i in range(len(cur) - 1)]
        diffs.append(cur[0])
    fact = math.factorial(deg)
    poly, basis = [0] * (deg + 1), [1]  # lowest degree first
    for j in range(deg + 1):
        c = diffs[j] * (fact // math.factorial(j))
        for k, b in enumerate(basis):
            poly[k] += c * b
        new = [0] * (len(basis) + 1)
        for k, b in enumerate(basis):
            new[k + 1] += b
            new[k] -= xs[j] * b
        basis = new
    while len(poly) > 1 and poly[-1] == 0:
        poly.pop()
    return poly[::-1]


def exact_charpoly(M: Any, Kd: Any, Kp: Any) -> list[Fraction]:
    """Coefficients (highest degree first) of ``det(l^2 M + l Kd + Kp)`` up to a positive
    factor, exactly (any real matrices: floats are exact dyadic rationals)."""
    return [Fraction(c) for c in charpoly_int(*_integer_matrices(
        [_rational(X) for X in (M, Kd, Kp)]))]


def taylor_shift(coeffs: list[Any], s: Fraction) -> list[Fraction]:
    """Coefficients of ``q(mu) = p(mu - s)`` (highest first), exactly."""
    a = [Fraction(c) for c in coeffs]
    deg = len(a) - 1
    for i in range(deg):
        for j in range(1, deg - i + 1):
            a[j] -= s * a[j - 1]
    return a


def routh_hurwitz(coeffs: list[Any]) -> bool:
    """True iff every root of the real polynomial has negative real part (exact; a zero in
    the Routh first column, e.g. a root on the axis, counts as not stable). Integer rows
    (fraction-free: ``r1[0] r0[j+1] - r0[0] r1[j+1]``, a positive multiple of the classical
    row since ``r1[0] > 0`` is checked first) reduced by their gcd."""
    den = 1
    for x in coeffs:
        den = den * Fraction(x).denominator // math.gcd(den, Fraction(x).denominator)
    c = [int(Fraction(x) * den) for x in coeffs]
    c = [-x for x in c] if c[0] < 0 else c
    deg = len(c) - 1
    if deg == 0:
        return c[0] != 0
    if any(x <= 0 for x in c):  # necessary: every coefficient positive
        return False
    w = deg // 2 + 1
    r0 = c[0::2] + [0] * (w - len(c[0::2]))
    r1 = c[1::2] + [0] * (w - len(c[1::2]))
    for _ in range(2, deg + 1):
        if r1[0] <= 0:
            return False
        new = [r1[0] * r0[j + 1] - r0[0] * r1[j + 1] for j in range(w - 1)] + [0]
        g = 0
        for v in new:
            g = math.gcd(g, v)
        if g > 1:
            new = [v // g for v in new]
        r0, r1 = r1, new
    return r1[0] > 0


def _dyadic_equilibrated(mats: list[list[list[Fraction]]]):
    """Exact power-of-two equilibration ``D X D`` (``M_ii -> [1/2, 2)``) and time scale
    ``M, 2^-t Kd, 4^-t Kp`` of dyadic matrices, as integer matrices; returns them and ``t``
    (eigenvalues of the scaled system are ``2^-t`` times the original ones). Congruence and a
    positive time scale leave every sign of ``Re(lambda) + sigma 2^-t`` unchanged. ``None``
    when an entry is not dyadic."""
    parts = []
    for X in mats:
        rows = []
        for row in X:
            out = []
            for v in row:
                num, den = v.numerator, v.denominator
                if den & (den - 1):
                    return None
                out.append((num, -(den.bit_length() - 1)))  # v = num 2^e
            rows.append(out)
        parts.append(rows)
    n = len(mats[0])

    def log2(num: int, e: int) -> int:
        return e + abs(num).bit_length()

    k = []
    for i in range(n):
        num, e = parts[0][i][i]
        k.append(-(log2(num, e) // 2) if num > 0 else 0)

    def top(idx: int, extra: int) -> int | None:
        vals = [log2(num, e) + k[i] + k[j] for i, row in enumerate(parts[idx])
                for j, (num, e) in enumerate(row) if num]
        return (max(vals) + extra) if vals else None

    tk, td = top(2, 0), top(1, 0)
    cand = [v for v in ((tk // 2) if tk is not None else None, td) if v is not None]
    t = max(cand) if cand else 0
    shift = (0, -t, -2 * t)
    exps = [[[(num, e + k[i] + k[j] + shift[m]) for j, (num, e) in enumerate(row)]
             for i, row in enumerate(parts[m])] for m in range(3)]
    lo = min((e for X in exps for row in X for num, e in row if num), default=0)
    ints = [[[num << (e - lo) if num else 0 for num, e in row] for row in X] for X in exps]
    return ints, t


def exact_stable(M: Any, Kd: Any, Kp: Any, sigma: float | Fraction = 0) -> bool:
    """Every eigenvalue of ``det(l^2 M + l Kd + Kp) = 0`` has ``Re < -sigma`` (exact; any real
    ``M``, e.g. asymmetric as entered). Dyadic inputs (floats, and sums and products of
    floats) are first equilibrated by exact powers of two (smaller integers, same answer)."""
    mats = [_rational(X) for X in (M, Kd, Kp)]
    eq = _dyadic_equilibrated(mats)
    if eq is None:
        ints, s = _integer_matrices(mats), _fr(sigma)
    else:
        ints, t = eq
        s = _fr(sigma) * (Fraction(1, 2**t) if t >= 0 else Fraction(2 ** -t))
    c = charpoly_int(*ints)
    return routh_hurwitz(taylor_shift(c, s) if s else c)


# =============================================================================================
# high-precision judge (cross-check): mpmath eigenvalues of the equilibrated companion
# =============================================================================================
def _dynamic_range_digits(*mats: np.ndarray) -> int:
    vals = np.concatenate([np.abs(np.asarray(X, dtype=np.float64)).ravel() for X in mats])
    vals = vals[vals > 0]
    return math.ceil(math.log10(vals.max()) - math.log10(vals.min())) if vals.size else 0


def _pow2_equilibrate(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray):
    """``D X D`` (``D = diag(2^k)``, ``M_ii -> [1, 4)``), then ``M, 2^-t Kd, 4^-t Kp``; both
    exact in mpmath. Returns the matrices as mpmath matrices and ``t`` (eigenvalues of the
    original = ``2^t`` times those of the scaled system)."""
    k = [-(math.frexp(float(M[i, i]))[1] // 2) for i in range(M.shape[0])]

    def scaled(X):
        return mpmath.matrix([[mpmath.ldexp(mpmath.mpf(float(X[i, j])), k[i] + k[j])
                               for j in range(X.shape[1])] for i in range(X.shape[0])])

    Ms, Ds, Ks = scaled(M), scaled(Kd), scaled(Kp)
    big_k = max((abs(v) for v in Ks), default=mpmath.mpf(0))
    big_d = max((abs(v) for v in Ds), default=mpmath.mpf(0))
    candidates = []
    if big_k > 0:
        candidates.append(int(mpmath.floor(mpmath.log(big_k, 2) / 2)))
    if big_d > 0:
        candidates.append(int(mpmath.floor(mpmath.log(big_d, 2))))
    t = max(candidates) if candidates else 0
    return Ms, Ds * mpmath.ldexp(1, -t), Ks * mpmath.ldexp(1, -2 * t), t


def _gauss_solve(A: mpmath.matrix, B: mpmath.matrix) -> mpmath.matrix:
    """``A^{-1} B`` by Gaussian elimination with partial pivoting and no tolerance
    (mpmath's own solvers refuse pivots below an absolute threshold)."""
    n = A.rows
    A, B = A.copy(), B.copy()
    for k in range(n):
        p = max(range(k, n), key=lambda i: abs(A[i, k]))
        if A[p, k] == 0:
            raise ZeroDivisionError("singular mass matrix")
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            for j in range(B.cols):
                B[k, j], B[p, j] = B[p, j], B[k, j]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            for j in range(k, n):
                A[i, j] -= f * A[k, j]
            for j in range(B.cols):
                B[i, j] -= f * B[k, j]
    X = mpmath.zeros(n, B.cols)
    for i in range(n - 1, -1, -1):
        for j in range(B.cols):
            X[i, j] = (B[i, j] - mpmath.fsum(A[i, l] * X[l, j] for l in range(i + 1, n))) / A[i, i]
    return X


def mp_abscissa(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray, dps: int | None = None) -> Any:
    """Spectral abscissa in ``dps`` digits (default 50 plus the entries' dynamic range),
    recomputed at twice the precision; the two must agree (else AssertionError)."""
    M, Kd, Kp = (np.asarray(X, dtype=np.float64) for X in (M, Kd, Kp))
    dps = dps or 50 + _dynamic_range_digits(M, Kd, Kp)
    results = []
    for prec in (dps, 2 * dps):
        with mpmath.workdps(prec):
            Ms, Ds, Ks, t = _pow2_equilibrate(M, Kd, Kp)
            n = Ms.rows
            B, C = _gauss_solve(Ms, Ks), _gauss_solve(Ms, Ds)
            A = mpmath.zeros(2 * n, 2 * n)
            for i in range(n):
                A[i, n + i] = 1
                for j in range(n):
                    A[n + i, j] = -B[i, j]
                    A[n + i, n + j] = -C[i, j]
            ev = mpmath.eig(A, left=False, right=False)
            results.append(mpmath.ldexp(max(mpmath.re(e) for e in ev), t))
    with mpmath.workdps(dps):
        a, b = results
        scale = max(abs(a), abs(b))
        assert abs(a - b) <= max(mpmath.mpf(10) ** (-dps // 3) * scale,
                                 mpmath.mpf(10) ** (-dps)), \
            f"mpmath judge did not settle: {mpmath.nstr(a, 12)} vs {mpmath.nstr(b, 12)}"
    return results[1]


# =============================================================================================
# generators of hard systems
# =============================================================================================
@dataclass
class Case:
    """One system: ``M`` may be asymmetric (entered as is); ``delta`` the relative distance of
    the tight part from the exact boundary (``nan`` when the criterion is not exact)."""

    M: np.ndarray
    Kd: np.ndarray
    Kp: np.ndarray
    regime: str
    delta: float = math.nan
    label: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.M.shape[0]

    @property
    def finite(self) -> bool:
        return all(np.all(np.isfinite(X)) for X in (self.M, self.Kd, self.Kp))


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(10.0 ** rng.uniform(lo, hi))


def _orthogonal(rng: np.random.Generator, n: int) -> np.ndarray:
    Q, R = np.linalg.qr(rng.standard_normal((n, n)))
    return Q * np.sign(np.diag(R))


def _unit_skew(rng: np.random.Generator, n: int) -> np.ndarray:
    """Skew ``J`` whose nonzero singular values are all 1 (one zero mode for odd ``n``)."""
    J = np.zeros((n, n))
    for i in range(0, n - 1, 2):
        J[i:i + 2, i:i + 2] = J2
    if n > 1 and rng.random() < 0.5:
        Q = _orthogonal(rng, n)
        J = Q @ J @ Q.T
        J = 0.5 * (J - J.T)
    return J


def _draw_delta(rng: np.random.Generator) -> float:
    r = rng.random()
    if r < 0.75:
        mag = _log_uniform(rng, -12, -6)  # the band that matters
    elif r < 0.92:
        mag = _log_uniform(rng, -6, -1)
    else:
        mag = float(rng.uniform(0.1, 0.9))
    return mag if rng.random() < 0.5 else -mag


def _spd(rng: np.random.Generator, n: int, log_cond: float) -> np.ndarray:
    d = 10.0 ** rng.uniform(0.0, log_cond, n)
    d[0], d[-1] = 1.0, 10.0**log_cond
    Q = _orthogonal(rng, n)
    A = (Q * d) @ Q.T
    return 0.5 * (A + A.T)


def _tight_whitened(rng: np.random.Generator, n: int, embedded: bool):
    """Whitened figures (``M = m I``): ``(m, Kd, Ks, Ka, delta)`` with the exact boundary at
    ``delta = 0``. ``embedded``: a tight 2x2 block beside blocks with larger ``alpha``,
    ``beta`` and own ratios <= 0.7 (the criteria stay exact)."""
    if rng.random() < 0.3:  # exactly representable boundary c* = 2^(c + b - a)
        m, k, d = 4.0 ** int(rng.integers(-3, 4)), 4.0 ** int(rng.integers(-5, 6)), \
            2.0 ** int(rng.integers(-10, 11))
    else:
        m, k, d = (_log_uniform(rng, -3, 3) for _ in range(3))
    delta = _draw_delta(rng)
    c = d * math.sqrt(k / m) * (1.0 + delta)
    if not embedded or n < 3:
        J = _unit_skew(rng, n)
        return m, d * np.eye(n), k * np.eye(n), c * J, delta
    kd, ks, ka = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    kd[:2, :2], ks[:2, :2], ka[:2, :2] = d * np.eye(2), k * np.eye(2), c * J2
    rest = n - 2
    dd = d * (1.0 + 10.0 ** rng.uniform(-1, 2, rest))
    kk = k * (1.0 + 10.0 ** rng.uniform(-1, 2, rest))
    kd[2:, 2:], ks[2:, 2:] = np.diag(dd), np.diag(kk)
    if rest >= 2:  # a skew coupling among the stiffer modes, own ratio <= 0.7
        lim = float(np.min(dd[:2]) * math.sqrt(np.min(kk[:2]) / m))
        ka[2:4, 2:4] = min(0.7 * lim, abs(c)) * J2
    Q = _orthogonal(rng, n) if rng.random() < 0.5 else np.eye(n)
    return (m, Q @ kd @ Q.T, Q @ ks @ Q.T, Q @ ka @ Q.T, delta)


def _congruence(rng: np.random.Generator, n: int, kind: str, dyn: int) -> np.ndarray | None:
    if kind == "none":
        return None
    T = None
    if kind in ("pow2", "dense+pow2"):
        e = rng.integers(-dyn, dyn + 1, n) // 2
        T = np.diag(2.0 ** e.astype(float))
    if kind == "decimal":
        T = np.diag(10.0 ** rng.uniform(-dyn * 0.15, dyn * 0.15, n))
    if kind in ("dense", "dense+pow2"):
        A = np.eye(n) + rng.standard_normal((n, n)) * _log_uniform(rng, -3, 0.5)
        T = A if T is None else A @ T
    return T


def _apply(T: np.ndarray | None, X: np.ndarray, symmetric: bool) -> np.ndarray:
    if T is None:
        return X
    Y = T.T @ X @ T
    return 0.5 * (Y + Y.T) if symmetric else 0.5 * (Y - Y.T)


def _scale(rng: np.random.Generator, M, Kd, Kp, kind: str):
    """``M u, Kd u a, Kp u a^2`` (eigenvalues scale by ``a``; stability unchanged)."""
    big = {k: float(np.max(np.abs(X))) or 1.0 for k, X in (("M", M), ("Kd", Kd), ("Kp", Kp))}
    if kind == "none":
        return M, Kd, Kp, 1.0, 1.0
    if kind == "pow2":
        u, a = 2.0 ** int(rng.integers(-900, 901)), 2.0 ** int(rng.integers(-450, 451))
    elif kind == "decimal":
        u, a = _log_uniform(rng, -280, 280), _log_uniform(rng, -140, 140)
    elif kind == "subnormal":  # the largest |Kp| entry lands in [2^-1070, 2^-1022)
        u = 2.0 ** int(rng.integers(-300, 301)) / big["M"]
        target = 2.0 ** rng.uniform(-1070, -1022)
        a = math.sqrt(target / (u * big["Kp"]))
    elif kind == "tiny":  # an overall factor: the largest |M| entry in [2^-1070, 2^-1025]
        u, a = 2.0 ** rng.uniform(-1070, -1025) / big["M"], 1.0
    elif kind == "overflow":  # one matrix within a few binary orders of the float range
        which = rng.choice(["M", "Kd", "Kp"])
        top = 2.0 ** rng.uniform(1000, 1023.5)
        a = _log_uniform(rng, -40, 40)
        factor = {"M": 1.0, "Kd": a, "Kp": a * a}[which]
        u = top / (big[which] * factor)
    else:
        raise ValueError(kind)
    with np.errstate(all="ignore"):
        return M * u, (Kd * u) * a, ((Kp * u) * a) * a, u, a


def tight_case(rng: np.random.Generator, n: int, *, embedded: bool = False,
               congruence: str | None = None, scale: str | None = None,
               dyn: int | None = None) -> Case:
    """A tight system at relative distance ``delta`` from its exact boundary, hidden by a
    congruence and scaled (see the module docstring)."""
    m, kd, ks, ka, delta = _tight_whitened(rng, n, embedded)
    congruence = congruence or str(rng.choice(["none", "pow2", "decimal", "dense",
                                               "dense+pow2"]))
    dyn = int(dyn if dyn is not None else rng.choice([40, 200, 600]))
    T = _congruence(rng, n, congruence, dyn)
    M = _apply(T, m * np.eye(n), True)
    Kd = _apply(T, kd, True)
    Kp = _apply(T, ks, True) + _apply(T, ka, False)
    scale = scale or str(rng.choice(["none", "pow2", "decimal", "subnormal", "overflow", "tiny"],
                                    p=[0.28, 0.18, 0.18, 0.13, 0.13, 0.1]))
    M, Kd, Kp, u, a = _scale(rng, M, Kd, Kp, scale)
    label = f"tight n={n} emb={embedded} T={congruence}/{dyn} scale={scale} delta={delta:.3g}"
    return Case(M, Kd, Kp, "embedded" if embedded else "tight", delta, label,
                {"congruence": congruence, "scale": scale, "u": u, "a": a})


def asym_case(rng: np.random.Generator, n: int) -> Case:
    """A tight case whose ``M`` and/or ``Kd`` get a skew part at 50..99 % of the symmetry
    tolerance (the truth is the entered system)."""
    case = tight_case(rng, n, embedded=bool(rng.random() < 0.3), scale=str(
        rng.choice(["none", "pow2", "decimal"])))
    if n < 2:
        return case
    which = str(rng.choice(["M", "Kd", "both"]))
    mats = {"M": case.M, "Kd": case.Kd}
    for key in ("M", "Kd"):
        if which in (key, "both"):
            X = mats[key]
            d = np.sqrt(np.abs(np.diag(X)))
            S = rng.standard_normal((n, n))
            S = S - S.T
            S = S / np.abs(S).max() * (0.5 * SYM_TOL * rng.uniform(0.5, 0.99))
            with np.errstate(all="ignore"):
                mats[key] = X + S * np.outer(d, d)
    return Case(mats["M"], mats["Kd"], case.Kp, "asym", case.delta,
                case.label.replace("tight", "asym") + f" skew={which}", case.meta)


def random_case(rng: np.random.Generator, n: int, *, model: Any = None) -> Case:
    """Random ill-conditioned ``M``, ``Kd``, ``Ks`` (condition up to 1e12; ``Kd`` sometimes
    nearly singular, 1e14) with the skew part at ``(1 + delta)`` times the library's own
    damping-weighted admissible scale, then a decimal diagonal scaling over many decades."""
    M = _spd(rng, n, rng.uniform(0, 12))
    Kd = _spd(rng, n, rng.uniform(12, 14) if rng.random() < 0.25 else rng.uniform(0, 8))
    Ks = _spd(rng, n, rng.uniform(0, 10)) * _log_uniform(rng, -2, 2)
    delta = _draw_delta(rng)
    if n == 1:
        Kp = Ks
    else:
        S = rng.standard_normal((n, n))
        S = S - S.T
        S = S / np.linalg.norm(S, 2)
        try:
            c = ad.certify(ad.System(M, Kd, Ks + S), "damping_weighted")
            t = c.admissible_scale if c.applicable and math.isfinite(c.admissible_scale) else 1.0
        except ad.ModelError:
            t = 1.0
        Kp = Ks + (t * (1.0 + delta)) * S
    d = 10.0 ** rng.uniform(-60, 60, n) if rng.random() < 0.5 else np.ones(n)
    D = np.outer(d, d)
    return Case(M * D, Kd * D, Kp * D, "random", math.nan,
                f"random n={n} delta={delta:.3g}", {"delta_lib": delta})


def scalar_case(rng: np.random.Generator) -> Case:
    """``n = 1``: ``m, d, k`` over the whole float range (``k`` sometimes subnormal or
    negative; ``Ka = 0`` so the criteria are ``k > 0``, exact)."""
    m, d = _log_uniform(rng, -300, 300), _log_uniform(rng, -300, 300)
    r = rng.random()
    if r < 0.2:
        k = float(rng.integers(1, 2000)) * U
    elif r < 0.3:
        k = -_log_uniform(rng, -320, 0)
    else:
        k = _log_uniform(rng, -300, 300)
    return Case(np.array([[m]]), np.array([[d]]), np.array([[k]]), "scalar", math.nan,
                f"scalar m={m:.3g} d={d:.3g} k={k:.3g}")


REGIMES = ("tight", "embedded", "asym", "random", "scalar")


def draw_case(seed: int, n: int | None = None, regime: str | None = None) -> Case:
    """Case number ``seed`` (deterministic): regime and size drawn from the seed unless
    given."""
    rng = np.random.default_rng([20250101, seed])
    n = int(n if n is not None else rng.integers(1, 7))
    if regime is None:
        regime = str(rng.choice(REGIMES, p=[0.45, 0.2, 0.17, 0.18, 0.0] if n > 1 else
                                [0.6, 0.0, 0.0, 0.0, 0.4]))
    if regime == "scalar" or (n == 1 and regime in ("embedded", "asym")):
        return scalar_case(rng)
    if regime == "tight":
        return tight_case(rng, n)
    if regime == "embedded":
        return tight_case(rng, n, embedded=True)
    if regime == "asym":
        return asym_case(rng, n)
    if regime == "random":
        return random_case(rng, n)
    raise ValueError(regime)


# =============================================================================================
# known bugs: the inputs each property test must avoid (reproducers at the end of the file)
# =============================================================================================
def known_dense_bug(case: Case) -> bool:
    """Inputs of a known open bug of the dense per-system path (none open: the reused-factor
    underflow, ``test_fixed_dense_reused_cholesky_factor_underflow``, is fixed)."""
    return False


# =============================================================================================
# running the library: one trial per path (shared with benchmarks/bench_soundness_edges.py)
# =============================================================================================
@dataclass
class Tally:
    """Counts of one path. ``*_known``: false certificates / exceptions on inputs that match a
    known bug (the benchmark runs them; the tests skip them, ``skipped_known``)."""

    path: str
    cases: int = 0
    certified: int = 0
    false: int = 0
    false_known: int = 0
    exceptions: int = 0
    exceptions_known: int = 0
    model_errors: int = 0
    skipped_known: int = 0
    exact_judged: int = 0
    float_judged: int = 0
    near_certified: int = 0  # certified with 0 < |delta| <= 1e-6
    near_unstable_refused: int = 0  # delta in (0, 1e-6], not certified
    seconds: float = 0.0
    failures: list[str] = field(default_factory=list)
    kinds: Counter = field(default_factory=Counter)

    def exception(self, where: str, exc: BaseException, known: bool = False) -> None:
        if known:
            self.exceptions_known += 1
            self.failures.append(f"[known bug] {where}: {type(exc).__name__}: {exc}")
        else:
            self.exceptions += 1
            self.failures.append(f"{where}: {type(exc).__name__}: {exc}")

    def false_certificate(self, what: str, known: bool = False) -> None:
        if known:
            self.false_known += 1
            self.failures.append(f"[known bug, see the xfail reproducers] {what}")
        else:
            self.false += 1
            self.failures.append(what)

    def merge(self, other: Tally) -> None:
        for k, v in vars(other).items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                setattr(self, k, getattr(self, k) + v)
        self.failures.extend(other.failures)
        self.kinds.update(other.kinds)

    def summary(self) -> str:
        return (f"[{self.path}] cases={self.cases} certified={self.certified} "
                f"false={self.false} exceptions={self.exceptions} "
                f"model_errors={self.model_errors} skipped_known={self.skipped_known} "
                f"near_certified={self.near_certified} "
                f"near_unstable_refused={self.near_unstable_refused}")

    def check(self, min_certified: int = 1) -> None:
        print(self.summary())
        assert self.false == 0 and self.exceptions == 0, \
            f"{self.summary()}\n" + "\n".join(self.failures[:10])
        assert self.certified >= min_certified, f"vacuous: {self.summary()}"


def _near(delta: float) -> bool:
    return math.isfinite(delta) and 0 < abs(delta) <= 1e-6


def _record_verdict(t: Tally, case: Case, certified: bool) -> None:
    if certified and _near(case.delta):
        t.near_certified += 1
    if not certified and math.isfinite(case.delta) and 0 < case.delta <= 1e-6:
        t.near_unstable_refused += 1


def _float_clearly_stable(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray,
                          sigma: float = 0.0) -> bool:
    """Float64 spectral abscissa of the exactly equilibrated companion matrix, with a margin:
    True only when every eigenvalue has ``Re < -sigma - 1e-4 rho`` (``rho`` the spectral
    radius). Used by the benchmark's ``mixed`` policy for cases far from the boundary."""
    try:
        M, Kd, Kp = (np.asarray(X, dtype=np.float64) for X in (M, Kd, Kp))
        dm = np.abs(np.diag(M))
        if np.any(dm <= 0):
            return False
        k = -(np.frexp(dm)[1] // 2)
        with np.errstate(all="ignore"):
            Ms, Ds, Ks = (np.ldexp(X, k[:, None] + k[None, :]) for X in (M, Kd, Kp))
            big_k, big_d = float(np.max(np.abs(Ks))), float(np.max(np.abs(Ds)))
            t = max(int(np.frexp(big_k)[1]) // 2 if big_k > 0 else -2000,
                    int(np.frexp(big_d)[1]) if big_d > 0 else -2000)
            Ds, Ks = np.ldexp(Ds, -t), np.ldexp(Ks, -2 * t)
            if not all(np.all(np.isfinite(X)) for X in (Ms, Ds, Ks)):
                return False
            n = M.shape[0]
            A = np.zeros((2 * n, 2 * n))
            A[:n, n:] = np.eye(n)
            A[n:, :n] = -np.linalg.solve(Ms, Ks)
            A[n:, n:] = -np.linalg.solve(Ms, Ds)
            ev = np.linalg.eigvals(A)
        if not np.all(np.isfinite(ev)):
            return False
        rho = float(np.max(np.abs(ev)))
        return bool(np.max(ev.real) < -math.ldexp(sigma, -t) - 1e-4 * rho)
    except (np.linalg.LinAlgError, ValueError, OverflowError):
        return False


def judged_stable(t: Tally, case: Case, policy: str = "exact", sigma: float = 0.0) -> bool:
    """The truth for a certified case. ``"exact"``: Routh–Hurwitz always. ``"mixed"`` (the
    benchmark at scale): exact when ``case.delta`` is within 1e-3 of the boundary or unknown
    and the float abscissa is not clearly negative; float abscissa with a margin otherwise."""
    if policy == "mixed" and not (math.isfinite(case.delta) and abs(case.delta) <= 1e-3):
        if _float_clearly_stable(case.M, case.Kd, case.Kp, sigma):
            t.float_judged += 1
            return True
    t.exact_judged += 1
    return exact_stable(case.M, case.Kd, case.Kp, sigma)


def judge(t: Tally, case: Case, methods: list[str], what: str, policy: str = "exact",
          known: bool = False) -> None:
    """Judge a certified case; record a false certificate."""
    _record_verdict(t, case, bool(methods))
    if not methods:
        return
    t.certified += 1
    t.kinds[case.regime] += 1
    if not judged_stable(t, case, policy):
        t.false_certificate(f"{what} certified ({', '.join(methods)}) an unstable system: "
                            f"{case.label}\nM={case.M.tolist()}\nKd={case.Kd.tolist()}\n"
                            f"Kp={case.Kp.tolist()}", known)


def _methods_certifying(system: ad.System, t: Tally, label: str, known: bool,
                        **kw: Any) -> list[str]:
    out = []
    for m in METHODS:
        try:
            if ad.certify(system, m, **kw).certified:
                out.append(m)
        except ad.ModelError:
            t.model_errors += 1
        except Exception as exc:  # counted: must not occur
            t.exception(f"certify({label}, {m})", exc, known)
    return out


def dense_trial(seed: int, t: Tally, policy: str = "exact", skip_known: bool = True) -> None:
    """Dense ``certify`` (every method) on case ``seed``."""
    case = draw_case(seed)
    if not case.finite:
        return
    known = known_dense_bug(case)
    if known and skip_known:
        t.skipped_known += 1
        return
    t.cases += 1
    try:
        system = ad.System(case.M, case.Kd, case.Kp)
    except ad.ModelError:
        t.model_errors += 1
        return
    except Exception as exc:
        t.exception(f"System({case.label})", exc, known)
        return
    methods = _methods_certifying(system, t, case.label, known, path="dense")
    judge(t, case, methods, "certify", policy, known)


def batch_methods(res: ad.BatchCertificates, i: int) -> list[str]:
    return [m for m in METHODS if bool(res.certified[m][i])]


def _stack(cases: list[Case]):
    return tuple(np.stack([getattr(c, k) for c in cases]) for k in ("M", "Kd", "Kp"))


def _batch_known(case: Case) -> bool:
    """Items the batch hands to the per-system path (asymmetric M/Kd) share its known bugs."""
    return case.regime == "asym" and known_dense_bug(case)


def draw_stack(n: int, seeds: range, regimes: tuple[str, ...] | None = None) -> list[Case]:
    cases = []
    for j, seed in enumerate(seeds):
        case = draw_case(seed, n=n, regime=regimes[j % len(regimes)] if regimes else None)
        if case.finite:
            cases.append(case)
    return cases


def batch_block(n: int, seeds: range, t: Tally, policy: str = "exact",
                skip_known: bool = True) -> None:
    """``certify_batch(..., invalid="mark")`` on one stack of cases drawn from every regime
    (items of wildly different scales side by side: each is equilibrated by itself)."""
    cases = draw_stack(n, seeds)
    if skip_known:
        t.skipped_known += sum(_batch_known(c) for c in cases)
        cases = [c for c in cases if not _batch_known(c)]
    if not cases:
        return
    M, Kd, Kp = _stack(cases)
    t.cases += len(cases)
    known = any(_batch_known(c) for c in cases)
    try:
        res = ad.certify_batch(M, Kd, Kp, invalid="mark")
    except ad.ModelError:
        t.model_errors += 1
        return
    except Exception as exc:
        t.exception(f"certify_batch(n={n}, seeds {seeds})", exc, known)
        return
    for i, case in enumerate(cases):
        if res.status[i] != 0:
            t.model_errors += 1
        judge(t, case, batch_methods(res, i), f"certify_batch item {i}", policy,
              _batch_known(case))


def shared_mass_block(seed: int, n: int, t: Tally, policy: str = "exact",
                      size: int = 60) -> None:
    """``certify_batch`` with one shared (2-D) ``M`` beside stacked ``Kd``, ``Kp`` (the sweep's
    layout): a hidden tight family ``T^T (d I) T``, ``T^T (k I + c J) T``."""
    rng = np.random.default_rng([99, seed])
    m, k = _log_uniform(rng, -2, 2), _log_uniform(rng, -2, 2)
    T = _congruence(rng, n, "dense+pow2", 400)
    J = _unit_skew(rng, n)
    M0 = _apply(T, m * np.eye(n), True)
    cases = []
    for _ in range(size):
        d, delta = _log_uniform(rng, -3, 3), _draw_delta(rng)
        c = d * math.sqrt(k / m) * (1.0 + delta)
        cases.append(Case(M0, _apply(T, d * np.eye(n), True),
                          _apply(T, k * np.eye(n), True) + _apply(T, c * J, False),
                          "tight", delta, f"shared M n={n} delta={delta:.3g}"))
    cases = [c for c in cases if c.finite]
    if not cases:
        return
    _, Kd, Kp = _stack(cases)
    t.cases += len(cases)
    try:
        res = ad.certify_batch(M0, Kd, Kp, invalid="mark")
    except ad.ModelError:
        t.model_errors += 1
        return
    except Exception as exc:
        t.exception(f"certify_batch(shared M, n={n})", exc)
        return
    for i, case in enumerate(cases):
        judge(t, case, batch_methods(res, i), f"certify_batch shared-M item {i}", policy)


def sweep_block(n: int, seeds: range, t: Tally, policy: str = "exact", chunk_size: int = 37,
                skip_known: bool = True) -> None:
    """``sweep`` of a callable model indexing a stack of hard cases, in chunks."""
    cases = draw_stack(n, seeds, ("tight", "embedded", "asym", "random"))
    if skip_known:
        t.skipped_known += sum(_batch_known(c) for c in cases)
        cases = [c for c in cases if not _batch_known(c)]
    if not cases:
        return
    M, Kd, Kp = _stack(cases)

    def model(i):
        k = i.astype(int)
        return M[k], Kd[k], Kp[k]

    t.cases += len(cases)
    known = any(_batch_known(c) for c in cases)
    try:
        res = ad.sweep(model, {"i": np.arange(len(cases), dtype=float)}, parameters=["i"],
                       chunk_size=chunk_size, exact=bool(n == 2), progress=False)
    except ad.ModelError:
        t.model_errors += 1
        return
    except Exception as exc:
        t.exception(f"sweep(n={n})", exc, known)
        return
    for i, case in enumerate(cases):
        judge(t, case, [m for m in METHODS if bool(res.certified[m][i])], f"sweep point {i}",
              policy, _batch_known(case))


def sweep_family_trial(seed: int, t: Tally, policy: str = "exact", points: int = 80) -> None:
    """``sweep`` of a one-parameter tight family ``Kp(c) = T^T (k I + c J) T`` on a grid
    through the exact boundary ``c*`` (relative offsets 1e-13 .. 1e-4 on both sides)."""
    rng = np.random.default_rng([77, seed])
    n = int(rng.integers(2, 6))
    m, d, k = (_log_uniform(rng, -2, 2) for _ in range(3))
    cstar = d * math.sqrt(k / m)
    T = _congruence(rng, n, str(rng.choice(["pow2", "decimal", "dense+pow2"])), 300)
    J = _unit_skew(rng, n)
    M0, Kd0 = _apply(T, m * np.eye(n), True), _apply(T, d * np.eye(n), True)
    Ks0, J0 = _apply(T, k * np.eye(n), True), _apply(T, J, False)
    half = points // 2
    grid = cstar * (1.0 + np.concatenate([-np.geomspace(1e-4, 1e-13, half),
                                           np.geomspace(1e-13, 1e-4, half)]))

    def family(c):
        return M0, Kd0, Ks0[None] + c[:, None, None] * J0[None]

    t.cases += grid.size
    try:
        res = ad.sweep(family, {"c": grid}, parameters=["c"], chunk_size=16, progress=False)
    except ad.ModelError:
        t.model_errors += 1
        return
    except Exception as exc:
        t.exception("sweep(tight family)", exc)
        return
    _, _, Kps = family(grid)
    for i, c in enumerate(grid):
        case = Case(M0, Kd0, Kps[i], "tight", c / cstar - 1.0, f"family c={c!r}")
        judge(t, case, [m for m in METHODS if bool(res.certified[m][i])],
              "sweep family point", policy)


def decay_trial(seed: int, t: Tally, policy: str = "exact", skip_known: bool = True,
                n_grid: int = 6, xtol: float = 1e-3) -> None:
    """``decay_rate``: the certified ``sigma`` must bound every eigenvalue, ``Re < -sigma``
    (exact Routh–Hurwitz of ``p(mu - sigma)``). Every valid system is submitted, certified rates
    are judged; a coarse search (``n_grid``, ``xtol``) must be as sound as the default one."""
    case = draw_case(seed, n=int(1 + seed % 3),
                     regime=("tight", "embedded", "random", "tight", "scalar")[seed % 5])
    if not case.finite:
        return
    known = known_dense_bug(case)
    if known and skip_known:
        t.skipped_known += 1
        return
    try:
        system = ad.System(case.M, case.Kd, case.Kp)
    except ad.ModelError:
        return
    t.cases += 1
    try:
        r = decay_rate(system, n_grid=n_grid, xtol=xtol)
    except ad.ModelError:
        t.model_errors += 1
        return
    except Exception as exc:
        t.exception(f"decay_rate({case.label})", exc, known)
        return
    if not r.certified:
        return
    t.certified += 1
    if not (r.sigma >= 0 and judged_stable(t, Case(case.M, case.Kd, case.Kp, case.regime),
                                           policy, r.sigma)):
        t.false_certificate(f"decay_rate claims sigma={r.sigma!r} for {case.label}\n"
                            f"M={case.M.tolist()}\nKd={case.Kd.tolist()}\n"
                            f"Kp={case.Kp.tolist()}", known)


def polytope_trial(seed: int, t: Tally, policy: str = "exact") -> None:
    """``certify_polytope`` on an affine family built from a tight system,
    ``Kp(x) = T^T (k I + x_1 J + x_2 S) T``, vertices straddling or approaching the boundary
    (one or two parameters). A certified polytope must be stable at every vertex and at the
    centroid, with ``K0 + sum x_i K_i`` formed exactly."""
    rng = np.random.default_rng([4242, seed])
    n = int(rng.integers(2, 6))
    m, d, k = (_log_uniform(rng, -2, 2) for _ in range(3))
    cstar = d * math.sqrt(k / m)
    T = _congruence(rng, n, str(rng.choice(["none", "pow2", "decimal", "dense"])), 300)
    M = _apply(T, m * np.eye(n), True)
    Kd = _apply(T, d * np.eye(n), True)
    K0 = _apply(T, k * np.eye(n), True)
    dirs = [_apply(T, _unit_skew(rng, n), False)]
    if seed % 2:
        S = rng.standard_normal((n, n))
        dirs.append(_apply(T, (S - S.T) / np.linalg.norm(S - S.T, 2), False))
    delta = _draw_delta(rng)
    delta = -abs(delta) if rng.random() < 0.7 else abs(delta)
    hi = cstar * (1.0 + delta)
    if len(dirs) == 1:
        V = np.array([[hi], [hi * float(rng.uniform(-1, 1))]])
    else:
        w = float(rng.uniform(0, 1e-3)) * cstar
        V = np.array([[hi, 0.0], [hi * 0.5, w], [-hi * 0.5, -w]])
    t.cases += 1
    try:
        fam = AffineFamily(M, Kd, K0, dirs)
        rc = certify_polytope(fam, V)
    except ad.ModelError:
        t.model_errors += 1
        return
    except Exception as exc:
        t.exception("certify_polytope", exc)
        return
    _record_verdict(t, Case(M, Kd, K0, "tight", delta), rc.certified)
    if not rc.certified:
        return
    t.certified += 1
    points = [[Fraction(float(v)) for v in row] for row in V]
    third = Fraction(1, len(points))
    points.append([sum(third * p[j] for p in points) for j in range(V.shape[1])])
    K0r, dirs_r = _rational(K0), [_rational(D) for D in dirs]
    for x in points:
        Kp = [[K0r[i][j] + sum(xi * D[i][j] for xi, D in zip(x, dirs_r, strict=True))
               for j in range(n)] for i in range(n)]
        t.exact_judged += 1
        if not exact_stable(M, Kd, Kp):
            t.false_certificate(f"certify_polytope certified vertices {V.tolist()} but "
                                f"x={[float(v) for v in x]} is unstable (seed {seed})")
            return


def design_trial(seed: int, t: Tally) -> None:
    """Design re-verification: ``max_parameter`` on a tight affine family
    ``Kp(x) = T^T (k I + x J) T`` (optimum at the exact boundary ``c*``) and ``max_asymmetry``
    of the system at ``x = c*/2``; the ``certified_x`` each returns (backed off from the
    solver's optimum and certified by the core) must be exactly stable, ``K0 + x K1`` formed
    exactly."""
    from asymdesign.design import max_asymmetry, max_parameter

    rng = np.random.default_rng([6060, seed])
    n = int(rng.integers(2, 5))
    m, d, k = (_log_uniform(rng, -2, 2) for _ in range(3))
    cstar = d * math.sqrt(k / m)
    # unit scalings beyond ~2^+-20 make the design solvers give up (see
    # test_bug_design_infeasible_under_unit_scaling): the scalings here stay below
    T = _congruence(rng, n, str(rng.choice(["none", "pow2", "decimal", "dense"])), 40)
    M, Kd = _apply(T, m * np.eye(n), True), _apply(T, d * np.eye(n), True)
    K0, K1 = _apply(T, k * np.eye(n), True), _apply(T, _unit_skew(rng, n), False)
    runs = []
    try:
        res = max_parameter(AffineFamily(M, Kd, K0, [K1]), [1.0], exact=False)
        runs.append(("max_parameter", res, K0, K1))
        system = ad.System(M, Kd, K0 + (0.5 * cstar) * K1)
        res2 = max_asymmetry(system, exact=False)
        runs.append(("max_asymmetry", res2, np.asarray(system.Ks), np.asarray(system.Ka)))
    except ad.ModelError:
        t.model_errors += 1
    except Exception as exc:
        t.exception(f"design (seed {seed})", exc)
    for name, res, A0, A1 in runs:
        t.cases += 1
        if res.certified_x is None or res.certificate is None or not res.certificate.certified:
            continue
        t.certified += 1
        x = Fraction(float(res.certified_x[0]))
        A0r, A1r = _rational(A0), _rational(A1)
        Kp = [[A0r[i][j] + x * A1r[i][j] for j in range(n)] for i in range(n)]
        t.exact_judged += 1
        if not exact_stable(M, Kd, Kp):
            t.false_certificate(f"{name} certified_x={float(x)!r} (c* = {cstar!r}) is unstable "
                                f"(seed {seed})")


def _adversarial_perturbations(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray, e: float):
    """Perturbations of 2-norm ``<= e`` that hurt each figure most (first order): a rank-one
    symmetric decrease of ``Ks`` and of ``Kd`` along the mass-whitened weakest directions, a
    skew ``Ka`` and gyroscopic ``G`` along the top singular pair of the whitened ``Ka``."""
    n = M.shape[0]
    L = np.linalg.cholesky(0.5 * (M + M.T))
    Li = np.linalg.solve(L, np.eye(n))

    def wh(X):
        return Li @ X @ Li.T

    def weakest(X):
        _, V = np.linalg.eigh(0.5 * (X + X.T))
        v = Li.T @ V[:, 0]
        return np.outer(v, v) / float(v @ v)

    Es = -e * weakest(wh(0.5 * (Kp + Kp.T)))
    Ed = -e * weakest(wh(0.5 * (Kd + Kd.T)))
    if n > 1 and np.any(Kp != Kp.T):
        Uu, _, Vt = np.linalg.svd(wh(0.5 * (Kp - Kp.T)))
        p, q = Li.T @ Uu[:, 0], Li.T @ Vt[0]
    else:
        p, q = np.eye(n)[0], np.eye(n)[-1]
    Ea = np.outer(p, q) - np.outer(q, p)
    na = np.linalg.norm(Ea, 2)
    Ea = Ea * (e / na) if na > 0 else Ea
    return Es, Ed, Ea


def input_error_trial(seed: int, t: Tally, bisect: bool = True) -> None:
    """``certify(..., input_error=InputUncertainty(...))`` on a tight system (ill-conditioned ``M``
    through a dense congruence, or diagonal scalings): at the largest certified error
    (bisected; without ``bisect``, one random error level), adversarial perturbations inside
    the ball (0.999 of each bound, four sign patterns) must leave the system exactly
    stable."""
    rng = np.random.default_rng([77, seed])
    n = int(rng.integers(2, 6))
    case = tight_case(rng, n, congruence=str(rng.choice(["dense", "pow2", "decimal"])),
                      scale="none", dyn=60)
    if not case.finite or not case.delta < -1e-9:
        return
    try:
        system = ad.System(case.M, case.Kd, case.Kp)
        if not ad.certify(system).certified:
            return
    except ad.ModelError:
        return
    mix = rng.random(4) < 0.6
    mix[int(rng.integers(0, 4))] = True

    def error(e):
        return InputUncertainty(*(e if on else 0.0 for on in mix))

    scale = float(np.abs(case.Kp).max() + np.abs(case.Kd).max())
    lo = 0.0
    t.cases += 1
    try:
        if bisect:
            hi = scale
            for _ in range(60):
                mid = math.sqrt(lo * hi) if lo > 0 else hi * 1e-14
                if ad.certify(system, input_error=error(mid)).certified:
                    lo = mid
                else:
                    hi = mid
                if lo > 0 and hi / lo < 1.0005:
                    break
        else:
            e = scale * abs(case.delta) * _log_uniform(rng, -10, -1)
            lo = e if ad.certify(system, input_error=error(e)).certified else 0.0
    except ad.ModelError:
        t.model_errors += 1
        return
    except Exception as exc:
        t.exception(f"certify(input_error, {case.label})", exc)
        return
    if lo == 0.0:
        return
    Es, Ed, Ea = _adversarial_perturbations(case.M, case.Kd, case.Kp, 0.999 * lo)
    if not all(np.all(np.isfinite(E)) for E in (Es, Ed, Ea)):
        return
    t.certified += 1
    for sk, sg in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        Kp2 = case.Kp + (Es if mix[0] else 0) + (sk * Ea if mix[2] else 0)
        Kd2 = case.Kd + (Ed if mix[1] else 0) + (sg * Ea if mix[3] else 0)
        t.exact_judged += 1
        if not exact_stable(case.M, Kd2, Kp2):
            t.false_certificate(f"certified with InputUncertainty e={lo!r} {mix.tolist()}, but a "
                                f"perturbation inside the ball is unstable: {case.label}")
            return


def _sparse_block_case(rng: np.random.Generator):
    """A block-diagonal sparse system (n >= 500) of congruent copies of one tight block (so
    the global figures are the block's), each copy scaled by its own diagonal congruence
    (powers of two or decimals over up to 300 binary orders), rows and columns permuted."""
    nb = int(rng.integers(2, 4))
    case = tight_case(rng, nb, congruence="none", scale=str(rng.choice(["none", "pow2",
                                                                        "decimal"])))
    copies = math.ceil(500 / nb) + int(rng.integers(0, 20))
    dyn = int(rng.choice([0, 60, 300]))
    blocks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    with np.errstate(all="ignore"):
        for j in range(copies):
            if j == 0 or dyn == 0:
                T = np.eye(nb)
            else:
                e = rng.integers(-dyn, dyn + 1, nb) // 2
                T = np.diag(2.0 ** e.astype(float)) if rng.random() < 0.5 else np.diag(
                    10.0 ** (e / 3.3))
            blocks.append((T.T @ case.M @ T, T.T @ case.Kd @ T, T.T @ case.Kp @ T))
    N = nb * copies
    P = sp.identity(N, format="csr")[rng.permutation(N)]

    def assemble(k: int):
        return sp.csr_matrix(P @ sp.block_diag([b[k] for b in blocks], format="csr") @ P.T)

    return case, blocks, (assemble(0), assemble(1), assemble(2))


def sparse_trial(seed: int, t: Tally) -> None:
    """The sparse path (``path="sparse"``, n >= 500) on a permuted block-diagonal system of
    tight blocks with extreme per-block scalings: certified only if every block is exactly
    stable."""
    rng = np.random.default_rng([5150, seed])
    case, blocks, (M, Kd, Kp) = _sparse_block_case(rng)
    if not all(np.all(np.isfinite(X)) for b in blocks for X in b):
        return
    t.cases += 1
    methods: list[str] = []
    try:
        system = ad.System(M, Kd, Kp)
        methods = _methods_certifying(system, t, case.label, False, path="sparse")
    except ad.ModelError:
        t.model_errors += 1
    except Exception as exc:
        t.exception(f"sparse certify({case.label})", exc)
    _record_verdict(t, case, bool(methods))
    if methods:
        t.certified += 1
        for Mb, Kdb, Kpb in blocks:
            t.exact_judged += 1
            if not exact_stable(Mb, Kdb, Kpb):
                t.false_certificate(f"sparse certify ({methods}) of an unstable block "
                                    f"system: {case.label}")
                return


def _exactly_pd_after_shift(A: np.ndarray, tau: float) -> bool:
    """``A - tau I`` positive definite, exactly (rational LDL^T)."""
    n = A.shape[0]
    B = [[Fraction(float(A[i, j])) - (Fraction(tau) if i == j else 0) for j in range(n)]
         for i in range(n)]
    for k in range(n):
        if B[k][k] <= 0:
            return False
        for i in range(k + 1, n):
            f = B[i][k] / B[k][k]
            for j in range(k + 1, n):
                B[i][j] -= f * B[k][j]
    return True


def rigorous_trial(seed: int, t: Tally) -> None:
    """:func:`asymdesign.rigorous.lambda_min_lower_bound` (shifted Cholesky) and the ``n = 2``
    closed form return proved bounds: ``A - tau I`` must be exactly positive definite
    (condition up to 1e17, diagonal scalings over 300 decades, subnormal and
    overflow-adjacent entries, nearly singular). A 'certified' case is a positive bound."""
    rng = np.random.default_rng([31337, seed])
    n = 2 if seed % 2 == 0 else int(rng.integers(3, 7))
    A = _spd(rng, n, rng.uniform(0, 17))
    kind = seed % 5
    with np.errstate(all="ignore"):
        if kind == 1:
            d = 10.0 ** rng.uniform(-150, 150, n)
            A = A * np.outer(d, d)
        elif kind == 2:
            A = A * _log_uniform(rng, -320, -290)
        elif kind == 3:
            A = A * _log_uniform(rng, 290, 307)
        elif kind == 4:
            v = rng.standard_normal(n)
            A = (np.outer(v, v) + _log_uniform(rng, -17, -8) * np.eye(n)) * _log_uniform(
                rng, -300, 300)
        A = 0.5 * (A + A.T)
    if not np.all(np.isfinite(A)):
        return
    t.cases += 1
    bounds = {"cholesky": float(lambda_min_lower_bound(A[None])[0])}
    if n == 2:
        bounds["2x2"] = float(lambda_min_lower_bound_2x2(A[None, 0, 0], A[None, 0, 1],
                                                         A[None, 1, 1])[0])
    if any(b > 0 for b in bounds.values()):
        t.certified += 1
    for name, tau in bounds.items():
        if tau > 0:
            t.exact_judged += 1
            if not _exactly_pd_after_shift(A, tau):
                t.false_certificate(f"lambda_min bound ({name}) {tau!r} exceeds lambda_min "
                                    f"of {A.tolist()}", known=bool(tau < TINY))


# =============================================================================================
# property tests (fast subset of the benchmark)
# =============================================================================================
def test_exact_judge_agrees_with_references():
    """The judge itself: our Routh–Hurwitz agrees with ``hurwitz_exact`` on symmetric-mass
    systems and with mpmath (two precisions that agree) on the sign of the abscissa; the float
    judge of the benchmark never calls an unstable case stable; and the tight construction is
    decided by the sign of delta in the plain case."""
    checked = mp_checked = 0
    for seed in range(60):
        case = draw_case(10_000 + seed, n=int(2 + seed % 4),
                         regime=("tight", "embedded", "random")[seed % 3])
        if not case.finite:
            continue
        try:
            system = ad.System(case.M, case.Kd, case.Kp)
        except ad.ModelError:
            continue
        if not system.damping_definite:  # the rational hurwitz_exact needs Kd > 0 exactly
            continue
        ours = exact_stable(case.M, case.Kd, case.Kp)
        assert ours == hurwitz_exact(system, max_n=10).stable, case.label
        assert ours or not _float_clearly_stable(case.M, case.Kd, case.Kp), case.label
        checked += 1
        if seed % 4 == 0:
            a = mp_abscissa(case.M, case.Kd, case.Kp)  # two precisions agree (asserted)
            if a != 0:
                assert ours == (a < 0), f"{case.label}: mp abscissa {mpmath.nstr(a, 10)}"
                mp_checked += 1
    for delta in (-1e-9, 1e-9):  # plain isotropic: the truth is the sign of delta
        c = 0.3 * math.sqrt(2.0) * (1 + delta)
        Kp = np.array([[2.0, c], [-c, 2.0]])
        assert exact_stable(np.eye(2), 0.3 * np.eye(2), Kp) == (delta < 0)
    assert checked >= 40 and mp_checked >= 8, (checked, mp_checked)


def test_dense_certify_edges():
    """Dense ``certify`` (every method) on 600 systems from every regime, n = 1..6."""
    t = Tally("dense certify")
    for seed in range(600):
        dense_trial(seed, t)
    t.check(min_certified=100)
    assert t.near_certified >= 20 and t.near_unstable_refused >= 20, t.summary()
    assert len(t.kinds) >= 4, t.kinds


def test_certify_batch_edges():
    """``certify_batch(..., invalid="mark")``: for each n = 1..6 one stack of 300 systems
    from every regime, plus shared-M stacks (n = 2, 3, 5)."""
    t = Tally("certify_batch")
    for n in range(1, 7):
        batch_block(n, range(100_000 * n, 100_000 * n + 300), t)
    for n in (2, 3, 5):
        shared_mass_block(n, n, t)
    t.check(min_certified=350)
    assert t.near_certified >= 50 and t.near_unstable_refused >= 50, t.summary()


def test_sweep_edges():
    """``sweep`` of callable models: stacks of hard systems in chunks of 37 points
    (n = 2, 3, 4, 6), and tight one-parameter families through their exact boundary."""
    t = Tally("sweep")
    for n in (2, 3, 4, 6):
        sweep_block(n, range(200_000 * n, 200_000 * n + 120), t)
    for seed in range(8):
        sweep_family_trial(seed, t)
    t.check(min_certified=150)
    assert t.near_certified >= 20, t.summary()


def test_decay_rate_edges():
    """``decay_rate`` until 12 certified rates (tight, random and scalar systems, n = 1..3);
    each call certifies ~700 shifted systems of its bisection (the benchmark runs 1200)."""
    t = Tally("decay_rate")
    for seed in range(300_001, 302_001):  # bounded: a regression must fail, not hang
        if t.certified >= 12:
            break
        decay_trial(seed, t)
    t.check(min_certified=12)


def test_polytope_edges():
    """``certify_polytope`` on 140 affine families from tight systems."""
    t = Tally("certify_polytope")
    for seed in range(140):
        polytope_trial(seed, t)
    t.check(min_certified=20)
    assert t.near_certified >= 5, t.summary()


def test_design_reverification_edges():
    """``max_parameter`` / ``max_asymmetry`` on 8 tight families: certified_x exactly stable."""
    t = Tally("design")
    for seed in range(8):
        design_trial(seed, t)
    t.check(min_certified=8)


def test_input_error_edges():
    """``certify(..., input_error=...)`` at the largest certified error, 40 systems."""
    t = Tally("input_error")
    for seed in range(1, 4001):  # bounded: a regression must fail, not hang
        if t.certified >= 40:
            break
        input_error_trial(seed, t)
    t.check(min_certified=40)


def test_sparse_path_edges():
    """The sparse path on 8 permuted block-diagonal systems (n >= 500) of tight blocks."""
    t = Tally("sparse certify")
    for seed in range(8):
        sparse_trial(seed, t)
    t.check(min_certified=1)


def test_rigorous_lambda_min_bounds_edges():
    """Proved ``lambda_min`` bounds on 3000 hard symmetric matrices (exact check)."""
    t = Tally("rigorous bounds")
    for seed in range(3000):
        rigorous_trial(seed, t)
    t.check(min_certified=1200)


# =============================================================================================
# reproducers of the bugs found: xfail(strict) while open; test_fixed_* were fixed during the
# review and are kept as regression tests
# =============================================================================================
def _certify_or_none(system: ad.System, method: str = "best", **kw):
    try:
        return ad.certify(system, method, **kw)
    except ad.ModelError:
        return None


def test_fixed_decay_rate_shifted_stiffness_underflow():
    """Found by this suite on the reviewed tree; fixed in the working tree during the
    review (kept as a regression test). Was:
    M = 2^-300 I, Kd = 2^-540 I, Kp = [[13, 5], [5, 2]] 2^-1074 (symmetric; Ks has
    lambda_min = 0.0669 * 2^-1074). The system is stable (base certified) with a real
    eigenvalue at -lambda_min(Ks)/d ~ -1.19e-162 (proportional damping: the slow roots are
    -kappa/d to first order). decay_rate returns sigma = 8.89e-162: every eigenvalue would
    have Re <= -8.89e-162. Truth: exact Routh–Hurwitz of p(mu - sigma) fails."""
    M, Kd = 2.0**-300 * np.eye(2), 2.0**-540 * np.eye(2)
    Kp = np.array([[13.0, 5.0], [5.0, 2.0]]) * U
    system = ad.System(M, Kd, Kp)
    assert exact_stable(M, Kd, Kp)  # the system itself is stable ...
    slow = (15.0 - math.sqrt(221.0)) / 2.0 * 2.0**-534  # lambda_min(Ks) / d ~ 1.19e-162
    assert not exact_stable(M, Kd, Kp, 1.01 * slow)  # ... but decays no faster than this
    r = decay_rate(system)
    assert not (r.certified and not exact_stable(M, Kd, Kp, r.sigma)), (
        f"decay_rate certified sigma = {r.sigma!r} (bracket {r.bracket}); the slowest "
        f"eigenvalue is ~ -{slow:.4g}")


def _asym_mass_family():
    """M = Ms + 4.9e-11 J (asymmetric by 0.98 of the tolerance), Ms = [[1, .995], [.995, 1]],
    Kd = 1e-10 Ms, Kp(x) = Ms + x J."""
    Ms = np.array([[1.0, 0.995], [0.995, 1.0]])
    return Ms + 4.9e-11 * J2, 1e-10 * Ms, Ms


def test_asym_mass_family_reference():
    """The reference for the two AffineFamily reproducers: as entered (asymmetric M) the
    system is unstable at x = 0 and x = 5e-12 (exact, and mpmath abscissa ~ +1.95e-10), and
    the System path (which charges the removed skew part) does not certify it."""
    M, Kd, Ms = _asym_mass_family()
    for x in (0.0, 5e-12):
        Kp = Ms + x * J2
        assert not exact_stable(M, Kd, Kp)
        assert mp_abscissa(M, Kd, Kp) > 1e-10
        cert = _certify_or_none(ad.System(M, Kd, Kp))
        assert cert is None or not cert.certified


def test_fixed_dense_reused_cholesky_factor_underflow():
    """n = 2, M and Kd with entries down to 1e-320 (M11 = 1.121e-320 keeps ~11 bits, l10^2 =
    7.97e-321 rounds by 3e-4 relative in the user's units). certify(damping_weighted) and
    best: certified, ratio 0.99999998 (band 1e-9); exact whitened ratios: damping-weighted
    1.00019, Theorem 1 1.00037; exact Routh–Hurwitz: unstable, mpmath abscissa +4.65e-8.
    (certify_batch, which factors the equilibrated matrices, says not certified, ratio
    1.00019.)"""
    M = np.array([[5.128752976e-314, 2.0214093e-317], [2.0214093e-317, 1.121e-320]])
    Kd = np.array([[8.4029488756132e-310, 3.31187695506e-313],
                   [3.31187695506e-313, 1.83651463e-316]])
    Kp = np.array([[2.05150119035e-313, 4.22625977296e-313],
                   [-4.22464264556e-313, 4.4836e-320]])
    assert not exact_stable(M, Kd, Kp)
    assert mp_abscissa(M, Kd, Kp) > 4e-8
    system = ad.System(M, Kd, Kp)
    certified = [m for m in METHODS if (c := _certify_or_none(system, m)) and c.certified]
    assert not certified, certified


def test_fixed_affine_family_drops_asymmetric_mass_polytope():
    """Found by this suite on the reviewed tree; fixed in the working tree during the
    review (kept as a regression test). Was:
    AffineFamily(M, Kd, Ms, [J]) with M asymmetric within the 1e-10 tolerance;
    certify_polytope(vertices x in {0, 5e-12}) says certified (ratio <= 0.5), while the
    entered system is unstable at both vertices (abscissa +1.95e-10, +1.70e-10) and
    certify(System(M, Kd, Ms + x J)) is inconclusive."""
    M, Kd, Ms = _asym_mass_family()
    fam = AffineFamily(M, Kd, Ms, [J2])
    try:
        rc = certify_polytope(fam, [[0.0], [5e-12]])
    except ad.ModelError:
        return
    assert not rc.certified, rc.reason


def test_fixed_affine_family_drops_asymmetric_mass_sweep():
    """Found by this suite on the reviewed tree; fixed in the working tree during the
    review (kept as a regression test). Was:
    as above through sweep(fam, {"x0": [0, 5e-12]}): every method certified both points."""
    M, Kd, Ms = _asym_mass_family()
    fam = AffineFamily(M, Kd, Ms, [J2])
    try:
        res = ad.sweep(fam, {"x0": np.array([0.0, 5e-12])})
    except ad.ModelError:
        return
    for m in METHODS:
        assert not np.any(res.certified[m]), (m, res.verdict[m].tolist())


def test_fixed_sweep_affine_family_formation_not_charged():
    """Found by this suite on the reviewed tree; fixed in the working tree during the
    review (kept as a regression test). Was:
    M = I, Kd = 0.3 I, K0 = 2 I + b J, K1 = f J with b = 3535766484.50416,
    f = 0.8308557504748236, at x = -4255572019.6426992: the float Kp01 = fl(b + fl(x f)) gives
    ratio 0.99999973 (certified), the exact K0 + x K1 has ratio 1 + 4e-8 (unstable);
    certify_polytope(fam, [[x]]) correctly refuses."""
    b, f, x = 3535766484.50416, 0.8308557504748236, -4255572019.6426992
    d, k = 0.3, 2.0
    fam = AffineFamily(np.eye(2), d * np.eye(2), k * np.eye(2) + b * J2, [f * J2])
    c = Fraction(b) + Fraction(x) * Fraction(f)  # the exact family point
    Kp = [[Fraction(k), c], [-c, Fraction(k)]]
    assert not exact_stable(np.eye(2), d * np.eye(2), Kp)
    assert not certify_polytope(fam, [[x]]).certified
    res = ad.sweep(fam, {"x0": np.array([x])})
    assert not res.certified["best"][0], (res.verdict["best"][0], res.ratio["best"][0])


def test_fixed_dense_zero_division_on_widely_scaled_figures():
    """Found by this suite on the reviewed tree; fixed in the working tree during the
    review (kept as a regression test). Was:
    M = 1, Kd = 1e-300, Kp = 1e300 (n = 1, stable: alpha = 1e300, beta = 1e-300, both
    representable): certify raises ZeroDivisionError in criteria._err (||Kd'||_1 = 0);
    likewise n = 2, 3 with these multiples of I. certify_batch marks the item invalid
    (sound); min_damping_scale and decay_rate raise the same."""
    errors = []
    for n in (1, 2, 3):
        system = ad.System(np.eye(n), 1e-300 * np.eye(n), 1e300 * np.eye(n))
        for fn in (lambda s: ad.certify(s, path="dense"), ad.criteria.min_damping_scale,
                   decay_rate):
            try:
                fn(system)
            except ad.ModelError:
                pass
            except Exception as exc:
                errors.append(f"n={n} {getattr(fn, '__name__', 'certify')}: "
                              f"{type(exc).__name__}: {exc}")
    assert not errors, errors


def test_fixed_decay_rate_input_error_overflow():
    """Found by this suite on the reviewed tree; fixed in the working tree during the
    review (kept as a regression test). Was:
    M = 1e200, Kd = 1e282, Kp = 1e200 (n = 1, stable, certified): decay_rate tries shifts up
    to beta/2 = 5e81, s^2 |M| = 2.5e363 overflows, InputUncertainty(Ks=inf) raises ValueError."""
    system = ad.System([[1e200]], [[1e282]], [[1e200]])
    assert ad.certify(system).certified
    try:
        decay_rate(system)
    except ad.ModelError:
        pass


def test_fixed_sparse_small_extreme_entries_raise():
    """Found by this suite on the reviewed tree; fixed in the working tree during the
    review (kept as a regression test). Was:
    path="sparse" on two small valid systems with extreme entries:
    (a) M = diag(5e-324, 8.5e215), Kd = [[1e300, -3.1e-219], [-3.1e-219, 1.3e191]],
    Kp = diag(2.6e-223, 5.9e33): ValueError "array must not contain infs or NaNs";
    (b) a 3x3 case: LinAlgError "The algorithm failed to converge"."""
    cases = [
        (np.array([[5e-324, 0.0], [0.0, 8.524758437338787e215]]),
         np.array([[1e300, -3.1467802877563264e-219], [-3.1467802877563264e-219,
                                                         1.3138942401891296e191]]),
         np.array([[2.6343950678568602e-223, 0.0], [-0.0, 5.92274765092033e33]])),
        (np.array([[2.2250738585072014e-308, 1.0000000000000001e-303, 0.0],
                   [1.0000000000000001e-303, 1e200, 9.14036063224385e-124],
                   [0.0, 9.14036063224385e-124, 5.3158975805457753e-163]]),
         np.diag([2.2250738585072014e-308, 3.138557058891876e190, 1e-300]),
         np.array([[-7.314578732980218e-64, -2.3486001025272642e-07, 0.0],
                   [1e200, 1.4096968602892262e236, -7.730816654728753e118],
                   [7.541984685630042e-248, 1.1524392522067132e278, 1.0]])),
    ]
    errors = []
    for M, Kd, Kp in cases:
        system = ad.System(sp.csr_matrix(M), sp.csr_matrix(Kd), sp.csr_matrix(Kp))
        for m in ("shapiro", "damping_weighted"):
            try:
                ad.certify(system, m, path="sparse")
            except ad.ModelError:
                pass
            except Exception as exc:
                errors.append(f"{type(exc).__name__}: {str(exc)[:80]}")
    assert not errors, errors


def test_fixed_lambda_min_2x2_subnormal_bound():
    """Found by this suite on the reviewed tree; fixed in the working tree during the
    review (kept as a regression test). Was:
    A = [[2^600, b], [b, 3 * 2^-1074]] with b = sqrt(1.4999) 2^-237: lambda_min(A) =
    1.5001 * 2^-1074 (mpmath, 800 digits), the bound returned is 2 * 2^-1074, and
    A - tau I is not positive definite (exact)."""
    a, c = 2.0**600, 3.0 * U
    b = math.sqrt(1.4999) * 2.0**-237
    tau = float(lambda_min_lower_bound_2x2(np.array([a]), np.array([b]), np.array([c]))[0])
    A = np.array([[a, b], [b, c]])
    assert tau == 0.0 or _exactly_pd_after_shift(A, tau), f"tau = {tau / U} * 2^-1074"


@pytest.mark.xfail(strict=True, reason=(
    "not a false certificate, a false 'infeasible': the convex design solvers work in the "
    "user's units, and an exact power-of-two unit change of one coordinate by 2^25 (which "
    "changes no certificate figure) makes them report that the criterion holds nowhere"))
def test_bug_design_infeasible_under_unit_scaling():
    """M = diag(1, 2^50), Kd = M/2, Kp = 2 M + 0.35 T J T (T = diag(1, 2^25); whitened: the
    isotropic m = 1, d = 1/2, k = 2, c = 0.35, c* = 0.707). certify: certified, ratio 0.495.
    max_asymmetry(system): status "infeasible" (optimum t* = 2.02 without the scaling);
    max_parameter(AffineFamily(M, Kd, 2M, [T J T]), [1]): "infeasible" ("the largest
    criterion margin is at rounding level"; optimum 0.7071 without the scaling). With
    T = diag(1, 2^20) both are optimal."""
    from asymdesign.design import max_asymmetry, max_parameter

    T = np.diag([1.0, 2.0**25])
    M = T @ T
    system = ad.System(M, 0.5 * M, 2.0 * M + 0.35 * (T @ J2 @ T))
    assert ad.certify(system).certified
    res = max_asymmetry(system, exact=False)
    res2 = max_parameter(AffineFamily(M, 0.5 * M, 2.0 * M, [T @ J2 @ T]), [1.0], exact=False)
    assert res.status == "optimal" and res2.status == "optimal", (res.status, res2.status)
