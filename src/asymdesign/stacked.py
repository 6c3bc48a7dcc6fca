"""The certificate figures of a stack of systems at once (arrays over the stack).

The kernels of :func:`asymdesign.certify_batch`: for ``N`` equilibrated systems of ``n`` degrees
of freedom, ``alpha, beta, gamma, gamma_d`` and their error bounds (the rounding model of
:mod:`asymdesign.criteria.rounding`), without a Python loop over the stack.

Algorithms by size (every path whitens with the Cholesky factor ``M = L L^T`` and never forms
``M^{-1}``):

``n = 1, 2``
    Closed forms: explicit Cholesky factors, the whitened ``2 x 2`` matrices by
    explicit forward substitution (the operations of ``congruence_solve``), their eigenvalues
    ``(a+c)/2 -+ hypot((a-c)/2, b)`` with the cancellation-free ``det/lambda_max`` for the small
    root, ``gamma = |k_a|/sqrt(det M)`` and ``gamma_d = |k_a|/sqrt(det Kd)``,
    ``k_a = (Kp01 - Kp10)/2``, with ``sqrt(det M) = l00 l11`` from the factor.
``n = 3``
    ``gamma^2 = w^T M w / det M`` and ``gamma_d^2 = w^T Kd w / det Kd`` (``w`` the axial vector of
    ``Ka``), evaluated as ``||L^T w|| / (l00 l11 l22)`` (a sum of squares, no cancellation);
    ``alpha`` and ``beta`` by batched LAPACK ``eigvalsh`` of the whitened stacks. The closed-form
    cubic is *not* used for them: near a double root it loses about ``sqrt(eps)`` of relative
    accuracy, which the error model does not cover.
``n >= 4``
    Batched ``eigvalsh`` of the whitened stacks; skew norms from the top eigenvalue of
    ``S^T S`` with ``S`` scaled by ``max|S|`` (:func:`asymdesign.criteria.kernels.skew_norm`).

Gyroscopic damping. With a key ``"G"`` in the stacks (the skew part of a nonsymmetric damping,
``"Kd"`` then being its symmetric part ``D``), the kernels also return ``delta =
||L^{-1} G L^{-T}||_2`` and its error (:func:`asymdesign.criteria.rounding.delta_error`, the
bound of the dense per-system path), by the closed forms of ``gamma`` (``n = 2``: ``|g| / det L``;
``n = 3``: the axial vector) or the batched skew norm (``n >= 4``); the abscissa's whitened
damping is then ``L^{-1} (D + G) L^{-T}``.

Cholesky factors for ``n >= 3`` come from batched LAPACK ``potrf``
(``np.linalg.cholesky``, the routine :class:`~asymdesign.system.System` uses), so an item is
refused exactly when ``System`` would refuse it. Whitening uses batched forward substitution
(structure-of-arrays loops over the ``n`` rows, vectorized over the stack) up to ``n = 12`` and
``np.linalg.solve`` with the triangular factor above.
"""

from __future__ import annotations

import math

import numpy as np

from .criteria.kernels import eigvalsh, frobenius_norm, one_norm, skew_norm
from .criteria.rounding import EPS, delta_error, figure_errors
from .rigorous import batched_cholesky, lambda_min_lower_bound, lambda_min_lower_bound_2x2

__all__ = ["SOA_MAX_N", "general_figures", "small_figures", "stacked_abscissa"]

#: Structure-of-arrays triangular solves up to this size, LAPACK solve above.
SOA_MAX_N = 12


# ----------------------------------------------------------------------------- n = 1, 2
def _chol2(a00, a01, a11):
    """Explicit 2x2 Cholesky (LAPACK potf2's operations): ``l00, l10, l11`` and success."""
    ok0 = a00 > 0
    l00 = np.sqrt(np.where(ok0, a00, 1.0))
    l10 = a01 / l00
    t = a11 - l10 * l10
    ok = ok0 & (t > 0)
    l11 = np.sqrt(np.where(ok, t, 1.0))
    return np.where(ok, l00, 1.0), np.where(ok, l10, 0.0), l11, ok


def _whiten2(l00, l10, l11, x00, x01, x10, x11):
    """``C = L^{-1} X L^{-T}`` by the two forward substitutions of ``congruence_solve``."""
    y00, y01 = x00 / l00, x01 / l00
    y10, y11 = (x10 - l10 * y00) / l11, (x11 - l10 * y01) / l11
    c00, c10 = y00 / l00, y10 / l00
    c01, c11 = (y01 - l10 * c00) / l11, (y11 - l10 * c10) / l11
    return c00, c01, c10, c11


