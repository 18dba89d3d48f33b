/* cpgjax CPG update, float (32-bit) state: leaky-integrator neurons with gated
 * synapses (cpgjax.oscillators.leaky), one explicit Euler step of CPG_T seconds from
 * the old state. Copied by `cpgjax export` as cpg.c (with cpg_servo_us appended). */
#define CPG_GAITS_DATA
#include "cpg.h"

#include <math.h>
/* @CPG_FLOAT_COMMON@ (cpgjax export puts cpg_float_common.c here: ROM reads, cpg_set_gait) */

static void update_output(cpg_t *c)
{
    uint8_t i;
    for (i = 0; i < CPG_N; i++)
        c->theta[i] = c->v[i];
}

void cpg_init(cpg_t *c, uint8_t gait)
{
    const cpg_init_t *s = &cpg_inits[gait];
    uint8_t i;
    for (i = 0; i < CPG_N; i++) {
        c->v[i] = rom_float(&s->v[i]);
        c->a[i] = rom_float(&s->a[i]);
    }
    c->gait = gait;
    update_output(c);
}

/* Synaptic outputs s(v) of the old state, which every synapse reads. */
static float act[CPG_N];

void cpg_step(cpg_t *c)
{
    const cpg_gait_t *g = &cpg_gaits[c->gait];
    const float T = CPG_T;
    uint8_t i, j;

    for (i = 0; i < CPG_N; i++)
        act[i] = 1.0f / (1.0f + expf(-((c->v[i] - rom_float(&g->theta[i])) / rom_float(&g->k[i]))));
    for (i = 0; i < CPG_N; i++) {
        float syn = 0.0f;
        for (j = 0; j < CPG_N; j++) {
            if ((rom_bits(&g->gw[i][j]) << 1) != 0) /* a shut or absent synapse adds nothing */
                syn += rom_float(&g->gw[i][j]) * act[j];
        }
        {
            const float dv = (-c->v[i] + rom_float(&g->I[i]) - rom_float(&g->b[i]) * c->a[i] + syn) / rom_float(&g->tau[i]);
            const float da = (act[i] - c->a[i]) / rom_float(&g->tau_a[i]);
            c->v[i] += T * dv;
            c->a[i] += T * da;
        }
    }
    update_output(c);
}

