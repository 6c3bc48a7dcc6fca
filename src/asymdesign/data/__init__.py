"""The files shipped inside the package: the example files and the study-file schema.

An installed package is self-contained: the wheel carries the example system, study and grasp
files of the repository's ``examples/`` directory (``*.toml``, ``*.json`` and the scripts
``*.py``) and the schema of study files, ``docs/study.md``, under ``asymdesign/data/`` (in a
source checkout these are links to ``examples/`` and ``docs/study.md``). ``asymdesign study
--help`` prints where they are.

Only :mod:`pathlib` is imported here: the command's parser reads these paths.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["DATA_DIR", "EXAMPLES_DIR", "STUDY_SCHEMA", "example"]

#: The directory of the shipped files.
DATA_DIR = Path(__file__).resolve().parent
#: The example files (``two_dof.toml``, ``study_two_dof.toml``, ``paper_two_dof.py``, ...).
EXAMPLES_DIR = DATA_DIR / "examples"
#: The schema of study files (``asymdesign study``), Markdown.
STUDY_SCHEMA = DATA_DIR / "study.md"


def example(name: str) -> Path:
    """The path of the shipped example file ``name`` (e.g. ``"study_two_dof.toml"``).

    Parameters
    ----------
    name : str
        A file name in :data:`EXAMPLES_DIR`, without directories.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    FileNotFoundError
        When there is no such example, naming the ones there are.
    """
    path = EXAMPLES_DIR / name
    if Path(name).name != name or not path.is_file():
        known = ", ".join(sorted(p.name for p in EXAMPLES_DIR.iterdir() if p.is_file()))
        raise FileNotFoundError(f"no example file {name!r} in {EXAMPLES_DIR} (there are: "
                                f"{known})")
    return path
