"""``symsusp params [--params FILE] [--family F]``: print a family's default parameter file,
or validate one (every problem is a one-line error naming the field)."""

from __future__ import annotations

import sys

from ..errors import ParameterError
from ..models.params import families, family
from ..models.params import load as load_params
from .options import add_generated, add_params


def configure(p, context) -> None:
    add_params(p)
    p.add_argument("--family", default=None, metavar="NAME",
                   help="the model family whose default file to print (default: half-car, or "
                        "the generated folder's only family)")
    add_generated(p)
    p.set_defaults(func=run)


def run(args) -> int:
    if args.params is not None:
        params = load_params(args.params, args.generated)
        print(f"{args.params}: valid ({params.family.name})", file=sys.stderr)
    else:
        known = families(args.generated)
        name = args.family or ("half-car" if "half-car" in known else known[0])
        if name not in known:
            raise ParameterError(f"--family {name!r} is not a family of the generated folder; "
                                 f"families: {', '.join(known)}")
        params = family(name, args.generated).defaults()
    sys.stdout.write(params.to_toml())
    return 0
