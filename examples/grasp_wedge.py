"""The two-finger wedge grasp (docs/theory.md, "Grasps and fixtures"): how far can the head angle
phi go?

Two rubber-padded fingertips squeeze an aluminium wedge along a vertical line; the force at the
inclined flank leans ``phi`` from its normal, so the Hertz–Walton contact stiffness (and ``Kp``)
becomes asymmetric as ``phi`` grows, and finger B slips beyond ``atan(mu)``. Prints the largest
``phi`` certified by Theorem 1 and by the damping-weighted bound, the exact verdict (spectral
abscissa) and the friction limit.

Usage::

    python examples/grasp_wedge.py [--mu MU] [--squeeze NEWTON]
"""

from __future__ import annotations

import argparse
import math
import sys

from asymdesign.grasp.wedge import DEFAULTS, wedge_study


def deg(x: float | None) -> str:
    return "-" if x is None else f"{math.degrees(x):8.4f} deg"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mu", type=float, default=DEFAULTS["mu"], help="friction coefficient")
    parser.add_argument("--squeeze", type=float, default=DEFAULTS["squeeze"],
                        help="squeeze force per finger [N]")
    args = parser.parse_args(argv)
    w = wedge_study(mu=args.mu, squeeze=args.squeeze)

    print(f"wedge grasp: mu = {args.mu:g}, squeeze {args.squeeze:g} N per finger, dampers "
          f"cn = ct = {DEFAULTS['cn']:g} N s/m, {len(w.phi)} sampled head angles")
    i = len(w.phi) // 2
    print(f"  at phi = {deg(w.phi[i]).strip()}: alpha = {w.alpha[i]:.6g}, beta = {w.beta[i]:.6g},"
          f" gamma = {w.gamma[i]:.6g}, gamma_d = {w.gamma_d[i]:.6g}, spectral abscissa "
          f"{w.abscissa[i]:.4g} 1/s")
    print("\nlargest head angle:")
    for label, phi in (("Theorem 1 (shapiro)", w.phi_shapiro),
                       ("damping-weighted bound", w.phi_damping_weighted)):
        share = "" if phi is None else f"   ({phi / w.phi_friction:.1%} of the friction limit)"
        print(f"  {label:<24} phi <= {deg(phi)}{share}")
    if w.phi_exact is not None:
        lo, hi = w.exact_bracket
        print(f"  {'exact':<24} phi <  {deg(w.phi_exact)}   (stability lost in "
              f"[{math.degrees(lo):.4f}, {math.degrees(hi):.4f}] deg)")
    elif w.stable_to_friction_limit:
        print(f"  {'exact':<24} stable on the whole range up to {deg(w.phi_max).strip()} "
              "(no sign change of the spectral abscissa)")
    else:
        print(f"  {'exact':<24} not stable at phi = 0")
    print(f"  {'friction limit':<24} phi <= {deg(w.phi_friction)}   (atan(mu): finger B slips "
          "beyond)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
