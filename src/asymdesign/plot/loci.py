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
def _one_parameter(family: Any) -> tuple[Callable[[float], System], str] | None:
    """``(t -> System, parameter name)`` of a one-parameter ``ParametricSystem`` or
    ``AffineFamily`` (duck typed); ``None`` for anything else; ``ModelError`` for several
    parameters (naming them)."""
    at = getattr(family, "at", None)
    if not callable(at):
        return None
    kind = type(family).__name__
    params = getattr(family, "params", None)  # ParametricSystem: SymPy symbols
    names = ([str(getattr(q, "name", q)) for q in params] if params is not None
             else list(getattr(family, "names", ())) if hasattr(family, "dim") else None)
    if names is None:
        return None
    if len(names) != 1:
        if not names:
            raise ModelError(f"plot_eigenvalue_loci: the {kind} has no parameter to vary")
        how = ("family.subs({" + ", ".join(f"{n!r}: value" for n in names[1:]) + "})"
               if params is not None else "a family of one variable")
        raise ModelError(f"plot_eigenvalue_loci: the {kind} has {len(names)} parameters "
                         f"({', '.join(names)}); the loci vary one: fix the others first "
                         f"(e.g. {how})")
    return (lambda t: at([t])), names[0]


def plot_eigenvalue_loci(
    systems_or_callable: Any,
    values: Any,
    *,
    parameter: str | None = None,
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
    systems_or_callable : callable, ParametricSystem, AffineFamily or sequence of System
        The family: ``t -> System`` evaluated at each value, a one-parameter
        :class:`~asymdesign.symbolic.ParametricSystem` or
        :class:`~asymdesign.design.family.AffineFamily` of one variable (evaluated through
        ``at``), or one System per value.
    values : array_like, shape (N,)
        Parameter values (finite; any order).
    parameter, unit : str
        Colour bar label ``parameter [unit]``; ``parameter`` defaults to the family's parameter
        name (a ParametricSystem, an AffineFamily), else ``"s"``.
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
        family that fails at some value (the message names the value), a ParametricSystem or
        AffineFamily with several parameters (the message names them: fix all but one), an
        object that is none of these, or an unknown ``method``.
    """
    if method not in ("pencil", "whitened"):
        raise ModelError(f"method must be 'pencil' or 'whitened' (got {method!r})")
    v = finite_vector("values", values)
    family = _one_parameter(systems_or_callable)
    if family is not None:
        make, name = family
        parameter = name if parameter is None else parameter
    elif callable(systems_or_callable):
        make = systems_or_callable
    else:
        make = None
    parameter = "s" if parameter is None else parameter
    if make is not None:
        systems = []
        for t in v:
            try:
                s = make(float(t))
            except (ModelError, TypeError, ValueError) as exc:
                raise ModelError(f"the family failed at {parameter} = {float(t):g}: "
                                 f"{exc}") from None
            systems.append(s)
    else:
        if isinstance(systems_or_callable, System | str) or \
                not isinstance(systems_or_callable, Sequence | np.ndarray):
            raise ModelError(
                "plot_eigenvalue_loci: systems_or_callable must be a callable t -> System, a "
                "one-parameter ParametricSystem or AffineFamily, or a sequence of Systems (got "
                f"a {type(systems_or_callable).__name__})")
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
