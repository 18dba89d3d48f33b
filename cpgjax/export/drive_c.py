"""Drive maps in the exported firmware (cpgjax/drive.py's maps, the phase model only).

The C side evaluates every oscillator's omega, R and X from the drive when the drive
or the gait changes (``cpg_set_drive``, ``cpg_set_gait``, ``cpg_init``), into targets
in ``cpg_t`` that ``cpg_step`` reads instead of the gait table: a constant drive costs
the step nothing, and a changing one (a ramp, a potentiometer) one map evaluation per
change. The drive comes from the sketch: a constant (the gait's default level), an
analogue pin (a potentiometer, 10-bit ADC) or a serial byte, chosen at export and
mapped linearly onto a drive range (given, or the gaits' thresholds).

Float: the maps as cpgjax.drive defines them, sharp and smooth (softplus ramps and
sigmoid gates of ``width``: expf and logf), with ``1 / span`` and ``hi - lo`` from the
host. Fixed point: the drive in Q16 drive units, the ramp ``s`` in Q15 from one 32x16
product per oscillator (``(d - d_lo) << l`` times a mantissa of ``2^44 / (span << l)``),
the targets in the step's own formats; the smooth map needs exp and log and is refused.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np

from cpgjax import drive
from cpgjax.errors import ExportError
from cpgjax.export import _c, fixed

KINDS = ("const", "analog", "serial")
INPUT_MAX = {"const": 1, "analog": 1023, "serial": 255}  # the input's top value (10-bit ADC, a byte)
ANALOG_PINS = 6  # A0..A5 on every ATmega328P board (A6, A7 only on the TQFP package, analog-only)
Q_DRIVE = 16  # fixed point: drive units * 2^16
S_BITS = 15  # fixed point: the ramp s in Q15
S_SHIFT = 13  # s = mul32x16((d - d_lo) << l, m) >> S_SHIFT
MIN_SPAN_Q = 64  # fixed point: d_hi - d_lo of at least 64 / 2^16 drive units (1e-3)
_ANALOG = re.compile(r"analog:A([0-9]+)\Z")


@dataclasses.dataclass(frozen=True)
class DriveInput:
    """Where the sketch reads the drive: ``kind`` const (the gait's default level),
    analog (``pin`` 0..5 for A0..A5, 0..1023 onto ``lo``..``hi``) or serial (a byte
    0..255 after a 'd', onto ``lo``..``hi``)."""

    kind: str = "const"
    pin: int | None = None
    lo: float | None = None
    hi: float | None = None

    def __str__(self) -> str:
        return f"analog:A{self.pin}" if self.kind == "analog" else self.kind

    @property
    def input_max(self) -> int:
        return INPUT_MAX[self.kind]


def parse_input(text: str | None, drive_range: str | None = None) -> DriveInput:
    """``--drive-input`` (const, analog:A0 .. analog:A5, serial) and ``--drive-range LO,HI``.

    Raises:
      ExportError: one line naming what is wrong.
    """
    text = "const" if text is None else str(text).strip()
    m = _ANALOG.match(text)
    if m:
        pin = int(m.group(1))
        if pin >= ANALOG_PINS:
            raise ExportError(f"--drive-input {text}: the ATmega328P's analogue pins are A0..A{ANALOG_PINS - 1}")
        kind = "analog"
    elif text in ("const", "serial"):
        kind, pin = text, None
    else:
        raise ExportError(f"--drive-input must be const, analog:A0 .. analog:A{ANALOG_PINS - 1} or serial, got '{text}'")
    lo = hi = None
    if drive_range is not None:
        if kind == "const":
            raise ExportError("--drive-range maps an input onto drives: use it with --drive-input analog:A<k> or serial")
        lo, hi = _parse_range(drive_range)
    return DriveInput(kind, pin, lo, hi)


def _parse_range(text: str) -> tuple[float, float]:
    form = f"--drive-range must be LO,HI (two finite drives, LO < HI, within +-{drive.MAX_DRIVE:g}), got '{text}'"
    parts = str(text).split(",")
    if len(parts) != 2:
        raise ExportError(form)
    try:
        lo, hi = (float(p) for p in parts)
    except ValueError:
        raise ExportError(form) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi and max(abs(lo), abs(hi)) <= drive.MAX_DRIVE):
        raise ExportError(form)
    return lo, hi


def has_maps(configs) -> bool:
    """Whether the export runs drive maps: some gait's outputs change with the drive
    (constant maps export as the plain omega, R, X, as before)."""
    return any(c.model == "phase" and not drive.is_constant(c.params) for c in configs)


def check(configs, names, fixed_point: bool, inp: DriveInput | None) -> DriveInput | None:
    """The drive input of the export (None: no drive maps), with its range resolved.

    Raises:
      ExportError: an input for gaits without maps, gaits with and without maps in one
        export, the smooth map in fixed point, values the fixed-point formats cannot hold.
    """
    inp = inp or DriveInput()
    if not has_maps(configs):
        if inp.kind != "const":
            raise ExportError(f"--drive-input {inp}: these gaits have no drive maps (their outputs do not depend on a drive)")
        return None
    for cfg, name in zip(configs, names):
        if getattr(cfg.params, "feedback", None) is not None:  # each is checked on its own; together, not yet
            raise ExportError(f"gait '{name}': drive maps and feedback terms in one firmware are not exported yet")
        if cfg.params.drive is None:
            with_maps = next(nm for c, nm in zip(configs, names) if c.params.drive is not None)
            raise ExportError(f"gait '{name}' has no drive maps and gait '{with_maps}' has: export them separately, "
                              "or give it constant maps (cpgjax.drive.with_constant_maps)")
        if fixed_point:
            _check_fixed(cfg, name)
    lo = min(float(np.min(c.params.drive.d_lo)) for c in configs)
    hi = max(float(np.max(c.params.drive.d_hi)) for c in configs)
    if inp.lo is not None:
        lo, hi = inp.lo, inp.hi
    return dataclasses.replace(inp, lo=lo, hi=hi)


def _check_fixed(cfg, name: str) -> None:
    m = cfg.params.drive
    if float(m.width) > 0:
        raise ExportError(f"gait '{name}': the smooth drive map (width = {float(m.width):g}) needs exp and log per oscillator, "
                          "which the fixed-point update does not have: export it without --fixed-point")
    span = _q16(m.d_hi) - _q16(m.d_lo)
    if np.any(span < MIN_SPAN_Q):
        i = int(np.argmin(span))
        raise ExportError(f"gait '{name}': d_hi - d_lo = {float(m.d_hi[i] - m.d_lo[i]):g} of '{cfg.joints[i]}' is below "
                          f"{MIN_SPAN_Q / 2**Q_DRIVE:g} drive units, too fine for --fixed-point")
    for lo, hi, label in ((cfg.params.R, m.R_hi, "R"), (cfg.params.X, m.X_hi, "X")):
        v = np.maximum(np.abs(np.asarray(lo, float)), np.abs(np.asarray(hi, float)))
        if np.any(v > 8.0):
            raise ExportError(f"gait '{name}': {label} or drive.{label}_hi = {v.max():g} rad exceeds 8 rad for --fixed-point")


def _q16(v) -> np.ndarray:
    return np.round(np.asarray(v, float) * 2.0**Q_DRIVE).astype(np.int64)


# --------------------------------------------------------------------------- costs


# Cycles of one map evaluation per oscillator (avr-gcc 5.4 -Os, simavr: a ramp step's
# cycles less the same gait's constant-drive step, 2,150-2,480 float, 17,000 smooth float
# (two expf and two logf), 970-980 fixed point), rounded up; the gate adds the most
# expensive step (a map evaluation and a cpg_step) to the step's estimate.
COST = {"float": 2600, "float_smooth": 18000, "fixed": 1100}


def estimate_cycles(configs, mode: str) -> int:
    if not has_maps(configs):
        return 0
    smooth = any(float(c.params.drive.width) > 0 for c in configs)
    per = COST["float_smooth" if smooth and mode == "float" else mode]
    return 300 + per * configs[0].n


def estimate_ram(configs) -> int:
    """cpg_t's drive and the omega, R, X targets (4 bytes each)."""
    return 4 * (1 + 3 * configs[0].n) if has_maps(configs) else 0


def estimate_flash(configs, mode: str) -> int:
    if not has_maps(configs):
        return 0
    n = configs[0].n
    return len(configs) * ((4 * (2 + 8 * n)) if mode == "float" else (4 + 4 * 5 * n + 3 * n + 4 * n))


# --------------------------------------------------------------------------- header text


def header(configs, names, mode: str, inp: DriveInput | None) -> tuple[str, str]:
    """(defines and types, data) for cpg_gaits.h: ``CPG_DRIVE`` 0 without maps."""
    if inp is None:
        return "/* No drive maps: omega, R and X are the gait table's. */\n#define CPG_DRIVE 0\n#define CPG_DRIVE_INPUT 0", ""
    kind = KINDS.index(inp.kind)
    if mode == "fixed":
        lo_q, step_q = _input_map_fixed(inp)
        lo_lit, step_lit = _c.int_literal(lo_q, 32, True), _c.int_literal(step_q >> 8, 32, True)
        frac = f"\n#define CPG_DRIVE_STEP_FRAC {step_q & 255}U /* 1/256ths of CPG_DRIVE_STEP's unit, times v: the range's top within 1e-4 */"
    else:
        lo_lit, step_lit, frac = _c.float32(inp.lo), _c.float32((inp.hi - inp.lo) / inp.input_max), ""
    defines = f"""/* Drive maps (cpgjax/drive.py): omega, R, X of every oscillator from one drive, computed
 * when the drive or the gait changes (cpg_set_drive). The sketch's drive input: 0 constant
 * (the gait's default), 1 analogue pin CPG_DRIVE_PIN, 2 serial ('d' then a byte); an input
 * value v (0 .. CPG_DRIVE_INPUT_MAX) is the drive CPG_DRIVE_LO + v * CPG_DRIVE_STEP, range
 * {inp.lo:g} .. {inp.hi:g}. */
#define CPG_DRIVE 1
#define CPG_DRIVE_SMOOTH {int(any(float(c.params.drive.width) > 0 for c in configs))}
#define CPG_DRIVE_INPUT {kind} /* {inp} */
#define CPG_DRIVE_INPUT_CONST 0
#define CPG_DRIVE_INPUT_ANALOG 1
#define CPG_DRIVE_INPUT_SERIAL 2
#define CPG_DRIVE_PIN {'A' + str(inp.pin) if inp.kind == 'analog' else 'A0'}
#define CPG_DRIVE_INPUT_MAX {inp.input_max}U
#define CPG_DRIVE_LO {lo_lit}
#define CPG_DRIVE_STEP {step_lit}{frac}"""
    if mode == "fixed":
        return defines + "\n" + _FIXED_TYPES, _fixed_data(configs, names)
    return defines + "\n" + _FLOAT_TYPES, _float_data(configs, names)


_FLOAT_TYPES = """typedef float cpg_drive_t;
typedef struct {
    float d_default;          /* the drive cpg_init starts at (the params' drive.default) */
    float width;              /* 0: sharp map; > 0: smooth (softplus ramp, sigmoid gates), drive units */
    float d_lo[CPG_N];        /* thresholds: the gait table's omega, R, X hold at d_lo */
    float d_hi[CPG_N];
    float inv_span[CPG_N];    /* 1 / max(d_hi - d_lo, MIN_SPAN) */
    float d_omega[CPG_N];     /* omega_hi - omega, rad/s */
    float d_R[CPG_N];         /* R_hi - R, rad */
    float d_X[CPG_N];         /* X_hi - X, rad */
    float off_lo[CPG_N];      /* switched off below d_lo (1), or held (0) */
    float off_hi[CPG_N];      /* ... above d_hi */
} cpg_drive_map_t;"""

_FIXED_TYPES = """typedef int32_t cpg_drive_t;  /* drive units, Q16 */
typedef struct {
    int32_t d_default;         /* Q16: the drive cpg_init starts at */
    int32_t d_lo[CPG_N];       /* Q16 thresholds: the gait table's omega, R, X hold at d_lo */
    int32_t d_hi[CPG_N];
    int16_t s_m[CPG_N];        /* ramp s (Q15) = mul32x16((d - d_lo) << s_l, s_m) >> 13 */
    uint8_t s_l[CPG_N];
    int32_t d_omega[CPG_N];    /* omega_hi - omega, phase units per step */
    int32_t d_R[CPG_N];        /* R_hi - R, Q26 rad */
    int32_t d_X[CPG_N];        /* X_hi - X, Q26 rad */
    uint16_t keep_lo[CPG_N];   /* 1 - off_lo below d_lo, Q15 (32768: nothing off) */
    uint16_t keep_hi[CPG_N];   /* 1 - off_hi above d_hi */
} cpg_drive_map_t;"""


def _input_map_fixed(inp: DriveInput) -> tuple[int, int]:
    """Q16 low end and the Q24 drive per input unit of the fixed-point input map."""
    return int(_q16(inp.lo)), int(np.round((inp.hi - inp.lo) / inp.input_max * 2.0**24))


def input_drive(inp: DriveInput, value, mode: str) -> np.ndarray:
    """The drive (float64) the firmware's ``cpg_drive_from_input`` gives for an input
    value, with the firmware's own arithmetic (float32, or Q16 with a Q24 step)."""
    v = np.asarray(value, np.int64)
    if mode == "fixed":
        lo_q, step_q = _input_map_fixed(inp)
        return (lo_q + (step_q >> 8) * v + (((step_q & 255) * v) >> 8)) / 2.0**Q_DRIVE
    step = np.float32((inp.hi - inp.lo) / inp.input_max)
    return (np.float32(inp.lo) + step * v.astype(np.float32)).astype(np.float64)


def _float_data(configs, names) -> str:
    f = _c.float32
    rows = []
    for cfg, name in zip(configs, names):
        p, m = cfg.params, cfg.params.drive
        span = np.maximum(np.asarray(m.d_hi, float) - np.asarray(m.d_lo, float), drive.MIN_SPAN)
        vecs = [m.d_lo, m.d_hi, 1.0 / span, np.asarray(m.omega_hi, float) - p.omega, np.asarray(m.R_hi, float) - p.R,
                np.asarray(m.X_hi, float) - p.X, m.off_lo, m.off_hi]
        body = ",\n".join(f"        {_c.array(v, f)}" for v in vecs)
        rows.append(f"    /* CPG_GAIT_{name.upper()} */\n    {{\n        {f(cfg.default_drive)}, {f(m.width)},\n{body}\n    }}")
    return "static const cpg_drive_map_t cpg_drive_maps[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(rows) + "\n};"


