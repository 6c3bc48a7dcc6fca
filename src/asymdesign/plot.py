"""Charts (matplotlib, without pyplot: no display or global state is needed).

* :func:`plot_margin` / :func:`plot_sweep_margin`: the relative margin ``1 - ratio`` of each
  certificate against one parameter, with the criterion boundaries and the exact boundary.
* :func:`plot_stability_chart` / :func:`plot_sweep_stability_chart`: certified and exactly stable
  regions over two parameters, the gap between them hatched.
* :func:`plot_eigenvalue_loci`: eigenvalues in the complex plane as a parameter varies.
* :func:`plot_hierarchy`: which method certifies what (bands over one parameter, or a categorical
  map over two).
* :func:`plot_wedge_margins` / :func:`wedge_margins`: the wedge grasp study
  (:func:`asymdesign.grasp.wedge.wedge_study`); :func:`plot_wedge` is its deprecated alias that
  returns the Figure.
* :func:`save`: write a figure as PNG, SVG or PDF, chosen by the file's extension.

Conventions
-----------
Axes and figures
    Every chart draws into ``ax`` when one is given; otherwise it creates a new
    :class:`matplotlib.figure.Figure` (constrained layout, no pyplot, so it works headless and
    leaves pyplot's global state alone). Every chart returns the :class:`~matplotlib.axes.Axes`
    it drew into (the figure is ``ax.figure``). The deprecated :func:`plot_wedge` alone still
    returns its Figure, as it always has; use :func:`plot_wedge_margins` and ``ax.figure``.
Sweep results
    The ``plot_sweep_*`` wrappers and :func:`plot_hierarchy` read a sweep result by duck typing:
    anything with the attributes of :class:`asymdesign.sweep.SweepResult` (``parameters``,
    ``axes``, the per-method dicts ``ratio``, ``certified``, ``verdict`` and the optional
    ``abscissa``), or a mapping with those keys. Their ``"best"`` entries are not drawn (they
    repeat the stronger method point by point).
Grids
    Two-parameter data have shape ``(len(x), len(y))``: entry ``[i, j]`` belongs to
    ``(x[i], y[j])`` ("ij" indexing, as in ``SweepResult``). Each grid point is drawn as the cell
    reaching halfway to its neighbours.
Boundaries
    Located from the data by :func:`boundary_positions`: between two neighbouring grid points
    whose states differ, at the zero of the linearly interpolated score (``1 - ratio`` for a
    criterion, ``-abscissa`` for exact stability), else at the first grid point of the new state.
    They are as accurate as the grid; :func:`asymdesign.stability_boundary` refines them.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .criteria import METHODS, VERDICTS_BY_STRENGTH, criteria, get
from .errors import ModelError
from .exact import eigenvalues
from .system import System

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "BUG_LABEL",
    "VERDICTS",
    "boundary_positions",
    "plot_eigenvalue_loci",
    "plot_hierarchy",
    "plot_margin",
    "plot_stability_chart",
    "plot_sweep_margin",
    "plot_sweep_stability_chart",
    "plot_wedge",
    "plot_wedge_margins",
    "save",
    "wedge_margins",
]

#: Legend label of points certified by a criterion although the exact abscissa is >= 0. Such a
#: point is a bug in a certificate (both are proven sound); the charts draw it, never hide it.
BUG_LABEL = "CERTIFIED BUT UNSTABLE (bug)"

def _style(method: str) -> tuple[str, str]:
    """(legend label, colour) of a registered criterion."""
    c = get(method)
    return c.short_label, c.color


def _ratio_text(method: str) -> str:
    return get(method).ratio_text


_EXACT_COLOUR = "tab:red"
_BUG_STYLE = {"marker": "x", "color": "red", "markersize": 9, "markeredgewidth": 2.2,
              "linestyle": "none", "zorder": 6}
#: Verdict strings of a sweep result, strongest first (plus "invalid" for a failed model).
VERDICTS = VERDICTS_BY_STRENGTH
_RATIO_CLIP = 10.0  # ratios above this are all "far from certified" for contouring


# ---------------------------------------------------------------------------------------------
# input helpers
# ---------------------------------------------------------------------------------------------
_MISSING = object()


def _field(obj: Any, name: str, default: Any = _MISSING) -> Any:
    """Attribute ``name`` of a sweep-result-like object, or key ``name`` of a mapping."""
    if isinstance(obj, Mapping):
        if name in obj:
            return obj[name]
    elif hasattr(obj, name):
        return getattr(obj, name)
    if default is _MISSING:
        raise ModelError(f"sweep result has no {name!r} (expected the attributes of "
                         "asymdesign.sweep.SweepResult, or a mapping with those keys)")
    return default


def _new_axes(ax: Any, figsize: tuple[float, float]) -> Any:
    """``ax`` itself, or the single axes of a new constrained-layout Figure."""
    if ax is None:
        from matplotlib.figure import Figure

        return Figure(figsize=figsize, layout="constrained").add_subplot()
    if not (hasattr(ax, "plot") and hasattr(ax, "figure")):
        raise ModelError(f"ax must be a matplotlib Axes or None (got {type(ax).__name__})")
    return ax


def _axis_label(name: str, unit: str | None) -> str:
    return f"{name} [{unit}]" if unit else str(name)


def _vector(name: str, value: Any) -> np.ndarray:
    """A non-empty, finite, 1-D float array."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{name} must be a 1-D array of numbers ({exc})") from None
    if v.ndim != 1 or v.size == 0:
        raise ModelError(f"{name} must be a non-empty 1-D array (got shape {v.shape})")
    if not np.all(np.isfinite(v)):
        raise ModelError(f"{name} contains NaN or infinite values")
    return v


