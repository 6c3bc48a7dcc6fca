"""TOML/JSON tables with key locations: reading a file and naming the line of a key.

Every input file of asymdesign (system, study, derivation, design, sweep and grasp files) is a
TOML or JSON table. :func:`read_table` decodes it; :class:`Located` keeps its text so that an
error can name the key path *and* its line: ``"analysis[1].rtol (line 14): must be ..."``.
Finding a line is best effort (a regular expression over the text, never a second parser): a
message without a line is still correct, only less helpful.

This module imports only :mod:`asymdesign.errors` and :mod:`asymdesign.files.systems`.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Collection, Mapping
from pathlib import Path
from typing import Any, TypeVar

from ..errors import ModelError
from .systems import decode_json, decode_toml, read_bytes

__all__ = [
    "Located",
    "check_keys",
    "key_line",
    "line_error",
    "load_file",
    "read_table",
    "table",
    "type_name",
]

T = TypeVar("T")


def read_table(path: str | os.PathLike[str]) -> tuple[dict[str, Any], str]:
    """Read a TOML or JSON file as a table, returning ``(data, text)``.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.toml`` or ``.json`` file.

    Returns
    -------
    data : dict
        The decoded top-level table.
    text : str
        The file's text, for :func:`key_line`.

    Raises
    ------
    ModelError
        Prefixed with the file name: unknown suffix, unreadable file, decode errors (with the
        line), a top level that is not a table.
    """
    where = os.fspath(path)
    p = Path(where)
    try:
        suffix = p.suffix.lower()
        if suffix not in (".toml", ".json"):
            raise ModelError(f"unknown file type (suffix {p.suffix!r}); expected .toml or .json")
        raw = read_bytes(p)
        data = decode_toml(raw) if suffix == ".toml" else decode_json(raw)
        if not isinstance(data, dict):
            raise ModelError("the top level must be a table / object")
        return data, raw.decode("utf-8", errors="replace")
    except ModelError as exc:
        raise ModelError(f"{where}: {exc}") from None


def key_line(text: str, key: str, section: str | None = None) -> int | None:
    """1-based line where ``key`` is defined in TOML/JSON ``text`` (after ``[section]`` if given).

    A best-effort search used to point error messages at a line; ``None`` when not found.
    """
    lines = text.splitlines()
    start = 0
    if section is not None:
        head = re.compile(rf"^\s*\[\s*{re.escape(section)}\s*\]")
        start = next((i + 1 for i, ln in enumerate(lines) if head.match(ln)), 0)
    pat = re.compile(rf"^\s*(\"?{re.escape(key)}\"?)\s*[=:]|^\s*\[\s*{re.escape(key)}\s*\]")
    for i in range(start, len(lines)):
        if pat.search(lines[i]):
            return i + 1
    return None


def line_error(path: str, why: str, line: int | None) -> ModelError:
    """``ModelError("<path> (line N): <why>")`` (without the line when it is ``None``)."""
    at = f" (line {line})" if line else ""
    return ModelError(f"{path}{at}: {why}")


def type_name(value: Any) -> str:
    """The TOML name of a value's type (``boolean``, ``string``, ``array``, ``table``, ...)."""
    return {bool: "boolean", str: "string", list: "array", dict: "table", int: "integer",
            float: "number"}.get(type(value), type(value).__name__)


