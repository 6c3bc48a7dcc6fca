"""Time the rotor pipeline on ROSS example rotors: model, modal analysis (ours beside ROSS's in
the same run), threshold speed, the cross-coupling threshold Q0 and its proof.

Steps timed (``time.perf_counter``, one run each; ROSS's first ``run_modal`` also compiles its
numba kernels, so it is timed twice):

* ``import ross`` and building the example rotor (``ross.<example>()``), ``from_ross``;
* ``asymdesign.rotor.modal`` (QZ eigenvalues, then eigenvectors for the whirl) against
  ``rotor.run_modal(speed, sparse=False)`` (LAPACK on ROSS's state matrix, plus its mode shapes
  and orbits), with the largest relative distance between the two sets of eigenvalues;
* ``threshold_speed`` on ``[0, --speed-max]`` with ``--n-grid`` grid speeds;
* ``cross_coupling_threshold`` at ``--speed`` and the first disk's node: the Q0 bracket
  (``proof=False``), then ``certify_interval`` on ``[0, Q0]`` with ``--proof-budget`` seconds.

Nothing is asserted: this is a measurement. Needs ROSS (``pip install 'asymdesign[rotor]'``).
Usage::

    python benchmarks/bench_rotor.py
    python benchmarks/bench_rotor.py --example rotor_example_with_damping --speed 500
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

try:
    import asymdesign  # noqa: F401
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))


def _timed(label: str, fn, rows: list[tuple[str, float, str]], note: str = ""):
    t0 = time.perf_counter()
    out = fn()
    rows.append((label, time.perf_counter() - t0, note(out) if callable(note) else note))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--example", default="rotor_example_with_damping")
    ap.add_argument("--speed", type=float, default=500.0, help="rad/s (modal and Q0)")
    ap.add_argument("--speed-max", type=float, default=1000.0, help="rad/s (threshold scan)")
    ap.add_argument("--n-grid", type=int, default=11)
    ap.add_argument("--proof-budget", type=float, default=20.0, help="seconds")
    args = ap.parse_args(argv)

    from asymdesign.proofs import certify_interval
    from asymdesign.rotor import (
        cross_coupling_threshold,
        from_ross,
        modal,
        q_family,
        threshold_speed,
    )

    rows: list[tuple[str, float, str]] = []
    load_before = os.getloadavg()
    warnings.simplefilter("ignore")
    ross = _timed("import ross", lambda: __import__("ross"), rows)
    rotor = _timed(f"ross.{args.example}()", lambda: getattr(ross, args.example)(), rows,
                   lambda r: f"{r.ndof} dofs")
    model = _timed("from_ross (lateral dofs)", lambda: from_ross(rotor, name=args.example),
                   rows, lambda m: f"{m.n} dofs")
    w = args.speed

    def ross_modal(speed: float):
        return lambda: rotor.run_modal(speed, num_modes=2 * rotor.ndof, sparse=False)

    theirs = _timed(f"ROSS run_modal({w:g}, sparse=False), first call", ross_modal(w), rows,
                    "includes numba compilation")
    # run_modal is lru_cached: a new speed (1e-9 higher) to time the work again
    _timed(f"ROSS run_modal({w * (1 + 1e-9):.10g}, sparse=False)",
           ross_modal(w * (1 + 1e-9)), rows)
    ours = _timed(f"asymdesign modal({w:g}) with whirl", lambda: modal(model, w), rows)
    _timed(f"asymdesign modal({w:g}) without whirl", lambda: modal(model, w, whirl=False), rows)
    lam = np.array([m.eigenvalue for m in ours.modes])
    err = max(float(np.min(np.abs(theirs.evalues - z)) / abs(z)) for z in lam)
    rows.append(("  max relative eigenvalue distance, ours vs ROSS", 0.0, f"{err:.2e}"))
    th = _timed(f"threshold_speed [0, {args.speed_max:g}] rad/s, {args.n_grid} grid speeds",
                lambda: threshold_speed(model, 0.0, args.speed_max, n_grid=args.n_grid), rows,
                lambda t: t.reason)
    node = int(rotor.disk_elements[0].n)
    cc = _timed(f"Q0 bracket at node {node}, {w:g} rad/s (rtol 1e-6)",
                lambda: cross_coupling_threshold(model, w, node, proof=False), rows,
                lambda c: c.reason)
    if cc.found:
        fam, kind = q_family(model, w, node)
        pr = _timed(f"certify_interval on [0, Q0] ({kind} family, budget {args.proof_budget:g} s)",
                    lambda: certify_interval(fam, 0.0, cc.q0, time_budget=args.proof_budget),
                    rows, lambda p: p.reason)
        frac = (pr.proved_upto or 0.0) / cc.q0
        rows.append(("  proved fraction of Q0", 0.0, f"{100 * frac:.3g}% ({pr.n_pieces} pieces)"))
    del th
    width = max(len(r[0]) for r in rows)
    print(f"load average before: {load_before}")
    for label, sec, note in rows:
        print(f"{label:<{width}}  {sec:8.2f} s  {note}")
    print(f"load average after: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
