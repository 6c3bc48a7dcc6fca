"""Time the rigorous eigenvalue enclosures against plain float eigenvalues (docs/theory.md,
"Eigenvalue enclosures").

For each size ``n`` a seeded random dense system is built (``M``, ``Kd``, ``Ks`` symmetric
positive definite with condition numbers 1e2, 1e2, 1e3, a skew part of half the damping-weighted
admissible size, so the system is stable), and in the same run the script times

* ``asymdesign.proofs.enclosure(system)``: the ball solve, the ``2n x 2n`` ball companion and
  Arb's verified eigensolver, with the precision loop (the table gives the bits it needed);
* ``numpy.linalg.eigvals(F)`` of the same companion ``F = [[0, I], [-M^{-1} Kp, -M^{-1} Kd]]``,
  formed by ``scipy.linalg.cho_solve`` (the time includes forming ``F``).

Each time is the best of ``--repeat`` runs (``time.perf_counter``); ``ratio`` is enclosure /
numpy. The table also gives the verdict, the width of the proved abscissa interval and the
largest ball radius. Measurements, not tests: nothing is asserted. Usage::

    python benchmarks/bench_enclosure.py                    # n = 5, 10, 20, 30
    python benchmarks/bench_enclosure.py --sizes 20 40 50 --repeat 1
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import scipy.linalg as la

try:
    import asymdesign as ad
except ImportError:  # running from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import asymdesign as ad

import flint

from asymdesign.proofs import ENCLOSURE_MAX_N, enclosure

DEFAULT_SIZES = (5, 10, 20, 30)
SEED = 20240601


def _spd(rng: np.random.Generator, n: int, cond: float, scale: float) -> np.ndarray:
    Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
    return scale * (Q @ np.diag(np.geomspace(1.0, cond, n)) @ Q.T)


def random_system(n: int, seed: int = SEED) -> ad.System:
    """A seeded, stable random system of size ``n`` (the recipe of ``bench_certify.py``)."""
    rng = np.random.default_rng(seed + n)
    M, Kd, Ks = _spd(rng, n, 1e2, 1.0), _spd(rng, n, 1e2, 1.0), _spd(rng, n, 1e3, 10.0)
    S = rng.standard_normal((n, n))
    S = S - S.T
    scale = 0.5 * ad.certify(ad.System(M, Kd, Ks + S), "damping_weighted").admissible_scale
    return ad.System(M, Kd, Ks + scale * S, name=f"bench n={n}")


def numpy_eigvals(system: ad.System) -> np.ndarray:
    """Eigenvalues of ``[[0, I], [-M^{-1} Kp, -M^{-1} Kd]]`` by ``numpy.linalg.eigvals``."""
    n = system.n
    factor = la.cho_factor(np.asarray(system.M), lower=True)
    F = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-la.cho_solve(factor, np.asarray(system.Kp)),
                   -la.cho_solve(factor, np.asarray(system.Kd))]])
    return np.linalg.eigvals(F)


def best_time(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    """Smallest wall time of ``repeat`` calls and the last result."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def machine_info() -> list[str]:
    threads = {k: os.environ.get(k, "unset") for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    return [f"python {platform.python_version()}, numpy {np.__version__}, "
            f"python-flint {flint.__version__} (flint threads {flint.ctx.threads})",
            f"{platform.machine()}, {os.cpu_count()} cores; "
            + ", ".join(f"{k}={v}" for k, v in threads.items())]


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=list(DEFAULT_SIZES))
    p.add_argument("--repeat", type=int, default=3, help="timed runs, the best is reported")
    args = p.parse_args(argv)
    print("rigorous eigenvalue enclosures (asymdesign.proofs.enclosure) vs numpy.linalg.eigvals")
    for line in machine_info():
        print(f"  {line}")
    head = (f"{'n':>4} {'enclosure s':>12} {'bits':>5} {'stable':>7} {'abscissa width':>15} "
            f"{'max radius':>11} {'numpy s':>10} {'ratio':>8}")
    print(head)
    for n in args.sizes:
        system = random_system(n)
        limit = max(n, ENCLOSURE_MAX_N)
        t_enc, enc = best_time(lambda s=system, m=limit: enclosure(s, max_n=m), args.repeat)
        t_np, _ = best_time(lambda s=system: numpy_eigvals(s), max(args.repeat, 5))
        width = enc.abscissa_hi - enc.abscissa_lo
        radius = float(enc.radii.max()) if enc.radii.size else float("inf")
        print(f"{n:>4} {t_enc:>12.4f} {enc.prec:>5} {enc.stable!s:>7} {width:>15.3g} "
              f"{radius:>11.3g} {t_np:>10.2e} {t_enc / t_np:>8.0f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
