"""The registry of sufficient stability criteria: one entry per criterion, one verdict rule.

A criterion is a :class:`Criterion`: its name (the key used by every API, output and file), its
labels for people (plain text and TeX), the condition it checks, and two functions of the
figures ``alpha, beta, gamma, gamma_d`` (:class:`~asymdesign.criteria.Invariants`), both
vectorized over NumPy arrays so that one implementation serves the per-system, sparse and
batched certificates:

``ratio(alpha, beta, gamma, gamma_d)``
    the nominal ratio (``< 1`` proves stability) on exact figures, for charts;
``interval(alpha, err_alpha, beta, err_beta, gamma, err_gamma, gamma_d, err_gamma_d)``
    the rounding model of the criterion: the nominal ratio, its worst-case lower and upper
    values over the error boxes of the figures, and the margin, as arrays.

:func:`decide` turns ``(ratio, lo, hi)`` into a verdict, the same rule for every criterion
(docs/theory.md, "Rounding"): ``certified`` only when ``hi (1 + rtol + RATIO_ROUNDING) < 1``,
``refuted`` when ``lo (1 - rtol) > 1``, otherwise ``inconclusive``.

Adding a criterion is one new module that builds a :class:`Criterion` and passes it to
:func:`register` (``asymdesign.criteria`` imports the built-in ones); ``certify``,
``certify_batch``, ``compare``, sweeps, the CLI table and the reports then offer it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..deferred import require
from ..errors import ModelError
from .rounding import RATIO_ROUNDING, fmax, gyroscopic_alpha, proved_figures, where

__all__ = ["BEST", "VERDICTS", "VERDICTS_BY_STRENGTH", "Criterion", "CriterionNames",
           "ProofMethod", "all_names", "check_method", "criteria", "criterion_interval", "decide",
           "get", "get_proof", "labels", "names", "proof_names", "proofs", "register",
           "register_proof", "unregister", "unregister_proof"]

#: The pseudo-method that asks for every criterion and reports the strongest.
BEST = "best"
#: Verdict words, by code: the first four are those of ``Certificate.verdict``; ``"invalid"``
#: marks an item of a batch whose matrices are not valid.
VERDICTS: tuple[str, ...] = ("certified", "not certified", "inconclusive", "not applicable",
                             "invalid")
#: The same words from the strongest verdict to the weakest, for legends and colour scales.
VERDICTS_BY_STRENGTH: tuple[str, ...] = ("certified", "inconclusive", "not certified",
                                         "not applicable", "invalid")

Interval = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Criterion:
    """A sufficient stability criterion.

    Attributes
    ----------
    name : str
        Key in every API and output (``method="shapiro"``, ``ratio_shapiro`` columns).
    label : str
        Plain-text name for tables and reports, e.g. ``"Theorem 1 (shapiro)"``.
    short_label : str
        Short plain-text name for chart legends, e.g. ``"Theorem 1"``.
    condition : str
        The condition in plain text, e.g. ``"gamma < beta*sqrt(alpha)"``.
    ratio_text : str
        The ratio in plain text, e.g. ``"gamma / (beta sqrt(alpha))"``.
    title_tex : str
        TeX title with the condition, for LaTeX reports.
    ratio : callable
        Nominal ratio from ``(alpha, beta, gamma, gamma_d)``, vectorized (``inf`` where
        ``alpha <= 0`` is the caller's business: :func:`decide` masks it).
    interval : callable
        ``(alpha, err_alpha, beta, err_beta, gamma, err_gamma, gamma_d, err_gamma_d) ->
        (ratio, lo, hi, margin)`` on arrays: the nominal ratio, proved lower and upper values
        of the ratio over the error boxes, and the margin in the system's units.
    source : str
        Where the criterion is stated and proved (a section of docs/theory.md).
    color : str
        Matplotlib colour of the criterion in charts.
    inverse_in_damping : bool
        Whether the ratio of ``(M, d Kd, Kp)`` is ``ratio(M, Kd, Kp) / d`` for every ``d > 0``
        (then :func:`~asymdesign.criteria.min_damping_scale` is the ratio itself).
    closed_form : callable, optional
        For SymPy derivations (``n <= 3``): given an object with attributes ``Ks, M, Kd, detM,
        detKd, wMw, wDw, beta`` (SymPy matrices and expressions; ``beta`` may be ``None``),
        return ``(P, note)`` with ``P`` a matrix whose positive definiteness is the condition
        (``None`` when there is no closed form) and a sentence for the derivation's notes.
        ``P`` may instead be a sequence of expressions, each ``> 0`` (the gyroscopic forms).
    closed_form_gyroscopic : bool
        Whether ``closed_form`` accounts for a gyroscopic damping (its attributes ``gyroscopic``
        and ``gMg``, ``delta^2 = gMg / det M``); derivations of a gyroscopic system with a
        criterion whose closed form does not are refused rather than ignore ``G``.
    """

    name: str
    label: str
    short_label: str
    condition: str
    ratio_text: str
    title_tex: str
    ratio: Callable[..., Any]
    interval: Callable[..., Interval]
    source: str = ""
    color: str = "tab:gray"
    closed_form: Callable[[Any], tuple[Any, str]] | None = None
    inverse_in_damping: bool = False
    closed_form_gyroscopic: bool = False

    def to_dict(self) -> dict[str, Any]:
        """The descriptive fields (the functions are left out)."""
        return {"name": self.name, "label": self.label, "short_label": self.short_label,
                "condition": self.condition, "ratio_text": self.ratio_text,
                "title_tex": self.title_tex, "source": self.source, "color": self.color,
                "closed_form": self.closed_form is not None,
                "inverse_in_damping": self.inverse_in_damping}

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name.isidentifier()
                and self.name != BEST):
            raise ValueError(f"criterion name must be an identifier other than {BEST!r} "
                             f"(got {self.name!r})")


_REGISTRY: dict[str, Criterion] = {}


def register(criterion: Criterion, *, replace: bool = False) -> Criterion:
    """Add ``criterion`` to the registry (after the ones already there) and return it.

    The order of registration is the order of tables and of ties in ``"best"`` (the earlier
    criterion wins a tie): register weaker criteria first. ``replace=True`` replaces an entry of
    the same name in place.
    """
    if (criterion.name in _REGISTRY and not replace) or criterion.name in _PROOFS:
        raise ValueError(f"a method named {criterion.name!r} is already registered")
    _REGISTRY[criterion.name] = criterion
    return criterion


def unregister(name: str) -> None:
    """Remove a criterion (the built-in ones can be removed too; tests restore them)."""
    if name not in _REGISTRY:
        raise KeyError(name)
    del _REGISTRY[name]


def criteria() -> tuple[Criterion, ...]:
    """The registered criteria, in registration order."""
    return tuple(_REGISTRY.values())


def names() -> tuple[str, ...]:
    """Names of the registered criteria, in registration order."""
    return tuple(_REGISTRY)


def get(name: str) -> Criterion:
    """The criterion called ``name`` (``ModelError`` naming the choices otherwise)."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ModelError(f"method: unknown method {name!r}; choose one of "
                         f"{', '.join(names())}") from None


