/* cpgjax CPG runtime: the phase-oscillator network of cpgjax.oscillators.phase (or,
 * with CPG_MODEL_HOPF, _MATSUOKA, _KURAMOTO, _LEAKY or _RULKOV, that model of
 * cpgjax.oscillators, in float),
 * advanced by one explicit Euler step of CPG_T seconds from the old state (the
 * seed's listing with its new_* arrays), and switched between the exported gaits.
 * Portable C99; on AVR the gait tables stay in flash (see cpg_gaits.h).
 * Copied by `cpgjax export`; the numbers live in the generated cpg_gaits.h. */
#ifndef CPGJAX_CPG_H
#define CPGJAX_CPG_H

#include <stdint.h>

#include "cpg_gaits.h"

#ifdef __cplusplus
extern "C" {
#endif

#if CPG_MODEL_HOPF
/* Hopf oscillators (cpgjax.oscillators.hopf): the Cartesian state, rad; theta = x. */
typedef struct {
    float x[CPG_N];
    float y[CPG_N];
    float theta[CPG_N];
    uint8_t gait;
} cpg_t;
#define CPG_THETA_RAD(c, i) ((c)->theta[i])
#elif CPG_MODEL_MATSUOKA
/* Matsuoka half-centres (cpgjax.oscillators.matsuoka): membrane u and adaptation v of
 * each oscillator's two neurons; theta = max(0, u1) - max(0, u2). */
typedef struct {
    float u1[CPG_N];
    float u2[CPG_N];
    float v1[CPG_N];
    float v2[CPG_N];
    float theta[CPG_N];
    uint8_t gait;
} cpg_t;
#define CPG_THETA_RAD(c, i) ((c)->theta[i])
#elif CPG_MODEL_KURAMOTO
/* Kuramoto oscillators (cpgjax.oscillators.kuramoto): phases in [-pi, pi); theta = sin(phi). */
typedef struct {
    float phi[CPG_N];
    float theta[CPG_N];
    uint8_t gait;
} cpg_t;
#define CPG_THETA_RAD(c, i) ((c)->theta[i])
#elif CPG_MODEL_LEAKY
/* Leaky integrators (cpgjax.oscillators.leaky): membrane v and adaptation a; theta = v. */
typedef struct {
    float v[CPG_N];
    float a[CPG_N];
    float theta[CPG_N];
    uint8_t gait;
} cpg_t;
#define CPG_THETA_RAD(c, i) ((c)->theta[i])
#elif CPG_MODEL_RULKOV
/* Rulkov's map neurons (cpgjax.oscillators.rulkov): fast x and slow y; theta = x. */
typedef struct {
    float x[CPG_N];
    float y[CPG_N];
    float theta[CPG_N];
    uint8_t gait;
} cpg_t;
#define CPG_THETA_RAD(c, i) ((c)->theta[i])
#elif CPG_FIXED_POINT
/* Phases in 2^32 units per turn, so wrapping is free and exact. r, x in Q26 rad;
 * dr, dx are stored as the change per step (T * rate, Q26 rad) so the Euler update
 * of r and x is one addition. theta in Q24 rad. */
typedef struct {
    uint32_t phi[CPG_N];
    int32_t r[CPG_N];
    int32_t dr[CPG_N];
    int32_t x[CPG_N];
    int32_t dx[CPG_N];
    int32_t theta[CPG_N];
#if CPG_N_SENSORS
    float sensor[CPG_N_SENSORS]; /* feedback readings, cpgjax's units (as the float update's) */
#endif
    uint8_t gait;
#if CPG_DRIVE
    /* The drive (Q16) and the targets it gives (cpg_set_drive): omega as the phase
     * advance per step, R and X in Q26 rad. */
    int32_t drive;
    int32_t drive_omega[CPG_N];
    int32_t drive_R[CPG_N];
    int32_t drive_X[CPG_N];
#endif
} cpg_t;
#define CPG_THETA_RAD(c, i) ((float)(c)->theta[i] * (1.0f / 16777216.0f))
#else
/* Phases are kept in [-pi, pi): a float phase that grew for an hour (about 2e4 rad
 * at 1 Hz) would step in units of 2e-3 rad. */
typedef struct {
    float phi[CPG_N];
    float r[CPG_N];
    float dr[CPG_N];
    float x[CPG_N];
    float dx[CPG_N];
    float theta[CPG_N];
#if CPG_N_SENSORS
    /* Feedback readings, cpgjax's units (cpg_gaits.h: CPG_SENSOR_*): the sketch writes
     * them before each cpg_step (cpg_read_sensors); held over the step. */
    float sensor[CPG_N_SENSORS];
#endif
    uint8_t gait;
#if CPG_DRIVE
    /* The drive and the omega (rad/s), R and X (rad) it gives (cpg_set_drive). */
    float drive;
    float drive_omega[CPG_N];
    float drive_R[CPG_N];
    float drive_X[CPG_N];
#endif
} cpg_t;
#define CPG_THETA_RAD(c, i) ((c)->theta[i])
#endif

/* Start from the gait's initial state (its params file's "init"). */
void cpg_init(cpg_t *c, uint8_t gait);
/* Change the parameter set; the state carries over, so r and x move to the new
 * targets along their critically damped paths (cpgjax.network.Switch). */
void cpg_set_gait(cpg_t *c, uint8_t gait);
/* One Euler step of CPG_T seconds; updates c->theta. With feedback terms
 * (CPG_N_SENSORS > 0) it reads c->sensor, which the caller fills first. */
void cpg_step(cpg_t *c);
#if CPG_DRIVE
/* Set the drive (drive units; Q16 in fixed point): omega, R and X of every oscillator
 * follow the gait's drive maps from the next step on (evaluated here, once per change;
 * r and x move to the new targets along their critically damped paths). */
void cpg_set_drive(cpg_t *c, cpg_drive_t d);
/* The drive an input value v (0 .. CPG_DRIVE_INPUT_MAX: the ADC's 0..1023 or a byte)
 * stands for: CPG_DRIVE_LO + v * CPG_DRIVE_STEP, the range given at export. */
cpg_drive_t cpg_drive_from_input(uint16_t v);
#endif
/* Pulse of servo k (0 .. CPG_N_SERVOS - 1, in CPG_SERVO_PINS order), microseconds:
 * the robot's sign, offset and joint clamp, then the servo's mounting (cpg_gaits.h). */
uint16_t cpg_servo_us(const cpg_t *c, uint8_t k);

#ifdef __cplusplus
}
#endif

#endif /* CPGJAX_CPG_H */
