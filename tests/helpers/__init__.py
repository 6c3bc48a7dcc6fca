"""Helpers shared by the test modules (test modules never import each other).

``tests/conftest.py`` puts ``tests/`` on ``sys.path``, so a test module imports these as
``from helpers.systems import random_system``, whatever pytest's import mode.

* :mod:`helpers.paths`: the repository root and its ``examples/`` directory.
* :mod:`helpers.systems`: random SPD, orthogonal and skew matrices, random test systems.
* :mod:`helpers.cli`: running the ``asymdesign`` command in-process or as a subprocess, strict
  JSON, the one-line error format.
* :mod:`helpers.system_files`: system files (TOML, JSON, NPZ) and the table of bad inputs.
"""
