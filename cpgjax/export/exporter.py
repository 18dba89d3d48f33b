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
import os
import re
import shutil
from importlib import resources
from pathlib import Path
from string import Template
from typing import Sequence

import numpy as np

from cpgjax import __version__
from cpgjax._io import temporary_folder
from cpgjax.errors import ExportError
from cpgjax.export import _c, drive_c, feedback_c, fixed
from cpgjax.export import servos as servos_mod
from cpgjax.export.servos import Servo
from cpgjax.params import CPGConfig, to_dict, validate

# /2: one servo table (the robot registry's sign, offset and clamp, then the mounting)
# instead of one sign and centre per oscillator.
FORMAT = "cpgjax.export/2"
HEADER_FORMAT_VERSION = 2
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
# The other models (float): fitted to benchmarks/models_firmware.py's three sizes each
# (hopf 2,915/osc + 1,371/coupling - 763, matsuoka 6,145/osc + 496/coupling - 799,
# leaky 6,990/osc + 107/coupling - 117, kuramoto 2,520/osc + 2,401/coupling - 360, with
# 40 per zero coupling) and rounded up, so
# the gate errs on the side of refusing. Rulkov (benchmarks/feedback_firmware.py): about
# 2,000 per neuron, 4,200 per presynaptic neuron (its expf) and 620 per synapse; every
# neuron of a coupled network is presynaptic, so per_osc counts its expf.
COST = {
    "float": dict(base=900, per_osc=4400, per_zero=30, per_edge=2300),
    "fixed": dict(base=400, per_osc=750, per_zero=0, per_edge=340),
    "hopf": {"base": 0, "per_osc": 3000, "per_zero": 40, "per_edge": 1400},
    "matsuoka": {"base": 0, "per_osc": 6200, "per_zero": 40, "per_edge": 550},
    "kuramoto": {"base": 0, "per_osc": 2600, "per_zero": 40, "per_edge": 2450},
    "leaky": {"base": 0, "per_osc": 7000, "per_zero": 40, "per_edge": 150},
    "rulkov": {"base": 0, "per_osc": 6400, "per_zero": 40, "per_edge": 700},
}

# The models the firmware runs: the phase model (float or fixed point) and, in float,
# Hopf and Matsuoka (no transcendental function per step: Hopf's coupling cos and sin
# come from the host), Kuramoto (a sinf per coupling and per output) and leaky
# integrators (an expf per neuron), and Rulkov's map (a division per neuron, an expf
# per presynaptic neuron that a synapse reads).
EXPORT_MODELS = ("phase", "hopf", "matsuoka", "kuramoto", "leaky", "rulkov")
# 4-byte words of state per oscillator in cpg_t before theta (cpg.h), scratch words
# per oscillator in cpg.c, and the C update's template.
_STATE_WORDS = {"phase": 5, "hopf": 2, "matsuoka": 4, "kuramoto": 1, "leaky": 2, "rulkov": 2}
_SCRATCH_WORDS = {"phase": 1, "hopf": 2, "matsuoka": 2, "kuramoto": 1, "leaky": 1, "rulkov": 4}
_TEMPLATE = {m: f"cpg_{m}.c" for m in EXPORT_MODELS} | {"phase": "cpg_float.c"}

# Flash the tables may take: the BT board leaves 28,672 B for a sketch, and the
# code, the Arduino core and Serial take about 8 KB of it (sketch_flash_bytes).
FLASH_BUDGET_BYTES = 20 * 1024

# The servo pulses follow each other in one 20 ms frame; leave 1 ms for the gap.
FRAME_US = 20_000
_SKETCH_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,62}\Z")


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


def estimate_cycles(mode: str, n: int, edges: int, model: str = "phase") -> int:
    c = COST[mode if model == "phase" else model]
    return int(c["base"] + c["per_osc"] * n + c["per_edge"] * edges + c["per_zero"] * (n * n - edges))


def estimate_ram(n: int, model: str = "phase") -> int:
    """sizeof(cpg_t), the static new-phase scratch and cpg_step's frame (64 B covers
    the measured 54-92 B of -fstack-usage)."""
    return 4 * (_STATE_WORDS[model] + 1) * n + 1 + 4 * _SCRATCH_WORDS[model] * n + 64


