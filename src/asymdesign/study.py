"""Study files end to end: parameters with ranges, a parametric system and a list of analyses.

``asymdesign study FILE [-o OUTDIR] [--quiet]`` (or :func:`run_study`) reads one TOML/JSON file,
runs every analysis it lists and writes ``OUTDIR/``: ``results.json`` (strict JSON), one CSV per
table, charts as PNG and SVG, ``derivation.tex`` when a derivation is asked for, and
``report.md`` linking (and embedding) all of them. The full schema is in ``docs/study.md``.

Schema (every key other than these is an error naming the key path and its line)::

    name = "two_dof"                          # optional
    description = "..."                       # optional

    [parameters]                              # optional when only grasp analyses are listed
    s = { min = 0, max = 4, num = 201, unit = "N/m" }   # a range: np.linspace(min, max, num)
    d = { min = 0.25, max = 4, num = 61, value = 1, positive = true }
    k = { value = "3/2" }                     # no range: a fixed (nominal) value only
    # keys: min, max (numbers or expression strings, together), num (integer >= 1, default
    # 101), unit (string), value (nominal value used where an analysis fixes the parameter),
    # real / positive / nonnegative (assumptions, as in derivation studies)

    [system]                                  # numbers or expression strings (whitelist parser)
    M  = [[1, 0], [0, 2]]
    Kd = [["2*d/5", "d/10"], ["d/10", "3*d/10"]]
    Kp = [[3, "s - 1/2"], ["-s - 1/2", 2]]

    [[analysis]]                              # one table per analysis, run in order
    type = "sweep"                            # certify | sweep | derive | design | grasp | loci
    name = "margin"                           # optional: output file stem (letters, digits,
                                              #   '_' and '-'), default the type (+ _2, _3, ...)
    title = "..."                             # optional: heading in the report

Analysis types and their keys (``fixed`` / ``at`` give parameter values, numbers or expression
strings; parameters not given there take their ``value``):

``certify``
    ``at = { s = 0.25 }`` (or a list of such tables), ``rtol``. Every certificate and the exact
    verdict (:func:`asymdesign.compare`) plus the Lyapunov check at each point.
``sweep``
    ``parameters = ["s"]`` or ``["s", "d"]`` (default: every ranged parameter not in ``fixed``),
    ``fixed``, ``exact = true``, ``method = "best"``, ``refine = true`` (1 parameter: criterion
    limits by bisection and the exact boundary by Brent, :func:`asymdesign.stability_boundary`),
    ``xtol = 1e-10``. Batched by :func:`asymdesign.sweep.sweep`; margin chart (1 parameter) or
    stability chart (2 parameters).
``derive``
    The keys of a derivation study's ``[derive]`` table (:mod:`asymdesign.symbolic.study`):
    ``methods``, ``parameter``, ``domain`` (default the parameter's range), ``fixed`` (default
    the other parameters' values), ``exact``. Closed forms, admissible and exact sets;
    ``derivation.tex`` (:func:`asymdesign.symbolic.latex.study_latex`).
``design``
    The keys of a design study's ``[design]`` table (:mod:`asymdesign.design.study`):
    ``problem``, ``method``, ``objective``, ``bounds`` (default the free parameters' ranges),
    ``constraints``, ``exact``, ``n_starts``, ``seed``; plus ``fixed`` (parameters substituted
    before the design; ``max_asymmetry`` fixes every parameter, by default at its value).
``grasp``
    Either ``wedge = { mu = 0.9, ... }`` (the two-finger wedge family,
    :func:`asymdesign.grasp.wedge.wedge_study`; overrides of its numeric defaults) with ``n``
    (sampled angles, default 41) and ``phi_max_deg``, or ``file = "grasp.toml"`` (a grasp
    description, :mod:`asymdesign.grasp.study`, relative to the study file). Optional
    ``preload = { kind = "force", scale = [0.5, 4], n_grid = 21, phi_deg = 25 }``: the largest
    certified and exactly stable preload scale (:func:`asymdesign.grasp.max_preload`;
    ``phi_deg``, the wedge's head angle, is required for the wedge).
``loci``
    ``parameter`` (default the only ranged parameter), ``fixed``, ``num`` (default
    ``min(num, 51)`` of the parameter): eigenvalues in the complex plane along the range.

Expression strings go through :func:`asymdesign.io.parse_expression` (a whitelist); nothing from
the file is passed to ``eval`` or ``sympify``. Invalid files raise
:class:`~asymdesign.errors.ModelError` ``"<file>: <key path> (line N): <why>"``.
"""

