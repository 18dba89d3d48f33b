"""cpgjax simulate: run the CPG alone (no physics), write a CSV of joint angles and a plot."""

from __future__ import annotations

import json

from cpgjax.cli.common import (
    add_drive,
    add_source,
    check_output_path,
    finite_float,
    load_source,
    parse_drive,
    positive_float,
)
from cpgjax.errors import InputError

EXAMPLE = "cpgjax simulate --gait forward --seconds 30 --csv f.csv --plot f.png"


def _switch(text: str):
    """T=NAME (a built-in gait) or T=FILE (a params file) from T seconds on."""
    time, sep, what = text.partition("=")
    if not sep or not what:
        raise InputError(f"--switch must look like SECONDS=GAIT_OR_FILE, got '{text}'")
    try:
        t = finite_float(time)
    except Exception:
        raise InputError(f"--switch time is not a finite number: '{time}'") from None
    return t, what


def _perturb(text: str):
    """T=JSON object of state deltas, e.g. 5='{"phi": [1, 0, 0]}'."""
    time, sep, what = text.partition("=")
    try:
        t = finite_float(time)
        delta = json.loads(what)
        if not sep or not isinstance(delta, dict):
            raise ValueError
    except Exception:
        raise InputError(f"--perturb must look like SECONDS='{{\"phi\": [..], \"r\": [..]}}', got '{text}'") from None
    return t, delta


def add_parser(sub):
    p = sub.add_parser("simulate", help="run the CPG network alone (no physics)")
    add_source(p)
    p.add_argument("--seconds", type=positive_float, required=True, help="duration, s")
    p.add_argument("--method", choices=("euler", "rk4"), default="euler", help="integrator (default: euler, as the seed)")
    p.add_argument("--switch", action="append", default=[], metavar="T=GAIT|FILE", help="switch parameters at T seconds (repeatable)")
    p.add_argument("--perturb", action="append", default=[], metavar="T=JSON", help="add state deltas at T seconds, e.g. 5='{\"phi\": [1,0,0]}' (repeatable)")
    add_drive(p)
    p.add_argument("--csv", metavar="FILE", help="write t (s) and one column per joint (degrees)")
    p.add_argument("--plot", metavar="FILE.png", help="plot joint angles and state variables")
    p.add_argument("--save", metavar="RUN.npz", help="save the run for `cpgjax plot`")
    return p


def run(args) -> int:
    from cpgjax import gaits, network, params

    check_output_path(args.csv, (".csv",), "--csv")
    check_output_path(args.plot, (".png",), "--plot")
    check_output_path(args.save, (".npz",), "--save")
    drive = parse_drive(args)
    config = load_source(args)
    switches = []
    for text in args.switch:
        t, what = _switch(text)
        other = gaits.hexapod_gait(what) if what in gaits.BUILTIN else params.load(what)
        if other.joints != config.joints:
            raise InputError(f"--switch {what}: joints {list(other.joints)} differ from {list(config.joints)}")
        if other.model != config.model:
            raise InputError(f"--switch {what}: model '{other.model}' differs from '{config.model}'")
        switches.append(network.Switch(t, other.params))
    perturbations = [network.Perturbation(*_perturb(text)) for text in args.perturb]
    traj = network.simulate(config, args.seconds, switches, perturbations, method=args.method, drive=drive)
    if args.csv:
        from cpgjax.plots import write_joint_csv

        write_joint_csv(args.csv, config.joints, traj)
    if args.plot:
        from cpgjax.plots import plot_cpg

        marks = [] if drive is None else [t for t in drive.times if 0 < t < args.seconds]
        plot_cpg(args.plot, config, traj, events=[s.time for s in switches] + [p.time for p in perturbations] + marks)
    if args.save:
        from cpgjax import runs

        runs.save(runs.from_trajectory(config.joints, traj, config.name or "", config.model), args.save)
    if not (args.csv or args.plot or args.save):
        final = {j: float(v) for j, v in zip(config.joints, traj.theta[-1])}
        out = {"seconds": float(traj.t[-1]), "final_theta_rad": final}
        if traj.drive is not None:
            out["final_drive"] = float(traj.drive[-1])
        args.stdout.write(json.dumps(out) + "\n")
    return 0
