/* cpgjax CPG update, fixed point (no float in the step). Copied by
 * `cpgjax export --fixed-point` as cpg.c; formats in cpgjax/export/fixed.py.
 * avr-gcc's int is 16 bits, so every product names its 32-bit type. */
#define CPG_GAITS_DATA
#include "cpg.h"

#if defined(__GNUC__)
#define CPG_INLINE static inline __attribute__((always_inline))
#else
#define CPG_INLINE static inline
#endif

/* (a * b) / 2^16, rounded to nearest (ties up). */
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
/* avr-gcc 5.4 spills registers around its 16x16 helpers (about 100 cycles for
 * this product in C); eight MULs of the unsigned bytes and two sign corrections
 * take about 60. The host builds the portable form below, and firmware-check
 * compares the two bit for bit. */
CPG_INLINE int32_t mul32x16(int32_t a, int16_t b)
{
    int32_t r;
    uint8_t p1, z;
    __asm__(
        "clr %[z]\n\t"
        "mul %A[a], %A[b]\n\t"
        "mov %[p1], r1\n\t"
        "clr %A[r]\n\t"
        "clr %B[r]\n\t"
        "clr %C[r]\n\t"
        "clr %D[r]\n\t"
        "mul %B[a], %A[b]\n\t"
        "add %[p1], r0\n\t"
        "adc %A[r], r1\n\t"
        "adc %B[r], %[z]\n\t"
        "mul %A[a], %B[b]\n\t"
        "add %[p1], r0\n\t"
        "adc %A[r], r1\n\t"
        "adc %B[r], %[z]\n\t"
        "mul %C[a], %A[b]\n\t"
        "add %A[r], r0\n\t"
        "adc %B[r], r1\n\t"
        "adc %C[r], %[z]\n\t"
        "mul %B[a], %B[b]\n\t"
        "add %A[r], r0\n\t"
        "adc %B[r], r1\n\t"
        "adc %C[r], %[z]\n\t"
        "mul %D[a], %A[b]\n\t"
        "add %B[r], r0\n\t"
        "adc %C[r], r1\n\t"
        "adc %D[r], %[z]\n\t"
        "mul %C[a], %B[b]\n\t"
        "add %B[r], r0\n\t"
        "adc %C[r], r1\n\t"
        "adc %D[r], %[z]\n\t"
        "mul %D[a], %B[b]\n\t"
        "add %C[r], r0\n\t"
        "adc %D[r], r1\n\t"
        /* + 2^15: the carry out of p1 + 0x80 is the top bit of p1 */
        "lsl %[p1]\n\t"
        "adc %A[r], %[z]\n\t"
        "adc %B[r], %[z]\n\t"
        "adc %C[r], %[z]\n\t"
        "adc %D[r], %[z]\n\t"
        /* signed = unsigned - [a < 0] b 2^32 - [b < 0] a 2^16 */
        "sbrs %D[a], 7\n\t"
        "rjmp 1f\n\t"
        "sub %C[r], %A[b]\n\t"
        "sbc %D[r], %B[b]\n\t"
        "1:\n\t"
        "sbrs %B[b], 7\n\t"
        "rjmp 2f\n\t"
        "sub %A[r], %A[a]\n\t"
        "sbc %B[r], %B[a]\n\t"
        "sbc %C[r], %C[a]\n\t"
        "sbc %D[r], %D[a]\n\t"
        "2:\n\t"
        "clr r1"
        : [r] "=&r"(r), [p1] "=&r"(p1), [z] "=&r"(z)
        : [a] "r"(a), [b] "r"(b));
    return r;
}
#else
CPG_INLINE int32_t mul32x16(int32_t a, int16_t b)
{
    const int32_t hi = (int32_t)(int16_t)(a >> 16) * b;
    const int32_t lo = (int32_t)(uint16_t)a * b;
    return hi + ((lo + 0x8000L) >> 16);
}
#endif

/* a * c for a constant c = m * 2^-(16 + s), rounded. */
#define MUL_CONST(a, m, s) ((s) ? (mul32x16((a), (m)) + ((int32_t)1 << ((s) ? (s) - 1 : 0))) >> (s) : mul32x16((a), (m)))

