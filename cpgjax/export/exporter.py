"""``cpgjax export``: params files -> a folder with a generated header, the C update,
a Timer1 servo driver and an Arduino sketch.

Everything is validated and rendered in memory first; the folder is then written
to a temporary sibling and renamed into place, so an error leaves no file behind
and a reader never sees half an export.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import re
import shutil
import tempfile
from importlib import resources
from pathlib import Path
from string import Template
from typing import Sequence

import numpy as np

from cpgjax import __version__, drive
from cpgjax.errors import ExportError
from cpgjax.export import _c, fixed
from cpgjax.params import CPGConfig, to_dict, validate

FORMAT = "cpgjax.export/1"
HEADER_FORMAT_VERSION = 1
MANIFEST = "cpgjax_export.json"
F_CPU = 16_000_000  # Hz, ATmega328P boards (the seed's BQ ZUM BT-328)

# What one update may take of the board: half of the step period, leaving the rest
# for the servo interrupt, serial and whatever the sketch adds.
TIME_BUDGET_FRACTION = 0.5
# SRAM the CPG's state and the step's stack frame may take of the 2 KB; the Arduino
# core, serial buffers and the sketch's own stack need the rest.
RAM_BUDGET_BYTES = 1024

# Cycle-cost model for the budget check before anything is built, fitted to the
# counts benchmarks/firmware.py measures in simavr (avr-gcc 5.4, -Os). The checker
# reports the measured figure; this is only the gate.
COST = {
    "float": dict(base=900, per_osc=4400, per_zero=30, per_edge=2300),
    "fixed": dict(base=400, per_osc=750, per_zero=0, per_edge=340),
}

# Flash the tables may take: the BT board leaves 28,672 B for a sketch, and the
# code, the Arduino core and Serial take about 8 KB of it (sketch_flash_bytes).
FLASH_BUDGET_BYTES = 20 * 1024

# ATmega328P Arduino pins: 0 and 1 are the serial port.
SERVO_PIN_RANGE = range(2, 20)
MAX_SERVOS = 8  # pulses one after another on Timer1: 8 x 2.4 ms fit one 20 ms frame
_SKETCH_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,62}\Z")


@dataclasses.dataclass(frozen=True)
class ServoMap:
    """How oscillator outputs become servo pulses (RC servos, 50 Hz frames).

    pulse_us = center_us[i] + sign[i] * us_per_rad * theta_i, clamped to
    [min_us, max_us]. The defaults suit SG90-class servos (about 2000 us per pi rad).

    Attributes:
      pins: Arduino pin for oscillators 0, 1, ... (may be fewer than N: the rest run
        without a servo). None: pins 9, 10, 11 for the first three.
      center_us: pulse at theta = 0, one value or one per oscillator.
      sign: +1 or -1 per oscillator (mirrored mounting), or one value.
      us_per_rad, min_us, max_us: the servo's scale and limits.
    """

    pins: tuple[int, ...] | None = None
    center_us: int | tuple[int, ...] = 1500
    sign: int | tuple[int, ...] = 1
    us_per_rad: float = 2000.0 / math.pi
    min_us: int = 544
    max_us: int = 2400


@dataclasses.dataclass(frozen=True)
class ExportResult:
    out: Path
    files: tuple[str, ...]
    mode: str
    sha256: str
    estimated_cycles: int
    estimated_ram_bytes: int

    def summary(self) -> dict:
        return {
            "out": str(self.out),
            "files": list(self.files),
            "mode": self.mode,
            "sha256": self.sha256,
            "estimated_cycles_per_step": self.estimated_cycles,
            "estimated_ram_bytes": self.estimated_ram_bytes,
        }


def _template(name: str) -> str:
    return resources.files("cpgjax.export").joinpath("templates", name).read_text()


def params_hash(configs: Sequence[CPGConfig]) -> str:
    """sha256 of the canonical JSON of the params files, in order."""
    text = json.dumps([to_dict(c) for c in configs], sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def estimate_cycles(mode: str, n: int, edges: int) -> int:
    c = COST[mode]
    return int(c["base"] + c["per_osc"] * n + c["per_edge"] * edges + c["per_zero"] * (n * n - edges))


def estimate_ram(n: int) -> int:
    """sizeof(cpg_t), the static new-phase scratch and cpg_step's frame (64 B covers
    the measured 54-92 B of -fstack-usage)."""
    return (24 * n + 1) + 4 * n + 64


def estimate_table_flash(mode: str, n: int, n_gaits: int, edges: int) -> int:
    """Bytes of the gait, init and (fixed point) edge and sine tables."""
    init = 20 * n
    if mode == "float":
        return n_gaits * (4 * (2 * n * n + 3 * n + 2) + init)
    return n_gaits * (12 * n + 2 * (n + 1) + 8 + init) + 7 * edges + 514


def _edges(config: CPGConfig) -> int:
    return int(np.count_nonzero(np.asarray(config.params.w)))


# --------------------------------------------------------------------------- validation


def _check_configs(configs: Sequence[CPGConfig], names: Sequence[str]) -> list[CPGConfig]:
    if not configs:
        raise ExportError("export needs at least one params file")
    if len(names) != len(configs):
        raise ExportError("export needs one name per params file")
    if len(configs) > 255:
        raise ExportError(f"{len(configs)} gaits: the firmware numbers gaits with uint8_t (at most 255)")
    for name in names:
        _c.check_identifier(name, "gait name")
    _c.check_unique(list(names), "gait name")
    out = [validate(c, f"gait '{name}'") for c, name in zip(configs, names)]
    for cfg, name in zip(out, names):
        if not drive.is_constant(cfg.params):  # constant maps export as the plain omega, R, X
            raise ExportError(f"gait '{name}': drive maps are not exported yet")
    first = out[0]
    for joint in first.joints:
        _c.check_identifier(joint, "joint name")
    _c.check_unique(list(first.joints), "joint name")
    for cfg, name in zip(out[1:], names[1:]):
        if cfg.joints != first.joints:
            raise ExportError(f"gait '{name}': joints {list(cfg.joints)} differ from gait '{names[0]}' {list(first.joints)}")
        if cfg.T != first.T:
            raise ExportError(f"gait '{name}': T = {cfg.T:g} s differs from gait '{names[0]}' T = {first.T:g} s (one loop period)")
    if first.n > 255:
        raise ExportError(f"{first.n} oscillators: the firmware indexes them with uint8_t (at most 255)")
    for cfg, name in zip(out, names):
        for field in ("omega", "w", "phi", "R", "X", "a_r", "a_x"):
            v = np.asarray(getattr(cfg.params, field), float)
            if np.any(np.abs(v) > 3e38):
                raise ExportError(f"gait '{name}': field '{field}' does not fit a float")
        for field in ("phi", "r", "dr", "x", "dx"):
            v = np.asarray(getattr(cfg.init, field), float)
            if np.any(np.abs(v) > 3e38):
                raise ExportError(f"gait '{name}': field 'init.{field}' does not fit a float")
    return out


def _check_budget(configs: list[CPGConfig], mode: str) -> tuple[int, int]:
    n = configs[0].n
    T = configs[0].T
    cycles = max(estimate_cycles(mode, n, _edges(c)) for c in configs)
    budget = int(TIME_BUDGET_FRACTION * T * F_CPU)
    hint = "" if mode == "fixed" else "; try --fixed-point"
    if cycles > budget:
        raise ExportError(
            f"network of {n} oscillators with {max(_edges(c) for c in configs)} couplings needs about {cycles} cycles "
            f"per update in {mode} mode, over the budget of {budget} ({TIME_BUDGET_FRACTION:g} of T = {T:g} s at 16 MHz){hint}"
        )
    flash = estimate_table_flash(mode, n, len(configs), sum(_edges(c) for c in configs))
    if flash > FLASH_BUDGET_BYTES:
        raise ExportError(
            f"{len(configs)} gaits of {n} oscillators need about {flash} B of tables in flash, over the budget of "
            f"{FLASH_BUDGET_BYTES} B{hint}"
        )
    ram = estimate_ram(n)
    if ram > RAM_BUDGET_BYTES:
        raise ExportError(f"network of {n} oscillators needs about {ram} B of SRAM, over the budget of {RAM_BUDGET_BYTES} B")
    return cycles, ram


def _per_servo(value, n: int, what: str, kind=int) -> list:
    values = list(value) if isinstance(value, (tuple, list)) else [value] * n
    if len(values) != n:
        raise ExportError(f"servo {what} needs one value per oscillator ({n}), got {len(values)}")
    return [kind(v) for v in values]


def _check_servo(servo: ServoMap, n: int) -> dict:
    pins = list(servo.pins) if servo.pins is not None else [9, 10, 11][: min(n, 3)]
    if len(pins) > min(n, MAX_SERVOS):
        raise ExportError(f"{len(pins)} servo pins for {n} oscillators (at most {min(n, MAX_SERVOS)})")
    for p in pins:
        if not isinstance(p, (int, np.integer)) or p not in SERVO_PIN_RANGE:
            raise ExportError(f"servo pin {p!r} is not an Arduino pin from 2 to 19 (0 and 1 are the serial port)")
    if len(set(pins)) != len(pins):
        raise ExportError(f"servo pins {pins} name a pin twice")
    center = _per_servo(servo.center_us, n, "center_us")
    sign = _per_servo(servo.sign, n, "sign")
    if not 0 < servo.min_us < servo.max_us < 10000 or any(not servo.min_us <= c <= servo.max_us for c in center):
        raise ExportError("servo limits must satisfy 0 < min_us <= center_us <= max_us < 10000")
    if any(s not in (-1, 1) for s in sign):
        raise ExportError("servo sign must be +1 or -1")
    if not (math.isfinite(servo.us_per_rad) and 0 < servo.us_per_rad < 4000):
        raise ExportError(f"servo us_per_rad = {servo.us_per_rad!r} must be in (0, 4000)")
    return dict(pins=[int(p) for p in pins], center=center, sign=sign, us_per_rad=float(servo.us_per_rad),
                min_us=int(servo.min_us), max_us=int(servo.max_us))


def _check_out(out: Path) -> str:
    sketch = out.name
    if not _SKETCH_NAME.match(sketch):
        raise ExportError(
            f"--out folder name '{sketch}' must be an Arduino sketch name (a letter, then letters, digits or '_'; "
            "the sketch is DIR/DIR.ino)"
        )
    if out.exists():
        if not out.is_dir():
            raise ExportError(f"--out {out} exists and is not a folder")
        if any(out.iterdir()) and not (out / MANIFEST).is_file():
            raise ExportError(f"--out {out} is a non-empty folder that holds no earlier export; refusing to overwrite it")
    return sketch


# --------------------------------------------------------------------------- rendering


def _enum(prefix: str, names: Sequence[str], what: str) -> str:
    items = ",\n".join(f"    CPG_{prefix}_{n.upper()} = {i}" for i, n in enumerate(names))
    return f"/* {what} */\nenum {{\n{items}\n}};"


def _float_types() -> str:
    return """typedef struct {
    float omega[CPG_N];       /* natural frequency, rad/s */
    float w[CPG_N][CPG_N];    /* coupling weight, 1/s */
    float phi[CPG_N][CPG_N];  /* phase bias, rad */
    float R[CPG_N];           /* target amplitude, rad */
    float X[CPG_N];           /* target offset, rad */
    float a_r;                /* amplitude gain, rad/s */
    float a_x;                /* offset gain, rad/s */
} cpg_gait_t;

