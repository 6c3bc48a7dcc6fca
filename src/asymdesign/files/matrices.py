"""Matrix files named by a system file: Matrix Market, MATLAB, NPZ members, Abaqus output.

In a ``.toml`` or ``.json`` system file every matrix (``M``, ``Kd``, ``Kp``, and the optional
gyroscopic ``G``) is either inline rows or a table naming a file::

    name = "brake"
    M  = { file = "brake_M.mtx" }                         # Matrix Market
    Kd = { file = "brake.mat", variable = "C" }           # MATLAB v4/v5/v7 (scipy.io.loadmat)
    Kp = { file = "brake_STIF2.mtx", format = "abaqus" }  # Abaqus *MATRIX OUTPUT
    G  = { file = "gyro.npz", array = "G" }               # a member of an NPZ archive

Keys of the table (any other key is an error):

``file`` (required)
    The matrix file. A relative path is resolved against the directory of the system file, not
    the working directory; an absolute path is used as is (``..`` is allowed: the system file
    names local files, it is not a sandbox).
``format``
    ``"matrix-market"``, ``"mat"``, ``"npz"`` or ``"abaqus"``. By default the suffix decides:
    ``.mat`` and ``.npz`` as named; ``.mtx`` and ``.mm`` are Matrix Market when the first line
    starts with the ``%%MatrixMarket`` banner and Abaqus output otherwise. Other suffixes need
    ``format``.
``variable`` (``.mat`` only), ``array`` (``.npz`` only)
    The variable or member holding the matrix. Default: the matrix key (``M``, ``Kd``, ...), so
    one ``model.mat`` holding ``M``, ``Kd`` and ``Kp`` needs only ``{ file = "model.mat" }``; or,
    when the file has no variable of that name, its only variable if it holds exactly one.
``symmetric`` (Abaqus only)
    ``true``/``false``; see the Abaqus convention below. Default: decided from the entries.

Readers, and which are libraries:

* **Matrix Market** (``real``/``integer``; ``general``/``symmetric``/``skew-symmetric``;
  ``coordinate`` or ``array``): the header (banner and size line) is read here first, so a
  ``complex``, ``pattern`` or ``hermitian`` file, a bad banner or an absurd declared size is
  refused before the body is read; the body is read by :func:`scipy.io.mmread` (the
  fast_matrix_market library), which expands symmetric and skew-symmetric storage. Coordinate
  files become ``scipy.sparse`` CSR matrices, array files dense arrays.
* **MATLAB** ``.mat`` v4, v5 and v7: :func:`scipy.io.whosmat` (shape and class, checked before
  any data is read) and :func:`scipy.io.loadmat` of the one variable; dense or sparse (sparse
  becomes CSR). v7.3 files are HDF5 and are refused with that explanation (no HDF5 reader is a
  dependency): save with ``-v7`` or convert.
* **NPZ** members: NumPy with ``allow_pickle=False``; the member's ``.npy`` header is read first
  (shape and dtype checked before the data). A matrix ``X`` is the dense member ``X``, or the
  four CSR members ``X.data``, ``X.indices``, ``X.indptr`` and ``X.shape`` (:data:`CSR_PARTS`;
  what :func:`~asymdesign.files.systems.save_system` writes for a sparse system), read as a
  ``scipy.sparse`` CSR matrix with its structure checked. An archive written by
  :func:`scipy.sparse.save_npz` (members ``data``, ``indices``, ``indptr``, ``format``,
  ``shape``) is read as that sparse matrix by :func:`scipy.sparse.load_npz` when no ``array`` is
  given.
* **Abaqus** matrix output: hand-written here (no library reads it). Each data line is
  ``row_node, row_dof, col_node, col_dof, value`` -- the ``*MATRIX INPUT`` format, which
  ``*MATRIX GENERATE`` + ``*MATRIX OUTPUT, FORMAT=MATRIX INPUT`` (the default) writes, e.g.
  ``jobname_STIF2.mtx``. Lines ``row, column, value`` (1-based global equation numbers, as we
  assume ``FORMAT=COORDINATE`` writes; not checked against an Abaqus installation) are read too,
  with no node/DOF map; the size is then the largest equation number. Fields are separated by
  commas; blank lines and lines starting with ``*`` (``**`` comments) are skipped; duplicate
  entries are summed.

  *Degrees of freedom.* The rows and columns of the matrix are the distinct (node, dof) pairs of
  **all** Abaqus files of the system (so ``M`` and ``Kp`` written with different DOF sets still
  line up), sorted by node then dof. They are reported as ``dof_labels``: ``N12.u2`` for dof 1-3
  (displacements), ``N12.ur1`` for dof 4-6 (rotations), ``N12.dof11`` otherwise.

  *Symmetric triangle convention.* Abaqus writes one triangle (one entry of each off-diagonal
  pair) for a symmetric matrix and every entry for an unsymmetric one; ``*MATRIX INPUT`` accepts
  lower, upper or square storage for a symmetric matrix, and its entries above and below the
  diagonal must then be exactly equal. So, by default: if no off-diagonal entry has its mirror
  entry in the file, the file holds one triangle and is mirrored (whichever triangle that is in
  the node/dof order above); if every off-diagonal entry has its mirror, the file holds the whole
  matrix and is taken as written; a mix is refused as ambiguous (set ``symmetric``).
  ``symmetric = true`` mirrors the unpaired entries and requires paired ones to be exactly equal;
  ``symmetric = false`` takes the entries as written (an unsymmetric matrix whose pattern is one
  triangle). Abaqus may put a large number (``1e36``) on the diagonal of a constrained degree of
  freedom; such rows are read as written.

Sizes are capped before the data are read: at most :data:`MAX_DIMENSION` rows and
:data:`MAX_ENTRIES` stored entries (declared by the Matrix Market size line, the ``.mat``
variable's shape, the ``.npy`` header, or counted lines of Abaqus output). Every problem is a
:class:`~asymdesign.errors.ModelError` naming the matrix key, the matrix file and the reason;
:func:`~asymdesign.files.systems.load_system` prefixes the system file.
"""

