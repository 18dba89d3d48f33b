"""What the command line puts on stdout: one JSON document per --json command, whatever
the installed backends print on import, and a help text a new user can start from.

The noise is made certain: a fake ``warp`` module on PYTHONPATH, which MJX tries to
import, prints with ``print``, writes to file descriptor 1 directly and through C's
printf, then fails as a missing Warp does. (Named to sort after
test_sim*.py, so that in a full run the MJX command reuses the program they compiled.)
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys

import pytest
from _jobs import write_job
from conftest import ROOT

from cpgjax import gaits, params
from cpgjax.cli import COMMAND_MODULES, build_parser, main

FAKE_WARP = """
import ctypes, os
print("fake warp: noise from print()")
os.write(1, b"fake warp: noise on fd 1\\n")
ctypes.CDLL(None).printf(b"fake warp: noise from C printf\\n")
raise ImportError("a fake warp, for the stdout tests")
"""
NOISE = ("fake warp: noise from print()", "fake warp: noise on fd 1", "fake warp: noise from C printf")


@pytest.fixture(scope="module")
def noisy_env(tmp_path_factory):
    folder = tmp_path_factory.mktemp("noisy")
    (folder / "warp.py").write_text(FAKE_WARP)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(folder), str(ROOT), env.get("PYTHONPATH")) if p)
    return env


def _cli(env, *args):
    return subprocess.run([sys.executable, "-m", "cpgjax", *args], check=False, cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


def _one_document(r) -> dict:
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)  # the whole of it: anything before or after fails


def test_evaluate_json_is_the_whole_stdout_and_the_noise_goes_to_stderr(noisy_env):
    # The shape test_sim.py's CLI test compiles: --seconds 0.5 --starts 2.
    r = _cli(noisy_env, "evaluate", "--robot", "hexapod3", "--gait", "forward", "--seconds", "0.5", "--starts", "2", "--json")
    assert _one_document(r)["physics_steps"] == 2 * 50 * 2
    for line in NOISE:
        assert line in r.stderr  # sent on, not silenced


def test_cpg_commands_print_one_document(noisy_env):
    gait = _one_document(_cli(noisy_env, "gait", "forward", "--json"))
    assert params.loads(json.dumps(gait)).name == "forward"
    assert _one_document(_cli(noisy_env, "simulate", "--gait", "forward", "--seconds", "1"))["seconds"] == pytest.approx(1.0)


def test_export_and_firmware_check_print_one_document(noisy_env, tmp_path):
    path = tmp_path / "forward.json"
    params.save(gaits.hexapod_gait("forward"), path)
    assert _one_document(_cli(noisy_env, "export", str(path), "--out", str(tmp_path / "fw")))["mode"] == "float"
    check = _one_document(_cli(noisy_env, "firmware-check", str(tmp_path / "fw"), "--host-only", "--steps", "50", "--json"))
    assert check["host_max_err_rad"] < 1e-4


def test_optimize_prints_its_result_line_alone(noisy_env, tmp_path):
    job = write_job(tmp_path, iterations=2)
    r = _cli(noisy_env, "optimize", str(job), "--out", str(tmp_path / "run"), "--no-progress")
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("\n") == 1 and r.stdout.startswith("tiny: best track = ") and "best.json" in r.stdout, r.stdout


def test_library_mjx_import_keeps_python_stdout(noisy_env):
    """The library moves what MJX prints (sys.stdout) to stderr; file descriptors are
    the command line's to redirect, not a library's."""
    code = "from cpgjax import sim; sim._mjx(); print('result')"
    r = subprocess.run([sys.executable, "-c", code], check=False, cwd=ROOT, env=noisy_env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert NOISE[0] not in r.stdout and NOISE[0] in r.stderr
    assert "result" in r.stdout.splitlines()


# --------------------------------------------------------------------------- --help


def _help(capsys, *argv) -> str:
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--help"])
    assert exit_.value.code == 0
    out, err = capsys.readouterr()
    assert err == ""
    return out


def _examples(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if line.strip().startswith("cpgjax ")]


def test_help_says_what_the_tool_does_and_shows_each_command_once_with_an_example(capsys):
    text = _help(capsys)
    assert text.startswith("usage: cpgjax")
    assert "Central Pattern Generator" in text and "README.md" in text
    # No sentence cut: every paragraph of prose ends with a full stop.
    prose = [p for p in text.split("\n\n") if not p.startswith(("usage:", "commands:", "options:", "examples"))]
    assert len(prose) >= 2 and all(p.rstrip().endswith(".") for p in prose), prose
    examples = _examples(text)
    assert [e.split()[1] for e in examples] == list(COMMAND_MODULES)
    for name in COMMAND_MODULES:
        assert f"\n    {name} " in text or f"\n    {name}\n" in text, name  # listed with its one-line help
    parser = build_parser()
    for example in examples:  # each example is a valid command line
        argv = shlex.split(example)[1:]
        argv = argv[: argv.index(">")] if ">" in argv else argv
        assert parser.parse_args(argv).command == argv[0], example


@pytest.mark.parametrize("name", COMMAND_MODULES)
def test_each_command_help_ends_with_its_example(capsys, name):
    text = _help(capsys, name)
    assert _examples(text) and _examples(text)[-1].split()[1] == name