from __future__ import annotations

import math
import os
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .errors import ModelError
from .io import key_line, read_table

__all__ = [
    "ANALYSIS_TYPES",
    "Analysis",
    "AnalysisResult",
    "Parameter",
    "Study",
    "StudyResult",
    "add_study_parser",
    "load_study_file",
    "main",
    "run_study",
    "run_study_command",
]

#: Analysis types of ``[[analysis]]`` tables, in the order of the schema.
ANALYSIS_TYPES = ("certify", "sweep", "derive", "design", "grasp", "loci")

_TOP = {"name", "description", "parameters", "system", "analysis"}
_ASSUMPTIONS = {"real", "positive", "nonnegative"}
_PARAMETER = _ASSUMPTIONS | {"min", "max", "num", "unit", "value"}
_COMMON = {"type", "name", "title"}
_DERIVE = {"methods", "parameter", "domain", "fixed", "exact"}  # symbolic.study's [derive]
_DESIGN = {"problem", "method", "objective", "bounds", "constraints", "exact", "n_starts",
           "seed"}  # design.study's [design]
_KEYS = {
    "certify": {"at", "rtol"},
    "sweep": {"parameters", "fixed", "exact", "method", "refine", "xtol"},
    "derive": _DERIVE,
    "design": _DESIGN | {"fixed"},
    "grasp": {"wedge", "file", "n", "phi_max_deg", "preload"},
    "loci": {"parameter", "fixed", "num"},
}
_NEEDS_SYSTEM = {"certify", "sweep", "derive", "design", "loci"}
_PRELOAD = {"kind", "scale", "n_grid", "phi_deg"}
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]*$")
_DEFAULT_NUM = 101
_LOCI_NUM = 51
_LABELS = {"shapiro": "Theorem 1 (shapiro)", "damping_weighted": "damping-weighted",
           "best": "best", "exact": "exact"}
_PROG = "asymdesign"


# ---------------------------------------------------------------------------------------------
# parsed study
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Parameter:
    """A declared parameter: its symbol, optional range ``linspace(min, max, num)`` and value.

    ``raw_*`` keep the file's spelling (number or expression string) of ``min``, ``max`` and
    ``value`` so that derivation and design analyses can be given them exactly.
    """

    name: str
    symbol: Any = field(repr=False)
    min: float | None = None
    max: float | None = None
    num: int = _DEFAULT_NUM
    unit: str | None = None
    value: Any = None  # exact SymPy value, or None
    raw_min: Any = field(default=None, repr=False)
    raw_max: Any = field(default=None, repr=False)
    raw_value: Any = field(default=None, repr=False)

    @property
    def ranged(self) -> bool:
        """True when the parameter has a range (``min`` and ``max``)."""
        return self.min is not None

    def axis(self, num: int | None = None):
        """``np.linspace(min, max, num)`` (the parameter's ``num`` by default)."""
        import numpy as np

        if not self.ranged:
            raise ModelError(f"parameter {self.name} has no range (give min and max)")
        return np.linspace(self.min, self.max, self.num if num is None else num)

    def label(self, value: float) -> str:
        """``"s = 0.25 N/m"``."""
        return f"{self.name} = {_g(value)}" + (f" {self.unit}" if self.unit else "")

    def to_dict(self) -> dict[str, Any]:
        assumptions = [a for a in ("positive", "nonnegative") if getattr(self.symbol, f"is_{a}")]
        return {"min": self.min, "max": self.max, "num": self.num if self.ranged else None,
                "unit": self.unit,
                "value": None if self.value is None else float(self.value),
                "assumptions": assumptions or ["real"]}


@dataclass(frozen=True)
class Analysis:
    """One ``[[analysis]]`` entry, parsed: ``options`` holds the validated keys of its type."""

    index: int
    type: str
    name: str
    title: str | None
    options: dict[str, Any] = field(repr=False)


@dataclass(frozen=True)
class Study:
    """A parsed study file (:func:`load_study_file`)."""

    name: str | None
    description: str | None
    source: str
    parameters: dict[str, Parameter]
    system: Any  # ParametricSystem or None
    analyses: tuple[Analysis, ...]

    @property
    def directory(self) -> Path:
        """Directory of the study file (grasp files are relative to it)."""
        return Path(self.source).resolve().parent if self.source else Path.cwd()


