"""The import graph: private names stay private, no ``importlib``, lower layers never import higher.

Every module under ``src/asymdesign`` is parsed with :mod:`ast` (nothing is imported) and every
import in it is checked, including imports inside functions and under ``TYPE_CHECKING``:

(a) no import of another module's private name (``from .x import _y``), and no private attribute
    of an imported module (``x._y``, ``getattr(x, "_y")``, ``monkeypatch.setattr(x, "_y", ...)``);
(b) no ``importlib`` and no ``__import__``;
(c) no import from a lower layer of :data:`LAYERS` to a higher one.

The test modules (everything under ``tests/``) import no other test module (shared helpers live
in the ``tests/helpers`` package, made importable by ``tests/conftest.py``) and no private name of
``asymdesign``.

A name is private when it starts with one underscore (dunders such as ``__version__`` and the
IPython display hooks ``_repr_*_`` are not). A module whose own name starts with an underscore
(``_scan.py``) is package-internal: ``src`` may import public names from it.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

#: The layers, lowest first. A module may import from its own layer and from lower ones. The key
#: of a module is its first component under ``asymdesign`` (``asymdesign.symbolic.derive`` ->
#: ``symbolic``); ``__init__`` is the top-level package ``asymdesign`` itself; a module listed
#: by its dotted name (``symbolic.latex``) is placed by that entry. The facades that keep old
#: import paths working (``study``, ``symbolic.latex``) re-export higher layers and sit at the
#: top. A module missing from the table is a violation too.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "scaling", "rigorous", "doubledouble", "scan", "display", "version",
     "deprecation", "threads", "deferred", "data"),
    ("system", "sparse", "spectrum", "files", "io"),
    ("criteria",),
    ("exact", "batch", "stacked", "rational", "proofs"),
    ("symbolic", "plot", "examples"),
    ("sweep", "design"),
    ("grasp", "rotor"),
    ("report", "html"),
    ("studies",),
    # the command, the package and the facades that keep old import paths working
    ("cli", "__init__", "_api", "__main__", "study", "symbolic.latex"),
)

PACKAGE = "asymdesign"
ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / PACKAGE
TESTS = ROOT / "tests"
#: The package of shared test helpers: test modules may import it (and it imports no test module).
HELPERS = "helpers"

LAYER_OF: dict[str, int] = {key: level for level, keys in enumerate(LAYERS) for key in keys}
ATTRIBUTE_FUNCTIONS = {"getattr", "setattr", "delattr", "hasattr"}


@dataclass(frozen=True)
class Violation:
    """One rule broken at one place."""

    path: Path
    line: int
    rule: str
    text: str

    def __str__(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}: [{self.rule}] {self.text}"


def is_private(name: str) -> bool:
    """A single-underscore name (not a dunder, not an IPython ``_repr_*_`` hook)."""
    if name.startswith("__") and name.endswith("__"):
        return False
    if name.startswith("_repr_") and name.endswith("_"):
        return False
    return name.startswith("_")


def module_name(path: Path, root: Path, prefix: str) -> str:
    """Dotted name of the module in ``path`` (``__init__.py`` is its package)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join([prefix, *parts]) if prefix else ".".join(parts)


def src_modules() -> dict[str, Path]:
    """Every module of the package: dotted name -> file."""
    return {module_name(p, SRC, PACKAGE): p for p in sorted(SRC.rglob("*.py"))}


MODULES = src_modules()


def layer_key(module: str) -> str:
    """``asymdesign.symbolic.derive`` -> ``symbolic``; the package itself -> ``__init__``; a
    module listed by its dotted name (a facade, ``symbolic.latex``) -> that name."""
    parts = module.split(".")
    if len(parts) > 2 and ".".join(parts[1:3]) in LAYER_OF:
        return ".".join(parts[1:3])
    return parts[1] if len(parts) > 1 else "__init__"


def imports_upward(current: str, module: str) -> bool:
    """True when ``current`` importing ``module`` goes from a lower layer to a higher one."""
    own, other = layer_key(current), layer_key(module)
    return own in LAYER_OF and other in LAYER_OF and LAYER_OF[other] > LAYER_OF[own]


def resolve_from(node: ast.ImportFrom, current: str, is_package: bool) -> str:
    """The absolute module a ``from ... import`` reads from."""
    if not node.level:
        return node.module or ""
    base = current.split(".")
    if not is_package:
        base = base[:-1]
    if node.level > 1:
        base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, node.module] if node.module else base)


