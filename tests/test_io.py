"""System files (asymdesign.io): every bad input is a one-line ModelError; good files round-trip."""

from __future__ import annotations

import ast
import json
import math
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from asymdesign.errors import ModelError
from asymdesign.io import dumps_json, load_system, save_system
from asymdesign.system import System

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

GOOD: dict[str, Any] = {
    "M": [[1.0, 0.0], [0.0, 2.0]],
    "Kd": [[0.4, 0.1], [0.1, 0.3]],
    "Kp": [[3.0, -0.25], [-0.75, 2.0]],
}
_DROP = object()


def _doc(**changes: Any) -> dict[str, Any]:
    doc = {**GOOD, **changes}
    return {k: v for k, v in doc.items() if v is not _DROP}


def toml_text(**changes: Any) -> str:
    """A TOML document from GOOD with some keys changed (``_DROP`` removes a key).

    JSON arrays, strings and booleans are valid TOML values, so ``json.dumps`` writes each value.
    """
    return "".join(f"{k} = {json.dumps(v)}\n" for k, v in _doc(**changes).items())


def json_text(**changes: Any) -> str:
    return json.dumps(_doc(**changes), indent=2)


def _savez(**arrays: Any) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        with open(path, "wb") as fh:
            np.savez(fh, **arrays)

    return write


def _good_arrays(**changes: Any) -> dict[str, Any]:
    arrays = {k: np.array(v) for k, v in GOOD.items()}
    arrays.update(changes)
    return {k: v for k, v in arrays.items() if v is not _DROP}


def _truncated_npz(path: Path) -> None:
    _savez(**_good_arrays())(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _corrupt_npz_member(path: Path) -> None:
    """A valid zip directory whose member ``Kd.npy`` has damaged bytes (CRC mismatch)."""
    _savez(**_good_arrays())(path)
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
             ("Kd is not positive definite", "smallest eigenvalue -1")),
    BadInput("singular_M", "a.toml", toml_text(M=[[1.0, 0.0], [0.0, 0.0]]),
             ("M is not positive definite",)),
    # keys and document structure
    BadInput("unknown_key", "a.toml", toml_text(damping=[[1.0]]),
             ("unknown key 'damping'", "allowed: M, Kd, Kp, name, description")),
    BadInput("wrong_case_key", "a.json", json_text(m=GOOD["M"], M=_DROP),
             ("unknown key 'm'",)),
    BadInput("missing_key", "a.toml", toml_text(Kp=_DROP), ("missing key Kp",)),
    BadInput("missing_keys", "a.json", json_text(Kd=_DROP, Kp=_DROP), ("missing keys Kd, Kp",)),
    BadInput("name_not_string", "a.toml", toml_text(name=3), ("name must be a string", "int 3")),
    BadInput("description_not_string", "a.json", json_text(description=["x"]),
             ("description must be a string",)),
    BadInput("toml_table_matrix", "a.toml", toml_text(M=_DROP) + "[M]\na = 1\n",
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
    BadInput("npz_missing_array", "a.npz", _savez(**_good_arrays(Kp=_DROP)),
             ("missing array Kp",)),
    BadInput("npz_unknown_array", "a.npz", _savez(**_good_arrays(extra=np.zeros(2))),
             ("unknown array 'extra'",)),
    BadInput("npz_object_array", "a.npz",
             _savez(**_good_arrays(M=np.array([[1.0, 0.0], [0.0, 2.0]], dtype=object))),
             ("array 'M' cannot be read", "Object arrays cannot be loaded")),
    BadInput("npz_bool_array", "a.npz", _savez(**_good_arrays(Kd=np.eye(2, dtype=bool))),
             ("array Kd must hold real numbers", "dtype bool")),
    BadInput("npz_string_array", "a.npz", _savez(**_good_arrays(Kd=np.array([["a", "b"]]))),
             ("array Kd must hold real numbers", "<U1")),
    BadInput("npz_complex_array", "a.npz", _savez(**_good_arrays(Kp=np.eye(2) * 1j)),
             ("array Kp must hold real numbers", "complex")),
    BadInput("npz_nan", "a.npz", _savez(**_good_arrays(Kp=np.array([[3.0, np.nan], [0, 2]]))),
             ("Kp contains NaN or infinite entries", "(0, 1)")),
    BadInput("npz_3d", "a.npz", _savez(**_good_arrays(M=np.ones((2, 2, 2)))),
             ("M must be a 2-D matrix",)),
    BadInput("npz_empty", "a.npz",
             _savez(M=np.zeros((0, 0)), Kd=np.zeros((0, 0)), Kp=np.zeros((0, 0))),
             ("M is empty",)),
    BadInput("npz_name_not_string", "a.npz", _savez(**_good_arrays(name=np.array(3))),
             ("array name must be a 0-d string array",)),
    BadInput("npz_not_zip", "a.npz", b"\x00garbage, not an archive\n", ("not an NPZ archive",)),
    BadInput("npz_text", "a.npz", toml_text(), ("not an NPZ archive",)),
    BadInput("npz_truncated", "a.npz", _truncated_npz, ("NPZ archive",)),
    BadInput("npz_corrupt_member", "a.npz", _corrupt_npz_member,
             ("array 'Kd' cannot be read", "CRC")),
    BadInput("npz_single_npy", "a.npz", _single_npy, ("not an NPZ archive",)),
)


