"""Strict JSON output (RFC 8259) for results: ``inf`` as ``"inf"``, ``nan`` as ``null``."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["dumps_json"]


# ---------------------------------------------------------------------------------------- JSON
def _jsonable(obj: Any) -> Any:
    """Plain JSON-compatible data; non-finite floats become ``"inf"``, ``"-inf"`` or ``None``."""
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        if math.isnan(obj):
            return None
        if math.isinf(obj):
            return "inf" if obj > 0 else "-inf"
        return obj
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, Mapping):
        out: dict[str, Any] = {}
        for key, value in obj.items():
            if isinstance(key, np.generic):
                key = key.item()
            if isinstance(key, bool) or not isinstance(key, str | int):
                raise TypeError(f"JSON object keys must be str or int (got {type(key).__name__})")
            out[str(key)] = _jsonable(value)
        return out
    if isinstance(obj, list | tuple):
        return [_jsonable(x) for x in obj]
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    to_dict = getattr(obj, "to_dict", None)
    if callable(to_dict):
        return _jsonable(to_dict())
    raise TypeError(f"object of type {type(obj).__name__} is not JSON serializable")


def dumps_json(obj: Any, *, indent: int | None = 2, sort_keys: bool = False) -> str:
    """Serialize ``obj`` to strict JSON (RFC 8259), whatever floats it holds.

    Parameters
    ----------
    obj : Any
        Nested dicts, lists and tuples of ``str``, ``int``, ``float``, ``bool`` and ``None``;
        NumPy scalars and arrays; objects with a ``to_dict()`` method (e.g. results); paths.
    indent : int or None
        Passed to :func:`json.dumps`; ``None`` gives a single line.
    sort_keys : bool
        Passed to :func:`json.dumps`.

    Returns
    -------
    str
        JSON text in which ``+inf`` and ``-inf`` are the strings ``"inf"`` and ``"-inf"`` and
        ``nan`` is ``null``; it never contains the non-standard tokens ``NaN`` or ``Infinity``.

    Raises
    ------
    TypeError
        For objects that have no JSON representation (complex numbers, sets, ...).
    """
    return json.dumps(_jsonable(obj), indent=indent, sort_keys=sort_keys, allow_nan=False)
