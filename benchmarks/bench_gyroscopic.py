"""Gyroscopic systems at scale: false certificates of the batched criteria on random MDGKN systems.

``M p'' + (D + G) p' + (Ks + N) p = 0`` with ``M``, ``D``, ``Ks`` symmetric positive definite,
``G``, ``N`` skew, ``n = 2..6``, magnitudes over several decades (docs/theory.md, "Gyroscopic
systems"). A share of the items is moved to the exact stability boundary: ``N`` (or ``G``) is
scaled by ``t`` with ``t*`` the boundary of the spectral abscissa found by batched bisection,
then ``t = t* (1 +- 10^-k)``, ``k = 2, 4, 6, 9``.

Every item is certified by :func:`asymdesign.certify_batch` (one call, timed) and judged against
the spectral abscissa of the mass-whitened companion matrix (batched ``numpy.linalg.eigvals``)
with a margin: an item counts as exactly stable when ``abscissa < -1e-6 rho`` (``rho`` the
largest eigenvalue modulus) and unstable when ``> +1e-6 rho``. Every *certified* item that is not
clearly stable by that margin, and every certified near-boundary item, is judged by the
python-flint eigenvalue enclosure (:func:`asymdesign.proofs.enclosures.enclosure`, a proof);
an item the enclosure cannot decide is reported as ``unresolved`` (never silently counted as
correct). A subsample is also certified by the Lyapunov proofs (``certify(method="lyapunov")``)
and timed by a per-system loop over ``certify(..., proofs=False)`` in the same run.

Measurements, not tests (the test ``tests/test_gyroscopic_batch.py`` runs a few thousand items
through :func:`run` and asserts zero false certificates). Usage::

    python benchmarks/bench_gyroscopic.py                 # 1e5 systems
    python benchmarks/bench_gyroscopic.py --systems 5000 --proofs 50
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # tiny matrices: threads only add overhead

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
try:
    import asymdesign as ad
except ImportError:  # source checkout without installation
    sys.path.insert(0, str(ROOT / "src"))
    import asymdesign as ad

from asymdesign.proofs.enclosures import enclosure  # noqa: E402

CRITERIA = ("shapiro", "damping_weighted", "best")
#: Relative margin of the float judge: stable iff abscissa < -MARGIN rho, unstable iff > MARGIN rho.
MARGIN = 1e-6
#: Near-boundary offsets ``t = t* (1 + s 10^-k)``.
OFFSETS = tuple(s * 10.0 ** -k for k in (2, 4, 6, 9) for s in (-1.0, 1.0))


# ---------------------------------------------------------------------------------------------
# random systems
# ---------------------------------------------------------------------------------------------
def _spd(rng: np.random.Generator, N: int, n: int, lo: float, hi: float) -> np.ndarray:
    A = rng.standard_normal((N, n, n))
    c = 10.0 ** rng.uniform(lo, hi, N)[:, None, None]
    return c * (A @ np.swapaxes(A, 1, 2) / n + 0.05 * np.eye(n))


def _skew(rng: np.random.Generator, N: int, n: int, lo: float, hi: float) -> np.ndarray:
    A = rng.standard_normal((N, n, n))
    c = 10.0 ** rng.uniform(lo, hi, N)[:, None, None]
    return c * 0.5 * (A - np.swapaxes(A, 1, 2))


def draw(rng: np.random.Generator, N: int, n: int) -> dict[str, np.ndarray]:
    """``N`` random MDGKN systems of size ``n`` (stacks ``M``, ``D``, ``G``, ``Ks``, ``N``)."""
    scale = 10.0 ** rng.uniform(-1, 1, N)[:, None, None]
    return {"M": _spd(rng, N, n, -1, 1), "D": _spd(rng, N, n, -1.5, 1.5),
            "Ks": _spd(rng, N, n, -1, 1), "G": scale * _skew(rng, N, n, -2, 1.5),
            "N": scale * _skew(rng, N, n, -2, 0.5)}


def abscissa(M: np.ndarray, Kd: np.ndarray, Kp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Spectral abscissa and largest eigenvalue modulus of each item (batched ``eigvals`` of
    the mass-whitened companion matrix)."""
    N, n = M.shape[0], M.shape[-1]
    L = np.linalg.cholesky(M)

    def whiten(X: np.ndarray) -> np.ndarray:
        Y = np.linalg.solve(L, X)
        return np.swapaxes(np.linalg.solve(L, np.swapaxes(Y, 1, 2)), 1, 2)

    F = np.zeros((N, 2 * n, 2 * n))
    F[:, :n, n:] = np.eye(n)
    F[:, n:, :n] = -whiten(Kp)
    F[:, n:, n:] = -whiten(Kd)
    lam = np.linalg.eigvals(F)
    return lam.real.max(axis=1), np.abs(lam).max(axis=1)


