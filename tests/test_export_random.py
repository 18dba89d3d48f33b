"""The exporter under random input: 1,000 random valid gaits (seeded) exported 50 to a
firmware, built with the host gcc (-std=c99 -Wall -Wextra -Werror -pedantic) and run
against the float64 JAX rollout within the tolerances of tests/test_export.py; fixed-point
exports that match or are refused naming the value that overflows its format; and the
seed's float firmware run for 24 simulated hours against a float64 C reference."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from cpgjax import gaits, params
from cpgjax.errors import ExportError
from cpgjax.export import export
from cpgjax.export.check import HOST_CFLAGS, firmware_check

pytestmark = pytest.mark.reliability

N_EXPORTS, N_GAITS = 20, 50  # 1,000 gaits, one host build per export
STEPS, SWITCH_STEPS = 200, 20  # per gait, and per gait of the run that switches through all 50
FLOAT_TOL = 1e-4  # rad, tests/test_export.py's host tolerance for the float firmware
FIXED_TOL = 3e-3  # rad, and for the fixed-point one


def random_gait(rng: np.random.Generator, n: int, T: float, k: int, gains=(0.5, 20.0)) -> params.CPGConfig:
    """A gait in the ranges people use: up to 2 Hz either way, couplings up to 2/s (half
    of them zero), any phase bias, amplitudes to 1 rad, offsets to 0.5 rad, gains 0.5 to
    20/s; initial phases anywhere in three turns (cpg_init wraps them)."""
    coupled = rng.random((n, n)) < 0.5
    np.fill_diagonal(coupled, False)
    p = params.CPGParams(
        omega=rng.uniform(0.2, 4 * math.pi, n) * rng.choice([-1.0, 1.0], n, p=[0.1, 0.9]),
        w=rng.uniform(-2.0, 2.0, (n, n)) * coupled,
        phi=rng.uniform(-math.pi, math.pi, (n, n)),
        R=rng.uniform(0.0, 1.0, n),
        X=rng.uniform(-0.5, 0.5, n),
        a_r=rng.uniform(*gains),
        a_x=rng.uniform(*gains),
    )
    s = params.CPGState(phi=rng.uniform(-3 * math.pi, 3 * math.pi, n), r=rng.uniform(0.0, 1.0, n), dr=rng.uniform(-2.0, 2.0, n),
                        x=rng.uniform(-0.5, 0.5, n), dx=rng.uniform(-2.0, 2.0, n))
    return params.validate(params.CPGConfig(tuple(f"j{i}" for i in range(n)), p, s, T, name=f"g{k}"))


def _export_case(i: int) -> tuple[int, float]:
    """Oscillators 1 to 4 and T = 10 or 20 ms, in turn (what the float budget allows)."""
    return 1 + i % 4, (0.01, 0.02)[(i // 4) % 2]


@pytest.mark.parametrize("i", range(N_EXPORTS))
def test_random_float_exports_match_the_jax_rollout(tmp_path, i):
    n, T = _export_case(i)
    rng = np.random.default_rng(1000 + i)
    configs = [random_gait(rng, n, T, k) for k in range(N_GAITS)]
    export(configs, tmp_path / "fw")
    r = firmware_check(tmp_path / "fw", steps=STEPS, switch_steps=SWITCH_STEPS, avr=False, sketch=False)
    assert r["n_gaits"] == N_GAITS and len(r["host_max_err_rad_per_run"]) == N_GAITS + 1
    assert r["host_max_err_rad"] < FLOAT_TOL, (n, T, int(np.argmax(r["host_max_err_rad_per_run"])))


@pytest.mark.parametrize("i", range(4))
def test_random_fixed_point_exports_that_fit_match(tmp_path, i):
    """Values inside every fixed-point format (T a < 0.5, |r|, |x| < 8 rad, a phase step
    under half a turn, gains within 4x of each other, as the gaits share one scale for
    them) export and match the float64 rollout."""
    n, T = _export_case(i)
    rng = np.random.default_rng(2000 + i)
    configs = [random_gait(rng, n, T, k, gains=(5.0, 20.0)) for k in range(N_GAITS)]
    export(configs, tmp_path / "fx", fixed_point=True)
    r = firmware_check(tmp_path / "fx", steps=STEPS, switch_steps=SWITCH_STEPS, avr=False, sketch=False)
    assert r["mode"] == "fixed"
    assert r["host_max_err_rad"] < FIXED_TOL, (n, T, int(np.argmax(r["host_max_err_rad_per_run"])))


# One value past its fixed-point format, set on a random gait: (field, value at T = 10 ms,
# or 20 ms for omega, what the refusal must name).
OVERFLOWS = [
    ("a_r", 60.0, "T * a_r"),  # T a_r = 0.6: the Euler step's constant overflows
    ("a_x", 51.0, "T * a_x"),
    ("init.r", 8.5, "init.r"),  # Q26 holds |r| < 32; R - r needs the headroom
    ("init.x", -9.0, "init.x"),
    ("init.dr", 900.0, "init.dr"),  # T dr = 9 rad per step
    ("init.dx", -1000.0, "init.dx"),
    ("omega", 160.0, "advance"),  # 3.2 rad a step at T = 20 ms: past half a turn
    ("w", 1000.0, "advance"),
    ("a_r", 0.1, "a_r = 0.1"),  # 100x below the others' gains: too few bits of the scale they share
]


@pytest.mark.parametrize("field, value, named", OVERFLOWS)
def test_fixed_point_refuses_values_that_overflow_naming_them(tmp_path, field, value, named):
    rng = np.random.default_rng(3000)
    for trial in range(25):  # 25 random gaits, the bad one hidden among good ones
        configs = [random_gait(rng, 3, 0.02 if field == "omega" else 0.01, k, gains=(10.0, 20.0)) for k in range(5)]
        bad = rng.integers(5)
        cfg = configs[bad]
        if field.startswith("init."):
            key = field[5:]
            arr = np.array(getattr(cfg.init, key))
            arr[rng.integers(3)] = value
            configs[bad] = params.validate(cfg.replace(init=cfg.init._replace(**{key: arr})))
        elif field == "w":
            w = np.array(cfg.params.w)
            w[0, 1] = value
            configs[bad] = cfg.with_params(w=w)
        elif field == "omega":
            omega = np.array(cfg.params.omega)
            omega[rng.integers(3)] = value
            configs[bad] = cfg.with_params(omega=omega)
        else:
            configs[bad] = cfg.with_params(**{field: value})
        out = tmp_path / f"fx{trial}"
        with pytest.raises(ExportError) as err:
            export(configs, out, fixed_point=True)
        message = str(err.value)
        assert f"gait 'g{bad}'" in message and named in message, message
        assert "\n" not in message
        assert not out.exists()
        export(configs, tmp_path / f"fl{trial}")  # the same gaits fit the float firmware


# --------------------------------------------------------------------------- 24 hours

DAY_STEPS = 8_640_000  # 24 h at T = 0.01 s


def _c_doubles(values) -> str:
    return "{" + ", ".join(f"{v:.17g}" for v in np.asarray(values, float).ravel()) + "}"


def test_float_firmware_keeps_phase_differences_for_24_hours(tmp_path):
    """Each of the seed's five gaits on the exported float firmware, 8.64 M steps of
    10 ms on the host, against the same Euler update in C doubles on the params file's
    float64 values. The firmware wraps phases into [-pi, pi) (an unwrapped float phase
    would reach 5e5 rad and resolve only 0.03 rad); its float32 rounding then only moves
    the common phase, which the couplings do not restore, while phase differences sit
    on the network's attractor: they must stay within 1e-3 rad of the reference at every
    step. The double reference is checked against the float64 JAX rollout first."""
    import jax

    from cpgjax import network

    configs = [gaits.hexapod_gait(g) for g in gaits.GAITS]
    export(configs, tmp_path / "fw")
    n = configs[0].n
    tables = []
    for c in configs:
        p, s = c.params, c.init
        tables.append("{" + ", ".join(_c_doubles(v) for v in (p.omega, p.w, p.phi, p.R, p.X, [p.a_r], [p.a_x], s.phi, s.r, s.dr, s.x, s.dx)) + "}")
    (tmp_path / "day.c").write_text(f"""
