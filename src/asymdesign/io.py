"""System files, strict JSON output and safe expressions: re-exports of :mod:`asymdesign.files`.

``asymdesign.io`` keeps its public names; their one home is :mod:`asymdesign.files`
(:mod:`~asymdesign.files.systems`, :mod:`~asymdesign.files.output`,
:mod:`~asymdesign.files.locate`, :mod:`~asymdesign.files.expressions`). See
:mod:`asymdesign.files.systems` for the three system-file formats.
"""

from __future__ import annotations

from .files.expressions import EXPRESSION_CONSTANTS, EXPRESSION_FUNCTIONS, parse_expression
from .files.locate import key_line, read_table
from .files.matrices import read_matrix_file
from .files.output import dumps_json
from .files.systems import FORMATS, SystemFile, load_system, read_system_file, save_system

__all__ = [
    "EXPRESSION_CONSTANTS",
    "EXPRESSION_FUNCTIONS",
    "FORMATS",
    "SystemFile",
    "dumps_json",
    "key_line",
    "load_system",
    "parse_expression",
    "read_matrix_file",
    "read_system_file",
    "read_table",
    "save_system",
]
