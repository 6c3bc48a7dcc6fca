"""Independent re-verification of design optima by the core certificates."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..criteria import Certificate, InputUncertainty, certify
from ..errors import ModelError
from ..system import System

__all__ = ["BACKOFF_STEPS", "back_off"]

#: Relative steps tried, from the optimum toward the reference point.
BACKOFF_STEPS = (1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 0.1, 0.5, 1.0)


def back_off(make_system: Callable[[np.ndarray], System], x_opt: np.ndarray,
             x_ref: np.ndarray | None, method: str,
             input_error: Callable[[np.ndarray], InputUncertainty] | None = None,
             ) -> tuple[np.ndarray | None, Certificate | None]:
    """A certified point on the segment from the optimum ``x_opt`` toward ``x_ref``.

    A criterion optimum lies on the criterion boundary, where the certificate is (rightly)
    inconclusive. The first point ``x_opt + theta (x_ref - x_opt)`` with ``theta`` in
    :data:`BACKOFF_STEPS` that :func:`asymdesign.certify` certifies is returned with its
    certificate; for affine families and a certified ``x_ref`` this succeeds by convexity.
    ``(None, None)`` when no point on the segment is certified (or ``x_ref`` is None and
    ``x_opt`` itself is not). ``input_error(x)``, when given, bounds the rounding of the
    matrices that ``make_system(x)`` forms (e.g. :meth:`AffineFamily.input_error`).
    """
    x_opt = np.asarray(x_opt, dtype=np.float64)
    candidates = [x_opt] if x_ref is None else [
        x_opt + theta * (np.asarray(x_ref, dtype=np.float64) - x_opt) for theta in
        (0.0, *BACKOFF_STEPS)]
    for x in candidates:
        try:
            err = None if input_error is None else input_error(x)
            cert = certify(make_system(x), method, input_error=err)
        except ModelError:
            continue
        if cert.certified:
            return x, cert
    return None, None
