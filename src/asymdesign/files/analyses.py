"""Full study files: ``[parameters]`` with ranges and values, and the ``[[analysis]]`` tables.

A study file (``asymdesign study FILE``, schema in ``docs/study.md``) declares parameters with
ranges (``s = { min = 0, max = 4, num = 201, value = 0.25 }``), a parametric ``[system]`` (read
by :func:`asymdesign.files.parse_header`) and a list of analyses. This module validates the
parameters (:func:`parse_study_parameters`), the keys every analysis shares
(:func:`analysis_entries`: ``type``, ``name``, ``title``) and each analysis type's own keys, one
parser per type (:data:`ANALYSIS_PARSERS`): ``certify``, ``sweep``, ``loci``, ``derive``,
``design``, ``grasp`` and ``rotor``. The parsers return plain validated data;
:mod:`asymdesign.studies.load` builds the systems and studies from it.

Messages: ``"analysis[k].<key> (line N): <why>"``, the line found inside the k-th
``[[analysis]]`` block (:meth:`asymdesign.files.Located.block`).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ModelError
from .header import ASSUMPTIONS
from .locate import Located, type_name
from .ranges import DEPRECATED_RANGE_KEYS, RANGE_KEYS, parse_range
from .sections import (
    DERIVE_KEYS,
    DESIGN_KEYS,
    DeriveSection,
    DesignSection,
    parse_derive_section,
    parse_design_section,
)
from .values import boolean, format_number, integer, name_list, real

__all__ = [
    "ANALYSIS_KEYS",
    "ANALYSIS_TYPES",
    "COMMON_KEYS",
    "DEFAULT_NUM",
    "NEEDS_SYSTEM",
    "PARAMETER_KEYS",
    "RESERVED_NAMES",
    "STUDY_KEYS",
    "AnalysisContext",
    "AnalysisEntry",
    "Parameter",
    "analysis_entries",
    "parameter_assumptions",
    "parse_certify_analysis",
    "parse_derive_analysis",
    "parse_design_analysis",
    "parse_grasp_analysis",
    "parse_loci_analysis",
    "parse_rotor_analysis",
    "parse_study_parameters",
    "parse_sweep_analysis",
]

#: Analysis types of ``[[analysis]]`` tables, in the order of the schema.
ANALYSIS_TYPES = ("certify", "sweep", "derive", "design", "grasp", "loci", "rotor")
#: Top-level keys of a study file.
STUDY_KEYS = ("name", "description", "parameters", "system", "analysis")
#: Keys of a study parameter (with the deprecated range spellings ``start`` and ``stop``).
PARAMETER_KEYS = (*ASSUMPTIONS, *RANGE_KEYS, "unit", "value")
#: ``num`` of a range that does not give it.
DEFAULT_NUM = 101
#: Keys of every analysis.
COMMON_KEYS = ("type", "name", "title")
#: Keys of each analysis type (besides :data:`COMMON_KEYS`).
ANALYSIS_KEYS: dict[str, tuple[str, ...]] = {
    "certify": ("at", "rtol"),
    "sweep": ("parameters", "fixed", "exact", "method", "refine", "xtol", "proof"),
    "derive": DERIVE_KEYS,
    "design": (*DESIGN_KEYS, "fixed"),
    "grasp": ("wedge", "file", "n", "phi_max_deg", "preload"),
    "loci": ("parameter", "fixed", "num"),
    "rotor": ("ross", "jeffcott", "speeds", "modes", "speed", "node", "q_max", "n_grid",
              "rtol", "proof", "proof_time_budget"),
}
#: Analysis types that need a ``[system]``.
NEEDS_SYSTEM = ("certify", "sweep", "derive", "design", "loci")
#: Output names an analysis may not take.
RESERVED_NAMES = ("results", "report", "derivation")
_PRELOAD = ("kind", "scale", "n_grid", "phi_deg")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]*$")
_LOCI_NUM = 51


# ------------------------------------------------------------------------------------ parameters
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
    num: int = DEFAULT_NUM
    unit: str | None = None
    value: Any = None  # exact SymPy value, or None
    raw_min: Any = field(default=None, repr=False)
    raw_max: Any = field(default=None, repr=False)
    raw_value: Any = field(default=None, repr=False)

    @property
    def ranged(self) -> bool:
        """True when the parameter has a range (``min`` and ``max``)."""
        return self.min is not None

    def axis(self, num: int | None = None) -> np.ndarray:
        """``np.linspace(min, max, num)`` (the parameter's ``num`` by default)."""
        if not self.ranged:
            raise ModelError(f"parameter {self.name} has no range (give min and max)")
        return np.linspace(self.min, self.max, self.num if num is None else num)

    def label(self, value: float) -> str:
        """``"s = 0.25 N/m"``."""
        return f"{self.name} = {format_number(value)}" + (f" {self.unit}" if self.unit else "")

    def to_dict(self) -> dict[str, Any]:
        """Plain data: the range, unit, value (float) and assumptions."""
        assumptions = [a for a in ("positive", "nonnegative") if getattr(self.symbol, f"is_{a}")]
        return {"min": self.min, "max": self.max, "num": self.num if self.ranged else None,
                "unit": self.unit,
                "value": None if self.value is None else float(self.value),
                "assumptions": assumptions or ["real"]}


def parameter_assumptions(loc: Located, spec: Mapping[str, Any]) -> dict[str, Any]:
    """The assumption tables of ``[parameters]`` (for :func:`asymdesign.files.parse_header`),
    after refusing unknown keys of each parameter."""
    allowed = set(PARAMETER_KEYS) | set(DEPRECATED_RANGE_KEYS)
    out: dict[str, Any] = {}
    for name, pspec in spec.items():
        if isinstance(pspec, dict):
            for key in pspec:  # inline table: the line is the parameter's
                if key not in allowed:
                    raise loc.error(f"parameters.{name}.{key}", "unknown key (allowed: "
                                    f"{', '.join(sorted(PARAMETER_KEYS))})", name, "parameters")
            out[name] = {k: v for k, v in pspec.items() if k in ASSUMPTIONS}
        else:
            out[name] = pspec  # parse_parameters names the error
    return out


def parse_study_parameters(loc: Located, spec: Mapping[str, Any],
                           symbols: Mapping[str, Any]) -> dict[str, Parameter]:
    """The parameters of a study: ranges, units and values of the declared ``symbols``.

    Parameters
    ----------
    loc : Located
    spec : mapping
        The ``[parameters]`` table.
    symbols : mapping of str to sympy.Symbol
        The declared symbols (:func:`asymdesign.files.parse_header`).

    Returns
    -------
    dict of str to Parameter

    Raises
    ------
    ModelError
        ``"parameters.<name>.<key> (line N): <why>"``: a range without both ends, an empty
        range, a non-integer ``num``, a value or minimum outside the declared sign.
    """
    return {name: _parameter(loc, name, spec[name], symbols[name]) for name in symbols}


def _parameter(loc: Located, name: str, spec: dict[str, Any], symbol: Any) -> Parameter:
    where = f"parameters.{name}"

    def err(key: str, why: str) -> ModelError:
        return loc.error(f"{where}.{key}", why, name, "parameters")

    rng = parse_range(loc, spec, where, name, "parameters", default_num=DEFAULT_NUM)
    unit = spec.get("unit")
    if unit is not None and not isinstance(unit, str):
        raise err("unit", f"must be a string (got {type_name(unit)})")
    value = None
    if "value" in spec:
        value, _ = real(loc, spec["value"], f"{where}.value", name, "parameters")
    lo = None if rng is None else rng.min
    for flag, test in (("positive", lambda x: x > 0), ("nonnegative", lambda x: x >= 0)):
        if not getattr(symbol, f"is_{flag}"):
            continue
        for key, x in (("min", lo), ("value", None if value is None else float(value))):
            if x is not None and not test(x):
                raise err(key, f"parameter {name} is declared {flag} but {key} = "
                          f"{format_number(x)}")
    if rng is None:
        return Parameter(name, symbol, None, None, DEFAULT_NUM, unit, value, None, None,
                         spec.get("value"))
    return Parameter(name, symbol, rng.min, rng.max, rng.num, unit, value, rng.raw_min,
                     rng.raw_max, spec.get("value"))


# ------------------------------------------------------------------------------------ analyses
@dataclass(frozen=True)
class AnalysisContext:
    """One ``[[analysis]]`` table and what its parser needs.

    Attributes
    ----------
    k : int
        Its index.
    base : str
        Its key path, ``analysis[k]``.
    loc : Located
        Its block alone (:meth:`Located.block`), lines looked up in section ``analysis``.
    header_line : int or None
        The line of its ``[[analysis]]`` header.
    params : dict of str to Parameter
    entry : dict
        Its keys.
    directory : Path
        Of the study file (relative file names).
    """

    k: int
    base: str
    loc: Located
    header_line: int | None
    params: dict[str, Parameter]
    entry: dict[str, Any]
    directory: Path = field(default_factory=Path.cwd)

    def err(self, key: str | None, why: str) -> ModelError:
        """``"analysis[k].<key> (line N): <why>"`` (the header's line when ``key`` is None)."""
        if key is None:
            line = self.header_line
            return ModelError(f"{self.base}{f' (line {line})' if line else ''}: {why}")
        return self.loc.error(f"{self.base}.{key}", why, key, "analysis")

    def real(self, key: str, where: str | None = None) -> float:
        """The float value of ``entry[key]`` (number or expression string)."""
        return real(self.loc, self.entry[key], where or f"{self.base}.{key}", key, "analysis")[1]

    def values(self, key: str, *, required: Sequence[str] = (), exclude: Sequence[str] = ()
               ) -> dict[str, tuple[Any, float]]:
        """``key = { name = value }`` (exact, float) completed by the parameters' values for
        ``required`` names; ModelError naming missing ones."""
        spec = self.entry.get(key, {})
        if not isinstance(spec, dict):
            raise self.err(key, f"must be a table {{ name = value }} (got {type_name(spec)})")
        out: dict[str, tuple[Any, float]] = {}
        for name, raw in spec.items():
            where = f"{self.base}.{key}.{name}"
            if name not in self.params:
                raise self.loc.error(where, f"unknown parameter (declared: "
                                     f"{', '.join(self.params) or 'none'})", key, "analysis")
            if name in exclude:
                raise self.loc.error(where, "is swept by this analysis; it cannot also be "
                                     "fixed", key, "analysis")
            out[name] = real(self.loc, raw, where, key, "analysis")
            self._check_sign(self.params[name], out[name][1], where, key)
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

    def _check_sign(self, p: Parameter, x: float, where: str, key: str) -> None:
        for flag, ok in (("positive", x > 0), ("nonnegative", x >= 0)):
            if getattr(p.symbol, f"is_{flag}") and not ok:
                raise self.loc.error(where, f"parameter {p.name} is declared {flag} (got "
                                     f"{format_number(x)})", key, "analysis")

    def parameter_names(self, key: str, value: Any) -> list[str]:
        """``"s"`` or ``["s", "d"]``: distinct declared parameters that have a range."""
        names = name_list(value)
        if names is None:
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

    def swept(self, key: str, *, max_count: int) -> list[str]:
        """The parameters varied by the analysis: ``entry[key]``, by default every ranged
        parameter that is not fixed; at most ``max_count``."""
        fixed = self.entry.get("fixed", {})
        fixed_names = set(fixed or {}) if isinstance(fixed, dict) else set()
        if key in self.entry:
            names = self.parameter_names(key, self.entry[key])
        else:
            names = [n for n, p in self.params.items() if p.ranged and n not in fixed_names]
            if not names:
                raise self.err(None, "no parameter to vary: give a parameter a range "
                               "(parameters.NAME.min and max)")
        if len(names) > max_count:
            which = "one parameter" if max_count == 1 else f"one or {max_count} parameters"
            raise self.err(key if key in self.entry else None,
                           f"varies {which}, got {', '.join(names)}: give {self.base}.{key} "
                           "(the others are fixed at their values)")
        return names

    def fixed_others(self, swept: Sequence[str]) -> dict[str, tuple[Any, float]]:
        """Values (exact, float) of every parameter not in ``swept`` (``fixed`` or value)."""
        others = [n for n in self.params if n not in swept]
        return self.values("fixed", required=others, exclude=swept)


@dataclass(frozen=True)
class AnalysisEntry:
    """One ``[[analysis]]`` table after its common keys are checked."""

    index: int
    type: str
    name: str
    title: str | None
    context: AnalysisContext


def analysis_entries(loc: Located, data: Mapping[str, Any], params: dict[str, Parameter], *,
                     has_system: bool, directory: Path) -> list[AnalysisEntry]:
    """Check the ``[[analysis]]`` tables' common keys: type, allowed keys, names, titles.

    Parameters
    ----------
    loc : Located
        The whole study file.
    data : mapping
        The decoded file.
    params : dict of str to Parameter
    has_system : bool
        Whether the file has a ``[system]`` (refuse analyses that need one otherwise).
    directory : Path
        Of the study file.

    Returns
    -------
    list of AnalysisEntry
        In the file's order; each analysis's keys are then read by its type's parser.
    """
    entries = data.get("analysis")
    if entries is None:
        raise ModelError("analysis: missing (give one or more [[analysis]] tables)")
    if not isinstance(entries, list) or not entries or \
            not all(isinstance(e, dict) for e in entries):
        raise loc.error("analysis", "must be one or more [[analysis]] tables", "analysis")
    types = [e.get("type") for e in entries]
    seen: dict[str, int] = {}
    out: list[AnalysisEntry] = []
    for k, entry in enumerate(entries):
        ctx = AnalysisContext(k, f"analysis[{k}]", loc.block("analysis", k),
                              loc.header_line("analysis", k), params, entry, directory)
        kind = entry.get("type")
        if kind is None:
            raise ctx.err(None, f"missing key 'type' (one of {', '.join(ANALYSIS_TYPES)})")
        if kind not in ANALYSIS_TYPES:
            raise ctx.err("type", f"unknown analysis type {kind!r} (known: "
                          f"{', '.join(ANALYSIS_TYPES)})")
        allowed = set(COMMON_KEYS) | set(ANALYSIS_KEYS[kind])
        for key in entry:
            if key not in allowed:
                raise ctx.err(key, f"unknown key for a {kind} analysis (allowed: "
                              f"{', '.join(sorted(allowed))})")
        for key in ("name", "title"):
            if key in entry and not isinstance(entry[key], str):
                raise ctx.err(key, f"must be a string (got {type_name(entry[key])})")
        if "name" in entry:
            name = entry["name"]
            if not _NAME.match(name):
                raise ctx.err("name", f"{name!r} must be letters, digits, '_' or '-' (it names "
                              "the output files)")
        else:
            seen[kind] = seen.get(kind, 0) + 1
            name = kind if types.count(kind) == 1 else f"{kind}_{seen[kind]}"
        if name in {a.name for a in out} or name in RESERVED_NAMES:
            raise ctx.err("name" if "name" in entry else None,
                          f"analysis name {name!r} is already used; give each analysis its own "
                          "name")
        if kind in NEEDS_SYSTEM and not has_system:
            raise ctx.err(None, f"a {kind} analysis needs a [system] table")
        out.append(AnalysisEntry(k, kind, name, entry.get("title"), ctx))
    return out


def parse_certify_analysis(ctx: AnalysisContext, *, default_rtol: float) -> dict[str, Any]:
    """``at`` (points: every parameter's float value) and ``rtol``."""
    at = ctx.entry.get("at", {})
    tables = at if isinstance(at, list) else [at]
    if not tables or not all(isinstance(t, dict) for t in tables):
        raise ctx.err("at", "must be a table { name = value } or a list of such tables")
    points = []
    for t in tables:
        sub = replace(ctx, entry={"at": t})
        points.append({n: v[1] for n, v in sub.values("at", required=list(ctx.params)).items()})
    rtol = default_rtol
    if "rtol" in ctx.entry:
        rtol = ctx.real("rtol")
        if not 0 <= rtol < 1:
            raise ctx.err("rtol", f"must satisfy 0 <= rtol < 1 (got {format_number(rtol)})")
    return {"points": points, "rtol": rtol}


def parse_sweep_analysis(ctx: AnalysisContext, *, methods: Sequence[str]) -> dict[str, Any]:
    """``parameters`` (one or two swept), ``fixed`` (exact, float) and the options.

    ``proof`` is ``"auto"`` when not given (prove the range when the swept family is affine),
    else the boolean given (``true``: required, checked when the system is known).
    """
    swept = ctx.swept("parameters", max_count=2)
    fixed = ctx.fixed_others(swept)
    e = ctx.entry
    method = e.get("method", "best")
    if method not in methods:
        raise ctx.err("method", f"must be one of {', '.join(methods)} (got {method!r})")
    exact = boolean(ctx.loc, e.get("exact", True), f"{ctx.base}.exact", "exact", "analysis")
    refine = boolean(ctx.loc, e.get("refine", True), f"{ctx.base}.refine", "refine", "analysis")
    xtol = 1e-10
    if "xtol" in e:
        xtol = ctx.real("xtol")
        if xtol <= 0:
            raise ctx.err("xtol", f"must be positive (got {format_number(xtol)})")
    proof: bool | str = "auto"
    if "proof" in e:
        proof = boolean(ctx.loc, e["proof"], f"{ctx.base}.proof", "proof", "analysis")
    return {"parameters": swept, "fixed": fixed, "method": method, "exact": exact,
            "refine": refine, "xtol": xtol, "proof": proof}


def parse_loci_analysis(ctx: AnalysisContext) -> dict[str, Any]:
    """``parameter`` (one swept), ``fixed`` (exact, float) and ``num``."""
    (name,) = ctx.swept("parameter", max_count=1)
    fixed = ctx.fixed_others([name])
    num = min(ctx.params[name].num, _LOCI_NUM)
    if "num" in ctx.entry:
        num = integer(ctx.loc, ctx.entry["num"], f"{ctx.base}.num", "num", "analysis", 1)
    return {"parameter": name, "fixed": fixed, "num": num}


def parse_derive_analysis(ctx: AnalysisContext, symbols: Mapping[str, Any], *,
                          methods: Sequence[str]) -> DeriveSection:
    """The ``[derive]`` keys of a derive analysis, with the study's defaults: ``parameter``
    the only free (or ranged) one, ``fixed`` the others' values, ``domain`` its range."""
    if not ctx.params:
        raise ctx.err(None, "a derive analysis needs at least one declared parameter")
    spec = {k: v for k, v in ctx.entry.items() if k in DERIVE_KEYS}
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
    return parse_derive_section(ctx.loc, spec, symbols, methods=methods, path=ctx.base,
                                section="analysis")


def parse_design_analysis(ctx: AnalysisContext, *, problems: Sequence[str],
                          methods: Sequence[str]
                          ) -> tuple[DesignSection, dict[str, tuple[Any, float]]]:
    """The ``[design]`` keys of a design analysis and its ``fixed`` values (exact, float).

    ``max_asymmetry`` fixes every parameter (by default at its value); ``bounds`` default to
    the free parameters' ranges.
    """
    spec = {k: v for k, v in ctx.entry.items() if k in DESIGN_KEYS}
    problem = spec.get("problem")
    names = list(ctx.params) if problem == "max_asymmetry" else []
    fixed = ctx.values("fixed", required=names)
    free = {n: p for n, p in ctx.params.items() if n not in fixed}
    if "bounds" not in spec and problem != "max_asymmetry":
        bounds = {n: [p.raw_min, p.raw_max] for n, p in free.items()
                  if p.ranged and p.min < p.max}
        if bounds:
            spec["bounds"] = bounds
    symbols = {n: p.symbol for n, p in free.items()}
    section = parse_design_section(ctx.loc, spec, symbols, problems=problems, methods=methods,
                                   path=ctx.base, section="analysis")
    return section, fixed


def parse_grasp_analysis(ctx: AnalysisContext, *, wedge_keys: Sequence[str],
                         kinds: Sequence[str]) -> dict[str, Any]:
    """A grasp analysis: ``wedge`` overrides (floats) with ``n`` and ``phi_max_deg``, or a
    ``file`` (its ``path``, relative to the study), and the ``preload`` options."""
    e, base = ctx.entry, ctx.base
    if ("wedge" in e) == ("file" in e):
        raise ctx.err(None, "give exactly one of wedge = { ... } (the wedge study) and "
                      "file = \"grasp.toml\" (a grasp description)")
    out: dict[str, Any] = {}
    if "wedge" in e:
        spec = e["wedge"]
        if not isinstance(spec, dict):
            raise ctx.err("wedge", f"must be a table of overrides, e.g. {{ mu = 0.9 }} (got "
                          f"{type_name(spec)})")
        known = sorted(wedge_keys)
        params = {}
        for key, val in spec.items():
            where = f"{base}.wedge.{key}"
            if key not in known:
                raise ctx.loc.error(where, f"unknown wedge parameter (known: "
                                    f"{', '.join(known)})", "wedge", "analysis")
            _, x = real(ctx.loc, val, where, "wedge", "analysis")
            if x <= 0 and key != "x_c":
                raise ctx.loc.error(where, f"must be positive (got {format_number(x)})",
                                    "wedge", "analysis")
            params[key] = x
        out["wedge"] = params
        out["n"] = integer(ctx.loc, e.get("n", 41), f"{base}.n", "n", "analysis", 2)
        out["phi_max_deg"] = None
        if "phi_max_deg" in e:
            top = ctx.real("phi_max_deg")
            if top <= 0:
                raise ctx.err("phi_max_deg", f"must be positive (got {format_number(top)})")
            out["phi_max_deg"] = top
    else:
        if "n" in e or "phi_max_deg" in e:
            raise ctx.err("n" if "n" in e else "phi_max_deg", "only for the wedge study")
        if not isinstance(e["file"], str) or not e["file"]:
            raise ctx.err("file", f"must be a file name (got {type_name(e['file'])})")
        path = Path(e["file"])
        out["path"] = path if path.is_absolute() else ctx.directory / path
        out["file"] = e["file"]
    out["preload"] = None
    if "preload" in e:
        out["preload"] = _preload(ctx, e["preload"], kinds, wedge="wedge" in e)
    return out


def _preload(ctx: AnalysisContext, spec: Any, kinds: Sequence[str], *,
             wedge: bool) -> dict[str, Any]:
    base = f"{ctx.base}.preload"

    def err(key: str, why: str) -> ModelError:
        return ctx.loc.error(f"{base}.{key}" if key else base, why, "preload", "analysis")

    if not isinstance(spec, dict):
        raise ctx.err("preload", f"must be a table, e.g. {{ kind = \"force\" }} (got "
                      f"{type_name(spec)})")
    for key in spec:
        if key not in _PRELOAD:
            raise err(key, f"unknown key (allowed: {', '.join(sorted(_PRELOAD))})")
    kind = spec.get("kind", "force")
    if kind not in kinds:
        raise err("kind", f"must be one of {', '.join(kinds)} (got {kind!r})")
    out: dict[str, Any] = {"kind": kind, "scale": None, "n_grid": 21, "phi_deg": None}
    if "scale" in spec:
        sc = spec["scale"]
        if not isinstance(sc, list) or len(sc) != 2:
            raise err("scale", "must be [lo, hi]")
        lo, hi = (real(ctx.loc, v, f"{base}.scale[{i}]", "preload", "analysis")[1]
                  for i, v in enumerate(sc))
        if not 0 <= lo < hi:
            raise err("scale", f"is empty or negative: need 0 <= lo < hi (got "
                      f"[{format_number(lo)}, {format_number(hi)}])")
        out["scale"] = (lo, hi)
    if "n_grid" in spec:
        out["n_grid"] = integer(ctx.loc, spec["n_grid"], f"{base}.n_grid", "preload",
                                "analysis", 2)
    if wedge:
        if "phi_deg" not in spec:
            raise err("phi_deg", "missing: the head angle [deg] of the wedge grasp whose "
                      "preload is scaled")
        _, phi = real(ctx.loc, spec["phi_deg"], f"{base}.phi_deg", "preload", "analysis")
        if phi < 0:
            raise err("phi_deg", f"must be >= 0 (got {format_number(phi)})")
        out["phi_deg"] = phi
    elif "phi_deg" in spec:
        raise err("phi_deg", "only for the wedge study")
    return out


_JEFFCOTT = ("m", "k", "c_ext", "c_int")


def parse_rotor_analysis(ctx: AnalysisContext, *, examples: Sequence[str]) -> dict[str, Any]:
    """A rotor analysis: the model (``ross = "<example>"``, one of ``examples``, or
    ``jeffcott = { m, k, c_ext, c_int }``), the speed range ``speeds = { min, max, num }``
    (rad/s: the stability map and the threshold speed), ``modes`` (of the map), and the
    ``speed`` (rad/s) of the modal table and of the cross-coupling threshold at ``node``
    (with ``q_max``, ``n_grid``, ``rtol``, ``proof``, ``proof_time_budget``)."""
    e, base = ctx.entry, ctx.base
    if ("ross" in e) == ("jeffcott" in e):
        raise ctx.err(None, "give exactly one model: ross = \"rotor_example_with_damping\" (a "
                      "ROSS example) or jeffcott = { m = 1, k = 100, c_ext = 0.2, c_int = 0.1 }")
    out: dict[str, Any] = {"ross": None, "jeffcott": None}
    if "ross" in e:
        if e["ross"] not in examples:
            raise ctx.err("ross", f"must be one of {', '.join(examples)} (got {e['ross']!r})")
        out["ross"] = e["ross"]
    else:
        spec = e["jeffcott"]
        if not isinstance(spec, dict):
            raise ctx.err("jeffcott", f"must be a table {{ m = .., k = .. }} (got "
                          f"{type_name(spec)})")
        vals = {}
        for key, raw in spec.items():
            where = f"{base}.jeffcott.{key}"
            if key not in _JEFFCOTT:
                raise ctx.loc.error(where, f"unknown key (allowed: {', '.join(_JEFFCOTT)})",
                                    "jeffcott", "analysis")
            _, x = real(ctx.loc, raw, where, "jeffcott", "analysis")
            if x < 0 or (x == 0 and key in ("m", "k")):
                raise ctx.loc.error(where, f"must be {'positive' if key in ('m', 'k') else '>= 0'}"
                                    f" (got {format_number(x)})", "jeffcott", "analysis")
            vals[key] = x
        out["jeffcott"] = vals
    if "speeds" not in e or not isinstance(e["speeds"], dict):
        raise ctx.err("speeds" if "speeds" in e else None,
                      "give speeds = { min = 0, max = 1000, num = 21 } (rad/s)")
    rng = parse_range(ctx.loc, e["speeds"], f"{base}.speeds", "speeds", "analysis",
                      default_num=21, exclusive=True)
    if rng is None or rng.min < 0 or rng.num < 2:
        raise ctx.err("speeds", "needs min >= 0, max > min and num >= 2 (rad/s)")
    out["speeds"] = (float(rng.min), float(rng.max), int(rng.num))
    out["modes"] = integer(ctx.loc, e.get("modes", 6), f"{base}.modes", "modes", "analysis", 1)
    out["speed"] = None
    if "speed" in e:
        out["speed"] = ctx.real("speed")
        if out["speed"] < 0:
            raise ctx.err("speed", f"must be >= 0 rad/s (got {format_number(out['speed'])})")
    out["node"] = None
    if "node" in e:
        out["node"] = integer(ctx.loc, e["node"], f"{base}.node", "node", "analysis", 0)
        if out["speed"] is None:
            raise ctx.err("node", "the cross-coupling threshold needs the speed: give speed")
    out["q_max"] = None
    if "q_max" in e:
        out["q_max"] = ctx.real("q_max")
        if out["q_max"] <= 0:
            raise ctx.err("q_max", f"must be positive (got {format_number(out['q_max'])})")
    out["n_grid"] = integer(ctx.loc, e.get("n_grid", 21), f"{base}.n_grid", "n_grid",
                            "analysis", 2)
    out["rtol"] = 1e-6
    if "rtol" in e:
        out["rtol"] = ctx.real("rtol")
        if not 0 < out["rtol"] < 0.5:
            raise ctx.err("rtol", f"must be in (0, 0.5) (got {format_number(out['rtol'])})")
    out["proof"] = boolean(ctx.loc, e.get("proof", True), f"{base}.proof", "proof", "analysis")
    out["proof_time_budget"] = None
    if "proof_time_budget" in e:
        out["proof_time_budget"] = ctx.real("proof_time_budget")
        if out["proof_time_budget"] <= 0:
            raise ctx.err("proof_time_budget", "must be positive (seconds)")
    return out
