"""Exceptions shared by every layer of asymdesign."""

from __future__ import annotations

__all__ = ["ItemError", "ModelError"]


class ModelError(ValueError):
    """An invalid model: a matrix, file, key or expression that cannot describe a system.

    The message names the offending matrix, key or line and the reason, e.g.
    ``Kd is not positive definite (smallest eigenvalue -0.31)``.
    """


class ItemError(ModelError):
    """A ModelError about item ``index`` of a stack (``None``: a shared matrix).

    ``detail`` is the message without the item label (``"Kd is not positive definite ..."``),
    for callers that name the item differently (a grid point).
    """

    def __init__(self, message: str, index: int | None, detail: str):
        super().__init__(message)
        self.index = index
        self.detail = detail
