"""asymdesign.rotor: built-in rotors against closed forms, bad inputs, the study analysis, and
(with ROSS installed, ``pip install 'asymdesign[rotor]'``) the cross-checks against ROSS."""

from __future__ import annotations

import math
import subprocess
import sys
import time

import numpy as np
import pytest

from asymdesign import System
from asymdesign.errors import ModelError
from asymdesign.exact import spectral_abscissa
from asymdesign.rotor import (
    RotorModel,
    cross_coupling_threshold,
    jeffcott_rotor,
    log_decrement,
    modal,
    rigid_rotor,
    stability_map,
    threshold_speed,
)


def _gyroscopic_damping_supported() -> bool:
    try:
        System(np.eye(2), [[1.0, 1.0], [-1.0, 1.0]], np.eye(2))
    except ModelError:
        return False
    return True


GYRO = _gyroscopic_damping_supported()
needs_gyro = pytest.mark.skipif(not GYRO, reason="System refuses a nonsymmetric Kd (gyroscopic "
                                "damping) in this version")


def q0_closed_form(m: float, d: float, g: float, k: float, nu: float = 0.0) -> float:
    """Q0 of ``m I p'' + (d I + g J) p' + (k I + (nu + q) J) p = 0``, ``J = [[0, 1], [-1, 0]]``.

    In ``z = x + i y`` the system is ``lambda^2 + (d - i g) lambda + k - i (nu + q) = 0``
    (mass-normalized), stable iff ``d > 0`` and ``d^2 k + d g (nu + q) - (nu + q)^2 > 0``
    (docs/theory.md, "Gyroscopic perturbations", with ``g -> -g``, ``nu -> -(nu + q)``).
    """
    d, g, k = d / m, g / m, k / m
    return m * d * (g + math.sqrt(g * g + 4.0 * k)) / 2.0 - nu


# -------------------------------------------------------------------- gyroscopic reference
@needs_gyro
def test_reference_spectrum_keeps_a_purely_gyroscopic_damping() -> None:
    """``Kd = g J`` (no symmetric damping): the refined path of ``eigenvalues`` (taken when the
    real parts are 0) must not symmetrize the whitened ``Kd`` away. Exact: the frequencies are
    ``sqrt(g^2/4 + k) +- g/2``."""
    from asymdesign.exact import eigenvalues

    J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    g, k = 3.0, 1.0
    lam = eigenvalues(System(np.eye(2), g * J, k * np.eye(2)))
    w = np.sort(lam[lam.imag > 0].imag)
    r = math.sqrt(g * g / 4 + k)
    assert w == pytest.approx([r - g / 2, r + g / 2], rel=1e-14)
    assert np.max(np.abs(lam.real)) <= 1e-14


# ------------------------------------------------------------------------------- log decrement
def test_log_decrement_formula() -> None:
    lam = np.array([-0.3 + 20j, -0.3 - 20j, 0.1 + 5j, -2.0 + 0j])
    ld = log_decrement(lam)
    assert ld[0] == pytest.approx(2 * math.pi * 0.3 / 20, rel=1e-15)
    assert ld[1] == ld[0]
    assert ld[2] < 0
    assert ld[3] == math.inf
    zeta = 0.3 / abs(lam[0])  # ROSS's form
    assert ld[0] == pytest.approx(2 * math.pi * zeta / math.sqrt(1 - zeta ** 2), rel=1e-13)


def test_modal_jeffcott_frequencies_and_whirl() -> None:
    m, k, ce, ci, w = 2.0, 50.0, 0.3, 0.2, 3.0
    res = modal(jeffcott_rotor(m, k, ce, ci), w)
    assert len(res.modes) == 2 and res.stable
    # exact roots of lambda^2 + (c/m) lambda + (k - i w ci)/m (forward) and its conjugate
    c = (ce + ci) / m
    # (z = x + i y): the root with Im > 0 whirls forward; the one with Im < 0 backward, and
    # its conjugate is the eigenvalue of the real system
    roots = np.roots([1.0, c, (k - 1j * w * ci) / m])
    fwd = roots[roots.imag > 0][0]
    bwd = np.conj(roots[roots.imag < 0][0])
    by_whirl = {md.whirl: md for md in res.modes}
    assert set(by_whirl) == {"forward", "backward"}
    assert by_whirl["forward"].eigenvalue == pytest.approx(fwd, rel=1e-12)
    assert by_whirl["backward"].eigenvalue == pytest.approx(bwd, rel=1e-12)
    for md in res.modes:
        assert md.log_dec == pytest.approx(-2 * math.pi * md.eigenvalue.real
                                           / md.eigenvalue.imag, rel=1e-14)
        assert md.natural_frequency == pytest.approx(abs(md.eigenvalue), rel=1e-15)
        assert md.damping_ratio == pytest.approx(-md.eigenvalue.real / abs(md.eigenvalue))
    # internal damping below the threshold: the forward mode is the less damped one
    assert by_whirl["forward"].log_dec < by_whirl["backward"].log_dec
    assert res.to_dict()["modes"][0]["whirl"] in ("forward", "backward")


