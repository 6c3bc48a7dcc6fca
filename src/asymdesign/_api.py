"""The public names of the package (``asymdesign.__all__``), imported all at once by the first use
of any of them (``asymdesign.__getattr__``), not by ``import asymdesign``.

Importing this module also registers the proof methods (:mod:`asymdesign.proofs`) with
``certify`` and the printers of the lower layers' results (:mod:`asymdesign.report`).
"""

from __future__ import annotations

from . import proofs as proofs
from . import report as report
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
