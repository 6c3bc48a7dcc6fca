"""Would a parameter-dependent Lyapunov matrix cut the number of pieces of an interval proof?

(docs/theory.md, "Proofs over parameter sets".) A measurement, not a proof and not a test: for
one-parameter families ``Kp(t) = K0 + t K1`` the script covers ``[0, f t*]`` (``t*`` the exact
boundary) twice, in the same run:

* ``constant X``: ``asymdesign.certify_interval`` (one ``X`` per piece, proved rigorously);
* ``X(t) = X0 + t X1``: per piece ``[a, b]`` a cvxpy + Clarabel feasibility SDP with
  ``X(a), X(b) > 0``, ``W(a), W(b) >= I`` and the multiconvexity condition ``W_11 <= 0`` on the
  quadratic term of ``W(t) = W_00 + t (W_10 + W_01) + t^2 W_11`` (then ``W(t)`` is concave in
  ``t`` and positive between the ends; Gahinet, Apkarian and Chilali, IEEE TAC 41(3), 1996);
  pieces are bisected until the SDP is feasible (in floating point only: this counts pieces,
  it proves nothing).

Printed: pieces and seconds of each beside the other.

Usage::

    python benchmarks/bench_pdlyap.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import cvxpy as cp
import numpy as np
from scipy.optimize import brentq

try:
    import asymdesign as ad
except ImportError:  # running from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import asymdesign as ad

from asymdesign.design.family import AffineFamily
from asymdesign.examples import TWO_DOF_KD, TWO_DOF_KS, TWO_DOF_M

J = np.array([[0.0, 1.0], [-1.0, 0.0]])


def _pencil(M, Kd, Kp):
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kp, -Kd]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    return A, B


def _w(X, A, B):
    return -(B.T @ X @ A + A.T @ X @ B)


def _feasible(M, Kd, K0, K1, a: float, b: float) -> bool:
    m = 2 * M.shape[0]
    A0, B = _pencil(M, Kd, K0)
    A1 = np.block([[np.zeros_like(M), np.zeros_like(M)], [-K1, np.zeros_like(M)]])
    X0, X1 = cp.Variable((m, m), symmetric=True), cp.Variable((m, m), symmetric=True)
    eye = np.eye(m)

    def W(t):
        X, A = X0 + t * X1, A0 + t * A1
        return -(B.T @ X @ A + A.T @ X @ B)

    W11 = -(B.T @ X1 @ A1 + A1.T @ X1 @ B)
    cons = [X0 + a * X1 >> 1e-6 * eye, X0 + b * X1 >> 1e-6 * eye, W(a) >> eye, W(b) >> eye,
            0.5 * (W11 + W11.T) << 0]
    prob = cp.Problem(cp.Minimize(0), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.SolverError:
        return False
    return prob.status == cp.OPTIMAL


def _cover_pd(M, Kd, K0, K1, lo: float, hi: float, min_width: float) -> tuple[int, bool]:
    todo, pieces, complete = [(lo, hi)], 0, True
    while todo:
        a, b = todo.pop()
        if _feasible(M, Kd, K0, K1, a, b):
            pieces += 1
        elif b - a > min_width:
            mid = 0.5 * (a + b)
            todo += [(mid, b), (a, mid)]
        else:
            complete = False
    return pieces, complete


def run(name: str, M, Kd, K0, K1, fraction: float) -> None:
    fam = AffineFamily(M, Kd, K0, [K1])
    hi = 1.0
    while ad.spectral_abscissa(fam.at([hi])) < 0:
        hi *= 2.0
    t_star = brentq(lambda t: ad.spectral_abscissa(fam.at([t])), 0.0, hi, xtol=1e-14)
    end = fraction * t_star
    t0 = time.perf_counter()
    proof = ad.certify_interval(fam, 0.0, end)
    t_const = time.perf_counter() - t0
    t0 = time.perf_counter()
    pieces, complete = _cover_pd(M, Kd, K0, K1, 0.0, end, end * 2.0 ** -20)
    t_pd = time.perf_counter() - t0
    print(f"{name:<22} {fraction:>6} {proof.n_pieces:>9} {t_const:>8.2f} {pieces:>9} "
          f"{t_pd:>8.2f}  {'' if complete else 'PD cover incomplete'}")


def main() -> None:
    print(f"{'family':<22} {'f':>6} {'const X':>9} {'s':>8} {'X(t)':>9} {'s':>8}")
    for fraction in (0.9, 0.99, 0.999):
        run("two_dof", TWO_DOF_M, TWO_DOF_KD, TWO_DOF_KS, J, fraction)
    for d in (0.1, 0.01):
        for fraction in (0.99, 0.999):
            run(f"flutter d={d}", np.eye(2), d * np.eye(2), np.eye(2), J, fraction)


if __name__ == "__main__":
    main()
