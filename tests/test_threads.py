"""The BLAS thread limit of the public entry points (asymdesign.threads)."""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import asymdesign as ad
from asymdesign.errors import ModelError
from asymdesign.threads import ENV_VAR, blas_thread_limit, limited_blas


def _blas_threads() -> set[int]:
    return {lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"}


@pytest.fixture
def two_blas_threads():
    """BLAS at two threads outside (the suite itself pins one), restored afterwards."""
    with threadpool_limits(limits=2, user_api="blas"):
        if _blas_threads() != {2}:
            pytest.skip("this BLAS cannot be set to two threads at run time")
        yield


def test_default_is_one_thread_and_restored(monkeypatch, two_blas_threads):
    monkeypatch.delenv(ENV_VAR, raising=False)
    assert blas_thread_limit() == 1
    with limited_blas():
        assert _blas_threads() == {1}
    assert _blas_threads() == {2}


def test_environment_sets_or_lifts_the_limit(monkeypatch, two_blas_threads):
    monkeypatch.setenv(ENV_VAR, "default")
    assert blas_thread_limit() is None
    with limited_blas():
        assert _blas_threads() == {2}
    monkeypatch.setenv(ENV_VAR, "1")
    with limited_blas(), limited_blas():          # nested: set once, restored once
        assert _blas_threads() == {1}
    assert _blas_threads() == {2}


@pytest.mark.parametrize("value", ["0", "-2", "two", ""])
def test_bad_environment_value_is_a_model_error(monkeypatch, value):
    monkeypatch.setenv(ENV_VAR, value)
    with pytest.raises(ModelError, match=ENV_VAR):
        blas_thread_limit()


def test_certify_runs_with_one_thread(monkeypatch, two_blas_threads):
    """The limit is active inside certify: a criterion sees one BLAS thread."""
    seen = []
    import asymdesign.criteria.certificate as certificate

    real = certificate.invariants

    def spy(*args, **kwargs):
        seen.append(_blas_threads())
        return real(*args, **kwargs)

    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.setattr(certificate, "invariants", spy)
    system = ad.System(np.diag([1.0, 2.0]), [[0.4, 0.1], [0.1, 0.3]], [[3.0, -0.25], [-0.75, 2.0]])
    assert ad.certify(system).certified
    assert seen and all(s == {1} for s in seen)
    assert _blas_threads() == {2}
