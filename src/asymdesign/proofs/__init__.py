"""Verified stability proofs operating on the System: Lyapunov certificates, eigenvalue
enclosures, proofs over parameter sets."""

from .lyapunov import (
    LYAPUNOV,
    LYAPUNOV_BEST_N,
    LYAPUNOV_MAX_N,
    LyapunovProof,
    lyapunov_candidate,
    lyapunov_proof,
    prove_lyapunov,
    residual_matrix,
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

__all__ = [
    "LYAPUNOV",
    "LYAPUNOV_BEST_N",
    "LYAPUNOV_MAX_N",
    "AffineData",
    "BoxProof",
    "IntervalProof",
    "LyapunovProof",
    "affine_data",
    "affine_parts",
    "certify_box",
    "certify_interval",
    "formation_bound",
    "lyapunov_candidate",
    "lyapunov_proof",
    "prove_lyapunov",
    "prove_piece",
    "residual_matrix",
]
