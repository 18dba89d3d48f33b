/* cpgjax CPG update, fixed point (no float in the step). Copied by
 * `cpgjax export --fixed-point` as cpg.c; formats in cpgjax/export/fixed.py.
 * avr-gcc's int is 16 bits, so every product names its 32-bit type. */
#define CPG_GAITS_DATA
#include "cpg.h"

/* (a * b) / 2^16, rounded; two 16x16 products instead of avr-gcc's 64-bit multiply
 * (about 300 cycles). Right shifts of negative values are arithmetic on gcc. */
static int32_t mul32x16(int32_t a, int16_t b)
{
    const int32_t hi = (int32_t)(int16_t)(a >> 16) * b;
    const int32_t lo = (int32_t)(uint16_t)a * b;
    return hi + ((lo + 0x8000L) >> 16);
}

/* (a * b) / 2^32, rounded, for b a Q32 fraction in [0, 0.5). */
static int32_t mul_q32(int32_t a, int32_t b)
{
    const int16_t ah = (int16_t)(a >> 16), bh = (int16_t)(b >> 16);
    const uint16_t al = (uint16_t)a, bl = (uint16_t)b;
    const int32_t m1 = (int32_t)ah * bl;
    const int32_t m2 = (int32_t)bh * al;
    const uint32_t ll = (uint32_t)al * bl;
    /* The low halves and the carry of al*bl, summed where they cannot overflow. */
    const int32_t low = (int32_t)(m1 & 0xFFFF) + (int32_t)(m2 & 0xFFFF) + (int32_t)(ll >> 16) + 0x8000L;
    return (int32_t)ah * bh + (m1 >> 16) + (m2 >> 16) + (low >> 16);
}

/* sin of a phase (2^32 per turn), Q15, from the table with linear interpolation. */
static int16_t sin_q15(uint32_t phase)
{
    const uint8_t idx = (uint8_t)(phase >> 24);
    const uint16_t frac = (uint16_t)(phase >> 8);
    const int16_t a = (int16_t)CPG_ROM_WORD(&cpg_sin_q15[idx]);
    const int16_t b = (int16_t)CPG_ROM_WORD(&cpg_sin_q15[idx + 1]);
    return (int16_t)(a + (int16_t)(((int32_t)(b - a) * frac + 0x8000L) >> 16));
}

#if CPG_K_SHIFT >= 0
#define CPG_K_SCALE(t) ((t) * ((int32_t)1 << CPG_K_SHIFT))
#else
#define CPG_K_SCALE(t) ((t) >> (-CPG_K_SHIFT))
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
    update_output(c);
}

void cpg_set_gait(cpg_t *c, uint8_t gait)
{
    if (gait < CPG_N_GAITS)
        c->gait = gait;
}

void cpg_step(cpg_t *c)
{
    const cpg_gait_t *g = &cpg_gaits[c->gait];
    const int32_t r_c1 = (int32_t)CPG_ROM_DWORD(&g->r_c1), r_c2 = (int32_t)CPG_ROM_DWORD(&g->r_c2);
    const int32_t x_c1 = (int32_t)CPG_ROM_DWORD(&g->x_c1), x_c2 = (int32_t)CPG_ROM_DWORD(&g->x_c2);
    uint32_t new_phi[CPG_N];
    int32_t new_r[CPG_N], new_dr[CPG_N], new_x[CPG_N], new_dx[CPG_N];
    uint8_t i, j;

    for (i = 0; i < CPG_N; i++) {
        int32_t adv = (int32_t)CPG_ROM_DWORD(&g->omega[i]);
        const uint32_t phi_i = c->phi[i];
        for (j = 0; j < CPG_N; j++) {
            const int16_t k = (int16_t)CPG_ROM_WORD(&g->k[i][j]);
            if (k != 0) {
                const uint32_t d = c->phi[j] - phi_i - CPG_ROM_DWORD(&g->phi[i][j]);
                adv += CPG_K_SCALE(mul32x16(mul32x16(c->r[j], sin_q15(d)), k));
            }
        }
        new_phi[i] = phi_i + (uint32_t)adv;

        new_dr[i] = c->dr[i] + mul_q32((int32_t)CPG_ROM_DWORD(&g->R[i]) - c->r[i], r_c1) - mul_q32(c->dr[i], r_c2);
        new_r[i] = c->r[i] + c->dr[i];
        new_dx[i] = c->dx[i] + mul_q32((int32_t)CPG_ROM_DWORD(&g->X[i]) - c->x[i], x_c1) - mul_q32(c->dx[i], x_c2);
        new_x[i] = c->x[i] + c->dx[i];
    }

    for (i = 0; i < CPG_N; i++) {
        c->phi[i] = new_phi[i];
        c->r[i] = new_r[i];
        c->dr[i] = new_dr[i];
        c->x[i] = new_x[i];
        c->dx[i] = new_dx[i];
    }
    update_output(c);
}

uint16_t cpg_servo_us(const cpg_t *c, uint8_t i)
{
    /* theta Q24 -> Q12 keeps the product in 32 bits (|theta| < 8 rad). */
    int32_t us = (int32_t)CPG_ROM_WORD(&cpg_servo_center_us[i])
                 + (int8_t)CPG_ROM_BYTE(&cpg_servo_sign[i])
                       * (((c->theta[i] >> 12) * (int32_t)CPG_SERVO_US_PER_RAD_Q4 + 0x8000L) >> 16);
    if (us < CPG_SERVO_MIN_US)
        us = CPG_SERVO_MIN_US;
    if (us > CPG_SERVO_MAX_US)
        us = CPG_SERVO_MAX_US;
    return (uint16_t)us;
}
