"""The criteria registry: a toy criterion registered in a test reaches every front end.

The toy is Theorem 1 with its ratio doubled (``2 gamma / (beta sqrt(alpha)) < 1``), a weaker and
therefore sound criterion whose verdicts can be predicted from Theorem 1's.
"""

from __future__ import annotations

import numpy as np
import pytest

import asymdesign as ad
from asymdesign import batch, criteria, examples, files, study
from asymdesign.criteria import shapiro


def _toy_interval(a, da, b, db, g, dg, gd, dgd):
    ratio, lo, hi, margin = shapiro.interval(a, da, b, db, g, dg, gd, dgd)
    return 2.0 * ratio, 2.0 * lo, 2.0 * hi, margin - 0.5 * margin


def _toy_ratio(alpha, beta, gamma, gamma_d):
    return 2.0 * shapiro.ratio(alpha, beta, gamma, gamma_d)


TOY = criteria.Criterion(
    name="toy_double", label="toy (2 x Theorem 1)", short_label="toy",
    condition="2 gamma < beta*sqrt(alpha)", ratio_text="2 gamma / (beta sqrt(alpha))",
    title_tex=r"toy: $2\gamma < \beta\sqrt{\alpha}$", ratio=_toy_ratio, interval=_toy_interval)


@pytest.fixture
def toy():
    criteria.register(TOY)
    try:
        yield TOY
    finally:
        criteria.unregister(TOY.name)


def _systems() -> list[ad.System]:
    """two_dof(t) at points on both sides of the toy's limit."""
    return [examples.two_dof(t) for t in (0.01, 0.05, 0.1, 0.15, 0.5)]


def test_builtin_registry_order_and_labels() -> None:
    assert criteria.names()[:2] == ("shapiro", "damping_weighted")
    assert tuple(ad.METHODS) == criteria.names()
    assert criteria.get("shapiro").label == "Theorem 1 (shapiro)"
    assert criteria.labels()["best"] == "best"
    d = criteria.get("damping_weighted").to_dict()
    assert d["condition"] == "gamma_d < sqrt(alpha)" and d["closed_form"] is True
    assert TOY.to_dict()["closed_form"] is False and not TOY.inverse_in_damping
    with pytest.raises(ad.ModelError, match="unknown method 'nope'"):
        criteria.get("nope")
    with pytest.raises(ValueError, match="already registered"):
        criteria.register(criteria.get("shapiro"))
    with pytest.raises(ValueError, match="identifier"):
        criteria.Criterion("best", "", "", "", "", "", _toy_ratio, _toy_interval)


def test_toy_reaches_certify_and_best(toy) -> None:
    assert "toy_double" in ad.METHODS
    for s in _systems():
        c = ad.certify(s, "toy_double")
        ref = ad.certify(s, "shapiro")
        assert c.method == "toy_double"
        assert c.ratio == 2.0 * ref.ratio
        if ref.ratio < 0.4:
            assert c.certified
        if ref.ratio > 0.6:
            assert not c.certified
        if c.certified:
            assert ref.certified  # weaker than Theorem 1
        certs = criteria.certificates(s)
        assert set(certs) == {"shapiro", "damping_weighted", "toy_double"}
        # the toy never wins "best" (its ratio is twice Theorem 1's)
        assert ad.certify(s).method != "toy_double"


def test_toy_reaches_certify_batch(toy) -> None:
    systems = _systems()
    res = ad.certify_batch(*batch.stack_systems(systems), method="toy_double")
    assert "toy_double" in res.methods
    for i, s in enumerate(systems):
        c = ad.certify(s, "toy_double")  # figures agree to rounding (other algorithms)
        assert res.ratio["toy_double"][i] == pytest.approx(c.ratio, rel=1e-12)
        assert res.verdict("toy_double")[i] == c.verdict
        same = criteria.certificate_from_invariants(res.invariants(i), "toy_double", res.rtol)
        assert res[i] == same  # the batch's verdict is the per-system rule on its figures
        assert bool(res.certified["toy_double"][i]) is same.certified
    assert "toy_double" in res.to_dict()["verdict"]


