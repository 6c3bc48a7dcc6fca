"""System files for the tests: a good system, TOML/JSON/NPZ writers and the table of bad inputs."""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["BAD_INPUTS", "DROP", "GOOD", "BadInput", "good_arrays", "json_text", "savez",
           "sparse_arrays", "toml_text"]

GOOD: dict[str, Any] = {
    "M": [[1.0, 0.0], [0.0, 2.0]],
    "Kd": [[0.4, 0.1], [0.1, 0.3]],
    "Kp": [[3.0, -0.25], [-0.75, 2.0]],
}
DROP = object()


def _doc(**changes: Any) -> dict[str, Any]:
    doc = {**GOOD, **changes}
    return {k: v for k, v in doc.items() if v is not DROP}


def toml_text(**changes: Any) -> str:
    """A TOML document from GOOD with some keys changed (``DROP`` removes a key).

    JSON arrays, strings and booleans are valid TOML values, so ``json.dumps`` writes each value.
    """
    return "".join(f"{k} = {json.dumps(v)}\n" for k, v in _doc(**changes).items())


def json_text(**changes: Any) -> str:
    return json.dumps(_doc(**changes), indent=2)


def savez(**arrays: Any) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        with open(path, "wb") as fh:
            np.savez(fh, **arrays)

    return write


def good_arrays(**changes: Any) -> dict[str, Any]:
    arrays = {k: np.array(v) for k, v in GOOD.items()}
    arrays.update(changes)
    return {k: v for k, v in arrays.items() if v is not DROP}


def sparse_arrays(**changes: Any) -> dict[str, Any]:
    """The NPZ members of GOOD with every matrix stored sparse (``Kp.data``, ``Kp.indices``,
    ``Kp.indptr``, ``Kp.shape``: the documented CSR members), some changed (``DROP`` removes)."""
    arrays: dict[str, Any] = {}
    for key, rows in GOOD.items():
        dense = np.array(rows)
        nz = dense != 0
        arrays[f"{key}.data"] = dense[nz]
        arrays[f"{key}.indices"] = np.nonzero(nz)[1].astype(np.int32)
        arrays[f"{key}.indptr"] = np.concatenate([[0], np.cumsum(nz.sum(axis=1))]).astype(np.int32)
        arrays[f"{key}.shape"] = np.array(dense.shape)
    arrays.update(changes)
    return {k: v for k, v in arrays.items() if v is not DROP}


