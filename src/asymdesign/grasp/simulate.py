"""Time-domain validation of the linear stability analysis of a grasp
(docs/theory.md, "Grasps and fixtures").

:func:`simulate` integrates the *nonlinear* rigid-body dynamics of a planar grasp,

    M q'' = w(q) + w_d(q, q'),        w_d(q, q') = -G(q)^T C G(q) q',

from its equilibrium ``q*`` plus a small perturbation, with :func:`scipy.integrate.solve_ivp`:

* ``w(q)`` is the grasp's own nonlinear wrench map (the CasADi function built by
  :func:`~asymdesign.grasp.planar.build_grasp`, ``PlanarGrasp.function``, evaluated symbolically
  once here, so the right-hand side and its Jacobian are compiled CasADi expressions), including
  the external load; nothing is linearized.
* ``w_d`` are the per-contact viscous dampers on the approach rates, ``C = diag(cn_i, ct_i)`` and
  ``G(q) = d(dn, dt)/dq`` at the *current* configuration (a Rayleigh dissipation function
  ``1/2 sum cn_i dn_i'^2 + ct_i dt_i'^2``). Its linearization at ``q*`` is exactly ``-Kd q'``
  (the term ``dG/dq`` multiplies ``q' = 0``), so the simulated and the analysed systems share
  their linear part. ``damping="linear"`` uses ``-Kd q'`` instead.

The default perturbation excites only the rightmost (least-damped) eigenmode of the linearization
``lambda^2 M + lambda Kd + Kp``: the real part of the eigenvector ``z = (q, lambda q)`` of the
pencil of :func:`asymdesign.exact.first_order_pencil`, with the phase chosen to maximize the
position part, scaled so that ``||(x/L, y/L, theta)|| = amplitude`` (default ``1e-6``: a
translation of ``1e-6 L``, far below the contact approaches). The response is then
``e^{sigma t}`` times a periodic function, and the log of the local maxima of ``||q - q*||``
(scaled norm) lies on a straight line of slope ``sigma``, the spectral abscissa. The fitted rate
is the least-squares slope of these log-peaks (refined by parabolic interpolation) over the fit
window; with fewer than four peaks (a real rightmost eigenvalue, i.e. overdamped decay or
divergence) it is the slope of ``log ||q - q*||`` itself.

Contact validity is monitored at every output sample: the normal approach ``dn_i`` (separation
when ``<= 0``; a terminal event stops the run when ``min dn_i`` falls to ``1e-3`` of the smallest
equilibrium approach, since the laws are undefined beyond and Hertz forces turn ``nan``), the
total normal force ``fn_i + cn_i dn_i'`` (must stay compressive) and the friction utilization
``|ft_i + ct_i dt_i'| / (mu_i (fn_i + cn_i dn_i'))`` of the total (elastic plus viscous) contact
force (slip when ``> 1``; the run continues with the stick law, and the result says so).

:func:`simulate_linear` integrates ``M q'' + Kd q' + Kp q = 0`` for any
:class:`~asymdesign.system.System` with the same perturbation and fit (no contacts to monitor):
the path used when no physical grasp has the instability of interest.

Measured (defaults: LSODA, ``rtol = 1e-9``, ``amplitude = 1e-6``; fitted rate vs abscissa):

=========================================  ==============  ============  =========  ========
case                                       abscissa (1/s)  fitted (1/s)  rel. diff  fit
=========================================  ==============  ============  =========  ========
wedge ``phi = 0``                          -46.296296      -46.296318    4.6e-07    peaks
wedge ``phi = 0.3`` (default study point)  -46.298921      -46.298820    2.2e-06    peaks
wedge ``phi = 0.45`` (certified by Thm 1)  -46.299667      -46.299680    2.8e-07    peaks
wedge ``phi = 0.7`` (utilization 0.94)     -42.314560      -42.314611    1.2e-06    peaks
pinched disk, ``kt = 100 N/m``             +25.404865      +25.404782    3.2e-06    log-norm
``two_dof(2.0)``, linear (flutter)         +0.2022606      +0.2022606    1.2e-09    peaks
=========================================  ==============  ============  =========  ========

The pinched disk (radius 20 mm, two antipodal fingers, linear law ``kn = 1e5``, ``kt = 100`` N/m,
5 N squeeze) is a physically unstable force-closure grasp: the normals through the centre tilt
with a lateral shift and push the disk out (``-2 F/(R + rho)``) faster than the soft tangential
springs hold it. Larger perturbations show the nonlinear limits: the wedge at ``phi = 0.7``
slips at contact B from ``amplitude = 1e-3``; a 0.8 m/s upward kick separates finger A.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as la
from scipy.integrate import solve_ivp

from ..errors import ModelError
from ..exact import first_order_pencil
from ..system import System
from .planar import PlanarGrasp

__all__ = ["ContactMonitor", "RateFit", "Simulation", "simulate", "simulate_linear"]

_METHODS = ("LSODA", "Radau", "BDF", "DOP853", "RK45")


# ---------------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RateFit:
    """The growth/decay rate fitted to the response envelope.

    Attributes
    ----------
    rate : float
        Least-squares slope of ``log`` envelope versus time (s^-1).
    method : {"peaks", "log-norm", "none"}
        Fitted on the local maxima of ``||q - q*||``, on ``log ||q - q*||`` itself, or not at
        all (fewer than 3 samples in the window; ``rate = nan``).
    n_points : int
        Number of points in the regression.
    window : tuple of float
        Time window ``(t0, t1)`` of the fit (s).
    residual : float
        RMS residual of the regression in ``log`` units (a pure exponential envelope gives ~0).
    """

    rate: float
    method: str
    n_points: int
    window: tuple[float, float]
    residual: float

    def to_dict(self) -> dict[str, Any]:
        return {"rate": self.rate, "method": self.method, "n_points": self.n_points,
                "window": list(self.window), "residual": self.residual}


@dataclass(frozen=True)
class ContactMonitor:
    """Contact validity along the simulated trajectory (at the output samples).

    Attributes
    ----------
    min_approach : float
        Smallest normal approach ``dn`` over contacts and samples (m); ``<= 0`` is separation.
    min_approach_ratio : float
        Smallest ``dn_i(t) / dn_i(q*)``.
    min_normal_force : float
        Smallest total normal force ``fn + cn dn'`` (N); ``<= 0`` is a tensile (impossible)
        contact force.
    max_utilization : float
        Largest friction utilization ``|ft + ct dt'| / (mu (fn + cn dn'))``; ``> 1`` is slip.
    separated, slipped : bool
    first_violation : float or None
        Earliest sample time with a violation (s), ``None`` when valid throughout.
    worst_contact : str
        Name of the contact with the largest utilization.
    """

    min_approach: float
    min_approach_ratio: float
    min_normal_force: float
    max_utilization: float
    separated: bool
    slipped: bool
    first_violation: float | None
    worst_contact: str

    @property
    def valid(self) -> bool:
        """No separation and no slip along the trajectory."""
        return not (self.separated or self.slipped)

    def to_dict(self) -> dict[str, Any]:
        return {**self.__dict__, "valid": self.valid}


@dataclass(frozen=True)
class Simulation:
    """A time-domain run from a perturbed equilibrium, and its comparison with the exact analysis.

    Attributes
    ----------
    name : str
    model : {"nonlinear", "linear"}
        Nonlinear grasp dynamics (:func:`simulate`) or ``M q'' + Kd q' + Kp q = 0``
        (:func:`simulate_linear`).
    damping : {"contact", "linear"}
        ``-G(q)^T C G(q) q'`` or ``-Kd q'`` (``"linear"`` for :func:`simulate_linear`).
    t : numpy.ndarray, shape (N,)
        Output times (s).
    dq, v : numpy.ndarray, shape (N, n)
        Deviation ``q(t) - q*`` and velocity ``q'(t)`` (physical units).
    q_eq : numpy.ndarray, shape (n,)
        The equilibrium ``q*``.
    norm : numpy.ndarray, shape (N,)
        ``||S (q - q*)||`` with ``S = diag(1/L, 1/L, 1)`` for grasps (identity for systems).
    scale : numpy.ndarray, shape (n,)
        The diagonal of ``S``.
    eigenvalue : complex
        Rightmost eigenvalue of the linearization.
    abscissa : float
        Its real part, ``asymdesign.spectral_abscissa`` (s^-1).
    fit : RateFit
    relative_difference : float
        ``|rate - abscissa| / |abscissa|`` (``inf`` if the abscissa is 0).
    verdict : {"decays", "grows", "undetermined"}
        From the sign of the fitted rate (``"undetermined"`` when a run stopped by separation
        left too few samples to fit, ``rate = nan``).
    exact_verdict : {"decays", "grows"}
        From the sign of the spectral abscissa.
    amplitude : float
        Initial ``norm`` (scaled).
    growth : float
        ``max norm`` over the last period of the rightmost mode divided by ``max norm`` over the
        first (about ``exp(rate (t_end - T))``, ``T`` the period; ``t_end / 20`` for a real
        eigenvalue).
    contact : ContactMonitor or None
        ``None`` for :func:`simulate_linear`.
    perturbation : str
        ``"mode"`` (rightmost eigenvector) or ``"user"``.
    t_end : float
    method : str
    nfev : int
    success : bool
        The integrator reached ``t_end`` (False also when stopped by separation).
    message : str
        Integrator message and, when relevant, the contact violation.
    """

    name: str
    model: str
    damping: str
    t: np.ndarray = field(repr=False)
    dq: np.ndarray = field(repr=False)
    v: np.ndarray = field(repr=False)
    q_eq: np.ndarray = field(repr=False)
    norm: np.ndarray = field(repr=False)
    scale: np.ndarray = field(repr=False)
    eigenvalue: complex
    abscissa: float
    fit: RateFit
    relative_difference: float
    verdict: str
    exact_verdict: str
    amplitude: float
    growth: float
    contact: ContactMonitor | None
    perturbation: str
    t_end: float
    method: str
    nfev: int
    success: bool
    message: str

    @property
    def rate(self) -> float:
        """The fitted growth/decay rate (s^-1)."""
        return self.fit.rate

    @property
    def agrees(self) -> bool:
        """The simulated and the exact verdicts coincide."""
        return self.verdict == self.exact_verdict

    def matches(self, rtol: float = 0.05) -> bool:
        """Same verdict as the exact analysis and ``relative_difference <= rtol``."""
        return self.agrees and self.relative_difference <= rtol

    @property
    def contact_valid(self) -> bool:
        """No separation and no slip (always True for :func:`simulate_linear`)."""
        return True if self.contact is None else self.contact.valid

    def to_dict(self, *, trajectory: bool = False) -> dict[str, Any]:
        """Plain-Python summary; ``trajectory=True`` adds ``t``, ``dq``, ``v`` and ``norm``."""
        out: dict[str, Any] = {
            "name": self.name,
            "model": self.model,
            "damping": self.damping,
            "q_eq": self.q_eq.tolist(),
            "scale": self.scale.tolist(),
            "eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag],
            "abscissa": self.abscissa,
            "rate": self.rate,
            "fit": self.fit.to_dict(),
            "relative_difference": self.relative_difference,
            "verdict": self.verdict,
            "exact_verdict": self.exact_verdict,
            "agrees": self.agrees,
            "amplitude": self.amplitude,
            "growth": self.growth,
            "contact": None if self.contact is None else self.contact.to_dict(),
            "contact_valid": self.contact_valid,
            "perturbation": self.perturbation,
            "t_end": self.t_end,
            "method": self.method,
            "nfev": self.nfev,
            "success": self.success,
            "message": self.message,
        }
        if trajectory:
            out.update({"t": self.t.tolist(), "dq": self.dq.tolist(), "v": self.v.tolist(),
                        "norm": self.norm.tolist()})
        return out


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def _rightmost_mode(system: System) -> tuple[complex, np.ndarray]:
    """Rightmost eigenvalue and its eigenvector ``z = (q, lambda q)`` of the pencil."""
    A, B = first_order_pencil(system)
    lam, Z = la.eig(A, B)
    finite = np.isfinite(lam)
    lam, Z = lam[finite], Z[:, finite]
    # rightmost; among a conjugate pair take the one with positive imaginary part
    order = np.lexsort((-lam.imag, -np.round(lam.real, 12)))
    k = int(order[0])
    return complex(lam[k]), Z[:, k]


def _mode_state(lam: complex, z: np.ndarray, n: int, scale: np.ndarray,
                amplitude: float) -> np.ndarray:
    """A real initial state on the mode: ``Re(e^{i phi} z)``, ``phi`` maximizing ``||S Re q||``."""
    q = z[:n] * scale
    a, b = q.real, -q.imag  # Re(e^{i phi} q) = cos(phi) a + sin(phi) b
    Gm = np.array([[a @ a, a @ b], [a @ b, b @ b]])
    _, V = np.linalg.eigh(Gm)
    c, s = V[:, -1]
    zr = (complex(c, s) * z).real
    nq = float(np.linalg.norm(zr[:n] * scale))
    if nq == 0:
        raise ModelError("simulate: the rightmost eigenvector has no position part")
    return zr * (amplitude / nq)


def _user_state(perturbation: Any, n: int) -> np.ndarray:
    try:
        p = np.asarray(perturbation, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ModelError(f"perturbation must be a vector of numbers (got {perturbation!r})"
                         ) from None
    if p.size == n:
        p = np.concatenate([p, np.zeros(n)])
    if p.size != 2 * n or not np.all(np.isfinite(p)):
        raise ModelError(f"perturbation must have {n} (positions) or {2 * n} (positions and "
                         f"velocities) finite components (got {p.size})")
    if not np.any(p):
        raise ModelError("perturbation is zero: the equilibrium does not move")
    return p


def _default_t_end(lam: complex, n_time_constants: float, min_periods: float,
                   max_periods: float, spectrum_scale: float) -> float:
    sigma, omega = abs(lam.real), abs(lam.imag)
    if omega > 0:
        period = 2 * math.pi / omega
        t = n_time_constants / sigma if sigma > 0 else max_periods * period
        return float(min(max(t, min_periods * period), max_periods * period))
    if sigma > 0:
        return float(n_time_constants / sigma)
    return float(1e3 / spectrum_scale)


def _peaks(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interior local maxima of ``y`` (log values), refined by a parabola through 3 samples."""
    i = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])) + 1
    if i.size == 0:
        return np.empty(0), np.empty(0)
    y0, y1, y2 = y[i - 1], y[i], y[i + 1]
    h = t[i + 1] - t[i]  # uniform grid
    den = y0 - 2 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(den < 0, 0.5 * (y0 - y2) / den, 0.0)
    d = np.clip(d, -1.0, 1.0)
    return t[i] + d * h, y1 - 0.25 * (y0 - y2) * d