def _monotone_order(name: str, v: np.ndarray) -> np.ndarray:
    """Index putting ``v`` in increasing order; ``v`` must be strictly monotone."""
    d = np.diff(v)
    if np.all(d > 0):
        return np.arange(v.size)
    if np.all(d < 0):
        return np.arange(v.size)[::-1]
    raise ModelError(f"{name} must be strictly increasing or decreasing (no repeated values)")


def _grid_array(name: str, value: Any, shape: tuple[int, ...], dtype: type) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{name} must be an array of shape {shape} ({exc})") from None
    if arr.shape != shape:
        raise ModelError(f"{name} has shape {arr.shape}, but the parameter grid has shape {shape}")
    return arr


def _method_arrays(name: str, value: Any, shape: tuple[int, ...], dtype: type,
                   methods: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """``{method: array}`` in the order of ``METHODS``; keys checked, shapes checked."""
    if not isinstance(value, Mapping) or not value:
        raise ModelError(f"{name} must be a non-empty dict method -> array "
                         f"(methods: {', '.join(METHODS)})")
    for m in value:
        if m not in METHODS:
            raise ModelError(f"{name}: unknown method {m!r}; choose from {', '.join(METHODS)}")
    if methods is not None:
        for m in methods:
            if m not in METHODS:
                raise ModelError(f"methods: unknown method {m!r}; choose from "
                                 f"{', '.join(METHODS)}")
            if m not in value:
                raise ModelError(f"{name} has no entry for method {m!r}")
    keep = [m for m in METHODS if m in value and (methods is None or m in methods)]
    return {m: _grid_array(f"{name}[{m!r}]", value[m], shape, dtype) for m in keep}


def _sweep_dict(obj: Any, name: str) -> Any:
    """A per-method dict of a sweep result without the derived ``"best"`` entry (which repeats
    the stronger of the two methods point by point)."""
    value = _field(obj, name)
    if isinstance(value, Mapping):
        return {m: v for m, v in value.items() if m != "best"}
    return value


def _verdict_arrays(value: Any, shape: tuple[int, ...],
                    methods: Sequence[str] | None) -> dict[str, np.ndarray]:
    out = _method_arrays("verdict", value, shape, object, methods)
    for m, arr in out.items():
        bad = sorted({str(v) for v in arr.ravel()} - set(VERDICTS))
        if bad:
            raise ModelError(f"verdict[{m!r}]: unknown verdict(s) {bad}; expected "
                             f"{', '.join(VERDICTS)}")
        out[m] = arr.astype(str)
    return out


def _cell_edges(v: np.ndarray) -> np.ndarray:
    """Edges of the cells around increasing centres ``v`` (halfway; unit width for one point)."""
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def _legend_outside(ax: Any, handles: list[Any]) -> None:
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
              fontsize="small", frameon=False)


