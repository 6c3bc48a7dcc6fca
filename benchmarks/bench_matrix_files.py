"""Load a 1e5-DOF finite-element-like model from matrix files and certify it.

The model is ``asymdesign.examples.friction_chain(n / 2)`` (a banded chain, 2 DOF per node,
diagonal mass, Laplacian-plus-ground stiffness and damping, friction coupling ``Kp[u_i, v_i] =
mu k_n``: the nonsymmetric part). It is written once to ``--dir`` in each format (Matrix Market
with ``M`` and ``Kd`` stored as symmetric triangles; MATLAB v5 ``.mat`` with sparse variables; a
``scipy.sparse.save_npz`` archive per matrix; Abaqus ``*MATRIX INPUT`` lines, one triangle of
``M``/``Kd`` and every entry of ``Kp``, marked ``symmetric = false`` since its friction entries
have no mirror entry) with one system file each. Then, each in a fresh
subprocess (so the peak resident memory, ``ru_maxrss``, is that phase's alone):

* ``in-memory``: build the same System with ``friction_chain`` (the baseline), then
  ``asymdesign.certify(system)``;
* ``<format>``: ``asymdesign.files.load_system(<system file>)``, then ``certify``.

Times are ``time.perf_counter`` of one run. ``rss_import_MB`` is the interpreter with numpy, scipy
and asymdesign imported. Nothing is asserted: this is a measurement. Usage::

    python benchmarks/bench_matrix_files.py                    # n = 100 000, every format
    python benchmarks/bench_matrix_files.py --n 20000 --formats mtx abaqus
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.io as sio
import scipy.sparse as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from asymdesign.examples import friction_chain  # noqa: E402

FORMATS = ("mtx", "mat", "npz", "abaqus")

_CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, {src!r})
import numpy, scipy.io, scipy.sparse
import asymdesign as ad
from asymdesign.criteria import use_sparse_path
from asymdesign.examples import friction_chain
from asymdesign.files import read_system_file
out = {{"rss_import_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}}
t0 = time.perf_counter()
if {what!r} == "in-memory":
    system = friction_chain({nodes})
else:
    loaded = read_system_file({toml!r})
    system = loaded.system
    out["labels"] = None if loaded.dof_labels is None else len(loaded.dof_labels)
out["load_s"] = time.perf_counter() - t0
out["rss_loaded_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
t0 = time.perf_counter(); c = ad.certify(system); out["certify_s"] = time.perf_counter() - t0
out.update(n=system.n, verdict=c.verdict, method=c.method,
           path="sparse" if use_sparse_path(system) else "dense")
out["peak_rss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


def _abaqus_lines(path: Path, A: sp.csr_matrix, one_triangle: bool) -> None:
    """Abaqus ``*MATRIX INPUT`` lines; DOF ``2k`` / ``2k+1`` are node ``k+1``, dofs 1 / 2."""
    coo = sp.coo_matrix(A)
    keep = coo.row >= coo.col if one_triangle else np.ones(coo.nnz, dtype=bool)
    r, c, v = coo.row[keep], coo.col[keep], coo.data[keep]
    table = np.column_stack([r // 2 + 1, r % 2 + 1, c // 2 + 1, c % 2 + 1])
    with open(path, "w", encoding="ascii") as fh:
        fh.write("** asymdesign benchmark: *MATRIX INPUT layout\n")
        for (a, b, d, e), x in zip(table.tolist(), v.tolist(), strict=True):
            fh.write(f"{a},{b}, {d},{e}, {x!r}\n")


def write_model(directory: Path, nodes: int, formats: list[str]) -> dict[str, Path]:
    """Write the chain in every format; return format -> system file."""
    system = friction_chain(nodes)
    mats = {"M": system.M, "Kd": system.Kd, "Kp": system.Kp}
    tomls = {}
    for fmt in formats:
        t0 = time.perf_counter()
        lines = [f'name = "friction_chain_{fmt}"']
        for key, A in mats.items():
            if fmt == "mtx":
                sym = "general" if key == "Kp" else "symmetric"
                sio.mmwrite(directory / f"{key}.mtx", A, symmetry=sym)
                lines.append(f'{key} = {{ file = "{key}.mtx" }}')
            elif fmt == "npz":
                sp.save_npz(directory / f"{key}.npz", sp.csr_matrix(A))
                lines.append(f'{key} = {{ file = "{key}.npz" }}')
            elif fmt == "abaqus":
                _abaqus_lines(directory / f"{key}_abq.mtx", A, one_triangle=key != "Kp")
                # Kp holds every entry, and its friction entries have no mirror: say so
                extra = ", symmetric = false" if key == "Kp" else ""
                lines.append(f'{key} = {{ file = "{key}_abq.mtx", format = "abaqus"{extra} }}')
            else:
                lines.append(f'{key} = {{ file = "model.mat" }}')
        if fmt == "mat":
            sio.savemat(directory / "model.mat", mats)
        toml = directory / f"{fmt}.toml"
        toml.write_text("\n".join(lines) + "\n", encoding="utf-8")
        tomls[fmt] = toml
        size = sum(p.stat().st_size for p in directory.iterdir()
                   if p.suffix != ".toml" and _belongs(p, fmt)) / 2**20
        print(f"# wrote {fmt:<7} in {time.perf_counter() - t0:6.2f} s, {size:7.1f} MB",
              file=sys.stderr)
    return tomls


def _belongs(path: Path, fmt: str) -> bool:
    if fmt == "abaqus":
        return path.name.endswith("_abq.mtx")
    if fmt == "mtx":
        return path.suffix == ".mtx" and not path.name.endswith("_abq.mtx")
    return path.suffix == f".{fmt}"


def child(what: str, nodes: int, toml: Path | None) -> dict[str, object]:
    code = _CHILD.format(src=str(ROOT / "src"), what=what, nodes=nodes,
                         toml=str(toml) if toml else "")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=False, env=dict(os.environ))
    if proc.returncode != 0:
        return {"error": (proc.stderr.strip().splitlines() or ["?"])[-1]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=100_000, help="degrees of freedom (even)")
    parser.add_argument("--formats", nargs="+", choices=FORMATS, default=list(FORMATS))
    parser.add_argument("--dir", type=Path, default=None,
                        help="where to write the files (default: a temporary directory)")
    args = parser.parse_args(argv)
    nodes = args.n // 2
    with tempfile.TemporaryDirectory(prefix="bench_matrix_files_") as tmp:
        directory = args.dir or Path(tmp)
        directory.mkdir(parents=True, exist_ok=True)
        tomls = write_model(directory, nodes, args.formats)
        print(f"# load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
              f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}")
        head = (f"{'source':<10}{'n':>8}{'load s':>9}{'certify s':>11}{'total s':>9}"
                f"{'peak MB':>9}{'import MB':>11}  verdict (path)")
        print(head)
        rows = [("in-memory", child("in-memory", nodes, None))]
        rows += [(fmt, child(fmt, nodes, tomls[fmt])) for fmt in args.formats]
        for name, row in rows:
            if "error" in row:
                print(f"{name:<10} error: {row['error']}")
                continue
            total = float(row["load_s"]) + float(row["certify_s"])
            print(f"{name:<10}{row['n']:>8}{row['load_s']:>9.2f}{row['certify_s']:>11.2f}"
                  f"{total:>9.2f}{row['peak_rss_MB']:>9.0f}{row['rss_import_MB']:>11.0f}  "
                  f"{row['verdict']} ({row['path']})")
        print(f"# load average after {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
