"""System files: reading and writing ``M``, ``Kd``, ``Kp`` (the layer below ``System``).

Three file formats describe a system ``M p'' + Kd p' + Kp p = 0``, chosen by the file suffix:

``.toml`` and ``.json``
    Top-level keys ``M``, ``Kd`` and ``Kp``, optionally ``G`` (a gyroscopic, skew-symmetric
    damping part, passed as ``System(..., G=G)``), ``name`` and ``description`` (strings). Each
    matrix is a list of rows, each row a list of numbers, or a table naming a matrix file
    (Matrix Market, MATLAB ``.mat``, an NPZ member, or Abaqus matrix output; paths relative to
    the system file; see :mod:`asymdesign.files.matrices`). Any other key is an error. Example::

        name = "two_dof"
        M  = [[1.0, 0.0], [0.0, 2.0]]
        Kd = [[1.0, 0.1], [0.1, 0.8]]
        Kp = [[3.0, 0.8], [-0.4, 2.0]]

        # or, for a finite-element model:
        name = "brake"
        M  = { file = "brake_M.mtx" }                 # Matrix Market
        Kd = { file = "brake.mat", variable = "C" }   # MATLAB v4/v5/v7
        Kp = { file = "brake_STIF2.mtx" }             # Abaqus *MATRIX OUTPUT (no banner)

``.npz``
    A NumPy archive (``numpy.savez``) with the matrices ``M``, ``Kd`` and ``Kp`` (optionally
    ``G``) and optionally 0-d string arrays ``name`` and ``description``. It is read with
    ``allow_pickle=False``. A matrix ``X`` is either one dense 2-D array member ``X`` or, stored
    sparse, the four members of its CSR arrays (:data:`~asymdesign.files.matrices.CSR_PARTS`):

    ``X.data``
        the stored values (float64), row by row;
    ``X.indices``
        their column indices (integers, 0-based);
    ``X.indptr``
        the row pointers: row ``i`` holds ``data[indptr[i]:indptr[i + 1]]`` (``rows + 1``
        integers);
    ``X.shape``
        ``[rows, columns]`` (two integers),

    as in ``scipy.sparse.csr_matrix((data, indices, indptr), shape=shape)``. Sparse matrices are
    read back sparse, dense ones dense (a system with any sparse matrix is stored sparse by
    :class:`~asymdesign.system.System`). :func:`save_system` writes a sparse system's matrices
    sparse, so the file grows with the stored entries, not with ``n^2``. Giving ``X`` both ways,
    an incomplete set of CSR members, a member ``X.other`` or a bad shape, dtype or structure is
    a :class:`~asymdesign.errors.ModelError` naming the member.

Nothing read from a file is ever evaluated. Every problem is reported as a
:class:`~asymdesign.errors.ModelError` whose message starts with the file name and names the
offending key, matrix entry or line, e.g. ``two_dof.toml: Kd[1][0] (row 2, column 1) must be a
number (got str 'abc')``, or ``brake.toml: Kd file 'brake.mat': no variable 'C' in the file (it
holds: K, M); set variable = "..."``. In such messages rows and columns are counted from 1 and
bracketed indices from 0.

:func:`read_system_file` returns the system with what the files said about it (the node/DOF
labels of Abaqus output, the matrix files read); :func:`load_system` returns the system only.

This module imports only :mod:`asymdesign.system`, :mod:`asymdesign.errors` and
:mod:`asymdesign.files.matrices` (SciPy's readers are imported when a matrix file is read). Its
decoders (:func:`read_bytes`, :func:`decode_toml`, :func:`decode_json`) are shared by every file
reader of :mod:`asymdesign.files`.
"""

from __future__ import annotations

import json
import math
import os
import re
import tomllib
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ModelError
from ..system import System
from .matrices import (
    CSR_PARTS,
    MATRIX_TABLE_KEYS,
    MatrixRef,
    csr_arrays,
    csr_members,
    load_matrices,
    open_npz,
    parse_matrix_ref,
    read_csr_members,
)