def _patch(colour: str, label: str, hatch: str | None = None) -> Any:
    from matplotlib.patches import Patch

    return Patch(facecolor=colour, edgecolor="0.35" if hatch else "0.6", hatch=hatch,
                 linewidth=0.6, label=label)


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
    v = _vector("values", values)
    if v.size > 1 and not np.all(np.diff(v) > 0):
        raise ModelError("values must be strictly increasing")
    ins = _grid_array("inside", inside, v.shape, bool)
    sc = None if score is None else _grid_array("score", score, v.shape, float)
    ok = np.ones(v.shape, bool) if valid is None else _grid_array("valid", valid, v.shape, bool)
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
) -> Axes:
    """Certificate margins against one parameter, with the criterion and exact boundaries.

    Parameters
    ----------
    values : array_like, shape (N,)
        Parameter values, strictly monotone.
    ratios : dict of str to array_like
        Method (``"shapiro"``, ``"damping_weighted"``) -> certificate ratio at each value:
        ``gamma / (beta sqrt(alpha))`` (Theorem 1) or ``gamma_d / sqrt(alpha)``
        (``docs/theory.md``);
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
    v = _vector("values", values)
    order = _monotone_order("values", v)
    v = v[order]
    r = {m: a[order] for m, a in _method_arrays("ratios", ratios, v.shape, float).items()}
    if certified is None:
        c = {m: a < 1.0 for m, a in r.items()}
    else:
        c = {m: a[order] for m, a in _method_arrays("certified", certified, v.shape, bool).items()}
        if set(c) != set(r):
            raise ModelError(f"certified has methods {sorted(c)}, but ratios has {sorted(r)}")
    sa = None if abscissa is None else _grid_array("abscissa", abscissa, v.shape, float)[order]
    ax = _new_axes(ax, (7.5, 4.4))

    margin = quantity == "margin"
    finite_y: list[np.ndarray] = []
    for m, ratio in r.items():
        label, colour = _style(m)
        y = 1.0 - ratio if margin else ratio.copy()
        y[~np.isfinite(y)] = np.nan
        finite_y.append(y[np.isfinite(y)])
        text = f"1 - {_ratio_text(m)}" if margin else _ratio_text(m)
        ax.plot(v, y, color=colour, lw=1.8, marker="." if v.size <= 60 else None,
                label=f"{label}: {text}", gid=f"curve-{m}")
    threshold = 0.0 if margin else 1.0
    ax.axhline(threshold, color="0.35", lw=0.9, gid="threshold",
               label="margin = 0 (certification threshold)" if margin
               else "ratio = 1 (certification threshold)")

    for m, ratio in r.items():
        label, colour = _style(m)
        crossings = boundary_positions(v, c[m], 1.0 - ratio, ~np.isnan(ratio))
        for i, (pos, direction) in enumerate(crossings):
            verb = "stops certifying" if direction == "lost" else "starts certifying"
            ax.axvline(pos, color=colour, ls="--", lw=1.3, gid=f"boundary-{m}",
                       label=f"{label} {verb} at {parameter} = {pos:.4g}" if i == 0 else None)
        if not crossings:
            state = ("certifies on the whole range" if np.all(c[m])
                     else "certifies nowhere" if not np.any(c[m]) else "no boundary found")
            ax.plot([], [], " ", label=f"{label}: {state}")
    if sa is not None:
        valid = ~np.isnan(sa)
        crossings = boundary_positions(v, sa < 0.0, -sa, valid)
        for i, (pos, direction) in enumerate(crossings):
            verb = "loses" if direction == "lost" else "gains"
            ax.axvline(pos, color=_EXACT_COLOUR, ls="-", lw=1.6, gid="boundary-exact",
                       label=f"exact: {verb} stability at {parameter} = {pos:.4g}"
                       if i == 0 else None)
        if not crossings and np.any(valid):
            state = "stable" if np.all(sa[valid] < 0) else "unstable"
            ax.plot([], [], " ", label=f"exact: {state} on the whole range")
        bug = valid & (sa >= 0.0) & np.any(np.array(list(c.values())), axis=0)
        if np.any(bug):
            _warn_bug(int(np.count_nonzero(bug)))
            ax.plot(v[bug], np.full(int(bug.sum()), threshold), label=BUG_LABEL, **_BUG_STYLE)

    ys = np.concatenate(finite_y) if finite_y else np.array([])
    if ys.size:
        if margin:
            ax.set_ylim(max(float(ys.min()), -2.0) - 0.05, 1.05)
        else:
            ax.set_ylim(-0.05, max(min(float(ys.max()), 3.0), 1.0) + 0.1)
    ax.set_xlabel(_axis_label(parameter, unit))
    ax.set_ylabel("relative margin 1 - ratio [-]" if margin else "certificate ratio [-]")
    ax.set_title(title if title is not None
                 else f"Certificate {'margins' if margin else 'ratios'} vs {parameter}")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return ax


def _warn_bug(count: int) -> None:
    warnings.warn(f"{count} point(s) are certified although the exact spectral abscissa is >= 0: "
                  "a certificate is unsound there (drawn as red 'x')", RuntimeWarning,
                  stacklevel=3)


def _sweep_parameters(sweep_result: Any, dims: int, who: str) -> tuple[list[str], list[np.ndarray]]:
    names = [str(p) for p in _field(sweep_result, "parameters")]
    axes = [np.asarray(a, dtype=float) for a in _field(sweep_result, "axes")]
    if len(names) != len(axes):
        raise ModelError(f"sweep result has {len(names)} parameter names but {len(axes)} axes")
    if len(axes) != dims:
        raise ModelError(f"{who} needs a {dims}-parameter sweep (got {len(axes)} parameter(s): "
                         f"{', '.join(names) or 'none'})")
    return names, axes


def plot_sweep_margin(
    sweep_result: Any,
    ax: Any = None,
    *,
    unit: str | None = None,
    quantity: str = "margin",
    methods: Sequence[str] | None = None,
    title: str | None = None,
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

    Returns
    -------
    matplotlib.axes.Axes
    """
    names, (values,) = _sweep_parameters(sweep_result, 1, "plot_sweep_margin")
    shape = values.shape
    ratios = _method_arrays("ratio", _sweep_dict(sweep_result, "ratio"), shape, float, methods)
    certified = _method_arrays("certified", _sweep_dict(sweep_result, "certified"), shape, bool,
                               list(ratios))
    return plot_margin(values, ratios, abscissa=_field(sweep_result, "abscissa", None),
                       certified=certified, parameter=names[0], unit=unit, quantity=quantity,
                       ax=ax, title=title)


# ---------------------------------------------------------------------------------------------
# regions over two parameters
# ---------------------------------------------------------------------------------------------
_REGION_COLOURS = {
    "unstable": "#f6d5d5",
    "gap": "#d4ecd4",
    "certified": "#4caf50",
    "invalid": "#9e9e9e",
}
_GAP_HATCH = "//"
_GAP_HATCH_COLOUR = "#1b5e20"


def _cells(x: np.ndarray, y: np.ndarray, mask: np.ndarray) -> list[np.ndarray]:
    """Rectangles (as vertex arrays) of the grid cells where ``mask[i, j]``."""
    ex, ey = _cell_edges(x), _cell_edges(y)
    return [np.array([[ex[i], ey[j]], [ex[i + 1], ey[j]], [ex[i + 1], ey[j + 1]],
                      [ex[i], ey[j + 1]]]) for i, j in zip(*np.nonzero(mask), strict=True)]


