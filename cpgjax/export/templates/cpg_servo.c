/* Timer1 servo driver; see cpg_servo.h. Copied by `cpgjax export`. */
#include "cpg_servo.h"

#include "cpg_gaits.h"

#if defined(__AVR__) && CPG_N_SERVOS > 0

#include <avr/interrupt.h>
#include <avr/io.h>

#define FRAME_TICKS 40000U /* 20 ms at 2 MHz */
#define TICKS_PER_US 2U
/* A pulse rises about 40 cycles after the previous one falls, in the same
 * interrupt, so each would come out 2.5 us short (measured in simavr): lengthen. */
#define PULSE_TRIM_TICKS 5U

static const uint8_t servo_pins[CPG_N_SERVOS] = CPG_SERVO_PINS;
static volatile uint8_t *servo_port[CPG_N_SERVOS];
static uint8_t servo_mask[CPG_N_SERVOS];
static volatile uint16_t servo_ticks[CPG_N_SERVOS];
static volatile int8_t channel = -1; /* -1: the gap at the end of a frame */
static uint16_t frame_start;

/* Arduino Uno numbering: 0-7 PORTD, 8-13 PORTB, 14-19 (A0-A5) PORTC. */
static void pin_setup(uint8_t k)
{
    const uint8_t pin = servo_pins[k];
    if (pin < 8) {
        servo_port[k] = &PORTD;
        servo_mask[k] = (uint8_t)(1U << pin);
        DDRD |= servo_mask[k];
    } else if (pin < 14) {
        servo_port[k] = &PORTB;
        servo_mask[k] = (uint8_t)(1U << (pin - 8));
        DDRB |= servo_mask[k];
    } else {
        servo_port[k] = &PORTC;
        servo_mask[k] = (uint8_t)(1U << (pin - 14));
        DDRC |= servo_mask[k];
    }
    *servo_port[k] &= (uint8_t)~servo_mask[k];
}

ISR(TIMER1_COMPA_vect)
{
    /* Start and end of a pulse see the same interrupt latency, so its width is exact. */
    if (channel >= 0)
        *servo_port[channel] &= (uint8_t)~servo_mask[channel];
    channel++;
    if (channel < CPG_N_SERVOS) {
        if (channel == 0)
            frame_start = OCR1A;
        *servo_port[channel] |= servo_mask[channel];
        OCR1A += servo_ticks[channel] + PULSE_TRIM_TICKS;
    } else {
        OCR1A = frame_start + FRAME_TICKS;
        channel = -1;
    }
}

void cpg_servo_begin(void)
{
    uint8_t k;
    for (k = 0; k < CPG_N_SERVOS; k++) {
        pin_setup(k);
        /* Keep a pulse written before begin, so the first frame already has it. */
        if (servo_ticks[k] == 0)
            servo_ticks[k] = (uint16_t)(((CPG_SERVO_MIN_US + CPG_SERVO_MAX_US) / 2) * TICKS_PER_US);
    }
    cli();
    TCCR1A = 0;
    TCCR1B = _BV(CS11); /* clk/8: 0.5 us ticks */
    OCR1A = TCNT1 + 100U;
    TIFR1 = _BV(OCF1A);
    TIMSK1 |= _BV(OCIE1A);
    sei();
}

void cpg_servo_write_us(uint8_t ch, uint16_t us)
{
    uint16_t t;
    if (ch >= CPG_N_SERVOS)
        return;
    if (us < CPG_SERVO_MIN_US)
        us = CPG_SERVO_MIN_US;
    if (us > CPG_SERVO_MAX_US)
        us = CPG_SERVO_MAX_US;
    t = (uint16_t)(us * TICKS_PER_US);
    /* A 16-bit store is two byte writes; the interrupt must not read half of one. */
    cli();
    servo_ticks[ch] = t;
    sei();
}

#else /* host builds, or no servo: nothing to drive */

void cpg_servo_begin(void)
{
}

void cpg_servo_write_us(uint8_t ch, uint16_t us)
{
    (void)ch;
    (void)us;
}

#endif
