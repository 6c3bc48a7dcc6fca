"""The verified proofs: speed beside plain eigenvalues, tightness, and soundness on many systems
(docs/theory.md, "Lyapunov certificates" and "Eigenvalue enclosures").

Three sections, measured in one run; nothing is asserted (measurements, not tests).

``speed``
    ``certify(system, "lyapunov")`` (candidate + rigorous proof) beside
    ``numpy.linalg.eigvals`` of the same system's ``2n x 2n`` first-order matrix
    (``System.to_state_space()``, formed by Cholesky solves; the time includes forming it), at
    ``--sizes`` (default 100, 500, 1000), best of ``--repeat``; and the enclosure at n = 20.
``tightness``
    Random well-conditioned families ``(M, Kd, Ks + t S)`` of size n = 2, 10, 50: the exact
    crossing ``t*`` of the spectral abscissa (Brent to 1e-15) and whether the proof holds at
    ``t* (1 - 10^-k)`` for k = 2, 4, 6, 8 and fails at ``t* (1 + 10^-9)``.
``intervals``
    ``--families`` random affine one-parameter families: ``certify_interval`` on ``[0, 2 t*]``;
    both ends of every proved piece judged by the enclosure, five interior samples by the
    float spectral abscissa; the proved fraction of ``t*``.
``soundness``
    ``--systems`` random systems n = 2..6 (default 10000): near the exact boundary
    (``t* (1 +- 10^-k)``, k = 3, 6, 10, 13), badly conditioned ``M`` (up to 1e12), scalings over
    twelve decades. Every Lyapunov certificate is judged by the ball-arithmetic enclosure
    (python-flint, input floats exact); a certificate on a system the enclosure proves unstable
    is a false certificate. The table counts certified, judged, undecided by the oracle and
    false certificates.

Usage::

    python benchmarks/bench_proofs.py                     # every section
    python benchmarks/bench_proofs.py speed --sizes 100 500
    python benchmarks/bench_proofs.py soundness --systems 2000
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

try:
    import asymdesign as ad
except ImportError:  # running from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import asymdesign as ad

from asymdesign.proofs import enclosure, lyapunov_proof


def _spd(rng: np.random.Generator, n: int, cond: float, scale: float) -> np.ndarray:
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    d = np.exp(rng.uniform(0.0, np.log(cond), n))
    d[0], d[-1] = 1.0, cond
    A = (Q * (scale * d)) @ Q.T
    return 0.5 * (A + A.T)


def _family(rng: np.random.Generator, n: int, log_cond: float, log_scale: float,
            crossing: bool = True):
    conds = 10.0 ** rng.uniform(0.0, log_cond, 3)
    scales = 10.0 ** rng.uniform(-log_scale, log_scale, 3)
    M, Kd, Ks = (_spd(rng, n, c, s) for c, s in zip(conds, scales, strict=True))
    A = rng.standard_normal((n, n))
    S = (A - A.T) / max(np.linalg.norm(A - A.T, 2), 1e-300) * np.linalg.norm(Ks, 2)

    def system(t: float) -> ad.System:
        return ad.System(M, Kd, Ks + t * S)

    if not crossing:
        return system, None
    if not ad.spectral_abscissa(system(0.0)) < 0:  # float trouble at the start: skip
        return system, None
    hi = 1.0
    while ad.spectral_abscissa(system(hi)) < 0:
        hi *= 4.0
        if hi > 1e8:
            return system, None
    return system, brentq(lambda t: ad.spectral_abscissa(system(t)), 0.0, hi, xtol=1e-15,
                          rtol=1e-15)


def _best_time(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def speed(sizes: list[int], repeat: int) -> None:
    print("speed: certify(method='lyapunov') vs numpy.linalg.eigvals of the first-order matrix")
    print(f"{'n':>6} {'lyapunov s':>11} {'eigvals s':>10} {'ratio':>7}  verdict")
    rng = np.random.default_rng(7)
    for n in sizes:
        make, _ = _family(rng, n, 1.0, 0.0, crossing=False)  # no Brent search at large n
        system = make(0.05)  # a small circulatory part: stable unless the verdict says not
        cert = ad.certify(system, "lyapunov")
        t_lyap = _best_time(lambda s=system: ad.certify(s, "lyapunov"), repeat)
        t_eig = _best_time(lambda s=system: np.linalg.eigvals(s.to_state_space()), repeat)
        print(f"{n:>6} {t_lyap:>11.3f} {t_eig:>10.3f} {t_lyap / t_eig:>7.2f}  {cert.verdict}")
    make, t_star = _family(np.random.default_rng(3), 20, 1.0, 0.0)
    system = make(0.5 * t_star)
    t_enc = _best_time(lambda: enclosure(system), repeat)
    t_eig = _best_time(lambda: np.linalg.eigvals(system.to_state_space()), repeat)
    print(f"enclosure n = 20: {t_enc:.3f} s (eigvals {t_eig:.4f} s), "
          f"{enclosure(system).reason}")
    print()


def tightness() -> None:
    print("tightness: the proof at t* (1 - 10^-k) and beyond t* (random families, cond <= 10)")
    ks = (2, 4, 6, 8)
    print(f"{'n':>4} {'t*':>12} " + " ".join(f"{'1-1e-' + str(k):>9}" for k in ks)
          + f" {'1+1e-9':>9}")
    for n in (2, 10, 50):
        make, t_star = _family(np.random.default_rng(100 + n), n, 1.0, 0.0)
        if t_star is None:
            print(f"{n:>4} no crossing below t = 1e8")
            continue
        cells = ["proved" if lyapunov_proof(make(t_star * (1 - 10.0 ** -k))).certified
                 else "-" for k in ks]
        beyond = "PROVED" if lyapunov_proof(make(t_star * (1 + 1e-9))).certified else "refused"
        print(f"{n:>4} {t_star:>12.6g} " + " ".join(f"{c:>9}" for c in cells) + f" {beyond:>9}")
    print()


def soundness(count: int, seed: int) -> None:
    print(f"soundness: {count} random systems, Lyapunov certificates judged by enclosures")
    rng = np.random.default_rng(seed)
    stats = {"certified": 0, "judged stable": 0, "oracle undecided": 0, "FALSE": 0,
             "near boundary": 0, "skipped (no crossing)": 0}
    t0 = time.perf_counter()
    for i in range(count):
        if i and i % 250 == 0:  # running counts, so that an interrupted run still reports
            print(f"  after {i} systems: " + ", ".join(f"{k} {v}" for k, v in stats.items()),
                  flush=True)
        n = int(rng.integers(2, 7))
        log_cond = float(rng.choice([1.0, 6.0, 12.0]))
        make, t_star = _family(rng, n, log_cond, 6.0)
        if t_star is None:
            stats["skipped (no crossing)"] += 1
            continue
        if i % 2 == 0:
            k = float(rng.choice([3.0, 6.0, 10.0, 13.0]))
            t = t_star * (1.0 + float(rng.choice([-1.0, 1.0])) * 10.0 ** -k)
            stats["near boundary"] += 1
        else:
            t = t_star * float(rng.uniform(0.0, 3.0))
        system = make(t)
        if not lyapunov_proof(system).certified:
            continue
        stats["certified"] += 1
        judge = enclosure(system, time_budget=10.0)
        if judge.stable is True:
            stats["judged stable"] += 1
        elif judge.stable is False:
            stats["FALSE"] += 1
            print(f"  FALSE CERTIFICATE: system {i}, n = {n}, t/t* = {t / t_star!r}")
        else:
            stats["oracle undecided"] += 1
    for key, value in stats.items():
        print(f"  {key:>22}: {value}")
    print(f"  {time.perf_counter() - t0:.1f} s")
    print()


def intervals(count: int, seed: int) -> None:
    print(f"intervals: {count} random affine families t -> (M, Kd, Ks + t S), certify_interval "
          "on [0, 2 t*], every proved piece judged")
    from asymdesign.design.family import AffineFamily

    rng = np.random.default_rng(seed)
    stats = {"families": 0, "pieces": 0, "ends judged stable": 0, "ends undecided": 0,
             "samples stable": 0, "FALSE": 0}
    fractions = []
    t0 = time.perf_counter()
    for _ in range(count):
        n = int(rng.integers(2, 5))
        make, t_star = _family(rng, n, float(rng.choice([1.0, 4.0])), 3.0)
        if t_star is None:
            continue
        base, unit = make(0.0), make(1.0)
        fam = AffineFamily(base.M, base.Kd, base.Kp, [np.asarray(unit.Kp) - np.asarray(base.Kp)])
        proof = ad.certify_interval(fam, 0.0, 2.0 * t_star, time_budget=20.0)
        stats["families"] += 1
        if proof.proved_upto is not None:
            fractions.append(proof.proved_upto / t_star)
        for a, b in proof.pieces:
            stats["pieces"] += 1
            for t in (a, b):
                judge = enclosure(fam.at([t]), time_budget=5.0).stable
                key = {True: "ends judged stable", None: "ends undecided"}.get(judge, "FALSE")
                stats[key] += 1
                if judge is False:
                    print(f"  FALSE: piece [{a!r}, {b!r}] end {t!r} proved unstable")
            for t in np.linspace(a, b, 7)[1:-1]:
                if ad.spectral_abscissa(fam.at([t])) < 0:
                    stats["samples stable"] += 1
                else:
                    stats["FALSE"] += 1
                    print(f"  FALSE?: sample {t!r} in [{a!r}, {b!r}] not stable in floats")
    for key, value in stats.items():
        print(f"  {key:>22}: {value}")
    if fractions:
        print(f"  proved fraction of t*: min {min(fractions):.7f}, median "
              f"{float(np.median(fractions)):.7f}")
    print(f"  {time.perf_counter() - t0:.1f} s")
    print()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sections = ["speed", "tightness", "soundness", "intervals"]
    parser.add_argument("sections", nargs="*", default=sections, choices=sections)
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 500, 1000])
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--systems", type=int, default=10000)
    parser.add_argument("--families", type=int, default=100)
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load "
          f"{load:.2f}, OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}")
    print()
    if "speed" in args.sections:
        speed(args.sizes, args.repeat)
    if "tightness" in args.sections:
        tightness()
    if "soundness" in args.sections:
        soundness(args.systems, args.seed)
    if "intervals" in args.sections:
        intervals(args.families, args.seed)


if __name__ == "__main__":
    main()