def estimate_table_flash(mode: str, n: int, n_gaits: int, edges: int, model: str = "phase") -> int:
    """Bytes of the gait, init and (fixed point) edge and sine tables."""
    if model == "hopf":
        return n_gaits * (4 * (2 * n * n + 2 * n + 1) + 8 * n)
    if model == "matsuoka":
        return n_gaits * (4 * (n * n + 5 * n) + 16 * n)
    if model == "kuramoto":
        return n_gaits * (4 * (2 * n * n + n) + 4 * n)
    if model == "leaky":
        return n_gaits * (4 * (n * n + 6 * n) + 8 * n)
    if model == "rulkov":
        return n_gaits * (4 * (2 * n * n + 3 * n + 3) + 8 * n)
    init = 20 * n
    if mode == "float":
        return n_gaits * (4 * (2 * n * n + 3 * n + 2) + init)
    return n_gaits * (12 * n + 2 * (n + 1) + 8 + init) + 7 * edges + 514


def _coupling(config: CPGConfig) -> np.ndarray:
    """The coupling matrix the C update loops over (zeros skipped)."""
    p = config.params
    if config.model == "matsuoka":
        return np.asarray(p.c, float)
    if config.model == "leaky":
        return np.asarray(p.gate, float) * np.asarray(p.w, float)
    if config.model == "rulkov":
        return np.asarray(p.g, float)
    return np.asarray(p.w, float)


def _edges(config: CPGConfig) -> int:
    """Non-zero couplings."""
    return int(np.count_nonzero(_coupling(config)))


# --------------------------------------------------------------------------- validation


def _check_configs(configs: Sequence[CPGConfig], names: Sequence[str]) -> list[CPGConfig]:
    if not configs:
        raise ExportError("export needs at least one params file")
    if len(names) != len(configs):
        raise ExportError("export needs one name per params file")
    if len(configs) > 255:
        raise ExportError(f"{len(configs)} gaits: the firmware numbers gaits with uint8_t (at most 255)")
    for c, name in zip(configs, names):
        _c.check_identifier(name, "gait name")
        if c.model not in EXPORT_MODELS:
            raise ExportError(f"gait '{name}' is for model '{c.model}': the firmware runs models {', '.join(EXPORT_MODELS)} only")
        if c.model != configs[0].model:
            raise ExportError(f"gait '{name}' is for model '{c.model}', gait '{names[0]}' for '{configs[0].model}': one firmware runs one model")
    _c.check_unique(list(names), "gait name")
    out = [validate(c, f"gait '{name}'") for c, name in zip(configs, names)]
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
        fields = ("omega", "w", "phi", "R", "X", "a_r", "a_x") if cfg.model == "phase" else cfg.params._fields
        for field in fields:
            v = np.asarray(getattr(cfg.params, field), float)
            if np.any(np.abs(v) > 3e38):
                raise ExportError(f"gait '{name}': field '{field}' does not fit a float")
        for field in cfg.init._fields:
            v = np.asarray(getattr(cfg.init, field), float)
            if np.any(np.abs(v) > 3e38):
                raise ExportError(f"gait '{name}': field 'init.{field}' does not fit a float")
    return out


def _check_budget(configs: list[CPGConfig], mode: str) -> tuple[int, int]:
    n = configs[0].n
    T = configs[0].T
    model = configs[0].model
    cycles = max(estimate_cycles(mode, n, _edges(c), model) + feedback_c.estimate_cycles(c, configs) for c in configs)
    cycles += drive_c.estimate_cycles(configs, mode)
    budget = int(TIME_BUDGET_FRACTION * T * F_CPU)
    hint = "" if mode == "fixed" or model != "phase" else "; try --fixed-point"
    if cycles > budget:
        raise ExportError(
            f"network of {n} oscillators with {max(_edges(c) for c in configs)} couplings needs about {cycles} cycles "
            f"per update in {mode} mode, over the budget of {budget} ({TIME_BUDGET_FRACTION:g} of T = {T:g} s at 16 MHz){hint}"
        )
    flash = estimate_table_flash(mode, n, len(configs), sum(_edges(c) for c in configs), model)
    flash += feedback_c.estimate_flash(configs)
    flash += drive_c.estimate_flash(configs, mode)
    if flash > FLASH_BUDGET_BYTES:
        raise ExportError(
            f"{len(configs)} gaits of {n} oscillators need about {flash} B of tables in flash, over the budget of "
            f"{FLASH_BUDGET_BYTES} B{hint}"
        )
    ram = estimate_ram(n, model) + feedback_c.estimate_ram(configs) + drive_c.estimate_ram(configs)
    if ram > RAM_BUDGET_BYTES:
        raise ExportError(f"network of {n} oscillators needs about {ram} B of SRAM, over the budget of {RAM_BUDGET_BYTES} B")
    return cycles, ram


