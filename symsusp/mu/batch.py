"""The D,G upper bound of mu at many frequencies at once: Dinkelbach steps, each a barrier
SDP solved by damped Newton steps vectorized over the frequencies.

For structures with diagonal scalings (1x1 real scalars, 1x1 complex scalars, full complex
blocks) the bound is ``beta*^2 = inf lambda_max(A(x), D(x))`` over ``x = (d, g)``, with
``D = sum_k d_k E_k``, ``A = M^H D M + j(GM - M^H G)`` -- a generalized eigenvalue problem,
quasi-convex, solved here without SLICOT:

* **Dinkelbach step.** At the current bound ``lambda`` and scalings ``x_c`` solve
  ``min t  s.t.  A(x) - lambda D(x) <= t D(x_c)``, ``tr D = n`` (after the congruence
  ``M -> S M S^-1`` that makes ``D(x_c) = I``; a second variant balances only halfway,
  ``S = D(x_c)^1/4``, so that scalings far from the current ones stay visible), then take
  the best point of the segment from ``x_c`` towards the solution.  The new bound is
  ``lambda_max(A, D)`` there: it never increases.
* **Barrier SDP.** ``tau t - log det(tI + lambda D - A) - sum log(d_k - floor) -
  sum log(G_BOUND^2 d_k^2 - g^2)`` minimized by damped Newton steps (step ``1/(1 + decrement)``,
  which stays feasible for these self-concordant barriers), ``tau`` raised tenfold once
  centred, until the barrier's gap is below 5 % of ``|t|`` (an inexact step is enough:
  only the next bound matters, and that is measured exactly).
* **Floors.** ``d_k >= 1e-12 tr D / n``: the infimum can lie at ``d_k -> 0`` (nearly
  zero rows or columns of M); the floor keeps every step's congruence finite.  (At 1e-10
  the bound was 1e-6 looser than AB13MD's where the scalings span ~1e12; at 1e-14 the
  steps stalled at more points of the slow-active loop.)
* **Restarts.** Where a neighbouring frequency's scalings give a lower bound, the steps
  restart from them (:func:`_neighbour_restarts`).

Nothing computed here is trusted: every bound is certified afterwards by
:func:`symsusp.mu.upper._certified_beta` on ``S M S^-1`` with ``S`` a diagonal of powers of
two (an exact scaling in floating point, so the certificate holds for M itself).
"""

from __future__ import annotations

import math

import numpy as np

from .dual import _Diag
from .upper import _certified_beta, _osborne_logd

__all__ = ["upper_batch"]

#: Floor of each d_k relative to tr D / n (see the module docstring).
D_FLOOR = 1e-12
#: Halfway-balanced variant of each Dinkelbach step (exponent of D(x_c) in S^2).
VARIANTS = (1.0, 0.5)
#: Points of the segment from the current scalings to the SDP's that are tried.
STEPS = (1.0, 0.5, 0.2, 0.05)
#: A point stops when a Dinkelbach step lowers lambda by less than this, twice.
STALL = 1e-9
#: Bound on |g_j| / d_k (block k of g_j, M scaled to norm 1): a larger G only matters where
#: the optimum is at infinity (rank-one M), approached within ~1/G_BOUND, and it would
#: make the certificate's matrix too large to check in double precision.
G_BOUND = 1e4
#: The barrier SDP stops at a gap of 5 % of |t|, or of this times lambda.
GAP_FLOOR = 1e-12
#: Barrier weight raised this much once a point is centred (Newton decrement < CENTRED).
TAU_FACTOR = 10.0
CENTRED = 0.1


