"""Eigenvalues in the complex plane as a parameter varies: :func:`plot_eigenvalue_loci`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ModelError
from ..exact import eigenvalues
from ..system import System
from .common import (
    EXACT_COLOUR,
    axis_label,
    finite_vector,
    new_axes,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "plot_eigenvalue_loci",
]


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
    v = finite_vector("values", values)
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
    ax = new_axes(ax, (7.0, 5.0))
    sc = ax.scatter(lam.real, lam.imag, c=par, cmap=cmap, s=14, zorder=3,
                    label=f"eigenvalues (colour: {parameter})", gid="eigenvalues")
    ax.figure.colorbar(sc, ax=ax, label=axis_label(parameter, unit))
    if v.size > 1:
        for k, marker, word in ((int(np.argmin(v)), "o", "smallest"),
                                (int(np.argmax(v)), "s", "largest")):
            ax.plot(eig[k].real, eig[k].imag, marker=marker, ls="none", mfc="none", mec="black",
                    ms=8, zorder=4, label=f"{word} {parameter} = {float(v[k]):.4g}")
    lo, hi = float(lam.real.min()), float(lam.real.max())
    span = max(hi - lo, abs(lo), abs(hi), 1e-12)
    left, right = min(lo, 0.0) - 0.08 * span, max(hi, 0.0) + 0.08 * span
    ax.set_xlim(left, right)
    ax.axvspan(0.0, right, color=EXACT_COLOUR, alpha=0.07, lw=0,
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