def _check_servos(servos: Sequence[Servo], configs: list[CPGConfig], mode: str) -> list[Servo]:
    out = servos_mod.check_servos(servos, configs[0].n, mode == "fixed")
    for s in out:
        _c.check_identifier(s.name, "servo name")
    _c.check_unique([s.name for s in out], "servo name")
    total = sum(s.max_us for s in out)
    if total > FRAME_US - 1000:
        raise ExportError(f"the servos' longest pulses add up to {total} us, more than one 20 ms frame holds (19000 us)")
    return out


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


def _hopf_types() -> str:
    return """typedef struct {
    float mu[CPG_N];          /* squared amplitude of the limit cycle, rad^2 */
    float omega[CPG_N];       /* angular frequency, rad/s */
    float gamma;              /* convergence rate to the limit cycle, 1/(rad^2 s) */
    float wc[CPG_N][CPG_N];   /* w_ij cos(phi_ij), 1/s */
    float ws[CPG_N][CPG_N];   /* w_ij sin(phi_ij), 1/s */
} cpg_gait_t;

typedef struct {
    float x[CPG_N], y[CPG_N];
} cpg_init_t;"""


def _hopf_data(configs, names, sources) -> str:
    f = _c.float32
    gaits, inits = [], []
    for cfg, name, src in zip(configs, names, sources):
        p, s = cfg.params, cfg.init
        w, phi = np.asarray(p.w, float), np.asarray(p.phi, float)
        gaits.append(
            f"    /* {_c.comment(f'CPG_GAIT_{name.upper()}: {src}; hopf, gamma = {float(p.gamma):g}')} */\n    {{\n"
            f"        {_c.array(p.mu, f)},\n"
            f"        {_c.array(p.omega, f)},\n"
            f"        {f(p.gamma)},\n"
            f"        {_c.matrix(w * np.cos(phi), f, '            ')},\n"
            f"        {_c.matrix(w * np.sin(phi), f, '            ')}\n    }}"
        )
        inits.append(f"    /* CPG_GAIT_{name.upper()} */\n    {{ {_c.array(s.x, f)}, {_c.array(s.y, f)} }}")
    return (
        "static const cpg_gait_t cpg_gaits[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(gaits) + "\n};\n\n"
        "static const cpg_init_t cpg_inits[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(inits) + "\n};"
    )


def _matsuoka_types() -> str:
    return """typedef struct {
    float tau[CPG_N];         /* membrane time constant, s */
    float tau_a[CPG_N];       /* adaptation time constant, s */
    float beta[CPG_N];        /* adaptation gain */
    float w_inh[CPG_N];       /* mutual inhibition of the two neurons */
    float s[CPG_N];           /* tonic drive */
    float c[CPG_N][CPG_N];    /* coupling of oscillator j's neuron k into i's */
} cpg_gait_t;

typedef struct {
    float u1[CPG_N], u2[CPG_N], v1[CPG_N], v2[CPG_N];
} cpg_init_t;"""


def _matsuoka_data(configs, names, sources) -> str:
    f = _c.float32
    gaits, inits = [], []
    for cfg, name, src in zip(configs, names, sources):
        p, s = cfg.params, cfg.init
        rows = ",\n".join(f"        {_c.array(getattr(p, k), f)}" for k in ("tau", "tau_a", "beta", "w_inh", "s"))
        gaits.append(f"    /* {_c.comment(f'CPG_GAIT_{name.upper()}: {src}; matsuoka')} */\n    {{\n{rows},\n"
                     f"        {_c.matrix(p.c, f, '            ')}\n    }}")
        inits.append(f"    /* CPG_GAIT_{name.upper()} */\n    {{ " + ", ".join(_c.array(getattr(s, k), f) for k in s._fields) + " }")
    return (
        "static const cpg_gait_t cpg_gaits[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(gaits) + "\n};\n\n"
        "static const cpg_init_t cpg_inits[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(inits) + "\n};"
    )


def _kuramoto_types() -> str:
    return """typedef struct {
    float omega[CPG_N];       /* natural frequency, rad/s */
    float w[CPG_N][CPG_N];    /* coupling K_ij, 1/s */
    float phi[CPG_N][CPG_N];  /* phase bias, rad */
} cpg_gait_t;

typedef struct {
    float phi[CPG_N];
} cpg_init_t;"""