class _Layout(_Diag):
    """Index bookkeeping of a structure with diagonal scalings, and the LMI's terms."""

    def __init__(self, struct):
        super().__init__(struct)
        self.size = self.chi.sum(axis=1)

    def bases(self, M):
        """P_k = M^H E_k M (N, nb, n, n) and Q_j = j(e_r m_r - m_r^H e_r^T) (N, mg, n, n)."""
        N, n = M.shape[0], self.n
        P = np.einsum("fia,ki,fib->fkab", M.conj(), self.chi, M, optimize=True)
        Q = np.zeros((N, self.mg, n, n), complex)
        j = np.arange(self.mg)
        Q[:, j, self.real, :] += 1j * M[:, self.real, :]
        Q[:, j, :, self.real] -= np.moveaxis(1j * M[:, self.real, :].conj(), 1, 0)
        return P, Q

    def lam_max(self, P, Q, d, g):
        """lambda_max(A, D) per point; inf where the scalings are not usable."""
        out = np.full(d.shape[0], np.inf)
        ok = np.all(np.isfinite(d), 1) & np.all(np.isfinite(g), 1) & np.all(d > 0, 1)
        if not ok.any():
            return out
        nb = P.shape[1]
        A = (d[ok, None, :] @ P[ok].reshape(-1, nb, self.n ** 2)).reshape(-1, self.n, self.n)
        if self.mg:
            A += (g[ok, None, :] @ Q[ok].reshape(-1, self.mg, self.n ** 2)).reshape(
                -1, self.n, self.n)
        s = 1.0 / np.sqrt(d[ok] @ self.chi)
        X = s[:, :, None] * A * s[:, None, :]
        fin = np.all(np.isfinite(X), axis=(1, 2))
        v = np.full(X.shape[0], np.inf)
        if fin.any():
            v[fin] = np.linalg.eigvalsh(X[fin])[:, -1]
        out[ok] = v
        return out


def _slack(lay, M, lam, x):
    """``S = tI + lam D - M^H D M - j(GM - M^H G)`` for x = (t, d, g) per point."""
    N, n, nb = M.shape[0], lay.n, lay.nb
    de = x[:, 1:1 + nb] @ lay.chi
    S = -(M.conj().transpose(0, 2, 1) * de[:, None, :]) @ M
    idx = np.arange(n)
    S[:, idx, idx] += x[:, :1] + lam[:, None] * de
    if lay.mg:
        gp = np.zeros((N, n))
        gp[:, lay.real] = x[:, 1 + nb:]
        GM = gp[:, :, None] * M
        S -= 1j * (GM - GM.conj().transpose(0, 2, 1))
    return S


def _newton_terms(lay, M, W, lam):
    """Gradient and Hessian of ``-log det S`` in x = (t, d, g), from ``W = S^-1``.

    ``S`` is linear in x with the terms ``I``, ``lam E_k - P_k`` (``P_k = M^H E_k M``) and
    ``-Q_r`` (``Q_r = j(e_r m_r - m_r^H e_r^T)``, ``m_r`` row r of M).  Every
    ``tr(W F_i W F_j)`` is a sum of products of entries of ``W``, ``Y = W M^H`` and
    ``X = M W M^H`` (the terms are sums of rank-one matrices), aggregated over the blocks:
    O(n^3) per point instead of O(m^2 n^2) for the dense contraction.
    """
    N, n, nb, mg = M.shape[0], lay.n, lay.nb, lay.mg
    m = 1 + nb + mg
    R = lay.real
    Y = W @ M.conj().transpose(0, 2, 1)
    X = M @ Y
    chi = lay.chi
    Hee, Hep, Hpp = np.abs(W) ** 2, np.abs(Y) ** 2, np.abs(X) ** 2
    Tee, Tep, Tpp = (chi @ H @ chi.T for H in (Hee, Hep, Hpp))
    l1 = lam[:, None, None]
    H = np.empty((N, m, m))
    H[:, 1:1 + nb, 1:1 + nb] = l1 ** 2 * Tee - l1 * (Tep + Tep.transpose(0, 2, 1)) + Tpp
    one = np.ones(n)
    H[:, 0, 0] = Hee.sum(axis=(1, 2))
    H[:, 0, 1:1 + nb] = lam[:, None] * (one @ Hee @ chi.T) - one @ Hep @ chi.T
    H[:, 1:1 + nb, 0] = H[:, 0, 1:1 + nb]
    diagW = np.real(np.einsum("fii->fi", W))
    diagX = np.real(np.einsum("fii->fi", X))
    grad = np.empty((N, m))
    grad[:, 0] = -diagW.sum(axis=1)
    grad[:, 1:1 + nb] = -(lam[:, None] * (diagW @ chi.T) - diagX @ chi.T)
    if mg:
        Heq = -2 * np.imag(W[:, :, R] * Y[:, :, R].conj())  # (a, r): tr(W E_a W Q_r)
        Hpq = -2 * np.imag(Y[:, R, :].conj() * X[:, R, :]).transpose(0, 2, 1)  # tr(W P_a W Q_r)
        WR, XR, YR = W[:, R][:, :, R], X[:, R][:, :, R], Y[:, R][:, :, R]
        Hqq = 2 * np.real(XR * WR.transpose(0, 2, 1)) - 2 * np.real(YR * YR.transpose(0, 2, 1))
        g = slice(1 + nb, m)
        H[:, g, g] = Hqq
        H[:, 1:1 + nb, g] = -(l1 * (chi @ Heq) - chi @ Hpq)
        H[:, g, 1:1 + nb] = H[:, 1:1 + nb, g].transpose(0, 2, 1)
        H[:, 0, g] = -(one @ Heq)
        H[:, g, 0] = H[:, 0, g]
        grad[:, g] = 2 * np.imag(np.einsum("fii->fi", Y)[:, R])
    return grad, H