# ------------------------------------------------------------------------------ threshold speed
@pytest.mark.parametrize(("m", "k", "ce", "ci"), [(2.0, 50.0, 0.3, 0.2), (1.0, 1e4, 0.0, 1.0),
                                                   (5.0, 2e6, 40.0, 10.0)])
def test_threshold_speed_jeffcott_closed_form(m: float, k: float, ce: float, ci: float) -> None:
    exact = (1.0 + ce / ci) * math.sqrt(k / m)
    th = threshold_speed(jeffcott_rotor(m, k, ce, ci), 0.0, 3.0 * exact, n_grid=31)
    assert th.found and th.stable_at_lo
    lo, hi = th.bracket
    assert hi - lo <= 1e-6 * lo
    assert lo * (1 - 1e-12) <= exact <= hi * (1 + 1e-12)
    assert th.mode is not None and th.mode.whirl == "forward"
    assert th.to_dict()["bracket"] == [lo, hi]


def test_threshold_speed_not_found_and_unstable_start() -> None:
    r = jeffcott_rotor(1.0, 100.0, 0.5, 0.5)  # threshold 20 rad/s
    th = threshold_speed(r, 0.0, 10.0)
    assert not th.found and th.stable_at_lo and th.bracket is None
    th = threshold_speed(r, 30.0, 40.0)
    assert not th.found and not th.stable_at_lo and "not asymptotically stable" in th.reason


# ----------------------------------------------------------------------------- Q0 (API 684 L I)
def _check_proved_range(model: RotorModel, speed: float, node: int, cc, n: int = 41) -> None:
    """No q of the proved range is unstable (spectral abscissa at n points, the ends too)."""
    assert cc.proved is not None and cc.proved_upto is not None
    assert cc.proved_upto <= cc.bracket[0]
    for q in np.linspace(0.0, cc.proved_upto, n):
        assert spectral_abscissa(model.system(speed, q=q, node=node)) < 0.0


def test_q0_isotropic_closed_form_without_gyroscopic() -> None:
    m, k, c = 2.0, 50.0, 0.5
    r = jeffcott_rotor(m, k, c, 0.0)
    cc = cross_coupling_threshold(r, 0.0, 0)
    exact = q0_closed_form(m, c, 0.0, k)
    lo, hi = cc.bracket
    assert cc.found and hi - lo <= 1e-6 * lo
    assert lo * (1 - 1e-12) <= exact <= hi * (1 + 1e-12)
    assert cc.mode.whirl == "forward"
    assert cc.log_dec_at_zero == pytest.approx(2 * math.pi * (c / (2 * m))
                                               / math.sqrt(k / m - (c / (2 * m)) ** 2))
    assert cc.proved_fraction > 0.99
    _check_proved_range(r, 0.0, 0, cc)
    assert cc.to_dict()["proved"]["proved_upto"] == cc.proved_upto


def test_q0_with_internal_damping_at_speed() -> None:
    m, k, ce, ci, w = 2.0, 50.0, 0.3, 0.2, 5.0  # circulatory w ci already in K
    r = jeffcott_rotor(m, k, ce, ci)
    cc = cross_coupling_threshold(r, w, 0)
    exact = q0_closed_form(m, ce + ci, 0.0, k, nu=w * ci)
    assert cc.bracket[0] * (1 - 1e-12) <= exact <= cc.bracket[1] * (1 + 1e-12)
    _check_proved_range(r, w, 0, cc, n=11)