def _fit_rate(t: np.ndarray, norm: np.ndarray, window: tuple[float, float],
              min_peaks: int) -> RateFit:
    t0 = t[0] + window[0] * (t[-1] - t[0])
    t1 = t[0] + window[1] * (t[-1] - t[0])
    sel = (t >= t0) & (t <= t1) & (norm > 0)
    ts, ys = t[sel], np.log(norm[sel])
    if ts.size < 3:
        return RateFit(math.nan, "none", int(ts.size), (float(t0), float(t1)), math.nan)
    tp, yp = _peaks(ts, ys)
    if tp.size >= min_peaks:
        x, y, method = tp, yp, "peaks"
    else:
        x, y, method = ts, ys, "log-norm"
    coef = np.polyfit(x, y, 1)
    resid = float(np.sqrt(np.mean((np.polyval(coef, x) - y) ** 2)))
    return RateFit(float(coef[0]), method, int(x.size), (float(t0), float(t1)), resid)


def _check_options(method: str, window: Sequence[float], amplitude: float) -> tuple[float, float]:
    if method not in _METHODS:
        raise ModelError(f"unknown integration method {method!r}; choose one of {_METHODS}")
    w = tuple(float(x) for x in window)
    if len(w) != 2 or not 0.0 <= w[0] < w[1] <= 1.0:
        raise ModelError(f"fit_window must be fractions 0 <= a < b <= 1 of the run (got {window})")
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise ModelError(f"amplitude must be positive (got {amplitude!r})")
    return w[0], w[1]


