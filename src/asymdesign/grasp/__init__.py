"""Grasps and fixtures (docs/theory.md, "Grasps and fixtures"): frictional contact laws whose
stiffness is asymmetric (Hertz–Walton), planar grasps, the wedge study, preload synthesis and
time-domain validation. Object and finger geometry: :mod:`asymdesign.grasp.geometry`; equilibrium
and linearization: :mod:`asymdesign.grasp.planar`; TOML grasp files:
:mod:`asymdesign.grasp.study`."""

from .contact import (
    MATERIALS,
    ContactLaw,
    ContactValidity,
    HertzLinearContact,
    HertzWaltonContact,
    LinearContact,
    Material,
    default_contact,
    effective_modulus,
    effective_radius,
    effective_shear_modulus,
)
from .geometry import Arc, FingerContact, GraspObject, Segment
from .planar import (
    ContactState,
    ForceClosure,
    PlanarGrasp,
    build_grasp,
    force_closure,
    preload_wrench_function,
)
from .simulate import ContactMonitor, RateFit, Simulation, simulate, simulate_linear
from .synthesis import (
    PreloadResult,
    ScaleLimit,
    SynthesisResult,
    best_contact_locations,
    best_preload_profile,
    max_preload,
)
from .wedge import DEFAULTS as WEDGE_DEFAULTS
from .wedge import WedgeStudy, wedge_grasp, wedge_params, wedge_phi_limit, wedge_study

__all__ = [
    "MATERIALS",
    "WEDGE_DEFAULTS",
    "Arc",
    "ContactLaw",
    "ContactMonitor",
    "ContactState",
    "ContactValidity",
    "FingerContact",
    "ForceClosure",
    "GraspObject",
    "HertzLinearContact",
    "HertzWaltonContact",
    "LinearContact",
    "Material",
    "PlanarGrasp",
    "PreloadResult",
    "RateFit",
    "ScaleLimit",
    "Segment",
    "Simulation",
    "SynthesisResult",
    "WedgeStudy",
    "best_contact_locations",
    "best_preload_profile",
    "build_grasp",
    "default_contact",
    "effective_modulus",
    "effective_radius",
    "effective_shear_modulus",
    "force_closure",
    "max_preload",
    "preload_wrench_function",
    "simulate",
    "simulate_linear",
    "wedge_grasp",
    "wedge_params",
    "wedge_phi_limit",
    "wedge_study",
]
