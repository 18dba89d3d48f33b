"""The ``cpgjax`` command line. Parsing and error reporting only: each command module
defines ``add_parser(subparsers)`` and ``run(args) -> int`` and calls one library
function. Bad input becomes one line on stderr and exit code 2, never a traceback."""

from __future__ import annotations

import argparse
import os
import sys

from cpgjax.errors import InputError

# One module per command; add new ones here (keeps merges to one line each).
COMMAND_MODULES = (
    "gait",
    "simulate",
    "plot",
    "export",
    "firmware-check",
    "evaluate",
    "grad",
    "optimize",
    "render",
)

EXIT_USAGE = 2
EXIT_FAILED = 3  # the input was fine but the computation gave no result: docs/optimize.md, docs/sim.md


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line, not a usage block plus a line."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    import importlib

    parser = _Parser(prog="cpgjax", description=__doc__.split("\n")[0])
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")
    for name in COMMAND_MODULES:
        module = importlib.import_module(f"cpgjax.cli.{name.replace('-', '_')}")
        p = module.add_parser(sub)
        p.set_defaults(_run=module.run)
    return parser


def _version() -> str:
    from cpgjax import __version__

    return f"cpgjax {__version__}"


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "3")
    parser = build_parser()
    args = parser.parse_args(argv)
    from cpgjax import cache

    cache.enable()
    try:
        return int(args._run(args) or 0)
    except InputError as err:
        print(f"cpgjax {args.command}: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"cpgjax {args.command}: interrupted", file=sys.stderr)
        return 130


def _one_line(err: Exception) -> str:
    return " ".join(str(err).split())


if __name__ == "__main__":
    sys.exit(main())
