"""Charts (matplotlib, without pyplot: no display or global state is needed).

* :func:`plot_margin` / :func:`plot_sweep_margin`: the relative margin ``1 - ratio`` of each
  certificate against one parameter, with the criterion boundaries and the exact boundary
  (and, given ``proved=``, the range proved by Lyapunov certificates, shaded).
* :func:`plot_boundary`: a ``StabilityBoundary`` (:func:`asymdesign.stability_boundary`): the
  spectral abscissa, each criterion's refined limit, the exact crossing and the proved range.
* :func:`plot_stability_chart` / :func:`plot_sweep_stability_chart`: certified and exactly stable
  regions over two parameters, the gap between them hatched.
* :func:`plot_eigenvalue_loci`: eigenvalues in the complex plane as a parameter varies.
* :func:`plot_hierarchy`: which method certifies what (bands over one parameter, or a categorical
  map over two).
* :func:`plot_wedge_margins` / :func:`wedge_margins`: the wedge grasp study
  (:func:`asymdesign.grasp.wedge.wedge_study`); :func:`plot_wedge` is its deprecated alias that
  returns the Figure.
* :func:`plot_stability_map`: log decrements of a rotor's lowest modes over speed, the threshold
  speed marked (:func:`asymdesign.rotor.stability_map`).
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

The charts live in one module each (:mod:`~asymdesign.plot.margin`,
:mod:`~asymdesign.plot.stability`, :mod:`~asymdesign.plot.loci`,
:mod:`~asymdesign.plot.hierarchy`, :mod:`~asymdesign.plot.wedge`) on the shared helpers of
:mod:`~asymdesign.plot.common`; every public name is importable from ``asymdesign.plot``.
"""

from .common import BUG_LABEL, VERDICTS, save
from .hierarchy import plot_hierarchy
from .loci import plot_eigenvalue_loci
from .margin import boundary_positions, plot_boundary, plot_margin, plot_sweep_margin
from .rotor import plot_stability_map
from .stability import plot_stability_chart, plot_sweep_stability_chart
from .wedge import plot_wedge, plot_wedge_margins, wedge_margins

__all__ = [
    "BUG_LABEL",
    "VERDICTS",
    "boundary_positions",
    "plot_boundary",
    "plot_eigenvalue_loci",
    "plot_hierarchy",
    "plot_margin",
    "plot_stability_chart",
    "plot_stability_map",
    "plot_sweep_margin",
    "plot_sweep_stability_chart",
    "plot_wedge",
    "plot_wedge_margins",
    "save",
    "wedge_margins",
]
