"""Charts of ``asymdesign.plot`` (headless, Agg): artists, positions taken from the data, files."""

from __future__ import annotations

import itertools
import warnings
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.optimize import brentq

from asymdesign import METHODS, ModelError, System, certify, eigenvalues, spectral_abscissa
from asymdesign.examples import two_dof
from asymdesign.plot import (
    BUG_LABEL,
    boundary_positions,
    plot_eigenvalue_loci,
    plot_hierarchy,
    plot_margin,
    plot_stability_chart,
    plot_sweep_margin,
    plot_sweep_stability_chart,
    save,
)

pytest.importorskip("matplotlib")


# ---------------------------------------------------------------------------------------------
# a stand-in for asymdesign.sweep.SweepResult: per-point certify + spectral_abscissa
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StandInSweep:
    parameters: tuple[str, ...]
    axes: tuple[np.ndarray, ...]
    shape: tuple[int, ...]
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    gamma_d: np.ndarray
    ratio: dict
    margin: dict
    certified: dict
    verdict: dict
    abscissa: np.ndarray | None


def stand_in_sweep(parameters, axes, family) -> StandInSweep:
    axes = tuple(np.asarray(a, dtype=float) for a in axes)
    shape = tuple(a.size for a in axes)
    figs = {k: np.empty(shape) for k in ("alpha", "beta", "gamma", "gamma_d", "abscissa")}
    ratio = {m: np.empty(shape) for m in METHODS}
    margin = {m: np.empty(shape) for m in METHODS}
    certified = {m: np.empty(shape, bool) for m in METHODS}
    verdict = {m: np.empty(shape, dtype=object) for m in METHODS}
    for idx in itertools.product(*(range(n) for n in shape)):
        system = family(*(float(a[i]) for a, i in zip(axes, idx, strict=True)))
        for m in METHODS:
            c = certify(system, m)
            ratio[m][idx], margin[m][idx] = c.ratio, c.margin
            certified[m][idx], verdict[m][idx] = c.certified, c.verdict
        for k in ("alpha", "beta", "gamma", "gamma_d"):
            figs[k][idx] = getattr(c, k)
        figs["abscissa"][idx] = spectral_abscissa(system)
    return StandInSweep(tuple(parameters), axes, shape, figs["alpha"], figs["beta"],
                        figs["gamma"], figs["gamma_d"], ratio, margin, certified,
                        {m: v.astype(str) for m, v in verdict.items()}, figs["abscissa"])


def damped_two_dof(t: float, d: float) -> System:
    """``two_dof(t)`` with the damping scaled by ``d``."""
    s = two_dof(t)
    return System(s.M, d * np.asarray(s.Kd), s.Kp)


@pytest.fixture(scope="module")
def sweep1() -> StandInSweep:
    return stand_in_sweep(["t"], [np.linspace(0.0, 2.0, 41)], two_dof)


@pytest.fixture(scope="module")
def sweep2() -> StandInSweep:
    return stand_in_sweep(["t", "d"], [np.linspace(0.0, 3.0, 16), np.linspace(0.3, 3.0, 12)],
                          damped_two_dof)


# ---------------------------------------------------------------------------------------------
# helpers reading artists back
# ---------------------------------------------------------------------------------------------
def legend_labels(ax) -> list[str]:
    legend = ax.get_legend()
    assert legend is not None
    return [t.get_text() for t in legend.get_texts()]


def vlines(ax, gid: str) -> list[float]:
    out = []
    for line in ax.get_lines():
        if line.get_gid() == gid:
            x = np.asarray(line.get_xdata(), dtype=float)
            assert x.size == 2 and x[0] == x[1]
            out.append(float(x[0]))
    return out


def first_change(v: np.ndarray, inside: np.ndarray, score: np.ndarray) -> float:
    """Independent reference: first k with inside[k] != inside[0], linear zero of score."""
    k = int(np.nonzero(inside != inside[0])[0][0])
    s0, s1 = score[k - 1], score[k]
    return float(v[k - 1] + (v[k] - v[k - 1]) * s0 / (s0 - s1))


def exact_t(d: float) -> float:
    return brentq(lambda t: spectral_abscissa(damped_two_dof(t, d)), 0.5, 3.0, xtol=1e-12)