def _categorical_mesh(ax: Any, x: np.ndarray, y: np.ndarray, codes: np.ndarray,
                      colours: Sequence[str], gid: str) -> Any:
    """``pcolormesh`` of integer ``codes`` (shape (len(x), len(y))) with one colour per code."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

    cmap = ListedColormap(list(colours))
    norm = BoundaryNorm(np.arange(len(colours) + 1) - 0.5, len(colours))
    mesh = ax.pcolormesh(_cell_edges(x), _cell_edges(y), codes.T, cmap=cmap, norm=norm,
                         shading="flat", gid=gid)
    return mesh


def _contour(ax: Any, x: np.ndarray, y: np.ndarray, field: np.ndarray, level: float,
             **style: Any) -> bool:
    """Contour line ``field = level`` (shape (len(x), len(y))); False if there is no crossing."""
    f = np.ma.masked_invalid(field)
    if f.count() == 0 or not (f.min() < level < f.max()) or min(x.size, y.size) < 2:
        return False
    ax.contour(x, y, f.T, levels=[level], **style)
    return True


def plot_stability_chart(
    x: Any,
    y: Any,
    certified: Mapping[str, Any],
    stable: Any = None,
    *,
    abscissa: Any = None,
    ratios: Mapping[str, Any] | None = None,
    invalid: Any = None,
    parameters: tuple[str, str] = ("x", "y"),
    units: tuple[str | None, str | None] = (None, None),
    ax: Any = None,
    title: str | None = None,
) -> Axes:
    """Certified region, exact stability region and the gap between them over two parameters.

    Parameters
    ----------
    x, y : array_like, shapes (nx,), (ny,)
        Grid axes, each strictly monotone.
    certified : dict of str to array_like of bool, shape (nx, ny)
        Method -> verdict ``certified`` at ``(x[i], y[j])``.
    stable : array_like of bool, shape (nx, ny), optional
        Exact asymptotic stability; default ``abscissa < 0``.
    abscissa : array_like, shape (nx, ny), optional
        Exact spectral abscissa; when given, the exact boundary is its zero contour.
    ratios : dict of str to array_like, optional
        Certificate ratios; when given, a criterion's boundary is the contour ``ratio = 1``
        (smoother than the contour of the boolean verdicts, which is used otherwise).
    invalid : array_like of bool, shape (nx, ny), optional
        Points whose model could not be evaluated (drawn grey, excluded from the checks).
    parameters, units : pair of str
        Axis labels ``name [unit]``.
    ax : matplotlib.axes.Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
        Filled cells: certified by at least one of the given criteria (green), exactly stable but
        not certified (pale green, hatched ``//``: the conservatism of the criteria), exactly
        unstable (pale red), invalid (grey). Contour lines: each criterion's boundary (dashed, in
        the method's colour) and the exact boundary (solid red). The legend (proxy artists, right
        of the axes) names every region and line present.

    Notes
    -----
    ``certified`` must imply ``stable`` (both certificates are sufficient conditions). A point
    certified but not stable is drawn as a red ``x`` labelled :data:`BUG_LABEL`, and a
    ``RuntimeWarning`` is issued: the chart never hides an unsound verdict.

    Raises
    ------
    ModelError
        For mismatched shapes, unknown methods, non-monotone axes, or neither ``stable`` nor
        ``abscissa`` given.
    """
    xv, yv = _vector("x", x), _vector("y", y)
    ox, oy = _monotone_order("x", xv), _monotone_order("y", yv)
    xv, yv = xv[ox], yv[oy]
    shape = (xv.size, yv.size)

    def grid(a: np.ndarray) -> np.ndarray:
        return a[np.ix_(ox, oy)]

    cert = {m: grid(a) for m, a in _method_arrays("certified", certified, shape, bool).items()}
    sa = None if abscissa is None else grid(_grid_array("abscissa", abscissa, shape, float))
    if stable is None:
        if sa is None:
            raise ModelError("plot_stability_chart needs stable or abscissa (the exact verdict)")
        st = sa < 0.0
    else:
        st = grid(_grid_array("stable", stable, shape, bool))
    bad = np.zeros(shape, bool) if invalid is None else grid(_grid_array("invalid", invalid,
                                                                          shape, bool))
    if sa is not None:
        bad = bad | np.isnan(sa)
    rat = None
    if ratios is not None:
        rat = {m: grid(a) for m, a in _method_arrays("ratios", ratios, shape, float,
                                                     list(cert)).items()}
    if len(parameters) != 2 or len(units) != 2:
        raise ModelError("parameters and units must be pairs (x, y)")
    ax = _new_axes(ax, (8.0, 5.0))

    any_cert = np.any(np.array(list(cert.values())), axis=0)
    codes = np.where(bad, 3, np.where(any_cert, 2, np.where(st, 1, 0)))
    names = ("unstable", "gap", "certified", "invalid")
    _categorical_mesh(ax, xv, yv, codes, [_REGION_COLOURS[k] for k in names], "regions")
    gap = codes == 1
    if np.any(gap):
        from matplotlib.collections import PolyCollection

        ax.add_collection(PolyCollection(
            _cells(xv, yv, gap), facecolor="none", edgecolor=_GAP_HATCH_COLOUR,
            hatch=_GAP_HATCH, linewidth=0.0, gid="gap-hatch", zorder=2))

    from matplotlib.lines import Line2D

    handles: list[Any] = []
    if np.any(codes == 2):
        which = " / ".join(_style(m)[0] for m in cert)
        handles.append(_patch(_REGION_COLOURS["certified"], f"certified ({which})"))
    if np.any(gap):
        handles.append(_patch(_REGION_COLOURS["gap"], "stable, not certified",
                              hatch=_GAP_HATCH))
    if np.any(codes == 0):
        handles.append(_patch(_REGION_COLOURS["unstable"], "exactly unstable"))
    if np.any(bad):
        handles.append(_patch(_REGION_COLOURS["invalid"], "invalid model"))
    for m, c in cert.items():
        label, colour = _style(m)
        if rat is not None:
            field, level = np.clip(rat[m], 0.0, _RATIO_CLIP), 1.0
        else:
            field, level = c.astype(float), 0.5
        field = np.where(bad, np.nan, field)
        if _contour(ax, xv, yv, field, level, colors=[colour], linestyles="--",
                    linewidths=1.6):
            handles.append(Line2D([], [], color=colour, ls="--", lw=1.6,
                                  label=f"{label} boundary"))
    if sa is not None:
        field, level = np.where(bad, np.nan, sa), 0.0
    else:
        field, level = np.where(bad, np.nan, st.astype(float)), 0.5
    if _contour(ax, xv, yv, field, level, colors=[_EXACT_COLOUR], linestyles="-",
                linewidths=2.0):
        handles.append(Line2D([], [], color=_EXACT_COLOUR, lw=2.0,
                              label="exact boundary (abscissa = 0)"))
    bug = any_cert & ~st & ~bad
    if np.any(bug):
        _warn_bug(int(np.count_nonzero(bug)))
        i, j = np.nonzero(bug)
        (line,) = ax.plot(xv[i], yv[j], label=BUG_LABEL, gid="bug", **_BUG_STYLE)
        handles.append(line)

    ax.set_xlim(_cell_edges(xv)[[0, -1]])
    ax.set_ylim(_cell_edges(yv)[[0, -1]])
    ax.set_xlabel(_axis_label(parameters[0], units[0]))
    ax.set_ylabel(_axis_label(parameters[1], units[1]))
    ax.set_title(title if title is not None else "Stability chart: certified vs exact")
    _legend_outside(ax, handles)
    return ax


def _sweep_invalid(verdicts: Mapping[str, np.ndarray], abscissa: np.ndarray | None,
                   shape: tuple[int, ...]) -> np.ndarray:
    bad = np.zeros(shape, bool)
    for arr in verdicts.values():
        bad |= arr == "invalid"
    if abscissa is not None:
        bad |= np.isnan(abscissa)
    return bad


def plot_sweep_stability_chart(
    sweep_result: Any,
    ax: Any = None,
    *,
    units: tuple[str | None, str | None] = (None, None),
    methods: Sequence[str] | None = None,
    title: str | None = None,
) -> Axes:
    """:func:`plot_stability_chart` of a two-parameter sweep result.

    The sweep must carry the exact ``abscissa`` (stable iff ``abscissa < 0``); criterion
    boundaries are drawn from ``ratio``, points with verdict ``"invalid"`` or a NaN abscissa
    are grey.

    Parameters
    ----------
    sweep_result : SweepResult or mapping
        A sweep over exactly two parameters.
    ax : matplotlib.axes.Axes, optional
    units : pair of str or None
    methods : sequence of str, optional
        Subset of the sweep's methods forming the certified region.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    names, (x, y) = _sweep_parameters(sweep_result, 2, "plot_sweep_stability_chart")
    shape = (x.size, y.size)
    sa = _field(sweep_result, "abscissa", None)
    if sa is None:
        raise ModelError("the sweep result has no exact abscissa; the stability chart needs the "
                         "exact verdict (run the sweep with the spectral abscissa)")
    sa = _grid_array("abscissa", sa, shape, float)
    cert = _method_arrays("certified", _sweep_dict(sweep_result, "certified"), shape, bool,
                          methods)
    ratios = _method_arrays("ratio", _sweep_dict(sweep_result, "ratio"), shape, float, list(cert))
    verdicts = _verdict_arrays(_sweep_dict(sweep_result, "verdict"), shape, list(cert))
    return plot_stability_chart(
        x, y, cert, abscissa=sa, ratios=ratios, invalid=_sweep_invalid(verdicts, sa, shape),
        parameters=(names[0], names[1]), units=units, ax=ax, title=title)


