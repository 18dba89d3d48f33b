"""The board moves each joint as the simulator does: the exported firmware's servo
pulses, converted back to joint angles with the mounting file, against the
simulator's actuator controls (``sim.controls``) for the same CPG rollout, on the
host and in simavr. The physics is not needed: only the CPG and the plant's map."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from cpgjax import gaits, network, robots, sim
from cpgjax.errors import ExportError
from cpgjax.export import export, load_manifest, load_mounting
from cpgjax.export.check import build_sketch, run_sketch

from conftest import ROOT

HOST_CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffp-contract=off", "-O2"]

# A reversed servo with a trim, a trimmed one, a plain one; a scale unlike the default.
MOUNTING = """
us_per_rad = 600.0
[middle]
pin = 9
direction = -1
trim_us = 35
[left]
pin = 10
trim_us = -40
[right]
pin = 11
"""

# The registry's hexapod with an offset and a clamp tighter than the MJCF range, so
# that both reach the firmware too.
SHIFTED = dataclasses.replace(
    robots.HEXAPOD3,
    name="hexapod3_shifted",
    joints=(
        robots.JointMap("middle", "middle", sign=-1.0, offset=0.05),
        robots.JointMap("left", "left", sign=-1.0, clamp=(-0.5, 0.6)),
        robots.JointMap("right", "right", sign=1.0, offset=-0.1),
    ),
)


def _angles(us: np.ndarray, mounting_text: str, actuators) -> np.ndarray:
    """Pulses (steps, servos) back to joint angles, rad, from the mounting file alone:
    a pulse of 1500 + trim_us is the MJCF's joint angle 0, and direction -1 turns the
    other way."""
    raw = tomllib.loads(mounting_text)
    out = []
    for k, name in enumerate(actuators):
        m = raw.get(name, {})
        scale = m.get("us_per_rad", raw.get("us_per_rad", 2000 / math.pi))
        out.append(m.get("direction", 1) * (us[:, k] - 1500 - m.get("trim_us", 0)) / scale)
    return np.stack(out, axis=1)


def _gait():
    """The forward gait, warmed up (amplitudes at their targets), with the middle
    amplitude beyond its 30 degree joint range, so the clamp acts."""
    import jax

    from cpgjax import params

    fwd = gaits.hexapod_gait("forward").with_params(R=np.array([0.6, 0.7, 0.7]))
    with jax.enable_x64(True):
        traj = network.rollout(fwd.params, fwd.init, fwd.T, 1000)
    warm = type(fwd.init)(*(np.asarray(a[-1], np.float64) for a in traj.state))
    # Through the params file's dict, as `cpgjax export` reads it: plain float64 arrays.
    return params.from_dict(params.to_dict(fwd.replace(init=warm, name="forward")))


@pytest.fixture(scope="module")
def gait():
    return _gait()


def _host_pulses(out, steps: int, tmp) -> np.ndarray:
    """cpg_servo_us of every servo after cpg_init and after each of ``steps`` steps."""
    src = tmp / "pulses.c"
    src.write_text(
        '#include "cpg.h"\n#include <stdio.h>\n'
        "static void show(const cpg_t *c) { uint8_t k; for (k = 0; k < CPG_N_SERVOS; k++) printf(\"%u \", cpg_servo_us(c, k)); putchar('\\n'); }\n"
        f"int main(void) {{ cpg_t c; int s; cpg_init(&c, 0); show(&c); for (s = 0; s < {steps}; s++) {{ cpg_step(&c); show(&c); }} return 0; }}\n"
    )
    exe = tmp / "pulses"
    subprocess.run(["gcc", *HOST_CFLAGS, "-I", str(out), str(src), str(out / "cpg.c"), "-lm", "-o", str(exe)], check=True)
    text = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    return np.array([[int(v) for v in ln.split()] for ln in text.splitlines()], np.float64)


def _controls(robot, config, steps: int) -> np.ndarray:
    """The simulator's actuator controls for the CPG rollout's set-points (row 0: the
    initial state, as the sketch's first pulses)."""
    import jax

    plant = sim.plant_from_model(robot, sim.load_model(robot.mjcf_path), config.T)
    with jax.enable_x64(True):
        theta = network.rollout(config.params, config.init, config.T, steps).theta
        return np.asarray(sim.controls(plant, theta))


@pytest.mark.parametrize("robot, fixed_point", [(robots.HEXAPOD3, False), (robots.HEXAPOD3, True), (SHIFTED, False)],
                         ids=["hexapod3-float", "hexapod3-fixed", "shifted-float"])
def test_host_pulses_are_the_simulators_controls(robot, fixed_point, gait, tmp_path):
    """Within one pulse step (1 us = 1/600 rad here) at every step of 3 s, with the
    registry's signs, offsets and clamps and a reversed, trimmed servo."""
    steps = 300
    mounting_file = tmp_path / "servos.toml"
    mounting_file.write_text(MOUNTING)
    actuators = [jm.actuator for jm in robot.joints]
    out = tmp_path / "fw"
    export([gait], out, robot=robot, mounting=load_mounting(mounting_file, actuators), fixed_point=fixed_point)
    q = _angles(_host_pulses(out, steps, tmp_path), MOUNTING, actuators)
    ctrl = _controls(robot, gait, steps)
    step = 1 / 600.0
    assert np.abs(q - ctrl).max() <= step
    # The clamps acted: the middle set-point swings 0.6 rad in a 0.5236 rad range, and
    # the shifted robot's left joint is clamped to [-0.5, 0.6] ...
    assert np.isclose(ctrl[:, 0].max(), 0.5236) and np.isclose(ctrl[:, 0].min(), -0.5236)
    if robot is SHIFTED:
        assert np.isclose(ctrl[:, 1].max(), 0.6) and np.isclose(ctrl[:, 1].min(), -0.5)
    # ... and the board without the registry's signs and the mounting would be far off.
    naive = export([gait], tmp_path / "naive", fixed_point=fixed_point)
    q_naive = (_host_pulses(naive.out, steps, tmp_path) - 1500) / (2000 / math.pi)
    assert np.abs(q_naive - ctrl).max() > 0.5


def test_sketch_in_simavr_moves_the_joints_as_the_simulator(gait, tmp_path):
    """The real sketch (Arduino core, Timer1 driver) for the registry's hexapod and
    the mounting file, 2 s in simavr: every pulse, back to a joint angle, is within
    one pulse step of the simulator's control at the CPG step it shows (the step is
    read from the sketch's own step clock; where two steps gave the same pulse,
    either)."""
    mounting_file = tmp_path / "servos.toml"
    mounting_file.write_text(MOUNTING)
    actuators = [jm.actuator for jm in robots.HEXAPOD3.joints]
    out = tmp_path / "hexapod"
    export([gait], out, robot="hexapod3", mounting=load_mounting(mounting_file, actuators))
    manifest = load_manifest(out)
    elf = build_sketch(out, tmp_path / "build")["sketch_elf"]
    r = run_sketch(manifest, elf, tmp_path, 2.0, traces=True)
    trace = r["sketch_trace"]
    ch, width, lo, hi = trace[:, 0].astype(int), trace[:, 2], trace[:, 3].astype(int), trace[:, 4].astype(int)
    assert len(trace) >= 3 * 95 and set(ch) == {0, 1, 2}
    ctrl = _controls(robots.HEXAPOD3, gait, int(hi.max()))
    us = np.zeros((len(trace), 3))
    us[np.arange(len(trace)), ch] = width
    q = _angles(us, MOUNTING, actuators)[np.arange(len(trace)), ch]
    err = [min(abs(q[p] - ctrl[k, ch[p]]) for k in range(lo[p], hi[p] + 1)) for p in range(len(trace))]
    assert max(err) <= 1 / 600.0
    assert np.mean(lo == hi) > 0.5  # most pulses are pinned to one step
    # The joints swing through their ranges: reversed middle at its clamp, both sides.
    assert q[ch == 0].max() == pytest.approx(0.5236, abs=2e-3) and q[ch == 1].min() < -0.5


# --------------------------------------------------------------------------- the file


def _cli(capsys, *args):
    """The command line in this process (a subprocess would import JAX again for each)."""
    from types import SimpleNamespace

    from cpgjax.cli import main

    code = main(list(args))
    out = capsys.readouterr()
    return SimpleNamespace(returncode=code, stdout=out.out, stderr=out.err)


@pytest.mark.parametrize(
    "text, match",
    [
        ("[knee]\npin = 9\n", r"unknown joint 'knee' \(the robot's servos are middle, left, right\)"),
        ("[left]\npin = '10'\n", r"\[left\]: 'pin' must be an integer, got '10'"),
        ("[left]\ntrim_us = 12.5\n", r"'trim_us' must be an integer, got 12.5"),
        ("us_per_rad = nan\n", r"'us_per_rad' must be finite, got nan"),
        ("[left]\ndirection = 0\n", r"'direction' must be 1 or -1, got 0"),
        ("[left]\nspeed = 3\n", r"unknown key 'speed'"),
        ("[middle]\npin = 1\n", r"pin 1 is not an Arduino pin from 2 to 19"),
        ("[middle]\npin = 9\n", r"servo 'left' has no pin"),
        ("[left]\ntrim_us = 400\n", r"servo 'left': its joint range \[-1.047, 1.047\] rad needs pulses 1233..2567 us, outside its safe range 544..2400 us"),
        ("[middle]\npin = 9\n[left]\npin = 9\n[right]\npin = 11\n", r"name pin 9 twice"),
        ("pin = [", r"not valid TOML"),
    ],
)
def test_bad_servo_files_are_one_line_errors_and_write_nothing(tmp_path, text, match):
    servos = tmp_path / "servos.toml"
    servos.write_text(text)
    with pytest.raises(ExportError, match=match):
        export([gaits.hexapod_gait("forward")], tmp_path / "fw", robot="hexapod3",
               mounting=load_mounting(servos, ["middle", "left", "right"]))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["servos.toml"]


def test_cli_robot_servos_and_no_robot(tmp_path, capsys):
    from cpgjax import networks, params

    fwd = tmp_path / "forward.json"
    params.save(gaits.hexapod_gait("forward"), fwd)
    servos = tmp_path / "servos.toml"
    servos.write_text(MOUNTING)
    proc = _cli(capsys, "export", str(fwd), "--out", str(tmp_path / "fw"), "--servos", str(servos))
    assert proc.returncode == 0, proc.stderr
    manifest = load_manifest(tmp_path / "fw")
    assert manifest["robot"] == "hexapod3"  # the default, as for simulate and evaluate
    table = {s.name: s for s in manifest["servo_table"]}
    assert (table["middle"].sign, table["middle"].direction, table["middle"].center_us) == (-1.0, -1, 1535)
    assert (table["left"].sign, table["left"].center_us, table["left"].hi) == (-1.0, 1460, 1.0472)
    assert table["right"].sign == 1.0
    header = (tmp_path / "fw" / "cpg_gaits.h").read_text()
    assert "/* CPG_SERVO_MIDDLE, pin 9 */ { 0, -1, -1, 1535, 544, 2400, 0.0f, -0.5236f, 0.5236f, 600.0f }" in header

    bad = tmp_path / "bad.toml"
    bad.write_text("[left]\ntrim_us = inf\n")
    proc = _cli(capsys, "export", str(fwd), "--out", str(tmp_path / "fw2"), "--servos", str(bad))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "'trim_us' must be finite" in proc.stderr
    assert not (tmp_path / "fw2").exists()

    sal = tmp_path / "salamander.json"
    params.save(networks.salamander(2.0), sal)
    proc = _cli(capsys, "export", str(sal), "--out", str(tmp_path / "sal"), "--fixed-point")
    assert proc.returncode == 2 and "--robot none" in proc.stderr and not (tmp_path / "sal").exists()
    proc = _cli(capsys, "export", str(sal), "--out", str(tmp_path / "sal"), "--fixed-point", "--robot", "none", "--servo-pins", "3,5")
    assert proc.returncode == 0, proc.stderr
    manifest = load_manifest(tmp_path / "sal")
    assert manifest["robot"] is None and [(s.pin, s.oscillator, s.sign) for s in manifest["servo_table"]] == [(3, 0, 1.0), (5, 1, 1.0)]


def test_export_with_a_robot_reads_mujoco_but_never_mjx(tmp_path):
    code = (
        "import sys\n"
        "from cpgjax import gaits\n"
        "from cpgjax.export import export\n"
        f"export([gaits.hexapod_gait('forward')], {str(tmp_path / 'fw')!r}, robot='hexapod3')\n"
        "print('mujoco' in sys.modules, sorted(m for m in sys.modules if 'mjx' in m or 'warp' in m))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "True []"
