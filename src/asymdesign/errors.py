"""Exceptions shared by every layer of asymdesign.

Every exception class of the package is defined here, once; the modules that raise them import
them from here (and re-export them where they used to be defined, so old imports keep working).
"""

from __future__ import annotations

__all__ = ["ItemError", "ModelError", "NonPolynomialError"]


class ModelError(ValueError):
    """An invalid model: a matrix, file, key or expression that cannot describe a system.

    The message names the offending matrix, key or line and the reason, e.g.
    ``Kd is not positive definite (smallest eigenvalue -0.31)``.
    """


class ItemError(ModelError):
    """A ModelError about item ``index`` of a stack (``None``: a shared matrix).

    ``detail`` is the message without the item label (``"Kd is not positive definite ..."``),
    for callers that name the item differently (a grid point).

    Parameters
    ----------
    message : str
        The full message, naming the item (``"Kd[3] is not positive definite ..."``).
    index : int or None
        Index of the item in the stack; ``None`` when a shared (unstacked) matrix is invalid.
    detail : str
        The message without the item label.
    """

    def __init__(self, message: str, index: int | None, detail: str):
        super().__init__(message)
        self.index = index
        self.detail = detail


class NonPolynomialError(ValueError):
    """Non-polynomial conditions on an unbounded domain: the grid fallback needs finite ends."""