# ------------------------------------------------------------------------------ bad inputs
@pytest.mark.parametrize("case", BAD_INPUTS, ids=lambda c: c.id)
def test_load_system_rejects_bad_input(case: BadInput, tmp_path: Path) -> None:
    path = case.write(tmp_path)
    with pytest.raises(ModelError) as info:
        load_system(path)
    message = str(info.value)
    assert message.startswith(f"{path}: "), message
    for fragment in case.fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"
    assert "\n" not in message


def test_bad_input_ids_are_unique() -> None:
    ids = [c.id for c in BAD_INPUTS]
    assert len(ids) == len(set(ids))


def test_model_error_is_a_value_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="file not found"):
        load_system(tmp_path / "missing.json")


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_file_contents_are_never_evaluated(suffix: str, tmp_path: Path) -> None:
    marker = tmp_path / "evaluated"
    code = f"__import__('pathlib').Path({str(marker)!r}).touch()"
    path = tmp_path / f"evil{suffix}"
    write = toml_text if suffix == ".toml" else json_text
    path.write_text(write(M=code, Kd=[[code, 0.0], [0.0, 1.0]]), encoding="utf-8")
    with pytest.raises(ModelError, match="M must be a list of rows"):
        load_system(path)
    assert not marker.exists()


# ------------------------------------------------------------------------------ good inputs
def _assert_same_system(a: System, b: System) -> None:
    for key in ("M", "Kd", "Kp"):
        np.testing.assert_array_equal(np.asarray(getattr(a, key)), np.asarray(getattr(b, key)))
    assert a.name == b.name


def test_toml_and_json_give_the_same_system(tmp_path: Path) -> None:
    (tmp_path / "s.toml").write_text(toml_text(name="s", description="d"), encoding="utf-8")
    (tmp_path / "s.json").write_text(json_text(name="s", description="d"), encoding="utf-8")
    a = load_system(tmp_path / "s.toml")
    b = load_system(str(tmp_path / "s.json"))
    _assert_same_system(a, b)
    assert a.name == "s"
    np.testing.assert_array_equal(a.Kp, np.array(GOOD["Kp"]))


def test_integers_are_accepted_as_floats(tmp_path: Path) -> None:
    path = tmp_path / "ints.json"
    path.write_text(json_text(M=[[1, 0], [0, 2]]), encoding="utf-8")
    system = load_system(path)
    assert system.M.dtype == np.float64
    np.testing.assert_array_equal(system.M, np.diag([1.0, 2.0]))
    assert system.name is None


def test_suffix_is_case_insensitive_and_bom_is_tolerated(tmp_path: Path) -> None:
    (tmp_path / "A.TOML").write_text(toml_text(), encoding="utf-8")
    (tmp_path / "A.Json").write_bytes(b"\xef\xbb\xbf" + json_text().encode())
    _assert_same_system(load_system(tmp_path / "A.TOML"), load_system(tmp_path / "A.Json"))


def test_npz_with_name(tmp_path: Path) -> None:
    path = tmp_path / "s.npz"
    _savez(**_good_arrays(name=np.array("grasp"), description=np.array("text")))(path)
    system = load_system(path)
    assert system.name == "grasp"
    np.testing.assert_array_equal(system.Kd, np.array(GOOD["Kd"]))


@pytest.mark.parametrize("name", ["two_dof.toml", "two_dof.json", "two_dof_flutter.toml",
                                  "grasp3.toml"])
def test_example_files_load(name: str) -> None:
    system = load_system(EXAMPLES / name)
    assert system.name == Path(name).stem
    assert system.n == (3 if name.startswith("grasp3") else 2)
    assert not np.allclose(system.Ka, 0.0)


def test_example_toml_and_json_agree() -> None:
    toml, json_ = EXAMPLES / "two_dof.toml", EXAMPLES / "two_dof.json"
    _assert_same_system(load_system(toml), load_system(json_))


def test_example_two_dof_matches_the_builtin_family() -> None:
    from asymdesign.examples import two_dof

    builtin = two_dof(0.25)
    loaded = load_system(EXAMPLES / "two_dof.toml")
    for key in ("M", "Kd", "Kp"):
        np.testing.assert_allclose(getattr(loaded, key), getattr(builtin, key), rtol=0, atol=1e-15)


# ------------------------------------------------------------------------------ round trip
_names = st.one_of(st.none(), st.text(max_size=20))


