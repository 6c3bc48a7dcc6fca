"""Lyapunov proofs over parameter intervals (``asymdesign.proofs.certify_interval``) beside the
criteria's certified limits and the exact boundary, measured in the same run.

Families:

* ``two_dof`` (the README family, exact boundary ``t = 1.4715764``) on ``[0, 2]``;
* ``grasp3`` (``asymdesign.examples.grasp3``, written as an affine family: ``Kp(t) = K0 + t K1``
  with ``K1 = sum_i G_i^T [[0, 0], [kn_i, 0]] G_i``) on ``[0, 1]``;
* the wedge grasp (``asymdesign.grasp.wedge_grasp``): checked for an affine form; its mass and
  stiffness depend nonlinearly on the head angle, so no vertex theorem applies and the row says so;
* the flutter family ``M = I``, ``Kd = d I``, ``Kp = [[1, nu], [-nu, 1]]`` (stable iff
  ``|nu| < d``) for ``d = 1, 0.1, 0.01``, with the piece counts.

For each: the exact boundary (``stability_boundary``, Brent), the criteria's limits (same call),
the largest proved ``[lo, t]``, ``t`` as a fraction of the exact boundary, pieces, vertex proofs
and seconds. Nothing is asserted: this is a measurement. Usage::

    python benchmarks/bench_sets.py
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # small systems: threads only add overhead

import numpy as np  # noqa: E402

try:
    import asymdesign as ad
except ImportError:  # running from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import asymdesign as ad

from asymdesign.design import AffineFamily  # noqa: E402
from asymdesign.exact import stability_boundary  # noqa: E402
from asymdesign.examples import (  # noqa: E402
    GRASP3_CONTACTS,
    GRASP3_INERTIA,
    GRASP3_MASS,
    TWO_DOF_KD,
    TWO_DOF_KS,
    TWO_DOF_M,
    contact_rows,
    grasp3,
    two_dof,
)
from asymdesign.proofs import certify_interval  # noqa: E402

J = np.array([[0.0, 1.0], [-1.0, 0.0]])
METHODS = ("shapiro", "damping_weighted")


def grasp3_family() -> AffineFamily:
    """``grasp3(t)`` as ``Kp(t) = K0 + t K1`` (checked against ``grasp3`` below)."""
    M = np.diag([GRASP3_MASS, GRASP3_MASS, GRASP3_INERTIA])
    Kd, K0, K1 = np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3))
    for angle, kn, kt, cn, ct in GRASP3_CONTACTS:
        G = contact_rows(np.deg2rad(angle))
        K0 += G.T @ np.diag([kn, kt]) @ G
        K1 += G.T @ np.array([[0.0, 0.0], [kn, 0.0]]) @ G
        Kd += G.T @ np.diag([cn, ct]) @ G
    return AffineFamily(M, Kd, K0, [K1], names=["t"])


def flutter(d: float) -> AffineFamily:
    return AffineFamily(np.eye(2), d * np.eye(2), np.eye(2), [J], names=["nu"])


def row(name: str, fam: AffineFamily, lo: float, hi: float, time_budget: float = 60.0) -> None:
    boundary = stability_boundary(fam.at, lo, hi, methods=METHODS, n_grid=201, xtol=1e-12)
    exact = boundary.exact.t if boundary.exact.found else None
    t0 = time.perf_counter()
    res = certify_interval(fam, lo, hi, time_budget=time_budget)
    sec = time.perf_counter() - t0
    upto = res.proved_upto
    frac = "-" if upto is None or exact is None else f"{(upto - lo) / (exact - lo):.6f}"
    lims = "  ".join(f"{m}={_fmt(boundary.criteria[m].t)}" for m in METHODS)
    beyond = "" if exact is None or upto is None or upto < exact else "  ** PAST THE BOUNDARY **"
    print(f"{name:<18} exact={_fmt(exact):<12} proved=[{lo:g}, {_fmt(upto)}]  "
          f"fraction={frac:<9} pieces={res.n_pieces:<4} failed={res.n_failed:<4} "
          f"proofs={res.n_proofs:<5} {sec:7.2f} s   criteria: {lims}{beyond}")
    if res.stopped:
        print(f"{'':<18} stopped: {res.stopped}")


def _fmt(t: float | None) -> str:
    return "none" if t is None else f"{t:.8g}"


def wedge_row() -> None:
    from asymdesign.grasp import wedge_grasp

    phis = (0.1, 0.3, 0.5)
    sysm = [wedge_grasp(p, check_jacobian=False).system for p in phis]
    dM = float(np.max(np.abs(sysm[0].M - sysm[2].M)))
    mid = 0.5 * (sysm[0].Kp + sysm[2].Kp)
    dK = float(np.max(np.abs(mid - sysm[1].Kp)) / np.max(np.abs(sysm[1].Kp)))
    print(f"{'wedge grasp':<18} not an affine family: M changes with the head angle "
          f"(max |M(0.1) - M(0.5)| = {dM:.3g}: the plate's shape, hence its mass and inertia, "
          f"follow phi) and Kp is not affine in phi (relative midpoint defect {dK:.3g}); the "
          "vertex theorem does not apply")


def main() -> None:
    print("certify_interval: largest proved [lo, t] vs the exact boundary and the criteria "
          "(same run)")
    two = AffineFamily(TWO_DOF_M, TWO_DOF_KD, TWO_DOF_KS, [J], names=["t"])
    assert np.array_equal(two.at([0.7]).Kp, two_dof(0.7).Kp)
    row("two_dof", two, 0.0, 2.0)
    g3 = grasp3_family()
    err = float(np.max(np.abs(g3.Kp([0.4]) - grasp3(0.4).Kp)) / np.max(np.abs(grasp3(0.4).Kp)))
    print(f"{'':<18} (grasp3 as an affine family: relative difference to grasp3(0.4) "
          f"{err:.1e})")
    row("grasp3", g3, 0.0, 1.0)
    wedge_row()
    for d in (1.0, 0.1, 0.01):
        row(f"flutter d={d:g}", flutter(d), 0.0, 2.0 * d)


if __name__ == "__main__":
    main()
    _ = ad  # imported for the source-checkout fallback
