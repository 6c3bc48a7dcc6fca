"""The one scan-then-refine search (asymdesign.scan)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asymdesign.exact import CriterionLimit
from asymdesign.grasp.synthesis import ScaleLimit
from asymdesign.scan import Limit, brent_refine, relative_width, scan_limit

GRID = np.linspace(0.0, 2.0, 21)


def below(limit: float):
    return lambda t: "" if t <= limit else f"above {limit}"


def test_one_limit_type_under_both_old_names():
    assert CriterionLimit is Limit and ScaleLimit is Limit


def test_bisection_brackets_the_first_failure():
    lim = scan_limit(below(math.pi / 3), GRID, xtol=1e-12, method="m")
    assert lim.method == "m" and not lim.reached_hi
    good, bad = lim.bracket
    assert lim.t == good <= math.pi / 3 < bad
    assert relative_width(1e-12)(good, bad)
    assert lim.failure == f"above {math.pi / 3}" and lim.grid_bracket == (1.0, 1.1)
    assert lim.to_dict() == {"method": "m", "t": good, "bracket": [good, bad],
                             "reached_hi": False, "failure": lim.failure}


def test_start_failing_and_whole_range_passing():
    lim = scan_limit(below(-1.0), GRID, xtol=1e-9)
    assert lim.t is None and lim.bracket is None and not lim.reached_hi
    assert lim.failure == "above -1.0"
    lim = scan_limit(below(5.0), GRID, xtol=1e-9, explain=False)
    assert lim.reached_hi and lim.t == 2.0 and lim.bracket is None and lim.failure is None
    assert "failure" not in lim.to_dict()


def test_untested_start_and_custom_stopping_rule():
    seen = []

    def test(t: float) -> str:
        seen.append(t)
        return "" if t < 0.55 else "no"

    lim = scan_limit(test, GRID, xtol=1e-3, test_start=False,
                     converged=lambda g, b: b - g <= 1e-3 * b)
    assert 0.0 not in seen and lim.bracket[1] - lim.t <= 1e-3 * lim.bracket[1]
    assert lim.t < 0.55 <= lim.bracket[1]


def test_brent_refinement_keeps_evaluated_ends():
    def value(t: float) -> float:
        return t * t - 2.0  # no double is an exact root (Brent stops early on an exact zero)

    lim = scan_limit(lambda t: "" if value(t) <= 0 else "unstable", GRID, xtol=1e-13,
                     refine="brent", value=value)
    good, bad = lim.bracket
    assert value(good) <= 0 < value(bad) and bad - good < 1e-12
    assert lim.failure == "unstable"


def test_brent_refine_either_order_and_invalid_values_count_as_bad():
    def value(t: float) -> float:
        return math.inf if t > 1.5 else t * t - 1.5

    s, u = brent_refine(value, 0.0, 2.0, 1e-12)
    assert value(s) <= 0 < value(u) and abs(u - s) < 1e-11 and s == pytest.approx(math.sqrt(1.5))
    s, u = brent_refine(lambda t: 3.0 - t * t, 2.0, 0.0, 1e-12)
    assert s * s >= 3.0 > u * u and abs(s - u) < 1e-11


def test_root_refinement_of_a_sign_change():
    def value(t: float) -> float:
        return math.cos(t)

    lim = scan_limit(lambda t: "" if value(t) > 0 else "sign change", GRID, xtol=1e-14,
                     refine="root", value=value, test_start=False)
    assert lim.t == pytest.approx(math.pi / 2, abs=1e-13)
    assert lim.bracket == lim.grid_bracket == (1.5, 1.6)


def test_bad_arguments():
    with pytest.raises(ValueError, match="unknown refinement"):
        scan_limit(below(1.0), GRID, xtol=1e-9, refine="golden")
    with pytest.raises(ValueError, match="needs a value function"):
        scan_limit(below(1.0), GRID, xtol=1e-9, refine="brent")