def _eig2(a, b, c):
    """Eigenvalues ``(lmin, lmax)`` of ``[[a, b], [b, c]]``: ``m -+ hypot((a-c)/2, b)``, the
    root of the smaller magnitude as ``det / (other root)`` (no cancellation)."""
    m = 0.5 * (a + c)
    h = np.hypot(0.5 * (a - c), b)
    det = a * c - b * b
    big_hi, big_lo = m + h, m - h
    lmin = np.where(m < 0, big_lo, np.where(big_hi != 0, det / big_hi, 0.0))
    lmax = np.where(m < 0, np.where(big_lo != 0, det / big_lo, 0.0), big_hi)
    return lmin, lmax


def _inverse_norm_2x2(a, b, c):
    """Proved ``||A^{-1}||_2`` bounds of ``[[a, b], [b, c]]`` (``inf`` where none)."""
    tau = lambda_min_lower_bound_2x2(a, b, c)
    with np.errstate(divide="ignore"):
        return np.where(tau > 0, (1.0 / tau) * (1.0 + 2.0 * EPS), np.inf)


def _out_of_range(x):
    """Where a product the closed forms form or divide by is outside ``[2^-500, 2^500]`` (far
    inside the normal range, so that its rounding and that of the quantities it divides stay
    relative): such items take the per-system path."""
    ax = np.abs(x)
    return ~np.isfinite(ax) | (ax < 2.0 ** -500) | (ax > 2.0 ** 500)


def _det_unsafe(a, b, c):
    """Where ``det = a c - b^2`` of ``_eig2`` has a product outside the normal range."""
    return (_out_of_range(np.where((a == 0) | (c == 0), 1.0, a * c))
            | _out_of_range(np.where(b == 0, 1.0, b * b)))


def small_figures(mats: dict[str, np.ndarray], n: int, abscissa: bool):
    """Closed forms for ``n = 1, 2`` on structure-of-arrays entries (each a vector over items)."""
    M, Kd, Kp = (_soa(mats[k]) for k in ("M", "Kd", "Kp"))
    if n == 1:
        m, d, p = M[0, 0], Kd[0, 0], Kp[0, 0]
        okM, okD = m > 0, d > 0
        l = np.sqrt(np.where(okM, m, 1.0))
        alpha, beta = p / l / l, d / l / l
        zero = np.zeros_like(alpha)
        m_inv = np.where(okM, (1.0 / np.where(okM, m, 1.0)) * (1.0 + 2.0 * EPS), np.inf)
        d_inv = np.where(okD, (1.0 / np.where(okD, d, 1.0)) * (1.0 + 2.0 * EPS), np.inf)
        fig = figure_errors(n, alpha, beta, zero, zero, m_inv, d_inv, np.abs(m), np.abs(d),
                            np.abs(p), zero, np.abs(alpha), np.abs(beta), zero, zero)
        fig.update(ok_M=okM, ok_Kd=okD)
        if "G" in mats:  # a 1 x 1 skew matrix is zero
            fig.update(delta=zero, err_delta=zero)
        return fig, alpha[:, None, None], beta[:, None, None]
    l00, l10, l11, okM = _chol2(M[0, 0], M[1, 0], M[1, 1])
    r00, _, r11, okD = _chol2(Kd[0, 0], Kd[1, 0], Kd[1, 1])
    ks01 = 0.5 * (Kp[0, 1] + Kp[1, 0])
    ka = 0.5 * (Kp[0, 1] - Kp[1, 0])  # Ka = [[0, ka], [-ka, 0]]
    s = _whiten2(l00, l10, l11, Kp[0, 0], ks01, ks01, Kp[1, 1])
    d = _whiten2(l00, l10, l11, Kd[0, 0], Kd[0, 1], Kd[1, 0], Kd[1, 1])
    sa, sb, sc = s[0], 0.5 * (s[1] + s[2]), s[3]
    da, db, dc = d[0], 0.5 * (d[1] + d[2]), d[3]
    alpha = _eig2(sa, sb, sc)[0]
    beta = _eig2(da, db, dc)[0]
    gamma = np.abs(ka) / (l00 * l11)
    gamma_d = np.abs(ka) / (r00 * r11)

    def norm1(a00, a01, a10, a11):
        return np.maximum(np.abs(a00) + np.abs(a10), np.abs(a01) + np.abs(a11))

    root2 = math.sqrt(2.0)
    ka_norm = np.abs(ka)
    fig = figure_errors(n, alpha, beta, gamma, gamma_d,
                        _inverse_norm_2x2(M[0, 0], M[0, 1], M[1, 1]),
                  _inverse_norm_2x2(Kd[0, 0], Kd[0, 1], Kd[1, 1]),
                  norm1(M[0, 0], M[0, 1], M[1, 0], M[1, 1]),
                  norm1(Kd[0, 0], Kd[0, 1], Kd[1, 0], Kd[1, 1]),
                  norm1(Kp[0, 0], ks01, ks01, Kp[1, 1]), ka_norm,
                  np.hypot(np.hypot(sa, sc), root2 * sb), np.hypot(np.hypot(da, dc), root2 * db),
                  root2 * gamma, root2 * gamma_d)
    fig.update(ok_M=okM, ok_Kd=okD,
               redo=(_out_of_range(l00 * l11) | _out_of_range(r00 * r11)
                     | _det_unsafe(sa, sb, sc) | _det_unsafe(da, db, dc)))
    gw = None
    if "G" in mats:  # G = [[0, g], [-g, 0]]: delta = |g| / det L, as gamma
        g = _soa(mats["G"])[0, 1]
        delta = np.abs(g) / (l00 * l11)
        fig.update(delta=delta, err_delta=delta_error(
            n, fig["m_inv"] * norm1(M[0, 0], M[0, 1], M[1, 0], M[1, 1]), np.abs(g),
            norm1(M[0, 0], M[0, 1], M[1, 0], M[1, 1]), delta, root2 * delta, fig["m_inv"]))
        gw = g / (l00 * l11)
    kp_w = kd_w = None
    if abscissa:
        kw = ka / (l00 * l11)  # L^{-1} J L^{-T} = J / det L for J = [[0, 1], [-1, 0]]
        kp_w = np.stack([np.stack([sa, sb + kw], -1), np.stack([sb - kw, sc], -1)], -2)
        gw = 0.0 if gw is None else gw
        kd_w = np.stack([np.stack([da, db + gw], -1), np.stack([db - gw, dc], -1)], -2)
    return fig, kp_w, kd_w