def _growth(t: np.ndarray, norm: np.ndarray, lam: complex) -> float:
    period = 2 * math.pi / abs(lam.imag) if lam.imag != 0 else (t[-1] - t[0]) / 20
    first = norm[t <= t[0] + period]
    last = norm[t >= t[-1] - period]
    return float(np.max(last) / np.max(first)) if first.size and last.size else math.nan


# ---------------------------------------------------------------------------------------------
# the core run
# ---------------------------------------------------------------------------------------------
def _run(*, name: str, model: str, damping: str, system: System, rhs, jac, event,
         monitor, q_eq: np.ndarray, scale: np.ndarray, perturbation: Any, amplitude: float,
         t_end: float | None, rtol: float, atol: float | None, method: str,
         fit_window: Sequence[float], samples_per_period: int, min_peaks: int,
         n_time_constants: float, min_periods: float, max_periods: float,
         max_samples: int) -> Simulation:
    window = _check_options(method, fit_window, amplitude)
    n = system.n
    lam, z = _rightmost_mode(system)
    if perturbation is None:
        y0, kind = _mode_state(lam, z, n, scale, amplitude), "mode"
    else:
        y0, kind = _user_state(perturbation, n), "user"
    lam_all = np.abs(first_order_pencil(system)[0]).max() + 1.0
    if t_end is None:
        t_end = _default_t_end(lam, n_time_constants, min_periods, max_periods, lam_all)
    t_end = float(t_end)
    if not (math.isfinite(t_end) and t_end > 0):
        raise ModelError(f"t_end must be positive (got {t_end!r})")
    period = 2 * math.pi / abs(lam.imag) if lam.imag != 0 else t_end / 200
    n_samples = int(min(max(t_end / period * samples_per_period, 400), max_samples)) + 1
    t_eval = np.linspace(0.0, t_end, n_samples)

    # absolute tolerance per component, relative to the initial perturbation's size
    if atol is None:
        pos = float(np.linalg.norm(y0[:n] * scale))
        vel = float(np.linalg.norm(y0[n:] * scale))
        omega = max(abs(lam), 1e-300)
        ref_q, ref_v = max(pos, vel / omega), max(vel, pos * omega)
        atol_v = np.concatenate([1e-3 * rtol * ref_q / scale, 1e-3 * rtol * ref_v / scale])
    else:
        atol_v = float(atol)
    kwargs: dict[str, Any] = {"t_eval": t_eval, "rtol": rtol, "atol": atol_v, "method": method}
    if method in ("LSODA", "Radau", "BDF") and jac is not None:
        kwargs["jac"] = jac
    if event is not None:
        kwargs["events"] = event
    sol = solve_ivp(rhs, (0.0, t_end), y0, **kwargs)
    if sol.status < 0:
        raise ModelError(f"simulate: integration failed ({sol.message})")
    t = sol.t
    Y = sol.y.T
    finite = np.all(np.isfinite(Y), axis=1)
    lost = not bool(np.all(finite))
    if lost:  # a law evaluated out of its domain (e.g. Hertz with dn < 0): keep the valid part
        keep = int(np.argmin(finite))
        t, Y = t[:keep], Y[:keep]
    dq, v = Y[:, :n], Y[:, n:]
    norm = np.linalg.norm(dq * scale, axis=1)
    message = str(sol.message)
    stopped = sol.status == 1
    if stopped:
        message = f"stopped at t = {float(sol.t_events[0][0]):.6g} s: contact separation"
    if lost:
        message += "; non-finite state (a contact law left its domain), trajectory truncated"
    if t.size == 0:
        raise ModelError(f"simulate: no valid output sample ({message})")
    contact = monitor(t, q_eq + dq, v, lost) if monitor is not None else None
    if contact is not None and not contact.valid:
        what = " and ".join(w for w, f in (("separation", contact.separated),
                                          ("slip", contact.slipped)) if f)
        message += (f"; contact {what} at t = {contact.first_violation:.6g} s (the stick law "
                    "no longer applies beyond)")
    fit = _fit_rate(t, norm, window, min_peaks)
    abscissa = float(lam.real)
    rel = abs(fit.rate - abscissa) / abs(abscissa) if abscissa != 0 else math.inf
    if math.isnan(fit.rate):
        verdict = "undetermined"
        message += "; too few samples to fit a rate"
    else:
        verdict = "decays" if fit.rate < 0 else "grows"
    return Simulation(
        name=name, model=model, damping=damping, t=t, dq=dq, v=v, q_eq=q_eq, norm=norm,
        scale=scale, eigenvalue=lam, abscissa=abscissa, fit=fit, relative_difference=float(rel),
        verdict=verdict,
        exact_verdict="decays" if abscissa < 0 else "grows",
        amplitude=float(norm[0]), growth=_growth(t, norm, lam), contact=contact,
        perturbation=kind, t_end=t_end, method=method, nfev=int(sol.nfev),
        success=bool(sol.status == 0), message=message,
    )


