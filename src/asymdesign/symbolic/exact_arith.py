"""Deprecated: exact rational arithmetic moved to :mod:`asymdesign.rational`.

Importing this module emits a :class:`DeprecationWarning`; every public name it had still works
(served from :mod:`asymdesign.rational` and, for the ``CHECK_*`` labels,
:mod:`asymdesign.rational.certificate`).
"""

from __future__ import annotations

import warnings
from typing import Any

from .. import rational
from ..rational import certificate

__all__ = list(rational.__all__)
#: The labels of the exact checks, public here too (not in ``__all__``, as before).
CHECK_LABELS = tuple(n for n in certificate.__all__ if n.startswith("CHECK_"))


def __getattr__(name: str) -> Any:
    """The public names of the old module, from their new homes."""
    if name in __all__:
        return getattr(rational, name)
    if name in CHECK_LABELS:
        return getattr(certificate, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


warnings.warn("asymdesign.symbolic.exact_arith is deprecated: import from asymdesign.rational",
              DeprecationWarning, stacklevel=2)
