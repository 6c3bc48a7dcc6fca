"""asymdesign: certify and design the stability of second-order asymmetric linear systems.

``M p'' + Kd p' + Kp p = 0`` with ``M`` symmetric positive definite, ``Kd`` symmetric positive
semidefinite and ``Kp`` asymmetric (symmetric part ``Ks``, skew part ``Ka``). With
``alpha = lambda_min(Ks, M)``, ``beta = lambda_min(Kd, M)`` and ``gamma`` the norm of the
mass-whitened ``Ka``, the system is asymptotically stable whenever ``gamma < beta * sqrt(alpha)``;
the damping-weighted bound ``rho(Kd^{-1} Ka) < sqrt(alpha)`` is never weaker.
"""

from . import proofs as proofs  # registers the proof methods ("lyapunov", ...) with certify
from . import report as report  # registers the printers of the lower layers' results
from .batch import BatchCertificates, certify_batch
from .criteria import (
    METHODS,
    Certificate,
    DecayRate,
    InputUncertainty,
    Invariants,
    certify,
    decay_rate,
    invariants,
    min_damping_scale,
)
from .errors import ModelError
from .exact import (
    Comparison,
    LyapunovResult,
    StabilityBoundary,
    compare,
    eigenvalues,
    is_stable,
    lyapunov_check,
    spectral_abscissa,
    stability_boundary,
)
from .proofs import BoxProof, IntervalProof, certify_box, certify_interval
from .sweep import SweepResult, sweep
from .system import System
from .version import __version__

__all__ = [
    "METHODS",
    "BatchCertificates",
    "BoxProof",
    "Certificate",
    "Comparison",
    "DecayRate",
    "InputUncertainty",
    "IntervalProof",
    "Invariants",
    "LyapunovResult",
    "ModelError",
    "StabilityBoundary",
    "SweepResult",
    "System",
    "__version__",
    "certify",
    "certify_batch",
    "certify_box",
    "certify_interval",
    "compare",
    "decay_rate",
    "eigenvalues",
    "invariants",
    "is_stable",
    "lyapunov_check",
    "min_damping_scale",
    "spectral_abscissa",
    "stability_boundary",
    "sweep",
]
