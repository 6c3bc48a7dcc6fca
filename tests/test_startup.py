"""Start-up cost (issue 18): ``asymdesign --version`` and ``--help`` import no numerical package;
``import asymdesign`` binds its public names on first use, with the deferred registrations
(:mod:`asymdesign.deferred`) made whichever module is imported first.

Each check runs a fresh interpreter and reads its ``sys.modules``: a module list, not a timing.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import asymdesign
from helpers.cli import subprocess_env

#: Packages that ``asymdesign --version`` and ``asymdesign --help`` must not import.
HEAVY = ("numpy", "scipy", "sympy", "cvxpy", "clarabel", "casadi", "matplotlib", "flint",
         "tqdm")


def fresh_python(code: str) -> dict:
    """Run ``code`` in a new interpreter (this checkout's ``src`` first); it prints one JSON
    object as its last line, returned here."""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=subprocess_env(), timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.splitlines()[-1])


def loaded_after(statement: str) -> dict:
    """``statement`` run in a new interpreter: the heavy packages it imported and its own
    output (the exit code of ``main``, if it calls it)."""
    return fresh_python(
        "import contextlib, io, json, sys\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out):\n"
        f"    result = {statement}\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & set(" + repr(HEAVY) + "))\n"
        "print(json.dumps({'heavy': heavy, 'result': result, 'out': out.getvalue()}))\n")


@pytest.mark.parametrize("argv", [["--version"], ["--help"]])
def test_version_and_help_import_no_numerical_package(argv: list[str]) -> None:
    got = loaded_after(f"__import__('asymdesign.cli', fromlist=['main']).main({argv!r})")
    assert got["heavy"] == [], got["heavy"]
    assert got["result"] == 0
    if argv == ["--version"]:
        assert got["out"] == f"asymdesign {asymdesign.__version__}\n"
    else:
        assert "certify" in got["out"] and "study" in got["out"]


def test_import_asymdesign_is_cheap_and_the_first_public_name_loads_them_all() -> None:
    got = loaded_after("None")
    assert got["heavy"] == []
    got = fresh_python(
        "import json, sys\n"
        "import asymdesign as ad\n"
        "before = 'numpy' in sys.modules\n"
        "missing = [n for n in ad.__all__ if getattr(ad, n, None) is None]\n"
        "print(json.dumps({'before': before, 'missing': missing, 'dir': sorted(dir(ad)),\n"
        "                  'methods': list(ad.criteria.all_names())}))\n")
    assert got["before"] is False
    assert got["missing"] == []
    assert set(asymdesign.__all__) <= set(got["dir"])
    assert got["methods"][:2] == ["shapiro", "damping_weighted"]
    assert {"lyapunov", "enclosure"} <= set(got["methods"])


@pytest.mark.parametrize("module", ["asymdesign.criteria", "asymdesign.proofs",
                                    "asymdesign.report", "asymdesign.cli"])
def test_proofs_and_printers_are_registered_whichever_module_comes_first(module: str) -> None:
    """The proofs register with the criteria registry on its first read, in their order
    (the cheaper ``lyapunov`` first), and a certificate finds its HTML printer."""
    got = fresh_python(
        f"import json, {module}\n"
        "from asymdesign.criteria import certify, proof_names\n"
        "from asymdesign.system import System\n"
        "s = System([[1, 0], [0, 2]], [[0.4, 0.1], [0.1, 0.3]], [[3, 0], [-1, 2]])\n"
        "cert = certify(s, 'lyapunov')\n"
        "print(json.dumps({'proofs': list(proof_names()), 'verdict': cert.verdict,\n"
        "                  'html': cert._repr_html_().startswith('<')}))\n")
    from asymdesign.criteria import certify
    from asymdesign.system import System

    assert got["proofs"][:2] == ["lyapunov", "enclosure"]
    here = certify(System([[1, 0], [0, 2]], [[0.4, 0.1], [0.1, 0.3]], [[3, 0], [-1, 2]]),
                   "lyapunov")
    assert got["verdict"] == here.verdict
    assert got["html"] is True


def test_unknown_names_raise_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        asymdesign.not_a_name  # noqa: B018
    assert asymdesign.certify is asymdesign.criteria.certify


def test_method_choices_are_read_live() -> None:
    from asymdesign.cli.common import METHOD_CHOICES
    from asymdesign.criteria import BEST, all_names

    assert tuple(METHOD_CHOICES) == (BEST, *all_names())
    assert "lyapunov" in METHOD_CHOICES and "nope" not in METHOD_CHOICES
    assert METHOD_CHOICES == (BEST, *all_names()) and len(METHOD_CHOICES) == 1 + len(all_names())


def test_public_sweep_wins_over_the_submodule_imported_first() -> None:
    """``asymdesign.sweep`` is the function even when ``asymdesign.sweep`` (the module) was
    imported before any public name (the import system binds a submodule to its parent)."""
    got = fresh_python(
        "import json, sys\n"
        "from asymdesign.sweep import load_sweep_study\n"
        "import asymdesign as ad\n"
        "module = sys.modules['asymdesign.sweep']\n"
        "print(json.dumps({'function': ad.sweep is module.sweep,\n"
        "                  'loader': load_sweep_study is module.load_sweep_study}))\n")
    assert got == {"function": True, "loader": True}
    from asymdesign.sweep import sweep

    assert asymdesign.sweep is sweep
