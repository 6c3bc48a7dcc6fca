"""New homes of issue 12 and the old names that still work (with a DeprecationWarning where said).

* exact rational arithmetic: :mod:`asymdesign.rational` (was ``asymdesign.symbolic.exact_arith``);
* exceptions: :mod:`asymdesign.errors` (``ItemError`` was in ``batch``, ``NonPolynomialError`` in
  ``symbolic.sets``);
* charts return their Axes: :func:`asymdesign.plot.plot_wedge_margins` (``plot_wedge`` returned
  the Figure).
"""

from __future__ import annotations

import ast
import sys
import warnings
from pathlib import Path

import pytest

import asymdesign.rational as rational
import asymdesign.symbolic as symbolic
from asymdesign import batch, errors
from asymdesign.symbolic import sets

MOVED = ("ExactCertificate", "ExactStability", "ExactSystem", "certify_exact",
         "characteristic_polynomial_exact", "hurwitz_exact", "is_positive_definite_exact",
         "to_rational_matrix")


# ---------------------------------------------------------------------------------------------
# rational
# ---------------------------------------------------------------------------------------------
def test_rational_exports_the_old_public_names() -> None:
    for name in (*MOVED, "DEFAULT_MAX_N", "DEFAULT_MAX_REFINEMENTS", "RationalMatrix",
                 "as_exact_system"):
        assert name in rational.__all__, name
        assert hasattr(rational, name), name


def test_old_module_path_warns_and_serves_the_same_objects() -> None:
    sys.modules.pop("asymdesign.symbolic.exact_arith", None)
    with pytest.warns(DeprecationWarning, match="asymdesign.rational"):
        import asymdesign.symbolic.exact_arith as old
    assert old.__all__ == rational.__all__
    for name in old.__all__:
        assert getattr(old, name) is getattr(rational, name)
    assert old.CHECK_GAMMA_D == "[[Kd, Ka], [Ka^T, a Kd]] > 0"
    assert old.CHECK_KS == "Ks > 0"
    with pytest.raises(AttributeError):
        old.not_a_name  # noqa: B018


@pytest.mark.parametrize("name", MOVED)
def test_symbolic_names_warn_and_forward(name: str) -> None:
    with pytest.warns(DeprecationWarning, match=f"asymdesign.rational.{name}"):
        value = getattr(symbolic, name)
    assert value is getattr(rational, name)


def test_symbolic_own_names_do_not_warn() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        from asymdesign.symbolic import ParametricSystem, derive  # noqa: F401
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        symbolic.not_a_name  # noqa: B018
    assert not set(MOVED) & set(symbolic.__all__)


def test_exact_certificate_through_the_new_path() -> None:
    ex = rational.ExactSystem([[1, 0], [0, 1]], [[1, 0], [0, 1]], [[2, "1/4"], ["-1/4", 2]])
    cert = rational.certify_exact(ex)
    assert cert.certified and cert.verdict == "certified"
    assert rational.hurwitz_exact(ex).stable
    inv = ex.float_invariants
    assert inv is not None and inv.alpha == pytest.approx(2.0, rel=1e-12)


def test_rational_imports_neither_symbolic_nor_sympy_at_import_time() -> None:
    """``rational`` never imports ``symbolic``; SymPy only inside the ``to_sympy`` methods."""
    for path in sorted(Path(rational.__file__).parent.glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                names = [f"{'.' * node.level}{node.module or ''}"]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            assert not any("symbolic" in n for n in names), (path.name, node.lineno)
        for node in tree.body:  # module level
            if isinstance(node, ast.Import | ast.ImportFrom):
                mods = ([a.name for a in node.names] if isinstance(node, ast.Import)
                        else [node.module or ""])
                assert not any(m.split(".")[0] == "sympy" for m in mods), (path.name, node.lineno)


# ---------------------------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------------------------
def test_exceptions_live_in_errors_and_stay_importable_where_they_were() -> None:
    assert batch.ItemError is errors.ItemError
    assert sets.NonPolynomialError is errors.NonPolynomialError
    assert issubclass(errors.ItemError, errors.ModelError)
    assert issubclass(errors.NonPolynomialError, ValueError)
    exc = errors.ItemError("Kd[3] is not positive definite", 3, "Kd is not positive definite")
    assert (str(exc), exc.index, exc.detail) == ("Kd[3] is not positive definite", 3,
                                                 "Kd is not positive definite")
    assert set(errors.__all__) == {"ItemError", "ModelError", "NonPolynomialError"}


# ---------------------------------------------------------------------------------------------
# charts return Axes
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def wedge() -> object:
    from asymdesign.grasp.wedge import wedge_study

    return wedge_study(n_grid=11)


def test_plot_wedge_margins_returns_axes(wedge: object, tmp_path) -> None:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from asymdesign.plot import plot_wedge_margins

    ax = plot_wedge_margins(wedge)
    assert isinstance(ax, Axes) and isinstance(ax.figure, Figure)
    assert ax.figure.axes == [ax]
    fig = Figure()
    given = fig.add_subplot()
    assert plot_wedge_margins(wedge, tmp_path / "w.svg", ax=given) is given
    assert (tmp_path / "w.svg").stat().st_size > 0


def test_plot_wedge_is_deprecated_and_returns_the_figure(wedge: object) -> None:
    from matplotlib.figure import Figure

    from asymdesign.plot import plot_wedge

    with pytest.warns(DeprecationWarning, match="plot_wedge_margins"):
        fig = plot_wedge(wedge)
    assert isinstance(fig, Figure) and len(fig.axes) == 1
