"""What every chart shares: criterion styles from the registry, the bug marker, input
validation, sweep-result access, grid cells, legends, and :func:`save`.

Conventions of the charts: :mod:`asymdesign.plot`.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..criteria import METHODS, VERDICTS_BY_STRENGTH, get
from ..errors import ModelError

__all__ = [
    "BUG_LABEL",
    "BUG_STYLE",
    "EXACT_COLOUR",
    "PROOF_COLOUR",
    "VERDICTS",
    "axis_label",
    "categorical_mesh",
    "cell_edges",
    "criterion_style",
    "draw_proved_range",
    "finite_vector",
    "grid_array",
    "legend_outside",
    "legend_patch",
    "method_arrays",
    "monotone_order",
    "new_axes",
    "proved_range",
    "ratio_text",
    "save",
    "sweep_dict",
    "sweep_field",
    "sweep_parameters",
    "verdict_arrays",
    "warn_bug",
]

#: Legend label of points certified by a criterion although the exact abscissa is >= 0. Such a
#: point is a bug in a certificate (both are proven sound); the charts draw it, never hide it.
BUG_LABEL = "CERTIFIED BUT UNSTABLE (bug)"


def criterion_style(method: str) -> tuple[str, str]:
    """(legend label, colour) of a registered criterion."""
    c = get(method)
    return c.short_label, c.color


def ratio_text(method: str) -> str:
    """The ratio formula of a registered criterion, as legend text."""
    return get(method).ratio_text


EXACT_COLOUR = "tab:red"
#: Colour of the band of parameters proved by Lyapunov certificates.
PROOF_COLOUR = "tab:olive"
BUG_STYLE = {"marker": "x", "color": "red", "markersize": 9, "markeredgewidth": 2.2,
             "linestyle": "none", "zorder": 6}
#: Verdict strings of a sweep result, strongest first (plus "invalid" for a failed model).
VERDICTS = VERDICTS_BY_STRENGTH


# ---------------------------------------------------------------------------------------------
# input helpers
# ---------------------------------------------------------------------------------------------
_MISSING = object()


def sweep_field(obj: Any, name: str, default: Any = _MISSING) -> Any:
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


def new_axes(ax: Any, figsize: tuple[float, float]) -> Any:
    """``ax`` itself, or the single axes of a new constrained-layout Figure."""
    if ax is None:
        from matplotlib.figure import Figure

        return Figure(figsize=figsize, layout="constrained").add_subplot()
    if not (hasattr(ax, "plot") and hasattr(ax, "figure")):
        raise ModelError(f"ax must be a matplotlib Axes or None (got {type(ax).__name__})")
    return ax


def axis_label(name: str, unit: str | None) -> str:
    return f"{name} [{unit}]" if unit else str(name)


def finite_vector(name: str, value: Any) -> np.ndarray:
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


def monotone_order(name: str, v: np.ndarray) -> np.ndarray:
    """Index putting ``v`` in increasing order; ``v`` must be strictly monotone."""
    d = np.diff(v)
    if np.all(d > 0):
        return np.arange(v.size)
    if np.all(d < 0):
        return np.arange(v.size)[::-1]
    raise ModelError(f"{name} must be strictly increasing or decreasing (no repeated values)")


def grid_array(name: str, value: Any, shape: tuple[int, ...], dtype: type) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{name} must be an array of shape {shape} ({exc})") from None
    if arr.shape != shape:
        raise ModelError(f"{name} has shape {arr.shape}, but the parameter grid has shape {shape}")
    return arr


def method_arrays(name: str, value: Any, shape: tuple[int, ...], dtype: type,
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
    return {m: grid_array(f"{name}[{m!r}]", value[m], shape, dtype) for m in keep}


def sweep_dict(obj: Any, name: str) -> Any:
    """A per-method dict of a sweep result without the derived ``"best"`` entry (which repeats
    the stronger of the two methods point by point)."""
    value = sweep_field(obj, name)
    if isinstance(value, Mapping):
        return {m: v for m, v in value.items() if m != "best"}
    return value


def verdict_arrays(value: Any, shape: tuple[int, ...],
                    methods: Sequence[str] | None) -> dict[str, np.ndarray]:
    out = method_arrays("verdict", value, shape, object, methods)
    for m, arr in out.items():
        bad = sorted({str(v) for v in arr.ravel()} - set(VERDICTS))
        if bad:
            raise ModelError(f"verdict[{m!r}]: unknown verdict(s) {bad}; expected "
                             f"{', '.join(VERDICTS)}")
        out[m] = arr.astype(str)
    return out


def cell_edges(v: np.ndarray) -> np.ndarray:
    """Edges of the cells around increasing centres ``v`` (halfway; unit width for one point)."""
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def legend_outside(ax: Any, handles: list[Any]) -> None:
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
              fontsize="small", frameon=False)


def legend_patch(colour: str, label: str, hatch: str | None = None) -> Any:
    from matplotlib.patches import Patch

    return Patch(facecolor=colour, edgecolor="0.35" if hatch else "0.6", hatch=hatch,
                 linewidth=0.6, label=label)


# ---------------------------------------------------------------------------------------------
# warnings, sweep axes, categorical cells
# ---------------------------------------------------------------------------------------------
def warn_bug(count: int) -> None:
    """Warn that ``count`` points are certified although exactly unstable (a certificate bug)."""
    warnings.warn(f"{count} point(s) are certified although the exact spectral abscissa is >= 0: "
                  "a certificate is unsound there (drawn as red 'x')", RuntimeWarning,
                  stacklevel=3)


def sweep_parameters(sweep_result: Any, dims: int, who: str) -> tuple[list[str], list[np.ndarray]]:
    names = [str(p) for p in sweep_field(sweep_result, "parameters")]
    axes = [np.asarray(a, dtype=float) for a in sweep_field(sweep_result, "axes")]
    if len(names) != len(axes):
        raise ModelError(f"sweep result has {len(names)} parameter names but {len(axes)} axes")
    if len(axes) != dims:
        raise ModelError(f"{who} needs a {dims}-parameter sweep (got {len(axes)} parameter(s): "
                         f"{', '.join(names) or 'none'})")
    return names, axes


def categorical_mesh(ax: Any, x: np.ndarray, y: np.ndarray, codes: np.ndarray,
                     colours: Sequence[str], gid: str) -> Any:
    """``pcolormesh`` of integer ``codes`` (shape (len(x), len(y))) with one colour per code."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

    cmap = ListedColormap(list(colours))
    norm = BoundaryNorm(np.arange(len(colours) + 1) - 0.5, len(colours))
    mesh = ax.pcolormesh(cell_edges(x), cell_edges(y), codes.T, cmap=cmap, norm=norm,
                         shading="flat", gid=gid)
    return mesh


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
# proved ranges
# ---------------------------------------------------------------------------------------------
def proved_range(proved: Any) -> tuple[float, float] | None:
    """``(lo, proved_upto)`` of a proof over an interval, or ``None``.

    Parameters
    ----------
    proved : IntervalProof, StabilityBoundary, pair of float or None
        An object with ``lo`` and ``proved_upto`` (``asymdesign.proofs.IntervalProof``), one
        with a ``proved`` attribute holding such an object (``StabilityBoundary``), or
        ``(lo, hi)``. ``None``, or a proof that proved nothing, gives ``None``.

    Raises
    ------
    ModelError
        For anything else, or a pair with ``hi < lo`` or non-finite ends.
    """
    if proved is None:
        return None
    if hasattr(proved, "proved") and not hasattr(proved, "proved_upto"):
        return proved_range(proved.proved)
    if hasattr(proved, "proved_upto") and hasattr(proved, "lo"):
        if proved.proved_upto is None:
            return None
        pair: Any = (proved.lo, proved.proved_upto)
    else:
        pair = proved
    try:
        lo, hi = (float(v) for v in pair)
    except (TypeError, ValueError):
        raise ModelError(f"proved must be an IntervalProof, a StabilityBoundary or a (lo, hi) "
                         f"pair (got {type(proved).__name__})") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        raise ModelError(f"proved: need finite lo <= hi (got {lo}, {hi})")
    return lo, hi


def draw_proved_range(ax: Any, proved: Any, parameter: str) -> Any:
    """Shade the proved range of ``proved`` (:func:`proved_range`) on ``ax``: a vertical band
    with ``gid`` ``"proved-range"``, labelled ``"Lyapunov proof: parameter in [lo, hi]"``.

    Returns
    -------
    matplotlib artist or None
        The band (``None`` when nothing is proved). A proof of the start point alone is drawn
        as a line.
    """
    span = proved_range(proved)
    if span is None:
        return None
    lo, hi = span
    label = f"Lyapunov proof: {parameter} in [{lo:.4g}, {hi:.6g}]"
    if hi == lo:
        return ax.axvline(lo, color=PROOF_COLOUR, lw=3.0, alpha=0.5, gid="proved-range",
                          label=label, zorder=0)
    return ax.axvspan(lo, hi, color=PROOF_COLOUR, alpha=0.15, lw=0, gid="proved-range",
                      label=label, zorder=0)