# ---------------------------------------------------------------------------------------------
# eigenvalue loci
# ---------------------------------------------------------------------------------------------
def plot_eigenvalue_loci(
    systems_or_callable: Callable[[float], System] | Sequence[System],
    values: Any,
    *,
    parameter: str = "s",
    unit: str | None = None,
    eigenvalue_unit: str | None = "1/s",
    method: str = "pencil",
    cmap: str = "viridis",
    ax: Any = None,
    title: str | None = None,
) -> Axes:
    """Eigenvalues in the complex plane as a parameter varies, coloured by the parameter.

    Parameters
    ----------
    systems_or_callable : callable or sequence of System
        ``t -> System`` evaluated at each value, or one System per value.
    values : array_like, shape (N,)
        Parameter values (finite; any order).
    parameter, unit : str
        Colour bar label ``parameter [unit]``.
    eigenvalue_unit : str or None
        Unit of the eigenvalues (reciprocal time), for the axis labels.
    method : {"pencil", "whitened"}
        Passed to :func:`asymdesign.exact.eigenvalues` (the 2n roots of
        ``det(lambda^2 M + lambda Kd + Kp) = 0``).
    cmap : str
        Colormap name.
    ax : matplotlib.axes.Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
        A scatter of all eigenvalues (``gid="eigenvalues"``, its colour bar is
        ``ax.collections[...].colorbar``), the imaginary axis (``gid="imaginary-axis"``) with the
        unstable half plane ``Re(lambda) > 0`` shaded, hollow circles at the first and squares
        at the last value, and a legend.

    Raises
    ------
    ModelError
        For a sequence whose length differs from ``values``, an item that is not a System, a
        family that fails at some value (the message names the value), or an unknown
        ``method``.
    """
    if method not in ("pencil", "whitened"):
        raise ModelError(f"method must be 'pencil' or 'whitened' (got {method!r})")
    v = _vector("values", values)
    if callable(systems_or_callable):
        systems = []
        for t in v:
            try:
                s = systems_or_callable(float(t))
            except ModelError as exc:
                raise ModelError(f"systems_or_callable({float(t):g}) failed: {exc}") from None
            systems.append(s)
    else:
        systems = list(systems_or_callable)
        if len(systems) != v.size:
            raise ModelError(f"systems_or_callable has {len(systems)} systems but values has "
                             f"{v.size} entries")
    for t, s in zip(v, systems, strict=True):
        if not isinstance(s, System):
            raise ModelError(f"systems_or_callable: the item for {parameter} = {float(t):g} is "
                             f"a {type(s).__name__}, not an asymdesign System")
    eig = [eigenvalues(s, method) for s in systems]
    lam = np.concatenate(eig)
    par = np.concatenate([np.full(e.size, t) for e, t in zip(eig, v, strict=True)])
    ax = _new_axes(ax, (7.0, 5.0))
    sc = ax.scatter(lam.real, lam.imag, c=par, cmap=cmap, s=14, zorder=3,
                    label=f"eigenvalues (colour: {parameter})", gid="eigenvalues")
    ax.figure.colorbar(sc, ax=ax, label=_axis_label(parameter, unit))
    if v.size > 1:
        for k, marker, word in ((int(np.argmin(v)), "o", "smallest"),
                                (int(np.argmax(v)), "s", "largest")):
            ax.plot(eig[k].real, eig[k].imag, marker=marker, ls="none", mfc="none", mec="black",
                    ms=8, zorder=4, label=f"{word} {parameter} = {float(v[k]):.4g}")
    lo, hi = float(lam.real.min()), float(lam.real.max())
    span = max(hi - lo, abs(lo), abs(hi), 1e-12)
    left, right = min(lo, 0.0) - 0.08 * span, max(hi, 0.0) + 0.08 * span
    ax.set_xlim(left, right)
    ax.axvspan(0.0, right, color=_EXACT_COLOUR, alpha=0.07, lw=0,
               label="unstable half plane Re > 0")
    ax.axvline(0.0, color="black", lw=1.2, gid="imaginary-axis", label="imaginary axis")
    ax.axhline(0.0, color="0.6", lw=0.6)
    unit_text = f" [{eigenvalue_unit}]" if eigenvalue_unit else ""
    ax.set_xlabel(f"Re(lambda){unit_text}")
    ax.set_ylabel(f"Im(lambda){unit_text}")
    ax.set_title(title if title is not None else f"Eigenvalue loci vs {parameter}")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return ax


