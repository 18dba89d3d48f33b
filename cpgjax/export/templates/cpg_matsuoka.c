/* cpgjax CPG update, float (32-bit) state: Matsuoka half-centre oscillators
 * (cpgjax.oscillators.matsuoka), one explicit Euler step of CPG_T seconds from the
 * old state. Copied by `cpgjax export` as cpg.c (with cpg_servo_us appended). */
#define CPG_GAITS_DATA
#include "cpg.h"

/* @CPG_FLOAT_COMMON@ (cpgjax export puts cpg_float_common.c here: ROM reads, cpg_set_gait) */

static float relu(float u)
{
    return u > 0.0f ? u : 0.0f;
}

static void update_output(cpg_t *c)
{
    uint8_t i;
    for (i = 0; i < CPG_N; i++)
        c->theta[i] = relu(c->u1[i]) - relu(c->u2[i]);
}

void cpg_init(cpg_t *c, uint8_t gait)
{
    const cpg_init_t *s = &cpg_inits[gait];
    uint8_t i;
    for (i = 0; i < CPG_N; i++) {
        c->u1[i] = rom_float(&s->u1[i]);
        c->u2[i] = rom_float(&s->u2[i]);
        c->v1[i] = rom_float(&s->v1[i]);
        c->v2[i] = rom_float(&s->v2[i]);
    }
    c->gait = gait;
    update_output(c);
}

/* The neurons' outputs y = max(0, u) of the old state, which every coupling reads.
 * Static: see cpg_float.c on avr-gcc's frames over 63 bytes. */
static float y1[CPG_N], y2[CPG_N];

void cpg_step(cpg_t *c)
{
    const cpg_gait_t *g = &cpg_gaits[c->gait];
    const float T = CPG_T;
    uint8_t i, j;

    for (i = 0; i < CPG_N; i++) {
        y1[i] = relu(c->u1[i]);
        y2[i] = relu(c->u2[i]);
    }
    for (i = 0; i < CPG_N; i++) {
        const float tau = rom_float(&g->tau[i]), tau_a = rom_float(&g->tau_a[i]);
        const float beta = rom_float(&g->beta[i]), w_inh = rom_float(&g->w_inh[i]), s = rom_float(&g->s[i]);
        float in1 = 0.0f, in2 = 0.0f;
        for (j = 0; j < CPG_N; j++) {
            if ((rom_bits(&g->c[i][j]) << 1) != 0) { /* a zero coupling adds nothing */
                const float cij = rom_float(&g->c[i][j]);
                in1 += cij * y1[j];
                in2 += cij * y2[j];
            }
        }
        {
            const float du1 = (-c->u1[i] - beta * c->v1[i] - w_inh * y2[i] + s + in1) / tau;
            const float du2 = (-c->u2[i] - beta * c->v2[i] - w_inh * y1[i] + s + in2) / tau;
            const float dv1 = (y1[i] - c->v1[i]) / tau_a;
            const float dv2 = (y2[i] - c->v2[i]) / tau_a;
            c->u1[i] += T * du1;
            c->u2[i] += T * du2;
            c->v1[i] += T * dv1;
            c->v2[i] += T * dv2;
        }
    }
    update_output(c);
}

