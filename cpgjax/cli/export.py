"""cpgjax export PARAMS.json [MORE.json ...] --out DIR [--fixed-point]: write firmware."""

from __future__ import annotations

import json
from pathlib import Path

from cpgjax.errors import InputError

EXAMPLE = "cpgjax export runs/hexapod-forward/best.json forward.json --out firmware/hexapod"


def _pins(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(p) for p in text.split(",") if p.strip())
    except ValueError:
        raise InputError(f"--servo-pins must be comma-separated pin numbers, got '{text}'") from None


def add_parser(sub):
    p = sub.add_parser("export", help="write a C header, the C update and an Arduino sketch for one or more gaits")
    p.add_argument("params", nargs="+", metavar="PARAMS.json", help="params files (cpgjax.params/1), one gait each; the first starts the sketch")
    p.add_argument("--out", required=True, metavar="DIR", help="sketch folder to write (the sketch is DIR/DIR.ino)")
    p.add_argument("--fixed-point", action="store_true", help="integer phases and a Q15 sine table (for networks the float update cannot run in time)")
    p.add_argument("--names", nargs="+", metavar="NAME", help="C names of the gaits, one per params file (default: each file's name)")
    p.add_argument("--servo-pins", metavar="P,P,...", help="Arduino pins of oscillators 0, 1, ... (default 9,10,11)")
    return p


def run(args) -> int:
    from cpgjax import params
    from cpgjax.export import ServoMap, export

    configs = [params.load(path) for path in args.params]
    if args.names is not None:
        if len(args.names) != len(configs):
            raise InputError(f"--names gives {len(args.names)} names for {len(configs)} params files")
        names = list(args.names)
    else:
        # A gait is named after its "name" (or its file): job names such as
        # 'hexapod-forward' are common, so hyphens become underscores; anything else
        # that is not a C identifier is reported.
        names = [(c.name if c.name is not None else Path(path).stem).replace("-", "_") for c, path in zip(configs, args.params)]
    servo = ServoMap(pins=_pins(args.servo_pins)) if args.servo_pins else ServoMap()
    result = export(configs, args.out, names=names, sources=[Path(p).name for p in args.params],
                    fixed_point=args.fixed_point, servo=servo)
    args.stdout.write(json.dumps(result.summary()) + "\n")
    return 0
