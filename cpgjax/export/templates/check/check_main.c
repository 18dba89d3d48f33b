/* cpgjax firmware-check driver: runs the plan in check_plan.h (start a gait, switch
 * gaits, step) and reports the state after cpg_init and after every cpg_step.
 * Host: one line per report, "0 <hex bytes of cpg_t>". AVR: PB5 is high around
 * each call and simrun reads check_state from SRAM at the falling edge, so the
 * firmware needs no UART and the cycle count covers the call alone. */
#include "cpg.h"
#include "check_plan.h"

#define OP_INIT 0
#define OP_SET 1
#define OP_STEP 2
#define OP_RAMP 3

#if CPG_DRIVE && defined(CHECK_DRIVES)
/* One drive per step of the plan's drive ramp (check_plan.h). */
static const cpg_drive_t drives[] CPG_ROM = CHECK_DRIVES;
#ifdef __AVR__
#if CPG_FIXED_POINT
#define DRIVE_AT(k) ((cpg_drive_t)pgm_read_dword(&drives[k]))
#else
#define DRIVE_AT(k) pgm_read_float(&drives[k])
#endif
#else
#define DRIVE_AT(k) (drives[k])
#endif
#endif

typedef struct {
    uint8_t op;
    uint16_t arg;
} check_op_t;

static const check_op_t plan[] CPG_ROM = CHECK_PLAN;

cpg_t check_state;

#ifdef CHECK_SENSOR_ROWS
/* Feedback: the recorded sensor table (check_plan.h), row k % CHECK_SENSOR_ROWS before
 * the plan's k-th step, as the sketch's cpg_read_sensors would; outside the measured call. */
static uint16_t sensor_row;
static void feed_sensors(void)
{
    uint8_t ch;
    for (ch = 0; ch < CPG_N_SENSORS; ch++)
        check_state.sensor[ch] = CPG_ROM_FLOAT(&check_sensor[sensor_row][ch]);
    if (++sensor_row == CHECK_SENSOR_ROWS)
        sensor_row = 0;
}
#define FEED() feed_sensors()
#else
#define FEED() ((void)0)
#endif

#ifdef __AVR__
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#define BEGIN() (PORTB |= _BV(5))
#define END() (PORTB &= (uint8_t)~_BV(5))
#else
#include <stdio.h>
#define BEGIN() ((void)0)
#define END() report()
static void report(void)
{
    const unsigned char *p = (const unsigned char *)&check_state;
    size_t i;
    printf("0 ");
    for (i = 0; i < sizeof check_state; i++)
        printf("%02x", p[i]);
    putchar('\n');
}
#endif

int main(void)
{
    uint16_t k, n;
    uint8_t i;
#ifdef __AVR__
    DDRB |= _BV(5);
#endif
    for (i = 0; i < sizeof plan / sizeof plan[0]; i++) {
        const uint8_t op = CPG_ROM_BYTE(&plan[i].op);
        const uint16_t arg = CPG_ROM_WORD(&plan[i].arg);
        if (op == OP_INIT) {
            BEGIN();
            cpg_init(&check_state, (uint8_t)arg);
            END();
        } else if (op == OP_SET) {
            cpg_set_gait(&check_state, (uint8_t)arg);
        }
#if CPG_DRIVE && defined(CHECK_DRIVES)
        else if (op == OP_RAMP) {
            /* Measured with the step: the maps are evaluated whenever the drive changes. */
            for (k = 0; k < arg; k++) {
                BEGIN();
                cpg_set_drive(&check_state, DRIVE_AT(k));
                cpg_step(&check_state);
                END();
            }
        }
#endif
        else {
            n = arg;
            for (k = 0; k < n; k++) {
                FEED();
                BEGIN();
                cpg_step(&check_state);
                END();
            }
        }
    }
#ifdef __AVR__
    /* simavr ends the run when the CPU sleeps with interrupts off. */
    cli();
    set_sleep_mode(SLEEP_MODE_PWR_DOWN);
    sleep_enable();
    sleep_cpu();
#endif
    return 0;
}
