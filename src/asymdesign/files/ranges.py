"""Parameter ranges: one syntax, ``{ min = ..., max = ..., num = ... }`` (``np.linspace``).

The same range is written in study ``[parameters]`` (``s = { min = 0, max = 4, num = 201 }``),
in the ``[sweep]`` table of sweep files, and on the command line (``--grid s=0:4:201``). All three
are read here into a :class:`Range`.

Deprecated: the keys ``start`` and ``stop`` (the old spelling of sweep axes) are still read as
``min`` and ``max``, with a :class:`FutureWarning` (a deprecation of the file format, shown to
the user by default); they will be removed in the next release.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ModelError
from .locate import Located, type_name
from .values import format_number, real

__all__ = ["DEPRECATED_RANGE_KEYS", "RANGE_KEYS", "Range", "parse_range", "parse_range_option"]

#: Keys of a range table.
RANGE_KEYS = ("min", "max", "num")
#: Old spellings still read (with a FutureWarning): old key -> key.
DEPRECATED_RANGE_KEYS = {"start": "min", "stop": "max"}


@dataclass(frozen=True)
class Range:
    """``np.linspace(min, max, num)``; ``raw_min`` / ``raw_max`` keep the file's spelling."""

    min: float
    max: float
    num: int
    raw_min: Any = field(default=None, repr=False)
    raw_max: Any = field(default=None, repr=False)

    def axis(self, num: int | None = None) -> np.ndarray:
        """``np.linspace(min, max, num)`` (the range's ``num`` by default)."""
        return np.linspace(self.min, self.max, self.num if num is None else num)


def _canonical(spec: Mapping[str, Any], where: str) -> dict[str, Any]:
    """``spec`` with ``start``/``stop`` renamed ``min``/``max`` (FutureWarning)."""
    old = [k for k in DEPRECATED_RANGE_KEYS if k in spec]
    if not old:
        return dict(spec)
    clash = [k for k in old if DEPRECATED_RANGE_KEYS[k] in spec]
    if clash:
        new = DEPRECATED_RANGE_KEYS[clash[0]]
        raise ModelError(f"{where}.{clash[0]}: give {new}, not both {new} and {clash[0]}")
    warnings.warn(f"{where}: the range keys start and stop are deprecated; write "
                  "{ min = ..., max = ..., num = ... }", FutureWarning, stacklevel=4)
    return {DEPRECATED_RANGE_KEYS.get(k, k): v for k, v in spec.items()}


def parse_range(loc: Located, spec: Mapping[str, Any], where: str, key: str,
                section: str | None, *, default_num: int | None = None,
                ordered: bool = True, exclusive: bool = False) -> Range | None:
    """The range given by the keys ``min``, ``max`` and ``num`` of the table ``spec``.

    Parameters
    ----------
    loc : Located
    spec : mapping
        The table (``{ min = 0, max = 4, num = 201 }``); ``min`` and ``max`` are numbers or
        expression strings.
    where : str
        Its key path (``parameters.s``, ``sweep.s``).
    key, section : str
        Where its line is looked up (the table is usually inline: the line is ``key``'s).
    default_num : int, optional
        ``num`` when the table does not give it; ``None``: ``min``, ``max`` and ``num`` are all
        required. With a default, a table without ``min`` and ``max`` has no range (``None``).
    ordered : bool
        Refuse ``min > max``, and ``min == max`` with ``num > 1`` (an empty or degenerate
        range); ``False`` keeps descending ranges (sweep axes).
    exclusive : bool
        Refuse keys other than the range's.

    Returns
    -------
    Range or None

    Raises
    ------
    ModelError
        ``"<where>.<key> (line N): <why>"``.
    """
    spec = _canonical(spec, where)

    def err(part: str | None, why: str) -> ModelError:
        return loc.error(f"{where}.{part}" if part else where, why, key, section)

    if exclusive:
        for k in spec:
            if k not in RANGE_KEYS:
                raise err(k, f"unknown key (allowed: {', '.join(sorted(RANGE_KEYS))})")
    if default_num is None:
        missing = [k for k in RANGE_KEYS if k not in spec]
        if missing:
            raise err(None, f"missing {', '.join(missing)} (a range is "
                      "{ min = ..., max = ..., num = ... })")
    elif ("min" in spec) != ("max" in spec):
        raise err("max" if "min" in spec else "min", "missing: a range needs both min and max")
    num = default_num
    if "num" in spec:
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int):
            raise err("num", f"must be a positive integer (got {type_name(num)})")
        if num < 1:
            raise err("num", f"is an empty range: num must be a positive integer (got {num})")
        if "min" not in spec:
            raise err("num", "needs a range (min and max)")
    if "min" not in spec:
        return None
    _, lo = real(loc, spec["min"], f"{where}.min", key, section)
    _, hi = real(loc, spec["max"], f"{where}.max", key, section)
    assert num is not None
    if ordered:
        if lo > hi:
            raise err("min", f"is an empty range: min = {format_number(lo)} > max = "
                      f"{format_number(hi)}")
        if lo == hi and num > 1:
            raise err("num", f"min = max = {format_number(lo)}: a single point needs num = 1 "
                      f"(got {num})")
    return Range(lo, hi, num, spec["min"], spec["max"])


def parse_range_option(text: str, declared: Sequence[str], *,
                       option: str = "--grid") -> tuple[str, Range]:
    """A command-line range ``NAME=MIN:MAX:NUM`` (``linspace``) or ``NAME=VALUE`` (one point).

    Parameters
    ----------
    text : str
        The option's value.
    declared : sequence of str
        The parameter names it may give.
    option : str
        The option's name, for messages.

    Returns
    -------
    (str, Range)
        The parameter's name and its range.

    Raises
    ------
    ModelError
        ``"--grid ...: <why>"``: malformed text, unknown name, non-finite ends, ``NUM < 1``.
    """
    name, sep, spec = text.partition("=")
    name = name.strip()
    usage = f"{option} {text!r}: expected NAME=MIN:MAX:NUM or NAME=VALUE"
    if not sep or not name:
        raise ModelError(usage)
    if name not in declared:
        raise ModelError(f"{option} {name}: unknown parameter (declared: {', '.join(declared)})")
    parts = spec.split(":")
    try:
        if len(parts) == 3:
            lo, hi, num = float(parts[0]), float(parts[1]), int(parts[2])
        elif len(parts) == 1:
            lo = hi = float(parts[0])
            num = 1
        else:
            raise ValueError
    except ValueError:
        raise ModelError(usage) from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ModelError(f"{option} {name}: MIN and MAX must be finite")
    if num < 1:
        raise ModelError(f"{option} {name}: NUM must be a positive integer (got {num})")
    return name, Range(lo, hi, num, lo, hi)