class ImportScan(ast.NodeVisitor):
    """Collects the imports of one file and the private attributes read from imported modules."""

    def __init__(self, path: Path, current: str, is_package: bool, known: set[str]):
        self.path, self.current, self.is_package, self.known = path, current, is_package, known
        self.imports: list[tuple[int, str, str | None]] = []  # (line, module, imported name)
        self.private: list[Violation] = []
        self.dynamic: list[Violation] = []
        self.aliases: dict[str, str] = {}  # local name -> module it is bound to

    # ------------------------------------------------------------------ imports
    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            self.imports.append((node.lineno, alias.name, None))
            if alias.asname:
                self.aliases[alias.asname] = alias.name
            else:
                top = alias.name.split(".")[0]
                self.aliases[top] = top
            if alias.name.split(".")[0] == "importlib":
                self.dynamic.append(Violation(self.path, node.lineno, "importlib",
                                              f"import {alias.name}"))

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        source = resolve_from(node, self.current, self.is_package)
        if source.split(".")[0] == "importlib":
            self.dynamic.append(Violation(self.path, node.lineno, "importlib",
                                          f"from {source} import ..."))
        for alias in node.names:
            full = f"{source}.{alias.name}" if source else alias.name
            if full in self.known:  # a submodule
                self.imports.append((node.lineno, full, None))
                self.aliases[alias.asname or alias.name] = full
                continue
            self.imports.append((node.lineno, source, alias.name))

    # ------------------------------------------------------------------ uses
    def dotted_module(self, node: ast.expr) -> str | None:
        """The module an expression such as ``ad.criteria`` denotes, or None."""
        if isinstance(node, ast.Name):
            return self.aliases.get(node.id)
        if isinstance(node, ast.Attribute):
            base = self.dotted_module(node.value)
            if base is not None and f"{base}.{node.attr}" in self.known:
                return f"{base}.{node.attr}"
        return None

    def visit_Attribute(self, node: ast.Attribute) -> None:
        base = self.dotted_module(node.value)
        if base is not None and base.split(".")[0] == PACKAGE and is_private(node.attr):
            self.private.append(Violation(self.path, node.lineno, "private",
                                          f"{ast.unparse(node)} reads a private name of {base}"))
        if base is not None and base.split(".")[0] == "importlib":
            self.dynamic.append(Violation(self.path, node.lineno, "importlib", ast.unparse(node)))
        self.generic_visit(node)

    def visit_Name(self, node: ast.Name) -> None:
        if node.id == "__import__":
            self.dynamic.append(Violation(self.path, node.lineno, "importlib", "__import__"))

    def visit_Call(self, node: ast.Call) -> None:
        func = node.func
        name = func.id if isinstance(func, ast.Name) else getattr(func, "attr", None)
        if name in ATTRIBUTE_FUNCTIONS and node.args:
            target = node.args[0]
            attr = node.args[1] if len(node.args) > 1 else None
            base = self.dotted_module(target)
            if (base is not None and base.split(".")[0] == PACKAGE
                    and isinstance(attr, ast.Constant) and isinstance(attr.value, str)
                    and is_private(attr.value)):
                self.private.append(Violation(self.path, node.lineno, "private",
                                              f"{name}({base}, {attr.value!r})"))
            if (isinstance(target, ast.Constant) and isinstance(target.value, str)
                    and target.value.split(".")[0] == PACKAGE
                    and any(is_private(p) for p in target.value.split(".")[1:])):
                self.private.append(Violation(self.path, node.lineno, "private",
                                              f"{name}({target.value!r}, ...)"))
        self.generic_visit(node)


def scan(path: Path, current: str, known: set[str]) -> ImportScan:
    visitor = ImportScan(path, current, path.name == "__init__.py", known)
    visitor.visit(ast.parse(path.read_text(encoding="utf-8"), filename=str(path)))
    return visitor


def violations_in_src() -> list[Violation]:
    """Rules (a), (b) and (c) over every module of the package."""
    known = set(MODULES)
    out: list[Violation] = []
    for current, path in MODULES.items():
        own_key = layer_key(current)
        if own_key not in LAYER_OF:
            out.append(Violation(path, 1, "layer", f"{current}: {own_key!r} is not in LAYERS"))
        visitor = scan(path, current, known)
        out += visitor.private + visitor.dynamic
        for line, module, name in visitor.imports:
            if module.split(".")[0] != PACKAGE:
                continue
            if name is not None and is_private(name) and module != current:
                out.append(Violation(path, line, "private",
                                     f"imports the private name {name} from {module}"))
            key = layer_key(module)
            if imports_upward(current, module):
                what = f"{module}.{name}" if name else module
                out.append(Violation(path, line, "layer",
                                     f"{current} (layer {LAYER_OF[own_key]}: {own_key}) imports "
                                     f"{what} (layer {LAYER_OF[key]}: {key})"))
    return out