def test_toy_reaches_compare_and_sweep(toy) -> None:
    cmp = ad.compare(examples.two_dof(0.2))
    assert "toy_double" in cmp.certificates
    assert "toy_double" in cmp.to_dict()["criteria"]
    t = np.linspace(0.05, 2.0, 9)
    r = ad.sweep(lambda t: _stack(t), {"t": t}, parameters=["t"], progress=False)
    assert "toy_double" in r.ratio
    for k, tk in enumerate(t):
        ref = ad.certify(examples.two_dof(float(tk)), "toy_double")
        assert r.ratio["toy_double"][k] == pytest.approx(ref.ratio, rel=1e-12)
        assert r.verdict["toy_double"][k] == ref.verdict


def _stack(t):
    return batch.stack_systems([examples.two_dof(float(x)) for x in np.ravel(t)])


def test_registry_restored_after_toy() -> None:
    assert "toy_double" not in ad.METHODS


STUDY = """\
name = "toy"
[parameters]
s = { min = 0, max = 0.3, num = 7, value = 0.05 }
[system]
M  = [[1, 0], [0, 2]]
Kd = [["2/5", "1/10"], ["1/10", "3/10"]]
Kp = [[3, "s - 1/2"], ["-s - 1/2", 2]]
[[analysis]]
type = "certify"
name = "points"
at = [{ s = 0.05 }]
[[analysis]]
type = "sweep"
name = "grid"
"""


def test_toy_reaches_the_cli_table(toy, tmp_path, capsys) -> None:
    from asymdesign.cli import main

    path = tmp_path / "two_dof.json"
    files.save_system(examples.two_dof(0.01), path)
    assert main(["certify", str(path), "--method", "toy_double"]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith("toy_double"))
    assert row.startswith("toy_double *") and row.rstrip().endswith("certified")
    assert any(line.startswith("shapiro") for line in out.splitlines())


def test_toy_reaches_the_study_report(toy, tmp_path) -> None:
    path = tmp_path / "toy.toml"
    path.write_text(STUDY, encoding="utf-8")
    result = study.run_study(path, tmp_path / "out", quiet=True)
    report = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    assert "toy (2 x Theorem 1)" in report
    results = (tmp_path / "out" / "results.json").read_text(encoding="utf-8")
    assert "toy_double" in results
    assert result.analyses


def test_input_error_is_a_deprecated_name_of_input_uncertainty() -> None:
    with pytest.warns(DeprecationWarning, match="InputUncertainty"):
        from asymdesign.criteria import InputError
    assert InputError is criteria.InputUncertainty
    with pytest.raises(AttributeError):
        criteria.NoSuchName  # noqa: B018


def test_renamed_keywords_still_work_with_a_warning() -> None:
    """``method=`` means the criterion; algorithms are ``algorithm=``, linear-algebra paths
    ``path=``. The former keywords keep working for one release."""
    s = examples.two_dof(0.2)
    with pytest.warns(DeprecationWarning, match="use algorithm="):
        assert ad.spectral_abscissa(s, method="whitened") == ad.spectral_abscissa(s, "whitened")
    with pytest.warns(DeprecationWarning, match="use algorithm="):
        assert ad.exact.is_stable(s, method="pencil") == ad.exact.is_stable(s)
    with pytest.warns(DeprecationWarning, match="use path="):
        assert ad.invariants(s, solver="dense") == ad.invariants(s, path="dense")


def test_min_damping_scale_needs_a_criterion_that_scales_like_one_over_d(toy) -> None:
    s = examples.two_dof(0.1)
    assert ad.min_damping_scale(s, "shapiro") == ad.certify(s, "shapiro").ratio
    with pytest.raises(ad.ModelError, match="does not scale like 1/d"):
        ad.min_damping_scale(s, "toy_double")
