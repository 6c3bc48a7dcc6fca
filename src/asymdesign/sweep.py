"""Batched parameter sweeps: certificates (and the exact abscissa) on a Cartesian grid.

:func:`sweep` evaluates a parametric model on every point of a grid, in chunks of
``chunk_size`` points, each chunk certified at once by :func:`asymdesign.batch.certify_batch`
(no Python loop over points). Chunks run locally or as tasks on a Dask cluster
(``client=``); the assembled arrays are bit-identical either way.

Models
------
* :class:`asymdesign.symbolic.ParametricSystem` — evaluated by its ``lambdify()`` functions;
  parameters declared ``positive``/``nonnegative`` are checked against the grid (the symbolic
  simplifications assumed them).
* :class:`asymdesign.design.AffineFamily` — fixed ``M``, ``Kp(x) = K0 + sum_i x_i K_i`` (the
  operations of ``AffineFamily.Kp``) and ``Kd`` or ``Kd(x) = Kd + sum_i x_i D_i`` (a varying
  damping, with its rounding charged), names from the family.
* any callable ``f(**arrays) -> (M, Kd, Kp)`` with ``parameters=`` names: it receives one 1-D
  array per parameter (the values at the chunk's points) and returns stacks ``(k, n, n)`` or
  shared ``(n, n)`` matrices.

Points where ``M`` is not positive definite or ``Kd`` not positive semidefinite, where the model
returns NaN or infinite entries, or whose figures overflow do not stop the sweep: they get the
verdict ``"invalid"``, NaN figures, and are counted in ``SweepResult.n_invalid``. A
non-symmetric ``M`` is a model error and raises :class:`~asymdesign.errors.ModelError` naming the
grid point; a non-symmetric ``Kd`` is a gyroscopic damping, as in ``System`` (e.g. an
``AffineFamily`` with the damping direction ``D_i = G`` of a rotor speed ``x_i = Omega``).

Study files (``asymdesign sweep STUDY``): a derivation study (:mod:`asymdesign.symbolic.study`)
with an optional ``[sweep]`` table, parsed by :func:`load_sweep_study`::

    [sweep]
    s = { min = 0, max = 4, num = 401 }      # np.linspace(min, max, num)
    d = [0.5, 1, 2]                          # explicit values (numbers or expression strings)
    c = 0.3                                  # a single value
    exact = true                             # also the spectral abscissa
    method = "best"                          # best | shapiro | damping_weighted

Keys that name a declared parameter are grid axes (so a parameter called ``exact`` or
``method`` shadows the option); axis order is the table's order. A range may run downwards
(``min > max``). The old spelling ``{ start = ..., stop = ..., num = ... }`` is still read, with a
``DeprecationWarning``.
"""

from __future__ import annotations

import csv
import math
import numbers
import os
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .batch import BATCH_METHODS, evaluate
from .criteria import (
    DEFAULT_RTOL,
    VERDICTS,
    CriterionNames,
    InputUncertainty,
    get_proof,
    proof_names,
)
from .errors import ItemError, ModelError
from .system import System

__all__ = ["SweepResult", "SweepStudy", "load_sweep_study", "sweep"]

#: Default number of grid points certified per chunk (one ``certify_batch`` call or Dask task).
DEFAULT_CHUNK_SIZE = 65536
#: The methods a sweep takes: the batched criteria, ``"best"`` (every criterion), and the
#: proof methods (run point by point beside the criteria; far slower than the batch).
SWEEP_METHODS = CriterionNames(with_best=True, with_proofs=True)
_DISTRIBUTED_HINT = "install asymdesign[distributed] (pip install 'asymdesign[distributed]')"