# ---------------------------------------------------------------------------------------------
# boundary_positions
# ---------------------------------------------------------------------------------------------
def test_boundary_positions_interpolates_and_reports_direction():
    v = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    inside = np.array([True, True, False, False, True])
    score = np.array([1.0, 0.25, -0.75, -0.5, 0.5])
    assert boundary_positions(v, inside, score) == [(1.25, "lost"), (3.5, "gained")]
    # without a score (or with an infinite one) the first grid value of the new state
    assert boundary_positions(v, inside) == [(2.0, "lost"), (4.0, "gained")]
    score_inf = np.array([1.0, 0.25, -np.inf, -0.5, 0.5])
    assert boundary_positions(v, inside, score_inf)[0] == (2.0, "lost")
    # pairs touching an invalid point are skipped
    valid = np.array([True, True, False, True, True])
    assert boundary_positions(v, inside, score, valid) == [(3.5, "gained")]
    assert boundary_positions(v, np.ones(5, bool)) == []


def test_boundary_positions_bad_input():
    with pytest.raises(ModelError, match="increasing"):
        boundary_positions([0.0, 2.0, 1.0], [True, False, False])
    with pytest.raises(ModelError, match="inside has shape"):
        boundary_positions([0.0, 1.0], [True, False, False])


# ---------------------------------------------------------------------------------------------
# plot_margin
# ---------------------------------------------------------------------------------------------
def test_plot_margin_from_arrays(sweep1):
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    (v,) = sweep1.axes
    ax = plot_margin(v, sweep1.ratio, abscissa=sweep1.abscissa, certified=sweep1.certified,
                     parameter="t", unit="N/m")
    assert isinstance(ax, Axes) and isinstance(ax.figure, Figure)
    assert ax.get_xlabel() == "t [N/m]"
    assert "1 - ratio" in ax.get_ylabel()
    labels = legend_labels(ax)
    for text in ("Theorem 1: 1 - gamma / (beta sqrt(alpha))",
                 "damping-weighted: 1 - gamma_d / sqrt(alpha)",
                 "margin = 0 (certification threshold)"):
        assert text in labels
    # the curves are 1 - ratio
    curves = {ln.get_gid(): ln for ln in ax.get_lines()}
    for m in METHODS:
        np.testing.assert_allclose(curves[f"curve-{m}"].get_ydata(), 1.0 - sweep1.ratio[m])
    assert list(curves["threshold"].get_ydata()) == [0.0, 0.0]
    # one boundary per method, where the data stop certifying, and the exact one
    for m in METHODS:
        (x,) = vlines(ax, f"boundary-{m}")
        assert x == pytest.approx(first_change(v, sweep1.certified[m], 1.0 - sweep1.ratio[m]),
                                  rel=1e-12)
        k = int(np.argmin(sweep1.certified[m]))
        assert v[k - 1] <= x <= v[k] and sweep1.certified[m][k - 1]
        assert any(lab.startswith(("Theorem 1 stops", "damping-weighted stops"))
                   and f"~ {x:.4g} (grid)" in lab for lab in labels)
    (x_exact,) = vlines(ax, "boundary-exact")
    stable = sweep1.abscissa < 0
    assert x_exact == pytest.approx(first_change(v, stable, -sweep1.abscissa), rel=1e-12)
    # ... and within one grid step of the refined boundaries (docs/theory.md, "Exact references")
    h = v[1] - v[0]
    assert abs(x_exact - 1.4715764302551817) < h
    assert abs(vlines(ax, "boundary-shapiro")[0] - 0.1800840453244746) < h
    assert abs(vlines(ax, "boundary-damping_weighted")[0] - 0.32144576665014035) < h
    assert f"exact: loses stability at t ~ {x_exact:.4g} (grid)" in labels
    assert BUG_LABEL not in labels


def test_plot_sweep_margin_labels_the_refined_boundary(sweep1):
    """Issue 18: the legend said 'loses stability at s = 1.471' (a grid interpolation) beside the
    report's refined 1.4715764; with the StabilityBoundary it gives the refined values."""
    from asymdesign import stability_boundary

    (v,) = sweep1.axes
    b = stability_boundary(two_dof, float(v[0]), float(v[-1]), n_grid=v.size, xtol=1e-10,
                           proof=False)
    ax = plot_sweep_margin(sweep1, boundary=b, unit="N/m")
    labels = legend_labels(ax)
    assert f"exact: loses stability at t = {b.exact.t:.8g}" in labels
    assert f"{b.exact.t:.8g}" == "1.4715764"
    (x_exact,) = vlines(ax, "boundary-exact")
    assert x_exact == b.exact.t
    for m, text in (("shapiro", "Theorem 1"), ("damping_weighted", "damping-weighted")):
        (x,) = vlines(ax, f"boundary-{m}")
        assert x == b.criteria[m].t
        assert f"{text} stops certifying at t = {b.criteria[m].t:.8g}" in labels
    assert not any("(grid)" in lab for lab in labels)