@st.composite
def systems(draw: st.DrawFn) -> System:
    n = draw(st.integers(1, 4))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    scale = 10.0 ** draw(st.integers(-6, 6))

    def spd() -> np.ndarray:
        A = rng.standard_normal((n, n))
        S = A @ A.T + n * np.eye(n)
        return scale * 0.5 * (S + S.T)

    return System(spd(), spd(), scale * rng.standard_normal((n, n)), name=draw(_names))


@pytest.mark.parametrize("suffix", [".toml", ".json", ".npz"])
@given(system=systems(), description=st.one_of(st.none(), st.text(max_size=20)))
def test_save_load_round_trip_is_exact(
    suffix: str, system: System, description: str | None, tmp_path_factory: pytest.TempPathFactory
) -> None:
    if suffix == ".npz":
        assume("\x00" not in (system.name or "") + (description or ""))
    path = tmp_path_factory.mktemp("rt") / f"system{suffix}"
    save_system(system, path, description=description)
    _assert_same_system(load_system(path), system)


def test_save_system_unknown_suffix(tmp_path: Path) -> None:
    system = System(GOOD["M"], GOOD["Kd"], GOOD["Kp"])
    with pytest.raises(ModelError, match="unknown file type"):
        save_system(system, tmp_path / "s.yaml")
    assert not (tmp_path / "s.yaml").exists()


def test_saved_toml_is_readable_text(tmp_path: Path) -> None:
    system = System(GOOD["M"], GOOD["Kd"], GOOD["Kp"], name='say "hi"\n')
    save_system(system, tmp_path / "s.toml")
    text = (tmp_path / "s.toml").read_text(encoding="utf-8")
    assert 'name = "say \\"hi\\"\\n"' in text
    assert "  [-0.75, 2.0]," in text


# ------------------------------------------------------------------------------ dumps_json
def _strict_loads(text: str) -> Any:
    def reject(token: str) -> Any:
        raise AssertionError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=reject)


def test_dumps_json_maps_non_finite_floats() -> None:
    obj = {
        "inf": math.inf,
        "ninf": -math.inf,
        "nan": math.nan,
        "np_inf": np.float64(np.inf),
        "np_nan": np.float32(np.nan),
        "array": np.array([[1.0, np.inf], [np.nan, -np.inf]]),
        "ints": np.arange(3, dtype=np.int64),
        "scalar": np.int32(7),
        "flag": np.bool_(True),
        "tuple": (1.5, None, "s"),
        "nested": [{"x": math.inf}],
    }
    out = _strict_loads(dumps_json(obj))
    assert out == {
        "inf": "inf",
        "ninf": "-inf",
        "nan": None,
        "np_inf": "inf",
        "np_nan": None,
        "array": [[1.0, "inf"], [None, "-inf"]],
        "ints": [0, 1, 2],
        "scalar": 7,
        "flag": True,
        "tuple": [1.5, None, "s"],
        "nested": [{"x": "inf"}],
    }
    assert out["flag"] is True


def test_dumps_json_preserves_finite_floats_exactly() -> None:
    values = [0.1, -2.5e-300, 1.7976931348623157e308, 5e-324, -0.0]
    assert _strict_loads(dumps_json(values)) == values


def test_dumps_json_uses_to_dict_and_formats() -> None:
    class Result:
        def to_dict(self) -> dict[str, float]:
            return {"ratio": math.inf}

    assert dumps_json({"r": Result()}, indent=None) == '{"r": {"ratio": "inf"}}'
    assert dumps_json({"b": 1, "a": 2}, indent=None, sort_keys=True) == '{"a": 2, "b": 1}'
    assert "\n" in dumps_json({"a": [1]})


@pytest.mark.parametrize("bad", [1 + 2j, {1, 2}, {(1, 2): 3}, object()])
def test_dumps_json_rejects_unserializable(bad: Any) -> None:
    with pytest.raises(TypeError):
        dumps_json({"x": bad})


# ------------------------------------------------------------------------------ layering
def _local_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    modules = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            modules.add(("." * node.level) + (node.module or ""))
        elif isinstance(node, ast.Import):
            modules.update(alias.name for alias in node.names)
    return {m for m in modules if m.startswith(".") or m.startswith("asymdesign")}


def test_io_imports_no_higher_layer() -> None:
    """System files (asymdesign.files.systems, re-exported by asymdesign.io) import only
    errors and system; the whole files package nothing above system and sparse."""
    files = ROOT / "src" / "asymdesign" / "files"
    assert _local_imports(files / "systems.py") == {"..errors", "..system"}
    siblings = {f".{p.stem}" for p in files.glob("*.py")}
    for path in files.glob("*.py"):
        assert _local_imports(path) <= {"..errors", "..system", "..sparse"} | siblings, path
    io = _local_imports(ROOT / "src" / "asymdesign" / "io.py")
    assert io and all(m.startswith(".files.") for m in io)