class Located:
    """The text of a file, to name the line of a key in error messages.

    Parameters
    ----------
    text : str
        The TOML/JSON text (:func:`read_table`).
    """

    _ANY = re.compile(r"^\s*\[")

    def __init__(self, text: str):
        self.text = text
        self.lines = text.splitlines()

    def line(self, key: str, section: str | None = None) -> int | None:
        """Line of ``key`` (after ``[section]`` if given): :func:`key_line`."""
        return key_line(self.text, key, section)

    def error(self, path: str, why: str, key: str | None = None,
              section: str | None = None) -> ModelError:
        """``"<path> (line N): <why>"``, the line being that of ``key`` in ``section``."""
        return line_error(path, why, self.line(key, section) if key else None)

    def _starts(self, header: str) -> list[int]:
        head = re.compile(rf"^\s*\[\[\s*{re.escape(header)}\s*\]\]")
        return [i for i, ln in enumerate(self.lines) if head.match(ln)]

    def block_line(self, header: str, index: int, key: str | None = None) -> int | None:
        """Line of ``key`` inside the ``index``-th ``[[header]]`` block (its header line if
        absent, or when ``key`` is ``None``); it stops at the next ``[`` line."""
        starts = self._starts(header)
        if index >= len(starts):  # inline arrays of tables: best effort
            return self.line(key) if key else self.line(header.split(".")[-1])
        start = starts[index]
        if key is None:
            return start + 1
        pat = re.compile(rf"^\s*\"?{re.escape(key)}\"?\s*=")
        for i in range(start + 1, len(self.lines)):
            if self.lines[i].lstrip().startswith("["):
                break
            if pat.match(self.lines[i]):
                return i + 1
        return start + 1

    def block(self, header: str, index: int, section: str | None = None) -> Located:
        """The ``index``-th ``[[header]]`` block alone, as a table called ``[section]``.

        Lines outside the block (and its ``[[header.sub]]`` tables) are blanked, so line
        numbers are unchanged, and the block's header reads ``[section]`` (default
        ``header``): ``error(path, why, key, section)`` then finds keys of that block only.
        """
        starts = self._starts(header)
        if index >= len(starts):  # inline array of tables: best effort on the whole text
            return Located(self.text)
        sub = re.compile(rf"^\s*\[+\s*{re.escape(header)}\s*\.")
        start = starts[index]
        end = next((i for i in range(start + 1, len(self.lines))
                    if self._ANY.match(self.lines[i]) and not sub.match(self.lines[i])),
                   len(self.lines))
        kept = [""] * len(self.lines)
        kept[start] = f"[{section or header}]"
        kept[start + 1:end] = self.lines[start + 1:end]
        return Located("\n".join(kept))

    def header_line(self, header: str, index: int) -> int | None:
        """Line of the ``index``-th ``[[header]]`` (of the key ``header`` when inline)."""
        starts = self._starts(header)
        return starts[index] + 1 if index < len(starts) else self.line(header)


def check_keys(loc: Located, mapping: Mapping[str, Any], allowed: Collection[str], path: str,
               section: str | None = None, *,
               line_of: Callable[[str], int | None] | None = None) -> None:
    """Refuse keys outside ``allowed``, naming the key path and its line.

    Parameters
    ----------
    loc : Located
    mapping : mapping
        The table whose keys are checked.
    allowed : collection of str
    path : str
        Key path of the table (``""`` at the top level).
    section : str, optional
        Where the keys' lines are looked up (:meth:`Located.line`).
    line_of : callable, optional
        ``key -> line`` instead of the lookup in ``section`` (keys of ``[[array]]`` blocks).

    Raises
    ------
    ModelError
        ``"<path>.<key> (line N): unknown key (allowed: ...)"``.
    """
    for key in mapping:
        if key not in allowed:
            line = line_of(key) if line_of is not None else loc.line(key, section)
            raise line_error(f"{path}.{key}" if path else key,
                             f"unknown key (allowed: {', '.join(sorted(allowed))})", line)


def table(loc: Located, data: Mapping[str, Any], key: str, required: bool) -> dict[str, Any]:
    """The sub-table ``data[key]`` (``{}`` when absent and not required).

    Raises
    ------
    ModelError
        ``"missing table [key]"`` or ``"key (line N): must be a table"``.
    """
    value = data.get(key)
    if value is None:
        if required:
            raise ModelError(f"missing table [{key}]")
        return {}
    if not isinstance(value, dict):
        raise loc.error(key, f"must be a table (got {type(value).__name__})", key)
    return value


def load_file(path: str | os.PathLike[str], build: Callable[[Located, dict[str, Any]], T]) -> T:
    """Read a TOML/JSON file and return ``build(loc, data)``; errors prefixed with the file.

    Parameters
    ----------
    path : str or os.PathLike
    build : callable
        ``(Located, dict) -> T``: validates the table and builds the parsed object.
    """
    where = os.fspath(path)
    data, text = read_table(path)
    try:
        return build(Located(text), data)
    except ModelError as exc:
        raise ModelError(f"{where}: {exc}") from None
