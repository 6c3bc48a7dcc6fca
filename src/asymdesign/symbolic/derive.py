"""Closed-form criteria in the parameters (docs/theory.md, "Closed forms").

``n = 2``: ``alpha``, ``beta`` are the smaller roots of the quadratics ``det(K - lambda M) = 0``,
``gamma = |k_a| / sqrt(det M)`` and ``gamma_d = |k_a| / sqrt(det Kd)`` with
``k_a = (Kp[0,1] - Kp[1,0]) / 2``.

``n = 3``: ``gamma^2 = w^T M w / det M`` and ``gamma_d^2 = w^T Kd w / det Kd`` with ``w`` the axial
vector of ``Ka`` (``Ka v = w x v``), from ``A^T [w]_x A = det(A) [A^{-1} w]_x``. ``alpha`` is a
cubic root, so the condition is used in its eigenvalue-free form.

Eigenvalue-free conditions (both ``n``), each a set of Sylvester leading minors ``> 0``:

* damping-weighted: ``gamma_d^2 < alpha``  <=>  ``det(Kd) Ks - (w^T Kd w) M > 0``
  (``w^T Kd w`` read as ``k_a^2`` for ``n = 2``);
* Theorem 1: ``gamma^2 / beta^2 < alpha``  <=>  ``beta^2 det(M) Ks - (w^T M w) M > 0``.

Together with the validity conditions (leading minors of ``M`` and ``Kd`` positive) these are
rational inequalities in the parameters for polynomial parametrizations: the admissible set is
solved exactly (``asymdesign.symbolic.sets``).

Gyroscopic damping ``Kd = D + G`` (docs/theory.md, "Gyroscopic systems" and "Closed forms"):
``beta``, ``gamma_d``, ``det Kd`` and ``w^T Kd w`` are those of the symmetric part ``D``, and
``delta = ||L^{-1} G L^{-T}||_2`` has the closed form ``delta^2 = v^T M v / det M`` with ``v``
the axial vector of ``G`` (``delta = |g| / sqrt(det M)`` for ``n = 2``, ``G = g J``), from the
same identity. The criteria become

* damping-weighted: ``gamma_d (gamma_d + delta) < alpha``  <=>
  ``lambda_min(S, M) > sqrt(P)`` with ``S = det(D) Ks - (w^T D w) M``,
  ``P = det(D) (w^T D w) (v^T M v) / det M``;
* Theorem 1: ``beta > gamma (delta + sqrt(delta^2 + 4 alpha)) / (2 alpha)``  <=>
  ``lambda_min(S, M) > sqrt(P)`` with ``S = beta^2 det(M) Ks - (w^T M w) M``,
  ``P = beta^2 (v^T M v) (w^T M w)``.

For ``n = 2``, ``lambda_min(S, M) > sqrt(P)`` is, with ``b = S00 M11 + S11 M00 - 2 S01 M01`` (so
that ``det(S - t M) = det(M) t^2 - b t + det S``), the four polynomial conditions ``b > 0``,
``b^2 - 4 det(M)^2 P > 0``, ``det(M) P + det S > 0`` and ``(det(M) P + det S)^2 - b^2 P > 0``
(``sqrt(P)`` lies below both roots of ``det(S - t M)``: below their mean, where the quadratic is
positive). For ``n = 3`` the Sylvester minors of ``S - sqrt(P) M`` are used (non-polynomial: the
admissible set is then found on a grid).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from ..batch import certify_batch
from ..criteria import check_method, get
from ..display import render
from .parametric import ParametricSystem, exact_number, matrix_function
from .region import ExactRegion, exact_region
from .sets import NonPolynomialError, ParameterSet, solve_inequalities

__all__ = ["Derivation", "derive", "leading_minors"]

_LAM = sp.Symbol("lambda")
_ZERO = sp.Integer(0)


def leading_minors(A: sp.MatrixBase) -> list[sp.Expr]:
    """Sylvester's leading principal minors ``det(A[:k, :k])``, ``k = 1..n``, factored."""
    return [sp.factor(sp.expand(A[:k, :k].det(method="berkowitz"))) for k in range(1, A.rows + 1)]


