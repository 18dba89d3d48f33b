/* cpgjax CPG update, float (32-bit) state: Rulkov's map neurons with smoothed
 * chemical synapses (cpgjax.oscillators.rulkov). A discrete map: one cpg_step is
 * one iteration of the map from the old state (CPG_T only labels time), as
 * cpgjax.network.step does. Copied by `cpgjax export` as cpg.c (with cpg_servo_us
 * appended). */
#define CPG_GAITS_DATA
#include "cpg.h"

#include <math.h>
/* @CPG_FLOAT_COMMON@ (cpgjax export puts cpg_float_common.c here: ROM reads, cpg_set_gait) */

/* Width of the smoothed spike indicator H (cpgjax.oscillators.rulkov.SPIKE_SLOPE). */
#define CPG_RULKOV_SPIKE_SLOPE 0.02f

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

/* The new state (every neuron's current reads the old x), and H(x_j) of the old
 * state: computed once per presynaptic neuron, only if a synapse reads it (an expf
 * is about 2,000 AVR cycles). Static: see cpg_float.c on avr-gcc's frames. */
static float new_x[CPG_N], new_y[CPG_N], pre[CPG_N];
static uint8_t have_pre[CPG_N];

void cpg_step(cpg_t *c)
{
    const cpg_gait_t *g = &cpg_gaits[c->gait];
    const float beta_e = rom_float(&g->beta_e), sigma_e = rom_float(&g->sigma_e), x_th = rom_float(&g->x_th);
    uint8_t i, j;

    for (j = 0; j < CPG_N; j++)
        have_pre[j] = 0;
    for (i = 0; i < CPG_N; i++) {
        const float x = c->x[i], y = c->y[i];
        float i_syn = 0.0f;
        for (j = 0; j < CPG_N; j++) {
            if ((rom_bits(&g->g[i][j]) << 1) != 0) { /* a zero conductance adds nothing */
                if (!have_pre[j]) {
                    pre[j] = 1.0f / (1.0f + expf(-((c->x[j] - x_th) / CPG_RULKOV_SPIKE_SLOPE)));
                    have_pre[j] = 1;
                }
                i_syn += rom_float(&g->g[i][j]) * pre[j] * (rom_float(&g->x_rp[i][j]) - x);
            }
        }
        new_x[i] = rom_float(&g->alpha[i]) / (1.0f + x * x) + y + beta_e * i_syn;
        new_y[i] = y - rom_float(&g->mu[i]) * (x - rom_float(&g->sigma[i]) - sigma_e * i_syn);
    }
    for (i = 0; i < CPG_N; i++) {
        c->x[i] = new_x[i];
        c->y[i] = new_y[i];
    }
    update_output(c);
}

