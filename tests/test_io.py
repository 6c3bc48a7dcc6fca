"""System files (asymdesign.io): every bad input is a one-line ModelError; good files round-trip."""

from __future__ import annotations

import ast
import json
import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import assume, given
from hypothesis import strategies as st

from asymdesign.errors import ModelError
from asymdesign.io import dumps_json, load_system, save_system
from asymdesign.system import System
from helpers.paths import EXAMPLES, ROOT
from helpers.system_files import (
    BAD_INPUTS,
    GOOD,
    BadInput,
    good_arrays,
    json_text,
    savez,
    sparse_arrays,
    toml_text,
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
    savez(**good_arrays(name=np.array("grasp"), description=np.array("text")))(path)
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


def _assert_bit_identical(loaded: System, system: System) -> None:
    """Same storage (dense or sparse) and the same float64 bits of every entered matrix."""
    assert loaded.is_sparse == system.is_sparse
    for key in ("M", "Kd", "Kp"):
        a, b = loaded.entered(key), system.entered(key)
        assert sp.issparse(a) == sp.issparse(b), key
        if sp.issparse(a):
            a, b = sp.csr_matrix(a), sp.csr_matrix(b)
            a.sort_indices()
            b.sort_indices()
            assert a.shape == b.shape and a.dtype == b.dtype == np.float64, key
            assert np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices)
            a, b = a.data, b.data
        assert np.asarray(a).dtype == np.float64
        assert np.asarray(a).tobytes() == np.asarray(b).tobytes(), key
    assert loaded.name == system.name


@pytest.mark.parametrize("sparse", [False, True])
@given(system=systems(), description=st.one_of(st.none(), st.text(max_size=20)))
def test_npz_keeps_dense_dense_and_sparse_sparse(
    sparse: bool, system: System, description: str | None,
    tmp_path_factory: pytest.TempPathFactory,
) -> None:
    assume("\x00" not in (system.name or "") + (description or ""))
    if sparse:  # Kp with its small entries zeroed, so that its CSR structure is not full
        Kp = np.asarray(system.Kp)
        Kp = np.where(np.abs(Kp) < 0.3 * np.abs(Kp).max(), 0.0, Kp)
        system = System(sp.csr_matrix(system.M), sp.csr_matrix(system.Kd), sp.csr_matrix(Kp),
                        name=system.name)
    path = tmp_path_factory.mktemp("npz") / "system.npz"
    save_system(system, path, description=description)
    _assert_bit_identical(load_system(path), system)
    with zipfile.ZipFile(path) as zf:
        members = {Path(n).stem for n in zf.namelist()}
    if sparse:
        assert members >= {f"{k}.{p}" for k in ("M", "Kd", "Kp")
                           for p in ("data", "indices", "indptr", "shape")}
        assert not members & {"M", "Kd", "Kp"}
    else:
        assert members >= {"M", "Kd", "Kp"}


def test_sparse_npz_of_a_large_chain_is_small_and_exact(tmp_path: Path) -> None:
    """n = 1000 friction chain: the stored entries, not n^2 (a dense NPZ was 24 MB)."""
    from asymdesign.examples import friction_chain

    system = friction_chain(500)
    assert system.is_sparse and system.n == 1000
    path = tmp_path / "chain.npz"
    save_system(system, path)
    nnz = sum(system.entered(k).nnz for k in ("M", "Kd", "Kp"))
    # per stored entry: an 8-byte value and a column index; per row: a row pointer
    bound = nnz * (8 + 8) + 3 * (system.n + 1) * 8 + 64 * 1024  # + headers
    assert path.stat().st_size < bound < 8 * system.n**2
    _assert_bit_identical(load_system(path), system)


def test_sparse_npz_members_read_by_hand_and_as_matrix_files(tmp_path: Path) -> None:
    """The documented members written by hand give the same system as the dense file; a TOML
    file can name the matrices of a sparse NPZ (``Kp = { file = "s.npz" }``)."""
    savez(**sparse_arrays(name=np.array("s")))(tmp_path / "s.npz")
    loaded = load_system(tmp_path / "s.npz")
    dense = System(GOOD["M"], GOOD["Kd"], GOOD["Kp"], name="s")
    assert loaded.is_sparse
    for key in ("M", "Kd", "Kp"):
        assert np.asarray(loaded.entered(key).toarray()).tobytes() == (
            np.asarray(dense.entered(key)).tobytes())
    (tmp_path / "t.toml").write_text(
        'M = { file = "s.npz" }\nKd = { file = "s.npz" }\nKp = { file = "s.npz" }\n',
        encoding="utf-8")
    via_toml = load_system(tmp_path / "t.toml")
    assert via_toml.is_sparse
    for key in ("M", "Kd", "Kp"):
        assert (via_toml.entered(key) != loaded.entered(key)).nnz == 0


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
    errors, system and the matrix-file readers (which import only errors); the whole files
    package nothing above system and sparse."""
    files = ROOT / "src" / "asymdesign" / "files"
    assert _local_imports(files / "systems.py") == {"..errors", "..system", ".matrices"}
    assert _local_imports(files / "matrices.py") == {"..errors"}
    siblings = {f".{p.stem}" for p in files.glob("*.py")}
    for path in files.glob("*.py"):
        assert _local_imports(path) <= {"..errors", "..system", "..sparse"} | siblings, path
    io = _local_imports(ROOT / "src" / "asymdesign" / "io.py")
    assert io and all(m.startswith(".files.") for m in io)
