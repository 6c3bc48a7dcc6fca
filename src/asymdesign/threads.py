"""How many BLAS threads the library's own computations use.

OpenBLAS (and MKL) start one thread per core for every LAPACK call. On the matrices of this
library that rarely pays: a 2-DOF certificate is a few microseconds of arithmetic, where thread
start-up and synchronization dominate, and on a machine whose cores are busy with other work the
threads wait for each other. Measured on the project's 2-core machine at load average 7-8
(README, "Performance notes"): one ``certify`` of a 2-DOF system 25-51 ms with the default
threads against 6.6 ms with one; the sparse 100 000-DOF friction chain 368 s wall clock (51 s of
CPU) against 131 s (19 s of CPU); a dense ``certify`` at n = 1000 51 s (18 s of CPU) against
13.5 s (2.2 s of CPU).

So the public entry points (:func:`asymdesign.certify`, :func:`asymdesign.compare`,
:func:`asymdesign.certify_batch`) run with one BLAS thread unless the environment variable
``ASYMDESIGN_BLAS_THREADS`` says otherwise:

* unset or ``1``: one thread (the default);
* an integer ``k >= 1``: at most ``k`` threads;
* ``default``: leave the BLAS library's own setting alone (e.g. on an idle many-core machine
  with large dense systems, where threads do pay).

The limit is set with threadpoolctl (its ``ThreadpoolController``, created once) for the
duration of the call and restored afterwards, so it never changes what the caller's own NumPy
code does. Calls nested inside a limited call do not set it again.
"""

from __future__ import annotations

import functools
import os
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

from .errors import ModelError

__all__ = ["ENV_VAR", "blas_thread_limit", "limited_blas", "with_blas_limit"]

#: The environment variable that sets the limit (read at every call, so it can change).
ENV_VAR = "ASYMDESIGN_BLAS_THREADS"

F = TypeVar("F", bound=Callable[..., Any])

_state = threading.local()
_controller_lock = threading.Lock()
_controller: Any = None


def blas_thread_limit() -> int | None:
    """The thread limit that ``ASYMDESIGN_BLAS_THREADS`` asks for (``None``: no limit).

    Raises
    ------
    ModelError
        When the variable is neither ``default`` nor a positive integer.
    """
    value = os.environ.get(ENV_VAR, "1").strip()
    if value.lower() == "default":
        return None
    try:
        limit = int(value)
    except ValueError:
        limit = 0
    if limit < 1:
        raise ModelError(f"{ENV_VAR}={value!r}: expected a positive integer or 'default'")
    return limit


def _threadpool_controller() -> Any:
    """One ``threadpoolctl.ThreadpoolController`` per process (finding the libraries is slow)."""
    global _controller
    with _controller_lock:
        if _controller is None:
            from threadpoolctl import ThreadpoolController

            _controller = ThreadpoolController()
        return _controller


@contextmanager
def limited_blas() -> Iterator[None]:
    """Run the body with the BLAS thread limit of :func:`blas_thread_limit`."""
    limit = blas_thread_limit()
    if limit is None or getattr(_state, "depth", 0) > 0:
        yield
        return
    _state.depth = 1
    try:
        with _threadpool_controller().limit(limits=limit, user_api="blas"):
            yield
    finally:
        _state.depth = 0


def with_blas_limit(func: F) -> F:
    """Decorate a public entry point so that it runs inside :func:`limited_blas`."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with limited_blas():
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
