"""The API reference's pages, written from the ``__all__`` lists at build time.

Every module of :mod:`asymdesign` that has an ``__all__`` gets its names listed; each name is
documented once, at its *home*: the module that defines it (``obj.__module__`` for classes and
functions), or, for data and for a second name of an object (``ScaleLimit = Limit``, ``import x
as y``), the module whose source gives that name. A module that re-exports a name links to that
one page (its stub under ``docs/api/generated/``, written by autosummary).

Pages, under ``docs/api/reference/`` (git-ignored, rewritten when their text changes):

- one per top-level module or subpackage (``asymdesign``, ``asymdesign.criteria``, ...): its
  docstring, its ``__all__`` as autosummary tables (classes, functions, data), then, for a
  subpackage, a section per inner module with the inner module's docstring and ``__all__``;
- ``docs/api/reference/old/``: the old import paths that only re-export names documented
  elsewhere (``asymdesign.io``, ``asymdesign.html``, ...).

:func:`api_pages` is what the build and ``tests/test_docs_api.py`` both use.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import re
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

PACKAGE = "asymdesign"
REFERENCE = "reference"  # under docs/api/
# under docs/api/: autosummary's stub pages, one per object. They are orphans (in no toctree,
# docs/_templates/autosummary): Sphinx resolves the whole toctree on every page it writes, and
# ~1000 stubs in it made writing the site take ten minutes.
STUBS = "generated"
# under docs/api/: the list of every object for the stub writer. The pages themselves are not
# scanned: it would prefix the module of the preceding automodule to the full names of the tables
STUB_LIST = f"{REFERENCE}/_stubs.rst"
KINDS = (("class", "Classes"), ("function", "Functions"), ("data", "Data and constants"))


@dataclass(frozen=True)
class Entry:
    """One name of one module's ``__all__``."""

    module: str  # where the name is listed
    name: str
    home: str  # the module that defines the object
    kind: str  # "class", "function" or "data"

    @property
    def target(self) -> str:
        """The documented object's full name (its stub page)."""
        return f"{self.home}.{self.name}"


@dataclass
class ModuleInfo:
    """A module with an ``__all__``."""

    name: str
    is_package: bool
    entries: list[Entry] = field(default_factory=list)

    @property
    def alias(self) -> bool:
        """A plain module whose every public name is defined elsewhere (an old import path)."""
        return (not self.is_package and self.name != PACKAGE and bool(self.entries)
                and all(e.home != self.name for e in self.entries))


def _import(name: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # asymdesign.symbolic.exact_arith
        return importlib.import_module(name)


def module_names() -> list[str]:
    """Every importable module of the package (``__main__`` modules left out), sorted."""
    pkg = _import(PACKAGE)
    names = [PACKAGE] + [m.name for m in pkgutil.walk_packages(pkg.__path__, PACKAGE + ".")]
    return sorted(n for n in names if n.rsplit(".", 1)[-1] != "__main__")


def _introduced_names(module) -> set[str]:
    """The names a module's source gives at top level: assigned (``x = ...``, ``x: T = ...``)
    or imported under a new name (``from .a import b as x``)."""
    try:
        tree = ast.parse(inspect.getsource(module))
    except (OSError, TypeError):
        return set()
    out: set[str] = set()
    for node in tree.body:
        if isinstance(node, ast.Assign | ast.AnnAssign):
            for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                out.update(n.id for n in ast.walk(t) if isinstance(n, ast.Name))
        elif isinstance(node, ast.Import | ast.ImportFrom):
            out.update(a.asname for a in node.names if a.asname and a.asname != a.name)
    return out


def _kind(obj) -> str:
    if inspect.isclass(obj) and getattr(obj, "__module__", "").startswith(PACKAGE):
        return "class"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj):
        return "function"
    return "data"


def collect() -> dict[str, ModuleInfo]:
    """Every module with an ``__all__``, each name with its home."""
    modules = {n: _import(n) for n in module_names()}
    introduced = {n: _introduced_names(m) for n, m in modules.items()}
    infos: dict[str, ModuleInfo] = {}
    for name, mod in modules.items():
        if not hasattr(mod, "__all__"):
            continue
        info = infos[name] = ModuleInfo(name, hasattr(mod, "__path__"))
        for attr in mod.__all__:
            obj = getattr(mod, attr)
            kind = _kind(obj)
            home = getattr(obj, "__module__", None) if kind != "data" else None
            if home is not None and (home not in modules or getattr(obj, "__name__", "") != attr
                                     or getattr(modules[home], attr, None) is not obj):
                home = None  # outside the package, or this name is an alias of the object
            if home is None:  # data and aliases: the module that gives the name
                homes = [m for m in modules if attr in introduced[m]
                         and getattr(modules[m], attr, None) is obj]
                home = name if name in homes or not homes else homes[0]
            info.entries.append(Entry(name, attr, home, kind))
    return infos


def page_of(module: str, infos: dict[str, ModuleInfo]) -> str:
    """The page (relative to ``docs/api/``, no suffix) that shows a module."""
    top = ".".join(module.split(".")[:2])
    if infos[module].alias:
        return f"{REFERENCE}/old/{module}"
    return f"{REFERENCE}/{top}"


def _table(entries: list[Entry]) -> list[str]:
    lines: list[str] = []
    for kind, title in KINDS:
        chosen = [e for e in entries if e.kind == kind]
        if not chosen:
            continue
        lines += [f".. rubric:: {title}", "", ".. autosummary::", "   :nosignatures:", ""]
        lines += [f"   ~{e.target}" for e in sorted(chosen, key=lambda e: e.name.lower())]
        lines.append("")
    return lines


