"""Rotordynamic analyses of a :class:`RotorModel` (docs/theory.md, "Rotors").

* :func:`modal`: eigenvalues at one speed, with per mode the damped and undamped natural
  frequencies, the damping ratio, the logarithmic decrement ``-2 pi Re(lambda) / |Im(lambda)|``
  and the whirl (forward / backward / mixed) from the eigenvector's orbits.
* :func:`threshold_speed`: the smallest speed of a range at which the spectral abscissa crosses
  zero (grid scan, then Brent's method), bracketed to a relative tolerance.
* :func:`cross_coupling_threshold`: API 684 Level I style: the cross-coupled stiffness ``Q0`` at
  a station (``K + q N_s``) that brings the spectral abscissa to zero at a speed, bracketed to a
  relative tolerance, with ``[0, q]`` proved stable by Lyapunov certificates over pieces
  (:func:`asymdesign.proofs.certify_interval`).
* :func:`stability_map`: the log decrements of the lowest modes over a speed range.

Every stability statement uses the exact reference :func:`asymdesign.exact.eigenvalues` (QZ on
the first-order pencil); only :func:`cross_coupling_threshold`'s ``proved`` range is a proof.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as la

from ..errors import ModelError
from ..exact import eigenvalues
from ..scan import brent_refine, scan_limit
from ..spectrum import first_order_pencil
from ..system import System
from .model import RotorModel, check_speed

__all__ = ["DEFAULT_RTOL", "OVERDAMPED", "CrossCouplingFamily", "CrossCouplingThreshold",
           "ModalResult", "Mode", "StabilityMap", "ThresholdSpeed", "cross_coupling_threshold",
           "log_decrement", "modal", "q_family", "stability_map", "threshold_speed"]

#: Relative width of the brackets of :func:`threshold_speed` and :func:`cross_coupling_threshold`.
DEFAULT_RTOL = 1e-6
#: Modes with a damping ratio at or above this are overdamped motions (stiff dofs on strongly
#: damped bearings: ``|Re lambda| >> Im lambda``), left out of :meth:`ModalResult.oscillating`,
#: the stability map and the first forward mode.
OVERDAMPED = 0.7
#: Orbits smaller than this fraction of the largest one do not vote on the whirl of a mode.
_WHIRL_FLOOR = 1e-3
#: The doubling search for ``q_max`` starts at this fraction of the node's direct stiffness.
_Q_START = 1e-8
#: ``|kappa|`` below this counts as a straight-line orbit (no whirl direction at that node).
_KAPPA_FLAT = 1e-6


def log_decrement(lam: Any) -> np.ndarray:
    """``-2 pi Re(lambda) / |Im(lambda)|`` (``+inf`` for a real, decaying eigenvalue; ``-inf``
    for a real, growing one; ``nan`` at 0): the logarithm of the ratio of two successive peaks
    of a mode's free vibration. Equal to ROSS's ``2 pi zeta / sqrt(1 - zeta^2)`` with
    ``zeta = -Re(lambda) / |lambda|``."""
    lam = np.asarray(lam, dtype=complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        return -2.0 * np.pi * lam.real / np.abs(lam.imag)


@dataclass(frozen=True)
class Mode:
    """One mode (an eigenvalue with ``Im(lambda) > 0``; its conjugate is implied).

    Attributes
    ----------
    index : int
        Position in :attr:`ModalResult.modes` (increasing damped frequency).
    eigenvalue : complex
        1/s.
    damped_frequency : float
        ``Im(lambda)``, rad/s (ROSS's ``wd``).
    natural_frequency : float
        ``|lambda|``, rad/s (ROSS's ``wn``).
    damping_ratio : float
        ``-Re(lambda) / |lambda|``.
    log_dec : float
        :func:`log_decrement`.
    whirl : str
        ``"forward"`` (orbits run from ``x`` toward ``y``, with the spin), ``"backward"``,
        ``"mixed"``, or ``""`` (not computed, or no node has both ``x`` and ``y`` dofs).
    forward_fraction : float
        ``sum |v_x + i v_y|^2 / sum (|v_x + i v_y|^2 + |v_x - i v_y|^2)`` over the nodes: 1
        for a pure forward whirl, 0 for a pure backward one (``nan`` when not computed).
    """

    index: int
    eigenvalue: complex
    damped_frequency: float
    natural_frequency: float
    damping_ratio: float
    log_dec: float
    whirl: str = ""
    forward_fraction: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        return {"index": self.index, "real": self.eigenvalue.real, "imag": self.eigenvalue.imag,
                "damped_frequency": self.damped_frequency,
                "natural_frequency": self.natural_frequency,
                "damping_ratio": self.damping_ratio, "log_dec": self.log_dec,
                "whirl": self.whirl, "forward_fraction": self.forward_fraction}


@dataclass(frozen=True)
class ModalResult:
    """The modes of a rotor at one speed (:func:`modal`).

    Attributes
    ----------
    speed : float
        rad/s.
    eigenvalues : ndarray of complex
        All ``2n`` eigenvalues (decreasing real part), 1/s.
    modes : tuple of Mode
        The eigenvalues with ``Im > 0``, by increasing damped frequency.
    abscissa : float
        The spectral abscissa (``< 0``: asymptotically stable).
    n_real : int
        Real eigenvalues (overdamped motions, not listed as modes).
    """

    speed: float
    eigenvalues: np.ndarray = field(repr=False, compare=False)
    modes: tuple[Mode, ...] = field(repr=False)
    abscissa: float
    n_real: int

    @property
    def stable(self) -> bool:
        return self.abscissa < 0.0

    @property
    def log_dec(self) -> np.ndarray:
        """The modes' log decrements."""
        return np.array([m.log_dec for m in self.modes])

    @property
    def damped_frequencies(self) -> np.ndarray:
        return np.array([m.damped_frequency for m in self.modes])

    def oscillating(self, max_damping_ratio: float = OVERDAMPED) -> tuple[Mode, ...]:
        """The modes with a damping ratio below ``max_damping_ratio`` (:data:`OVERDAMPED`)."""
        return tuple(m for m in self.modes if m.damping_ratio < max_damping_ratio)

    def first(self, whirl: str = "forward") -> Mode | None:
        """The lowest oscillating mode (:meth:`oscillating`) of that whirl (``None`` when there
        is none)."""
        return next((m for m in self.oscillating() if m.whirl == whirl), None)

    def to_dict(self) -> dict[str, Any]:
        return {"speed": self.speed, "abscissa": self.abscissa, "stable": self.stable,
                "n_real": self.n_real, "modes": [m.to_dict() for m in self.modes]}


def _whirls(system: System, lam: np.ndarray, pairs: Sequence[tuple[int, int]],
            slopes: Sequence[tuple[int, int]] = ()) -> list[tuple[str, float]]:
    """Whirl direction and forward fraction of each eigenvalue of ``lam`` (``Im > 0``), from the
    right eigenvectors of the first-order pencil (matched to ``lam`` by the nearest eigenvalue).

    At a node, ``v_x``, ``v_y`` of a mode ``e^{lambda t} v`` trace an ellipse; ``|v_x + i v_y|``
    and ``|v_x - i v_y|`` are the radii of its forward (``x`` toward ``y``) and backward
    circular components, and the node whirls forward iff ``Im(conj(v_x) v_y) < 0`` (ROSS's
    ``kappa > 0``). The mode is forward (backward) when every node whose orbit is at least
    ``1e-3`` of the largest one whirls forward (backward), mixed otherwise. A mode without
    displacement (a pure tilt of a rigid rotor) is judged by the slopes ``(v_beta, -v_alpha)``
    (``slopes``: pairs ``(beta, alpha)``).
    """
    if not (pairs or slopes) or lam.size == 0:
        return [("", math.nan)] * lam.size
    A, B = first_order_pencil(system)
    w, V = la.eig(A, B)
    finite = np.isfinite(w)
    out = []
    for z in lam:
        dist = np.where(finite, np.abs(w - z), np.inf)
        v = V[: system.n, int(np.argmin(dist))]
        norm2 = float(np.vdot(v, v).real)
        label, frac = _orbit_vote(v, pairs, 1.0)
        if slopes and (not label or _translation(v, pairs) <= 1e-12 * norm2):
            label, frac = _orbit_vote(v, slopes, -1.0)
        out.append((label, frac))
    return out


def _translation(v: np.ndarray, pairs: Sequence[tuple[int, int]]) -> float:
    if not pairs:
        return 0.0
    idx = np.array(pairs).ravel()
    return float(np.sum(np.abs(v[idx]) ** 2))


def _orbit_vote(v: np.ndarray, pairs: Sequence[tuple[int, int]], sign: float
                ) -> tuple[str, float]:
    """``(label, forward fraction)`` of the orbits ``(v_i, sign v_j)`` of ``pairs``."""
    if not pairs:
        return "", math.nan
    vx = v[np.array([p[0] for p in pairs])]
    vy = sign * v[np.array([p[1] for p in pairs])]
    fwd = np.abs(vx + 1j * vy) ** 2
    bwd = np.abs(vx - 1j * vy) ** 2
    size = fwd + bwd
    total = float(size.sum())
    if not total > 0:
        return "", math.nan
    big = size >= _WHIRL_FLOOR * size.max()
    kappa = ((fwd - bwd) / np.where(size > 0, size, 1.0))[big]  # in [-1, 1]
    if np.all(kappa > _KAPPA_FLAT):
        label = "forward"
    elif np.all(kappa < -_KAPPA_FLAT):
        label = "backward"
    else:
        label = "mixed"
    return label, float(fwd.sum()) / total


def modal(model: RotorModel, speed: float, *, whirl: bool = True, q: float = 0.0,
          node: int | None = None) -> ModalResult:
    """The modes of ``model`` at ``speed`` (rad/s), optionally with a cross-coupled stiffness
    ``q`` at ``node`` (:meth:`RotorModel.system`).

    Parameters
    ----------
    model : RotorModel
    speed : float
        rad/s, ``>= 0``.
    whirl : bool
        Also classify each mode's whirl (one more generalized eigendecomposition, with
        eigenvectors).
    q, node : float, int, optional

    Raises
    ------
    ModelError
        Negative speed, unknown node, a matrix the library refuses.
    """
    w = check_speed(speed)
    system = model.system(w, q=q, node=node)
    lam = eigenvalues(system)
    cplx = lam[lam.imag > 0]
    cplx = cplx[np.argsort(cplx.imag, kind="stable")]
    labels = (_whirls(system, cplx, model.whirl_pairs(), model.whirl_pairs("slope")) if whirl
              else [("", math.nan)] * cplx.size)
    ld = log_decrement(cplx)
    modes = tuple(Mode(k, complex(z), float(z.imag), float(abs(z)), float(-z.real / abs(z)),
                       float(ld[k]), labels[k][0], labels[k][1]) for k, z in enumerate(cplx))
    return ModalResult(w, lam, modes, float(np.max(lam.real)), int(np.sum(lam.imag == 0)))


# ---------------------------------------------------------------------------------------------
# first crossing of the spectral abscissa, bracketed to a relative tolerance
# ---------------------------------------------------------------------------------------------
def _crossing(abscissa: Callable[[float], float], grid: np.ndarray, rtol: float
              ) -> tuple[float, float, tuple[float, float]] | None:
    """``(good, bad, grid_bracket)``: the first grid bracket where ``abscissa`` turns ``>= 0``
    from below, shrunk by Brent's method until ``bad - good <= rtol * good`` (``good``
    evaluated stable, ``bad`` evaluated not stable); ``None`` when every grid point is stable.
    The start ``grid[0]`` must be stable (checked by the callers)."""
    values: dict[float, float] = {}

    def value(t: float) -> float:  # <= 0 passes for Brent: an abscissa of exactly 0 fails
        if t not in values:
            a = abscissa(t)
            values[t] = a if a != 0.0 else math.ulp(0.0)
        return values[t]

    step = float(grid[1] - grid[0])
    lim = scan_limit(lambda t: "" if value(t) < 0.0 else "not stable", grid,
                     xtol=0.25 * rtol * max(float(grid[1]), step), refine="brent", value=value,
                     test_start=False, explain=False)
    if lim.reached_hi:
        return None
    good, bad = lim.bracket
    grid_bracket = lim.grid_bracket
    for _ in range(60):
        if good > 0 and bad - good <= rtol * good:
            break
        new = brent_refine(value, good, bad, 0.25 * rtol * (good if good > 0 else bad))
        if new == (good, bad):  # Brent made no progress: bisect once
            mid = 0.5 * (good + bad)
            new = (mid, bad) if value(mid) < 0.0 else (good, mid)
        good, bad = new
    return good, bad, grid_bracket


@dataclass(frozen=True)
class ThresholdSpeed:
    """The onset speed of instability on ``[lo, hi]`` (:func:`threshold_speed`).

    Attributes
    ----------
    lo, hi : float
        The speed range, rad/s.
    found : bool
        False when every grid speed is stable (the bracket and the speed are then ``None``).
    speed : float or None
        The lower end of :attr:`bracket` (the highest speed evaluated stable below the onset).
    bracket : tuple of float or None
        ``(stable, not stable)`` evaluated speeds, ``bracket[1] - bracket[0] <= rtol *
        bracket[0]``.
    grid_bracket : tuple of float or None
        The grid speeds around the crossing.
    rtol : float
    n_grid : int
    mode : Mode or None
        The rightmost mode just above the threshold (its frequency and whirl).
    stable_at_lo : bool
    reason : str
    """

    lo: float
    hi: float
    found: bool
    speed: float | None
    bracket: tuple[float, float] | None
    grid_bracket: tuple[float, float] | None
    rtol: float
    n_grid: int
    mode: Mode | None
    stable_at_lo: bool
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return {"lo": self.lo, "hi": self.hi, "found": self.found, "speed": self.speed,
                "bracket": None if self.bracket is None else list(self.bracket),
                "grid_bracket": None if self.grid_bracket is None else list(self.grid_bracket),
                "rtol": self.rtol, "n_grid": self.n_grid,
                "mode": None if self.mode is None else self.mode.to_dict(),
                "stable_at_lo": self.stable_at_lo, "reason": self.reason}


def _range(name: str, lo: float, hi: float) -> tuple[float, float]:
    lo, hi = float(lo), float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise ModelError(f"{name}: need finite 0 <= lo < hi (got lo={lo:g}, hi={hi:g})")
    return lo, hi


def _check_grid(n_grid: int, rtol: float) -> None:
    if int(n_grid) < 2:
        raise ModelError(f"n_grid must be at least 2 (got {n_grid})")
    if not (math.isfinite(rtol) and 0.0 < rtol < 0.5):
        raise ModelError(f"rtol must be in (0, 0.5) (got {rtol})")


def _rightmost_mode(model: RotorModel, speed: float, q: float = 0.0,
                    node: int | None = None) -> Mode | None:
    res = modal(model, speed, q=q, node=node)
    if not res.modes:
        return None
    return max(res.modes, key=lambda m: m.eigenvalue.real)


def threshold_speed(model: RotorModel, lo: float, hi: float, *, n_grid: int = 41,
                    rtol: float = DEFAULT_RTOL) -> ThresholdSpeed:
    """The smallest speed of ``[lo, hi]`` (rad/s) at which the rotor loses asymptotic stability.

    The spectral abscissa of :meth:`RotorModel.system` is evaluated on ``n_grid`` equally
    spaced speeds; the first grid bracket where it turns ``>= 0`` is shrunk by Brent's method
    to ``rtol`` relative width, both ends evaluated. An instability that starts and ends between
    two grid points is not seen: refine the grid when in doubt.

    Raises
    ------
    ModelError
        A bad range or options (negative speeds included), or a system the library refuses.
    """
    lo, hi = _range("threshold_speed", lo, hi)
    _check_grid(n_grid, rtol)

    def abscissa(w: float) -> float:
        return float(np.max(eigenvalues(model.system(w)).real))

    grid = np.linspace(lo, hi, int(n_grid))
    a0 = abscissa(lo)
    if not a0 < 0.0:
        return ThresholdSpeed(lo, hi, False, None, None, None, rtol, int(n_grid),
                              _rightmost_mode(model, lo), False,
                              f"not asymptotically stable at the start speed {lo:g} rad/s "
                              f"(spectral abscissa {a0:.3g} 1/s)")
    hit = _crossing(abscissa, grid, rtol)
    if hit is None:
        return ThresholdSpeed(lo, hi, False, None, None, None, rtol, int(n_grid), None, True,
                              f"stable at every one of the {int(n_grid)} grid speeds of "
                              f"[{lo:g}, {hi:g}] rad/s")
    good, bad, gb = hit
    mode = _rightmost_mode(model, bad)
    what = "" if mode is None else (f"; the {mode.whirl or 'rightmost'} mode at "
                                    f"{mode.damped_frequency:.6g} rad/s goes unstable")
    return ThresholdSpeed(lo, hi, True, good, (good, bad), gb, rtol, int(n_grid), mode, True,
                          f"threshold speed in [{good:.10g}, {bad:.10g}] rad/s{what}")


# ---------------------------------------------------------------------------------------------
# API 684 Level I: the threshold cross-coupled stiffness Q0
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CrossCouplingFamily:
    """``M p'' + D p' + (K + q N_s) p = 0``, affine in ``q`` with a fixed (possibly
    nonsymmetric, gyroscopic) damping ``D``: the duck-typed family that
    :func:`asymdesign.proofs.certify_interval` reads (attributes ``M``, ``Kd``, ``K0``, ``K``,
    ``D``, ``names``); :meth:`at` builds the :class:`~asymdesign.System` at ``q``."""

    M: np.ndarray = field(repr=False)
    Kd: np.ndarray = field(repr=False)
    K0: np.ndarray = field(repr=False)
    K: tuple[np.ndarray, ...] = field(repr=False)
    D: tuple[np.ndarray, ...] = field(repr=False)
    names: tuple[str, ...] = ("q",)

    def at(self, q: Any) -> System:
        x = float(np.atleast_1d(np.asarray(q, dtype=np.float64))[0])
        return System(self.M, self.Kd, self.K0 + x * self.K[0], name=f"q={x:g}")


def q_family(model: RotorModel, speed: float, node: int) -> tuple[Any, str]:
    """The family ``q -> system(speed) + q N_s`` for the proof, and its kind.

    An :class:`asymdesign.design.AffineFamily` when it accepts the damping ``C + speed G``
    (``"AffineFamily"``), else a :class:`CrossCouplingFamily` with the same data (``"duck"``:
    ``AffineFamily`` validates its damping as a :class:`~asymdesign.System`, which refuses a
    nonsymmetric ``Kd`` in versions without gyroscopic damping). Either is proved the same way.
    """
    from ..design import AffineFamily

    M, D, K = model.matrices(speed)
    N = model.cross_coupling(node)
    System(M, M, K)  # validates M (SPD) and the shapes whatever becomes of D
    try:
        return AffineFamily(M, D, K, [N], names=["q"]), "AffineFamily"
    except ModelError:
        Z = np.zeros_like(N)
        return CrossCouplingFamily(M, D, K, (N,), (Z,)), "duck"


@dataclass(frozen=True)
class CrossCouplingThreshold:
    """The threshold cross-coupled stiffness at a station (:func:`cross_coupling_threshold`).

    Attributes
    ----------
    speed : float
        rad/s.
    node : int
        The station where ``kxy = q``, ``kyx = -q`` is added.
    found : bool
        False when the rotor stays stable up to ``q_max`` (or is not stable at ``q = 0``).
    q0 : float or None
        ``bracket[0]``: the largest ``q`` evaluated stable below the threshold, N/m.
    bracket : tuple of float or None
        ``(stable, not stable)`` evaluated ``q``, ``bracket[1] - bracket[0] <= rtol *
        bracket[0]``.
    q_max : float
        The top of the scanned range (given, or found by doubling).
    rtol : float
    n_grid : int
    log_dec_at_zero : float
        Log decrement at ``q = 0`` of the mode that goes unstable (the oscillating mode nearest
        to :attr:`mode`); without a threshold, of the first forward mode (else the least damped
        one).
    mode : Mode or None
        The rightmost mode at ``bracket[1]`` (the one that goes unstable).
    proved : IntervalProof or None
        Lyapunov proofs over pieces of ``[0, q0]``; ``proved.proved_upto`` is the largest ``q``
        with all of ``[0, q]`` proved stable.
    family : str
        ``"AffineFamily"`` or ``"duck"`` (:func:`q_family`).
    stable_at_zero : bool
    reason : str
    """

    speed: float
    node: int
    found: bool
    q0: float | None
    bracket: tuple[float, float] | None
    q_max: float
    rtol: float
    n_grid: int
    log_dec_at_zero: float
    mode: Mode | None
    proved: Any = field(default=None, repr=False, compare=False)
    family: str = ""
    stable_at_zero: bool = True
    reason: str = ""

    @property
    def proved_upto(self) -> float | None:
        return None if self.proved is None else self.proved.proved_upto

    @property
    def proved_fraction(self) -> float | None:
        """``proved_upto / q0`` (``None`` without a threshold or a proof)."""
        if self.proved is None or not self.found or not self.q0:
            return None
        return (self.proved.proved_upto or 0.0) / self.q0

    def to_dict(self) -> dict[str, Any]:
        return {"speed": self.speed, "node": self.node, "found": self.found, "q0": self.q0,
                "bracket": None if self.bracket is None else list(self.bracket),
                "q_max": self.q_max, "rtol": self.rtol, "n_grid": self.n_grid,
                "log_dec_at_zero": self.log_dec_at_zero,
                "mode": None if self.mode is None else self.mode.to_dict(),
                "proved": None if self.proved is None else self.proved.to_dict(),
                "proved_upto": self.proved_upto, "proved_fraction": self.proved_fraction,
                "family": self.family, "stable_at_zero": self.stable_at_zero,
                "reason": self.reason}


def cross_coupling_threshold(model: RotorModel, speed: float, node: int, *,
                             q_max: float | None = None, n_grid: int = 21,
                             rtol: float = DEFAULT_RTOL, proof: bool = True,
                             proof_time_budget: float | None = None,
                             proof_min_width: float | None = None) -> CrossCouplingThreshold:
    """API 684 Level I style: the cross-coupled stiffness ``Q0`` at ``node`` that brings the
    rotor at ``speed`` to the stability limit, and ``[0, q]`` proved stable.

    ``K + q N_s`` (:meth:`RotorModel.cross_coupling`: ``kxy = q``, ``kyx = -q``) for ``q >= 0``.
    The spectral abscissa is scanned on ``n_grid`` points of ``[0, q_max]``, or, without
    ``q_max``, on the geometric grid ``0, q1, 2 q1, 4 q1, ...`` (``q1`` is ``1e-8`` of the node's
    direct stiffness) up to its first unstable point; the first bracket where it turns ``>= 0``
    is shrunk by Brent's method to ``rtol`` relative width. Either scan misses an instability
    that starts and ends between two grid points. The log decrement of the mode that goes
    unstable (:attr:`CrossCouplingThreshold.mode`, usually the first forward one) crosses zero
    there too. Then, with ``proof``, Lyapunov certificates over
    pieces prove ``[0, q]`` stable for ``q`` up to :attr:`CrossCouplingThreshold.proved_upto`
    (:func:`asymdesign.proofs.certify_interval`, rigorous in floating point; near ``Q0`` the
    certificates become inconclusive, never wrong).

    Raises
    ------
    ModelError
        Negative speed, unknown node, bad options, a system the library refuses.
    """
    from ..proofs import certify_interval

    w = check_speed(speed)
    ix, iy = model.node_dofs(node)
    _check_grid(n_grid, rtol)
    family, kind = q_family(model, w, node)
    make = family.at
    seen: dict[float, float] = {}

    def abscissa(q: float) -> float:
        if q not in seen:
            seen[q] = float(np.max(eigenvalues(make(q)).real))
        return seen[q]

    res0 = modal(model, w)
    osc = res0.oscillating()
    first = res0.first("forward") or (max(osc, key=lambda m: m.eigenvalue.real) if osc
                                      else None)
    ld0 = math.nan if first is None else first.log_dec
    if not res0.abscissa < 0.0:
        return CrossCouplingThreshold(w, int(node), False, None, None, 0.0, rtol, int(n_grid),
                                      ld0, None, None, kind, False,
                                      f"not asymptotically stable at q = 0 (spectral abscissa "
                                      f"{res0.abscissa:.3g} 1/s): Q0 = 0")
    if q_max is None:
        # a geometric scan: 0, q1, 2 q1, 4 q1, ... up to the first unstable point
        K = model.K(w)
        start = _Q_START * max(abs(K[ix, ix]), abs(K[iy, iy]), 1e-300)
        grid = [0.0]
        for k in range(120):
            grid.append(start * 2.0 ** k)
            if not abscissa(grid[-1]) < 0.0:
                break
        else:
            return CrossCouplingThreshold(w, int(node), False, None, None, grid[-1], rtol,
                                          int(n_grid), ld0, None, None, kind, True,
                                          f"stable up to q = {grid[-1]:.3g} N/m (doubling "
                                          "gave up)")
        top = grid[-1]
        grid = np.array(grid[-2:] if len(grid) > 2 else grid)
    else:
        top = float(q_max)
        if not (math.isfinite(top) and top > 0):
            raise ModelError(f"q_max must be positive and finite (got {q_max})")
        grid = np.linspace(0.0, top, int(n_grid))
    hit = _crossing(abscissa, grid, rtol)
    if hit is None:
        return CrossCouplingThreshold(w, int(node), False, None, None, top, rtol, int(n_grid),
                                      ld0, None, None, kind, True,
                                      f"stable at every grid point of [0, {top:.6g}] N/m")
    good, bad, _ = hit
    mode = _rightmost_mode(model, w, bad, int(node))
    if mode is not None and osc:  # the log decrement at q = 0 of the mode that goes unstable
        ld0 = min(osc, key=lambda m: abs(m.eigenvalue - mode.eigenvalue)).log_dec
    proved = None
    if proof:
        proved = certify_interval(family, 0.0, good, time_budget=proof_time_budget,
                                  min_width=proof_min_width)
    what = "" if mode is None else (f"; the {mode.whirl or 'rightmost'} mode at "
                                    f"{mode.damped_frequency:.6g} rad/s goes unstable")
    return CrossCouplingThreshold(w, int(node), True, good, (good, bad), top, rtol, int(n_grid),
                                  ld0, mode, proved, kind, True,
                                  f"Q0 in [{good:.10g}, {bad:.10g}] N/m at node {node}{what}")


# ---------------------------------------------------------------------------------------------
# stability map
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StabilityMap:
    """Log decrements of the lowest modes over speed (:func:`stability_map`).

    Attributes
    ----------
    speeds : ndarray, shape (k,)
        rad/s.
    frequencies, log_dec : ndarray, shape (k, m)
        Damped frequency (rad/s) and log decrement of the ``m`` lowest modes at each speed
        (the lowest at the first speed, then each followed by its nearest eigenvalue, see
        :func:`_tracked`; ``nan`` where a speed has fewer modes).
    whirl : tuple of tuple of str
        Per speed, per mode.
    abscissa : ndarray, shape (k,)
    threshold : ThresholdSpeed or None
    name : str
    """

    speeds: np.ndarray = field(repr=False)
    frequencies: np.ndarray = field(repr=False)
    log_dec: np.ndarray = field(repr=False)
    whirl: tuple[tuple[str, ...], ...] = field(repr=False)
    abscissa: np.ndarray = field(repr=False)
    threshold: ThresholdSpeed | None = None
    name: str = ""

    def to_dict(self) -> dict[str, Any]:
        def clean(a: np.ndarray) -> list:
            return [[None if not math.isfinite(v) else float(v) for v in row] for row in a]

        return {"name": self.name, "speeds": self.speeds.tolist(),
                "frequencies": clean(self.frequencies), "log_dec": clean(self.log_dec),
                "whirl": [list(r) for r in self.whirl], "abscissa": self.abscissa.tolist(),
                "threshold": None if self.threshold is None else self.threshold.to_dict()}


def _tracked(modes: Sequence[Mode], prev: np.ndarray | None, m: int) -> list[Mode]:
    """The ``m`` lowest modes, ordered to follow ``prev`` (the eigenvalues of the previous
    speed): among the ``2 m`` lowest, the assignment of least total eigenvalue distance
    (:func:`scipy.optimize.linear_sum_assignment`), so that a line of the map is one mode even
    where two frequencies cross."""
    if prev is None or not len(modes):
        return list(modes[:m])
    from scipy.optimize import linear_sum_assignment

    cand = list(modes[: 2 * m])
    z = np.array([md.eigenvalue for md in cand])
    cost = np.abs(prev[:, None] - z[None, :])
    rows, cols = linear_sum_assignment(cost)
    order = [cand[c] for _, c in sorted(zip(rows, cols, strict=True))]
    return order[:m]


def stability_map(model: RotorModel, speeds: Any, *, n_modes: int = 6,
                  threshold: ThresholdSpeed | None = None,
                  max_damping_ratio: float = OVERDAMPED) -> StabilityMap:
    """:func:`modal` at each speed: the ``n_modes`` lowest oscillating modes' frequencies, log
    decrements and whirls (modes with a damping ratio ``>= max_damping_ratio`` are left out;
    the chart is :func:`asymdesign.plot.plot_stability_map`)."""
    sp = np.asarray(speeds, dtype=np.float64).ravel()
    if sp.size == 0:
        raise ModelError("stability_map needs at least one speed")
    if int(n_modes) < 1:
        raise ModelError(f"n_modes must be at least 1 (got {n_modes})")
    k, m = sp.size, int(n_modes)
    freq, ld = np.full((k, m), np.nan), np.full((k, m), np.nan)
    whirl, absc = [], np.empty(k)
    prev: np.ndarray | None = None
    for i, w in enumerate(sp):
        res = modal(model, float(w))
        modes = _tracked(res.oscillating(max_damping_ratio), prev, m)
        prev = np.array([md.eigenvalue for md in modes])
        freq[i, : len(modes)] = [md.damped_frequency for md in modes]
        ld[i, : len(modes)] = [md.log_dec for md in modes]
        whirl.append(tuple(md.whirl for md in modes))
        absc[i] = res.abscissa
    return StabilityMap(sp, freq, ld, tuple(whirl), absc, threshold, model.name)