# ---------------------------------------------------------------------------------------------
# which method certifies what
# ---------------------------------------------------------------------------------------------
#: 1-D band categories: (label, colour)
_BAND_CATEGORIES = (
    ("certified", "#2ca02c"),
    ("inconclusive", "#ffbf00"),
    ("not certified", "#f4a6a6"),
    ("not applicable", "#c7c7c7"),
    ("invalid", "#404040"),
    ("exact: stable", "#1b5e20"),
    ("exact: unstable", "#b71c1c"),
)
#: 2-D map categories: (label, colour)
_MAP_CATEGORIES = (
    ("both criteria", "#1b7837"),
    ("damping-weighted only", "#a6dba0"),
    ("Theorem 1 only", "#762a83"),
    ("certified", "#1b7837"),
    ("exact only (stable, not certified)", "#fee08b"),
    ("neither (unstable)", "#f4cccc"),
    ("neither criterion", "#e0e0e0"),
    ("invalid", "#636363"),
)


def plot_hierarchy(
    sweep_result_or_arrays: Any,
    ax: Any = None,
    *,
    methods: Sequence[str] | None = None,
    units: Sequence[str | None] | None = None,
    title: str | None = None,
) -> Axes:
    """Which method certifies what, over a one- or two-parameter sweep.

    Parameters
    ----------
    sweep_result_or_arrays : SweepResult or mapping
        ``axes`` (sequence of 1-D arrays), optional ``parameters`` (names; default ``x``, ``y``),
        ``verdict`` (method -> array of verdict strings) or, instead, ``certified`` (method ->
        bool array; then a point is "certified" or "not certified"), and optional ``abscissa``
        (the exact spectral abscissa, grid-shaped).
    ax : matplotlib.axes.Axes, optional
    methods : sequence of str, optional
        Subset of methods.
    units : sequence of str or None, optional
        One unit per parameter, for the axis labels.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
        *One parameter*: a band chart, one row per method (top: Theorem 1, then
        damping-weighted) coloured by verdict (certified / inconclusive / not certified /
        not applicable / invalid) over the parameter, and a bottom row "exact" coloured stable /
        unstable when ``abscissa`` is given.

        *Two parameters*: a categorical map of the set of certifying methods at each point —
        "both criteria", "damping-weighted only", "Theorem 1 only" (never expected: the
        damping-weighted bound is at least as sharp, ``docs/theory.md``), and, where neither
        certifies, "exact only (stable, not certified)" or "neither (unstable)" with
        ``abscissa``, else "neither criterion". With a single method the certifying class is
        "certified". Inconclusive counts as not certified.

        In both, the legend (right of the axes) lists the categories present; points certified
        though the abscissa is ``>= 0`` get a red ``x`` labelled :data:`BUG_LABEL` (and a
        ``RuntimeWarning``).

    Raises
    ------
    ModelError
        Missing fields, mismatched shapes, unknown methods or verdicts, or a sweep over more than
        two parameters.
    """
    data = sweep_result_or_arrays
    axes_ = [_vector(f"axes[{k}]", a) for k, a in enumerate(_field(data, "axes"))]
    dims = len(axes_)
    if dims not in (1, 2):
        raise ModelError(f"plot_hierarchy draws 1- or 2-parameter sweeps (got {dims})")
    names = [str(p) for p in _field(data, "parameters", ("x", "y")[:dims])]
    if len(names) != dims:
        raise ModelError(f"{len(names)} parameter names for {dims} axes")
    units_ = list(units) if units is not None else [None] * dims
    if len(units_) != dims:
        raise ModelError(f"units needs {dims} entries (got {len(units_)})")
    shape = tuple(a.size for a in axes_)
    if _field(data, "verdict", None) is not None:
        verdicts = _verdict_arrays(_sweep_dict(data, "verdict"), shape, methods)
    else:
        cert = _method_arrays("certified", _sweep_dict(data, "certified"), shape, bool, methods)
        verdicts = {m: np.where(c, "certified", "not certified") for m, c in cert.items()}
    sa = _field(data, "abscissa", None)
    sa = None if sa is None else _grid_array("abscissa", sa, shape, float)
    orders = [_monotone_order(f"axes[{k}]", a) for k, a in enumerate(axes_)]
    axes_ = [a[o] for a, o in zip(axes_, orders, strict=True)]
    idx = np.ix_(*orders)
    verdicts = {m: a[idx] for m, a in verdicts.items()}
    sa = None if sa is None else sa[idx]
    ax = _new_axes(ax, (8.0, 3.2 if dims == 1 else 5.0))
    bug = np.zeros(shape, bool)
    if sa is not None:
        any_cert = np.any(np.array([a == "certified" for a in verdicts.values()]), axis=0)
        bug = any_cert & (sa >= 0.0)
        if np.any(bug):
            _warn_bug(int(np.count_nonzero(bug)))
    if dims == 1:
        _hierarchy_bands(ax, axes_[0], verdicts, sa, bug)
        ax.set_xlabel(_axis_label(names[0], units_[0]))
    else:
        _hierarchy_map(ax, axes_[0], axes_[1], verdicts, sa, bug)
        ax.set_xlabel(_axis_label(names[0], units_[0]))
        ax.set_ylabel(_axis_label(names[1], units_[1]))
    ax.set_title(title if title is not None else "Which criterion certifies what")
    return ax


