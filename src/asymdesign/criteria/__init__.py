"""Sufficient stability certificates for ``M p'' + Kd p' + Kp p = 0`` (docs/theory.md,
"Certificates").

One module per criterion, registered in one registry (:mod:`.registry`):

``"shapiro"`` (:mod:`.shapiro`) — Theorem 1 / Corollary 2.1 of A. Shapiro, "Stability of
second-order asymmetric linear mechanical systems with application to robot grasping"::

    alpha = lambda_min(Ks, M),  beta = lambda_min(Kd, M),
    gamma = ||L^{-1} Ka L^{-T}||_2  (M = L L^T)
    gamma < beta * sqrt(alpha)   =>   asymptotically stable.

``"damping_weighted"`` (:mod:`.damping_weighted`) — never weaker than Theorem 1::

    gamma_d = rho(Kd^{-1} Ka) = ||R^{-1} Ka R^{-T}||_2  (Kd = R R^T)
    gamma_d < sqrt(alpha)   =>   asymptotically stable.

The figures and their proved error bounds come from :mod:`.invariants` with the one rounding
model of :mod:`.rounding` (shared with :mod:`asymdesign.batch`); every criterion's verdict is
the rule :func:`.registry.decide`. A new criterion is one module that registers a
:class:`Criterion`; ``certify``, ``certify_batch``, ``compare``, sweeps, the CLI table and the
reports then offer it.
"""

from __future__ import annotations

from . import damping_weighted, shapiro  # noqa: F401  (register the built-in criteria, in order)
from .certificate import (
    DEFAULT_RTOL,
    METHODS,
    SEMIDEFINITE_REASON,
    Certificate,
    best_certificate,
    best_of,
    certificate_from_invariants,
    certificate_from_proof,
    certificates,
    certify,
    min_damping_scale,
    proofs_for,
    strongest,
)
from .decay import DecayRate, decay_rate
from .invariants import (
    PATHS,
    SOLVERS,
    SPARSE_AUTO_MAX_DENSITY,
    SPARSE_AUTO_MIN_N,
    InputUncertainty,
    Invariants,
    balanced,
    invariants,
    semidefinite_damping,
    unscale_invariants,
    use_sparse_path,
)
from .registry import (
    BEST,
    VERDICTS,
    VERDICTS_BY_STRENGTH,
    Criterion,
    CriterionNames,
    ProofMethod,
    all_names,
    check_method,
    criteria,
    criterion_interval,
    decide,
    get,
    get_proof,
    labels,
    names,
    proof_names,
    proofs,
    register,
    register_proof,
    unregister,
    unregister_proof,
)
from .rounding import (
    RATIO_ROUNDING,
    SAFETY,
    balance_exponent,
    charge_input_error,
)

__all__ = [
    "BEST",
    "DEFAULT_RTOL",
    "METHODS",
    "PATHS",
    "RATIO_ROUNDING",
    "SAFETY",
    "SEMIDEFINITE_REASON",
    "SOLVERS",
    "SPARSE_AUTO_MAX_DENSITY",
    "SPARSE_AUTO_MIN_N",
    "VERDICTS",
    "VERDICTS_BY_STRENGTH",
    "Certificate",
    "Criterion",
    "CriterionNames",
    "DecayRate",
    "InputUncertainty",
    "Invariants",
    "ProofMethod",
    "all_names",
    "balance_exponent",
    "balanced",
    "best_certificate",
    "best_of",
    "certificate_from_invariants",
    "certificate_from_proof",
    "certificates",
    "certify",
    "charge_input_error",
    "check_method",
    "criteria",
    "criterion_interval",
    "decay_rate",
    "decide",
    "get",
    "get_proof",
    "invariants",
    "labels",
    "min_damping_scale",
    "names",
    "proof_names",
    "proofs",
    "proofs_for",
    "register",
    "register_proof",
    "semidefinite_damping",
    "strongest",
    "unregister",
    "unregister_proof",
    "unscale_invariants",
    "use_sparse_path",
]


def __getattr__(name: str) -> object:
    """Deprecated names: ``InputError`` is :class:`InputUncertainty` (a record of input
    uncertainty, not an exception)."""
    if name == "InputError":
        import warnings

        warnings.warn("asymdesign.criteria.InputError is deprecated: use InputUncertainty "
                      "(a record of input uncertainty, not an exception)", DeprecationWarning,
                      stacklevel=2)
        return InputUncertainty
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
