"""The asymdesign benchmark suite: ``python -m benchmarks`` (or ``make bench``).

Four sections, every comparison measured side by side in the same run; tables are printed and
written as CSV to ``--out`` (default ``bench_results/``). Measurements, not tests: nothing is
asserted about times.

(a) ``dense``   dense ``certify`` vs exact eigenvalues (``numpy.linalg.eigvals`` of the first-order
                matrix, ``scipy.linalg.eigvals`` QZ on the pencil), python-control ``poles()`` and
                the Lyapunov solver ``scipy.linalg.solve_continuous_lyapunov``.
(b) ``sparse``  the banded friction-coupled chain (``asymdesign.examples.friction_chain``): sparse
                ``certify`` time and peak memory (each size in a fresh subprocess; ``ru_maxrss``),
                beside the shift-invert Arnoldi estimate of the rightmost eigenvalues and, for
                small sizes, the dense path and dense eigenvalues.
(c) ``batch``   batched 2-DOF and 3-DOF ``certify_batch`` on ``--points`` systems vs a Python loop
                over ``certify`` and over ``numpy.linalg.eigvals`` (the loops run on
                ``--loop-points`` systems unless ``--full``; per-point times are reported).
(d) ``dask``    ``sweep`` on a ``dask.distributed.LocalCluster`` vs the local run (identical
                arrays checked).

Usage::

    python -m benchmarks                      # every section, default sizes
    python -m benchmarks batch sparse --full  # chosen sections, full-size loops
    python -m benchmarks dense --dense-sizes 100 500 1000 2000 4000 --qz-max 1000
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import scipy.linalg as la

ROOT = Path(__file__).resolve().parents[1]
try:
    import asymdesign as ad
except ImportError:  # source checkout without installation
    sys.path.insert(0, str(ROOT / "src"))
    import asymdesign as ad

from benchmarks.bench_certify import best_time as timed  # noqa: E402
from benchmarks.bench_certify import machine_info, random_system, usual_tool  # noqa: E402

SECTIONS = ("dense", "sparse", "batch", "dask")


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def table(title: str, rows: Sequence[dict[str, object]], columns: Sequence[str]) -> str:
    """A plain-text table of ``rows`` restricted to ``columns``."""
    def cell(v: object) -> str:
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)

    body = [[cell(r.get(c, "")) for c in columns] for r in rows]
    widths = [max(len(c), *(len(b[i]) for b in body)) if body else len(c)
              for i, c in enumerate(columns)]
    line = "  ".join(c.rjust(w) for c, w in zip(columns, widths, strict=True))
    rule = "  ".join("-" * w for w in widths)
    rows_txt = ["  ".join(b[i].rjust(w) for i, w in enumerate(widths)) for b in body]
    return "\n".join([f"\n## {title}", line, rule, *rows_txt])


def write_csv(path: Path, rows: Sequence[dict[str, object]]) -> None:
    keys: list[str] = []
    for r in rows:
        keys.extend(k for k in r if k not in keys)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------
# (a) dense
# ---------------------------------------------------------------------------------------------
def first_order(system: ad.System) -> np.ndarray:
    n = system.n
    factor = la.cho_factor(np.asarray(system.M), lower=True)
    return np.block([[np.zeros((n, n)), np.eye(n)],
                     [-la.cho_solve(factor, np.asarray(system.Kp)),
                      -la.cho_solve(factor, np.asarray(system.Kd))]])


def bench_dense(sizes: Sequence[int], qz_max: int, lyap_max: int, control_max: int
                ) -> list[dict[str, object]]:
    try:
        import control
    except ImportError:
        control = None
    rows = []
    for n in sizes:
        system = random_system(n)
        rep = 3 if n <= 500 else 1
        row: dict[str, object] = {"n": n}
        row["certify_s"], cert = timed(lambda s=system: ad.certify(s), rep)
        row["certified"] = cert.certified
        row["numpy_eigvals_s"], lam = timed(lambda s=system: usual_tool(s), rep)
        row["abscissa"] = float(np.max(lam.real))
        if n <= qz_max:
            row["qz_pencil_s"], _ = timed(lambda s=system: ad.spectral_abscissa(s), rep)
        if control is not None and n <= control_max:
            def poles(s=system):
                F = first_order(s)
                sys_ = control.ss(F, np.zeros((2 * s.n, 1)), np.zeros((1, 2 * s.n)), 0)
                return sys_.poles()
            row["control_poles_s"], _ = timed(poles, rep)
        if n <= lyap_max:
            def lyap(s=system):
                F = first_order(s)
                return la.solve_continuous_lyapunov(F.T, -np.eye(2 * s.n))
            row["lyapunov_s"], _ = timed(lyap, rep)
        for key in ("numpy_eigvals_s", "qz_pencil_s", "control_poles_s", "lyapunov_s"):
            if key in row:
                row[key.replace("_s", "/certify")] = row[key] / row["certify_s"]
        log(f"  dense n={n}: {row}")
        rows.append(row)
    return rows


# ---------------------------------------------------------------------------------------------
# (b) sparse (each size in a fresh process for its peak memory)
# ---------------------------------------------------------------------------------------------
_SPARSE_CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, {src!r})
import numpy as np
import asymdesign as ad
from asymdesign.examples import friction_chain
from asymdesign.exact import rightmost_eigenvalues
n, what = {n}, {what!r}
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
out = {{"n": n, "rss_after_import_MB": base / 1024}}
t0 = time.perf_counter(); system = friction_chain(n // 2); out["build_s"] = time.perf_counter() - t0
if what == "certify":
    t0 = time.perf_counter(); c = ad.certify(system); out["certify_s"] = time.perf_counter() - t0
    out.update(verdict=c.verdict, ratio=c.ratio, band=c.tolerance, path="sparse"
               if ad.criteria.use_sparse_path(system) else "dense")
elif what == "arnoldi":
    t0 = time.perf_counter(); e = rightmost_eigenvalues(system)
    out["arnoldi_s"] = time.perf_counter() - t0; out["abscissa_estimate"] = e.abscissa
elif what == "dense":
    d = system.dense()
    t0 = time.perf_counter(); c = ad.certify(d); out["dense_certify_s"] = time.perf_counter() - t0
    t0 = time.perf_counter(); a = ad.spectral_abscissa(d, "whitened")
    out["dense_eigvals_s"] = time.perf_counter() - t0; out["abscissa"] = a
out["peak_rss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


def _child(n: int, what: str) -> dict[str, object]:
    code = _SPARSE_CHILD.format(src=str(ROOT / "src"), n=n, what=what)
    env = dict(os.environ)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, check=False)
    if proc.returncode != 0:
        return {"n": n, "error": proc.stderr.strip().splitlines()[-1:]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def bench_sparse(sizes: Sequence[int], dense_max: int, arnoldi_max: int
                 ) -> list[dict[str, object]]:
    rows = []
    for n in sizes:
        row = _child(n, "certify")
        if n <= arnoldi_max:
            arn = _child(n, "arnoldi")
            row["arnoldi_s"] = arn.get("arnoldi_s")
            row["arnoldi_peak_MB"] = arn.get("peak_rss_MB")
            row["abscissa_estimate"] = arn.get("abscissa_estimate")
        if n <= dense_max:
            d = _child(n, "dense")
            row["dense_certify_s"] = d.get("dense_certify_s")
            row["dense_eigvals_s"] = d.get("dense_eigvals_s")
            row["dense_abscissa"] = d.get("abscissa")
        log(f"  sparse n={n}: {row}")
        rows.append(row)
    return rows


# ---------------------------------------------------------------------------------------------
# (c) batched sweeps
# ---------------------------------------------------------------------------------------------
def batch_systems(n: int, N: int, seed: int = 7) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``N`` random well-posed ``n``-DOF systems: M, Kd SPD (shared structure), Kp varied."""
    rng = np.random.default_rng(seed + n)
    A = rng.standard_normal((N, n, n)) * 0.3
    M = np.eye(n) + A @ A.transpose(0, 2, 1) * 0.2
    B = rng.standard_normal((N, n, n)) * 0.3
    Kd = 0.5 * np.eye(n) + B @ B.transpose(0, 2, 1) * 0.2
    C = rng.standard_normal((N, n, n))
    Ks = 3.0 * np.eye(n) + 0.3 * (C + C.transpose(0, 2, 1))
    S = rng.standard_normal((N, n, n))
    Ka = rng.uniform(0.0, 1.5, (N, 1, 1)) * (S - S.transpose(0, 2, 1))
    return M, Kd, Ks + Ka


