uint16_t cpg_servo_us(const cpg_t *c, uint8_t k)
{
    const cpg_servo_t *s = &cpg_servos[k];
    const float lo = CPG_ROM_FLOAT(&s->lo), hi = CPG_ROM_FLOAT(&s->hi);
    const float min_us = (float)CPG_ROM_WORD(&s->min_us), max_us = (float)CPG_ROM_WORD(&s->max_us);
    /* The joint angle the simulator would command (cpgjax.sim.controls) ... */
    float q = (float)(int8_t)CPG_ROM_BYTE(&s->sign) * c->theta[CPG_ROM_BYTE(&s->osc)] + CPG_ROM_FLOAT(&s->offset);
    float us;
    if (q < lo)
        q = lo;
    if (q > hi)
        q = hi;
    /* ... and the pulse that puts this servo there. */
    us = (float)CPG_ROM_WORD(&s->center_us) + (float)(int8_t)CPG_ROM_BYTE(&s->dir) * CPG_ROM_FLOAT(&s->us_per_rad) * q;
    if (us < min_us)
        us = min_us;
    if (us > max_us)
        us = max_us;
    return (uint16_t)(us + 0.5f);
}