def _hierarchy_bands(ax: Any, v: np.ndarray, verdicts: Mapping[str, np.ndarray],
                     sa: np.ndarray | None, bug: np.ndarray) -> None:
    labels = [c[0] for c in _BAND_CATEGORIES]
    code_of = {lab: k for k, lab in enumerate(labels)}
    rows = [np.array([code_of[s] for s in verdicts[m]]) for m in verdicts]
    row_names = [_style(m)[0] for m in verdicts]
    if sa is not None:
        rows.append(np.where(np.isnan(sa), code_of["invalid"],
                             np.where(sa < 0.0, code_of["exact: stable"],
                                      code_of["exact: unstable"])))
        row_names.append("exact (abscissa < 0)")
    codes = np.array(rows[::-1])  # first method on top
    from matplotlib.colors import BoundaryNorm, ListedColormap

    colours = [c[1] for c in _BAND_CATEGORIES]
    norm = BoundaryNorm(np.arange(len(colours) + 1) - 0.5, len(colours))
    ax.pcolormesh(_cell_edges(v), np.arange(len(rows) + 1), codes, cmap=ListedColormap(colours),
                  norm=norm, shading="flat", gid="bands")
    for k in range(1, len(rows)):
        ax.axhline(k, color="white", lw=3)
    ax.set_yticks(np.arange(len(rows)) + 0.5, row_names[::-1])
    ax.set_ylim(0, len(rows))
    ax.set_xlim(_cell_edges(v)[[0, -1]])
    present = set(np.unique(codes).tolist())
    handles = [_patch(col, lab) for k, (lab, col) in enumerate(_BAND_CATEGORIES) if k in present]
    if np.any(bug):
        n = len(rows)
        xs, ys = [], []
        for r, m in enumerate(verdicts):
            hit = bug & (verdicts[m] == "certified")
            xs.extend(v[hit])
            ys.extend([n - r - 0.5] * int(hit.sum()))
        (line,) = ax.plot(xs, ys, label=BUG_LABEL, gid="bug", **_BUG_STYLE)
        handles.append(line)
    _legend_outside(ax, handles)


def _hierarchy_map(ax: Any, x: np.ndarray, y: np.ndarray, verdicts: Mapping[str, np.ndarray],
                   sa: np.ndarray | None, bug: np.ndarray) -> None:
    labels = [c[0] for c in _MAP_CATEGORIES]
    code_of = {lab: k for k, lab in enumerate(labels)}
    shape = (x.size, y.size)
    cert = {m: a == "certified" for m, a in verdicts.items()}
    invalid = np.zeros(shape, bool)
    for a in verdicts.values():
        invalid |= a == "invalid"
    if sa is not None:
        invalid |= np.isnan(sa)
    n_cert = np.sum(np.array(list(cert.values())), axis=0)
    codes = np.full(shape, code_of["neither criterion"])
    if sa is not None:
        codes = np.where(sa < 0.0, code_of["exact only (stable, not certified)"],
                         code_of["neither (unstable)"])
    if len(cert) == 1:
        codes = np.where(n_cert == 1, code_of["certified"], codes)
    else:
        codes = np.where(n_cert == len(cert), code_of["both criteria"], codes)
        partial = (n_cert > 0) & (n_cert < len(cert))
        if "damping_weighted" in cert:
            codes = np.where(partial & cert["damping_weighted"],
                             code_of["damping-weighted only"], codes)
        if "shapiro" in cert:
            codes = np.where(partial & cert["shapiro"], code_of["Theorem 1 only"], codes)
    codes = np.where(invalid, code_of["invalid"], codes)
    _categorical_mesh(ax, x, y, codes, [c[1] for c in _MAP_CATEGORIES], "categories")
    present = set(np.unique(codes).tolist())
    handles = [_patch(col, lab) for k, (lab, col) in enumerate(_MAP_CATEGORIES) if k in present]
    bug = bug & ~invalid
    if np.any(bug):
        i, j = np.nonzero(bug)
        (line,) = ax.plot(x[i], y[j], label=BUG_LABEL, gid="bug", **_BUG_STYLE)
        handles.append(line)
    ax.set_xlim(_cell_edges(x)[[0, -1]])
    ax.set_ylim(_cell_edges(y)[[0, -1]])
    _legend_outside(ax, handles)


# ---------------------------------------------------------------------------------------------
# saving
# ---------------------------------------------------------------------------------------------
_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}