def _pencil_min_root(K: sp.MatrixBase, M: sp.MatrixBase) -> sp.Expr | None:
    """Smallest root of ``det(K - lambda M) = 0``: closed form (n = 2), CRootOf (constant n = 3)."""
    if K.rows == 2:
        detM = sp.factor(M.det())
        B = sp.expand(K[0, 0] * M[1, 1] + K[1, 1] * M[0, 0] - 2 * K[0, 1] * M[0, 1])
        disc = sp.factor(sp.expand(B**2 - 4 * detM * K.det()))
        return (B - sp.sqrt(disc)) / (2 * detM)
    if K.rows == 3 and not (K.free_symbols | M.free_symbols):
        poly = sp.Poly(sp.expand((K - _LAM * M).det()), _LAM)
        return sp.CRootOf(poly, 0)
    return None


def _skew_weights(Ka: sp.MatrixBase, X: sp.MatrixBase) -> sp.Expr:
    """``w^T X w`` for the axial vector ``w`` of a 3x3 skew ``Ka`` (``k_a^2`` for n = 2)."""
    if Ka.rows == 2:
        return sp.expand(Ka[0, 1] ** 2)
    w = sp.Matrix([Ka[2, 1], Ka[0, 2], Ka[1, 0]])
    return sp.expand((w.T * X * w)[0, 0])


def _validity(psys: ParametricSystem) -> list[sp.Expr]:
    out = []
    for mat in (psys.M, psys.D):
        out += [m for m in leading_minors(mat) if not (m.is_number and m > 0)]
    return out


@dataclass(frozen=True)
class ClosedFormFigures:
    """What a criterion's ``closed_form`` receives (:class:`asymdesign.criteria.Criterion`):
    SymPy matrices ``Ks``, ``M``, ``Kd`` (the symmetric damping ``D``), ``det(M)``, ``det(D)``,
    the skew weights ``w^T M w`` and ``w^T D w`` (``w`` the axial vector of ``Ka``), ``beta``
    (``None`` without a closed form) and, for a gyroscopic damping, ``gMg = v^T M v`` (``v`` the
    axial vector of ``G``, ``g^2`` for ``n = 2``: ``delta^2 = gMg / det M``)."""

    Ks: sp.MatrixBase
    M: sp.MatrixBase
    Kd: sp.MatrixBase
    detM: sp.Expr
    detKd: sp.Expr
    wMw: sp.Expr
    wDw: sp.Expr
    beta: sp.Expr | None
    gMg: sp.Expr = _ZERO

    @property
    def gyroscopic(self) -> bool:
        """True when the damping has a gyroscopic part (``gMg`` not identically 0)."""
        return not (self.gMg.is_number and self.gMg == 0)

    def exceeds(self, S: sp.MatrixBase, P: sp.Expr) -> list[sp.Expr]:
        """Conditions ``c > 0`` equivalent to ``lambda_min(S, M) > sqrt(P)`` (``P >= 0``).

        ``n = 2``: four polynomial conditions (module docstring); ``n = 3``: the Sylvester minors
        of ``S - sqrt(P) M``; ``P = 0``: those of ``S``."""
        P = sp.factor(P)
        if P.is_number and P == 0:
            return leading_minors(S)
        M = self.M
        if S.rows != 2:
            return leading_minors(S - sp.sqrt(P) * M)
        b = sp.expand(S[0, 0] * M[1, 1] + S[1, 1] * M[0, 0] - 2 * S[0, 1] * M[0, 1])
        q0 = sp.expand(self.detM * P + S.det(method="berkowitz"))
        return [sp.factor(sp.together(c)) for c in
                (b, b**2 - 4 * self.detM**2 * P, q0, q0**2 - b**2 * P)]


