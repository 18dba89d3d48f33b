"""cpgjax render: a video of a gait or params file walking in MJX physics (.mp4 or .gif)."""

from __future__ import annotations

import argparse

from cpgjax.cli.common import add_drive, add_source, finite_float, parse_drive, positive_float

EXAMPLE = "cpgjax render --robot hexapod3 --gait forward --seconds 5 --out forward.gif"


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must look like WIDTHxHEIGHT, e.g. 320x240, got '{text}'") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise argparse.ArgumentTypeError(f"width and height must be 16..4096 pixels, got '{text}'")
    return w, h


def add_parser(sub):
    from cpgjax import render, robots, sim
    from cpgjax.cli.evaluate import add_world

    p = sub.add_parser("render", help="render a gait or params file walking in MJX physics to .mp4 or .gif")
    p.add_argument("--robot", default="hexapod3", help=f"registry robot (default hexapod3; {', '.join(robots.ROBOTS)})")
    add_source(p)
    p.add_argument("--seconds", type=positive_float, required=True, help="physics duration rendered, s (after the warm-up)")
    p.add_argument("--out", required=True, metavar="FILE.mp4|FILE.gif", help="where to write the video")
    p.add_argument("--warmup", type=finite_float, default=sim.DEFAULT_WARMUP,
                   help=f"CPG-only seconds before the physics starts (default {sim.DEFAULT_WARMUP:g}; 0 starts from rest)")
    p.add_argument("--seed", type=int, default=0, help="fixes the start's phase (default 0)")
    add_drive(p, "the physics run, after the warm-up")
    add_world(p)
    p.add_argument("--fps", type=positive_float, default=render.DEFAULT_FPS,
                   help=f"frames per second, rounded to whole CPG steps (default {render.DEFAULT_FPS:g})")
    p.add_argument("--size", type=_size, default=render.DEFAULT_SIZE, metavar="WxH",
                   help=f"frame size in pixels (default {render.DEFAULT_SIZE[0]}x{render.DEFAULT_SIZE[1]})")
    return p


def run(args) -> int:
    from cpgjax import render

    render.configure_gl()  # before anything imports MuJoCo
    from cpgjax.cli.common import check_output_path
    from cpgjax.cli.evaluate import load_robot_source

    check_output_path(args.out, render.SUFFIXES, "--out")
    drive = parse_drive(args)
    robot, config = load_robot_source(args)
    render.render_config(robot, config, args.seconds, args.out, warmup=args.warmup, seed=args.seed,
                         fps=args.fps, width=args.size[0], height=args.size[1], drive=drive,
                         world=args.world)
    return 0
