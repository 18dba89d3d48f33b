"""cpgjax firmware-check DIR --json: build and run an export on the host, for the
ATmega328P and in simavr, and compare with the JAX rollout."""

from __future__ import annotations

import json

EXAMPLE = "cpgjax firmware-check firmware/hexapod --json"


def add_parser(sub):
    p = sub.add_parser("firmware-check", help="build and run an export folder (host gcc, avr-gcc, simavr) against the JAX rollout")
    p.add_argument("folder", metavar="DIR", help="a folder written by cpgjax export")
    p.add_argument("--json", action="store_true", help="print the figures as JSON (the default)")
    p.add_argument("--steps", type=int, default=1000, help="steps per gait (default 1000)")
    p.add_argument("--host-only", action="store_true", help="skip avr-gcc and simavr")
    p.add_argument("--sensor-trace", metavar="FILE", help="with feedback terms: recorded readings fed to C and JAX, one row per "
                   "step (.npy, or CSV with one column per channel and an optional header naming them; docs/firmware.md)")
    p.add_argument("--drive-ramp", metavar="T=D,...",
                   help="with drive maps: the drive schedule of the ramp run (default: from half a span below the export's "
                        "drive range to a span above it over 3 s)")
    return p


def run(args) -> int:
    from cpgjax import drive
    from cpgjax.errors import InputError
    from cpgjax.export import feedback_c, load_manifest
    from cpgjax.export.check import firmware_check

    trace = None
    if args.sensor_trace:
        trace, names = feedback_c.load_trace(args.sensor_trace)
        want = [f"{s}/{n}" for s, n in feedback_c.channels(load_manifest(args.folder)["configs"])]
        if names is not None and names != want:
            raise InputError(f"--sensor-trace columns {', '.join(names)} are not the export's channels {', '.join(want)} in order")
    ramp = drive.parse(args.drive_ramp, "--drive-ramp") if args.drive_ramp is not None else None
    result = firmware_check(args.folder, steps=args.steps, avr=not args.host_only, sensor_trace=trace, drive_ramp=ramp)
    args.stdout.write(json.dumps(result) + "\n")
    return 0