def test_plot_margin_ratio_quantity_and_default_verdicts(sweep1):
    (v,) = sweep1.axes
    ax = plot_margin(v, sweep1.ratio, quantity="ratio")
    assert ax.get_xlabel() == "s"  # default parameter name, no unit
    assert "ratio" in ax.get_ylabel()
    threshold = [ln for ln in ax.get_lines() if ln.get_gid() == "threshold"]
    assert list(threshold[0].get_ydata()) == [1.0, 1.0]
    # certified defaults to ratio < 1: same crossing as the margin's linear zero
    for m in METHODS:
        (x,) = vlines(ax, f"boundary-{m}")
        assert x == pytest.approx(first_change(v, sweep1.ratio[m] < 1, 1 - sweep1.ratio[m]))
    assert vlines(ax, "boundary-exact") == []  # no abscissa given
    assert "ratio = 1 (certification threshold)" in legend_labels(ax)


def test_plot_margin_states_without_boundary_and_into_given_axes():
    from matplotlib.figure import Figure

    v = np.linspace(0.0, 1.0, 5)
    fig = Figure()
    given = fig.add_subplot()
    ax = plot_margin(v[::-1], {"shapiro": np.full(5, 0.5), "damping_weighted": np.full(5, 2.0)},
                     abscissa=np.full(5, -0.1), ax=given)
    assert ax is given
    labels = legend_labels(ax)
    assert "Theorem 1: certifies on the whole range" in labels
    assert "damping-weighted: certifies nowhere" in labels
    assert "exact: stable on the whole range" in labels
    assert vlines(ax, "boundary-shapiro") == [] and vlines(ax, "boundary-exact") == []


def test_plot_margin_gaps_for_not_applicable_points():
    v = np.linspace(0.0, 1.0, 4)
    ratio = np.array([0.5, 0.9, np.inf, np.inf])
    ax = plot_margin(v, {"shapiro": ratio})
    (curve,) = [ln for ln in ax.get_lines() if ln.get_gid() == "curve-shapiro"]
    y = np.asarray(curve.get_ydata(), dtype=float)
    assert np.isnan(y[2:]).all() and y[0] == pytest.approx(0.5)
    # boundary at the first not-applicable point (the margin is -inf there)
    assert vlines(ax, "boundary-shapiro") == [pytest.approx(v[2])]


def test_plot_margin_marks_certified_but_unstable():
    v = np.linspace(0.0, 1.0, 5)
    sa = np.array([-1.0, -1.0, 0.2, 0.3, 0.4])
    with pytest.warns(RuntimeWarning, match="certified although"):
        ax = plot_margin(v, {"shapiro": np.array([0.1, 0.2, 0.3, 2.0, 3.0])}, abscissa=sa)
    assert BUG_LABEL in legend_labels(ax)
    (bug,) = [ln for ln in ax.get_lines() if ln.get_label() == BUG_LABEL]
    assert list(bug.get_xdata()) == [v[2]] and bug.get_marker() == "x"


def test_plot_margin_bad_inputs(sweep1):
    (v,) = sweep1.axes
    with pytest.raises(ModelError, match=r"ratios\['shapiro'\] has shape"):
        plot_margin(v[:-1], sweep1.ratio)
    with pytest.raises(ModelError, match="unknown method 'best'"):
        plot_margin(v, {"best": sweep1.ratio["shapiro"]})
    with pytest.raises(ModelError, match="ratios must be a non-empty dict"):
        plot_margin(v, sweep1.ratio["shapiro"])
    with pytest.raises(ModelError, match="abscissa has shape"):
        plot_margin(v, sweep1.ratio, abscissa=sweep1.abscissa[:3])
    with pytest.raises(ModelError, match="values must be strictly"):
        plot_margin(np.r_[v[:3], v[1]], {m: r[:4] for m, r in sweep1.ratio.items()})
    with pytest.raises(ModelError, match="quantity"):
        plot_margin(v, sweep1.ratio, quantity="percent")
    with pytest.raises(ModelError, match="certified has methods"):
        plot_margin(v, sweep1.ratio, certified={"shapiro": sweep1.certified["shapiro"]})
    with pytest.raises(ModelError, match="values contains NaN"):
        plot_margin(np.r_[np.nan, v[1:]], sweep1.ratio)
    with pytest.raises(ModelError, match="ax must be a matplotlib Axes"):
        plot_margin(v, sweep1.ratio, ax="axes")