def _truncated_npz(path: Path) -> None:
    savez(**good_arrays())(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _corrupt_npz_member(path: Path) -> None:
    """A valid zip directory whose member ``Kd.npy`` has damaged bytes (CRC mismatch)."""
    savez(**good_arrays())(path)
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo("Kd.npy")
    data = bytearray(path.read_bytes())
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    end = start + info.compress_size
    data[end - 8 : end] = bytes(b ^ 0xFF for b in data[end - 8 : end])
    path.write_bytes(bytes(data))


def _single_npy(path: Path) -> None:
    with open(path, "wb") as fh:  # np.save(path) would append ".npy" to the name
        np.save(fh, np.eye(2))


def _directory(path: Path) -> None:
    path.mkdir()


@dataclass(frozen=True)
class BadInput:
    """A bad system file: its name, how to write it, and fragments the error message must hold."""

    id: str
    filename: str
    content: str | bytes | Callable[[Path], None] | None  # None: the file does not exist
    fragments: tuple[str, ...]

    def write(self, directory: Path) -> Path:
        path = directory / self.filename
        if isinstance(self.content, str):
            path.write_text(self.content, encoding="utf-8")
        elif isinstance(self.content, bytes):
            path.write_bytes(self.content)
        elif self.content is not None:
            self.content(path)
        return path


_MALFORMED_TOML = 'name = "x"\nM = [[1.0, 0.0], [0.0, 2.0]]\nKd = [[0.4, 0.1] [0.1, 0.3]]\n'
_MALFORMED_JSON = (
    '{\n  "M": [[1.0, 0.0], [0.0, 2.0]]\n  "Kd": [[0.4, 0.1], [0.1, 0.3]],\n'
    '  "Kp": [[3.0, -0.25], [-0.75, 2.0]]\n}\n'
)

BAD_INPUTS: tuple[BadInput, ...] = (
    # shapes
    BadInput("non_square", "a.toml", toml_text(M=[[1.0, 0.0, 0.0], [0.0, 2.0, 0.0]]),
             ("M must be square", "(2, 3)")),
    BadInput("mismatched_shapes", "a.json",
             json_text(Kd=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
             ("Kd has shape (3, 3)", "M has shape (2, 2)")),
    BadInput("empty_matrix", "a.toml", toml_text(M=[]), ("M is empty",)),
    BadInput("empty_rows", "a.json", json_text(Kd=[[], []]), ("Kd row 1 is empty",)),
    BadInput("ragged_rows", "a.toml", toml_text(Kp=[[3.0, -0.25], [-0.75, 2.0, 1.0]]),
             ("Kp row 2 has 3 entries, expected 2",)),
    BadInput("matrix_not_list", "a.json", json_text(M=3), ("M must be a list of rows", "int 3")),
    BadInput("row_not_list", "a.toml", toml_text(M=[1.0, 2.0]),
             ("M row 1 must be a list of numbers", "float 1.0")),
    # entries
    BadInput("nan_entry", "a.toml", toml_text().replace("-0.25", "nan"),
             ("Kp[0][1] (row 1, column 2) must be finite", "nan")),
    BadInput("inf_entry", "a.json", json_text().replace("0.3", "-Infinity"),
             ("Kd[1][1] (row 2, column 2) must be finite", "-inf")),
    BadInput("overflowing_float", "a.json", json_text().replace("2.0", "1e400", 1),
             ("M[1][1]", "must be finite", "inf")),
    BadInput("huge_int", "a.json", json_text().replace("3.0", "1" + "0" * 400),
             ("Kp[0][0]", "too large for a float")),
    BadInput("string_entry", "a.toml", toml_text(Kd=[[0.4, 0.1], ["abc", 0.3]]),
             ("Kd[1][0] (row 2, column 1) must be a number (got str 'abc')",)),
    BadInput("numeric_string_entry", "a.json", json_text(Kd=[[0.4, "0.1"], [0.1, 0.3]]),
             ("Kd[0][1]", "must be a number (got str '0.1')")),
    BadInput("bool_entry_toml", "a.toml", toml_text(M=[[True, 0.0], [0.0, 2.0]]),
             ("M[0][0]", "must be a number (got bool True)")),
    BadInput("bool_entry_json", "a.json", json_text(Kp=[[3.0, False], [-0.75, 2.0]]),
             ("Kp[0][1]", "must be a number (got bool False)")),
    BadInput("null_entry", "a.json", json_text(Kp=[[3.0, None], [-0.75, 2.0]]),
             ("Kp[0][1]", "got NoneType None")),
    BadInput("nested_entry", "a.toml", toml_text(Kp=[[[3.0], -0.25], [-0.75, 2.0]]),
             ("Kp[0][0]", "got list")),
    # matrix properties (checked by System)
    BadInput("nonsymmetric_M", "a.toml", toml_text(M=[[1.0, 0.5], [0.0, 2.0]]),
             ("M is not symmetric",)),
    BadInput("indefinite_Kd", "a.json", json_text(Kd=[[1.0, 2.0], [2.0, 1.0]]),
             ("Kd is not positive semidefinite", "smallest eigenvalue -1")),
    BadInput("singular_M", "a.toml", toml_text(M=[[1.0, 0.0], [0.0, 0.0]]),
             ("M is not positive definite",)),
    # keys and document structure
    BadInput("unknown_key", "a.toml", toml_text(damping=[[1.0]]),
             ("unknown key 'damping'", "allowed: M, Kd, Kp, G, name, description")),
    BadInput("wrong_case_key", "a.json", json_text(m=GOOD["M"], M=DROP),
             ("unknown key 'm'",)),
    BadInput("missing_key", "a.toml", toml_text(Kp=DROP), ("missing key Kp",)),
    BadInput("missing_keys", "a.json", json_text(Kd=DROP, Kp=DROP), ("missing keys Kd, Kp",)),
    BadInput("name_not_string", "a.toml", toml_text(name=3), ("name must be a string", "int 3")),
    BadInput("description_not_string", "a.json", json_text(description=["x"]),
             ("description must be a string",)),
    BadInput("toml_table_matrix", "a.toml", toml_text(M=DROP) + "[M]\na = 1\n",
             ("M must be a list of rows", "dict")),
    BadInput("json_top_level_list", "a.json", "[[1.0]]\n", ("top level must be a table/object",)),
    BadInput("json_duplicate_key", "a.json",
             json_text()[:-2] + ',\n  "M": [[1.0, 0.0], [0.0, 1.0]]\n}',
             ("duplicate key 'M'",)),
    # syntax and encoding
    BadInput("malformed_toml", "a.toml", _MALFORMED_TOML, ("invalid TOML", "line 3")),
    BadInput("malformed_json", "a.json", _MALFORMED_JSON,
             ("invalid JSON", "Expecting ',' delimiter", "line 3, column 3")),
    BadInput("truncated_json", "a.json", '{"M": [[1.0', ("invalid JSON", "line 1, column 12")),
    BadInput("empty_json", "a.json", "", ("invalid JSON", "line 1, column 1")),
    BadInput("python_literal_json", "a.json", json_text().replace("0.4", "__import__('os')"),
             ("invalid JSON", "Expecting value", "line 14, column 7")),
    BadInput("invalid_utf8", "a.toml", b'name = "\xff"\n' + toml_text().encode(),
             ("not valid UTF-8", "line 1")),
    # files
    BadInput("missing_file", "nothere.toml", None, ("file not found",)),
    BadInput("wrong_suffix", "a.yaml", "M: [[1]]\n", ("unknown file type", "'.yaml'", ".toml")),
    BadInput("no_suffix", "system", toml_text(), ("unknown file type", "no suffix")),
    BadInput("directory", "dir.toml", _directory, ("is a directory",)),
    BadInput("npz_directory", "dir.npz", _directory, ("is a directory",)),
    # NPZ
    BadInput("npz_missing_array", "a.npz", savez(**good_arrays(Kp=DROP)),
             ("missing array Kp",)),
    BadInput("npz_unknown_array", "a.npz", savez(**good_arrays(extra=np.zeros(2))),
             ("unknown array 'extra'",)),
    BadInput("npz_object_array", "a.npz",
             savez(**good_arrays(M=np.array([[1.0, 0.0], [0.0, 2.0]], dtype=object))),
             ("array 'M' cannot be read", "Object arrays cannot be loaded")),
    BadInput("npz_bool_array", "a.npz", savez(**good_arrays(Kd=np.eye(2, dtype=bool))),
             ("array Kd must hold real numbers", "dtype bool")),
    BadInput("npz_string_array", "a.npz", savez(**good_arrays(Kd=np.array([["a", "b"]]))),
             ("array Kd must hold real numbers", "<U1")),
    BadInput("npz_complex_array", "a.npz", savez(**good_arrays(Kp=np.eye(2) * 1j)),
             ("array Kp must hold real numbers", "complex")),
    BadInput("npz_nan", "a.npz", savez(**good_arrays(Kp=np.array([[3.0, np.nan], [0, 2]]))),
             ("Kp contains NaN or infinite entries", "(0, 1)")),
    BadInput("npz_3d", "a.npz", savez(**good_arrays(M=np.ones((2, 2, 2)))),
             ("M must be a 2-D matrix",)),
    BadInput("npz_empty", "a.npz",
             savez(M=np.zeros((0, 0)), Kd=np.zeros((0, 0)), Kp=np.zeros((0, 0))),
             ("M is empty",)),
    BadInput("npz_name_not_string", "a.npz", savez(**good_arrays(name=np.array(3))),
             ("array name must be a 0-d string array",)),
    BadInput("npz_not_zip", "a.npz", b"\x00garbage, not an archive\n", ("not an NPZ archive",)),
    BadInput("npz_text", "a.npz", toml_text(), ("not an NPZ archive",)),
    BadInput("npz_truncated", "a.npz", _truncated_npz, ("NPZ archive",)),
    BadInput("npz_corrupt_member", "a.npz", _corrupt_npz_member,
             ("array 'Kd' cannot be read", "CRC")),
    BadInput("npz_single_npy", "a.npz", _single_npy, ("not an NPZ archive",)),
    # NPZ, sparse matrices (CSR members)
    BadInput("npz_sparse_missing_member", "a.npz", savez(**sparse_arrays(**{"Kp.indptr": DROP})),
             ("sparse Kp needs the arrays Kp.data, Kp.indices, Kp.indptr, Kp.shape",
              "missing Kp.indptr")),
    BadInput("npz_sparse_unknown_part", "a.npz",
             savez(**sparse_arrays(**{"Kp.format": np.array("csr")})),
             ("unknown array 'Kp.format'", "X.data, X.indices, X.indptr, X.shape")),
    BadInput("npz_sparse_unknown_matrix", "a.npz",
             savez(**sparse_arrays(**{"K.data": np.ones(2)})), ("unknown array 'K.data'",)),
    BadInput("npz_sparse_and_dense", "a.npz",
             savez(**sparse_arrays(Kp=np.array(GOOD["Kp"]))),
             ("array Kp is given both dense (Kp) and sparse",)),
    BadInput("npz_sparse_bad_shape", "a.npz", savez(**sparse_arrays(**{"Kd.shape": np.array([2])})),
             ("array 'Kd.shape' must hold the two integers [rows, columns]", "shape (1,)")),
    BadInput("npz_sparse_negative_shape", "a.npz",
             savez(**sparse_arrays(**{"Kd.shape": np.array([-2, 2])})),
             ("array 'Kd.shape' must hold the two integers",)),
    BadInput("npz_sparse_float_indices", "a.npz",
             savez(**sparse_arrays(**{"M.indices": np.array([0.0, 1.0])})),
             ("array 'M.indices' must hold integers", "float64")),
    BadInput("npz_sparse_2d_data", "a.npz",
             savez(**sparse_arrays(**{"M.data": np.array([[1.0, 2.0]])})),
             ("array 'M.data' must be 1-D", "(1, 2)")),
    BadInput("npz_sparse_string_data", "a.npz",
             savez(**sparse_arrays(**{"M.data": np.array(["a", "b"])})),
             ("array 'M.data' must hold real numbers", "<U1")),
    BadInput("npz_sparse_index_out_of_range", "a.npz",
             savez(**sparse_arrays(**{"M.indices": np.array([0, 2], dtype=np.int32)})),
             ("sparse M: M.data, M.indices, M.indptr are not a CSR matrix of shape (2, 2)",)),
    BadInput("npz_sparse_short_indptr", "a.npz",
             savez(**sparse_arrays(**{"Kp.indptr": np.array([0, 2], dtype=np.int32)})),
             ("sparse Kp: Kp.data, Kp.indices, Kp.indptr are not a CSR matrix",)),
    BadInput("npz_sparse_nan", "a.npz",
             savez(**sparse_arrays(**{"Kp.data": np.array([3.0, np.nan, -0.75, 2.0])})),
             ("sparse Kp entries must be finite", "row 1, column 2")),
    BadInput("npz_sparse_too_large", "a.npz",
             savez(**sparse_arrays(**{"Kp.shape": np.array([10**8, 10**8])})),
             ("sparse Kp is too large to read", "100,000,000 x 100,000,000")),
)