__all__ = [
    "FORMATS",
    "SystemFile",
    "decode_json",
    "decode_toml",
    "describe",
    "load_system",
    "read_bytes",
    "read_system_file",
    "save_system",
]

#: File suffixes understood by :func:`load_system` and :func:`save_system`.
FORMATS = (".toml", ".json", ".npz")

_MATRICES = ("M", "Kd", "Kp")
_OPTIONAL_MATRICES = ("G",)
_ALL_MATRICES = _MATRICES + _OPTIONAL_MATRICES
_OPTIONAL = ("name", "description")
_ALLOWED = _ALL_MATRICES + _OPTIONAL
_NPZ_ERRORS = (ValueError, OSError, EOFError, zipfile.BadZipFile, zlib.error)


# ---------------------------------------------------------------------------------------- reading
@dataclass(frozen=True)
class SystemFile:
    """A system read from a file, with what the file said about it.

    Attributes
    ----------
    system : System
    dof_labels : tuple of str or None
        The node/DOF label of each row (``"N12.u2"``) when a matrix came from Abaqus output with
        node and dof columns, else ``None``.
    matrix_files : dict[str, Path]
        Matrix key -> the resolved file it was read from (empty for inline matrices).
    """

    system: System
    dof_labels: tuple[str, ...] | None = None
    matrix_files: dict[str, Path] = field(default_factory=dict)


def load_system(path: str | os.PathLike[str]) -> System:
    """Read a system from a ``.toml``, ``.json`` or ``.npz`` file.

    Parameters
    ----------
    path : str or os.PathLike
        The file; its suffix (case-insensitive) selects the format, see the module docstring.

    Returns
    -------
    System
        The validated system; its ``name`` is the file's ``name`` entry, or ``None``.

    Raises
    ------
    ModelError
        With a one-line message that starts with ``path`` and names the problem: missing or
        unreadable file, unknown suffix, TOML/JSON syntax error (with line and column), unknown or
        missing key, ragged rows, a non-numeric or non-finite entry, a corrupt NPZ archive or one
        holding object arrays, and every error of :class:`~asymdesign.system.System` (shape,
        symmetry, positive definiteness of ``M``, positive semidefiniteness of ``Kd``). A
        semidefinite ``Kd`` (damping at a few bearings, or ``Kd = 0``) loads. For matrix files
        (``M = { file = ... }``) the message names the matrix key, the matrix file and the
        reason (see :mod:`asymdesign.files.matrices`).
    """
    return read_system_file(path).system


def read_system_file(path: str | os.PathLike[str]) -> SystemFile:
    """Read a system file like :func:`load_system`, with its node/DOF labels and matrix files.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    SystemFile

    Raises
    ------
    ModelError
        As :func:`load_system`.
    """
    where = os.fspath(path)
    try:
        return _load(Path(where))
    except ModelError as exc:
        raise ModelError(f"{where}: {exc}") from None


def _load(path: Path) -> SystemFile:
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        kind = f"suffix {path.suffix!r}" if path.suffix else "no suffix"
        raise ModelError(f"unknown file type ({kind}); expected one of {', '.join(FORMATS)}")
    if suffix == ".npz":
        return SystemFile(_load_npz(path))
    raw = read_bytes(path)
    if suffix == ".toml":
        data = decode_toml(raw)
    else:
        data = decode_json(raw)
    return _system_from_mapping(data, path.parent)


def read_bytes(path: Path) -> bytes:
    """The bytes of ``path``; ModelError ``file not found``, ``is a directory``, ``cannot read``."""
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise ModelError("file not found") from None
    except IsADirectoryError:
        raise ModelError("is a directory, not a file") from None
    except OSError as exc:
        raise ModelError(f"cannot read file ({exc.strerror or exc})") from None


def _decode_utf8(raw: bytes, encoding: str = "utf-8") -> str:
    try:
        return raw.decode(encoding)
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ModelError(f"not valid UTF-8 text (line {line}, byte offset {exc.start})") from None