#include "cpg.h"
#include <math.h>
#include <stdio.h>
#define N {n}
typedef struct {{ double omega[N], w[N * N], bias[N * N], R[N], X[N], a_r[1], a_x[1], phi[N], r[N], dr[N], x[N], dx[N]; }} ref_t;
static const ref_t gaits[] = {{ {", ".join(tables)} }};
#define REF_PI 3.14159265358979323846
static double wrap(double a) {{ return a - 2 * REF_PI * floor((a + REF_PI) / (2 * REF_PI)); }}
static void ref_step(const ref_t *g, double T, double *phi, double *r, double *dr, double *x, double *dx) {{
    double np_[N]; int i, j;
    for (i = 0; i < N; i++) {{
        double d = g->omega[i];
        for (j = 0; j < N; j++) d += g->w[i * N + j] * r[j] * sin(phi[j] - phi[i] - g->bias[i * N + j]);
        np_[i] = phi[i] + T * d;
    }}
    for (i = 0; i < N; i++) {{
        double ar = g->a_r[0], ax = g->a_x[0];
        double rdd = ar * (ar / 4 * (g->R[i] - r[i]) - dr[i]), xdd = ax * (ax / 4 * (g->X[i] - x[i]) - dx[i]);
        r[i] += T * dr[i]; dr[i] += T * rdd; x[i] += T * dx[i]; dx[i] += T * xdd;
        phi[i] = wrap(np_[i]);
    }}
}}
int main(void) {{
    const double T = {configs[0].T!r};
    unsigned g; long k; int i;
    for (g = 0; g < sizeof gaits / sizeof gaits[0]; g++) {{
        cpg_t c; double phi[N], r[N], dr[N], x[N], dx[N], err = 0, max_phi = 0;
        cpg_init(&c, (uint8_t)g);
        for (i = 0; i < N; i++) {{ phi[i] = gaits[g].phi[i]; r[i] = gaits[g].r[i]; dr[i] = gaits[g].dr[i]; x[i] = gaits[g].x[i]; dx[i] = gaits[g].dx[i]; }}
        for (k = 1; k <= {DAY_STEPS}L; k++) {{
            cpg_step(&c);
            ref_step(&gaits[g], T, phi, r, dr, x, dx);
            if (k == 2000) {{ for (i = 0; i < N; i++) printf("%.17g ", x[i] + r[i] * sin(phi[i])); printf("\\n"); }}
            for (i = 0; i < N; i++) {{
                double e = fabs(wrap(((double)c.phi[i] - (double)c.phi[0]) - (phi[i] - phi[0])));
                if (e > err) err = e;
                if (fabs((double)c.phi[i]) > max_phi) max_phi = fabs((double)c.phi[i]);
            }}
        }}
        printf("%.9g %.9g\\n", err, max_phi);
    }}
    return 0;
}}
""")
    exe = tmp_path / "day"
    subprocess.run(["gcc", *HOST_CFLAGS, "-I", str(tmp_path / "fw"), str(tmp_path / "day.c"), str(tmp_path / "fw" / "cpg.c"),
                    "-lm", "-o", str(exe)], check=True)
    lines = subprocess.run([str(exe)], check=True, capture_output=True, text=True, timeout=300).stdout.splitlines()
    assert len(lines) == 2 * len(configs)
    with jax.enable_x64(True):
        for c, line in zip(configs, lines[0::2]):
            ref = np.asarray(network.rollout(c.params, c.init, c.T, 2000).theta[-1])
            np.testing.assert_allclose(np.array(line.split(), float), ref, rtol=0, atol=1e-9)
    for name, line in zip(gaits.GAITS, lines[1::2]):
        err, max_phi = map(float, line.split())
        print(f"{name}: max phase-difference error {err:.3g} rad, max |phi| {max_phi:.9g} rad")  # shown with pytest -s
        assert max_phi <= math.pi + 1e-6, name
        assert err < 1e-3, f"{name}: phase differences {err:.3g} rad from the float64 reference after 24 h"
