"""A certified lower bound on the D,G-scaling optimum (weak duality), and a local
Newton-type (Overton SQP) minimization of the D,G bound from warm-started scalings.

The D,G upper bound of mu is ``beta* = inf {beta : M^H D M + j(GM - M^H G) - beta^2 D <= 0}``
over the scalings of the block structure (:mod:`symsusp.mu`).  Weak duality: for any
``Z >= 0``, ``Z != 0``, with the G-part of ``j(MZ - ZM^H)`` zero (``Im (MZ)_kk = 0`` on
the real scalar blocks ``k``),

    beta*^2  >=  min_i  tr_i(M Z M^H) / tr_i(Z)          (blocks i with tr_i(Z) > 0),

``tr_i`` the trace of block ``i``.  Proof: if the LMI held at ``beta`` with ``D > 0`` then
``0 >= <LMI, Z> = sum_i d_i (tr_i(M Z M^H) - beta^2 tr_i(Z))`` (the G-part vanishes), so
some block has ``tr_i(M Z M^H) / tr_i(Z) <= beta^2``.  Every upper bound certified from
D,G scalings of the structure -- ours and SLICOT AB13MD's -- is therefore
``>= sqrt(that minimum)``: when our certified bound is within ``(1 + tol)`` of it, no
D,G method can be tighter by more than ``tol``.

This module covers the structures with diagonal scalings (1x1 real scalars, 1x1 complex
scalars and full complex blocks), the ones AB13MD handles.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["dual_lower_bound", "repaired_dual"]


class _Diag:
    """Index bookkeeping of a structure with diagonal D, G (padded coordinates)."""

    def __init__(self, struct):
        self.n = struct.n_pad
        self.nb = len(struct.blocks)
        self.chi = np.zeros((self.nb, self.n))  # block indicators
        for k, (off, b) in enumerate(zip(struct.offsets, struct.blocks)):
            self.chi[k, off:off + b.size] = 1.0
        self.owner = np.argmax(self.chi, axis=0)
        self.real = np.array([off for off, b in zip(struct.offsets, struct.blocks)
                              if b.kind == "real"], dtype=int)  # 1x1 real blocks
        self.real_block = np.array([k for k, b in enumerate(struct.blocks) if b.kind == "real"],
                                   dtype=int)
        self.md = self.nb - 1  # log d of blocks 1.. (block 0 fixed: scale invariance)
        self.mg = self.real.size
        self.m = self.md + self.mg

    def scalings(self, d, gt):
        """Per-block d (> 0) and scaled g~ = g / d (real blocks) -> padded D, G."""
        de = d[self.owner]
        G = np.zeros(self.n)
        G[self.real] = gt * d[self.real_block]
        return np.diag(de).astype(complex), np.diag(G).astype(complex)

    def from_scalings(self, D, G):
        dd = np.real(np.diag(D))
        d = np.array([dd[self.chi[k] > 0].mean() for k in range(self.nb)])
        gt = np.real(np.diag(G))[self.real] / d[self.real_block]
        return d, gt


def _hvec_basis(r):
    """Orthonormal basis (Frobenius, real inner product) of r x r Hermitian matrices."""
    out = []
    for a in range(r):
        E = np.zeros((r, r), complex)
        E[a, a] = 1.0
        out.append(E)
    s = 1.0 / math.sqrt(2.0)
    for a in range(r):
        for b in range(a + 1, r):
            E = np.zeros((r, r), complex)
            E[a, b] = E[b, a] = s
            out.append(E)
            E = np.zeros((r, r), complex)
            E[a, b], E[b, a] = -1j * s, 1j * s
            out.append(E)
    return np.array(out)


_BASES = {r: _hvec_basis(r) for r in range(1, 9)}


def _hvec(X, r):
    """Hermitian (..., r, r) -> coordinates in the basis (..., r^2)."""
    return np.real(np.einsum("kab,...ba->...k", _BASES[r], X))


def _hmat(w, r):
    return np.tensordot(w, _BASES[r], axes=1)


def dual_lower_bound(struct, Mp, Z):
    """Certified lower bound on the squared D,G optimum from a dual matrix ``Z``.

    Parameters
    ----------
    struct : structure from :func:`symsusp.mu.parse_blocks` (diagonal scalings)
    Mp : ndarray, (n, n)
        The padded matrix.
    Z : ndarray, (n, n)
        Hermitian positive semidefinite.

    Returns
    -------
    float
        ``min_i tr_i(M Z M^H) / tr_i(Z)``, each ``tr_i(M Z M^H)`` lowered by a bound on
        its rounding error (``2 n eps (sum_a |M_ia| sqrt(Z_aa))^2``, as ``|Z_ab| <=
        sqrt(Z_aa Z_bb)`` for ``Z >= 0``), if ``Z`` is dual feasible: PSD and the G-part
        ``Im (MZ)_kk`` zero to ``1e-13`` of its scale.  Else 0 (no information).

    Examples
    --------
    >>> import numpy as np
    >>> from symsusp.mu.structure import parse_blocks
    >>> M = np.array([[0.0, 2.0], [0.5, 0.0]], dtype=complex)   # complex scalars: mu = 1
    >>> s = parse_blocks([(1, 0), (1, 0)])
    >>> Z = np.array([[4.0, 0.0], [0.0, 1.0]], dtype=complex)   # beta*^2 >= 1: tight
    >>> bool(abs(dual_lower_bound(s, M, Z) - 1.0) < 1e-12)
    True
    """
    return _dual_bound(_Diag(struct), np.asarray(Mp, complex), np.asarray(Z, complex))


def _dual_bound(info, Mp, Z):
    Z = 0.5 * (Z + Z.conj().T)
    n = info.n
    w = np.linalg.eigvalsh(Z)
    if w[-1] <= 0 or w[0] < -4 * n * _EPS * w[-1]:
        return 0.0
    zd = np.maximum(np.real(np.diag(Z)), 0.0)
    MZ = Mp @ Z
    Ms = np.abs(Mp) @ np.sqrt(zd)  # sum_a |M_ia| sqrt(Z_aa), rowwise
    if info.mg:
        R = info.real
        res = np.abs(MZ[R, R].imag)
        if np.any(res > _GTOL * Ms[R] * np.sqrt(zd[R]) + 1e-300):
            return 0.0
    rows = np.real(np.einsum("ab,ab->a", MZ, Mp.conj()))  # (M Z M^H)_aa
    rows = rows - 2 * n * _EPS * Ms ** 2
    t = info.chi @ rows
    z = (info.chi @ zd) * (1 + 2 * n * _EPS)
    keep = z > 0
    return float(max(np.min(t[keep] / z[keep]), 0.0))


_EPS = np.finfo(float).eps
_GTOL = 1e-13


class _Point:
    """H(d, g~) = N^H N + j(Gamma N - N^H Gamma), N = S M S^-1, S = diag(d)^1/2."""

    def __init__(self, info, Mp, d, gt):
        self.d, self.gt = d, gt
        s = np.sqrt(d[info.owner])
        self.N = s[:, None] * Mp / s[None, :]
        self.gam = np.zeros(info.n)
        self.gam[info.real] = gt
        N, gam = self.N, self.gam
        H = N.conj().T @ N + 1j * (gam[:, None] * N - N.conj().T * gam[None, :])
        self.H = 0.5 * (H + H.conj().T)
        self.lam, self.V = np.linalg.eigh(self.H)

    @property
    def f(self):
        return self.lam[-1]


def _f_only(info, Mp, d, gt):
    s = np.sqrt(d[info.owner])
    N = s[:, None] * Mp / s[None, :]
    gam = np.zeros(info.n)
    gam[info.real] = gt
    H = N.conj().T @ N + 1j * (gam[:, None] * N - N.conj().T * gam[None, :])
    return np.linalg.eigvalsh(0.5 * (H + H.conj().T))[-1]


def _jc(gv, A):
    """j (Gamma A - A^H Gamma) for a real diagonal Gamma = diag(gv) (batched over A)."""
    Ah = np.swapaxes(A, -1, -2).conj()
    return 1j * (gv[..., :, None] * A - Ah * gv[..., None, :])


def _derivatives(info, p, fixed=0):
    """First and second derivatives of H in (log d_1.., g) at p (n x n matrices).

    Variables: d_i -> d_i exp(delta_i) (blocks 1..), g_k -> g_k + d_k gamma_k, so that in
    the scaled frame Gamma_k = (g~_k + gamma_k) exp(-delta_{b(k)}): g stays put when d
    moves (optima with d_k -> 0 at finite g are common with real scalars).
    """
    N, gam = p.N, p.gam
    chi = np.delete(info.chi, fixed, axis=0)
    n, mg = info.n, info.mg
    Nh = N.conj().T
    sgn = chi[:, :, None] - chi[:, None, :]  # (md, n, n): chi_i(a) - chi_i(b)
    K = 0.5 * sgn * N[None]  # dN / d delta_i
    Kh = K.conj().transpose(0, 2, 1)
    gi = -gam[None, :] * chi  # dGamma / d delta_i (diagonals, (md, n))
    Hd = Kh @ N[None] + Nh[None] @ K + _jc(gam, K) + _jc(gi, N[None])
    Ek = np.zeros((mg, n))
    Ek[np.arange(mg), info.real] = 1.0
    Hg = _jc(Ek, N[None])
    Hj = np.concatenate([Hd, Hg]) if mg else Hd
    Kdd = 0.25 * sgn[:, None] * sgn[None, :] * N[None, None]  # (md, md, n, n)
    Kddh = Kdd.conj().transpose(0, 1, 3, 2)
    KhK = np.einsum("iab,lbc->ilac", Kh, K)
    gil = gam[None, None, :] * chi[:, None, :] * chi[None, :, :]
    cross = _jc(gi[:, None, :], K[None])  # j(Gamma_i K_l - K_l^H Gamma_i) at [i, l]
    Hdd = (Kddh @ N + Nh @ Kdd + KhK + KhK.transpose(1, 0, 2, 3) + _jc(gam, Kdd)
           + cross + cross.transpose(1, 0, 2, 3) + _jc(gil, N[None, None]))
    gik = -Ek[None, :, :] * chi[:, None, :]  # (md, mg, n)
    Hdg = _jc(Ek[None], K[:, None]) + _jc(gik, N[None, None])
    return Hj, Hdd, Hdg


def _hessian_term(info, Hdd, Hdg, Z):
    """Re tr(H_jl Z) over all pairs (j, l)."""
    m, md = info.m, info.md
    Q = np.zeros((m, m))
    Q[:md, :md] = np.real(np.einsum("ilab,ba->il", Hdd, Z))
    if info.mg:
        X = np.real(np.einsum("ikab,ba->ik", Hdg, Z))
        Q[:md, md:] = X
        Q[md:, :md] = X.T
    return Q


def _sqp_step(info, p, r, Hj, Hdd, Hdg, frozen=None):
    """Overton's SQP step for a top eigenvalue of multiplicity r: (Delta, w) or None."""
    n, m = info.n, info.m
    U = p.V[:, n - r:]
    lamU = p.lam[n - r:]
    B = U.conj().T[None] @ Hj @ U[None]  # (m, r, r)
    C = _hvec(B, r).T  # (r^2, m)
    e = _hvec(np.eye(r)[None], r)[0]
    # first-order multiplier estimate: min |C^T w| s.t. e.w = 1
    A = np.vstack([C.T, 1e3 * e[None]])
    b = np.zeros(m + 1)
    b[-1] = 1e3
    w0 = np.linalg.lstsq(A, b, rcond=None)[0]
    W0 = _hmat(w0, r)
    ev, EV = np.linalg.eigh(W0)
    W0 = (EV * np.maximum(ev, 0)) @ EV.conj().T
    W0 = W0 / max(np.trace(W0).real, 1e-300)
    Z0 = U @ W0 @ U.conj().T
    Q = _hessian_term(info, Hdd, Hdg, Z0)
    if r < n:
        Vp, lp = p.V[:, : n - r], p.lam[: n - r]
        omega = lamU.mean()
        gap = np.maximum(omega - lp, 1e-14 * max(abs(omega), 1e-300))
        Y = Vp.conj().T[None] @ Hj @ U[None]  # (m, n - r, r)
        Q += 2.0 * np.real(np.einsum("ab,jcb,c,lca->jl", W0, Y.conj(), 1.0 / gap, Y))
    Q = 0.5 * (Q + Q.T)
    ell = _hvec(np.diag(lamU).astype(complex)[None], r)[0]
    r2 = r * r
    K = np.zeros((m + 1 + r2, m + 1 + r2))
    K[:m, :m] = Q
    K[:m, m + 1:] = C.T
    K[m, m + 1:] = -e
    K[m + 1:, :m] = C
    K[m + 1:, m] = -e
    if frozen is not None and frozen.any():  # variables held at their bound: Delta_j = 0
        idx = np.flatnonzero(frozen)
        K[idx, :] = 0.0
        K[idx, idx] = 1.0
        K[m + 1:, idx] = 0.0
    rhs = np.concatenate([np.zeros(m), [-1.0], -ell])
    try:
        sol = np.linalg.lstsq(K, rhs, rcond=1e-14)[0]
    except np.linalg.LinAlgError:
        return None
    return sol[:m], sol[m + 1:], U


