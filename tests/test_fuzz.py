"""Hostile input, generated (hypothesis): params files, job files, CLI arguments, gait
switch / perturbation / push schedules and MJCF models. Each strategy mutates a valid
input so that it is wrong in one to three ways (a key dropped, a wrong type, NaN, a
huge or negative value, a wrong shape, damaged syntax), so errors are met deep in
validation, not only by the parser. Every case goes through the CLI in-process and
must be refused the one way the README promises: exit code 2, exactly one line on
stderr naming what is wrong, no traceback, nothing on stdout, no file written. No case
reaches an MJX compile: every mutant is invalid, and the checks run before any rollout.
docs/reliability.md lists what each property guarantees."""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from _fuzz import BASE_JOB, BASE_PARAMS, FUZZ, HEXAPOD_JOB, assert_refused, check_refusal, cli, to_toml, write_params
from conftest import ROOT
from hypothesis import example, given
from hypothesis import strategies as st

from cpgjax import export, gaits, params, robots
from cpgjax.errors import InputError
from cpgjax.optim.objective import SIM_OPTIONS
from cpgjax.params import MAX_ANGLE, MAX_COUPLING, MAX_OMEGA, MAX_STATE, MAX_T

pytestmark = pytest.mark.reliability


@pytest.fixture(scope="module", autouse=True)
def _quiet_imports():
    """Import MuJoCo/MJX and build the robot's plant once, outside any captured case:
    their one-time import noise is another test's subject (--json output), and the
    first plant costs a second."""
    from cpgjax import sim

    sim.load_plant(robots.HEXAPOD3)


def _tmp() -> Path:
    return Path(tempfile.mkdtemp(prefix="cpgjax-fuzz-"))


# --------------------------------------------------------------------------- params files

VECTORS = ("omega", "R", "X")
MATRICES = ("w", "phi")
SCALARS = ("a_r", "a_x", "T")
INIT = tuple(f"init.{k}" for k in params.CPGState._fields)
FIELDS = VECTORS + MATRICES + SCALARS + INIT
# Values outside what a params file accepts, per field: (low, high) of the valid range.
RANGES = {"omega": (-MAX_OMEGA, MAX_OMEGA), "R": (0.0, MAX_ANGLE), "X": (-MAX_ANGLE, MAX_ANGLE),
          "w": (-MAX_COUPLING, MAX_COUPLING), "phi": (-MAX_COUPLING, MAX_COUPLING),
          "a_r": (1e-6, 1e3), "a_x": (1e-6, 1e3), "T": (1e-6, MAX_T), **{f: (-MAX_STATE, MAX_STATE) for f in INIT}}
not_a_number = st.one_of(st.text(max_size=5), st.booleans(), st.none(), st.just({"a": 1}), st.just([[]]), st.just(["1", 2]))


def _get(d: dict, field: str):
    return d["init"][field[5:]] if field.startswith("init.") else d[field]


def _set(d: dict, field: str, value) -> None:
    if field.startswith("init."):
        d["init"][field[5:]] = value
    else:
        d[field] = value


def _with_element(value, element):
    """``value`` with its first number replaced by ``element`` (a scalar is replaced)."""
    if isinstance(value, list):
        return [_with_element(value[0], element), *value[1:]] if value else [element]
    return element


@st.composite
def out_of_range(draw):
    lo, hi = RANGES[field := draw(st.sampled_from(FIELDS))]
    above = st.floats(hi, 1e300, exclude_min=True, allow_nan=False)
    below = st.floats(-1e300, lo, exclude_max=True, allow_nan=False)
    return field, draw(st.one_of(above, below, st.sampled_from([10**400, -(10**30), 1e308])))


@st.composite
def params_mutation(draw):
    """(how to change the params dict, what the error may name, the field it changes)."""
    kind = draw(st.sampled_from(["drop", "unknown", "type", "element type", "nan", "range", "shape", "joints", "format",
                                 "name", "meta"]))
    if kind == "drop":
        key = draw(st.sampled_from([k for k in BASE_PARAMS if k not in ("name",)] + list(INIT)))
        return (lambda d: d["init"].pop(key[5:]) if key.startswith("init.") else d.pop(key)), {key.removeprefix("init.")}, key
    if kind == "unknown":
        key = draw(st.text(min_size=1, max_size=8).filter(lambda k: k not in BASE_PARAMS and k != "meta"))
        where = draw(st.sampled_from(["top", "init"]))
        if where == "init":
            key = key if key not in params.CPGState._fields else key + "_"
            return (lambda d: d["init"].update({key: 0.0})), {f"init.{key}", "unknown field"}, "unknown"
        return (lambda d: d.update({key: 1})), {key, "unknown field"}, "unknown"
    if kind in ("type", "element type"):
        field, bad = draw(st.sampled_from(FIELDS)), draw(not_a_number)
        return (lambda d: _set(d, field, bad if kind == "type" else _with_element(_get(d, field), bad))), {field}, field
    if kind == "nan":
        field, bad = draw(st.sampled_from(FIELDS)), draw(st.sampled_from([float("nan"), float("inf"), float("-inf")]))
        return (lambda d: _set(d, field, _with_element(_get(d, field), bad))), {"NaN", "Infinity", field}, field
    if kind == "range":
        field, bad = draw(out_of_range())
        return (lambda d: _set(d, field, _with_element(_get(d, field), bad))), {field}, field
    if kind == "shape":
        field, how = draw(st.sampled_from(FIELDS)), draw(st.sampled_from(["shorter", "longer", "nested", "scalar"]))

        def reshape(d):
            v = _get(d, field)
            if field in SCALARS:
                v = [v, v] if how in ("shorter", "longer") else [v]
            elif how == "shorter":
                v = v[:-1]
            elif how == "longer":
                v = v + [v[-1]]
            elif how == "scalar":
                v = 0.5
            elif how == "list":
                v = [v, v]
            else:
                v = [v]
            _set(d, field, v)

        return reshape, {field}, field
    if kind == "joints":
        bad = draw(st.sampled_from([[], ["middle", "middle", "right"], ["middle", 3, "right"], ["", "left", "right"],
                                    ["middle", "left"], ["a", "b", "c", "d"], "middle", None]))
        return (lambda d: d.update(joints=bad)), {"joints", "omega"}, "joints"
    if kind == "format":
        bad = draw(st.one_of(st.text(max_size=20).filter(lambda f: f != params.FORMAT), st.integers(), st.none()))
        return (lambda d: d.update(format=bad)), {"format"}, "format"
    if kind == "name":
        bad = draw(st.one_of(st.integers(), st.lists(st.text(max_size=3), max_size=2), st.booleans()))
        return (lambda d: d.update(name=bad)), {"name"}, "name"
    bad = draw(st.one_of(st.integers(), st.text(max_size=3), st.lists(st.integers(), max_size=2)))
    return (lambda d: d.update(meta=bad)), {"meta"}, "meta"