@dataclass(frozen=True)
class Derivation:
    """Closed-form criterion of a parametric system, with its admissible and exact sets.

    Attributes
    ----------
    system : ParametricSystem
    method : str
    alpha, beta : sympy.Expr or None
        Closed forms (``n = 2``), algebraic numbers (constant ``n = 3`` pencils), else None.
    gamma, gamma_d : sympy.Expr or None
        Closed forms (``n <= 3``); ``beta`` and ``gamma_d`` are those of the symmetric damping
        ``D`` when ``Kd`` has a gyroscopic part.
    alpha_polynomial : sympy.Expr
        ``det(Ks - lambda M)``: ``alpha`` is its smallest root.
    conditions : tuple of sympy.Expr
        The criterion holds iff every expression is ``> 0`` (Sylvester minors, eigenvalue-free).
    validity : tuple of sympy.Expr
        Leading minors of ``M`` and ``Kd`` that are not constant-positive (the model is valid
        where they are ``> 0``).
    notes : tuple of str
        What is (and is not) available in closed form.
    parameter : sympy.Symbol or None
        The parameter of ``admissible`` / ``exact``.
    admissible : ParameterSet or None
        Where the criterion (and validity) holds.
    exact : ExactRegion or None
        Liénard–Chipart conditions (of the full ``Kd``) and, for one parameter, the exactly
        stable set.
    delta : sympy.Expr or None
        Closed form of the mass-whitened norm of the gyroscopic part ``G`` of ``Kd``
        (``n <= 3``; ``None`` without one).
    """

    system: ParametricSystem
    method: str
    alpha: sp.Expr | None
    beta: sp.Expr | None
    gamma: sp.Expr | None
    gamma_d: sp.Expr | None
    alpha_polynomial: sp.Expr
    conditions: tuple[sp.Expr, ...]
    validity: tuple[sp.Expr, ...]
    notes: tuple[str, ...]
    parameter: sp.Symbol | None = None
    admissible: ParameterSet | None = None
    exact: ExactRegion | None = None
    fixed: Mapping[str, Any] = field(default_factory=dict)
    delta: sp.Expr | None = None

    # ----------------------------------------------------------- comparisons
    @property
    def measure_ratio(self) -> float | None:
        """Length of the admissible set over the length of the exactly stable set."""
        if self.admissible is None or self.exact is None or self.exact.set is None:
            return None
        m_exact = self.exact.set.measure()
        if not np.isfinite(m_exact) or m_exact == 0:
            return None
        return self.admissible.measure() / m_exact

    def boundary(self) -> list[sp.Eq]:
        """The criterion boundary as implicit equations ``f_i(params) = 0`` (any number of
        parameters, e.g. a curve in the plane of two parameters)."""
        return [sp.Eq(sp.numer(sp.together(c)), 0) for c in self.conditions]

    def lambdify(self) -> Callable[..., dict[str, np.ndarray]]:
        """Vectorized NumPy evaluation of the criterion over parameter arrays.

        Returns a function of the parameters (in ``system.params`` order, broadcastable arrays)
        giving ``alpha, beta, gamma, gamma_d, delta, ratio, certified``, computed by
        :func:`asymdesign.certify_batch`: ``certified`` is the error-controlled verdict of the
        batched certificate (identical to :func:`asymdesign.certify` away from the rounding
        band). A gyroscopic system is certified point by point with
        :func:`asymdesign.certify`.
        """
        return _criterion_function(self.system, self.method, self.fixed)

    def to_dict(self) -> dict[str, Any]:
        def s(e):
            return None if e is None else str(e)

        return {
            "method": self.method,
            "n": self.system.n,
            "parameters": [p.name for p in self.system.params],
            "alpha": s(self.alpha),
            "beta": s(self.beta),
            "gamma": s(self.gamma),
            "gamma_d": s(self.gamma_d),
            "delta": s(self.delta),
            "alpha_polynomial": str(self.alpha_polynomial),
            "conditions": [f"{c} > 0" for c in self.conditions],
            "validity": [f"{c} > 0" for c in self.validity],
            "notes": list(self.notes),
            "parameter": s(self.parameter),
            "fixed": {str(k): str(v) for k, v in self.fixed.items()},
            "admissible": None if self.admissible is None else self.admissible.to_dict(),
            "exact": None if self.exact is None else self.exact.to_dict(),
            "measure_ratio": self.measure_ratio,
        }

    def to_latex(self) -> str:
        """A standalone LaTeX fragment (needs ``amsmath``): matrices, figures, condition, sets."""
        return render("derivation_latex", self)

    def _repr_latex_(self) -> str:
        return render("derivation_latex_inline", self)


