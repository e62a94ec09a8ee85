"""Options several commands share, each validated by argparse before any work is done."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..sim import SAMPLE_TIME

__all__ = ["add_params", "add_run_options", "seed", "duration", "integer_at_least",
           "MAX_DURATION"]

#: Longest record a command simulates [s] (a day); longer ones are refused up front.
MAX_DURATION = 86400.0


def add_params(parser: argparse.ArgumentParser) -> None:
    """``--params FILE``: a TOML parameter file (validated before any work is done)."""
    parser.add_argument("--params", metavar="FILE", default=None,
                        help="TOML parameter file (default: thesis values; "
                             "`symsusp params` prints a complete file)")


def seed(text: str) -> int:
    """``--seed``: a whole number >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number; give an integer "
                                         ">= 0") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} is not allowed; give an integer >= 0")
    return value


def duration(text: str) -> float:
    """``--duration``: seconds, more than four samples and at most :data:`MAX_DURATION`."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    low = 4 * SAMPLE_TIME
    if not (math.isfinite(value) and low < value <= MAX_DURATION):
        raise argparse.ArgumentTypeError(
            f"{text} is not allowed; give a number of seconds > {low:g} and <= {MAX_DURATION:g}")
    return value


def integer_at_least(minimum: int):
    """An argparse type: a whole number >= ``minimum``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} is not allowed; give an integer "
                                             f">= {minimum}")
        return value
    parse.__name__ = f"integer >= {minimum}"
    return parse


def add_run_options(parser: argparse.ArgumentParser, default_out: Path,
                    default_duration: float) -> None:
    """``--duration``, ``--seed``, ``--json``, ``--out``, ``--no-plots`` of a simulation."""
    parser.add_argument("--duration", type=duration, default=default_duration, metavar="T",
                        help=f"record length [s] (default {default_duration:g})")
    parser.add_argument("--seed", type=seed, default=0, metavar="S",
                        help="road seed; the sensor noise seed is derived from it (default 0)")
    parser.add_argument("--json", action="store_true", help="print only JSON on stdout")
    parser.add_argument("--out", default=str(default_out), metavar="DIR",
                        help=f"directory for the plots (default {default_out})")
    parser.add_argument("--no-plots", action="store_true", help="skip writing the figures")
