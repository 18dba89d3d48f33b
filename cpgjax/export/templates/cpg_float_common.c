/* Shared by the float updates of the models other than the phase oscillator
 * (cpg_hopf.c, cpg_kuramoto.c, cpg_leaky.c, cpg_matsuoka.c): `cpgjax export` puts it
 * where their @CPG_FLOAT_COMMON@ line stands. Reads from the gait tables (flash on the
 * AVR) and the gait switch. */
#ifndef __AVR__
#include <string.h>
#endif

static float rom_float(const float *p)
{
    return CPG_ROM_FLOAT(p);
}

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

void cpg_set_gait(cpg_t *c, uint8_t gait)
{
    if (gait < CPG_N_GAITS)
        c->gait = gait;
}