def labels() -> dict[str, str]:
    """``{name: label}`` of the registered criteria and proofs, plus ``"best"``."""
    require(_PROVIDER)
    out = {c.name: c.label for c in _REGISTRY.values()}
    out.update({p.name: p.label for p in _PROOFS.values()})
    out[BEST] = BEST
    return out


def check_method(method: str, allow_best: bool = True, allow_proofs: bool = True) -> None:
    """``ValueError`` unless ``method`` is a registered criterion (or proof, or ``"best"``)."""
    allowed = all_names() if allow_proofs else names()
    if allow_best:
        allowed = (*allowed, BEST)
    if method not in allowed:
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(allowed)}")


# ---------------------------------------------------------------------------------------------
# the second kind of entry: proofs that operate on the System itself
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ProofMethod:
    """A verified proof that works on the system's matrices rather than on its figures.

    Criteria (:class:`Criterion`) are closed-form functions of ``alpha, beta, gamma, gamma_d``
    that scale to sparse systems of any size; a proof decides from the matrices themselves
    (e.g. a generalized Lyapunov certificate, eigenvalue enclosures) and costs a dense
    factorization or more, so it has a size limit.

    Attributes
    ----------
    name, label, short_label : str
        As for :class:`Criterion`.
    condition : str
        What is proved, in plain text.
    run : callable
        ``run(system, rtol, input_error) -> outcome`` where the outcome has ``certified``,
        ``inconclusive``, ``refuted`` (proved unstable), ``ratio``, ``margin`` and ``reason``
        attributes and a ``to_dict()`` method; ``input_error`` is ``None`` or an
        :class:`~asymdesign.criteria.InputUncertainty` whose spectral-norm bounds the proof
        must cover (each entry of an error is at most its spectral norm). ``ModelError`` for a
        system (or an input error) it cannot take.
    max_n : int
        Largest ``n`` that ``method="best"`` and ``compare`` try it on (an explicit
        ``method=name`` is limited by the proof itself).
    source : str
        Where it is stated and proved (a section of docs/theory.md).
    color : str
        Matplotlib colour in charts.
    """

    name: str
    label: str
    short_label: str
    condition: str
    run: Callable[..., Any]
    max_n: int
    source: str = ""
    color: str = "tab:gray"

    def to_dict(self) -> dict[str, Any]:
        """The descriptive fields (the function is left out)."""
        return {"name": self.name, "label": self.label, "short_label": self.short_label,
                "condition": self.condition, "max_n": self.max_n, "source": self.source,
                "color": self.color}

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name.isidentifier()
                and self.name != BEST):
            raise ValueError(f"proof name must be an identifier other than {BEST!r} "
                             f"(got {self.name!r})")