from __future__ import annotations

import os
import warnings
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import ModelError

__all__ = [
    "CSR_PARTS",
    "MATRIX_FORMATS",
    "MATRIX_TABLE_KEYS",
    "MAX_DIMENSION",
    "MAX_ENTRIES",
    "MatrixData",
    "MatrixRef",
    "csr_arrays",
    "csr_members",
    "load_matrices",
    "open_npz",
    "parse_matrix_ref",
    "read_csr_members",
    "read_matrix_file",
]

#: Values of the ``format`` key.
MATRIX_FORMATS = ("matrix-market", "mat", "npz", "abaqus")
#: Keys of a ``{ file = ... }`` matrix table.
MATRIX_TABLE_KEYS = ("file", "format", "variable", "array", "symmetric")
#: Largest number of rows (degrees of freedom) of a matrix file.
MAX_DIMENSION = 10_000_000
#: Largest number of stored entries of a matrix file.
MAX_ENTRIES = 50_000_000
#: The members of a matrix ``X`` stored sparse in an NPZ archive, ``X.data``, ``X.indices``,
#: ``X.indptr`` and ``X.shape``: the arrays of a :class:`scipy.sparse.csr_matrix` (the values,
#: their column indices, the row pointers) and ``[rows, columns]``.
CSR_PARTS = ("data", "indices", "indptr", "shape")

_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_MM_BANNER = b"%%matrixmarket"
_NPZ_ERRORS = (ValueError, OSError, EOFError, zipfile.BadZipFile, zlib.error)
_SPARSE_NPZ = {"data", "indices", "indptr", "format", "shape"}
_HEADER_LINE_LIMIT = 1 << 16
_ABAQUS_SLACK_LINES = 1000  # comment and blank lines allowed beyond MAX_ENTRIES data lines

Matrix = np.ndarray | sp.csr_matrix


@dataclass(frozen=True)
class MatrixRef:
    """A parsed ``{ file = ... }`` table: which file, in which format, which member."""

    key: str
    written: str  # the path as written in the system file
    path: Path  # resolved against the system file's directory
    format: str
    variable: str | None = None
    array: str | None = None
    symmetric: bool | None = None

    @property
    def where(self) -> str:
        """``Kd file 'brake.mat'``: the prefix of this matrix's error messages."""
        return f"{self.key} file {self.written!r}"


@dataclass(frozen=True)
class MatrixData:
    """A matrix read from a file.

    Attributes
    ----------
    matrix : numpy.ndarray or scipy.sparse.csr_matrix
        Float64, finite.
    format : str
        One of :data:`MATRIX_FORMATS`.
    dof_labels : tuple of str or None
        Abaqus files with node/DOF columns: the label of each row (``"N12.u2"``); else ``None``.
    """

    matrix: Matrix
    format: str
    dof_labels: tuple[str, ...] | None = None