# ---------------------------------------------------------------------------------------------
# result
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepResult:
    """Certificates on a Cartesian parameter grid (arrays of shape :attr:`shape`).

    Attributes
    ----------
    parameters : tuple of str
        Parameter names, in grid order (axis ``k`` of every array is ``parameters[k]``).
    axes : tuple of ndarray
        The grid values of each parameter.
    shape : tuple of int
        ``tuple(len(a) for a in axes)``.
    method : str
        The method requested from :func:`sweep`.
    n : int
        Degrees of freedom of the model.
    alpha, beta, gamma, gamma_d : ndarray
        The certificate figures (docs/theory.md, "Certificates"); NaN at invalid points.
    ratio, margin, certified, verdict : dict of str -> ndarray
        Keyed by method: every method and ``"best"`` when ``method == "best"``, else only the
        requested one. ``verdict`` holds the words of ``Certificate.verdict`` or ``"invalid"``.
    abscissa : ndarray or None
        Spectral abscissa per point with ``exact=True`` (mass-whitened first-order matrix,
        as ``exact.spectral_abscissa(algorithm="whitened")``); NaN at invalid points.
    n_invalid : int
        Number of invalid points (``M`` not positive definite, ``Kd`` not positive
        semidefinite, non-finite entries, figures out of float range). Points whose ``Kd`` is
        only semidefinite are valid, with every criterion "not applicable".
    delta : ndarray or None
        The gyroscopic figure ``||L^{-1} G L^{-T}||_2`` per point (0 where ``Kd`` is symmetric;
        docs/theory.md, "Gyroscopic systems"); NaN at invalid points.
    """

    parameters: tuple[str, ...]
    axes: tuple[np.ndarray, ...]
    shape: tuple[int, ...]
    method: str
    n: int
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    gamma_d: np.ndarray
    ratio: dict[str, np.ndarray]
    margin: dict[str, np.ndarray]
    certified: dict[str, np.ndarray]
    verdict: dict[str, np.ndarray]
    abscissa: np.ndarray | None
    n_invalid: int
    delta: np.ndarray | None = None

    @property
    def methods(self) -> tuple[str, ...]:
        """Keys of the per-method dictionaries."""
        return tuple(self.ratio)

    @property
    def size(self) -> int:
        """Number of grid points."""
        return int(np.prod(self.shape, dtype=np.int64))

    def _repr_html_(self) -> str:
        """HTML summary for notebooks (:func:`asymdesign.report.html.sweep_html`, registered
        with :mod:`asymdesign.display`)."""
        from .display import render

        return render("sweep_html", self)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python values (nested lists of the grid shape; see ``io.dumps_json``)."""
        return {
            "parameters": list(self.parameters),
            "axes": [a.tolist() for a in self.axes],
            "shape": list(self.shape),
            "method": self.method,
            "n": self.n,
            **{k: getattr(self, k).tolist() for k in ("alpha", "beta", "gamma", "gamma_d")},
            **{k: {m: v.tolist() for m, v in getattr(self, k).items()}
               for k in ("ratio", "margin", "certified", "verdict")},
            "abscissa": None if self.abscissa is None else self.abscissa.tolist(),
            "n_invalid": self.n_invalid,
            "delta": None if self.delta is None else self.delta.tolist(),
        }

    def columns(self) -> list[str]:
        """CSV header: parameters, ``alpha, beta, gamma, gamma_d``, then per method
        ``ratio_<m>, margin_<m>, verdict_<m>``, and ``abscissa`` with ``exact=True``."""
        cols = [*self.parameters, "alpha", "beta", "gamma", "gamma_d"]
        for m in self.methods:
            cols += [f"ratio_{m}", f"margin_{m}", f"verdict_{m}"]
        if self.abscissa is not None:
            cols.append("abscissa")
        return cols

    def rows(self) -> list[dict[str, Any]]:
        """One flat dict per grid point (C order: the last parameter varies fastest), with the
        keys of :meth:`columns`; floats are Python floats, verdicts strings."""
        cols = self._flat_columns()
        names = list(cols)
        return [dict(zip(names, values, strict=True))
                for values in zip(*cols.values(), strict=True)]

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`rows` as CSV (header :meth:`columns`; floats as ``repr``, so they read
        back exactly with ``float()``, including ``nan`` and ``inf``)."""
        cols = self._flat_columns()
        with open(path, "w", encoding="utf-8", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(list(cols))
            text = [c if name.startswith("verdict_") else [repr(float(v)) for v in c]
                    for name, c in cols.items()]
            writer.writerows(zip(*text, strict=True))

    def boundary(self, method: str | None = None) -> list[tuple[float, float]]:
        """Brackets ``(lo, hi)`` of neighbouring grid values where the verdict flips (1-D sweeps).

        ``method`` (default :attr:`method`) selects ``certified[method]``; ``"exact"`` uses
        ``abscissa < 0`` (needs ``exact=True``). Invalid points are skipped: a bracket joins
        the nearest valid neighbours. A flip is bracketed, never located more precisely.
        """
        if len(self.shape) != 1:
            raise ModelError(f"boundary() is for 1-D sweeps (this one has {len(self.shape)} "
                             "parameters)")
        m = self.method if method is None else method
        if m == "exact":
            if self.abscissa is None:
                raise ModelError("boundary('exact') needs a sweep with exact=True")
            flag = self.abscissa < 0
        elif m in self.certified:
            flag = self.certified[m]
        else:
            raise ModelError(f"method: {m!r} is not in this sweep (have: "
                             f"{', '.join((*self.methods, 'exact'))})")
        valid = np.flatnonzero(self.verdict[self.methods[0]] != "invalid")
        x, f = self.axes[0][valid], flag[valid]
        flips = np.flatnonzero(f[1:] != f[:-1])
        return [(float(x[k]), float(x[k + 1])) for k in flips]

    def _flat_columns(self) -> dict[str, list[Any]]:
        grids = np.meshgrid(*self.axes, indexing="ij") if self.axes else []
        cols: dict[str, list[Any]] = {
            name: g.ravel().tolist() for name, g in zip(self.parameters, grids, strict=True)}
        for k in ("alpha", "beta", "gamma", "gamma_d"):
            cols[k] = getattr(self, k).ravel().tolist()
        for m in self.methods:
            cols[f"ratio_{m}"] = self.ratio[m].ravel().tolist()
            cols[f"margin_{m}"] = self.margin[m].ravel().tolist()
            cols[f"verdict_{m}"] = self.verdict[m].ravel().tolist()
        if self.abscissa is not None:
            cols["abscissa"] = self.abscissa.ravel().tolist()
        return cols


# ---------------------------------------------------------------------------------------------
# models
# ---------------------------------------------------------------------------------------------
class _ParametricModel:
    """A ``ParametricSystem`` evaluated by its ``lambdify()`` functions.

    Pickles as its SymPy matrices and symbols (not the compiled functions, which do not pickle);
    the receiving process rebuilds the ``ParametricSystem`` and lambdifies it once (a Dask
    worker keeps the scattered object, so once per worker).
    """

    def __init__(self, psys: Any):
        self.psys = psys
        self.names = tuple(p.name for p in psys.params)

    def __getstate__(self) -> dict[str, Any]:
        p = self.psys
        return {"M": p.M, "Kd": p.Kd, "Kp": p.Kp, "params": tuple(p.params), "name": p.name}

    def __setstate__(self, state: dict[str, Any]) -> None:
        from .symbolic.parametric import ParametricSystem

        self.__init__(ParametricSystem(state["M"], state["Kd"], state["Kp"], state["params"],
                                       name=state["name"]))

    def check(self, axes: dict[str, np.ndarray]) -> None:
        for p in self.psys.params:
            values = axes[p.name]
            if p.is_positive and np.any(values <= 0):
                bad = float(values[np.argmax(values <= 0)])
                raise ModelError(f"grid: parameter {p.name} is declared positive, but its axis "
                                 f"has the value {bad:g}")
            if p.is_nonnegative and np.any(values < 0):
                bad = float(values[np.argmax(values < 0)])
                raise ModelError(f"grid: parameter {p.name} is declared nonnegative, but its "
                                 f"axis has the value {bad:g}")

    def __call__(self, values: dict[str, np.ndarray]):
        f = self.psys.lambdify()
        args = [values[name] for name in self.names]
        with np.errstate(all="ignore"):  # NaN/inf entries become invalid points
            return f.M(*args), f.Kd(*args), f.Kp(*args)


class _AffineModel:
    """An ``AffineFamily``: ``M`` shared, ``Kp = K0 + sum_i x_i K_i`` and ``Kd`` shared, or
    ``Kd + sum_i x_i D_i`` when the damping varies (e.g. ``C + Omega G`` in a rotor's speed;
    the operations of ``AffineFamily.damping``)."""

    def __init__(self, family: Any):
        self.family = family
        self.names = tuple(family.names)

    def check(self, axes: dict[str, np.ndarray]) -> None:
        return None

    def __call__(self, values: dict[str, np.ndarray]):
        fam = self.family
        K0 = np.asarray(fam.K0)
        k = len(values[self.names[0]])
        acc = np.zeros((k, *K0.shape))
        for name, Ki in zip(self.names, fam.K, strict=True):  # AffineFamily.Kp's order
            acc = acc + values[name][:, None, None] * np.asarray(Ki)
        return np.asarray(fam.M), self._damping(values, k), K0 + acc

    def _varying(self) -> bool:
        return bool(getattr(self.family, "varying_damping", False))

    def _damping(self, values: dict[str, np.ndarray], k: int) -> np.ndarray:
        fam = self.family
        Kd = np.asarray(fam.Kd)
        if not self._varying():
            return Kd
        acc = np.zeros((k, *Kd.shape))
        for name, Di in zip(self.names, fam.D, strict=True):  # AffineFamily.damping's order
            acc = acc + values[name][:, None, None] * np.asarray(Di)
        return Kd + acc

    def input_error(self, values: dict[str, np.ndarray]) -> dict[str, np.ndarray] | None:
        """The rounding of forming ``K0 + sum_i x_i K_i`` at each point
        (``AffineFamily.formation_errors``), charged to ``Ks`` and ``Ka``; with a varying
        damping also that of ``Kd + sum_i x_i D_i`` (:func:`asymdesign.design.family.
        formation_error`), charged to ``Kd`` and, when the damping is not exactly symmetric
        (``AffineFamily.skew_damping``), to its gyroscopic part ``G``."""
        errors = getattr(self.family, "formation_errors", None)
        if errors is None:
            return None
        X = np.stack([values[name] for name in self.names], axis=1)
        e = errors(X)
        out = {"Ks": e, "Ka": e}
        if self._varying():
            from .design.family import damping_formation_errors

            e_d = damping_formation_errors(self.family, X)
            out["Kd"] = e_d
            if getattr(self.family, "skew_damping", True):
                out["G"] = e_d
        return out


class _CallableModel:
    """A callable ``f(**arrays) -> (M, Kd, Kp)``."""

    def __init__(self, func: Callable[..., Any], names: tuple[str, ...]):
        self.func = func
        self.names = names

    def check(self, axes: dict[str, np.ndarray]) -> None:
        return None

    def __call__(self, values: dict[str, np.ndarray]):
        with np.errstate(all="ignore"):
            out = self.func(**values)
        if not isinstance(out, (tuple, list)) or len(out) != 3:
            raise ModelError("model: a callable model must return (M, Kd, Kp) "
                             f"(got {type(out).__name__})")
        return out


def _adapt(model: Any, parameters: Sequence[str] | None):
    if callable(getattr(model, "lambdify", None)) and hasattr(model, "params"):
        adapter: Any = _ParametricModel(model)
    elif all(hasattr(model, k) for k in ("K0", "K", "names", "M", "Kd")):
        adapter = _AffineModel(model)
    elif callable(model):
        if parameters is None:
            raise ModelError("parameters: a callable model needs parameters=[names] (the "
                             "keyword arguments it takes)")
        names = tuple(parameters)
        for nm in names:
            if not isinstance(nm, str) or not nm.isidentifier():
                raise ModelError(f"parameters: {nm!r} is not an identifier")
        if len(set(names)) != len(names):
            raise ModelError("parameters: a name is given twice")
        return _CallableModel(model, names)
    else:
        raise ModelError(f"model: expected a ParametricSystem, an AffineFamily or a callable "
                         f"(got {type(model).__name__})")
    if parameters is not None and set(parameters) != set(adapter.names):
        raise ModelError(f"parameters: {list(parameters)} differ from the model's own "
                         f"({', '.join(adapter.names)}); omit parameters= for this model")
    return adapter


# ---------------------------------------------------------------------------------------------
# grid
# ---------------------------------------------------------------------------------------------
def _axes(grid: Any, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Validated grid axes in the grid's order."""
    if isinstance(grid, Mapping):
        items: Iterable[tuple[Any, Any]] = grid.items()
    else:
        try:
            items = [(k, v) for k, v in grid]
        except (TypeError, ValueError):
            raise ModelError("grid: must be a mapping parameter name -> 1-D values") from None
    axes: dict[str, np.ndarray] = {}
    for name, values in items:
        if name not in names:
            raise ModelError(f"grid: unknown parameter {name!r} (the model's parameters: "
                             f"{', '.join(names) or 'none'})")
        if name in axes:
            raise ModelError(f"grid: parameter {name} is given twice")
        try:
            arr = np.asarray(values)
        except (TypeError, ValueError) as exc:
            raise ModelError(f"grid: axis {name} is not a numeric array ({exc})") from None
        if arr.dtype.kind not in "iuf":
            raise ModelError(f"grid: axis {name} must hold real numbers (got dtype {arr.dtype})")
        arr = np.atleast_1d(arr.astype(np.float64))
        if arr.ndim != 1:
            raise ModelError(f"grid: axis {name} must be 1-D (got shape {arr.shape})")
        if arr.size == 0:
            raise ModelError(f"grid: axis {name} is empty")
        if not np.all(np.isfinite(arr)):
            k = int(np.argmax(~np.isfinite(arr)))
            raise ModelError(f"grid: axis {name} has a NaN or infinite value (at position {k})")
        arr.setflags(write=False)
        axes[name] = arr
    missing = [nm for nm in names if nm not in axes]
    if missing:
        raise ModelError(f"grid: no values for parameter(s) {', '.join(missing)}")
    if not axes:
        raise ModelError("grid: the model has no parameters to sweep")
    return axes


# ---------------------------------------------------------------------------------------------
# chunks
# ---------------------------------------------------------------------------------------------
def _run_chunk(model: Any, names: tuple[str, ...], axes: tuple[np.ndarray, ...],
               start: int, stop: int, rtol: float, exact: bool, proof: str | None = None
               ) -> dict[str, Any]:
    """Certify grid points ``start..stop-1`` (C order); compact arrays (verdicts as codes).
    With ``proof`` (a proof method's name) that proof runs on every valid point too."""
    shape = tuple(len(a) for a in axes)
    idx = np.unravel_index(np.arange(start, stop), shape)
    values = {nm: ax[i] for nm, ax, i in zip(names, axes, idx, strict=True)}
    k = stop - start
    try:
        M, Kd, Kp = model(values)
        formation = getattr(model, "input_error", None)
        res, absc = evaluate(M, Kd, Kp, rtol=rtol, invalid="mark", abscissa=exact, size=k,
                             input_error=None if formation is None else formation(values))
    except ItemError as exc:
        where = ""
        if exc.index is not None and 0 <= exc.index < k:
            where = " at grid point " + ", ".join(
                f"{nm}={values[nm][exc.index]:g}" for nm in names)
        raise ModelError(f"model{where}: {exc.detail}") from None
    out: dict[str, Any] = {"n": res.n, "status": res.status}
    for key in ("alpha", "beta", "gamma", "gamma_d", "delta"):
        out[key] = getattr(res, key)
    for m in BATCH_METHODS:
        out[f"ratio_{m}"] = res.ratio[m]
        out[f"margin_{m}"] = res.margin[m]
        out[f"code_{m}"] = res.verdict_codes(m)
    out["abscissa"] = absc
    if proof is not None:
        errors = None if formation is None else formation(values)
        out.update(_proof_columns(proof, M, Kd, Kp, res.status, errors, rtol, k))
    return out


def _proof_columns(proof: str, M: Any, Kd: Any, Kp: Any, status: np.ndarray,
                   errors: Mapping[str, np.ndarray] | None, rtol: float, k: int
                   ) -> dict[str, np.ndarray]:
    """``ratio_``, ``margin_`` and ``code_`` columns of a proof method, one point at a time
    (a proof is not vectorized); invalid points keep the code of ``"invalid"``."""
    method = get_proof(proof)
    M, Kd, Kp = (np.broadcast_to(np.asarray(X, dtype=np.float64),
                                 (k, *np.shape(X)[-2:])) for X in (M, Kd, Kp))
    ratio, margin = np.full(k, np.inf), np.full(k, -np.inf)
    code = np.full(k, VERDICTS.index("invalid"), dtype=np.int8)
    for i in np.flatnonzero(np.asarray(status) == 0):
        err = None
        if errors is not None:
            err = InputUncertainty(**{key: float(np.broadcast_to(v, (k,))[i])
                                      for key, v in errors.items()})
        try:
            outcome = method.run(System(M[i], Kd[i], Kp[i]), rtol, err)
        except ModelError:
            continue
        ratio[i], margin[i] = outcome.ratio, outcome.margin
        code[i] = VERDICTS.index("certified" if outcome.certified else
                                 "inconclusive" if outcome.inconclusive else "not certified")
    return {f"ratio_{proof}": ratio, f"margin_{proof}": margin, f"code_{proof}": code}


def _chunks(total: int, chunk_size: int) -> list[tuple[int, int]]:
    return [(a, min(a + chunk_size, total)) for a in range(0, total, chunk_size)]


def _progress(show: bool | None, n_chunks: int, total: int):
    if show is None:
        try:
            show = n_chunks > 1 and sys.stderr.isatty()
        except (AttributeError, ValueError):
            show = False
    if not show:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="pt", unit_scale=True, desc="sweep", file=sys.stderr)


def _run_local(model, names, axes, chunks, rtol, exact, bar, proof=None
               ) -> list[dict[str, Any]]:
    out = []
    for a, b in chunks:
        out.append(_run_chunk(model, names, axes, a, b, rtol, exact, proof))
        if bar is not None:
            bar.update(b - a)
    return out


def _run_dask(client: Any, model, names, axes, chunks, rtol, exact, bar, proof=None
              ) -> list[dict[str, Any]]:
    try:
        from distributed import as_completed
    except ImportError:  # pragma: no cover - dask is an optional extra
        raise ImportError(f"sweep(client=...) needs dask.distributed: {_DISTRIBUTED_HINT}"
                          ) from None
    own = isinstance(client, str)
    if own:
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover
            raise ImportError(f"sweep(client=...) needs dask.distributed: {_DISTRIBUTED_HINT}"
                              ) from None
        client = Client(client)
    futures = []
    try:
        model_f = client.scatter(model, broadcast=True, hash=False)
        futures = [client.submit(_run_chunk, model_f, names, axes, a, b, rtol, exact, proof,
                                 pure=False) for a, b in chunks]
        order = {f.key: i for i, f in enumerate(futures)}
        out: list[Any] = [None] * len(futures)
        for fut in as_completed(futures):
            i = order[fut.key]
            out[i] = fut.result()
            if bar is not None:
                bar.update(chunks[i][1] - chunks[i][0])
        return out
    finally:
        if futures:
            client.cancel(futures)
        if own:
            client.close()


# ---------------------------------------------------------------------------------------------
# sweep
# ---------------------------------------------------------------------------------------------
def sweep(model: Any, grid: Mapping[str, Any], *, method: str = "best", exact: bool = False,
          rtol: float = DEFAULT_RTOL, chunk_size: int = DEFAULT_CHUNK_SIZE,
          client: Any = None, progress: bool | None = None,
          parameters: Sequence[str] | None = None) -> SweepResult:
    """Certify a parametric model on every point of a Cartesian grid.

    Parameters
    ----------
    model : ParametricSystem, AffineFamily or callable
        See the module docstring; a callable ``f(**arrays) -> (M, Kd, Kp)`` needs
        ``parameters``.
    grid : mapping str -> 1-D array_like
        Values of every parameter of the model, each exactly once; the grid is their Cartesian
        product in the mapping's order (the last parameter varies fastest in :meth:`rows`).
    method : str
        ``"best"`` reports every criterion and the best one; a criterion's name only that
        criterion; a proof method's name (:data:`SWEEP_METHODS`, e.g. ``"lyapunov"``) that
        proof at every valid point (one system at a time, so far slower than the batched
        criteria; the formation error of an affine family is charged to it as to the
        criteria).
    exact : bool
        Also compute the spectral abscissa at every point (batched ``np.linalg.eigvals`` of the
        mass-whitened first-order matrix ``[[0, I], [-Kp~, -Kd~]]``).
    rtol : float
        Minimum relative half-width of the inconclusive band (as ``certify``).
    chunk_size : int
        Grid points per ``certify_batch`` call (and per Dask task).
    client : dask.distributed.Client or str, optional
        Run the chunks as tasks on this client, or on a scheduler address
        (``"tcp://host:port"``: a client is connected and closed afterwards). The model is
        shipped once per worker (not lambdified closures) and compiled there; results are
        gathered in order, so the arrays equal the local run's bit for bit.
    progress : bool, optional
        Show a ``tqdm`` progress bar on stderr; ``None``: when there is more than one chunk and
        stderr is a terminal.
    parameters : sequence of str, optional
        Parameter names of a callable model.

    Returns
    -------
    SweepResult

    Raises
    ------
    ModelError
        Bad grid (unknown or missing parameter, empty or non-finite axis, values outside a
        parameter's declared sign), bad options, or a model that returns wrong shapes or a
        non-symmetric ``M`` (naming the grid point). Invalid points do not raise.
    ImportError
        ``client`` given but ``dask.distributed`` is not installed.
    """
    if method not in SWEEP_METHODS:
        raise ModelError(f"method: unknown method {method!r}; choose one of "
                         f"{', '.join(SWEEP_METHODS)}")
    proof = method if method in proof_names() else None
    if not isinstance(exact, (bool, np.bool_)):
        raise ModelError(f"exact: must be True or False (got {exact!r})")
    if not (isinstance(rtol, numbers.Real) and math.isfinite(rtol) and rtol >= 0):
        raise ModelError(f"rtol: must be a finite non-negative number (got {rtol!r})")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, numbers.Integral) \
            or chunk_size < 1:
        raise ModelError(f"chunk_size: must be a positive integer (got {chunk_size!r})")
    adapter = _adapt(model, parameters)
    axes_by_name = _axes(grid, adapter.names)
    adapter.check(axes_by_name)
    names = tuple(axes_by_name)
    axes = tuple(axes_by_name.values())
    shape = tuple(len(a) for a in axes)
    total = int(np.prod(shape, dtype=np.int64))
    chunks = _chunks(total, int(chunk_size))
    bar = _progress(progress, len(chunks), total)
    try:
        if client is None:
            parts = _run_local(adapter, names, axes, chunks, float(rtol), bool(exact), bar,
                               proof)
        else:
            parts = _run_dask(client, adapter, names, axes, chunks, float(rtol), bool(exact),
                              bar, proof)
    finally:
        if bar is not None:
            bar.close()
    return _assemble(parts, names, axes, shape, method, bool(exact))