def save(fig: Any, path: str | os.PathLike[str], *, dpi: int = 150) -> Path:
    """Write a chart to ``path``; the format follows the extension (``.png``, ``.svg``, ``.pdf``).

    Parameters
    ----------
    fig : matplotlib.figure.Figure or matplotlib.axes.Axes
        The figure, or any axes of it (as returned by the ``plot_*`` functions).
    path : str or path-like
        Target file; its directory must exist.
    dpi : int
        Resolution of PNG output.

    Returns
    -------
    pathlib.Path
        The written file. SVG output carries no date stamp (reproducible files).

    Raises
    ------
    ModelError
        For an unsupported extension or an object that is neither a Figure nor an Axes.
    OSError
        When the file cannot be written.
    """
    target = Path(os.fspath(path))
    fmt = _FORMATS.get(target.suffix.lower())
    if fmt is None:
        raise ModelError(f"path {os.fspath(path)!r}: unsupported extension "
                         f"{target.suffix or '(none)'!r}; use .png, .svg or .pdf")
    figure = fig if hasattr(fig, "savefig") else getattr(fig, "figure", None)
    if figure is None or not hasattr(figure, "savefig"):
        raise ModelError(f"fig must be a matplotlib Figure or Axes (got {type(fig).__name__})")
    metadata = {"Date": None} if fmt == "svg" else None
    figure.savefig(target, format=fmt, dpi=dpi, metadata=metadata)
    return target


# ---------------------------------------------------------------------------------------------
# wedge grasp study
# ---------------------------------------------------------------------------------------------
#: (key of WedgeStudy, legend label, colour, line style) of the vertical limit lines.
_LIMITS = (
    ("phi_shapiro", "Theorem 1 limit", "tab:blue", "--"),
    ("phi_damping_weighted", "damping-weighted limit", "tab:orange", "--"),
    ("phi_exact", "exact limit", "tab:red", "-"),
    ("phi_friction", "friction limit atan(mu)", "black", ":"),
)


def wedge_margins(study: Any) -> dict[str, np.ndarray]:
    """The relative margins ``1 - ratio`` of every registered criterion at the study's angles.

    Each ratio is the criterion's nominal formula (:attr:`asymdesign.criteria.Criterion.ratio`:
    ``gamma / (beta sqrt(alpha))`` for Theorem 1, ``"shapiro"``; ``gamma_d / sqrt(alpha)`` for
    ``"damping_weighted"``); a criterion certifies where its margin is positive (up to its
    rounding band). Where ``alpha <= 0`` the margin is ``-inf``.
    """
    figures = [np.asarray(getattr(study, k), dtype=float)
               for k in ("alpha", "beta", "gamma", "gamma_d")]
    return {c.name: 1.0 - c.ratio(*figures) for c in criteria()}


def plot_wedge_margins(study: Any, path: str | os.PathLike[str] | None = None,
                       ax: Axes | None = None) -> Axes:
    """Margins of Theorem 1 and of the damping-weighted bound against the head angle.

    Parameters
    ----------
    study : WedgeStudy
        Result of :func:`asymdesign.grasp.wedge.wedge_study`.
    path : str or path-like, optional
        Write the figure there (format from the suffix, e.g. ``.png``, ``.pdf``, ``.svg``).
    ax : matplotlib.axes.Axes, optional
        Draw into these axes; default: a new :class:`matplotlib.figure.Figure` (no pyplot, so it
        works headless and leaves pyplot's state alone).

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn into (the figure is ``ax.figure``): curves ``1 - ratio`` of both criteria
        (positive = certified) over ``phi`` in degrees, a zero line, and vertical lines at the
        Theorem 1 limit, the damping-weighted limit, the exact limit (when exact stability is lost
        inside the range) and the friction limit ``atan(mu)``.
    """
    from matplotlib.figure import Figure

    if ax is None:
        fig = Figure(figsize=(7.0, 4.2), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    deg = np.degrees(np.asarray(study.phi, dtype=float))
    margins = wedge_margins(study)
    ax.plot(deg, margins["shapiro"], color="tab:blue", lw=1.8,
            label="Theorem 1: 1 - gamma / (beta sqrt(alpha))")
    ax.plot(deg, margins["damping_weighted"], color="tab:orange", lw=1.8,
            label="damping-weighted: 1 - gamma_d / sqrt(alpha)")
    ax.axhline(0.0, color="0.6", lw=0.8)
    for key, label, colour, style in _LIMITS:
        value = getattr(study, key, None)
        if value is None or not math.isfinite(value):
            continue
        d = math.degrees(value)
        ax.axvline(d, color=colour, ls=style, lw=1.2, label=f"{label} {d:.2f} deg")
    if getattr(study, "phi_exact", None) is None and getattr(study, "stable_to_friction_limit",
                                                             False):
        ax.plot([], [], " ", label="exact: stable up to the friction limit")
    ax.set_xlabel("head angle phi [deg]")
    ax.set_ylabel("certificate margin 1 - ratio [-]")
    ax.set_title("Wedge grasp: certified margins vs head angle")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    if path is not None:
        fig.savefig(os.fspath(path), dpi=120)
    return ax


def plot_wedge(study: Any, path: str | os.PathLike[str] | None = None,
               ax: Axes | None = None) -> Figure:
    """Deprecated: :func:`plot_wedge_margins`, returning the Figure instead of the Axes.

    Parameters
    ----------
    study, path, ax
        As for :func:`plot_wedge_margins`.

    Returns
    -------
    matplotlib.figure.Figure
        ``plot_wedge_margins(study, path, ax).figure``.

    Warns
    -----
    DeprecationWarning
        Always: every chart returns its Axes; call :func:`plot_wedge_margins`.
    """
    warnings.warn("plot_wedge is deprecated: use plot_wedge_margins, which returns the Axes "
                  "(its figure is ax.figure)", DeprecationWarning, stacklevel=2)
    return plot_wedge_margins(study, path, ax).figure