# ---------------------------------------------------------------------------------------------
# locating keys
# ---------------------------------------------------------------------------------------------
class _Blocks:
    """Line lookup inside the k-th ``[[analysis]]`` block.

    :meth:`located` returns a :class:`asymdesign.symbolic.study.Located` over a copy of the text
    in which only the block's lines are kept (others blanked, so line numbers are unchanged) and
    its header renamed ``[section]``: ``key_line(text, key, section)``, used by the shared study
    helpers, then finds keys of that block only.
    """

    _HEAD = re.compile(r"^\s*\[\[\s*analysis\s*\]\]")
    _ANY = re.compile(r"^\s*\[")
    _SUB = re.compile(r"^\s*\[+\s*analysis\s*\.")

    def __init__(self, text: str):
        self.text = text
        self.lines = text.splitlines()
        self.starts = [i for i, ln in enumerate(self.lines) if self._HEAD.match(ln)]

    def located(self, k: int, section: str = "analysis"):
        from .symbolic.study import Located

        if k >= len(self.starts):  # inline array of tables: best effort on the whole text
            return Located(self.text)
        start = self.starts[k]
        end = next((i for i in range(start + 1, len(self.lines))
                    if self._ANY.match(self.lines[i]) and not self._SUB.match(self.lines[i])),
                   len(self.lines))
        kept = [""] * len(self.lines)
        kept[start] = f"[{section}]"
        kept[start + 1:end] = self.lines[start + 1:end]
        return Located("\n".join(kept))

    def header_line(self, k: int) -> int | None:
        return self.starts[k] + 1 if k < len(self.starts) else key_line(self.text, "analysis")


def _type_name(value: Any) -> str:
    return {bool: "boolean", str: "string", list: "array", dict: "table", int: "integer",
            float: "number"}.get(type(value), type(value).__name__)


def _real(loc, value: Any, where: str, key: str, section: str | None) -> tuple[Any, float]:
    """An exact number or expression (no parameters) and its float value."""
    from .symbolic.study import parse_entry

    expr = parse_entry(loc, value, {}, where, key, section)
    try:
        x = float(expr)
    except (TypeError, ValueError):
        raise loc.error(where, f"must be a real number (got {expr})", key, section) from None
    if not math.isfinite(x):
        raise loc.error(where, "must be finite", key, section)
    return expr, x


