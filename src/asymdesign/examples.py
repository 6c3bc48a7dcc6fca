"""Built-in example families, used by ``asymdesign demo``, the docs and the tests.

Each example is a one-parameter family ``t -> System`` where ``t`` scales the asymmetry:

* ``two_dof(t)``: a 2-DOF oscillator with a follower-type circulatory coupling
  ``Kp = Ks + t [[0, 1], [-1, 0]]``.
* ``grasp3(t)``: a grasp-like 3-DOF planar object ``(x, y, theta)`` held by three compliant
  frictional contacts of unequal compliance; at each contact the tangential force depends on the
  normal approach with coupling ``t * kn`` (the asymmetric contact stiffness of frictional contacts,
  docs/theory.md, "Grasps and fixtures"). The contact model is linearized without frame-rotation
  terms: an illustrative system, not the full grasp builder.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TextIO

import numpy as np

from .criteria import METHODS, certify
from .exact import spectral_abscissa, stability_boundary
from .proofs.sets import AffineData, certify_interval
from .system import System

__all__ = ["EXAMPLES", "GRASP3_CONTACTS", "GRASP3_INERTIA", "GRASP3_MASS", "GRASP3_RADIUS",
           "TWO_DOF_KD", "TWO_DOF_KS", "TWO_DOF_M", "Example", "contact_rows", "friction_chain",
           "grasp3", "run_demo", "two_dof"]

#: The matrices of :func:`two_dof` (``Kp = TWO_DOF_KS + t [[0, 1], [-1, 0]]``).
TWO_DOF_M = np.diag([1.0, 2.0])
TWO_DOF_KD = np.array([[0.40, 0.10], [0.10, 0.30]])
TWO_DOF_KS = np.array([[3.0, -0.5], [-0.5, 2.0]])


def two_dof(t: float) -> System:
    """2-DOF family ``M = diag(1, 2)``, ``Kd = [[0.4, 0.1], [0.1, 0.3]]``,
    ``Kp = [[3, -0.5 + t], [-0.5 - t, 2]]`` (SI units: kg, N s/m, N/m)."""
    Ka = np.array([[0.0, t], [-t, 0.0]])
    return System(TWO_DOF_M, TWO_DOF_KD, TWO_DOF_KS + Ka, name=f"two_dof(t={t:g})")


# grasp-like 3-DOF: 0.2 kg disk, radius 30 mm, three contacts of unequal compliance on the rim
GRASP3_MASS, GRASP3_RADIUS = 0.2, 0.03
GRASP3_INERTIA = 0.5 * GRASP3_MASS * GRASP3_RADIUS**2
#: The contacts of :func:`grasp3`: angle [deg], kn [N/m], kt [N/m], cn [N s/m], ct [N s/m].
GRASP3_CONTACTS = (  # angle [deg], kn [N/m], kt [N/m], cn [N s/m], ct [N s/m]
    (90.0, 3.0e4, 1.0e4, 6.0, 3.0),
    (200.0, 2.0e4, 8.0e3, 4.0, 2.0),
    (340.0, 1.5e4, 6.0e3, 3.0, 1.5),
)


def contact_rows(angle: float) -> np.ndarray:
    """Rows mapping ``q = (x, y, theta)`` to ``(dn, dt)`` at a contact on the rim."""
    r = GRASP3_RADIUS * np.array([np.cos(angle), np.sin(angle)])
    n = -r / GRASP3_RADIUS  # inward normal
    tangent = np.array([-n[1], n[0]])
    J_r = np.array([-r[1], r[0]])  # d(point)/d(theta) = J r
    return np.array([[*n, n @ J_r], [*tangent, tangent @ J_r]])


def grasp3(t: float) -> System:
    """Grasp-like 3-DOF system; ``t`` is the tangential/normal stiffness coupling ratio.

    Contact ``i`` has stiffness ``[[kn, 0], [t*kn, kt]]`` and damping ``diag(cn, ct)`` in its
    (normal, tangent) frame, mapped to ``q`` by ``G_i^T (.) G_i``.
    """
    M = np.diag([GRASP3_MASS, GRASP3_MASS, GRASP3_INERTIA])
    Kd = np.zeros((3, 3))
    Kp = np.zeros((3, 3))
    for angle, kn, kt, cn, ct in GRASP3_CONTACTS:
        G = contact_rows(np.deg2rad(angle))
        Kp += G.T @ np.array([[kn, 0.0], [t * kn, kt]]) @ G
        Kd += G.T @ np.diag([cn, ct]) @ G
    return System(M, Kd, Kp, name=f"grasp3(t={t:g})")


@dataclass(frozen=True)
class Example:
    """A named one-parameter family and the range the demo scans."""

    name: str
    description: str
    family: Callable[[float], System]
    lo: float
    hi: float
    parameter: str


EXAMPLES: dict[str, Example] = {
    "two_dof": Example(
        "two_dof",
        "2-DOF oscillator with circulatory coupling Kp = Ks + t*[[0,1],[-1,0]]",
        two_dof, 0.0, 4.0, "t (circulatory stiffness, N/m)",
    ),
    "grasp3": Example(
        "grasp3",
        "grasp-like planar object (x, y, theta), 3 frictional contacts, coupling dft/ddn = t*kn",
        grasp3, 0.0, 4.0, "t (tangential/normal coupling ratio)",
    ),
}


def friction_chain(n_nodes: int, mu: float = 0.3, *, mass: float = 0.1,
                   k_chain: float = 1e5, k_t: float = 1e4, k_n: float = 2e4,
                   c_chain: float = 2.0, c_ground: float = 20.0,
                   sparse: bool = True) -> System:
    """A banded finite-element-like chain with friction coupling (brake-pad / fixture model).

    ``n_nodes`` nodes in a line, each with a tangential ``u_i`` and a normal ``v_i`` degree of
    freedom (``n = 2 n_nodes``, ordered ``u_0, v_0, u_1, v_1, ...``), mass ``mass`` [kg] each.
    Neighbours are joined by springs ``k_chain`` [N/m] and dampers ``c_chain`` [N s/m] in both
    directions (free ends). Every node rests on a frictional contact: normal stiffness ``k_n``,
    tangential stiffness ``k_t``, dampers ``c_ground`` in both directions, and sliding friction
    ``f_u = -mu f_n = -mu k_n v_i`` on the tangential degree of freedom, which gives the only
    asymmetric entries ``Kp[u_i, v_i] = mu k_n`` (a follower-type circulatory force). The
    contact stiffnesses ramp linearly from 0.8 to 1.2 times ``k_t``, ``k_n`` along the chain
    (a non-uniform contact pressure).

    Returns a ``scipy.sparse`` :class:`System` (block tridiagonal, bandwidth 3) unless
    ``sparse=False``. ``alpha`` is bounded below by the ground stiffness, so the certificate
    figures stay well conditioned as ``n_nodes`` grows.
    """
    import scipy.sparse as sps

    if n_nodes < 1:
        raise ValueError(f"n_nodes must be >= 1 (got {n_nodes})")
    m = n_nodes
    lap = sps.diags([-np.ones(m - 1), np.r_[1.0, 2.0 * np.ones(m - 2), 1.0] if m > 1
                     else np.zeros(1), -np.ones(m - 1)], [-1, 0, 1])
    eye = sps.identity(m)

    ramp = sps.diags(0.8 + 0.4 * np.linspace(0.0, 1.0, m))  # contact pressure along the pad

    def dofs(chain: float, ground_u, ground_v):
        """Chain coupling plus ground terms, interleaved (u_i, v_i)."""
        u = chain * lap + ground_u * eye
        v = chain * lap + ground_v * eye
        return sps.kron(u, sps.diags([1.0, 0.0])) + sps.kron(v, sps.diags([0.0, 1.0]))

    M = mass * sps.identity(2 * m)
    Kd = dofs(c_chain, c_ground, c_ground)
    Kp = dofs(k_chain, k_t * ramp, k_n * ramp) + sps.kron(
        ramp, sps.csr_matrix([[0.0, mu * k_n], [0.0, 0.0]]))
    M, Kd, Kp = (sps.csr_matrix(X) for X in (M, Kd, Kp))
    if not sparse:
        M, Kd, Kp = (X.toarray() for X in (M, Kd, Kp))
    return System(M, Kd, Kp, name=f"friction_chain({n_nodes}, mu={mu:g})")


def run_demo(stream: TextIO) -> None:
    """Print, for each built-in example, the criterion limits beside the exact boundary."""
    w = stream.write
    w("asymdesign demo: largest admissible asymmetry, criteria and proofs vs exact\n")
    for ex in EXAMPLES.values():
        res = stability_boundary(ex.family, ex.lo, ex.hi, n_grid=81, xtol=1e-9)
        w(f"\n== {ex.name}: {ex.description}\n")
        w(f"   parameter {ex.parameter}, scanned on [{ex.lo:g}, {ex.hi:g}]\n")
        cert = certify(ex.family(ex.lo), "best")
        w(f"   at t = {ex.lo:g}: alpha = {cert.alpha:.6g} 1/s^2, beta = {cert.beta:.6g} 1/s\n")
        w(f"   {'method':<20}{'largest certified t':>22}{'fraction of exact':>20}\n")
        for m in METHODS:
            lim = res.criteria[m]
            t = "none" if lim.t is None else f"{lim.t:.8g}"
            frac = res.fraction(m)
            frac_s = "-" if frac is None else f"{frac:.3f}"
            w(f"   {m:<20}{t:>22}{frac_s:>20}\n")
        ex_b = res.exact
        if ex_b.found:
            w(f"   {'exact':<20}{ex_b.t:>22.8g}{'1.000':>20}   "
              f"({ex_b.direction}; bracket [{ex_b.bracket[0]:g}, {ex_b.bracket[1]:g}], "
              f"Brent xtol {ex_b.xtol:g})\n")
            sa = spectral_abscissa(ex.family(ex_b.t))
            w(f"   spectral abscissa at the exact crossing: {sa:.2e}\n")
        else:
            w(f"   exact: no sign change of the spectral abscissa on the grid "
              f"({'stable' if ex_b.stable_at_lo else 'unstable'} throughout)\n")
        _demo_interval_proof(w, ex, ex_b.t if ex_b.found else None)
    _demo_scale(w)


def _demo_interval_proof(w, ex: Example, t_exact: float | None) -> None:
    """The Lyapunov proof over the whole range (docs/theory.md, "Proofs over parameter sets")
    of the affine family through ``family(lo)`` and ``family(lo + 1)``."""
    import time

    a, b = ex.family(ex.lo), ex.family(ex.lo + 1.0)
    K0 = np.asarray(a.Kp)
    data = AffineData(M=np.asarray(a.M), Kd=np.asarray(a.Kd), D=(np.zeros_like(K0),),
                      K0=K0 - ex.lo * (np.asarray(b.Kp) - K0), K=(np.asarray(b.Kp) - K0,),
                      names=("t",))
    t0 = time.perf_counter()
    proof = certify_interval(data, ex.lo, ex.hi)
    dt = time.perf_counter() - t0
    t = "none" if proof.proved_upto is None else f"{proof.proved_upto:.8g}"
    frac = ("-" if proof.proved_upto is None or t_exact is None
            else f"{(proof.proved_upto - ex.lo) / (t_exact - ex.lo):.7f}")
    w(f"   {'lyapunov (proved)':<20}{t:>22}{frac:>20}   (every t in [{ex.lo:g}, {t}] proved: "
      f"{proof.n_pieces} pieces, {dt:.1f} s)\n")


def _demo_scale(w) -> None:
    """The sparse path on a friction chain and a batched sweep of the 2-DOF family."""
    import time

    from .batch import certify_batch

    n_nodes = 10_000
    system = friction_chain(n_nodes)
    t0 = time.perf_counter()
    cert = certify(system)
    dt = time.perf_counter() - t0
    w(f"\n== friction_chain: banded chain with friction coupling, n = {system.n} (sparse)\n")
    w(f"   certify ({cert.method}): {cert.verdict}, ratio {cert.ratio:.6g}, band "
      f"{cert.tolerance:.1g}, in {dt:.2f} s on the sparse path (proved levels)\n")
    t = np.linspace(0.0, 4.0, 100_001)
    Ka = np.zeros((t.size, 2, 2))
    Ka[:, 0, 1], Ka[:, 1, 0] = t, -t
    Kp = np.array([[3.0, -0.5], [-0.5, 2.0]]) + Ka
    t0 = time.perf_counter()
    res = certify_batch(TWO_DOF_M, TWO_DOF_KD, Kp)
    dt = time.perf_counter() - t0
    w(f"\n== batched: two_dof(t) at {t.size} values of t in [0, 4] with certify_batch\n")
    for m in METHODS:
        ok = res.certified[m]
        top = f"{t[ok].max():.6g}" if ok.any() else "none"
        w(f"   {m:<20} certified at {int(ok.sum())} points, largest t = {top}\n")
    w(f"   {t.size} systems in {dt:.3f} s\n")
