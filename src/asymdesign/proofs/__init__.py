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
    solve_lyapunov,
)

__all__ = ["LYAPUNOV", "LYAPUNOV_BEST_N", "LYAPUNOV_MAX_N", "LyapunovProof", "lyapunov_candidate",
           "lyapunov_proof", "prove_lyapunov", "residual_matrix", "solve_lyapunov"]