def bench_batch(points: int, loop_points: int) -> list[dict[str, object]]:
    rows = []
    for n in (2, 3):
        M, Kd, Kp = batch_systems(n, points)
        t_batch, res = timed(lambda M=M, Kd=Kd, Kp=Kp: ad.certify_batch(M, Kd, Kp), 1)
        k = min(loop_points, points)

        def loop_certify(k=k, M=M, Kd=Kd, Kp=Kp):
            return [ad.certify(ad.System(M[i], Kd[i], Kp[i])).certified for i in range(k)]

        def loop_eigvals(k=k, M=M, Kd=Kd, Kp=Kp, n=n):
            out = np.empty(k)
            eye, zero = np.eye(n), np.zeros((n, n))
            for i in range(k):
                F = np.block([[zero, eye], [-np.linalg.solve(M[i], Kp[i]),
                                            -np.linalg.solve(M[i], Kd[i])]])
                out[i] = np.linalg.eigvals(F).real.max()
            return out

        t_loop_c, certified_loop = timed(loop_certify, 1)
        t_loop_e, _ = timed(loop_eigvals, 1)
        agree = bool(np.array_equal(np.asarray(certified_loop),
                                    np.asarray(res.certified["best"][:k])))
        per_b = t_batch / points
        per_c, per_e = t_loop_c / k, t_loop_e / k
        row = {"n": n, "points": points, "batch_s": t_batch, "batch_us_per_point": per_b * 1e6,
               "loop_points": k, "loop_certify_s": t_loop_c, "loop_eigvals_s": t_loop_e,
               "loop_certify_us_per_point": per_c * 1e6, "loop_eigvals_us_per_point": per_e * 1e6,
               "eigvals_loop/batch": per_e / per_b, "certify_loop/batch": per_c / per_b,
               "certified_fraction": float(np.mean(res.certified["best"])),
               "verdicts_equal_on_loop_points": agree}
        log(f"  batch n={n}: {row}")
        rows.append(row)
    return rows


