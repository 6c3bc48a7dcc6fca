"""Rigorous enclosures of the eigenvalues of ``M p'' + Kd p' + Kp p = 0`` in ball arithmetic.

The ``2n`` roots of ``det(lambda^2 M + lambda Kd + Kp)`` are the eigenvalues of the companion
``F = [[0, I], [-M^{-1} Kp, -M^{-1} Kd]]``. :func:`enclosure` forms ``F`` from the matrices as
entered, each float taken exactly, with a rigorous ball solve for ``M^{-1} [Kp, Kd]`` (no float
inverse), and encloses its eigenvalues with python-flint (Arb): ``acb_mat.eig``, whose balls
each contain one eigenvalue (or, when they overlap, as many eigenvalues as balls). The
mathematics, the precision loop and the meaning of *undecided* are in docs/theory.md,
"Eigenvalue enclosures".

python-flint is imported when :func:`enclosure` is called, so the rest of the package works
without it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import Any

import numpy as np

from ..criteria.registry import ProofMethod, register_proof
from ..errors import ModelError
from ..system import System, as_dense

__all__ = ["CLUSTERS_AT_ONCE_N", "DEFAULT_MAX_PREC", "ENCLOSURE", "ENCLOSURE_BEST_N",
           "ENCLOSURE_MAX_N", "ENCLOSURE_TIME_BUDGET", "POLYNOMIAL_MAX_N", "Enclosure", "enclosure"]

#: The largest number of degrees of freedom :func:`enclosure` accepts unless ``max_n=`` is raised.
#: The companion is ``2n x 2n`` and the verified eigensolver costs ``O(n^3)`` ball operations.
#: Measured on one core (``benchmarks/bench_enclosure.py``, stable random systems): 0.01 s at
#: ``n = 5``, 0.02 s at ``n = 10``, 0.2 s at ``n = 20``, 0.6 s at ``n = 30``, 1.5 s at ``n = 40``,
#: 3 s at ``n = 50`` and 9 s at ``n = 75`` (53 bits), 66 s at ``n = 100`` (53 bits fail to
#: isolate, 106 bits succeed).
ENCLOSURE_MAX_N = 50

#: Largest ``n`` on which ``method="best"`` and ``compare`` try the enclosure (0.2 s at
#: ``n = 20`` when 53 bits suffice).
ENCLOSURE_BEST_N = 20
#: Time budget in seconds of the precision loop when the enclosure runs as a registered
#: method (``certify(..., method="enclosure")``, ``"best"``, ``compare``, sweeps).
ENCLOSURE_TIME_BUDGET = 5.0

#: Default highest working precision in bits: 53 doubled four times.
DEFAULT_MAX_PREC = 848

#: Up to this ``n``, when the eigensolver can neither isolate nor cluster the eigenvalues (a
#: defective multiple eigenvalue, such as the critically damped ``M = I, Kd = 2I, Kp = I``),
#: the exact characteristic polynomial is formed in rational arithmetic and its roots isolated
#: with their multiplicities (milliseconds for ``n <= 8``, about 0.1 s at ``n = 16``).
POLYNOMIAL_MAX_N = 16

#: Up to this ``n`` a failure to isolate the eigenvalues is followed at once by the cluster
#: algorithm at the same precision; above it, by one doubling of the precision first.
CLUSTERS_AT_ONCE_N = 20

#: Starting precision when ``prec`` is not given: double precision, enough for most ``n <= 30``.
_START_PREC = 53

_INSTALL_HINT = ("asymdesign.proofs.enclosure() needs python-flint (Arb ball arithmetic): "
                 "pip install python-flint")


def _flint():
    """The python-flint module, or ImportError with the install hint."""
    try:
        import flint
    except ImportError as exc:
        raise ImportError(_INSTALL_HINT) from exc
    return flint


# ---------------------------------------------------------------------------------------------
# the result
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Enclosure:
    """Proved enclosures of the ``2n`` eigenvalues and of the spectral abscissa.

    Attributes
    ----------
    abscissa_lo, abscissa_hi : float
        A proved interval containing the spectral abscissa ``max Re(lambda)``, rounded outward
        from the ball bounds (``-inf``/``inf`` when nothing was proved).
    stable : bool or None
        ``True``: proved asymptotically stable (``abscissa_hi < 0``, every ball lies in
        ``Re < 0``). ``False``: proved unstable (``abscissa_lo > 0``, a ball or a cluster of
        balls that contains an eigenvalue lies in ``Re > 0``). ``None``: undecided.
    n : int
        Degrees of freedom (the companion is ``2n x 2n``).
    prec : int
        Working precision in bits of the enclosure reported (the last attempt that produced one,
        else the last attempted).
    seconds : float
        Wall time of the whole call.
    reason : str
        One sentence: why the verdict is what it is.
    method : str
        How the balls were proved: ``"isolated"`` (Arb's verified eigensolver, every ball
        contains exactly one eigenvalue), ``"clusters"`` (overlapping balls allowed: a group of
        ``k`` overlapping balls contains exactly ``k`` eigenvalues), ``"polynomial"`` (the
        exact characteristic polynomial's roots with their multiplicities, each distinct root
        repeated as many times) or ``"none"`` (nothing was enclosed).
    clusters : int
        Number of groups of balls counted together (``2n`` when isolated, the number of
        distinct roots for ``"polynomial"``, ``0`` when nothing was enclosed).
    midpoints : numpy.ndarray of complex, shape (2n,)
        Ball centres, sorted by decreasing real part (empty when nothing was enclosed).
    radii : numpy.ndarray of float, shape (2n,)
        Radii, rounded up so that the disc ``|z - midpoints[i]| <= radii[i]`` contains the
        (rectangular) Arb ball ``i``, including the rounding of its centre to a float.
    """

    abscissa_lo: float
    abscissa_hi: float
    stable: bool | None
    n: int
    prec: int
    seconds: float
    reason: str
    method: str = "none"
    clusters: int = 0
    midpoints: np.ndarray = field(default_factory=lambda: np.zeros(0, complex), compare=False,
                                  repr=False)
    radii: np.ndarray = field(default_factory=lambda: np.zeros(0), compare=False, repr=False)

    @property
    def decided(self) -> bool:
        """True when the verdict is proved (stable or unstable)."""
        return self.stable is not None

    # the outcome protocol of a proof method (asymdesign.criteria.ProofMethod)
    @property
    def certified(self) -> bool:
        """Proved asymptotically stable."""
        return self.stable is True

    @property
    def refuted(self) -> bool:
        """Proved unstable (an enclosed eigenvalue in ``Re > 0``)."""
        return self.stable is False

    @property
    def inconclusive(self) -> bool:
        """Neither proved stable nor proved unstable."""
        return self.stable is None

    @property
    def margin(self) -> float:
        """``-abscissa_hi``: a proved lower bound on the decay rate (1/time, positive when
        proved stable)."""
        return -self.abscissa_hi

    @property
    def ratio(self) -> float:
        """No ratio: the proved figure is the abscissa interval (``nan``)."""
        return math.nan

    def to_dict(self) -> dict[str, Any]:
        """The figures as plain Python values; the balls are given as counts and the largest
        radius (``midpoints``, ``radii`` and the wall time ``seconds`` are on the object, so
        that the same input gives the same output)."""
        return {
            "abscissa_lo": self.abscissa_lo,
            "abscissa_hi": self.abscissa_hi,
            "stable": self.stable,
            "n": self.n,
            "prec": self.prec,
            "reason": self.reason,
            "method": self.method,
            "eigenvalues": int(self.midpoints.size),
            "clusters": self.clusters,
            "max_radius": float(self.radii.max()) if self.radii.size else math.inf,
        }


# ---------------------------------------------------------------------------------------------
# outward rounding of Arb numbers to floats
# ---------------------------------------------------------------------------------------------
_FLOAT_MAX = float(np.finfo(np.float64).max)
_TINY = math.ulp(0.0)  # smallest positive subnormal


def _point_to_float(x, up: bool) -> float:
    """The float next to the exact Arb point ``x`` in the direction ``up`` (outward rounding).

    ``x`` is an exact number (``ball.lower()``, ``ball.upper()``); a non-finite or NaN value
    gives ``inf`` rounding up and ``-inf`` rounding down.
    """
    if not x.is_finite():
        return math.inf if up else -math.inf
    man, exp = (int(v) for v in x.man_exp())
    if man == 0:
        return 0.0
    top = exp + abs(man).bit_length()  # 2^(top-1) <= |x| < 2^top
    if top > 1025:  # beyond the float range
        if man > 0:
            return math.inf if up else _FLOAT_MAX
        return -_FLOAT_MAX if up else -math.inf
    if top < -1080:  # below half the smallest subnormal
        if man > 0:
            return _TINY if up else 0.0
        return -0.0 if up else -_TINY
    q = Fraction(man) * Fraction(2) ** exp
    try:
        f = float(q)  # correctly rounded to nearest
    except OverflowError:
        f = math.copysign(math.inf, man)
    if math.isinf(f):
        if up:
            return f if f > 0 else -_FLOAT_MAX
        return f if f < 0 else _FLOAT_MAX
    if up and Fraction(f) < q:
        f = math.nextafter(f, math.inf)
    elif not up and Fraction(f) > q:
        f = math.nextafter(f, -math.inf)
    return f


def arb_lower(x) -> float:
    """A float ``<=`` every point of the Arb ball ``x`` (rounded outward)."""
    return _point_to_float(x.lower(), up=False)


def arb_upper(x) -> float:
    """A float ``>=`` every point of the Arb ball ``x`` (rounded outward)."""
    return _point_to_float(x.upper(), up=True)


# ---------------------------------------------------------------------------------------------
# the companion in ball arithmetic
# ---------------------------------------------------------------------------------------------
def _balance_exponents(F: np.ndarray, sweeps: int = 30) -> np.ndarray:
    """Integer ``k`` such that ``D^{-1} F D``, ``D = diag(2^k)``, has comparable row and column
    norms (Parlett–Reinsch balancing, radix 2; a heuristic on a float approximation of ``F``).

    The scaling is applied to the ball matrix exactly (powers of two), so it changes only the
    tightness of the enclosures, never their validity; the eigenvalues are unchanged.
    """
    A = np.abs(F)
    np.fill_diagonal(A, 0.0)
    N = A.shape[0]
    k = np.zeros(N, dtype=np.int64)
    for _ in range(sweeps):
        changed = False
        for i in range(N):
            c, r = float(A[:, i].sum()), float(A[i, :].sum())
            if c == 0.0 or r == 0.0 or not math.isfinite(c + r):
                continue
            # log2 of each sum separately: r / c overflows for a subnormal c (Kp = 5e-324);
            # a step is capped so that 2^e and 2^-e are finite floats
            e = max(-1000, min(1000, round(0.5 * (math.log2(r) - math.log2(c)))))
            if e == 0 or c * 2.0**e + r * 2.0**-e >= 0.95 * (c + r):
                continue
            A[:, i] *= 2.0**e
            A[i, :] *= 2.0**-e
            k[i] += e
            changed = True
        if not changed:
            break
    return np.clip(k, -4000, 4000)


def _magnitude(x) -> int | None:
    """``e`` with ``2^(e-1) <= |mid(x)| < 2^e`` for an Arb ``x`` (``None`` when it is 0)."""
    man, exp = (int(v) for v in x.mid().man_exp())
    return None if man == 0 else exp + abs(man).bit_length()


def _companion(flint, M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray):
    """``(G, s)``: the ball matrix ``G = 2^-s D^{-1} F D`` for
    ``F = [[0, I], [-M^{-1} Kp, -M^{-1} Kd]]``, an exact power-of-two diagonal ``D`` and an
    integer ``s`` that brings the largest entry near 1, at the current precision. The
    eigenvalues of ``F`` are ``2^s`` times those of ``G``, exactly.

    The scaling matters: Arb's eigensolver fails to isolate the eigenvalues of, e.g.,
    ``2^100 [[0, 1], [-1, -1]]``, which it isolates at once without the factor. The balancing is
    skipped when the float approximation of ``F`` used to choose ``D`` overflows.

    Raises ``ZeroDivisionError`` when the ball solve cannot prove ``M`` nonsingular at this
    precision.
    """
    arb, arb_mat = flint.arb, flint.arb_mat
    n = M.shape[0]
    rhs = np.hstack([Kp, Kd])
    if not np.any(M - np.diag(np.diag(M))):  # diagonal M: divide rows, one rounding each
        X = [[arb(float(rhs[i, j])) / arb(float(M[i, i])) for j in range(2 * n)]
             for i in range(n)]
    else:
        X = arb_mat(M.tolist()).solve(arb_mat(rhs.tolist())).tolist()
    # a float approximation of F only to choose the balancing
    with np.errstate(all="ignore"):
        try:
            Xf = np.linalg.solve(M, rhs)
        except np.linalg.LinAlgError:
            Xf = np.zeros_like(rhs)
    Ff = np.block([[np.zeros((n, n)), np.eye(n)], [-Xf]])
    k = _balance_exponents(Ff) if np.all(np.isfinite(Ff)) else np.zeros(2 * n, dtype=np.int64)
    zero, two = arb(0), arb(2)
    rows = []
    for i in range(2 * n):
        row = []
        for j in range(2 * n):
            if i < n:
                entry = arb(1) if j == n + i else zero
            else:
                entry = -X[i - n][j]
            if entry is not zero and k[j] != k[i]:
                entry = entry * two ** int(k[j] - k[i])  # exact: a power of two
            row.append(entry)
        rows.append(row)
    sizes = [e for row in rows for x in row if (e := _magnitude(x)) is not None]
    scale = max(sizes) if sizes else 0
    G = arb_mat(rows)
    return (G * two ** -scale if scale else G), scale


def _groups(balls: list) -> list[list[int]]:
    """Indices of the balls grouped into connected components of the overlap relation."""
    N = len(balls)
    parent = list(range(N))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(N):
        for j in range(i + 1, N):
            if balls[i].overlaps(balls[j]):
                parent[root(i)] = root(j)
    out: dict[int, list[int]] = {}
    for i in range(N):
        out.setdefault(root(i), []).append(i)
    return list(out.values())


@dataclass(frozen=True)
class _Attempt:
    """What one precision produced: the proved interval and the balls as floats."""

    lo: float
    hi: float
    method: str
    clusters: int
    midpoints: np.ndarray
    radii: np.ndarray


def _summarize(flint, balls: list, groups: list[list[int]], method: str) -> _Attempt | None:
    """The proved abscissa interval and the float balls of ``balls`` (Arb ``acb``), given
    ``groups``: sets of balls whose union contains at least one eigenvalue each, and whose
    union over all groups contains every eigenvalue."""
    if not balls or not all(b.is_finite() for b in balls):
        return None
    lo_re = [arb_lower(b.real) for b in balls]
    hi = max(arb_upper(b.real) for b in balls)
    # each group contains an eigenvalue, whose real part is >= the group's smallest lower bound
    lo = max(min(lo_re[i] for i in g) for g in groups)
    arb = flint.arb
    mids = np.array([complex(float(b.real.mid()), float(b.imag.mid())) for b in balls])
    radii = np.empty(len(balls))
    for i, (b, z) in enumerate(zip(balls, mids, strict=True)):
        dre = abs(b.real - arb(z.real)).upper()
        dim = abs(b.imag - arb(z.imag)).upper()
        radii[i] = arb_upper((dre * dre + dim * dim).sqrt())
    order = np.argsort(-mids.real, kind="stable")
    mids, radii = mids[order], radii[order]
    mids.setflags(write=False)
    radii.setflags(write=False)
    return _Attempt(lo, hi, method, len(groups), mids, radii)


def _eig_attempt(flint, M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray, *,
                 clusters: bool = True) -> _Attempt | None:
    """Enclose the eigenvalues of the ball companion at the current precision; ``None`` when
    flint could neither isolate nor (with ``clusters``) cluster them, or could not prove ``M``
    nonsingular."""
    try:
        G, scale = _companion(flint, M, Kd, Kp)
    except ZeroDivisionError:
        return None
    G = flint.acb_mat(G)
    factor = flint.arb(2) ** scale  # exact
    try:
        balls = [b * factor for b in G.eig()]
    except ValueError:  # could not isolate: allow overlapping balls (Rump's clusters)
        if not clusters:
            return None
        try:
            balls = [b * factor for b in G.eig(multiple=True)]
        except ValueError:
            return None
        return _summarize(flint, balls, _groups(balls), "clusters")
    return _summarize(flint, balls, [[i] for i in range(len(balls))], "isolated")


def _fraction(flint, x: float):
    """The float ``x`` as an exact ``fmpq``."""
    q = Fraction(float(x))
    return flint.fmpq(q.numerator, q.denominator)


def _characteristic_polynomial(flint, M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray):
    """The integer polynomial with the roots of ``det(lambda^2 M + lambda Kd + Kp)`` (with
    multiplicities), computed exactly: ``charpoly(F)`` over the rationals, its numerator."""
    n = M.shape[0]
    fmpq_mat = flint.fmpq_mat
    Mq = fmpq_mat([[_fraction(flint, x) for x in row] for row in M])
    rhs = fmpq_mat([[_fraction(flint, x) for x in row] for row in np.hstack([Kp, Kd])])
    X = Mq.solve(rhs)  # exact; M is nonsingular (its symmetric part is positive definite)
    F = fmpq_mat(2 * n, 2 * n)
    for i in range(n):
        F[i, n + i] = 1
        for j in range(2 * n):
            F[n + i, j] = -X[i, j]
    return F.charpoly().numer()


def _polynomial_attempt(flint, poly) -> _Attempt | None:
    """Isolate the roots of the exact integer polynomial ``poly`` at the current precision;
    each distinct root is one group, its ball repeated by its multiplicity."""
    roots = poly.complex_roots()
    balls, groups = [], []
    for c, m in roots:
        groups.append(list(range(len(balls), len(balls) + int(m))))
        balls.extend([c] * int(m))
    return _summarize(flint, balls, groups, "polynomial")


# ---------------------------------------------------------------------------------------------
# the public function
# ---------------------------------------------------------------------------------------------
def enclosure(system: System, *, prec: int | None = None, max_prec: int = DEFAULT_MAX_PREC,
              time_budget: float | None = None, max_n: int = ENCLOSURE_MAX_N) -> Enclosure:
    """Prove where the eigenvalues of ``system`` lie, and decide its stability when they allow.

    Encloses every root of ``det(lambda^2 M + lambda Kd + Kp) = 0``, i.e. every eigenvalue of
    ``F = B^{-1} A = [[0, I], [-M^{-1} Kp, -M^{-1} Kd]]`` (docs/theory.md, "Exact references"),
    in complex balls, and from them an interval that contains the spectral abscissa
    (docs/theory.md, "Eigenvalue enclosures").

    The matrices are those *as entered* (``system.entered("M")``, ``system.entered("Kd")``,
    ``system.Kp``) and every float is taken exactly. ``M^{-1} [Kp, Kd]`` is a rigorous ball
    solve (a diagonal ``M`` divides rows); the companion is balanced by an exact power-of-two
    diagonal similarity and scaled by an exact power of two; its eigenvalues are enclosed by
    Arb's verified eigensolver (``acb_mat_eig_simple``, van der Hoeven–Mourrain; when the
    eigenvalues cannot be isolated, ``acb_mat_eig_multiple``, S. M. Rump, "Computational error
    bounds for multiple or nearly multiple eigenvalues", *Linear Algebra Appl.* 324 (2001)).
    When both fail (a defective multiple eigenvalue) and ``n <= POLYNOMIAL_MAX_N``, the exact
    characteristic polynomial is formed in rational arithmetic and its roots are isolated with
    their multiplicities (``fmpz_poly.complex_roots``).

    **Theorem used.** On success Arb returns ``2n`` balls whose union contains every
    eigenvalue of every matrix in the input ball; isolated balls are disjoint and each contains
    exactly one eigenvalue, and a group of ``k`` overlapping balls contains exactly ``k``
    eigenvalues (a distinct root of multiplicity ``k`` of the polynomial: its ball repeated
    ``k`` times). Hence ``max`` of the balls' upper real bounds bounds the abscissa from above,
    and ``max`` over groups of the smallest lower real bound of the group bounds it from below.

    **Precision loop.** Starting at ``prec`` bits (default 53), an attempt that fails to
    isolate is repeated with overlapping balls allowed (at once for ``n <=
    CLUSTERS_AT_ONCE_N``, else after one doubling of the precision failed to isolate too); an
    attempt that fails, or whose interval contains 0, is repeated at doubled precision up to
    ``max_prec``. The intervals of all attempts are intersected (each is proved).

    Parameters
    ----------
    system : System
        The system; a sparse one is densified (only when ``n <= max_n``).
    prec : int, optional
        Starting working precision in bits (default 53).
    max_prec : int, optional
        Highest precision tried (default :data:`DEFAULT_MAX_PREC`, 848 bits).
    time_budget : float, optional
        Seconds; no new attempt starts when it would probably end past the budget (an attempt
        already running is not interrupted). Default: no limit.
    max_n : int, optional
        Size limit (default :data:`ENCLOSURE_MAX_N`); raise it explicitly for larger systems.

    Returns
    -------
    Enclosure
        ``stable`` is ``True`` (proved asymptotically stable: ``abscissa_hi < 0``), ``False``
        (proved unstable: ``abscissa_lo > 0``) or ``None`` (undecided).

    Raises
    ------
    ModelError
        When ``system.n > max_n``.
    ImportError
        When python-flint is not installed (``pip install python-flint``).
    ValueError
        For a precision below 2 bits.
    """
    n = system.n
    if n > max_n:
        raise ModelError(
            f"enclosure: the system has n = {n} degrees of freedom, above the limit "
            f"ENCLOSURE_MAX_N = {max_n} (the verified eigensolver on the {2 * n} x {2 * n} "
            "companion costs O(n^3) ball operations); pass max_n= to raise it")
    flint = _flint()
    start = int(prec) if prec is not None else _START_PREC
    if start < 2:
        raise ValueError(f"enclosure: prec must be at least 2 bits (got {prec})")
    max_prec = max(int(max_prec), start)
    t0 = time.perf_counter()
    M = np.ascontiguousarray(as_dense(system.entered("M")), dtype=np.float64)
    Kd = np.ascontiguousarray(as_dense(system.entered("Kd")), dtype=np.float64)
    Kp = np.ascontiguousarray(as_dense(system.Kp), dtype=np.float64)

    lo, hi = -math.inf, math.inf
    best: _Attempt | None = None
    best_prec = start
    bits = start
    last = 0.0
    stopped_by_budget = False
    poly = None
    failed_to_isolate = False
    while True:
        t_attempt = time.perf_counter()
        with flint.ctx.workprec(bits):  # restores the global precision on exit
            # Clusters (Rump) are tried at once for small systems; for larger ones a failure
            # to isolate is first retried at doubled precision (measured: n = 100 took four
            # minutes at 53 bits with clusters tried after a failed isolation; an unbalanced
            # n = 50 companion failed at 53 bits and was isolated at 106 bits in 2 s)
            clusters = (n <= CLUSTERS_AT_ONCE_N or failed_to_isolate
                        or min(2 * bits, max_prec) == bits)
            got = _eig_attempt(flint, M, Kd, Kp, clusters=clusters)
            failed_to_isolate = got is None or got.method != "isolated"
            if got is None and n <= POLYNOMIAL_MAX_N:
                # a defective or exactly multiple eigenvalue defeats the eigensolver: fall
                # back on the exact characteristic polynomial and its multiplicities
                if poly is None:
                    poly = _characteristic_polynomial(flint, M, Kd, Kp)
                got = _polynomial_attempt(flint, poly)
        last = time.perf_counter() - t_attempt
        if got is not None:
            lo, hi = max(lo, got.lo), min(hi, got.hi)
            best, best_prec = got, bits
        if hi < 0.0 or lo > 0.0 or bits >= max_prec:
            break
        if time_budget is not None and (time.perf_counter() - t0) + 2.5 * last > time_budget:
            stopped_by_budget = True
            break
        bits = min(2 * bits, max_prec)

    stable: bool | None
    N = 2 * n
    if hi < 0.0:
        stable = True
        reason = (f"every eigenvalue ball lies in Re < 0 ({N} balls at {best_prec} bits): "
                  "proved asymptotically stable")
    elif lo > 0.0:
        stable = False
        what = {"isolated": "an isolated eigenvalue ball", "clusters": "a cluster of eigenvalue "
                "balls", "polynomial": "a root ball of the exact characteristic polynomial"}
        reason = f"{what[best.method]} lies in Re > 0 (at {best_prec} bits): proved unstable"
    else:
        stable = None
        limit = (f"the time budget of {time_budget:g} s" if stopped_by_budget
                 else f"{max_prec} bits")
        if best is None:
            reason = (f"undecided: the eigenvalues could not be enclosed up to {limit}")
        else:
            reason = (f"undecided: the proved abscissa interval [{lo:.3g}, {hi:.3g}] contains 0 "
                      f"up to {limit} (an eigenvalue on or very near the imaginary axis)")
    return Enclosure(
        abscissa_lo=lo, abscissa_hi=hi, stable=stable, n=n,
        prec=best_prec if best is not None else bits,
        seconds=time.perf_counter() - t0, reason=reason,
        method=best.method if best is not None else "none",
        clusters=best.clusters if best is not None else 0,
        midpoints=best.midpoints if best is not None else np.zeros(0, complex),
        radii=best.radii if best is not None else np.zeros(0),
    )


def _run(system: System, rtol: float, input_error: Any = None) -> Enclosure:
    """The registered method: ``rtol`` has no meaning here (nothing is banded: the balls are
    proved); an input error cannot be charged, since the floats are taken exactly."""
    if input_error is not None and any(float(getattr(input_error, k, 0.0)) != 0.0
                                       for k in ("Ks", "Kd", "Ka", "G")):
        raise ModelError("method: the enclosure takes the matrices exactly and cannot charge "
                         "an input error (use method='lyapunov' or a criterion)")
    entered = enclosure(system, time_budget=ENCLOSURE_TIME_BUDGET)
    if system.damping_rounding is not None and entered.stable is not None:
        # the balls enclose the spectrum of fl(Kd + G), not of Kd + G as entered
        return replace(entered, stable=None, reason=(
            f"{entered.reason}, but for the rounded damping fl(Kd + G) "
            "(System.damping_rounding), not for Kd + G as entered: undecided"))
    if not system.removed_skew:
        return entered
    # M or Kd were symmetrized on input: a certificate speaks of the entered *and* the stored
    # system (as the criteria, which charge the removed skew); decide only where both agree
    stored = enclosure(System(system.M, system.Kd, system.Kp), time_budget=ENCLOSURE_TIME_BUDGET)
    if entered.stable == stored.stable:
        return entered
    return replace(entered, stable=None, reason=(
        f"the system as entered and as stored (M or Kd symmetrized) disagree: entered "
        f"{entered.reason}; stored {stored.reason}: undecided"))


#: The registry entry (``certify(system, method="enclosure")``); it can also prove instability.
ENCLOSURE = register_proof(ProofMethod(
    name="enclosure",
    label="eigenvalue enclosure (enclosure)",
    short_label="enclosure",
    condition="every eigenvalue ball in Re < 0 (python-flint ball arithmetic)",
    run=_run,
    max_n=ENCLOSURE_BEST_N,
    source='docs/theory.md, "Eigenvalue enclosures"',
    color="tab:purple",
))
