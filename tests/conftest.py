"""pytest configuration of the suite, and the home of the shared test helpers.

Test modules never import each other. What several of them share lives in the ``helpers``
package next to this file (:mod:`helpers.paths`, :mod:`helpers.systems`, :mod:`helpers.cli`,
:mod:`helpers.system_files`); this conftest puts ``tests/`` on ``sys.path`` so that
``from helpers.systems import random_system`` works under every pytest import mode.
"""

import os
import sys
from pathlib import Path

# The suite's matrices are tiny (n <= 8 mostly): multithreaded BLAS only adds synchronization
# overhead there (measured 10x slower per certificate on a loaded 2-core machine). This must run
# before NumPy is imported; users and benchmarks keep their own settings.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

_TESTS = str(Path(__file__).resolve().parent)
if _TESTS not in sys.path:
    sys.path.insert(0, _TESTS)

from hypothesis import HealthCheck, settings  # noqa: E402

# CI runs are reproducible (derandomized); local runs explore new examples each time.
settings.register_profile(
    "ci", derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))
