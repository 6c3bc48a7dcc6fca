"""The files layer (asymdesign.files): one range syntax, key locations, load-time compilation."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from asymdesign.design.study import load_design_study
from asymdesign.errors import ModelError
from asymdesign.files import Located, load_file, parse_range, parse_range_option, read_table
from asymdesign.study import load_study_file
from asymdesign.sweep import load_sweep_study
from asymdesign.symbolic.study import load_derive_study, load_study

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

SWEEP = """\
[parameters]
s = {}
[system]
M = [[1, 0], [0, 2]]
Kd = [["2/5", "1/10"], ["1/10", "3/10"]]
Kp = [[3, "s - 1/2"], ["-s - 1/2", 2]]
[sweep]
"""

STUDY = """\
[parameters]
s = { RANGE, value = 0.25 }
[system]
M = [[1, 0], [0, 2]]
Kd = [["2/5", "1/10"], ["1/10", "3/10"]]
Kp = [[3, "s - 1/2"], ["-s - 1/2", 2]]
[[analysis]]
type = "loci"
"""


def _write(tmp_path: Path, text: str, name: str = "f.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ---------------------------------------------------------------------------------- ranges
def test_sweep_range_canonical_and_deprecated_spellings_agree(tmp_path: Path) -> None:
    new = _write(tmp_path, SWEEP + 's = { min = 0, max = "pi", num = 7 }\n', "new.toml")
    old = _write(tmp_path, SWEEP + 's = { start = 0, stop = "pi", num = 7 }\n', "old.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        axis = load_sweep_study(new).grid["s"]
    with pytest.warns(FutureWarning, match="start and stop are deprecated"):
        old_axis = load_sweep_study(old).grid["s"]
    assert np.array_equal(axis, old_axis)
    assert np.array_equal(axis, np.linspace(0.0, np.pi, 7))


def test_sweep_range_may_run_downwards(tmp_path: Path) -> None:
    path = _write(tmp_path, SWEEP + "s = { min = 1, max = 0, num = 3 }\n")
    assert load_sweep_study(path).grid["s"].tolist() == [1.0, 0.5, 0.0]


def test_study_parameter_accepts_deprecated_range_keys(tmp_path: Path) -> None:
    new = _write(tmp_path, STUDY.replace("RANGE", "min = 0, max = 2, num = 5"), "new.toml")
    old = _write(tmp_path, STUDY.replace("RANGE", "start = 0, stop = 2, num = 5"), "old.toml")
    with pytest.warns(FutureWarning):
        p_old = load_study_file(old).parameters["s"]
    p_new = load_study_file(new).parameters["s"]
    assert (p_old.min, p_old.max, p_old.num) == (p_new.min, p_new.max, p_new.num) == (0, 2, 5)
    assert np.array_equal(p_old.axis(), p_new.axis())


def test_mixed_range_spellings_are_refused(tmp_path: Path) -> None:
    path = _write(tmp_path, SWEEP + "s = { min = 0, start = 0, max = 1, num = 3 }\n")
    with pytest.raises(ModelError, match=r"sweep\.s\.start: give min, not both"):
        load_sweep_study(path)


@pytest.mark.parametrize("name", sorted(p.name for p in EXAMPLES.glob("*.toml")))
def test_examples_use_the_canonical_range_syntax(name: str) -> None:
    assert "start =" not in (EXAMPLES / name).read_text(encoding="utf-8")


def test_grid_option_is_the_same_range() -> None:
    name, rng = parse_range_option("s=0:2:5", ["s", "d"])
    loc = Located("s = { min = 0, max = 2, num = 5 }\n")
    same = parse_range(loc, {"min": 0, "max": 2, "num": 5}, "sweep.s", "s", None)
    assert name == "s" and same is not None and np.array_equal(rng.axis(), same.axis())
    assert parse_range_option("d=0.5", ["s", "d"])[1].axis().tolist() == [0.5]
    with pytest.raises(ModelError, match="NUM must be a positive integer"):
        parse_range_option("s=0:1:0", ["s"])


def test_range_errors_name_key_and_line() -> None:
    loc = Located("x = 1\ns = { min = 0, max = 1, num = 0 }\n")
    with pytest.raises(ModelError, match=r"^sweep\.s\.num \(line 2\): .*positive integer"):
        parse_range(loc, {"min": 0, "max": 1, "num": 0}, "sweep.s", "s", None)
    with pytest.raises(ModelError, match=r"^p\.s\.min \(line 2\): is an empty range"):
        parse_range(loc, {"min": 2, "max": 1}, "p.s", "s", None, default_num=3)
    assert parse_range(loc, {"unit": "m"}, "p.s", "s", None, default_num=3) is None


# ------------------------------------------------------------------------------ locations
def test_located_blocks() -> None:
    text = ('name = "x"\n[[analysis]]\ntype = "a"\nrtol = 1\n[[analysis]]\ntype = "b"\n'
            'rtol = 2\n[other]\nrtol = 3\n')
    loc = Located(text)
    assert loc.header_line("analysis", 1) == 5
    assert loc.block("analysis", 1).line("rtol", "analysis") == 7
    assert loc.block("analysis", 0).line("rtol", "analysis") == 4
    assert loc.block_line("analysis", 1, "rtol") == 7
    assert loc.block_line("analysis", 1, "missing") == 5
    assert loc.line("rtol", "other") == 9


def test_load_file_prefixes_the_file(tmp_path: Path) -> None:
    path = _write(tmp_path, "a = 1\n")

    def build(loc: Located, data: dict) -> None:
        raise loc.error("a", "bad", "a")

    with pytest.raises(ModelError, match=r"f\.toml: a \(line 1\): bad$"):
        load_file(path, build)
    assert read_table(path)[0] == {"a": 1}
    with pytest.warns(DeprecationWarning, match="load_file"):
        assert load_study(path, lambda loc, data: data) == {"a": 1}


# --------------------------------------------------------------------- load-time compilation
DESIGN = """\
[parameters]
s = {}
[system]
M = [[1, 0], [0, 1]]
Kd = [["1/2", 0], [0, 1]]
Kp = [[2, "s"], ["-s", 1]]
[design]
problem = "max_parameter"
objective = "OBJ"
"""


@pytest.mark.parametrize(("objective", "message"), [("s**2", "must be linear"),
                                                    ("1", "does not depend")])
def test_design_objective_is_compiled_when_the_file_loads(tmp_path: Path, objective: str,
                                                          message: str) -> None:
    path = _write(tmp_path, DESIGN.replace("OBJ", objective))
    with pytest.raises(ModelError, match=rf"f\.toml: design\.objective .*{message}"):
        load_design_study(path)
    study = load_design_study(_write(tmp_path, DESIGN.replace("OBJ", "2*s + 1"), "ok.toml"))
    assert study.program is not None and study.program.c.tolist() == [2.0]
    assert study.program.const == 1.0


def test_study_design_objective_is_compiled_when_the_study_loads(tmp_path: Path) -> None:
    text = STUDY.replace("RANGE", "min = 0, max = 2, num = 5").replace(
        'type = "loci"', 'type = "design"\nproblem = "max_parameter"\nobjective = "s**2"')
    with pytest.raises(ModelError, match=r"analysis\[0\]\.objective must be linear"):
        load_study_file(_write(tmp_path, text))


def test_derive_and_sweep_read_the_same_file_each_its_own_section() -> None:
    derive = load_derive_study(EXAMPLES / "sweep_two_dof.toml")
    sweep = load_sweep_study(EXAMPLES / "sweep_two_dof.toml")
    assert derive.system.params == sweep.system.params


def test_system_errors_name_the_matrix_line(tmp_path: Path) -> None:
    path = _write(tmp_path, SWEEP.replace('M = [[1, 0], [0, 2]]', 'M = [[1, 1], [0, 2]]'))
    with pytest.raises(ModelError, match=r"system\.M \(line 4\): M "):
        load_sweep_study(path)


def test_cli_shows_the_deprecated_range_as_one_warning_line(tmp_path: Path, capsys) -> None:
    """The command line shows the file-format deprecation as ``asymdesign: warning: ...`` (one
    line, no library source location) and goes on."""
    from asymdesign.cli import main

    old = _write(tmp_path, SWEEP + 's = { start = 0, stop = "pi", num = 3 }\n', "old.toml")
    assert main(["sweep", str(old)]) == 0
    err = capsys.readouterr().err
    assert err.splitlines() == ["asymdesign: warning: sweep.s: the range keys start and stop are "
                                "deprecated; write { min = ..., max = ..., num = ... }"]
