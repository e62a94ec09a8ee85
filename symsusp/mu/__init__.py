"""Structured singular value (mu) bounds with checked certificates.

Upper bounds come from D and G scalings (the Fan-Tits-Doyle / Young mixed-mu
LMI); lower bounds come from a structured perturbation ``Delta`` that makes
``I - M Delta`` singular.  Each reported number has been re-checked from its
certificate by this module, so it does not rest on what a solver says it found.

Block structure (MATLAB ``mussv`` convention)
----------------------------------------------
``blocks`` is a sequence of pairs ``(r, c)``, one per uncertainty block, in the
order in which the blocks appear along the diagonal of ``Delta``:

* ``(-r, 0)`` -- real scalar repeated ``r`` times (``delta * I_r``, ``delta`` real);
  ``(-1, 1)`` is accepted as a synonym of ``(-1, 0)``;
* ``(r, 0)`` -- complex scalar repeated ``r`` times; ``(1, 1)`` is the same as ``(1, 0)``;
* ``(r, c)`` with ``r, c >= 1`` (not ``(1, 1)``) -- a full complex ``r x c`` block.

``Delta`` is therefore ``(sum r) x (sum c)`` and, as in ``mussv``, ``M`` must be
``(sum c) x (sum r)`` so that ``M @ Delta`` is square.  mu is
``1 / min{||Delta|| : det(I - M Delta) = 0}`` (0 if no structured ``Delta`` makes
``I - M Delta`` singular), with ``||Delta||`` the largest block spectral norm.

Upper-bound certificate
-----------------------
``D`` (``sum r`` square, acting on the columns of ``M``), ``D_out`` (``sum c``
square, acting on its rows) and ``G`` (``(sum r) x (sum c)``) such that::

    M^H D_out M + j (G M - M^H G^H) - upper^2 D  <=  0,   D, D_out > 0.

``D`` and ``D_out`` are full Hermitian on repeated-scalar blocks and ``d I`` on
full blocks (for square structures ``D_out == D``); ``G`` is Hermitian and
nonzero only on real-scalar blocks.

Examples
--------
>>> import numpy as np
>>> from symsusp import mu
>>> M = np.array([[1.0, 2.0], [0.5, 1.0]])
>>> b = mu.bounds(M, [(2, 2)])              # one full block: mu = sigma_max(M)
>>> bool(np.isclose(b.upper, np.linalg.norm(M, 2)))
True
"""

from .bounds import bounds
from .grid import sweep
from .structure import MuBounds, MuSweep, parse_blocks
from .upper import lmi_max_eig

__all__ = ["MuBounds", "MuSweep", "bounds", "sweep", "lmi_max_eig", "parse_blocks"]
