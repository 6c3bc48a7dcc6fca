"""The finish step every design calls: back off to a certified point, attach the exact optimum.

A design solver's optimum lies on the criterion boundary, where the certificate is (rightly)
inconclusive, and the solver's word is never trusted. Every design therefore ends the same way:

1. :func:`certified_toward`: the optimum is backed off toward reference points
   (:func:`asymdesign.design.verify.back_off`) through a system maker that refuses points outside
   the design's constraints (:func:`constrained`), and each point found is re-certified by
   :func:`asymdesign.certify` with the rounding of forming its matrices charged;
2. :func:`attach_exact`: the exact counterpart of the problem (spectral abscissa ``<= -eps``,
   :mod:`asymdesign.design.exact`), searched from a verified start, is attached to the result.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from ..criteria import Certificate, InputUncertainty
from ..errors import ModelError
from ..system import System
from .result import DesignResult, ExactOptimum
from .verify import back_off

__all__ = ["attach_exact", "certified_toward", "constrained"]


def constrained(make_system: Callable[[np.ndarray], System], feasible: Callable[[np.ndarray], bool],
                what: str) -> Callable[[np.ndarray], System]:
    """``make_system`` that raises ``ModelError("point violates " + what)`` where not
    ``feasible`` (so that :func:`back_off` passes over such points)."""

    def checked(x: np.ndarray) -> System:
        if not feasible(x):
            raise ModelError(f"point violates {what}")
        return make_system(x)

    return checked


def certified_toward(make_system: Callable[[np.ndarray], System], x_opt: np.ndarray,
                     refs: Sequence[np.ndarray | None], method: str,
                     input_error: Callable[[np.ndarray], InputUncertainty] | None = None,
                     ) -> list[tuple[np.ndarray | None, np.ndarray, Certificate]]:
    """Back off from ``x_opt`` toward each reference point in turn.

    Returns
    -------
    list of (ref, point, certificate)
        One entry per reference toward which a certified point was found (``ref`` None: the
        optimum itself was tried), in the order of ``refs``.
    """
    out = []
    for ref in refs:
        cx, cert = back_off(make_system, x_opt, ref, method, input_error)
        if cx is not None and cert is not None:
            out.append((ref, cx, cert))
    return out


def attach_exact(result: DesignResult, search: Callable[[], ExactOptimum | None] | None,
                 note: str = "") -> DesignResult:
    """``result`` with the exact optimum ``search()`` attached and ``note`` added to its message.

    ``search`` is called only for an optimal result (``None``: no exact counterpart asked for).
    """
    if search is None or not result.ok:
        return result
    message = "; ".join(m for m in (result.message, note) if m)
    return replace(result, exact=search(), message=message)
