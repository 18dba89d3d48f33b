"""The ``cpgjax`` command line. Parsing and error reporting only: each command module
defines ``add_parser(subparsers)``, ``run(args) -> int`` (which calls one library
function) and ``EXAMPLE``, one command line shown in ``cpgjax --help``. Bad input
becomes one line on stderr and exit code 2, never a traceback.

A command writes its result (JSON, a line) on ``args.stdout``, the process's real
standard output. While commands are imported and run, ``sys.stdout`` and file
descriptor 1 point at stderr instead: installed backends print on import (MJX without
Warp prints "Failed to import warp" with ``print``; C libraries write to fd 1 directly),
and none of that may mix with a result that a pipe or ``json.load`` reads. Sent to
stderr rather than silenced, because a backend's message can be the clue to a problem.
"""

from __future__ import annotations

import argparse
import contextlib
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

DESCRIPTION = """\
Tune the Central Pattern Generator (CPG) of an oscillating robot in differentiable
MuJoCo MJX physics, and put the result on the robot's Arduino, verified: simulate a
gait, score it and its gradient in physics, optimise it from a job file, render it,
and export it as C firmware checked on the host and in simavr."""

EPILOG = """\
examples, one per command (`cpgjax COMMAND --help` lists its options):
{examples}

Files hold radians and seconds. Bad input exits with code 2 and one line on stderr.
More: README.md and docs/ in the cpgjax checkout."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line, not a usage block plus a line."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    import importlib

    modules = [importlib.import_module(f"cpgjax.cli.{name.replace('-', '_')}") for name in COMMAND_MODULES]
    parser = _Parser(prog="cpgjax", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter,
                     epilog=EPILOG.format(examples="\n".join(f"  {m.EXAMPLE}" for m in modules)))
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(title="commands", dest="command", required=True, parser_class=_Parser, metavar="COMMAND")
    for module in modules:
        p = module.add_parser(sub)
        p.formatter_class = argparse.RawDescriptionHelpFormatter
        p.epilog = f"example:\n  {module.EXAMPLE}"
        p.set_defaults(_run=module.run)
    return parser


def _version() -> str:
    from cpgjax import __version__

    return f"cpgjax {__version__}"


@contextlib.contextmanager
def _stdout_to_stderr():
    """Point sys.stdout, and fd 1 where it is the process's stdout, at stderr; yield a
    stream on the real stdout. Under pytest's capsys (sys.stdout not on fd 1) only
    sys.stdout moves, and the yielded stream is the captured one."""
    real = sys.stdout
    try:
        on_fd1 = real.fileno() == 1
    except (AttributeError, OSError, ValueError):  # no file descriptor (io.UnsupportedOperation)
        on_fd1 = False
    out = real
    if on_fd1:
        real.flush()
        saved = os.dup(1)
        os.dup2(2, 1)
        out = os.fdopen(saved, "w", encoding=real.encoding, errors=real.errors, closefd=True)
    sys.stdout = sys.stderr
    try:
        yield out
    finally:
        out.flush()
        sys.stderr.flush()
        sys.stdout = real
        if on_fd1:
            # C libraries' stdio buffers (printf into a pipe is fully buffered) would
            # otherwise be flushed at exit, after fd 1 is the real stdout again.
            _flush_c_stdio()
            os.dup2(out.fileno(), 1)
            out.close()


def _flush_c_stdio() -> None:
    import ctypes

    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library to ask (not on glibc/musl/macOS)
        pass


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "3")
    with _stdout_to_stderr():
        parser = build_parser()  # imports the libraries: JAX, the robot registry
    args = parser.parse_args(argv)  # --help and --version print on the real stdout
    from cpgjax import cache

    cache.enable()
    try:
        with _stdout_to_stderr() as args.stdout:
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
