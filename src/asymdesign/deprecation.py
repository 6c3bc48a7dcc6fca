"""Keyword arguments that were renamed: the old name keeps working for one release."""

from __future__ import annotations

import warnings
from typing import Any

__all__ = ["renamed_keyword"]


def renamed_keyword(function: str, old: str, new: str, old_value: Any, new_value: Any) -> Any:
    """The value of keyword ``new``, or of its deprecated former name ``old``.

    Parameters
    ----------
    function : str
        The function's name, for the message.
    old, new : str
        The former and the current keyword.
    old_value : Any
        What the caller passed as ``old`` (``None`` when not passed).
    new_value : Any
        What the caller passed as ``new`` (or its default).

    Returns
    -------
    Any
        ``old_value`` (with a ``DeprecationWarning``) when given, else ``new_value``.
    """
    if old_value is None:
        return new_value
    warnings.warn(f"{function}({old}=...) is deprecated: use {new}=...", DeprecationWarning,
                  stacklevel=3)
    return old_value
