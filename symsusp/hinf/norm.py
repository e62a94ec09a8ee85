"""H-infinity norm by Hamiltonian bisection, independent of SLICOT AB13DD.
"""

from __future__ import annotations

import math

import control
import numpy as np

from ..errors import SymsuspError
from .bilinear import discrete_frequency, sample_time, to_continuous

__all__ = ["hinf_norm"]

def _freq_gain(A, B, C, D, w: float) -> float:
    n = A.shape[0]
    G = D + C @ np.linalg.solve(1j * w * np.eye(n) - A, B)
    return float(np.linalg.svd(G, compute_uv=False)[0])


def hinf_norm(sys: control.StateSpace, *, rtol: float = 1e-9, max_iter: int = 60
              ) -> tuple[float, float, float]:
    """H-infinity norm of a stable system by Hamiltonian bisection (BBB).

    Boyd-Balakrishnan-Bruinsma: the lower bound is a singular value actually
    evaluated at some frequency; the upper bound ``(1 + 2 rtol) lower`` is
    certified by the Hamiltonian having no eigenvalue on the imaginary axis
    (an eigenvalue counts only if sigma(G(jw)) really equals the test level there).
    If the bisection stagnates (no frequency gains more), the upper bound is the lowest
    level found above the crossing level at which the test finds no crossing
    (:func:`_clear_level`).
    Independent of SLICOT AB13DD (``control.linfnorm``).

    A discrete system (``dt > 0`` or ``True``) is mapped by the bilinear transform
    ``z = (1 + s dt/2)/(1 - s dt/2)`` (:mod:`symsusp.hinf.bilinear`), which maps the unit
    circle onto the imaginary axis and preserves the norm; the peak frequency is mapped
    back (``omega = 2 atan(nu dt/2)/dt``, at most the Nyquist frequency ``pi/dt``).

    Returns
    -------
    lower, upper, peak_frequency : float
        ``lower <= ||sys||_inf <= upper``; peak frequency in rad/s.

    Examples
    --------
    >>> import control
    >>> lo, hi, w = hinf_norm(control.ss(control.tf([1], [1, 0.2, 1])))
    >>> round(lo, 4), bool(hi / lo - 1 < 1e-8)
    (5.0252, True)
    >>> lo, hi, w = hinf_norm(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1))
    >>> round(lo, 9), w                              # 1/(z - 0.5) peaks at z = 1
    (2.0, 0.0)
    """
    if sys.isdtime(strict=True):
        poles = np.linalg.eigvals(np.asarray(sys.A, float)) if sys.nstates else np.array([])
        if poles.size and np.max(np.abs(poles)) >= 1.0:
            raise SymsuspError("hinf_norm needs a stable system (discrete: all poles with "
                               f"|z| < 1; max |z| = {np.max(np.abs(poles)):.6g})")
        lo, hi, nu = hinf_norm(to_continuous(sys), rtol=rtol, max_iter=max_iter)
        return lo, hi, discrete_frequency(nu, sample_time(sys))
    A, B, C, D = (np.asarray(getattr(sys, m), float) for m in "ABCD")
    n = A.shape[0]
    sig_d = float(np.linalg.svd(D, compute_uv=False)[0]) if D.size else 0.0
    if n == 0:
        return sig_d, sig_d, 0.0
    poles = np.linalg.eigvals(A)
    if np.any(poles.real >= 0):
        raise SymsuspError("hinf_norm needs a stable system (all poles with Re < 0)")
    candidates = [0.0] + sorted({float(abs(p)) for p in poles})
    gains = [_freq_gain(A, B, C, D, w) for w in candidates]
    lower, peak = max(zip(gains, candidates, strict=True))
    if sig_d > lower:
        lower, peak = sig_d, math.inf
    if lower == 0.0:
        return 0.0, 0.0, 0.0
    for _ in range(max_iter):
        gamma = (1.0 + 2.0 * rtol) * lower
        crossings = _crossings(A, B, C, D, gamma)
        if not crossings:
            return lower, gamma, peak
        pts = sorted(set(crossings))
        mids = [0.5 * (a + b) for a, b in zip(pts[:-1], pts[1:], strict=True)] or pts
        new, where = max((_freq_gain(A, B, C, D, w), w) for w in mids + pts)
        if new <= lower:  # numerical stagnation: the crossings are rounding's
            return lower, _clear_level(A, B, C, D, lower, gamma, rtol), peak
        lower, peak = new, where
    return lower, _clear_level(A, B, C, D, lower, (1.0 + 2.0 * rtol) * lower, rtol), peak


def _clear_level(A, B, C, D, lower, gamma, rtol, refine=6):
    """The lowest level found above ``gamma`` at which the Hamiltonian test finds no
    crossing (a certified upper bound on the norm).

    Where the bisection stagnates (no frequency between the crossings gains more than
    ``lower``), the crossings at ``gamma`` are within the test's tolerances of the peak
    (eigenvalues within 1e-6 of the axis, singular values within 1e-6 of the level), as
    beside a lightly damped pole.  The level is raised by doubling steps from ``10 rtol``
    until no crossing is left (``gamma (1 + 10 rtol)`` where that is already clear), then,
    if it had to be raised further, bisected ``refine`` times between the last level with
    crossings and the first without.
    """
    below, step, raised = gamma, 10.0 * rtol, False
    above = gamma * (1.0 + step)
    while _crossings(A, B, C, D, above):
        if above > 2.0 * lower:
            raise SymsuspError(f"hinf_norm: the Hamiltonian has imaginary-axis eigenvalues up "
                               f"to {above:.6g}, twice the largest singular value found "
                               f"({lower:.6g}); the system is too ill-conditioned")
        below, step, raised = above, 2.0 * step, True
        above = gamma * (1.0 + step)
    if not raised:
        return above
    for _ in range(refine):
        mid = 0.5 * (below + above)
        if _crossings(A, B, C, D, mid):
            below = mid
        else:
            above = mid
    return above


def _crossings(A, B, C, D, gamma) -> list[float]:
    """Frequencies w >= 0 where some singular value of G(jw) equals gamma."""
    m, p = B.shape[1], C.shape[0]
    R = gamma**2 * np.eye(m) - D.T @ D
    Ri = np.linalg.inv(R)
    F = A + B @ Ri @ D.T @ C
    H = np.block([[F, B @ Ri @ B.T], [-C.T @ (np.eye(p) + D @ Ri @ D.T) @ C, -F.T]])
    out = []
    for lam in np.linalg.eigvals(H):
        if abs(lam.real) > 1e-6 * (1.0 + abs(lam)) or lam.imag < 0:
            continue
        w = float(lam.imag)
        n = A.shape[0]
        G = D + C @ np.linalg.solve(1j * w * np.eye(n) - A, B)
        svals = np.linalg.svd(G, compute_uv=False)
        if np.min(np.abs(svals - gamma)) <= 1e-6 * gamma:  # a genuine crossing
            out.append(w)
    return out