def to_boundary(sys_: dict[str, np.ndarray], which: str, t_max: float = 256.0,
                steps: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """``t*`` with the system whose ``which`` (``"N"`` or ``"G"``) is scaled by ``t`` on the
    stability boundary, by batched bisection on the abscissa; and a mask of the items with a
    sign change in ``[0, t_max]`` (stable at 0, unstable at ``t_max``)."""
    def absc(t: np.ndarray) -> np.ndarray:
        parts = dict(sys_)
        parts[which] = t[:, None, None] * sys_[which]
        return abscissa(parts["M"], parts["D"] + parts["G"], parts["Ks"] + parts["N"])[0]

    N = sys_["M"].shape[0]
    lo, hi = np.zeros(N), np.full(N, t_max)
    ok = (absc(lo) < 0) & (absc(hi) > 0)
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        stable = absc(mid) < 0
        lo, hi = np.where(stable, mid, lo), np.where(stable, hi, mid)
    return hi, ok


def build(seed: int, total: int, near_share: float = 0.25) -> dict[str, Any]:
    """``total`` systems per ``n = 2..6`` in equal shares, ``near_share`` of them near the
    boundary; stacks grouped by ``n`` (``Kd = D + G``, ``Kp = Ks + N``)."""
    rng = np.random.default_rng(seed)
    groups = []
    sizes = (2, 3, 4, 5, 6)
    for n in sizes:
        count = total // len(sizes)
        n_near = int(near_share * count)
        s = draw(rng, count - n_near, n)
        near = draw(rng, 2 * n_near, n)  # not every draw has a boundary in range
        which = np.where(rng.random(2 * n_near) < 0.7, "N", "G")
        boundary = np.zeros(0, dtype=bool)
        parts = {k: [v] for k, v in s.items()}
        kept = 0
        for w in ("N", "G"):
            rows = np.flatnonzero(which == w)
            sub = {k: v[rows] for k, v in near.items()}
            t, ok = to_boundary(sub, w)
            rows = np.flatnonzero(ok)[: max(0, n_near - kept)]
            kept += rows.size
            offs = np.asarray(OFFSETS)[rng.integers(0, len(OFFSETS), rows.size)]
            for k, v in sub.items():
                x = v[rows]
                if k == w:
                    x = (t[rows] * (1.0 + offs))[:, None, None] * x
                parts[k].append(x)
            boundary = np.concatenate([boundary, np.ones(rows.size, dtype=bool)])
        s = {k: np.concatenate(v) for k, v in parts.items()}
        near_mask = np.concatenate([np.zeros(count - n_near, dtype=bool), boundary])
        groups.append({"n": n, "M": s["M"], "Kd": s["D"] + s["G"], "Kp": s["Ks"] + s["N"],
                       "near": near_mask})
    return {"groups": groups}


# ---------------------------------------------------------------------------------------------
# judging
# ---------------------------------------------------------------------------------------------
def run(seed: int = 0, total: int = 100_000, proofs: int = 200, loop: int = 2000,
        log: Any = None) -> dict[str, Any]:
    """Build, certify batched, judge; returns the counts (see the module docstring)."""
    say = log or (lambda msg: None)
    t0 = time.perf_counter()
    data = build(seed, total)
    say(f"built {sum(g['M'].shape[0] for g in data['groups'])} systems "
        f"({time.perf_counter() - t0:.1f} s)")
    out: dict[str, Any] = {"systems": 0, "near": 0, "stable": 0, "unstable": 0, "unclear": 0,
                           "false": 0, "unresolved": 0, "enclosure_calls": 0,
                           "batch_seconds": 0.0, "failures": []}
    for m in CRITERIA:
        out[f"certified_{m}"] = 0
        out[f"certified_stable_{m}"] = 0
    rng = np.random.default_rng(seed + 1)
    for g in data["groups"]:
        M, Kd, Kp, near = g["M"], g["Kd"], g["Kp"], g["near"]
        N = M.shape[0]
        t = time.perf_counter()
        res = ad.certify_batch(M, Kd, Kp, invalid="mark")
        out["batch_seconds"] += time.perf_counter() - t
        a, rho = abscissa(M, Kd, Kp)
        stable = a < -MARGIN * rho
        unstable = a > MARGIN * rho
        out["systems"] += N
        out["near"] += int(near.sum())
        out["stable"] += int(stable.sum())
        out["unstable"] += int(unstable.sum())
        out["unclear"] += int((~stable & ~unstable).sum())
        any_cert = np.zeros(N, dtype=bool)
        for m in CRITERIA:
            c = res.certified[m]
            any_cert |= c
            out[f"certified_{m}"] += int(c.sum())
            out[f"certified_stable_{m}"] += int((c & stable).sum())
        # certified but not clearly stable, or near the boundary: the enclosure decides
        for i in np.flatnonzero(any_cert & (~stable | near)):
            out["enclosure_calls"] += 1
            enc = enclosure(ad.System(M[i], Kd[i], Kp[i]), time_budget=20.0)
            if enc.stable is True:
                continue
            if enc.stable is False:
                out["false"] += 1
                out["failures"].append((g["n"], int(i), float(a[i]), enc.reason))
            else:
                out["unresolved"] += 1
        say(f"n = {g['n']}: {N} systems, {int(res.certified['best'].sum())} certified")
    # the proofs and the per-system loop on subsamples
    g = data["groups"][1]  # n = 3
    M, Kd, Kp = g["M"], g["Kd"], g["Kp"]
    idx = rng.choice(M.shape[0], size=min(proofs, M.shape[0]), replace=False)
    a, rho = abscissa(M[idx], Kd[idx], Kp[idx])
    proved = proved_false = 0
    t = time.perf_counter()
    for j, i in enumerate(idx):
        c = ad.certify(ad.System(M[i], Kd[i], Kp[i]), method="lyapunov")
        if c.certified:
            proved += 1
            if not a[j] < -MARGIN * rho[j]:
                enc = enclosure(ad.System(M[i], Kd[i], Kp[i]), time_budget=20.0)
                proved_false += enc.stable is False
    out["proof_seconds"] = (time.perf_counter() - t) / max(1, idx.size)
    out["proof_sample"], out["proof_certified"] = int(idx.size), proved
    out["proof_sample_stable"] = int(np.sum(a < -MARGIN * rho))
    out["proof_false"] = int(proved_false)
    idx = idx[:0] if loop == 0 else rng.choice(M.shape[0], size=min(loop, M.shape[0]),
                                                replace=False)
    t = time.perf_counter()
    same = 0
    for i in idx:
        c = ad.certify(ad.System(M[i], Kd[i], Kp[i]), method="best", proofs=False)
        same += c.certified
    loop_s = time.perf_counter() - t
    t = time.perf_counter()
    sub = ad.certify_batch(M[idx], Kd[idx], Kp[idx]) if idx.size else None
    batch_s = time.perf_counter() - t
    out["loop_points"] = int(idx.size)
    out["loop_per_system"] = loop_s / max(1, idx.size)
    out["batch_per_system_same"] = batch_s / max(1, idx.size)
    out["loop_agrees"] = bool(sub is None or int(sub.certified["best"].sum()) == same)
    out["batch_per_system"] = out["batch_seconds"] / max(1, out["systems"])
    out["total_seconds"] = time.perf_counter() - t0
    return out


def report(out: dict[str, Any]) -> str:
    lines = [
        f"systems                         {out['systems']}  (near the boundary: {out['near']})",
        f"exactly stable (abscissa < -{MARGIN:g} rho)   {out['stable']}",
        f"exactly unstable (> +{MARGIN:g} rho)          {out['unstable']}",
        f"within the margin (enclosure if certified)    {out['unclear']}",
    ]
    for m in CRITERIA:
        share = out[f"certified_stable_{m}"] / max(1, out["stable"])
        lines.append(f"certified by {m:<17} {out[f'certified_{m}']:>8}   "
                     f"({100 * share:.1f} % of the exactly stable)")
    lines += [
        f"enclosure calls (certified, not clearly stable or near)  {out['enclosure_calls']}",
        f"FALSE CERTIFICATES              {out['false']}",
        f"unresolved by the enclosure     {out['unresolved']}",
        f"proofs (lyapunov) on a subsample of {out['proof_sample']} (n = 3): "
        f"{out['proof_certified']} certified of {out['proof_sample_stable']} exactly stable, "
        f"{out['proof_false']} false, {1e3 * out['proof_seconds']:.1f} ms/system",
        f"time per system: batch {1e6 * out['batch_per_system']:.1f} us (all items); on the "
        f"loop's {out['loop_points']} items (n = 3): batch "
        f"{1e6 * out['batch_per_system_same']:.1f} us vs per-system loop "
        f"{1e6 * out['loop_per_system']:.1f} us "
        f"({out['loop_per_system'] / max(out['batch_per_system_same'], 1e-12):.0f}x); "
        f"same certified count: {out['loop_agrees']}",
        f"total {out['total_seconds']:.1f} s",
    ]
    for f in out["failures"][:20]:
        lines.append(f"  false certificate: n = {f[0]} item {f[1]} abscissa {f[2]:.3g}: {f[3]}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--systems", type=int, default=100_000)
    ap.add_argument("--proofs", type=int, default=200, help="lyapunov proofs on a subsample")
    ap.add_argument("--loop", type=int, default=2000, help="per-system loop sample")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    print(f"# gyroscopic MDGKN systems, n = 2..6, seed {args.seed}; "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    out = run(args.seed, args.systems, args.proofs, args.loop,
              log=lambda msg: print(f"  {msg}", file=sys.stderr, flush=True))
    print(report(out))
    return 1 if out["false"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
