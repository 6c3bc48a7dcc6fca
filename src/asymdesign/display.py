"""Display hooks: results of the lower layers render through printers the top layer registers.

A result class (say :class:`~asymdesign.symbolic.derive.Derivation`) offers ``to_latex()`` and
``_repr_latex_`` without importing its printer, which sits in a higher layer
(:mod:`asymdesign.report`): it calls :func:`render` with the name of the printer, and
:mod:`asymdesign.report` registers that printer by name when it is imported. The package defers
that import to the first :func:`render` of a printer not yet registered
(:mod:`asymdesign.deferred`, name ``"printers"``), so ``import asymdesign`` stays cheap.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .deferred import require

__all__ = ["register", "render"]

_PRINTERS: dict[str, Callable[..., Any]] = {}


def register(name: str, printer: Callable[..., Any]) -> None:
    """Register (or replace) the printer called ``name``.

    Parameters
    ----------
    name : str
        E.g. ``"derivation_latex"``.
    printer : callable
        Called as ``printer(obj, **kwargs)``.
    """
    _PRINTERS[name] = printer


def render(name: str, obj: Any, **kwargs: Any) -> Any:
    """Run the printer called ``name`` on ``obj``.

    Raises
    ------
    LookupError
        When no printer of that name is registered.
    """
    if name not in _PRINTERS:
        require("printers")
    try:
        printer = _PRINTERS[name]
    except KeyError:
        raise LookupError(f"no printer {name!r} is registered (import asymdesign.report)"
                          ) from None
    return printer(obj, **kwargs)