# ---------------------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------------------
def simulate_linear(
    system: System,
    *,
    perturbation: Sequence[float] | None = None,
    amplitude: float = 1e-6,
    t_end: float | None = None,
    rtol: float = 1e-9,
    atol: float | None = None,
    method: str = "LSODA",
    fit_window: Sequence[float] = (0.2, 1.0),
    samples_per_period: int = 64,
    min_peaks: int = 4,
    n_time_constants: float = 6.0,
    min_periods: float = 10.0,
    max_periods: float = 400.0,
    max_samples: int = 200_001,
) -> Simulation:
    """Integrate ``M q'' + Kd q' + Kp q = 0`` from a perturbation and fit its growth rate.

    Parameters
    ----------
    system : System
        Dense or sparse; ``n`` is expected to be small (dense solves).
    perturbation, amplitude, t_end, rtol, atol, method, fit_window, samples_per_period, \
min_peaks, n_time_constants, min_periods, max_periods, max_samples
        As for :func:`simulate` (the norm is unscaled, ``S = I``).

    Returns
    -------
    Simulation
        ``model = "linear"``, ``contact = None``.
    """
    if not isinstance(system, System):
        raise ModelError(f"simulate_linear needs a System (got {type(system).__name__})")
    sysd = system.dense()
    n = sysd.n
    M, Kd, Kp = (np.asarray(X, dtype=np.float64) for X in (sysd.M, sysd.Kd, sysd.Kp))
    F = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, Kp), -np.linalg.solve(M, Kd)]])

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        return F @ y

    def jac(_t: float, _y: np.ndarray) -> np.ndarray:
        return F

    return _run(name=system.name or "system", model="linear", damping="linear", system=sysd,
                rhs=rhs, jac=jac, event=None, monitor=None, q_eq=np.zeros(n),
                scale=np.ones(n), perturbation=perturbation, amplitude=amplitude, t_end=t_end,
                rtol=rtol, atol=atol, method=method, fit_window=fit_window,
                samples_per_period=samples_per_period, min_peaks=min_peaks,
                n_time_constants=n_time_constants, min_periods=min_periods,
                max_periods=max_periods, max_samples=max_samples)