def _leaky_types() -> str:
    return """typedef struct {
    float tau[CPG_N];         /* membrane time constant, s */
    float tau_a[CPG_N];       /* adaptation time constant, s */
    float b[CPG_N];           /* adaptation gain */
    float I[CPG_N];           /* input current */
    float theta[CPG_N];       /* synaptic threshold */
    float k[CPG_N];           /* sigmoid slope */
    float gw[CPG_N][CPG_N];   /* gate_ij * w_ij: the synapse from j to i as gated */
} cpg_gait_t;

typedef struct {
    float v[CPG_N], a[CPG_N];
} cpg_init_t;"""


def _rulkov_types() -> str:
    return """typedef struct {
    float alpha[CPG_N];       /* nonlinearity of the fast map */
    float mu[CPG_N];          /* rate of the slow variable */
    float sigma[CPG_N];       /* excitation */
    float beta_e;             /* synaptic current into x */
    float sigma_e;            /* synaptic current into y */
    float g[CPG_N][CPG_N];    /* conductance of the synapse from j to i */
    float x_rp[CPG_N][CPG_N]; /* its reversal potential */
    float x_th;               /* presynaptic spike threshold */
} cpg_gait_t;

typedef struct {
    float x[CPG_N], y[CPG_N];
} cpg_init_t;"""


def _model_data(configs, names, sources) -> str:
    """Gait and init tables of a float model: each gait's vectors, scalars and matrices in
    the order of its cpg_gait_t (``_MODEL_TABLE``), each init's State fields."""
    f = _c.float32
    model = configs[0].model
    gaits, inits = [], []
    for cfg, name, src in zip(configs, names, sources):
        p, s = cfg.params, cfg.init
        items = []
        for field in _MODEL_TABLE[model]:
            v = _coupling(cfg) if field == "gw" else np.asarray(getattr(p, field), float)
            items.append(_c.matrix(v, f, "            ") if v.ndim == 2 else _c.array(v, f) if v.ndim else f(v))
        body = ",\n".join(f"        {x}" for x in items)
        gaits.append(f"    /* {_c.comment(f'CPG_GAIT_{name.upper()}: {src}; {model}')} */\n    {{\n{body}\n    }}")
        inits.append(f"    /* CPG_GAIT_{name.upper()} */\n    {{ " + ", ".join(_c.array(getattr(s, k), f) for k in s._fields) + " }")
    return (
        "static const cpg_gait_t cpg_gaits[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(gaits) + "\n};\n\n"
        "static const cpg_init_t cpg_inits[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(inits) + "\n};"
    )


_MODEL_TABLE = {"kuramoto": ("omega", "w", "phi"), "leaky": ("tau", "tau_a", "b", "I", "theta", "k", "gw"),
                "rulkov": ("alpha", "mu", "sigma", "beta_e", "sigma_e", "g", "x_rp", "x_th")}
_MODEL_TYPES = {"kuramoto": _kuramoto_types, "leaky": _leaky_types, "rulkov": _rulkov_types}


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


def _servo_types(mode: str) -> str:
    if mode == "fixed":
        angles = """    int32_t offset, lo, hi;    /* Q24 rad: q = clip(sign * theta + offset, lo, hi) */
    int32_t us_per_rad_q4;     /* us per rad, * 16 */"""
    else:
        angles = """    float offset, lo, hi;      /* rad: q = clip(sign * theta + offset, lo, hi) */
    float us_per_rad;"""
    return f"""typedef struct {{
    uint8_t osc;               /* the oscillator that drives it */
    int8_t sign;               /* robot registry: set-point to joint angle */
    int8_t dir;                /* mounting: +1 if the pulse grows with the joint angle */
    uint16_t center_us;        /* pulse at joint angle 0 (1500 + trim) */
    uint16_t min_us, max_us;   /* the servo's safe pulses */
{angles}
}} cpg_servo_t;"""


def _servo_data(servos: list[Servo], mode: str) -> str:
    if mode == "fixed":
        def nums(s: Servo) -> str:
            q24 = [_c.int_literal(round(v * 2**24), 32, True) for v in (s.offset, s.lo, s.hi)]
            return f"{', '.join(q24)}, {round(s.us_per_rad * 16)}L"
    else:
        def nums(s: Servo) -> str:
            return ", ".join(_c.float32(v) for v in (s.offset, s.lo, s.hi, s.us_per_rad))
    rows = [f"    /* CPG_SERVO_{s.name.upper()}, pin {s.pin} */ {{ {s.oscillator}, {int(s.sign)}, {s.direction}, "
            f"{s.center_us}, {s.min_us}, {s.max_us}, {nums(s)} }}" for s in servos]
    if not rows:  # C has no empty arrays; CPG_N_SERVOS = 0 never reads it
        rows = ["    { 0, 1, 1, 1500, 544, 2400, " + ("0L, 0L, 0L, 0L" if mode == "fixed" else "0.0f, 0.0f, 0.0f, 1.0f") + " }"]
    return "static const cpg_servo_t cpg_servos[CPG_N_SERVOS_ALLOC] CPG_ROM = {\n" + ",\n".join(rows) + "\n};"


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