def _int(loc, value: Any, where: str, key: str, section: str | None, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise loc.error(where, f"must be an integer (got {_type_name(value)})", key, section)
    if value < lo:
        raise loc.error(where, f"must be an integer >= {lo} (got {value})", key, section)
    return value


def _bool(loc, value: Any, where: str, key: str, section: str | None) -> bool:
    if not isinstance(value, bool):
        raise loc.error(where, f"must be true or false (got {_type_name(value)})", key, section)
    return value


# ---------------------------------------------------------------------------------------------
# loading
# ---------------------------------------------------------------------------------------------
def load_study_file(path: str | os.PathLike[str]) -> Study:
    """Parse and validate a study file (schema in the module docstring and ``docs/study.md``).

    Raises
    ------
    ModelError
        ``"<file>: <key path> (line N): <why>"``: unknown keys, wrong types, unknown symbols in
        expressions, empty ranges (``num < 1``, ``min > max``), unknown analysis types, values
        outside a parameter's declared sign, or a file that cannot be read.
    """
    where = os.fspath(path)
    data, text = read_table(path)
    try:
        return _build(data, text, where)
    except ModelError as exc:
        raise ModelError(f"{where}: {exc}") from None


def _build(data: dict[str, Any], text: str, source: str) -> Study:
    from .symbolic.study import Located, check_keys, parse_header, parse_parameters, table

    loc = Located(text)
    check_keys(loc, data, _TOP, "")
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise loc.error(key, f"must be a string (got {_type_name(data[key])})", key)
    spec = table(loc, data, "parameters", False)
    assumptions: dict[str, Any] = {}
    for name, pspec in spec.items():
        if isinstance(pspec, dict):
            for key in pspec:  # inline table: the line is the parameter's
                if key not in _PARAMETER:
                    raise loc.error(f"parameters.{name}.{key}", "unknown key (allowed: "
                                    f"{', '.join(sorted(_PARAMETER))})", name, "parameters")
            assumptions[name] = {k: v for k, v in pspec.items() if k in _ASSUMPTIONS}
        else:
            assumptions[name] = pspec  # parse_parameters names the error
    if "system" in data:
        header = {k: v for k, v in data.items() if k in ("name", "system")}
        header["parameters"] = assumptions
        try:
            symbols, psys = parse_header(loc, header, {"name", "parameters", "system"},
                                         allow_no_parameters=True)
        except ModelError as exc:
            raise _with_matrix_line(loc, exc) from None
    else:
        symbols = parse_parameters(loc, assumptions, allow_empty=True)
        psys = None
    params = {name: _parameter(loc, name, spec[name], symbols[name]) for name in symbols}
    directory = Path(source).resolve().parent if source else Path.cwd()
    analyses = _analyses(loc, data, text, params, psys, data.get("system"), directory)
    return Study(data.get("name"), data.get("description"), source, params, psys, analyses)


def _with_matrix_line(loc, exc: ModelError) -> ModelError:
    """Name the matrix (and its line) in ``ParametricSystem`` errors such as 'M is not ...'."""
    msg = str(exc)
    m = re.match(r"^(M|Kd|Kp) ", msg)
    if m is None:
        return exc
    line = key_line(loc.text, m.group(1), "system")
    at = f" (line {line})" if line else ""
    return ModelError(f"system.{m.group(1)}{at}: {msg}")


def _parameter(loc, name: str, spec: dict[str, Any], symbol: Any) -> Parameter:
    where = f"parameters.{name}"

    def err(key: str, why: str) -> ModelError:
        return loc.error(f"{where}.{key}", why, name, "parameters")

    lo = hi = value = None
    raw = {k: spec.get(k) for k in ("min", "max", "value")}
    if ("min" in spec) != ("max" in spec):
        missing = "max" if "min" in spec else "min"
        raise err(missing, "missing: a range needs both min and max")
    if "min" in spec:
        _, lo = _real(loc, spec["min"], f"{where}.min", name, "parameters")
        _, hi = _real(loc, spec["max"], f"{where}.max", name, "parameters")
    num = _DEFAULT_NUM
    if "num" in spec:
        if not isinstance(spec["num"], int) or isinstance(spec["num"], bool):
            raise err("num", f"must be an integer (got {_type_name(spec['num'])})")
        num = spec["num"]
        if num < 1:
            raise err("num", f"is an empty range: num must be >= 1 (got {num})")
        if lo is None:
            raise err("num", "needs a range (min and max)")
    if lo is not None:
        if lo > hi:
            raise err("min", f"is an empty range: min = {_g(lo)} > max = {_g(hi)}")
        if lo == hi and num > 1:
            raise err("num", f"min = max = {_g(lo)}: a single point needs num = 1 (got {num})")
    unit = spec.get("unit")
    if unit is not None and not isinstance(unit, str):
        raise err("unit", f"must be a string (got {_type_name(unit)})")
    if "value" in spec:
        value, _ = _real(loc, spec["value"], f"{where}.value", name, "parameters")
    for flag, test in (("positive", lambda x: x > 0), ("nonnegative", lambda x: x >= 0)):
        if not getattr(symbol, f"is_{flag}"):
            continue
        for key, x in (("min", lo), ("value", None if value is None else float(value))):
            if x is not None and not test(x):
                raise err(key, f"parameter {name} is declared {flag} but {key} = {_g(x)}")
    return Parameter(name, symbol, lo, hi, num, unit, value, raw["min"], raw["max"],
                     raw["value"])


def _analyses(loc, data: dict[str, Any], text: str, params: dict[str, Parameter],
              psys: Any, raw_system: Any, directory: Path) -> tuple[Analysis, ...]:
    entries = data.get("analysis")
    if entries is None:
        raise ModelError("analysis: missing (give one or more [[analysis]] tables)")
    if not isinstance(entries, list) or not entries or \
            not all(isinstance(e, dict) for e in entries):
        raise loc.error("analysis", "must be one or more [[analysis]] tables", "analysis")
    blocks = _Blocks(text)
    types = [e.get("type") for e in entries]
    seen: dict[str, int] = {}
    out = []
    for k, entry in enumerate(entries):
        bloc = blocks.located(k)
        base = f"analysis[{k}]"

        def err(key: str | None, why: str, base=base, bloc=bloc, k=k) -> ModelError:
            if key is None:
                line = blocks.header_line(k)
                return ModelError(f"{base}{f' (line {line})' if line else ''}: {why}")
            return bloc.error(f"{base}.{key}", why, key, "analysis")

        kind = entry.get("type")
        if kind is None:
            raise err(None, f"missing key 'type' (one of {', '.join(ANALYSIS_TYPES)})")
        if kind not in ANALYSIS_TYPES:
            raise err("type", f"unknown analysis type {kind!r} (known: "
                      f"{', '.join(ANALYSIS_TYPES)})")
        allowed = _COMMON | _KEYS[kind]
        for key in entry:
            if key not in allowed:
                raise err(key, f"unknown key for a {kind} analysis (allowed: "
                          f"{', '.join(sorted(allowed))})")
        for key in ("name", "title"):
            if key in entry and not isinstance(entry[key], str):
                raise err(key, f"must be a string (got {_type_name(entry[key])})")
        if "name" in entry:
            name = entry["name"]
            if not _NAME.match(name):
                raise err("name", f"{name!r} must be letters, digits, '_' or '-' (it names "
                          "the output files)")
        else:
            seen[kind] = seen.get(kind, 0) + 1
            name = kind if types.count(kind) == 1 else f"{kind}_{seen[kind]}"
        if name in {a.name for a in out} or name in ("results", "report", "derivation"):
            raise err("name" if "name" in entry else None,
                      f"analysis name {name!r} is already used; give each analysis its own name")
        if kind in _NEEDS_SYSTEM and psys is None:
            raise err(None, f"a {kind} analysis needs a [system] table")
        ctx = _Ctx(k, base, bloc, blocks, params, psys, entry, err, raw_system, directory)
        options = _PARSERS[kind](ctx)
        out.append(Analysis(k, kind, name, entry.get("title"), options))
    return tuple(out)


@dataclass
class _Ctx:
    """What an analysis parser needs."""

    k: int
    base: str
    loc: Any
    blocks: _Blocks
    params: dict[str, Parameter]
    psys: Any
    entry: dict[str, Any]
    err: Any
    raw_system: Any = None  # the file's [system] table (already validated)
    directory: Path = field(default_factory=Path.cwd)  # of the study file

    def values(self, key: str, *, required: Sequence[str] = (), exclude: Sequence[str] = ()
               ) -> dict[str, tuple[Any, float]]:
        """``key = { name = value }`` (exact, float) completed by the parameters' values for
        ``required`` names; ModelError naming missing ones."""
        spec = self.entry.get(key, {})
        if not isinstance(spec, dict):
            raise self.err(key, f"must be a table {{ name = value }} (got {_type_name(spec)})")
        out: dict[str, tuple[Any, float]] = {}
        for name, raw in spec.items():
            where = f"{self.base}.{key}.{name}"
            if name not in self.params:
                raise self.loc.error(where, f"unknown parameter (declared: "
                                     f"{', '.join(self.params) or 'none'})", key, "analysis")
            if name in exclude:
                raise self.loc.error(where, "is swept by this analysis; it cannot also be "
                                     "fixed", key, "analysis")
            out[name] = _real(self.loc, raw, where, key, "analysis")
            _check_sign(self, self.params[name], out[name][1], where, key)
        for name in required:
            if name in out:
                continue
            p = self.params[name]
            if p.value is None:
                raise self.err(key if key in self.entry else None,
                               f"no value for parameter {name}: give {self.base}.{key}.{name} "
                               f"or parameters.{name}.value")
            out[name] = (p.value, float(p.value))
        return out

    def parameter_names(self, key: str, value: Any) -> list[str]:
        names = [value] if isinstance(value, str) else value
        if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
            raise self.err(key, "must be a parameter name or a list of names")
        for n in names:
            if n not in self.params:
                raise self.err(key, f"unknown parameter {n!r} (declared: "
                               f"{', '.join(self.params) or 'none'})")
            if not self.params[n].ranged:
                raise self.err(key, f"parameter {n} has no range: give parameters.{n}.min and "
                               "max")
        if len(set(names)) != len(names):
            raise self.err(key, "names a parameter twice")
        return names


def _check_sign(ctx: _Ctx, p: Parameter, x: float, where: str, key: str) -> None:
    for flag, ok in (("positive", x > 0), ("nonnegative", x >= 0)):
        if getattr(p.symbol, f"is_{flag}") and not ok:
            raise ctx.loc.error(where, f"parameter {p.name} is declared {flag} (got {_g(x)})",
                                key, "analysis")


def _parse_certify(ctx: _Ctx) -> dict[str, Any]:
    from .criteria import DEFAULT_RTOL

    at = ctx.entry.get("at", {})
    tables = at if isinstance(at, list) else [at]
    if not tables or not all(isinstance(t, dict) for t in tables):
        raise ctx.err("at", "must be a table { name = value } or a list of such tables")
    points = []
    for t in tables:
        sub = replace(ctx, entry={"at": t})
        points.append({n: v[1] for n, v in sub.values("at", required=list(ctx.params)).items()})
    rtol = DEFAULT_RTOL
    if "rtol" in ctx.entry:
        _, rtol = _real(ctx.loc, ctx.entry["rtol"], f"{ctx.base}.rtol", "rtol", "analysis")
        if not 0 <= rtol < 1:
            raise ctx.err("rtol", f"must satisfy 0 <= rtol < 1 (got {_g(rtol)})")
    return {"points": points, "rtol": rtol}


def _swept(ctx: _Ctx, key: str, *, max_count: int) -> list[str]:
    fixed_names = set(ctx.entry.get("fixed", {}) or {}) if isinstance(
        ctx.entry.get("fixed", {}), dict) else set()
    if key in ctx.entry:
        names = ctx.parameter_names(key, ctx.entry[key])
    else:
        names = [n for n, p in ctx.params.items() if p.ranged and n not in fixed_names]
        if not names:
            raise ctx.err(None, "no parameter to vary: give a parameter a range "
                          "(parameters.NAME.min and max)")
    if len(names) > max_count:
        which = "one parameter" if max_count == 1 else f"one or {max_count} parameters"
        raise ctx.err(key if key in ctx.entry else None,
                      f"varies {which}, got {', '.join(names)}: give {ctx.base}.{key} (the "
                      "others are fixed at their values)")
    return names


def _reduced(ctx: _Ctx, swept: list[str]) -> tuple[dict[str, float], Any]:
    others = [n for n in ctx.params if n not in swept]
    fixed = ctx.values("fixed", required=others, exclude=swept)
    psys = ctx.psys.subs({n: v[0] for n, v in fixed.items()}) if fixed else ctx.psys
    return {n: v[1] for n, v in fixed.items()}, psys


def _parse_sweep(ctx: _Ctx) -> dict[str, Any]:
    from .batch import BATCH_METHODS

    swept = _swept(ctx, "parameters", max_count=2)
    fixed, psys = _reduced(ctx, swept)
    e = ctx.entry
    method = e.get("method", "best")
    if method not in BATCH_METHODS:
        raise ctx.err("method", f"must be one of {', '.join(BATCH_METHODS)} (got {method!r})")
    exact = _bool(ctx.loc, e.get("exact", True), f"{ctx.base}.exact", "exact", "analysis")
    refine = _bool(ctx.loc, e.get("refine", True), f"{ctx.base}.refine", "refine", "analysis")
    xtol = 1e-10
    if "xtol" in e:
        _, xtol = _real(ctx.loc, e["xtol"], f"{ctx.base}.xtol", "xtol", "analysis")
        if xtol <= 0:
            raise ctx.err("xtol", f"must be positive (got {_g(xtol)})")
    return {"parameters": swept, "fixed": fixed, "system": psys, "method": method,
            "exact": exact, "refine": refine, "xtol": xtol}


def _parse_loci(ctx: _Ctx) -> dict[str, Any]:
    (name,) = _swept(ctx, "parameter", max_count=1)
    fixed, psys = _reduced(ctx, [name])
    p = ctx.params[name]
    num = min(p.num, _LOCI_NUM)
    if "num" in ctx.entry:
        num = _int(ctx.loc, ctx.entry["num"], f"{ctx.base}.num", "num", "analysis", 1)
    return {"parameter": name, "fixed": fixed, "system": psys, "num": num}


def _rename(exc: ModelError, section: str, base: str) -> ModelError:
    """'design.objective (line 9): ...' -> 'analysis[2].objective (line 9): ...'."""
    return ModelError(re.sub(rf"^{section}(?=[.\[ :]|$)", base, str(exc)))


def _parse_derive(ctx: _Ctx) -> dict[str, Any]:
    from .symbolic.study import _build as build_derive_study

    if not ctx.params:
        raise ctx.err(None, "a derive analysis needs at least one declared parameter")
    spec = {k: v for k, v in ctx.entry.items() if k in _DERIVE}
    target = spec.get("parameter")
    if target is None:
        free = [n for n in ctx.params if n not in (spec.get("fixed") or {})]
        ranged = [n for n in free if ctx.params[n].ranged]
        target = (free if len(free) == 1 else ranged if len(ranged) == 1 else [None])[0]
    p = ctx.params.get(target) if isinstance(target, str) else None
    if "fixed" not in spec and p is not None:
        spec["fixed"] = {n: q.raw_value for n, q in ctx.params.items()
                         if n != target and q.value is not None}
    if p is not None:
        fixed = spec.get("fixed")
        missing = [n for n in ctx.params if n != target and
                   not (isinstance(fixed, dict) and n in fixed)]
        if missing:
            raise ctx.err("fixed" if "fixed" in ctx.entry else None,
                          f"no value for parameter(s) {', '.join(missing)}: the sets in "
                          f"{target} need them fixed (give {ctx.base}.fixed or "
                          f"parameters.NAME.value)")
    if "domain" not in spec and p is not None and p.ranged and p.min < p.max:
        spec["domain"] = [p.raw_min, p.raw_max]
    data = {"parameters": _assumptions(ctx.params), "system": ctx.raw_system, "derive": spec}
    try:
        study = build_derive_study(ctx.blocks.located(ctx.k, "derive"), data)
    except ModelError as exc:
        raise _rename(exc, "derive", ctx.base) from None
    return {"study": study}


def _parse_design(ctx: _Ctx) -> dict[str, Any]:
    from .design.study import _build as build_design_study

    spec = {k: v for k, v in ctx.entry.items() if k in _DESIGN}
    problem = spec.get("problem")
    names = list(ctx.params) if problem == "max_asymmetry" else []
    fixed = ctx.values("fixed", required=names)
    free = {n: p for n, p in ctx.params.items() if n not in fixed}
    if "bounds" not in spec and problem != "max_asymmetry":
        bounds = {n: [p.raw_min, p.raw_max] for n, p in free.items()
                  if p.ranged and p.min < p.max}
        if bounds:
            spec["bounds"] = bounds
    # The design-study parser validates the [design] keys against the free parameters; the
    # matrices (already parsed) are substituted afterwards.
    data = {"parameters": _assumptions(free),
            "system": {"M": [[1]], "Kd": [[1]], "Kp": [[1]]}, "design": spec}
    try:
        study = build_design_study(ctx.blocks.located(ctx.k, "design"), data)
    except ModelError as exc:
        raise _rename(exc, "design", ctx.base) from None
    psys = ctx.psys.subs({n: v[0] for n, v in fixed.items()}) if fixed else ctx.psys
    study = replace(study, system=psys)
    return {"study": study, "fixed": {n: v[1] for n, v in fixed.items()}}


def _assumptions(params: dict[str, Parameter]) -> dict[str, dict[str, bool]]:
    return {n: {a: True for a in ("positive", "nonnegative") if getattr(p.symbol, f"is_{a}")}
            for n, p in params.items()}




def _parse_grasp(ctx: _Ctx) -> dict[str, Any]:
    from .grasp.wedge import DEFAULTS

    e, base = ctx.entry, ctx.base
    if ("wedge" in e) == ("file" in e):
        raise ctx.err(None, "give exactly one of wedge = { ... } (the wedge study) and "
                      "file = \"grasp.toml\" (a grasp description)")
    out: dict[str, Any] = {}
    if "wedge" in e:
        spec = e["wedge"]
        if not isinstance(spec, dict):
            raise ctx.err("wedge", f"must be a table of overrides, e.g. {{ mu = 0.9 }} (got "
                          f"{_type_name(spec)})")
        known = sorted(k for k in DEFAULTS if k != "law")
        params = {}
        for key, val in spec.items():
            where = f"{base}.wedge.{key}"
            if key not in known:
                raise ctx.loc.error(where, f"unknown wedge parameter (known: "
                                    f"{', '.join(known)})", "wedge", "analysis")
            _, x = _real(ctx.loc, val, where, "wedge", "analysis")
            if x <= 0 and key != "x_c":
                raise ctx.loc.error(where, f"must be positive (got {_g(x)})", "wedge",
                                    "analysis")
            params[key] = x
        out["wedge"] = params
        out["n"] = _int(ctx.loc, e.get("n", 41), f"{base}.n", "n", "analysis", 2)
        out["phi_max_deg"] = None
        if "phi_max_deg" in e:
            _, top = _real(ctx.loc, e["phi_max_deg"], f"{base}.phi_max_deg", "phi_max_deg",
                           "analysis")
            if top <= 0:
                raise ctx.err("phi_max_deg", f"must be positive (got {_g(top)})")
            out["phi_max_deg"] = top
    else:
        if "n" in e or "phi_max_deg" in e:
            raise ctx.err("n" if "n" in e else "phi_max_deg", "only for the wedge study")
        if not isinstance(e["file"], str) or not e["file"]:
            raise ctx.err("file", f"must be a file name (got {_type_name(e['file'])})")
        from .grasp.study import load_grasp_study

        path = Path(e["file"])
        if not path.is_absolute():
            path = ctx.directory / path
        try:
            out["study"] = load_grasp_study(path)
        except ModelError as exc:
            raise ctx.err("file", str(exc)) from None
        out["file"] = e["file"]
    out["preload"] = None
    if "preload" in e:
        out["preload"] = _parse_preload(ctx, e["preload"], wedge="wedge" in e)
    return out


def _parse_preload(ctx: _Ctx, spec: Any, *, wedge: bool) -> dict[str, Any]:
    from .grasp.synthesis import KINDS

    base = f"{ctx.base}.preload"
    if not isinstance(spec, dict):
        raise ctx.err("preload", f"must be a table, e.g. {{ kind = \"force\" }} (got "
                      f"{_type_name(spec)})")
    for key in spec:
        if key not in _PRELOAD:
            raise ctx.loc.error(f"{base}.{key}", f"unknown key (allowed: "
                                f"{', '.join(sorted(_PRELOAD))})", "preload", "analysis")
    kind = spec.get("kind", "force")
    if kind not in KINDS:
        raise ctx.loc.error(f"{base}.kind", f"must be one of {', '.join(KINDS)} (got {kind!r})",
                            "preload", "analysis")
    out: dict[str, Any] = {"kind": kind, "scale": None, "n_grid": 21, "phi_deg": None}
    if "scale" in spec:
        sc = spec["scale"]
        if not isinstance(sc, list) or len(sc) != 2:
            raise ctx.loc.error(f"{base}.scale", "must be [lo, hi]", "preload", "analysis")
        lo, hi = (_real(ctx.loc, v, f"{base}.scale[{i}]", "preload", "analysis")[1]
                  for i, v in enumerate(sc))
        if not 0 <= lo < hi:
            raise ctx.loc.error(f"{base}.scale", f"is empty or negative: need 0 <= lo < hi (got "
                                f"[{_g(lo)}, {_g(hi)}])", "preload", "analysis")
        out["scale"] = (lo, hi)
    if "n_grid" in spec:
        out["n_grid"] = _int(ctx.loc, spec["n_grid"], f"{base}.n_grid", "preload", "analysis",
                             2)
    if wedge:
        if "phi_deg" not in spec:
            raise ctx.loc.error(f"{base}.phi_deg", "missing: the head angle [deg] of the wedge "
                                "grasp whose preload is scaled", "preload", "analysis")
        _, phi = _real(ctx.loc, spec["phi_deg"], f"{base}.phi_deg", "preload", "analysis")
        if phi < 0:
            raise ctx.loc.error(f"{base}.phi_deg", f"must be >= 0 (got {_g(phi)})", "preload",
                                "analysis")
        out["phi_deg"] = phi
    elif "phi_deg" in spec:
        raise ctx.loc.error(f"{base}.phi_deg", "only for the wedge study", "preload",
                            "analysis")
    return out


_PARSERS = {"certify": _parse_certify, "sweep": _parse_sweep, "derive": _parse_derive,
            "design": _parse_design, "grasp": _parse_grasp, "loci": _parse_loci}


# ---------------------------------------------------------------------------------------------
# running and reporting: asymdesign.studies (re-exported), the command: asymdesign.cli
# ---------------------------------------------------------------------------------------------
def _g(x: Any, digits: int = 6) -> str:
    from .report.format import fmt

    return fmt(x, digits)


from .cli import add_study_parser, run_study_command  # noqa: E402
from .cli import study_main as main  # noqa: E402
from .studies import AnalysisResult, StudyResult, run_study  # noqa: E402

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