# ------------------------------------------------------------------------------ the table
def _string(where: str, name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ModelError(f"{where}: {name} must be a string (got {type(value).__name__})")
    if not value or "\x00" in value:
        raise ModelError(f"{where}: {name} must be a non-empty string without NUL characters")
    return value


def _format_from_suffix(where: str, path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix == ".mat":
        return "mat"
    if suffix == ".npz":
        return "npz"
    if suffix in (".mtx", ".mm"):
        return "mtx?"  # Matrix Market or Abaqus: decided by the banner when the file is read
    kind = f"suffix {path.suffix!r}" if path.suffix else "no suffix"
    raise ModelError(
        f"{where}: cannot tell the format from the {kind}; use .mtx, .mm, .mat or .npz, or set "
        f"format = one of {', '.join(repr(f) for f in MATRIX_FORMATS)}"
    )


def parse_matrix_ref(key: str, table: Mapping[str, Any], base: Path) -> MatrixRef:
    """Validate a ``{ file = ..., ... }`` table of matrix ``key``.

    Parameters
    ----------
    key : str
        The matrix key (``"M"``, ``"Kd"``, ``"Kp"``, ``"G"``).
    table : Mapping
        The decoded table; it has a ``file`` key (the caller checks).
    base : Path
        The directory relative paths are resolved against (the system file's directory).

    Returns
    -------
    MatrixRef
    """
    written = table.get("file")
    where = f"{key} file {written!r}" if isinstance(written, str) else key
    unknown = sorted(str(k) for k in table if k not in MATRIX_TABLE_KEYS)
    if unknown:
        names = ", ".join(repr(k) for k in unknown)
        raise ModelError(
            f"{where}: unknown key{'s' if len(unknown) > 1 else ''} {names} in the matrix table "
            f"(allowed: {', '.join(MATRIX_TABLE_KEYS)})"
        )
    written = _string(key, "file", written)
    path = Path(written)
    if not path.is_absolute():
        path = base / path
    fmt = table.get("format")
    if fmt is None:
        fmt = _format_from_suffix(where, path)
    else:
        fmt = _string(where, "format", fmt)
        if fmt not in MATRIX_FORMATS:
            raise ModelError(
                f"{where}: unknown format {fmt!r} (allowed: "
                f"{', '.join(repr(f) for f in MATRIX_FORMATS)})"
            )
    for name, only in (("variable", "mat"), ("array", "npz")):
        if name in table and fmt != only:
            raise ModelError(f"{where}: {name!r} applies to {only!r} files only")
    variable = _string(where, "variable", table["variable"]) if "variable" in table else None
    array = _string(where, "array", table["array"]) if "array" in table else None
    symmetric = None
    if "symmetric" in table:
        if fmt not in ("abaqus", "mtx?"):
            raise ModelError(
                f"{where}: 'symmetric' applies to Abaqus files only (a Matrix Market header "
                "declares its own symmetry)"
            )
        symmetric = table["symmetric"]
        if not isinstance(symmetric, bool):
            raise ModelError(f"{where}: symmetric must be true or false "
                             f"(got {type(symmetric).__name__})")
    return MatrixRef(key, written, path, fmt, variable, array, symmetric)


# --------------------------------------------------------------------------- file access
def _open_binary(path: Path):
    try:
        return open(path, "rb")
    except FileNotFoundError:
        raise ModelError(f"file not found (looked for {os.path.abspath(path)})") from None
    except IsADirectoryError:
        raise ModelError("is a directory, not a file") from None
    except OSError as exc:
        raise ModelError(f"cannot read file ({exc.strerror or exc})") from None


def _check_size(rows: int, cols: int, entries: int | None, what: str) -> None:
    if rows > MAX_DIMENSION or cols > MAX_DIMENSION:
        raise ModelError(f"{what}: {rows:,} x {cols:,} (at most {MAX_DIMENSION:,} rows and "
                         "columns)")
    if entries is not None and entries > MAX_ENTRIES:
        raise ModelError(f"{what}: {entries:,} stored entries (at most {MAX_ENTRIES:,})")


def _finite(matrix: Matrix) -> Matrix:
    data = matrix.data if sp.issparse(matrix) else matrix
    if not np.all(np.isfinite(data)):
        if sp.issparse(matrix):
            coo = matrix.tocoo()
            k = int(np.flatnonzero(~np.isfinite(coo.data))[0])
            i, j, x = int(coo.row[k]), int(coo.col[k]), coo.data[k]
        else:
            i, j = (int(t) for t in np.argwhere(~np.isfinite(matrix))[0])
            x = matrix[i, j]
        raise ModelError(
            f"entries must be finite (got {x!r} at row {i + 1}, column {j + 1})"
        )
    return matrix


def _check_real(dtype: np.dtype) -> None:
    if dtype.kind == "c":
        raise ModelError(f"must be real (got complex dtype {dtype})")
    if dtype.kind == "b" or dtype.kind not in "iuf":
        raise ModelError(f"must hold real numbers (got dtype {dtype})")


def _real_dense(arr: Any) -> np.ndarray:
    arr = np.asarray(arr)
    _check_real(arr.dtype)
    if arr.ndim != 2:
        raise ModelError(f"must be a 2-D matrix (got {arr.ndim} dimension(s), shape {arr.shape})")
    return _finite(np.array(arr, dtype=np.float64))


def _real_sparse(mat: Any) -> sp.csr_matrix:
    _check_real(mat.dtype)
    out = sp.csr_matrix(mat, dtype=np.float64)
    out.sum_duplicates()
    return _finite(out)


# ------------------------------------------------------------------------ Matrix Market
@dataclass(frozen=True)
class _MMHeader:
    layout: str  # "coordinate" | "array"
    field: str
    symmetry: str
    rows: int
    cols: int
    entries: int


def _mm_header(path: Path) -> _MMHeader:
    """Banner and size line of a Matrix Market file, checked before the body is read."""
    with _open_binary(path) as fh:
        banner = fh.readline(_HEADER_LINE_LIMIT)
        tokens = banner.decode("ascii", "replace").split()
        if not tokens or tokens[0].lower() != "%%matrixmarket":
            raise ModelError("not a Matrix Market file (the first line must start with "
                             "'%%MatrixMarket')")
        if len(tokens) != 5:
            raise ModelError(
                "bad Matrix Market banner (expected '%%MatrixMarket matrix <coordinate|array> "
                f"<field> <symmetry>', got {banner.decode('ascii', 'replace').strip()!r})"
            )
        obj, layout, field, symmetry = (t.lower() for t in tokens[1:])
        if obj != "matrix":
            raise ModelError(f"Matrix Market object {obj!r} is not supported (expected 'matrix')")
        if layout not in ("coordinate", "array"):
            raise ModelError(f"Matrix Market format {layout!r} is not supported "
                             "(expected 'coordinate' or 'array')")
        if field in ("complex", "pattern"):
            why = ("complex matrices are not supported: the system must be real"
                   if field == "complex" else
                   "pattern files hold no values (only where the entries are)")
            raise ModelError(f"Matrix Market field {field!r}: {why}")
        if field not in ("real", "integer", "double"):
            raise ModelError(f"Matrix Market field {field!r} is not supported "
                             "(expected 'real' or 'integer')")
        if symmetry == "hermitian":
            raise ModelError("Matrix Market symmetry 'hermitian' is for complex matrices; the "
                             "system must be real")
        if symmetry not in ("general", "symmetric", "skew-symmetric"):
            raise ModelError(f"Matrix Market symmetry {symmetry!r} is not supported "
                             "(expected general, symmetric or skew-symmetric)")
        line_no = 1
        while True:
            line = fh.readline(_HEADER_LINE_LIMIT)
            line_no += 1
            if not line:
                raise ModelError("Matrix Market file ends before its size line")
            text = line.strip()
            if text and not text.startswith(b"%"):
                break
    want = 3 if layout == "coordinate" else 2
    fields = text.decode("ascii", "replace").split()
    try:
        sizes = [int(f) for f in fields]
    except ValueError:
        sizes = []
    if len(sizes) != want or any(s < 0 for s in sizes):
        shape = "rows columns entries" if want == 3 else "rows columns"
        raise ModelError(f"bad Matrix Market size line {line_no} (expected '{shape}' as "
                         f"non-negative integers, got {text.decode('ascii', 'replace')!r})")
    rows, cols = sizes[0], sizes[1]
    entries = sizes[2] if want == 3 else rows * cols
    _check_size(rows, cols, entries, "the size line declares a matrix too large to read")
    if layout == "coordinate" and entries > rows * cols:
        raise ModelError(f"declares {entries} entries, more than its {rows} x {cols} positions")
    return _MMHeader(layout, field, symmetry, rows, cols, entries)


def _read_matrix_market(path: Path) -> MatrixData:
    header = _mm_header(path)
    import scipy.io as sio

    try:
        value = sio.mmread(path)
    except Exception as exc:
        raise ModelError(
            f"cannot read the Matrix Market body ({type(exc).__name__}: {exc})"
        ) from None
    if value.shape != (header.rows, header.cols):
        raise ModelError(f"Matrix Market body has shape {value.shape}, but the size line "
                         f"declares {(header.rows, header.cols)}")
    mat = _real_sparse(value) if sp.issparse(value) else _real_dense(value)
    return MatrixData(mat, "matrix-market")


# ----------------------------------------------------------------------------- MATLAB
def _pick(kind: str, names: set[str], given: str | None, key: str) -> str:
    """The variable/member to read: as given; else the matrix key; else the only one."""
    if given is None and key not in names and len(names) == 1:
        return next(iter(names))
    name = key if given is None else given
    if name not in names:
        listed = sorted(names)
        held = ", ".join(listed[:20]) + (", ..." if len(listed) > 20 else "") or "nothing"
        option = "variable" if kind == "variable" else "array"
        raise ModelError(f"no {kind} {name!r} in the file (it holds: {held}); set "
                         f"{option} = \"...\"")
    return name


def _read_mat(path: Path, given: str | None, key: str) -> MatrixData:
    with _open_binary(path) as fh:
        head = fh.read(520)
    if head[:8] == _HDF5_SIGNATURE or head[512:520] == _HDF5_SIGNATURE:
        raise ModelError("v7.3 .mat files are HDF5, which this reader does not read; save with "
                         "-v7 (save(..., '-v7')) or convert")
    import scipy.io as sio

    try:
        listing = sio.whosmat(path)
    except Exception as exc:
        raise ModelError(f"not a readable .mat file ({type(exc).__name__}: {exc})") from None
    found = {name: (shape, cls) for name, shape, cls in listing}
    variable = _pick("variable", set(found), given, key)
    shape, cls = found[variable]
    if cls in ("char", "cell", "struct", "object", "function", "logical", "opaque"):
        raise ModelError(f"variable {variable!r} is a MATLAB {cls}, not a real matrix")
    if len(shape) != 2:
        raise ModelError(f"variable {variable!r} must be a 2-D matrix (got shape {shape})")
    rows, cols = shape
    _check_size(rows, cols, None if cls == "sparse" else rows * cols,
                f"variable {variable!r} is too large to read")
    try:
        value = sio.loadmat(path, variable_names=[variable])[variable]
    except Exception as exc:
        raise ModelError(
            f"cannot read variable {variable!r} ({type(exc).__name__}: {exc})"
        ) from None
    try:
        mat = _real_sparse(value) if sp.issparse(value) else _real_dense(value)
    except ModelError as exc:
        raise ModelError(f"variable {variable!r} {exc}") from None
    return MatrixData(mat, "mat")


# -------------------------------------------------------------------------------- NPZ
def open_npz(path: Path) -> np.lib.npyio.NpzFile:
    """Open an NPZ archive with ``allow_pickle=False``; ModelError for a missing or bad file."""
    if not path.exists():
        raise ModelError(f"file not found (looked for {os.path.abspath(path)})")
    if path.is_dir():
        raise ModelError("is a directory, not a file")
    try:
        is_zip = zipfile.is_zipfile(path)
    except OSError as exc:
        raise ModelError(f"cannot read file ({exc.strerror or exc})") from None
    if not is_zip:
        raise ModelError("not an NPZ archive (not a zip file)")
    try:
        archive = np.load(path, allow_pickle=False)
    except _NPZ_ERRORS as exc:
        raise ModelError(f"not a readable NPZ archive ({exc})") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):  # pragma: no cover - zip checked above
        raise ModelError("not an NPZ archive")
    return archive


def _npy_header(archive: np.lib.npyio.NpzFile, member: str) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype of an archive member from its ``.npy`` header (data not read)."""
    fmt = np.lib.format
    try:
        with archive.zip.open(member + ".npy") as fh:
            version = fmt.read_magic(fh)
            if version == (1, 0):
                shape, _, dtype = fmt.read_array_header_1_0(fh)
            else:
                shape, _, dtype = fmt.read_array_header_2_0(fh)
    except (*_NPZ_ERRORS, KeyError) as exc:
        raise ModelError(f"array {member!r} has no readable .npy header ({exc})") from None
    return shape, dtype


def csr_members(name: str) -> tuple[str, ...]:
    """The NPZ member names of the matrix ``name`` stored sparse: ``name.data``, ...

    Parameters
    ----------
    name : str
        The matrix, e.g. ``"Kp"``.

    Returns
    -------
    tuple of str
        ``(f"{name}.{part}" for part in CSR_PARTS)``.
    """
    return tuple(f"{name}.{part}" for part in CSR_PARTS)


def csr_arrays(name: str, matrix: Any) -> dict[str, np.ndarray]:
    """The NPZ members that store the sparse ``matrix`` as ``name`` (:data:`CSR_PARTS`).

    Parameters
    ----------
    name : str
        The matrix, e.g. ``"Kp"``.
    matrix : scipy.sparse matrix or array
        Converted to CSR; a CSR matrix's arrays are stored as they are (float64 values, so
        :func:`read_csr_members` gives back the same entries bit for bit).

    Returns
    -------
    dict
        Member name -> array, for :func:`numpy.savez`.
    """
    csr = sp.csr_matrix(matrix, dtype=np.float64)
    parts = (csr.data, csr.indices, csr.indptr, np.array(csr.shape, dtype=np.int64))
    return dict(zip(csr_members(name), parts, strict=True))


def read_csr_members(archive: np.lib.npyio.NpzFile, name: str) -> sp.csr_matrix:
    """Read the matrix ``name`` from its CSR members (:func:`csr_members`) of an open archive.

    The shape and the number of stored entries are checked against :data:`MAX_DIMENSION` and
    :data:`MAX_ENTRIES` before the data are read, then the dtypes (real values, integer indices)
    and the CSR structure (row pointers, column indices in range), then finiteness.

    Parameters
    ----------
    archive : numpy.lib.npyio.NpzFile
        From :func:`open_npz`.
    name : str
        The matrix, e.g. ``"Kp"``.

    Returns
    -------
    scipy.sparse.csr_matrix
        Float64, finite, duplicates summed.

    Raises
    ------
    ModelError
        Naming the member and the reason: a missing member, a bad shape, dtype or structure, a
        non-finite entry.
    """
    members = csr_members(name)
    missing = [m for m in members if m not in archive.files]
    if missing:
        raise ModelError(f"sparse {name} needs the arrays {', '.join(members)} (missing "
                         f"{', '.join(missing)})")
    data, indices, indptr, shape_member = members
    try:
        shape = archive[shape_member]
    except _NPZ_ERRORS as exc:
        raise ModelError(f"array {shape_member!r} cannot be read ({exc})") from None
    if (shape.shape != (2,) or shape.dtype.kind not in "iu" or np.any(shape < 0)):
        raise ModelError(f"array {shape_member!r} must hold the two integers [rows, columns] "
                         f"(got dtype {shape.dtype}, shape {shape.shape})")
    rows, cols = (int(v) for v in shape)
    nnz_shape, _ = _npy_header(archive, data)
    _check_size(rows, cols, int(np.prod(nnz_shape)), f"sparse {name} is too large to read")
    arrays = {}
    for member in (data, indices, indptr):
        try:
            arrays[member] = archive[member]
        except _NPZ_ERRORS as exc:
            raise ModelError(f"array {member!r} cannot be read ({exc})") from None
        if arrays[member].ndim != 1:
            raise ModelError(f"array {member!r} must be 1-D (got shape {arrays[member].shape})")
    for member in (indices, indptr):
        if arrays[member].dtype.kind not in "iu":
            raise ModelError(f"array {member!r} must hold integers (got dtype "
                             f"{arrays[member].dtype})")
    try:
        _check_real(arrays[data].dtype)
    except ModelError as exc:
        raise ModelError(f"array {data!r} {exc}") from None
    try:
        mat = sp.csr_matrix((arrays[data], arrays[indices], arrays[indptr]), shape=(rows, cols))
        mat.check_format(full_check=True)
    except (ValueError, TypeError, OverflowError) as exc:
        raise ModelError(f"sparse {name}: {', '.join(members[:3])} are not a CSR matrix of "
                         f"shape ({rows}, {cols}) ({exc})") from None
    try:
        return _real_sparse(mat)
    except ModelError as exc:
        raise ModelError(f"sparse {name} {exc}") from None


def _read_npz(path: Path, member: str | None, key: str) -> MatrixData:
    with open_npz(path) as archive:
        files = set(archive.files)
        name = key if member is None else member
        if name not in files and set(csr_members(name)) <= files:
            return MatrixData(read_csr_members(archive, name), "npz")
        if member is None and _SPARSE_NPZ <= files and key not in files:
            return _read_sparse_npz(path, archive)
        member = _pick("array", files, member, key)
        shape, dtype = _npy_header(archive, member)
        if len(shape) == 2:
            _check_size(shape[0], shape[1], shape[0] * shape[1],
                        f"array {member!r} is too large to read")
        try:
            value = archive[member]
        except _NPZ_ERRORS as exc:
            raise ModelError(f"array {member!r} cannot be read ({exc})") from None
    del dtype
    try:
        mat = _real_dense(value)
    except ModelError as exc:
        raise ModelError(f"array {member!r} {exc}") from None
    return MatrixData(mat, "npz")


def _read_sparse_npz(path: Path, archive: np.lib.npyio.NpzFile) -> MatrixData:
    try:
        shape = tuple(int(s) for s in archive["shape"])
        nnz_shape, _ = _npy_header(archive, "data")
    except (*_NPZ_ERRORS, TypeError) as exc:
        raise ModelError(f"not a readable scipy.sparse archive ({exc})") from None
    if len(shape) != 2:
        raise ModelError(f"scipy.sparse archive of shape {shape} is not a matrix")
    _check_size(shape[0], shape[1], int(np.prod(nnz_shape)),
                "the scipy.sparse archive is too large to read")
    try:
        value = sp.load_npz(path)
    except Exception as exc:
        raise ModelError(
            f"not a readable scipy.sparse archive ({type(exc).__name__}: {exc})"
        ) from None
    return MatrixData(_real_sparse(value), "npz")


# ------------------------------------------------------------------------------ Abaqus
@dataclass(frozen=True)
class _AbaqusEntries:
    """The entries of one Abaqus file: (node, dof) pairs, or equation numbers."""

    rows: np.ndarray  # (k, 2) int64 (node, dof), or (k,) int64 equation numbers (1-based)
    cols: np.ndarray
    values: np.ndarray
    labelled: bool


def _looks_like_matrix_market(path: Path) -> bool:
    with _open_binary(path) as fh:
        start = fh.read(len(_MM_BANNER))
    return start.lower() == _MM_BANNER


def _count_lines(path: Path) -> int:
    count, last = 0, b"\n"
    with _open_binary(path) as fh:
        while chunk := fh.read(1 << 22):
            count += chunk.count(b"\n")
            last = chunk[-1:]
    return count + (last != b"\n")  # a last line without a newline counts too


def _abaqus_line_error(path: Path) -> ModelError:
    """Find the first bad line of an Abaqus file (slow path, only after the fast one failed)."""
    width = None
    with _open_binary(path) as fh:
        for number, raw in enumerate(fh, start=1):
            text = raw.decode("utf-8", "replace").strip()
            if not text or text.startswith("*"):
                continue
            fields = [f.strip() for f in text.split(",")]
            here = f"line {number} ({text[:60]!r})"
            if len(fields) not in (3, 5):
                return ModelError(f"{here}: expected 'row_node, row_dof, col_node, col_dof, "
                                  f"value' or 'row, column, value' (got {len(fields)} fields)")
            if width is None:
                width = len(fields)
            elif len(fields) != width:
                return ModelError(f"{here}: {len(fields)} fields, but earlier lines have "
                                  f"{width}")
            try:
                ints = [int(f) for f in fields[:-1]]
            except ValueError:
                return ModelError(f"{here}: node, dof and equation numbers must be integers")
            try:
                value = float(fields[-1])
            except ValueError:
                return ModelError(f"{here}: the value {fields[-1]!r} is not a number")
            if not np.isfinite(value):
                return ModelError(f"{here}: entries must be finite (got {value!r})")
            positive = ints[1::2] if width == 5 else ints
            if any(k < 1 for k in positive):
                what = "dof numbers" if width == 5 else "equation numbers"
                return ModelError(f"{here}: {what} must be >= 1")
    if width is None:
        return ModelError("no matrix entries (only blank lines and lines starting with '*')")
    return ModelError("cannot read the Abaqus matrix entries")  # pragma: no cover


def _read_abaqus_entries(path: Path) -> _AbaqusEntries:
    lines = _count_lines(path)
    if lines > MAX_ENTRIES + _ABAQUS_SLACK_LINES:
        raise ModelError(f"too large to read: {lines:,} lines (at most {MAX_ENTRIES:,} entries)")
    try:
        with _open_binary(path) as fh, warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "input contained no data"
            # one comment character keeps loadtxt in C ("**" would filter lines in Python)
            data = np.loadtxt(fh, delimiter=",", comments="*", ndmin=2, dtype=np.float64,
                              encoding="utf-8")
    except (ValueError, UnicodeDecodeError):
        raise _abaqus_line_error(path) from None
    if data.size == 0 or data.shape[1] not in (3, 5):
        raise _abaqus_line_error(path)
    ids = data[:, :-1]
    values = np.ascontiguousarray(data[:, -1])
    labelled = data.shape[1] == 5
    positive = ids[:, 1::2] if labelled else ids
    if (not np.all(np.isfinite(values)) or not np.all(ids == np.round(ids))
            or np.any(positive < 1) or np.any(np.abs(ids) > 2.0**53)):
        raise _abaqus_line_error(path)
    ids = ids.astype(np.int64)
    if labelled:
        rows, cols = ids[:, 0:2], ids[:, 2:4]
    else:
        rows, cols = ids[:, 0], ids[:, 1]
        _check_size(int(ids.max()), int(ids.max()), len(values),
                    "the equation numbers describe a matrix too large to read")
    return _AbaqusEntries(rows, cols, values, labelled)


def _dof_name(dof: int) -> str:
    if 1 <= dof <= 3:
        return f"u{dof}"
    if 4 <= dof <= 6:
        return f"ur{dof - 3}"
    return f"dof{dof}"


def _dof_labels(table: np.ndarray) -> tuple[str, ...]:
    names = {int(d): _dof_name(int(d)) for d in np.unique(table[:, 1])}
    return tuple(f"N{node}.{names[dof]}" for node, dof in table.tolist())


def _dof_map(entries: Mapping[str, _AbaqusEntries]) -> tuple[np.ndarray, dict[str, tuple[
        np.ndarray, np.ndarray]]]:
    """The sorted distinct (node, dof) pairs of all labelled files, shape (n, 2), and each
    file's row and column indices into it."""
    pairs = np.concatenate([part for e in entries.values() for part in (e.rows, e.cols)])
    # rank nodes and dofs separately, so the combined key cannot overflow
    nodes, node_rank = np.unique(pairs[:, 0], return_inverse=True)
    dofs, dof_rank = np.unique(pairs[:, 1], return_inverse=True)
    keys, inverse = np.unique(node_rank.reshape(-1).astype(np.int64) * len(dofs)
                              + dof_rank.reshape(-1), return_inverse=True)
    table = np.column_stack([nodes[keys // len(dofs)], dofs[keys % len(dofs)]])
    _check_size(len(table), len(table), None, "the node/dof map is too large")
    inverse = inverse.reshape(-1)
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    start = 0
    for key, e in entries.items():
        k = len(e.values)
        out[key] = (inverse[start:start + k], inverse[start + k:start + 2 * k])
        start += 2 * k
    return table, out


def _assemble(i: np.ndarray, j: np.ndarray, values: np.ndarray, n: int,
              symmetric: bool | None) -> sp.csr_matrix:
    """The n x n CSR matrix of the entries, with the symmetric triangle convention applied."""
    A = sp.csr_matrix((values, (i, j)), shape=(n, n), dtype=np.float64)  # sums duplicates
    A.sum_duplicates()
    if symmetric is False:
        return A
    coo = A.tocoo()
    off = coo.row != coo.col
    r, c, v = coo.row[off].astype(np.int64), coo.col[off].astype(np.int64), coo.data[off]
    keys = r * n + c
    order = np.argsort(keys)
    skeys = keys[order]
    mirror = c * n + r
    pos = np.minimum(np.searchsorted(skeys, mirror), max(len(skeys) - 1, 0))
    paired = skeys[pos] == mirror if len(skeys) else np.zeros(0, dtype=bool)
    if symmetric is None:
        if paired.all():  # no off-diagonal entries, or the whole matrix
            return A
        if paired.any():
            k = int(np.flatnonzero(paired)[0])
            u = int(np.flatnonzero(~paired)[0])
            raise ModelError(
                "ambiguous storage: some off-diagonal entries have their mirror entry in the "
                f"file (row {r[k] + 1}, column {c[k] + 1}) and some do not (row {r[u] + 1}, "
                f"column {c[u] + 1}); set symmetric = true (one triangle of a symmetric matrix "
                "plus equal pairs) or symmetric = false (take the entries as written)"
            )
    else:
        mismatch = paired & (v != v[order][pos])
        if mismatch.any():
            k = int(np.flatnonzero(mismatch)[0])
            raise ModelError(
                f"symmetric = true, but the entries at row {r[k] + 1}, column {c[k] + 1} and at "
                f"row {c[k] + 1}, column {r[k] + 1} differ"
            )
    single = ~paired
    extra = sp.csr_matrix((v[single], (c[single], r[single])), shape=(n, n), dtype=np.float64)
    return (A + extra).tocsr()


# ----------------------------------------------------------------------------- loading
def _read(ref: MatrixRef) -> MatrixData | _AbaqusEntries:
    fmt = ref.format
    if fmt == "mtx?":
        fmt = "matrix-market" if _looks_like_matrix_market(ref.path) else "abaqus"
    if fmt == "matrix-market":
        if ref.symmetric is not None:
            raise ModelError("'symmetric' applies to Abaqus files only (this Matrix Market "
                             "header declares its own symmetry)")
        return _read_matrix_market(ref.path)
    if fmt == "mat":
        return _read_mat(ref.path, ref.variable, ref.key)
    if fmt == "npz":
        return _read_npz(ref.path, ref.array, ref.key)
    return _read_abaqus_entries(ref.path)


def load_matrices(refs: Mapping[str, MatrixRef]) -> tuple[dict[str, Matrix],
                                                          tuple[str, ...] | None]:
    """Read the matrix files of one system.

    Abaqus files with node/DOF columns share one node/DOF map (the union of their pairs).

    Parameters
    ----------
    refs : Mapping[str, MatrixRef]
        Matrix key -> its file.

    Returns
    -------
    matrices : dict[str, numpy.ndarray or scipy.sparse.csr_matrix]
    dof_labels : tuple of str or None
        The node/DOF label of each row when some matrix came from labelled Abaqus output.

    Raises
    ------
    ModelError
        ``"<key> file '<file>': <reason>"``.
    """
    raw: dict[str, MatrixData | _AbaqusEntries] = {}
    for key, ref in refs.items():
        try:
            raw[key] = _read(ref)
        except ModelError as exc:
            raise ModelError(f"{ref.where}: {exc}") from None
    abaqus = {k: e for k, e in raw.items() if isinstance(e, _AbaqusEntries)}
    labelled = {k: e for k, e in abaqus.items() if e.labelled}
    if labelled and len(labelled) != len(abaqus):
        one = next(k for k in labelled)
        other = next(k for k in abaqus if k not in labelled)
        raise ModelError(
            f"{refs[other].where}: Abaqus lines 'row, column, value' (equation numbers) cannot be "
            f"combined with node/dof lines ({refs[one].where}): the rows would not line up"
        )
    table, indices = _dof_map(labelled) if labelled else (None, {})
    out: dict[str, Matrix] = {}
    for key, item in raw.items():
        ref = refs[key]
        if isinstance(item, MatrixData):
            out[key] = item.matrix
            continue
        try:
            if item.labelled:
                assert table is not None
                n = len(table)
                i, j = indices[key]
            else:
                n = int(max(item.rows.max(), item.cols.max()))
                i, j = item.rows - 1, item.cols - 1
            out[key] = _assemble(i, j, item.values, n, ref.symmetric)
        except ModelError as exc:
            raise ModelError(f"{ref.where}: {exc}") from None
    labels = None
    if table is not None:
        labels = _dof_labels(table)
    return out, labels


def read_matrix_file(path: str | Path, *, format: str | None = None,
                     variable: str | None = None, symmetric: bool | None = None) -> MatrixData:
    """Read one matrix file (the reader behind ``{ file = ... }`` tables).

    Parameters
    ----------
    path : str or Path
        The file; relative to the working directory.
    format : str, optional
        One of :data:`MATRIX_FORMATS`; default from the suffix and banner (module docstring).
    variable : str, optional
        The ``.mat`` variable or ``.npz`` member; needed unless the file holds exactly one (or
        is a :func:`scipy.sparse.save_npz` archive).
    symmetric : bool, optional
        Abaqus triangle convention (module docstring).

    Returns
    -------
    MatrixData
        With ``dof_labels`` for labelled Abaqus output.
    """
    table: dict[str, Any] = {"file": str(path)}
    if format is not None:
        table["format"] = format
    if symmetric is not None:
        table["symmetric"] = symmetric
    ref = parse_matrix_ref("matrix", table, Path.cwd())
    if variable is not None:
        ref = MatrixRef(ref.key, ref.written, ref.path, ref.format,
                        variable if ref.format == "mat" else None,
                        variable if ref.format == "npz" else None, ref.symmetric)
    matrices, labels = load_matrices({"matrix": ref})
    fmt = ref.format
    if fmt == "mtx?":
        fmt = "matrix-market" if _looks_like_matrix_market(ref.path) else "abaqus"
    return MatrixData(matrices["matrix"], fmt, labels)