def _certificate(info, Mp, p, U, w, r):
    """Dual matrix from a multiplier w on the top-r eigenvectors of H at ``p``, made
    G-feasible by :func:`_repair`, and its certified lower bound (squared)."""
    W = _hmat(w, r)
    ev, EV = np.linalg.eigh(W)
    if ev[-1] <= 0:
        return 0.0, None
    keep = ev > 1e-9 * ev[-1]
    Z = _repair(info, p.N, U @ EV[:, keep], ev[keep], p.V)
    if Z is None:
        return 0.0, None
    # back to M's coordinates: Z = S^-1 Z~ S^-1 (the bound is invariant; M's entries
    # are O(1), the scaled ones can reach ~1/sqrt(DMIN))
    si = 1.0 / np.sqrt(p.d[info.owner])
    Z = si[:, None] * Z * si[None, :]
    Z = Z / np.trace(Z).real
    return _dual_bound(info, Mp, Z), Z


def repaired_dual(struct, Mp, Z):
    """Make a nearly dual-feasible ``Z`` (for example an SDP solver's dual variable)
    exactly G-feasible (to rounding) and positive semidefinite, see :func:`_repair`.

    Returns the repaired Z (trace 1), or None.
    """
    info = _Diag(struct)
    Z = 0.5 * (Z + Z.conj().T)
    ev, EV = np.linalg.eigh(Z)
    if ev[-1] <= 0:
        return None
    keep = ev > 1e-9 * ev[-1]
    Zr = _repair(info, np.asarray(Mp, complex), EV[:, keep], ev[keep], EV)
    return None if Zr is None else Zr / np.trace(Zr).real


