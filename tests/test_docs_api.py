"""The site's API reference lists every public name, each documented once where it is defined.

The pages of ``docs/api/reference/`` are written at build time by ``docs/_ext/apipages.py`` from
the ``__all__`` lists. These tests walk the package on their own, import every module that has
an ``__all__`` and check the generator's pages (as text, without building the site): every name
of every ``__all__`` is in an autosummary table of its module's section, under a full name that
imports to the very same object, each name of an object under one full name only, and every
such module is on exactly one page.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import re
import sys
import warnings
from collections import defaultdict
from types import ModuleType

import pytest

import asymdesign
from helpers.paths import ROOT

APIPAGES = ROOT / "docs" / "_ext" / "apipages.py"
HEADING = re.compile(r"^``(asymdesign[\w.]*)``\n[=~-]+$", re.MULTILINE)
ITEM = re.compile(r"^   ~(asymdesign[\w.]*)$", re.MULTILINE)
AUTOMODULE = re.compile(r"^\.\. automodule:: (\S+)$", re.MULTILINE)


def _load_generator() -> ModuleType:
    spec = importlib.util.spec_from_file_location("apipages", APIPAGES)
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("apipages", module)  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def public_modules() -> dict[str, ModuleType]:
    """Every module of the package that has an ``__all__`` (found here, not by the generator)."""
    names = ["asymdesign"] + [m.name for m in pkgutil.walk_packages(asymdesign.__path__,
                                                                    "asymdesign.")]
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # asymdesign.symbolic.exact_arith
        for name in names:
            if name.endswith(".__main__"):
                continue
            module = importlib.import_module(name)
            if hasattr(module, "__all__"):
                out[name] = module
    return out


def _resolve(full: str):
    """The object a full name ``package.module.name`` imports to."""
    module, _, attr = full.rpartition(".")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return getattr(importlib.import_module(module), attr)


def sections(pages: dict[str, str]) -> dict[str, list[str]]:
    """Module name -> the full names its section's autosummary tables list (every page)."""
    out: dict[str, list[str]] = defaultdict(list)
    for text in pages.values():
        heads = list(HEADING.finditer(text))
        for i, head in enumerate(heads):
            end = heads[i + 1].start() if i + 1 < len(heads) else len(text)
            out[head.group(1)] += ITEM.findall(text, head.end(), end)
    return out


def missing_names(pages: dict[str, str], modules: dict[str, ModuleType]) -> list[str]:
    """Every ``module.__all__`` name without a row, under a full name of the same object, in the
    section of its module."""
    listed = sections(pages)
    problems = []
    for name, module in modules.items():
        by_attr = {full.rpartition(".")[2]: full for full in listed.get(name, [])}
        for attr in module.__all__:
            full = by_attr.get(attr)
            if full is None:
                problems.append(f"{name}.{attr}: not in the API index")
            elif _resolve(full) is not getattr(module, attr):
                problems.append(f"{name}.{attr}: listed as {full}, another object")
    return problems


@pytest.fixture(scope="module")
def generator() -> ModuleType:
    return _load_generator()


@pytest.fixture(scope="module")
def pages(generator) -> dict[str, str]:
    return generator.api_pages()


@pytest.fixture(scope="module")
def modules() -> dict[str, ModuleType]:
    return public_modules()


def test_every_name_of_every_all_is_in_the_api_index(pages, modules):
    assert "asymdesign" in modules and "asymdesign.criteria" in modules  # the walk found them
    assert len(modules) > 50
    problems = missing_names(pages, modules)
    assert not problems, "\n".join(problems)


def test_every_module_with_all_is_on_exactly_one_page(pages, modules):
    shown = [m for text in pages.values() for m in AUTOMODULE.findall(text)]
    assert sorted(shown) == sorted(modules)


def test_each_name_is_documented_once(pages, modules):
    """Re-exports link to the one page of their name: one full name per object and name (an
    object may have a second name, ``ScaleLimit = Limit``, documented where it is given)."""
    full_names: dict[tuple[int, str], set[str]] = defaultdict(set)
    for fulls in sections(pages).values():
        for full in fulls:
            full_names[id(_resolve(full)), full.rpartition(".")[2]].add(full)
    twice = sorted(sorted(v) for v in full_names.values() if len(v) > 1)
    assert not twice, twice


def test_the_package_names_link_to_their_definitions(pages):
    listed = sections(pages)["asymdesign"]
    assert "asymdesign.system.System" in listed
    certify = [full for full in listed if full.endswith(".certify")]
    assert len(certify) == 1 and _resolve(certify[0]) is asymdesign.certify
    assert certify[0].startswith("asymdesign.criteria.")  # where it is defined


def test_the_check_can_fail(pages, modules):
    """A page that lost a row, or lists a name under another object, is reported."""
    page = "reference/asymdesign.rst"
    lost = dict(pages)
    lost[page] = pages[page].replace("   ~asymdesign.system.System\n", "")
    assert missing_names(lost, modules) == ["asymdesign.System: not in the API index"]
    wrong = dict(pages)
    wrong[page] = pages[page].replace("   ~asymdesign.system.System\n",
                                      "   ~asymdesign.version.System\n")
    with pytest.raises(AttributeError):  # no such object: the row would not build
        missing_names(wrong, modules)
    swapped = dict(pages)  # the CLI's command ``certify`` is not asymdesign.certify
    certify = next(f for f in sections(pages)["asymdesign"] if f.endswith(".certify"))
    swapped[page] = pages[page].replace(f"   ~{certify}\n", "   ~asymdesign.cli.commands.certify\n")
    assert missing_names(swapped, modules) == [
        "asymdesign.certify: listed as asymdesign.cli.commands.certify, another object"]