def _assemble(parts: list[dict[str, Any]], names: tuple[str, ...],
              axes: tuple[np.ndarray, ...], shape: tuple[int, ...], method: str,
              exact: bool) -> SweepResult:
    def cat(key: str) -> np.ndarray:
        arr = np.concatenate([p[key] for p in parts]).reshape(shape)
        arr.setflags(write=False)
        return arr

    methods = BATCH_METHODS if method == "best" else (method,)
    words = np.asarray(VERDICTS)
    verdict = {}
    certified = {}
    for m in methods:
        codes = cat(f"code_{m}")
        verdict[m] = words[codes]
        verdict[m].setflags(write=False)
        certified[m] = codes == 0
        certified[m].setflags(write=False)
    status = cat("status")
    return SweepResult(
        parameters=names, axes=axes, shape=shape, method=method, n=int(parts[0]["n"]),
        alpha=cat("alpha"), beta=cat("beta"), gamma=cat("gamma"), gamma_d=cat("gamma_d"),
        ratio={m: cat(f"ratio_{m}") for m in methods},
        margin={m: cat(f"margin_{m}") for m in methods},
        certified=certified, verdict=verdict,
        abscissa=cat("abscissa") if exact else None,
        n_invalid=int(np.count_nonzero(status)), delta=cat("delta"),
    )