def _repair(info, N, Y, om, V):
    """Z = Y Omega Y^H plus a correction that zeroes its G-part.

    The G-residual of ``Y diag(om) Y^H`` (om > 0, Y orthonormal) is cancelled by couplings
    C with an orthonormal complement (first order in C), made positive semidefinite by
    weights alpha_j = k (C Omega^-1 C^H)_jj on the complement (second order; X <= k Diag(X)
    for X >= 0 of size k), repeated until the residual is at rounding level.  The bound is
    recomputed from Z alone (:func:`_dual_bound`), so nothing here needs to be trusted.
    """
    n = info.n
    q = Y.shape[1]
    P = V - Y @ (Y.conj().T @ V)
    Uc, _, _ = np.linalg.svd(P, full_matrices=False)
    Lo = Uc[:, : n - q]
    B = np.hstack([Y, Lo])  # unitary basis, W_full = [[Omega + E, C^H], [C, diag(alpha)]]
    NB = N @ B
    R = info.real

    def gres(Wf):  # Im (N Z)_kk on real blocks, Z = B Wf B^H
        return np.imag(np.einsum("ka,ab,kb->k", NB[R], Wf, B[R].conj()))

    Wf = np.zeros((n, n), complex)
    Wf[:q, :q] = np.diag(om)
    if info.mg:
        # linear map of the free parts (Hermitian E in the top block, complex C) onto gres
        cols = []
        for a in range(q):
            for b in range(a, q):
                for v in ((1.0,) if a == b else (1.0, 1j)):
                    E = np.zeros((n, n), complex)
                    E[a, b] = v
                    E[b, a] = np.conj(v)
                    cols.append(gres(E))
        for a in range(q, n):
            for b in range(q):
                for v in (1.0, 1j):
                    E = np.zeros((n, n), complex)
                    E[a, b] = v
                    E[b, a] = np.conj(v)
                    cols.append(gres(E))
        A = np.array(cols).T
        x = np.zeros(A.shape[1])
        for _ in range(10):
            Wt = Wf.copy()
            E, C = _unpack(x, q, n)
            Wt[:q, :q] += E
            Wt[q:, :q] = C
            Wt[:q, q:] = C.conj().T
            Om = Wt[:q, :q]
            try:
                X = C @ np.linalg.solve(Om, C.conj().T)
            except np.linalg.LinAlgError:
                return None
            alpha = (n - q) * np.real(np.diag(X)) * (1 + 1e-6) if n > q else np.zeros(0)
            Wt[q:, q:] = np.diag(alpha)
            res = gres(Wt)
            # relative to the scale of the check in _dual_bound (invariant under S)
            zt = np.maximum(np.real(np.einsum("ab,bc,ac->a", B, Wt, B.conj())), 0.0)
            sc = (np.abs(N[R]) @ np.sqrt(zt)) * np.sqrt(zt[R])
            if not np.all(np.isfinite(res)) or sc.max() <= 0:
                break
            sc = np.maximum(sc, 1e-20 * sc.max())
            if np.abs(res / sc).max() <= 1e-15:
                break
            try:
                x = x + np.linalg.lstsq(A / sc[:, None], -res / sc, rcond=None)[0]
            except np.linalg.LinAlgError:
                break
        Wf = Wt
    return B @ Wf @ B.conj().T


