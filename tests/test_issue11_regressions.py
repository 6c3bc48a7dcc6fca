"""Regression tests for issue 11: certificates claimed for unstable systems.

Every test builds one reproducer of the issue, establishes the truth with an *independent*
reference (the exact rational Routh–Hurwitz test ``hurwitz_exact``, a Routh–Hurwitz test of our
own on the exact characteristic polynomial, and eigenvalues of the first-order companion matrix
in mpmath arithmetic of at least 60 digits, raised until the result settles), asserts that the
reference says the system is NOT asymptotically stable, and asserts that the library does not
say "certified". A ModelError (a refusal) or an item marked invalid counts as "not certified".

Floats are taken as exact binary rationals throughout: the references see exactly the matrices
the library sees.
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import scipy.sparse as sp
import sympy

import asymdesign as ad
from asymdesign.criteria import InputUncertainty, decay_rate, min_damping_scale
from asymdesign.rational import ExactStability, hurwitz_exact

METHODS = ("shapiro", "damping_weighted", "best")
U = 2.0**-1074  # smallest positive subnormal
#: normalized 3x3 skew cycle: axial vector of length 1, so ||J3||_2 = 1
J3 = np.array([[0.0, 1.0, -1.0], [-1.0, 0.0, 1.0], [1.0, -1.0, 0.0]]) / math.sqrt(3.0)
J2 = np.array([[0.0, 1.0], [-1.0, 0.0]])
C3 = np.roll(np.eye(3), 1, axis=1)  # 3-cycle permutation
C4 = np.roll(np.eye(4), 1, axis=1)  # 4-cycle permutation


# ---------------------------------------------------------------------------------------------
# independent references
# ---------------------------------------------------------------------------------------------
def _mp_matrix(X) -> mpmath.matrix:
    """Exact conversion of a float matrix (each float is an exact binary rational)."""
    X = np.asarray(X.toarray() if sp.issparse(X) else X, dtype=np.float64)
    return mpmath.matrix([[mpmath.mpf(float(x)) for x in row] for row in X])


def mp_eigenvalues(M, Kd, Kp, dps: int = 60) -> list:
    """Eigenvalues of ``det(l^2 M + l Kd + Kp) = 0`` in ``dps``-digit arithmetic.

    Companion matrix ``[[0, I], [-M^{-1} Kp, -M^{-1} Kd]]`` of the first-order form; ``M`` may be
    non-symmetric (it is used exactly as given). Only the test oracle forms ``M^{-1}``.
    """
    with mpmath.workdps(dps):
        Mm, D, K = _mp_matrix(M), _mp_matrix(Kd), _mp_matrix(Kp)
        n = Mm.rows
        Minv = mpmath.inverse(Mm)
        B, C = -(Minv * K), -(Minv * D)
        A = mpmath.zeros(2 * n, 2 * n)
        for i in range(n):
            A[i, n + i] = 1
            for j in range(n):
                A[n + i, j] = B[i, j]
                A[n + i, n + j] = C[i, j]
        return list(mpmath.eig(A, left=False, right=False))


def _dynamic_range_digits(*mats) -> int:
    """Decimal orders of magnitude between the largest and the smallest nonzero entry."""
    vals = np.concatenate([np.abs(np.asarray(X.toarray() if sp.issparse(X) else X,
                                             dtype=np.float64)).ravel() for X in mats])
    vals = vals[vals > 0]
    return math.ceil(math.log10(vals.max()) - math.log10(vals.min())) if vals.size else 0


def mp_abscissa(M, Kd, Kp, dps: int | None = None) -> float:
    """Spectral abscissa (largest real part of the eigenvalues), in high precision.

    The working precision starts at 60 digits plus twice the dynamic range of the entries
    (real parts can be tiny next to the eigenvalues' moduli) and is raised by half until two
    successive results agree to 1e-8 relative (or to 10^(-dps/2) absolute, for an abscissa that
    is exactly 0); a reference that does not settle fails the test.
    """
    dps = dps or 60 + 2 * _dynamic_range_digits(M, Kd, Kp)
    prev = None
    for _ in range(4):
        with mpmath.workdps(dps):
            val = max(mpmath.re(e) for e in mp_eigenvalues(M, Kd, Kp, dps))
            floor = mpmath.mpf(10) ** (-(dps // 2))  # an exact 0 settles at rounding level
            if prev is not None and abs(val - prev) <= max(1e-8 * max(abs(val), abs(prev)),
                                                           floor):
                return float(val)
            prev = val
        dps = dps * 3 // 2
    raise AssertionError(f"mpmath reference did not settle (last value {mpmath.nstr(prev, 8)})")


def _frac(x: float) -> Fraction:
    return Fraction(float(x))


def routh_hurwitz_exact(M, Kd, Kp) -> tuple[bool, list[Fraction]]:
    """Our own exact Routh–Hurwitz test of ``det(l^2 M + l Kd + Kp)`` (any real ``M``).

    The characteristic polynomial is computed exactly by SymPy from the exact rational values
    of the floats; returns ``(asymptotically_stable, routh_first_column)``. A zero in the first
    column (singular case) means not asymptotically stable.
    """
    lam = sympy.Symbol("lam")
    M, Kd, Kp = (np.asarray(X, dtype=np.float64) for X in (M, Kd, Kp))
    n = M.shape[0]

    def r(x: float) -> sympy.Rational:
        f = _frac(x)
        return sympy.Rational(f.numerator, f.denominator)

    P = sympy.Matrix(n, n, lambda i, j: r(M[i, j]) * lam**2 + r(Kd[i, j]) * lam + r(Kp[i, j]))
    coeffs = [Fraction(int(sympy.fraction(c)[0]), int(sympy.fraction(c)[1]))
              for c in sympy.Poly(sympy.expand(P.det(method="berkowitz")), lam).all_coeffs()]
    if coeffs[0] < 0:
        coeffs = [-c for c in coeffs]
    deg = len(coeffs) - 1
    w = deg // 2 + 1
    r0 = coeffs[0::2] + [Fraction(0)] * (w - len(coeffs[0::2]))
    r1 = coeffs[1::2] + [Fraction(0)] * (w - len(coeffs[1::2]))
    first = [r0[0], r1[0]]
    for _ in range(2, deg + 1):
        if r1[0] == 0:
            return False, first
        new = [(r1[0] * r0[j + 1] - r0[0] * r1[j + 1]) / r1[0] for j in range(w - 1)]
        new.append(Fraction(0))
        first.append(new[0])
        r0, r1 = r1, new
    return all(x > 0 for x in first), first


def assert_reference_unstable(system: ad.System) -> ExactStability:
    """``hurwitz_exact`` must say: not asymptotically stable."""
    h = hurwitz_exact(system)
    assert not h.stable, f"reproducer broken: the exact reference says stable ({h.reason})"
    return h


def _batch_report(res, i: int = 0) -> str:
    return "; ".join(f"{m}: {res.verdict(m)[i]} (ratio {res.ratio[m][i]:.6g})" for m in METHODS)


def _cert_report(certs: dict) -> str:
    return "; ".join(f"{m}: refused (ModelError)" if c is None
                     else f"{m}: {c.verdict} (ratio {c.ratio:.6g}; {c.reason})"
                     for m, c in certs.items())


def certify_or_refuse(system: ad.System, method: str = "best", **kw):
    """``certify(...)``, or ``None`` when the library refuses with ModelError (sound)."""
    try:
        return ad.certify(system, method, **kw)
    except ad.ModelError:
        return None


def any_certified(certs: dict) -> bool:
    return any(c is not None and c.certified for c in certs.values())


def batch(M, Kd, Kp):
    """``certify_batch(..., invalid="mark")``: an item the library cannot evaluate may be marked
    (status != 0, never certified) rather than raise; either is a sound answer."""
    return ad.certify_batch(M, Kd, Kp, invalid="mark")


# ---------------------------------------------------------------------------------------------
# item 1: certify_batch / sweep, n = 3, overflow and underflow of l00 l11 l22
# ---------------------------------------------------------------------------------------------
_BIG = 1e207


def _overflow_system(t: float = 2.0):
    """M = 1e207 I, Kd = 1e-10 M, Kp = M + t 1e-10 1e207 J3: whitened ratio t (unstable, t > 1)."""
    M = _BIG * np.eye(3)
    return M, 1e-10 * M, M + (t * 1e-10 * _BIG) * J3


def test_item1_batch_overflow_n3_not_certified():
    """Issue 11, item 1 (overflow): certify_batch on M = 1e207 I, Kd = 1e-10 M,
    Kp = M + 2e-10 * 1e207 * J3. The product l00 l11 l22 overflows, gamma becomes 0 and
    Theorem 1, damping-weighted (ratio 2) and best all certified. The true ratio is 2 and the
    system is unstable (abscissa ~ +5e-11)."""
    M, Kd, Kp = _overflow_system(2.0)
    system = ad.System(M, Kd, Kp)
    assert_reference_unstable(system)
    assert mp_abscissa(M, Kd, Kp) > 1e-11
    res = batch(M, Kd, Kp)
    for m in METHODS:
        assert not res.certified[m][0], f"certify_batch certified an unstable system: " \
            f"{_batch_report(res)} (gamma={res.gamma[0]!r}, gamma_d={res.gamma_d[0]!r})"


def test_item1_sweep_overflow_n3_not_certified():
    """Issue 11, item 1 (sweep): a one-parameter family through the overflow point,
    Kp(t) = M + t 1e-10 1e207 J3 (M = 1e207 I, Kd = 1e-10 M), t in {1.5, 2, 3, 5}: every point is
    unstable (true ratio t > 1) yet the sweep certified every point while its own abscissa
    column was positive."""
    ts = np.array([1.5, 2.0, 3.0, 5.0])

    def model(t):
        M, Kd, _ = _overflow_system()
        Kp = M[None] + (t * 1e-10 * _BIG)[:, None, None] * J3[None]
        return M, Kd, Kp

    for t in ts:  # the reference, point by point
        M, Kd, Kp = model(np.array([t]))
        assert_reference_unstable(ad.System(M, Kd, Kp[0]))
        assert mp_abscissa(M, Kd, Kp[0]) > 1e-11  # ~ (t - 1) 5e-11
    result = ad.sweep(model, {"t": ts}, parameters=["t"], exact=True)
    for m in METHODS:
        certified = np.asarray(result.certified[m])
        assert not np.any(certified), (
            f"sweep ({m}) certified unstable points t={ts[certified].tolist()}: verdicts "
            f"{result.verdict[m].tolist()}, ratios {result.ratio[m].tolist()}, own abscissa "
            f"column {None if result.abscissa is None else result.abscissa.tolist()}")


#: M = m I with m = 1.03e-215: l00 l11 l22 = m^1.5 ~ 3.3e-323 (subnormal) rounds up by 4.6 %
_SMALL = 1.03e-215
_ALPHA = 1e150  # alpha large enough to keep |L^T w| (the numerator of gamma) a normal number


def _underflow_system(k: float = 1.03):
    """M = Kd = m I, Ks = 1e150 m I, Ka = k sqrt(1e150) m J3: beta = 1, alpha = 1e150,
    gamma = gamma_d = k sqrt(alpha); true ratio k (unstable for k > 1)."""
    M = _SMALL * np.eye(3)
    return M, M.copy(), (_ALPHA * _SMALL) * np.eye(3) + (k * math.sqrt(_ALPHA) * _SMALL) * J3


def test_item1_batch_underflow_n3_not_certified():
    """Issue 11, item 1 (underflow variant): M ~ 1e-215 I so that the product l00 l11 l22 is
    subnormal; gamma_d is under-reported (true ratio 1.03, batch ratio ~0.985) and certified.
    True abscissa ~ +0.015: unstable. (Constants tuned from the issue's M ~ 1.06e-215: there
    the numerator |L^T w| was subnormal too, which hides the effect; alpha = 1e150 keeps it
    normal.)"""
    M, Kd, Kp = _underflow_system(1.03)
    system = ad.System(M, Kd, Kp)
    assert_reference_unstable(system)
    assert mp_abscissa(M, Kd, Kp) > 1e-3
    res = batch(M, Kd, Kp)
    for m in METHODS:
        assert not res.certified[m][0], f"certify_batch certified an unstable system: " \
            f"{_batch_report(res)} (gamma_d={res.gamma_d[0]!r}, true 1.03e75)"


# ---------------------------------------------------------------------------------------------
# item 2: certify_batch, n = 2, determinant underflow
# ---------------------------------------------------------------------------------------------
def test_item2_batch_n2_determinant_underflow_not_certified():
    """Issue 11, item 2: M = Kd = I, Kp = a I + 1.1 sqrt(a) J, a = sqrt(1.51) 2^-537 (a*a is
    subnormal). Batch reported ratio 0.956, certified; the true ratio is 1.1 (unstable); dense
    certify says not certified."""
    a = math.sqrt(1.51) * 2.0**-537
    assert 0.0 < a * a < np.finfo(np.float64).tiny  # the determinant underflows
    M, Kd, Kp = np.eye(2), np.eye(2), a * np.eye(2) + 1.1 * math.sqrt(a) * J2
    system = ad.System(M, Kd, Kp)
    assert_reference_unstable(system)
    assert mp_abscissa(M, Kd, Kp) > 1e-163  # ~ 0.21 a = 5.7e-163
    res = batch(M, Kd, Kp)
    dense = _cert_report({"best": certify_or_refuse(system)})
    for m in METHODS:
        assert not res.certified[m][0], f"certify_batch certified an unstable system: " \
            f"{_batch_report(res)}; dense certify: {dense}"


# ---------------------------------------------------------------------------------------------
# item 3: subnormal entries, every path
# ---------------------------------------------------------------------------------------------
def _subnormal_c3():
    """M = I, Kd = 1e-190 I, Kp = 1e-270 I + u C3 (u = 2^-1074): Ka = u (C3 - C3^T)/2 rounds to
    zero in float64; true abscissa ~ +2.1e-189."""
    return np.eye(3), 1e-190 * np.eye(3), 1e-270 * np.eye(3) + U * C3


def test_item3_subnormal_skew_reference():
    """Issue 11, item 3: the reference for the subnormal 3x3 system (unstable)."""
    M, Kd, Kp = _subnormal_c3()
    assert_reference_unstable(ad.System(M, Kd, Kp))
    assert mp_abscissa(M, Kd, Kp) > 1e-189


def test_item3_subnormal_skew_certify_dense():
    """Issue 11, item 3: dense certify (damping_weighted and best certified) on
    M = I, Kd = 1e-190 I, Kp = 1e-270 I + u C3 — unstable."""
    system = ad.System(*_subnormal_c3())
    assert_reference_unstable(system)
    certs = {m: certify_or_refuse(system, m, path="dense") for m in METHODS}
    assert not any_certified(certs), _cert_report(certs)


def test_item3_subnormal_skew_batch():
    """Issue 11, item 3: certify_batch on the subnormal 3x3 system — unstable."""
    M, Kd, Kp = _subnormal_c3()
    assert_reference_unstable(ad.System(M, Kd, Kp))
    res = batch(M, Kd, Kp)
    for m in METHODS:
        assert not res.certified[m][0], _batch_report(res)


def test_item3_subnormal_skew_decay_rate():
    """Issue 11, item 3: decay_rate claimed a certified rate for the subnormal 3x3 system,
    whose true abscissa is +2.1e-189 (no decay rate >= 0 exists)."""
    system = ad.System(*_subnormal_c3())
    assert_reference_unstable(system)
    try:
        r = decay_rate(system)
    except ad.ModelError:
        return  # a refusal is sound
    assert not r.certified, f"decay_rate claims sigma = {r.sigma!r} (certified={r.certified})"


def test_item3_subnormal_skew_min_damping_scale():
    """Issue 11, item 3: min_damping_scale returned 0 (as if Ka = 0) for the subnormal 3x3
    system, i.e. claimed that d = 1 (the system itself, unstable) is certified. A sound d* is
    at least 1 (or inf)."""
    system = ad.System(*_subnormal_c3())
    assert_reference_unstable(system)
    for m in ("damping_weighted", "shapiro"):
        try:
            d = min_damping_scale(system, m)
        except ad.ModelError:
            continue  # a refusal is sound
        assert not d < 1.0, f"min_damping_scale({m}) = {d!r} for an unstable system (d = 1)"


def test_item3_subnormal_skew_sparse_n600():
    """Issue 11, item 3 (sparse path): block-diagonal scipy.sparse system of 200 copies of the
    subnormal 3x3 system (n = 600), certify(..., path="sparse"). The spectrum of a
    block-diagonal system is the union of the blocks' spectra, so the 3x3 reference decides."""
    M, Kd, Kp = _subnormal_c3()
    assert_reference_unstable(ad.System(M, Kd, Kp))

    def blocks(X):
        return sp.block_diag([sp.csr_matrix(X)] * 200, format="csr")

    system = ad.System(blocks(M), blocks(Kd), blocks(Kp))
    assert system.n == 600 and system.is_sparse
    certs = {m: certify_or_refuse(system, m, path="sparse") for m in METHODS}
    assert not any_certified(certs), _cert_report(certs)


def _singular_c4():
    """M = Kd = 2^-1000 I (n = 4), Kp = u (I + C4): Kp (1, -1, 1, -1) = 0 exactly."""
    M = 2.0**-1000 * np.eye(4)
    return M, M.copy(), U * (np.eye(4) + C4)


def test_item3_singular_stiffness_every_path():
    """Issue 11, item 3 (second case): M = Kd = 2^-1000 I, Kp = u (I + C4). Kp has the exact
    null vector (1, -1, 1, -1): eigenvalue 0, not asymptotically stable; every method
    certified (dense and batch)."""
    M, Kd, Kp = _singular_c4()
    assert not np.any(Kp @ np.array([1.0, -1.0, 1.0, -1.0]))  # exact in float64 too
    system = ad.System(M, Kd, Kp)
    h = assert_reference_unstable(system)
    assert h.singular and h.coefficients[-1] == 0  # det Kp = 0: a zero root
    certs = {m: certify_or_refuse(system, m) for m in METHODS}
    res = batch(M, Kd, Kp)
    batch_certified = [m for m in METHODS if res.certified[m][0]]
    assert not any_certified(certs) and not batch_certified, (
        f"dense: {_cert_report(certs)} | batch: {_batch_report(res)}")


def test_item3_singular_stiffness_decay_rate():
    """Issue 11, item 3 (second case): decay_rate claimed sigma = 2.6e-23 for a system with an
    exact zero eigenvalue."""
    system = ad.System(*_singular_c4())
    assert_reference_unstable(system)
    try:
        r = decay_rate(system)
    except ad.ModelError:
        return  # a refusal is sound
    assert not r.certified, f"decay_rate claims sigma = {r.sigma!r} (certified={r.certified})"


def test_item3_singular_stiffness_min_damping_scale():
    """Issue 11, item 3 (second case): min_damping_scale returned 0 although Kp has a nonzero
    skew part and a zero eigenvalue: no damping scale makes this system asymptotically stable
    (det Kp = 0 for every d), so the only sound answer is inf."""
    system = ad.System(*_singular_c4())
    assert_reference_unstable(system)
    for m in ("damping_weighted", "shapiro"):
        try:
            d = min_damping_scale(system, m)
        except ad.ModelError:
            continue  # a refusal is sound
        assert not math.isfinite(d), f"min_damping_scale({m}) = {d!r}; no d stabilizes"


# ---------------------------------------------------------------------------------------------
# item 4: InputUncertainty and a fooled condition estimate
# ---------------------------------------------------------------------------------------------
def _fooling_factor() -> np.ndarray:
    """Unit lower triangular L (n = 10) with a rank-one block of entries +-1000.

    The block 1000 a b^T (a = (1, 0, 0, -1, 0) on rows 5..9, b = (0, -1, -1, 1, 1) on columns
    0..4) is annihilated by LAPACK's start vectors (b sums to zero, a too), so dtrcon's
    estimate of ||L^{-1}||_1 is 1 instead of 2001: cond estimate 2001 against the true 4.0e6.
    """
    a = np.array([1.0, 0.0, 0.0, -1.0, 0.0])
    b = np.array([0.0, -1.0, -1.0, 1.0, 1.0])
    L = np.eye(10)
    L[5:, :5] = 1000.0 * np.outer(a, b)
    return L


def test_item4_input_error_fooled_condition_estimate():
    """Issue 11, item 4: integer M = L L^T (n = 10, L defeats dtrcon), Kd = Ks = M, Ka = 0.
    ||M^{-1}||_1 = 8.0e6 but the library weighted the input error by ~40, so
    certify(..., input_error=InputUncertainty(Ks=0.0025)) certified although a perturbation E with
    ||E||_1 <= 0.0025 (along the eigenvector of the smallest eigenvalue of M) makes Ks + E
    indefinite (alpha ~ -1.9e4) and the system unstable (abscissa ~ +138)."""
    from scipy.linalg import lapack

    L = _fooling_factor()
    M = L @ L.T  # integers, exact
    assert np.array_equal(M, np.round(M)) and np.abs(M).max() < 2**53
    rcond = float(lapack.dtrcon(L, norm="1", uplo="L", diag="N")[0])
    true_cond = np.linalg.norm(L, 1) * np.linalg.norm(np.linalg.inv(L), 1)
    nominal = ad.System(M, M, M)
    # without input error the nominal system is certified (today comfortably: err_alpha ~ 1e-7)
    plain = certify_or_refuse(nominal)

    _, V = np.linalg.eigh(M)
    v = V[:, 0]
    eps = 0.0024 / (np.abs(v).sum() * np.abs(v).max())
    Kp = M - eps * np.outer(v, v)  # exactly symmetric
    # the perturbation actually applied, exactly: E = Kp - M (as rationals)
    E = [[_frac(Kp[i, j]) - _frac(M[i, j]) for j in range(10)] for i in range(10)]
    norm1 = max(sum(abs(E[i][j]) for i in range(10)) for j in range(10))
    assert norm1 <= Fraction(25, 10000)
    perturbed = ad.System(M, M, Kp)
    assert_reference_unstable(perturbed)
    assert mp_abscissa(M, M, Kp) > 100.0

    cert = certify_or_refuse(nominal, input_error=InputUncertainty(Ks=0.0025))
    assert cert is None or not cert.certified, (
        f"certified with InputUncertainty(Ks=0.0025): {cert.verdict}, {cert.reason} (without input "
        f"error: {plain and plain.verdict}); a perturbation "
        f"of 1-norm {float(norm1):.4g} is unstable (dtrcon cond estimate {1 / rcond:.4g}, true "
        f"{true_cond:.4g}; ||M^-1||_1 = {np.linalg.norm(np.linalg.inv(M), 1):.4g})")


# ---------------------------------------------------------------------------------------------
# item 6: a nearly symmetric M, symmetrized silently
# ---------------------------------------------------------------------------------------------
def test_item6_nearly_symmetric_mass_not_certified():
    """Issue 11, item 6: M asymmetric by 4.9e-11 relative (inside the 1e-10 symmetry
    tolerance) with condition number 2e12. The symmetrized system is certified (ratio 0.98);
    the system as entered (exact reference on the ASYMMETRIC M) is unstable (abscissa
    ~ +7.7e-6). Accepted fixes: ModelError at construction, or "not certified"."""
    eta = 1e-12
    Ms = np.array([[1.0, 1.0 - eta], [1.0 - eta, 1.0]])  # cond ~ 2e12
    beta = 1e-4
    k = 0.98 * beta * math.sqrt(np.linalg.det(Ms))  # whitened ratio 0.98
    M = Ms - 2.45e-11 * J2  # M01 - M10 = -4.9e-11
    Kd, Kp = beta * Ms, Ms + k * J2
    rel = abs(M[0, 1] - M[1, 0]) / math.sqrt(M[0, 0] * M[1, 1])
    assert 4.8e-11 < rel < 5e-11 and np.linalg.cond(Ms) > 1e12
    stable, first = routh_hurwitz_exact(M, Kd, Kp)  # on the asymmetric M, as entered
    assert not stable, f"reproducer broken: Routh first column {[float(x) for x in first]}"
    assert mp_abscissa(M, Kd, Kp) > 1e-6
    try:
        system = ad.System(M, Kd, Kp)
    except ad.ModelError:
        return  # accepted fix: refuse the asymmetric mass
    cert = certify_or_refuse(system)
    assert cert is None or not cert.certified, (
        f"certified (ratio {cert.ratio:.6g}) the symmetrized M; the entered M gives abscissa "
        f"{mp_abscissa(M, Kd, Kp):.3g}")


# ---------------------------------------------------------------------------------------------
# robustness R1: certify_batch(..., invalid="mark") must not raise on huge entries
# ---------------------------------------------------------------------------------------------
def test_r1_batch_mark_huge_item_does_not_raise():
    """Issue 11, robustness R1: a stack of 1000 items, 999 trivial (M = Kd = Kp = I, n = 3) and
    one with entries near 9e307 (M = Kd = 9e307 I, Kp = 9e307 I + 1.35e308 J3: truly unstable,
    whitened ratio 1.5). certify_batch(..., invalid="mark") raised numpy.linalg.LinAlgError
    ("Eigenvalues did not converge"). It must mark the item (status != 0) or not certify it,
    and the other 999 verdicts must be unchanged."""
    n, N, bad = 3, 1000, 17
    big = 9e307
    M = np.broadcast_to(np.eye(n), (N, n, n)).copy()
    Kd, Kp = M.copy(), M.copy()
    M[bad] = Kd[bad] = big * np.eye(n)
    Kp[bad] = big * np.eye(n) + (1.5 * big) * J3
    # the reference on the exactly rescaled item (2^-1000: same eigenvalues, no overflow)
    c = 2.0**-1000
    assert_reference_unstable(ad.System(c * M[bad], c * Kd[bad], c * Kp[bad]))
    assert mp_abscissa(M[bad], Kd[bad], Kp[bad]) > 0.1  # ~ +0.18
    try:
        res = ad.certify_batch(M, Kd, Kp, invalid="mark")
    except np.linalg.LinAlgError as exc:
        pytest.fail(f"certify_batch(invalid='mark') raised LinAlgError: {exc}")
    if res.status[bad] == 0:
        for m in METHODS:
            assert not res.certified[m][bad], _batch_report(res, bad)
    others = np.arange(N) != bad
    ref = ad.certify_batch(M[others], Kd[others], Kp[others])
    for m in METHODS:
        assert np.array_equal(res.certified[m][others], ref.certified[m])
        assert np.array_equal(res.verdict(m)[others], ref.verdict(m))


# ---------------------------------------------------------------------------------------------
# robustness R2: the sparse path must not call a (barely) positive definite Ks "not applicable"
# ---------------------------------------------------------------------------------------------
#: 2x2 block [[x, y], [y, z]] with exact determinant > 0 (lambda_min ~ 6.6e-17) on which the
#: floating-point LDL^T meets a non-positive pivot (found by search; exact hex values)
_BARELY_PD = ("0x1.d2f3b1b2e32bep+0", "0x1.ae00ba212a9c6p+0", "0x1.8bfa3b45c0c60p+0")


def test_r2_sparse_barely_positive_definite_is_applicable():
    """Issue 11, robustness R2: Ks positive definite but barely, n = 600 sparse (M = Kd = I,
    Ka = 0, Ks = 128 diag(B, I) with B a 2x2 block of exact lambda_min ~ 8.5e-15). The sparse
    path estimated alpha < 0 (-1.1e-13) and reported "not applicable". Ks is provably
    positive definite (exact determinant of B > 0), so the criterion is applicable:
    inconclusive or certified are fine, "not applicable" is not."""
    x, y, z = (float.fromhex(h) for h in _BARELY_PD)
    det = _frac(x) * _frac(z) - _frac(y) ** 2
    assert x > 0 and det > 0  # exact: B (hence Ks) positive definite
    with mpmath.workdps(50):
        X, Y, Z = (mpmath.mpf(v) for v in (x, y, z))
        lam_min = 128 * (X + Z - mpmath.sqrt((X - Z) ** 2 + 4 * Y * Y)) / 2
        assert 0 < lam_min < 1e-14
    n = 600
    Ks = sp.block_diag([sp.csr_matrix(128.0 * np.array([[x, y], [y, z]])),
                        128.0 * sp.identity(n - 2)], format="csr")
    identity = sp.identity(n, format="csr")
    system = ad.System(identity, identity, Ks)
    for m in METHODS:
        cert = ad.certify(system, m, path="sparse")
        assert cert.verdict != "not applicable", (
            f"{m}: {cert.verdict} (alpha estimate {cert.alpha!r}, exact "
            f"{float(lam_min):.3g}): {cert.reason}")


# ---------------------------------------------------------------------------------------------
# property: an exact unit scaling (power-of-two diagonal congruence) changes no verdict
# ---------------------------------------------------------------------------------------------
def _random_spd(rng: np.random.Generator, n: int, cond: float) -> np.ndarray:
    Q, R = np.linalg.qr(rng.standard_normal((n, n)))
    Q = Q * np.sign(np.diag(R))
    d = np.exp(rng.uniform(0.0, math.log(cond), n))
    d[0], d[-1] = 1.0, cond
    A = (Q * d) @ Q.T
    return 0.5 * (A + A.T)


def _random_case(case: int):
    rng = np.random.default_rng(1100 + case)
    n = int(rng.integers(2, 7))
    M, Kd, Ks = (_random_spd(rng, n, 10.0) for _ in range(3))
    A = rng.standard_normal((n, n))
    S = A - A.T
    S = S / np.linalg.norm(S, 2)
    unit = ad.certify(ad.System(M, Kd, Ks + S), "damping_weighted")
    factor = (0.3, 0.7, 0.9, 1.3, 3.0)[case % 5]  # ratio well away from 1
    Kp = Ks + (factor * unit.admissible_scale) * S
    k = rng.integers(-20, 21, n)
    k[0], k[-1] = -20, 20  # 40 binary orders of magnitude
    return M, Kd, Kp, 2.0 ** k.astype(float)


@pytest.mark.parametrize("case", range(10))
def test_property_unit_scaling_changes_no_verdict(case):
    """Issue 11, property (expected to fail before the fix: bands widen with cond): the exact
    congruence p = T q with T = diag(2^k_i), k_i spanning 40 binary orders of magnitude
    (T^T X T is exact in float64), changes none of the congruence-invariant figures, so the
    verdict of certify must be identical and the band (tolerance) must agree within a factor
    4."""
    M, Kd, Kp, t = _random_case(case)
    T2 = np.outer(t, t)  # (T^T X T)_ij = t_i X_ij t_j, exact for powers of two
    plain = ad.System(M, Kd, Kp)
    scaled = ad.System(M * T2, Kd * T2, Kp * T2)
    problems = []
    for m in METHODS:
        a, b = ad.certify(plain, m), ad.certify(scaled, m)
        same_band = (a.tolerance == b.tolerance
                     or 0.25 <= b.tolerance / a.tolerance <= 4.0)
        if a.verdict != b.verdict or not same_band:
            problems.append(f"{m}: {a.verdict} (band {a.tolerance:.3g}) -> {b.verdict} "
                            f"(band {b.tolerance:.3g})")
    assert not problems, f"n={plain.n}: " + "; ".join(problems)