/* sin of a phase (2^32 per turn), Q15, from the table with linear interpolation. */
CPG_INLINE int16_t sin_q15(uint32_t phase)
{
    const uint8_t idx = (uint8_t)(phase >> 24);
    const uint16_t frac = (uint16_t)(phase >> 8);
    const int16_t a = (int16_t)CPG_ROM_WORD(&cpg_sin_q15[idx]);
    const int16_t d = (int16_t)((int16_t)CPG_ROM_WORD(&cpg_sin_q15[idx + 1]) - a);
    return (int16_t)(a + (int16_t)mul32x16((int32_t)frac, d));
}

#if CPG_K_SHIFT >= 0
#define CPG_K_SCALE(t) ((t) * ((int32_t)1 << CPG_K_SHIFT))
#else
#define CPG_K_SCALE(t) ((t) >> (-CPG_K_SHIFT))
#endif

#if CPG_DRIVE
/* ---- Drive maps (cpgjax/drive.py, the sharp map): omega, R, X of every oscillator
 * from the drive d (Q16), evaluated into cpg_t when the drive or the gait changes, not
 * in every step (a constant drive costs the step nothing). Integer only, so host and
 * AVR agree to the bit: the ramp s in Q15 from one product, each target the low value
 * plus s times the rise, then the gate (1 - off) where the drive is past a threshold. */
static int32_t drive_target(int32_t lo, int32_t rise, uint8_t full, int16_t s, uint16_t keep)
{
    int32_t q = lo + (full ? rise : s ? mul32x16(rise * 2, s) : 0);
    if (keep != 32768U)
        q = mul32x16(q, (int16_t)keep) * 2;
    return q;
}

