"""One reader for every input file (system, study, derivation, design, sweep and grasp files).

Layers, low to high (each module imports only the ones above it in this list):

:mod:`~asymdesign.files.matrices`
    Matrix files a system file names (``M = { file = "K.mtx" }``): Matrix Market, MATLAB
    ``.mat``, NPZ members and Abaqus matrix output; :func:`read_matrix_file`.
:mod:`~asymdesign.files.systems`
    System files (``.toml``, ``.json``, ``.npz``): :func:`load_system`,
    :func:`read_system_file` (with the node/DOF labels of Abaqus output), :func:`save_system`,
    and the decoders every reader shares.
:mod:`~asymdesign.files.output`
    Strict JSON output: :func:`dumps_json`.
:mod:`~asymdesign.files.locate`
    TOML/JSON tables with key locations: :func:`read_table`, :class:`Located` (the line of a
    key, in a ``[section]`` or the k-th ``[[block]]``), :func:`check_keys`, :func:`load_file`.
:mod:`~asymdesign.files.expressions`
    The whitelist expression parser (user text is never evaluated): :func:`parse_expression`,
    :func:`parse_entry`, :func:`parse_matrix`.
:mod:`~asymdesign.files.values`
    Value validators: :func:`real`, :func:`integer`, :func:`boolean`, :func:`number`, ...
:mod:`~asymdesign.files.ranges`
    The one range syntax ``{ min, max, num }`` (and ``--grid NAME=MIN:MAX:NUM``).
:mod:`~asymdesign.files.header`
    ``name``, ``description``, ``[parameters]`` and ``[system]`` of parametric files.
:mod:`~asymdesign.files.sections`
    One parser per section: ``[derive]``, ``[design]``, ``[sweep]``.
:mod:`~asymdesign.files.analyses`
    Full study files: ``[parameters]`` with ranges and one parser per ``[[analysis]]`` type.

The package imports :mod:`asymdesign.errors`, :mod:`asymdesign.system`, NumPy, SciPy (its
sparse matrices, and :mod:`scipy.io` when a matrix file is read) and SymPy only;
parsers return plain validated data and the commands build their objects from it. Every error
is a :class:`~asymdesign.errors.ModelError` naming the file, the key path, its line and why.
"""

from __future__ import annotations

from .expressions import (
    EXPRESSION_CONSTANTS,
    EXPRESSION_FUNCTIONS,
    parse_entry,
    parse_expression,
    parse_matrix,
)
from .header import HEADER_KEYS, SHARED_SECTIONS, Header, parse_header, parse_parameters
from .locate import (
    Located,
    check_keys,
    key_line,
    line_error,
    load_file,
    read_table,
    table,
    type_name,
)
from .matrices import MATRIX_FORMATS, MatrixData, read_matrix_file
from .output import dumps_json
from .ranges import Range, parse_range, parse_range_option
from .sections import (
    DERIVE_KEYS,
    DESIGN_KEYS,
    DeriveSection,
    DesignSection,
    SweepSection,
    parse_derive_section,
    parse_design_section,
    parse_sweep_section,
)
from .systems import FORMATS, SystemFile, load_system, read_system_file, save_system
from .values import (
    boolean,
    format_beside,
    format_bracket,
    format_number,
    integer,
    name_list,
    number,
    numbers,
    real,
    string,
)

__all__ = [
    "DERIVE_KEYS",
    "DESIGN_KEYS",
    "EXPRESSION_CONSTANTS",
    "EXPRESSION_FUNCTIONS",
    "FORMATS",
    "HEADER_KEYS",
    "MATRIX_FORMATS",
    "SHARED_SECTIONS",
    "DeriveSection",
    "DesignSection",
    "Header",
    "Located",
    "MatrixData",
    "Range",
    "SweepSection",
    "SystemFile",
    "boolean",
    "check_keys",
    "dumps_json",
    "format_beside",
    "format_bracket",
    "format_number",
    "integer",
    "key_line",
    "line_error",
    "load_file",
    "load_system",
    "name_list",
    "number",
    "numbers",
    "parse_derive_section",
    "parse_design_section",
    "parse_entry",
    "parse_expression",
    "parse_header",
    "parse_matrix",
    "parse_parameters",
    "parse_range",
    "parse_range_option",
    "parse_sweep_section",
    "read_matrix_file",
    "read_system_file",
    "read_table",
    "real",
    "save_system",
    "string",
    "table",
    "type_name",
]