# ----------------------------------------------------------------------------- n >= 3
def _soa(A: np.ndarray) -> np.ndarray:
    """(B, n, n) -> contiguous (n, n, B): each entry a vector over the stack."""
    return np.ascontiguousarray(np.moveaxis(A, 0, -1))


def _aos(A: np.ndarray) -> np.ndarray:
    """(n, n, B) -> (B, n, n) view."""
    return np.moveaxis(A, -1, 0)


def _forward_soa(L: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``L^{-1} X`` for lower-triangular ``L`` (n, n, B) and ``X`` (n, m, B'), SoA layout:
    forward substitution ``y_i = (x_i - sum_{k<i} l_ik y_k) / l_ii`` (as LAPACK ``dtrsm``),
    vectorized over the stack."""
    n = L.shape[0]
    B = max(L.shape[-1], X.shape[-1])
    Y = np.empty((n, X.shape[1], B))
    for i in range(n):
        acc = np.array(np.broadcast_to(X[i], Y.shape[1:]))
        for k in range(i):
            acc -= L[i, k] * Y[k]
        Y[i] = acc / L[i, i]
    return Y


def _congruence_soa(L: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``L^{-1} X L^{-T}`` in SoA layout: ``Y = L^{-1} X``, then ``(L^{-1} Y^T)^T``."""
    Y = _forward_soa(L, X)
    return _forward_soa(L, Y.transpose(1, 0, 2)).transpose(1, 0, 2)


def _sym_soa(C: np.ndarray) -> np.ndarray:
    return 0.5 * (C + C.transpose(1, 0, 2))


def _skew_soa(C: np.ndarray) -> np.ndarray:
    return 0.5 * (C - C.transpose(1, 0, 2))


def _inverse_norms(A: np.ndarray, ok: np.ndarray, Lsoa: np.ndarray | None = None
                   ) -> np.ndarray:
    """Proved ``||A^{-1}||_2`` bounds per item (:func:`asymdesign.rigorous.lambda_min_lower_bound`;
    ``inf`` where none is proved or the factorization failed).

    With the SoA factor ``Lsoa`` the shift is chosen from ``1 / ||L^{-1}||_F^2``, which lies in
    ``[lambda_min / n, lambda_min]`` (cheaper than ``eigvalsh``; the bound may then be up to
    ``n`` times weaker than the per-system one, never stronger).
    """
    tau = np.zeros(A.shape[0])
    estimate = None
    if Lsoa is not None:
        n = A.shape[-1]
        inv = _forward_soa(Lsoa, np.eye(n)[:, :, None])
        with np.errstate(divide="ignore", invalid="ignore"):
            estimate = 1.0 / np.sum(inv * inv, axis=(0, 1))
    if np.any(ok):
        tau[ok] = lambda_min_lower_bound(A[ok], None if estimate is None else estimate[ok])
    with np.errstate(divide="ignore"):
        return np.where(tau > 0, (1.0 / np.where(tau > 0, tau, 1.0)) * (1.0 + 2.0 * EPS), np.inf)


def _eigvalsh_min(A: np.ndarray) -> np.ndarray:
    return eigvalsh(A)[:, 0]


def _gamma3(L: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``||L^{-1} Ka L^{-T}||_2`` for n = 3 in SoA: the whitened skew matrix has axial vector
    ``L^T w / det L`` (``w`` the axial vector of ``Ka``), and a 3x3 skew matrix's norm is the
    length of its axial vector; so ``gamma^2 = w^T M w / det M``, evaluated as
    ``||L^T w|| / (l00 l11 l22)`` (no cancellation)."""
    v = [sum(L[j, i] * w[j] for j in range(i, 3)) for i in range(3)]
    return np.hypot(np.hypot(v[0], v[1]), v[2]) / (L[0, 0] * L[1, 1] * L[2, 2])


def general_figures(mats: dict[str, np.ndarray], n: int, abscissa: bool):
    """``n >= 3``: LAPACK Cholesky and eigvalsh; SoA whitening up to ``SOA_MAX_N``."""
    M, Kd, Kp = mats["M"], mats["Kd"], mats["Kp"]
    L, okM = batched_cholesky(M)
    R, okD = batched_cholesky(Kd)
    if n > SOA_MAX_N:
        m_inv, d_inv = _inverse_norms(M, okM), _inverse_norms(Kd, okD)
        return _general_aos(M, Kd, Kp, L, R, okM, okD, m_inv, d_inv, n, abscissa,
                            mats.get("G"))
    Ms, Kds, Kps, Ls, Rs = (_soa(X) for X in (M, Kd, Kp, L, R))
    m_inv, d_inv = _inverse_norms(M, okM, Ls), _inverse_norms(Kd, okD, Rs)
    Ks, Ka = _sym_soa(Kps), _skew_soa(Kps)
    ks_w = _sym_soa(_congruence_soa(Ls, Ks))
    kd_w = _sym_soa(_congruence_soa(Ls, Kds))
    alpha, beta = _eigvalsh_min(_aos(ks_w)), _eigvalsh_min(_aos(kd_w))
    ka_w = None
    redo = np.zeros(M.shape[0], dtype=bool)
    if n == 3:
        # Ka = [[0, -w3, w2], [w3, 0, -w1], [-w2, w1, 0]]
        w = (Ka[2, 1], Ka[0, 2], Ka[1, 0])
        gamma, gamma_d = _gamma3(Ls, w), _gamma3(Rs, w)
        redo = (_out_of_range(Ls[0, 0] * Ls[1, 1] * Ls[2, 2])
                | _out_of_range(Rs[0, 0] * Rs[1, 1] * Rs[2, 2]))
        fro_a, fro_ar = math.sqrt(2.0) * gamma, math.sqrt(2.0) * gamma_d  # ||S||_F = sqrt2 |w|
        if abscissa:
            ka_w = _skew_soa(_congruence_soa(Ls, Ka))
    else:
        ka_w = _skew_soa(_congruence_soa(Ls, Ka))
        ka_r = _skew_soa(_congruence_soa(Rs, Ka))
        gamma, gamma_d = skew_norm(_aos(ka_w)), skew_norm(_aos(ka_r))
        fro_a, fro_ar = frobenius_norm(ka_w, soa=True), frobenius_norm(ka_r, soa=True)
    m_norm = one_norm(Ms, soa=True)
    fig = figure_errors(n, alpha, beta, gamma, gamma_d, m_inv, d_inv,
                  m_norm, one_norm(Kds, soa=True), one_norm(Ks, soa=True),
                  one_norm(Ka, soa=True),
                  frobenius_norm(ks_w, soa=True), frobenius_norm(kd_w, soa=True), fro_a, fro_ar)
    fig.update(ok_M=okM, ok_Kd=okD, redo=redo)
    g_w = None
    if "G" in mats:  # delta as gamma, with G in place of Ka
        Gs = _soa(mats["G"])
        if n == 3 and not abscissa:
            delta = _gamma3(Ls, (Gs[2, 1], Gs[0, 2], Gs[1, 0]))
            fro_g = math.sqrt(2.0) * delta
        else:
            g_w = _skew_soa(_congruence_soa(Ls, Gs))
            delta = (_gamma3(Ls, (Gs[2, 1], Gs[0, 2], Gs[1, 0])) if n == 3
                     else skew_norm(_aos(g_w)))
            fro_g = math.sqrt(2.0) * delta if n == 3 else frobenius_norm(g_w, soa=True)
        fig.update(delta=delta, err_delta=delta_error(n, m_norm * m_inv, one_norm(Gs, soa=True),
                                                      m_norm, delta, fro_g, m_inv))
    if not abscissa:
        return fig, None, None
    return fig, _aos(ks_w + ka_w), _aos(kd_w if g_w is None else kd_w + g_w)


def _general_aos(M, Kd, Kp, L, R, okM, okD, m_inv, d_inv, n: int, abscissa: bool, G=None):
    """Large ``n``: whitening by ``np.linalg.solve`` with the triangular factors."""

    def congruence(F: np.ndarray, X: np.ndarray) -> np.ndarray:
        Y = np.linalg.solve(F, X)
        return np.swapaxes(np.linalg.solve(F, np.swapaxes(Y, 1, 2)), 1, 2)

    def sym(C: np.ndarray) -> np.ndarray:
        return 0.5 * (C + np.swapaxes(C, 1, 2))

    Ks = sym(Kp)
    Ka = 0.5 * (Kp - np.swapaxes(Kp, 1, 2))
    ks_w, kd_w = sym(congruence(L, Ks)), sym(congruence(L, Kd))
    ka_w, ka_r = congruence(L, Ka), congruence(R, Ka)
    ka_w = 0.5 * (ka_w - np.swapaxes(ka_w, 1, 2))
    ka_r = 0.5 * (ka_r - np.swapaxes(ka_r, 1, 2))
    alpha, beta = _eigvalsh_min(ks_w), _eigvalsh_min(kd_w)
    gamma, gamma_d = skew_norm(ka_w), skew_norm(ka_r)
    fig = figure_errors(n, alpha, beta, gamma, gamma_d, m_inv, d_inv,
                  one_norm(M), one_norm(Kd), one_norm(Ks), one_norm(Ka),
                  frobenius_norm(ks_w), frobenius_norm(kd_w), frobenius_norm(ka_w),
                  frobenius_norm(ka_r))
    fig.update(ok_M=okM, ok_Kd=okD)
    if G is not None:
        g_w = congruence(L, G)
        g_w = 0.5 * (g_w - np.swapaxes(g_w, 1, 2))
        delta = skew_norm(g_w)
        m_norm = one_norm(M)
        fig.update(delta=delta, err_delta=delta_error(n, m_norm * m_inv, one_norm(G), m_norm,
                                                      delta, frobenius_norm(g_w), m_inv))
        kd_w = kd_w + g_w
    return fig, (ks_w + ka_w if abscissa else None), (kd_w if abscissa else None)


def stacked_abscissa(kp_w: np.ndarray, kd_w: np.ndarray, n: int, N: int) -> np.ndarray:
    """Largest real part of the eigenvalues of ``[[0, I], [-Kp~, -Kd~]]`` per item."""
    F = np.zeros((N, 2 * n, 2 * n))
    F[:, :n, n:] = np.eye(n)
    F[:, n:, :n] = -np.broadcast_to(kp_w, (N, n, n))
    F[:, n:, n:] = -np.broadcast_to(kd_w, (N, n, n))
    finite = np.isfinite(F).reshape(N, -1).all(axis=1)  # items out of range get NaN
    F[~finite] = 0.0
    with np.errstate(all="ignore"):
        out = np.max(np.linalg.eigvals(F).real, axis=1)
    out[~finite] = np.nan
    return out