def test_plot_sweep_margin_matches_arrays(sweep1, sweep2):
    ax = plot_sweep_margin(sweep1, unit="N/m", methods=["damping_weighted"])
    assert ax.get_xlabel() == "t [N/m]"
    (v,) = sweep1.axes
    m = "damping_weighted"
    assert vlines(ax, f"boundary-{m}") == [pytest.approx(
        first_change(v, sweep1.certified[m], 1 - sweep1.ratio[m]))]
    assert vlines(ax, "boundary-shapiro") == []  # not selected
    assert len(vlines(ax, "boundary-exact")) == 1
    with pytest.raises(ModelError, match="1-parameter sweep"):
        plot_sweep_margin(sweep2)
    with pytest.raises(ModelError, match="unknown method"):
        plot_sweep_margin(sweep1, methods=["exact"])
    with pytest.raises(ModelError, match="has no 'ratio'"):
        plot_sweep_margin({"parameters": ("t",), "axes": (v,)})


# ---------------------------------------------------------------------------------------------
# stability chart
# ---------------------------------------------------------------------------------------------
def _chart_parts(ax):
    from matplotlib.collections import PolyCollection, QuadMesh
    from matplotlib.contour import ContourSet

    meshes = [c for c in ax.collections if isinstance(c, QuadMesh)]
    hatched = [c for c in ax.collections
               if isinstance(c, PolyCollection) and c.get_gid() == "gap-hatch"]
    contours = [c for c in ax.collections if isinstance(c, ContourSet)]
    return meshes, hatched, contours