_PROOFS: dict[str, ProofMethod] = {}
#: The deferred registrations (:mod:`asymdesign.deferred`) of the built-in proofs
#: (:mod:`asymdesign.proofs`): every reader of the proof registry requires them first, so the
#: built-in proofs are there even when ``asymdesign.criteria`` was imported on its own.
_PROVIDER = "proofs"


def register_proof(proof: ProofMethod, *, replace: bool = False) -> ProofMethod:
    """Add ``proof`` to the proof registry (tried by ``"best"`` in registration order; the
    built-in proofs are registered first, whatever was imported first)."""
    require(_PROVIDER)
    if (proof.name in _PROOFS and not replace) or proof.name in _REGISTRY:
        raise ValueError(f"a method named {proof.name!r} is already registered")
    _PROOFS[proof.name] = proof
    return proof


def unregister_proof(name: str) -> None:
    """Remove a proof method."""
    require(_PROVIDER)
    if name not in _PROOFS:
        raise KeyError(name)
    del _PROOFS[name]


def proofs() -> tuple[ProofMethod, ...]:
    """The registered proof methods, in registration order."""
    require(_PROVIDER)
    return tuple(_PROOFS.values())


def proof_names() -> tuple[str, ...]:
    """Names of the registered proof methods."""
    require(_PROVIDER)
    return tuple(_PROOFS)


def get_proof(name: str) -> ProofMethod:
    """The proof method called ``name`` (``ModelError`` naming the choices otherwise)."""
    require(_PROVIDER)
    try:
        return _PROOFS[name]
    except (KeyError, TypeError):
        raise ModelError(f"method: unknown proof {name!r}; choose one of "
                         f"{', '.join(proof_names())}") from None


def all_names() -> tuple[str, ...]:
    """Criteria, then proofs: every method ``certify`` takes besides ``"best"``."""
    return names() + proof_names()


class CriterionNames(Sequence[str]):
    """A live, read-only view of the registered names (``METHODS``): ``in``, iteration,
    indexing and comparison with tuples see criteria registered after import."""

    def __init__(self, with_best: bool = False, best_first: bool = False,
                 with_proofs: bool = False) -> None:
        self._with_best = with_best
        self._best_first = best_first
        self._with_proofs = with_proofs

    def _names(self) -> tuple[str, ...]:
        base = all_names() if self._with_proofs else names()
        if not self._with_best:
            return base
        return (BEST, *base) if self._best_first else (*base, BEST)

    def __getitem__(self, i: Any) -> Any:
        return self._names()[i]

    def __len__(self) -> int:
        return len(self._names())

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __contains__(self, value: object) -> bool:
        return value in self._names()

    def __eq__(self, other: object) -> bool:
        if isinstance(other, CriterionNames):
            return self._names() == other._names()
        if isinstance(other, (tuple, list)):
            return self._names() == tuple(other)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self._names())

    def __add__(self, other: Any) -> tuple[str, ...]:
        return self._names() + tuple(other)

    def __radd__(self, other: Any) -> tuple[str, ...]:
        return tuple(other) + self._names()

    def __repr__(self) -> str:
        return repr(self._names())


