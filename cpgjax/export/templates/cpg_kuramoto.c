/* cpgjax CPG update, float (32-bit) state: Kuramoto oscillators
 * (cpgjax.oscillators.kuramoto), one explicit Euler step of CPG_T seconds from the
 * old state. Copied by `cpgjax export` as cpg.c (with cpg_servo_us appended). */
#define CPG_GAITS_DATA
#include "cpg.h"

#include <math.h>
/* @CPG_FLOAT_COMMON@ (cpgjax export puts cpg_float_common.c here: ROM reads, cpg_set_gait) */

#define CPG_PI_F 3.14159265358979323846f
#define CPG_TWO_PI_F 6.28318530717958647692f

/* Phases kept in [-pi, pi), exactly as cpg_float.c does (see its comment). */
static float wrap_phase(float phi)
{
    if (phi >= CPG_PI_F)
        return phi - CPG_TWO_PI_F;
    if (phi < -CPG_PI_F)
        return phi + CPG_TWO_PI_F;
    return phi;
}

static void update_output(cpg_t *c)
{
    uint8_t i;
    for (i = 0; i < CPG_N; i++)
        c->theta[i] = sinf(c->phi[i]);
}

void cpg_init(cpg_t *c, uint8_t gait)
{
    const cpg_init_t *s = &cpg_inits[gait];
    uint8_t i;
    for (i = 0; i < CPG_N; i++)
        c->phi[i] = wrap_phase(rom_float(&s->phi[i]));
    c->gait = gait;
    update_output(c);
}

static float new_phi[CPG_N];

void cpg_step(cpg_t *c)
{
    const cpg_gait_t *g = &cpg_gaits[c->gait];
    const float T = CPG_T;
    uint8_t i, j;

    for (i = 0; i < CPG_N; i++) {
        float phi_d = rom_float(&g->omega[i]);
        for (j = 0; j < CPG_N; j++) {
            if ((rom_bits(&g->w[i][j]) << 1) != 0) /* a zero weight adds exactly zero */
                phi_d += rom_float(&g->w[i][j]) * sinf(c->phi[j] - c->phi[i] - rom_float(&g->phi[i][j]));
        }
        new_phi[i] = c->phi[i] + T * phi_d;
    }
    for (i = 0; i < CPG_N; i++)
        c->phi[i] = wrap_phase(new_phi[i]);
    update_output(c);
}