def _contact_coefficients(grasp: PlanarGrasp) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
    cons = grasp.description.get("contacts") if grasp.description else None
    k = len(grasp.contacts)
    if not cons or len(cons) != k:
        raise ModelError("simulate: the grasp has no contact description (cn, ct); "
                         "use damping='linear'")
    cn = np.array([float(c["cn"]) for c in cons])
    ct = np.array([float(c["ct"]) for c in cons])
    mu = np.array([float(c.mu) for c in grasp.contacts])
    names = [c.name for c in grasp.contacts]
    return cn, ct, mu, names


def simulate(
    grasp: PlanarGrasp,
    *,
    perturbation: Sequence[float] | None = None,
    amplitude: float = 1e-6,
    t_end: float | None = None,
    rtol: float = 1e-9,
    atol: float | None = None,
    method: str = "LSODA",
    damping: str = "contact",
    fit_window: Sequence[float] = (0.2, 1.0),
    samples_per_period: int = 64,
    min_peaks: int = 4,
    n_time_constants: float = 6.0,
    min_periods: float = 10.0,
    max_periods: float = 400.0,
    max_samples: int = 200_001,
    stop_on_separation: bool = True,
) -> Simulation:
    """Integrate the nonlinear grasp dynamics from a perturbed equilibrium; compare rates.

    Parameters
    ----------
    grasp : PlanarGrasp
        From :func:`~asymdesign.grasp.planar.build_grasp` (its ``function`` is the wrench map).
    perturbation : sequence of float, optional
        Initial deviation from ``q*`` in physical units: ``n`` positions (zero velocity) or
        ``2 n`` positions and velocities. Default: the rightmost eigenmode, scaled to
        ``amplitude`` (module docstring).
    amplitude : float
        Scaled size ``||(x/L, y/L, theta)||`` of the default perturbation.
    t_end : float, optional
        Duration (s). Default ``n_time_constants / |abscissa|``, clipped to
        ``[min_periods, max_periods]`` periods of the rightmost mode.
    rtol, atol : float
        Integrator tolerances. ``atol=None`` uses per-component absolute tolerances of
        ``1e-3 rtol`` times the size of the initial perturbation (positions and velocities).
    method : {"LSODA", "Radau", "BDF", "DOP853", "RK45"}
        :func:`scipy.integrate.solve_ivp` method; the implicit ones get the CasADi Jacobian.
    damping : {"contact", "linear"}
        ``-G(q)^T C G(q) q'`` (per-contact dampers at the current configuration) or ``-Kd q'``.
    fit_window : pair of float
        Fractions of the run used by the rate fit (the start is skipped so that the rightmost
        mode dominates a user perturbation).
    samples_per_period : int
        Output samples per period of the rightmost mode (peak location).
    min_peaks : int
        Fewest peaks for the peak fit; otherwise ``log ||q - q*||`` is fitted.
    n_time_constants, min_periods, max_periods : float
        Default duration (see ``t_end``).
    max_samples : int
        Cap on the number of output samples.
    stop_on_separation : bool
        Stop the integration when a normal approach reaches 0 (terminal event).

    Returns
    -------
    Simulation

    Raises
    ------
    ModelError
        Bad options, a grasp without its wrench function, or a failed integration.
    """
    import casadi as ca

    if not isinstance(grasp, PlanarGrasp) or grasp.function is None:
        raise ModelError("simulate needs a PlanarGrasp built by build_grasp (with its wrench "
                         "function)")
    if damping not in ("contact", "linear"):
        raise ModelError(f"damping must be 'contact' or 'linear' (got {damping!r})")
    system = grasp.system
    n, k = 3, len(grasp.contacts)
    q_eq = np.asarray(grasp.q, dtype=np.float64).copy()
    L = float(grasp.length)
    scale = np.array([1.0 / L, 1.0 / L, 1.0])
    cn, ct, mu, names = _contact_coefficients(grasp)
    C = ca.DM(np.diag(np.concatenate([cn, ct])))

    dq = ca.SX.sym("dq", n)
    v = ca.SX.sym("v", n)
    q = ca.DM(q_eq) + dq
    out = grasp.function(q)
    w, dn, fn, ft, G = out[0], out[1], out[3], out[4], out[7]
    if damping == "contact":
        wd = -(G.T @ (C @ (G @ v)))
    else:
        wd = -(ca.DM(grasp.Kd) @ v)
    acc = ca.DM(np.linalg.inv(grasp.M)) @ (w + wd)
    y = ca.vertcat(dq, v)
    f_sym = ca.vertcat(v, acc)
    f_fun = ca.Function("grasp_rhs", [y], [f_sym])
    j_fun = ca.Function("grasp_jac", [y], [ca.jacobian(f_sym, y)])
    dn_fun = ca.Function("grasp_dn", [y], [ca.mmin(dn)])
    rates = G @ v
    mon = ca.Function("grasp_monitor", [y], [dn, fn + ca.DM(cn) * rates[:k],
                                             ft + ca.DM(ct) * rates[k:]])
    dn_eq = np.array([c.dn for c in grasp.contacts])

    def rhs(_t: float, yy: np.ndarray) -> np.ndarray:
        return np.asarray(f_fun(yy)).reshape(-1)

    def jac(_t: float, yy: np.ndarray) -> np.ndarray:
        return np.asarray(j_fun(yy))

    def separation(_t: float, yy: np.ndarray) -> float:
        return float(dn_fun(yy)) - 1e-3 * float(np.min(dn_eq))

    separation.terminal = True  # type: ignore[attr-defined]
    separation.direction = -1  # type: ignore[attr-defined]

    def monitor(t: np.ndarray, qs: np.ndarray, vs: np.ndarray, lost: bool) -> ContactMonitor:
        Y = np.hstack([qs - q_eq, vs]).T
        m = mon.map(Y.shape[1])
        dns, fns, fts = (np.asarray(a) for a in m(Y))  # (k, N)
        cap = mu[:, None] * fns
        with np.errstate(divide="ignore", invalid="ignore"):
            util = np.where(cap > 0, np.abs(fts) / cap, np.where(fts == 0, 0.0, np.inf))
        util = np.where(fns > 0, util, np.inf)
        sep = (dns <= 0) | (fns <= 0)
        slip = util > 1.0 + 1e-9
        bad = np.flatnonzero(np.any(sep | slip, axis=0))
        worst = int(np.unravel_index(np.argmax(np.where(np.isfinite(util), util, -1)),
                                     util.shape)[0]) if np.isfinite(util).any() else 0
        return ContactMonitor(
            min_approach=float(np.min(dns)),
            min_approach_ratio=float(np.min(dns / dn_eq[:, None])),
            min_normal_force=float(np.min(fns)),
            max_utilization=float(np.max(util)),
            separated=bool(np.any(sep) or lost),
            slipped=bool(np.any(slip)),
            first_violation=float(t[bad[0]]) if bad.size else (float(t[-1]) if lost else None),
            worst_contact=names[worst],
        )

    return _run(name=grasp.name or "planar grasp", model="nonlinear", damping=damping,
                system=system, rhs=rhs, jac=jac,
                event=separation if stop_on_separation else None, monitor=monitor, q_eq=q_eq,
                scale=scale, perturbation=perturbation, amplitude=amplitude, t_end=t_end,
                rtol=rtol, atol=atol, method=method, fit_window=fit_window,
                samples_per_period=samples_per_period, min_peaks=min_peaks,
                n_time_constants=n_time_constants, min_periods=min_periods,
                max_periods=max_periods, max_samples=max_samples)
