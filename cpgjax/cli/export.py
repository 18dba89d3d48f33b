"""cpgjax export PARAMS.json [MORE.json ...] --out DIR [--robot NAME|none] [--servos FILE] [--sensors FILE] [--fixed-point]
[--drive-input const|analog:A0|serial [--drive-range LO,HI]]: write firmware."""

from __future__ import annotations

import json
from pathlib import Path

from cpgjax.errors import InputError

EXAMPLE = "cpgjax export runs/hexapod-forward/best.json forward.json --robot hexapod3 --out firmware/hexapod"
NO_ROBOT = "none"


def _pins(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(p) for p in text.split(",") if p.strip())
    except ValueError:
        raise InputError(f"--servo-pins must be comma-separated pin numbers, got '{text}'") from None


def add_parser(sub):
    from cpgjax import robots

    p = sub.add_parser("export", help="write a C header, the C update and an Arduino sketch for one or more gaits")
    p.add_argument("params", nargs="+", metavar="PARAMS.json", help="params files (cpgjax.params/1, or /2 with drive maps), one gait each; the first starts the sketch")
    p.add_argument("--out", required=True, metavar="DIR", help="sketch folder to write (the sketch is DIR/DIR.ino)")
    p.add_argument("--robot", default="hexapod3", metavar="NAME",
                   help=f"registry robot whose servo signs, offsets and joint ranges the board applies, as the simulator does "
                        f"(default hexapod3; registry: {', '.join(robots.ROBOTS)}; '{NO_ROBOT}': oscillator k drives servo k, sign +1)")
    p.add_argument("--servos", metavar="FILE", help="servo mounting (TOML: pins, direction, trim_us, us_per_rad, pulse range; docs/firmware.md)")
    p.add_argument("--sensors", metavar="FILE", help="with feedback terms: the pin and scale of each sensor channel (TOML; "
                   "default analog pins A0, A1, ...; docs/firmware.md)")
    p.add_argument("--fixed-point", action="store_true", help="integer phases and a Q15 sine table (for networks the float update cannot run in time)")
    p.add_argument("--names", nargs="+", metavar="NAME", help="C names of the gaits, one per params file (default: each file's name)")
    p.add_argument("--servo-pins", metavar="P,P,...", help=f"with --robot {NO_ROBOT}: Arduino pins of oscillators 0, 1, ... (default 9,10,11)")
    p.add_argument("--drive-input", metavar="SOURCE",
                   help="for gaits with drive maps, where the sketch reads the drive: const (default: the gait's default drive), "
                        "analog:A0 .. analog:A5 (a potentiometer, 0..1023 onto the drive range) or serial ('d' then a byte "
                        "0..255 onto the drive range); docs/firmware.md")
    p.add_argument("--drive-range", metavar="LO,HI",
                   help="the drives the analogue or serial input's ends stand for (default: the gaits' lowest d_lo to highest d_hi)")
    return p


def run(args) -> int:
    from cpgjax import params, robots
    from cpgjax.export import drive_c, export, load_mounting, servos

    drive_input = drive_c.parse_input(args.drive_input, args.drive_range)  # before loading: a bad value writes nothing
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
    kwargs = {}
    if args.robot == NO_ROBOT:
        if args.servos:
            raise InputError(f"--servos names a robot's actuators: use it with --robot, not --robot {NO_ROBOT}")
        pins = _pins(args.servo_pins) if args.servo_pins else None
        kwargs["servos"] = servos.plain_servos(configs[0].joints, pins)
    else:
        if args.servo_pins:
            raise InputError(f"--servo-pins is for --robot {NO_ROBOT}; with a robot, give pins in the --servos file")
        robot = robots.get_robot(args.robot)
        try:
            robot.check_config(configs[0])
        except InputError as err:
            raise InputError(f"{err}; for a network that is no registry robot, pass --robot {NO_ROBOT}") from None
        kwargs["robot"] = robot
        if args.servos:
            kwargs["mounting"] = load_mounting(args.servos, [jm.actuator for jm in robot.joints])
    result = export(configs, args.out, names=names, sources=[Path(p).name for p in args.params],
                    fixed_point=args.fixed_point, sensors=args.sensors, drive_input=drive_input, **kwargs)
    args.stdout.write(json.dumps(result.summary()) + "\n")
    return 0
