"""What the criteria registry costs: certify and certify_batch against a baseline checkout.

The registry (``asymdesign.criteria``) evaluates every criterion through one vectorized
``interval`` function and one verdict rule, for one system and for a stack alike. This script
times, in the same run and on the same machine,

* ``certify(system)`` (``"best"``: every criterion) for n = 3 and n = 50,
* the verdict alone (``certificate_from_invariants``, or ``criteria._certificate`` in a checkout
  from before the registry) on fixed figures,
* ``certify_batch`` on 10^4 and 10^5 systems with n = 2 and on 10^4 with n = 3,

for the code of this checkout and, with ``--baseline DIR``, for the source tree in ``DIR`` (a
checkout of an earlier commit: ``git worktree add /tmp/base <commit>``), each in a fresh
subprocess with ``OPENBLAS_NUM_THREADS=1``. Median of ``--repeat`` runs. Measurements, not
tests; state the machine's load beside them. Usage::

    python benchmarks/bench_registry.py --baseline /tmp/base
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_MEASURE = r"""
import json, statistics, sys, time
import numpy as np
import asymdesign as ad
from asymdesign import examples
import asymdesign.criteria as C

repeat = int(sys.argv[1])
verdict = getattr(C, "certificate_from_invariants", None) or getattr(C, "_certificate")

def median_time(fn, inner):
    fn()
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        runs.append((time.perf_counter() - t0) / inner)
    return statistics.median(runs)

rng = np.random.default_rng(20261218)
def spd(n):  # exactly symmetric (a skew part in M or Kd sends an item to the per-system path)
    Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
    A = Q @ np.diag(10.0 ** rng.uniform(-1, 1, n)) @ Q.T
    return 0.5 * (A + A.T)
def system(n):
    S = rng.standard_normal((n, n))
    return ad.System(spd(n), spd(n), spd(n) + 0.01 * (S - S.T))

s3, s50 = examples.grasp3(0.3), system(50)
inv = ad.invariants(s3)
out = {
    "certify n=3 [ms]": 1e3 * median_time(lambda: ad.certify(s3), 200),
    "certify n=50 [ms]": 1e3 * median_time(lambda: ad.certify(s50), 20),
    "verdict only [us]": 1e6 * median_time(lambda: verdict(inv, "damping_weighted", 1e-9), 2000),
}
for N, n in ((10_000, 2), (100_000, 2), (10_000, 3)):
    stack = [system(n) for _ in range(min(N, 2000))]
    M, Kd, Kp = (np.stack([np.asarray(getattr(x, k)) for x in stack]) for k in ("M", "Kd", "Kp"))
    reps = -(-N // len(stack))
    M, Kd, Kp = (np.concatenate([X] * reps)[:N] for X in (M, Kd, Kp))
    out[f"certify_batch N={N} n={n} [s]"] = median_time(lambda: ad.certify_batch(M, Kd, Kp), 1)
print(json.dumps(out))
"""


def measure(src: Path, repeat: int) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(src), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    done = subprocess.run([sys.executable, "-c", _MEASURE, str(repeat)], env=env, check=True,
                          capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, help="source checkout to compare with")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    here = measure(ROOT / "src", args.repeat)
    base = measure(args.baseline / "src", args.repeat) if args.baseline else None
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    head = f"{'measurement':<34}{'this checkout':>15}"
    print(head + (f"{'baseline':>12}{'ratio':>9}" if base else ""))
    for key, value in here.items():
        line = f"{key:<34}{value:>15.4g}"
        if base:
            line += f"{base[key]:>12.4g}{value / base[key]:>9.2f}"
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
