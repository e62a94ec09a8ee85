"""``symsusp models [--json]``: every model with its signals and open-loop modes."""

from __future__ import annotations

import json

from ..model import names, plants
from ..model.params import load as load_params
from .options import add_params


def configure(p) -> None:
    p.add_argument("--json", action="store_true", help="machine-readable output")
    add_params(p)
    p.set_defaults(func=run)


def run(args) -> int:
    params = load_params(args.params)
    data = {}
    for model in names.MODELS:
        data[model] = {
            "states": list(names.states(model)),
            "disturbances": list(names.disturbances(model)),
            "controls": list(names.controls(model)),
            "performance": list(names.performance(model)),
            "measured": list(names.measured(model)),
            "monitor": list(names.monitor(model)),
            "modes": plants.modes(model, params),
        }
    if args.json:
        print(json.dumps(data, indent=2, sort_keys=True))
        return 0
    for model, info in data.items():
        print(f"{model}")
        for key in ("states", "disturbances", "controls", "performance", "measured", "monitor"):
            print(f"  {key:13s} {', '.join(info[key]) or '-'}")
        print("  open-loop modes (oscillatory: frequency, damping ratio; real: time constant)")
        for mode in info["modes"]:
            if mode["oscillatory"]:
                print(f"    {mode['frequency_hz']:8.3f} Hz  zeta = {mode['damping_ratio']:.3f}")
            else:
                print(f"    real pole {mode['pole'][0]:9.3f} 1/s")
    return 0