def criterion_interval(criterion: Criterion, a: Any, da: Any, b: Any, db: Any, g: Any, dg: Any,
                       gd: Any, dgd: Any, dl: Any = 0.0, ddl: Any = 0.0) -> Interval:
    """``criterion.interval`` on the figures made safe by
    :func:`~asymdesign.criteria.rounding.proved_figures` (negative or NaN errors and norms are no
    bounds), with ``alpha`` reduced by a gyroscopic part ``delta = dl +- ddl``
    (:func:`~asymdesign.criteria.rounding.gyroscopic_alpha`; unchanged when both are 0). Every
    path calls the criteria through this. Under ``np.errstate(all="ignore")``."""
    a, da, b, db, g, dg, gd, dgd = proved_figures(a, da, b, db, g, dg, gd, dgd)
    if not (isinstance(dl, float) and isinstance(ddl, float) and dl == 0.0 and ddl == 0.0):
        if isinstance(dl, float):
            dl, ddl = np.float64(dl), np.float64(ddl)
        # a NaN or negative delta is no bound
        ddl = where((ddl >= 0.0) & (dl >= 0.0), ddl, np.float64(np.inf))
        a, da = gyroscopic_alpha(a, da, b, db, g, dg, gd, dgd, where(dl >= 0.0, dl, 0.0), ddl)
    return criterion.interval(a, da, b, db, g, dg, gd, dgd)


def gyroscopic_admissible_scale(alpha: Any, beta: Any, gamma: Any, gamma_d: Any, delta: Any,
                                ratio: Any) -> Any:
    """The scale ``t*`` of the circulatory part up to which a criterion holds for a gyroscopic
    system (nominal figures, like ``1/ratio`` without one).

    Scaling ``N`` by ``t`` scales ``gamma``, ``gamma_d`` and ``r = min(gamma/beta, gamma_d)``
    by ``t``; a criterion ``q / sqrt(alpha - delta r) < 1`` (``q`` its own bound, ``q^2 =
    ratio^2 (alpha - delta r)``) then holds iff ``q^2 t^2 + delta r t - alpha < 0``, i.e.
    ``t < t* = 2 alpha / (delta r + sqrt(delta^2 r^2 + 4 alpha q^2))``. ``nan`` where the
    criterion already fails at ``t = 1`` with ``alpha - delta r <= 0`` (no ``q`` to scale).
    Arrays or scalars, under ``np.errstate(all="ignore")``."""
    r = np.minimum(np.where(beta > 0.0, gamma / beta, np.inf), gamma_d)
    r = np.where(np.isfinite(r), r, np.nan)
    alpha_g = alpha - delta * r
    q2 = np.where((alpha_g > 0.0) & np.isfinite(ratio), ratio * ratio * alpha_g, np.nan)
    dr = delta * r
    t = 2.0 * alpha / (dr + np.sqrt(dr * dr + 4.0 * alpha * q2))
    return np.where(q2 == 0.0, np.inf, t)


def decide(alpha: Any, err_alpha: Any, ratio: Any, lo: Any, hi: Any, margin: Any,
           rtol: float) -> dict[str, np.ndarray]:
    """The verdict rule shared by every criterion and every path (arrays).

    ``applicable`` where ``alpha > 0``; there ``band = max(rtol, hi/ratio - 1, 1 - lo/ratio)``
    (``rtol`` when ``ratio = 0``, ``inf`` when ``hi`` is infinite), ``certified`` iff
    ``hi (1 + rtol + RATIO_ROUNDING) < 1``, ``inconclusive`` iff neither certified nor
    ``lo (1 - rtol) > 1``. Not applicable: ratio ``inf``, margin ``-inf``, inconclusive when
    ``alpha`` is zero within its error, admissible scale 0. Call under
    ``np.errstate(all="ignore")``.
    """
    inf = np.float64(np.inf)
    applicable = alpha > 0.0
    finite_hi = hi < inf  # hi >= 0 (False for NaN)
    band = where((ratio > 0) & finite_hi,
                    fmax(fmax(rtol, hi / ratio - 1.0), 1.0 - lo / ratio),
                    where(finite_hi, rtol, inf))
    certified = hi * (1.0 + rtol + RATIO_ROUNDING) < 1.0
    refuted = lo * (1.0 - rtol) > 1.0
    return {
        "ratio": where(applicable, ratio, inf),
        "margin": where(applicable, margin, -inf),
        "certified": applicable & certified,
        "applicable": applicable,
        "inconclusive": where(applicable, ~certified & ~refuted, alpha + err_alpha > 0.0),
        "refuted": applicable & refuted,
        "admissible_scale": where(applicable, where(ratio == 0.0, inf, 1.0 / ratio), 0.0),
        "tolerance": where(applicable, band, rtol),
    }