def _heading(text: str, char: str) -> list[str]:
    return [text, char * len(text), ""]


def _module_block(info: ModuleInfo, char: str) -> list[str]:
    lines = _heading(f"``{info.name}``", char)
    lines += [f".. automodule:: {info.name}", "   :no-members:", ""]
    # the names below are full names, looked up from no current module
    lines += [".. currentmodule:: None", ""]
    if info.alias:
        lines += [".. note::", "", "   An old import path: each name below is documented once, "
                  "where it is defined.", ""]
    else:
        others = sorted({e.home for e in info.entries if e.home != info.name})
        if others:
            lines += ["Names defined elsewhere and listed here too link to their home"
                      f" ({', '.join(f'``{o}``' for o in others)}).", ""]
    return lines + _table(info.entries)


def api_pages(infos: dict[str, ModuleInfo] | None = None) -> dict[str, str]:
    """The reference pages: path relative to ``docs/api/`` (``.rst``) -> text."""
    infos = collect() if infos is None else infos
    pages: dict[str, list[str]] = {}
    for name in sorted(infos):
        page = page_of(name, infos)
        top = page.rsplit("/", 1)[-1]
        if page not in pages:
            pages[page] = [".. This page is written by docs/_ext/apipages.py: do not edit.", ""]
            if name != top:  # a subpackage's inner module before the subpackage: impossible
                raise RuntimeError(f"{name} listed before {top}")
            pages[page] += _module_block(infos[name], "=")
            if infos[name].is_package and name != PACKAGE:
                inner = [n for n in infos if n.startswith(name + ".")
                         and page_of(n, infos) == page]
                if inner:
                    pages[page] += _heading("Modules", "-")
                    for n in inner:
                        pages[page] += _module_block(infos[n], "~")
    out = {f"{p}.rst": "\n".join(lines) + "\n" for p, lines in pages.items()}
    targets = sorted({e.target for i in infos.values() for e in i.entries})
    out[STUB_LIST] = "\n".join([
        ".. Every documented object, for autosummary's stub writer (autosummary_generate",
        "   in conf.py); not a page of the site. Written by docs/_ext/apipages.py.", "",
        ".. autosummary::", f"   :toctree: ../{STUBS}", "", *(f"   {t}" for t in targets), ""])
    return out


def write_pages(api_dir: Path, infos: dict[str, ModuleInfo] | None = None) -> list[Path]:
    """Write the pages under ``api_dir``; remove stale ones. Return the pages written."""
    pages = api_pages(infos)
    root = api_dir / REFERENCE
    wanted = {api_dir / p for p in pages}
    for old in root.rglob("*.rst") if root.exists() else []:
        if old not in wanted:
            old.unlink()
    written = []
    for rel, text in pages.items():
        path = api_dir / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
            written.append(path)
    return written


def aliases(infos: dict[str, ModuleInfo] | None = None) -> dict[str, str]:
    """Re-exported full names (``asymdesign.certify``) -> the documented object's full name."""
    infos = collect() if infos is None else infos
    return {f"{e.module}.{e.name}": e.target for i in infos.values() for e in i.entries
            if e.home != e.module}


def _config_inited(app, config) -> None:
    # before the environment looks for source files, so that the pages are found (and
    # autosummary's builder-inited handler writes their stubs)
    infos = collect()
    app.apipages_aliases = aliases(infos)
    write_pages(Path(app.srcdir) / "api", infos)


def _missing_reference(app, env, node, contnode):
    """Resolve a reference to a re-export (``asymdesign.certify``) to the object's one page."""
    if node.get("refdomain") != "py":
        return None
    table = getattr(app, "apipages_aliases", None)
    if table is None:
        table = app.apipages_aliases = aliases()
    target = node.get("reftarget", "")
    module = node.get("py:module")
    for name in (target, f"{module}.{target}" if module else None):
        if name and name in table:
            domain = env.get_domain("py")
            return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"],
                                       table[name], node, contnode)
    return None


def _summary_within_literals(extract):
    """Sphinx's one-sentence summary of a docstring splits at ``". "`` and then checks the
    markup of the whole paragraph instead of the sentence (Sphinx 9.0), so a first sentence
    with an inline literal holding ``". "`` (``{ file = ... }``) is cut inside the literal.
    Extend such a summary sentence by sentence until its inline literals are closed."""

    def summary(doc, settings):
        text = extract(doc, settings)
        if text.count("``") % 2 == 0:
            return text
        stanza = []
        for line in doc:
            if not line.strip():
                if stanza:
                    break
                continue
            stanza.append(line.strip())
        sentences = re.split(r"\.\s+", " ".join(stanza))
        for i in range(1, len(sentences) + 1):
            text = ". ".join(sentences[:i]).rstrip(".") + "."
            if text.count("``") % 2 == 0:
                return text
        return " ".join(stanza)

    return summary


def setup(app):
    """Sphinx entry point: write the pages before autosummary scans the sources for stubs."""
    app.connect("config-inited", _config_inited)
    app.connect("missing-reference", _missing_reference)
    from sphinx.ext import autosummary

    if not getattr(autosummary.extract_summary, "_apipages", False):
        autosummary.extract_summary = _summary_within_literals(autosummary.extract_summary)
        autosummary.extract_summary._apipages = True
    return {"parallel_read_safe": True, "parallel_write_safe": True}


if __name__ == "__main__":  # python docs/_ext/apipages.py: print the pages
    for rel, text in api_pages().items():
        sys.stdout.write(f"--- {rel}\n{text}")
