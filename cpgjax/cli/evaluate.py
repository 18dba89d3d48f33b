"""cpgjax evaluate: run a gait or params file on a robot in MJX physics and print metrics."""

from __future__ import annotations

import json
import sys

from cpgjax.cli.common import add_drive, add_source, finite_float, parse_drive, positive_float

EXAMPLE = "cpgjax evaluate --robot hexapod3 --gait forward --seconds 5 --json"


def add_robot_args(p, seconds_help: str) -> None:
    """Arguments evaluate and grad share, so both see exactly the same objective."""
    from cpgjax import objectives, robots, sim

    p.add_argument("--robot", default="hexapod3", help=f"registry robot (default hexapod3; {', '.join(robots.ROBOTS)})")
    p.add_argument("--seconds", type=positive_float, required=True, help=seconds_help)
    p.add_argument("--objective", default="forward", choices=tuple(objectives.OBJECTIVES),
                   help="the objective reported as 'objective' (higher is better; default forward)")
    p.add_argument("--starts", type=int, default=sim.DEFAULT_STARTS,
                   help=f"starts averaged over, each a random phase of the cycle (default {sim.DEFAULT_STARTS})")
    p.add_argument("--seed", type=int, default=0, help="fixes the starts (default 0)")
    p.add_argument("--warmup", type=finite_float, default=sim.DEFAULT_WARMUP,
                   help=f"CPG-only seconds before the physics starts (default {sim.DEFAULT_WARMUP:g})")
    add_world(p)
    p.add_argument("--json", action="store_true", help="print one JSON line (the default)")


def add_world(p) -> None:
    from cpgjax import media

    p.add_argument("--world", choices=media.WORLDS, help="floor dry, under water, or with a pool beyond x = 1 m "
                   "(default: the robot's own; hexapod3 ground, salamander pool)")


def _push(text: str):
    from cpgjax.errors import InputError
    from cpgjax.sim import Push

    try:
        t, dur, fx, fy, fz = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--push must look like T,DURATION,FX,FY,FZ (s, s, N), got '{text}'") from None
    return Push(t, dur, (fx, fy, fz))


def add_parser(sub):
    p = sub.add_parser("evaluate", help="run a gait or params file on a robot in MJX physics; print metrics")
    add_source(p)
    add_robot_args(p, "physics duration, s (after the warm-up)")
    p.add_argument("--push", action="append", default=[], metavar="T,DUR,FX,FY,FZ",
                   help="push the torso with a world-frame force (N) from T for DUR seconds (repeatable)")
    p.add_argument("--perturb", action="append", default=[], metavar="T=JSON",
                   help="add CPG state deltas at T seconds of the physics run, e.g. 1='{\"phi\": [1,0,0]}' (repeatable)")
    add_drive(p, "the physics run, after the warm-up, which runs at the drive of t = 0; --json then adds metrics per segment between breakpoints")
    p.add_argument("--save", metavar="RUN.npz", help="save the first start's run (joints, phases, contacts, torso path) for `cpgjax plot`")
    p.add_argument("--video", metavar="FILE", help="render the first start to .mp4 or .gif")
    p.add_argument("--record-sensors", metavar="TRACE.csv",
                   help="params with feedback terms: write the first start's sensor readings, one row per CPG step "
                        "(the export's channels, N and rad), for `cpgjax firmware-check --sensor-trace`")
    return p


def load_robot_source(args):
    from cpgjax import params, robots

    robot = robots.get_robot(args.robot)
    config = robot.gait(args.gait) if args.gait is not None else params.load(args.params)
    robot.check_config(config)
    return robot, config


def run(args) -> int:
    from cpgjax import render

    render.configure_gl()  # before anything imports MuJoCo
    from cpgjax import network, sim
    from cpgjax.cli.common import check_output_path
    from cpgjax.cli.simulate import _perturb

    check_output_path(args.save, (".npz",), "--save")
    check_output_path(args.video, render.SUFFIXES, "--video")
    check_output_path(args.record_sensors, (".csv",), "--record-sensors")
    drive = parse_drive(args)
    robot, config = load_robot_source(args)
    if args.save:
        from cpgjax import runs

        runs.require_phase(config.model)  # before the compile, not after
    record = args.record_sensors is not None
    want = bool(args.save or args.video or record)
    result = sim.evaluate(
        robot, config, args.seconds, seed=args.seed, objective=args.objective, n_starts=args.starts,
        warmup=args.warmup, pushes=[_push(t) for t in args.push],
        perturbations=[network.Perturbation(*_perturb(t)) for t in args.perturb], return_outputs=want,
        drive=drive, world=args.world, record_sensors=record,
    )
    if result["diverged"]:
        return _diverged(robot, config, args, result)
    if want:
        outputs = result.pop("outputs")
        plant = sim.load_plant(robot, float(config.T))
        if args.save:
            from cpgjax import runs

            runs.save(sim.to_run(plant, config, outputs, drive=drive), args.save)
        if args.video:
            render.write_rollout_video(plant, outputs.qpos[0], args.video)
        if record:
            from cpgjax import feedback
            from cpgjax.export import feedback_c

            feedback_c.write_trace(args.record_sensors, feedback.channels(config.params.feedback.specs), outputs.sensors[0])
    result = {"robot": robot.name, "source": config.name or args.params, **result}
    args.stdout.write(json.dumps(result) + "\n")
    return 0


def _diverged(robot, config, args, result: dict) -> int:
    """A simulation that blew up has no score: JSON with ``diverged`` true and null for
    every non-finite number (``objective`` included), one line on stderr, exit code 3,
    and no --save or --video file."""
    import math

    from cpgjax.cli import EXIT_FAILED

    result.pop("outputs", None)
    def finite_or_null(v):  # through the drive's segments too
        if isinstance(v, dict):
            return {k: finite_or_null(x) for k, x in v.items()}
        if isinstance(v, list):
            return [finite_or_null(x) for x in v]
        return None if isinstance(v, float) and not math.isfinite(v) else v

    clean = finite_or_null(result)
    clean["objective"] = None
    args.stdout.write(json.dumps({"robot": robot.name, "source": config.name or args.params, **clean}) + "\n")
    print(f"cpgjax evaluate: error: the simulation diverged (NaN or inf state in {result['diverged_starts']} of "
          f"{result['n_starts']} starts): no score; the model or the gait is unstable (timestep, stiffness, gains)",
          file=sys.stderr)
    return EXIT_FAILED