def decode_toml(raw: bytes) -> Any:
    """Decode UTF-8 TOML; ModelError ``invalid TOML: ... (at line L, column C)``."""
    text = _decode_utf8(raw)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        # The message already ends with "(at line L, column C)" or "(at end of document)".
        raise ModelError(f"invalid TOML: {exc}") from None


def _reject_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ModelError(f"invalid JSON: duplicate key {key!r}")
        out[key] = value
    return out


def decode_json(raw: bytes) -> Any:
    """Decode UTF-8 JSON (duplicate keys refused); ModelError naming the line and column."""
    text = _decode_utf8(raw, "utf-8-sig")
    try:
        return json.loads(text, object_pairs_hook=_reject_duplicates)
    except json.JSONDecodeError as exc:
        raise ModelError(
            f"invalid JSON: {exc.msg} (at line {exc.lineno}, column {exc.colno})"
        ) from None
    except RecursionError:
        raise ModelError("invalid JSON: nested too deeply") from None


def describe(value: Any) -> str:
    """``str 'abc'``: a value's type and (shortened) repr for error messages.

    Parameters
    ----------
    value : Any

    Returns
    -------
    str
    """
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{type(value).__name__} {text}"


def _check_keys(keys: set[str], *, kind: str) -> None:
    unknown = sorted(k for k in keys if k not in _ALLOWED)
    if unknown:
        names = ", ".join(repr(k) for k in unknown)
        raise ModelError(
            f"unknown {kind}{'s' if len(unknown) > 1 else ''} {names} "
            f"(allowed: {', '.join(_ALLOWED)})"
        )
    missing = [k for k in _MATRICES if k not in keys]  # G is optional
    if missing:
        raise ModelError(
            f"missing {kind}{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
            "(a system needs M, Kd and Kp)"
        )


def _matrix_from_rows(key: str, value: Any) -> np.ndarray:
    """A float64 array from a list of equally long rows of finite int/float entries."""
    if not isinstance(value, list):
        raise ModelError(f"{key} must be a list of rows (got {describe(value)})")
    if not value:
        raise ModelError(f"{key} is empty: a matrix needs at least one row")
    width: int | None = None
    out: list[list[float]] = []
    for i, row in enumerate(value):
        if not isinstance(row, list):
            raise ModelError(f"{key} row {i + 1} must be a list of numbers (got {describe(row)})")
        if not row:
            raise ModelError(f"{key} row {i + 1} is empty")
        if width is None:
            width = len(row)
        elif len(row) != width:
            raise ModelError(
                f"{key} row {i + 1} has {len(row)} entries, expected {width} (as in row 1)"
            )
        floats: list[float] = []
        for j, entry in enumerate(row):
            where = f"{key}[{i}][{j}] (row {i + 1}, column {j + 1})"
            if isinstance(entry, bool) or not isinstance(entry, int | float):
                raise ModelError(f"{where} must be a number (got {describe(entry)})")
            try:
                x = float(entry)
            except OverflowError:
                raise ModelError(
                    f"{where} is too large for a float (got {describe(entry)})"
                ) from None
            if not math.isfinite(x):
                raise ModelError(f"{where} must be finite (got {x!r})")
            floats.append(x)
        out.append(floats)
    return np.array(out, dtype=np.float64)


