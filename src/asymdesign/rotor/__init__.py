"""Rotordynamics: rotor models, ROSS models, and their stability analyses.

* :mod:`asymdesign.rotor.model` — :class:`RotorModel` (``M``, ``C(speed)``, ``K(speed)``, the
  gyroscopic ``G``, dof labels ``"node3.x"``), built-in :func:`jeffcott_rotor` and
  :func:`rigid_rotor`.
* :mod:`asymdesign.rotor.ross` — :func:`from_ross`, :func:`ross_example` (ROSS is imported only
  inside them: ``pip install 'asymdesign[rotor]'``).
* :mod:`asymdesign.rotor.analysis` — :func:`modal` (frequencies, damping ratios, log decrements,
  whirl), :func:`threshold_speed`, :func:`cross_coupling_threshold` (API 684 Level I ``Q0``
  with a proved stable range), :func:`stability_map`.

This package sits above the exact references, the proofs and the designs, below the studies and
the command line (docs/architecture.md).
"""

from .analysis import (
    DEFAULT_RTOL,
    OVERDAMPED,
    CrossCouplingFamily,
    CrossCouplingThreshold,
    ModalResult,
    Mode,
    StabilityMap,
    ThresholdSpeed,
    cross_coupling_threshold,
    log_decrement,
    modal,
    q_family,
    stability_map,
    threshold_speed,
)
from .model import LATERAL, RotorModel, check_speed, jeffcott_rotor, rigid_rotor
from .ross import ROSS_EXAMPLES, from_ross, ross_example, ross_modal

__all__ = [
    "DEFAULT_RTOL",
    "LATERAL",
    "OVERDAMPED",
    "ROSS_EXAMPLES",
    "CrossCouplingFamily",
    "CrossCouplingThreshold",
    "ModalResult",
    "Mode",
    "RotorModel",
    "StabilityMap",
    "ThresholdSpeed",
    "check_speed",
    "cross_coupling_threshold",
    "from_ross",
    "jeffcott_rotor",
    "log_decrement",
    "modal",
    "q_family",
    "rigid_rotor",
    "ross_example",
    "ross_modal",
    "stability_map",
    "threshold_speed",
]
