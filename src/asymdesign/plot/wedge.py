"""The wedge grasp study (:func:`asymdesign.grasp.wedge.wedge_study`): :func:`wedge_margins`,
:func:`plot_wedge_margins` and its deprecated alias :func:`plot_wedge`, which returns the
Figure.
"""

from __future__ import annotations

import math
import os
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np

from ..criteria import criteria

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "plot_wedge",
    "plot_wedge_margins",
    "wedge_margins",
]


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
        inside the range) and the friction limit ``atan(mu)``. When the study's range ends at a
        requested ``phi_max`` before the wedge's own limit, a limit beyond it is named in the
        legend ("beyond phi-max") but not drawn, and a criterion certified on the whole range
        is labelled "clipped at phi-max".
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
    phi_max = getattr(study, "phi_max", None)
    clipped = phi_max is not None and phi_max < getattr(study, "phi_limit", phi_max)
    reached = getattr(study, "reached_max", {})
    for key, label, colour, style in _LIMITS:
        value = getattr(study, key, None)
        if value is None or not math.isfinite(value):
            continue
        d = math.degrees(value)
        if clipped and value > phi_max:  # outside the examined range: named, not drawn
            ax.plot([], [], color=colour, ls=style, lw=1.2,
                    label=f"{label} {d:.2f} deg (beyond phi-max)")
            continue
        note = (" (clipped at phi-max: limit beyond)"
                if clipped and reached.get(key.removeprefix("phi_"), False) else "")
        ax.axvline(d, color=colour, ls=style, lw=1.2, label=f"{label} {d:.2f} deg{note}")
    if getattr(study, "phi_exact", None) is None:
        if getattr(study, "stable_to_friction_limit", False):
            ax.plot([], [], " ", label="exact: stable up to the friction limit")
        elif clipped and getattr(study, "stable_to_phi_max", False):
            ax.plot([], [], " ", label=f"exact: stable up to phi-max "
                                       f"{math.degrees(phi_max):.2f} deg")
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