def fixed_ramp(span_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(m, l) per oscillator: (span << l) in (2^29, 2^30], m = 2^44 / (span << l) in
    [2^14, 2^15), so s = mul32x16(delta << l, m) >> 13 = delta * 2^15 / span, rounded."""
    ms, ls = [], []
    for span in np.asarray(span_q, np.int64).tolist():
        ell = 0
        while (span << (ell + 1)) <= 1 << 30:
            ell += 1
        ms.append(min(round(2.0**44 / (span << ell)), 32767))
        ls.append(ell)
    return np.array(ms, np.int64), np.array(ls, np.int64)


def _fixed_omega(v, T) -> np.ndarray:
    """rad/s as the phase advance per step (fixed.py's omega)."""
    return np.round(T * np.asarray(v, float) * fixed.PHASE_UNIT).astype(np.int64)


def _fixed_state(v) -> np.ndarray:
    """rad in Q26 (fixed.py's R, X)."""
    return np.round(np.asarray(v, float) * 2.0**fixed.Q_STATE).astype(np.int64)


def _fixed_data(configs, names) -> str:
    def i32(v):
        return _c.int_literal(v, 32, True)

    rows = []
    for cfg, name in zip(configs, names):
        p, m, T = cfg.params, cfg.params.drive, cfg.T
        d_lo, d_hi = _q16(m.d_lo), _q16(m.d_hi)
        s_m, s_l = fixed_ramp(d_hi - d_lo)
        d_omega = _fixed_omega(m.omega_hi, T) - _fixed_omega(p.omega, T)
        d_R, d_X = _fixed_state(m.R_hi) - _fixed_state(p.R), _fixed_state(m.X_hi) - _fixed_state(p.X)
        for v, label in ((d_omega, "omega"), (d_R, "R"), (d_X, "X")):
            if np.any(np.abs(v) >= 1 << 30):
                raise ExportError(f"gait '{name}': drive.{label}_hi - {label} does not fit the fixed-point format")
        keep_lo, keep_hi = (np.round((1.0 - np.asarray(off, float)) * 2.0**S_BITS).astype(np.int64) for off in (m.off_lo, m.off_hi))
        vecs = [(d_lo, i32), (d_hi, i32), (s_m, str), (s_l, str), (d_omega, i32), (d_R, i32), (d_X, i32),
                (keep_lo, str), (keep_hi, str)]
        body = ",\n".join(f"        {_c.array(v, fmt)}" for v, fmt in vecs)
        rows.append(f"    /* CPG_GAIT_{name.upper()} */\n    {{\n        {i32(int(_q16(cfg.default_drive)))},\n{body}\n    }}")
    return "static const cpg_drive_map_t cpg_drive_maps[CPG_N_GAITS] CPG_ROM = {\n" + ",\n".join(rows) + "\n};"


def check_advance(configs, names) -> None:
    """Fixed point: a phase may advance at most half a turn per step at every drive (the
    maps interpolate between the low and high values, and the gate only shrinks them)."""
    for cfg, name in zip(configs, names):
        m = cfg.params.drive
        if m is None:
            continue
        r_max = max(float(np.max(cfg.params.R)), float(np.max(m.R_hi)), float(np.max(np.abs(cfg.init.r)))) * 1.5 + 1e-9
        omega = np.maximum(np.abs(np.asarray(cfg.params.omega, float)), np.abs(np.asarray(m.omega_hi, float)))
        advance = cfg.T * (omega + np.sum(np.abs(np.asarray(cfg.params.w)), axis=1) * r_max)
        if np.any(advance >= math.pi):
            i = int(np.argmax(advance))
            raise ExportError(f"gait '{name}': oscillator {i} can advance {advance[i]:.3g} rad in one step at some drive "
                              "(limit pi); T is too large for omega_hi and w")


# --------------------------------------------------------------------------- the check's drive ramp


def firmware_drive(values, mode: str) -> np.ndarray:
    """The drives (float64) the firmware runs at for ``values``: rounded to float32 or Q16."""
    values = np.asarray(values, float)
    if mode == "fixed":
        return _q16(values) / 2.0**Q_DRIVE
    return values.astype(np.float32).astype(np.float64)


def ramp_command(lo: float, hi: float) -> drive.Command:
    """The check's ramp over the drive range: half a span below lo for 0.5 s (saturated,
    or off), up to a span above hi at 3 s (through every threshold), held to the end."""
    span = hi - lo
    return drive.command([0.0, 0.5, 3.0], [lo - span / 2, lo - span / 2, hi + span])


def plan_literals(drives, mode: str) -> str:
    """The check plan's table of per-step drives (check_main.c's CHECK_DRIVES)."""
    v = np.asarray(drives, float)
    if mode == "fixed":
        items = [_c.int_literal(int(q), 32, True) for q in _q16(v)]
    else:
        items = [_c.float32(x) for x in v]
    lines = [", ".join(items[k : k + 8]) for k in range(0, len(items), 8)]
    return "#define CHECK_DRIVES { \\\n    " + ", \\\n    ".join(lines) + " }\n"


def check_pin(inp: DriveInput | None, servos) -> None:
    """The potentiometer's pin (A<k> is digital pin 14 + k) must not be a servo's."""
    if inp is None or inp.kind != "analog":
        return
    for s in servos:
        if s.pin == 14 + inp.pin:
            raise ExportError(f"--drive-input {inp}: pin A{inp.pin} is pin {s.pin}, which servo '{s.name}' uses")


def as_dict(inp: DriveInput | None) -> dict | None:
    """The manifest's "drive": the input and the range its values map onto (None: no maps)."""
    if inp is None:
        return None
    return {"input": str(inp), "range": [inp.lo, inp.hi], "input_max": inp.input_max}


def from_dict(data: dict | None) -> DriveInput | None:
    if data is None:
        return None
    inp = parse_input(data["input"])
    return dataclasses.replace(inp, lo=float(data["range"][0]), hi=float(data["range"][1]))
