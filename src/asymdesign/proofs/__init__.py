"""Verified stability proofs operating on the System: Lyapunov certificates, eigenvalue
enclosures, proofs over parameter sets.

Each proof registers itself with :func:`asymdesign.criteria.register_proof`, in order of cost:
``"lyapunov"`` (:mod:`.lyapunov`), then ``"enclosure"`` (:mod:`.enclosures`).
"""

from . import lyapunov as lyapunov  # registers "lyapunov" first: the cheaper proof is tried first
from .enclosures import (
    DEFAULT_MAX_PREC,
    ENCLOSURE,
    ENCLOSURE_BEST_N,
    ENCLOSURE_MAX_N,
    POLYNOMIAL_MAX_N,
    Enclosure,
    enclosure,
)
from .lyapunov import (
    LYAPUNOV,
    LYAPUNOV_BEST_N,
    LYAPUNOV_MAX_N,
    LyapunovProof,
    componentwise_errors,
    lyapunov_candidate,
    lyapunov_proof,
    prove_lyapunov,
    residual_matrix,
    solve_lyapunov,
)
from .sets import (
    AffineData,
    BoxProof,
    IntervalProof,
    affine_data,
    affine_parts,
    certify_box,
    certify_interval,
    formation_bound,
    prove_piece,
)

__all__ = ["DEFAULT_MAX_PREC", "ENCLOSURE", "ENCLOSURE_BEST_N", "ENCLOSURE_MAX_N", "LYAPUNOV",
           "LYAPUNOV_BEST_N", "LYAPUNOV_MAX_N", "POLYNOMIAL_MAX_N", "AffineData", "BoxProof",
           "Enclosure", "IntervalProof", "LyapunovProof", "affine_data", "affine_parts",
           "certify_box", "certify_interval", "componentwise_errors", "enclosure",
           "formation_bound", "lyapunov_candidate", "lyapunov_proof", "prove_lyapunov",
           "prove_piece", "residual_matrix", "solve_lyapunov"]
