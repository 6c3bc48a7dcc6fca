"""Sphinx configuration of the asymdesign site (``make docs``)."""

from __future__ import annotations

import inspect
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent / "src"))  # the package of this checkout, installed or not
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import asymdesign  # noqa: E402

project = "asymdesign"
author = "asymdesign developers"
copyright = "asymdesign developers"
release = asymdesign.__version__
version = release

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "apipages",  # docs/_ext: the API pages from the __all__ lists
    "gallery",  # docs/_ext: the example gallery, run at build time
]
# no intersphinx: CI has no reliable network, and a build must not depend on it

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "api/reference/_stubs.rst"]
templates_path = ["_templates"]

# MyST
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# autodoc / autosummary / numpydoc
# the stub pages of every object that docs/_ext/apipages.py lists (one file naming them all)
autosummary_generate = ["api/reference/_stubs.rst"]
autosummary_imported_members = False
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"  # numpydoc's Parameters sections say the types
autodoc_inherit_docstrings = False
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

# HTML
html_theme = "furo"
html_title = f"asymdesign {release}"
html_static_path: list[str] = []
pygments_style = "sphinx"



def _no_signature_for_data(app, what, name, obj, options, signature, return_annotation):
    """Data have no signature; numpydoc's signature hook takes a type alias such as
    ``tuple[tuple[Fraction, ...], ...]`` (callable) for a class and fails on it."""
    if what in ("data", "attribute"):
        return signature, return_annotation  # the first result wins: numpydoc is not asked
    return None


def _no_type_docstring_for_data(app, what, name, obj, options, lines):
    """A constant without a ``#:`` comment would show its type's docstring (``numpy.ndarray``'s,
    ``dict``'s): show nothing instead."""
    if what in ("data", "attribute") and lines:
        type_doc = getattr(type(obj), "__doc__", None)
        # autodoc may have cut or added a signature line ("ndarray(shape, ...)", "--")
        text, type_text = "\n".join(lines).strip(), inspect.cleandoc(type_doc or "").strip()
        if type_text and text and (text in type_text or type_text in text):
            lines.clear()


def setup(app):
    """Site-specific autodoc hooks, run before numpydoc's (priority 500)."""
    app.connect("autodoc-process-signature", _no_signature_for_data, priority=400)
    app.connect("autodoc-process-docstring", _no_type_docstring_for_data, priority=400)
