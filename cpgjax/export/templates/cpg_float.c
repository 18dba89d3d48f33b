/* cpgjax CPG update, float (32-bit) state. Copied by `cpgjax export` as cpg.c. */
#define CPG_GAITS_DATA
#include "cpg.h"

#include <math.h>
#ifndef __AVR__
#include <string.h>
#endif

#define CPG_PI_F 3.14159265358979323846f
#define CPG_TWO_PI_F 6.28318530717958647692f

static float rom_float(const float *p)
{
    return CPG_ROM_FLOAT(p);
}

/* The bits of a float in the tables: testing them for zero is an integer compare,
 * where a float compare is a libgcc call of about 60 cycles. */
static uint32_t rom_bits(const float *p)
{
#ifdef __AVR__
    return pgm_read_dword(p);
#else
    uint32_t u;
    memcpy(&u, p, sizeof u);
    return u;
#endif
}

/* One subtraction of 2*pi per wrap is exact (Sterbenz: the phase is within a factor
 * two of 2*pi), so wrapping adds no rounding. float(2*pi) is 1.7e-7 rad above 2*pi;
 * every oscillator of a locked network wraps equally often, so phase differences
 * keep their values and only the common phase drifts, by 1.7e-7 rad a cycle. */
static float wrap_phase(float phi)
{
    if (phi >= CPG_PI_F)
        return phi - CPG_TWO_PI_F;
    if (phi < -CPG_PI_F)
        return phi + CPG_TWO_PI_F;
    return phi;
}

#if CPG_DRIVE
/* ---- Drive maps (cpgjax/drive.py): omega, R, X of every oscillator from the drive d,
 *   q(d) = g(d) (q + (q_hi - q) s(d)),  s: the ramp from d_lo to d_hi,  g: the gate,
 * evaluated into cpg_t when the drive or the gait changes, not in every step: a
 * constant drive then costs the step nothing (it reads the targets instead of the
 * table), and a changing one (a ramp, a potentiometer) one evaluation per change. */
#if CPG_DRIVE_SMOOTH
/* One threshold of the smooth map, x = d - threshold: w softplus(x / w) (the ramp's
 * part) and sigmoid(-x / w) or sigmoid(x / w) (the gate's), from one expf and one logf
 * (softplus' = sigmoid: they share e = exp(-|x| / w)). Beyond 16 widths e < 1.2e-7 and
 * is dropped: the ramp and gate move by less than that, below float32's resolution of
 * the targets. */
static float drive_edge(float x, float w, float *sig_neg, float *sig_pos)
{
    const float z = x / w;
    float e, inv;
    if (z > 16.0f || z < -16.0f) {
        *sig_pos = z > 0.0f ? 1.0f : 0.0f;
        *sig_neg = 1.0f - *sig_pos;
        return z > 0.0f ? x : 0.0f;
    }
    e = expf(z > 0.0f ? -z : z);
    inv = 1.0f / (1.0f + e);
    *sig_pos = z > 0.0f ? inv : e * inv;
    *sig_neg = z > 0.0f ? e * inv : inv;
    return (x > 0.0f ? x : 0.0f) + w * logf(1.0f + e);
}
#endif