def _barrier_sdp(lay, M, lam, d0, g0, floor, t_scale, rel=0.05, max_newton=120):
    """Approximately ``min t s.t. tI + lam D - A >= 0, tr D = n`` per point (barrier)."""
    N, nb, n = M.shape[0], lay.nb, lay.n
    mg, m = lay.mg, 1 + lay.nb + lay.mg
    degree = n + nb + 2 * mg
    x = np.concatenate([np.zeros((N, 1)), d0, g0], axis=1)
    x[:, 0] = -np.linalg.eigvalsh(_slack(lay, M, lam, x))[:, 0] + t_scale
    a = np.concatenate([[0.0], lay.size, np.zeros(mg)])
    tau = degree / t_scale
    gap_floor = GAP_FLOOR * lam
    live = np.ones(N, bool)
    newton = 0
    di, gi = 1 + np.arange(nb), 1 + nb + np.arange(mg)
    gd = 1 + lay.real_block  # the d of each g's block
    while live.any() and newton < max_newton:
        i = np.flatnonzero(live)
        xi = x[i]
        Sx = _slack(lay, M[i], lam[i], xi)
        try:
            W = np.linalg.inv(Sx)
        except np.linalg.LinAlgError:
            W = np.full_like(Sx, np.nan)
        bad = ~np.all(np.isfinite(W), axis=(1, 2))
        if bad.any():  # cannot happen with exact arithmetic; stop those points
            live[i[bad]] = False
            i, xi, W = i[~bad], xi[~bad], W[~bad]
            if i.size == 0:
                break
        grad, H = _newton_terms(lay, M[i], W, lam[i])
        dd = xi[:, di] - floor[i]
        grad[:, di] -= 1.0 / dd
        H[:, di, di] += 1.0 / dd ** 2
        # |g_j| <= G_BOUND d_k of its block: -log(G_BOUND d - g) - log(G_BOUND d + g)
        dk, gg = xi[:, gd], xi[:, gi]
        sp, sm = G_BOUND * dk - gg, G_BOUND * dk + gg
        grad[:, gd] -= G_BOUND * (1.0 / sp + 1.0 / sm)
        grad[:, gi] += 1.0 / sp - 1.0 / sm
        cross = G_BOUND * (1.0 / sm ** 2 - 1.0 / sp ** 2)
        H[:, gd, gd] += G_BOUND ** 2 * (1.0 / sp ** 2 + 1.0 / sm ** 2)
        H[:, gd, gi] += cross
        H[:, gi, gd] += cross
        H[:, gi, gi] += 1.0 / sp ** 2 + 1.0 / sm ** 2
        grad[:, 0] += tau[i]
        K = np.zeros((i.size, m + 1, m + 1))
        K[:, :m, :m] = H
        K[:, :m, m] = a
        K[:, m, :m] = a
        rhs = np.zeros((i.size, m + 1, 1))
        rhs[:, :m, 0] = -grad
        try:
            dx = np.linalg.solve(K, rhs)[:, :m, 0]
        except np.linalg.LinAlgError:
            live[i] = False
            break
        dec = np.sqrt(np.maximum(np.einsum("fi,fij,fj->f", dx, H, dx), 0.0))
        ok = np.all(np.isfinite(dx), axis=1)
        dx[~ok] = 0.0
        step = np.where(dec > 0.25, 1.0 / (1.0 + dec), 1.0)
        x[i[ok]] = xi[ok] + step[ok, None] * dx[ok]
        live[i[~ok]] = False
        newton += 1
        centred = ok & (dec < CENTRED)
        done = centred & (degree / tau[i] <= np.maximum(rel * np.abs(x[i, 0]), gap_floor[i]))
        live[i[done]] = False
        tau[i[centred & ~done]] *= TAU_FACTOR
    return x