def render(configs, names, sources, mode: str, servos: list[Servo], sha: str, robot: str | None = None,
           drive_input: drive_c.DriveInput | None = None) -> str:
    cfg0 = configs[0]
    n = cfg0.n
    T = cfg0.T
    if cfg0.model == "hopf":
        types, data = _hopf_types(), _hopf_data(configs, names, sources)
    elif cfg0.model == "matsuoka":
        types, data = _matsuoka_types(), _matsuoka_data(configs, names, sources)
    elif cfg0.model in _MODEL_TABLE:
        types, data = _MODEL_TYPES[cfg0.model](), _model_data(configs, names, sources)
    elif mode == "fixed":
        enc = fixed.encode(configs, names)
        types, data = _fixed_types(enc["shift"], len(enc["edges"]), enc["c_shifts"]), _fixed_data(configs, names, sources, enc)
    else:
        types, data = _float_types(), _float_data(configs, names, sources)
    drive_types, drive_data = drive_c.header(configs, names, mode, drive_input)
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
        model=cfg0.model,
        model_hopf=1 if cfg0.model == "hopf" else 0,
        model_matsuoka=1 if cfg0.model == "matsuoka" else 0,
        model_kuramoto=1 if cfg0.model == "kuramoto" else 0,
        model_leaky=1 if cfg0.model == "leaky" else 0,
        model_rulkov=1 if cfg0.model == "rulkov" else 0,
        n=n,
        n_gaits=len(configs),
        T_literal=_c.float32(T),
        T_us=T_us,
        joint_enum=_enum("JOINT", cfg0.joints, "oscillators, in network order"),
        gait_enum=_enum("GAIT", names, "gaits, in export order"),
        robot=_c.comment(f"robot '{robot}' (cpgjax/robots/)" if robot else "no robot: servo k is oscillator k, sign +1"),
        n_servos=len(servos),
        n_servos_alloc=max(len(servos), 1),
        servo_pins=", ".join(str(s.pin) for s in servos),
        servo_enum=_enum("SERVO", [s.name for s in servos], "servos, in CPG_SERVO_PINS order") if servos else "",
        min_us=min((s.min_us for s in servos), default=544),
        max_us=max((s.max_us for s in servos), default=2400),
        types=types + "\n\n" + _servo_types(mode) + "\n\n" + feedback_c.header_types(configs, mode) + "\n\n" + drive_types,
        servo_data=_servo_data(servos, mode),
        gait_names=gait_names,
        data=data + feedback_c.header_data(configs, names, mode) + ("\n\n" + drive_data if drive_data else ""),
    )


# --------------------------------------------------------------------------- writing