@st.composite
def bad_params_file(draw):
    """(file content: a dict, text or bytes; names the error may give)."""
    whole = draw(st.sampled_from(["mutated"] * 8 + ["truncated", "bytes", "not an object"]))
    text = json.dumps(BASE_PARAMS, indent=1)
    if whole == "truncated":
        return text[: draw(st.integers(0, text.rindex("}") - 1))], {"JSON", "object"}
    if whole == "bytes":
        return draw(st.binary(min_size=1, max_size=20)).join([b"\xff", b"\xfe"]), {"UTF-8"}
    if whole == "not an object":
        return draw(st.sampled_from(["[]", "3", '"params"', "null", "[" + text + "]"])), {"object"}
    data, names = copy.deepcopy(BASE_PARAMS), set()
    # Distinct fields: two changes of one field could cancel (shorter, then longer).
    for mutate, named, _ in draw(st.lists(params_mutation(), min_size=1, max_size=3, unique_by=lambda m: m[2])):
        try:
            mutate(data)
        except (KeyError, AttributeError, TypeError, IndexError):  # an earlier mutation took what this one changes
            pass
        names |= named
    return data, names


def _params_commands(path: Path, out: Path) -> list[tuple[list[str], Path]]:
    """Commands that read a params file, each with the output it must not write."""
    return [
        (["export", str(path), "--out", str(out / "fw")], out / "fw"),
        (["simulate", "--params", str(path), "--seconds", "1", "--csv", str(out / "a.csv")], out / "a.csv"),
        (["simulate", "--gait", "forward", "--seconds", "1", "--switch", f"0.5={path}", "--save", str(out / "s.npz")], out / "s.npz"),
        (["evaluate", "--params", str(path), "--seconds", "1", "--save", str(out / "e.npz")], out / "e.npz"),
        (["grad", "--params", str(path), "--seconds", "1"], out / "nothing"),
    ]


@FUZZ
@given(bad=bad_params_file(), which=st.integers(0, 4))
@example(bad=({**BASE_PARAMS, "a_r": True}, {"a_r"}), which=0)  # was exported as a_r = 1.0
@example(bad=({**BASE_PARAMS, "omega": ["1.5", 1.5, 1.5]}, {"omega"}), which=0)  # numpy reads "1.5" as a number
@example(bad=({**BASE_PARAMS, "a_x": 10**400}, {"a_x"}), which=0)  # OverflowError traceback
@example(bad=({**BASE_PARAMS, "init": {**BASE_PARAMS["init"], "r": [1e30, 0.0, 0.0]}}, {"init.r"}), which=0)  # was exported
@example(bad=({**BASE_PARAMS, "w": [[1e30] * 3] * 3}, {"w"}), which=1)  # simulated to NaN
@example(bad=(b"\xff\xfe{", {"UTF-8"}), which=2)  # UnicodeDecodeError traceback
def test_bad_params_files_are_refused(bad, which):
    data, names = bad
    tmp = _tmp()
    path = write_params(tmp / "p.json", data)
    argv, out = _params_commands(path, tmp)[which]
    check_refusal(*cli(argv), names=names | {"JSON"} if "NaN" in names else names, absent=[out])


# --------------------------------------------------------------------------- job files

# Typed keys of a job and where they live ("" = top level).
JOB_KEYS = {
    "": {"name": str, "robot": str, "objective": str, "start": str, "horizon": float, "method": str, "population": int,
         "seed": int, "output": str, "checkpoint_every": int, "cache_dir": str, "options": dict, "budget": dict,
         "gradient": dict, "cmaes": dict, "random": dict, "hidden": dict, "vary": list, "levels": list, "transition": dict},
    "budget": {"iterations": int, "sim_steps": int},
    "gradient": {"optimizer": str, "learning_rate": float, "schedule": str, "end_fraction": float, "warmup_steps": int,
                 "clip_norm": float, "constrain": str, "population": int},
    "cmaes": {"sigma": float, "constrain": str, "population": int},
    "random": {"population": int},
}
WRONG = {str: st.one_of(st.integers(), st.floats(allow_nan=False), st.booleans(), st.just(["a"])),
         int: st.one_of(st.floats(allow_nan=False), st.text(max_size=3), st.booleans()),
         float: st.one_of(st.text(max_size=3), st.booleans(), st.just([1.0])),
         dict: st.one_of(st.integers(), st.text(max_size=3)),
         list: st.one_of(st.integers(), st.text(max_size=3))}
