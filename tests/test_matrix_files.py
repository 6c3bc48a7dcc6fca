"""System files that name matrix files: Matrix Market, MATLAB .mat, NPZ members, Abaqus output."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.io as sio
import scipy.sparse as sp

from asymdesign.errors import ModelError
from asymdesign.examples import friction_chain
from asymdesign.files import load_system, read_matrix_file, read_system_file
from asymdesign.files.matrices import MAX_DIMENSION, MAX_ENTRIES
from helpers.cli import assert_one_line_error, run

MM_HEADER = "%%MatrixMarket matrix coordinate real general\n"


def _dense(a: Any) -> np.ndarray:
    return a.toarray() if sp.issparse(a) else np.asarray(a)


def _same(a: Any, b: Any) -> None:
    """Exactly equal matrices (not to a tolerance)."""
    np.testing.assert_array_equal(_dense(a), _dense(b))


def _system_toml(path: Path, **entries: str) -> Path:
    """A TOML system file whose values are written verbatim (``M='{ file = "M.mtx" }'``)."""
    path.write_text("".join(f"{k} = {v}\n" for k, v in entries.items()), encoding="utf-8")
    return path


def _table(keys: dict[str, Any]) -> str:
    """A TOML inline table (JSON strings, numbers and booleans are TOML values)."""
    return "{ " + ", ".join(f"{k} = {json.dumps(v)}" for k, v in keys.items()) + " }"


def _ref(file: str, **keys: Any) -> str:
    return _table({"file": file, **keys})


CHAIN = friction_chain(6)  # n = 12, sparse, nonsymmetric Kp


def _write_chain_mm(tmp_path: Path) -> None:
    sio.mmwrite(tmp_path / "M.mtx", CHAIN.M, symmetry="symmetric")
    sio.mmwrite(tmp_path / "Kd.mtx", CHAIN.Kd, symmetry="symmetric")
    sio.mmwrite(tmp_path / "Kp.mtx", CHAIN.Kp)


def _chain_toml(tmp_path: Path, **changes: str) -> Path:
    entries = {"name": '"chain"', "M": _ref("M.mtx"), "Kd": _ref("Kd.mtx"), "Kp": _ref("Kp.mtx")}
    entries.update(changes)
    return _system_toml(tmp_path / "chain.toml", **entries)


# -------------------------------------------------------------------------- round trips
def test_matrix_market_round_trip_is_exact_and_sparse(tmp_path: Path) -> None:
    _write_chain_mm(tmp_path)
    loaded = read_system_file(_chain_toml(tmp_path))
    system = loaded.system
    assert system.is_sparse and system.name == "chain" and system.n == CHAIN.n
    for key in ("M", "Kd", "Kp"):
        _same(getattr(system, key), getattr(CHAIN, key))
    assert loaded.dof_labels is None
    assert loaded.matrix_files == {k: tmp_path / f"{k}.mtx" for k in ("M", "Kd", "Kp")}


def test_symmetric_matrix_market_is_expanded(tmp_path: Path) -> None:
    S = np.array([[4.0, 1.0, 0.0], [1.0, 5.0, -2.0], [0.0, -2.0, 6.0]])
    (tmp_path / "S.mtx").write_text(
        "%%MatrixMarket matrix coordinate real symmetric\n% lower triangle only\n3 3 5\n"
        "1 1 4\n2 1 1\n2 2 5\n3 2 -2\n3 3 6\n", encoding="utf-8")
    _same(read_matrix_file(tmp_path / "S.mtx").matrix, S)
    K = np.array([[0.0, -3.0], [3.0, 0.0]])
    (tmp_path / "K.mtx").write_text(
        "%%MatrixMarket matrix coordinate integer skew-symmetric\n2 2 1\n2 1 3\n",
        encoding="utf-8")
    data = read_matrix_file(tmp_path / "K.mtx")
    assert data.format == "matrix-market" and sp.issparse(data.matrix)
    _same(data.matrix, K)


def test_matrix_market_array_is_dense(tmp_path: Path) -> None:
    A = np.array([[1.5, -2.25], [1e-300, 7.0]])
    sio.mmwrite(tmp_path / "A.mtx", A)
    data = read_matrix_file(tmp_path / "A.mtx")
    assert isinstance(data.matrix, np.ndarray) and data.matrix.dtype == np.float64
    _same(data.matrix, A)


@pytest.mark.parametrize("fmt", ["4", "5", "5z"], ids=["v4", "v5", "v7-compressed"])
def test_mat_round_trip_dense_and_sparse(fmt: str, tmp_path: Path) -> None:
    """v4 and v5 (and v5 compressed, what MATLAB's -v7 writes); sparse variables stay sparse."""
    path = tmp_path / "chain.mat"
    variables = {"M": CHAIN.M.toarray(), "C": CHAIN.Kd, "K": CHAIN.Kp}
    if fmt == "4":  # v4 has no sparse class written by scipy; write dense
        variables = {k: _dense(v) for k, v in variables.items()}
    sio.savemat(path, variables, format="4" if fmt == "4" else "5", do_compression=fmt == "5z")
    toml = _system_toml(tmp_path / "s.toml", M=_ref("chain.mat"),
                        Kd=_ref("chain.mat", variable="C"), Kp=_ref("chain.mat", variable="K"))
    system = load_system(toml)
    for key in ("M", "Kd", "Kp"):
        _same(getattr(system, key), getattr(CHAIN, key))
    if fmt != "4":
        assert system.is_sparse


def test_mat_single_variable_is_the_default(tmp_path: Path) -> None:
    sio.savemat(tmp_path / "K.mat", {"K": CHAIN.Kp})
    _same(read_matrix_file(tmp_path / "K.mat").matrix, CHAIN.Kp)


def test_npz_members_and_sparse_npz_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    Kp = rng.standard_normal((12, 12))
    np.savez(tmp_path / "model.npz", M=CHAIN.M.toarray(), damping=CHAIN.Kd.toarray(), Kp=Kp)
    sp.save_npz(tmp_path / "Kd.npz", CHAIN.Kd)
    toml = _system_toml(tmp_path / "s.toml", M=_ref("model.npz"), Kd=_ref("Kd.npz"),
                        Kp=_ref("model.npz", array="Kp"))
    system = load_system(toml)
    _same(system.M, CHAIN.M)
    _same(system.Kd, CHAIN.Kd)
    _same(system.Kp, Kp)
    toml2 = _system_toml(tmp_path / "s2.toml", M=_ref("model.npz"),
                         Kd=_ref("model.npz", array="damping"), Kp=_ref("model.npz"))
    _same(load_system(toml2).Kd, CHAIN.Kd)


def test_json_system_file_with_matrix_files_and_inline_rows(tmp_path: Path) -> None:
    _write_chain_mm(tmp_path)
    doc = {"name": "mixed", "M": {"file": "M.mtx"}, "Kd": CHAIN.Kd.toarray().tolist(),
           "Kp": {"file": str(tmp_path / "Kp.mtx")}}  # an absolute path is used as is
    path = tmp_path / "mixed.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    system = load_system(path)
    for key in ("M", "Kd", "Kp"):
        _same(getattr(system, key), getattr(CHAIN, key))


def test_relative_paths_follow_the_system_file_not_the_cwd(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    model = tmp_path / "model"
    (model / "mats").mkdir(parents=True)
    _write_chain_mm(model / "mats")
    toml = _system_toml(model / "s.toml", M=_ref("mats/M.mtx"), Kd=_ref("mats/Kd.mtx"),
                        Kp=_ref("mats/../mats/Kp.mtx"))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    _same(load_system(toml).Kp, CHAIN.Kp)
    _same(load_system(Path("..") / "model" / "s.toml").M, CHAIN.M)


def test_certify_same_verdict_from_files_and_inline(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _write_chain_mm(tmp_path)
    files = _chain_toml(tmp_path)
    inline = _system_toml(tmp_path / "inline.toml", name='"chain"',
                          **{k: json.dumps(getattr(CHAIN, k).toarray().tolist())
                             for k in ("M", "Kd", "Kp")})
    a = run(capsys, "certify", files, "--json")
    b = run(capsys, "certify", inline, "--json")
    assert a[0] == b[0] == 0
    assert json.loads(a[1])["certified"] == json.loads(b[1])["certified"] is True


# ------------------------------------------------------------------------------- Abaqus
# A 2-node sample in the *MATRIX INPUT layout Abaqus writes (lower triangle, by columns):
# node 10 has dofs 1, 2; node 20 has dofs 1, 2 and a rotation (dof 6) with stiffness only.
ABAQUS_STIF = """\
** ASSEMBLED STIFFNESS (test sample)
10,1, 10,1, 4.0
10,2, 10,1, 1.0
20,1, 10,1, -2.0
10,2, 10,2, 5.0
20,2, 10,2, -1.5
20,1, 20,1, 6.0

20,2, 20,2, 7.0
20,6, 20,6, 3.0
"""
ABAQUS_MASS = """\
10,1, 10,1, 2.0
10,2, 10,2, 2.0
20,1, 20,1, 1.0
20,2, 20,2, 1.0
20,6, 20,6, 0.5
"""
ABAQUS_K = np.array([
    [4.0, 1.0, -2.0, 0.0, 0.0],
    [1.0, 5.0, 0.0, -1.5, 0.0],
    [-2.0, 0.0, 6.0, 0.0, 0.0],
    [0.0, -1.5, 0.0, 7.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 3.0],
])
ABAQUS_LABELS = ("N10.u1", "N10.u2", "N20.u1", "N20.u2", "N20.ur3")


def _abaqus_files(tmp_path: Path, stif: str = ABAQUS_STIF) -> Path:
    (tmp_path / "job_STIF2.mtx").write_text(stif, encoding="utf-8")
    (tmp_path / "job_MASS2.mtx").write_text(ABAQUS_MASS, encoding="utf-8")
    return _system_toml(tmp_path / "job.toml", M=_ref("job_MASS2.mtx"),
                        Kd=_ref("job_MASS2.mtx"), Kp=_ref("job_STIF2.mtx"))


def test_abaqus_sample_with_node_dof_map(tmp_path: Path) -> None:
    loaded = read_system_file(_abaqus_files(tmp_path))
    assert loaded.dof_labels == ABAQUS_LABELS
    _same(loaded.system.Kp, ABAQUS_K)
    _same(loaded.system.M, np.diag([2.0, 2.0, 1.0, 1.0, 0.5]))
    single = read_matrix_file(tmp_path / "job_STIF2.mtx")
    assert single.format == "abaqus" and single.dof_labels == ABAQUS_LABELS
    _same(single.matrix, ABAQUS_K)


def test_abaqus_dof_map_is_the_union_of_all_files(tmp_path: Path) -> None:
    """A DOF with stiffness but no mass entry still gets its row in every matrix."""
    (tmp_path / "K.mtx").write_text(ABAQUS_STIF, encoding="utf-8")
    (tmp_path / "M.mtx").write_text(ABAQUS_MASS.replace("20,6, 20,6, 0.5\n", ""),
                                    encoding="utf-8")
    toml = _system_toml(tmp_path / "s.toml", M=_ref("M.mtx"), Kd=_ref("K.mtx"),
                        Kp=_ref("K.mtx"))
    with pytest.raises(ModelError, match="M is not positive definite"):
        load_system(toml)  # the rotation has no mass: M is singular on the union map


def test_abaqus_upper_triangle_and_full_storage(tmp_path: Path) -> None:
    K = sp.coo_matrix(ABAQUS_K)
    pairs = [(10, 1), (10, 2), (20, 1), (20, 2), (20, 6)]

    def lines(keep: Callable[[int, int], bool]) -> str:
        return "".join(f"{pairs[i][0]},{pairs[i][1]}, {pairs[j][0]},{pairs[j][1]}, {float(v)!r}\n"
                       for i, j, v in zip(K.row, K.col, K.data, strict=True) if keep(i, j))

    for name, keep in (("upper", lambda i, j: i <= j), ("full", lambda i, j: True)):
        (tmp_path / f"{name}.mtx").write_text(lines(keep), encoding="utf-8")
        data = read_matrix_file(tmp_path / f"{name}.mtx", format="abaqus")
        _same(data.matrix, ABAQUS_K)


def test_abaqus_symmetric_false_and_true(tmp_path: Path) -> None:
    (tmp_path / "T.mtx").write_text("1,1, 1,1, 2.0\n2,1, 1,1, 1.0\n2,1, 2,1, 3.0\n",
                                    encoding="utf-8")
    _same(read_matrix_file(tmp_path / "T.mtx").matrix, [[2.0, 1.0], [1.0, 3.0]])
    _same(read_matrix_file(tmp_path / "T.mtx", symmetric=False).matrix, [[2.0, 0.0], [1.0, 3.0]])
    (tmp_path / "P.mtx").write_text(
        "1,1, 1,1, 2.0\n2,1, 1,1, 1.0\n1,1, 2,1, 1.0\n3,1, 1,1, 0.5\n2,1, 2,1, 3.0\n"
        "3,1, 3,1, 1.0\n", encoding="utf-8")
    expected = [[2.0, 1.0, 0.5], [1.0, 3.0, 0.0], [0.5, 0.0, 1.0]]
    _same(read_matrix_file(tmp_path / "P.mtx", symmetric=True).matrix, expected)


def test_abaqus_equation_number_lines(tmp_path: Path) -> None:
    """``row, column, value`` lines (global equation numbers) have no node/DOF map."""
    (tmp_path / "E.mtx").write_text("1, 1, 2.0\n3, 1, -1.0\n3, 3, 4.0\n2, 2, 1.0\n",
                                    encoding="utf-8")
    data = read_matrix_file(tmp_path / "E.mtx")
    assert data.format == "abaqus" and data.dof_labels is None
    _same(data.matrix, [[2.0, 0.0, -1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 4.0]])


# ---------------------------------------------------------------------------------- G
G2 = np.array([[0.0, 0.5], [-0.5, 0.0]])
BASE2 = {"M": "[[1.0, 0.0], [0.0, 2.0]]", "Kd": "[[0.4, 0.1], [0.1, 0.3]]",
         "Kp": "[[3.0, -0.25], [-0.75, 2.0]]"}


def test_g_inline_and_from_files(tmp_path: Path) -> None:
    sio.mmwrite(tmp_path / "G.mtx", sp.csr_matrix(G2), symmetry="skew-symmetric")
    np.savez(tmp_path / "gyro.npz", G=G2)
    sio.savemat(tmp_path / "gyro.mat", {"Omega": G2})
    plain = load_system(_system_toml(tmp_path / "p.toml", **BASE2))
    systems = [
        load_system(_system_toml(tmp_path / "i.toml", **BASE2, G=json.dumps(G2.tolist()))),
        load_system(_system_toml(tmp_path / "f.toml", **BASE2, G=_ref("G.mtx"))),
        load_system(_system_toml(tmp_path / "n.toml", **BASE2, G=_ref("gyro.npz", array="G"))),
        load_system(_system_toml(tmp_path / "m.toml", **BASE2,
                                 G=_ref("gyro.mat", variable="Omega"))),
    ]
    for system in systems:
        assert system.gyroscopic and not plain.gyroscopic
        _same(system.G, G2)
        # D = (Kd + Kd^T) / 2 of fl(Kd + G): equal up to the rounding of that sum
        np.testing.assert_allclose(_dense(system.D), plain.Kd, rtol=0, atol=1e-16)
    for system in systems[1:]:
        _same(system.Kd, systems[0].Kd)  # every source gives the same damping matrix


def test_g_in_an_npz_system_file(tmp_path: Path) -> None:
    arrays = {k: np.array(json.loads(v)) for k, v in BASE2.items()}
    np.savez(tmp_path / "s.npz", **arrays, G=G2)
    system = load_system(tmp_path / "s.npz")
    assert system.gyroscopic
    _same(system.G, G2)


def test_g_not_skew_from_a_file_names_the_file(tmp_path: Path) -> None:
    np.savez(tmp_path / "gyro.npz", G=np.array([[0.0, 0.5], [0.5, 0.0]]))
    toml = _system_toml(tmp_path / "g.toml", **BASE2, G=_ref("gyro.npz"))
    with pytest.raises(ModelError, match=r"g\.toml: G file 'gyro\.npz': G \(the gyroscopic "
                                         r"matrix\) is not skew-symmetric"):
        load_system(toml)


def test_system_errors_name_the_matrix_file(tmp_path: Path) -> None:
    np.savez(tmp_path / "m.npz", M=np.array([[1.0, 0.0], [0.0, -2.0]]))
    toml = _system_toml(tmp_path / "s.toml", M=_ref("m.npz"), Kd=BASE2["Kd"], Kp=BASE2["Kp"])
    with pytest.raises(ModelError, match=r"s\.toml: M file 'm\.npz': M is not positive definite"):
        load_system(toml)


# ---------------------------------------------------------------------------- bad inputs
@dataclass(frozen=True)
class BadFile:
    """A system file ``s.toml`` whose matrix ``key`` names ``file``, written by ``write``."""

    id: str
    key: str
    file: str
    write: Callable[[Path], None]
    fragments: tuple[str, ...]
    table: dict[str, Any] | None = None

    def system_file(self, tmp_path: Path) -> Path:
        _write_chain_mm(tmp_path)
        self.write(tmp_path)
        entries = {k: _ref(f"{k}.mtx") for k in ("M", "Kd", "Kp")}
        entries[self.key] = _table({"file": self.file, **(self.table or {})})
        return _system_toml(tmp_path / "s.toml", **entries)


def _text(name: str, text: str | bytes) -> Callable[[Path], None]:
    def write(tmp: Path) -> None:
        data = text.encode() if isinstance(text, str) else text
        (tmp / name).write_bytes(data)

    return write


def _nothing(tmp: Path) -> None:
    pass


def _savemat(name: str, **variables: Any) -> Callable[[Path], None]:
    def write(tmp: Path) -> None:
        sio.savemat(tmp / name, variables)

    return write


def _v73(tmp: Path) -> None:
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5"
    (tmp / "big.mat").write_bytes(header.ljust(512, b" ") + b"\x89HDF\r\n\x1a\n" + bytes(64))


def _npz_object(tmp: Path) -> None:
    np.savez(tmp / "o.npz", Kp=np.array([{"a": 1}, None], dtype=object))


def _npz(name: str, **arrays: Any) -> Callable[[Path], None]:
    def write(tmp: Path) -> None:
        np.savez(tmp / name, **arrays)

    return write


def _mm(name: str, banner: str, body: str) -> Callable[[Path], None]:
    return _text(name, f"%%MatrixMarket matrix {banner}\n{body}")


BAD_FILES = [
    # paths and the table
    BadFile("missing_file", "Kd", "nope.mtx", _nothing, ("Kd file 'nope.mtx'", "file not found")),
    BadFile("directory", "Kp", "sub", lambda t: (t / "sub").mkdir(),
            ("Kp file 'sub'", "cannot tell the format")),
    BadFile("directory_mtx", "Kp", "sub.mtx", lambda t: (t / "sub.mtx").mkdir(),
            ("Kp file 'sub.mtx'", "is a directory")),
    BadFile("unknown_table_key", "M", "M.mtx", _nothing,
            ("M file 'M.mtx'", "unknown key 'varible'", "allowed: file, format"),
            {"varible": "M"}),
    BadFile("unknown_format", "Kp", "Kp.mtx", _nothing,
            ("Kp file 'Kp.mtx'", "unknown format 'hb'"), {"format": "hb"}),
    BadFile("unknown_suffix", "Kp", "Kp.txt", _text("Kp.txt", "1,1,1,1,1.0\n"),
            ("Kp file 'Kp.txt'", "cannot tell the format", "suffix '.txt'")),
    BadFile("variable_on_mtx", "Kp", "Kp.mtx", _nothing,
            ("Kp file 'Kp.mtx'", "'variable' applies to 'mat' files only"), {"variable": "K"}),
    BadFile("symmetric_on_matrix_market", "Kp", "Kp.mtx", _nothing,
            ("Kp file 'Kp.mtx'", "'symmetric' applies to Abaqus files only"),
            {"symmetric": True}),
    BadFile("file_not_string", "Kp", "Kp.mtx", _nothing, ("Kp", "file must be a string"),
            {"file": 3}),
    # Matrix Market header, refused before the body is read
    BadFile("mm_complex", "Kp", "c.mtx", _mm("c.mtx", "coordinate complex general", "1 1 1\n"),
            ("Kp file 'c.mtx'", "field 'complex'", "must be real")),
    BadFile("mm_pattern", "Kp", "p.mtx", _mm("p.mtx", "coordinate pattern general", "1 1 1\n"),
            ("Kp file 'p.mtx'", "field 'pattern'", "no values")),
    BadFile("mm_hermitian", "Kp", "h.mtx", _mm("h.mtx", "coordinate real hermitian", "1 1 1\n"),
            ("Kp file 'h.mtx'", "hermitian")),
    BadFile("mm_vector", "Kp", "v.mtx", _text("v.mtx", "%%MatrixMarket vector coordinate real "
                                              "general\n1 1\n"),
            ("Kp file 'v.mtx'", "object 'vector'")),
    BadFile("mm_short_banner", "Kp", "b.mtx", _text("b.mtx", "%%MatrixMarket matrix\n1 1 1\n"),
            ("Kp file 'b.mtx'", "bad Matrix Market banner")),
    BadFile("mm_bad_size_line", "Kp", "s.mtx", _mm("s.mtx", "coordinate real general",
                                                    "% c\n12 twelve 3\n"),
            ("Kp file 's.mtx'", "bad Matrix Market size line 3")),
    BadFile("mm_no_size_line", "Kp", "n.mtx", _mm("n.mtx", "coordinate real general", "% c\n"),
            ("Kp file 'n.mtx'", "ends before its size line")),
    BadFile("mm_huge_dimension", "Kp", "d.mtx",
            _mm("d.mtx", "coordinate real general", f"{MAX_DIMENSION + 1} {MAX_DIMENSION + 1} 1\n"
                "1 1 1\n"),
            ("Kp file 'd.mtx'", "too large to read", f"(at most {MAX_DIMENSION:,} rows")),
    BadFile("mm_huge_entries", "Kp", "e.mtx",
            _mm("e.mtx", "coordinate real general", f"100000 100000 {MAX_ENTRIES + 1}\n1 1 1\n"),
            ("Kp file 'e.mtx'", "too large to read", f"(at most {MAX_ENTRIES:,})")),
    BadFile("mm_huge_array", "Kp", "a.mtx", _mm("a.mtx", "array real general", "10000 10000\n1\n"),
            ("Kp file 'a.mtx'", "too large to read", "100,000,000 stored entries")),
    # Matrix Market body
    BadFile("mm_truncated", "Kp", "t.mtx", _text("t.mtx", MM_HEADER + "12 12 3\n1 1 1\n"),
            ("Kp file 't.mtx'", "cannot read the Matrix Market body", "Truncated")),
    BadFile("mm_not_a_number", "Kp", "x.mtx", _text("x.mtx", MM_HEADER + "12 12 1\n1 1 abc\n"),
            ("Kp file 'x.mtx'", "cannot read the Matrix Market body")),
    BadFile("mm_nan", "Kp", "nan.mtx", _text("nan.mtx", MM_HEADER + "12 12 1\n3 4 nan\n"),
            ("Kp file 'nan.mtx'", "must be finite", "row 3, column 4")),
    BadFile("mm_inf_array", "Kp", "inf.mtx",
            _mm("inf.mtx", "array real general", "2 2\n1\n2\ninf\n4\n"),
            ("Kp file 'inf.mtx'", "must be finite")),
    BadFile("mm_not_square", "Kp", "r.mtx", _text("r.mtx", MM_HEADER + "12 11 1\n1 1 1\n"),
            ("Kp file 'r.mtx'", "must be square", "(12, 11)")),
    BadFile("mm_wrong_size", "Kd", "w.mtx", _text("w.mtx", MM_HEADER + "3 3 1\n1 1 1\n"),
            ("Kd file 'w.mtx'", "does not match M", "M file 'M.mtx'", "(12, 12)")),
    # MATLAB
    BadFile("mat_missing_variable", "Kd", "m.mat", _savemat("m.mat", K=np.eye(2), M=np.eye(2)),
            ("Kd file 'm.mat'", "no variable 'C'", "it holds: K, M"), {"variable": "C"}),
    BadFile("mat_v73", "Kd", "big.mat", _v73,
            ("Kd file 'big.mat'", "v7.3 .mat files are HDF5", "-v7")),
    BadFile("mat_corrupt", "Kd", "bad.mat", _text("bad.mat", b"\x00\x01garbage" * 20),
            ("Kd file 'bad.mat'", "not a readable .mat file")),
    BadFile("mat_char", "Kd", "c.mat", _savemat("c.mat", Kd="damping"),
            ("Kd file 'c.mat'", "variable 'Kd' is a MATLAB char")),
    BadFile("mat_complex", "Kp", "z.mat", _savemat("z.mat", Kp=np.eye(12) * (1 + 1j)),
            ("Kp file 'z.mat'", "must be real", "complex")),
    BadFile("mat_3d", "Kp", "t.mat", _savemat("t.mat", Kp=np.zeros((2, 2, 2))),
            ("Kp file 't.mat'", "2-D")),
    # NPZ
    BadFile("npz_missing_member", "Kp", "a.npz", _npz("a.npz", K=np.eye(2), C=np.eye(2)),
            ("Kp file 'a.npz'", "no array 'Kp'", "it holds: C, K")),
    BadFile("npz_object_array", "Kp", "o.npz", _npz_object,
            ("Kp file 'o.npz'", "array 'Kp' cannot be read")),
    BadFile("npz_not_zip", "Kp", "n.npz", _text("n.npz", "not a zip"),
            ("Kp file 'n.npz'", "not an NPZ archive")),
    BadFile("npz_inf", "Kp", "i.npz", _npz("i.npz", Kp=np.full((12, 12), np.inf)),
            ("Kp file 'i.npz'", "must be finite", "row 1, column 1")),
    # Abaqus
    BadFile("abaqus_text", "Kp", "k.mtx", _text("k.mtx", "1,1, 1,1, 2.0\n1,2, 1,1, x\n"),
            ("Kp file 'k.mtx'", "line 2", "is not a number")),
    BadFile("abaqus_fields", "Kp", "k.mtx", _text("k.mtx", "** c\n1,1, 1,1, 2.0\n1,2, 1, 3.0\n"),
            ("Kp file 'k.mtx'", "line 3", "4 fields")),
    BadFile("abaqus_float_node", "Kp", "k.mtx", _text("k.mtx", "1.5,1, 1,1, 2.0\n"),
            ("Kp file 'k.mtx'", "line 1", "must be integers")),
    BadFile("abaqus_dof_zero", "Kp", "k.mtx", _text("k.mtx", "1,0, 1,0, 2.0\n"),
            ("Kp file 'k.mtx'", "line 1", "dof numbers must be >= 1")),
    BadFile("abaqus_nan", "Kp", "k.mtx", _text("k.mtx", "1,1, 1,1, nan\n"),
            ("Kp file 'k.mtx'", "line 1", "must be finite")),
    BadFile("abaqus_empty", "Kp", "k.mtx", _text("k.mtx", "** nothing\n\n"),
            ("Kp file 'k.mtx'", "no matrix entries")),
    BadFile("abaqus_ambiguous", "Kp", "k.mtx",
            _text("k.mtx", "1,1, 2,1, 1.0\n2,1, 1,1, 1.0\n3,1, 1,1, 2.0\n"),
            ("Kp file 'k.mtx'", "ambiguous storage", "set symmetric")),
    BadFile("abaqus_unequal_pairs", "Kp", "k.mtx",
            _text("k.mtx", "1,1, 2,1, 1.0\n2,1, 1,1, 1.5\n"),
            ("Kp file 'k.mtx'", "symmetric = true", "differ"), {"symmetric": True}),
    BadFile("abaqus_wrong_size", "Kp", "k.mtx", _text("k.mtx", "1,1, 1,1, 1.0\n"),
            ("Kp file 'k.mtx'", "does not match M")),
]


@pytest.mark.parametrize("case", BAD_FILES, ids=lambda c: c.id)
def test_bad_matrix_file_is_a_model_error_naming_everything(case: BadFile, tmp_path: Path) -> None:
    path = case.system_file(tmp_path)
    with pytest.raises(ModelError) as info:
        load_system(path)
    message = str(info.value)
    assert message.startswith(f"{path}: "), message
    assert "\n" not in message
    for fragment in case.fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"


@pytest.mark.parametrize("case", BAD_FILES, ids=lambda c: c.id)
def test_bad_matrix_file_cli_exits_2_with_one_line(
    case: BadFile, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = case.system_file(tmp_path)
    code, out, err = run(capsys, "certify", path)
    assert code == 2 and out == ""
    assert_one_line_error(err, str(path), *case.fragments)


def test_header_checks_come_before_the_body(tmp_path: Path, monkeypatch) -> None:
    """A refused header never reaches scipy.io.mmread."""
    def boom(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("mmread called")

    monkeypatch.setattr(sio, "mmread", boom)
    for case in BAD_FILES:
        if case.id.startswith(("mm_complex", "mm_pattern", "mm_hermitian", "mm_huge")):
            sub = tmp_path / case.id
            sub.mkdir()
            with pytest.raises(ModelError):
                load_system(case.system_file(sub))


def test_table_without_file_key(tmp_path: Path) -> None:
    toml = _system_toml(tmp_path / "s.toml", M="{ variable = 'M' }", Kd="[[1.0]]", Kp="[[1.0]]")
    with pytest.raises(ModelError, match=r"s.toml: M must be a list of rows or a matrix-file "
                                         r"table \{ file = ... \}"):
        load_system(toml)


def test_matrix_files_are_never_written(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _write_chain_mm(tmp_path)
    sio.savemat(tmp_path / "chain.mat", {"Kd": CHAIN.Kd})
    (tmp_path / "job_STIF2.mtx").write_text(ABAQUS_STIF, encoding="utf-8")
    toml = _chain_toml(tmp_path, Kd=_ref("chain.mat"))

    def snapshot() -> dict[str, tuple[bytes, int]]:
        return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in tmp_path.iterdir()}

    before = snapshot()
    load_system(toml)
    read_matrix_file(tmp_path / "job_STIF2.mtx")
    assert run(capsys, "certify", toml)[0] == 0
    assert snapshot() == before


def test_abaqus_equation_numbers_and_node_dofs_do_not_mix(tmp_path: Path) -> None:
    (tmp_path / "K.mtx").write_text(ABAQUS_STIF, encoding="utf-8")
    (tmp_path / "E.mtx").write_text("1, 1, 2.0\n5, 5, 1.0\n", encoding="utf-8")
    toml = _system_toml(tmp_path / "s.toml", M=_ref("E.mtx"), Kd=_ref("E.mtx"), Kp=_ref("K.mtx"))
    with pytest.raises(ModelError, match=r"s\.toml: M file 'E\.mtx': Abaqus lines 'row, column, "
                                         r"value' .* cannot be combined with node/dof lines"):
        load_system(toml)


def test_npy_header_size_is_checked_before_the_data(tmp_path: Path) -> None:
    """A member whose .npy header declares 4e8 entries is refused; its data are never read."""
    import io
    import zipfile

    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (20000, 20000)})
    with zipfile.ZipFile(tmp_path / "big.npz", "w") as archive:
        archive.writestr("Kp.npy", header.getvalue())  # no data at all
    _write_chain_mm(tmp_path)
    toml = _chain_toml(tmp_path, Kp=_ref("big.npz"))
    with pytest.raises(ModelError, match=r"Kp file 'big\.npz': array 'Kp' is too large to read: "
                                         r"400,000,000 stored entries"):
        load_system(toml)


def test_abaqus_line_count_is_capped(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """More lines than MAX_ENTRIES (plus 1000 for comments) are refused before parsing."""
    from asymdesign.files import matrices

    monkeypatch.setattr(matrices, "MAX_ENTRIES", 2)
    (tmp_path / "K.mtx").write_text("1,1, 1,1, 1.0\n" * 1003, encoding="utf-8")
    with pytest.raises(ModelError, match="too large to read: 1,003 lines"):
        read_matrix_file(tmp_path / "K.mtx")
