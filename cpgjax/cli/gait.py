"""cpgjax gait NAME --json: print a built-in gait as a params file."""

from __future__ import annotations

from cpgjax import gaits, params

EXAMPLE = "cpgjax gait forward --json > forward.json"


def add_parser(sub):
    p = sub.add_parser("gait", help="print a built-in gait as a params file")
    p.add_argument("name", metavar="NAME", help=f"one of {', '.join(gaits.BUILTIN)}")
    p.add_argument("--json", action="store_true", help="print the params file (JSON); the default")
    return p


def run(args) -> int:
    args.stdout.write(params.dumps(gaits.hexapod_gait(args.name)))
    return 0