POSITIVE = [("", "horizon"), ("", "population"), ("", "checkpoint_every"), ("budget", "iterations"), ("cmaes", "sigma"),
            ("gradient", "learning_rate"), ("gradient", "population"), ("cmaes", "population"), ("random", "population")]
TOO_BIG = [("", "horizon", 3600.5), ("", "horizon", 1e300), ("", "population", 10**6 + 1), ("", "seed", 2**32),
           ("", "seed", -1), ("", "checkpoint_every", 2**63), ("budget", "iterations", 10**30), ("cmaes", "population", 10**12)]
ENUMS = [("", "method"), ("", "robot"), ("", "objective"), ("", "start"), ("gradient", "optimizer"), ("gradient", "schedule"),
         ("gradient", "constrain"), ("cmaes", "constrain"), ("options", "target_gait")]


def _label(table: str, key: str) -> str:
    return f"{table}.{key}" if table else key


def _in(job: dict, table: str) -> dict:
    return job if not table else job.setdefault(table, {})


@st.composite
def job_mutation(draw):
    """(how to change the job table, what the error may name)."""
    kind = draw(st.sampled_from(["drop", "unknown", "type", "nan", "positive", "big", "enum", "budget", "vary", "options", "hidden"]))
    if kind == "drop":
        key = draw(st.sampled_from(["robot", "objective", "horizon", "budget", "vary"]))
        return (lambda j: j.pop(key, None)), {key}
    if kind == "unknown":
        table = draw(st.sampled_from(["", "budget", "gradient", "cmaes", "random", "options"]))
        key = draw(st.from_regex(r"[a-z_]{1,8}", fullmatch=True).filter(
            lambda k: k not in JOB_KEYS.get(table, {}) and k not in ("target_gait", "target_omega", *SIM_OPTIONS)))
        return (lambda j: _in(j, table).update({key: 1})), {key}
    if kind == "type":
        table = draw(st.sampled_from(list(JOB_KEYS)))
        key = draw(st.sampled_from(list(JOB_KEYS[table])))
        bad = draw(WRONG[JOB_KEYS[table][key]])
        return (lambda j: _in(j, table).update({key: bad})), {_label(table, key)}
    if kind == "nan":
        table, key = draw(st.sampled_from([("", "horizon"), ("gradient", "learning_rate"), ("gradient", "end_fraction"),
                                           ("gradient", "clip_norm"), ("cmaes", "sigma"), ("options", "target_omega")]))
        bad = draw(st.sampled_from([float("nan"), float("inf"), float("-inf")]))
        return (lambda j: _in(j, table).update({key: bad})), {_label(table, key)}
    if kind == "positive":
        table, key = draw(st.sampled_from(POSITIVE))
        bad = draw(st.integers(-(2**40), 0) if key in ("population", "checkpoint_every", "iterations") else st.floats(-1e300, 0.0))
        return (lambda j: _in(j, table).update({key: bad})), {_label(table, key)}
    if kind == "big":
        table, key, bad = draw(st.sampled_from(TOO_BIG))
        return (lambda j: _in(j, table).update({key: bad})), {_label(table, key)}
    if kind == "enum":
        table, key = draw(st.sampled_from(ENUMS))
        bad = draw(st.from_regex(r"[a-z]{1,6}", fullmatch=True).filter(lambda v: v not in ("cpg", "track", "adam", "cosine") + gaits.GAITS))
        return (lambda j: _in(j, table).update({key: bad})), {_label(table, key), key}
    if kind == "budget":
        bad = draw(st.sampled_from([{}, {"iterations": 2, "sim_steps": 100}]))
        return (lambda j: j.update(budget=bad)), {"budget"}
    if kind == "hidden":
        ok = {"count": 2, "omega": 6.0, "R": 0.5}
        bad = draw(st.sampled_from([
            {**ok, "count": 0}, {**ok, "count": 10**6}, {**ok, "count": 1.5}, {"omega": 6.0, "R": 0.5}, {"count": 2, "R": 0.5},
            {**ok, "omega": [1.0]}, {**ok, "omega": 1e9}, {**ok, "omega": float("nan")}, {**ok, "R": -0.5}, {**ok, "R": "big"},
            {**ok, "phase": [0.0, float("inf")]}, {**ok, "phase": "x"}, {**ok, "w": [0.5, 0.5]}, {**ok, "w": 1e9}, {**ok, "extra": 1},
        ]))
        return (lambda j: j.update(hidden=bad)), {"hidden"}
    if kind == "options":
        bad = draw(st.sampled_from([1.0, 1e300, -5.0]))  # target omega beyond the params range, or negative... 1.0 is fine
        return (lambda j: _in(j, "options").update(target_omega=bad * MAX_OMEGA * 2)), {"target_omega", "omega"}
    k = draw(st.integers(0, 2))
    item = st.sampled_from([
        ({"param": "nosuch", "bounds": [0, 1]}, "param"), ({"bounds": [0, 1]}, "param"), ({"param": "R"}, "bounds"),
        ({"param": "R", "bounds": [1.0, 0.5]}, "bounds"), ({"param": "R", "bounds": [0.1]}, "bounds"),
        ({"param": "R", "bounds": [0.1, float("nan")]}, "bounds"), ({"param": "R", "bounds": [0.1, True]}, "bounds"),
        ({"param": "R", "bounds": [-1.0, 1.0]}, "bounds"), ({"param": "w", "bounds": [0.0, 1e4]}, "bounds"),
        ({"param": "R", "entries": ["tail"], "bounds": [0.1, 1.0]}, "entries"),
        ({"param": "R", "entries": [], "bounds": [0.1, 1.0]}, "entries"),
        ({"param": "R", "entries": [1], "bounds": [0.1, 1.0]}, "entries"),
        ({"param": "phi", "entries": ["left-middle"], "bounds": [0.0, 1.0]}, "entries"),
        ({"param": "a_r", "entries": ["left"], "bounds": [1.0, 2.0]}, "entries"),
        ({"param": "R", "entries": ["left"], "bounds": [0.1, 1.0]}, "entries"),  # already varied by the base job
        ({"param": "R", "bounds": [0.1, 1.0], "tied": 1}, "tied"),
        ("R", "vary"),
    ])
    bad, named = draw(item)
    if bad == "R":
        return (lambda j: j.update(vary=[])), {"vary"}
    return (lambda j: j["vary"].insert(min(k, len(j["vary"])) if isinstance(j.get("vary"), list) else 0, bad)
            if isinstance(j.get("vary"), list) else None), {f"vary[{k}].{named}", "vary[", named}


