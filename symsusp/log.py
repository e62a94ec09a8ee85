"""Progress reporting through :mod:`logging` (logger ``"symsusp"``), with an ETA on long work.

The library only emits records; it never configures handlers.  The CLI attaches one
stderr handler (``-q`` shows warnings only, ``-v`` adds debug records); an application
that embeds symsusp configures the ``"symsusp"`` logger as it likes.

Examples
--------
>>> import logging
>>> from symsusp import log
>>> with log.stage("a short step"):
...     pass
"""

from __future__ import annotations

import logging
import time
from contextlib import contextmanager

__all__ = ["logger", "stage", "Progress"]

logger = logging.getLogger("symsusp")


@contextmanager
def stage(label: str):
    """Log the start and the wall time of a step (level INFO)."""
    logger.info("%s ...", label)
    start = time.perf_counter()
    yield
    logger.info("%s done in %.2f s", label, time.perf_counter() - start)


class Progress:
    """Counts work items and logs ``label: i/total done, ETA ...`` at most every ``every`` s.

    The ETA is the mean time per finished item times the items left.

    Examples
    --------
    >>> p = Progress(3, "items", every=0.0)
    >>> for _ in range(3):
    ...     p.advance()
    >>> p.done
    3
    """

    def __init__(self, total: int, label: str, *, every: float = 10.0):
        self.total, self.label, self.every = int(total), label, float(every)
        self.done = 0
        self._start = self._last = time.perf_counter()

    def advance(self, n: int = 1, detail: str = "") -> None:
        """Mark ``n`` more items done; log if ``every`` seconds passed since the last line."""
        self.done += n
        now = time.perf_counter()
        if now - self._last < self.every or self.done >= self.total:
            return
        self._last = now
        rate = (now - self._start) / max(self.done, 1)
        eta = rate * (self.total - self.done)
        logger.info("%s: %d/%d done%s, ETA %s", self.label, self.done, self.total,
                    f" ({detail})" if detail else "", _duration(eta))


def _duration(seconds: float) -> str:
    seconds = max(0.0, seconds)
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"
