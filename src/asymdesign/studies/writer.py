"""The writer of a study run: files in the output directory, recorded by relative name."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["Writer", "chart_stem", "csv_cell"]


def chart_stem(name: str, kind: str) -> str:
    """The file stem of an analysis' chart: ``<name>_<kind>``, or ``name`` itself when it
    already ends with the kind (an analysis ``loci`` of type loci writes ``loci.png``, not
    ``loci_loci.png``)."""
    return name if name == kind or name.endswith(f"_{kind}") else f"{name}_{kind}"


class Writer:
    """Writes files into the output directory and records them (relative names)."""

    def __init__(self, outdir: Path):
        self.dir = outdir
        self.files: list[str] = []

    def _add(self, name: str) -> str:
        if name not in self.files:
            self.files.append(name)
        return name

    def csv(self, name: str, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
        """Write a CSV table (cells through :func:`csv_cell`); return its name."""
        with open(self.dir / name, "w", encoding="utf-8", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(list(header))
            w.writerows([[csv_cell(v) for v in row] for row in rows])
        return self._add(name)

    def sweep_csv(self, name: str, result: Any) -> str:
        """Write every point of a sweep (``SweepResult.to_csv``); return its name."""
        result.to_csv(self.dir / name)
        return self._add(name)

    def chart(self, stem: str, fig_or_ax: Any) -> tuple[str, str]:
        """Save a chart as ``stem.png`` (110 dpi) and ``stem.svg``; return both names."""
        from ..plot import save

        save(fig_or_ax, self.dir / f"{stem}.png", dpi=110)
        save(fig_or_ax, self.dir / f"{stem}.svg")
        return self._add(f"{stem}.png"), self._add(f"{stem}.svg")

    def text(self, name: str, text: str) -> str:
        """Write a UTF-8 text file; return its name."""
        (self.dir / name).write_text(text, encoding="utf-8")
        return self._add(name)


def csv_cell(v: Any) -> Any:
    """A CSV cell: ``""`` for None, ``true``/``false``, floats by ``repr`` (round-trip)."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return v
