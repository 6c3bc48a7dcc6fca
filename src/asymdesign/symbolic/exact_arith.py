"""Deprecated: exact rational arithmetic moved to :mod:`asymdesign.rational`.

Importing this module emits a :class:`DeprecationWarning`; every public name still works.
"""

from __future__ import annotations

import warnings

from ..rational import (
    DEFAULT_MAX_N,
    DEFAULT_MAX_REFINEMENTS,
    ExactCertificate,
    ExactStability,
    ExactSystem,
    RationalMatrix,
    as_exact_system,
    certify_exact,
    characteristic_polynomial_exact,
    hurwitz_exact,
    is_positive_definite_exact,
    to_rational_matrix,
)
from ..rational.certificate import CHECK_ALPHA, CHECK_BETA, CHECK_GAMMA, CHECK_GAMMA_D, CHECK_KS

__all__ = [
    "CHECK_ALPHA",
    "CHECK_BETA",
    "CHECK_GAMMA",
    "CHECK_GAMMA_D",
    "CHECK_KS",
    "DEFAULT_MAX_N",
    "DEFAULT_MAX_REFINEMENTS",
    "ExactCertificate",
    "ExactStability",
    "ExactSystem",
    "RationalMatrix",
    "as_exact_system",
    "certify_exact",
    "characteristic_polynomial_exact",
    "hurwitz_exact",
    "is_positive_definite_exact",
    "to_rational_matrix",
]

warnings.warn("asymdesign.symbolic.exact_arith is deprecated: import from asymdesign.rational",
              DeprecationWarning, stacklevel=2)
