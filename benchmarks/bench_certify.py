"""Time the sufficient certificates against exact eigenvalue computations on dense systems.

For each size ``n`` a random, well-posed system ``M p'' + Kd p' + Kp p = 0`` is built (seeded:
``M``, ``Kd``, ``Ks`` SPD with moderate condition numbers, a skew part ``Ka`` of half the
damping-weighted admissible size, so the system is certified and stable) and, in the same run,
the script times

* ``certify(system, "best")`` and ``certify(system, "shapiro")``: the certificates;
* ``spectral_abscissa(system, "pencil")``: QZ on the 2n x 2n pencil
  (docs/theory.md, "Exact references");
* ``spectral_abscissa(system, "whitened")``: QR on the mass-whitened 2n x 2n companion matrix;
* ``numpy.linalg.eigvals(F)`` with ``F = [[0, I], [-M^{-1} Kp, -M^{-1} Kd]]`` formed by
  ``scipy.linalg.cho_solve`` (the "usual tool"; the time includes forming ``F``).

Each time is the best of ``--repeat`` runs (``time.perf_counter``). The table gives the times and
the ratios exact / ``certify(best)``. Nothing is asserted about the times: this is a measurement,
not a test. Usage::

    python benchmarks/bench_certify.py                      # n = 100, 500, 1000, 2000
    python benchmarks/bench_certify.py --sizes 100 500 --repeat 5 --csv bench.csv
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import scipy
import scipy.linalg as la

try:
    import asymdesign as ad
except ImportError:  # running from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import asymdesign as ad

DEFAULT_SIZES = (100, 500, 1000, 2000)
#: Sizes from this one up are timed once by default (QZ on 2n = 4000 takes minutes).
LARGE_N = 2000
SEED = 20240601

#: (key, column title) of the timed operations, in table order.
OPERATIONS = (
    ("certify_best", "certify best"),
    ("certify_shapiro", "certify shapiro"),
    ("sa_pencil", "QZ pencil"),
    ("sa_whitened", "QR whitened"),
    ("numpy_eigvals", "numpy eigvals"),
)
EXACT = ("sa_pencil", "sa_whitened", "numpy_eigvals")


# ---------------------------------------------------------------------------------------------
# the system
# ---------------------------------------------------------------------------------------------
def _spd(rng: np.random.Generator, n: int, cond: float, scale: float) -> np.ndarray:
    """SPD matrix with eigenvalues log-spaced in ``scale * [1/cond, 1]`` (random eigenvectors)."""
    Q, R = np.linalg.qr(rng.standard_normal((n, n)))
    Q *= np.sign(np.diag(R))
    d = scale * np.geomspace(1.0 / cond, 1.0, n)
    A = (Q * d) @ Q.T
    return 0.5 * (A + A.T)


def random_system(n: int, seed: int = SEED) -> ad.System:
    """A seeded, certified and stable random system of size ``n`` (dense)."""
    rng = np.random.default_rng(seed + n)
    M = _spd(rng, n, 1e2, 1.0)
    Kd = _spd(rng, n, 1e2, 1.0)
    Ks = _spd(rng, n, 1e3, 10.0)
    S = rng.standard_normal((n, n))
    S = S - S.T
    unit = ad.System(M, Kd, Ks + S)
    scale = 0.5 * ad.certify(unit, "damping_weighted").admissible_scale
    return ad.System(M, Kd, Ks + scale * S, name=f"bench n={n}")


def usual_tool(system: ad.System) -> np.ndarray:
    """Eigenvalues of ``[[0, I], [-M^{-1} Kp, -M^{-1} Kd]]`` by ``numpy.linalg.eigvals``."""
    n = system.n
    factor = la.cho_factor(np.asarray(system.M), lower=True)
    MinvKp = la.cho_solve(factor, np.asarray(system.Kp))
    MinvKd = la.cho_solve(factor, np.asarray(system.Kd))
    F = np.block([[np.zeros((n, n)), np.eye(n)], [-MinvKp, -MinvKd]])
    return np.linalg.eigvals(F)


# ---------------------------------------------------------------------------------------------
# timing and reporting
# ---------------------------------------------------------------------------------------------
def best_time(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    """Smallest wall time of ``repeat`` calls (``time.perf_counter``) and the last result."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_size(n: int, repeat: int) -> dict[str, object]:
    system = random_system(n)
    ops: dict[str, Callable[[], object]] = {
        "certify_best": lambda: ad.certify(system, "best"),
        "certify_shapiro": lambda: ad.certify(system, "shapiro"),
        "sa_pencil": lambda: ad.spectral_abscissa(system, "pencil"),
        "sa_whitened": lambda: ad.spectral_abscissa(system, "whitened"),
        "numpy_eigvals": lambda: float(np.max(usual_tool(system).real)),
    }
    row: dict[str, object] = {"n": n, "repeat": repeat}
    results: dict[str, object] = {}
    for key, fn in ops.items():
        row[key], results[key] = best_time(fn, repeat)
        print(f"  n={n}: {key:<16} {row[key]:10.4f} s", file=sys.stderr, flush=True)
    for key in EXACT:
        row[f"ratio_{key}"] = row[key] / row["certify_best"]
    best = results["certify_best"]
    row["certified"] = best.certified
    row["method"] = best.method
    abscissas = [results[key] for key in EXACT]
    row["abscissa"] = abscissas[0]
    row["abscissa_spread"] = max(abscissas) - min(abscissas)
    return row


