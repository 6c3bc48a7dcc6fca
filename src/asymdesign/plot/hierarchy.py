"""Which method certifies what: bands over one parameter or a categorical map over two
(:func:`plot_hierarchy`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ModelError
from .common import (
    BUG_LABEL,
    BUG_STYLE,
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
    verdict_arrays,
    warn_bug,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "plot_hierarchy",
]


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
        damping-weighted bound is at least as sharp, docs/theory.md, "Certificates"), and, where
        neither certifies, "exact only (stable, not certified)" or "neither (unstable)" with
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
    axes_ = [finite_vector(f"axes[{k}]", a) for k, a in enumerate(sweep_field(data, "axes"))]
    dims = len(axes_)
    if dims not in (1, 2):
        raise ModelError(f"plot_hierarchy draws 1- or 2-parameter sweeps (got {dims})")
    names = [str(p) for p in sweep_field(data, "parameters", ("x", "y")[:dims])]
    if len(names) != dims:
        raise ModelError(f"{len(names)} parameter names for {dims} axes")
    units_ = list(units) if units is not None else [None] * dims
    if len(units_) != dims:
        raise ModelError(f"units needs {dims} entries (got {len(units_)})")
    shape = tuple(a.size for a in axes_)
    if sweep_field(data, "verdict", None) is not None:
        verdicts = verdict_arrays(sweep_dict(data, "verdict"), shape, methods)
    else:
        cert = method_arrays("certified", sweep_dict(data, "certified"), shape, bool, methods)
        verdicts = {m: np.where(c, "certified", "not certified") for m, c in cert.items()}
    sa = sweep_field(data, "abscissa", None)
    sa = None if sa is None else grid_array("abscissa", sa, shape, float)
    orders = [monotone_order(f"axes[{k}]", a) for k, a in enumerate(axes_)]
    axes_ = [a[o] for a, o in zip(axes_, orders, strict=True)]
    idx = np.ix_(*orders)
    verdicts = {m: a[idx] for m, a in verdicts.items()}
    sa = None if sa is None else sa[idx]
    ax = new_axes(ax, (8.0, 3.2 if dims == 1 else 5.0))
    bug = np.zeros(shape, bool)
    if sa is not None:
        any_cert = np.any(np.array([a == "certified" for a in verdicts.values()]), axis=0)
        bug = any_cert & (sa >= 0.0)
        if np.any(bug):
            warn_bug(int(np.count_nonzero(bug)))
    if dims == 1:
        _hierarchy_bands(ax, axes_[0], verdicts, sa, bug)
        ax.set_xlabel(axis_label(names[0], units_[0]))
    else:
        _hierarchy_map(ax, axes_[0], axes_[1], verdicts, sa, bug)
        ax.set_xlabel(axis_label(names[0], units_[0]))
        ax.set_ylabel(axis_label(names[1], units_[1]))
    ax.set_title(title if title is not None else "Which criterion certifies what")
    return ax


def _hierarchy_bands(ax: Any, v: np.ndarray, verdicts: Mapping[str, np.ndarray],
                     sa: np.ndarray | None, bug: np.ndarray) -> None:
    labels = [c[0] for c in _BAND_CATEGORIES]
    code_of = {lab: k for k, lab in enumerate(labels)}
    rows = [np.array([code_of[s] for s in verdicts[m]]) for m in verdicts]
    row_names = [criterion_style(m)[0] for m in verdicts]
    if sa is not None:
        rows.append(np.where(np.isnan(sa), code_of["invalid"],
                             np.where(sa < 0.0, code_of["exact: stable"],
                                      code_of["exact: unstable"])))
        row_names.append("exact (abscissa < 0)")
    codes = np.array(rows[::-1])  # first method on top
    from matplotlib.colors import BoundaryNorm, ListedColormap

    colours = [c[1] for c in _BAND_CATEGORIES]
    norm = BoundaryNorm(np.arange(len(colours) + 1) - 0.5, len(colours))
    ax.pcolormesh(cell_edges(v), np.arange(len(rows) + 1), codes, cmap=ListedColormap(colours),
                  norm=norm, shading="flat", gid="bands")
    for k in range(1, len(rows)):
        ax.axhline(k, color="white", lw=3)
    ax.set_yticks(np.arange(len(rows)) + 0.5, row_names[::-1])
    ax.set_ylim(0, len(rows))
    ax.set_xlim(cell_edges(v)[[0, -1]])
    present = set(np.unique(codes).tolist())
    handles = [legend_patch(col, lab) for k, (lab, col) in enumerate(_BAND_CATEGORIES)
               if k in present]
    if np.any(bug):
        n = len(rows)
        xs, ys = [], []
        for r, m in enumerate(verdicts):
            hit = bug & (verdicts[m] == "certified")
            xs.extend(v[hit])
            ys.extend([n - r - 0.5] * int(hit.sum()))
        (line,) = ax.plot(xs, ys, label=BUG_LABEL, gid="bug", **BUG_STYLE)
        handles.append(line)
    legend_outside(ax, handles)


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
    categorical_mesh(ax, x, y, codes, [c[1] for c in _MAP_CATEGORIES], "categories")
    present = set(np.unique(codes).tolist())
    handles = [legend_patch(col, lab) for k, (lab, col) in enumerate(_MAP_CATEGORIES)
               if k in present]
    bug = bug & ~invalid
    if np.any(bug):
        i, j = np.nonzero(bug)
        (line,) = ax.plot(x[i], y[j], label=BUG_LABEL, gid="bug", **BUG_STYLE)
        handles.append(line)
    ax.set_xlim(cell_edges(x)[[0, -1]])
    ax.set_ylim(cell_edges(y)[[0, -1]])
    legend_outside(ax, handles)
