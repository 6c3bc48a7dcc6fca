"""sweep: batched grids against per-point certify / spectral_abscissa, files, CLI and Dask."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import asymdesign as ad
from asymdesign.cli import main
from asymdesign.design.family import AffineFamily
from asymdesign.io import dumps_json
from asymdesign.sweep import load_sweep_study, sweep
from asymdesign.symbolic.parametric import ParametricSystem
from helpers.cli import assert_one_line_error, strict_json, subprocess_env
from helpers.paths import EXAMPLES

FIELDS = ("alpha", "beta", "gamma", "gamma_d", "abscissa")

s_, d_ = sp.symbols("s d", real=True)
R = sp.Rational


def two_param() -> ParametricSystem:
    """The built-in 2-DOF family with a damping scale ``d`` (real: ``d < 0`` is invalid, ``d = 0``
    undamped: valid, every criterion not applicable)."""
    return ParametricSystem([[1, 0], [0, 2]],
                            [[R(2, 5) * d_, d_ / 10], [d_ / 10, R(3, 10) * d_]],
                            [[3, s_ - R(1, 2)], [-s_ - R(1, 2), 2]], [s_, d_], name="two_param")


def three_dof() -> ParametricSystem:
    return ParametricSystem([[2, R(1, 2), 0], [R(1, 2), 1, 0], [0, 0, 3]],
                            [[1, 0, R(1, 10)], [0, R(1, 2), 0], [R(1, 10), 0, 2]],
                            [[4, s_, 1], [-s_, 3, s_ / 2], [0, -s_ / 2, 5]], [s_])


def assert_matches_per_point(res: ad.SweepResult, system_at) -> None:
    """Every point against ``certify`` and ``spectral_abscissa(algorithm="whitened")``."""
    for idx in np.ndindex(*res.shape):
        point = {nm: float(ax[i]) for nm, ax, i in zip(res.parameters, res.axes, idx,
                                                          strict=True)}
        try:
            system = system_at(point)
        except ad.ModelError:
            assert all(res.verdict[m][idx] == "invalid" for m in res.methods), point
            assert math.isnan(res.alpha[idx])
            continue
        for m in res.methods:
            c = ad.certify(system, m, proofs=False)  # a sweep's "best" is the best criterion
            assert res.verdict[m][idx] == c.verdict, (point, m)
            assert math.isclose(res.ratio[m][idx], c.ratio, rel_tol=1e-9), (point, m)
            assert res.certified[m][idx] == c.certified
        inv = ad.invariants(system)
        for k in ("alpha", "beta", "gamma", "gamma_d"):
            assert math.isclose(getattr(res, k)[idx], getattr(inv, k), rel_tol=1e-9,
                                abs_tol=1e-12)
        if res.abscissa is not None:
            ref = ad.spectral_abscissa(system, algorithm="whitened")
            # undamped points (Kd = 0) can sit on a double imaginary eigenvalue (the flutter
            # boundary), whose real part is computed to about sqrt(eps) only
            tol = 1e-9 if system.damping_definite else 1e-7
            assert abs(res.abscissa[idx] - ref) <= tol * max(1.0, abs(ref)), point


def assert_identical(a: ad.SweepResult, b: ad.SweepResult) -> None:
    assert (a.parameters, a.shape, a.n_invalid, a.methods) == \
        (b.parameters, b.shape, b.n_invalid, b.methods)
    for k in FIELDS:
        x, y = getattr(a, k), getattr(b, k)
        assert (x is None) == (y is None)
        if x is not None:
            assert np.array_equal(x, y, equal_nan=True), k
    for m in a.methods:
        assert np.array_equal(a.ratio[m], b.ratio[m], equal_nan=True)
        assert np.array_equal(a.margin[m], b.margin[m], equal_nan=True)
        assert np.array_equal(a.verdict[m], b.verdict[m])
        assert np.array_equal(a.certified[m], b.certified[m])


# ------------------------------------------------------------------------------- models
def test_parametric_sweep_matches_certify_and_abscissa() -> None:
    psys = two_param()
    grid = {"s": np.linspace(0.0, 2.0, 21), "d": np.linspace(-0.25, 2.0, 10)}
    res = sweep(psys, grid, exact=True, chunk_size=37)
    assert res.shape == (21, 10) and res.parameters == ("s", "d") and res.n == 2
    assert res.methods == ("shapiro", "damping_weighted", "best")
    invalid_d = np.count_nonzero(grid["d"] < 0)
    assert res.n_invalid == 21 * invalid_d
    assert np.all(res.verdict["best"][:, grid["d"] < 0] == "invalid")
    assert np.all(res.verdict["best"][:, grid["d"] == 0] == "not applicable")  # Kd = 0
    assert np.any(res.certified["best"]) and np.any(res.abscissa > 0)
    assert_matches_per_point(res, psys.at)
    # soundness on the grid
    for m in res.methods:
        assert not np.any(res.certified[m] & ~(res.abscissa < 0))


def test_three_dof_and_single_method() -> None:
    psys = three_dof()
    res = sweep(psys, {"s": np.linspace(-3, 3, 41)}, method="shapiro", exact=True)
    assert res.methods == ("shapiro",) and res.n_invalid == 0
    assert_matches_per_point(res, psys.at)


def test_affine_family_sweep() -> None:
    fam = AffineFamily(np.diag([1.0, 2.0]), [[0.4, 0.1], [0.1, 0.3]], [[3.0, -0.5], [-0.5, 2.0]],
                       [[[0.0, 1.0], [-1.0, 0.0]], [[1.0, 0.0], [0.0, 0.0]]], ["s", "k"])
    res = sweep(fam, {"k": [-2.9, 0.0, 1.0], "s": np.linspace(0, 1.5, 16)}, exact=True)
    assert res.parameters == ("k", "s") and res.shape == (3, 16)
    assert_matches_per_point(res, lambda p: fam.at([p["s"], p["k"]]))
    assert np.any(res.verdict["best"] == "not applicable")  # k = -2.9: Ks indefinite


def test_callable_model_with_invalid_points() -> None:
    def model(a, b):
        k = len(a)
        Kd = np.broadcast_to(np.eye(2), (k, 2, 2)).copy()
        Kd[:, 1, 1] = b  # b <= 0: Kd not positive definite
        Kp = np.zeros((k, 2, 2))
        Kp[:, 0, 0], Kp[:, 1, 1] = 2.0, 1.0 / a  # a = 0: infinite entry
        Kp[:, 0, 1], Kp[:, 1, 0] = a, -a
        return np.eye(2), Kd, Kp

    res = sweep(model, {"a": [0.0, 0.2, 0.5], "b": [-1.0, 0.5, 1.0]}, parameters=["a", "b"],
                exact=True)
    assert res.n_invalid == 3 + 2
    assert res.verdict["best"][0, 1] == "invalid" and res.verdict["best"][1, 0] == "invalid"

    def system_at(p):
        if p["a"] == 0.0:
            raise ad.ModelError("infinite entry")
        return ad.System(np.eye(2), np.diag([1.0, p["b"]]),
                         [[2.0, p["a"]], [-p["a"], 1.0 / p["a"]]])

    assert_matches_per_point(res, system_at)


def test_chunking_does_not_change_anything() -> None:
    psys = two_param()
    grid = {"s": np.linspace(0, 4, 31), "d": np.linspace(-0.5, 3, 7)}
    assert_identical(sweep(psys, grid, exact=True), sweep(psys, grid, exact=True, chunk_size=5))


def test_boundary_brackets_the_flips() -> None:
    res = sweep(two_param(), {"s": np.linspace(0, 4, 401), "d": [1.0]}, exact=True)
    with pytest.raises(ad.ModelError, match="1-D sweeps"):
        res.boundary()
    one = sweep(two_param().subs({"d": 1}), {"s": np.linspace(0, 4, 401)}, exact=True)
    for m in (*one.methods, "exact"):
        (lo, hi), = one.boundary(m)
        flag = one.abscissa < 0 if m == "exact" else one.certified[m]
        k = int(np.searchsorted(one.axes[0], lo))
        assert flag[k] and not flag[k + 1] and one.axes[0][k + 1] == hi
    assert one.boundary("shapiro")[0][1] <= one.boundary("damping_weighted")[0][1] \
        <= one.boundary("exact")[0][1]
    with pytest.raises(ad.ModelError, match="not in this sweep"):
        sweep(two_param().subs({"d": 1}), {"s": [0.0, 1.0]}, method="shapiro").boundary("best")


# ------------------------------------------------------------------------------- output
def test_rows_csv_and_json_round_trip(tmp_path: Path) -> None:
    res = sweep(two_param(), {"s": [0.0, 0.5, 3.0], "d": [-1.0, 1.0]}, exact=True)
    header = ["s", "d", "alpha", "beta", "gamma", "gamma_d"]
    for m in ("shapiro", "damping_weighted", "best"):
        header += [f"ratio_{m}", f"margin_{m}", f"verdict_{m}"]
    header.append("abscissa")
    assert res.columns() == header
    rows = res.rows()
    assert len(rows) == 6 and list(rows[0]) == header
    assert [(r["s"], r["d"]) for r in rows] == [(s, d) for s in (0.0, 0.5, 3.0)
                                               for d in (-1.0, 1.0)]
    path = tmp_path / "out.csv"
    res.to_csv(path)
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        assert reader.fieldnames == header
        back = list(reader)
    assert len(back) == len(rows)
    for r, b in zip(rows, back, strict=True):
        for key, value in r.items():
            if key.startswith("verdict_"):
                assert b[key] == value
            else:
                x = float(b[key])
                assert x == value or (math.isnan(x) and math.isnan(value)), key
    assert rows[0]["verdict_best"] == "invalid"
    payload = json.loads(dumps_json(res.to_dict()))
    assert payload["shape"] == [3, 2] and payload["n_invalid"] == 3
    assert payload["verdict"]["best"][0] == ["invalid", res.verdict["best"][0, 1]]
    assert payload["alpha"][0][0] is None  # NaN -> null


def test_progress_bar_on_request(capsys: pytest.CaptureFixture[str]) -> None:
    grid = {"s": np.linspace(0, 4, 50), "d": [0.5, 1.0]}
    sweep(two_param(), grid, chunk_size=10, progress=True)
    assert "sweep" in capsys.readouterr().err
    sweep(two_param(), grid, chunk_size=10)  # not a terminal: no bar by default
    assert capsys.readouterr().err == ""


# ------------------------------------------------------------------------------- errors
@pytest.mark.parametrize(("grid", "pattern"), [
    ({"s": [0.0]}, r"grid: no values for parameter\(s\) d"),
    ({"s": [0.0], "d": [1.0], "x": [1.0]}, r"grid: unknown parameter 'x'"),
    ({"s": [], "d": [1.0]}, r"grid: axis s is empty"),
    ({"s": [0.0, np.nan], "d": [1.0]}, r"grid: axis s has a NaN or infinite value \(at "
     r"position 1\)"),
    ({"s": [[0.0, 1.0]], "d": [1.0]}, r"grid: axis s must be 1-D"),
    ({"s": ["a"], "d": [1.0]}, r"grid: axis s must hold real numbers"),
    ([("s", [0.0]), ("s", [1.0]), ("d", [1.0])], r"grid: parameter s is given twice"),
])
def test_grid_errors_name_the_parameter(grid, pattern: str) -> None:
    with pytest.raises(ad.ModelError, match=pattern):
        sweep(two_param(), grid)


def test_option_and_model_errors() -> None:
    psys = two_param()
    grid = {"s": [0.0], "d": [1.0]}
    with pytest.raises(ad.ModelError, match="method: unknown method 'exact'"):
        sweep(psys, grid, method="exact")
    with pytest.raises(ad.ModelError, match="chunk_size"):
        sweep(psys, grid, chunk_size=0)
    with pytest.raises(ad.ModelError, match="rtol"):
        sweep(psys, grid, rtol=-1.0)
    with pytest.raises(ad.ModelError, match="a callable model needs parameters="):
        sweep(lambda a: None, {"a": [1.0]})
    with pytest.raises(ad.ModelError, match="must return \\(M, Kd, Kp\\)"):
        sweep(lambda a: None, {"a": [1.0]}, parameters=["a"])
    with pytest.raises(ad.ModelError, match="model: expected a ParametricSystem"):
        sweep(42, {"a": [1.0]})
    positive = ParametricSystem([[1]], [[sp.Symbol("c", positive=True)]], [[1]],
                                [sp.Symbol("c", positive=True)])
    with pytest.raises(ad.ModelError, match="parameter c is declared positive, but its axis "
                       "has the value 0"):
        sweep(positive, {"c": [1.0, 0.0]})

    def asymmetric(a):
        M = np.broadcast_to(np.eye(2), (len(a), 2, 2)).copy()
        M[:, 0, 1] = a
        return M, np.eye(2), np.eye(2)

    with pytest.raises(ad.ModelError, match=r"model at grid point a=0.5: M is not symmetric"):
        sweep(asymmetric, {"a": [0.0, 0.5]}, parameters=["a"])
    with pytest.raises(ad.ModelError, match=r"holds 3 matrices for 2 point"):
        sweep(lambda a: (np.eye(2), np.eye(2), np.ones((3, 2, 2))), {"a": [0.0, 0.5]},
              parameters=["a"])


def test_missing_dask_gives_a_clear_message(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ImportError, match=r"install asymdesign\[distributed\]"):
        sweep(two_param(), {"s": [0.0], "d": [1.0]}, client="tcp://127.0.0.1:1")


# ------------------------------------------------------------------------------- Dask
@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cl:
        yield cl


def test_dask_client_gives_identical_arrays(cluster) -> None:
    from distributed import Client

    psys = two_param()
    psys.lambdify()  # compiled functions do not pickle: the model must be shipped as such
    grid = {"s": np.linspace(0, 4, 61), "d": np.linspace(-0.5, 3, 15)}
    local = sweep(psys, grid, exact=True, chunk_size=100)
    with Client(cluster) as client:
        remote = sweep(psys, grid, exact=True, chunk_size=100, client=client)
        assert_identical(local, remote)
        f = lambda a: (np.eye(2), np.eye(2), np.stack(  # noqa: E731 - pickled by value
            [np.array([[2.0, x], [-x, 1.0]]) for x in a]))
        grid1 = {"a": np.linspace(0, 2, 21)}
        assert_identical(sweep(f, grid1, parameters=["a"], chunk_size=4),
                         sweep(f, grid1, parameters=["a"], chunk_size=4, client=client))


def test_dask_scheduler_address(cluster) -> None:
    fam = AffineFamily(np.eye(3), np.diag([0.5, 1.0, 2.0]), np.diag([3.0, 2.0, 1.0]),
                       [[[0, 1, 0], [-1, 0, 0], [0, 0, 0]], [[0, 0, 1], [0, 0, 0], [-1, 0, 0]]],
                       ["u", "v"])
    grid = {"u": np.linspace(0, 2, 25), "v": np.linspace(0, 2, 9)}
    local = sweep(fam, grid, exact=True, chunk_size=50)
    remote = sweep(fam, grid, exact=True, chunk_size=50, client=cluster.scheduler_address)
    assert_identical(local, remote)


# ------------------------------------------------------------------------------- files, CLI
_EXAMPLE = (EXAMPLES / "sweep_two_param.toml").read_text(encoding="utf-8")
HEAD = _EXAMPLE[:_EXAMPLE.index("[sweep]")]
FIRST = HEAD.count("\n") + 2  # line of the first key in a rewritten [sweep] table


def line(k: int = 0) -> str:
    return f"line {FIRST + k}"


def write(tmp_path: Path, sweep_table: str, name: str = "study.toml") -> Path:
    head = HEAD
    path = tmp_path / name
    path.write_text(head + "[sweep]\n" + sweep_table, encoding="utf-8")
    return path


def test_load_sweep_study_examples() -> None:
    one = load_sweep_study(EXAMPLES / "sweep_two_dof.toml")
    assert list(one.grid) == ["s"] and len(one.grid["s"]) == 401 and one.exact
    two = load_sweep_study(EXAMPLES / "sweep_two_param.toml")
    assert list(two.grid) == ["s", "d"] and two.method == "best"
    assert json.loads(dumps_json(two.to_dict()))["parameters"] == ["s", "d"]


def test_study_axis_forms(tmp_path: Path) -> None:
    path = write(tmp_path, 'd = ["1/2", 1, 2.5]\ns = "pi/4"\nmethod = "shapiro"\n')
    study = load_sweep_study(path)
    assert list(study.grid) == ["d", "s"] and study.method == "shapiro" and not study.exact
    assert study.grid["d"].tolist() == [0.5, 1.0, 2.5]
    assert study.grid["s"].tolist() == [math.pi / 4]


@pytest.mark.parametrize(("table", "fragments"), [
    ("s = { start = 0, stop = 1, num = 0 }\n", ("sweep.s.num", "positive integer", line())),
    ("s = { start = 0, stop = 1 }\n", ("sweep.s", "missing num", line())),
    ("s = { start = 0, stop = 1, num = 3, step = 2 }\n", ("sweep.s.step", "unknown key",
                                                           line())),
    ("s = []\n", ("sweep.s", "empty list", line())),
    ("s = [0, \"x\"]\n", ("sweep.s[1]", line())),
    ("d = [1]\nspeed = 3\n", ("sweep.speed", "unknown key", line(1))),
    ("exact = 1\n", ("sweep.exact", "true or false", line())),
    ("method = \"fast\"\n", ("sweep.method", line())),
    ("s = [0, 1]\nd = [1, -2]\n", ("parameter d is declared positive",)),
    ("s = [0, 1]\n", ("no grid for parameter(s) d", "--grid")),
])
def test_cli_bad_grids_exit_2_naming_key_and_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], table: str, fragments) -> None:
    path = write(tmp_path, table)
    code = main(["sweep", str(path), "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert_one_line_error(err, *fragments)


@pytest.mark.parametrize(("option", "fragment"), [
    ("s=0:1", "--grid 's=0:1': expected NAME=MIN:MAX:NUM"),
    ("x=0:1:3", "--grid x: unknown parameter (declared: s, d)"),
    ("s=0:1:0", "--grid s: NUM must be a positive integer"),
    ("s=0:inf:3", "--grid s: MIN and MAX must be finite"),
])
def test_cli_bad_grid_options(tmp_path: Path, capsys: pytest.CaptureFixture[str], option: str,
                              fragment: str) -> None:
    code = main(["sweep", str(EXAMPLES / "sweep_two_param.toml"), "--grid", option])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert_one_line_error(err, fragment)


def test_cli_sweep_table_json_and_csv(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["sweep", str(EXAMPLES / "sweep_two_dof.toml"), "--quiet"])
    out, err = capsys.readouterr()
    assert (code, err) == (0, "")
    assert "401 points, 0 invalid" in out
    assert "certified but not stable: 0" in out
    assert "damping_weighted certification changes between s = (0.32, 0.33)" in out

    csv_path = tmp_path / "grid.csv"
    code = main(["sweep", str(EXAMPLES / "sweep_two_param.toml"), "--grid", "s=0:2:5",
                 "--grid", "d=0.5:1.5:3", "--no-exact", "--method", "damping_weighted",
                 "--chunk-size", "4", "--csv", str(csv_path), "--json"])
    out, err = capsys.readouterr()
    assert (code, err) == (0, "")
    payload = strict_json(out)
    assert payload["shape"] == [5, 3] and payload["abscissa"] is None
    assert payload["n_invalid"] == 0 and list(payload["verdict"]) == ["damping_weighted"]
    with open(csv_path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 15 and rows[1]["d"] == "1.0"
    assert list(rows[0])[-1] == "verdict_damping_weighted"


def test_cli_subprocess_run(tmp_path: Path) -> None:
    csv_path = tmp_path / "two_param.csv"
    proc = subprocess.run(
        [sys.executable, "-m", "asymdesign", "sweep", str(EXAMPLES / "sweep_two_param.toml"),
         "--grid", "d=0.5:2:4", "--csv", str(csv_path), "--progress"],
        capture_output=True, text=True, env=subprocess_env(), timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "324 points" in proc.stdout and "certified but not stable: 0" in proc.stdout
    assert "Traceback" not in proc.stderr and "sweep" in proc.stderr  # the progress bar
    with open(csv_path, newline="", encoding="utf-8") as fh:
        assert sum(1 for _ in csv.DictReader(fh)) == 81 * 4
    bad = write(tmp_path, "s = { min = 0, max = 1, num = -1 }\n", "bad.toml")
    proc = subprocess.run([sys.executable, "-m", "asymdesign", "sweep", str(bad)],
                          capture_output=True, text=True, env=subprocess_env(), timeout=120,
                          check=False)
    assert proc.returncode == 2 and proc.stdout == ""
    assert_one_line_error(proc.stderr, "sweep.s.num", line())