def _unpack(x, q, n):
    E = np.zeros((q, q), complex)
    k = 0
    for a in range(q):
        for b in range(a, q):
            if a == b:
                E[a, a] = x[k]
                k += 1
            else:
                E[a, b] = x[k] + 1j * x[k + 1]
                E[b, a] = np.conj(E[a, b])
                k += 2
    C = np.zeros((n - q, q), complex)
    for a in range(n - q):
        for b in range(q):
            C[a, b] = x[k] + 1j * x[k + 1]
            k += 2
    return E, C


#: Floor of each d relative to the largest in the local method: below ~1e-10 the scaled
#: matrix's entries reach ~1e5 |M| and its top eigenvalue loses accuracy.
DMIN = 1e-10


def _move(info, d, gt, delta, alpha, fixed):
    """Trial scalings: log steps in d, g kept where d moves."""
    step = np.ones(info.nb)
    step[np.delete(np.arange(info.nb), fixed)] = np.exp(np.clip(alpha * delta[: info.md],
                                                                -5.0, 5.0))
    dn = np.maximum(d * step, DMIN * (d * step).max())
    gn = (gt + alpha * delta[info.md:]) * (d / dn)[info.real_block]
    return dn, gn


def _local_dg(struct, Mp, D0, G0, tol=5e-8, max_iter=30):
    """Experimental: minimize the D,G bound locally from (D0, G0) and certify it.

    Overton's SQP for a top eigenvalue of multiplicity r = 1..3 in (log d, g), blocks that
    want d -> 0 tried at the floor DMIN, and after each step the multiplier's dual matrix
    (:func:`_certificate`).  Quadratic where the optimum is interior (random problems: gap
    ~1e-12 in a few steps); it creeps where the optimal d of some blocks is ~1e-10 .. 1e-14
    of the others, which is the rule on the project's loops (measured: 1-4 % of grid points
    certified).  Not used by :func:`symsusp.mu.sweep`; ``benchmarks/bench_mu_sweep.py``
    measures it (``--local``).

    Returns
    -------
    (D, G, f, L) : padded scalings, f = their beta^2 (uncertified eigenvalue), and L a
        certified lower bound on beta*^2 (0 if none was found).
    """
    info = _Diag(struct)
    d, gt = info.from_scalings(D0, G0)
    d = np.maximum(d / d.max(), DMIN)
    p = _Point(info, Mp, d, gt)
    best_L, rmax = 0.0, 1
    while (rmax + 1) ** 2 <= info.m + 1 and rmax + 1 <= info.n:
        rmax += 1
    for _ in range(max_iter):
        fixed = int(np.argmax(d))
        Hj, Hdd, Hdg = _derivatives(info, p, fixed)
        f0 = p.f
        at_floor = np.zeros(info.m, bool)
        at_floor[: info.md] = np.delete(d, fixed) <= DMIN * d.max() * (1 + 1e-9)
        cand, grads = [], []
        for r in range(1, rmax + 1):
            if r > 1 and p.lam[-r] < f0 - 0.05 * abs(f0):
                break
            step = _sqp_step(info, p, r, Hj, Hdd, Hdg)
            if step is None:
                continue
            delta, w, U = step
            if np.linalg.eigvalsh(_hmat(w, r))[0] < -0.1:
                continue
            L, _ = _certificate(info, Mp, p, U, w, r)
            best_L = max(best_L, L)
            B = U.conj().T[None] @ Hj @ U[None]
            grads.append(_hvec(B, r) @ w)
            frz = at_floor & (delta < 0)
            if frz.any():
                step = _sqp_step(info, p, r, Hj, Hdd, Hdg, frozen=frz)
                if step is None:
                    continue
                delta = step[0]
            cand.append(delta)
        if best_L > 0 and f0 <= best_L * (1 + tol) ** 2:
            break
        best_p = None
        if grads:  # blocks whose d wants to shrink, tried at the floor directly
            up = np.zeros(info.nb, bool)
            up[np.delete(np.arange(info.nb), fixed)] = grads[0][: info.md] > 0
            for mask in [up] + [np.arange(info.nb) == k for k in np.flatnonzero(up)]:
                if not mask.any():
                    continue
                dn = np.where(mask, DMIN * d.max(), d)
                gn = gt * (d / dn)[info.real_block]
                fn = _f_only(info, Mp, dn, gn)
                if fn < f0 - 1e-13 * abs(f0) and (best_p is None or fn < best_p[0]):
                    best_p = (fn, dn, gn)
        for delta in cand:
            alpha = 1.0
            for _ls in range(10):
                dn, gn = _move(info, d, gt, delta, alpha, fixed)
                fn = _f_only(info, Mp, dn, gn)
                # near the optimum a Newton step changes f only at rounding level; take it
                # anyway (it makes the multiplier, hence the certificate, exact)
                if fn < f0 - 1e-13 * abs(f0) or (alpha == 1.0 and fn <= f0 + 1e-14 * abs(f0)
                                                 and np.abs(delta).max() < 1e-4):
                    if best_p is None or fn < best_p[0]:
                        best_p = (fn, dn, gn)
                    break
                alpha *= 0.5
        if best_p is None:
            break
        _, d, gt = best_p
        d = d / d.max()
        p = _Point(info, Mp, d, gt)
    D, G = info.scalings(d, gt)
    return D, G, p.f, best_L
