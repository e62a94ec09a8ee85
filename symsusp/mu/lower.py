"""Lower bounds on mu: a structured Delta that makes ``I - M Delta`` singular, found by
local search and checked.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.optimize

__all__: list[str] = []

# A Delta counts as destabilizing when sigma_min(I - M Delta) is below this,
# relative to 1 + ||M Delta||: ~1e4 eps, what a few Newton polishing steps reach.
_SINGULAR_TOL = 1e-10

class _DeltaParam:
    """Real parameter vector <-> structured Delta (original, unpadded sizes)."""

    def __init__(self, struct):
        self.struct = struct
        self.slices, self.rsl, self.csl = [], [], []
        p = r0 = c0 = 0
        for b in struct.blocks:
            k = {"real": 1, "complex": 2}.get(b.kind, 2 * (b.rows + b.cols))
            self.slices.append(slice(p, p + k))
            self.rsl.append(slice(r0, r0 + b.rows))
            self.csl.append(slice(c0, c0 + b.cols))
            p, r0, c0 = p + k, r0 + b.rows, c0 + b.cols
        self.size = p

    def delta(self, p):
        D = np.zeros((self.struct.n_cols, self.struct.n_rows), complex)
        for b, s, rs, cs in zip(self.struct.blocks, self.slices, self.rsl, self.csl):
            v = p[s]
            if b.kind == "real":
                D[rs, cs] = v[0] * np.eye(b.rows)
            elif b.kind == "complex":
                D[rs, cs] = (v[0] + 1j * v[1]) * np.eye(b.rows)
            else:
                u = v[: b.rows] + 1j * v[b.rows: 2 * b.rows]
                w = v[2 * b.rows: 2 * b.rows + b.cols] + 1j * v[2 * b.rows + b.cols:]
                D[rs, cs] = np.outer(u, w.conj())
        return D

    def norms2(self, p):
        out = []
        for b, s in zip(self.struct.blocks, self.slices):
            v = p[s]
            if b.kind == "full":
                out.append(np.dot(v[: 2 * b.rows], v[: 2 * b.rows])
                           * np.dot(v[2 * b.rows:], v[2 * b.rows:]))
            else:
                out.append(np.dot(v, v))
        return np.array(out)

    def norms2_jac(self, p):
        J = np.zeros((len(self.struct.blocks), self.size))
        for k, (b, s) in enumerate(zip(self.struct.blocks, self.slices)):
            v = p[s]
            if b.kind == "full":
                nu, nw = np.dot(v[: 2 * b.rows], v[: 2 * b.rows]), np.dot(v[2 * b.rows:],
                                                                          v[2 * b.rows:])
                J[k, s] = np.concatenate([2 * v[: 2 * b.rows] * nw, 2 * v[2 * b.rows:] * nu])
            else:
                J[k, s] = 2 * v
        return J

    def from_delta(self, D):
        """Project a (possibly unstructured-by-kind) Delta onto the parametrization."""
        p = np.zeros(self.size)
        for b, s, rs, cs in zip(self.struct.blocks, self.slices, self.rsl, self.csl):
            blk = D[rs, cs]
            if b.kind == "real":
                p[s] = [np.trace(blk).real / b.rows]
            elif b.kind == "complex":
                z = np.trace(blk) / b.rows
                p[s] = [z.real, z.imag]
            else:
                U, sig, Vh = np.linalg.svd(blk)
                u, w = U[:, 0] * math.sqrt(sig[0]), Vh[0].conj() * math.sqrt(sig[0])
                p[s] = np.concatenate([u.real, u.imag, w.real, w.imag])
        return p

    def eig_residual(self, M, p):
        """lambda - 1 for the eigenvalue of M Delta closest to 1, and its gradient."""
        MD = M @ self.delta(p)
        lam, Y, X = scipy.linalg.eig(MD, left=True, right=True)
        k = int(np.argmin(np.abs(lam - 1)))
        x, y = X[:, k], Y[:, k]
        den = y.conj() @ x
        if abs(den) < 1e-14:
            den = 1e-14
        wrow = (y.conj() @ M) / den
        g = np.zeros(self.size, complex)
        for b, s, rs, cs in zip(self.struct.blocks, self.slices, self.rsl, self.csl):
            base = wrow[rs] @ x[cs] if b.kind != "full" else None
            if b.kind == "real":
                g[s] = [base]
            elif b.kind == "complex":
                g[s] = [base, 1j * base]
            else:
                v = p[s]
                u = v[: b.rows] + 1j * v[b.rows: 2 * b.rows]
                w = v[2 * b.rows: 2 * b.rows + b.cols] + 1j * v[2 * b.rows + b.cols:]
                du = wrow[rs] * (w.conj() @ x[cs])
                dw = (wrow[rs] @ u) * x[cs]
                g[s] = np.concatenate([du, 1j * du, dw, -1j * dw])
        return lam[k] - 1, g


def _polish_newton(param, M, p, steps=6):
    """Minimum-norm Gauss-Newton steps on Re/Im(lambda - 1) = 0."""
    for _ in range(steps):
        r, g = param.eig_residual(M, p)
        if abs(r) < 1e-15:
            break
        J = np.vstack([g.real, g.imag])
        p = p - np.linalg.lstsq(J, np.array([r.real, r.imag]), rcond=None)[0]
    return p


def _solve_lower(param, M, p0):
    """Local minimization of ||Delta|| subject to det(I - M Delta) = 0 from p0."""
    nb = len(param.struct.blocks)
    z0 = np.concatenate([p0, [param.norms2(p0).max()]])
    # When M and Delta are real, lambda stays real and Im(lambda - 1) = 0 holds
    # identically: keep only the independent combinations of the two equations.
    _, g0 = param.eig_residual(M, p0)
    U, S, _ = np.linalg.svd(np.vstack([g0.real, g0.imag]))
    if S[0] == 0:
        return p0
    U = U[:, : int(np.sum(S > 1e-8 * S[0]))]

    def eq(z):
        r, _ = param.eig_residual(M, z[:-1])
        return U.T @ np.array([r.real, r.imag])

    def eq_jac(z):
        _, g = param.eig_residual(M, z[:-1])
        return np.hstack([U.T @ np.vstack([g.real, g.imag]), np.zeros((U.shape[1], 1))])

    cons = [
        {"type": "eq", "fun": eq, "jac": eq_jac},
        {"type": "ineq", "fun": lambda z: z[-1] - param.norms2(z[:-1]),
         "jac": lambda z: np.hstack([-param.norms2_jac(z[:-1]), np.ones((nb, 1))])},
    ]
    with np.errstate(all="ignore"):
        res = scipy.optimize.minimize(lambda z: z[-1], z0, jac=lambda z: np.eye(len(z))[-1],
                                      constraints=cons, method="SLSQP",
                                      options={"ftol": 1e-12, "maxiter": 100})
    return _polish_newton(param, M, res.x[:-1])


def _destabilizing(param, M, p):
    """Norm of Delta(p) if it really makes I - M Delta singular, else inf."""
    if not np.all(np.isfinite(p)):
        return math.inf
    Delta = param.delta(p)
    MD = M @ Delta
    smin = np.linalg.svd(np.eye(MD.shape[0]) - MD, compute_uv=False)[-1]
    if smin > _SINGULAR_TOL * (1 + np.linalg.norm(MD, 2)):
        return math.inf
    return _delta_norm(param, Delta)


def _delta_norm(param, Delta):
    return max(np.linalg.norm(Delta[rs, cs], 2) for rs, cs in zip(param.rsl, param.csl))


def _aligned_start(param, M, b):
    """Delta aligning M b with b block by block, scaled to put an eigenvalue at 1."""
    a = M @ b
    Delta = np.zeros((param.struct.n_cols, param.struct.n_rows), complex)
    for blk, rs, cs in zip(param.struct.blocks, param.rsl, param.csl):
        ak, bk = a[cs], b[rs]
        na = np.vdot(ak, ak).real
        if na < 1e-300:
            continue
        if blk.kind == "full":
            Delta[rs, cs] = np.outer(bk, ak.conj()) / na
        else:
            z = np.vdot(ak, bk) / na
            Delta[rs, cs] = (z.real if blk.kind == "real" else z) * np.eye(blk.rows)
    lam = np.linalg.eigvals(M @ Delta)
    if not np.any(np.abs(lam) > 0):
        return None
    # the eigenvalue nearest the positive real axis (largest real part) becomes 1
    lk = lam[np.argmax(lam.real + 1e-3 * np.abs(lam))]
    for blk, rs, cs in zip(param.struct.blocks, param.rsl, param.csl):
        Delta[rs, cs] /= abs(lk) if blk.kind == "real" else lk
    return param.from_delta(Delta)


#: The local searches stop once one reaches this close (relative) to the upper bound
#: they are given: the others could gain less than that.
CLOSE_ENOUGH = 1e-6


def _lower_bound(struct, M, starts_b, warm=None, n_random=2, seed=0, upper=math.inf):
    """Best certified destabilizing Delta over a few local searches (the rest skipped once
    one is within CLOSE_ENOUGH of ``upper``)."""
    param = _DeltaParam(struct)
    candidates = [] if warm is None else [warm]
    rng = np.random.default_rng(seed)
    for b in starts_b:
        p = _aligned_start(param, M, b)
        if p is not None:
            candidates.append(p)
    for _ in range(n_random):
        b = rng.standard_normal(struct.n_cols) + 1j * rng.standard_normal(struct.n_cols)
        p = _aligned_start(param, M, b)
        if p is not None:
            candidates.append(p)
    best_norm, best_p = math.inf, None
    for p0 in candidates:
        try:
            p = _solve_lower(param, M, p0)
        except (np.linalg.LinAlgError, ValueError):
            continue
        nrm = _destabilizing(param, M, p)
        if nrm < best_norm:
            best_norm, best_p = nrm, p
        # a warm start that already lands within 1e-6 needs no further starts
        if warm is not None and p0 is warm and nrm < math.inf:
            break
        if best_norm < math.inf and best_norm * upper * (1 - CLOSE_ENOUGH) <= 1.0:
            break
    if best_p is None or best_norm == 0:
        return 0.0, None, None
    return 1.0 / best_norm, param.delta(best_p), best_p


