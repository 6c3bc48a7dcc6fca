"""Certified and exactly stable regions over two parameters, the gap between them hatched:
:func:`plot_stability_chart`, :func:`plot_sweep_stability_chart`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ModelError
from .common import (
    BUG_LABEL,
    BUG_STYLE,
    EXACT_COLOUR,
    axis_label,
    categorical_mesh,
    cell_edges,
    criterion_style,
    finite_vector,
    grid_array,
    legend_outside,
    legend_patch,
    method_arrays,
    monotone_order,
    new_axes,
    sweep_dict,
    sweep_field,
    sweep_parameters,
    verdict_arrays,
    warn_bug,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "plot_stability_chart",
    "plot_sweep_stability_chart",
]


_RATIO_CLIP = 10.0  # ratios above this are all "far from certified" for contouring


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
    ex, ey = cell_edges(x), cell_edges(y)
    return [np.array([[ex[i], ey[j]], [ex[i + 1], ey[j]], [ex[i + 1], ey[j + 1]],
                      [ex[i], ey[j + 1]]]) for i, j in zip(*np.nonzero(mask), strict=True)]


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
    xv, yv = finite_vector("x", x), finite_vector("y", y)
    ox, oy = monotone_order("x", xv), monotone_order("y", yv)
    xv, yv = xv[ox], yv[oy]
    shape = (xv.size, yv.size)

    def grid(a: np.ndarray) -> np.ndarray:
        return a[np.ix_(ox, oy)]

    cert = {m: grid(a) for m, a in method_arrays("certified", certified, shape, bool).items()}
    sa = None if abscissa is None else grid(grid_array("abscissa", abscissa, shape, float))
    if stable is None:
        if sa is None:
            raise ModelError("plot_stability_chart needs stable or abscissa (the exact verdict)")
        st = sa < 0.0
    else:
        st = grid(grid_array("stable", stable, shape, bool))
    bad = np.zeros(shape, bool) if invalid is None else grid(grid_array("invalid", invalid,
                                                                          shape, bool))
    if sa is not None:
        bad = bad | np.isnan(sa)
    rat = None
    if ratios is not None:
        rat = {m: grid(a) for m, a in method_arrays("ratios", ratios, shape, float,
                                                     list(cert)).items()}
    if len(parameters) != 2 or len(units) != 2:
        raise ModelError("parameters and units must be pairs (x, y)")
    ax = new_axes(ax, (8.0, 5.0))

    any_cert = np.any(np.array(list(cert.values())), axis=0)
    codes = np.where(bad, 3, np.where(any_cert, 2, np.where(st, 1, 0)))
    names = ("unstable", "gap", "certified", "invalid")
    categorical_mesh(ax, xv, yv, codes, [_REGION_COLOURS[k] for k in names], "regions")
    gap = codes == 1
    if np.any(gap):
        from matplotlib.collections import PolyCollection

        ax.add_collection(PolyCollection(
            _cells(xv, yv, gap), facecolor="none", edgecolor=_GAP_HATCH_COLOUR,
            hatch=_GAP_HATCH, linewidth=0.0, gid="gap-hatch", zorder=2))

    from matplotlib.lines import Line2D

    handles: list[Any] = []
    if np.any(codes == 2):
        which = " / ".join(criterion_style(m)[0] for m in cert)
        handles.append(legend_patch(_REGION_COLOURS["certified"], f"certified ({which})"))
    if np.any(gap):
        handles.append(legend_patch(_REGION_COLOURS["gap"], "stable, not certified",
                              hatch=_GAP_HATCH))
    if np.any(codes == 0):
        handles.append(legend_patch(_REGION_COLOURS["unstable"], "exactly unstable"))
    if np.any(bad):
        handles.append(legend_patch(_REGION_COLOURS["invalid"], "invalid model"))
    for m, c in cert.items():
        label, colour = criterion_style(m)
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
    if _contour(ax, xv, yv, field, level, colors=[EXACT_COLOUR], linestyles="-",
                linewidths=2.0):
        handles.append(Line2D([], [], color=EXACT_COLOUR, lw=2.0,
                              label="exact boundary (abscissa = 0)"))
    bug = any_cert & ~st & ~bad
    if np.any(bug):
        warn_bug(int(np.count_nonzero(bug)))
        i, j = np.nonzero(bug)
        (line,) = ax.plot(xv[i], yv[j], label=BUG_LABEL, gid="bug", **BUG_STYLE)
        handles.append(line)

    ax.set_xlim(cell_edges(xv)[[0, -1]])
    ax.set_ylim(cell_edges(yv)[[0, -1]])
    ax.set_xlabel(axis_label(parameters[0], units[0]))
    ax.set_ylabel(axis_label(parameters[1], units[1]))
    ax.set_title(title if title is not None else "Stability chart: certified vs exact")
    legend_outside(ax, handles)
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
    names, (x, y) = sweep_parameters(sweep_result, 2, "plot_sweep_stability_chart")
    shape = (x.size, y.size)
    sa = sweep_field(sweep_result, "abscissa", None)
    if sa is None:
        raise ModelError("the sweep result has no exact abscissa; the stability chart needs the "
                         "exact verdict (run the sweep with the spectral abscissa)")
    sa = grid_array("abscissa", sa, shape, float)
    cert = method_arrays("certified", sweep_dict(sweep_result, "certified"), shape, bool,
                          methods)
    ratios = method_arrays("ratio", sweep_dict(sweep_result, "ratio"), shape, float, list(cert))
    verdicts = verdict_arrays(sweep_dict(sweep_result, "verdict"), shape, list(cert))
    return plot_stability_chart(
        x, y, cert, abscissa=sa, ratios=ratios, invalid=_sweep_invalid(verdicts, sa, shape),
        parameters=(names[0], names[1]), units=units, ax=ax, title=title)