typedef struct {
    float phi[CPG_N], r[CPG_N], dr[CPG_N], x[CPG_N], dx[CPG_N];
} cpg_init_t;"""


def _fixed_types(shift: int, n_edges: int, c_shifts) -> str:
    return f"""/* Formats: cpgjax/export/fixed.py. Phase: 2^32 per turn. Q26: rad * 2^26.
 * Constants c = m * 2^-(16 + s). */
#define CPG_K_SHIFT {shift}
#define CPG_R_C1_S {c_shifts[0]}
#define CPG_R_C2_S {c_shifts[1]}
#define CPG_X_C1_S {c_shifts[2]}
#define CPG_X_C2_S {c_shifts[3]}
#define CPG_N_EDGES {max(n_edges, 1)}
typedef struct {{
    uint8_t j;                 /* from oscillator j */
    int16_t k;                 /* T * w_ij, phase units per step per rad, * 2^-(10 + CPG_K_SHIFT) */
    uint32_t phi;              /* phase bias phi_ij, phase units */
}} cpg_edge_t;

typedef struct {{
    int32_t omega[CPG_N];      /* T * omega, phase units per step */
    uint16_t row[CPG_N + 1];   /* couplings into i: cpg_edges[row[i]] .. cpg_edges[row[i + 1] - 1] */
    int32_t R[CPG_N];          /* target amplitude, Q26 rad */
    int32_t X[CPG_N];          /* target offset, Q26 rad */
    int16_t r_c1, r_c2;        /* (T a_r)^2 / 4 and T a_r: mantissas (shifts CPG_R_C1_S, CPG_R_C2_S) */
    int16_t x_c1, x_c2;        /* (T a_x)^2 / 4 and T a_x */
}} cpg_gait_t;