def _optional_string(key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ModelError(f"{key} must be a string (got {describe(value)})")
    return value


def _system_from_mapping(data: Any, base: Path) -> SystemFile:
    """Validate a decoded TOML/JSON document and build the System.

    ``base`` is the directory that relative matrix-file paths are resolved against.
    """
    if not isinstance(data, Mapping):
        raise ModelError(
            f"the top level must be a table/object with keys M, Kd, Kp (got {type(data).__name__})"
        )
    _check_keys(set(data), kind="key")
    present = [key for key in _ALL_MATRICES if key in data]
    refs: dict[str, MatrixRef] = {}
    mats: dict[str, Any] = {}
    for key in present:
        value = data[key]
        if isinstance(value, Mapping) and "file" in value:
            refs[key] = parse_matrix_ref(key, value, base)
        elif isinstance(value, Mapping):
            raise ModelError(
                f"{key} must be a list of rows or a matrix-file table {{ file = ... }} (got "
                f"{describe(dict(value))}; a matrix-file table has keys "
                f"{', '.join(MATRIX_TABLE_KEYS)})"
            )
        else:
            mats[key] = _matrix_from_rows(key, value)
    name = _optional_string("name", data["name"]) if "name" in data else None
    if "description" in data:
        _optional_string("description", data["description"])
    labels = None
    if refs:
        loaded, labels = load_matrices(refs)
        mats.update(loaded)
        _check_shapes(mats, refs)
    try:
        system = _build(mats, name)
    except ModelError as exc:  # System's messages name the matrix; add the file it came from
        text = str(exc)
        found = {key: m.start() for key in refs if (m := re.search(rf"\b{key}\b", text))}
        if not found:
            raise
        first = min(found, key=found.__getitem__)  # the matrix the message names first
        raise ModelError(f"{refs[first].where}: {text}") from None
    return SystemFile(system, labels, {key: ref.path for key, ref in refs.items()})


def _check_shapes(mats: Mapping[str, Any], refs: Mapping[str, MatrixRef]) -> None:
    """Square, and the shape of M, before System's checks (whose messages name no files)."""
    def where(key: str) -> str:
        return refs[key].where if key in refs else key

    for key in _ALL_MATRICES:
        if key in mats and mats[key].shape[0] != mats[key].shape[1]:
            raise ModelError(f"{where(key)}: the matrix must be square (got shape "
                             f"{mats[key].shape})")
    n = mats["M"].shape[0]
    for key in _ALL_MATRICES[1:]:
        if key in mats and mats[key].shape != (n, n):
            raise ModelError(f"{where(key)}: shape {mats[key].shape} does not match M "
                             f"({where('M')}, shape {(n, n)})")


def _build(mats: Mapping[str, Any], name: str | None) -> System:
    """``System(M, Kd, Kp, name=...)``, with ``G=`` only when a G matrix was given."""
    if "G" in mats:
        return System(mats["M"], mats["Kd"], mats["Kp"], G=mats["G"], name=name)
    return System(mats["M"], mats["Kd"], mats["Kp"], name=name)


def _sparse_members(files: set[str]) -> set[str]:
    """The matrices of a system archive stored as CSR members (``Kp.data``, ...), checked: no
    other dotted member, no matrix given both dense and sparse."""
    sparse = set()
    for member in sorted(f for f in files if "." in f):
        key, _, part = member.rpartition(".")
        if key not in _ALL_MATRICES or part not in CSR_PARTS:
            raise ModelError(f"unknown array {member!r} (a sparse matrix X is stored as "
                             f"{', '.join(csr_members('X'))}; allowed X: "
                             f"{', '.join(_ALL_MATRICES)})")
        sparse.add(key)
    for key in sorted(sparse & files):
        raise ModelError(f"array {key} is given both dense ({key}) and sparse "
                         f"({', '.join(csr_members(key))}): give one")
    return sparse


def _load_npz(path: Path) -> System:
    archive = open_npz(path)
    with archive:
        files = set(archive.files)
        sparse = _sparse_members(files)
        dense = {f for f in files if "." not in f}
        _check_keys(dense | sparse, kind="array")
        arrays: dict[str, np.ndarray] = {}
        for key in sorted(dense):
            try:
                arrays[key] = archive[key]
            except _NPZ_ERRORS as exc:
                raise ModelError(f"array {key!r} cannot be read ({exc})") from None
        mats: dict[str, Any] = {key: read_csr_members(archive, key) for key in sorted(sparse)}
    for key in _ALL_MATRICES:
        if key not in arrays:
            continue
        arr = arrays[key]
        if arr.dtype.kind == "b" or arr.dtype.kind not in "iuf":
            raise ModelError(f"array {key} must hold real numbers (got dtype {arr.dtype})")
        mats[key] = arr
    name = _npz_string(arrays["name"], "name") if "name" in arrays else None
    if "description" in arrays:
        _npz_string(arrays["description"], "description")
    return _build(mats, name)


def _npz_string(arr: np.ndarray, key: str) -> str:
    if arr.ndim != 0 or arr.dtype.kind != "U":
        raise ModelError(
            f"array {key} must be a 0-d string array (got dtype {arr.dtype}, shape {arr.shape})"
        )
    return str(arr.item())


# ---------------------------------------------------------------------------------------- writing
def save_system(
    system: System, path: str | os.PathLike[str], *, description: str | None = None
) -> None:
    """Write ``system`` to a ``.toml``, ``.json`` or ``.npz`` file that :func:`load_system` reads.

    Parameters
    ----------
    system : System
        The system. In ``.npz`` a sparse system's matrices are written sparse, as CSR members
        (``Kp.data``, ``Kp.indices``, ``Kp.indptr``, ``Kp.shape``; see the module docstring),
        and read back sparse; ``.toml`` and ``.json`` hold dense rows.
    path : str or os.PathLike
        Destination; its suffix selects the format. An existing file is overwritten.
    description : str, optional
        Free text stored under the ``description`` key.

    Raises
    ------
    ModelError
        For an unknown suffix, or a ``name``/``description`` with a NUL character in an NPZ file.
    OSError
        When the file cannot be written.

    Notes
    -----
    Floats are written with ``repr`` (shortest round-trip form) and NPZ stores float64 arrays,
    so every format reads back to bit-identical matrices (the matrices as entered,
    :meth:`System.entered`).
    """
    where = Path(os.fspath(path))
    suffix = where.suffix.lower()
    if suffix not in FORMATS:
        raise ModelError(
            f"{where}: unknown file type (suffix {where.suffix!r}); expected one of "
            f"{', '.join(FORMATS)}"
        )
    if description is not None and not isinstance(description, str):
        raise TypeError("description must be a string")
    if suffix == ".npz":
        arrays: dict[str, np.ndarray] = {}
        for key in _MATRICES:
            if system.is_sparse:
                arrays.update(csr_arrays(key, system.entered(key)))
            else:
                arrays[key] = np.asarray(system.entered(key), dtype=np.float64)
        for key, text in (("name", system.name), ("description", description)):
            if text is None:
                continue
            if "\x00" in str(text):  # NumPy strips trailing NULs from string arrays
                raise ModelError(f"{where}: {key} contains a NUL character, which NPZ cannot store")
            arrays[key] = np.array(str(text))
        with open(where, "wb") as fh:
            np.savez(fh, **arrays)
        return
    data = system.to_dict()
    if suffix == ".toml":
        text = _toml_text(data, system.name, description)
    else:
        text = _json_text(data, system.name, description)
    with open(where, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)


def _toml_string(text: str) -> str:
    """A TOML basic string (escapes quotes, backslashes and control characters)."""
    out = ['"']
    for ch in text:
        code = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04X}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _rows_text(rows: list[list[float]], *, trailing_comma: bool) -> str:
    lines = ["  [" + ", ".join(repr(float(x)) for x in row) + "]" for row in rows]
    body = ",\n".join(lines) + ("," if trailing_comma else "")
    return "[\n" + body + "\n]"


def _toml_text(data: dict[str, Any], name: str | None, description: str | None) -> str:
    parts = []
    if name is not None:
        parts.append(f"name = {_toml_string(str(name))}")
    if description is not None:
        parts.append(f"description = {_toml_string(description)}")
    for key in _MATRICES:
        parts.append(f"{key} = " + _rows_text(data[key], trailing_comma=True))
    return "\n".join(parts) + "\n"


def _json_text(data: dict[str, Any], name: str | None, description: str | None) -> str:
    parts = []
    if name is not None:
        parts.append(f'  "name": {json.dumps(str(name))}')
    if description is not None:
        parts.append(f'  "description": {json.dumps(description)}')
    for key in _MATRICES:
        rows = _rows_text(data[key], trailing_comma=False).replace("\n", "\n  ")
        parts.append(f'  "{key}": {rows}')
    return "{\n" + ",\n".join(parts) + "\n}\n"
