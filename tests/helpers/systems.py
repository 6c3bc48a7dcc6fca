"""Random test systems: SPD matrices of prescribed condition, skew parts near the boundary."""

from __future__ import annotations

import numpy as np

import asymdesign as ad


def random_orthogonal(rng: np.random.Generator, n: int) -> np.ndarray:
    Q, R = np.linalg.qr(rng.standard_normal((n, n)))
    return Q * np.sign(np.diag(R))


def random_spd(rng: np.random.Generator, n: int, cond: float, scale: float = 1.0) -> np.ndarray:
    """Symmetric positive definite matrix with 2-norm condition number ``cond`` (n > 1)."""
    d = np.exp(rng.uniform(0.0, np.log(cond), n))
    d[0] = 1.0
    if n > 1:
        d[-1] = cond
    Q = random_orthogonal(rng, n)
    A = (Q * (scale * d)) @ Q.T
    return 0.5 * (A + A.T)


def random_skew(rng: np.random.Generator, n: int) -> np.ndarray:
    A = rng.standard_normal((n, n))
    S = A - A.T
    nrm = np.linalg.norm(S, 2)
    return S / nrm if nrm > 0 else S


def random_system(seed: int, n: int, log_cond: float, skew_factor: float,
                  indefinite: bool = False) -> ad.System:
    """A random system whose skew part is ``skew_factor`` times the damping-weighted limit.

    ``log_cond`` is log10 of the condition numbers of M, Kd and Ks (each drawn up to it).
    ``skew_factor`` near 1 puts the system near the damping-weighted boundary; larger values
    usually cross the exact boundary too.
    """
    rng = np.random.default_rng(seed)
    conds = 10.0 ** rng.uniform(0.0, log_cond, 3)
    scales = 10.0 ** rng.uniform(-2.0, 2.0, 3)
    M = random_spd(rng, n, conds[0], scales[0])
    Kd = random_spd(rng, n, conds[1], scales[1])
    Ks = random_spd(rng, n, conds[2], scales[2])
    if indefinite and n > 1:  # shift the spectrum of Ks across 0
        Ks = Ks - np.median(np.linalg.eigvalsh(Ks)) * np.eye(n)
    S = random_skew(rng, n)
    if n == 1:
        return ad.System(M, Kd, Ks)
    unit = ad.System(M, Kd, Ks + S)
    cert = ad.certify(unit, "damping_weighted")
    t = skew_factor * cert.admissible_scale if cert.applicable else skew_factor
    return ad.System(M, Kd, Ks + t * S)


def random_mdgkn(rng: np.random.Generator, n: int, scale: float = 1.0) -> ad.System:
    """A random system with SPD M, D, Ks, skew G and N; magnitudes over decades."""
    def spd(c: float) -> np.ndarray:
        A = rng.standard_normal((n, n))
        return c * (A @ A.T / n + 0.05 * np.eye(n))

    def skew(c: float) -> np.ndarray:
        A = rng.standard_normal((n, n))
        return c * (A - A.T) / 2

    M, D, Ks = spd(10 ** rng.uniform(-1, 1)), spd(10 ** rng.uniform(-1.5, 1.5)), spd(1.0)
    G = skew(scale * 10 ** rng.uniform(-2, 1.5))
    N = skew(scale * 10 ** rng.uniform(-2, 0.5))
    return ad.System(M, D + G, Ks + N)