def _dinkelbach(lay, M, d, g, max_steps=30):
    """Lower lambda_max(A, D) from (d, g) by Dinkelbach steps; M has norm 1 per point."""
    N, nb, n = M.shape[0], lay.nb, lay.n
    rb = lay.real_block
    P, Q = lay.bases(M)
    up = lay.lam_max(P, Q, d, g)
    stall = np.zeros(N, int)
    active = np.isfinite(up)
    last_gain = np.full(N, 0.1)
    for _ in range(max_steps):
        ia = np.flatnonzero(active)
        if ia.size == 0:
            break
        Ma, da, ga, ua = M[ia], d[ia], g[ia], up[ia]
        Na = ia.size
        de = da @ lay.chi
        s1 = np.sqrt(de)
        P1, Q1 = lay.bases(s1[:, :, None] * Ma / s1[:, None, :])
        Ms, starts, floors = [], [], []
        for p in VARIANTS:
            sp = de ** (p / 2)
            Ms.append(sp[:, :, None] * Ma / sp[:, None, :])
            dp = da ** (1 - p)
            c = (dp @ lay.size / n)[:, None]
            starts.append(np.concatenate([dp / c, ga / da[:, rb] ** p / c], axis=1))
            floors.append(np.minimum(D_FLOOR / da ** p / c, 0.5 * dp / c))
        X0 = np.concatenate(starts)
        t_scale = np.tile(np.maximum(last_gain[ia], 1e-10) * ua, len(VARIANTS))
        x = _barrier_sdp(lay, np.concatenate(Ms), np.tile(ua, len(VARIANTS)), X0[:, :nb],
                         X0[:, nb:], np.concatenate(floors), t_scale)
        x_c = np.concatenate([np.ones((Na, nb)), ga / da[:, rb]], axis=1)
        cands = [x_c + alpha * (np.concatenate(
            [x[v * Na:(v + 1) * Na, 1:1 + nb] * da ** (p - 1),
             x[v * Na:(v + 1) * Na, 1 + nb:] * da[:, rb] ** (p - 1)], axis=1) - x_c)
            for v, p in enumerate(VARIANTS) for alpha in STEPS]
        C = np.concatenate(cands)
        lc = lay.lam_max(np.tile(P1, (len(cands), 1, 1, 1)), np.tile(Q1, (len(cands), 1, 1, 1)),
                         C[:, :nb], C[:, nb:]).reshape(len(cands), Na)
        best = np.argmin(lc, axis=0)
        lbest = lc[best, np.arange(Na)]
        xb = C.reshape(len(cands), Na, -1)[best, np.arange(Na)]
        better = lbest < ua
        dn = xb[:, :nb] * da
        gn = xb[:, nb:] * da[:, rb]
        c = (dn @ lay.size / n)[:, None]
        gain = np.where(better, 1.0 - lbest / ua, 0.0)
        upd = ia[better]
        d[upd] = (dn / c)[better]
        g[upd] = (gn / c)[better]
        up[upd] = lbest[better]
        last_gain[ia] = gain
        stall[ia] = np.where(gain < STALL, stall[ia] + 1, 0)
        active[ia[stall[ia] >= 2]] = False
    return up


