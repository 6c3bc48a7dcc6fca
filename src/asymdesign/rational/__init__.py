"""Exact rational arithmetic: rounding-free certificates and stability tests.

Every matrix is held as a tuple of rows of :class:`fractions.Fraction`; a float is converted as its
exact binary value, so an :class:`ExactSystem` built from a :class:`~asymdesign.system.System`
describes *exactly* the system the floats describe, and no floating-point number enters a verdict.

* :mod:`~asymdesign.rational.matrix`: conversion (:func:`to_rational_matrix`) and exact linear
  algebra (fraction-free ``L D L^T``, :func:`is_positive_definite_exact`).
* :mod:`~asymdesign.rational.system`: :class:`ExactSystem`.
* :mod:`~asymdesign.rational.certificate`: :func:`certify_exact`, the exact counterparts of the
  float certificates, at rational levels chosen from the float invariants.
* :mod:`~asymdesign.rational.hurwitz`: :func:`hurwitz_exact`, exact Routh–Hurwitz on
  ``det(lambda^2 M + lambda Kd + Kp)``.

This package was ``asymdesign.symbolic.exact_arith``; that path still works and warns.
"""

from .certificate import DEFAULT_MAX_REFINEMENTS, ExactCertificate, certify_exact
from .hurwitz import DEFAULT_MAX_N, ExactStability, characteristic_polynomial_exact, hurwitz_exact
from .matrix import RationalMatrix, is_positive_definite_exact, to_rational_matrix
from .system import ExactSystem, as_exact_system

__all__ = [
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
