"""``symsusp params [--params FILE]``: print the default parameter file, or validate one."""

from __future__ import annotations

import sys

from ..model.params import load as load_params
from .options import add_params


def configure(p) -> None:
    add_params(p)
    p.set_defaults(func=run)


def run(args) -> int:
    params = load_params(args.params)
    if args.params is not None:
        print(f"{args.params}: valid", file=sys.stderr)
    sys.stdout.write(params.to_toml())
    return 0