def test_stability_chart_regions_and_boundaries(sweep2):
    x, y = sweep2.axes
    stable = sweep2.abscissa < 0
    ax = plot_stability_chart(x, y, sweep2.certified, stable, abscissa=sweep2.abscissa,
                              ratios=sweep2.ratio, parameters=("t", "d"), units=("N/m", None))
    assert ax.get_xlabel() == "t [N/m]" and ax.get_ylabel() == "d"
    labels = legend_labels(ax)
    for text in ("certified (Theorem 1 / damping-weighted)", "stable, not certified",
                 "exactly unstable", "Theorem 1 boundary", "damping-weighted boundary",
                 "exact boundary (abscissa = 0)"):
        assert text in labels
    assert BUG_LABEL not in labels
    meshes, hatched, contours = _chart_parts(ax)
    # region codes: 0 unstable, 1 stable not certified, 2 certified (cells in "ij" order -> .T)
    any_cert = sweep2.certified["shapiro"] | sweep2.certified["damping_weighted"]
    expected = np.where(any_cert, 2, np.where(stable, 1, 0))
    (mesh,) = meshes
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(y.size, x.size),
                                  expected.T)
    # the gap is hatched, one rectangle per stable-but-not-certified cell
    (hatch,) = hatched
    assert hatch.get_hatch() == "//"
    gap = stable & ~any_cert
    assert gap.sum() > 10 and len(hatch.get_paths()) == gap.sum()
    # three boundary contours; the exact one lies on the exact boundary (within a grid cell)
    assert len(contours) == 3
    exact_cs = contours[-1]
    verts = np.concatenate([p.vertices for p in exact_cs.get_paths()])
    assert verts.shape[0] > 5
    h = x[1] - x[0]
    for t0, d0 in verts[:: max(1, verts.shape[0] // 6)]:
        assert abs(t0 - exact_t(d0)) < h


def test_stability_chart_boolean_contours_and_defaults(sweep2):
    x, y = sweep2.axes
    # stable derived from the abscissa; criterion contours from the booleans
    ax = plot_stability_chart(x[::-1], y, {m: c[::-1] for m, c in sweep2.certified.items()},
                              abscissa=sweep2.abscissa[::-1])
    assert ax.get_xlabel() == "x" and ax.get_ylabel() == "y"
    meshes, _, contours = _chart_parts(ax)
    assert len(contours) == 3
    # reversed input is drawn in increasing order: same cells as the forward chart
    any_cert = sweep2.certified["shapiro"] | sweep2.certified["damping_weighted"]
    expected = np.where(any_cert, 2, np.where(sweep2.abscissa < 0, 1, 0))
    np.testing.assert_array_equal(
        np.asarray(meshes[0].get_array()).reshape(y.size, x.size), expected.T)


def test_stability_chart_shows_certified_but_unstable(sweep2):
    x, y = sweep2.axes
    cert = {m: c.copy() for m, c in sweep2.certified.items()}
    i, j = 14, 3  # an unstable point
    assert sweep2.abscissa[i, j] > 0
    cert["shapiro"][i, j] = True
    with pytest.warns(RuntimeWarning, match="1 point"):
        ax = plot_stability_chart(x, y, cert, sweep2.abscissa < 0)
    assert BUG_LABEL in legend_labels(ax)
    (bug,) = [ln for ln in ax.get_lines() if ln.get_gid() == "bug"]
    assert list(bug.get_xdata()) == [x[i]] and list(bug.get_ydata()) == [y[j]]
    assert bug.get_marker() == "x"


def test_stability_chart_bad_inputs(sweep2):
    x, y = sweep2.axes
    stable = sweep2.abscissa < 0
    with pytest.raises(ModelError, match=r"certified\['shapiro'\] has shape"):
        plot_stability_chart(x, y[:-1], sweep2.certified, stable)
    with pytest.raises(ModelError, match="stable has shape"):
        plot_stability_chart(x, y, sweep2.certified, stable.T)
    with pytest.raises(ModelError, match="unknown method 'lyapunov'"):
        plot_stability_chart(x, y, {"lyapunov": stable}, stable)
    with pytest.raises(ModelError, match="needs stable or abscissa"):
        plot_stability_chart(x, y, sweep2.certified)
    with pytest.raises(ModelError, match="y must be strictly"):
        plot_stability_chart(x, np.zeros(y.size), sweep2.certified, stable)
    with pytest.raises(ModelError, match="ratios has no entry"):
        plot_stability_chart(x, y, sweep2.certified, stable,
                             ratios={"shapiro": sweep2.ratio["shapiro"]})


def test_sweep_stability_chart(sweep1, sweep2):
    from dataclasses import replace

    ax = plot_sweep_stability_chart(sweep2, units=("N/m", "-"))
    assert ax.get_xlabel() == "t [N/m]" and ax.get_ylabel() == "d [-]"
    assert "stable, not certified" in legend_labels(ax)
    # an invalid point is grey and named
    verdict = {m: v.copy() for m, v in sweep2.verdict.items()}
    verdict["shapiro"][0, 0] = "invalid"
    ax = plot_sweep_stability_chart(replace(sweep2, verdict=verdict), methods=["shapiro"])
    assert "invalid model" in legend_labels(ax)
    assert "certified (Theorem 1)" in legend_labels(ax)
    with pytest.raises(ModelError, match="2-parameter sweep"):
        plot_sweep_stability_chart(sweep1)
    with pytest.raises(ModelError, match="no exact abscissa"):
        plot_sweep_stability_chart(replace(sweep2, abscissa=None))
    verdict["shapiro"][0, 1] = "maybe"
    with pytest.raises(ModelError, match="unknown verdict"):
        plot_sweep_stability_chart(replace(sweep2, verdict=verdict))


# ---------------------------------------------------------------------------------------------
# eigenvalue loci
# ---------------------------------------------------------------------------------------------
def test_eigenvalue_loci_from_callable():
    from matplotlib.collections import PathCollection

    values = np.linspace(0.0, 2.0, 11)
    ax = plot_eigenvalue_loci(two_dof, values, parameter="t", unit="N/m")
    (sc,) = [c for c in ax.collections if isinstance(c, PathCollection)]
    assert sc.get_gid() == "eigenvalues"
    expected = np.concatenate([eigenvalues(two_dof(float(t))) for t in values])
    offsets = np.asarray(sc.get_offsets())
    np.testing.assert_allclose(offsets[:, 0], expected.real)
    np.testing.assert_allclose(offsets[:, 1], expected.imag)
    np.testing.assert_array_equal(sc.get_array(), np.repeat(values, 4))
    # colour bar labelled with the parameter, on its own axes
    assert sc.colorbar is not None
    assert sc.colorbar.ax.get_ylabel() == "t [N/m]"
    assert len(ax.figure.axes) == 2
    assert vlines(ax, "imaginary-axis") == [0.0]
    assert ax.get_xlabel() == "Re(lambda) [1/s]" and ax.get_ylabel() == "Im(lambda) [1/s]"
    labels = legend_labels(ax)
    for text in ("eigenvalues (colour: t)", "imaginary axis", "smallest t = 0",
                 "largest t = 2", "unstable half plane Re > 0"):
        assert text in labels
    # the loci cross into the right half plane: it is inside the view
    assert ax.get_xlim()[1] > expected.real.max() > 0


def test_eigenvalue_loci_from_sequence_and_bad_inputs():
    values = [0.5, 1.0]
    systems = [two_dof(t) for t in values]
    ax = plot_eigenvalue_loci(systems, values, eigenvalue_unit=None)
    assert ax.get_xlabel() == "Re(lambda)"
    with pytest.raises(ModelError, match="2 systems but values has 3"):
        plot_eigenvalue_loci(systems, [0.5, 1.0, 1.5])
    with pytest.raises(ModelError, match="is a ndarray, not an asymdesign System"):
        plot_eigenvalue_loci([systems[0], np.eye(2)], values)

    def broken(t: float) -> System:
        return System(np.eye(2), -t * np.eye(2), np.eye(2))

    with pytest.raises(ModelError, match=r"the family failed at s = 0.5: Kd"):
        plot_eigenvalue_loci(broken, values)
    with pytest.raises(ModelError, match="values must be a non-empty"):
        plot_eigenvalue_loci(two_dof, [])
    with pytest.raises(ModelError, match="method must be 'pencil' or 'whitened'"):
        plot_eigenvalue_loci(two_dof, values, method="qz")


def test_eigenvalue_loci_of_every_family_type():
    """Issue 18: a ParametricSystem raised a raw TypeError ('not iterable')."""
    import sympy as sp

    from asymdesign.design.family import AffineFamily
    from asymdesign.examples import TWO_DOF_KD, TWO_DOF_KS, TWO_DOF_M
    from asymdesign.symbolic import ParametricSystem

    values = [0.0, 0.8, 1.6]
    expected = np.concatenate([eigenvalues(two_dof(t)) for t in values])

    def drawn(ax) -> np.ndarray:
        (sc,) = [c for c in ax.collections if c.get_gid() == "eigenvalues"]
        xy = np.asarray(sc.get_offsets())
        return np.sort_complex(xy[:, 0] + 1j * xy[:, 1])

    s = sp.Symbol("s", real=True)
    R = sp.Rational
    ps = ParametricSystem(TWO_DOF_M.tolist(), [[R(2, 5), R(1, 10)], [R(1, 10), R(3, 10)]],
                          [[3, s - R(1, 2)], [-s - R(1, 2), 2]], [s])
    fam = AffineFamily(TWO_DOF_M, TWO_DOF_KD, TWO_DOF_KS, [np.array([[0.0, 1.0], [-1.0, 0.0]])],
                       names=["t"])
    for family, name in ((ps, "s"), (fam, "t"), (two_dof, "s")):
        ax = plot_eigenvalue_loci(family, values)
        np.testing.assert_allclose(drawn(ax), np.sort_complex(expected), rtol=1e-9, atol=1e-12)
        assert ax.collections[0].colorbar.ax.get_ylabel() == name
    k = sp.Symbol("k", real=True)
    two = ParametricSystem(TWO_DOF_M.tolist(), [[1, 0], [0, 1]], [[3 + k, s], [-s, 2]], [s, k])
    with pytest.raises(ModelError, match=r"2 parameters \(s, k\).*fix the others.*'k'"):
        plot_eigenvalue_loci(two, values)
    fam2 = AffineFamily(TWO_DOF_M, TWO_DOF_KD, TWO_DOF_KS, [np.eye(2), np.eye(2)])
    with pytest.raises(ModelError, match=r"2 parameters \(x0, x1\)"):
        plot_eigenvalue_loci(fam2, values)
    with pytest.raises(ModelError, match=r"must be a callable t -> System.*got a int"):
        plot_eigenvalue_loci(3, values)
    with pytest.raises(ModelError, match="got a System"):
        plot_eigenvalue_loci(two_dof(0.5), values)


# ---------------------------------------------------------------------------------------------
# hierarchy
# ---------------------------------------------------------------------------------------------
def test_hierarchy_bands_1d(sweep1):
    from matplotlib.collections import QuadMesh

    ax = plot_hierarchy(sweep1, units=["N/m"])
    assert ax.get_xlabel() == "t [N/m]"
    ticks = [t.get_text() for t in ax.get_yticklabels()]
    assert ticks == ["exact (abscissa < 0)", "damping-weighted", "Theorem 1"]  # bottom to top
    labels = legend_labels(ax)
    for text in ("certified", "not certified", "exact: stable", "exact: unstable"):
        assert text in labels
    (mesh,) = [c for c in ax.collections if isinstance(c, QuadMesh)]
    codes = np.asarray(mesh.get_array()).reshape(3, -1)
    # rows bottom to top: exact (5 stable / 6 unstable), damping-weighted, Theorem 1 (0 / 2)
    np.testing.assert_array_equal(codes[0], np.where(sweep1.abscissa < 0, 5, 6))
    np.testing.assert_array_equal(codes[1], np.where(sweep1.certified["damping_weighted"], 0, 2))
    np.testing.assert_array_equal(codes[2], np.where(sweep1.certified["shapiro"], 0, 2))


def test_hierarchy_bands_all_verdicts_and_bug():
    v = np.arange(6.0)
    data = {"parameters": ("k",), "axes": (v,),
            "verdict": {"shapiro": np.array(["certified", "inconclusive", "not certified",
                                             "not applicable", "invalid", "certified"])},
            "abscissa": np.array([-1.0, -1.0, 0.5, 0.5, np.nan, 0.1])}
    with pytest.warns(RuntimeWarning):
        ax = plot_hierarchy(data)
    labels = legend_labels(ax)
    for text in ("certified", "inconclusive", "not certified", "not applicable", "invalid",
                 BUG_LABEL):
        assert text in labels
    (bug,) = [ln for ln in ax.get_lines() if ln.get_gid() == "bug"]
    assert list(bug.get_xdata()) == [5.0] and list(bug.get_ydata()) == [1.5]


def test_hierarchy_map_2d(sweep2):
    from matplotlib.collections import QuadMesh

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no certified-but-unstable point
        ax = plot_hierarchy(sweep2)
    assert ax.get_xlabel() == "t" and ax.get_ylabel() == "d"
    labels = legend_labels(ax)
    assert labels == ["both criteria", "damping-weighted only",
                      "exact only (stable, not certified)", "neither (unstable)"]
    s, d = sweep2.certified["shapiro"], sweep2.certified["damping_weighted"]
    stable = sweep2.abscissa < 0
    assert not np.any(s & ~d)  # docs/theory.md, "Certificates": Theorem 1 never certifies alone
    expected = np.where(s & d, 0, np.where(d, 1, np.where(stable, 4, 5)))
    (mesh,) = [c for c in ax.collections if isinstance(c, QuadMesh)]
    x, y = sweep2.axes
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(y.size, x.size),
                                  expected.T)


def test_hierarchy_map_from_arrays_without_exact_and_bad_inputs(sweep2):
    x, y = sweep2.axes
    data = {"axes": (x, y), "certified": {"damping_weighted": sweep2.certified["damping_weighted"]}}
    ax = plot_hierarchy(data, units=("N/m", None))
    assert ax.get_xlabel() == "x [N/m]"
    assert legend_labels(ax) == ["certified", "neither criterion"]
    with pytest.raises(ModelError, match="1- or 2-parameter"):
        plot_hierarchy({"axes": (x, y, y), "certified": {}})
    with pytest.raises(ModelError, match="has no 'certified'"):
        plot_hierarchy({"axes": (x,)})
    with pytest.raises(ModelError, match="units needs 2"):
        plot_hierarchy(data, units=["N/m"])
    with pytest.raises(ModelError, match=r"certified\['damping_weighted'\] has shape"):
        plot_hierarchy({"axes": (x, y[:-1]), "certified": data["certified"]})


# ---------------------------------------------------------------------------------------------
# files
# ---------------------------------------------------------------------------------------------
def test_save_png_and_svg(sweep1, sweep2, tmp_path):
    ax = plot_sweep_margin(sweep1)
    png = save(ax, tmp_path / "margin.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    svg = save(ax.figure, tmp_path / "margin.SVG")
    text = svg.read_text()
    assert "<svg" in text and "boundary-exact" in text  # gids survive into the SVG
    for name, chart in (("chart", plot_sweep_stability_chart(sweep2)),
                        ("loci", plot_eigenvalue_loci(two_dof, np.linspace(0, 2, 5))),
                        ("hierarchy", plot_hierarchy(sweep2))):
        for ext in ("png", "svg"):
            out = save(chart, tmp_path / f"{name}.{ext}")
            assert out.stat().st_size > 1000
    with pytest.raises(ModelError, match=r"unsupported extension '\.jpg'"):
        save(ax, tmp_path / "margin.jpg")
    with pytest.raises(ModelError, match=r"unsupported extension '\(none\)'"):
        save(ax, tmp_path / "margin")
    with pytest.raises(ModelError, match="fig must be a matplotlib Figure"):
        save("figure", tmp_path / "x.png")
    with pytest.raises(OSError):
        save(ax, tmp_path / "missing" / "x.png")


def test_no_pyplot_state_is_touched(sweep1):
    import sys

    plot_sweep_margin(sweep1)
    pyplot = sys.modules.get("matplotlib.pyplot")
    assert pyplot is None or pyplot.get_fignums() == []


# ---------------------------------------------------------------------------------------------
# the real SweepResult, once asymdesign.sweep has landed
# ---------------------------------------------------------------------------------------------
def _real_sweep():
    """``asymdesign.sweep.sweep`` when it exists (skip otherwise)."""
    sweep_mod = pytest.importorskip("asymdesign.sweep")
    if not hasattr(sweep_mod, "sweep"):
        pytest.skip("asymdesign.sweep.sweep not available")
    return sweep_mod.sweep


_M0, _KD0 = np.diag([1.0, 2.0]), np.array([[0.4, 0.1], [0.1, 0.3]])
_KS0, _J = np.array([[3.0, -0.5], [-0.5, 2.0]]), np.array([[0.0, 1.0], [-1.0, 0.0]])


def _two_dof_stacks(t, d=None):
    """``two_dof(t)`` (damping scaled by ``d``) as stacks for a callable sweep model."""
    t = np.asarray(t, dtype=float)
    d = np.ones_like(t) if d is None else np.asarray(d, dtype=float)
    return _M0, d[:, None, None] * _KD0, _KS0 + t[:, None, None] * _J


def test_real_sweep_result_1d(sweep1):
    sweep = _real_sweep()
    (v,) = sweep1.axes
    res = sweep(lambda t: _two_dof_stacks(t), {"t": v}, exact=True, parameters=["t"])
    assert "best" in res.ratio  # drawn without its "best" entry
    ax = plot_sweep_margin(res, unit="N/m")
    assert ax.get_xlabel() == "t [N/m]"
    for m in METHODS:
        (x,) = vlines(ax, f"boundary-{m}")
        ((lo, hi),) = res.boundary(m)
        assert lo <= x <= hi
        assert x == pytest.approx(first_change(v, res.certified[m], 1 - res.ratio[m]))
        # the batch sweep and the per-point stand-in give the same chart
        assert x == pytest.approx(vlines(plot_sweep_margin(sweep1), f"boundary-{m}")[0],
                                  rel=1e-9)
    (x,) = vlines(ax, "boundary-exact")
    ((lo, hi),) = res.boundary("exact")
    assert lo <= x <= hi
    ax = plot_hierarchy(res)
    assert [t.get_text() for t in ax.get_yticklabels()] == [
        "exact (abscissa < 0)", "damping-weighted", "Theorem 1"]


def test_real_sweep_result_2d(sweep2):
    from matplotlib.collections import QuadMesh

    sweep = _real_sweep()
    x, y = sweep2.axes
    res = sweep(lambda t, d: _two_dof_stacks(t, d), {"t": x, "d": y}, exact=True,
                parameters=["t", "d"])
    ax = plot_sweep_stability_chart(res)
    assert ax.get_xlabel() == "t" and ax.get_ylabel() == "d"
    assert BUG_LABEL not in legend_labels(ax)
    stable = res.abscissa < 0
    any_cert = res.certified["shapiro"] | res.certified["damping_weighted"]
    (mesh,) = [c for c in ax.collections if isinstance(c, QuadMesh)]
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(y.size, x.size),
                                  np.where(any_cert, 2, np.where(stable, 1, 0)).T)
    assert "both criteria" in legend_labels(plot_hierarchy(res))