@st.composite
def bad_job_file(draw):
    """(TOML text or bytes, names the error may give, base job)."""
    base = draw(st.sampled_from([BASE_JOB] * 4 + [HEXAPOD_JOB]))
    whole = draw(st.sampled_from(["mutated"] * 10 + ["syntax", "bytes", "pushes", "start file"]))
    if whole == "syntax":
        text = to_toml(base)
        garbage = draw(st.sampled_from(["= 1", "[budget]", "horizon = ", 'name = "x', "[[vary]\n", "a = 1\na = 2", "x = [1,"]))
        at = draw(st.integers(0, text.count("\n")))
        lines = text.split("\n")
        return "\n".join(lines[:at] + [garbage] + lines[at:]), {"TOML"}
    if whole == "bytes":
        return b"\xff\xfe" + draw(st.binary(max_size=10)), {"UTF-8"}
    job = copy.deepcopy(base)
    if whole == "pushes":
        job = copy.deepcopy(HEXAPOD_JOB)
        push = dict(job["options"]["pushes"][0])
        key = draw(st.sampled_from(["time", "duration", "force", "extra", "drop"]))
        if key == "drop":
            push.pop(draw(st.sampled_from(["time", "duration", "force"])))
        elif key == "extra":
            push["torque"] = 1.0
        elif key == "force":
            push["force"] = draw(st.sampled_from([[1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [float("nan"), 0.0, 0.0], [float("inf"), 0.0, 0.0],
                                                  ["1", 0.0, 0.0], [True, 0.0, 0.0], 1.0]))
        else:
            push[key] = draw(st.one_of(st.sampled_from([float("nan"), float("inf"), "0.5", True]),
                                       st.floats(-1e300, -1e-3) if key == "time" else st.floats(-1e300, 0.0),
                                       st.floats(1.01, 1e300) if key == "time" else st.nothing()))
        job["options"]["pushes"] = [push]
        return to_toml(job), {"options.pushes", "push"}
    if whole == "start file":
        bad, _ = draw(bad_params_file())
        job["start"] = "start.json"
        return to_toml(job), {"start"}, bad
    names: set = set()
    for mutate, named in draw(st.lists(job_mutation(), min_size=1, max_size=3)):
        try:
            mutate(job)
        except (KeyError, AttributeError, TypeError, IndexError):  # an earlier mutation took what this one changes
            pass
        names |= named
    return to_toml(job), names


def _job_is_invalid(path: Path) -> None:
    """Guard (no CLI): a mutant that validated would start an optimisation; it must be a
    test bug, never a silent run. InputError is the expected outcome."""
    from cpgjax import jobs
    from cpgjax.errors import InputError

    try:
        job = jobs.load(path)
        _, space, _ = jobs.build(job)
        jobs.make_method(job, space, 1)
    except InputError:
        return
    raise AssertionError(f"mutant job is valid:\n{path.read_text()}")


@FUZZ
@given(bad=bad_job_file())
@example(bad=(to_toml({**BASE_JOB, "horizon": 1e300}), {"horizon"}))  # TypeError traceback from jax
@example(bad=(to_toml({**BASE_JOB, "horizon": 1e5}), {"horizon"}))  # ran for 12 minutes on 2 cores
@example(bad=(to_toml({**BASE_JOB, "seed": 2**40}), {"seed"}))  # silently the run of seed 0
@example(bad=(to_toml({**BASE_JOB, "population": 10**12}), {"population"}))
@example(bad=(to_toml({**BASE_JOB, "checkpoint_every": 10**30}), {"checkpoint_every"}))
@example(bad=(b"\xff\xfe{", {"UTF-8"}))  # UnicodeDecodeError traceback
@example(bad=(to_toml({**BASE_JOB, "options": {"target_omega": 400.0}}), {"options.target_omega"}))  # named the gait's field
def test_bad_job_files_are_refused(bad):
    text, names, *start = bad
    tmp = _tmp()
    path = tmp / "job.toml"
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    if start:
        write_params(tmp / "start.json", start[0])
    if not isinstance(text, bytes):
        _job_is_invalid(path)
    out = tmp / "run"
    check_refusal(*cli(["optimize", str(path), "--out", str(out), "--no-progress"]), names=names, absent=[out])
    assert sorted(p.name for p in tmp.iterdir()) == sorted(["job.toml", *(["start.json"] if start else [])])


# --------------------------------------------------------------------------- CLI arguments

def _all_flags() -> set[str]:
    from cpgjax.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {o for p in sub.choices.values() for a in p._actions for o in a.option_strings}


ALL_FLAGS = _all_flags()
BAD_NUMBERS = ["abc", "", "nan", "inf", "-inf", "1e999", "0x10", "1,5"]


@st.composite
def bad_argv(draw, tmp: Path):
    """(argv, names the error may give): a valid command line with one thing wrong."""
    export_dir = tmp / "fw_ok"
    kind = draw(st.sampled_from(["number", "flag", "required", "choice", "suffix", "gait", "both", "command",
                                 "export", "files", "optimize"]))
    csv = str(tmp / "a.csv")
    if kind == "number":
        cmd, flag, bad = draw(st.sampled_from([
            ("simulate", "--seconds", st.one_of(st.sampled_from(BAD_NUMBERS + ["0", "-1", "1e6", "1e300", "0.001"]),
                                                st.floats(-1e300, 0.0).map(repr))),
            ("evaluate", "--seconds", st.sampled_from(BAD_NUMBERS + ["0", "-0.5", "0.003", "1e6", "1e300"])),
            ("evaluate", "--warmup", st.sampled_from(BAD_NUMBERS + ["-1", "0.003", "1e6", "1e300"])),
            ("evaluate", "--starts", st.one_of(st.integers(-(2**70), 0), st.integers(65537, 2**70)).map(str)),
            ("evaluate", "--seed", st.one_of(st.integers(-(2**70), -1), st.integers(2**32, 2**70)).map(str)),
            ("grad", "--starts", st.sampled_from(["0", "-3", "1.5", "abc", str(2**64)])),
            ("grad", "--warmup", st.sampled_from(["-1", "nan", "1e300"])),
            ("render", "--fps", st.sampled_from(BAD_NUMBERS + ["0", "-30"])),
            ("render", "--seconds", st.sampled_from(["0", "-1", "nan"])),
            ("firmware-check", "--steps", st.one_of(st.integers(-(2**40), 0), st.integers(65536, 2**40)).map(str)),
        ]))
        value = draw(bad)
        base = {
            "simulate": ["simulate", "--gait", "forward", "--seconds", "1", "--csv", csv],
            "evaluate": ["evaluate", "--gait", "forward", "--seconds", "1", "--warmup", "0", "--starts", "1", "--save", str(tmp / "e.npz")],
            "grad": ["grad", "--gait", "forward", "--seconds", "1", "--warmup", "0", "--starts", "1"],
            "render": ["render", "--gait", "forward", "--seconds", "1", "--out", str(tmp / "v.gif")],
            "firmware-check": ["firmware-check", str(export_dir), "--host-only"],
        }[cmd]
        argv = [a for a in base]
        if flag in argv:
            argv[argv.index(flag) + 1] = value
        else:
            argv += [flag, value]
        return argv, {flag.lstrip("-"), flag, "n_starts", "seed", "steps", "fps"}
    if kind == "flag":
        cmd = draw(st.sampled_from(["simulate", "evaluate", "export", "optimize", "plot", "gait"]))
        # not a prefix of a real option: argparse would take an abbreviation for it
        flag = draw(st.from_regex(r"--[a-z]{2,8}", fullmatch=True).filter(lambda f: not any(o.startswith(f) for o in ALL_FLAGS)))
        return [cmd, flag, "1"], {"unrecognized", "required", "argument", flag}
    if kind == "required":
        argv, drop = draw(st.sampled_from([
            (["simulate", "--gait", "forward", "--csv", csv], "--seconds"),
            (["simulate", "--seconds", "1", "--csv", csv], "--gait"),
            (["export", str(tmp / "p.json")], "--out"),
            (["evaluate", "--gait", "forward"], "--seconds"),
            (["plot", str(tmp / "r.npz")], "--out"),
            (["optimize"], "JOB"),
            (["export", "--out", str(tmp / "fw")], "PARAMS"),
        ]))
        return argv, {drop, "required"}
    if kind == "choice":
        argv = draw(st.sampled_from([
            ["simulate", "--gait", "forward", "--seconds", "1", "--method", "midpoint", "--csv", csv],
            ["evaluate", "--gait", "forward", "--seconds", "1", "--objective", "fastest"],
            ["optimize", str(tmp / "job.toml"), "--method", "anneal"],
        ]))
        return argv, {"invalid choice"}
    if kind == "suffix":
        argv, flag = draw(st.sampled_from([
            (["simulate", "--gait", "forward", "--seconds", "1", "--csv", str(tmp / "a.txt")], "--csv"),
            (["simulate", "--gait", "forward", "--seconds", "1", "--plot", str(tmp / "a.jpg")], "--plot"),
            (["simulate", "--gait", "forward", "--seconds", "1", "--save", str(tmp / "a.csv")], "--save"),
            (["evaluate", "--gait", "forward", "--seconds", "1", "--save", str(tmp / "a.npy")], "--save"),
            (["evaluate", "--gait", "forward", "--seconds", "1", "--video", str(tmp / "a.avi")], "--video"),
            (["render", "--gait", "forward", "--seconds", "1", "--out", str(tmp / "a.png")], "--out"),
            (["plot", str(tmp / "r.npz"), "--out", str(tmp / "a.pdf")], "--out"),
        ]))
        return argv, {flag}
    if kind == "gait":
        name = draw(st.text(min_size=1, max_size=8).filter(lambda g: g not in gaits.GAITS and not g.startswith("-")))
        cmd = draw(st.sampled_from([["gait", name], ["simulate", "--gait", name, "--seconds", "1", "--csv", csv],
                                    ["evaluate", "--gait", name, "--seconds", "1"]]))
        return cmd, {"gait"}
    if kind == "both":
        return ["simulate", "--gait", "forward", "--params", str(tmp / "p.json"), "--seconds", "1", "--csv", csv], {"not allowed"}
    if kind == "command":
        return [draw(st.from_regex(r"[a-z]{1,10}", fullmatch=True).filter(lambda c: c not in (
            "gait", "simulate", "plot", "export", "evaluate", "grad", "optimize", "render")))], {"invalid choice"}
    if kind == "export":
        argv, names = draw(st.sampled_from([
            (["--servo-pins", draw(st.sampled_from(["0", "1", "20", "99", "a,b", "9,9", "9,10,11,12", "-3"]))], {"pin"}),
            (["--names", "a", "b"], {"names"}),
            (["--names", draw(st.sampled_from(["2fast", "walk-fast", "a b", "x" * 40, "é"]))], {"C identifier", "characters", "name"}),
        ]))
        return ["export", str(tmp / "p.json"), "--out", str(tmp / "fw"), *argv], names
    if kind == "files":
        (tmp / "junk.npz").write_bytes(draw(st.binary(max_size=40)))
        return draw(st.sampled_from([
            ["plot", str(tmp / "junk.npz"), "--out", str(tmp / "x.png")],
            ["plot", str(tmp / "none.npz"), "--out", str(tmp / "x.png")],
            ["export", str(tmp / "none.json"), "--out", str(tmp / "fw")],
            ["firmware-check", str(tmp / "none")],
            ["optimize", str(tmp / "none.toml")],
        ])), {"junk.npz", "none"}
    argv, names = draw(st.sampled_from([
        (["--iterations", draw(st.sampled_from(["0", "-1", "1.5", "x"]))], {"iterations"}),
        (["--population", draw(st.sampled_from(["0", "-4", "x", str(10**7)]))], {"population"}),
        (["--sim-steps", draw(st.sampled_from(["0", "-4", "x"]))], {"sim-steps"}),
        (["--seed", draw(st.sampled_from(["-1", str(2**32), "1.5"]))], {"seed"}),
        (["--resume", "--force"], {"--resume"}),
    ]))
    return ["optimize", str(tmp / "job.toml"), "--out", str(tmp / "run"), "--no-progress", *argv], names


@pytest.fixture(scope="module")
def cli_tmp(tmp_path_factory):
    """A folder with a valid params file, job file and export for the commands to use."""
    tmp = tmp_path_factory.mktemp("cli")
    params.save(gaits.hexapod_gait("forward"), tmp / "p.json")
    (tmp / "job.toml").write_text(to_toml(BASE_JOB))
    export.export([gaits.hexapod_gait("forward")], tmp / "fw_ok")
    return tmp


@FUZZ
@given(data=st.data())
@example(data=None)
def test_bad_arguments_are_refused(cli_tmp, data):
    if data is None:  # regression examples, each a traceback before
        for argv in (["simulate", "--gait", "forward", "--seconds", "1e300"],
                     ["evaluate", "--gait", "forward", "--seconds", "1", "--warmup", "1e300"],
                     ["evaluate", "--gait", "forward", "--seconds", "1", "--starts", str(10**22)],
                     ["evaluate", "--gait", "forward", "--seconds", "1", "--seed", str(10**22)]):
            assert_refused(argv, names=("seconds", "warmup", "n_starts", "seed"))
        (cli_tmp / "zip.npz").write_bytes(b"PK\x03\x04garbage")  # BadZipFile traceback
        assert_refused(["plot", str(cli_tmp / "zip.npz"), "--out", str(cli_tmp / "x.png")], names=("zip.npz",), absent=[cli_tmp / "x.png"])
        return
    argv, names = data.draw(bad_argv(cli_tmp))
    before = sorted(p.name for p in cli_tmp.iterdir())
    check_refusal(*cli(argv), names=names)
    assert sorted(p.name for p in cli_tmp.iterdir()) == before


# --------------------------------------------------------------------------- schedules


@st.composite
def bad_switch(draw, tmp: Path):
    kind = draw(st.sampled_from(["time", "form", "what", "joints", "file"]))
    if kind == "time":
        t = draw(st.one_of(st.sampled_from(BAD_NUMBERS[:-1] + ["-1", "-1e300", "2.006", "1e300"]),
                           st.floats(-1e300, -1e-3).map(repr), st.floats(2.006, 1e300).map(repr)))
        return f"{t}=cw", {"switch"}
    if kind == "form":
        return draw(st.sampled_from(["1", "1=", "cw", "="])), {"switch"}
    if kind == "what":
        name = draw(st.from_regex(r"[a-z]{1,8}", fullmatch=True).filter(lambda g: g not in gaits.GAITS))
        return f"1={tmp / name}", {name}
    if kind == "joints":
        return f"1={tmp / 'four.json'}", {"joints"}
    bad, _ = draw(bad_params_file())
    path = write_params(tmp / f"bad{draw(st.integers(0, 10**6))}.json", bad)
    return f"1={path}", {path.name}


@st.composite
def bad_perturb(draw):
    kind = draw(st.sampled_from(["time", "form", "field", "values", "not object"]))
    good = '{"phi": [0.1, 0, 0]}'
    if kind == "time":
        t = draw(st.one_of(st.sampled_from(["nan", "inf", "-1", "abc", "2.006", "1e300"]), st.floats(-1e300, -1e-3).map(repr)))
        return f"{t}={good}", {"perturb", "perturbation"}
    if kind == "form":
        return draw(st.sampled_from(["1", "1=", "1={", '1={"phi": [1,0,0]', "1=phi"])), {"perturb"}
    if kind == "not object":
        return "1=" + draw(st.sampled_from(["[1, 0, 0]", "3", '"phi"', "null", "true"])), {"perturb"}
    if kind == "field":
        name = draw(st.text(min_size=1, max_size=6).filter(lambda f: f not in params.CPGState._fields))
        return "1=" + json.dumps({name: [0.1, 0, 0]}), {"perturbation"}
    field = draw(st.sampled_from(params.CPGState._fields))
    value = draw(st.one_of(
        st.lists(st.floats(-1.0, 1.0), min_size=0, max_size=5).filter(lambda v: len(v) != 3),
        st.sampled_from([[float("nan"), 0, 0], [float("inf"), 0, 0], [1e300, 0, 0], [-(MAX_STATE * 2), 0, 0], [10**400, 0, 0],
                         ["a", 0, 0], "abc", {"a": 1}, [[0.1], 0, 0], [True, 0, 0], [None, 0, 0], 0.1, None]),
    ))
    return "1=" + json.dumps({field: value}, allow_nan=True), {"perturbation", "perturb"}


@st.composite
def bad_push(draw):
    t, d, f = "0.5", "0.1", ["1", "0", "0"]
    kind = draw(st.sampled_from(["count", "number", "time", "duration", "force"]))
    if kind == "count":
        return ",".join(draw(st.lists(st.just("1"), max_size=7).filter(lambda v: len(v) != 5))), {"push"}
    if kind == "number":
        return ",".join([t, d, draw(st.sampled_from(["x", "", "1e", "0x"])), *f[1:]]), {"push"}
    if kind == "time":
        t = draw(st.one_of(st.sampled_from(["nan", "inf", "1.01", "1e300"]), st.floats(-1e300, -1e-3).map(repr)))
    elif kind == "duration":
        d = draw(st.one_of(st.sampled_from(["nan", "inf", "0", "-0.1"]), st.floats(-1e300, 0.0).map(repr)))
    else:
        f[draw(st.integers(0, 2))] = draw(st.sampled_from(["nan", "inf", "-inf", "1e999"]))
    return ",".join([t, d, *f]), {"push"}


@pytest.fixture(scope="module")
def schedule_tmp(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sched")
    four = gaits.hexapod_gait("forward")
    n = 4
    import numpy as np

    params.save(params.CPGConfig(("a", "b", "c", "d"), params.CPGParams(np.ones(n), np.zeros((n, n)), np.zeros((n, n)), np.ones(n) * 0.1,
                                                                   np.zeros(n), 1.0, 1.0), params.zero_state(n), four.T), tmp / "four.json")
    return tmp


@FUZZ
@given(data=st.data(), n_good=st.integers(0, 2))
@example(data=None, n_good=0)
def test_bad_schedules_are_refused(schedule_tmp, data, n_good):
    """--switch and --perturb of `cpgjax simulate` (one bad among valid ones), --push and
    --perturb of `cpgjax evaluate`; pushes in job files are in the job fuzz."""
    if data is None:  # regression examples, each a traceback or a NaN run before
        for bad in ('1={"phi": "abc"}', '1={"phi": {"a": 1}}', '1={"phi": [NaN, 0, 0]}', '1={"phi": [1e300, 0, 0]}'):
            assert_refused(["simulate", "--gait", "forward", "--seconds", "2", "--perturb", bad, "--csv", str(schedule_tmp / "x.csv")],
                           names=("perturb",), absent=[schedule_tmp / "x.csv"])
        binary = write_params(schedule_tmp / "b.json", b"\xff")
        assert_refused(["simulate", "--gait", "forward", "--seconds", "2", "--switch", f"1={binary}"], names=("UTF-8",))
        return
    out = schedule_tmp / f"out{data.draw(st.integers(0, 10**9))}"
    where = data.draw(st.sampled_from(["switch", "perturb", "push", "physics perturb"]))
    if where in ("switch", "perturb"):
        bad, names = data.draw(bad_switch(schedule_tmp) if where == "switch" else bad_perturb())
        goods = [("--switch", "0.5=cw"), ("--perturb", '1.5={"r": [0, 0.1, 0]}')][:n_good]
        argv = ["simulate", "--gait", "forward", "--seconds", "2", "--csv", f"{out}.csv"]
        for flag, value in [*goods, (f"--{where}", bad)]:
            argv += [flag, value]
    else:
        bad, names = data.draw(bad_push() if where == "push" else bad_perturb())
        argv = ["evaluate", "--gait", "forward", "--seconds", "1", "--warmup", "0", "--starts", "1", "--save", f"{out}.npz",
                "--push" if where == "push" else "--perturb", bad.replace("2.006", "1.006")]
    check_refusal(*cli(argv), names=names, absent=[f"{out}.csv", f"{out}.npz"])


# --------------------------------------------------------------------------- MJCF models

_XML = robots.mjcf_path("hexapod3.xml").read_text()
HEXAPOD_XML = _XML[_XML.index("<mujoco"):]  # the leading comment holds '--', which MuJoCo allows and ElementTree not
ACTUATORS = ("middle", "left", "right")
JOINTS = ("middle", "left_front", "right_front")


@st.composite
def bad_mjcf(draw):
    """(model text, names the error may give)."""
    kind = draw(st.sampled_from(["drop actuator", "rename actuator", "site actuator", "joint type", "no freejoint", "no torso",
                                 "no contact", "timestep", "unsupported", "truncate", "unknown element", "bad attribute",
                                 "duplicate name"]))
    if kind == "truncate":
        return HEXAPOD_XML[: draw(st.integers(0, HEXAPOD_XML.rindex("</mujoco>") - 1))], {"XML", "parse", "Error", "empty"}
    root = ET.fromstring(HEXAPOD_XML)
    actuators = root.find("actuator")
    names = {"m.xml"}
    if kind in ("drop actuator", "rename actuator", "site actuator"):
        a = actuators[draw(st.integers(0, 2))]
        if kind == "drop actuator":
            actuators.remove(a)
        elif kind == "rename actuator":
            a.set("name", a.get("name") + draw(st.sampled_from(["_", "2", "X"])))
        else:
            del a.attrib["joint"]
            a.set("site", "imu")
        names = {f"actuator '{a.get('name').rstrip('_2X')}'"}
    elif kind == "joint type":
        name = draw(st.sampled_from(JOINTS))
        joint = next(j for j in root.iter("joint") if j.get("name") == name)
        joint.set("type", draw(st.sampled_from(["slide", "ball", "free"])))
        if joint.get("type") != "slide":
            joint.attrib.pop("range")
            joint.attrib.pop("axis")
        names |= {"slide", "joint"}
    elif kind == "no freejoint":
        torso = next(b for b in root.iter("body") if b.get("name") == "torso")
        torso.remove(torso.find("freejoint"))
        names = {"free joint"}
    elif kind == "no torso":
        next(b for b in root.iter("body") if b.get("name") == "torso").set("name", draw(st.sampled_from(["body", "Torso", "torso1"])))
        names = {"torso"}
    elif kind == "no contact":
        root.remove(root.find("contact"))
        names = {"contact"}
    elif kind == "timestep":
        root.find("option").set("timestep", repr(draw(st.sampled_from([0.003, 0.007, 0.02, 0.011, 0.0045]))))
        names = {"timestep", "physics steps"}
    elif kind == "unsupported":
        option = root.find("option")
        feature = draw(st.sampled_from([{"integrator": "implicit"}, {"solver": "PGS"},
                                        {"integrator": "implicitfast", "density": "1.2", "viscosity": "1e-5"}]))
        for k, v in feature.items():
            option.set(k, v)
        names = {"MJX cannot run"}
    elif kind == "unknown element":
        root.find("worldbody").append(ET.Element(draw(st.sampled_from(["bogus", "robot", "servo"]))))
        names = {"m.xml"}
    elif kind == "bad attribute":
        joint = next(root.iter("joint"))
        joint.set("range", draw(st.sampled_from(["a b", "1", "1 2 3 x", "1 -"])))
        names = {"m.xml"}
    else:
        body = next(b for b in root.iter("body") if b.get("name") == "left_back")
        body.set("name", "left_front")
        names = {"m.xml"}
    return ET.tostring(root, encoding="unicode"), names


@FUZZ
@given(bad=bad_mjcf())
@example(bad=(HEXAPOD_XML.replace('<joint name="left_front" axis="0 0 1"', '<joint name="left_front" type="slide" axis="0 0 1"'),
              {"slide joint 'left_front'"}))  # was accepted: metres commanded as radians
def test_bad_models_are_refused(bad):
    """A registry robot whose MJCF is damaged or unsuitable: `cpgjax evaluate` refuses it
    while loading the plant (MuJoCo's parser, the actuator map, MJX's feature checks),
    before any rollout is traced."""
    text, names = bad
    tmp = _tmp()
    (tmp / "m.xml").write_text(text)
    robot = dataclasses.replace(robots.HEXAPOD3, name="fuzzbot", mjcf=str(tmp / "m.xml"))
    with pytest.raises(InputError):  # guard: a valid mutant would be simulated below
        from cpgjax import sim

        sim.plant_from_model(robot, sim.load_model(robot.mjcf_path), source=robot.mjcf)
    robots.ROBOTS["fuzzbot"] = robot
    try:
        rc, out, err = cli(["evaluate", "--robot", "fuzzbot", "--gait", "forward", "--seconds", "1", "--warmup", "0",
                            "--starts", "1", "--save", str(tmp / "e.npz")])
    finally:
        del robots.ROBOTS["fuzzbot"]
    check_refusal(rc, out, err, names=names, absent=[tmp / "e.npz"])


# --------------------------------------------------------------------------- the harness is the CLI


@pytest.mark.parametrize("case", ["params", "job", "perturb"])
def test_in_process_harness_matches_a_real_process(tmp_path, case):
    """A few cases through `python -m cpgjax` in a fresh process: the same exit code
    and the same one line as in-process."""
    bad = {**BASE_PARAMS, "a_r": True}
    write_params(tmp_path / "p.json", bad)
    (tmp_path / "job.toml").write_text(to_toml({**BASE_JOB, "horizon": float("nan")}))
    argv = {
        "params": ["export", str(tmp_path / "p.json"), "--out", str(tmp_path / "fw")],
        "job": ["optimize", str(tmp_path / "job.toml"), "--out", str(tmp_path / "run")],
        "argument": ["simulate", "--gait", "forward", "--seconds", "nan"],
        "perturb": ["simulate", "--gait", "forward", "--seconds", "2", "--perturb", '1={"phi": [0, "x", 0]}'],
    }[case]
    proc = subprocess.run([sys.executable, "-m", "cpgjax", *argv], check=False, cwd=ROOT, capture_output=True, text=True)
    line = check_refusal(proc.returncode, proc.stdout, proc.stderr, absent=[tmp_path / "fw", tmp_path / "run"])
    assert (proc.returncode, line) == (cli(argv)[0], cli(argv)[2].strip())