static void drive_targets(cpg_t *c)
{
    const cpg_gait_t *g = &cpg_gaits[c->gait];
    const cpg_drive_map_t *m = &cpg_drive_maps[c->gait];
    const float d = c->drive;
    uint8_t i;
#if CPG_DRIVE_SMOOTH
    const float w = rom_float(&m->width);
#endif
    for (i = 0; i < CPG_N; i++) {
        const float lo = rom_float(&m->d_lo[i]), hi = rom_float(&m->d_hi[i]);
        const float off_lo = rom_float(&m->off_lo[i]), off_hi = rom_float(&m->off_hi[i]);
        float s, gate = 1.0f;
#if CPG_DRIVE_SMOOTH
        if (w > 0.0f) {
            float below, above, unused;
            const float sp_lo = drive_edge(d - lo, w, &below, &unused);
            const float sp_hi = drive_edge(d - hi, w, &unused, &above);
            s = (sp_lo - sp_hi) * rom_float(&m->inv_span[i]);
            gate = (1.0f - off_lo * below) * (1.0f - off_hi * above);
        } else
#endif
        {
            s = (d - lo) * rom_float(&m->inv_span[i]);
            if (s < 0.0f)
                s = 0.0f;
            if (s > 1.0f)
                s = 1.0f;
            if (d < lo)
                gate = 1.0f - off_lo;
            else if (d > hi)
                gate = 1.0f - off_hi;
        }
        c->drive_omega[i] = gate * (rom_float(&g->omega[i]) + rom_float(&m->d_omega[i]) * s);
        c->drive_R[i] = gate * (rom_float(&g->R[i]) + rom_float(&m->d_R[i]) * s);
        c->drive_X[i] = gate * (rom_float(&g->X[i]) + rom_float(&m->d_X[i]) * s);
    }
}

void cpg_set_drive(cpg_t *c, cpg_drive_t d)
{
    if (d == c->drive)
        return;
    c->drive = d;
    drive_targets(c);
}

cpg_drive_t cpg_drive_from_input(uint16_t v)
{
    if (v > CPG_DRIVE_INPUT_MAX)
        v = CPG_DRIVE_INPUT_MAX;
    return CPG_DRIVE_LO + CPG_DRIVE_STEP * (float)v;
}

/* cpg_init starts at the gait's default drive; cpg_set_gait keeps the drive. */
#define DRIVE_ON_INIT(c) ((c)->drive = rom_float(&cpg_drive_maps[(c)->gait].d_default), drive_targets(c))
#define DRIVE_ON_GAIT(c) drive_targets(c)
#define TARGET_OMEGA(c, g, i) ((c)->drive_omega[i])
#define TARGET_R(c, g, i) ((c)->drive_R[i])
#define TARGET_X(c, g, i) ((c)->drive_X[i])
#else
#define DRIVE_ON_INIT(c) ((void)0)
#define DRIVE_ON_GAIT(c) ((void)0)
#define TARGET_OMEGA(c, g, i) rom_float(&(g)->omega[i])
#define TARGET_R(c, g, i) rom_float(&(g)->R[i])
#define TARGET_X(c, g, i) rom_float(&(g)->X[i])
#endif

static void update_output(cpg_t *c)
{
    uint8_t i;
    for (i = 0; i < CPG_N; i++)
        c->theta[i] = c->x[i] + c->r[i] * sinf(c->phi[i]);
}

void cpg_init(cpg_t *c, uint8_t gait)
{
    const cpg_init_t *s = &cpg_inits[gait];
    uint8_t i;
    for (i = 0; i < CPG_N; i++) {
        c->phi[i] = wrap_phase(rom_float(&s->phi[i]));
        c->r[i] = rom_float(&s->r[i]);
        c->dr[i] = rom_float(&s->dr[i]);
        c->x[i] = rom_float(&s->x[i]);
        c->dx[i] = rom_float(&s->dx[i]);
    }
    c->gait = gait;
    DRIVE_ON_INIT(c);
    update_output(c);
}

void cpg_set_gait(cpg_t *c, uint8_t gait)
{
    if (gait < CPG_N_GAITS) {
        c->gait = gait;
        DRIVE_ON_GAIT(c);
    }
}

#if CPG_N_FEEDBACK
/* Feedback (cpgjax.feedback.increment): the rates the running gait's terms add this
 * step, from the old state and c->sensor, each term's reading the signed sum of its
 * channels and s = gain * reading. Static scratch, as new_phi below. */
static float fb_phi[CPG_N], fb_ddr[CPG_N], fb_ddx[CPG_N];

