"""Argument helpers shared by commands."""

from __future__ import annotations

import argparse
import math

from cpgjax import gaits, params
from cpgjax.errors import InputError


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: '{text}'") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: '{text}'")
    return value


def positive_float(text: str) -> float:
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def add_source(parser: argparse.ArgumentParser) -> None:
    """--gait NAME | --params FILE, exactly one."""
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--gait", metavar="NAME", help=f"a built-in gait ({', '.join(gaits.BUILTIN)})")
    group.add_argument("--params", metavar="FILE", help="a params file (cpgjax.params/1 or /2 JSON)")


DRIVE_HELP = ("drive for params with drive maps: a number (constant) or T=D pairs, e.g. 0=1,10=3 "
              "(linear in time between them, held outside; s from the start")


def add_drive(parser: argparse.ArgumentParser, start: str = "the run") -> None:
    parser.add_argument("--drive", metavar="D|T=D,..", help=f"{DRIVE_HELP} of {start})")


def parse_drive(args: argparse.Namespace):
    """The --drive command, or None. Raises InputError (one line) if malformed."""
    from cpgjax import drive

    return None if getattr(args, "drive", None) is None else drive.parse(args.drive)


def load_source(args: argparse.Namespace) -> params.CPGConfig:
    if args.gait is not None:
        return gaits.hexapod_gait(args.gait)
    return params.load(args.params)


def check_output_path(path: str | None, suffixes: tuple[str, ...], flag: str) -> None:
    if path is not None and not path.lower().endswith(suffixes):
        raise InputError(f"{flag} must end with {' or '.join(suffixes)}, got '{path}'")
