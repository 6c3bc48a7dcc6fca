"""The ``asymdesign`` command: exit codes, table and JSON output, one-line errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import asymdesign
import asymdesign.cli as cli
from asymdesign import exact, files
from asymdesign.cli import main
from asymdesign.io import save_system
from asymdesign.system import System
from helpers.cli import assert_one_line_error, run, strict_json, subprocess_env
from helpers.paths import EXAMPLES
from helpers.system_files import BAD_INPUTS, BadInput

TWO_DOF = EXAMPLES / "two_dof.toml"  # certified by damping_weighted only
FLUTTER = EXAMPLES / "two_dof_flutter.toml"  # unstable
GRASP = EXAMPLES / "grasp3.toml"  # certified by damping_weighted only

JSON_KEYS = {"n", "criteria", "proofs", "best", "exact", "method", "certified"}
CERT_KEYS = {
    "method", "alpha", "beta", "gamma", "gamma_d", "margin", "ratio", "certified", "applicable",
    "inconclusive", "admissible_scale", "tolerance", "reason", "proof", "refuted", "delta",
}


# ------------------------------------------------------------------------------ invalid input
@pytest.mark.parametrize("case", BAD_INPUTS, ids=lambda c: c.id)
@pytest.mark.parametrize("as_json", [False, True], ids=["table", "json"])
def test_bad_input_exits_2_with_one_line(
    case: BadInput, as_json: bool, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = case.write(tmp_path)
    flags = ["--json"] if as_json else []
    code, out, err = run(capsys, "certify", path, *flags)
    assert code == 2
    assert out == ""
    assert_one_line_error(err, str(path), *case.fragments)


def test_os_error_from_loading_exits_2(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def fail(path: Any) -> System:
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(files, "load_system", fail)  # the handler imports it when run
    code, out, err = run(capsys, "certify", TWO_DOF)
    assert code == 2 and out == ""
    assert_one_line_error(err, "Permission denied")


def test_multiline_messages_are_joined(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def fail(path: Any) -> System:
        raise asymdesign.ModelError("first line\nsecond line")

    monkeypatch.setattr(files, "load_system", fail)  # the handler imports it when run
    code, _, err = run(capsys, "certify", TWO_DOF)
    assert code == 2
    assert err == "asymdesign: error: first line second line\n"


def test_unexpected_exceptions_propagate(monkeypatch: pytest.MonkeyPatch) -> None:
    def boom(*args: Any, **kwargs: Any) -> None:
        raise RuntimeError("a bug")

    monkeypatch.setattr(exact, "compare", boom)
    with pytest.raises(RuntimeError, match="a bug"):
        main(["certify", str(TWO_DOF)])


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["frobnicate"],
        ["certify"],
        ["certify", "x.toml", "--method", "exact"],
        ["certify", "x.toml", "--rtol", "abc"],
        ["certify", "x.toml", "--rtol", "-1e-3"],
        ["certify", "x.toml", "--rtol", "nan"],
        ["certify", "x.toml", "--bogus"],
    ],
)
def test_usage_errors_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert "usage: asymdesign" in err
    assert "Traceback" not in err


# ------------------------------------------------------------------------------ good input
def test_certified_system_exits_0_with_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "certify", TWO_DOF)
    assert (code, err) == (0, "")
    lines = out.splitlines()
    header = next(line for line in lines if line.startswith("criterion"))
    for column in ("alpha", "beta", "gamma", "gamma_d", "ratio", "margin", "adm. scale", "verdict"):
        assert column in header
    shapiro = next(line for line in lines if line.startswith("shapiro"))
    weighted = next(line for line in lines if line.startswith("damping_weighted"))
    assert shapiro.endswith("not certified")
    assert weighted.endswith(" certified") and not weighted.endswith("not certified")
    assert "damping_weighted *" in weighted  # the selected ("best") criterion is marked
    assert header.index("verdict") == shapiro.index("not certified")  # aligned columns
    exact = next(line for line in lines if line.startswith("exact:"))
    assert "spectral abscissa -0.0899" in exact and exact.endswith("-> stable")
    assert "method best (damping_weighted): certified" in out


def test_uncertified_unstable_system_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "certify", FLUTTER)
    assert (code, err) == (1, "")
    lines = out.splitlines()
    assert next(li for li in lines if li.startswith("exact:")).endswith("-> not stable")
    for method in ("shapiro", "damping_weighted", "lyapunov"):
        assert next(li for li in lines if li.startswith(method)).endswith("not certified")
    # the enclosure proves the instability, so "best" reports it
    assert "method best (enclosure): not certified -- " in out and "proved unstable" in out


@pytest.mark.parametrize(
    ("path", "method", "expected"),
    [
        (TWO_DOF, "best", 0),
        (TWO_DOF, "damping_weighted", 0),
        (TWO_DOF, "shapiro", 1),
        (GRASP, "best", 0),
        (GRASP, "shapiro", 1),
        (FLUTTER, "damping_weighted", 1),
        (FLUTTER, "shapiro", 1),
    ],
)
def test_exit_code_follows_selected_method(
    path: Path, method: str, expected: int, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = run(capsys, "certify", path, "--method", method, "--json")
    assert code == expected
    data = strict_json(out)
    assert data["method"] == method
    assert data["certified"] is (expected == 0)
    chosen = data["best"] if method == "best" else data["criteria"][method]
    assert chosen["certified"] is data["certified"]


def test_json_output_has_documented_keys(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "certify", GRASP, "--json")
    assert (code, err) == (0, "")
    data = strict_json(out)  # the whole of stdout is exactly one JSON object
    assert set(data) == JSON_KEYS
    assert data["n"] == 3
    assert set(data["criteria"]) == {"shapiro", "damping_weighted"}
    assert set(data["proofs"]) == {"lyapunov", "enclosure"}
    for cert in (*data["criteria"].values(), *data["proofs"].values(), data["best"]):
        assert set(cert) == CERT_KEYS
    assert data["proofs"]["lyapunov"]["proof"]["certified"] is True
    assert data["best"]["method"] == "damping_weighted"
    assert data["best"] == data["criteria"]["damping_weighted"]
    assert set(data["exact"]) == {"spectral_abscissa", "stable"}
    assert data["exact"]["stable"] is True
    assert data["exact"]["spectral_abscissa"] == pytest.approx(-20.7717, abs=1e-3)
    assert data["criteria"]["shapiro"]["ratio"] > 1 > data["criteria"]["damping_weighted"]["ratio"]


def test_json_maps_infinite_admissible_scale(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    path = tmp_path / "symmetric.json"
    save_system(System(np.eye(2), np.eye(2), [[2.0, 1.0], [1.0, 3.0]]), path)  # Ka = 0
    code, out, _ = run(capsys, "certify", path, "--json")
    assert code == 0
    data = strict_json(out)
    assert data["best"]["admissible_scale"] == "inf"
    assert data["best"]["ratio"] == 0.0


def test_not_applicable_criterion(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "indefinite_ks.toml"
    save_system(System(np.eye(2), np.eye(2), [[1.0, 0.0], [0.0, -1.0]]), path)  # saddle: unstable
    code, out, _ = run(capsys, "certify", path)
    assert code == 1
    assert next(li for li in out.splitlines() if li.startswith("shapiro")).endswith(
        "not applicable"
    )
    code, out, _ = run(capsys, "certify", path, "--json")
    data = strict_json(out)
    for method in ("shapiro", "damping_weighted"):
        assert data["criteria"][method]["applicable"] is False
        assert data["criteria"][method]["margin"] == "-inf"
    assert data["best"]["method"] == "enclosure" and data["best"]["refuted"] is True
    assert data["exact"]["stable"] is False


def test_rtol_is_passed_through(capsys: pytest.CaptureFixture[str]) -> None:
    # damping_weighted ratio 0.778: certified with the default band, inconclusive with a 50% band
    dw = ("--method", "damping_weighted")
    code, out, _ = run(capsys, "certify", TWO_DOF, "--json", "--rtol", "0.5", *dw)
    assert code == 1
    data = strict_json(out)
    assert data["certified"] is False
    assert data["criteria"]["damping_weighted"]["inconclusive"] is True
    assert data["criteria"]["damping_weighted"]["tolerance"] >= 0.5
    code, out, _ = run(capsys, "certify", TWO_DOF, "--rtol", "0.5", *dw)
    assert code == 1
    assert "inconclusive" in out
    code, _, _ = run(capsys, "certify", TWO_DOF, "--rtol", "1e-6", *dw)
    assert code == 0
    # "best" then falls back on the Lyapunov proof, whose rounding share is far below 50 %
    code, out, _ = run(capsys, "certify", TWO_DOF, "--json", "--rtol", "0.5")
    assert code == 0 and strict_json(out)["best"]["method"] == "lyapunov"


def test_formats_give_identical_results(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    rng = np.random.default_rng(7)
    A = rng.standard_normal((4, 4))
    M = A @ A.T + 4 * np.eye(4)
    B = rng.standard_normal((4, 4))
    Kd = B @ B.T + 4 * np.eye(4)
    C = rng.standard_normal((4, 4))
    Kp = C @ C.T + 8 * np.eye(4) + 0.5 * (C - C.T)
    system = System(M, Kd, Kp, name="random4")
    outputs = {}
    for suffix in (".toml", ".json", ".npz"):
        path = tmp_path / f"random4{suffix}"
        save_system(system, path)
        code, out, err = run(capsys, "certify", path, "--json")
        assert err == ""
        outputs[suffix] = (code, strict_json(out))
    assert outputs[".toml"] == outputs[".json"] == outputs[".npz"]
    # the tables differ only in the file name on the first line
    tables = {}
    for suffix in (".toml", ".json", ".npz"):
        code, out, _ = run(capsys, "certify", tmp_path / f"random4{suffix}")
        assert code == outputs[suffix][0]
        tables[suffix] = out.splitlines()[1:]
    assert tables[".toml"] == tables[".json"] == tables[".npz"]


def test_example_toml_and_json_give_identical_output(capsys: pytest.CaptureFixture[str]) -> None:
    _, a, _ = run(capsys, "certify", EXAMPLES / "two_dof.toml", "--json")
    _, b, _ = run(capsys, "certify", EXAMPLES / "two_dof.json", "--json")
    assert a == b


# ------------------------------------------------------------------------------ other commands
def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--version")
    assert code == 0
    assert out.strip() == f"asymdesign {asymdesign.__version__}"


def test_demo(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "demo")
    assert (code, err) == (0, "")
    assert "two_dof" in out and "grasp3" in out
    proved = [line.split() for line in out.splitlines() if "lyapunov (proved)" in line]
    assert len(proved) == 2  # the interval proof of both built-in families
    for row in proved:  # proved fraction of the exact boundary: 0.99 or better, never above 1
        assert 0.99 <= float(row[3]) <= 1.0, row


# ------------------------------------------------------------------------------ real processes
def _python_m(*argv: Any) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "asymdesign", *map(str, argv)],
        capture_output=True, text=True, env=subprocess_env(), timeout=120, check=False,
    )


def test_subprocess_bad_input_has_no_traceback(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("M = [[1.0, 0.0], [0.0, 1.0]]\nKd = [[1.0, 0.0], [0.0, -1.0]]\n"
                   "Kp = [[1.0, 0.0], [0.0, 1.0]]\n", encoding="utf-8")
    proc = _python_m("certify", bad)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert_one_line_error(proc.stderr, "Kd is not positive semidefinite")

    corrupt = tmp_path / "bad.npz"
    corrupt.write_bytes(b"PK\x03\x04 definitely not a zip archive")
    proc = _python_m("certify", corrupt, "--json")
    assert proc.returncode == 2 and proc.stdout == ""
    assert_one_line_error(proc.stderr, "NPZ")


def test_subprocess_exit_codes_and_json() -> None:
    proc = _python_m("certify", TWO_DOF, "--json")
    assert proc.returncode == 0, proc.stderr
    assert strict_json(proc.stdout)["certified"] is True
    proc = _python_m("certify", FLUTTER)
    assert proc.returncode == 1, proc.stderr
    assert "not stable" in proc.stdout
    proc = _python_m("--version")
    assert proc.returncode == 0 and proc.stdout.startswith("asymdesign ")


def test_subprocess_broken_pipe_is_quiet() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "asymdesign", "demo"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=subprocess_env(),
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader goes away before the demo writes anything
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=120) == cli.EXIT_BROKEN_PIPE
    assert "Traceback" not in err and "BrokenPipeError" not in err


def test_certify_skips_the_dense_exact_reference_above_its_size_limit(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """A large model (a finite-element file) is certified without the dense QZ reference."""
    import asymdesign.exact as exact

    monkeypatch.setattr(exact, "COMPARE_EXACT_MAX_N", 2)
    code, out, err = run(capsys, "certify", GRASP)  # n = 3 > 2
    assert (code, err) == (0, "")
    assert "exact: not computed (n = 3 > COMPARE_EXACT_MAX_N" in out
    code, out, _ = run(capsys, "certify", GRASP, "--json")
    data = strict_json(out)
    assert data["exact"]["stable"] is None and data["best"]["certified"] is True
