"""The stability map of a rotor: log decrements of its lowest modes over speed,
:func:`plot_stability_map`.

The map is read by duck typing (this layer is below :mod:`asymdesign.rotor`): anything with the
attributes of :class:`asymdesign.rotor.StabilityMap` (``speeds``, ``log_dec``, optional
``whirl``, ``threshold``, ``name``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ModelError
from .common import EXACT_COLOUR, axis_label, finite_vector, new_axes

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["plot_stability_map"]

_MARKERS = {"forward": ">", "backward": "<", "mixed": "o"}


def plot_stability_map(smap: Any, *, unit: str = "rad/s", min_log_dec: float | None = None,
                       ax: Any = None, title: str | None = None) -> Axes:
    """Log decrement of each of the lowest modes against speed, the threshold speed marked.

    Parameters
    ----------
    smap : StabilityMap
        :func:`asymdesign.rotor.stability_map` (or an object with ``speeds``, ``log_dec`` of
        shape ``(len(speeds), m)``, and optionally ``whirl``, ``threshold``, ``name``).
    unit : str
        Of the speeds.
    min_log_dec : float, optional
        A required log decrement drawn as a dotted line (e.g. ``0.1``).
    ax : matplotlib.axes.Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
        One line per mode index (``gid="mode-<k>"``; markers ``>`` forward, ``<`` backward,
        ``o`` mixed whirl), the line ``log dec = 0`` with the unstable side shaded
        (``gid="unstable"``), and the threshold speed (``gid="threshold"``) when one was found.
    """
    speeds = finite_vector("speeds", getattr(smap, "speeds", None))
    ld = np.asarray(getattr(smap, "log_dec", None), dtype=np.float64)
    if ld.ndim != 2 or ld.shape[0] != speeds.size:
        raise ModelError(f"log_dec must have shape (len(speeds), modes) (got {ld.shape})")
    whirl = getattr(smap, "whirl", None) or ((),) * speeds.size
    ax = new_axes(ax, (6.4, 4.0))
    for k in range(ld.shape[1]):
        y = ld[:, k]
        (line,) = ax.plot(speeds, y, "-", lw=1.2, label=f"mode {k + 1}", gid=f"mode-{k}")
        for kind, marker in _MARKERS.items():
            sel = np.array([len(w) > k and w[k] == kind for w in whirl], dtype=bool)
            if sel.any():
                ax.plot(speeds[sel], y[sel], marker, color=line.get_color(), ms=4,
                        linestyle="none")
    finite = ld[np.isfinite(ld)]
    top = float(finite.max()) if finite.size else 1.0
    bottom = min(float(finite.min()) if finite.size else 0.0, 0.0)
    pad = 0.08 * (top - bottom or 1.0)
    ax.set_ylim(bottom - pad, top + pad)
    ax.axhline(0.0, color="black", lw=0.8)
    ax.axhspan(bottom - pad, 0.0, color=EXACT_COLOUR, alpha=0.08, gid="unstable")
    if min_log_dec is not None:
        ax.axhline(float(min_log_dec), color="gray", ls=":", lw=1.0,
                   label=f"log dec {float(min_log_dec):g}")
    th = getattr(smap, "threshold", None)
    if th is not None and getattr(th, "found", False):
        ax.axvline(th.speed, color=EXACT_COLOUR, ls="--", lw=1.2, gid="threshold",
                   label=f"threshold {th.speed:.6g} {unit}")
    ax.set_xlabel(axis_label("speed", unit))
    ax.set_ylabel("logarithmic decrement")
    ax.legend(fontsize="small", loc="best")
    ax.set_title(title or f"stability map{': ' + smap.name if getattr(smap, 'name', '') else ''}")
    return ax