def derive(psys: ParametricSystem, method: str = "damping_weighted", *,
           parameter: Any = None, domain: Sequence[Any] | sp.Interval | None = None,
           fixed: Mapping[Any, Any] | None = None, exact: bool = True) -> Derivation:
    """Closed forms, eigenvalue-free conditions, admissible set and exact region.

    Parameters
    ----------
    psys : ParametricSystem
    method : {"damping_weighted", "shapiro"}
    parameter : Symbol or str, optional
        Parameter of the admissible / exact sets (others go in ``fixed``); default: the only one.
    domain : (lo, hi) or sympy.Interval, optional
        Parameter range (closed interval; ``None`` means the real line).
    fixed : mapping, optional
        Exact values substituted for the other parameters before solving.
    exact : bool
        Also compute the exact (Liénard–Chipart) region.

    Returns
    -------
    Derivation
        For ``n > 3`` no closed form exists (extreme eigenvalues of ``n x n`` pencils); the
        derivation then says so in ``notes`` and carries no conditions.
    """
    check_method(method, allow_best=False)
    fixed = dict(fixed or {})
    n = psys.n
    Ks, Ka, M, Kd = psys.Ks, psys.Ka, psys.M, psys.D  # Kd: the symmetric damping D
    alpha_poly = sp.factor(sp.expand((Ks - _LAM * M).det(method="berkowitz")))
    notes: list[str] = []
    if n > 3:
        notes.append(f"n = {n}: alpha, beta, gamma are extreme eigenvalues of {n}x{n} pencils "
                     "with no closed form; use asymdesign.certify numerically")
        return Derivation(psys, method, None, None, None, None, alpha_poly, (), (), tuple(notes))
    criterion = get(method)
    if criterion.closed_form is None:
        raise ValueError(f"criterion {method!r} has no closed form for derivations")
    if psys.gyroscopic and not criterion.closed_form_gyroscopic:
        raise ValueError(f"criterion {method!r} has no closed form for a gyroscopic damping "
                         "(Kd with a skew part G); it would ignore G. Use "
                         "method='damping_weighted' or 'shapiro', or asymdesign.certify "
                         "numerically")
    alpha = _pencil_min_root(Ks, M)
    beta = _pencil_min_root(Kd, M)
    if n == 1:
        alpha, beta = sp.factor(Ks[0, 0] / M[0, 0]), sp.factor(Kd[0, 0] / M[0, 0])
    if n == 1:
        wMw = wDw = gMg = sp.Integer(0)
    else:
        wMw, wDw = _skew_weights(Ka, M), _skew_weights(Ka, Kd)
        gMg = _skew_weights(psys.G, M) if psys.gyroscopic else sp.Integer(0)
    detM, detKd = sp.factor(M.det()), sp.factor(Kd.det())
    gamma = sp.sqrt(sp.factor(wMw / detM))
    gamma_d = sp.sqrt(sp.factor(wDw / detKd))
    delta = sp.sqrt(sp.factor(gMg / detM)) if psys.gyroscopic else None
    if n == 3 and alpha is None:
        notes.append("alpha is the smallest root of the cubic det(Ks - lambda M) = 0; the "
                     "condition is used in its eigenvalue-free (Sylvester) form")
    figures = ClosedFormFigures(Ks, M, Kd, detM, detKd, wMw, wDw, beta, gMg)
    form, note = criterion.closed_form(figures)
    notes.append(note)
    if form is None:
        conds = []
    elif isinstance(form, sp.MatrixBase):
        conds = leading_minors(form)
    else:
        conds = [sp.factor(c) for c in form]
    if n == 3 and alpha is not None:
        notes.append("M, Ks constant: alpha is an algebraic number (CRootOf)")
    if psys.gyroscopic and n == 3 and any(not a.exp.is_integer for c in conds
                                          for a in c.atoms(sp.Pow) if a.free_symbols):
        notes.append("n = 3 gyroscopic: the conditions hold square roots (not polynomial); the "
                     "admissible set is found on a grid")
    conds = [c for c in conds if not (c.is_number and c > 0)]
    validity = _validity(psys)
    deriv = Derivation(psys, method, alpha, beta, gamma, gamma_d, alpha_poly, tuple(conds),
                       tuple(validity), tuple(notes), fixed={str(k): v for k, v in fixed.items()},
                       delta=delta)
    if form is None:
        return deriv
    return _with_sets(deriv, parameter, domain, fixed, exact)


def _interval(domain: Sequence[Any] | sp.Interval | None) -> sp.Interval | None:
    if domain is None or isinstance(domain, sp.Interval):
        return domain
    lo, hi = domain
    conv = [exact_number(v) for v in (lo, hi)]
    if not bool(conv[0] < conv[1]):
        raise ValueError(f"empty parameter domain [{lo}, {hi}]")
    return sp.Interval(*conv)


