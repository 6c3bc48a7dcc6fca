"""The example gallery: run each example at build time, show what it prints and its charts.

The examples in ``examples/`` are run as a user runs them (``python examples/X.py ...`` or
``asymdesign study examples/X.toml -o X_results``), each in its own directory under
``<outdir>/../gallery-cache/<name>/`` (``docs/_build/gallery-cache/`` for ``make docs``), two at a
time. A run is cached: it is repeated only when the example's files (the script or study file and
the files it names), its command line or the package version change; delete the cache directory
to force a rerun. A run that fails is a build warning, hence an error under ``-W``.

Our charts are drawn on matplotlib ``Figure`` objects without pyplot and saved as files, so
sphinx-gallery's pyplot scraper would find none; this extension takes the PNG files a run writes.

Directives (MyST: ```` ```{gallery-output} name ```` and ```` ```{gallery-charts} name ````):

``gallery-command``
    The command line, as a ``console`` block.
``gallery-output``
    What the run printed (standard output).
``gallery-charts``
    Every PNG file the run wrote, with its file name as caption.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import shlex
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from docutils import nodes
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

LOG = logging.getLogger(__name__)
ROOT = Path(__file__).resolve().parents[2]  # the checkout
EXAMPLES = ROOT / "examples"
WORKERS = 2  # the machine's cores


@dataclass(frozen=True)
class Example:
    """One example of the gallery and how it is run."""

    name: str
    file: str  # under examples/
    args: tuple[str, ...] = ()  # after the file (scripts) or after the study's -o OUTDIR
    needs: tuple[str, ...] = ()  # other files of examples/ the run reads
    requires: str | None = None  # a module the run needs; not run without it

    @property
    def study(self) -> bool:
        return self.file.endswith(".toml")

    def argv(self) -> list[str]:
        """The command as a user types it, from the directory that holds ``examples/``."""
        if self.study:
            stem = Path(self.file).stem
            return ["asymdesign", "study", f"examples/{self.file}", "-o", f"{stem}_results",
                    *self.args]
        return ["python", f"examples/{self.file}", *self.args]

    def key(self) -> str:
        """What the cached run depends on."""
        h = hashlib.sha256()
        for f in (self.file, *self.needs):
            h.update(f.encode() + b"\0" + (EXAMPLES / f).read_bytes() + b"\0")
        h.update(json.dumps([self.argv(), _version()]).encode())
        return h.hexdigest()


EXAMPLE_LIST = (
    Example("paper_two_dof", "paper_two_dof.py", ("paper_two_dof_margin.png",)),
    Example("grasp_wedge", "grasp_wedge.py"),
    # 2 000 nodes (n = 4 000) instead of the default 10 000, to keep the build short
    Example("friction_chain", "friction_chain.py", ("--nodes", "2000")),
    Example("study_two_dof", "study_two_dof.toml"),
    Example("study_two_param", "study_two_param.toml"),
    Example("study_grasp", "study_grasp.toml", needs=("grasp_three_finger.toml",)),
    Example("study_gyroscopic", "study_gyroscopic.toml"),
    Example("study_rotor", "study_rotor.toml", requires="ross"),
)
EXAMPLES_BY_NAME = {e.name: e for e in EXAMPLE_LIST}


def _version() -> str:
    import asymdesign

    return asymdesign.__version__


def _cache(app) -> Path:
    return Path(app.outdir).resolve().parent / "gallery-cache"


def _run(example: Example, where: Path) -> tuple[Example, str | None]:
    """Run one example in ``where`` unless its cached run is current; the error text or None."""
    stamp = where / "key"
    key = example.key()
    if stamp.exists() and stamp.read_text() == key:
        return example, None
    if example.requires and importlib.util.find_spec(example.requires) is None:
        return example, None  # the page says so (gallery-output shows the reason)
    if where.exists():
        shutil.rmtree(where)
    where.mkdir(parents=True)
    (where / "examples").symlink_to(EXAMPLES, target_is_directory=True)
    argv = example.argv()
    bindir = Path(sys.executable).parent
    exe = ([sys.executable, *argv[1:]] if argv[0] == "python"
           else [sys.executable, "-m", "asymdesign", *argv[1:]])
    env = dict(os.environ, MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1", COLUMNS="100",
               PATH=f"{bindir}{os.pathsep}{os.environ.get('PATH', '')}")
    src = str(ROOT / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    proc = subprocess.run(exe, cwd=where, env=env, capture_output=True, text=True,
                          timeout=900, check=False)
    (where / "stdout.txt").write_text(proc.stdout)
    (where / "stderr.txt").write_text(proc.stderr)
    if proc.returncode != 0:
        return example, (f"{shlex.join(argv)} exited with {proc.returncode}:\n"
                         f"{proc.stderr[-2000:]}")
    stamp.write_text(key)
    return example, None


def run_examples(app) -> None:
    """builder-inited: bring every cached run up to date, two at a time."""
    cache = _cache(app)
    cache.mkdir(parents=True, exist_ok=True)
    with ThreadPoolExecutor(WORKERS) as pool:
        for example, error in pool.map(lambda e: _run(e, cache / e.name), EXAMPLE_LIST):
            if error:
                LOG.warning("gallery: %s: %s", example.name, error, type="gallery")


class _GalleryDirective(SphinxDirective):
    required_arguments = 1
    has_content = False

    def example(self) -> tuple[Example, Path]:
        name = self.arguments[0]
        if name not in EXAMPLES_BY_NAME:
            raise self.error(f"no gallery example {name!r} (docs/_ext/gallery.py EXAMPLE_LIST)")
        example = EXAMPLES_BY_NAME[name]
        for f in (example.file, *example.needs):
            self.env.note_dependency(str(EXAMPLES / f))
        where = _cache(self.env.app) / name
        self.env.note_dependency(str(where / "key"))
        return example, where

    def ran(self, example: Example, where: Path) -> bool:
        return (where / "key").exists() and (where / "key").read_text() == example.key()


class GalleryCommand(_GalleryDirective):
    def run(self):
        example, _ = self.example()
        text = "$ " + shlex.join(example.argv())
        return [nodes.literal_block(text, text, language="console")]


class GalleryOutput(_GalleryDirective):
    def run(self):
        example, where = self.example()
        if not self.ran(example, where):
            para = nodes.paragraph("", "Not run in this build")
            if example.requires:
                para += [nodes.Text(": it needs the Python module "),
                         nodes.literal(example.requires, example.requires)]
            para += nodes.Text(".")
            return [para]
        text = (where / "stdout.txt").read_text().rstrip()
        return [nodes.literal_block(text, text, language="text")]


class GalleryCharts(_GalleryDirective):
    def run(self):
        example, where = self.example()
        if not self.ran(example, where):
            text = "No charts: the example was not run in this build."
            return [nodes.paragraph(text, text)]
        charts = sorted(p for p in where.rglob("*.png") if "examples" not in p.parts)
        if not charts:
            text = "This example writes no chart."
            return [nodes.paragraph(text, text)]
        out = []
        srcdir = Path(self.env.srcdir).resolve()
        for png in charts:
            uri = "/" + os.path.relpath(png, srcdir).replace(os.sep, "/")
            figure = nodes.figure()
            figure += nodes.image(uri=uri, alt=png.name)
            figure += nodes.caption(png.name, "", nodes.literal(png.name, png.name))
            out.append(figure)
        return out


class GalleryFiles(_GalleryDirective):
    def run(self):
        example, where = self.example()
        if not example.study:
            return []
        if not self.ran(example, where):
            text = "No files: the example was not run in this build."
            return [nodes.paragraph(text, text)]
        outdir = where / f"{Path(example.file).stem}_results"
        names = sorted(p.name for p in outdir.iterdir())
        items = nodes.bullet_list()
        for n in names:
            items += nodes.list_item("", nodes.paragraph("", "", nodes.literal(n, n)))
        return [items]


def setup(app):
    """Sphinx entry point."""
    app.connect("builder-inited", run_examples)
    app.add_directive("gallery-command", GalleryCommand)
    app.add_directive("gallery-output", GalleryOutput)
    app.add_directive("gallery-charts", GalleryCharts)
    app.add_directive("gallery-files", GalleryFiles)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
