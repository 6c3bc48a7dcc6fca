"""The ROSS adapter: :func:`from_ross` turns a ``ross.Rotor`` into a :class:`RotorModel`.

ROSS (``ross-rotordynamics``, the optional extra ``rotor``) is imported only inside the functions
of this module. A ROSS rotor has ``M(frequency)``, ``C(frequency)``, ``K(frequency)`` (the shaft
and disk matrices plus the bearings' and seals' coefficients at the excitation frequency) and
``G()``; its state matrix ``A(speed)`` is built from ``M``, ``C + speed G`` and ``K`` at
``frequency = speed``, which is what :meth:`RotorModel.system` builds as well. The dof labels
come from each element's ``dof_global_index`` (``{"x_3": 18, ...}`` -> ``"node3.x"``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ModelError
from .model import LATERAL, RotorModel, check_speed

__all__ = ["ROSS_EXAMPLES", "from_ross", "ross_example", "ross_modal"]

#: ROSS example rotors that :func:`ross_example` builds (functions of the ``ross`` package).
ROSS_EXAMPLES = ("rotor_example", "rotor_example_with_damping", "compressor_example",
                 "rotor_example_6dof")
_DOFS = ("lateral", "all")


def _import_ross() -> Any:
    """``import ross`` with its dependencies' start-up chatter silenced (CoolProp prints a
    REFPROP notice to the process's stdout, ccp warns about it)."""
    import os
    import sys
    import warnings

    if "ross" in sys.modules:
        return sys.modules["ross"]
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    saved = [os.dup(1), os.dup(2)]
    try:
        with open(os.devnull, "w") as null, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            try:
                import ross
            except ImportError as exc:
                raise ModelError("ROSS is not installed: pip install 'asymdesign[rotor]' (the "
                                 f"ross-rotordynamics package; {exc})") from None
            finally:
                os.dup2(saved[0], 1)
                os.dup2(saved[1], 2)
    finally:
        for fd in saved:
            os.close(fd)
    return ross


def _labels(rotor: Any) -> list[str]:
    """``"node<N>.<direction>"`` of every global dof, from the elements' ``dof_global_index``."""
    ndof = int(rotor.ndof)
    labels: list[str | None] = [None] * ndof
    for elm in rotor.elements:
        for key, idx in (getattr(elm, "dof_global_index", None) or {}).items():
            direction, _, node = str(key).rpartition("_")
            label = f"node{int(node)}.{direction}"
            i = int(idx)
            if not 0 <= i < ndof or labels[i] not in (None, label):
                raise ModelError(f"ROSS dof index {i} of element {getattr(elm, 'tag', elm)} "
                                 f"is inconsistent ({labels[i]} vs {label})")
            labels[i] = label
    missing = [i for i, lab in enumerate(labels) if lab is None]
    if missing:
        raise ModelError(f"ROSS rotor: no element names the dofs {missing[:6]}")
    return [str(lab) for lab in labels]


def from_ross(rotor: Any, *, dofs: str = "lateral", name: str | None = None) -> RotorModel:
    """A :class:`RotorModel` of a ``ross.Rotor``.

    Parameters
    ----------
    rotor : ross.Rotor
    dofs : {"lateral", "all"}
        ``"lateral"`` keeps the ``x``, ``y``, ``alpha``, ``beta`` dofs of every node, after
        checking at each speed used that no matrix couples them to the axial and torsional dofs
        (they are decoupled in ROSS's linear models; the free torsion of a shaft on radial
        bearings is a rigid-body mode, eigenvalue 0, that no speed makes asymptotically
        stable). ``"all"`` keeps every dof.
    name : str, optional
        Default: the rotor's tag.

    Raises
    ------
    ModelError
        Not a ROSS rotor, unknown ``dofs``, a lateral block coupled to the others.
    """
    if dofs not in _DOFS:
        raise ModelError(f"dofs must be one of {', '.join(_DOFS)} (got {dofs!r})")
    for attr in ("M", "C", "K", "G", "ndof", "elements"):
        if not hasattr(rotor, attr):
            raise ModelError(f"not a ROSS rotor (no attribute {attr!r}): "
                             f"{type(rotor).__name__}")
    labels = _labels(rotor)
    if dofs == "all":
        keep = np.arange(len(labels))
    else:
        keep = np.array([i for i, lab in enumerate(labels)
                         if lab.rpartition(".")[2] in LATERAL])
    other = np.setdiff1d(np.arange(len(labels)), keep)

    def block(kind: str, X: Any, w: float | None) -> np.ndarray:
        A = np.asarray(X, dtype=np.float64)
        if other.size and (np.any(A[np.ix_(keep, other)]) or np.any(A[np.ix_(other, keep)])):
            at = "" if w is None else f" at {w:g} rad/s"
            raise ModelError(f"ROSS rotor: {kind}{at} couples the lateral dofs to the axial/"
                             "torsional ones; use from_ross(rotor, dofs='all')")
        return A[np.ix_(keep, keep)]

    def mass(w: float) -> np.ndarray:
        return block("M", rotor.M(w), w)

    def damping(w: float) -> np.ndarray:
        return block("C", rotor.C(w), w)

    def stiffness(w: float) -> np.ndarray:
        return block("K", rotor.K(w), w)

    G = block("G", rotor.G(), None)
    tag = name or str(getattr(rotor, "tag", None) or "ross rotor")
    return RotorModel(mass, damping, stiffness, G, tuple(labels[i] for i in keep), name=tag,
                      source=f"ross:{tag}")


def ross_example(example: str, *, dofs: str = "lateral") -> RotorModel:
    """:func:`from_ross` of one of ROSS's example rotors (:data:`ROSS_EXAMPLES`), named after
    it."""
    if example not in ROSS_EXAMPLES:
        raise ModelError(f"unknown ROSS example {example!r} (known: {', '.join(ROSS_EXAMPLES)})")
    ross = _import_ross()
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ROSS's unit registry redefines units when it builds
        rotor = getattr(ross, example)()
    return from_ross(rotor, dofs=dofs, name=example)


def ross_modal(rotor: Any, speed: float) -> Any:
    """ROSS's own modal analysis at ``speed`` (``rotor.run_modal(speed, sparse=False)``: every
    eigenvalue, by LAPACK on the state matrix), for comparison; ModelError on a bad speed."""
    return rotor.run_modal(check_speed(speed), num_modes=2 * int(rotor.ndof), sparse=False)