typedef struct {{
    uint32_t phi[CPG_N];
    int32_t r[CPG_N], dr[CPG_N], x[CPG_N], dx[CPG_N];  /* dr, dx: T * rate */
}} cpg_init_t;"""


def _gait_comment(cfg: CPGConfig, name: str, source: str) -> str:
    p = cfg.params
    return _c.comment(f"CPG_GAIT_{name.upper()}: {source}; a_r = {float(p.a_r):g} rad/s, a_x = {float(p.a_x):g} rad/s")


def _float_data(configs, names, sources) -> str:
    f = _c.float32
    gaits, inits = [], []
    for cfg, name, src in zip(configs, names, sources):
        p, s = cfg.params, cfg.init
        gaits.append(
            f"    /* {_gait_comment(cfg, name, src)} */\n    {{\n"
            f"        {_c.array(p.omega, f)},\n"
            f"        {_c.matrix(p.w, f, '            ')},\n"
            f"        {_c.matrix(p.phi, f, '            ')},\n"
            f"        {_c.array(p.R, f)},\n"
            f"        {_c.array(p.X, f)},\n"
            f"        {f(p.a_r)},\n        {f(p.a_x)}\n    }}"
        )
        inits.append(
            f"    /* CPG_GAIT_{name.upper()} */\n    {{ "
            + ", ".join(_c.array(getattr(s, k), f) for k in ("phi", "r", "dr", "x", "dx"))
            + " }"
        )
    return (
        "static const cpg_gait_t cpg_gaits[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(gaits) + "\n};\n\n"
        "static const cpg_init_t cpg_inits[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(inits) + "\n};"
    )


def _fixed_data(configs, names, sources, enc) -> str:
    i32 = lambda v: _c.int_literal(v, 32, True)  # noqa: E731
    u32 = lambda v: _c.int_literal(v, 32, False)  # noqa: E731
    u16 = lambda v: _c.int_literal(v, 16, False)  # noqa: E731
    gaits, inits = [], []
    for cfg, name, src, g, s in zip(configs, names, sources, enc["gaits"], enc["inits"]):
        c = g["m"]
        gaits.append(
            f"    /* {_gait_comment(cfg, name, src)} */\n    {{\n"
            f"        {_c.array(g['omega'], i32)},\n"
            f"        {_c.array(g['row'], u16, per_line=16)},\n"
            f"        {_c.array(g['R'], i32)},\n"
            f"        {_c.array(g['X'], i32)},\n"
            f"        {c[0]}, {c[1]}, {c[2]}, {c[3]}\n    }}"
        )
        inits.append(
            f"    /* CPG_GAIT_{name.upper()} */\n    {{ "
            + _c.array(s["phi"], u32)
            + ", "
            + ", ".join(_c.array(s[k], i32) for k in ("r", "dr", "x", "dx"))
            + " }"
        )
    edges = enc["edges"] or [(0, 0, 0)]  # C has no empty arrays; row[] never reaches it
    edge_lines = ",\n".join(f"    {{ {j}, {k}, {u32(b)} }}" for j, k, b in edges)
    sin = _c.array(enc["sin"], lambda v: _c.int_literal(v, 16, True), per_line=12, indent="    ")
    return (
        "static const cpg_gait_t cpg_gaits[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(gaits) + "\n};\n\n"
        "/* Non-zero couplings of all gaits, each gait's in the seed's summation order. */\n"
        "static const cpg_edge_t cpg_edges[CPG_N_EDGES] CPG_ROM = {\n" + edge_lines + "\n};\n\n"
        "static const cpg_init_t cpg_inits[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(inits) + "\n};\n\n"
        "/* sin over one turn, Q15; entry 256 repeats entry 0 for the interpolation. */\n"
        f"static const int16_t cpg_sin_q15[257] CPG_ROM = {sin};"
    )


def render(configs, names, sources, mode: str, servo: dict, sha: str) -> str:
    cfg0 = configs[0]
    n = cfg0.n
    T = cfg0.T
    if mode == "fixed":
        enc = fixed.encode(configs, names)
        types, data = _fixed_types(enc["shift"], len(enc["edges"]), enc["c_shifts"]), _fixed_data(configs, names, sources, enc)
        us_per_rad = f"{_c.float32(servo['us_per_rad'])}\n#define CPG_SERVO_US_PER_RAD_Q4 {int(round(servo['us_per_rad'] * 16))}L"
    else:
        types, data = _float_types(), _float_data(configs, names, sources)
        us_per_rad = _c.float32(servo["us_per_rad"])
    T_us = int(round(T * 1e6))
    if T_us < 1 or abs(T_us - T * 1e6) > 1e-6 * T * 1e6 + 1e-9:
        raise ExportError(f"T = {T!r} s is not a whole number of microseconds, which the sketch's loop needs")
    gait_names = ", ".join(_c.c_string(nm) for nm in names)
    return Template(_template("cpg_gaits.h.in")).substitute(
        version=__version__,
        sources=_c.comment(", ".join(sources)),
        format_version=HEADER_FORMAT_VERSION,
        sha256=sha,
        fixed_point=1 if mode == "fixed" else 0,
        n=n,
        n_gaits=len(configs),
        T_literal=_c.float32(T),
        T_us=T_us,
        joint_enum=_enum("JOINT", cfg0.joints, "oscillators, in network order"),
        gait_enum=_enum("GAIT", names, "gaits, in export order"),
        n_servos=len(servo["pins"]),
        servo_pins=", ".join(map(str, servo["pins"])),
        us_per_rad=us_per_rad,
        min_us=servo["min_us"],
        max_us=servo["max_us"],
        center_us=", ".join(map(str, servo["center"])),
        signs=", ".join(map(str, servo["sign"])),
        types=types,
        gait_names=gait_names,
        data=data,
    )


# --------------------------------------------------------------------------- writing


def _write_folder(out: Path, files: dict[str, str]) -> None:
    out = out.absolute()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        for name, text in files.items():
            with open(tmp / name, "w") as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())
        os.chmod(tmp, 0o755)
        if out.exists():
            # A folder cannot be replaced in one rename unless it is empty: move the
            # old export aside first, then drop it once the new one is in place.
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
            os.rmdir(old)
            os.rename(out, old)
            try:
                os.rename(tmp, out)
            except BaseException:
                os.rename(old, out)
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def export(
    configs: Sequence[CPGConfig],
    out: str | os.PathLike,
    *,
    names: Sequence[str] | None = None,
    sources: Sequence[str] | None = None,
    fixed_point: bool = False,
    servo: ServoMap = ServoMap(),
) -> ExportResult:
    """Write firmware for one or more gaits of one network into the folder ``out``.

    Args:
      configs: the gaits (same joints and T); the first one's init starts the sketch.
      out: the sketch folder; the sketch is ``out/<folder name>.ino``.
      names: C names of the gaits (default: each config's ``name``).
      sources: where each came from, for the header's comment (default: the names).
      fixed_point: integer phases and a sine table instead of float.
      servo: the output mapping.

    Raises:
      ExportError: bad names, values the format cannot hold, a network over the
        board's time or RAM budget, an --out that is not ours to replace. Nothing
        is written then.
    """
    out = Path(out)
    configs = list(configs)
    if names is None:
        names = [c.name for c in configs]
        for c, nm in zip(configs, names):
            if nm is None:
                raise ExportError("every gait needs a name: set \"name\" in its params file")
    names = list(names)
    sources = list(sources) if sources is not None else list(names)
    mode = "fixed" if fixed_point else "float"
    sketch = _check_out(out)
    configs = _check_configs(configs, names)
    cycles, ram = _check_budget(configs, mode)
    servo_d = _check_servo(servo, configs[0].n)
    sha = params_hash(configs)
    header = render(configs, names, sources, mode, servo_d, sha)
    manifest = {
        "format": FORMAT,
        "cpgjax_version": __version__,
        "mode": mode,
        "sha256": sha,
        "sketch": f"{sketch}.ino",
        "servo": servo_d,
        "estimate": {"cycles_per_step": cycles, "ram_bytes": ram},
        "gaits": [{"name": nm, "source": src, "params": to_dict(c)} for c, nm, src in zip(configs, names, sources)],
    }
    files = {
        "cpg_gaits.h": header,
        "cpg.h": _template("cpg.h"),
        "cpg.c": _template("cpg_fixed.c" if fixed_point else "cpg_float.c"),
        "cpg_servo.h": _template("cpg_servo.h"),
        "cpg_servo.c": _template("cpg_servo.c"),
        f"{sketch}.ino": Template(_template("sketch.ino")).substitute(
            version=__version__, sha256=sha, gait_list=_c.comment(", ".join(names))
        ),
        MANIFEST: json.dumps(manifest, indent=1) + "\n",
    }
    _write_folder(out, files)
    return ExportResult(out, tuple(sorted(files)), mode, sha, cycles, ram)


def load_manifest(folder: str | os.PathLike) -> dict:
    """The manifest of an export folder, with each gait's params re-validated."""
    from cpgjax.params import from_dict

    folder = Path(folder)
    path = folder / MANIFEST
    try:
        data = json.loads(path.read_text())
    except OSError:
        raise ExportError(f"{folder}: no {MANIFEST}; is this a folder written by cpgjax export?") from None
    except ValueError as err:
        raise ExportError(f"{path}: not valid JSON ({err})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ExportError(f"{path}: field 'format' must be \"{FORMAT}\"")
    try:
        data["configs"] = [from_dict(g["params"], f"{path} gait '{g['name']}'") for g in data["gaits"]]
        data["names"] = [g["name"] for g in data["gaits"]]
    except (KeyError, TypeError):
        raise ExportError(f"{path}: malformed 'gaits'") from None
    return data