@needs_gyro
@pytest.mark.parametrize("g", [0.4, -0.4, 3.0])
def test_q0_isotropic_closed_form_with_gyroscopic(g: float) -> None:
    m, k, c, w = 1.5, 30.0, 0.6, 2.0
    r = jeffcott_rotor(m, k, c, 0.0, g=g)
    cc = cross_coupling_threshold(r, w, 0)
    exact = q0_closed_form(m, c, w * g, k)
    lo, hi = cc.bracket
    assert hi - lo <= 1e-6 * lo
    assert lo * (1 - 1e-12) <= exact <= hi * (1 + 1e-12)
    _check_proved_range(r, w, 0, cc, n=21)


def test_q0_unstable_at_zero_is_zero() -> None:
    r = jeffcott_rotor(1.0, 100.0, 0.5, 0.5)
    cc = cross_coupling_threshold(r, 30.0, 0)
    assert not cc.found and not cc.stable_at_zero and cc.proved is None


# ------------------------------------------------------------------------------- rigid rotor
@needs_gyro
def test_rigid_rotor_gyroscopic_stiffening_is_forward() -> None:
    r = rigid_rotor(10.0, 0.5, 0.8, [(-0.3, 1e5, 5.0), (0.3, 1e5, 5.0)])
    slow, fast = modal(r, 0.0), modal(r, 400.0)
    tilt0 = slow.modes[-1].damped_frequency  # the conical mode at rest
    lowest, highest = fast.modes[0], fast.modes[-1]
    # the spin splits the conical mode: forward stiffened, backward softened
    assert highest.whirl == "forward" and highest.damped_frequency > tilt0
    assert lowest.whirl == "backward" and lowest.damped_frequency < tilt0
    assert highest.forward_fraction == pytest.approx(1.0) and lowest.forward_fraction < 1e-12


def test_stability_map_follows_modes() -> None:
    r = jeffcott_rotor(2.0, 50.0, 0.3, 0.2)
    th = threshold_speed(r, 0.0, 20.0)
    smap = stability_map(r, np.linspace(0.0, 20.0, 21), n_modes=2, threshold=th)
    assert smap.log_dec.shape == (21, 2)
    # one line is the forward mode at every speed > 0 (decreasing log dec), the other backward
    fwd_col = next(k for k in range(2) if smap.whirl[-1][k] == "forward")
    assert all(row[fwd_col] == "forward" for row in smap.whirl[1:])
    assert np.all(np.diff(smap.log_dec[1:, fwd_col]) < 0)
    assert smap.to_dict()["threshold"]["found"]
    from asymdesign.plot import plot_stability_map

    ax = plot_stability_map(smap)
    assert any(ln.get_gid() == "threshold" for ln in ax.lines)


# -------------------------------------------------------------------------------- bad inputs
def test_bad_inputs() -> None:
    r = jeffcott_rotor(1.0, 100.0, 0.5, 0.5)
    for bad in (-1.0, math.nan, math.inf, "fast"):
        with pytest.raises(ModelError, match="speed"):
            r.system(bad)
    with pytest.raises(ModelError, match="speed"):
        modal(r, -1.0)
    with pytest.raises(ModelError, match="speed"):
        cross_coupling_threshold(r, -5.0, 0)
    with pytest.raises(ModelError):
        threshold_speed(r, -1.0, 10.0)
    with pytest.raises(ModelError):
        threshold_speed(r, 10.0, 1.0)
    with pytest.raises(ModelError, match="unknown node 3"):
        cross_coupling_threshold(r, 1.0, 3)
    with pytest.raises(ModelError, match="unknown node"):
        r.cross_coupling(1)
    with pytest.raises(ModelError, match="integer"):
        r.node_dofs(True)
    with pytest.raises(ModelError, match="node<N>"):
        RotorModel(np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)), ("x", "y"))
    with pytest.raises(ModelError, match="skew"):
        RotorModel(np.eye(2), np.eye(2), np.eye(2), np.eye(2), ("node0.x", "node0.y"))
    with pytest.raises(ModelError, match="shape"):
        RotorModel(np.eye(3), np.eye(2), np.eye(2), np.zeros((2, 2)), ("node0.x", "node0.y"))
    with pytest.raises(ModelError, match="positive"):
        jeffcott_rotor(m=0.0)
    bad_k = RotorModel(np.eye(2), np.eye(2), lambda w: np.eye(3), np.zeros((2, 2)),
                       ("node0.x", "node0.y"))
    with pytest.raises(ModelError, match="K"):
        bad_k.system(1.0)


