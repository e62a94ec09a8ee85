"""Simulation: roads, exact linear (ZOH) and nonlinear (CasADi) simulation, statistics, metrics.

:data:`SAMPLE_TIME` is the one sample time of the project: the thesis' 2.5 ms, used by the
road generator, the simulations, the exact stationary statistics of the design search and
the evaluation, unless a caller gives another ``dt``.
"""

#: The thesis' sample time [s] (400 Hz): the default ``dt`` of every simulation.
SAMPLE_TIME = 0.0025
#: The most independent seeds a Monte-Carlo check may take (``--mc-seeds``): each seed is
#: a whole set of records, beyond a few hundred its t interval shrinks only as 1/sqrt(n),
#: and the exact statistics beside it need no seeds at all.
MAX_MC_SEEDS = 1000

__all__ = ["SAMPLE_TIME", "MAX_MC_SEEDS", "DURATION"]

#: The record length of a random-road simulation [s] unless a caller gives another (the
#: thesis' 60 s records).
DURATION = 60.0
