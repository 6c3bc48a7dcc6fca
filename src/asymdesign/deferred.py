"""Registrations the package defers to their first use, so that ``import asymdesign`` is cheap.

Two registries of lower layers are filled by higher ones: the proof methods of
:mod:`asymdesign.proofs` register with :mod:`asymdesign.criteria.registry`, the printers of
:mod:`asymdesign.report` with :mod:`asymdesign.display`. Importing those providers costs NumPy,
SciPy, SymPy and python-flint, which ``asymdesign --version`` must not pay. So the package
(``asymdesign/__init__.py``, which always runs before any of its modules) names here the loader
of each provider (:func:`provide`), and a registry calls :func:`require` before it is read: the
first read imports the provider, whichever module was imported first.

The names are ``"proofs"`` (the proof methods) and ``"printers"`` (the display printers).
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["provide", "require"]

_LOADERS: dict[str, Callable[[], object]] = {}
_DONE: set[str] = set()


def provide(name: str, loader: Callable[[], object]) -> None:
    """Name the loader of the registrations called ``name``.

    Parameters
    ----------
    name : str
        ``"proofs"`` or ``"printers"``.
    loader : callable
        Called without arguments, at most once (unless it raises); it imports the module that
        makes the registrations.
    """
    _LOADERS[name] = loader


def require(name: str) -> None:
    """Make the registrations called ``name`` (once; nothing when no loader was provided).

    Re-entrant: a registration that the loader triggers and that calls :func:`require` again
    (a proof registering itself) returns at once.
    """
    if name in _DONE:
        return
    loader = _LOADERS.get(name)
    if loader is None:
        return
    _DONE.add(name)
    try:
        loader()
    except BaseException:
        _DONE.discard(name)
        raise