def _neighbour_restarts(lay, M, d, g, up, passes=3):
    """Restart from the neighbouring point's scalings where they are better here.

    Dinkelbach steps can stall short of the optimum (measured 1.5e-5 .. 4 % above AB13MD's
    bound at 8 of 600 points of the slow-active loop) where the optimum needs scalings many
    orders of magnitude from the current ones; a neighbouring frequency's optimum is a
    start that does not.  ``M`` is ordered by frequency (elsewhere this costs two
    evaluations per point and changes nothing).
    """
    N = M.shape[0]
    if N < 2:
        return
    P, Q = lay.bases(M)
    for _ in range(passes):
        best_d, best_g, best_l = d.copy(), g.copy(), up.copy()
        for shift in (1, -1):
            src = np.clip(np.arange(N) - shift, 0, N - 1)
            lam = lay.lam_max(P, Q, d[src], g[src])
            take = lam < best_l * (1 - 1e-9)
            best_d[take], best_g[take], best_l[take] = d[src][take], g[src][take], lam[take]
        redo = np.flatnonzero(best_l < up)
        if redo.size == 0:
            break
        dr, gr = best_d[redo], best_g[redo]
        up[redo] = _dinkelbach(lay, M[redo], dr, gr)
        d[redo], g[redo] = dr, gr


def _osborne(lay, M):
    """Osborne-balanced d per matrix (``tr D = n``): the start of the Dinkelbach steps."""
    d = np.exp(2 * _osborne_logd(lay.chi, M))
    return d / (d @ lay.size / lay.n)[:, None]


def upper_batch(struct, Mp):
    """Certified D,G upper bounds of a stack of padded matrices (diagonal scalings).

    Parameters
    ----------
    struct : structure from :func:`symsusp.mu.structure.parse_blocks`, ``diagonal_d``
    Mp : ndarray, (N, n, n)
        Padded matrices.

    Returns
    -------
    beta : ndarray, (N,)
        Certified upper bounds (``inf`` where none could be certified).
    D, G : ndarray, (N, n, n)
        The scalings that certify them.
    """
    lay = _Layout(struct)
    N, n = Mp.shape[0], lay.n
    scale = np.linalg.norm(Mp, 2, axis=(1, 2))
    nz = scale > 0
    beta = np.zeros(N)
    D = np.tile(np.eye(n, dtype=complex), (N, 1, 1))
    G = np.zeros((N, n, n), complex)
    if not nz.any():
        return beta, D, G
    M = Mp[nz] / scale[nz, None, None]
    d = _osborne(lay, M)
    g = np.zeros((M.shape[0], lay.mg))
    up = _dinkelbach(lay, M, d, g)
    _neighbour_restarts(lay, M, d, g, up)
    for j, k in enumerate(np.flatnonzero(nz)):
        de = d[j] @ lay.chi
        gp = np.zeros(n)
        gp[lay.real] = g[j] * scale[k]
        beta[k], D[k], G[k] = _certified_balanced(Mp[k], de, gp)
    return beta, D, G


def _balanced(Mp, D, G):
    """``(S M S^-1, S^-1 D S^-1, S^-1 G S^-1)`` for diagonal D, G, S = powers of two near
    ``D^1/2``: an exact scaling in floating point, which leaves mu and the LMI's sign
    unchanged, and makes certificates of a wide-ranging D computable in double precision.
    """
    de = np.real(np.diag(D))
    e = np.exp2(np.round(0.5 * np.log2(np.where(de > 0, de, 1.0))))
    scale = 1.0 / e ** 2
    return (Mp * (e[:, None] / e[None, :]), D * np.sqrt(scale[:, None] * scale[None, :]),
            G * np.sqrt(scale[:, None] * scale[None, :]))


def _certified_balanced(Mp, de, gp):
    """``_certified_beta`` of diagonal scalings on the balanced matrix (:func:`_balanced`)."""
    D, G = np.diag(de).astype(complex), np.diag(gp).astype(complex)
    if not (np.all(np.isfinite(de)) and np.all(de > 0) and np.all(np.isfinite(gp))):
        return math.inf, D, G
    return _certified_beta(*_balanced(Mp, D, G)), D, G