def _with_sets(deriv: Derivation, parameter: Any, domain: Any, fixed: Mapping[Any, Any],
               exact: bool) -> Derivation:
    psys = deriv.system
    sub = psys.subs(fixed) if fixed else psys
    if parameter is None and len(sub.params) != 1:
        return deriv  # several free parameters: conditions and boundary() only
    param = sub.symbol(parameter) if parameter is not None else sub.params[0]
    others = [p.name for p in sub.params if p != param]
    if others:
        raise ValueError(f"fix the other parameter(s) {', '.join(others)} to solve for {param}")
    mapping = {psys.symbol(k): exact_number(v) for k, v in fixed.items()}
    conds = [sp.factor(c.subs(mapping)) for c in (*deriv.conditions, *deriv.validity)]
    dom = _interval(domain)
    try:
        admissible = solve_inequalities(conds, param, dom)
    except NonPolynomialError as exc:
        note = f"admissible set not computed: {exc}"
        return dataclasses.replace(deriv, parameter=param, notes=(*deriv.notes, note))
    region = exact_region(psys, param.name, domain=dom, fixed=fixed) if exact else None
    if region is not None and deriv.validity:
        valid = [sp.factor(c.subs(mapping)) for c in deriv.validity]
        both = solve_inequalities([*region.conditions, *valid], param, dom)
        region = ExactRegion(region.charpoly, region.coefficients, region.conditions, both)
    return dataclasses.replace(deriv, parameter=param, admissible=admissible, exact=region)


# ----------------------------------------------------------------------- vectorized criterion
def _criterion_function(psys: ParametricSystem, method: str,
                        fixed: Mapping[str, Any]) -> Callable[..., dict[str, np.ndarray]]:
    """The criterion over parameter arrays by :func:`asymdesign.batch.certify_batch` (the
    error-controlled batched certificate: equilibration, proved conditioning, the inconclusive
    band); points whose matrices are invalid get NaN figures and ``certified = False``."""
    params = psys.params
    Mf, Kdf, Kpf = (matrix_function(m, params) for m in (psys.M, psys.Kd, psys.Kp))

    def evaluate(*args: Any) -> dict[str, np.ndarray]:
        if len(args) != len(params):
            raise TypeError(f"expected {len(params)} parameter array(s), got {len(args)}")
        M, Kd, Kp = (np.asarray(X, dtype=np.float64) for X in (Mf(*args), Kdf(*args), Kpf(*args)))
        shape = np.broadcast_shapes(M.shape[:-2], Kd.shape[:-2], Kp.shape[:-2])
        n = M.shape[-1]
        stacks = [np.broadcast_to(X, (*shape, n, n)).reshape(-1, n, n) for X in (M, Kd, Kp)]
        if psys.gyroscopic:  # the batch takes symmetric Kd only: the per-system certificate
            return _pointwise(stacks, method, shape)
        res = certify_batch(*stacks, method, invalid="mark")
        out = {key: getattr(res, key).reshape(shape)
               for key in ("alpha", "beta", "gamma", "gamma_d")}
        out["delta"] = np.where(res.valid, 0.0, np.nan).reshape(shape)
        ratio = np.where(res.valid, res.ratio[method], np.inf)
        out["ratio"] = ratio.reshape(shape)
        out["certified"] = res.certified[method].reshape(shape)
        return out

    return evaluate


def _pointwise(stacks: list[np.ndarray], method: str, shape: tuple[int, ...]
               ) -> dict[str, np.ndarray]:
    """:func:`asymdesign.certify` at every point of the stacks (gyroscopic damping); invalid
    points (a ``ModelError`` of :class:`~asymdesign.system.System`) get NaN figures, ratio
    ``inf`` and ``certified = False``."""
    from ..criteria import certify
    from ..errors import ModelError
    from ..system import System

    keys = ("alpha", "beta", "gamma", "gamma_d", "delta")
    N = stacks[0].shape[0]
    out = {k: np.full(N, np.nan) for k in keys}
    out["ratio"] = np.full(N, np.inf)
    out["certified"] = np.zeros(N, dtype=bool)
    for i in range(N):
        try:
            c = certify(System(*(X[i] for X in stacks)), method)
        except ModelError:
            continue
        for k in keys:
            out[k][i] = getattr(c, k)
        out["ratio"][i] = c.ratio
        out["certified"][i] = c.certified
    return {k: v.reshape(shape) for k, v in out.items()}