static void drive_targets(cpg_t *c)
{
    const cpg_gait_t *g = &cpg_gaits[c->gait];
    const cpg_drive_map_t *m = &cpg_drive_maps[c->gait];
    const int32_t d = c->drive;
    uint8_t i;
    for (i = 0; i < CPG_N; i++) {
        const int32_t lo = (int32_t)CPG_ROM_DWORD(&m->d_lo[i]), hi = (int32_t)CPG_ROM_DWORD(&m->d_hi[i]);
        int16_t s = 0;
        uint8_t full = 0;
        uint16_t keep = 32768U;
        if (d < lo) {
            keep = (uint16_t)CPG_ROM_WORD(&m->keep_lo[i]);
        } else if (d >= hi) {
            full = 1; /* the whole rise, exactly */
            if (d > hi)
                keep = (uint16_t)CPG_ROM_WORD(&m->keep_hi[i]);
        } else if (d > lo) {
            const int32_t t = mul32x16((d - lo) << CPG_ROM_BYTE(&m->s_l[i]), (int16_t)CPG_ROM_WORD(&m->s_m[i]));
            const int32_t s32 = (t + 4096) >> 13;
            s = (int16_t)(s32 > 32767 ? 32767 : s32);
        }
        c->drive_omega[i] = drive_target((int32_t)CPG_ROM_DWORD(&g->omega[i]), (int32_t)CPG_ROM_DWORD(&m->d_omega[i]), full, s, keep);
        c->drive_R[i] = drive_target((int32_t)CPG_ROM_DWORD(&g->R[i]), (int32_t)CPG_ROM_DWORD(&m->d_R[i]), full, s, keep);
        c->drive_X[i] = drive_target((int32_t)CPG_ROM_DWORD(&g->X[i]), (int32_t)CPG_ROM_DWORD(&m->d_X[i]), full, s, keep);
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
    return CPG_DRIVE_LO + CPG_DRIVE_STEP * (int32_t)v + (int32_t)((CPG_DRIVE_STEP_FRAC * (uint32_t)v) >> 8);
}

/* cpg_init starts at the gait's default drive; cpg_set_gait keeps the drive. */
#define DRIVE_ON_INIT(c) ((c)->drive = (int32_t)CPG_ROM_DWORD(&cpg_drive_maps[(c)->gait].d_default), drive_targets(c))
#define DRIVE_ON_GAIT(c) drive_targets(c)
#define TARGET_OMEGA(c, g, i) ((c)->drive_omega[i])
#define TARGET_R(c, g, i) ((c)->drive_R[i])
#define TARGET_X(c, g, i) ((c)->drive_X[i])
#else
#define DRIVE_ON_INIT(c) ((void)0)
#define DRIVE_ON_GAIT(c) ((void)0)
#define TARGET_OMEGA(c, g, i) ((int32_t)CPG_ROM_DWORD(&(g)->omega[i]))
#define TARGET_R(c, g, i) ((int32_t)CPG_ROM_DWORD(&(g)->R[i]))
#define TARGET_X(c, g, i) ((int32_t)CPG_ROM_DWORD(&(g)->X[i]))
#endif

static void update_output(cpg_t *c)
{
    uint8_t i;
    for (i = 0; i < CPG_N; i++)
        c->theta[i] = (c->x[i] >> 2) + (mul32x16(c->r[i], sin_q15(c->phi[i])) >> 1);
}

void cpg_init(cpg_t *c, uint8_t gait)
{
    const cpg_init_t *s = &cpg_inits[gait];
    uint8_t i;
    for (i = 0; i < CPG_N; i++) {
        c->phi[i] = CPG_ROM_DWORD(&s->phi[i]);
        c->r[i] = (int32_t)CPG_ROM_DWORD(&s->r[i]);
        c->dr[i] = (int32_t)CPG_ROM_DWORD(&s->dr[i]);
        c->x[i] = (int32_t)CPG_ROM_DWORD(&s->x[i]);
        c->dx[i] = (int32_t)CPG_ROM_DWORD(&s->dx[i]);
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
/* Feedback (cpgjax.feedback.increment) in the step's own units: each term's reading
 * (float: the sensors come as floats) times its k, which the exporter made gain x the
 * state units per step per unit of rate (T 2^32 / 2 pi for the phase, (T a)^2 / 4 2^26
 * for dr, dx), then rounded to an integer change of this step. Clamped to a quarter
 * turn (2^30) so the conversion cannot overflow. Float here only: a few operations
 * per term; the update itself stays integer. */
static int32_t fb_adv[CPG_N], fb_dr[CPG_N], fb_dx[CPG_N];

static int32_t fb_round(float v)
{
    if (v > 1073741824.0f)
        v = 1073741824.0f;
    if (v < -1073741824.0f)
        v = -1073741824.0f;
    return (int32_t)(v < 0.0f ? v - 0.5f : v + 0.5f);
}

static void cpg_feedback(const cpg_t *c)
{
    const uint8_t end = CPG_ROM_BYTE(&cpg_fb_row[c->gait + 1]);
    uint8_t i, k;
    for (i = 0; i < CPG_N; i++)
        fb_adv[i] = fb_dr[i] = fb_dx[i] = 0;
    for (k = CPG_ROM_BYTE(&cpg_fb_row[c->gait]); k < end; k++) {
        const cpg_fb_term_t *t = &cpg_fb_terms[k];
        const uint8_t term = CPG_ROM_BYTE(&t->term);
        const float s = cpg_fb_input(t, c->sensor);
        i = CPG_ROM_BYTE(&t->target);
        if (term == CPG_FB_TEGOTAE) /* cos(phi) = sin(phi + a quarter turn), Q15 */
            fb_adv[i] += fb_round(s * (float)sin_q15(c->phi[i] + 0x40000000UL) * (1.0f / 32768.0f));
        else if (term == CPG_FB_FREQUENCY)
            fb_adv[i] += fb_round(s);
        else if (term == CPG_FB_AMPLITUDE)
            fb_dr[i] += fb_round(s);
        else
            fb_dx[i] += fb_round(s);
    }
}
#define CPG_FB_ADV(i) (fb_adv[i])
#define CPG_FB_DR(i) (fb_dr[i])
#define CPG_FB_DX(i) (fb_dx[i])
#else
/* Open loop: integer zeros, which the compiler drops. */
#define CPG_FB_ADV(i) 0
#define CPG_FB_DR(i) 0
#define CPG_FB_DX(i) 0
#endif

/* Scratch for the new phases. Static rather than on the stack: a frame over 63
 * bytes makes avr-gcc address every local with extra pointer arithmetic. */
static uint32_t new_phi[CPG_N];

void cpg_step(cpg_t *c)
{
    const cpg_gait_t *g = &cpg_gaits[c->gait];
    uint8_t i;
    const cpg_edge_t *ed = &cpg_edges[CPG_ROM_WORD(&g->row[0])];

#if CPG_N_FEEDBACK
    cpg_feedback(c);
#endif

    /* Every phase advances from the old phases and amplitudes: all new phases
     * first, then r, dr, x, dx in place, each of which reads only its own old
     * values -- the seed's new_* update with one scratch array instead of five. */
    for (i = 0; i < CPG_N; i++) {
        int32_t adv = TARGET_OMEGA(c, g, i);
        const uint32_t phi_i = c->phi[i];
        const cpg_edge_t *const end = &cpg_edges[CPG_ROM_WORD(&g->row[i + 1])];
        for (; ed < end; ed++) {
            const uint8_t j = CPG_ROM_BYTE(&ed->j);
            const uint32_t d = c->phi[j] - phi_i - CPG_ROM_DWORD(&ed->phi);
            /* k * sin first, rounded to 16 bits ((2k s) / 2^16 = k s / 2^15): its
             * error is below 2^-15 of k, where a 16-bit r would lose 2^-13 of r. */
            const int16_t ks = (int16_t)mul32x16((int32_t)(int16_t)CPG_ROM_WORD(&ed->k) * 2, sin_q15(d));
            adv += CPG_K_SCALE(mul32x16(c->r[j], ks));
        }
        new_phi[i] = phi_i + (uint32_t)(adv + CPG_FB_ADV(i));
    }

    {
        const int16_t r_c1 = (int16_t)CPG_ROM_WORD(&g->r_c1), r_c2 = (int16_t)CPG_ROM_WORD(&g->r_c2);
        const int16_t x_c1 = (int16_t)CPG_ROM_WORD(&g->x_c1), x_c2 = (int16_t)CPG_ROM_WORD(&g->x_c2);
        for (i = 0; i < CPG_N; i++) {
            const int32_t r = c->r[i], dr = c->dr[i], x = c->x[i], dx = c->dx[i];
            const int32_t X = TARGET_X(c, g, i);
            c->dr[i] = dr + MUL_CONST(TARGET_R(c, g, i) - r, r_c1, CPG_R_C1_S) - MUL_CONST(dr, r_c2, CPG_R_C2_S) + CPG_FB_DR(i);
            c->r[i] = r + dr;
            /* At rest on its target the offset's step is exactly zero. */
            if (dx != 0 || x != X || CPG_FB_DX(i) != 0) {
                c->dx[i] = dx + MUL_CONST(X - x, x_c1, CPG_X_C1_S) - MUL_CONST(dx, x_c2, CPG_X_C2_S) + CPG_FB_DX(i);
                c->x[i] = x + dx;
            }
            c->phi[i] = new_phi[i];
            c->theta[i] = (c->x[i] >> 2) + (mul32x16(c->r[i], sin_q15(c->phi[i])) >> 1);
        }
    }
}

uint16_t cpg_servo_us(const cpg_t *c, uint8_t k)
{
    const cpg_servo_t *s = &cpg_servos[k];
    const int32_t lo = (int32_t)CPG_ROM_DWORD(&s->lo), hi = (int32_t)CPG_ROM_DWORD(&s->hi);
    const int32_t min_us = (int32_t)CPG_ROM_WORD(&s->min_us), max_us = (int32_t)CPG_ROM_WORD(&s->max_us);
    /* The joint angle the simulator would command (cpgjax.sim.controls), Q24 rad ... */
    const int32_t theta = c->theta[CPG_ROM_BYTE(&s->osc)];
    int32_t q = ((int8_t)CPG_ROM_BYTE(&s->sign) < 0 ? -theta : theta) + (int32_t)CPG_ROM_DWORD(&s->offset);
    int32_t us;
    if (q < lo)
        q = lo;
    if (q > hi)
        q = hi;
    /* ... and the pulse that puts this servo there. q Q24 -> Q12 keeps the product in
     * 32 bits (|q| < 8 rad, checked at export). */
    us = ((q >> 12) * (int32_t)CPG_ROM_DWORD(&s->us_per_rad_q4) + 0x8000L) >> 16;
    us = (int32_t)CPG_ROM_WORD(&s->center_us) + ((int8_t)CPG_ROM_BYTE(&s->dir) < 0 ? -us : us);
    if (us < min_us)
        us = min_us;
    if (us > max_us)
        us = max_us;
    return (uint16_t)us;
}
