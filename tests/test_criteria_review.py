"""Adversarial review of the criteria refactor (``criteria.py`` -> ``criteria/`` package).

What this file checks, and against what:

1. **Differential against the pre-refactor code.** The per-system verdict code of
   ``src/asymdesign/criteria.py`` at commit 857242b (``_ldexp`` .. ``_certificate``) is frozen
   below, verbatim; the new :func:`asymdesign.criteria.certificate_from_invariants` is compared
   with it field by field on figure tuples ``(alpha, err_alpha, beta, err_beta, gamma,
   err_gamma, gamma_d, err_gamma_d)``: random magnitudes over 600 decades, ratios within
   ``1e-13`` of 1, and hostile values (``0``, ``-0.0``, subnormals, ``1e308``, ``inf``, NaN,
   negative ``alpha``/``beta``, errors larger than the value). The rule of the review: the new
   code must never certify what the old code did not.
2. **Scalar path = batch path.** The criteria's ``interval`` + :func:`decide` on arrays (what
   :func:`asymdesign.batch.batch_verdicts` does) against the scalar path row by row, and
   :func:`asymdesign.batch.best_index` against :func:`asymdesign.criteria.best_of`.
3. **Soundness against the exact reference.** Random and tight (exact-boundary) systems,
   ``n = 1..6``, hidden by power-of-two congruences and unit scalings over hundreds of binary
   orders: everything ``certify`` / ``certify_batch`` certify must be Hurwitz by exact rational
   Routh–Hurwitz (:func:`asymdesign.rational.hurwitz_exact`), and ``decay_rate``'s ``sigma``
   must make ``p(mu - sigma)`` Hurwitz (exact Taylor shift of the exact characteristic
   polynomial).
4. **The registry.** Third and fourth criteria (2x and 3x Theorem 1's ratio, sound), criteria
   removed and re-added, a criterion that raises, more criteria than ``np.choose`` takes:
   ``certify_batch(...).best``, ``best_code``, ``[i]`` and ``verdict()`` against per-system
   ``certify``.

The review's findings (a -inf or negative figure certified by hand-made Invariants, NaN
tolerances, a NaN alpha reported applicable, "best" choices that differed between the batch and
per-system paths on NaN/-inf ratios, np.choose's 64-array limit, a result recomputed with a
replaced criterion, and two NaN cases stricter than before) were fixed; each test below now pins
the fixed behaviour. The deliberate changes assert old and new behaviour, so a further change is
seen.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import pytest

import asymdesign as ad
from asymdesign import batch, criteria, examples
from asymdesign.criteria import Invariants as NewInvariants
from asymdesign.criteria import best_of, certificate_from_invariants, decide, shapiro
from asymdesign.files import format_beside
from asymdesign.rational import characteristic_polynomial_exact, hurwitz_exact

RTOL = 1e-9
FIELDS = ("method", "alpha", "beta", "gamma", "gamma_d", "margin", "ratio", "certified",
          "applicable", "inconclusive", "admissible_scale", "tolerance", "reason")
ARRAY_FIELDS = ("ratio", "margin", "certified", "applicable", "inconclusive",
                "admissible_scale", "tolerance")
BUILTIN = ("shapiro", "damping_weighted")

# ---------------------------------------------------------------------------------------------
# Frozen oracle: the per-system verdict code of ``asymdesign/criteria.py`` at commit 857242b (the
# last commit before the criteria package), copied verbatim (``_ldexp`` .. ``_certificate``);
# only ``Certificate``/``Invariants`` are stand-ins and ``_SUBNORMAL``/``_EPS`` are defined here.
# ---------------------------------------------------------------------------------------------
_EPS = float(np.finfo(np.float64).eps)
_SUBNORMAL = 2.0 ** -1074


@dataclass(frozen=True)
class _OldInvariants:
    alpha: float
    beta: float
    gamma: float
    gamma_d: float
    err_alpha: float
    err_beta: float
    err_gamma: float
    err_gamma_d: float


Invariants = _OldInvariants


@dataclass(frozen=True)
class _OldCertificate:
    method: str
    alpha: float
    beta: float
    gamma: float
    gamma_d: float
    margin: float
    ratio: float
    certified: bool
    applicable: bool
    inconclusive: bool
    admissible_scale: float
    tolerance: float
    reason: str

    @property
    def verdict(self) -> str:  # verbatim from 857242b
        if self.certified:
            return "certified"
        if self.inconclusive:
            return "inconclusive"
        return "not certified" if self.applicable else "not applicable"


Certificate = _OldCertificate


def _ldexp(x: float, e: int) -> float:
    """``x 2^e`` for a Python float (``inf`` on overflow, like ``numpy.ldexp``)."""
    try:
        return math.ldexp(x, e)
    except OverflowError:
        return math.copysign(math.inf, x)


def _balance_exponent(alpha: float, beta: float | None = None) -> int:
    """:func:`balance_exponent` for one system (Python floats: no NumPy call overhead)."""
    if not (math.isfinite(alpha) and alpha > 0):
        return 0
    if beta is None:
        return -(math.frexp(alpha)[1] // 4)
    if not (math.isfinite(beta) and beta > 0):
        return 0
    return -((2 * math.frexp(beta)[1] + math.frexp(alpha)[1]) // 4)


def balanced(inv: Invariants, t: int) -> Invariants:
    """``inv`` time-scaled by ``2^t`` (:func:`balance_exponent`); each error grows by the
    smallest subnormal to cover a result that lands below the normal range."""
    def sc(x: float, p: int) -> float:
        return _ldexp(x, p * t)

    return Invariants(sc(inv.alpha, 2), sc(inv.beta, 1), sc(inv.gamma, 2), sc(inv.gamma_d, 1),
                      sc(inv.err_alpha, 2) + _SUBNORMAL, sc(inv.err_beta, 1) + _SUBNORMAL,
                      sc(inv.err_gamma, 2) + _SUBNORMAL, sc(inv.err_gamma_d, 1) + _SUBNORMAL)


#: Relative rounding of the few operations that form a ratio bound from the figures.
RATIO_ROUNDING = 16.0 * _EPS


def _safe_quotient(num: float, den: float) -> float:
    """``num / den`` as an upper bound: infinite unless both are finite and ``den > 0``."""
    if not (math.isfinite(num) and math.isfinite(den) and den > 0.0):
        return math.inf
    return num / den


def _shapiro_interval(inv: Invariants) -> tuple[float, float, float, float]:
    """``gamma/(beta sqrt(alpha))``, its worst-case lower and upper values and the margin
    ``beta sqrt(alpha) - gamma`` (system units), evaluated on balanced figures."""
    t = _balance_exponent(inv.alpha, inv.beta)
    b_inv = balanced(inv, t)
    a, da, b, db, g, dg = (b_inv.alpha, b_inv.err_alpha, b_inv.beta, b_inv.err_beta,
                           b_inv.gamma, b_inv.err_gamma)
    den_lo = (b - db) * math.sqrt(a - da) if b > db and a > da else 0.0
    den_hi = (b + db) * math.sqrt(a + da)
    hi = _safe_quotient(g + dg, den_lo)
    den = b * math.sqrt(a)
    margin = _ldexp(den - g, -2 * t)
    if den == 0.0 or den_hi == 0.0:  # beta or alpha underflows: no ratio, no proof
        return math.inf, math.inf if g > 0 else 0.0, math.inf, margin
    return g / den, max(g - dg, 0.0) / den_hi, hi, margin


def _damping_weighted_interval(inv: Invariants) -> tuple[float, float, float, float]:
    """``gamma_d/sqrt(alpha)``, its worst-case lower and upper values and the margin
    ``sqrt(alpha) - gamma_d`` (system units), evaluated on balanced figures.

    Since ``gamma_d <= gamma/beta`` (docs/theory.md, "Certificates"), Theorem 1's upper value is
    an upper value here too; taking the smaller keeps "damping_weighted certifies whatever shapiro
    certifies" true under rounding as well. The proof needs ``Kd`` positive definite: when
    ``beta`` is zero within its error (a Cholesky factorization can succeed on an exactly
    indefinite float matrix), the upper value is infinite.
    """
    t = _balance_exponent(inv.alpha)
    b_inv = balanced(inv, t)
    a, da, g, dg = b_inv.alpha, b_inv.err_alpha, b_inv.gamma_d, b_inv.err_gamma_d
    den_lo = math.sqrt(a - da) if a > da else 0.0
    hi = min(_safe_quotient(g + dg, den_lo), _shapiro_interval(inv)[2])
    if inv.beta <= inv.err_beta:  # Kd not positive definite beyond rounding: no proof
        hi = math.inf
    margin = _ldexp(math.sqrt(a) - g, -t)
    return g / math.sqrt(a), max(g - dg, 0.0) / math.sqrt(a + da), hi, margin


_INTERVALS = {"shapiro": _shapiro_interval, "damping_weighted": _damping_weighted_interval}
_CONDITIONS = {"shapiro": "gamma < beta*sqrt(alpha)", "damping_weighted": "gamma_d < sqrt(alpha)"}


def _certificate(inv: Invariants, method: str, rtol: float) -> Certificate:
    figures = {"alpha": inv.alpha, "beta": inv.beta, "gamma": inv.gamma, "gamma_d": inv.gamma_d}
    if inv.alpha <= 0.0:
        zero = inv.alpha + inv.err_alpha > 0.0
        reason = (f"alpha = {inv.alpha:.3g} is zero within rounding (Ks may be singular)" if zero
                  else f"Ks is not positive definite (alpha = {inv.alpha:.3g})")
        reason += ": criterion not applicable"
        return Certificate(method, **figures, margin=-math.inf, ratio=math.inf, certified=False,
                           applicable=False, inconclusive=zero,
                           admissible_scale=0.0, tolerance=rtol, reason=reason)
    ratio, lo, hi, margin = _INTERVALS[method](inv)
    if ratio > 0 and math.isfinite(hi):
        band = max(rtol, hi / ratio - 1.0, 1.0 - lo / ratio)
    else:  # Ka == 0 (no relative width) or alpha/beta indistinguishable from 0
        band = rtol if math.isfinite(hi) else math.inf
    name = _CONDITIONS[method]
    certified = bool(hi * (1.0 + rtol + RATIO_ROUNDING) < 1.0)
    refuted = bool(lo * (1.0 - rtol) > 1.0)
    inconclusive = not certified and not refuted
    shown = format_beside(ratio, 1.0)
    if certified:
        reason = f"{name} holds: ratio {shown} < 1 (band {band:.2g})"
    elif refuted:
        reason = f"{name} fails: ratio {shown} > 1; stability is not decided by this criterion"
    elif not math.isfinite(hi):
        reason = ("no finite rounding bound (alpha or beta zero within rounding, or figures out of "
                  "float range)")
    else:
        reason = f"ratio {shown} is within the rounding band {band:.2g} of 1"
    scale = math.inf if ratio == 0.0 else 1.0 / ratio
    return Certificate(method, **figures, margin=margin, ratio=ratio, certified=certified,
                       applicable=True, inconclusive=inconclusive, admissible_scale=scale,
                       tolerance=band, reason=reason)



# ---------------------------------------------------------------------------------------------
# figure tuples
# ---------------------------------------------------------------------------------------------
HOSTILE = (0.0, -0.0, 2.0 ** -1074, 3 * 2.0 ** -1074, 2.2250738585072014e-308, 1e-300, 1e-200,
           1e-160, 1e-16, 0.25, 0.5, 1.0, 2.0, 4.0, 1e16, 1e160, 1e200, 1e300, 1e308,
           1.7976931348623157e308, math.inf, -math.inf, math.nan, -1.0, -1e-300)


def figure_tuples(seed: int, count: int) -> list[tuple[float, ...]]:
    """``(a, da, b, db, g, dg, gd, dgd)`` tuples: hostile values, random magnitudes with ratios
    near 1, and a sane base with one or two hostile entries."""
    rng = random.Random(seed)
    out = []
    for _ in range(count):
        kind = rng.random()
        if kind < 0.4:
            out.append(tuple(rng.choice(HOSTILE) for _ in range(8)))
        elif kind < 0.7:
            a, b = 10.0 ** rng.uniform(-300, 300), 10.0 ** rng.uniform(-150, 150)
            r = rng.choice([rng.uniform(0, 2), 1 + rng.uniform(-1e-8, 1e-8),
                            1 + rng.uniform(-1e-13, 1e-13)])
            g, gd = r * b * math.sqrt(a), r * math.sqrt(a) * rng.uniform(0.5, 1)

            def e(x: float) -> float:
                return abs(x) * rng.choice([0.0, 1e-16, 1e-12, 1e-9, 1.0, 2.0, math.inf,
                                            2.0 ** -1074])

            out.append((a, e(a), b, e(b), g, e(g), gd, e(gd)))
        else:
            base = [1.0, 1e-16, 1.0, 1e-16, 0.5, 1e-16, 0.5, 1e-16]
            for _ in range(rng.choice((1, 2))):
                base[rng.randrange(8)] = rng.choice(HOSTILE)
            out.append(tuple(base))
    return out


def in_model_domain(t: tuple[float, ...]) -> bool:
    """Figures the error model can produce: errors and norms ``>= 0`` (or ``inf``/NaN);
    ``alpha``, ``beta`` anything."""
    _, da, _, db, g, dg, gd, dgd = t
    return not any(x < 0 for x in (da, db, dg, dgd, g, gd))


def new_inv(t: tuple[float, ...]) -> Invariants:
    a, da, b, db, g, dg, gd, dgd = t
    return NewInvariants(a, b, g, gd, da, db, dg, dgd)


def old_cert(t: tuple[float, ...], method: str) -> _OldCertificate | None:
    """The old certificate, ``None`` where the old code raised (math domain, division by 0)."""
    a, da, b, db, g, dg, gd, dgd = t
    try:
        return _certificate(_OldInvariants(a, b, g, gd, da, db, dg, dgd), method, RTOL)
    except (ValueError, ZeroDivisionError):
        return None


def same(x: object, y: object) -> bool:
    """Equality with NaN == NaN and the sign of zero distinguished."""
    if isinstance(x, (float, np.floating)) or isinstance(y, (float, np.floating)):
        fx, fy = float(x), float(y)  # type: ignore[arg-type]
        if math.isnan(fx) or math.isnan(fy):
            return math.isnan(fx) and math.isnan(fy)
        return fx == fy and math.copysign(1.0, fx) == math.copysign(1.0, fy)
    return x == y


TUPLES = figure_tuples(20261218, 12000)
MODEL = [t for t in TUPLES if in_model_domain(t)]


# ---------------------------------------------------------------------------------------------
# 1. new scalar path against the frozen old code
# ---------------------------------------------------------------------------------------------
def test_oracle_is_the_old_code_on_known_values() -> None:
    """The frozen copy reproduces the old verdicts on hand-checked figures."""
    c = _certificate(_OldInvariants(1.0, 1.0, 0.5, 0.5, 1e-16, 1e-16, 1e-16, 1e-16),
                     "shapiro", RTOL)
    assert (c.certified, c.ratio, c.margin, c.admissible_scale) == (True, 0.5, 0.5, 2.0)
    c = _certificate(_OldInvariants(1.0, 1.0, 1.0, 1.0, 1e-16, 1e-16, 1e-16, 1e-16),
                     "damping_weighted", RTOL)
    assert c.inconclusive and not c.certified


def test_new_never_certifies_what_old_did_not_in_model_domain() -> None:
    assert len(MODEL) > 6000
    offenders = []
    for t in MODEL:
        for m in BUILTIN:
            new = certificate_from_invariants(new_inv(t), m, RTOL)
            old = old_cert(t, m)
            if new.certified and not (old is not None and old.certified):
                offenders.append((m, t))
    assert offenders == []


def _nan_free_finite_gd(t: tuple[float, ...]) -> bool:
    """No NaN, and the damping-weighted ratio ``gamma_d / sqrt(alpha)`` does not overflow."""
    if any(math.isnan(x) for x in t) or t[6] == math.inf:
        return False
    with np.errstate(all="ignore"):
        return not (t[0] > 0 and float(np.float64(t[6]) / np.sqrt(t[0])) == math.inf)


def test_every_field_matches_old_on_nan_free_figures() -> None:
    """Outside the documented NaN / infinite damping-weighted ratio changes, every field
    (reason strings too) is the old one, bit for bit."""
    cases = [t for t in MODEL if _nan_free_finite_gd(t)]
    assert len(cases) > 3000
    diffs = []
    for t in cases:
        for m in BUILTIN:
            old = old_cert(t, m)
            assert old is not None, (m, t)  # the old code raises only on negative errors
            new = certificate_from_invariants(new_inv(t), m, RTOL)
            bad = [f for f in FIELDS if not same(getattr(old, f), getattr(new, f))]
            if bad:
                diffs.append((m, t, bad))
    assert diffs == []


def test_near_band_edge_verdicts_match_old() -> None:
    """Ratios within 1e-13 .. 1e-8 of 1, realistic errors: same verdicts, same bands."""
    rng = random.Random(5)
    for _ in range(3000):
        a, b = 10.0 ** rng.uniform(-300, 300), 10.0 ** rng.uniform(-150, 150)
        r = 1.0 + rng.choice((-1, 1)) * 10.0 ** rng.uniform(-13, -8)
        t = (a, a * 1e-15, b, b * 1e-15, r * b * math.sqrt(a), 1e-15 * r * b * math.sqrt(a),
             r * math.sqrt(a), 1e-15 * r * math.sqrt(a))
        for m in BUILTIN:
            old, new = old_cert(t, m), certificate_from_invariants(new_inv(t), m, RTOL)
            assert old is not None
            assert [same(getattr(old, f), getattr(new, f)) for f in FIELDS] == [True] * 13, t
            if r >= 1.0:
                assert not new.certified, t


# --- pinned differences: deliberate or harmless (new is stricter) ----------------------------
def test_difference_nan_beta_no_longer_certifies_damping_weighted() -> None:
    """Old: ``inv.beta <= inv.err_beta`` is False for NaN, so a NaN ``beta`` (Kd's
    definiteness unknown) did not block the damping-weighted proof; new: ``b > db`` is False,
    so it does. Stricter; only hand-made figures carry NaN."""
    t = (1e160, 1e-200, math.nan, 1e160, 2.0, math.nan, 4.0, 2.0 ** -1074)
    assert old_cert(t, "damping_weighted").certified
    new = certificate_from_invariants(new_inv(t), "damping_weighted", RTOL)
    assert not new.certified and new.inconclusive


def test_nan_error_falls_back_on_theorem1_as_before() -> None:
    """A NaN error of ``gamma_d`` is no bound (``proved_figures`` makes it ``inf``), and the
    damping-weighted upper value falls back on Theorem 1's, as in the old code (sound since
    ``gamma_d <= gamma / beta``). The review found the first version of the registry stricter
    here (``minimum`` propagated the NaN)."""
    t = (1.0, 1e-16, 1.0, 1e-16, 0.5, 1e-16, 0.5, math.nan)
    assert old_cert(t, "damping_weighted").certified
    assert certificate_from_invariants(new_inv(t), "damping_weighted", RTOL).certified


def test_unproved_nan_gamma_does_not_block_damping_weighted() -> None:
    """The sparse path reports a failed ``gamma`` estimate as ``gamma = NaN, err_gamma = inf``
    while ``gamma_d`` may be proved: Theorem 1's upper value is ``inf`` and the damping-weighted
    bound stands, as in the old code (the first version of the registry lost this: ``NaN + inf``
    made Theorem 1's upper value NaN and ``minimum`` propagated it)."""
    t = (1.0, 1e-12, 1.0, 1e-12, math.nan, math.inf, 0.5, 1e-12)
    assert old_cert(t, "damping_weighted").certified
    assert certificate_from_invariants(new_inv(t), "damping_weighted", RTOL).certified
    assert not certificate_from_invariants(new_inv(t), "shapiro", RTOL).certified


def test_difference_nan_alpha() -> None:
    """NaN ``alpha``: old said applicable, ratio NaN, inconclusive; new says not applicable
    (ratio ``inf``, margin ``-inf``), as ``decide`` and the batch arrays do."""
    t = (math.nan, 1e-300, 1.0, 1e-16, 0.5, 1e-16, 0.5, 1e-16)
    for m in BUILTIN:
        old = old_cert(t, m)
        new = certificate_from_invariants(new_inv(t), m, RTOL)
        assert old.verdict == "inconclusive" and math.isnan(old.ratio)
        assert new.verdict == "not applicable" and new.ratio == math.inf
        assert not new.certified and not old.certified


# --- pinned differences: bugs -----------------------------------------------------------------
@pytest.mark.parametrize("t", [
    (0.25, 1e-16, 1.7976931348623157e308, 2.0 ** -1074, 1e-300, 2.0 ** -1074, math.inf, 4.0),
    (2.2250738585072014e-308, 0.0, 4.0, 0.5, 1e-300, 1.0, 1e160, 1e-16),
])
def test_tolerance_at_least_rtol_when_the_ratio_overflows(t: tuple) -> None:
    old = old_cert(t, "damping_weighted")
    new = certificate_from_invariants(new_inv(t), "damping_weighted", RTOL)
    assert old.verdict == new.verdict and new.ratio == math.inf
    assert old.tolerance == RTOL
    assert new.tolerance >= RTOL


NEGATIVE_INF_CASES = [  # (method, figures): the old code refused each, the new one certifies
    ("shapiro", (1.0, 1e-16, 1.0, 1e-16, 0.5, -math.inf, 0.5, 1e-16)),
    ("shapiro", (1.0, 1e-16, 1.0, 1e-16, -math.inf, 1e-16, 0.5, 1e-16)),
    ("damping_weighted", (1.0, 1e-16, 1.0, 1e-16, 2.0, 1e-16, 0.5, -math.inf)),
    ("damping_weighted", (1.0, 1e-16, 1.0, 1e-16, 2.0, 1e-16, -math.inf, 1e-16)),
    ("damping_weighted", (1e200, 1e-300, 1e308, 1e-300, -math.inf, 1e160, 1.5e-323, 1e160)),
]


@pytest.mark.parametrize("method,t", NEGATIVE_INF_CASES)
def test_negative_infinite_figures_are_not_certified(method: str, t: tuple) -> None:
    old = old_cert(t, method)
    assert not old.certified
    assert not certificate_from_invariants(new_inv(t), method, RTOL).certified


def test_new_certifies_what_old_did_not_only_with_negative_inputs() -> None:
    """Over the whole hostile set (negative errors and norms included), every new
    certification the old code refused has a negative entry among the errors or norms."""
    for t in TUPLES:
        for m in BUILTIN:
            new = certificate_from_invariants(new_inv(t), m, RTOL)
            old = old_cert(t, m)
            if new.certified and not (old is not None and old.certified):
                assert not in_model_domain(t), (m, t)


# ---------------------------------------------------------------------------------------------
# 2. batch path (interval + decide on arrays) against the scalar path
# ---------------------------------------------------------------------------------------------
def _array_verdicts(rows: list[tuple[float, ...]]) -> dict[str, dict[str, np.ndarray]]:
    A = np.array(rows, dtype=np.float64).T
    with np.errstate(all="ignore"):
        per = {c.name: decide(A[0], A[1], *criteria.criterion_interval(c, *A), RTOL)
               for c in criteria.criteria()}
        via_batch = batch.batch_verdicts(*A, RTOL)
    for m in per:  # batch.batch_verdicts is exactly this
        for k in ARRAY_FIELDS:
            np.testing.assert_array_equal(per[m][k], via_batch[m][k])
    return per


def _compare_rows(rows: list[tuple[float, ...]]) -> tuple[list, list]:
    per = _array_verdicts(rows)
    names = tuple(per)
    pick = batch.best_index(per, names)
    field_diffs, best_diffs = [], []
    for i, t in enumerate(rows):
        certs = {m: certificate_from_invariants(new_inv(t), m, RTOL) for m in names}
        for m in names:
            bad = [k for k in ARRAY_FIELDS if not same(getattr(certs[m], k), per[m][k][i].item())]
            if bad:
                field_diffs.append((m, t, bad))
        if best_of(certs).method != names[pick[i]]:
            best_diffs.append((i, t, best_of(certs).method, names[pick[i]]))
    return field_diffs, best_diffs


def test_batch_equals_scalar_including_inf_nan_rows() -> None:
    """Every field on every model-domain tuple but a NaN ``alpha`` (pinned below), NaN and inf
    rows included; the "best" choice too where no ratio is NaN (pinned below)."""
    rows = [t for t in MODEL if not math.isnan(t[0])]
    assert any(math.inf in t for t in rows) and any(math.isnan(x) for t in rows for x in t)
    field_diffs, best_diffs = _compare_rows(rows)
    assert field_diffs == []
    per = _array_verdicts(rows)
    nan_ratio = np.any([np.isnan(per[m]["ratio"]) for m in per], axis=0)
    assert np.count_nonzero(~nan_ratio) > 5000
    assert [d for d in best_diffs if not nan_ratio[d[0]]] == []


def test_batch_equals_scalar_nan_alpha() -> None:
    field_diffs, _ = _compare_rows([(math.nan, 1e-300, 1.0, 1e-16, 0.5, 1e-16, 0.5, 1e-16)])
    assert field_diffs == []


def test_best_choice_with_nan_ratio() -> None:
    _, best_diffs = _compare_rows([(1e160, 1.0, 2.0 ** -1074, 1e-300, math.nan, -0.0, 1e160,
                                    1e200)])
    assert best_diffs == []


def test_best_choice_with_negative_infinite_ratio() -> None:
    _, best_diffs = _compare_rows([(1e160, 1e300, 2.0, 0.25, 1.0, 1e16, -math.inf, 1e200)])
    assert best_diffs == []


# ---------------------------------------------------------------------------------------------
# 3. soundness against exact Routh-Hurwitz
# ---------------------------------------------------------------------------------------------
def routh_hurwitz(coeffs: list[Fraction]) -> bool:
    """Every root of ``sum c_k x^(d-k)`` (``c_0 > 0``) in the open left half-plane (Routh's
    first column all positive; a zero entry means not asymptotically stable)."""
    c = list(coeffs)
    if c[0] <= 0 or any(x <= 0 for x in c):
        return False
    r0, r1 = c[0::2], c[1::2]
    first = [r0[0], r1[0]] if r1 else [r0[0]]
    for _ in range(len(c) - 2):
        if r1[0] == 0:
            return False
        width = max(len(r0) - 1, 1)
        new = [(r1[0] * (r0[j + 1] if j + 1 < len(r0) else 0)
                - r0[0] * (r1[j + 1] if j + 1 < len(r1) else 0)) / r1[0] for j in range(width)]
        r0, r1 = r1, new
        first.append(new[0])
    return all(x > 0 for x in first)


def taylor_shift(coeffs: tuple[Fraction, ...], sigma: Fraction) -> list[Fraction]:
    """Coefficients (highest first) of ``q(mu) = p(mu - sigma)``."""
    low = list(reversed(coeffs))  # p = sum low[k] x^k
    d = len(low) - 1
    for i in range(d):  # repeated synthetic division by (x + sigma)
        for k in range(d - 1, i - 1, -1):
            low[k] -= sigma * low[k + 1]
    return list(reversed(low))


def exactly_stable(system: ad.System, sigma: float = 0.0) -> bool:
    coeffs = characteristic_polynomial_exact(system)
    return routh_hurwitz(taylor_shift(coeffs, Fraction(sigma)) if sigma else list(coeffs))


def test_routh_helper_agrees_with_hurwitz_exact() -> None:
    from helpers.systems import random_system
    seen = set()
    for seed in range(40):
        s = random_system(seed, 1 + seed % 4, 3.0, (0.5, 0.99, 1.01, 3.0)[seed % 4])
        ref = hurwitz_exact(s).stable
        assert exactly_stable(s) == ref
        seen.add(ref)
    assert seen == {True, False}
    # p(mu - sigma) for p = (x + 1)(x + 3): stable up to sigma < 1
    p = (Fraction(1), Fraction(4), Fraction(3))
    assert routh_hurwitz(taylor_shift(p, Fraction(999, 1000)))
    assert not routh_hurwitz(taylor_shift(p, Fraction(1)))


def _skew_unit(n: int) -> np.ndarray:
    J = np.zeros((n, n))
    for i in range(0, n - 1, 2):
        J[i, i + 1], J[i + 1, i] = 1.0, -1.0
    return J


def _sym(A: np.ndarray) -> np.ndarray:
    return 0.5 * (A + A.T)  # exactly symmetric


def tight_system(rng: np.random.Generator, n: int) -> tuple[ad.System, float]:
    """``M = m I``, ``Kd = d I``, ``Kp = k I + c J``: exact boundary ``c* = d sqrt(k/m)``;
    ``c = c* (1 + delta)``; hidden by a congruence and unit scalings. Returns ``delta``."""
    m, d, k = (float(x) for x in 10.0 ** rng.uniform(-3, 3, 3))
    delta = float(rng.choice([-1, 1]) * 10.0 ** rng.uniform(-13, -1))
    c = d * math.sqrt(k / m) * (1.0 + delta)
    M, Kd, Kp = m * np.eye(n), d * np.eye(n), k * np.eye(n) + c * _skew_unit(n)
    kind = rng.integers(3)
    if kind == 1:  # power-of-two congruence over hundreds of binary orders: exact
        D = np.diag(2.0 ** rng.integers(-150, 150, n))
        M, Kd, Kp = D @ M @ D, D @ Kd @ D, D @ Kp @ D
    elif kind == 2:  # dense congruence (rounds: the truth is the rounded system)
        T = rng.standard_normal((n, n)) + 2.0 * np.eye(n)
        M, Kd, Kp = T.T @ M @ T, T.T @ Kd @ T, T.T @ Kp @ T
    u, a = 2.0 ** int(rng.integers(-300, 300)), 2.0 ** int(rng.integers(-150, 150))
    return ad.System(_sym(M) * u, _sym(Kd) * (u * a), Kp * (u * a * a)), delta


def random_scaled_system(rng: np.random.Generator, n: int) -> ad.System:
    """Random ``M``, ``Kd``, ``Ks`` of random conditioning and units, skew part sized to
    ``factor`` times the damping-weighted limit (factor near 1 most of the time)."""
    def spd(log_cond: float) -> np.ndarray:
        Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
        ev = 10.0 ** rng.uniform(0.0, log_cond, n)
        return _sym((Q * ev) @ Q.T)

    M, Kd, Ks = spd(4.0) * 10.0 ** rng.uniform(-6, 6), spd(4.0), spd(4.0)
    S = rng.standard_normal((n, n))
    S = S - S.T
    unit = ad.System(M, Kd, Ks + S)
    factor = float(rng.choice([0.3, 0.9, 0.999, 0.999999, 1.000001, 1.1, 3.0]))
    cert = ad.certify(unit, "damping_weighted")
    t = factor * cert.admissible_scale if cert.applicable and n > 1 else factor
    u, a = 2.0 ** int(rng.integers(-200, 200)), 10.0 ** rng.uniform(-40, 40)
    return ad.System(M * u, _sym(Kd * (u * a)), (Ks + t * S) * (u * a * a))


def _cases(seed: int, count: int) -> list[tuple[ad.System, str]]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        n = 1 + i % 6
        if i % 2:
            s, delta = tight_system(rng, n)
            out.append((s, "tight-stable" if delta < 0 else "tight-unstable"))
        else:
            out.append((random_scaled_system(rng, n), "random"))
    return out


CASES = _cases(77, 72)


def test_certify_is_sound_on_tight_and_random_systems() -> None:
    certified, labels = 0, set()
    for s, label in CASES:
        try:
            certs = {m: ad.certify(s, m) for m in (*criteria.names(), "best")}
        except ad.ModelError:
            continue
        if not any(c.certified for c in certs.values()):
            continue
        assert exactly_stable(s), (label, s.M, s.Kd, s.Kp, {m: c.ratio for m, c in certs.items()})
        certified += 1
        labels.add(label)
    assert certified >= 20 and {"random", "tight-stable"} <= labels


def test_certify_batch_is_sound_on_the_same_systems() -> None:
    by_n: dict[int, list[ad.System]] = {}
    for s, _ in CASES:
        by_n.setdefault(s.n, []).append(s)
    certified = 0
    for n, systems in by_n.items():
        res = ad.certify_batch(*batch.stack_systems(systems), invalid="mark")
        for m in (*res.methods, "best"):
            for i in np.flatnonzero(res.certified[m]):
                assert exactly_stable(systems[i]), (n, i, m)
                certified += 1
        verdicts = res.verdict()
        for i in range(len(systems)):
            if res.valid[i]:
                assert verdicts[i] == res[i].verdict
    assert certified >= 20


def test_decay_rate_sigma_is_exact() -> None:
    """``abscissa <= -sigma``: ``p(mu - sigma)`` Hurwitz in exact arithmetic."""
    rng = np.random.default_rng(3)
    checked = 0
    for i in range(10):
        n = 1 + i % 3
        s = tight_system(rng, n)[0] if i % 2 else random_scaled_system(rng, n)
        try:
            d = ad.decay_rate(s, n_grid=8, xtol=1e-3)
        except ad.ModelError:
            continue
        if not d.certified:
            continue
        assert d.sigma >= 0.0 and d.abscissa_bound == -d.sigma
        assert exactly_stable(s, d.sigma), (i, d.sigma)
        checked += 1
    assert checked >= 3


# ---------------------------------------------------------------------------------------------
# 4. the registry: more criteria, removed criteria, a criterion that raises
# ---------------------------------------------------------------------------------------------
def _scaled_theorem1(k: float, name: str) -> criteria.Criterion:
    """``k`` times Theorem 1's ratio (``k >= 1``: weaker than Theorem 1, hence sound;
    ``k < 1``: NOT sound, used only to make a later criterion win "best" in plumbing tests)."""
    def interval(a, da, b, db, g, dg, gd, dgd):
        r, lo, hi, margin = shapiro.interval(a, da, b, db, g, dg, gd, dgd)
        return k * r, k * lo, k * hi, margin

    return criteria.Criterion(
        name=name, label=f"{k:g} x Theorem 1", short_label=name, condition=f"{k:g} gamma < ...",
        ratio_text="", title_tex=name,
        ratio=lambda a, b, g, gd: k * shapiro.ratio(a, b, g, gd), interval=interval)


@pytest.fixture
def registry_guard():
    """Restore the registry exactly (names and objects, in order) whatever a test did."""
    saved = criteria.criteria()
    yield
    for name in criteria.names():
        criteria.unregister(name)
    for c in saved:
        criteria.register(c)
    assert criteria.criteria() == saved


def _family() -> list[ad.System]:
    """2-DOF systems from clearly stable to clearly not, plus a non-applicable one."""
    out = [examples.two_dof(t) for t in (0.0, 0.01, 0.05, 0.1, 0.15, 0.3, 0.5, 2.0)]
    out.append(ad.System(np.diag([1.0, 2.0]), np.eye(2), np.array([[1.0, 0.3], [-0.3, -1.0]])))
    return out


def _check_batch_against_certify(systems: list[ad.System]) -> int:
    """``best``, ``best_code``, ``[i]``, ``verdict()`` of certify_batch against certify."""
    stack = batch.stack_systems(systems)
    res = ad.certify_batch(*stack)
    assert res.methods == criteria.names()
    assert set(res.ratio) == {*criteria.names(), "best"}
    wins = set()
    for i, s in enumerate(systems):
        ref = ad.certify(s, proofs=False)  # the batch's "best" is the strongest criterion
        assert res.best[i] == res.methods[res.best_code[i]] == ref.method, i
        assert res[i].method == ref.method and res[i].verdict == ref.verdict
        assert res.verdict()[i] == ref.verdict
        for m in res.methods:
            c = ad.certify(s, m)
            assert res.verdict(m)[i] == c.verdict, (i, m)
            assert res.certified[m][i] == c.certified
            assert res.ratio[m][i] == pytest.approx(c.ratio, rel=1e-9, abs=1e-300)
        assert res.ratio["best"][i] == res.ratio[res.best[i]][i]
        wins.add(ref.method)
        by_method = ad.certify_batch(*stack, method=res.best[i])
        assert by_method[i].method == res.best[i]
    return len(wins)


def test_third_and_fourth_sound_criteria(registry_guard) -> None:
    criteria.register(_scaled_theorem1(2.0, "toy_2x"))
    criteria.register(_scaled_theorem1(3.0, "toy_3x"))
    systems = _family()
    _check_batch_against_certify(systems)
    res = ad.certify_batch(*batch.stack_systems(systems))
    for i in range(len(systems)):
        # sound toys never win, and certify only what Theorem 1 certifies
        assert res.best[i] in BUILTIN
        for toy in ("toy_2x", "toy_3x"):
            assert not res.certified[toy][i] or res.certified["shapiro"][i]


def test_later_criteria_winning_best_index_correctly(registry_guard) -> None:
    """Plumbing only (unsound toys): the 3rd and 4th criteria win "best" and ``best_code``
    must index ``methods`` correctly, also after the built-ins are removed and re-added in
    another order (indices shift)."""
    criteria.register(_scaled_theorem1(0.5, "toy_half"))
    criteria.register(_scaled_theorem1(0.25, "toy_quarter"))
    systems = _family()
    _check_batch_against_certify(systems)
    res = ad.certify_batch(*batch.stack_systems(systems))
    assert "toy_quarter" in set(res.best)
    sh = criteria.get("shapiro")
    criteria.unregister("shapiro")
    criteria.register(sh)  # now last: methods = (damping_weighted, toy_half, toy_quarter, shapiro)
    assert criteria.names()[-1] == "shapiro"
    _check_batch_against_certify(systems)
    criteria.unregister("toy_quarter")
    criteria.unregister("damping_weighted")
    assert _check_batch_against_certify(systems) >= 1


def test_a_raising_criterion_leaves_no_trace(registry_guard) -> None:
    def boom(*args):
        raise RuntimeError("criterion failed")

    bad = criteria.Criterion(name="toy_boom", label="", short_label="", condition="",
                             ratio_text="", title_tex="", ratio=boom, interval=boom)
    systems = _family()
    stack = batch.stack_systems(systems)
    before = ad.certify_batch(*stack)
    criteria.register(bad)
    with pytest.raises(RuntimeError):
        ad.certify(systems[1])
    with pytest.raises(RuntimeError):
        ad.certify_batch(*stack)
    assert ad.certify(systems[1], "shapiro").certified  # the others still work alone
    criteria.unregister("toy_boom")
    after = ad.certify_batch(*stack)
    np.testing.assert_array_equal(before.best_code, after.best_code)
    for m in (*BUILTIN, "best"):
        np.testing.assert_array_equal(before.certified[m], after.certified[m])
    _check_batch_against_certify(systems)


def test_result_made_before_a_registry_change(registry_guard) -> None:
    """A BatchCertificates keeps its ``methods`` and the criteria themselves: ``[i]`` is
    computed with the criteria the arrays came from, whatever the registry holds later."""
    systems = _family()
    res = ad.certify_batch(*batch.stack_systems(systems))
    before = [res[i] for i in range(len(systems))]
    criteria.register(_scaled_theorem1(2.0, "toy_2x"))
    assert res.methods == BUILTIN and res[1].method in BUILTIN
    criteria.unregister("shapiro")
    assert [res[i] for i in range(len(systems))] == before


def test_replaced_criterion_and_an_old_result(registry_guard) -> None:
    systems = _family()
    res = ad.certify_batch(*batch.stack_systems(systems), method="shapiro")
    criteria.register(_scaled_theorem1(3.0, "shapiro"), replace=True)
    for i in range(len(systems)):
        assert res[i].certified == res.certified["shapiro"][i]


def test_many_criteria(registry_guard) -> None:
    for j in range(64):
        criteria.register(_scaled_theorem1(2.0 + j, f"toy_{j}"))
    res = ad.certify_batch(*batch.stack_systems(_family()))
    assert len(res.methods) == 66
