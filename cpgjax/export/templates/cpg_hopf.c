/* cpgjax CPG update, float (32-bit) state: coupled Hopf oscillators
 * (cpgjax.oscillators.hopf), one explicit Euler step of CPG_T seconds from the old
 * state. Copied by `cpgjax export` as cpg.c (with cpg_servo_us appended). */
#define CPG_GAITS_DATA
#include "cpg.h"

/* @CPG_FLOAT_COMMON@ (cpgjax export puts cpg_float_common.c here: ROM reads, cpg_set_gait) */

static void update_output(cpg_t *c)
{
    uint8_t i;
    for (i = 0; i < CPG_N; i++)
        c->theta[i] = c->x[i];
}

void cpg_init(cpg_t *c, uint8_t gait)
{
    const cpg_init_t *s = &cpg_inits[gait];
    uint8_t i;
    for (i = 0; i < CPG_N; i++) {
        c->x[i] = rom_float(&s->x[i]);
        c->y[i] = rom_float(&s->y[i]);
    }
    c->gait = gait;
    update_output(c);
}

/* Scratch for the new state (every oscillator's rate reads the old one). Static: see
 * cpg_float.c on avr-gcc's frames over 63 bytes. */
static float new_x[CPG_N], new_y[CPG_N];

void cpg_step(cpg_t *c)
{
    const cpg_gait_t *g = &cpg_gaits[c->gait];
    const float T = CPG_T;
    const float gamma = rom_float(&g->gamma);
    uint8_t i, j;

    for (i = 0; i < CPG_N; i++) {
        const float x = c->x[i], y = c->y[i];
        const float omega = rom_float(&g->omega[i]);
        const float radial = gamma * (rom_float(&g->mu[i]) - (x * x + y * y));
        float cx = 0.0f, cy = 0.0f;
        for (j = 0; j < CPG_N; j++) {
            /* wc = w cos(phi_ij), ws = w sin(phi_ij), from the host: the sender j
             * rotated by -phi_ij, without a sinf or cosf on the board. A zero
             * coupling (both +-0) adds nothing and is skipped. */
            if (((rom_bits(&g->wc[i][j]) | rom_bits(&g->ws[i][j])) << 1) != 0) {
                const float wc = rom_float(&g->wc[i][j]), ws = rom_float(&g->ws[i][j]);
                cx += wc * c->x[j] + ws * c->y[j];
                cy += wc * c->y[j] - ws * c->x[j];
            }
        }
        new_x[i] = x + T * (radial * x - omega * y + cx);
        new_y[i] = y + T * (radial * y + omega * x + cy);
    }
    for (i = 0; i < CPG_N; i++) {
        c->x[i] = new_x[i];
        c->y[i] = new_y[i];
    }
    update_output(c);
}