def machine_info() -> list[str]:
    """One line each: platform, CPU, cores, library versions, BLAS/LAPACK and threading."""
    lines = [f"python {platform.python_version()} on {platform.platform()}"]
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    lines.append(f"cpu: {cpu or 'unknown'}; {os.cpu_count()} logical cores, {usable} usable")
    lines.append(f"numpy {np.__version__}, scipy {scipy.__version__}, asymdesign {ad.__version__}")
    try:
        import threadpoolctl

        for pool in threadpoolctl.threadpool_info():
            lines.append(
                f"threadpool: {pool.get('internal_api')} {pool.get('version')} "
                f"({pool.get('user_api')}, {pool.get('num_threads')} threads, "
                f"{pool.get('architecture', '?')})"
            )
    except ImportError:
        try:
            deps = np.show_config(mode="dicts").get("Build Dependencies", {})
        except TypeError:  # numpy < 1.25: no mode argument
            deps = {}
        for kind in ("blas", "lapack"):
            info = deps.get(kind, {})
            if info:
                conf = info.get("openblas configuration", "")
                name, version = info.get("name"), info.get("version")
                lines.append(f"numpy {kind}: {name} {version} {conf}".rstrip())
        if not deps:
            lines.append("numpy BLAS: unknown (install threadpoolctl for details)")
    env = {k: os.environ[k] for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
           if k in os.environ}
    lines.append(f"thread environment: {env or 'not set'}")
    return lines


def format_table(rows: Sequence[dict[str, object]]) -> str:
    head = ["n", "rep", *(title + " [s]" for _, title in OPERATIONS),
            "QZ/cert", "QR/cert", "numpy/cert", "best", "abscissa"]
    body = []
    for r in rows:
        body.append([
            str(r["n"]), str(r["repeat"]),
            *(f"{r[key]:.4g}" for key, _ in OPERATIONS),
            *(f"{r[f'ratio_{key}']:.3g}" for key in EXACT),
            f"{r['method']} ({'certified' if r['certified'] else 'not certified'})",
            f"{r['abscissa']:.6g} (spread {r['abscissa_spread']:.1e})",
        ])
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(head)]

    def fmt(cells: Sequence[str]) -> str:
        return "  ".join(c.rjust(w) for c, w in zip(cells, widths, strict=True))

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([fmt(head), rule, *(fmt(b) for b in body)])


def write_csv(path: str, rows: Sequence[dict[str, object]]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sizes", type=int, nargs="+", default=list(DEFAULT_SIZES),
                   help=f"system sizes n (default: {' '.join(map(str, DEFAULT_SIZES))})")
    p.add_argument("--repeat", type=int, default=None,
                   help=f"timed runs per operation, the best is reported "
                        f"(default: 3, and 1 for n >= {LARGE_N})")
    p.add_argument("--csv", metavar="PATH", default=None, help="also write the results as CSV")
    args = p.parse_args(argv)
    if any(n < 1 for n in args.sizes):
        p.error("sizes must be positive")
    if args.repeat is not None and args.repeat < 1:
        p.error("--repeat must be at least 1")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    info = machine_info()
    print("asymdesign benchmark: certificates vs exact eigenvalues (dense, best of repeats)")
    for line in info:
        print(f"  {line}")
    rows = []
    for n in args.sizes:
        repeat = args.repeat if args.repeat is not None else (1 if n >= LARGE_N else 3)
        rows.append(bench_size(n, repeat))
    print()
    print(format_table(rows))
    print("\nratios: exact time / certify(best) time; numpy eigvals includes forming M^{-1}Kp, "
          "M^{-1}Kd by cho_solve.")
    if args.csv:
        write_csv(args.csv, rows)
        print(f"wrote {args.csv}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