static void cpg_feedback(const cpg_t *c, float ar, float ax)
{
    const uint8_t end = CPG_ROM_BYTE(&cpg_fb_row[c->gait + 1]);
    uint8_t i, k;
    for (i = 0; i < CPG_N; i++)
        fb_phi[i] = fb_ddr[i] = fb_ddx[i] = 0.0f;
    for (k = CPG_ROM_BYTE(&cpg_fb_row[c->gait]); k < end; k++) {
        const cpg_fb_term_t *t = &cpg_fb_terms[k];
        const uint8_t term = CPG_ROM_BYTE(&t->term);
        const float s = cpg_fb_input(t, c->sensor);
        i = CPG_ROM_BYTE(&t->target);
        if (term == CPG_FB_TEGOTAE)
            fb_phi[i] += s * cosf(c->phi[i]);
        else if (term == CPG_FB_FREQUENCY)
            fb_phi[i] += s;
        else if (term == CPG_FB_AMPLITUDE)
            fb_ddr[i] += ar * ar / 4 * s;
        else
            fb_ddx[i] += ax * ax / 4 * s;
    }
}
/* The ODE's rate plus the feedback's (open loop: the rate alone, the same code as before). */
#define CPG_FB_DDR(v, i) ((v) + fb_ddr[i])
#define CPG_FB_DDX(v, i) ((v) + fb_ddx[i])
#define CPG_FB_MOVES_X(i) (fb_ddx[i] != 0.0f)
#else
#define CPG_FB_DDR(v, i) (v)
#define CPG_FB_DDX(v, i) (v)
#define CPG_FB_MOVES_X(i) 0
#endif

/* Scratch for the new phases. Static rather than on the stack: a frame over 63
 * bytes makes avr-gcc address every local with extra pointer arithmetic. */
static float new_phi[CPG_N];

void cpg_step(cpg_t *c)
{
    const cpg_gait_t *g = &cpg_gaits[c->gait];
    const float T = CPG_T;
    const float ar = rom_float(&g->a_r);
    const float ax = rom_float(&g->a_x);
    uint8_t i, j;

#if CPG_N_FEEDBACK
    cpg_feedback(c, ar, ax);
#endif
    /* The seed's listing computes new_* arrays from the old state, then copies.
     * Only the phase sum reads other oscillators, so: all new phases first, then
     * r, dr, x, dx in place from their own old values -- the same operations on
     * the same operands, so the same bits, with one scratch array instead of five. */
    for (i = 0; i < CPG_N; i++) {
        float phi_d = TARGET_OMEGA(c, g, i);
        for (j = 0; j < CPG_N; j++) {
            /* A zero weight (+0 or -0) adds exactly zero to the sum; skipping its
             * sinf saves about 1,800 AVR cycles and changes no bit of the result. */
            if ((rom_bits(&g->w[i][j]) << 1) != 0)
                phi_d += rom_float(&g->w[i][j]) * c->r[j] * sinf(c->phi[j] - c->phi[i] - rom_float(&g->phi[i][j]));
        }
#if CPG_N_FEEDBACK
        phi_d += fb_phi[i];
#endif
        new_phi[i] = c->phi[i] + T * phi_d;
    }

    for (i = 0; i < CPG_N; i++) {
        const float r = c->r[i], dr = c->dr[i], x = c->x[i], dx = c->dx[i];
        const float X = TARGET_X(c, g, i);
        const float r_dd = ar * ((ar / 4) * (TARGET_R(c, g, i) - r) - dr);
        c->dr[i] = dr + T * CPG_FB_DDR(r_dd, i);
        c->r[i] = r + T * dr;
        /* At rest on its target the offset's step is exactly zero (the seed's
         * robot never moves X), so skip its nine float operations. */
        if (!(dx == 0.0f && x == X) || CPG_FB_MOVES_X(i)) {
            const float x_dd = ax * ((ax / 4) * (X - x) - dx);
            c->dx[i] = dx + T * CPG_FB_DDX(x_dd, i);
            c->x[i] = x + T * dx;
        }
        c->phi[i] = wrap_phase(new_phi[i]);
    }
    update_output(c);
}

