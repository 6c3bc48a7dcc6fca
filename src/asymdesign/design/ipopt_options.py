"""The one IPOPT configuration of the design problems (CasADi ``nlpsol`` options).

:func:`casadi_module` imports CasADi on first use (an optional dependency of the designs).

:data:`IPOPT_OPTIONS` are the options every IPOPT solve of the package starts from (quiet, 500
iterations, tolerance ``1e-10``); each problem adds what its formulation needs through
:func:`ipopt_options`, visibly: the exact Liénard–Chipart search of
:mod:`asymdesign.design.exact` accepts ``1e-7``, the criterion NLPs of
:mod:`asymdesign.design.nonlinear` keep their iterates near the feasible set.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["IPOPT_OPTIONS", "IPOPT_SUCCESS", "casadi_module", "ipopt_options"]

#: Options shared by every IPOPT solve.
IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": 0,
    "ipopt.max_iter": 500,
    "ipopt.tol": 1e-10,
}
#: IPOPT return statuses that claim a (local) optimum.
IPOPT_SUCCESS: tuple[str, ...] = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def ipopt_options(*overrides: Mapping[str, Any] | None) -> dict[str, Any]:
    """A fresh dict: :data:`IPOPT_OPTIONS` updated by each mapping of ``overrides`` in turn.

    Parameters
    ----------
    *overrides : mapping or None
        Problem-specific options, then the user's (``None`` entries are skipped).

    Returns
    -------
    dict
    """
    out = dict(IPOPT_OPTIONS)
    for extra in overrides:
        out.update(extra or {})
    return out


def casadi_module() -> Any:
    """The ``casadi`` module, imported on first use."""
    import casadi

    return casadi