# ---------------------------------------------------------------------------------------------
# study files
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepStudy:
    """A parsed sweep study: a parametric system and the ``[sweep]`` table.

    ``grid`` holds the axes the file gives (possibly not all parameters: the command line can
    add or replace axes with ``--grid``).
    """

    name: str | None
    description: str | None
    system: Any  # ParametricSystem
    grid: dict[str, np.ndarray] = field(default_factory=dict)
    exact: bool = False
    method: str = "best"

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "description": self.description,
                "parameters": [p.name for p in self.system.params],
                "grid": {k: v.tolist() for k, v in self.grid.items()},
                "exact": self.exact, "method": self.method}


def load_sweep_study(path: str | os.PathLike[str]) -> SweepStudy:
    """Parse a sweep study file (schema in the module docstring).

    The file is read by :mod:`asymdesign.files` (:func:`~asymdesign.files.parse_header`,
    :func:`~asymdesign.files.parse_sweep_section`).

    Raises
    ------
    ModelError
        Prefixed with the file name, naming the key (``sweep.s.num``) and its line.
    """
    from .files import load_file

    return load_file(path, _build_study)


def _build_study(loc: Any, data: dict[str, Any]) -> SweepStudy:
    from .files import SHARED_SECTIONS, parse_header, parse_sweep_section, table
    from .symbolic.study import parametric_system

    header = parse_header(loc, data, SHARED_SECTIONS)
    section = parse_sweep_section(loc, table(loc, data, "sweep", False), header.symbols,
                                  methods=SWEEP_METHODS)
    return SweepStudy(header.name, header.description, parametric_system(header, loc), section.grid,
                      section.exact, section.method)
