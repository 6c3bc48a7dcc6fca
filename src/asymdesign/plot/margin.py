"""Certificate margins against one parameter: :func:`plot_margin`, :func:`plot_sweep_margin`,
:func:`plot_boundary` (a ``StabilityBoundary``: criterion limits, exact crossing, proved range),
and :func:`boundary_positions`, the state changes of a grid located from the data.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ModelError
from ..files import format_number
from .common import (
    BUG_LABEL,
    BUG_STYLE,
    EXACT_COLOUR,
    axis_label,
    criterion_style,
    draw_proved_range,
    finite_vector,
    grid_array,
    method_arrays,
    monotone_order,
    new_axes,
    ratio_text,
    sweep_dict,
    sweep_field,
    sweep_parameters,
    warn_bug,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "boundary_positions",
    "plot_boundary",
    "plot_margin",
    "plot_sweep_margin",
]


# ---------------------------------------------------------------------------------------------
# boundaries from data
# ---------------------------------------------------------------------------------------------
def boundary_positions(values: Any, inside: Any, score: Any = None,
                       valid: Any = None) -> list[tuple[float, str]]:
    """Parameter values where a grid indicator changes state, located from the data.

    Parameters
    ----------
    values : array_like, shape (N,)
        Strictly increasing parameter values.
    inside : array_like of bool, shape (N,)
        The state at each value (certified, exactly stable, ...).
    score : array_like, shape (N,), optional
        A continuous figure that is positive inside: ``1 - ratio`` for a criterion,
        ``-abscissa`` for exact stability.
    valid : array_like of bool, shape (N,), optional
        Points to use; pairs touching an invalid point are skipped.

    Returns
    -------
    list of (float, str)
        One ``(position, direction)`` per change between neighbours ``values[k-1]``, ``values[k]``,
        direction ``"lost"`` (inside -> outside: a criterion stops certifying, stability is lost)
        or ``"gained"``. The position is the zero of the linear interpolant of ``score`` on
        ``[values[k-1], values[k]]`` when ``score`` is finite at both ends with a sign change,
        otherwise ``values[k]``, the first grid value in the new state.
    """
    v = finite_vector("values", values)
    if v.size > 1 and not np.all(np.diff(v) > 0):
        raise ModelError("values must be strictly increasing")
    ins = grid_array("inside", inside, v.shape, bool)
    sc = None if score is None else grid_array("score", score, v.shape, float)
    ok = np.ones(v.shape, bool) if valid is None else grid_array("valid", valid, v.shape, bool)
    out: list[tuple[float, str]] = []
    for k in range(1, v.size):
        if not (ok[k - 1] and ok[k]) or ins[k - 1] == ins[k]:
            continue
        pos = float(v[k])
        if sc is not None:
            s0, s1 = float(sc[k - 1]), float(sc[k])
            if math.isfinite(s0) and math.isfinite(s1) and s0 != s1 and s0 * s1 <= 0.0:
                pos = float(v[k - 1] + (v[k] - v[k - 1]) * s0 / (s0 - s1))
        out.append((pos, "lost" if ins[k - 1] else "gained"))
    return out


# ---------------------------------------------------------------------------------------------
# margins against one parameter
# ---------------------------------------------------------------------------------------------
def plot_margin(
    values: Any,
    ratios: Mapping[str, Any],
    *,
    abscissa: Any = None,
    certified: Mapping[str, Any] | None = None,
    parameter: str = "s",
    unit: str | None = None,
    quantity: str = "margin",
    ax: Any = None,
    title: str | None = None,
    proved: Any = None,
    boundary: Any = None,
) -> Axes:
    """Certificate margins against one parameter, with the criterion and exact boundaries and
    the range proved by Lyapunov certificates.

    Parameters
    ----------
    values : array_like, shape (N,)
        Parameter values, strictly monotone.
    ratios : dict of str to array_like
        Method (``"shapiro"``, ``"damping_weighted"``) -> certificate ratio at each value:
        ``gamma / (beta sqrt(alpha))`` (Theorem 1) or ``gamma_d / sqrt(alpha)``
        (docs/theory.md, "Reported figures");
        ``inf`` where not applicable, ``nan`` where invalid (drawn as gaps).
    abscissa : array_like, shape (N,), optional
        Exact spectral abscissa at each value; its sign changes are the exact boundary.
    certified : dict of str to array_like of bool, optional
        The certificates' verdicts (with their rounding band); default ``ratio < 1``.
    parameter, unit : str
        Axis label ``parameter [unit]``.
    quantity : {"margin", "ratio"}
        Plot the relative margin ``1 - ratio`` (positive = certified) or the ratio itself
        (below 1 = certified).
    ax : matplotlib.axes.Axes, optional
        Draw here; default a new Figure.
    title : str, optional
    proved : IntervalProof, StabilityBoundary or (lo, hi), optional
        The range proved by Lyapunov certificates (``StabilityBoundary.proved``,
        :func:`asymdesign.proofs.certify_interval`), shaded as a band with ``gid``
        ``"proved-range"``, labelled ``"Lyapunov proof: ..."``; nothing when ``None`` or when
        nothing was proved.
    boundary : StabilityBoundary, optional
        The refined limits on the same range (:func:`asymdesign.stability_boundary`): a grid
        change whose cell holds a refined limit (a criterion's largest certified value, the
        exact crossing) is drawn and labelled at that value, with 8 significant digits as in the
        study report. Without it (or for other changes) the position is the zero of the linear
        interpolant on the grid, labelled ``~ x (grid)``.

    Returns
    -------
    matplotlib.axes.Axes
        With one curve per method, the threshold line (``margin = 0`` or ``ratio = 1``), a dashed
        vertical line at each criterion boundary (colour of the method), a solid red line at each
        exact boundary, and a legend giving the positions. Lines carry ``gid`` s
        ``"boundary-<method>"``, ``"boundary-exact"`` and ``"threshold"``. A criterion certifying
        nowhere (or everywhere) and exact stability on the whole range are stated in the legend.
        The vertical range is clipped to ``[-2, 1]`` (margins) or ``[0, 3]`` (ratios); change it
        with ``ax.set_ylim``.

    Raises
    ------
    ModelError
        For mismatched shapes, unknown methods, an unknown ``quantity`` or non-monotone values.
    """
    if quantity not in ("margin", "ratio"):
        raise ModelError(f"quantity must be 'margin' or 'ratio' (got {quantity!r})")
    v = finite_vector("values", values)
    order = monotone_order("values", v)
    v = v[order]
    r = {m: a[order] for m, a in method_arrays("ratios", ratios, v.shape, float).items()}
    if certified is None:
        c = {m: a < 1.0 for m, a in r.items()}
    else:
        c = {m: a[order] for m, a in method_arrays("certified", certified, v.shape, bool).items()}
        if set(c) != set(r):
            raise ModelError(f"certified has methods {sorted(c)}, but ratios has {sorted(r)}")
    sa = None if abscissa is None else grid_array("abscissa", abscissa, v.shape, float)[order]
    ax = new_axes(ax, (7.5, 4.4))
    draw_proved_range(ax, proved, parameter)

    margin = quantity == "margin"
    finite_y: list[np.ndarray] = []
    for m, ratio in r.items():
        label, colour = criterion_style(m)
        y = 1.0 - ratio if margin else ratio.copy()
        y[~np.isfinite(y)] = np.nan
        finite_y.append(y[np.isfinite(y)])
        text = f"1 - {ratio_text(m)}" if margin else ratio_text(m)
        ax.plot(v, y, color=colour, lw=1.8, marker="." if v.size <= 60 else None,
                label=f"{label}: {text}", gid=f"curve-{m}")
    threshold = 0.0 if margin else 1.0
    ax.axhline(threshold, color="0.35", lw=0.9, gid="threshold",
               label="margin = 0 (certification threshold)" if margin
               else "ratio = 1 (certification threshold)")

    refined = _refined_limits(boundary)
    for m, ratio in r.items():
        label, colour = criterion_style(m)
        crossings = boundary_positions(v, c[m], 1.0 - ratio, ~np.isnan(ratio))
        for i, (pos, direction) in enumerate(crossings):
            verb = "stops certifying" if direction == "lost" else "starts certifying"
            pos, text = _place(v, pos, refined.get(m) if direction == "lost" else None)
            ax.axvline(pos, color=colour, ls="--", lw=1.3, gid=f"boundary-{m}",
                       label=f"{label} {verb} at {parameter} {text}" if i == 0 else None)
        if not crossings:
            state = ("certifies on the whole range" if np.all(c[m])
                     else "certifies nowhere" if not np.any(c[m]) else "no boundary found")
            ax.plot([], [], " ", label=f"{label}: {state}")
    if sa is not None:
        valid = ~np.isnan(sa)
        crossings = boundary_positions(v, sa < 0.0, -sa, valid)
        for i, (pos, direction) in enumerate(crossings):
            verb = "loses" if direction == "lost" else "gains"
            ex = refined.get("exact")
            pos, text = _place(v, pos, ex[0] if ex is not None and ex[1] == direction else None)
            ax.axvline(pos, color=EXACT_COLOUR, ls="-", lw=1.6, gid="boundary-exact",
                       label=f"exact: {verb} stability at {parameter} {text}"
                       if i == 0 else None)
        if not crossings and np.any(valid):
            state = "stable" if np.all(sa[valid] < 0) else "unstable"
            ax.plot([], [], " ", label=f"exact: {state} on the whole range")
        bug = valid & (sa >= 0.0) & np.any(np.array(list(c.values())), axis=0)
        if np.any(bug):
            warn_bug(int(np.count_nonzero(bug)))
            ax.plot(v[bug], np.full(int(bug.sum()), threshold), label=BUG_LABEL, **BUG_STYLE)

    ys = np.concatenate(finite_y) if finite_y else np.array([])
    if ys.size:
        if margin:
            ax.set_ylim(max(float(ys.min()), -2.0) - 0.05, 1.05)
        else:
            ax.set_ylim(-0.05, max(min(float(ys.max()), 3.0), 1.0) + 0.1)
    ax.set_xlabel(axis_label(parameter, unit))
    ax.set_ylabel("relative margin 1 - ratio [-]" if margin else "certificate ratio [-]")
    ax.set_title(title if title is not None
                 else f"Certificate {'margins' if margin else 'ratios'} vs {parameter}")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return ax


def _refined_limits(boundary: Any) -> dict[str, Any]:
    """``method -> t`` of the refined criterion limits and ``"exact" -> (t, "lost"|"gained")``
    of a ``StabilityBoundary`` (duck typed); empty for ``None``."""
    if boundary is None:
        return {}
    out: dict[str, Any] = {m: lim.t for m, lim in boundary.criteria.items()
                           if lim.t is not None and not lim.reached_hi}
    ex = boundary.exact
    if ex.found and ex.t is not None:
        out["exact"] = (ex.t, "lost" if ex.direction == "loses stability" else "gained")
    return out


def _place(v: np.ndarray, pos: float, refined: float | None) -> tuple[float, str]:
    """The position and legend text of a grid change at ``pos``: the refined value when it lies
    in the grid cell of the change (``= 1.4715764``), else the interpolation (``~ 1.471
    (grid)``)."""
    if refined is not None and v.size > 1:
        k = int(np.clip(np.searchsorted(v, pos, side="left"), 1, v.size - 1))
        if v[k - 1] <= refined <= v[k]:
            return float(refined), f"= {format_number(refined, 8)}"
    return pos, f"~ {format_number(pos, 4)} (grid)"


def plot_sweep_margin(
    sweep_result: Any,
    ax: Any = None,
    *,
    unit: str | None = None,
    quantity: str = "margin",
    methods: Sequence[str] | None = None,
    title: str | None = None,
    proved: Any = None,
    boundary: Any = None,
) -> Axes:
    """:func:`plot_margin` of a one-parameter sweep result.

    Uses ``parameters[0]`` and ``axes[0]`` for the horizontal axis, the per-method ``ratio`` and
    ``certified`` dicts, and ``abscissa`` (when not None) for the exact boundary.

    Parameters
    ----------
    sweep_result : SweepResult or mapping
        A sweep over exactly one parameter.
    ax : matplotlib.axes.Axes, optional
    unit : str, optional
        Unit of the parameter, for the axis label.
    quantity : {"margin", "ratio"}
    methods : sequence of str, optional
        Subset of the sweep's methods to draw.
    title : str, optional
    proved : IntervalProof, StabilityBoundary or (lo, hi), optional
        The range proved by Lyapunov certificates, shaded (:func:`plot_margin`).
    boundary : StabilityBoundary, optional
        The refined limits on the sweep's range: the boundary lines are placed and labelled at
        them (:func:`plot_margin`), so the legend gives the numbers of the study report.

    Returns
    -------
    matplotlib.axes.Axes
    """
    names, (values,) = sweep_parameters(sweep_result, 1, "plot_sweep_margin")
    shape = values.shape
    ratios = method_arrays("ratio", sweep_dict(sweep_result, "ratio"), shape, float, methods)
    certified = method_arrays("certified", sweep_dict(sweep_result, "certified"), shape, bool,
                               list(ratios))
    return plot_margin(values, ratios, abscissa=sweep_field(sweep_result, "abscissa", None),
                       certified=certified, parameter=names[0], unit=unit, quantity=quantity,
                       ax=ax, title=title, proved=proved, boundary=boundary)


def plot_boundary(
    boundary: Any,
    ax: Any = None,
    *,
    parameter: str = "t",
    unit: str | None = None,
    title: str | None = None,
) -> Axes:
    """The refined limits of a one-parameter family: :func:`asymdesign.stability_boundary`.

    Parameters
    ----------
    boundary : StabilityBoundary
        Read by duck typing: ``grid``, ``abscissa``, ``criteria`` (``t`` of each limit),
        ``exact`` (``found``, ``t``, ``direction``) and the optional ``proved``.
    ax : matplotlib.axes.Axes, optional
    parameter, unit : str
        Axis label ``parameter [unit]``.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
        The spectral abscissa on the grid (``gid`` ``"abscissa"``) and its zero line, a dashed
        vertical line at each criterion's largest certified value (``"boundary-<method>"``), a
        solid red line at the exact crossing (``"boundary-exact"``) and, when a proof ran and
        proved something, the band of the proved range (``"proved-range"``, labelled
        ``"Lyapunov proof: ..."``).
    """
    grid = finite_vector("boundary.grid", boundary.grid)
    sa = grid_array("boundary.abscissa", boundary.abscissa, grid.shape, float)
    ax = new_axes(ax, (7.5, 4.4))
    draw_proved_range(ax, getattr(boundary, "proved", None), parameter)
    ax.plot(grid, sa, color="0.2", lw=1.6, marker="." if grid.size <= 60 else None,
            gid="abscissa", label="spectral abscissa")
    ax.axhline(0.0, color="0.35", lw=0.9, gid="threshold")
    for m, lim in boundary.criteria.items():
        label, colour = criterion_style(m)
        if lim.t is None:
            ax.plot([], [], " ", label=f"{label}: not certified at {parameter} = "
                    f"{float(grid[0]):.4g}")
            continue
        ax.axvline(lim.t, color=colour, ls="--", lw=1.3, gid=f"boundary-{m}",
                   label=f"{label} certifies up to {parameter} = {format_number(lim.t, 8)}")
    ex = boundary.exact
    if ex.found:
        verb = "loses" if ex.direction == "loses stability" else "gains"
        ax.axvline(ex.t, color=EXACT_COLOUR, lw=1.6, gid="boundary-exact",
                   label=f"exact: {verb} stability at {parameter} = {format_number(ex.t, 8)}")
    else:
        ax.plot([], [], " ", label=f"exact: {'stable' if ex.stable_at_lo else 'unstable'} on "
                "the whole range")
    ax.set_xlabel(axis_label(parameter, unit))
    ax.set_ylabel("spectral abscissa [1/s]")
    ax.set_title(title if title is not None else f"Stability boundary in {parameter}")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return ax
