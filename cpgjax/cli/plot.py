"""cpgjax plot RUN.npz --out FILE.png: gait diagram, joint traces and phase differences of a run."""

from __future__ import annotations

from cpgjax.cli.common import check_output_path

EXAMPLE = "cpgjax plot run.npz --out run.png"


def add_parser(sub):
    p = sub.add_parser("plot", help="draw a saved run (from simulate/evaluate --save)")
    p.add_argument("run", metavar="RUN.npz", help="a run file written with --save")
    p.add_argument("--out", required=True, metavar="FILE.png", help="where to write the figure")
    return p


def run(args) -> int:
    from cpgjax import plots, runs

    check_output_path(args.out, (".png",), "--out")
    plots.plot_run(args.out, runs.load(args.run))
    return 0
