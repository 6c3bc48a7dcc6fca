"""asymdesign: certify and design the stability of second-order asymmetric linear systems.

``M p'' + Kd p' + Kp p = 0`` with ``M`` symmetric positive definite, ``Kd`` symmetric positive
semidefinite and ``Kp`` asymmetric (symmetric part ``Ks``, skew part ``Ka``). With
``alpha = lambda_min(Ks, M)``, ``beta = lambda_min(Kd, M)`` and ``gamma`` the norm of the
mass-whitened ``Ka``, the system is asymptotically stable whenever ``gamma < beta * sqrt(alpha)``;
the damping-weighted bound ``rho(Kd^{-1} Ka) < sqrt(alpha)`` is never weaker.

Importing the package is cheap (``asymdesign --version`` must not pay for NumPy, SciPy, SymPy,
cvxpy or CasADi): the names of :data:`__all__` are imported on first use (``asymdesign.certify``
or ``from asymdesign import certify``), all at once. The registrations that lower layers read
(the proof methods of :mod:`asymdesign.proofs`, the printers of :mod:`asymdesign.report`) are
deferred to their first reader (:mod:`asymdesign.deferred`). A submodule is an attribute of the
package once it is imported (``import asymdesign.criteria``), as for any package.
"""

from __future__ import annotations

import sys
import types
from typing import TYPE_CHECKING, Any

from . import deferred
from .version import __version__

if TYPE_CHECKING:  # what the first use of a public name binds (_load_public)
    from ._api import (
        METHODS,
        BatchCertificates,
        BoxProof,
        Certificate,
        Comparison,
        DecayRate,
        InputUncertainty,
        IntervalProof,
        Invariants,
        LyapunovResult,
        ModelError,
        StabilityBoundary,
        SweepResult,
        System,
        certify,
        certify_batch,
        certify_box,
        certify_interval,
        compare,
        decay_rate,
        eigenvalues,
        invariants,
        is_stable,
        lyapunov_check,
        min_damping_scale,
        spectral_abscissa,
        stability_boundary,
        sweep,
    )

__all__ = [
    "METHODS",
    "BatchCertificates",
    "BoxProof",
    "Certificate",
    "Comparison",
    "DecayRate",
    "InputUncertainty",
    "IntervalProof",
    "Invariants",
    "LyapunovResult",
    "ModelError",
    "StabilityBoundary",
    "SweepResult",
    "System",
    "__version__",
    "certify",
    "certify_batch",
    "certify_box",
    "certify_interval",
    "compare",
    "decay_rate",
    "eigenvalues",
    "invariants",
    "is_stable",
    "lyapunov_check",
    "min_damping_scale",
    "spectral_abscissa",
    "stability_boundary",
    "sweep",
]


def _load_proofs() -> None:
    """Register the proof methods (``"lyapunov"``, ``"enclosure"``) with ``certify``."""
    from . import proofs  # noqa: F401


def _load_printers() -> None:
    """Register the printers of the lower layers' results (``_repr_html_``, ``to_latex``)."""
    from . import report  # noqa: F401


deferred.provide("proofs", _load_proofs)
deferred.provide("printers", _load_printers)


def _load_public() -> None:
    """Bind every public name in the package namespace: the first use of any of them."""
    from . import _api

    globals().update({name: getattr(_api, name) for name in _api.__all__})


def __getattr__(name: str) -> Any:
    """The public names on first use; a submodule while it is being imported; else
    ``AttributeError`` (so that ``from . import submodule`` imports it)."""
    if name in __all__:
        _load_public()
        return globals()[name]
    module = sys.modules.get(f"{__name__}.{name}")
    if module is not None:
        return module
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _Package(types.ModuleType):
    """The package's module type: a public name wins over a submodule of the same name.

    ``asymdesign.sweep`` is the function :func:`asymdesign.sweep.sweep`, although the import
    system binds the submodule ``asymdesign.sweep`` to the package's attribute ``sweep`` when it
    is first imported (which may now happen before the public names are bound, e.g. by
    ``from asymdesign.sweep import load_sweep_study``). That binding is skipped, so the
    attribute comes from :func:`__getattr__`; ``from asymdesign.sweep import ...`` reads
    ``sys.modules`` and is unaffected.
    """

    def __setattr__(self, name: str, value: Any) -> None:
        if name in __all__ and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