# ---------------------------------------------------------------------------------------------
# (d) Dask
# ---------------------------------------------------------------------------------------------
def bench_dask(side: int, workers: int) -> list[dict[str, object]]:
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        return [{"error": "dask[distributed] not installed (pip install asymdesign[distributed])"}]
    import sympy as sp

    from asymdesign.symbolic import ParametricSystem

    s, d = sp.symbols("s d")
    model = ParametricSystem([[1, 0], [0, 2]], [[sp.Rational(2, 5) * d, sp.Rational(1, 10) * d],
                                                [sp.Rational(1, 10) * d, sp.Rational(3, 10) * d]],
                             [[3, s - sp.Rational(1, 2)], [-s - sp.Rational(1, 2), 2]], [s, d])
    grid = {"s": np.linspace(0.0, 4.0, side), "d": np.linspace(0.2, 3.0, side)}
    t_local, local = timed(lambda: ad.sweep(model, grid, exact=True, progress=False), 1)
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(lambda: None)  # workers up before timing
        t_dask, dist = timed(lambda: ad.sweep(model, grid, exact=True, client=client,
                                              progress=False), 1)
    same = all(np.array_equal(getattr(local, k), getattr(dist, k), equal_nan=True)
               for k in ("alpha", "beta", "gamma", "gamma_d", "abscissa"))
    row = {"points": side * side, "workers": workers, "local_s": t_local, "dask_s": t_dask,
           "dask/local": t_dask / t_local, "identical": same}
    log(f"  dask: {row}")
    return [row]


