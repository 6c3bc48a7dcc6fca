"""Symbolic derivations with SymPy.

Parametric systems, closed-form criteria (``alpha(s), beta, gamma(s), gamma_d(s)``), admissible
sets as exact intervals, exact (Liénard–Chipart) stability regions, LaTeX and code generation.

Exact rational arithmetic (``certify_exact``, ``hurwitz_exact``, ``ExactSystem``, ...) lives in
:mod:`asymdesign.rational`; those names are still importable from here, with a
:class:`DeprecationWarning`.
"""

from __future__ import annotations

import warnings
from typing import Any

from .. import rational
from .derive import Derivation, derive, leading_minors
from .parametric import NumericFunctions, ParametricSystem
from .region import (
    LAMBDA,
    ExactRegion,
    characteristic_polynomial,
    exact_region,
    hurwitz_determinants,
    lienard_chipart,
)
from .sets import ParameterSet, solve_inequalities

__all__ = [
    "LAMBDA",
    "Derivation",
    "ExactRegion",
    "NumericFunctions",
    "ParameterSet",
    "ParametricSystem",
    "characteristic_polynomial",
    "derive",
    "exact_region",
    "hurwitz_determinants",
    "leading_minors",
    "lienard_chipart",
    "solve_inequalities",
]

#: Names that moved to :mod:`asymdesign.rational` (still served here, with a warning).
MOVED_TO_RATIONAL = (
    "ExactCertificate",
    "ExactStability",
    "ExactSystem",
    "certify_exact",
    "characteristic_polynomial_exact",
    "hurwitz_exact",
    "is_positive_definite_exact",
    "to_rational_matrix",
)


def __getattr__(name: str) -> Any:
    """Serve the names that moved to :mod:`asymdesign.rational`, with a DeprecationWarning."""
    if name in MOVED_TO_RATIONAL:
        warnings.warn(f"asymdesign.symbolic.{name} is deprecated: use asymdesign.rational.{name}",
                      DeprecationWarning, stacklevel=2)
        return getattr(rational, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