def _write_folder(out: Path, files: dict[str, str]) -> None:
    out = out.absolute()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_folder(out)  # the umask's mode, as a plain mkdir gives
    try:
        for name, text in files.items():
            with open(tmp / name, "w") as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())
        if out.exists():
            # A folder cannot be replaced in one rename unless it is empty: move the
            # old export aside first, then drop it once the new one is in place.
            old = temporary_folder(out, ".old")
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
    robot=None,
    mounting: dict | None = None,
    servos: Sequence[Servo] | None = None,
    sensors=None,
    drive_input: drive_c.DriveInput | str | None = None,
) -> ExportResult:
    """Write firmware for one or more gaits of one network into the folder ``out``.

    Args:
      configs: the gaits (same joints and T); the first one's init starts the sketch.
      out: the sketch folder; the sketch is ``out/<folder name>.ino``.
      names: C names of the gaits (default: each config's ``name``).
      sources: where each came from, for the header's comment (default: the names).
      fixed_point: integer phases and a sine table instead of float.
      robot: a :class:`cpgjax.robots.Robot` (or its registry name): one servo per
        actuator, with the simulator's sign, offset and clamp (its MJCF is read with
        MuJoCo's C library for the joint ranges). None: servo k is oscillator k, sign
        +1, pins 9, 10, 11 (no robot's conventions).
      mounting: with ``robot``, how each servo is mounted, by actuator name
        (:func:`cpgjax.export.servos.load_mounting`); default pins 9, 10, 11, ...,
        direction +1, no trim.
      servos: the servo table itself (overrides ``robot`` and ``mounting``).
      sensors: with feedback terms, where the sketch reads each sensor channel: a
        ``--sensors`` TOML path, its dict, or a list of
        :class:`cpgjax.export.feedback_c.Wiring` (default: analog pins A0, A1, ...).
      drive_input: for gaits with drive maps, where the sketch reads the drive
        (:func:`cpgjax.export.drive_c.parse_input`: ``"const"``, the gait's default
        level; ``"analog:A0"``, a potentiometer; ``"serial"``, a byte after a 'd');
        a range not given is the gaits' thresholds, lowest d_lo to highest d_hi.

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
    feedback_c.check(configs, names, mode)
    if fixed_point and configs[0].model != "phase":
        raise ExportError(f"--fixed-point exports the phase model only; model '{configs[0].model}' exports as float")
    if isinstance(drive_input, str):
        drive_input = drive_c.parse_input(drive_input)
    drive_input = drive_c.check(configs, names, fixed_point, drive_input)
    if fixed_point and drive_input is not None:
        drive_c.check_advance(configs, names)
    cycles, ram = _check_budget(configs, mode)
    if isinstance(robot, str):
        from cpgjax import robots

        robot = robots.get_robot(robot)
    if servos is None:
        if robot is not None:
            robot.check_config(configs[0])
            servos = servos_mod.robot_servos(robot, configs[0].joints, mounting)
        else:
            servos = servos_mod.plain_servos(configs[0].joints)
    servos = _check_servos(servos, configs, mode)
    wiring = feedback_c.wiring(configs, sensors, [s.pin for s in servos])
    drive_c.check_pin(drive_input, servos)  # no sensors with drive maps (drive_c.check)
    robot_name = robot.name if robot is not None else None
    sha = params_hash(configs)
    header = render(configs, names, sources, mode, servos, sha, robot_name, drive_input)
    manifest = {
        "format": FORMAT,
        "cpgjax_version": __version__,
        "mode": mode,
        "model": configs[0].model,
        "sha256": sha,
        "sketch": f"{sketch}.ino",
        "robot": robot_name,
        "servos": [servos_mod.as_dict(s) for s in servos],
        "sensors": [feedback_c.wiring_dict(w) for w in wiring],
        "estimate": {"cycles_per_step": cycles, "ram_bytes": ram},
        "drive": drive_c.as_dict(drive_input),
        "gaits": [{"name": nm, "source": src, "params": to_dict(c)} for c, nm, src in zip(configs, names, sources)],
    }
    files = {
        "cpg_gaits.h": header,
        "cpg.h": _template("cpg.h"),
        "cpg.c": _cpg_c(mode, configs[0].model),
        "cpg_servo.h": _template("cpg_servo.h"),
        "cpg_servo.c": _template("cpg_servo.c"),
        f"{sketch}.ino": Template(_template("sketch.ino")).substitute(
            version=__version__, sha256=sha, gait_list=_c.comment(", ".join(names)),
            read_sensors=feedback_c.sketch_block(wiring),
        ),
        MANIFEST: json.dumps(manifest, indent=1) + "\n",
    }
    _write_folder(out, files)
    return ExportResult(out, tuple(sorted(files)), mode, sha, cycles, ram)


def _cpg_c(mode: str, model: str) -> str:
    """The C update of the model, with (float) the servo mapping both models share."""
    if mode == "fixed":
        return _template("cpg_fixed.c")
    text = _template(_TEMPLATE[model])
    if model != "phase":  # the phase model's cpg_float.c is whole, as it was
        marker = next(line for line in text.splitlines(keepends=True) if "@CPG_FLOAT_COMMON@" in line)
        text = text.replace(marker, _template("cpg_float_common.c"))
    return text + _template("cpg_servo_us_float.c")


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
    try:
        data["servo_table"] = [servos_mod.from_dict(s) for s in data["servos"]]
    except (KeyError, TypeError):
        raise ExportError(f"{path}: malformed 'servos'") from None
    try:
        data["drive_input"] = drive_c.from_dict(data.get("drive"))
    except (KeyError, TypeError, IndexError, ValueError):
        raise ExportError(f"{path}: malformed 'drive'") from None
    return data
