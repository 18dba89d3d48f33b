"""Helpers of the fuzz tests: the CLI called in-process, the refusal contract, a TOML
writer for generated job tables, and the valid inputs that the strategies mutate."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import tomllib
from pathlib import Path

from _jobs import TINY_JOB
from hypothesis import HealthCheck, Phase, settings

from cpgjax import gaits, params
from cpgjax.cli import main

# 500 generated cases per property, the same ones on every run (derandomize: the seed
# comes from the test's name), no per-case deadline (a first call imports MuJoCo), no
# example database (CI runs from a clean checkout, so it would hide nothing), and no
# shrinking, which can take minutes per failure: the time stays bounded, and the
# failing case is printed as it was generated.
FUZZ = settings(max_examples=int(os.environ.get("CPGJAX_FUZZ_EXAMPLES", "500")), derandomize=True, deadline=None, database=None,
                phases=[Phase.explicit, Phase.reuse, Phase.generate],
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])


def cli(argv: list[str]) -> tuple[int, str, str]:
    """``cpgjax ARGV`` in this process: (exit code, stdout, stderr). argparse exits with
    SystemExit; anything else escaping main is a bug the test reports as it is."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(list(argv))
        except SystemExit as exc:
            rc = exc.code
    return rc, out.getvalue(), err.getvalue()


def check_refusal(rc: int, out: str, err: str, *, names=(), absent=()) -> str:
    """The contract for bad input: exit 2, nothing on stdout, exactly one line on stderr
    that names (one of) ``names``, and none of ``absent`` written."""
    lines = err.splitlines()
    assert rc == 2, f"exit {rc}, stderr {err!r}"
    assert len(lines) == 1 and lines[0].startswith("cpgjax"), f"not one line: {err!r}"
    assert "Traceback" not in err
    assert out == "", f"stdout {out!r}"
    if names:
        assert any(str(n) in lines[0] for n in names), f"{lines[0]!r} names none of {list(names)}"
    for path in absent:
        assert not os.path.lexists(path), f"{path} was written"
    return lines[0]


def assert_refused(argv, *, names=(), absent=()) -> str:
    return check_refusal(*cli(argv), names=names, absent=absent)


# --------------------------------------------------------------------------- valid inputs

BASE_PARAMS = params.to_dict(gaits.hexapod_gait("forward"))
BASE_JOB = tomllib.loads(TINY_JOB.format(objective="track", method="gradient", population=8, iterations=6, checkpoint_every=1))
# A physics job whose objective builds without compiling (pushes are checked first).
HEXAPOD_JOB = {
    "robot": "hexapod3", "objective": "forward", "horizon": 1.0, "population": 2,
    "options": {"n_starts": 2, "warmup": 1.0, "pushes": [{"time": 0.5, "duration": 0.1, "force": [0.1, 0.0, 0.0]}]},
    "budget": {"iterations": 1},
    "vary": [{"param": "omega", "tied": True, "bounds": [1.0, 12.0]}, {"param": "R", "entries": ["left"], "bounds": [0.2, 0.8]}],
}


def write_params(path: Path, data) -> Path:
    """A params file: bytes and text as they are, else JSON with NaN and infinities as
    JSON's (invalid) NaN and Infinity tokens."""
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data if isinstance(data, str) else json.dumps(data, allow_nan=True))
    return path


# --------------------------------------------------------------------------- TOML


def _toml_key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "-_" for c in k) else json.dumps(k)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # TOML has no surrogate-pair escapes
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(table: dict) -> str:
    """A job table as TOML: scalars, then [tables], then [[arrays of tables]]."""
    lines = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in table.items()
             if not isinstance(v, dict) and not (isinstance(v, list) and v and all(isinstance(x, dict) for x in v))]
    for k, v in table.items():
        if isinstance(v, dict):
            lines.append(f"[{_toml_key(k)}]")
            lines += [f"{_toml_key(a)} = {_toml_value(b)}" for a, b in v.items()]
    for k, v in table.items():
        if isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for item in v:
                lines.append(f"[[{_toml_key(k)}]]")
                lines += [f"{_toml_key(a)} = {_toml_value(b)}" for a, b in item.items()]
    return "\n".join(lines) + "\n"
