"""One thread for the BLAS libraries, scoped around the hot loops of synthesis and mu.

The matrices of this project are small (~10-40 states): a multi-threaded BLAS only adds
synchronisation, and on a loaded 2-core machine it made each SB10AD call ~7x slower
(75 ms vs 10 ms for the 24-state half car) and each 9x9 AB13MD/SLSQP call 5-10x slower.
slycot bundles its own OpenBLAS, so ``OPENBLAS_NUM_THREADS`` would have to be set before
import; threadpoolctl limits every BLAS already loaded and restores it on exit.
"""

from __future__ import annotations

__all__ = ["single_threaded"]


def single_threaded():
    """Context manager: BLAS on one thread inside the ``with`` block, restored after it.

    Examples
    --------
    >>> from symsusp.blas import single_threaded
    >>> with single_threaded():
    ...     pass
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")
