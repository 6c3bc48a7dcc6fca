"""Design by optimization (docs/theory.md, "Design by optimization"): convex designs (cvxpy +
Clarabel), robust polytopes, nonlinear designs (CasADi + IPOPT) and their exact counterparts."""

from .convex import criterion_constraints, max_asymmetry, max_parameter, min_damping
from .exact import exact_max_scale, exact_optimum, exact_optimum_nonlinear
from .family import AffineFamily, LinearConstraints
from .nonlinear import FORMULATIONS, Parametrization, design_nonlinear, max_parameter_nonlinear
from .result import EXACT_STATUSES, STATUSES, DesignResult, ExactOptimum
from .robust import RobustCertificate, certify_polytope
from .verify import back_off

__all__ = [
    "EXACT_STATUSES",
    "FORMULATIONS",
    "STATUSES",
    "AffineFamily",
    "DesignResult",
    "ExactOptimum",
    "LinearConstraints",
    "Parametrization",
    "RobustCertificate",
    "back_off",
    "certify_polytope",
    "criterion_constraints",
    "design_nonlinear",
    "exact_max_scale",
    "exact_optimum",
    "exact_optimum_nonlinear",
    "max_asymmetry",
    "max_parameter",
    "max_parameter_nonlinear",
    "min_damping",
]