def collect_test_files() -> dict[str, Path]:
    """Every Python file under ``tests/``: importable name (from ``tests/``) -> file."""
    return {module_name(p, TESTS, ""): p for p in sorted(TESTS.rglob("*.py"))}


def violations_in_tests() -> list[Violation]:
    """No test module imports another test module or a private name of the package."""
    local = collect_test_files()
    tops = {name.split(".")[0] for name in local}
    known = set(MODULES) | set(local)
    out: list[Violation] = []
    for current, path in local.items():
        visitor = scan(path, current, known)
        out += visitor.private
        in_helpers = current.split(".")[0] == HELPERS
        for line, module, name in visitor.imports:
            top = module.split(".")[0]
            if top == PACKAGE:
                parts = module.split(".")[1:]
                if any(is_private(p) for p in parts) or (name is not None and is_private(name)):
                    what = f"{module}.{name}" if name else module
                    out.append(Violation(path, line, "private", f"imports the private {what}"))
            elif top in tops or top == "tests":
                if top == HELPERS and not (in_helpers and module == current):
                    continue  # the shared helpers package
                what = f"{module}.{name}" if name else module
                out.append(Violation(path, line, "test-import",
                                     f"imports the test module {what} (move shared helpers to "
                                     f"tests/{HELPERS})"))
    return out


def report(violations: list[Violation]) -> str:
    lines = [f"{len(violations)} import rule violation(s):"]
    lines += [f"  {v}" for v in sorted(violations, key=lambda v: (str(v.path), v.line, v.rule))]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# the checker checks itself
# ---------------------------------------------------------------------------------------------
def test_layer_table_lists_each_key_once() -> None:
    keys = [key for keys in LAYERS for key in keys]
    assert len(keys) == len(set(keys))


def test_checker_sees_every_kind_of_violation(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text(
        "import importlib\n"
        "import asymdesign.criteria as crit\n"
        "from asymdesign import exact\n"
        "from asymdesign.batch import _item_error, certify_batch\n"
        "def f(monkeypatch):\n"
        "    crit._certificate\n"
        "    exact._spectrum(1)\n"
        "    getattr(exact, '_equilibrate')\n"
        "    monkeypatch.setattr('asymdesign.system._STATE_SPACE_WARN', 2)\n"
        "    __import__('os')\n"
        "    return importlib.import_module('x'), certify_batch, crit.certify, exact.__name__\n",
        encoding="utf-8")
    visitor = scan(bad, "bad", set(MODULES))
    private = sorted(v.line for v in visitor.private)
    assert private == [6, 7, 8, 9], report(visitor.private)
    assert sorted({v.line for v in visitor.dynamic}) == [1, 10, 11], report(visitor.dynamic)
    assert (4, "asymdesign.batch", "_item_error") in visitor.imports
    assert (3, "asymdesign.exact", None) in visitor.imports


def test_upward_imports_are_seen() -> None:
    assert imports_upward("asymdesign.criteria", "asymdesign.html")
    assert imports_upward("asymdesign.studies.load", "asymdesign")  # the package is the top
    assert imports_upward("asymdesign.symbolic.derive", "asymdesign.report.latex")
    assert not imports_upward("asymdesign.symbolic.latex", "asymdesign.report.latex")  # facade
    assert imports_upward("asymdesign.rational.system", "asymdesign.symbolic.sets")
    assert not imports_upward("asymdesign.rational.system", "asymdesign.criteria")
    assert not imports_upward("asymdesign.symbolic", "asymdesign.rational")
    assert not imports_upward("asymdesign.exact", "asymdesign.batch")  # same layer
    assert not imports_upward("asymdesign", "asymdesign.cli")


def test_relative_imports_resolve() -> None:
    node = ast.parse("from ..criteria import x").body[0]
    assert isinstance(node, ast.ImportFrom)
    assert resolve_from(node, "asymdesign.rational.system", False) == "asymdesign.criteria"
    node = ast.parse("from . import matrix").body[0]
    assert isinstance(node, ast.ImportFrom)
    assert resolve_from(node, "asymdesign.rational", True) == "asymdesign.rational"


# ---------------------------------------------------------------------------------------------
# the rules
# ---------------------------------------------------------------------------------------------
def test_src_import_rules() -> None:
    violations = violations_in_src()
    print(report(violations))
    assert not violations, report(violations)


def test_tests_import_public_names_only() -> None:
    violations = violations_in_tests()
    print(report(violations))
    assert not violations, report(violations)
