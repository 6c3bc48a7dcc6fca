"""A 20 000-DOF friction-coupled chain certified on the sparse path, beside an eigenvalue estimate.

``asymdesign.examples.friction_chain(n_nodes, mu)``: a brake-pad / fixture-like chain of nodes on
frictional contacts (``n = 2 n_nodes``, banded sparse matrices). Sliding friction makes ``Kp``
asymmetric. ``asymdesign.certify`` works on the sparse matrices (sparse Cholesky factors and a
few extreme eigenvalues, never the dense ``2n x 2n`` pencil); the exact spectrum is out of reach
at this size, so the certificate is set beside ``asymdesign.exact.rightmost_eigenvalues``, a
shift-invert Arnoldi *estimate* of the rightmost eigenvalues (it can miss eigenvalues and never
certifies).

Usage::

    python examples/friction_chain.py [--nodes 10000] [--mu 0.3] [--shifts 2]
"""

from __future__ import annotations

import argparse
import sys
import time

import asymdesign as ad
from asymdesign.criteria import use_sparse_path
from asymdesign.exact import rightmost_eigenvalues
from asymdesign.examples import friction_chain


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, default=10_000, help="nodes (n = 2 nodes DOF)")
    parser.add_argument("--mu", type=float, default=0.3, help="friction coefficient")
    parser.add_argument("--shifts", type=int, default=2,
                        help="shifts on the imaginary axis for the Arnoldi estimate")
    args = parser.parse_args(argv)

    system = friction_chain(args.nodes, args.mu)
    nnz = system.Kp.nnz
    print(f"friction chain: {args.nodes} nodes, n = {system.n} DOF, mu = {args.mu:g}, "
          f"Kp has {nnz} nonzeros ({nnz / system.n**2:.1e} dense); sparse path: "
          f"{'yes' if use_sparse_path(system) else 'no'}")

    t = time.perf_counter()
    best = ad.certify(system)
    t_cert = time.perf_counter() - t
    shapiro = ad.certify(system, "shapiro")
    print(f"\ncertificates ({t_cert:.1f} s for the best one):")
    print(f"  alpha = {best.alpha:.6g} 1/s^2, beta = {best.beta:.6g} 1/s, gamma = "
          f"{best.gamma:.6g}, gamma_d = {best.gamma_d:.6g}")
    for c in (shapiro, best):
        print(f"  {c.method:<17} {c.verdict:<14} ratio {c.ratio:.4f}, admissible asymmetry "
              f"scale {c.admissible_scale:.4f}")

    t = time.perf_counter()
    est = rightmost_eigenvalues(system, num_shifts=args.shifts)
    t_est = time.perf_counter() - t
    print(f"\nrightmost eigenvalues, shift-invert Arnoldi estimate ({t_est:.1f} s, "
          f"{est.eigenvalues.size} eigenvalues near {est.shifts.size} shifts):")
    for lam in est.eigenvalues[:3]:
        print(f"  {lam.real:.6g} {'+' if lam.imag >= 0 else '-'} {abs(lam.imag):.6g}j")
    print(f"  estimated spectral abscissa {est.abscissa:.6g} 1/s (largest residual "
          f"{est.residuals.max():.1e})")
    agree = best.certified == (est.abscissa < 0)
    print(f"\n{'consistent' if agree else 'INCONSISTENT'}: the certificate says "
          f"{'stable' if best.certified else 'not certified'}, the estimate "
          f"{'finds no eigenvalue with Re >= 0' if est.abscissa < 0 else 'finds Re >= 0'} "
          "(an estimate, not a proof)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
