"""BLAS threads inside certify: one thread (the library's default) beside OpenBLAS's own setting.

Each case runs in a fresh process, once with ``ASYMDESIGN_BLAS_THREADS=1`` (the default) and once
with ``ASYMDESIGN_BLAS_THREADS=default`` (OpenBLAS's own threads), in the same run, and prints
wall-clock and CPU time side by side. Report the machine's load beside the figures: the gap
between the two columns grows with the load.

    python benchmarks/bench_threads.py                    # every case
    python benchmarks/bench_threads.py --cases small dense --dense-n 500
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

CASES = ("small", "dense", "eigvals", "sparse")


def run_case(case: str, dense_n: int, chain: int, repeat: int) -> dict:
    """Time one case in this process; a dict of figures."""
    import resource

    import numpy as np

    import asymdesign as ad
    from asymdesign.examples import friction_chain

    if case == "small":
        s = ad.System(np.diag([1.0, 2.0]), [[0.4, 0.1], [0.1, 0.3]], [[3.0, -0.25], [-0.75, 2.0]])
        ad.certify(s, proofs=False)
        calls, f = repeat, (lambda: ad.certify(s, proofs=False))
    elif case in ("dense", "eigvals"):
        rng = np.random.default_rng(0)
        n = dense_n
        a, b, c = (rng.standard_normal((n, n)) for _ in range(3))
        skew = 0.01 * rng.standard_normal((n, n))
        s = ad.System(a @ a.T / n + np.eye(n), b @ b.T / n + np.eye(n),
                      c @ c.T / n + 5 * np.eye(n) + skew - skew.T)
        calls = 1
        if case == "dense":
            f = lambda: ad.certify(s, proofs=False)  # noqa: E731
        else:
            from asymdesign.threads import limited_blas

            F = s.to_state_space()

            def f():
                with limited_blas():
                    np.linalg.eigvals(F)
    else:
        s = friction_chain(chain)
        calls, f = 1, (lambda: ad.certify(s))
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(calls):
        f()
    wall, cpu = (time.perf_counter() - t0) / calls, (time.process_time() - c0) / calls
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"case": case, "wall": wall, "cpu": cpu, "rss_mb": rss, "calls": calls}


def measure(case: str, setting: str, args: argparse.Namespace) -> dict:
    """Run one case in a fresh process with ``ASYMDESIGN_BLAS_THREADS=setting``."""
    env = dict(os.environ, ASYMDESIGN_BLAS_THREADS=setting)
    env.pop("OPENBLAS_NUM_THREADS", None)
    out = subprocess.run(
        [sys.executable, __file__, "--child", case, "--dense-n", str(args.dense_n),
         "--chain", str(args.chain), "--repeat", str(args.repeat)],
        env=env, capture_output=True, text=True, check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES))
    p.add_argument("--dense-n", type=int, default=1000)
    p.add_argument("--chain", type=int, default=50_000, help="friction_chain(N): n = 2 N")
    p.add_argument("--repeat", type=int, default=500, help="calls of the small case")
    p.add_argument("--child", choices=CASES, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        print(json.dumps(run_case(args.child, args.dense_n, args.chain, args.repeat)))
        return
    print(f"load average {os.getloadavg()[0]:.1f} at start, {os.cpu_count()} cores")
    print(f"{'case':10s} {'1 thread wall':>14s} {'cpu':>9s} {'default wall':>13s} {'cpu':>9s}"
          f" {'wall ratio':>10s}")
    for case in args.cases:
        one, default = measure(case, "1", args), measure(case, "default", args)
        print(f"{case:10s} {one['wall']:14.4g} {one['cpu']:9.4g} {default['wall']:13.4g} "
              f"{default['cpu']:9.4g} {default['wall'] / one['wall']:10.2f}")
    print(f"load average {os.getloadavg()[0]:.1f} at end (times in seconds per call)")


if __name__ == "__main__":
    main()