# ---------------------------------------------------------------------------------------------
def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n")[0])
    p.add_argument("sections", nargs="*", metavar="SECTION",
                   help=f"sections to run, of {', '.join(SECTIONS)} (default: all)")
    p.add_argument("--out", default="bench_results", help="directory for the CSV files")
    p.add_argument("--dense-sizes", type=int, nargs="+", default=[100, 500, 1000, 2000])
    p.add_argument("--qz-max", type=int, default=1000, help="largest n timed with QZ")
    p.add_argument("--lyap-max", type=int, default=1000, help="largest n for the Lyapunov solver")
    p.add_argument("--control-max", type=int, default=2000, help="largest n for control.poles")
    p.add_argument("--sparse-sizes", type=int, nargs="+",
                   default=[1000, 10000, 100000, 200000])
    p.add_argument("--sparse-dense-max", type=int, default=2000)
    p.add_argument("--arnoldi-max", type=int, default=20000,
                   help="largest n for the Arnoldi estimate (n = 1e5 takes minutes)")
    p.add_argument("--points", type=int, default=1_000_000, help="batched systems per size")
    p.add_argument("--loop-points", type=int, default=20_000,
                   help="systems in the Python-loop baselines (all with --full)")
    p.add_argument("--full", action="store_true", help="loop baselines over every point")
    p.add_argument("--dask-side", type=int, default=1000, help="grid side of the Dask sweep")
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args(argv)
    unknown = [s for s in args.sections if s not in SECTIONS]
    if unknown:
        p.error(f"unknown section(s) {', '.join(unknown)}; choose from {', '.join(SECTIONS)}")
    sections = args.sections or list(SECTIONS)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print("# asymdesign benchmark suite")
    for line in machine_info():
        print(f"# {line}")
    loop_points = args.points if args.full else args.loop_points
    runs = {
        "dense": (lambda: bench_dense(args.dense_sizes, args.qz_max, args.lyap_max,
                                      args.control_max),
                  ["n", "certify_s", "numpy_eigvals_s", "numpy_eigvals/certify", "qz_pencil_s",
                   "qz_pencil/certify", "control_poles_s", "control_poles/certify",
                   "lyapunov_s", "lyapunov/certify", "certified"]),
        "sparse": (lambda: bench_sparse(args.sparse_sizes, args.sparse_dense_max,
                                        args.arnoldi_max),
                   ["n", "certify_s", "peak_rss_MB", "rss_after_import_MB", "verdict", "band",
                    "arnoldi_s", "arnoldi_peak_MB", "abscissa_estimate", "dense_certify_s",
                    "dense_eigvals_s", "dense_abscissa"]),
        "batch": (lambda: bench_batch(args.points, loop_points),
                  ["n", "points", "batch_s", "batch_us_per_point", "loop_points",
                   "loop_eigvals_us_per_point", "loop_certify_us_per_point",
                   "eigvals_loop/batch", "certify_loop/batch", "verdicts_equal_on_loop_points"]),
        "dask": (lambda: bench_dask(args.dask_side, args.workers),
                 ["points", "workers", "local_s", "dask_s", "dask/local", "identical"]),
    }
    for name in sections:
        fn, cols = runs[name]
        log(f"[{name}]")
        rows = fn()
        print(table(name, rows, cols), flush=True)
        write_csv(out / f"{name}.csv", rows)
    print(f"\nCSV written to {out}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
