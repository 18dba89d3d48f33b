"""cpgjax plot RUN.npz --out FILE.png: gait diagram, joint traces and phase differences of a run."""

from __future__ import annotations

from cpgjax.cli.common import check_output_path

EXAMPLE = "cpgjax plot run.npz --out run.png"


def add_parser(sub):
    p = sub.add_parser("plot", help="draw a saved run (from simulate/evaluate --save)")
    p.add_argument("run", metavar="RUN.npz", help="a run file written with --save")
    p.add_argument("--out", required=True, metavar="FILE.png", help="where to write the figure")
    p.add_argument("--drive", metavar="D|T=D,..", help="draw this drive command (a number or T=D pairs, s on the run's clock) "
                   "in a drive panel, instead of the drive the run recorded")
    return p


def run(args) -> int:
    import dataclasses

    from cpgjax import plots, runs
    from cpgjax.cli.common import parse_drive

    check_output_path(args.out, (".png",), "--out")
    drive = parse_drive(args)
    run = runs.load(args.run)
    if drive is not None:
        # On the run's own clock, as simulate and evaluate took the command.
        run = dataclasses.replace(run, drive=drive.at(run.t))
    plots.plot_run(args.out, run)
    return 0
