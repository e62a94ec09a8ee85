"""CLI: ``symsusp reproduce`` -- the whole study in one command (see :mod:`symsusp.study.reproduce`)."""

from __future__ import annotations

import signal
import threading
from pathlib import Path

from .. import files
from ..log import stage
from ..models.params import load as load_params
from .options import add_params, seed


def configure(p, context) -> None:  # noqa: ARG001 - the study is the thesis' half car
    p.description = ("Check generated/, cross-check the thesis appendix, simulate the passive "
                     "car, design and certify both H-infinity controllers, simulate all roads, "
                     "run the mu-analysis, and write report.md, report.html, figures and "
                     "results.json into --out.")
    p.add_argument("--out", default="out", help="output folder (default out/)")
    p.add_argument("--quick", action="store_true",
                   help="short simulations and a coarse mu grid, for a fast look")
    p.add_argument("--seed", type=seed, default=0, help="road and noise seed (default 0)")
    add_params(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..study import reproduce

    params = load_params(args.params)  # before anything is written: a bad file writes nothing
    files.check_output_folder(args.out, replace=True)  # and a bad --out costs nothing
    out = Path(args.out)
    with stage(f"reproducing the study into {out}/"
                        + (" (quick)" if args.quick else "")), _terminate_as_interrupt():
        state = reproduce.run(out, params=params, seed=args.seed, quick=args.quick)
    total = sum(state.timings.values())
    print(f"wrote {out}/report.md, {out}/report.html, {out}/results.json and "
          f"{len(state.figures)} figures in {total:.1f} s")
    cpu = reproduce.stage_cpu(state)
    print(f"  {'stage':12s} {'wall':>9s}  {'(share)':>8s}  {'CPU':>8s}")
    for name, seconds in state.timings.items():
        print(f"  {name:12s} {seconds:7.2f} s  ({100 * seconds / total:4.1f} %)  "
              f"{cpu.get(name, 0.0):6.1f} s")
    print("  (CPU: this process and the workers' tasks of the stage; the mu analysis and the "
          "thesis comparison run in the workers while the closed-loop stage runs)")
    return 0


class Terminated(KeyboardInterrupt):
    """``SIGTERM`` during a run: handled like Ctrl-C, the exit status is 143 (128 + 15)."""

    exit_status = 128 + signal.SIGTERM


class _terminate_as_interrupt:
    """While the run lasts, ``kill`` (SIGTERM) stops it like Ctrl-C, so that it stops its
    workers and removes its temporary folder (the previous handler is restored afterwards)."""

    def __enter__(self):
        self.previous = None
        if threading.current_thread() is threading.main_thread():
            self.previous = signal.signal(signal.SIGTERM, self._raise)

    @staticmethod
    def _raise(signum, frame):
        raise Terminated

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGTERM, self.previous)
        return False