def test_cross_coupling_pattern() -> None:
    r = rigid_rotor(10.0, 0.5, 0.8, [(-0.3, 1e5, 5.0), (0.3, 1e5, 5.0)])
    N = r.cross_coupling(0)
    assert N[0, 1] == 1.0 and N[1, 0] == -1.0 and np.count_nonzero(N) == 2
    K = r.system(0.0, q=7.0, node=0).Kp
    assert K[0, 1] - K[1, 0] == pytest.approx(14.0)


def test_rotor_package_does_not_import_ross() -> None:
    code = ("import sys, asymdesign.rotor, asymdesign.studies; "
            "assert 'ross' not in sys.modules, 'ross imported'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


# ------------------------------------------------------------------------------- study file
def test_rotor_study_jeffcott(tmp_path) -> None:
    from asymdesign.study import load_study_file, run_study

    f = tmp_path / "rotor.toml"
    f.write_text('name = "jeff"\n[[analysis]]\ntype = "rotor"\n'
                 'jeffcott = { m = 2, k = 50, c_ext = 0.3, c_int = 0.2 }\n'
                 'speeds = { min = 0, max = 20, num = 11 }\nmodes = 2\nspeed = 5\nnode = 0\n',
                 encoding="utf-8")
    res = run_study(load_study_file(f), tmp_path / "out", quiet=True)
    a = res.analyses[0]
    assert {"rotor_map.png", "rotor_map.csv", "rotor_modes.csv"} <= set(a.outputs)
    assert a.data["threshold_speed"]["speed"] == pytest.approx(12.5, rel=1e-6)
    assert a.data["cross_coupling"]["proved_upto"] > 0
    report = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    assert "threshold speed in [12.5" in report or "threshold speed in [12.49999" in report
    assert "proved stable for q in [0," in report
    # issue 18: each fact once (no "at node 0, ...: Q0 in [...] N/m at node 0")
    line = next(ln for ln in report.splitlines() if "cross-coupling threshold" in ln)
    assert line.count("at node 0") == 1, line
    line = next(ln for ln in report.splitlines() if "threshold speed in [" in ln)
    assert line.count("11 grid speeds") <= 1 and line.count("[0, 20]") <= 1, line


def test_rotor_study_stable_range_said_once(tmp_path) -> None:
    from asymdesign.study import load_study_file, run_study

    f = tmp_path / "rotor.toml"
    f.write_text('[[analysis]]\ntype = "rotor"\nname = "slow"\n'
                 'jeffcott = { m = 2, k = 50, c_ext = 0.3, c_int = 0.2 }\n'
                 'speeds = { min = 0, max = 5, num = 6 }\n', encoding="utf-8")
    run_study(load_study_file(f), tmp_path / "out", quiet=True)
    report = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    line = next(ln for ln in report.splitlines() if "threshold speed" in ln)
    # was "threshold speed on [0, 5] rad/s: stable at every one of the 6 grid speeds of [0, 5]
    # rad/s (rtol 1e-06, 6 grid speeds)"
    assert line.count("[0, 5]") == 1 and line.count("6 grid speeds") == 1, line
    assert "none" in line


@pytest.mark.parametrize(("extra", "match"), [
    ('ross = "nope"\n', "must be one of"),
    ("", "exactly one model"),
    ('jeffcott = { m = 1, k = 1 }\nnode = 0\n', "needs the speed"),
    ('jeffcott = { m = -1, k = 1 }\n', "positive"),
])
def test_rotor_study_errors(tmp_path, extra: str, match: str) -> None:
    from asymdesign.study import load_study_file

    f = tmp_path / "bad.toml"
    f.write_text('[[analysis]]\ntype = "rotor"\nspeeds = { min = 0, max = 20, num = 11 }\n'
                 + extra, encoding="utf-8")
    with pytest.raises(ModelError, match=match):
        load_study_file(f)


# ------------------------------------------------------------------------------- with ROSS
@pytest.fixture(scope="module")
def ross():
    return pytest.importorskip("ross")


@pytest.fixture(scope="module")
def ross_rotor(ross):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ross.rotor_example()


def _match(ours: np.ndarray, theirs: np.ndarray) -> np.ndarray:
    """Relative distance of each of ``ours`` to the nearest of ``theirs``."""
    return np.array([np.min(np.abs(theirs - z)) / abs(z) for z in ours])


def test_from_ross_labels_and_blocks(ross_rotor) -> None:
    from asymdesign.rotor import from_ross

    full = from_ross(ross_rotor, dofs="all")
    lat = from_ross(ross_rotor)
    assert full.n == ross_rotor.ndof == 42 and lat.n == 28
    assert full.dofs[:6] == ("node0.x", "node0.y", "node0.z", "node0.alpha", "node0.beta",
                             "node0.theta")
    assert lat.nodes == tuple(range(7))
    assert np.array_equal(lat.M(0.0), ross_rotor.M(0)[np.ix_(
        [full.index(d) for d in lat.dofs], [full.index(d) for d in lat.dofs])])
    with pytest.raises(ModelError, match="speed"):
        lat.system(-1.0)
    with pytest.raises(ModelError, match="unknown node 9"):
        cross_coupling_threshold(lat, 100.0, 9)
    with pytest.raises(ModelError, match="dofs"):
        from_ross(ross_rotor, dofs="radial")
    with pytest.raises(ModelError, match="not a ROSS rotor"):
        from_ross(object())


@needs_gyro
@pytest.mark.parametrize("speed", [0.0, 300.0, 800.0])
def test_eigenvalues_and_log_dec_equal_ross(ross_rotor, speed: float) -> None:
    from asymdesign.rotor import from_ross, ross_modal

    model = from_ross(ross_rotor)
    ours = modal(model, speed)
    theirs = ross_modal(ross_rotor, speed)
    lam = np.array([md.eigenvalue for md in ours.modes])
    assert lam.size == 28
    assert np.max(_match(lam, theirs.evalues)) < 1e-8
    # every ROSS lateral mode (forward, backward or mixed) is one of ours
    lateral = np.array([z for z, wh in zip(theirs.evalues[: len(theirs.wd)],
                                           theirs.whirl_direction(), strict=True)
                        if wh != "None"])
    assert np.max(_match(lateral, lam)) < 1e-8
    # log decrements (undamped rotor: both at the rounding level) and frequencies
    for md in ours.modes:
        j = int(np.argmin(np.abs(theirs.evalues - md.eigenvalue)))
        if j < len(theirs.log_dec):
            assert md.log_dec == pytest.approx(theirs.log_dec[j], abs=1e-8)
            assert md.damped_frequency == pytest.approx(theirs.wd[j], rel=1e-8)
            if speed > 0 and theirs.whirl_direction()[j] in ("Forward", "Backward"):
                assert md.whirl == theirs.whirl_direction()[j].lower()


@needs_gyro
def test_ross_pipeline_q0_proved(ross) -> None:
    """rotor_example_with_damping (bearing damping only, semidefinite): ROSS model, ROSS's own
    modal analysis, our modes and log decrements, Q0 at the first disk, its proof."""
    import warnings

    from asymdesign.rotor import from_ross, ross_modal

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rotor = ross.rotor_example_with_damping()
    model = from_ross(rotor)
    speed, node = 500.0, rotor.disk_elements[0].n
    theirs = ross_modal(rotor, speed)
    ours = modal(model, speed)
    for md in ours.modes[:8]:
        j = int(np.argmin(np.abs(theirs.evalues - md.eigenvalue)))
        assert abs(theirs.evalues[j] - md.eigenvalue) < 1e-8 * abs(md.eigenvalue)
        assert md.log_dec == pytest.approx(theirs.log_dec[j], rel=1e-6, abs=1e-9)
    cc = cross_coupling_threshold(model, speed, int(node), proof_time_budget=10.0)
    elapsed = time.perf_counter() - t0
    print(f"\nROSS pipeline (build, run_modal, modal, Q0 bracket and proof): {elapsed:.1f} s; "
          f"Q0 in {cc.bracket}, proved up to {cc.proved_upto} ({cc.proved.n_pieces} pieces, "
          f"{cc.proved.seconds:.1f} s)")
    assert cc.found and cc.bracket[1] - cc.bracket[0] <= 1e-6 * cc.bracket[0]
    # the mode that goes unstable whirls mostly forward (a few orbits near the bearings reverse)
    assert cc.mode.forward_fraction > 0.5
    assert cc.proved_upto is not None and cc.proved_upto > 0
    _check_proved_range(model, speed, int(node), cc, n=5)
